/* projected_solid_angle.c - projected-solid-angle sampling of lights (see projected_solid_angle.h). */
#include "lights/projected_solid_angle.h"

#include <math.h>
#include <string.h>

/* Test builds plant defects here to show that the tests catch them (tests/cmake/psa.cmake):
 * 1 the radial step is uniform in cos (solid angle) instead of cos^2 (projected solid angle);
 * 2 the horizon clip puts its new vertex at the wrong parameter along the crossing edge. */
#ifndef PN_PSA_MUTANT
#define PN_PSA_MUTANT 0
#endif

static inline pn_vec3 to_local(const pn_psa_light *L, pn_vec3 w) {
    return pn_v3(pn_dot(w, L->t), pn_dot(w, L->b), pn_dot(w, L->n));
}

static inline pn_vec3 to_world(const pn_psa_light *L, pn_vec3 w) {
    return pn_add(pn_add(pn_scale(L->t, w.x), pn_scale(L->b, w.y)), pn_scale(L->n, w.z));
}

static void frame(pn_psa_light *L, pn_vec3 x, pn_vec3 n) {
    memset(L, 0, sizeof *L);
    L->x = x;
    L->n = n;
    pn_basis(n, &L->t, &L->b);
}

/* The light's vertices in x's frame, ordered so that det(V0, V1, V2) > 0 (interior on the
 * m . w > 0 side of every edge), clipped to z >= 0 (Sutherland-Hodgman; new vertices get z = 0
 * exactly), as unit vectors with consecutive duplicates dropped. Returns the vertex count (< 3:
 * nothing above the horizon), or -1 when x lies in the light's plane. */
static int clip_local(pn_vec3 frame_t, pn_vec3 frame_b, pn_vec3 frame_n, pn_vec3 x, const pn_vec3 *verts, int nv,
                      pn_vec3 *out) {
    pn_vec3 nl = pn_cross(pn_sub(verts[1], verts[0]), pn_sub(verts[2], verts[0]));
    double side = pn_dot(pn_sub(verts[0], x), nl);
    if (!(side != 0.0) || !isfinite(side)) return -1;
    pn_vec3 V[4];
    for (int k = 0; k < nv; ++k) {
        pn_vec3 d = pn_sub(verts[side > 0.0 ? k : nv - 1 - k], x);
        V[k] = pn_v3(pn_dot(d, frame_t), pn_dot(d, frame_b), pn_dot(d, frame_n));
    }
    pn_vec3 C[PN_PSA_MAX_V];
    int nc = 0;
    for (int k = 0; k < nv; ++k) {
        pn_vec3 A = V[k], B = V[(k + 1) % nv];
        if (A.z >= 0.0) C[nc++] = A;
        if ((A.z > 0.0 && B.z < 0.0) || (A.z < 0.0 && B.z > 0.0)) {
            double s = A.z / (A.z - B.z);
#if PN_PSA_MUTANT == 2
            s = 1.0 - s;
#endif
            pn_vec3 I = pn_add(A, pn_scale(pn_sub(B, A), s));
            I.z = 0.0;
            C[nc++] = I;
        }
    }
    int m = 0;
    for (int k = 0; k < nc; ++k) {
        double l = pn_length(C[k]);
        if (!(l > 0.0)) continue;
        pn_vec3 u = pn_scale(C[k], 1.0 / l);
        if (m > 0 && !(pn_length2(pn_cross(out[m - 1], u)) > 0.0)) continue;
        out[m++] = u;
    }
    while (m >= 2 && !(pn_length2(pn_cross(out[m - 1], out[0])) > 0.0)) --m;
    return m;
}

/* Edge i's normal, arc and Lambert term; returns the signed area (m_z / 2) theta. */
static double edge_setup(pn_vec3 a, pn_vec3 b, pn_vec3 *m, pn_vec3 *ap, double *half_mz, double *theta) {
    pn_vec3 c = pn_cross(a, b);
    double s = pn_length(c);
    *m = pn_scale(c, 1.0 / s);
    *ap = pn_cross(*m, a);
    *theta = atan2(s, pn_dot(a, b));
    *half_mz = 0.5 * m->z;
    return *half_mz * *theta;
}

