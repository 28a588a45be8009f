/* shadow_block.c - vectorised visibility of a block of shadow segments from one shading point (see
 * shadow_block.h). */
#include "geometry/shadow_block.h"

#include "penumbra/testing/defect.h"

#include <assert.h>
#include <math.h>

#include "geometry/intersect.h"
#include "penumbra/util/simd.h"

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
#ifdef PN_TEST_DEFECTS
    if (pn_defect_in_visibility()) {
        for (int j = 0; j < b->n; ++j)
            blocked[j] = b->g[j] != 0.0 &&
                         pn_defect_segment_blocked(w, x, self, pn_v3(b->yx[j], b->yy[j], b->yz[j]), b->target[j]);
        return;
    }
#endif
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
 * needs f >= 0 then fails for every segment, and skipping the loop changes no decision. The
 * margin -1e-9 mag is <= 0, so hi < 0 is implied; both are computed (no branch: the forms are
 * made for many points in one vectorised loop). */
static inline int box_negative(const pn_fan *b, double f0, double f1, double f2) {
    double hi = f0 + max2(f1 * b->s0, f1 * b->s1) + max2(f2 * b->t0, f2 * b->t1);
    double mag = fabs(f0) + fabs(f1) * max2(fabs(b->s0), fabs(b->s1)) + fabs(f2) * max2(fabs(b->t0), fabs(b->t1));
    return (hi < 0.0) & (hi < -1e-9 * mag);
}

/* The forms of one kind (0 parallelogram, 1 triangle, 2 disk) as a compile-time constant, every
 * test computed for every point: a straight loop over the points. Culling: most occluders miss
 * the whole fan of a shading point (it does not cross their plane, or passes beside one of
 * their edges), which one linear condition shows over the box; the disk by |Q'_i| <= r D',
 * necessary for its |Q'| <= r D'. */
static inline __attribute__((always_inline)) void forms_kind(const pn_prim *p, const pn_fan *f, int m,
                                                            const double *restrict px, const double *restrict py,
                                                            const double *restrict pz, pn_fan_forms *restrict o,
                                                            const int kind) {
    /* Everything the loop reads of p and f, as locals: the compiler then keeps them in
     * registers and vectorises the loop over the points at full width. */
    const pn_vec3 pn = p->n, pp = p->p, ua = p->ua, va = p->va, fo = f->o, e1 = f->e1, e2 = f->e2;
    const double eps = p->eps, r = p->r;
    const pn_fan box = *f;
    for (int i = 0; i < m; ++i) {
        const pn_vec3 x = pn_v3(px[i], py[i], pz[i]);
        double num = pn_dot(pn, pn_sub(pp, x));
        int64_t keep = fabs(num) > eps; /* x in its plane: it blocks nothing */
        const double sg = num > 0.0 ? 1.0 : -1.0, anum = fabs(num), dmin = anum + eps;
        const pn_vec3 d0 = pn_sub(fo, x), oq = pn_sub(x, pp);
        /* D' = sg n.d and, for the kinds, U' = (oq.ua) D' + |num| d.ua, V' likewise, Q' = oq D' + |num| d. */
        const double D0 = sg * pn_dot(pn, d0), D1 = sg * pn_dot(pn, e1), D2 = sg * pn_dot(pn, e2);
        keep &= !box_negative(&box, D0 - dmin, D1, D2);
        double u0, u1, u2, v0, v1, v2, w0 = 0.0, w1 = 0.0, w2 = 0.0; /* U', V' or Q': constant, s, t */
        if (kind < 2) {
            double ou = pn_dot(oq, ua), ov = pn_dot(oq, va);
            u0 = ou * D0 + anum * pn_dot(d0, ua), u1 = ou * D1 + anum * pn_dot(e1, ua), u2 = ou * D2 + anum * pn_dot(e2, ua);
            keep &= !box_negative(&box, u0, u1, u2);
            if (kind == 0) keep &= !box_negative(&box, D0 - u0, D1 - u1, D2 - u2);
            v0 = ov * D0 + anum * pn_dot(d0, va), v1 = ov * D1 + anum * pn_dot(e1, va), v2 = ov * D2 + anum * pn_dot(e2, va);
            keep &= !box_negative(&box, v0, v1, v2);
            if (kind == 0) keep &= !box_negative(&box, D0 - v0, D1 - v1, D2 - v2);
            if (kind == 1) keep &= !box_negative(&box, D0 - u0 - v0, D1 - u1 - v1, D2 - u2 - v2);
        } else {
            u0 = oq.x * D0 + anum * d0.x, u1 = oq.x * D1 + anum * e1.x, u2 = oq.x * D2 + anum * e2.x;
            v0 = oq.y * D0 + anum * d0.y, v1 = oq.y * D1 + anum * e1.y, v2 = oq.y * D2 + anum * e2.y;
            w0 = oq.z * D0 + anum * d0.z, w1 = oq.z * D1 + anum * e1.z, w2 = oq.z * D2 + anum * e2.z;
            keep &= !box_negative(&box, r * D0 - u0, r * D1 - u1, r * D2 - u2);
            keep &= !box_negative(&box, r * D0 + u0, r * D1 + u1, r * D2 + u2);
            keep &= !box_negative(&box, r * D0 - v0, r * D1 - v1, r * D2 - v2);
            keep &= !box_negative(&box, r * D0 + v0, r * D1 + v1, r * D2 + v2);
            keep &= !box_negative(&box, r * D0 - w0, r * D1 - w1, r * D2 - w2);
            keep &= !box_negative(&box, r * D0 + w0, r * D1 + w1, r * D2 + w2);
        }
        o->keep[i] = keep;
        o->dmin[i] = dmin, o->D[0][i] = D0, o->D[1][i] = D1, o->D[2][i] = D2;
        o->U[0][i] = u0, o->U[1][i] = u1, o->U[2][i] = u2, o->V[0][i] = v0, o->V[1][i] = v1, o->V[2][i] = v2;
        o->W[0][i] = w0, o->W[1][i] = w1, o->W[2][i] = w2;
    }
}

