/* cmp_gates.c - statistical gates of a Monte Carlo image against a reference; see cmp_gates.h. */
#include "cmp_gates.h"

#include "cmp_stats.h"
#include "penumbra/util/stats.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void pn_gate_add(pn_gate_list *list, const char *name, int passed, double value, double limit,
                 const char *rule_fmt, ...)
{
    if (!list || list->n >= PN_CMP_MAX_GATES) return;
    pn_gate *g = &list->g[list->n++];
    snprintf(g->name, sizeof g->name, "%s", name);
    g->passed = passed;
    g->value = value;
    g->limit = limit;
    va_list ap;
    va_start(ap, rule_fmt);
    vsnprintf(g->rule, sizeof g->rule, rule_fmt, ap);
    va_end(ap);
}

int pn_gates_passed(const pn_gate_list *list)
{
    for (int i = 0; i < list->n; i++)
        if (!list->g[i].passed) return 0;
    return 1;
}

const char *const pn_cmp_class_names[PN_CMP_NCLASS] = {"background", "lit", "penumbra",
                                                        "umbra", "unlit", "emitter"};

void pn_stat_opts_default(pn_stat_opts *o)
{
    o->block = 8;
    o->alpha_global = 0.01;
    o->alpha_block = 0.01;
    o->p_chi2 = 1e-3;
    o->alpha_pixel = 0.01;
    o->gross_frac = 0.0025;
    o->pixel_pool = 1;
    o->score_form = 1;
    o->det_rtol = 1e-5;
    o->det_atol = 1e-7;
    o->poisson_tail = 1;
    o->var_dof = 0.0;
    o->replicate_samples = 0.0;
    o->correlated = 0;
    o->variance_check = 1;
    o->alpha_var = 1e-3;
}

void pn_batch_mean(const float *const *batch, int k, long n, float *mean)
{
    for (long i = 0; i < n; i++) {
        double s = 0.0;
        for (int j = 0; j < k; j++) s += batch[j][i];
        mean[i] = (float)(s / k);
    }
}

/* Normal score of a sum of differences d with variance v over npix pixels. A sum without
 * variance is a deterministic comparison: equal within the tolerance gives 0 and sets
 * *exact (it carries no information for the chi-square), different gives +-inf. */
static double sum_z(double d, double v, double r, long npix, double dof, const pn_stat_opts *o,
                    int *exact)
{
    *exact = 0;
    if (v > 0.0) {
        double t = d / sqrt(v);
        return dof > 0 ? pn_cmp_t_to_z(t, dof) : t;
    }
    if (fabs(d) <= o->det_rtol * fabs(r) + o->det_atol * (double)npix) {
        *exact = 1;
        return 0.0;
    }
    return d > 0.0 ? INFINITY : -INFINITY;
}

/* Unbiased variance of the mean of k values x[0], x[stride], ... */
static double var_of_mean(const float *const *batch, int k, long idx)
{
    double m = 0.0, s = 0.0;
    for (int j = 0; j < k; j++) m += batch[j][idx];
    m /= k;
    for (int j = 0; j < k; j++) {
        double e = batch[j][idx] - m;
        s += e * e;
    }
    return s / ((double)(k - 1) * k);
}

static double var_of_mean_d(const double *x, int k)
{
    double m = 0.0, s = 0.0;
    for (int j = 0; j < k; j++) m += x[j];
    m /= k;
    for (int j = 0; j < k; j++) s += (x[j] - m) * (x[j] - m);
    return s / ((double)(k - 1) * k);
}

/* The test's variance of pixel-channel idx, floored where a rare visibility event is expected
 * less than once per replicate (cmp_gates.h, "Rare events"). */
static double test_var_at(const pn_cmp_images *im, const pn_stat_opts *o, long idx)
{
    double v = im->test_var[idx];
    if (!im->visible || o->replicate_samples <= 0.0 || o->var_dof <= 0.0) return v;
    double q = im->visible[idx / im->nchan], r = im->ref[idx];
    if (!(q > 0.0 && q < 1.0) || !(r > 0.0)) return v;
    double a = q < 1.0 - q ? q : 1.0 - q, m = a * o->replicate_samples;
    if (m >= 1.0) return v;
    /* m < 1: a replicate's M points see the event's region (measure a) at most once, N in
     * {0, 1} with P(N = 1) = m, so it adds (E0 / M)^2 m (1 - m) to one replicate's variance;
     * over the mean of K replicates, E0^2 a (1 - m) / (M K). */
    double e0 = r / q, k = o->var_dof + 1.0;
    double floor = e0 * e0 * a * (1.0 - m) / (o->replicate_samples * k);
    return floor > v ? floor : v;
}

