/* sampling.c - the warps of sampling.h. docs/sampling.md section 1 describes them; each
 * inverse is the forward map solved for u, written so that it loses no precision where the
 * forward map is well conditioned. */
#include "penumbra/sampling/sampling.h"

#include <math.h>
#include <stdlib.h>

#define PN_INV_2PI (0.5 * PN_INV_PI)

/* atan2 angle as a periodic u in [0, 1). */
static double angle_to_u(double y, double x) {
    double u = atan2(y, x) * PN_INV_2PI;
    if (u < 0.0) u += 1.0;
    return u < 1.0 ? u : 0.0; /* -tiny + 1 rounds to 1: the same angle as 0 */
}

static double clamp_u(double u) { return u < 0.0 ? 0.0 : (u < 1.0 ? u : PN_ONE_MINUS_EPSILON); }

/* ---- power function ---- */

double pn_sample_power(double u, double n) { return pow(u, 1.0 / (n + 1.0)); }

double pn_power_pdf(double x, double n) {
    if (!(x >= 0.0 && x <= 1.0)) return 0.0;
    return (n + 1.0) * pow(x, n);
}

double pn_invert_power(double x, double n) { return pow(x, n + 1.0); }

double pn_sample_power_max(pn_rng *rng, int n) {
    double m = pn_rng_next(rng);
    for (int i = 0; i < n; ++i) m = fmax(m, pn_rng_next(rng));
    return m;
}

/* ---- discrete distributions ---- */

/* Validates weights and returns their sum, or -1 with err set. */
static double check_weights(const double *w, int n, const char *what, pn_error *err) {
    if (!what) what = "weights";
    if (n < 1 || !w) {
        pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: need at least one weight, got %d", what, n);
        return -1.0;
    }
    double total = 0.0;
    for (int i = 0; i < n; ++i) {
        if (!(isfinite(w[i]) && w[i] >= 0.0)) {
            pn_error_set(err, PN_EXIT_BAD_INPUT, "%s[%d]: weight must be finite and >= 0, got %g",
                         what, i, w[i]);
            return -1.0;
        }
        total += w[i];
    }
    if (!(total > 0.0) || !isfinite(total)) {
        pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: weights must have a finite sum > 0, got %g",
                     what, total);
        return -1.0;
    }
    return total;
}

int pn_distrib1d_init(pn_distrib1d *d, const double *w, int n, const char *what, pn_error *err) {
    d->n = 0;
    d->cdf = d->pmf = NULL;
    double total = check_weights(w, n, what, err);
    if (total < 0.0) return -1;
    d->cdf = malloc(sizeof(double) * (size_t)(n + 1));
    d->pmf = malloc(sizeof(double) * (size_t)n);
    if (!d->cdf || !d->pmf) {
        pn_distrib1d_free(d);
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: out of memory", what ? what : "weights");
    }
    d->n = n;
    d->total = total;
    double run = 0.0;
    d->cdf[0] = 0.0;
    for (int i = 0; i < n; ++i) {
        d->pmf[i] = w[i] / total;
        run += w[i];
        d->cdf[i + 1] = run / total;
    }
    d->cdf[n] = 1.0; /* exact, so u < 1 always lands in some interval */
    return 0;
}

void pn_distrib1d_free(pn_distrib1d *d) {
    free(d->cdf);
    free(d->pmf);
    d->cdf = d->pmf = NULL;
    d->n = 0;
}

int pn_distrib1d_sample(const pn_distrib1d *d, double u, double *pmf, double *u_remap) {
    u = clamp_u(u);
    /* Largest i with cdf[i] <= u; then cdf[i+1] > u, so the interval is not empty. */
    int lo = 0, hi = d->n;
    while (hi - lo > 1) {
        int mid = lo + (hi - lo) / 2;
        if (d->cdf[mid] <= u) lo = mid;
        else hi = mid;
    }
    if (pmf) *pmf = d->pmf[lo];
    if (u_remap) *u_remap = clamp_u((u - d->cdf[lo]) / (d->cdf[lo + 1] - d->cdf[lo]));
    return lo;
}

double pn_distrib1d_pmf(const pn_distrib1d *d, int i) {
    return (i >= 0 && i < d->n) ? d->pmf[i] : 0.0;
}

