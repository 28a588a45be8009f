/* cmd_test_defects.c - `penumbra test-defects` (test-hooks build only): the planted defects of
 * defect.h as a JSON array on stdout, for tools/dev/killtable.py and the docs. */
#include "cli/commands.h"

#ifdef PN_TEST_DEFECTS
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>

#include "penumbra/testing/defect.h"

int pn_cmd_test_defects(int argc, char **argv, pn_error *err) {
    (void)argv;
    if (argc > 1) return pn_error_set(err, PN_EXIT_BAD_INPUT, "takes no arguments");
    json_t *list = json_array();
    for (int d = 1; d < PN_DEFECT_COUNT; ++d)
        json_array_append_new(list, json_pack("{s:s, s:s, s:s, s:s, s:s, s:s}", "name", pn_defect_name((pn_defect)d),
                                              "what", pn_defect_what((pn_defect)d), "models",
                                              pn_defect_models((pn_defect)d), "where", pn_defect_where((pn_defect)d),
                                              "estimators", pn_defect_estimators((pn_defect)d), "scenes",
                                              pn_defect_scenes((pn_defect)d)));
    char *text = json_dumps(list, JSON_INDENT(1));
    json_decref(list);
    if (!text) return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory");
    fputs(text, stdout);
    fputc('\n', stdout);
    free(text);
    return 0;
}
#else
typedef int pn_cmd_test_defects_unused; /* a release build has no such command */
#endif
