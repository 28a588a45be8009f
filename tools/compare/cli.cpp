// cli.cpp - command line and bands file of penumbra-compare.
#include "compare.h"

#include <jansson.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace pn {

const char *mode_name(Mode m)
{
    switch (m) {
    case Mode::Analytic: return "analytic";
    case Mode::Mc: return "mc";
    case Mode::Pov: return "pov";
    case Mode::Golden: return "golden";
    }
    return "?";
}

Options::Options()
{
    pn_stat_opts_default(&stat);
    pn_pov_opts_default(&pov);
}

namespace {

const char kUsage[] =
    "usage: penumbra compare [--mode analytic|mc|pov|golden] REFERENCE TEST [options]\n"
    "       penumbra compare [--mode analytic|mc] REFERENCE --test-batch T1 ... TK [options]\n"
    "Compares TEST with REFERENCE; exit 0 pass, 1 a gate failed, 2 bad input.\n"
    "  --json FILE           write the report as JSON        --strip FILE  PNG strip\n"
    "  --quiet               no text report                  --threads T   (0: all cores)\n"
    "  --test-var FILE       variance of TEST's mean (else its variance.R,G,B layer)\n"
    "  --ref-var FILE        variance of REFERENCE's mean (mc mode)\n"
    "  --test-batch F...     K >= 8 independent renders: empirical variance (batch means)\n"
    "statistical gates (analytic, mc):\n"
    "  --block N (8)  --alpha-global A (0.01)  --alpha-block A (0.01)  --p-chi2 P (1e-3)\n"
    "  --alpha-pixel A (0.01)  --gross-frac F (0.0025)  --no-pixel-pool  --wald\n"
    "  --alpha-var A (1e-3)  --no-variance-check  --no-poisson-tail\n"
    "  --variance-dof N      each value of TEST's variance is an estimate with N degrees of\n"
    "                        freedom (K - 1 for render --replicates K): t scores, not normal\n"
    "  --replicate-samples M --visible-fraction FILE  with --variance-dof: samples per pixel of\n"
    "                        one replicate and the reference's visible fractions; floors the\n"
    "                        variance where an occlusion is rarer than once per replicate\n"
    "  --classes FILE        pixel classes (penumbra reference --classes): statistics per\n"
    "                        class (lit, penumbra, umbra, ...) for attribution, not gated\n"
    "  --correlated-pixels   pixels share samples (a fixed pattern): block_chi2 and the\n"
    "                        variance check are not gated (use with --test-batch)\n"
    "  --eps-relmse E (0.01)  --eps-smape E (0.01)\n"
    "pov bands (defaults < --bands FILE < options):\n"
    "  --bands FILE  --mask FILE  --edge-px K (2)  --edge-thr T (0.1)  --rel-floor F (0.01)\n"
    "  --ratio-tol T (0.01)  --max-median M (0.01)  --max-p99 P (0.05)\n"
    "  --large-rel R (0.10)  --max-large-frac F (0.01)  --min-compared F (0.25)\n"
    "golden:  --exact  --rtol R (1e-5)  --atol A (1e-7)\n"
    "See docs/compare.md.\n";

[[noreturn]] void bad(const std::string &msg) { throw InputError{msg}; }

double parse_double(const char *opt, const char *s, double lo, double hi, bool open_lo)
{
    char *end = nullptr;
    errno = 0;
    double v = std::strtod(s, &end);
    bool ok = end != s && *end == '\0' && errno == 0 && std::isfinite(v) &&
              (open_lo ? v > lo : v >= lo) && v <= hi;
    if (!ok) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "expected a number in %s%g, %g], got '", open_lo ? "(" : "[",
                      lo, hi);
        bad(std::string("option ") + opt + ": " + buf + s + "'");
    }
    return v;
}

int parse_int(const char *opt, const char *s, int lo, int hi)
{
    char *end = nullptr;
    errno = 0;
    long v = std::strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno != 0 || v < lo || v > hi)
        bad(std::string("option ") + opt + ": expected an integer in [" + std::to_string(lo) +
            ", " + std::to_string(hi) + "], got '" + s + "'");
    return (int)v;
}

// One threshold option: its name and where it goes (shared by the command line and the
// bands file, so the two cannot drift apart).
struct NumOpt {
    const char *flag;    // command-line option
    const char *key;     // bands-file key, or nullptr
    double *dst;
    double lo, hi;
    bool open_lo;
};