int pn_alias_init(pn_alias *a, const double *w, int n, const char *what, pn_error *err) {
    a->n = 0;
    a->q = a->pmf = NULL;
    a->alias = NULL;
    double total = check_weights(w, n, what, err);
    if (total < 0.0) return -1;
    a->q = malloc(sizeof(double) * (size_t)n);
    a->pmf = malloc(sizeof(double) * (size_t)n);
    a->alias = malloc(sizeof(int) * (size_t)n);
    double *phat = malloc(sizeof(double) * (size_t)n);
    int *under = malloc(sizeof(int) * (size_t)n), *over = malloc(sizeof(int) * (size_t)n);
    if (!a->q || !a->pmf || !a->alias || !phat || !under || !over) {
        free(phat), free(under), free(over);
        pn_alias_free(a);
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: out of memory", what ? what : "weights");
    }
    a->n = n;
    a->total = total;
    int nu = 0, no = 0;
    for (int i = 0; i < n; ++i) {
        a->pmf[i] = w[i] / total;
        phat[i] = a->pmf[i] * n; /* bucket mass relative to the mean 1/n */
        a->alias[i] = i;
        if (phat[i] < 1.0) under[nu++] = i;
        else over[no++] = i;
    }
    /* Vose: fill each light bucket with its own mass and top it up from a heavy one. */
    while (nu > 0 && no > 0) {
        int un = under[--nu], ov = over[--no];
        a->q[un] = phat[un];
        a->alias[un] = ov;
        phat[ov] = (phat[ov] + phat[un]) - 1.0;
        if (phat[ov] < 1.0) under[nu++] = ov;
        else over[no++] = ov;
    }
    /* What is left is 1 up to rounding. A zero weight cannot be left over: the remaining masses
     * sum to their count, which a 0 among values below 1 cannot reach. */
    while (no > 0) a->q[over[--no]] = 1.0;
    while (nu > 0) a->q[under[--nu]] = 1.0;
    free(phat), free(under), free(over);
    return 0;
}

void pn_alias_free(pn_alias *a) {
    free(a->q);
    free(a->pmf);
    free(a->alias);
    a->q = a->pmf = NULL;
    a->alias = NULL;
    a->n = 0;
}

int pn_alias_sample(const pn_alias *a, double u, double *pmf, double *u_remap) {
    u = clamp_u(u);
    double un = u * a->n;
    int i = (int)un;
    if (i > a->n - 1) i = a->n - 1;
    double up = clamp_u(un - i);
    int k;
    double r;
    if (up < a->q[i]) {
        k = i;
        r = up / a->q[i];
    } else {
        k = a->alias[i];
        r = (up - a->q[i]) / (1.0 - a->q[i]);
    }
    if (pmf) *pmf = a->pmf[k];
    if (u_remap) *u_remap = clamp_u(r);
    return k;
}

double pn_alias_pmf(const pn_alias *a, int i) { return (i >= 0 && i < a->n) ? a->pmf[i] : 0.0; }

/* ---- unit disk ---- */

/* The concentric map puts u on the square's boundary at radius 1 + 1 ulp after rounding: such
 * rim points are accepted (slack 1e-12 in r^2) so that pdf(sample(u)) > 0 for every u. */
double pn_disk_pdf(pn_vec2 p) { return (p.x * p.x + p.y * p.y <= 1.0 + 1e-12) ? PN_INV_PI : 0.0; }

pn_vec2 pn_sample_disk_polar(pn_vec2 u) {
    double r = sqrt(u.x), phi = 2.0 * PN_PI * u.y;
    return pn_v2(r * cos(phi), r * sin(phi));
}

pn_vec2 pn_invert_disk_polar(pn_vec2 p) {
    return pn_v2(p.x * p.x + p.y * p.y, angle_to_u(p.y, p.x));
}

/* Shirley & Chiu 1997 in the form of pbrt-v4 SampleUniformDiskConcentric: the square [-1,1]^2
 * is cut into four triangles by its diagonals; concentric squares map to concentric circles. */
pn_vec2 pn_sample_disk_concentric(pn_vec2 u) {
    double ox = 2.0 * u.x - 1.0, oy = 2.0 * u.y - 1.0;
    if (ox == 0.0 && oy == 0.0) return pn_v2(0.0, 0.0);
    double r, theta;
    if (fabs(ox) > fabs(oy)) {
        r = ox;
        theta = 0.25 * PN_PI * (oy / ox);
    } else {
        r = oy;
        theta = 0.5 * PN_PI - 0.25 * PN_PI * (ox / oy);
    }
    return pn_v2(r * cos(theta), r * sin(theta));
}