double pn_psa_polygon_omega_perp(pn_vec3 x, pn_vec3 n, const pn_vec3 *verts, int nv) {
    pn_vec3 t, b, v[PN_PSA_MAX_V];
    pn_basis(n, &t, &b);
    int m = clip_local(t, b, n, x, verts, nv, v);
    if (m < 3) return 0.0;
    double sum = 0.0;
    for (int i = 0; i < m; ++i) {
        pn_vec3 mm, ap;
        double hz, th;
        sum += edge_setup(v[i], v[(i + 1) % m], &mm, &ap, &hz, &th);
    }
    return sum > 0.0 ? sum : 0.0;
}

/* The meridian at direction d (any length > 0) meets edge e's great circle at q = (|m_z| d,
 * -sgn(m_z) m_xy . d) (up to length). Returns A_e = half_mz t (t the arc length from v[e] to q)
 * and r^2, z^2 of q's unit vector. */
static inline double edge_at(const pn_psa_light *L, int e, pn_vec2 d, double *r2, double *z2) {
    pn_vec3 m = L->m[e];
    double amz = fabs(m.z), md = m.x * d.x + m.y * d.y, dd = d.x * d.x + d.y * d.y;
    double qz = m.z > 0.0 ? -md : m.z < 0.0 ? md : 0.0;
    pn_vec3 q = pn_v3(amz * d.x, amz * d.y, qz);
    double a2 = amz * amz * dd, l2 = a2 + md * md;
    *r2 = l2 > 0.0 ? a2 / l2 : 0.0;
    *z2 = l2 > 0.0 ? md * md / l2 : 1.0;
    double t = atan2(pn_dot(q, L->ap[e]), pn_dot(q, L->v[e]));
    t = t < 0.0 ? 0.0 : t > L->theta[e] ? L->theta[e] : t;
    return L->half_mz[e] * t;
}

/* r^2, z^2 of the meridian point of edge e at direction d (edge_at without the arc length). */
static inline void edge_radius(const pn_psa_light *L, int e, pn_vec2 d, double *r2, double *z2) {
    pn_vec3 m = L->m[e];
    double amz = fabs(m.z), md = m.x * d.x + m.y * d.y, dd = d.x * d.x + d.y * d.y;
    double a2 = amz * amz * dd, l2 = a2 + md * md;
    *r2 = l2 > 0.0 ? a2 / l2 : 0.0;
    *z2 = l2 > 0.0 ? md * md / l2 : 1.0;
}

/* G = A_out - A_in of piece j at d, and the end points' r^2, z^2 (inner: the zenith, 0 and 1). */
static inline double piece_at(const pn_psa_light *L, int j, pn_vec2 d, double *ri2, double *zi2, double *ro2, double *zo2) {
    double g = edge_at(L, L->out[j], d, ro2, zo2);
    *ri2 = 0.0, *zi2 = 1.0;
    if (L->in[j] >= 0) g -= edge_at(L, L->in[j], d, ri2, zi2);
    return g;
}

/* Polar-angle pieces of the clipped polygon (the header's construction). False when the winding
 * is inconsistent or a vertex lies at the zenith: the caller then samples by solid angle. */
