/* defect.h - planted defects for measuring validation's detection power (test builds only).
 *
 * Each defect is a bug that real renderers shipped, planted where it would live in penumbra:
 * a name, a one-line description and the bug it models (defect.c holds the table). They exist
 * only in a build with the compile definition PN_TEST_DEFECTS (CMake option PN_TEST_HOOKS, the
 * second CLI build/test-hooks/bin/penumbra): there the CLI takes the name from the environment
 * variable PENUMBRA_TEST_DEFECT and hands it to the library with pn_defect_set before any
 * render. In a release build PN_DEFECT(X) is the constant 0, the table and the setter do not
 * exist, and no defect code is compiled, so none can be switched on.
 *
 * Some defects live in the general (scalar) kernels: while one is active the fast paths that
 * would bypass it (the area kernel's one-light fan, the solid-angle block sampler) are off, as
 * they are for PENUMBRA_PLANT_BIAS; with no defect the test build renders the same bits as the
 * release build. */
#ifndef PN_DEFECT_H
#define PN_DEFECT_H

#include <stdbool.h>
#include <stdint.h>

#include "penumbra/util/vec.h"

typedef struct pn_world pn_world; /* penumbra/geometry/world.h */

typedef enum pn_defect {
    PN_DEFECT_NONE = 0,
    PN_DEFECT_LIGHT_COS_DROPPED,
    PN_DEFECT_DISK_WARP_NAIVE,
    PN_DEFECT_TRIANGLE_WARP_NAIVE,
    PN_DEFECT_FLIPPED_LIGHT_NORMAL,
    PN_DEFECT_TWO_SIDED_EMITTER,
    PN_DEFECT_DISTANCE_NOT_SQUARED,
    PN_DEFECT_MISSING_INV_N,
    PN_DEFECT_LIGHT_PMF_UNIFORM,
    PN_DEFECT_MIS_PDF_7PCT,
    PN_DEFECT_MIS_MISSING_PICK_PMF,
    PN_DEFECT_COSINE_PDF_UNIFORM,
    PN_DEFECT_SPHERE_PDF_COSTHETA,
    PN_DEFECT_RECT_SA_PDF_PLANAR,
    PN_DEFECT_DISK_SA_PDF_BOX,
    PN_DEFECT_SA_HORIZON_RESAMPLE,
    PN_DEFECT_SA_FLOAT_FAR_LIGHT,
    PN_DEFECT_SHADOW_OFFSET_LEAK,
    PN_DEFECT_SELF_SHADOW_NORMAL,
    PN_DEFECT_GRAZING_OCCLUDERS_IGNORED,
    PN_DEFECT_HALF_PIXEL_OFFSET,
    PN_DEFECT_STRATUM_OFF_BY_ONE,
    PN_DEFECT_VARIANCE_X2,
    PN_DEFECT_VARIANCE_HALF,
    PN_DEFECT_COUNT
} pn_defect;

#ifdef PN_TEST_DEFECTS

/* The active defect of this process (PN_DEFECT_NONE unless pn_defect_set was called). Set once,
 * before any render starts; read by every thread. */
extern pn_defect pn_defect_active;
#define PN_DEFECT(X) (pn_defect_active == PN_DEFECT_##X)
#define PN_DEFECT_GENERAL() pn_defect_needs_general_path()

/* Name -> defect; -1 when unknown. */
int pn_defect_parse(const char *name, pn_defect *out);
void pn_defect_set(pn_defect d);
const char *pn_defect_name(pn_defect d);
const char *pn_defect_what(pn_defect d);   /* one line: what is wrong */
const char *pn_defect_models(pn_defect d); /* the real-world bug it models */
const char *pn_defect_where(pn_defect d);  /* source file and function where it is planted */
const char *pn_defect_estimators(pn_defect d); /* comma list of the estimators it can bias */
const char *pn_defect_scenes(pn_defect d);     /* comma list of the canonical scenes expected to expose it */

/* Whether the active defect lives in a scalar kernel that the fast paths would skip. */
bool pn_defect_needs_general_path(void);
/* Whether it changes shadow-ray visibility (then pn_defect_segment_blocked decides). */
bool pn_defect_in_visibility(void);
/* The planted visibility test of segment x -> y (world.h's rules otherwise: primitives `self`
 * and `target` excluded, planes through an end point never block). */
bool pn_defect_segment_blocked(const pn_world *w, pn_vec3 x, int32_t self, pn_vec3 y, int32_t target);
/* The solid angle of triangle (x; a, b, c) computed in single precision from the world
 * coordinates (the far-light precision defect). */
double pn_defect_float_triangle_solid_angle(pn_vec3 x, pn_vec3 a, pn_vec3 b, pn_vec3 c);

#else

#define PN_DEFECT(X) 0
#define PN_DEFECT_GENERAL() 0

#endif
#endif
