/* cmp_gates.h - pass/fail decisions for image comparisons, on plain float arrays.
 *
 * No image library here: the comparison tool reads files with OpenImageIO and hands this
 * module interleaved float32 planes (nchan values per pixel, row-major), so every statistic
 * is unit-testable on synthetic arrays and fuzzable without file I/O.
 *
 * Statistical gates (see docs/compare.md for why these and not per-pixel tests):
 *   global      z_g = sum(x - r) / sqrt(sum V), per channel, Sidak over channels;
 *   block_max   max over blocks and channels of |z_b|, Sidak over the blocks tested;
 *   block_chi2  sum z_b^2 over blocks against chi^2 with #blocks dof, per channel;
 *   pixel_gross the fraction of pixels with |z_i| beyond the Sidak limit over all pixels.
 * V is the variance of the test mean (analytic mode) or of the difference of two means (mc
 * mode: V_ref + V_test), from the variance layer, or, with K batch renders, the empirical
 * variance over the renders of each sum (pixel, block, image), which also covers pixels that
 * are correlated; then each ratio is Student t with K-1 dof and is mapped to the normal score
 * with the same tail (pn_t_to_z), so one set of normal-theory thresholds serves both.
 *
 * Score form (analytic mode, variance layer or batch): a block's variance is taken at the
 * null, i.e. at the reference's mean, as V_b * R_b / X_b (X_b, R_b the block sums of test and
 * reference), assuming the variance of a sum grows in proportion to its mean, as it does for
 * shadow-ray counts. The plain ratio D_b / sqrt(V_b) is not calibrated for skewed integrands:
 * a block that by chance got few unoccluded samples has both a low sum and a low V_b, so its
 * |z| is inflated (measured: 75 % false alarms on a 16-spp penumbra; 0.5 % with the score
 * form). A block with no non-zero sample (X_b = 0, V_b = 0) borrows the variance-to-mean
 * ratio of its 3x3 block neighbourhood. The global variance is the sum of the blocks' (with a
 * batch: the batch's global variance, scaled by R / X the same way).
 *
 * Small counts (score form): the null variance V_b R_b / X_b is the scaled-Poisson model of a
 * block sum, X = w N with N ~ Poisson(lambda), w = V_b / X_b the variance-to-mean ratio (the
 * weight of one "hit" of a hit-or-miss estimator). Its normal approximation fails where the
 * expected count lambda_0 = R_b / w is small (skewness 1 / sqrt(lambda_0)): one lucky hit in a near-dark block of a
 * cosine-sampled render (lambda_0 = 0.016) scored |z| = 7.6. Such blocks (lambda_0 below
 * PN_CMP_POISSON_MAX) are scored by the exact Poisson tail of the observed count n = X_b / w,
 * P(N >= n) = P(n, lambda_0) or P(N <= n) = Q(n + 1, lambda_0) (regularised incomplete gamma,
 * continuous in n), mapped to the normal score with the same one-sided tail (0 when the smaller
 * tail exceeds 1/2): a valid, conservative p-value for discrete counts.
 *
 * Correlated pixels (a pattern shared by every pixel, opts.correlated): the blocks of one render
 * are not independent, so sum z_b^2 is not chi-square with #blocks dof (measured: p = 5e-29 on
 * an unbiased render). With a batch, each block's t (K - 1 dof) is still exact marginally, so
 * global and block_max (Sidak, valid for dependent two-sided normal or t scores) stay; the
 * chi-square is reported but not gated, and the report says why.
 *
 * Variance calibration (gate "variance", on unless opts.variance_check = 0): sum z_b^2 over the
 * blocks whose expected count is large (lambda_0 >= PN_CMP_VARCHECK_MIN, where z_b is close to
 * normal) against the LOWER tail of chi^2 with that many dof: a variance layer that over-states
 * the error (which only loosens every other gate) fails here by name. An under-stated variance
 * fails block_chi2's upper tail. Not applied with correlated pixels.
 *
 * Estimated variances (opts.var_dof > 0, e.g. K - 1 for a render of K replicates): each pixel's
 * variance is itself an estimate with var_dof degrees of freedom, so a ratio d / sqrt(v) is
 * Student t, not normal. A block whose variance comes mostly from one or two pixels (a
 * penumbra edge) has few dof, and one low variance estimate there gave |z| = 8.5 on an
 * unbiased Halton render of 8 replicates. Each sum's dof follow Welch-Satterthwaite,
 * nu = var_dof (sum v)^2 / sum v^2 (blocks; the image: (sum V_b)^2 / sum V_b^2 / nu_b), and its
 * t is mapped to the normal score with the same tail (pn_cmp_t_to_z), as for a batch.
 *
 * Rare events (opts.replicate_samples = M > 0 with var_dof = K - 1 and images.visible): in a
 * pixel whose visible fraction q of the unoccluded irradiance E0 = R / q is near 0 or 1, an
 * occlusion (or a glimpse of the light) is a rare event: with m = min(q, 1 - q) M < 1 it is
 * expected less than once per replicate, and when no replicate sees it their spread omits the
 * variance it carries, so the pixel's error is scored against the smooth part's variance alone
 * (measured: a row of pixels 0.01 inside soft_shadow's outer penumbra, 16 Halton points x 8
 * replicates, z 3-12 each, block z 8.5, on an unbiased render). There the test's variance is
 * floored by what the event contributes under the null: with m < 1 a replicate's M points see
 * the event's region (measure a = min(q, 1 - q)) at most once, N in {0, 1} with P(N = 1) = m,
 * which adds (E0 / M)^2 m (1 - m) to one replicate's variance, E0^2 a (1 - m) / (M K) to that
 * of the mean of K. The variance check leaves out the blocks the floor raised (it tests the
 * layer). */
