/* visibility_embree.c - shadow-segment queries through Embree 3 (see visibility_embree.h); built only
 * when CMake finds Embree 3, else visibility_embree_stub.c stands in. */
#include "geometry/visibility_embree.h"

#include <embree3/rtcore.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <xmmintrin.h>

#include "geometry/intersect.h"
#include "penumbra/util/simd.h"

#define MASKED_MAX 31         /* geometries with a mask bit of their own; bit 31 is everyone else's */
#define SHARED_BIT (1u << 31)
#define FTZ_DAZ 0x8040u       /* MXCSR flush-to-zero (bit 15) and denormals-are-zero (bit 6) */
#define PACKET 16
#define CHUNK 64              /* rays set up per MXCSR switch */
/* Certain hits (certain_hit): Embree's float error in a hit's distance to an edge and in t |D| is
 * bounded by e = 2^-24 (ERR_ABS |org| + ERR_K (|D| + lmax)) / cos (times tri_fast's factors for
 * the edge distances, T_FACTOR for t). Forward error analysis of its Moeller-Trumbore test: the
 * operations (C = v0 - O, R = C x D, U = R.e2, den = Ng.D, T = Ng.C, ~6 roundings each, rcp with
 * a Newton step) err relative to |C| <= (1 + 2 delta) |D| + lmax (the hit is on the triangle, at
 * t <= tfar) and to the edges, ~50 x 2^-24 (|D| + lmax) / cos; rounding the ray to float moves
 * it by <= sqrt(3) 2^-24 (|O| + |D|), the crossing by that / cos; rounding the vertices is in
 * tri_fast itself (it reads the float vertices). lmax: the longest edge of any triangle.
 * Measured: test_embree_certain_hits passes with both constants divided by 128, fails at 0. */
#define ERR_ABS 4.0
#define ERR_K 128.0
#define T_FACTOR 4.0
#define FAST_COS_MIN2 (1.0 / 64.0) /* squared: below cos 1/8 the float hit point is too unsure */

/* Per triangle of a triangle geometry (primID order): a float hit whose barycentric l_j of the
 * fattened float triangle is >= alpha + beta_j e for j = 0, 1, 2 (e = certain_hit's float error
 * bound, a distance) lies inside our double triangle, so the double test would say blocked
 * (tri_fast_of). alpha = INFINITY: never certain. */
typedef struct tri_fast {
    uint16_t alpha, beta[3]; /* bfloat16 (a float's top 16 bits), rounded up: 8 bytes, cache-friendly */
} tri_fast;

/* bfloat16 >= x (x >= 0 finite, or +inf) and its value. */
static uint16_t bf16_up(float x) {
    uint32_t b;
    memcpy(&b, &x, sizeof b);
    return (uint16_t)((b >> 16) + ((b & 0xffffu) != 0 && x != INFINITY));
}
static inline float bf16_value(uint16_t h) {
    uint32_t b = (uint32_t)h << 16;
    float x;
    memcpy(&x, &b, sizeof x);
    return x;
}

/* tri_fast packed into 16 bits: four 4-bit levels into per-geometry tables of rounded-up values
 * (alpha, beta_0, beta_1, beta_2 from the low nibble up; alpha level ESCAPE: read tri_fast).
 * Why: the filter read an 8-byte record per candidate from an 800 KB array (100k triangles), a
 * cache miss that was 40 % of the filter's time in perf; 2 bytes a triangle stay in L2. A level's
 * value is >= the triangle's own threshold, so the test stays sufficient, only a little looser. */
#define LEVELS 16
#define ESCAPE (LEVELS - 1)
/* One Embree geometry: its primIDs map to our primitive indices through ids. */
typedef struct geom_desc {
    const pn_embree *e;
    const int32_t *ids;
    const tri_fast *fast; /* triangle geometry only, else NULL */
    const uint16_t *code; /* parallel to fast */
    size_t count;         /* primitives */
    float alpha_tab[LEVELS - 1], beta_tab[LEVELS];
} geom_desc;

struct pn_embree {
    RTCDevice dev;
    RTCScene scene;  /* the primitives that share mask bit 31 (every mesh triangle among them) */
    RTCScene small;  /* those with a mask bit of their own, or NULL when there are none */
    unsigned small_bits; /* the union of small's mask bits */
    const pn_prim *prims;
    double margin;
    double lmax;     /* longest edge of a fattened float triangle */
    bool masks;      /* this Embree honours ray masks */
    unsigned *bit;   /* per primitive: its mask bit, or 0 when it shares a geometry */
    int32_t *ids;    /* primitive indices, grouped by geometry */
    tri_fast *fast;  /* parallel to ids (used for triangle geometries) */
    uint16_t *code;  /* parallel to ids: fast packed (geom_desc) */
    geom_desc desc[MASKED_MAX + 3];
    int ndesc;
};