static bool build_pieces(pn_psa_light *L) {
    int nv = L->nv;
    double phi[PN_PSA_MAX_V + 1], dphi[PN_PSA_MAX_V];
    bool inside = true;
    for (int i = 0; i < nv; ++i) {
        pn_vec3 a = L->v[i], b = L->v[(i + 1) % nv];
        if (a.x == 0.0 && a.y == 0.0) return false;
        /* The turn of the polar angle along the edge, its sign that of m_z by construction. */
        double cr = a.x * b.y - a.y * b.x, dt = a.x * b.x + a.y * b.y;
        dphi[i] = L->m[i].z == 0.0 ? (dt < 0.0 ? -PN_PI : 0.0) : copysign(fabs(atan2(cr, dt)), L->m[i].z);
        if (!(L->m[i].z > 0.0)) inside = false;
    }
    phi[0] = atan2(L->v[0].y, L->v[0].x);
    for (int i = 0; i < nv; ++i) phi[i + 1] = phi[i] + dphi[i];
    double wind = phi[nv] - phi[0];
    L->zenith_inside = inside;
    if (inside) {
        if (!(fabs(wind - 2.0 * PN_PI) < 1e-6)) return false;
        L->np = nv;
        L->cum[0] = 0.0;
        for (int j = 0; j < nv; ++j) {
            L->beta[j] = phi[j];
            L->d[j] = pn_v2(cos(phi[j]), sin(phi[j]));
            L->out[j] = j, L->in[j] = -1, L->g0[j] = 0.0;
            L->cum[j + 1] = L->cum[j] + L->half_mz[j] * L->theta[j];
        }
        L->beta[nv] = phi[0] + 2.0 * PN_PI;
        return true;
    }
    if (!(fabs(wind) < 1e-6)) return false;
    /* Breakpoints: the vertices' unwrapped polar angles, sorted (insertion sort, <= 5). */
    double s[PN_PSA_MAX_V];
    for (int i = 0; i < nv; ++i) {
        double v = phi[i];
        int k = i;
        while (k > 0 && s[k - 1] > v) s[k] = s[k - 1], --k;
        s[k] = v;
    }
    int np = 0;
    L->cum[0] = 0.0;
    for (int k = 0; k + 1 < nv; ++k) {
        if (!(s[k + 1] > s[k])) continue;
        double mid = 0.5 * (s[k] + s[k + 1]);
        int o = -1, in = -1;
        for (int e = 0; e < nv; ++e) {
            double lo = fmin(phi[e], phi[e + 1]), hi = fmax(phi[e], phi[e + 1]);
            if (!(lo <= mid && mid <= hi) || lo == hi) continue;
            if (dphi[e] > 0.0) o = e;
            else in = e;
        }
        if (o < 0 || in < 0) {
            /* A sliver between the ends of an edge that lies in a meridian plane to rounding
             * (its m_z ~ 1e-17): no area to sample there. */
            if (s[k + 1] - s[k] < 1e-12) continue;
            return false;
        }
        /* Newton runs along the chord between the piece's end directions: pieces wider than
         * 2 pi / 3 are halved so that the chord stays far from the origin. */
        int parts = s[k + 1] - s[k] > 2.0 * PN_PI / 3.0 ? 2 : 1;
        for (int h = 0; h < parts; ++h) {
            double b0 = s[k] + (s[k + 1] - s[k]) * h / parts, b1 = h + 1 == parts ? s[k + 1] : s[k] + (s[k + 1] - s[k]) * (h + 1) / parts;
            L->beta[np] = b0, L->beta[np + 1] = b1;
            L->d[np] = pn_v2(cos(b0), sin(b0));
            L->d[np + 1] = pn_v2(cos(b1), sin(b1));
            L->out[np] = o, L->in[np] = in;
            double ri, zi, ro, zo, sinw = sin(b1 - b0);
            L->g0[np] = piece_at(L, np, L->d[np], &ri, &zi, &ro, &zo);
            L->dg[np][0] = 0.5 * (ro - ri) * sinw; /* dG/ds at s = 0 and 1 (|d| = 1 there) */
            double area = piece_at(L, np, L->d[np + 1], &ri, &zi, &ro, &zo) - L->g0[np];
            L->dg[np][1] = 0.5 * (ro - ri) * sinw;
            L->cum[np + 1] = L->cum[np] + (area > 0.0 ? area : 0.0);
            ++np;
        }
    }
    L->np = np;
    return np > 0 && L->cum[np] > 0.0;
}