#ifndef PN_CMP_GATES_H
#define PN_CMP_GATES_H

#ifdef __cplusplus
extern "C" {
#endif

#define PN_CMP_MAX_CHAN 4
#define PN_CMP_MAX_GATES 16
#define PN_CMP_POISSON_MAX 100.0  /* blocks with lambda_0 below this: exact Poisson tail */
#define PN_CMP_VARCHECK_MIN 50.0  /* blocks with lambda_0 at least this: variance check */

/* One decision, as reported: the statistic, the limit it is held to and the rule in words. */
typedef struct pn_gate {
    char name[24];  /* "global", "block_max", "block_chi2", "pixel_gross", "brightness", ... */
    int passed;
    double value;   /* the statistic (may be +inf) */
    double limit;   /* the threshold it is compared with */
    char rule[160]; /* e.g. "max |z_b| <= z*(0.01, 768 blocks x 3 ch)" */
} pn_gate;

typedef struct pn_gate_list {
    int n;
    pn_gate g[PN_CMP_MAX_GATES];
} pn_gate_list;

/* Appends a gate (ignored when the list is full). */
void pn_gate_add(pn_gate_list *list, const char *name, int passed, double value, double limit,
                 const char *rule_fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 6, 7)))
#endif
    ;
/* 1 when every gate in the list passed (an empty list passes). */
int pn_gates_passed(const pn_gate_list *list);

/* The images of one comparison. All planes share width x height x nchan layout. */
typedef struct pn_cmp_images {
    int width, height, nchan;
    const float *ref;      /* reference (exact in analytic mode) */
    const float *ref_var;  /* variance of the reference mean (mc mode), else NULL */
    const float *test;     /* test image; with a batch, the batch mean (pn_batch_mean) */
    const float *test_var; /* variance of the test mean; NULL when a batch is given */
    int nbatch;            /* K independent renders behind `test`, or 0 */
    const float *const *batch;
    const unsigned char *classes; /* per pixel class code (< PN_CMP_NCLASS) for attribution, or NULL */
    const float *visible;  /* per pixel visible fraction E / E0 (reference --visible-fraction), or NULL */
} pn_cmp_images;

/* Attribution (reported, not gated): the global statistics restricted to each class of pixels
 * (penumbra reference --classes): background, lit, penumbra, umbra, unlit, emitter. "+3 % in
 * penumbra pixels, lit pixels unbiased" points at visibility; "-1 % everywhere" at a pdf or a
 * normalisation. Variance as for the global gate (score form, or the batch's spread). */
#define PN_CMP_NCLASS 6
extern const char *const pn_cmp_class_names[PN_CMP_NCLASS];

