/* test_warps_chi2.c - every warp of sampling.h against its pdf by Pearson's chi-square test
 * (chi2.h), and mutation tests proving the harness has the power to reject wrong warps.
 *
 * False-alarm rate: the PASS cases form one Sidak family of N_PASS_CASES tests at family alpha
 * 0.01, so for correct warps the whole file fails with probability 0.01 per independent seed
 * choice. Seeds are fixed, so a given build gives the same verdicts every run; a failure after a
 * change means the warp or its pdf changed (or, with probability 1 %, that a seed change landed
 * on an unlucky draw - re-running with other seeds tells the two apart).
 * The mutation cases use the same per-test alpha: they must be rejected at the very threshold
 * the correct warps pass.
 *
 * Default run: 1e6 samples per warp (whole file ~1-2 s). `test_warps_chi2 --full` (ctest label
 * full) runs 1e7 samples per warp at a finer grid. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "chi2.h"
#include "penumbra/sampling/sampling.h"
#include "penumbra/util/stats.h"

static int g_full = 0; /* --full: 10x the samples, finer grid */

/* ---- 2D warps u -> point, with their pdf ---- */

typedef struct warp2 {
    pn_vec2 (*warp)(pn_vec2);
    double (*pdf)(pn_vec2);
    double scale; /* mutation: pdf x scale */
    int tilt;     /* mutation: pdf x 1.01 for x > 0, x 0.99 for x < 0 (integral unchanged) */
} warp2;

static pn_vec2 w2_sample(void *c, pn_rng *r) {
    const warp2 *w = c;
    double a = pn_rng_next(r);
    double b = pn_rng_next(r);
    return w->warp(pn_v2(a, b));
}

static double w2_pdf(void *c, pn_vec2 p) {
    const warp2 *w = c;
    double f = w->pdf(p) * w->scale;
    if (w->tilt) f *= p.x > 0.0 ? 1.01 : 0.99;
    return f;
}

static pn_vec2 disk_rej(void *c, pn_rng *r) { (void)c; return pn_sample_disk_rejection(r, NULL); }
static pn_vec2 disk_too_big(pn_vec2 u) { /* mutation: radius 1.05 reaches zero-pdf corners */
    pn_vec2 p = pn_sample_disk_polar(u);
    return pn_v2(1.05 * p.x, 1.05 * p.y);
}
static pn_vec2 shifted(pn_vec2 u) { return pn_v2(u.x * 1.2, u.y); } /* mutation: leaves [0,1] */
static double nan_pdf(pn_vec2 p) { return p.x > 0.9 ? NAN : 1.0; }

/* ---- 1D warps: x in [0,1] (y fixed), discrete events at x = i + 0.5 ---- */

typedef struct warp1 {
    double n;            /* power exponent */
    int use_max;         /* max of n+1 uniforms instead of inversion */
    pn_distrib1d *d;     /* or a discrete distribution ... */
    pn_alias *a;         /* ... sampled by alias table */
    int remap;           /* distrib1d: the point is (event + remapped u, 0.5); 2 = mutant, u itself */
} warp1;

static pn_vec2 w1_sample(void *c, pn_rng *r) {
    const warp1 *w = c;
    if (w->d && w->remap) {
        /* The light / triangle choice of light_sampler.h: event i and u remapped into its
         * interval. Jointly their density over [i, i+1) x [0,1) is pmf_i exactly when the pmf
         * is right AND the remapped u is uniform given the event. */
        double u = pn_rng_next(r), ur;
        int i = pn_distrib1d_sample(w->d, u, NULL, &ur);
        return pn_v2(i + (w->remap == 2 ? u : ur), 0.5);
    }
    if (w->d) return pn_v2(pn_distrib1d_sample(w->d, pn_rng_next(r), NULL, NULL) + 0.5, 0.5);
    if (w->a) return pn_v2(pn_alias_sample(w->a, pn_rng_next(r), NULL, NULL) + 0.5, 0.5);
    double x = w->use_max ? pn_sample_power_max(r, (int)w->n) : pn_sample_power(pn_rng_next(r), w->n);
    return pn_v2(x, 0.5);
}

