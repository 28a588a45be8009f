/* sa_block.c - block solid-angle sampling (see sa_block.h). Every loop here is straight-line
 * code over structure-of-arrays lanes: selects instead of branches, divisions and square roots
 * computed unconditionally (-fno-trapping-math), no calls but inline ones. */
#include "lights/sa_block.h"

#include <math.h>

#include "lights/sa_math.h"
#include "penumbra/util/simd.h"

/* The square roots below vectorise only when this file is compiled with -fno-math-errno
 * (tests/cmake/solid_angle.cmake sets it for this file; GCC 12 ignores it as a pragma or
 * function attribute): otherwise GCC keeps a scalar errno check on each. The results are the
 * same correctly rounded IEEE square roots either way. */

#define ONE_M PN_ONE_MINUS_EPSILON

bool pn_sa_block_supported(const pn_sa_light *L) {
    if (L->branch == PN_SA_AREA) return L->kind == PN_SA_TRIANGLE || L->kind == PN_SA_PARALLELOGRAM;
    if (L->branch != PN_SA_SOLID) return false;
    return L->kind == PN_SA_TRIANGLE || L->kind == PN_SA_DISK || (L->kind == PN_SA_PARALLELOGRAM && L->u.para.rect);
}

/* Urena's map for n lanes: frame coordinates (xu, yv) of each point, and whether the lane needs
 * spherical_rect.c's Newton step (the same condition estimate, so the same lanes). */
PN_VECTOR_CLONES static void rect_lanes(const pn_sph_rect *r, int n, const double *restrict ux, const double *restrict uy,
                                        double *restrict xo, double *restrict yo, unsigned char *restrict newton) {
    const double S = r->area, k = r->k, b0 = r->b0, b1 = r->b1, z0 = r->z0;
    const double x0 = r->x0, x1 = r->x1, y0 = r->y0, y1 = r->y1;
    for (int j = 0; j < n; ++j) {
        double au = ux[j] * S + k, sau, cau;
        pn_sa_sincos(au, &sau, &cau);
        double num = cau * b0 - b1;
        /* cu = sign(fu) / sqrt(fu^2 + b0^2) with fu = num / sau, without the division by sau. */
        double cu = copysign(fabs(sau), num * sau) / sqrt(num * num + b0 * b0 * (sau * sau));
        cu = cu < -ONE_M ? -ONE_M : cu > ONE_M ? ONE_M : cu;
        double omc2 = 1.0 - cu * cu;
        double xu = -(cu * z0) / sqrt(omc2);
        xu = xu >= x0 ? xu : x0; /* also NaN */
        xu = xu > x1 ? x1 : xu;
        double dd2 = xu * xu + z0 * z0;
        double h0 = y0 / sqrt(dd2 + y0 * y0), h1 = y1 / sqrt(dd2 + y1 * y1);
        /* spherical_rect.c's condition estimate (|au| / S + (|cau b0| + |b1|) / |num| + 1 / omc2)
         * eps asks for a Newton step above 1e-13. Its last two terms are cancellations in xu
         * (x near the plane beside the rectangle): a lane goes to the scalar code (exact test,
         * Newton step) unless each is within a third of the threshold (a division-free
         * sufficient test). The first term is the resolution of u0 by au = u0 S + k, whatever
         * the geometry: for a small light (S < 2 pi / 450 sr) it exceeds 1e-13 in every lane
         * although nothing cancels. The block accepts it up to 1e-10, i.e. it samples the exact
         * map at a u0 within 1e-10 of the given one: a staircase of double spacing, which moves
         * no probability mass beyond 1e-10 in u (the pdf is unchanged at any resolvable
         * scale), and a point within ~1e-10 of the light's size of the scalar one. */
        const double lim = 1e-13 / 3.0 * 0x1p52, lim_u = 1e-10 * 0x1p52;
        newton[j] = !((fabs(au) <= lim_u * S) & (fabs(cau * b0) + fabs(b1) <= lim * fabs(num)) & (1.0 <= lim * omc2));
        double hv = h0 + uy[j] * (h1 - h0), hv2 = hv * hv;
        double yv = hv2 < 1.0 ? hv * sqrt(dd2 / (1.0 - hv2)) : (hv > 0.0 ? y1 : y0);
        yv = yv >= y0 ? yv : y0;
        yv = yv > y1 ? y1 : yv;
        xo[j] = xu, yo[j] = yv;
    }
}

