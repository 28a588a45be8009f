/* chi2.c - Pearson chi-square goodness-of-fit test of a 2D warp against its pdf (see chi2.h for
 * what the test decides and why). */
#include "chi2.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "penumbra/util/stats.h"

#define PN_CHI2_MIN_EXPECTED 5.0
/* Samples this far outside the domain (relative to its width) are rounding at a rim, binned in
 * the edge cell rather than reported as outside. */
#define PN_CHI2_EDGE_SLACK 1e-9

void pn_chi2_defaults(pn_chi2_config *cfg) {
    pn_chi2_config c = {0};
    c.name = "warp";
    c.res_x = c.res_y = 64;
    c.samples = 1000000;
    c.seed = 1;
    c.test_count = 1;
    c.family_alpha = 0.01;
    c.integral_tol = 1e-3;
    c.min_depth = 2;
    c.max_depth = 7;
    *cfg = c;
}

/* ---- per-cell integration of the pdf ---- */

/* 5-point Gauss-Legendre on [-1, 1]: exact for polynomials of degree 9. */
static const double gl_node[5] = {-0.906179845938663992797627, -0.538469310105683091036314, 0.0,
                                  0.538469310105683091036314, 0.906179845938663992797627};
static const double gl_weight[5] = {0.236926885056189087514264, 0.478628670499366468041292,
                                    0.568888888888888888888889, 0.478628670499366468041292,
                                    0.236926885056189087514264};

typedef struct quad {
    const pn_chi2_config *cfg;
    int bad;          /* a node returned a value that is not a density */
    pn_vec2 bad_at;
    double bad_value;
} quad;

static double gl_panel(quad *q, double x0, double x1, double y0, double y1) {
    double cx = 0.5 * (x0 + x1), hx = 0.5 * (x1 - x0);
    double cy = 0.5 * (y0 + y1), hy = 0.5 * (y1 - y0);
    double sum = 0.0;
    for (int j = 0; j < 5; ++j) {
        double row = 0.0;
        for (int i = 0; i < 5; ++i) {
            pn_vec2 p = pn_v2(cx + hx * gl_node[i], cy + hy * gl_node[j]);
            double f = q->cfg->pdf(q->cfg->ctx, p);
            if (!(f >= 0.0 && isfinite(f))) {
                if (!q->bad) q->bad = 1, q->bad_at = p, q->bad_value = f;
                f = 0.0;
            }
            row += gl_weight[i] * f;
        }
        sum += gl_weight[j] * row;
    }
    return sum * hx * hy;
}

/* Integral over a panel whose own estimate is `whole`: compare with the sum over its quarters
 * and split further where they disagree by more than tol (tol shrinks with the area). */
static double adapt(quad *q, double x0, double x1, double y0, double y1, double whole,
                    double tol, int depth) {
    double xm = 0.5 * (x0 + x1), ym = 0.5 * (y0 + y1);
    double p[4] = {gl_panel(q, x0, xm, y0, ym), gl_panel(q, xm, x1, y0, ym),
                   gl_panel(q, x0, xm, ym, y1), gl_panel(q, xm, x1, ym, y1)};
    double sum = p[0] + p[1] + p[2] + p[3];
    ++depth;
    if (depth >= q->cfg->max_depth ||
        (depth >= q->cfg->min_depth && fabs(sum - whole) <= tol))
        return sum;
    tol *= 0.25;
    return adapt(q, x0, xm, y0, ym, p[0], tol, depth) + adapt(q, xm, x1, y0, ym, p[1], tol, depth) +
           adapt(q, x0, xm, ym, y1, p[2], tol, depth) + adapt(q, xm, x1, ym, y1, p[3], tol, depth);
}

/* ---- pooling and the statistic ---- */

typedef struct cell { double e, o; } cell;

static int cmp_cell(const void *a, const void *b) {
    double x = ((const cell *)a)->e, y = ((const cell *)b)->e;
    return (x > y) - (x < y);
}

static void finish_message(pn_chi2_result *r, const char *name, const char *what) {
    snprintf(r->message, sizeof r->message,
             "chi2 %s: %s: chi2 = %.6g, dof = %d, p = %.4g (alpha %.3g), pdf integral %.9f, "
             "%d cells (%d pooled)",
             name, what, r->statistic, r->dof, r->p_value, r->alpha, r->pdf_integral,
             r->cells_used, r->cells_pooled);
}

static int fail(pn_chi2_result *r, pn_chi2_verdict v) {
    r->verdict = v;
    r->pass = 0;
    return 0;
}