static void prepare_polygon(pn_psa_light *L, const pn_vec3 *verts, int nv) {
    L->lp = verts[0];
    L->ln = pn_cross(pn_sub(verts[1], verts[0]), pn_sub(verts[2], verts[0]));
    int m = clip_local(L->t, L->b, L->n, L->x, verts, nv, L->v);
    if (m < 0) return; /* in the light's plane: branch NONE */
    double sum = 0.0;
    for (int i = 0; i < m; ++i) sum += edge_setup(L->v[i], L->v[(i + 1) % m], &L->m[i], &L->ap[i], &L->half_mz[i], &L->theta[i]);
    L->nv = m;
    if (m < 3 || !(sum > 0.0)) return; /* nothing above the horizon */
    L->omega_perp = L->weight = sum;
    /* Within PN_SA_MIN_REL_HEIGHT of the light's extent of its plane the projected sliver's
     * construction loses its accuracy (as the spherical one does): solid_angle.h's rule. */
    double extent = 0.0;
    for (int i = 0; i < nv; ++i)
        for (int k = i + 1; k < nv; ++k) extent = fmax(extent, pn_length(pn_sub(verts[k], verts[i])));
    double h = fabs(pn_dot(pn_sub(L->x, verts[0]), L->ln)) / pn_length(L->ln);
    if (!(h < PN_SA_MIN_REL_HEIGHT * extent) && build_pieces(L)) {
        L->branch = PN_PSA_POLYGON;
        return;
    }
    /* Near the plane, or a degenerate construction: the solid-angle sampler (the weight stays
     * omega_perp). */
    if (nv == 3) pn_sa_prepare_triangle(&L->sa, L->x, verts[0], verts[1], verts[2]);
    else pn_sa_prepare_parallelogram(&L->sa, L->x, verts[0], pn_sub(verts[1], verts[0]), pn_sub(verts[3], verts[0]));
    L->branch = L->sa.branch == PN_SA_NONE ? PN_PSA_NONE : PN_PSA_SOLID;
}

void pn_psa_prepare_triangle(pn_psa_light *L, pn_vec3 x, pn_vec3 n, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2) {
    frame(L, x, n);
    pn_vec3 v[3] = {v0, v1, v2};
    prepare_polygon(L, v, 3);
}

void pn_psa_prepare_parallelogram(pn_psa_light *L, pn_vec3 x, pn_vec3 n, pn_vec3 o, pn_vec3 e1, pn_vec3 e2) {
    frame(L, x, n);
    pn_vec3 v[4] = {o, pn_add(o, e1), pn_add(pn_add(o, e1), e2), pn_add(o, e2)};
    prepare_polygon(L, v, 4);
}

static void prepare_solid(pn_psa_light *L) {
    L->weight = L->sa.branch == PN_SA_NONE ? 0.0 : L->sa.omega;
    L->branch = L->weight > 0.0 ? PN_PSA_SOLID : PN_PSA_NONE;
}

void pn_psa_prepare_disk(pn_psa_light *L, pn_vec3 x, pn_vec3 n, pn_vec3 c, pn_vec3 nd, double r) {
    frame(L, x, n);
    pn_sa_prepare_disk(&L->sa, x, c, nd, r);
    prepare_solid(L);
}