PN_VECTOR_CLONES void pn_fan_occluder_forms(const pn_prim *p, const pn_fan *f, int m, const double *px,
                                            const double *py, const double *pz, pn_fan_forms *o) {
    assert(m <= PN_FAN_POINTS && p->type != PN_PRIM_SPHERE);
    o->r2 = p->r * p->r;
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM: o->kind = 0, forms_kind(p, f, m, px, py, pz, o, 0); break;
    case PN_PRIM_TRIANGLE: o->kind = 1, forms_kind(p, f, m, px, py, pz, o, 1); break;
    default: o->kind = 2, forms_kind(p, f, m, px, py, pz, o, 2); break;
    }
}

void pn_fan_forms_get(const pn_fan_forms *fo, int i, pn_fan_occluder *o) {
    o->kind = fo->kind, o->r2 = fo->r2, o->dmin = fo->dmin[i];
    for (int k = 0; k < 3; ++k) o->D[k] = fo->D[k][i], o->U[k] = fo->U[k][i], o->V[k] = fo->V[k][i], o->W[k] = fo->W[k][i];
}

static inline pn_vec3 fan_point(const pn_fan *f, double s, double t) {
    return pn_v3(f->o.x + s * f->e1.x + t * f->e2.x, f->o.y + s * f->e1.y + t * f->e2.y,
                 f->o.z + s * f->e1.z + t * f->e2.z);
}

PN_VECTOR_CLONES void pn_occlude_fan(const pn_world *w, pn_vec3 x, int32_t self, const pn_fan *fan, int n,
                                     const double *s, const double *t, double *g) {
#ifdef PN_TEST_DEFECTS
    if (pn_defect_in_visibility()) {
        for (int j = 0; j < n; ++j)
            if (g[j] != 0.0 && pn_defect_segment_blocked(w, x, self, fan_point(fan, s[j], t[j]), fan->target)) g[j] = 0.0;
        return;
    }
#endif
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
        if (p->type != PN_PRIM_SPHERE) {
            pn_fan_forms fo;
            pn_fan_occluder o;
            pn_fan_occluder_forms(p, fan, 1, &x.x, &x.y, &x.z, &fo);
            if (!fo.keep[0]) continue;
            pn_fan_forms_get(&fo, 0, &o);
            pn_fan_occluder_apply(&o, n, s, t, g);
            continue;
        }
        for (int j = 0; j < n; ++j) {
            if (g[j] == 0.0) continue;
            pn_vec3 y = fan_point(fan, s[j], t[j]);
            if (pn_intersect_sphere(p, x, pn_sub(y, x), 0.0, 1.0) < 1.0) g[j] = 0.0;
        }
    }
}
