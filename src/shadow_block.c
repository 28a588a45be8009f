#include "shadow_block.h"

#include <assert.h>
#include <math.h>

#include "intersect.h"
#include "simd.h"

/* One planar occluder against the block, for one kind (0 parallelogram, 1 triangle, 2 disk) as a
 * compile-time constant, so each instance is a straight loop that the compiler vectorises. */
static inline __attribute__((always_inline)) void planar_block_kind(const pn_prim *p, int32_t idx, pn_vec3 x,
                                                                    const pn_segment_block *restrict b,
                                                                    unsigned char *restrict blocked, const int kind) {
    double num = pn_dot(p->n, pn_sub(p->p, x)); /* n.(p - x): the same for every segment */
    if (fabs(num) <= p->eps) return;            /* x lies in its plane: it blocks nothing */
    const double nx = p->n.x, ny = p->n.y, nz = p->n.z, eps = p->eps;
    const double ox = x.x - p->p.x, oy = x.y - p->p.y, oz = x.z - p->p.z;
    const double ax = p->ua.x, ay = p->ua.y, az = p->ua.z, bx = p->va.x, by = p->va.y, bz = p->va.z;
    const double r2 = p->r * p->r;
    const int n = b->n; /* a local: blocked (a char pointer) could otherwise alias b->n */
    for (int j = 0; j < n; ++j) {
        double dx = b->yx[j] - x.x, dy = b->yy[j] - x.y, dz = b->yz[j] - x.z;
        double denom = nx * dx + ny * dy + nz * dz;
        double t = num / denom;
        double qx = ox + t * dx, qy = oy + t * dy, qz = oz + t * dz;
        double u = qx * ax + qy * ay + qz * az, v = qx * bx + qy * by + qz * bz;
        int inside;
        if (kind == 0) inside = (u >= 0.0) & (u <= 1.0) & (v >= 0.0) & (v <= 1.0);
        else if (kind == 1) inside = (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0);
        else inside = qx * qx + qy * qy + qz * qz <= r2;
        int hit = (t > 0.0) & (t < 1.0) & (fabs(num - denom) > eps) & inside & (b->target[j] != idx);
        blocked[j] |= (unsigned char)hit;
    }
}

static inline __attribute__((always_inline)) void planar_block(const pn_prim *p, int32_t idx, pn_vec3 x, const pn_segment_block *b, unsigned char *blocked) {
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM: planar_block_kind(p, idx, x, b, blocked, 0); break;
    case PN_PRIM_TRIANGLE: planar_block_kind(p, idx, x, b, blocked, 1); break;
    default: planar_block_kind(p, idx, x, b, blocked, 2); break;
    }
}

PN_VECTOR_CLONES void pn_occluded_block(const pn_world *w, pn_vec3 x, int32_t self, const pn_segment_block *b,
                                        unsigned char *blocked) {
    if (pn_world_visibility(w) != PN_VIS_BRUTE_FORCE) {
        pn_world_occluded_segments(w, x, self, b->n, b->yx, b->yy, b->yz, b->target, b->g, blocked);
        return;
    }
    for (int j = 0; j < b->n; ++j) blocked[j] = 0;
    const pn_prim *prims = pn_world_prims(w);
    size_t np = pn_world_prim_count(w);
    for (size_t i = 0; i < np; ++i) {
        if ((int32_t)i == self || (int32_t)i == b->common_target) continue;
        const pn_prim *p = &prims[i];
        if (p->type != PN_PRIM_SPHERE) {
            planar_block(p, (int32_t)i, x, b, blocked);
            continue;
        }
        for (int j = 0; j < b->n; ++j) {
            if (blocked[j] || b->g[j] == 0.0 || b->target[j] == (int32_t)i) continue;
            pn_vec3 d = pn_sub(pn_v3(b->yx[j], b->yy[j], b->yz[j]), x);
            blocked[j] = pn_intersect_sphere(p, x, d, 0.0, 1.0) < 1.0;
        }
    }
    /* The planar loops test every segment (a branch on g would stop vectorisation); the
     * contract (world.h) is that segments with g == 0 are reported unblocked. */
    for (int j = 0; j < b->n; ++j) blocked[j] &= (unsigned char)(b->g[j] != 0.0);
}