/* Case |ox| > |oy| puts the point in the left/right quarter (|x| > |y|) with ox = +-r and
 * theta = atan(y/x); the other case mirrors it with x and y exchanged. */
pn_vec2 pn_invert_disk_concentric(pn_vec2 p) {
    double r = sqrt(p.x * p.x + p.y * p.y);
    if (r == 0.0) return pn_v2(0.5, 0.5);
    double ox, oy;
    if (fabs(p.x) > fabs(p.y)) {
        ox = copysign(r, p.x);
        oy = ox * (4.0 * PN_INV_PI) * atan(p.y / p.x);
    } else {
        oy = copysign(r, p.y);
        ox = oy * (4.0 * PN_INV_PI) * atan(p.x / p.y);
    }
    return pn_v2(clamp_u(0.5 * (ox + 1.0)), clamp_u(0.5 * (oy + 1.0)));
}

pn_vec2 pn_sample_disk_rejection(pn_rng *rng, int *tries) {
    int n = 0;
    double x, y;
    do {
        x = 1.0 - 2.0 * pn_rng_next(rng);
        y = 1.0 - 2.0 * pn_rng_next(rng);
        ++n;
    } while (x * x + y * y > 1.0);
    if (tries) *tries = n;
    return pn_v2(x, y);
}

pn_vec2 pn_sample_disk_naive(pn_vec2 u) {
    double r = u.x, phi = 2.0 * PN_PI * u.y; /* WRONG: r must be sqrt(u.x) */
    return pn_v2(r * cos(phi), r * sin(phi));
}

/* ---- triangle ---- */

double pn_triangle_pdf(pn_vec2 b) {
    return (b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0) ? 2.0 : 0.0;
}

/* The marginal of s = 1 - b0 is 2 s (the triangle's width grows linearly), inverted as sqrt;
 * given s, b1 is uniform on [0, s]. */
pn_vec2 pn_sample_triangle(pn_vec2 u) {
    double s = sqrt(u.x);
    return pn_v2(1.0 - s, u.y * s);
}

pn_vec2 pn_invert_triangle(pn_vec2 b) {
    double s = 1.0 - b.x;
    return pn_v2(clamp_u(s * s), s > 0.0 ? clamp_u(b.y / s) : 0.0);
}

/* Heitz 2019, listing 1 (also pbrt-v4 SampleUniformTriangle): the half u.x < u.y is sheared so
 * that b0 = u.x / 2, the other half symmetrically; both shears have unit Jacobian on a half. */
pn_vec2 pn_sample_triangle_heitz(pn_vec2 u) {
    double b0, b1;
    if (u.x < u.y) {
        b0 = 0.5 * u.x;
        b1 = u.y - b0;
    } else {
        b1 = 0.5 * u.y;
        b0 = u.x - b1;
    }
    return pn_v2(b0, b1);
}

/* u.x < u.y  <=>  b0 < b1, so the half is read off the barycentrics. */
pn_vec2 pn_invert_triangle_heitz(pn_vec2 b) {
    if (b.x < b.y) return pn_v2(clamp_u(2.0 * b.x), clamp_u(b.x + b.y));
    return pn_v2(clamp_u(b.x + b.y), clamp_u(2.0 * b.y));
}

pn_vec2 pn_sample_triangle_naive(pn_vec2 u) {
    return pn_v2(1.0 - u.x, u.y * u.x); /* WRONG: u.x must be replaced by sqrt(u.x) */
}

pn_vec2 pn_sample_triangle_fold(pn_vec2 u) {
    if (u.x + u.y > 1.0) return pn_v2(1.0 - u.x, 1.0 - u.y);
    return u;
}

double pn_parallelogram_pdf(pn_vec2 st) {
    return (st.x >= 0.0 && st.x <= 1.0 && st.y >= 0.0 && st.y <= 1.0) ? 1.0 : 0.0;
}

/* ---- directions ---- */

double pn_one_minus_cos(pn_vec3 w) {
    if (w.z > 0.0) return (w.x * w.x + w.y * w.y) / (1.0 + w.z);
    return 1.0 - w.z;
}