int pn_chi2_run(const pn_chi2_config *cfg, pn_chi2_result *r) {
    pn_chi2_result z = {0};
    *r = z;
    r->p_value = 1.0;
    const char *name = cfg->name ? cfg->name : "warp";
    int nx = cfg->res_x, ny = cfg->res_y;
    double wx = cfg->x1 - cfg->x0, wy = cfg->y1 - cfg->y0;
    r->alpha = pn_sidak_alpha(cfg->family_alpha > 0.0 ? cfg->family_alpha : 0.01,
                              cfg->test_count > 0 ? cfg->test_count : 1);
    if (!cfg->sample || !cfg->pdf || nx < 1 || ny < 1 || nx * ny < 2 || !(wx > 0.0) ||
        !(wy > 0.0) || cfg->samples < 1 || cfg->max_depth < cfg->min_depth) {
        snprintf(r->message, sizeof r->message,
                 "chi2 %s: bad configuration (functions, %d x %d cells, domain %g x %g, %lld "
                 "samples, depth %d..%d)",
                 name, nx, ny, wx, wy, (long long)cfg->samples, cfg->min_depth, cfg->max_depth);
        return fail(r, PN_CHI2_BAD_CONFIG);
    }
    size_t ncell = (size_t)nx * (size_t)ny;
    double *integ = malloc(sizeof(double) * ncell);
    double *obs = calloc(ncell, sizeof(double));
    cell *cells = malloc(sizeof(cell) * ncell);
    if (!integ || !obs || !cells) {
        free(integ), free(obs), free(cells);
        snprintf(r->message, sizeof r->message, "chi2 %s: out of memory", name);
        return fail(r, PN_CHI2_BAD_CONFIG);
    }

    /* 1-3: the pdf, cell by cell. */
    quad q = {cfg, 0, {0, 0}, 0};
    double cw = wx / nx, ch = wy / ny, total = 0.0;
    double tol = 1e-10 / (double)ncell;
    for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) {
            double x0 = cfg->x0 + ix * cw, x1 = ix + 1 == nx ? cfg->x1 : x0 + cw;
            double y0 = cfg->y0 + iy * ch, y1 = iy + 1 == ny ? cfg->y1 : y0 + ch;
            double v = adapt(&q, x0, x1, y0, y1, gl_panel(&q, x0, x1, y0, y1), tol, 0);
            integ[(size_t)iy * nx + ix] = v;
            total += v;
        }
    r->pdf_integral = total;
    int ok = 1;
    if (q.bad) {
        snprintf(r->message, sizeof r->message, "chi2 %s: FAIL: pdf(%.17g, %.17g) = %g is not a "
                 "finite density >= 0", name, q.bad_at.x, q.bad_at.y, q.bad_value);
        ok = fail(r, PN_CHI2_BAD_PDF);
    } else if (!(fabs(total - 1.0) <= cfg->integral_tol)) {
        snprintf(r->message, sizeof r->message, "chi2 %s: FAIL: the pdf integrates to %.9f over "
                 "the domain, not 1 (tolerance %g)", name, total, cfg->integral_tol);
        ok = fail(r, PN_CHI2_BAD_INTEGRAL);
    }

    /* 4: the samples. */
    pn_rng rng = pn_rng_make(pn_rng_key(cfg->seed, 0x63686932, 0));
    for (int64_t s = 0; ok && s < cfg->samples; ++s) {
        pn_vec2 p = cfg->sample(cfg->ctx, &rng);
        r->samples_drawn = s + 1;
        double fx = (p.x - cfg->x0) / wx, fy = (p.y - cfg->y0) / wy;
        if (!(fx >= -PN_CHI2_EDGE_SLACK && fx <= 1.0 + PN_CHI2_EDGE_SLACK &&
              fy >= -PN_CHI2_EDGE_SLACK && fy <= 1.0 + PN_CHI2_EDGE_SLACK)) {
            snprintf(r->message, sizeof r->message, "chi2 %s: FAIL: sample %lld = (%.17g, "
                     "%.17g) is outside the domain [%g, %g] x [%g, %g]", name, (long long)s,
                     p.x, p.y, cfg->x0, cfg->x1, cfg->y0, cfg->y1);
            ok = fail(r, PN_CHI2_OUTSIDE);
            break;
        }
        int ix = (int)(fx * nx), iy = (int)(fy * ny);
        ix = ix < 0 ? 0 : (ix >= nx ? nx - 1 : ix);
        iy = iy < 0 ? 0 : (iy >= ny ? ny - 1 : iy);
        size_t k = (size_t)iy * nx + ix;
        if (integ[k] == 0.0) {
            snprintf(r->message, sizeof r->message, "chi2 %s: FAIL: sample %lld = (%.17g, "
                     "%.17g) lies in cell (%d, %d) where the pdf integrates to 0", name,
                     (long long)s, p.x, p.y, ix, iy);
            ok = fail(r, PN_CHI2_ZERO_PDF_SAMPLE);
            break;
        }
        obs[k] += 1.0;
    }

    /* 5: pool the small cells (smallest first) and sum. */
    double n = (double)cfg->samples;
    if (ok) {
        size_t m = 0;
        for (size_t k = 0; k < ncell; ++k)
            if (integ[k] > 0.0) cells[m].e = n * integ[k], cells[m++].o = obs[k];
        qsort(cells, m, sizeof(cell), cmp_cell);
        double pool_e = 0.0, pool_o = 0.0, stat = 0.0;
        int used = 0, pooled = 0;
        for (size_t k = 0; k < m; ++k) {
            if (cells[k].e < PN_CHI2_MIN_EXPECTED ||
                (pooled > 0 && pool_e < PN_CHI2_MIN_EXPECTED)) {
                pool_e += cells[k].e, pool_o += cells[k].o, ++pooled;
                continue;
            }
            double d = cells[k].o - cells[k].e;
            stat += d * d / cells[k].e;
            ++used;
        }
        if (pooled > 0) {
            double d = pool_o - pool_e;
            stat += d * d / pool_e;
            ++used;
        }
        r->statistic = stat;
        r->cells_used = used;
        r->cells_pooled = pooled;
        r->dof = used - 1;
        if (r->dof < 1 || (pooled > 0 && pool_e < PN_CHI2_MIN_EXPECTED)) {
            snprintf(r->message, sizeof r->message, "chi2 %s: bad configuration: %d usable "
                     "cells (pool expects %.3g): more samples or fewer cells", name, used, pool_e);
            ok = fail(r, PN_CHI2_BAD_CONFIG);
        } else {
            r->p_value = pn_chi2_sf(stat, r->dof);
            r->verdict = r->p_value >= r->alpha ? PN_CHI2_PASS : PN_CHI2_REJECTED;
            r->pass = r->verdict == PN_CHI2_PASS;
            finish_message(r, name, r->pass ? "PASS" : "FAIL: rejected");
        }
    }
    if (cfg->observed)
        for (size_t k = 0; k < ncell; ++k) cfg->observed[k] = obs[k];
    if (cfg->expected)
        for (size_t k = 0; k < ncell; ++k) cfg->expected[k] = n * integ[k];
    free(integ), free(obs), free(cells);
    return r->pass;
}