static double w1_pdf(void *c, pn_vec2 p) {
    const warp1 *w = c;
    if (w->d) return pn_distrib1d_pmf(w->d, (int)floor(p.x));
    if (w->a) return pn_alias_pmf(w->a, (int)floor(p.x));
    return pn_power_pdf(p.x, w->n);
}

static pn_vec2 circle_sample(void *c, pn_rng *r) {
    (void)c;
    pn_vec2 d = pn_sample_circle_rejection(r, NULL);
    double phi = atan2(d.y, d.x);
    return pn_v2(phi < 0.0 ? phi + 2.0 * PN_PI : phi, 0.5);
}
static double circle_pdf(void *c, pn_vec2 p) { (void)c, (void)p; return 0.5 * PN_INV_PI; }

/* ---- directions ---- */

typedef enum dir_kind { D_SPHERE, D_SPHERE_REJ, D_HEMI, D_COSINE, D_CONE, D_COSINE_VS_UNIFORM } dir_kind;

typedef struct dirw {
    dir_kind kind;
    pn_cone cone;
    pn_vec3 axis, t, b; /* the cone's frame (tilted cones) */
} dirw;

static pn_vec3 to_world(const dirw *d, pn_vec3 l) {
    return pn_add(pn_add(pn_scale(d->t, l.x), pn_scale(d->b, l.y)), pn_scale(d->axis, l.z));
}

static pn_vec3 dir_sample(void *c, pn_rng *r) {
    const dirw *d = c;
    if (d->kind == D_SPHERE_REJ) return pn_sample_sphere_rejection(r, NULL);
    double a = pn_rng_next(r);
    double b = pn_rng_next(r);
    pn_vec2 u = pn_v2(a, b);
    switch (d->kind) {
    case D_SPHERE: return pn_sample_sphere(u);
    case D_HEMI: return pn_sample_hemisphere(u);
    case D_COSINE:
    case D_COSINE_VS_UNIFORM: return pn_sample_cosine_hemisphere(u);
    default: return to_world(d, pn_sample_cone(u, &d->cone));
    }
}

static double dir_pdf(void *c, pn_vec3 w) {
    const dirw *d = c;
    switch (d->kind) {
    case D_SPHERE:
    case D_SPHERE_REJ: return pn_sphere_pdf();
    case D_HEMI:
    case D_COSINE_VS_UNIFORM: return pn_hemisphere_pdf(w.z);
    case D_COSINE: return pn_cosine_hemisphere_pdf(w.z);
    default: {
        pn_vec3 l = pn_v3(pn_dot(w, d->t), pn_dot(w, d->b), pn_dot(w, d->axis));
        return pn_cone_pdf(&d->cone, l);
    }
    }
}

static void make_dirw(dirw *d, dir_kind k, pn_cone cone, pn_vec3 axis) {
    d->kind = k;
    d->cone = cone;
    d->axis = pn_normalize(axis);
    pn_basis(d->axis, &d->t, &d->b);
}

/* ---- the cases ---- */

typedef struct chi2_case {
    const char *name;
    pn_chi2_verdict expect;
} chi2_case;

/* Order matters only for the Sidak count: the PASS cases come first. */
enum {
    C_POWER_INV, C_POWER_INV_FRAC, C_POWER_MAX, C_DISTRIB1D, C_DISTRIB1D_REMAP, C_ALIAS,
    C_DISK_POLAR, C_DISK_CONCENTRIC, C_DISK_REJECTION,
    C_TRIANGLE, C_TRIANGLE_HEITZ, C_TRIANGLE_FOLD, C_PARALLELOGRAM,
    C_SPHERE, C_SPHERE_REJECTION, C_HEMISPHERE, C_COSINE,
    C_CONE_MID, C_CONE_WIDE, C_CONE_TINY, C_CONE_SMALL_TILTED, C_CIRCLE,
    N_PASS_CASES,
    M_DISK_NAIVE = N_PASS_CASES, M_TRIANGLE_NAIVE, M_DISK_TILT_1PCT, M_DISK_SCALED_1PCT,
    M_COSINE_VS_UNIFORM, M_ZERO_CELL, M_OUTSIDE, M_NAN_PDF, M_DISTRIB1D_NO_REMAP,
    N_CASES
};

