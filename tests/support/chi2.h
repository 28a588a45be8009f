/* chi2.h - Pearson chi-square goodness-of-fit test of a 2D warp against its pdf.
 *
 * The harness of Mitsuba 3 (src/python/python/chi2.py), in C and made reusable: draw N samples
 * from a warp, bin them on a res_x x res_y grid over a rectangular domain, compare with the
 * counts the claimed pdf predicts, and decide with a Sidak-corrected false-alarm rate. It
 * answers "does sample() produce the density pdf() says?", the property every unbiased
 * estimator f/p relies on.
 *
 * How a run decides, in order:
 *  1. Expected counts E_i = N x (integral of pdf over cell i), by adaptive tensor Gauss-Legendre
 *     quadrature (5x5 nodes per panel, panels split into quarters where the estimate does not
 *     settle; always at least min_depth splits so that a thin sliver of support is not missed).
 *     Measured: smooth pdfs integrate to 1 within 1e-15, a kink across cells (the cosine pdf's
 *     horizon about a tilted axis) 1e-9; a jump (a disk's rim in Cartesian coordinates) is
 *     resolved to panels of 1/2^max_depth of a cell: 2e-6 for the disk on 64x64 cells, 3e-5 for
 *     the triangle's diagonal, the worst case (nodes lie exactly on the jump and count in full).
 *     Either way the per-cell error is far below the sampling noise sqrt(E).
 *  2. FAIL (PN_CHI2_BAD_PDF) if the pdf returns a negative, infinite or NaN value at a node.
 *  3. FAIL (PN_CHI2_BAD_INTEGRAL) if |integral over the domain - 1| > integral_tol (1e-3): a pdf
 *     missing a factor, or a domain that does not cover the support.
 *  4. Sampling; FAIL AT ONCE (PN_CHI2_OUTSIDE) on a sample outside the domain or NaN, and
 *     (PN_CHI2_ZERO_PDF_SAMPLE) on a sample in a cell whose integrated pdf is exactly 0.
 *  5. Cells sorted by E; those with E < 5 (and more, until the pool reaches 5) pooled into one.
 *     Pearson statistic sum (O - E)^2 / E over the cells left, dof = cells - 1, p-value from
 *     pn_chi2_sf. E is NOT renormalised, so a pdf that is uniformly off also raises the statistic.
 *  6. PASS iff p >= alpha = pn_sidak_alpha(family_alpha, test_count): a family of test_count
 *     correct warps fails with probability family_alpha (0.01) in total.
 *
 * Choosing a parameterisation: the domain must contain the whole support, and pdf() must be the
 * density with respect to the domain's own measure dx dy. Points: (x, y) in a bounding box,
 * pdf = area density (0 outside the shape). Directions: (1 - cos theta, phi) about an axis has
 * measure dt dphi = d(solid angle), so pdf = solid-angle density, no Jacobian: use
 * pn_chi2_use_directions below, which does that and keeps tiny cones of directions resolved (t
 * is computed without cancellation). 1D warps: res_y = 1, the y coordinate constant. Discrete:
 * put event i at x = i + 0.5 on [0, n] x [0, 1], res_x = n, pdf = pmf(floor x).
 * Resolution: aim for E around 100-1000 per cell (e.g. 1e6 samples, 32x32 to 64x64 cells).
 *
 * Example (a solid-angle sampler; MyLight is yours):
 *     static pn_vec3 smp(void *c, pn_rng *r) { double u1 = pn_rng_next(r), u2 = pn_rng_next(r);
 *                                              return my_sample(c, pn_v2(u1, u2)); }
 *     static double pdf(void *c, pn_vec3 w) { return my_pdf(c, w); }
 *     pn_chi2_config cfg; pn_chi2_defaults(&cfg);
 *     pn_chi2_dirs d = {smp, pdf, &light, axis_to_light_centre, 2.0};
 *     pn_chi2_use_directions(&cfg, &d);
 *     cfg.name = "sph_tri grazing"; cfg.test_count = NUMBER_OF_CHI2_TESTS_IN_THIS_RUN;
 *     pn_chi2_result res;
 *     if (!pn_chi2_run(&cfg, &res)) { print_error("%s\n", res.message); fail(); }  (cmocka)
 */
#ifndef PN_CHI2_H
#define PN_CHI2_H

#include <stdint.h>

#include "penumbra/util/rng.h"
#include "penumbra/sampling/sampling.h"
#include "penumbra/util/vec.h"

