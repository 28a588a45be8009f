/* visibility_embree_stub.c - the Embree back-end of a build without Embree: every entry point
 * of visibility_embree.h answers "not available" (CMake picks this file when Embree 3 is not found). */
#include "geometry/visibility_embree.h"

bool pn_embree_available(void) { return false; }

int pn_embree_build(const pn_prim *prims, size_t n, pn_embree **out, pn_error *err) {
    (void)prims, (void)n;
    *out = NULL;
    return pn_error_set(err, PN_EXIT_BAD_INPUT, "--visibility embree: this build has no Embree back-end");
}

void pn_embree_free(pn_embree *e) { (void)e; }

void pn_embree_packing_stats(const pn_embree *e, size_t *triangles, size_t *packed, size_t *loose) {
    (void)e;
    *triangles = *packed = *loose = 0;
}

void pn_embree_occluded_segments(const pn_embree *e, pn_vec3 org, int32_t self, int n, const double *yx,
                                 const double *yy, const double *yz, const int32_t *target, const double *g,
                                 unsigned char *blocked) {
    (void)e, (void)org, (void)self, (void)yx, (void)yy, (void)yz, (void)target, (void)g;
    for (int j = 0; j < n; ++j) blocked[j] = 0;
}