static const chi2_case cases[N_CASES] = {
    [C_POWER_INV] = {"power n=2 inversion", PN_CHI2_PASS},
    [C_POWER_INV_FRAC] = {"power n=0.5 inversion", PN_CHI2_PASS},
    [C_POWER_MAX] = {"power n=3 max of uniforms", PN_CHI2_PASS},
    [C_DISTRIB1D] = {"distrib1d", PN_CHI2_PASS},
    [C_DISTRIB1D_REMAP] = {"distrib1d choice + remapped u", PN_CHI2_PASS},
    [C_ALIAS] = {"alias", PN_CHI2_PASS},
    [C_DISK_POLAR] = {"disk polar", PN_CHI2_PASS},
    [C_DISK_CONCENTRIC] = {"disk concentric", PN_CHI2_PASS},
    [C_DISK_REJECTION] = {"disk rejection", PN_CHI2_PASS},
    [C_TRIANGLE] = {"triangle conditional", PN_CHI2_PASS},
    [C_TRIANGLE_HEITZ] = {"triangle heitz", PN_CHI2_PASS},
    [C_TRIANGLE_FOLD] = {"triangle fold", PN_CHI2_PASS},
    [C_PARALLELOGRAM] = {"parallelogram", PN_CHI2_PASS},
    [C_SPHERE] = {"sphere", PN_CHI2_PASS},
    [C_SPHERE_REJECTION] = {"sphere rejection", PN_CHI2_PASS},
    [C_HEMISPHERE] = {"hemisphere uniform", PN_CHI2_PASS},
    [C_COSINE] = {"hemisphere cosine", PN_CHI2_PASS},
    [C_CONE_MID] = {"cone cos 0.5", PN_CHI2_PASS},
    [C_CONE_WIDE] = {"cone cos -0.5", PN_CHI2_PASS},
    [C_CONE_TINY] = {"cone sin^2 1e-20", PN_CHI2_PASS},
    [C_CONE_SMALL_TILTED] = {"cone sin^2 1e-4 tilted", PN_CHI2_PASS},
    [C_CIRCLE] = {"circle rejection", PN_CHI2_PASS},
    [M_DISK_NAIVE] = {"MUTANT disk naive r = u", PN_CHI2_REJECTED},
    [M_TRIANGLE_NAIVE] = {"MUTANT triangle independent u, v", PN_CHI2_REJECTED},
    [M_DISK_TILT_1PCT] = {"MUTANT disk pdf +-1 % by half", PN_CHI2_REJECTED},
    [M_DISK_SCALED_1PCT] = {"MUTANT disk pdf x 1.01", PN_CHI2_BAD_INTEGRAL},
    [M_COSINE_VS_UNIFORM] = {"MUTANT cosine samples vs uniform pdf", PN_CHI2_REJECTED},
    [M_ZERO_CELL] = {"MUTANT disk radius 1.05", PN_CHI2_ZERO_PDF_SAMPLE},
    [M_OUTSIDE] = {"MUTANT sample outside domain", PN_CHI2_OUTSIDE},
    [M_NAN_PDF] = {"MUTANT pdf NaN", PN_CHI2_BAD_PDF},
    [M_DISTRIB1D_NO_REMAP] = {"MUTANT distrib1d choice + u not remapped", PN_CHI2_REJECTED},
};

/* Weights with zeros and a wide dynamic range for the discrete cases. */
static const double k_weights[12] = {1.0, 0.0, 3.0, 0.5, 8.0, 0.0, 0.02, 2.0, 2.0, 5.5, 0.25, 1.0};