/* A direction from 1 - cos(theta) = t in [0, 2] and phi; sin^2 = t (2 - t) has no cancellation. */
static pn_vec3 dir_from_t_phi(double t, double u_phi) {
    double sin_t = sqrt(fmax(0.0, t * (2.0 - t)));
    double phi = 2.0 * PN_PI * u_phi;
    return pn_v3(sin_t * cos(phi), sin_t * sin(phi), 1.0 - t);
}

pn_vec3 pn_sample_sphere(pn_vec2 u) { return dir_from_t_phi(2.0 * u.x, u.y); }

pn_vec2 pn_invert_sphere(pn_vec3 w) {
    return pn_v2(clamp_u(0.5 * pn_one_minus_cos(w)), angle_to_u(w.y, w.x));
}

pn_vec3 pn_sample_sphere_rejection(pn_rng *rng, int *tries) {
    int n = 0;
    double x, y, z, r2;
    do {
        x = 1.0 - 2.0 * pn_rng_next(rng);
        y = 1.0 - 2.0 * pn_rng_next(rng);
        z = 1.0 - 2.0 * pn_rng_next(rng);
        r2 = x * x + y * y + z * z;
        ++n;
    } while (r2 > 1.0 || r2 == 0.0);
    if (tries) *tries = n;
    return pn_scale(pn_v3(x, y, z), 1.0 / sqrt(r2));
}

pn_cone pn_cone_from_cos(double cos_max) {
    pn_cone c = {cos_max, 1.0 - cos_max};
    return c;
}

pn_cone pn_cone_from_sin2(double sin2_max) {
    double cos_max = sqrt(fmax(0.0, 1.0 - sin2_max));
    pn_cone c = {cos_max, sin2_max / (1.0 + cos_max)};
    return c;
}

pn_vec3 pn_sample_cone(pn_vec2 u, const pn_cone *c) {
    return dir_from_t_phi(u.x * c->one_minus_cos_max, u.y);
}

pn_vec2 pn_invert_cone(pn_vec3 w, const pn_cone *c) {
    return pn_v2(clamp_u(pn_one_minus_cos(w) / c->one_minus_cos_max), angle_to_u(w.y, w.x));
}

double pn_cone_pdf(const pn_cone *c, pn_vec3 w) {
    /* A sample drawn at u.x just below 1 may round a few ulps past the rim: allow 1e-12. */
    if (pn_one_minus_cos(w) > c->one_minus_cos_max * (1.0 + 1e-12)) return 0.0;
    return PN_INV_2PI / c->one_minus_cos_max;
}

pn_vec3 pn_sample_hemisphere(pn_vec2 u) {
    double z = u.x, r = sqrt(fmax(0.0, (1.0 - z) * (1.0 + z)));
    double phi = 2.0 * PN_PI * u.y;
    return pn_v3(r * cos(phi), r * sin(phi), z);
}

pn_vec2 pn_invert_hemisphere(pn_vec3 w) { return pn_v2(clamp_u(w.z), angle_to_u(w.y, w.x)); }

double pn_hemisphere_pdf(double cos_theta) { return cos_theta >= 0.0 ? PN_INV_2PI : 0.0; }

pn_vec3 pn_sample_cosine_hemisphere(pn_vec2 u) {
    pn_vec2 d = pn_sample_disk_concentric(u);
    return pn_v3(d.x, d.y, sqrt(fmax(0.0, 1.0 - d.x * d.x - d.y * d.y)));
}

pn_vec2 pn_invert_cosine_hemisphere(pn_vec3 w) {
    return pn_invert_disk_concentric(pn_v2(w.x, w.y));
}

double pn_cosine_hemisphere_pdf(double cos_theta) {
    return cos_theta > 0.0 ? cos_theta * PN_INV_PI : 0.0;
}

pn_vec2 pn_sample_circle_rejection(pn_rng *rng, int *tries) {
    int n = 0;
    double x, y, r2;
    do {
        x = 1.0 - 2.0 * pn_rng_next(rng);
        y = 1.0 - 2.0 * pn_rng_next(rng);
        r2 = x * x + y * y;
        ++n;
    } while (r2 > 1.0 || r2 == 0.0);
    if (tries) *tries = n;
    double s = 1.0 / sqrt(r2);
    return pn_v2(x * s, y * s);
}
