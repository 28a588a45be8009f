// report.cpp - the comparison report: text on stdout and JSON (--json), from one Outcome.
#include "compare.h"

#include <jansson.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pn {

std::string temp_path_for(const std::string &path)
{
    return path + ".tmp." + std::to_string((long)getpid());
}

bool commit_file(const std::string &tmp, const std::string &path)
{
    if (std::rename(tmp.c_str(), path.c_str()) == 0) return true;
    std::remove(tmp.c_str());
    return false;
}

namespace {

std::string chan(const Outcome &o, int c)
{
    return (c >= 0 && c < (int)o.ref.color.names.size()) ? o.ref.color.names[c] : "?";
}

std::string names(const Plane &p)
{
    std::string s;
    for (const auto &n : p.names) s += (s.empty() ? "" : ",") + n;
    return s;
}

const char *variance_form(const Outcome &o)
{
    if (o.opt.mode == Mode::Mc) return "two-sample, V = V_ref + V_test";
    if (o.opt.stat.score_form) return "one-sample, block variance in score form";
    return "one-sample";
}

void print_stats(const Outcome &o)
{
    const pn_stat_result &s = o.stats;
    char vdof[96];
    std::snprintf(vdof, sizeof vdof, "variance layer of %g dof per value, t mapped to z",
                  o.opt.stat.var_dof);
    std::string source = s.dof ? "batch means, t with " + std::to_string(s.dof) +
                                     " dof mapped to z"
                         : o.opt.stat.var_dof > 0 ? std::string(vdof)
                               : "variance of the mean from the variance layer";
    std::printf("statistics (%s; %s):\n", source.c_str(), variance_form(o));
    std::printf("  %-4s %-26s %9s %14s %10s\n", "ch", "relative bias +- stderr", "z_g",
                "chi2 / blocks", "P(chi2)");
    for (int c = 0; c < s.nchan; c++) {
        const pn_chan_stats &k = s.chan[c];
        std::printf("  %-4s %+11.3e +- %-11.3e %9.3f %8.1f / %-5d %10.3g\n", chan(o, c).c_str(),
                    k.rel_bias, k.rel_stderr, k.z, k.chi2, k.blocks_used, k.chi2_p);
    }
    std::printf("  blocks %dx%d of %dx%d px: chi2/M %.4f, worst block (%d, %d) = pixels from "
                "(%d, %d), %s: z %.3f, relative bias %+.3e\n",
                s.nbx, s.nby, o.opt.stat.block, o.opt.stat.block, s.chi2_over_m, s.worst_bx,
                s.worst_by, s.worst_bx * o.opt.stat.block, s.worst_by * o.opt.stat.block,
                chan(o, s.worst_c).c_str(), s.worst_z, s.worst_rel);
    std::printf("  pixels: mean z %+.4f, KS D %.4f, |z| > 3: %.3f %%, max |z| %.3f at (%d, %d) %s,"
                " gross %ld (%.4f %%) beyond %.3f, no-variance mismatches %ld\n",
                s.mean_z, s.ks_d, s.pix_tested ? 100.0 * s.n_abs_z_gt3 / s.pix_tested : 0.0,
                s.max_abs_z, s.max_x, s.max_y, chan(o, s.max_c).c_str(), s.n_gross,
                100.0 * s.gross_fraction, s.z_pixel_limit, s.n_zero_var_mismatch);
    if (s.have_classes) {
        std::printf("  by pixel class (attribution, not gated; the channel of largest |z|):\n");
        for (int cl = 0; cl < PN_CMP_NCLASS; cl++) {
            if (!s.class_pixels[cl]) continue;
            int w = 0;
            for (int c = 1; c < s.nchan; c++)
                if (std::fabs(s.cls[cl][c].z) > std::fabs(s.cls[cl][w].z)) w = c;
            const pn_chan_stats &k = s.cls[cl][w];
            std::printf("    %-10s %7ld px  %s: relative bias %+.3e +- %.3e, z %.3f\n",
                        pn_cmp_class_names[cl], s.class_pixels[cl], chan(o, w).c_str(), k.rel_bias,
                        k.rel_stderr, k.z);
        }
    }
    if (s.poisson_blocks)
        std::printf("  small counts: %ld block-channels scored by the exact Poisson tail "
                    "(expected count < %g)\n", s.poisson_blocks, PN_CMP_POISSON_MAX);
    if (o.opt.stat.correlated)
        std::printf("  correlated pixels: block_chi2 and the variance check not gated (the blocks "
                    "of one render share samples)\n");
    else if (s.var_blocks)
        std::printf("  variance check: mean z_b^2 %.4f over %d blocks (P low %.3g)\n", s.var_ratio,
                    s.var_blocks, s.var_p);
}

void print_pov(const Outcome &o)
{
    const pn_pov_result &p = o.pov;
    std::string mask = o.opt.mask_path.empty()
                           ? "edges of the reference, " + std::to_string(o.opt.pov.edge_px) + " px"
                           : o.opt.mask_path;
    std::printf("pov bands: %ld pixels compared, %ld masked (%s), relative error floor %.3g\n",
                p.n_used, p.n_masked, mask.c_str(), o.opt.pov.rel_floor * p.mean_ref);
    std::printf("  brightness ratio %.6f, median rel. error %.4g, p99 %.4g, > %g: %.4f %%, max "
                "%.4g at (%d, %d)\n",
                p.ratio, p.median, p.p99, o.opt.pov.frac_thr, 100.0 * p.frac_above, p.max_rel,
                p.max_x, p.max_y);
}

// Pixel and channel of a flat value index.
void locate(const Outcome &o, long idx, int *x, int *y, int *c)
{
    int n = o.ref.color.nchan, w = o.ref.color.width;
    long pix = idx / n;
    *c = (int)(idx % n);
    *x = (int)(pix % w);
    *y = (int)(pix / w);
}

void print_golden(const Outcome &o, const char *what, const pn_golden_result &g)
{
    std::printf("golden %s: %ld values, %ld differ in bits, %ld over tolerance", what, g.n,
                g.n_bitdiff, g.n_over);
    if (g.worst >= 0) {
        int x, y, c;
        locate(o, g.worst, &x, &y, &c);
        std::printf("; worst |d|/tol %.3g at (%d, %d) %s: reference %.9g, test %.9g",
                    g.worst_ratio, x, y, chan(o, c).c_str(), g.worst_ref, g.worst_test);
    }
    std::printf("\n");
}

} // namespace