/* An uncertain candidate is first accepted tentatively: the ray stops there (as it would when the
 * double test passes, the usual case), the candidate's record is prefetched, and the double test
 * runs after the Embree calls, when the record has arrived; it was one cache miss per test, ~85 %
 * of the test's time in perf. A ray whose tentative candidate fails is traced again with the
 * tests done at once (`immediate`). The decision is the same: the first pass accepts exactly the
 * candidates the exact filter would test, and each accept is confirmed or the ray redone. */
typedef struct tentative {
    int base;                /* segment index of the chunk's first ray */
    int n;                   /* entries: (ray of the chunk, candidate), CHUNK at most */
    int ray[CHUNK];
    int32_t prim[CHUNK];
} tentative;

/* Per-query data beside Embree's context (Embree hands the context pointer to every callback). */
typedef struct query_ctx {
    struct RTCIntersectContext rtc; /* first: callbacks cast the context back */
    const pn_prim *prims;
    pn_vec3 org;
    int32_t self;
    bool check_ends; /* some end of a segment is not excluded by its mask bit */
    const double *yx, *yy, *yz;
    const int32_t *target;
    double margin;
    double err_abs, err_rel; /* certain_hit: e = (err_abs + err_rel |D|) / cos */
    unsigned caller_csr, embree_csr;
    bool immediate;  /* no tentative accepts: double tests at once */
    tentative *tent;
} query_ctx;

bool pn_embree_available(void) { return true; }

/* The exact decision, in double, for segment j against primitive `prim`. */
static bool blocks(const query_ctx *q, int32_t prim, unsigned j) {
    if (prim == q->self || prim == q->target[j]) return false;
    pn_vec3 d = pn_sub(pn_v3(q->yx[j], q->yy[j], q->yz[j]), q->org);
    return pn_intersect_prim(&q->prims[prim], q->org, d, 0.0, 1.0) < 1.0;
}

/* Field k of lane i of a ray packet of width N (rtcore_ray.h's RTCRayN layout: org xyz, tnear,
 * dir xyz, time, tfar, mask, id, flags; the RTCRayN_* accessors are C++ only). */
static inline float *ray_f(struct RTCRayN *r, unsigned N, int k, unsigned i) { return (float *)r + k * N + i; }
static inline unsigned ray_id(struct RTCRayN *r, unsigned N, unsigned i) { return ((unsigned *)r)[10 * N + i]; }
static inline unsigned hit_prim(struct RTCHitN *h, unsigned N, unsigned i) { return ((unsigned *)h)[5 * N + i]; }
/* Field k of lane i of a hit packet: Ng xyz (unnormalised), u, v. */
static inline float hit_f(struct RTCHitN *h, unsigned N, int k, unsigned i) { return ((float *)h)[k * N + i]; }

/* True when Embree's float hit of lane i on triangle f is certain to pass the double test (not
 * near an edge of our triangle, nor near either end of the segment, nor grazing), so it needs
 * neither the double re-test nor our 192-byte primitive record. Float ray: O = org - delta d,
 * D = d (rounded), delta |d| in [margin, sqrt(3) margin] (fill_packet); hit at t (the filter
 * sees the hit distance in tfar) with barycentrics (w, u, v).
 * With cos = |Ng.D| / |Ng||D| >= 1/8, e = (err_abs + err_rel |D|) / cos bounds (ERR_K) the
 * float error of the hit's distances to the edges (times tri_fast's factors) and of t |D| (times
 * T_FACTOR), against the exact crossing of our segment with our triangle's plane; so:
 *   - l_j >= alpha + beta_j e: the crossing is inside our triangle by > 0 (tri_fast);
 *   - t |D| >= T e + 4 margin and (1 - t) |D| >= T e + margin: the crossing parameter s of the
 *     segment satisfies s |d| >= margin and (1 - s) |d| >= margin, so s is in (0, 1) and the
 *     segment ends are >= margin cos >> eps from the plane (intersect.h's end rule).
 * Conservative under FTZ/DAZ: a flushed value only fails a test. Inputs are floats: the
 * products below are exact in double, the sums within 2^-52 (the 1 + 2^-30 factor covers it). */
static bool certain_hit(const query_ctx *q, float alpha, float beta0, float beta1, float beta2, struct RTCRayN *r,
                        struct RTCHitN *h, unsigned N, unsigned i) {
    if (!(alpha < 1.0f)) return false;
    double nx = hit_f(h, N, 0, i), ny = hit_f(h, N, 1, i), nz = hit_f(h, N, 2, i);
    double dx = *ray_f(r, N, 4, i), dy = *ray_f(r, N, 5, i), dz = *ray_f(r, N, 6, i);
    double nd = nx * dx + ny * dy + nz * dz, nn = nx * nx + ny * ny + nz * nz, dd = dx * dx + dy * dy + dz * dz;
    if (!(nd * nd >= FAST_COS_MIN2 * nn * dd)) return false;
    double len = sqrt(dd);
    double e = (q->err_abs + q->err_rel * len) * sqrt(nn * dd) / fabs(nd) * (1.0 + 0x1p-30);
    double u = hit_f(h, N, 3, i), v = hit_f(h, N, 4, i);
    if (!(1.0 - u - v >= alpha + (double)beta0 * e && u >= alpha + (double)beta1 * e && v >= alpha + (double)beta2 * e))
        return false;
    double t = *ray_f(r, N, 8, i), et = T_FACTOR * e;
    return t * len >= et + 4.0 * q->margin && (1.0 - t) * len >= et + q->margin;
}

