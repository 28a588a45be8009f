/* test_scene_util.h - a scene from a JSON string for unit tests: the load either succeeds or the
 * test fails with the loader's message. Include after <cmocka.h>. */
#ifndef PN_TEST_SCENE_UTIL_H
#define PN_TEST_SCENE_UTIL_H

#include "penumbra/scene/scene.h"

static inline pn_scene pn_test_scene(const char *json) {
    pn_scene s;
    pn_error err = {0};
    if (pn_scene_load_string(json, "test", &s, &err)) {
        print_error("scene: %s\n", err.msg);
        fail();
    }
    return s;
}

#endif