std::vector<NumOpt> number_options(Options &o)
{
    pn_stat_opts &s = o.stat;
    pn_pov_opts &p = o.pov;
    return {
        {"--alpha-global", nullptr, &s.alpha_global, 0, 0.5, true},
        {"--alpha-block", nullptr, &s.alpha_block, 0, 0.5, true},
        {"--p-chi2", nullptr, &s.p_chi2, 0, 0.5, true},
        {"--alpha-pixel", nullptr, &s.alpha_pixel, 0, 0.5, true},
        {"--alpha-var", nullptr, &s.alpha_var, 0, 0.5, true},
        {"--variance-dof", nullptr, &s.var_dof, 0, 1e9, true},
        {"--replicate-samples", nullptr, &s.replicate_samples, 0, 1e12, true},
        {"--gross-frac", nullptr, &s.gross_frac, 0, 1, false},
        {"--eps-relmse", nullptr, &o.eps_relmse, 0, 1e30, true},
        {"--eps-smape", nullptr, &o.eps_smape, 0, 1e30, true},
        {"--edge-thr", "edge_threshold", &p.edge_thr, 0, 1e30, true},
        {"--rel-floor", "rel_floor", &p.rel_floor, 0, 1e30, false},
        {"--ratio-tol", "brightness_tol", &p.ratio_tol, 0, 1e30, false},
        {"--max-median", "median_rel", &p.max_median, 0, 1e30, false},
        {"--max-p99", "p99_rel", &p.max_p99, 0, 1e30, false},
        {"--large-rel", "large_rel", &p.frac_thr, 0, 1e30, false},
        {"--max-large-frac", "large_frac", &p.max_frac, 0, 1, false},
        {"--min-compared", "min_compared", &p.min_compared, 0, 1, false},
        {"--rtol", nullptr, &o.rtol, 0, 1, false},
        {"--atol", nullptr, &o.atol, 0, 1e30, false},
    };
}

Mode parse_mode(const char *s)
{
    if (!std::strcmp(s, "analytic")) return Mode::Analytic;
    if (!std::strcmp(s, "mc")) return Mode::Mc;
    if (!std::strcmp(s, "pov")) return Mode::Pov;
    if (!std::strcmp(s, "golden")) return Mode::Golden;
    bad(std::string("option --mode: expected analytic, mc, pov or golden, got '") + s + "'");
}

} // namespace

void read_bands(const std::string &path, pn_pov_opts &o)
{
    json_error_t jerr;
    json_t *root = json_load_file(path.c_str(), 0, &jerr);
    if (!root)
        bad(path + ":" + std::to_string(jerr.line) + ": " + jerr.text);
    if (!json_is_object(root)) {
        json_decref(root);
        bad(path + ": bands: must be a JSON object");
    }
    Options tmp;
    tmp.pov = o;
    std::vector<NumOpt> nums = number_options(tmp);
    const char *key;
    json_t *val;
    std::string err;
    json_object_foreach(root, key, val)
    {
        if (!err.empty()) break;
        if (!std::strcmp(key, "edge_px")) {
            json_int_t v = json_integer_value(val);
            if (!json_is_integer(val) || v < 0 || v > 1000)
                err = path + ": bands.edge_px: must be an integer in [0, 1000]";
            else
                tmp.pov.edge_px = (int)v;
            continue;
        }
        if (key[0] == '_' || !std::strcmp(key, "comment")) continue; // notes for people
        const NumOpt *n = nullptr;
        for (const auto &c : nums)
            if (c.key && !std::strcmp(c.key, key)) n = &c;
        if (!n) {
            err = path + ": bands." + key + ": unknown key";
            break;
        }
        double v = json_number_value(val);
        if (!json_is_number(val) || !std::isfinite(v) || v > n->hi ||
            (n->open_lo ? v <= n->lo : v < n->lo))
            err = path + ": bands." + key + ": must be a number in " + (n->open_lo ? "(" : "[") +
                  std::to_string(n->lo) + ", " + std::to_string(n->hi) + "]";
        else
            *n->dst = v;
    }
    json_decref(root);
    if (!err.empty()) bad(err);
    o = tmp.pov;
}