void pn_psa_prepare_sphere(pn_psa_light *L, pn_vec3 x, pn_vec3 n, pn_vec3 c, double r) {
    frame(L, x, n);
    pn_vec3 d = pn_sub(c, x);
    double dist = pn_length(d);
    if (dist > r && r > 0.0) {
        pn_vec3 a = to_local(L, pn_scale(d, 1.0 / dist));
        double sin_a = r / dist;
        if (a.z > sin_a) { /* the whole cap is above the horizon */
            L->branch = PN_PSA_CAP;
            L->sc = c, L->sr = r, L->caxis = a;
            L->sin2_a = sin_a * sin_a;
            L->cos_a = sqrt((dist - r) * (dist + r)) / dist;
            double rxy = sqrt(a.x * a.x + a.y * a.y);
            L->ec = rxy > 0.0 ? pn_v2(a.x / rxy, a.y / rxy) : pn_v2(1.0, 0.0);
            L->e0 = pn_v2(L->cos_a * a.x, L->cos_a * a.y);
            L->a1 = sin_a * a.z, L->a2 = sin_a;
            L->omega_perp = L->weight = PN_PI * L->sin2_a * a.z;
            return;
        }
    }
    pn_sa_prepare_sphere(&L->sa, x, c, r);
    prepare_solid(L);
}

static pn_vec3 sample_cap(const pn_psa_light *L, pn_vec2 u) {
    pn_vec2 q = pn_sample_disk_concentric(u);
    double px = L->e0.x + L->a1 * q.x * L->ec.x - L->a2 * q.y * L->ec.y;
    double py = L->e0.y + L->a1 * q.x * L->ec.y + L->a2 * q.y * L->ec.x;
    double z2 = 1.0 - (px * px + py * py);
    pn_vec3 w = pn_v3(px, py, sqrt(z2 > 0.0 ? z2 : 0.0));
    return pn_scale(w, 1.0 / pn_length(w));
}

static bool inside_cap(const pn_psa_light *L, pn_vec3 wl) {
    return wl.z > 0.0 && pn_dot(wl, L->caxis) > 0.0 && pn_length2(pn_cross(wl, L->caxis)) <= L->sin2_a;
}

/* The piece holding polar direction dir (unit, local xy) and its offset from the piece's start. */
static int find_piece(const pn_psa_light *L, pn_vec2 dir) {
    pn_vec2 d0 = L->d[0];
    double a = atan2(d0.x * dir.y - d0.y * dir.x, d0.x * dir.x + d0.y * dir.y);
    if (L->zenith_inside && a < 0.0) a += 2.0 * PN_PI;
    double phi = L->beta[0] + a;
    int j = 0;
    while (j + 1 < L->np && phi >= L->beta[j + 1]) ++j;
    return j;
}

/* Lifts the point at polar direction d, r^2 = (1 - v) ri2 + v ro2, to the hemisphere. */
static inline pn_vec3 lift(pn_vec2 d, double v, double ri2, double zi2, double ro2, double zo2) {
#if PN_PSA_MUTANT == 1
    (void)ri2, (void)ro2;
    double z = (1.0 - v) * sqrt(zi2) + v * sqrt(zo2), r = sqrt(fmax(0.0, 1.0 - z * z));
#else
    double r = sqrt((1.0 - v) * ri2 + v * ro2), z = sqrt((1.0 - v) * zi2 + v * zo2);
#endif
    pn_vec3 w = pn_v3(r * d.x, r * d.y, z);
    return pn_scale(w, 1.0 / pn_length(w));
}