void print_report(const Outcome &o)
{
    const Plane &r = o.ref.color;
    const OiioFigures &f = o.oiio;
    std::printf("penumbra compare: mode %s, %dx%d, channels %s\n", mode_name(o.opt.mode), r.width,
                r.height, names(r).c_str());
    std::printf("  reference %s (%s)\n  test      %s (%s)%s%s\n", o.ref.path.c_str(),
                o.ref.format.c_str(), o.test.path.c_str(), o.test.format.c_str(),
                o.test.variance_from.empty() ? "" : ", variance from ",
                o.test.variance_from.c_str());
    std::printf("OpenImageIO: mean |d| %.6g, RMS %.6g, max |d| %.6g at (%d, %d) %s: reference "
                "%.9g, test %.9g (PSNR %.2f dB, peak-based: meaningless for HDR)\n",
                f.mean_error, f.rms_error, f.max_error, f.max_x, f.max_y,
                chan(o, f.max_c).c_str(), f.max_ref, f.max_test, f.psnr);
    std::printf("relMSE %.6g (eps %g), SMAPE %.6g (eps %g), NaN/Inf: 0 (checked)\n",
                o.metrics.relmse, o.metrics.eps_relmse, o.metrics.smape, o.metrics.eps_smape);
    if (o.have_stats) print_stats(o);
    if (o.have_pov) print_pov(o);
    if (o.have_golden) print_golden(o, "colour", o.golden);
    if (o.have_golden_var) print_golden(o, "variance", o.golden_var);
    for (const auto &n : o.notes) std::printf("note: %s\n", n.c_str());
    std::printf("gates:\n");
    for (int i = 0; i < o.gates.n; i++) {
        const pn_gate &g = o.gates.g[i];
        std::printf("  %s %-16s %-12.5g limit %-10.5g %s\n", g.passed ? "PASS" : "FAIL", g.name,
                    g.value, g.limit, g.rule);
    }
    if (o.gates.n == 0) std::printf("  (none for this mode)\n");
    std::printf("result: %s\n", o.passed ? "PASS" : "FAIL");
    std::fflush(stdout);
}