/* One sample of the warp; take uniforms from rng (as many as needed: rejection warps work). */
typedef pn_vec2 (*pn_chi2_sample_fn)(void *ctx, pn_rng *rng);
/* Claimed density at p with respect to dx dy; 0 where the warp never samples. */
typedef double (*pn_chi2_pdf_fn)(void *ctx, pn_vec2 p);

typedef struct pn_chi2_config {
    const char *name;          /* names the warp in the message */
    pn_chi2_sample_fn sample;
    pn_chi2_pdf_fn pdf;
    void *ctx;                 /* passed to sample and pdf */
    double x0, x1, y0, y1;     /* the domain [x0,x1] x [y0,y1] */
    int res_x, res_y;          /* grid cells */
    int64_t samples;           /* N */
    uint64_t seed;             /* rng = pn_rng_make(pn_rng_key(seed, 0x63686932, 0)) */
    int test_count;            /* chi-square tests in this run (Sidak family size), >= 1 */
    double family_alpha;       /* family-wise false-alarm rate */
    double integral_tol;       /* allowed |integral - 1| */
    int min_depth, max_depth;  /* quadrature splits per cell: forced / at most */
    double *observed, *expected; /* optional, res_x * res_y each, cell (ix, iy) at iy*res_x+ix */
} pn_chi2_config;

/* Defaults: 64 x 64 cells, 1e6 samples, seed 1, test_count 1, family_alpha 0.01,
 * integral_tol 1e-3, min_depth 2, max_depth 7, domain and functions unset. */
void pn_chi2_defaults(pn_chi2_config *cfg);

typedef enum pn_chi2_verdict {
    PN_CHI2_PASS = 0,
    PN_CHI2_REJECTED,        /* p-value below alpha */
    PN_CHI2_ZERO_PDF_SAMPLE, /* a sample where the pdf integrates to 0 */
    PN_CHI2_OUTSIDE,         /* a sample outside the domain, or NaN */
    PN_CHI2_BAD_INTEGRAL,    /* pdf does not integrate to 1 over the domain */
    PN_CHI2_BAD_PDF,         /* pdf negative / inf / NaN somewhere */
    PN_CHI2_BAD_CONFIG       /* unusable configuration (resolution, too few samples, ...) */
} pn_chi2_verdict;

typedef struct pn_chi2_result {
    pn_chi2_verdict verdict;
    int pass;              /* verdict == PN_CHI2_PASS */
    double statistic;      /* Pearson chi^2 (0 if not reached) */
    int dof;
    double p_value;        /* 1 if not reached */
    double alpha;          /* per-test alpha after Sidak */
    double pdf_integral;   /* integral of the pdf over the domain */
    int cells_used;        /* cells in the statistic (pool counted once) */
    int cells_pooled;      /* cells merged into the pool */
    int64_t samples_drawn; /* < samples when it failed at once */
    char message[400];     /* one line: verdict and figures, or where it failed */
} pn_chi2_result;

/* Runs the test; returns res->pass. Allocates only res_x * res_y cells of scratch. */
int pn_chi2_run(const pn_chi2_config *cfg, pn_chi2_result *res);

/* ---- Directions: a warp to the unit sphere tested in (t = 1 - cos theta, phi) about axis ---- */
typedef pn_vec3 (*pn_chi2_dir_sample_fn)(void *ctx, pn_rng *rng);   /* unit direction */
typedef double (*pn_chi2_dir_pdf_fn)(void *ctx, pn_vec3 w);         /* per steradian */

typedef struct pn_chi2_dirs {
    pn_chi2_dir_sample_fn sample;
    pn_chi2_dir_pdf_fn pdf;
    void *ctx;
    pn_vec3 axis;             /* unit; theta is measured from it (e.g. toward the light) */
    double max_one_minus_cos; /* the domain is t in [0, this]: 2 = whole sphere, 1 = the
                                 hemisphere about axis; a small value zooms on a small light */
    pn_vec3 tangent_, bitangent_; /* filled in by pn_chi2_use_directions */
} pn_chi2_dirs;

/* Points cfg's sample/pdf/ctx/domain at dirs (which must outlive the run). Set res, samples,
 * test_count, name afterwards as usual. */
void pn_chi2_use_directions(pn_chi2_config *cfg, pn_chi2_dirs *dirs);
/* The (t, phi) coordinates of unit w in dirs' frame, phi in [0, 2 pi). */
pn_vec2 pn_chi2_dir_coords(const pn_chi2_dirs *dirs, pn_vec3 w);

#endif