#ifdef PN_PSA_COUNT_ITER
long pn_psa_iter_count;
#endif
static pn_vec3 sample_polygon(const pn_psa_light *L, pn_vec2 u) {
    double target = u.x * L->cum[L->np];
    int j = 0;
    while (j + 1 < L->np && target >= L->cum[j + 1]) ++j;
    double tau = target - L->cum[j];
    double ri2, zi2, ro2, zo2;
    pn_vec2 d;
    if (L->in[j] < 0) { /* closed form: F is linear in the outer edge's arc length */
        int e = L->out[j];
        double t = tau / L->half_mz[e];
        t = t < 0.0 ? 0.0 : t > L->theta[e] ? L->theta[e] : t;
        pn_vec3 q = pn_add(pn_scale(L->v[e], cos(t)), pn_scale(L->ap[e], sin(t)));
        double rq2 = q.x * q.x + q.y * q.y, l2 = rq2 + q.z * q.z;
        if (!(rq2 > 0.0)) return pn_v3(0.0, 0.0, 1.0);
        double rq = sqrt(rq2);
        d = pn_v2(q.x / rq, q.y / rq);
        return lift(d, u.y, 0.0, 1.0, rq2 / l2, q.z * q.z / l2);
    }
    /* Safeguarded Newton on G(d(s)) - G(beta_j) = tau along the chord d(s) = d_j + s (d_j+1 - d_j),
     * s in [0, 1]; dG/ds = (r_out^2 - r_in^2) / 2 x dphi/ds, dphi/ds = sin(width) / |d(s)|^2. */
    pn_vec2 d0 = L->d[j], dd = pn_v2(L->d[j + 1].x - d0.x, L->d[j + 1].y - d0.y);
    double sinw = d0.x * dd.y - d0.y * dd.x;
    double area = L->cum[j + 1] - L->cum[j];
    /* Start: the cubic Hermite interpolant of the inverse s(G) from the ends' slopes. */
    double lo = 0.0, hi = 1.0, a = 0.5;
    if (area > 0.0) {
        double al = tau / area, s0 = L->dg[j][0] > 0.0 ? area / L->dg[j][0] : 1.0, s1 = L->dg[j][1] > 0.0 ? area / L->dg[j][1] : 1.0;
        s0 = s0 < 3.0 ? s0 : 3.0, s1 = s1 < 3.0 ? s1 : 3.0;
        a = al * al * (3.0 - 2.0 * al) + al * (1.0 - al) * ((1.0 - al) * s0 - al * s1);
        a = a > 0.0 && a < 1.0 ? a : al;
    }
    for (int it = 0; it < PN_PSA_NEWTON_MAX_ITER; ++it) {
        d = pn_v2(d0.x + a * dd.x, d0.y + a * dd.y);
        double g = piece_at(L, j, d, &ri2, &zi2, &ro2, &zo2) - L->g0[j] - tau;
#ifdef PN_PSA_COUNT_ITER
        pn_psa_iter_count++;
#endif
        if (g > 0.0) hi = a;
        else lo = a;
        double dg = 0.5 * (ro2 - ri2) * sinw / (d.x * d.x + d.y * d.y);
        double na = dg > 0.0 ? a - g / dg : -1.0;
        bool newton = na > lo && na < hi;
        if (!newton) na = 0.5 * (lo + hi);
        double step = fabs(na - a);
        a = na;
        /* Quadratic convergence: after a Newton step of 1e-7 the error is ~1e-14. */
        if ((newton && step <= PN_PSA_NEWTON_STEP) || hi - lo <= PN_PSA_NEWTON_TOL) break;
    }
    d = pn_v2(d0.x + a * dd.x, d0.y + a * dd.y);
    edge_radius(L, L->out[j], d, &ro2, &zo2);
    edge_radius(L, L->in[j], d, &ri2, &zi2);
    double l = sqrt(d.x * d.x + d.y * d.y);
    return lift(pn_v2(d.x / l, d.y / l), u.y, ri2, zi2, ro2, zo2);
}

static int no_sample(pn_sa_sample *res) {
    memset(res, 0, sizeof *res);
    return 0;
}