static void run_case(void **state) {
    int id = (int)(intptr_t)*state;
    const chi2_case *cc = &cases[id];
    pn_chi2_config cfg;
    pn_chi2_defaults(&cfg);
    cfg.name = cc->name;
    cfg.test_count = N_PASS_CASES;
    cfg.seed = 1000 + (uint64_t)id;
    cfg.samples = g_full ? 10000000 : 1000000;
    int grid = g_full ? 128 : 64;
    cfg.res_x = cfg.res_y = grid;

    warp2 w2 = {NULL, NULL, 1.0, 0};
    warp1 w1 = {0, 0, NULL, NULL, 0};
    pn_distrib1d dist = {0};
    pn_alias alias = {0};
    dirw dw;
    pn_chi2_dirs dirs = {dir_sample, dir_pdf, &dw, pn_v3(0, 0, 1), 2.0, {0, 0, 0}, {0, 0, 0}};
    pn_error err = {0};
    int use_w2 = 0, use_dirs = 0;

    switch (id) {
    case C_POWER_INV: case C_POWER_INV_FRAC: case C_POWER_MAX:
        w1.n = id == C_POWER_INV ? 2.0 : id == C_POWER_INV_FRAC ? 0.5 : 3.0;
        w1.use_max = id == C_POWER_MAX;
        cfg.sample = w1_sample, cfg.pdf = w1_pdf, cfg.ctx = &w1;
        cfg.x0 = 0, cfg.x1 = 1, cfg.y0 = 0, cfg.y1 = 1, cfg.res_x = 4 * grid, cfg.res_y = 1;
        break;
    case C_DISTRIB1D: case C_ALIAS:
        if (id == C_DISTRIB1D) assert_int_equal(pn_distrib1d_init(&dist, k_weights, 12, "w", &err), 0), w1.d = &dist;
        else assert_int_equal(pn_alias_init(&alias, k_weights, 12, "w", &err), 0), w1.a = &alias;
        cfg.sample = w1_sample, cfg.pdf = w1_pdf, cfg.ctx = &w1;
        cfg.x0 = 0, cfg.x1 = 12, cfg.y0 = 0, cfg.y1 = 1, cfg.res_x = 12, cfg.res_y = 1;
        break;
    case C_DISTRIB1D_REMAP: case M_DISTRIB1D_NO_REMAP:
        /* 16 cells per event, so a non-uniform remapped u shows within each event. The mutant
         * (u itself, not remapped) puts event i's samples in [i + cdf_i, i + cdf_i+1) only,
         * leaving most of each event's cells empty: the statistic must reject it. */
        assert_int_equal(pn_distrib1d_init(&dist, k_weights, 12, "w", &err), 0), w1.d = &dist;
        w1.remap = id == C_DISTRIB1D_REMAP ? 1 : 2;
        cfg.sample = w1_sample, cfg.pdf = w1_pdf, cfg.ctx = &w1;
        cfg.x0 = 0, cfg.x1 = 12, cfg.y0 = 0, cfg.y1 = 1, cfg.res_x = 12 * 16, cfg.res_y = 1;
        break;
    case C_DISK_POLAR: w2.warp = pn_sample_disk_polar, w2.pdf = pn_disk_pdf, use_w2 = 1; break;
    case C_DISK_CONCENTRIC: w2.warp = pn_sample_disk_concentric, w2.pdf = pn_disk_pdf, use_w2 = 1; break;
    case C_DISK_REJECTION:
        w2.pdf = pn_disk_pdf, use_w2 = 1;
        break;
    case C_TRIANGLE: w2.warp = pn_sample_triangle, w2.pdf = pn_triangle_pdf, use_w2 = 2; break;
    case C_TRIANGLE_HEITZ: w2.warp = pn_sample_triangle_heitz, w2.pdf = pn_triangle_pdf, use_w2 = 2; break;
    case C_TRIANGLE_FOLD: w2.warp = pn_sample_triangle_fold, w2.pdf = pn_triangle_pdf, use_w2 = 2; break;
    case C_PARALLELOGRAM: w2.warp = pn_sample_parallelogram, w2.pdf = pn_parallelogram_pdf, use_w2 = 2; break;
    case C_SPHERE: make_dirw(&dw, D_SPHERE, pn_cone_from_cos(0), pn_v3(0, 0, 1)), use_dirs = 1; break;
    case C_SPHERE_REJECTION: make_dirw(&dw, D_SPHERE_REJ, pn_cone_from_cos(0), pn_v3(0, 0, 1)), use_dirs = 1; break;
    case C_HEMISPHERE: make_dirw(&dw, D_HEMI, pn_cone_from_cos(0), pn_v3(0, 0, 1)), use_dirs = 1; break;
    case C_COSINE: make_dirw(&dw, D_COSINE, pn_cone_from_cos(0), pn_v3(0, 0, 1)), use_dirs = 1; break;
    /* Cones: the domain is 1.5x the cone (t up to 1.5 (1 - cos_max)), with a cell count in t
     * divisible by 3 so that the rim falls on a cell edge; samples beyond the rim would land in
     * zero-pdf cells. */
    case C_CONE_MID: case C_CONE_WIDE: case C_CONE_TINY: case C_CONE_SMALL_TILTED: {
        pn_cone c = id == C_CONE_MID ? pn_cone_from_cos(0.5)
                  : id == C_CONE_WIDE ? pn_cone_from_cos(-0.5)
                  : id == C_CONE_TINY ? pn_cone_from_sin2(1e-20) : pn_cone_from_sin2(1e-4);
        pn_vec3 axis = id == C_CONE_SMALL_TILTED ? pn_v3(1, 2, -3) : pn_v3(0, 0, 1);
        make_dirw(&dw, D_CONE, c, axis);
        dirs.axis = dw.axis;
        dirs.max_one_minus_cos = fmin(2.0, 1.5 * c.one_minus_cos_max);
        use_dirs = 1;
        cfg.res_x = id == C_CONE_WIDE ? 64 : 48 * (grid / 64); /* wide: the domain is the sphere */
        break;
    }
    case C_CIRCLE:
        cfg.sample = circle_sample, cfg.pdf = circle_pdf;
        cfg.x0 = 0, cfg.x1 = 2.0 * PN_PI, cfg.y0 = 0, cfg.y1 = 1, cfg.res_x = 4 * grid, cfg.res_y = 1;
        break;
    case M_DISK_NAIVE: w2.warp = pn_sample_disk_naive, w2.pdf = pn_disk_pdf, use_w2 = 1; break;
    case M_TRIANGLE_NAIVE: w2.warp = pn_sample_triangle_naive, w2.pdf = pn_triangle_pdf, use_w2 = 2; break;
    case M_DISK_TILT_1PCT:
        /* A 1 % density error that integrates to 1: only the statistic can see it. Its
         * noncentrality is N x 0.01^2 = 400 at N = 4e6, against dof ~200 (sd 20) on a 16x16
         * grid: rejected with probability ~1 at the Sidak threshold (~dof + 80). */
        w2.warp = pn_sample_disk_concentric, w2.pdf = pn_disk_pdf, w2.tilt = 1, use_w2 = 1;
        cfg.samples = 4000000, cfg.res_x = cfg.res_y = 16;
        break;
    case M_DISK_SCALED_1PCT: w2.warp = pn_sample_disk_polar, w2.pdf = pn_disk_pdf, w2.scale = 1.01, use_w2 = 1; break;
    case M_COSINE_VS_UNIFORM: make_dirw(&dw, D_COSINE_VS_UNIFORM, pn_cone_from_cos(0), pn_v3(0, 0, 1)), use_dirs = 1; break;
    case M_ZERO_CELL: w2.warp = disk_too_big, w2.pdf = pn_disk_pdf, use_w2 = 1; break;
    case M_OUTSIDE: w2.warp = shifted, w2.pdf = pn_parallelogram_pdf, use_w2 = 2; break;
    case M_NAN_PDF: w2.warp = pn_sample_parallelogram, w2.pdf = nan_pdf, use_w2 = 2; break;
    default: fail();
    }
    if (use_w2) {
        cfg.sample = id == C_DISK_REJECTION ? disk_rej : w2_sample;
        cfg.pdf = w2_pdf, cfg.ctx = &w2;
        if (use_w2 == 1) cfg.x0 = cfg.y0 = -1.0, cfg.x1 = cfg.y1 = 1.0;
        else cfg.x0 = cfg.y0 = 0.0, cfg.x1 = cfg.y1 = 1.0;
    }
    if (use_dirs) {
        if (dirs.max_one_minus_cos == 2.0 && id != C_CONE_WIDE) cfg.res_x = grid;
        cfg.res_y = grid / 2;
        pn_chi2_use_directions(&cfg, &dirs);
    }

    pn_chi2_result res;
    pn_chi2_run(&cfg, &res);
    print_message("%s\n", res.message);
    if (res.verdict != cc->expect) {
        print_error("%s: verdict %d, expected %d\n", cc->name, (int)res.verdict, (int)cc->expect);
        fail();
    }
    assert_int_equal(res.pass, cc->expect == PN_CHI2_PASS);
    if (cc->expect == PN_CHI2_PASS) {
        /* A good run must have used the grid: most cells in the statistic, pdf integral ~1. */
        assert_true(res.dof >= 8);
        assert_true(fabs(res.pdf_integral - 1.0) < 1e-4);
        assert_true(res.samples_drawn == cfg.samples);
    }
    pn_distrib1d_free(&dist);
    pn_alias_free(&alias);
}