/* Occlusion filter of triangle and quad geometry: a float candidate counts only when it is a
 * certain hit or the double test agrees. The caller's MXCSR is restored only for double tests.
 * The segment's ends are excluded here unless the ray masks exclude them (check_ends false): then
 * a certain hit needs no look-up of our primitive index either. */
static void occlusion_filter(const struct RTCFilterFunctionNArguments *a) {
    const geom_desc *gd = a->geometryUserPtr;
    const query_ctx *q = (const query_ctx *)a->context;
    bool caller_csr = false;
    for (unsigned i = 0; i < a->N; ++i) {
        if (!a->valid[i]) continue;
        unsigned id = hit_prim(a->hit, a->N, i), j = ray_id(a->ray, a->N, i);
        int32_t prim = -1;
        if (q->check_ends) {
            prim = gd->ids[id];
            if (prim == q->self || prim == q->target[j]) {
                a->valid[i] = 0;
                continue;
            }
        }
        if (gd->fast) {
            unsigned c = gd->code[id];
            float al, b0, b1, b2;
            if ((c & 15) != ESCAPE) {
                al = gd->alpha_tab[c & 15], b0 = gd->beta_tab[c >> 4 & 15], b1 = gd->beta_tab[c >> 8 & 15];
                b2 = gd->beta_tab[c >> 12];
            } else {
                const tri_fast *f = &gd->fast[id];
                al = bf16_value(f->alpha), b0 = bf16_value(f->beta[0]), b1 = bf16_value(f->beta[1]), b2 = bf16_value(f->beta[2]);
            }
            if (certain_hit(q, al, b0, b1, b2, a->ray, a->hit, a->N, i)) continue;
        }
        if (prim < 0) prim = gd->ids[id];
        if (!q->immediate && q->tent->n < CHUNK) {
            q->tent->ray[q->tent->n] = (int)j - q->tent->base;
            q->tent->prim[q->tent->n++] = prim;
            __builtin_prefetch(&q->prims[prim]);
            __builtin_prefetch((const char *)&q->prims[prim] + 64);
            continue;
        }
        if (!caller_csr) _mm_setcsr(q->caller_csr), caller_csr = true;
        if (!blocks(q, prim, j)) a->valid[i] = 0;
    }
    if (caller_csr) _mm_setcsr(q->embree_csr);
}

/* Disks and spheres: Embree traverses their boxes, the test is ours. */
static void user_occluded(const struct RTCOccludedFunctionNArguments *a) {
    const geom_desc *gd = a->geometryUserPtr;
    const query_ctx *q = (const query_ctx *)a->context;
    int32_t prim = gd->ids[a->primID];
    _mm_setcsr(q->caller_csr);
    for (unsigned i = 0; i < a->N; ++i)
        if (a->valid[i] && blocks(q, prim, ray_id(a->ray, a->N, i))) *ray_f(a->ray, a->N, 8, i) = -INFINITY;
    _mm_setcsr(q->embree_csr);
}

/* Never called (this scene serves occlusion queries only); Embree wants one set. */
static void user_intersect(const struct RTCIntersectFunctionNArguments *a) { (void)a; }

static float round_down(double x) {
    float f = (float)x;
    return (double)f > x ? nextafterf(f, -INFINITY) : f;
}
static float round_up(double x) {
    float f = (float)x;
    return (double)f < x ? nextafterf(f, INFINITY) : f;
}

static void user_bounds(const struct RTCBoundsFunctionArguments *a) {
    const geom_desc *gd = a->geometryUserPtr;
    double m = gd->e->margin;
    pn_vec3 lo, hi;
    pn_prim_bounds(&gd->e->prims[gd->ids[a->primID]], &lo, &hi);
    a->bounds_o->lower_x = round_down(lo.x - m), a->bounds_o->upper_x = round_up(hi.x + m);
    a->bounds_o->lower_y = round_down(lo.y - m), a->bounds_o->upper_y = round_up(hi.y + m);
    a->bounds_o->lower_z = round_down(lo.z - m), a->bounds_o->upper_z = round_up(hi.z + m);
}

/* The k-gon v[0..k) (convex, planar) with every edge moved outward by m in its plane: vertex i
 * moves along the outer bisector by m / sin(angle / 2), capped at 8 m. */