int pn_psa_light_sample(const pn_psa_light *L, pn_vec2 u, pn_rng *rng, pn_sa_sample *res) {
    if (L->branch == PN_PSA_SOLID) return pn_sa_light_sample(&L->sa, u, rng, res);
    if (L->branch == PN_PSA_CAP) {
        pn_vec3 wl = sample_cap(L, u), w = to_world(L, wl);
        /* The nearest root of |x + t w - c| = r as the product of the roots over the larger. */
        pn_vec3 d = pn_sub(L->sc, L->x);
        double b = pn_dot(d, w), dist2 = pn_length2(d), r = L->sr;
        double disc = sqrt(fmax(0.0, r * r - pn_length2(pn_cross(d, w))));
        double t = (dist2 - r * r) / (b + disc), pdf = wl.z / L->omega_perp;
        if (!(t > 0.0) || !isfinite(t) || !(pdf > 0.0)) return no_sample(res);
        res->w = w, res->y = pn_madd(L->x, w, t), res->dist = t, res->pdf = pdf;
        res->used_fallback = false, res->tries = 1;
        return 1;
    }
    if (L->branch != PN_PSA_POLYGON) return no_sample(res);
    pn_vec3 wl = sample_polygon(L, u);
    pn_vec3 w = to_world(L, wl);
    double den = pn_dot(L->ln, w);
    double dist = den != 0.0 ? pn_dot(L->ln, pn_sub(L->lp, L->x)) / den : 0.0;
    double pdf = wl.z / L->omega_perp;
    if (!(dist > 0.0) || !isfinite(dist) || !(pdf > 0.0)) return no_sample(res);
    res->w = w;
    res->y = pn_madd(L->x, w, dist);
    res->dist = dist;
    res->pdf = pdf;
    res->used_fallback = false;
    res->tries = 1;
    return 1;
}

static bool inside_polygon(const pn_psa_light *L, pn_vec3 wl) {
    if (!(wl.z > 0.0)) return false;
    for (int i = 0; i < L->nv; ++i)
        if (pn_dot(L->m[i], wl) < 0.0) return false;
    return true;
}

double pn_psa_light_pdf(const pn_psa_light *L, pn_vec3 w) {
    if (L->branch == PN_PSA_SOLID) return pn_sa_light_pdf(&L->sa, w);
    if (L->branch == PN_PSA_CAP) {
        pn_vec3 wl = to_local(L, w);
        return inside_cap(L, wl) ? wl.z / L->omega_perp : 0.0;
    }
    if (L->branch != PN_PSA_POLYGON) return 0.0;
    pn_vec3 wl = to_local(L, w);
    return inside_polygon(L, wl) ? wl.z / L->omega_perp : 0.0;
}

bool pn_psa_light_invert(const pn_psa_light *L, pn_vec3 w, pn_vec2 *u) {
    if (L->branch == PN_PSA_SOLID) return pn_sa_light_invert(&L->sa, w, u);
    if (L->branch == PN_PSA_CAP) {
        pn_vec3 wl = to_local(L, w);
        if (!inside_cap(L, wl)) return false;
        double qx = wl.x - L->e0.x, qy = wl.y - L->e0.y;
        pn_vec2 q = pn_v2((qx * L->ec.x + qy * L->ec.y) / L->a1, (qy * L->ec.x - qx * L->ec.y) / L->a2);
        double l2 = q.x * q.x + q.y * q.y;
        if (l2 > 1.0) q = pn_v2(q.x / sqrt(l2), q.y / sqrt(l2)); /* rim points rounded outward */
        pn_vec2 v = pn_invert_disk_concentric(q);
        *u = pn_v2(fmin(fmax(v.x, 0.0), 1.0), fmin(fmax(v.y, 0.0), 1.0));
        return true;
    }
    if (L->branch != PN_PSA_POLYGON) return false;
    pn_vec3 wl = to_local(L, w);
    if (!inside_polygon(L, wl)) return false;
    double r2 = wl.x * wl.x + wl.y * wl.y;
    if (!(r2 > 0.0)) {
        *u = pn_v2(0.0, 0.0);
        return true;
    }
    double r = sqrt(r2);
    pn_vec2 d = pn_v2(wl.x / r, wl.y / r);
    int j = find_piece(L, d);
    double ri2, zi2, ro2, zo2;
    double tau = piece_at(L, j, d, &ri2, &zi2, &ro2, &zo2) - L->g0[j];
    double ux = (L->cum[j] + tau) / L->cum[L->np];
    double uy = ro2 > ri2 ? (r2 - ri2) / (ro2 - ri2) : 0.0;
    *u = pn_v2(fmin(fmax(ux, 0.0), 1.0), fmin(fmax(uy, 0.0), 1.0));
    return true;
}