/* The harness itself: its alpha is the Sidak one and its counts match what it was given. */
static void test_harness_bookkeeping(void **state) {
    (void)state;
    enum { NX = 8, NY = 4 };
    double obs[NX * NY], expct[NX * NY];
    warp2 w = {pn_sample_parallelogram, pn_parallelogram_pdf, 1.0, 0};
    pn_chi2_config cfg;
    pn_chi2_defaults(&cfg);
    cfg.sample = w2_sample, cfg.pdf = w2_pdf, cfg.ctx = &w;
    cfg.x0 = 0, cfg.x1 = 1, cfg.y0 = 0, cfg.y1 = 1, cfg.res_x = NX, cfg.res_y = NY;
    cfg.samples = 32000, cfg.test_count = 7, cfg.observed = obs, cfg.expected = expct;
    pn_chi2_result r;
    pn_chi2_run(&cfg, &r);
    assert_true(r.pass);
    assert_true(fabs(r.alpha - pn_sidak_alpha(0.01, 7)) < 1e-18);
    assert_int_equal(r.dof, NX * NY - 1);
    assert_int_equal(r.cells_pooled, 0);
    double so = 0, stat = 0;
    for (int k = 0; k < NX * NY; ++k) {
        assert_true(fabs(expct[k] - 1000.0) < 1e-9); /* uniform: 32000 / 32 exactly */
        so += obs[k];
        stat += (obs[k] - 1000.0) * (obs[k] - 1000.0) / 1000.0;
    }
    assert_true(so == 32000.0);
    assert_true(fabs(stat - r.statistic) < 1e-9 * stat);
    assert_true(fabs(r.p_value - pn_chi2_sf(stat, NX * NY - 1)) < 1e-15);
    /* Too few samples for any usable cell is a configuration error, not a pass. */
    cfg.samples = 20, cfg.observed = cfg.expected = NULL;
    pn_chi2_run(&cfg, &r);
    assert_int_equal(r.verdict, PN_CHI2_BAD_CONFIG);
    /* Pooling, counted by hand: p(x) = 3x^2 on 32 cells, N = 2000: cell i expects
     * 2000 (3i^2 + 3i + 1) / 32^3, below 5 for i <= 4 (3.72 at i = 4, 5.55 at i = 5); those 5
     * cells expect 2000 x 125 / 32768 = 7.6 together, so they form one pool: 28 cells, dof 27. */
    warp1 pw = {2.0, 0, NULL, NULL, 0};
    cfg.sample = w1_sample, cfg.pdf = w1_pdf, cfg.ctx = &pw;
    cfg.res_x = 32, cfg.res_y = 1, cfg.samples = 2000;
    pn_chi2_run(&cfg, &r);
    assert_int_equal(r.cells_pooled, 5);
    assert_int_equal(r.cells_used, 28);
    assert_int_equal(r.dof, 27);
}

int main(int argc, char **argv) {
    for (int i = 1; i < argc; ++i)
        if (!strcmp(argv[i], "--full")) g_full = 1;
    struct CMUnitTest tests[N_CASES + 1];
    for (int i = 0; i < N_CASES; ++i) {
        struct CMUnitTest t = cmocka_unit_test_prestate(run_case, (void *)(intptr_t)i);
        t.name = cases[i].name;
        tests[i] = t;
    }
    struct CMUnitTest b = cmocka_unit_test(test_harness_bookkeeping);
    tests[N_CASES] = b;
    return _cmocka_run_group_tests("warps_chi2", tests, N_CASES + 1, NULL, NULL);
}