/* One planar occluder against a fan. With D = n.d(s,t) (d = y - x) and num = n.(p - x), the
 * crossing is at t_seg = num / D and the occluder coordinates are u = U / D, v = V / D, where
 * U = (x - p).ua D + num d.ua (likewise V; for a disk the vector Q = (x - p) D + num d): all
 * linear in (s, t). Multiplying by sign(num) makes the denominator positive wherever
 * 0 < t_seg, so the tests of planar_block_kind become, division-free:
 *   0 < t_seg < 1 and |num - D| > eps   <=>   D' > |num| + eps
 *   0 <= u <= 1                         <=>   0 <= U' <= D'   (and so on per kind). */

/* max of two finite values, inline: libm's fmax (NaN rules) is an out-of-line call here, 2% of
 * a soft-shadow render; every operand below is finite, where the two agree. */
static inline double max2(double a, double b) { return a > b ? a : b; }

/* True when f0 + s f1 + t f2 < 0 over the fan's box of (s, t) (a linear function's largest value
 * is at a corner), by a margin far above the rounding of its per-sample evaluation: a test that
 * needs f >= 0 then fails for every segment, and skipping the loop changes no decision. */
static inline bool box_negative(const pn_fan *b, double f0, double f1, double f2) {
    double hi = f0 + max2(f1 * b->s0, f1 * b->s1) + max2(f2 * b->t0, f2 * b->t1);
    /* The margin -1e-9 mag is <= 0: a hi that is not negative (or NaN) fails without it, the
     * common case in a shadow's penumbra and umbra, where every cull test fails. */
    if (!(hi < 0.0)) return false;
    double mag = fabs(f0) + fabs(f1) * max2(fabs(b->s0), fabs(b->s1)) + fabs(f2) * max2(fabs(b->t0), fabs(b->t1));
    return hi < -1e-9 * mag;
}

static inline __attribute__((always_inline)) void fan_planar_kind(const pn_prim *p, pn_vec3 x, const pn_fan *f, int n,
                                                                  const double *restrict s, const double *restrict t,
                                                                  double *restrict g, const int kind) {
    double num = pn_dot(p->n, pn_sub(p->p, x));
    if (fabs(num) <= p->eps) return; /* x lies in its plane: it blocks nothing */
    const double sg = num > 0.0 ? 1.0 : -1.0, anum = fabs(num), dmin = anum + p->eps;
    const pn_vec3 d0 = pn_sub(f->o, x), oq = pn_sub(x, p->p);
    /* D' = sg n.d and, for the kinds, U' = (oq.ua) D' + |num| d.ua, V' likewise, Q' = oq D' + |num| d. */
    const double D0 = sg * pn_dot(p->n, d0), D1 = sg * pn_dot(p->n, f->e1), D2 = sg * pn_dot(p->n, f->e2);
    /* Culling: most occluders miss the whole fan of a shading point (it does not cross their
     * plane, or passes beside one of their edges), which one linear condition shows over the
     * box; the disk by |Q'_i| <= r D', necessary for its |Q'| <= r D'. Each test is made as soon
     * as its coefficients are known (the fan's plane first, then U', then V'), so a culled
     * occluder costs only what its failing test needs; the decisions are those of all tests. */
    if (box_negative(f, D0 - dmin, D1, D2)) return;
    double c[3][3]; /* U', V' or Q'x, Q'y, Q'z: constant, s and t coefficients */
    if (kind < 2) {
        const pn_vec3 *dir[2] = {&p->ua, &p->va};
        for (int k = 0; k < 2; ++k) {
            double o = pn_dot(oq, *dir[k]);
            c[k][0] = o * D0 + anum * pn_dot(d0, *dir[k]);
            c[k][1] = o * D1 + anum * pn_dot(f->e1, *dir[k]);
            c[k][2] = o * D2 + anum * pn_dot(f->e2, *dir[k]);
            if (box_negative(f, c[k][0], c[k][1], c[k][2])) return;
            if (kind == 0 && box_negative(f, D0 - c[k][0], D1 - c[k][1], D2 - c[k][2])) return;
        }
    } else {
        const double oc[3] = {oq.x, oq.y, oq.z}, dc[3] = {d0.x, d0.y, d0.z};
        const double ac[3] = {f->e1.x, f->e1.y, f->e1.z}, bc[3] = {f->e2.x, f->e2.y, f->e2.z};
        for (int k = 0; k < 3; ++k) {
            c[k][0] = oc[k] * D0 + anum * dc[k];
            c[k][1] = oc[k] * D1 + anum * ac[k];
            c[k][2] = oc[k] * D2 + anum * bc[k];
        }
    }
    const double u0 = c[0][0], u1 = c[0][1], u2 = c[0][2], v0 = c[1][0], v1 = c[1][1], v2 = c[1][2];
    const double w0 = c[2][0], w1 = c[2][1], w2 = c[2][2], r2 = p->r * p->r;
    if (kind == 1 && box_negative(f, D0 - u0 - v0, D1 - u1 - v1, D2 - u2 - v2)) return;
    if (kind == 2) {
        const double r = p->r;
        for (int k = 0; k < 3; ++k)
            if (box_negative(f, r * D0 - c[k][0], r * D1 - c[k][1], r * D2 - c[k][2]) ||
                box_negative(f, r * D0 + c[k][0], r * D1 + c[k][1], r * D2 + c[k][2]))
                return;
    }
    /* The linear forms as fused multiply-adds (simd.h: the same bits in every version, and
     * each form rounded twice instead of four times, well inside box_negative's margin). */
    for (int j = 0; j < n; ++j) {
        double D = pn_fma(t[j], D2, pn_fma(s[j], D1, D0));
        double U = pn_fma(t[j], u2, pn_fma(s[j], u1, u0)), V = pn_fma(t[j], v2, pn_fma(s[j], v1, v0));
        int inside;
        if (kind == 0) inside = (U >= 0.0) & (U <= D) & (V >= 0.0) & (V <= D);
        else if (kind == 1) inside = (U >= 0.0) & (V >= 0.0) & (U + V <= D);
        else {
            double W = pn_fma(t[j], w2, pn_fma(s[j], w1, w0));
            inside = U * U + V * V + W * W <= r2 * (D * D);
        }
        g[j] = (D > dmin) & inside ? 0.0 : g[j];
    }
}