/* Points o + (xu - x0) ex + (yv - y0) ey of a rectangle and their unit directions from x, from
 * the frame coordinates (x at the origin, the light at height z0). */
PN_VECTOR_CLONES static void rect_points(const pn_sph_rect *r, int n, const double *restrict xu, const double *restrict yv,
                                         double *restrict wx, double *restrict wy, double *restrict wz,
                                         double *restrict px, double *restrict py, double *restrict pz,
                                         double *restrict dist) {
    const double ox = r->o.x, oy = r->o.y, oz = r->o.z, x0 = r->x0, y0 = r->y0, z0 = r->z0;
    const double ex = r->ex.x, ey = r->ex.y, ez = r->ex.z, fx = r->ey.x, fy = r->ey.y, fz = r->ey.z;
    const double gx = r->ez.x, gy = r->ez.y, gz = r->ez.z;
    for (int j = 0; j < n; ++j) {
        double s = xu[j] - x0, t = yv[j] - y0;
        px[j] = ox + s * ex + t * fx;
        py[j] = oy + s * ey + t * fy;
        pz[j] = oz + s * ez + t * fz;
        double d = sqrt(xu[j] * xu[j] + yv[j] * yv[j] + z0 * z0), id = 1.0 / d;
        wx[j] = (xu[j] * ex + yv[j] * fx + z0 * gx) * id;
        wy[j] = (xu[j] * ey + yv[j] * fy + z0 * gy) * id;
        wz[j] = (xu[j] * ez + yv[j] * fz + z0 * gz) * id;
        dist[j] = d;
    }
}

/* Arvo's map for n lanes (spherical_triangle.c's computation, atan2-free: sa_block.h), then the
 * hit on the light's plane through v0 with normal nl: t = nl.(v0 - x) / nl.w. */
PN_VECTOR_CLONES static void tri_lanes(const pn_sph_tri *st, pn_vec3 x, pn_vec3 v0, pn_vec3 nl, int n,
                                       const double *restrict ux, const double *restrict uy,
                                       double *restrict wx, double *restrict wy, double *restrict wz,
                                       double *restrict px, double *restrict py, double *restrict pz,
                                       double *restrict dist, double *restrict pdf, double p) {
    const double S = st->area, kk = st->k, opab = st->one_plus_ab, bc = st->b_cperp;
    const double ax = st->a.x, ay = st->a.y, az = st->a.z, bx = st->b.x, by = st->b.y, bz = st->b.z;
    const double qx = st->c_perp.x, qy = st->c_perp.y, qz = st->c_perp.z;
    const double sinH = 0.5 * pn_length(pn_sub(st->c, st->a)), cosH = 0.5 * pn_length(pn_add(st->c, st->a));
    const double nx = nl.x, ny = nl.y, nz = nl.z, nd = pn_dot(nl, pn_sub(v0, x));
    const double xx = x.x, xy = x.y, xz = x.z;
    for (int j = 0; j < n; ++j) {
        double h = 0.5 * ux[j] * S, sh, ch;
        pn_sa_sincos(h, &sh, &ch);
        double Y = sh * opab, X = ch * kk - sh * bc;
        double ri = 1.0 / sqrt(X * X + Y * Y);
        double sp = Y * ri, cp = X * ri; /* sin, cos of phi/2 */
        int over = cosH * sp - sinH * cp > 0.0;
        sp = over ? sinH : sp;
        cp = over ? cosH : cp;
        double c1 = 1.0 - 2.0 * sp * sp, s1 = 2.0 * sp * cp; /* cos, sin of phi */
        double dx = ax * c1 + qx * s1 - bx, dy = ay * c1 + qy * s1 - by, dz = az * c1 + qz * s1 - bz;
        double t1 = uy[j] * 0.5 * (dx * dx + dy * dy + dz * dz); /* 1 - cos(theta) */
        double db = dx * bx + dy * by + dz * bz;
        double ex = dx - bx * db, ey = dy - by * db, ez = dz - bz * db;
        double lp = sqrt(ex * ex + ey * ey + ez * ez);
        double st2 = t1 * (2.0 - t1);
        double sin_t = sqrt(st2 > 0.0 ? st2 : 0.0);
        double f = lp > 0.0 ? sin_t / lp : 0.0, g = lp > 0.0 ? 1.0 - t1 : 1.0;
        double vx = bx * g + ex * f, vy = by * g + ey * f, vz = bz * g + ez * f;
        double il = 1.0 / sqrt(vx * vx + vy * vy + vz * vz);
        vx *= il, vy *= il, vz *= il;
        double den = nx * vx + ny * vy + nz * vz;
        double t = nd / den;
        int ok = (t > 0.0) & (t < INFINITY);
        wx[j] = vx, wy[j] = vy, wz[j] = vz;
        px[j] = xx + vx * t, py[j] = xy + vy * t, pz[j] = xz + vz * t;
        dist[j] = ok ? t : 0.0;
        pdf[j] = ok ? p : 0.0;
    }
}