static void fatten(const pn_vec3 *v, int k, double m, float *out) {
    for (int i = 0; i < k; ++i) {
        pn_vec3 u1 = pn_normalize(pn_sub(v[i], v[(i + k - 1) % k]));
        pn_vec3 u2 = pn_normalize(pn_sub(v[i], v[(i + 1) % k]));
        pn_vec3 bis = pn_add(u1, u2);
        double lb = pn_length(bis), half_sin = 0.5 * pn_length(pn_sub(u1, u2));
        double d = half_sin * 8.0 > 1.0 ? m / half_sin : 8.0 * m;
        pn_vec3 q = lb > 0.0 ? pn_madd(v[i], bis, d / lb) : v[i];
        out[3 * i] = (float)q.x, out[3 * i + 1] = (float)q.y, out[3 * i + 2] = (float)q.z;
    }
}

static int polygon_of(const pn_prim *p, pn_vec3 *v) {
    v[0] = p->p;
    v[1] = pn_add(p->p, p->a);
    if (p->type == PN_PRIM_TRIANGLE) return v[2] = pn_add(p->p, p->b), 3;
    v[2] = pn_add(v[1], p->b);
    v[3] = pn_add(p->p, p->b);
    return 4;
}

/* tri_fast of our triangle (vertices v, normal n) as Embree sees it (fattened float vertices vf).
 * s_j, the signed distance (inside > 0) to edge j (opposite vertex j) of our triangle, is affine
 * in the barycentrics l of vf: s_j = sum_k l_k s_j(vf_k) >= l_j a + (1 - l_j) b with a = s_j(vf_j)
 * (the height, ~h_j) and b = min over the other two s_j(vf_k) (~ -margin), as l >= 0 sums to 1.
 * So l_j >= (-b + E_j) / (a - b) puts the point inside by E_j. Embree's error in s_j (Moeller-
 * Trumbore): e for the barycentrics it computes (u, v), (l_j+1 + l_j+2) / l_j times that for the
 * one it derives (w = 1 - u - v; l_i: edge lengths; any vertex may be its v0), plus G e from the
 * rounding of Ng (relative error ~15 2^-24 lmax^2 / (2 area cos)), which scales the hit's offset
 * from v0 (<= lmax; e >= ERR_K 2^-24 lmax / cos). Rounded up: conservative. *lmax_out: the
 * longest edge. */
static tri_fast tri_fast_of(const pn_vec3 *v, const pn_vec3 n, const float *vf, double *lmax_out) {
    const uint16_t inf = bf16_up(INFINITY);
    const tri_fast never = {inf, {inf, inf, inf}};
    pn_vec3 f[3];
    double l[3], lmax = 0.0;
    for (int k = 0; k < 3; ++k) f[k] = pn_v3(vf[3 * k], vf[3 * k + 1], vf[3 * k + 2]);
    for (int k = 0; k < 3; ++k) lmax = fmax(lmax, l[k] = pn_length(pn_sub(f[(k + 2) % 3], f[(k + 1) % 3])));
    double area2 = pn_length(pn_cross(pn_sub(f[1], f[0]), pn_sub(f[2], f[0])));
    *lmax_out = lmax;
    double G = 32.0 / ERR_K * lmax * lmax / area2;
    if (!(G <= T_FACTOR - 1.0)) return never; /* the same Ng rounding moves t |D| by <= G e */
    tri_fast r = {0, {0, 0, 0}};
    double alpha = 0.0;
    for (int j = 0; j < 3; ++j) {
        pn_vec3 a = v[(j + 1) % 3], inward = pn_normalize(pn_cross(n, pn_sub(v[(j + 2) % 3], a)));
        if (pn_dot(inward, pn_sub(v[j], a)) < 0.0) inward = pn_scale(inward, -1.0);
        double top = pn_dot(inward, pn_sub(f[j], a));
        double low = fmin(pn_dot(inward, pn_sub(f[(j + 1) % 3], a)), pn_dot(inward, pn_sub(f[(j + 2) % 3], a)));
        double span = top - low, F = (l[(j + 1) % 3] + l[(j + 2) % 3]) / l[j];
        if (!(span > 0.0) || !(F < 1e6)) return never;
        alpha = fmax(alpha, -low / span);
        r.beta[j] = bf16_up(round_up((F + G) / span * (1.0 + 0x1p-20)));
    }
    if (!(alpha < 0.25)) return never;
    r.alpha = bf16_up(round_up(alpha * (1.0 + 0x1p-20) + 0x1p-40));
    return r;
}