/* Variance of one pixel-channel difference: from the layers, or from the batch. */
static double pixel_var(const pn_cmp_images *im, const pn_stat_opts *o, long idx)
{
    double v = im->ref_var ? im->ref_var[idx] : 0.0;
    if (im->nbatch > 0) return v + var_of_mean(im->batch, im->nbatch, idx);
    return v + test_var_at(im, o, idx);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Kolmogorov-Smirnov distance of the sample z[0..n-1] (sorted in place) from N(0,1). */
static double ks_distance(double *z, long n)
{
    if (n == 0) return 0.0;
    qsort(z, (size_t)n, sizeof *z, cmp_double);
    double d = 0.0;
    for (long i = 0; i < n; i++) {
        double f = pn_normal_cdf(z[i]);
        double lo = f - (double)i / n, hi = (double)(i + 1) / n - f;
        if (lo > d) d = lo;
        if (hi > d) d = hi;
    }
    return d;
}

typedef struct block_acc {
    double *d, *r;            /* per block x channel: sums of difference and reference */
    double *v;                /* variance of the block's sum of differences */
    double *vpix, *vref;      /* sums of the pixel variances and of the reference's */
    long *n;                  /* pixels per block */
    double *run;              /* per block x channel x run: sums of each batch render */
    double *lam, *nobs;       /* expected and observed scaled-Poisson counts (score form), or
                               * lam = -1 where the block is scored by the normal */
    double *vt2;              /* sums of the squared test variances (opts.var_dof) */
    double *nu;               /* effective dof of each block's variance, 0: exact (normal) */
    long *nfloor;             /* pixel-channels of each block raised by the rare-event floor */
} block_acc;

/* Welch-Satterthwaite (opts.var_dof): a sum of variance estimates v_i, each with dof nu_i, has
 * about (sum v_i)^2 / sum(v_i^2 / nu_i) dof. Here the test's pixel variances carry var_dof each
 * and the reference's (mc mode) are taken as exact: nu = var_dof (sum v)^2 / sum v_test^2. */
static double ws_dof(double v, double vt2, const pn_stat_opts *o)
{
    return o->var_dof > 0.0 && vt2 > 0.0 && v > 0.0 ? o->var_dof * v * v / vt2 : 0.0;
}

static int check_args(const pn_cmp_images *im, const pn_stat_opts *o, char *err, int errlen)
{
    const char *why = NULL;
    if (im->width <= 0 || im->height <= 0) why = "empty image";
    else if (im->nchan < 1 || im->nchan > PN_CMP_MAX_CHAN) why = "channel count out of range";
    else if (!im->ref || !im->test) why = "missing image";
    else if (im->nbatch == 0 && !im->test_var) why = "no variance for the test image";
    else if (im->nbatch == 1 || (im->nbatch > 1 && !im->batch)) why = "a batch needs K >= 2";
    else if (o->block < 1) why = "block size must be >= 1";
    if (why && err) snprintf(err, (size_t)errlen, "%s", why);
    return why ? -1 : 0;
}

/* Pass 1: sums per block and per image. */
static void accumulate(const pn_cmp_images *im, const pn_stat_opts *o, block_acc *b,
                       pn_stat_result *res, double *grun, double *crun, double *cvt2)
{
    int w = im->width, c = im->nchan, k = im->nbatch;
    for (int y = 0; y < im->height; y++) {
        for (int x = 0; x < w; x++) {
            long bi = (long)(y / o->block) * res->nbx + x / o->block;
            b->n[bi]++;
            int cl = im->classes ? im->classes[(long)y * w + x] : -1;
            if (cl >= PN_CMP_NCLASS) cl = -1;
            if (cl >= 0) res->class_pixels[cl]++;
            for (int ch = 0; ch < c; ch++) {
                long idx = ((long)y * w + x) * c + ch, bc = bi * c + ch;
                double d = (double)im->test[idx] - im->ref[idx];
                double vr = im->ref_var ? im->ref_var[idx] : 0.0;
                double tv = k ? 0.0 : test_var_at(im, o, idx);
                if (!k && tv > im->test_var[idx]) res->floored++, b->nfloor[bc]++;
                b->d[bc] += d;
                b->r[bc] += im->ref[idx];
                b->vpix[bc] += k ? pixel_var(im, o, idx) : vr + tv; /* tv: the floored test variance */
                b->vref[bc] += vr;
                b->vt2[bc] += tv * tv;
                res->chan[ch].sum_d += d;
                res->chan[ch].sum_ref += im->ref[idx];
                res->chan[ch].var += vr + tv;
                for (int j = 0; j < k; j++) {
                    b->run[bc * k + j] += im->batch[j][idx];
                    grun[ch * k + j] += im->batch[j][idx];
                }
                if (cl >= 0) {
                    pn_chan_stats *cs = &res->cls[cl][ch];
                    cvt2[cl * c + ch] += tv * tv;
                    cs->sum_d += d;
                    cs->sum_ref += im->ref[idx];
                    cs->var += vr + tv;
                    for (int j = 0; j < k; j++) crun[((long)cl * c + ch) * k + j] += im->batch[j][idx];
                }
            }
        }
    }
    long nb = (long)res->nbx * res->nby;
    if (k == 0) {
        memcpy(b->v, b->vpix, (size_t)(nb * c) * sizeof *b->v);
        for (long bc = 0; bc < nb * c; bc++) b->nu[bc] = ws_dof(b->vpix[bc], b->vt2[bc], o);
        return;
    }
    /* With a batch the variance of every sum is the spread of that sum over the renders. */
    for (long bc = 0; bc < nb * c; bc++) b->v[bc] = b->vref[bc] + var_of_mean_d(b->run + bc * k, k);
    for (int ch = 0; ch < c; ch++) res->chan[ch].var += var_of_mean_d(grun + ch * k, k);
    if (im->classes)
        for (int cl = 0; cl < PN_CMP_NCLASS; cl++)
            for (int ch = 0; ch < c; ch++)
                res->cls[cl][ch].var += var_of_mean_d(crun + ((long)cl * c + ch) * k, k);
}

/* Per-class scores: the global gate's statistic on each class's pixels, the variance taken at
 * the null (scaled by R / X, as the global one in score form). */
static void class_scores(const pn_cmp_images *im, const pn_stat_opts *o, pn_stat_result *res,
                         const double *cvt2)
{
    if (!im->classes) return;
    res->have_classes = 1;
    for (int cl = 0; cl < PN_CMP_NCLASS; cl++) {
        for (int ch = 0; ch < im->nchan; ch++) {
            pn_chan_stats *s = &res->cls[cl][ch];
            double x = s->sum_d + s->sum_ref;
            double nu = res->dof > 0 ? res->dof : ws_dof(s->var, cvt2[cl * im->nchan + ch], o);
            if (o->score_form && !im->ref_var && s->sum_ref > 0.0 && x > 0.0) s->var *= s->sum_ref / x;
            int exact;
            s->z = sum_z(s->sum_d, s->var, s->sum_ref, res->class_pixels[cl], nu, o, &exact);
            s->rel_bias = s->sum_ref != 0.0 ? s->sum_d / s->sum_ref : NAN;
            s->rel_stderr = s->sum_ref != 0.0 ? sqrt(s->var) / fabs(s->sum_ref) : NAN;
        }
    }
}

/* Variance-to-mean ratio of the blocks around (bx, by) with a positive sum and a variance
 * (a deterministic neighbour, V = 0, says nothing about the ratio). */
static double neighbourhood_ratio(const block_acc *b, const double *wald, int nbx, int nby,
                                  int bx, int by, int c, int ch)
{
    double sv = 0.0, sx = 0.0;
    for (int y = by - 1; y <= by + 1; y++) {
        for (int x = bx - 1; x <= bx + 1; x++) {
            if (x < 0 || y < 0 || x >= nbx || y >= nby) continue;
            long bc = ((long)y * nbx + x) * c + ch;
            double sum = b->d[bc] + b->r[bc];
            if (sum > 0.0 && wald[bc] > 0.0) {
                sv += wald[bc];
                sx += sum;
            }
        }
    }
    return sx > 0.0 ? sv / sx : 0.0;
}

/* Score form (see cmp_gates.h): replaces each block's variance by its value at the reference's
 * mean, and the image's by their sum (with a batch: its own spread, scaled the same way, since
 * the blocks of one render may be correlated). Blocks with a non-positive reference keep V_b. */
static int null_variance(const pn_cmp_images *im, block_acc *b, pn_stat_result *res)
{
    int c = im->nchan, nbx = res->nbx, nby = res->nby;
    long nbc = (long)nbx * nby * c;
    double *wald = malloc((size_t)nbc * sizeof *wald);
    if (!wald) return -1;
    memcpy(wald, b->v, (size_t)nbc * sizeof *wald);
    for (int ch = 0; ch < c; ch++) {
        pn_chan_stats *s = &res->chan[ch];
        double x = s->sum_d + s->sum_ref;
        if (im->nbatch > 0 && s->sum_ref > 0.0 && x > 0.0) s->var *= s->sum_ref / x;
        if (im->nbatch == 0) s->var = 0.0;
    }
    for (long bc = 0; bc < nbc; bc++) {
        long bi = bc / c;
        int ch = (int)(bc % c);
        double r = b->r[bc], x = b->d[bc] + r, w = 0.0;
        if (r > 0.0 && x > 0.0) {
            b->v[bc] = wald[bc] * r / x;
            w = wald[bc] / x;
        } else if (r > 0.0) {
            w = neighbourhood_ratio(b, wald, nbx, nby, (int)(bi % nbx), (int)(bi / nbx), c, ch);
            b->v[bc] = r * w;
        }
        /* The scaled-Poisson counts behind the null variance (cmp_gates.h): expected r / w,
         * observed x / w (x >= 0 for the counts to mean anything). */
        if (w > 0.0 && x >= 0.0) {
            b->lam[bc] = r / w;
            b->nobs[bc] = x / w;
        }
        if (im->nbatch == 0) res->chan[ch].var += b->v[bc];
    }
    free(wald);
    return 0;
}

/* Pass 2: per-pixel scores, gross errors and their summary. */
static int pixel_scores(const pn_cmp_images *im, const pn_stat_opts *o, const block_acc *b,
                        pn_stat_result *res)
{
    int w = im->width, c = im->nchan;
    long nval = (long)w * im->height * c;
    double *zs = malloc((size_t)nval * sizeof *zs);
    if (!zs) return -1;
    res->z_pixel_limit = pn_sidak_z(o->alpha_pixel, (int)nval);
    double zsum = 0.0;
    for (int y = 0; y < im->height; y++) {
        for (int x = 0; x < w; x++) {
            long bi = (long)(y / o->block) * res->nbx + x / o->block;
            int gross = 0;
            for (int ch = 0; ch < c; ch++) {
                long idx = ((long)y * w + x) * c + ch, bc = bi * c + ch;
                double d = (double)im->test[idx] - im->ref[idx], v = pixel_var(im, o, idx);
                /* Floor at the block's mean variance: a pixel whose samples all agree (all
                 * shadow rays blocked, say) has s^2 = 0 without being exact, and a skewed
                 * integrand's s^2 is small exactly when its mean is low (docs/compare.md).
                 * The floor only lowers |z|, so it cannot raise the false-alarm rate. */
                if (o->pixel_pool) {
                    double pooled = b->vpix[bc] / (double)b->n[bi];
                    if (pooled > v) v = pooled;
                }
                int exact;
                double z = sum_z(d, v, im->ref[idx], 1, res->dof > 0 ? res->dof : o->var_dof, o, &exact);
                if (v > 0.0) {
                    zs[res->pix_tested++] = z;
                    zsum += z;
                } else if (!exact) {
                    res->n_zero_var_mismatch++;
                }
                if (fabs(z) > 3.0) res->n_abs_z_gt3++;
                if (fabs(z) > res->z_pixel_limit) gross = 1;
                if (fabs(z) > res->max_abs_z) {
                    res->max_abs_z = fabs(z);
                    res->max_x = x;
                    res->max_y = y;
                    res->max_c = ch;
                }
            }
            res->n_gross += gross;
        }
    }
    res->mean_z = res->pix_tested ? zsum / res->pix_tested : 0.0;
    res->ks_d = ks_distance(zs, res->pix_tested);
    res->gross_fraction = (double)res->n_gross / (double)res->npix;
    free(zs);
    return 0;
}

/* Normal score of an observed count n (real, >= 0) under N ~ Poisson(lam): the one-sided tail
 * on n's side of lam (gamma functions continue it to real n), mapped to the z with the same
 * tail; 0 when that tail exceeds 1/2 (a discrete count can sit on both sides of the median). */
double pn_cmp_poisson_z(double n, double lam)
{
    if (!(lam > 0.0) || !(n >= 0.0)) return 0.0;
    if (n > lam) {
        double p = n > 0.0 ? pn_gamma_p(n, lam) : 1.0; /* P(N >= n) */
        return p < 0.5 ? pn_normal_isf(p) : 0.0;
    }
    double p = pn_gamma_q(n + 1.0, lam); /* P(N <= n) */
    return p < 0.5 ? -pn_normal_isf(p) : 0.0;
}

/* The variance check (cmp_gates.h): per channel, sum z_b^2 over the blocks with a large
 * expected count (channels are tested apart: a grey scene's three are one image three times);
 * the channel whose mean z_b^2 is furthest from 1 (in log) is reported. */
static void variance_check(const block_acc *b, const pn_stat_opts *o, pn_stat_result *res, long nbc,
                           int c)
{
    res->var_blocks = 0;
    res->var_ratio = NAN;
    res->var_p_limit = pn_sidak_alpha(o->alpha_var, c);
    double worst = -1.0;
    for (int ch = 0; ch < c; ch++) {
        double sum = 0.0;
        int used = 0;
        for (long bc = ch; bc < nbc; bc += c) {
            /* the layer is what is checked: blocks the rare-event floor raised are left out */
            if (!(b->lam[bc] >= PN_CMP_VARCHECK_MIN) || !isfinite(res->block_z[bc]) || b->nfloor[bc]) continue;
            sum += res->block_z[bc] * res->block_z[bc];
            used++;
        }
        if (!used) continue;
        double ratio = sum / used, dev = fabs(log(ratio > 0.0 ? ratio : 1e-300));
        if (dev > worst) {
            worst = dev;
            res->var_blocks = used;
            res->var_chi2 = sum;
            res->var_ratio = ratio;
            res->var_p = pn_chi2_cdf(sum, used);
            res->var_chan = ch;
        }
    }
}

/* Block scores, chi-square per channel and the worst block. */
static void block_scores(const pn_cmp_images *im, const pn_stat_opts *o, const block_acc *b,
                         pn_stat_result *res)
{
    int c = im->nchan;
    long nb = (long)res->nbx * res->nby, used = 0;
    double chi_all = 0.0;
    for (long bi = 0; bi < nb; bi++) {
        for (int ch = 0; ch < c; ch++) {
            long bc = bi * c + ch;
            int exact;
            double nu = res->dof > 0 ? res->dof : b->nu[bc];
            double z = sum_z(b->d[bc], b->v[bc], b->r[bc], b->n[bi], nu, o, &exact);
            if (o->poisson_tail && b->lam[bc] >= 0.0 && b->lam[bc] < PN_CMP_POISSON_MAX) {
                z = pn_cmp_poisson_z(b->nobs[bc], b->lam[bc]);
                exact = 0;
                res->poisson_blocks++;
            }
            res->block_z[bc] = z;
            if (exact) continue;
            res->chan[ch].blocks_used++;
            res->chan[ch].chi2 += z * z;
            if (fabs(z) > fabs(res->worst_z) || used == 0) {
                res->worst_z = z;
                res->worst_bx = (int)(bi % res->nbx);
                res->worst_by = (int)(bi / res->nbx);
                res->worst_c = ch;
                res->worst_rel = b->r[bc] != 0.0 ? b->d[bc] / b->r[bc] : NAN;
                res->worst_dof = nu;
            }
            used++;
        }
    }
    for (int ch = 0; ch < c; ch++) {
        pn_chan_stats *s = &res->chan[ch];
        s->chi2_p = s->blocks_used ? pn_chi2_sf(s->chi2, s->blocks_used) : 1.0;
        chi_all += s->chi2;
    }
    res->chi2_over_m = used ? chi_all / (double)used : 0.0;
    res->z_block_limit = pn_sidak_z(o->alpha_block, used > 0 ? (int)used : 1);
}

static void global_scores(const pn_cmp_images *im, const pn_stat_opts *o, const block_acc *b,
                          pn_stat_result *res)
{
    long npix = (long)im->width * im->height, nb = (long)res->nbx * res->nby;
    for (int ch = 0; ch < im->nchan; ch++) {
        pn_chan_stats *s = &res->chan[ch];
        /* Welch-Satterthwaite over the blocks: (sum V_b)^2 / sum(V_b^2 / nu_b). */
        double nu = res->dof, sv = 0.0, sq = 0.0;
        if (nu == 0 && o->var_dof > 0.0) {
            for (long bi = 0; bi < nb; bi++) {
                long bc = bi * im->nchan + ch;
                sv += b->v[bc];
                if (b->nu[bc] > 0.0) sq += b->v[bc] * b->v[bc] / b->nu[bc];
            }
            nu = sq > 0.0 ? sv * sv / sq : 0.0;
        }
        s->dof = nu;
        int exact;
        s->z = sum_z(s->sum_d, s->var, s->sum_ref, npix, nu, o, &exact);
        s->rel_bias = s->sum_ref != 0.0 ? s->sum_d / s->sum_ref : NAN;
        s->rel_stderr = s->sum_ref != 0.0 ? sqrt(s->var) / fabs(s->sum_ref) : NAN;
    }
    res->z_global_limit = pn_sidak_z(o->alpha_global, im->nchan);
    res->chi2_p_limit = pn_sidak_alpha(o->p_chi2, im->nchan);
}

static void add_gates(const pn_cmp_images *im, const pn_stat_opts *o, const pn_stat_result *r,
                      pn_gate_list *gates)
{
    double zmax = 0.0, pmin = 1.0;
    int used = 0;
    for (int ch = 0; ch < im->nchan; ch++) {
        if (fabs(r->chan[ch].z) > zmax || isnan(r->chan[ch].z)) zmax = fabs(r->chan[ch].z);
        if (r->chan[ch].chi2_p < pmin || isnan(r->chan[ch].chi2_p)) pmin = r->chan[ch].chi2_p;
        used += r->chan[ch].blocks_used;
    }
    pn_gate_add(gates, "global", zmax <= r->z_global_limit, zmax, r->z_global_limit,
                "max over channels |z_g| <= z*(alpha %g, %d channels)", o->alpha_global,
                im->nchan);
    pn_gate_add(gates, "block_max", fabs(r->worst_z) <= r->z_block_limit, fabs(r->worst_z),
                r->z_block_limit, "max |z_b| <= z*(alpha %g, %d blocks of %dx%d x channels)",
                o->alpha_block, used, o->block, o->block);
    if (!o->correlated)
        pn_gate_add(gates, "block_chi2", pmin >= r->chi2_p_limit, pmin, r->chi2_p_limit,
                    "min over channels P(chi2_#blocks >= sum z_b^2) >= %g (p %g over %d channels)",
                    r->chi2_p_limit, o->p_chi2, im->nchan);
    if (o->variance_check && !o->correlated && r->var_blocks > 0) {
        /* Two-sided: the mean z_b^2 outside [0.8, 1.25] AND improbable under chi^2 (either
         * tail at alpha_var); the band keeps a small model error of huge images from failing,
         * the tail keeps a few blocks' noise from failing. */
        double lo = r->var_p, hi = pn_chi2_sf(r->var_chi2, r->var_blocks);
        int over = r->var_ratio < 0.8 && lo < r->var_p_limit;
        int under = r->var_ratio > 1.25 && hi < r->var_p_limit;
        pn_gate_add(gates, "variance", !over && !under, r->var_ratio, r->var_ratio < 1.0 ? 0.8 : 1.25,
                    "mean z_b^2 (worst of %d channels, %d blocks >= %g counts) in [0.8, 1.25] or "
                    "chi2 tails >= %.3g (P low %.3g, high %.3g): %s",
                    im->nchan, r->var_blocks, PN_CMP_VARCHECK_MIN, r->var_p_limit, lo, hi,
                    over ? "variance over-stated" : under ? "variance under-stated (or biased)" : "calibrated");
    }
    pn_gate_add(gates, "pixel_gross", r->gross_fraction <= o->gross_frac, r->gross_fraction,
                o->gross_frac, "fraction of pixels with |z_i| > %.3f (alpha %g over %ld values)"
                " <= %g", r->z_pixel_limit, o->alpha_pixel, r->npix * im->nchan, o->gross_frac);
}

int pn_stat_eval(const pn_cmp_images *im, const pn_stat_opts *o, pn_stat_result *res,
                 pn_gate_list *gates, char *err, int errlen)
{
    memset(res, 0, sizeof *res);
    if (check_args(im, o, err, errlen)) return -1;
    int c = im->nchan, k = im->nbatch;
    res->nchan = c;
    res->dof = k > 0 ? k - 1 : 0;
    res->npix = (long)im->width * im->height;
    res->nbx = (im->width + o->block - 1) / o->block;
    res->nby = (im->height + o->block - 1) / o->block;
    long nbc = (long)res->nbx * res->nby * c;
    block_acc b;
    b.d = calloc((size_t)nbc * 7, sizeof(double));
    b.n = calloc((size_t)res->nbx * res->nby, sizeof(long));
    b.run = calloc((size_t)nbc * (k ? k : 1), sizeof(double));
    b.lam = malloc((size_t)nbc * 2 * sizeof(double));
    b.nfloor = calloc((size_t)nbc, sizeof(long));
    double *grun = calloc((size_t)c * (k ? k : 1), sizeof(double));
    double *crun = calloc((size_t)PN_CMP_NCLASS * c * (k ? k : 1), sizeof(double));
    double *cvt2 = calloc((size_t)PN_CMP_NCLASS * c, sizeof(double));
    res->block_z = calloc((size_t)nbc, sizeof(double));
    int rc = -1;
    if (b.d && b.n && b.run && b.lam && b.nfloor && grun && crun && cvt2 && res->block_z) {
        b.nobs = b.lam + nbc;
        for (long i = 0; i < nbc; i++) b.lam[i] = -1.0, b.nobs[i] = 0.0;
        b.r = b.d + nbc;
        b.v = b.r + nbc;
        b.vpix = b.v + nbc;
        b.vref = b.vpix + nbc;
        b.vt2 = b.vref + nbc;
        b.nu = b.vt2 + nbc;
        accumulate(im, o, &b, res, grun, crun, cvt2);
        rc = 0;
        if (o->score_form && !im->ref_var) rc = null_variance(im, &b, res);
        if (rc == 0) {
            block_scores(im, o, &b, res);
            variance_check(&b, o, res, nbc, c);
            global_scores(im, o, &b, res);
            class_scores(im, o, res, cvt2);
            rc = pixel_scores(im, o, &b, res);
        }
    }
    if (rc == 0) {
        add_gates(im, o, res, gates);
    } else {
        if (err) snprintf(err, (size_t)errlen, "out of memory");
        pn_stat_result_free(res);
    }
    free(b.d);
    free(b.n);
    free(b.run);
    free(b.lam);
    free(b.nfloor);
    free(grun);
    free(crun);
    free(cvt2);
    return rc;
}

void pn_stat_result_free(pn_stat_result *res)
{
    free(res->block_z);
    res->block_z = NULL;
}

void pn_metrics_eval(const float *ref, const float *test, long n, double eps_relmse,
                     double eps_smape, pn_metrics *out)
{
    double rel = 0.0, sm = 0.0;
    for (long i = 0; i < n; i++) {
        double r = ref[i], x = test[i], d = x - r;
        rel += d * d / (r * r + eps_relmse);
        sm += 2.0 * fabs(d) / (fabs(x) + fabs(r) + eps_smape);
    }
    out->relmse = n ? rel / n : 0.0;
    out->smape = n ? sm / n : 0.0;
    out->eps_relmse = eps_relmse;
    out->eps_smape = eps_smape;
}