/* The disk's first attempt: a box point, its direction, and whether it meets the disk (centre
 * c, unit normal nl, radius r); accepted lanes get the mixture density (solid_angle.c). */
PN_VECTOR_CLONES static void disk_lanes(const pn_sa_light *L, int n, const double *restrict wpx, const double *restrict wpy,
                                        const double *restrict wpz, double *restrict wx, double *restrict wy,
                                        double *restrict wz, double *restrict px, double *restrict py,
                                        double *restrict pz, double *restrict dist, double *restrict pdf) {
    const double xx = L->x.x, xy = L->x.y, xz = L->x.z;
    const double cx = L->v[0].x, cy = L->v[0].y, cz = L->v[0].z, nx = L->n.x, ny = L->n.y, nz = L->n.z;
    const double nd = nx * (cx - xx) + ny * (cy - xy) + nz * (cz - xz), r2 = L->r * L->r;
    const double q = L->u.disk.q, base = (1.0 - q) / L->omega, inv_area = 1.0 / L->area;
    for (int j = 0; j < n; ++j) {
        double dx = wpx[j] - xx, dy = wpy[j] - xy, dz = wpz[j] - xz;
        double il = 1.0 / sqrt(dx * dx + dy * dy + dz * dz);
        dx *= il, dy *= il, dz *= il;
        double den = nx * dx + ny * dy + nz * dz;
        double t = nd / den;
        double hx = xx + dx * t, hy = xy + dy * t, hz = xz + dz * t;
        double ox = hx - cx, oy = hy - cy, oz = hz - cz;
        int ok = (t > 0.0) & (t < INFINITY) & (ox * ox + oy * oy + oz * oz <= r2);
        double dens = base + (q > 0.0 ? q * inv_area * t * t / fabs(den) : 0.0);
        wx[j] = dx, wy[j] = dy, wz[j] = dz;
        px[j] = hx, py[j] = hy, pz[j] = hz;
        dist[j] = ok ? t : 0.0;
        pdf[j] = ok ? dens : 0.0;
    }
}

/* The area branch (fallback or switch) of a parallelogram (o, e1, e2) or triangle (v0, v1, v2;
 * Heitz's map, as solid_angle.c's sample_area): the point, its direction and distance, and the
 * exact solid-angle density of uniform area sampling, dist^2 / (area |cos_y|). */
PN_VECTOR_CLONES static void area_lanes(const pn_sa_light *L, int n, const double *restrict ux, const double *restrict uy,
                                        double *restrict wx, double *restrict wy, double *restrict wz,
                                        double *restrict px, double *restrict py, double *restrict pz,
                                        double *restrict dist, double *restrict pdf) {
    const int tri = L->kind == PN_SA_TRIANGLE;
    /* point = o + s e1 + t e2: parallelogram (s, t) = u; triangle o = v2, e1 = v0 - v2,
     * e2 = v1 - v2 with (s, t) = Heitz's barycentrics (b0, b1) of (v0, v1). */
    pn_vec3 o = tri ? L->v[2] : L->v[0];
    pn_vec3 e1 = tri ? pn_sub(L->v[0], L->v[2]) : L->v[1], e2 = tri ? pn_sub(L->v[1], L->v[2]) : L->v[2];
    pn_vec3 nl = pn_normalize(L->n);
    const double ox = o.x, oy = o.y, oz = o.z, ax = e1.x, ay = e1.y, az = e1.z, bx = e2.x, by = e2.y, bz = e2.z;
    const double xx = L->x.x, xy = L->x.y, xz = L->x.z, nx = nl.x, ny = nl.y, nz = nl.z, ia = 1.0 / L->area;
    for (int j = 0; j < n; ++j) {
        double s0 = ux[j], t0 = uy[j];
        int lower = s0 < t0;
        double b0 = lower ? 0.5 * s0 : s0 - 0.5 * t0, b1 = lower ? t0 - 0.5 * s0 : 0.5 * t0;
        double s = tri ? b0 : s0, t = tri ? b1 : t0;
        double yx = ox + s * ax + t * bx, yy = oy + s * ay + t * by, yz = oz + s * az + t * bz;
        double dx = yx - xx, dy = yy - xy, dz = yz - xz;
        double d2 = dx * dx + dy * dy + dz * dz, d = sqrt(d2), id = 1.0 / d;
        dx *= id, dy *= id, dz *= id;
        double acy = fabs(nx * dx + ny * dy + nz * dz);
        double p = ia * d2 / acy;
        px[j] = yx, py[j] = yy, pz[j] = yz;
        wx[j] = dx, wy[j] = dy, wz[j] = dz;
        int ok = (d > 0.0) & (acy > 0.0) & (p < INFINITY);
        dist[j] = ok ? d : 0.0;
        pdf[j] = ok ? p : 0.0;
    }
}

