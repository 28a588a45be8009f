// main.cpp - penumbra-compare: reads two images (or a batch), runs the hard checks, then the
// gates of the chosen mode, and reports. Exit status: 0 pass, 1 a gate failed (or an output
// could not be written), 2 bad input. `penumbra compare ...` execs this binary.
#include "compare.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <stdexcept>

using namespace OIIO;

namespace pn {
namespace {

enum { kExitPass = 0, kExitFail = 1, kExitBadInput = 2 };

ImageBuf wrap(const Plane &p)
{
    ImageSpec spec(p.width, p.height, p.nchan, TypeDesc::FLOAT);
    return ImageBuf(spec, const_cast<float *>(p.px.data()));
}

void oiio_figures(Outcome &o)
{
    const Plane &r = o.ref.color, &t = o.test.color;
    ImageBuf a = wrap(r), b = wrap(t);
    auto cr = ImageBufAlgo::compare(a, b, 1e30f, 1e30f, ROI::All(), o.opt.threads);
    if (cr.error) throw std::runtime_error("OpenImageIO compare failed: " + a.geterror());
    OiioFigures &f = o.oiio;
    f.mean_error = cr.meanerror;
    f.rms_error = cr.rms_error;
    f.psnr = cr.PSNR;
    f.max_error = cr.maxerror;
    f.max_x = cr.maxx;
    f.max_y = cr.maxy;
    f.max_c = cr.maxc;
    size_t idx = ((size_t)cr.maxy * r.width + cr.maxx) * r.nchan + cr.maxc;
    if (idx < r.px.size()) {
        f.max_ref = r.px[idx];
        f.max_test = t.px[idx];
    }
    auto sa = ImageBufAlgo::computePixelStats(a, {}, o.opt.threads);
    auto sb = ImageBufAlgo::computePixelStats(b, {}, o.opt.threads);
    f.ref_min = sa.min;
    f.ref_max = sa.max;
    f.ref_avg = sa.avg;
    f.test_min = sb.min;
    f.test_max = sb.max;
    f.test_avg = sb.avg;
}

// Loads the K renders, checks each like TEST, and makes TEST their mean.
std::vector<Image> load_batch(Outcome &o)
{
    std::vector<Image> batch;
    for (const auto &p : o.opt.test_batch) {
        Image b = read_image(p);
        match_layout(o.ref, b);
        b.variance = Plane(); // the batch's spread is the variance; layers are not used
        check_values(b, "test batch", o.opt.threads);
        batch.push_back(std::move(b));
    }
    o.nbatch = (int)batch.size();
    o.test.path = o.opt.test_batch[0] + " (+" + std::to_string(o.nbatch - 1) + " batch renders)";
    o.test.format = batch[0].format;
    o.test.color = batch[0].color;
    std::vector<const float *> ptr;
    for (const auto &b : batch) ptr.push_back(b.color.px.data());
    pn_batch_mean(ptr.data(), o.nbatch, o.test.color.values(), o.test.color.px.data());
    o.test.variance_from = "batch of " + std::to_string(o.nbatch);
    return batch;
}

void require_variance(const Image &img, const char *role, const char *opt)
{
    if (!img.variance.empty()) return;
    throw InputError{img.path + ": " + role + " has no variance (no variance.R,G,B layer); give " +
                     opt};
}

void load_inputs(Outcome &o, std::vector<Image> &batch)
{
    const Options &opt = o.opt;
    o.ref = read_image(opt.ref_path);
    if (!opt.ref_var.empty()) attach_variance(o.ref, opt.ref_var);
    if (opt.test_batch.empty()) {
        o.test = read_image(opt.test_path);
        if (!opt.test_var.empty()) attach_variance(o.test, opt.test_var);
        match_layout(o.ref, o.test);
    } else {
        batch = load_batch(o);
    }
    check_values(o.ref, "reference", opt.threads);
    check_values(o.test, "test", opt.threads);
    bool statistical = opt.mode == Mode::Analytic || opt.mode == Mode::Mc;
    if (statistical && batch.empty())
        require_variance(o.test, "the test image", "--test-var FILE or --test-batch");
    if (opt.mode == Mode::Mc) require_variance(o.ref, "the reference", "--ref-var FILE");
    if (opt.mode == Mode::Analytic && !o.ref.variance.empty())
        o.notes.push_back("analytic mode: the reference's variance is ignored (taken as exact)");
}

void run_stats(Outcome &o, const std::vector<Image> &batch)
{
    bool statistical = o.opt.mode == Mode::Analytic || o.opt.mode == Mode::Mc;
    if (batch.empty() && o.test.variance.empty()) return;
    std::vector<const float *> ptr;
    for (const auto &b : batch) ptr.push_back(b.color.px.data());
    pn_cmp_images im{};
    im.width = o.ref.color.width;
    im.height = o.ref.color.height;
    im.nchan = o.ref.color.nchan;
    im.ref = o.ref.color.px.data();
    im.ref_var = (o.opt.mode != Mode::Analytic && !o.ref.variance.empty())
                     ? o.ref.variance.px.data() : nullptr;
    im.test = o.test.color.px.data();
    im.test_var = batch.empty() ? o.test.variance.px.data() : nullptr;
    im.nbatch = (int)batch.size();
    im.batch = batch.empty() ? nullptr : ptr.data();
    if (!o.opt.classes_path.empty()) {
        o.classes = read_classes(o.opt.classes_path, im.width, im.height);
        im.classes = o.classes.data();
    }
    if (!o.opt.visible_path.empty()) {
        o.visible = read_visible(o.opt.visible_path, im.width, im.height);
        im.visible = o.visible.data();
    }
    char err[256] = "";
    if (pn_stat_eval(&im, &o.opt.stat, &o.stats, statistical ? &o.gates : nullptr, err,
                     sizeof err))
        throw std::runtime_error(std::string("statistics: ") + err);
    o.have_stats = true;
    if (!statistical) o.notes.push_back("statistics reported for information; not gated");
}

void run_pov(Outcome &o)
{
    const Plane &r = o.ref.color;
    long npix = (long)r.width * r.height;
    o.mask.assign((size_t)npix, 0);
    if (!o.opt.mask_path.empty()) {
        o.mask = read_mask(o.opt.mask_path, r.width, r.height);
    } else {
        pn_edge_mask(r.px.data(), r.width, r.height, r.nchan, &o.opt.pov, o.mask.data());
    }
    if (pn_pov_eval(r.px.data(), o.test.color.px.data(), r.width, r.height, r.nchan,
                    o.mask.data(), &o.opt.pov, &o.pov, &o.gates))
        throw std::runtime_error("out of memory");
    o.have_pov = true;
}

void run_golden(Outcome &o)
{
    const Options &opt = o.opt;
    pn_golden_eval(o.ref.color.px.data(), o.test.color.px.data(), o.ref.color.values(), opt.rtol,
                   opt.atol, &o.golden);
    pn_golden_gate(&o.golden, "golden", opt.exact, opt.rtol, opt.atol, &o.gates);
    o.have_golden = true;
    if (o.ref.variance.empty() || o.test.variance.empty()) return;
    pn_golden_eval(o.ref.variance.px.data(), o.test.variance.px.data(), o.ref.variance.values(),
                   opt.rtol, opt.atol, &o.golden_var);
    pn_golden_gate(&o.golden_var, "golden_variance", opt.exact, opt.rtol, opt.atol, &o.gates);
    o.have_golden_var = true;
}

int run(Outcome &o)
{
    std::vector<Image> batch;
    load_inputs(o, batch);
    oiio_figures(o);
    pn_metrics_eval(o.ref.color.px.data(), o.test.color.px.data(), o.ref.color.values(),
                    o.opt.eps_relmse, o.opt.eps_smape, &o.metrics);
    run_stats(o, batch);
    if (o.opt.mode == Mode::Pov) run_pov(o);
    if (o.opt.mode == Mode::Golden) run_golden(o);
    o.passed = pn_gates_passed(&o.gates);
    if (!o.opt.quiet) print_report(o);
    int status = o.passed ? kExitPass : kExitFail;
    if (!o.opt.json_path.empty()) write_json(o, o.opt.json_path);
    if (!o.opt.strip_path.empty()) write_strip(o, o.opt.strip_path);
    return status;
}

} // namespace
} // namespace pn

int main(int argc, char **argv)
{
    pn::Outcome o;
    try {
        if (!pn::parse_options(argc, argv, o.opt)) return pn::kExitPass;
        OIIO::attribute("threads", o.opt.threads);
        int status = pn::run(o);
        pn_stat_result_free(&o.stats);
        return status;
    } catch (const pn::InputError &e) {
        std::fprintf(stderr, "penumbra compare: %s\n", e.msg.c_str());
        if (!o.opt.json_path.empty()) {
            try {
                pn::write_error_json(o.opt.json_path, e.msg);
            } catch (const std::exception &) {
            }
        }
        return pn::kExitBadInput;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "penumbra compare: %s\n", e.what());
        return pn::kExitFail;
    }
}