namespace {

// JSON has no infinities: finite numbers as numbers, NaN as null, +-inf as "inf"/"-inf".
json_t *num(double v)
{
    if (std::isfinite(v)) return json_real(v);
    if (std::isnan(v)) return json_null();
    return json_string(v > 0 ? "inf" : "-inf");
}

json_t *fvec(const std::vector<float> &v)
{
    json_t *a = json_array();
    for (float x : v) json_array_append_new(a, num(x));
    return a;
}

json_t *pixel(int x, int y)
{
    json_t *a = json_array();
    json_array_append_new(a, json_integer(x));
    json_array_append_new(a, json_integer(y));
    return a;
}

json_t *image_json(const Image &img, const std::vector<float> &mn, const std::vector<float> &mx,
                   const std::vector<float> &avg)
{
    json_t *channels = json_array();
    for (const auto &n : img.color.names) json_array_append_new(channels, json_string(n.c_str()));
    return json_pack("{s:s, s:s, s:i, s:i, s:o, s:o, s:{s:o, s:o, s:o}}", "path", img.path.c_str(),
                     "format", img.format.c_str(), "width", img.color.width, "height",
                     img.color.height, "channels", channels, "variance",
                     img.variance_from.empty() ? json_null()
                                               : json_string(img.variance_from.c_str()),
                     "stats", "min", fvec(mn), "max", fvec(mx), "mean", fvec(avg));
}

json_t *stats_json(const Outcome &o)
{
    const pn_stat_result &s = o.stats;
    json_t *chans = json_array();
    for (int c = 0; c < s.nchan; c++) {
        const pn_chan_stats &k = s.chan[c];
        json_array_append_new(
            chans, json_pack("{s:s, s:o, s:o, s:o, s:o, s:o, s:o, s:i, s:o, s:o}", "name",
                             chan(o, c).c_str(), "sum_diff", num(k.sum_d), "sum_ref",
                             num(k.sum_ref), "var_sum", num(k.var), "rel_bias", num(k.rel_bias),
                             "rel_stderr", num(k.rel_stderr), "z", num(k.z), "blocks",
                             k.blocks_used, "chi2", num(k.chi2), "chi2_p", num(k.chi2_p)));
        json_object_set_new(json_array_get(chans, c), "dof", num(k.dof));
    }
    int b = o.opt.stat.block;
    json_t *worst = json_pack("{s:o, s:o, s:s, s:o, s:o, s:o}", "block", pixel(s.worst_bx, s.worst_by),
                              "first_pixel", pixel(s.worst_bx * b, s.worst_by * b), "channel",
                              chan(o, s.worst_c).c_str(), "z", num(s.worst_z), "rel_bias",
                              num(s.worst_rel), "dof", num(s.worst_dof));
    json_t *pix = json_pack(
        "{s:I, s:o, s:o, s:o, s:o, s:s, s:o, s:I, s:o, s:o, s:I}", "tested",
        (json_int_t)s.pix_tested, "mean_z", num(s.mean_z), "ks_d", num(s.ks_d), "max_abs_z",
        num(s.max_abs_z), "max_pixel", pixel(s.max_x, s.max_y), "max_channel",
        chan(o, s.max_c).c_str(), "frac_abs_z_gt3",
        num(s.pix_tested ? (double)s.n_abs_z_gt3 / s.pix_tested : 0.0), "gross",
        (json_int_t)s.n_gross, "gross_fraction", num(s.gross_fraction), "limit_z",
        num(s.z_pixel_limit), "zero_variance_mismatch", (json_int_t)s.n_zero_var_mismatch);
    json_t *lim = json_pack("{s:o, s:o, s:o}", "z_global", num(s.z_global_limit), "z_block",
                            num(s.z_block_limit), "chi2_p", num(s.chi2_p_limit));
    json_t *var = json_pack("{s:b, s:i, s:o, s:o, s:o, s:o, s:o}", "checked",
                            o.opt.stat.variance_check && !o.opt.stat.correlated && s.var_blocks > 0,
                            "blocks", s.var_blocks, "min_expected_count", num(PN_CMP_VARCHECK_MIN),
                            "sum_z2", num(s.var_chi2), "mean_z2", num(s.var_ratio), "p_low",
                            num(s.var_p), "alpha", num(s.var_p_limit));
    json_t *root = json_pack("{s:s, s:i, s:i, s:i, s:i, s:b, s:o, s:o, s:o, s:o, s:o}", "form",
                     variance_form(o), "batch", o.nbatch,
                     "block_size", b, "blocks_x", s.nbx, "blocks_y", s.nby, "pixel_pool",
                     o.opt.stat.pixel_pool, "channels", chans, "chi2_over_m", num(s.chi2_over_m),
                     "worst_block", worst, "pixels", pix, "limits", lim);
    json_object_set_new(root, "variance_check", var);
    json_object_set_new(root, "variance_dof", num(o.opt.stat.var_dof));
    json_object_set_new(root, "rare_event_floor",
                        json_pack("{s:b, s:o, s:I}", "applied",
                                  o.opt.stat.replicate_samples > 0 && o.opt.stat.var_dof > 0 &&
                                      !o.visible.empty(),
                                  "replicate_samples", num(o.opt.stat.replicate_samples),
                                  "pixel_channels", (json_int_t)s.floored));
    if (s.have_classes) {
        json_t *cls = json_array();
        for (int cl = 0; cl < PN_CMP_NCLASS; cl++) {
            json_t *cc = json_array();
            for (int c = 0; c < s.nchan; c++) {
                const pn_chan_stats &k = s.cls[cl][c];
                json_array_append_new(cc, json_pack("{s:s, s:o, s:o, s:o, s:o, s:o, s:o}", "name",
                                                    chan(o, c).c_str(), "sum_diff", num(k.sum_d),
                                                    "sum_ref", num(k.sum_ref), "var_sum", num(k.var),
                                                    "rel_bias", num(k.rel_bias), "rel_stderr",
                                                    num(k.rel_stderr), "z", num(k.z)));
            }
            json_array_append_new(cls, json_pack("{s:s, s:i, s:I, s:o}", "class",
                                                 pn_cmp_class_names[cl], "code", cl, "pixels",
                                                 (json_int_t)s.class_pixels[cl], "channels", cc));
        }
        json_object_set_new(root, "classes", cls);
    }
    json_object_set_new(root, "correlated_pixels", json_boolean(o.opt.stat.correlated));
    json_object_set_new(root, "poisson_blocks", json_integer((json_int_t)s.poisson_blocks));
    json_object_set_new(root, "chi2_gated", json_boolean(!o.opt.stat.correlated));
    return root;
}

json_t *pov_json(const Outcome &o)
{
    const pn_pov_result &p = o.pov;
    const pn_pov_opts &b = o.opt.pov;
    json_t *ratios = json_array();
    for (int c = 0; c < o.ref.color.nchan; c++) json_array_append_new(ratios, num(p.ratio_chan[c]));
    json_t *bands = json_pack("{s:i, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o}", "edge_px",
                              b.edge_px, "edge_threshold", num(b.edge_thr), "rel_floor",
                              num(b.rel_floor), "brightness_tol", num(b.ratio_tol), "median_rel",
                              num(b.max_median), "p99_rel", num(b.max_p99), "large_rel",
                              num(b.frac_thr), "large_frac", num(b.max_frac), "min_compared",
                              num(b.min_compared));
    return json_pack("{s:I, s:I, s:s, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o}", "compared",
                     (json_int_t)p.n_used, "masked", (json_int_t)p.n_masked, "mask",
                     o.opt.mask_path.empty() ? "edges" : o.opt.mask_path.c_str(),
                     "brightness_ratio", num(p.ratio), "brightness_ratio_channels", ratios,
                     "median_rel", num(p.median), "p99_rel", num(p.p99), "frac_large",
                     num(p.frac_above), "max_rel", num(p.max_rel), "max_pixel",
                     pixel(p.max_x, p.max_y), "bands", bands);
}

json_t *golden_json(const Outcome &o, const pn_golden_result &g)
{
    json_t *j = json_pack("{s:I, s:I, s:I, s:b, s:o, s:o}", "values", (json_int_t)g.n,
                          "bit_diff", (json_int_t)g.n_bitdiff, "over_tolerance",
                          (json_int_t)g.n_over, "exact", o.opt.exact, "rtol", num(o.opt.rtol),
                          "atol", num(o.opt.atol));
    if (g.worst < 0) return j;
    int x, y, c;
    locate(o, g.worst, &x, &y, &c);
    json_object_set_new(j, "worst", json_pack("{s:o, s:s, s:o, s:o, s:o}", "pixel", pixel(x, y),
                                              "channel", chan(o, c).c_str(), "ratio",
                                              num(g.worst_ratio), "reference", num(g.worst_ref),
                                              "test", num(g.worst_test)));
    return j;
}

void dump(json_t *root, const std::string &path)
{
    std::string tmp = temp_path_for(path);
    int rc = json_dump_file(root, tmp.c_str(), JSON_INDENT(2) | JSON_REAL_PRECISION(10));
    json_decref(root);
    if (rc != 0 || !commit_file(tmp, path)) {
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": cannot write the JSON report");
    }
}

} // namespace