static inline pn_vec3 fan_point(const pn_fan *f, double s, double t) {
    return pn_v3(f->o.x + s * f->e1.x + t * f->e2.x, f->o.y + s * f->e1.y + t * f->e2.y,
                 f->o.z + s * f->e1.z + t * f->e2.z);
}

PN_VECTOR_CLONES void pn_occlude_fan(const pn_world *w, pn_vec3 x, int32_t self, const pn_fan *fan, int n,
                                     const double *s, const double *t, double *g) {
    if (pn_world_visibility(w) != PN_VIS_BRUTE_FORCE) {
        /* The back-ends take end points: the same points the light sampler makes. */
        double yx[PN_BLOCK], yy[PN_BLOCK], yz[PN_BLOCK];
        int32_t target[PN_BLOCK];
        unsigned char blocked[PN_BLOCK];
        for (int j = 0; j < n; ++j) {
            pn_vec3 y = fan_point(fan, s[j], t[j]);
            yx[j] = y.x, yy[j] = y.y, yz[j] = y.z;
            target[j] = fan->target;
        }
        pn_world_occluded_segments(w, x, self, n, yx, yy, yz, target, g, blocked);
        for (int j = 0; j < n; ++j) g[j] = blocked[j] ? 0.0 : g[j];
        return;
    }
#ifndef NDEBUG
    for (int j = 0; j < n; ++j) assert(s[j] >= fan->s0 && s[j] <= fan->s1 && t[j] >= fan->t0 && t[j] <= fan->t1);
#endif
    const pn_prim *prims = pn_world_prims(w);
    size_t np = pn_world_prim_count(w);
    for (size_t i = 0; i < np; ++i) {
        if ((int32_t)i == self || (int32_t)i == fan->target) continue;
        const pn_prim *p = &prims[i];
        switch (p->type) {
        case PN_PRIM_PARALLELOGRAM: fan_planar_kind(p, x, fan, n, s, t, g, 0); break;
        case PN_PRIM_TRIANGLE: fan_planar_kind(p, x, fan, n, s, t, g, 1); break;
        case PN_PRIM_DISK: fan_planar_kind(p, x, fan, n, s, t, g, 2); break;
        case PN_PRIM_SPHERE:
            for (int j = 0; j < n; ++j) {
                if (g[j] == 0.0) continue;
                pn_vec3 y = fan_point(fan, s[j], t[j]);
                if (pn_intersect_sphere(p, x, pn_sub(y, x), 0.0, 1.0) < 1.0) g[j] = 0.0;
            }
            break;
        }
    }
}
