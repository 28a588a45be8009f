// compare.h - the comparison tool's options and its one result, shared by its modules:
// cli.cpp (parsing), main.cpp (running), report.cpp (text and JSON), strip.cpp (PNG strip).
#ifndef PN_COMPARE_H
#define PN_COMPARE_H

#include "cmp_gates.h"
#include "image_io.h"
#include "cmp_pov.h"

#include <string>
#include <vector>

namespace pn {

enum class Mode { Analytic, Mc, Pov, Golden };
const char *mode_name(Mode m);

struct Options {
    Mode mode = Mode::Analytic;
    std::string ref_path, test_path;
    std::vector<std::string> test_batch; // K >= kMinBatch renders replacing TEST
    std::string test_var, ref_var;       // sibling variance images
    std::string json_path, strip_path;
    std::string mask_path, bands_path;   // pov mode
    std::string classes_path;            // pixel classes for attribution (analytic, mc)
    std::string visible_path;            // visible fractions for the rare-event floor (analytic)
    bool quiet = false;
    int threads = 0; // 0: OpenImageIO's default (all cores)
    bool exact = false;
    double rtol = 1e-5, atol = 1e-7;     // golden tolerance |t - r| <= rtol |r| + atol
    double eps_relmse = 1e-2, eps_smape = 1e-2;
    pn_stat_opts stat;
    pn_pov_opts pov;
    Options();
};

constexpr int kMinBatch = 8;

// Parses argv into opt; throws InputError for bad usage. Returns false after printing the
// usage for --help.
bool parse_options(int argc, char **argv, Options &opt);
// Reads a pov bands file (JSON object of threshold names, see docs/compare.md) into o.
void read_bands(const std::string &path, pn_pov_opts &o);

// OpenImageIO's ImageBufAlgo::compare over the colour channels, with the two values at the
// pixel of the largest difference, and computePixelStats of each image.
struct OiioFigures {
    double mean_error = 0, rms_error = 0, psnr = 0, max_error = 0;
    int max_x = 0, max_y = 0, max_c = 0;
    double max_ref = 0, max_test = 0;
    std::vector<float> ref_min, ref_max, ref_avg, test_min, test_max, test_avg;
};

struct Outcome {
    Options opt;
    Image ref, test; // with a batch, test.color is the batch mean
    int nbatch = 0;
    OiioFigures oiio;
    pn_metrics metrics{};
    bool have_stats = false; // a variance (or batch) was available
    pn_stat_result stats{};
    bool have_pov = false;
    pn_pov_result pov{};
    std::vector<unsigned char> mask;
    std::vector<unsigned char> classes;
    std::vector<float> visible;
    bool have_golden = false, have_golden_var = false;
    pn_golden_result golden{}, golden_var{};
    pn_gate_list gates{};
    bool passed = false;
    std::vector<std::string> notes; // remarks printed with the report
};

void print_report(const Outcome &o);
// Writes the JSON report (temp file + rename). Throws std::runtime_error on I/O failure.
void write_json(const Outcome &o, const std::string &path);
// A JSON report for input that failed the hard checks.
void write_error_json(const std::string &path, const std::string &msg);
// Writes the PNG strip (temp file + rename). Throws std::runtime_error on failure.
void write_strip(const Outcome &o, const std::string &path);

// Outputs appear only when complete: written to temp_path_for(path) in the same directory,
// then commit_file renames it over path (removing the temp file if that fails).
std::string temp_path_for(const std::string &path);
bool commit_file(const std::string &tmp, const std::string &path);

} // namespace pn

#endif