void write_json(const Outcome &o, const std::string &path)
{
    const OiioFigures &f = o.oiio;
    json_t *root = json_object();
    json_object_set_new(root, "mode", json_string(mode_name(o.opt.mode)));
    json_object_set_new(root, "reference", image_json(o.ref, f.ref_min, f.ref_max, f.ref_avg));
    json_object_set_new(root, "test", image_json(o.test, f.test_min, f.test_max, f.test_avg));
    json_object_set_new(
        root, "oiio",
        json_pack("{s:o, s:o, s:o, s:o, s:o, s:s, s:o, s:o}", "mean_error", num(f.mean_error),
                  "rms_error", num(f.rms_error), "psnr", num(f.psnr), "max_error",
                  num(f.max_error), "max_pixel", pixel(f.max_x, f.max_y), "max_channel",
                  chan(o, f.max_c).c_str(), "max_reference", num(f.max_ref), "max_test",
                  num(f.max_test)));
    json_object_set_new(root, "relmse", json_pack("{s:o, s:o}", "value", num(o.metrics.relmse),
                                                  "eps", num(o.metrics.eps_relmse)));
    json_object_set_new(root, "smape", json_pack("{s:o, s:o}", "value", num(o.metrics.smape),
                                                 "eps", num(o.metrics.eps_smape)));
    json_object_set_new(root, "nan_inf", json_pack("{s:i, s:i}", "reference", 0, "test", 0));
    if (o.have_stats) json_object_set_new(root, "statistics", stats_json(o));
    if (o.have_pov) json_object_set_new(root, "pov", pov_json(o));
    if (o.have_golden) json_object_set_new(root, "golden", golden_json(o, o.golden));
    if (o.have_golden_var)
        json_object_set_new(root, "golden_variance", golden_json(o, o.golden_var));
    json_t *gates = json_array();
    for (int i = 0; i < o.gates.n; i++) {
        const pn_gate &g = o.gates.g[i];
        json_array_append_new(gates, json_pack("{s:s, s:b, s:o, s:o, s:s}", "name", g.name,
                                               "passed", g.passed, "value", num(g.value), "limit",
                                               num(g.limit), "rule", g.rule));
    }
    json_object_set_new(root, "gates", gates);
    json_t *notes = json_array();
    for (const auto &n : o.notes) json_array_append_new(notes, json_string(n.c_str()));
    json_object_set_new(root, "notes", notes);
    json_object_set_new(root, "result", json_string(o.passed ? "pass" : "fail"));
    json_object_set_new(root, "exit_status", json_integer(o.passed ? 0 : 1));
    dump(root, path);
}

void write_error_json(const std::string &path, const std::string &msg)
{
    dump(json_pack("{s:s, s:s, s:i}", "result", "bad_input", "error", msg.c_str(), "exit_status",
                   2),
         path);
}

} // namespace pn