typedef struct pn_stat_opts {
    int block;           /* block side, pixels (default 8) */
    double alpha_global; /* two-sided, over channels (0.01) */
    double alpha_block;  /* two-sided, over blocks x channels (0.01) */
    double p_chi2;       /* fail if the chi-square tail is below this, over channels (1e-3) */
    double alpha_pixel;  /* two-sided per-pixel limit over pixels x channels (0.01) */
    double gross_frac;   /* allowed fraction of pixels beyond it (0.0025) */
    int pixel_pool;      /* 1: per-pixel variance floored at its block's mean (default) */
    int score_form;      /* 1: analytic blocks use the variance under the null (default) */
    double det_rtol;     /* a sum whose variance is 0 must match within */
    double det_atol;     /*   rtol |sum ref| + atol * #pixels (1e-5, 1e-7) */
    int poisson_tail;    /* 1: small-count blocks by the exact Poisson tail (default) */
    int correlated;      /* 1: pixels share samples; block_chi2 and variance not gated (0) */
    int variance_check;  /* 1: the two-sided variance gate (default) */
    double alpha_var;    /* its alpha per tail, Sidak over channels (1e-3) */
    double var_dof;      /* dof of each test variance value (K - 1 for K replicates); 0: exact */
    double replicate_samples; /* samples per pixel of one replicate (rare-event floor); 0: off */
} pn_stat_opts;

void pn_stat_opts_default(pn_stat_opts *o);

typedef struct pn_chan_stats {
    double sum_d, sum_ref, var; /* sum(test - ref), sum(ref), variance of sum_d */
    double z;                   /* global normal score */
    double rel_bias, rel_stderr;/* sum_d / sum_ref and sqrt(var) / sum_ref (NaN if sum_ref 0) */
    int blocks_used;            /* blocks with a variance (or a mismatch) */
    double chi2, chi2_p;        /* sum of z_b^2 over those blocks, and its upper tail */
    double dof;                 /* dof of the global variance (0: exact, normal score) */
} pn_chan_stats;

typedef struct pn_stat_result {
    int nchan, dof;        /* dof: K - 1 with a batch, 0 for "normal" (variance layer) */
    pn_chan_stats chan[PN_CMP_MAX_CHAN];
    int nbx, nby;          /* block grid (partial blocks at the right/bottom included) */
    double *block_z;       /* nby * nbx * nchan normal scores (0 for zero-variance equal
                            * blocks); owned, freed by pn_stat_result_free */
    int worst_bx, worst_by, worst_c;
    double worst_z, worst_rel; /* block z of largest |z| and its relative bias sum_d/sum_ref */
    double worst_dof;          /* dof of that block's variance (0: exact, normal score) */
    double chi2_over_m;        /* sum of z_b^2 / blocks over all channels */
    double z_global_limit, z_block_limit, z_pixel_limit, chi2_p_limit;
    long npix, pix_tested;     /* pixel-channel values with a variance */
    long n_gross;              /* pixels with any channel beyond z_pixel_limit */
    long n_abs_z_gt3;          /* pixel-channel values with |z| > 3 (reported only) */
    long n_zero_var_mismatch;  /* pixel-channel values with no variance but a difference */
    double gross_fraction, mean_z, ks_d;
    double max_abs_z;
    int max_x, max_y, max_c;
    long poisson_blocks;       /* block-channels scored by the exact Poisson tail */
    long floored;              /* pixel-channels whose variance the rare-event floor raised */
    int have_classes;
    long class_pixels[PN_CMP_NCLASS];
    pn_chan_stats cls[PN_CMP_NCLASS][PN_CMP_MAX_CHAN]; /* sum_d, sum_ref, var, z, rel_* only */
    int var_blocks, var_chan;  /* blocks in the variance check, of its worst channel */
    double var_chi2, var_p;    /* their sum z_b^2 and its lower tail P(chi2_dof <= sum) */
    double var_ratio;          /* sum z_b^2 / var_blocks: ~1 when the variance is calibrated */
    double var_p_limit;
} pn_stat_result;

/* Computes every statistic and appends the four gates to `gates` (if not NULL). Returns 0, or
 * -1 on a bad argument / out of memory (message in err, if not NULL). */
int pn_stat_eval(const pn_cmp_images *im, const pn_stat_opts *opts, pn_stat_result *res,
                 pn_gate_list *gates, char *err, int errlen);
void pn_stat_result_free(pn_stat_result *res);

/* Normal score of a scaled-Poisson count n >= 0 under Poisson(lam) (see above). */
double pn_cmp_poisson_z(double n, double lam);

/* mean[i] = (1/K) sum_k batch[k][i] for n values. */
void pn_batch_mean(const float *const *batch, int k, long n, float *mean);

/* Always-reported error figures over n values (every channel). */
typedef struct pn_metrics {
    double relmse, eps_relmse; /* mean (x-r)^2 / (r^2 + eps) */
    double smape, eps_smape;   /* mean 2|x-r| / (|x| + |r| + eps) */
} pn_metrics;
void pn_metrics_eval(const float *ref, const float *test, long n, double eps_relmse,
                     double eps_smape, pn_metrics *out);

#ifdef __cplusplus
}
#endif
#endif
