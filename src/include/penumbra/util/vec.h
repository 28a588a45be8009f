/* vec.h - 3D vectors in double precision, all inline.
 *
 * Geometry runs in double throughout: the renderer is a reference validator, so a shadow edge
 * must land where the analytic reference puts it, not within float rounding of it. */
#ifndef PN_VEC_H
#define PN_VEC_H

#include <math.h>

typedef struct pn_vec3 { double x, y, z; } pn_vec3;

static inline pn_vec3 pn_v3(double x, double y, double z) { pn_vec3 r = {x, y, z}; return r; }
static inline pn_vec3 pn_add(pn_vec3 a, pn_vec3 b) { return pn_v3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline pn_vec3 pn_sub(pn_vec3 a, pn_vec3 b) { return pn_v3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline pn_vec3 pn_scale(pn_vec3 a, double s) { return pn_v3(a.x * s, a.y * s, a.z * s); }
static inline pn_vec3 pn_neg(pn_vec3 a) { return pn_v3(-a.x, -a.y, -a.z); }
static inline double pn_dot(pn_vec3 a, pn_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline pn_vec3 pn_cross(pn_vec3 a, pn_vec3 b) {
    return pn_v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline double pn_length2(pn_vec3 a) { return pn_dot(a, a); }
static inline double pn_length(pn_vec3 a) { return sqrt(pn_dot(a, a)); }
static inline pn_vec3 pn_normalize(pn_vec3 a) { return pn_scale(a, 1.0 / pn_length(a)); }
/* a + s*b */
static inline pn_vec3 pn_madd(pn_vec3 a, pn_vec3 b, double s) {
    return pn_v3(a.x + b.x * s, a.y + b.y * s, a.z + b.z * s);
}
static inline double pn_v3_get(pn_vec3 a, int axis) { return axis == 0 ? a.x : axis == 1 ? a.y : a.z; }
static inline pn_vec3 pn_vmin(pn_vec3 a, pn_vec3 b) {
    return pn_v3(fmin(a.x, b.x), fmin(a.y, b.y), fmin(a.z, b.z));
}
static inline pn_vec3 pn_vmax(pn_vec3 a, pn_vec3 b) {
    return pn_v3(fmax(a.x, b.x), fmax(a.y, b.y), fmax(a.z, b.z));
}

/* An orthonormal basis (t, b, n) around unit n (Duff et al. 2017, "Building an orthonormal
 * basis, revisited": branchless and continuous except at n.z = -1 handled by the sign). */
static inline void pn_basis(pn_vec3 n, pn_vec3 *t, pn_vec3 *b) {
    double sign = copysign(1.0, n.z);
    double a = -1.0 / (sign + n.z);
    double c = n.x * n.y * a;
    *t = pn_v3(1.0 + sign * n.x * n.x * a, sign * c, -sign * n.x);
    *b = pn_v3(c, sign + n.y * n.y * a, -n.y);
}

#define PN_PI 3.14159265358979323846
#define PN_INV_PI 0.31830988618379067154

#endif