static int cmp_float(const void *a, const void *b) {
    float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

/* n levels from the smallest finite x[] to its 97th percentile (its largest below 34 values),
 * geometric, rounded up (x sorted). */
static void level_table(const float *x, size_t count, float *tab, int n) {
    size_t finite = 0;
    while (finite < count && x[finite] < INFINITY) ++finite;
    for (int l = 0; l < n; ++l) tab[l] = -1.0f; /* nothing fits: every triangle escapes */
    if (finite == 0) return;
    double lo = fmax(x[0], 0x1p-100), hi = fmax(x[finite - 1 - (finite - 1) * 3 / 100], lo), r = pow(hi / lo, 1.0 / (n - 1));
    for (int l = 0; l < n - 1; ++l) tab[l] = fmaxf(round_up(lo * pow(r, l)), l ? tab[l - 1] : 0.0f);
    tab[n - 1] = fmaxf((float)hi, tab[n - 2]); /* hi is a bfloat16 value: exact */
}

/* The smallest level whose value is >= x, or -1. */
static int level_of(float x, const float *tab, int n) {
    for (int l = 0; l < n; ++l)
        if (tab[l] >= x) return l;
    return -1;
}

/* gd->alpha_tab, beta_tab and code[0..count) from gd->fast (geom_desc's packing). */
static void pack_fast(geom_desc *gd, uint16_t *code, size_t count) {
    for (size_t i = 0; i < count; ++i) code[i] = ESCAPE;
    float *a = malloc(4 * count * sizeof *a);
    if (!a) return; /* every triangle escapes: correct, only slower */
    for (size_t i = 0; i < count; ++i) {
        a[i] = bf16_value(gd->fast[i].alpha);
        for (int j = 0; j < 3; ++j) a[count + 3 * i + j] = bf16_value(gd->fast[i].beta[j]);
    }
    qsort(a, count, sizeof *a, cmp_float);
    qsort(a + count, 3 * count, sizeof *a, cmp_float);
    level_table(a, count, gd->alpha_tab, LEVELS - 1);
    level_table(a + count, 3 * count, gd->beta_tab, LEVELS);
    free(a);
    for (size_t i = 0; i < count; ++i) {
        const tri_fast *f = &gd->fast[i];
        int la = level_of(bf16_value(f->alpha), gd->alpha_tab, LEVELS - 1), lb[3];
        bool fits = la >= 0;
        for (int j = 0; j < 3; ++j) fits &= (lb[j] = level_of(bf16_value(f->beta[j]), gd->beta_tab, LEVELS)) >= 0;
        if (fits) code[i] = (uint16_t)(la | lb[0] << 4 | lb[1] << 8 | lb[2] << 12);
    }
}

static enum RTCGeometryType rtc_type(pn_prim_type t) {
    return t == PN_PRIM_TRIANGLE ? RTC_GEOMETRY_TYPE_TRIANGLE
         : t == PN_PRIM_PARALLELOGRAM ? RTC_GEOMETRY_TYPE_QUAD : RTC_GEOMETRY_TYPE_USER;
}

/* One geometry over the primitives ids[0..count), all of one Embree type. */
static void add_geometry(pn_embree *e, enum RTCGeometryType type, const int32_t *ids, size_t count, unsigned mask) {
    if (count == 0) return;
    geom_desc *gd = &e->desc[e->ndesc++];
    gd->e = e;
    gd->ids = ids;
    gd->count = count;
    gd->fast = type == RTC_GEOMETRY_TYPE_TRIANGLE ? &e->fast[ids - e->ids] : NULL;
    gd->code = type == RTC_GEOMETRY_TYPE_TRIANGLE ? &e->code[ids - e->ids] : NULL;
    RTCGeometry geo = rtcNewGeometry(e->dev, type);
    if (!geo) return; /* the device error is checked after the commit */
    if (type == RTC_GEOMETRY_TYPE_USER) {
        rtcSetGeometryUserPrimitiveCount(geo, (unsigned)count);
        rtcSetGeometryBoundsFunction(geo, user_bounds, NULL);
        rtcSetGeometryOccludedFunction(geo, user_occluded);
        rtcSetGeometryIntersectFunction(geo, user_intersect);
    } else {
        int k = type == RTC_GEOMETRY_TYPE_TRIANGLE ? 3 : 4;
        float *vb = rtcSetNewGeometryBuffer(geo, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                            k * count);
        unsigned *ib = rtcSetNewGeometryBuffer(geo, RTC_BUFFER_TYPE_INDEX, 0,
                                               k == 3 ? RTC_FORMAT_UINT3 : RTC_FORMAT_UINT4, k * sizeof(unsigned), count);
        if (!vb || !ib) {
            rtcReleaseGeometry(geo);
            return;
        }
        for (size_t i = 0; i < count; ++i) {
            pn_vec3 v[4];
            double lmax = 0.0;
            polygon_of(&e->prims[ids[i]], v);
            fatten(v, k, e->margin, vb + 3 * k * i);
            if (k == 3) e->fast[ids - e->ids + i] = tri_fast_of(v, e->prims[ids[i]].n, vb + 3 * k * i, &lmax);
            e->lmax = fmax(e->lmax, lmax);
            for (int c = 0; c < k; ++c) ib[k * i + c] = (unsigned)(k * i + c);
        }
        if (k == 3) pack_fast(gd, &e->code[ids - e->ids], count);
        rtcSetGeometryOccludedFilterFunction(geo, occlusion_filter);
    }
    rtcSetGeometryUserData(geo, gd);
    rtcSetGeometryMask(geo, mask);
    rtcCommitGeometry(geo);
    rtcAttachGeometry(mask == SHARED_BIT ? e->scene : e->small, geo);
    rtcReleaseGeometry(geo);
}

int pn_embree_build(const pn_prim *prims, size_t n, pn_embree **out, pn_error *err) {
    *out = NULL;
    if (n > 0xfffffffu) return pn_error_set(err, PN_EXIT_BAD_INPUT, "too many primitives for Embree: %zu", n);
    pn_embree *e = calloc(1, sizeof *e);
    if (!e || !(e->bit = calloc(n ? n : 1, sizeof *e->bit)) || !(e->ids = malloc((n ? n : 1) * sizeof *e->ids)) ||
        !(e->fast = malloc((n ? n : 1) * sizeof *e->fast)) || !(e->code = malloc((n ? n : 1) * sizeof *e->code))) {
        if (e) free(e->bit), free(e->ids), free(e->fast);
        free(e);
        return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for the Embree scene (%zu primitives)", n);
    }
    e->prims = prims;
    pn_vec3 lo = pn_v3(INFINITY, INFINITY, INFINITY), hi = pn_v3(-INFINITY, -INFINITY, -INFINITY);
    for (size_t i = 0; i < n; ++i) {
        pn_vec3 a, b;
        pn_prim_bounds(&prims[i], &a, &b);
        lo = pn_vmin(lo, a);
        hi = pn_vmax(hi, b);
    }
    e->margin = n ? ldexp(fmax(pn_length(lo), pn_length(hi)) + pn_length(pn_sub(hi, lo)), -17) : 0.0;
    e->dev = rtcNewDevice(NULL);
    if (!e->dev) {
        pn_embree_free(e);
        return pn_error_set(err, PN_EXIT_RUNTIME, "Embree: cannot create a device (error %d)", (int)rtcGetDeviceError(NULL));
    }
    e->masks = rtcGetDeviceProperty(e->dev, RTC_DEVICE_PROPERTY_RAY_MASK_SUPPORTED) != 0;
    e->scene = rtcNewScene(e->dev);
    /* Own geometries (with a mask bit) for the first non-mesh primitives, lights first: they are
     * the ends of most segments. They form a scene of their own, so that a packet whose masks
     * exclude all of them (a ground point's rays to the only light) does not traverse them: in
     * one scene every ray met its target light's quad and had it rejected by the mask only after
     * the intersection test (callgrind, bench_heavy 128x128: 8 % of the Embree time). */
    size_t used = 0;
    for (size_t i = 0; i < n && !e->small; ++i)
        if (prims[i].tri < 0) e->small = rtcNewScene(e->dev);
    for (int pass = 0; pass < 2; ++pass)
        for (size_t i = 0; i < n && used < MASKED_MAX; ++i) {
            const pn_prim *p = &prims[i];
            if (p->tri >= 0 || (pass == 0 ? p->light < 0 : p->light >= 0)) continue;
            e->bit[i] = 1u << used;
            e->small_bits |= e->bit[i];
            e->ids[used] = (int32_t)i;
            add_geometry(e, rtc_type(p->type), &e->ids[used], 1, e->bit[i]);
            ++used;
        }
    /* The rest share one geometry per Embree type. */
    for (int t = 0; t < 3; ++t) {
        enum RTCGeometryType type = t == 0 ? RTC_GEOMETRY_TYPE_TRIANGLE : t == 1 ? RTC_GEOMETRY_TYPE_QUAD : RTC_GEOMETRY_TYPE_USER;
        size_t begin = used;
        for (size_t i = 0; i < n; ++i)
            if (!e->bit[i] && rtc_type(prims[i].type) == type) e->ids[used++] = (int32_t)i;
        add_geometry(e, type, &e->ids[begin], used - begin, SHARED_BIT);
    }
    rtcCommitScene(e->scene);
    if (e->small) rtcCommitScene(e->small);
    enum RTCError code = rtcGetDeviceError(e->dev);
    if (code != RTC_ERROR_NONE) {
        pn_embree_free(e);
        return pn_error_set(err, PN_EXIT_RUNTIME, "Embree: building the scene of %zu primitives failed (error %d)", n,
                            (int)code);
    }
    *out = e;
    return 0;
}

void pn_embree_packing_stats(const pn_embree *e, size_t *triangles, size_t *packed, size_t *loose) {
    *triangles = *packed = *loose = 0;
    for (int g = 0; g < e->ndesc; ++g) {
        const geom_desc *gd = &e->desc[g];
        if (!gd->fast) continue;
        for (size_t i = 0; i < gd->count; ++i) {
            unsigned c = gd->code[i];
            const tri_fast *f = &gd->fast[i];
            if (!(bf16_value(f->alpha) < 1.0f)) continue; /* never certain: nothing to pack */
            ++*triangles;
            if ((c & 15) == ESCAPE) continue;
            ++*packed;
            bool ok = gd->alpha_tab[c & 15] >= bf16_value(f->alpha);
            for (int j = 0; j < 3; ++j) ok &= gd->beta_tab[c >> (4 + 4 * j) & 15] >= bf16_value(f->beta[j]);
            *loose += !ok;
        }
    }
}

void pn_embree_free(pn_embree *e) {
    if (!e) return;
    if (e->scene) rtcReleaseScene(e->scene);
    if (e->small) rtcReleaseScene(e->small);
    if (e->dev) rtcReleaseDevice(e->dev);
    free(e->bit);
    free(e->ids);
    free(e->fast);
    free(e->code);
    free(e);
}

/* One packet of 16 float rays (segment ids s0 ..), branch-free so that the compiler vectorises it:
 * each starts margin .. 1.8 margin before org and ends as much past its y (see the header: contact blockers
 * stay candidates), tfar rounded up; untested lanes (g == 0 or y == org) get defined values and
 * valid 0 (Embree loads whole packets). Self and target are excluded by the mask where they have
 * a bit of their own. */
PN_VECTOR_CLONES static void
fill_packet(struct RTCRay16 *restrict r, int *restrict valid, pn_vec3 org, double margin, unsigned self_bit,
            const unsigned *restrict bit, int s0, const double *restrict yx, const double *restrict yy,
            const double *restrict yz, const int32_t *restrict target, const double *restrict g) {
    const double ox = org.x, oy = org.y, oz = org.z;
    for (int l = 0; l < PACKET; ++l) {
        double dx = yx[l] - ox, dy = yy[l] - oy, dz = yz[l] - oz;
        /* max |d_k| <= |d|: delta |d| is in [margin, sqrt(3) margin] (no sqrt: it would not vectorise) */
        double ax = fabs(dx), ay = fabs(dy), az = fabs(dz), amax = ax > ay ? ax : ay;
        amax = amax > az ? amax : az;
        int on = (g[l] != 0.0) & (amax > 0.0);
        double delta = margin / (on ? amax : 1.0);
        int32_t t = target[l];
        unsigned tbit = bit[t < 0 ? 0 : t] & (t < 0 ? 0u : ~0u);
        float fo = on ? 1.0f : 0.0f;
        r->org_x[l] = fo * (float)(ox - delta * dx);
        r->org_y[l] = fo * (float)(oy - delta * dy);
        r->org_z[l] = fo * (float)(oz - delta * dz);
        r->dir_x[l] = fo * (float)dx;
        r->dir_y[l] = fo * (float)dy;
        r->dir_z[l] = on ? (float)dz : 1.0f;
        r->tnear[l] = 0.0f;
        /* (float)x >= x (1 - 2^-24): the product rounds to >= 1 + 2 delta */
        r->tfar[l] = fo * (float)((1.0 + 2.0 * delta) * (1.0 + 0x1p-22));
        r->time[l] = 0.0f;
        r->mask[l] = ~(self_bit | tbit);
        r->id[l] = (unsigned)(s0 + l);
        r->flags[l] = 0;
        valid[l] = -on;
    }
}

/* What a filled packet needs, in 32-bit lanes apart from fill_packet's doubles (together they did
 * not vectorise): FILL_UNMASKED when a tested segment's target has no mask bit of its own (the
 * filter must check the ends), | FILL_SMALL when a tested segment's mask meets small_bits. */
enum { FILL_UNMASKED = 1, FILL_SMALL = 2 };
PN_VECTOR_CLONES static int packet_needs(const struct RTCRay16 *restrict r, const int *restrict valid,
                                         const int32_t *restrict target, unsigned self_bit, unsigned small_bits) {
    int unmasked = 0, small = 0;
    for (int l = 0; l < PACKET; ++l) {
        unmasked |= valid[l] & (target[l] >= 0) & (r->mask[l] == ~self_bit);
        small |= valid[l] & ((r->mask[l] & small_bits) != 0);
    }
    return (unmasked ? FILL_UNMASKED : 0) | (small ? FILL_SMALL : 0);
}

/* The lanes `valid` of packet r through the scene, then the lanes still unblocked whose masks let
 * some of the small scene through (fill: packet_needs) through that. */
static void trace_packet(const pn_embree *e, query_ctx *q, struct RTCRay16 *r, int *valid, int fill,
                         unsigned small_bits) {
    int any = 0;
    for (int l = 0; l < PACKET; ++l) any |= valid[l];
    if (!any) return;
    rtcOccluded16(valid, e->scene, &q->rtc, r);
    if (!(fill & FILL_SMALL)) return;
    _Alignas(64) int rest[PACKET];
    any = 0;
    for (int l = 0; l < PACKET; ++l) {
        rest[l] = valid[l] & -(r->tfar[l] != -INFINITY) & -((r->mask[l] & small_bits) != 0);
        any |= rest[l];
    }
    if (any) rtcOccluded16(rest, e->small, &q->rtc, r);
}

void pn_embree_occluded_segments(const pn_embree *e, pn_vec3 org, int32_t self, int n, const double *yx,
                                 const double *yy, const double *yz, const int32_t *target, const double *g,
                                 unsigned char *blocked) {
    query_ctx q;
    rtcInitIntersectContext(&q.rtc); /* default flags: incoherent */
    q.prims = e->prims;
    q.org = org;
    q.self = self;
    q.yx = yx, q.yy = yy, q.yz = yz;
    q.target = target;
    q.margin = e->margin;
    q.err_rel = ERR_K * 0x1p-24 * (1.0 + 0x1p-20);
    q.err_abs = (ERR_ABS * (pn_length(org) + 2.0 * e->margin) + ERR_K * e->lmax) * 0x1p-24 * (1.0 + 0x1p-20);
    q.caller_csr = _mm_getcsr();
    q.embree_csr = q.caller_csr | FTZ_DAZ;
    unsigned self_bit = self >= 0 ? e->bit[self] : 0;
    q.check_ends = !e->masks || (self >= 0 && !self_bit);
    tentative tent;
    q.tent = &tent;
    enum { MAXP = CHUNK / PACKET };
    /* mask bits that send a ray through the small scene too (all, when masks are not honoured) */
    unsigned small_bits = !e->small ? 0u : e->masks ? e->small_bits : ~0u;
    int fill[MAXP];
    _Alignas(64) int valid[MAXP][PACKET];
    struct RTCRay16 r[MAXP];
    /* All rays of the block first (double arithmetic under the caller's MXCSR), then one switch
     * to FTZ/DAZ for the Embree calls: a MXCSR write costs a pipeline drain. */
    for (int base = 0; base < n; base += CHUNK) {
        int m = n - base < CHUNK ? n - base : CHUNK, np = (m + PACKET - 1) / PACKET;
        for (int k = 0; k < np; ++k) {
            int s0 = base + k * PACKET;
            _Alignas(64) double px[PACKET], py[PACKET], pz[PACKET], pg[PACKET];
            int32_t pt[PACKET];
            const double *kx = yx + s0, *ky = yy + s0, *kz = yz + s0, *kg = g + s0;
            const int32_t *kt = target + s0;
            if (n - s0 < PACKET) { /* the last, partial packet: padded with untested segments */
                for (int l = 0; l < PACKET; ++l) {
                    bool in = s0 + l < n;
                    px[l] = in ? yx[s0 + l] : org.x, py[l] = in ? yy[s0 + l] : org.y, pz[l] = in ? yz[s0 + l] : org.z;
                    pt[l] = in ? target[s0 + l] : -1, pg[l] = in ? g[s0 + l] : 0.0;
                }
                kx = px, ky = py, kz = pz, kt = pt, kg = pg;
            }
            fill_packet(&r[k], valid[k], org, e->margin, self_bit, e->bit, s0, kx, ky, kz, kt, kg);
            fill[k] = packet_needs(&r[k], valid[k], kt, self_bit, small_bits);
            q.check_ends |= (fill[k] & FILL_UNMASKED) != 0;
        }
        _Alignas(64) float tfar[MAXP][PACKET];
        for (int k = 0; k < np; ++k) memcpy(tfar[k], r[k].tfar, sizeof tfar[k]);
        tent.base = base, tent.n = 0;
        q.immediate = false;
        _mm_setcsr(q.embree_csr);
        for (int k = 0; k < np; ++k) trace_packet(e, &q, &r[k], valid[k], fill[k], small_bits);
        _mm_setcsr(q.caller_csr);
        /* the tentative candidates: confirmed, or their rays traced again */
        _Alignas(64) int redo[MAXP][PACKET];
        int nredo = 0;
        for (int c = 0; c < tent.n; ++c) {
            int i = tent.ray[c];
            if (r[i / PACKET].tfar[i % PACKET] != -INFINITY || blocks(&q, tent.prim[c], (unsigned)(base + i))) continue;
            if (!nredo) memset(redo, 0, sizeof redo);
            r[i / PACKET].tfar[i % PACKET] = tfar[i / PACKET][i % PACKET];
            redo[i / PACKET][i % PACKET] = -1, ++nredo;
        }
        if (nredo) {
            q.immediate = true;
            _mm_setcsr(q.embree_csr);
            for (int k = 0; k < np; ++k) trace_packet(e, &q, &r[k], redo[k], fill[k], small_bits);
            _mm_setcsr(q.caller_csr);
        }
        for (int k = 0; k < np; ++k) {
            int s0 = base + k * PACKET, cnt = n - s0 < PACKET ? n - s0 : PACKET;
            for (int l = 0; l < cnt; ++l) blocked[s0 + l] = (unsigned char)((valid[k][l] != 0) & (r[k].tfar[l] == -INFINITY));
        }
    }
    _mm_setcsr(q.caller_csr);
}