bool parse_options(int argc, char **argv, Options &opt)
{
    // The JSON path first (so that a usage error still gets its JSON report), then the bands
    // file, so that explicit options override it wherever they appear.
    for (int i = 1; i + 1 < argc; i++) {
        if (!std::strcmp(argv[i], "--json")) opt.json_path = argv[i + 1];
        if (!std::strcmp(argv[i], "--bands")) opt.bands_path = argv[i + 1];
    }
    if (!opt.bands_path.empty()) read_bands(opt.bands_path, opt.pov);
    std::vector<NumOpt> nums = number_options(opt);
    std::vector<std::string> pos;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        auto value = [&]() -> const char * {
            if (i + 1 >= argc) bad(std::string("option ") + a + ": missing value");
            return argv[++i];
        };
        if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
            std::fputs(kUsage, stdout);
            return false;
        }
        if (a[0] != '-' || a[1] == '\0') {
            pos.push_back(a);
            continue;
        }
        if (!std::strcmp(a, "--mode")) opt.mode = parse_mode(value());
        else if (!std::strcmp(a, "--json")) opt.json_path = value();
        else if (!std::strcmp(a, "--strip")) opt.strip_path = value();
        else if (!std::strcmp(a, "--quiet")) opt.quiet = true;
        else if (!std::strcmp(a, "--threads")) opt.threads = parse_int(a, value(), 0, 4096);
        else if (!std::strcmp(a, "--test-var")) opt.test_var = value();
        else if (!std::strcmp(a, "--ref-var")) opt.ref_var = value();
        else if (!std::strcmp(a, "--mask")) opt.mask_path = value();
        else if (!std::strcmp(a, "--classes")) opt.classes_path = value();
        else if (!std::strcmp(a, "--visible-fraction")) opt.visible_path = value();
        else if (!std::strcmp(a, "--bands")) value(); // read above
        else if (!std::strcmp(a, "--exact")) opt.exact = true;
        else if (!std::strcmp(a, "--no-pixel-pool")) opt.stat.pixel_pool = 0;
        else if (!std::strcmp(a, "--wald")) opt.stat.score_form = 0;
        else if (!std::strcmp(a, "--no-variance-check")) opt.stat.variance_check = 0;
        else if (!std::strcmp(a, "--no-poisson-tail")) opt.stat.poisson_tail = 0;
        else if (!std::strcmp(a, "--correlated-pixels")) opt.stat.correlated = 1;
        else if (!std::strcmp(a, "--block")) opt.stat.block = parse_int(a, value(), 1, 4096);
        else if (!std::strcmp(a, "--edge-px")) opt.pov.edge_px = parse_int(a, value(), 0, 1000);
        else if (!std::strcmp(a, "--test-batch")) {
            while (i + 1 < argc && argv[i + 1][0] != '-') opt.test_batch.push_back(argv[++i]);
            if (opt.test_batch.empty()) bad("option --test-batch: missing files");
        } else {
            const NumOpt *n = nullptr;
            for (const auto &c : nums)
                if (!std::strcmp(c.flag, a)) n = &c;
            if (!n) bad(std::string("unknown option ") + a + " (see --help)");
            *n->dst = parse_double(a, value(), n->lo, n->hi, n->open_lo);
        }
    }
    size_t want = opt.test_batch.empty() ? 2 : 1;
    if (pos.size() != want)
        bad(opt.test_batch.empty()
                ? "expected REFERENCE and TEST (see --help), got " + std::to_string(pos.size()) +
                      " file arguments"
                : "with --test-batch, expected only REFERENCE before it, got " +
                      std::to_string(pos.size()) + " file arguments");
    opt.ref_path = pos[0];
    if (want == 2) opt.test_path = pos[1];
    if (!opt.test_batch.empty()) {
        if ((int)opt.test_batch.size() < kMinBatch)
            bad("option --test-batch: needs at least " + std::to_string(kMinBatch) +
                " renders, got " + std::to_string(opt.test_batch.size()));
        if (opt.mode != Mode::Analytic && opt.mode != Mode::Mc)
            bad("option --test-batch: only for --mode analytic or mc");
        if (!opt.test_var.empty()) bad("options --test-batch and --test-var exclude each other");
    }
    return true;
}

} // namespace pn