/* A lane done by the scalar sampler. */
static void scalar_lane(const pn_sa_light *L, int j, double ux, double uy, pn_rng *rng, double *wx, double *wy,
                        double *wz, double *yx, double *yy, double *yz, double *dist, double *pdf) {
    pn_sa_sample s;
    if (!pn_sa_light_sample(L, pn_v2(ux, uy), rng, &s)) s.pdf = 0.0, s.dist = 0.0, s.w = s.y = L->x;
    wx[j] = s.w.x, wy[j] = s.w.y, wz[j] = s.w.z;
    yx[j] = s.y.x, yy[j] = s.y.y, yz[j] = s.y.z;
    dist[j] = s.dist;
    pdf[j] = s.pdf;
}

int pn_sa_sample_block(const pn_sa_light *L, int n, const double *ux, const double *uy, pn_rng *rng, double *wx,
                       double *wy, double *wz, double *yx, double *yy, double *yz, double *dist, double *pdf) {
    int scalar = 0;
    /* Chunks of 64: the scratch stays on the stack whatever n the caller has. */
    for (int j0 = 0; j0 < n; j0 += 64) {
        int m = n - j0 < 64 ? n - j0 : 64;
        double xu[64], yv[64];
        unsigned char redo[64];
        const double *u0 = ux + j0, *u1 = uy + j0;
        double *Wx = wx + j0, *Wy = wy + j0, *Wz = wz + j0, *Yx = yx + j0, *Yy = yy + j0, *Yz = yz + j0;
        double *D = dist + j0, *P = pdf + j0;
        if (L->branch == PN_SA_AREA) {
            area_lanes(L, m, u0, u1, Wx, Wy, Wz, Yx, Yy, Yz, D, P);
            continue;
        }
        if (L->kind == PN_SA_TRIANGLE) {
            pn_vec3 nl = pn_normalize(L->n);
            tri_lanes(&L->u.tri, L->x, L->v[0], nl, m, u0, u1, Wx, Wy, Wz, Yx, Yy, Yz, D, P, 1.0 / L->omega);
            continue;
        }
        const pn_sph_rect *r = L->kind == PN_SA_DISK ? &L->u.disk.box : &L->u.para.sr;
        rect_lanes(r, m, u0, u1, xu, yv, redo);
        if (L->kind == PN_SA_PARALLELOGRAM) {
            rect_points(r, m, xu, yv, Wx, Wy, Wz, Yx, Yy, Yz, D);
            for (int j = 0; j < m; ++j) P[j] = 1.0 / L->omega;
            for (int j = 0; j < m; ++j)
                if (redo[j]) scalar_lane(L, j, u0[j], u1[j], NULL, Wx, Wy, Wz, Yx, Yy, Yz, D, P), scalar++;
            continue;
        }
        /* Disk: box points first (in Yx.. as scratch), then the hit test. */
        double bx[64], by[64], bz[64];
        rect_points(r, m, xu, yv, Wx, Wy, Wz, bx, by, bz, D);
        disk_lanes(L, m, bx, by, bz, Wx, Wy, Wz, Yx, Yy, Yz, D, P);
        for (int j = 0; j < m; ++j)
            if (redo[j] || !(P[j] > 0.0))
                scalar_lane(L, j, u0[j], u1[j], rng ? &rng[j0 + j] : NULL, Wx, Wy, Wz, Yx, Yy, Yz, D, P), scalar++;
    }
    return scalar;
}