/* ---- directions ---- */

pn_vec2 pn_chi2_dir_coords(const pn_chi2_dirs *d, pn_vec3 w) {
    double lx = pn_dot(w, d->tangent_), ly = pn_dot(w, d->bitangent_), lz = pn_dot(w, d->axis);
    double t = pn_one_minus_cos(pn_v3(lx, ly, lz));
    double phi = atan2(ly, lx);
    if (phi < 0.0) phi += 2.0 * PN_PI;
    if (phi >= 2.0 * PN_PI) phi = 0.0;
    return pn_v2(t, phi);
}

static pn_vec2 dir_sample(void *ctx, pn_rng *rng) {
    pn_chi2_dirs *d = ctx;
    return pn_chi2_dir_coords(d, d->sample(d->ctx, rng));
}

static double dir_pdf(void *ctx, pn_vec2 p) {
    pn_chi2_dirs *d = ctx;
    double t = p.x, s = sqrt(fmax(0.0, t * (2.0 - t)));
    pn_vec3 w = pn_scale(d->axis, 1.0 - t);
    w = pn_madd(w, d->tangent_, s * cos(p.y));
    w = pn_madd(w, d->bitangent_, s * sin(p.y));
    return d->pdf(d->ctx, w);
}

void pn_chi2_use_directions(pn_chi2_config *cfg, pn_chi2_dirs *d) {
    pn_basis(d->axis, &d->tangent_, &d->bitangent_);
    cfg->sample = dir_sample;
    cfg->pdf = dir_pdf;
    cfg->ctx = d;
    cfg->x0 = 0.0;
    cfg->x1 = d->max_one_minus_cos;
    cfg->y0 = 0.0;
    cfg->y1 = 2.0 * PN_PI;
}
