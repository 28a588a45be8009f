/* cmd_render.c - `penumbra render`: images (EXR + PNG + JSON metadata) or probe estimates (CSV). */
#define _GNU_SOURCE
#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "penumbra/util/atomic_file.h"
#include "penumbra/cli/cli.h"
#include "cli/commands.h"
#include "penumbra/testing/defect.h"
#include "penumbra/render/dist.h"
#include "penumbra/image/exr_io.h"
#include "penumbra/image/png_io.h"
#include "penumbra/scene/probes.h"
#include "penumbra/render/render.h"
#include "penumbra/render/render_dist.h"
#include "penumbra/render/replicates.h"

static const char usage[] =
    "usage: penumbra render SCENE.json -o OUT.exr [options]\n"
    "       penumbra render SCENE.json --probes PROBES.txt -o OUT.csv [options]\n"
    "options (each overrides the scene's \"render\" block):\n"
    "  --spp N               eye rays per pixel\n"
    "  --shadow-rays M       shadow rays (light samples) per eye ray\n"
    "  --light-sampling S    area | solid-angle | hemisphere | cosine | mis | projected-solid-angle\n"
    "  --pattern P           independent | grid | stratified | halton | sobol\n"
    "  --fixed-pattern       the same pattern in every pixel (default: randomised per pixel)\n"
    "  --random-pattern      randomise per pixel (overrides the scene's fixed_pattern)\n"
    "  --pixel-sampling X    center | jittered\n"
    "  --light-selection X   power | uniform | all\n"
    "  --mis-heuristic X     balance | power\n"
    "  --solid-angle-switch R  solid-angle estimator: shading points where every light's\n"
    "                        area/solid-angle density ratio spread is <= R (>= 1) are sampled by\n"
    "                        area (cheaper, same expectation); 1 = pure solid-angle (default 1000)\n"
    "  --psa-switch R        projected-solid-angle estimator: shading points where the receiver's\n"
    "                        cosine varies by <= R (>= 1) over every light are sampled as by\n"
    "                        solid-angle (cheaper, same expectation); 1 = pure (default 1)\n"
    "  --seed K              random seed (non-negative integer)\n"
    "  --replicates K        K independently randomised copies of the pattern (K x the samples);\n"
    "                        the variance layer (probes: stderr) is then the variance of their\n"
    "                        mean, calibrated for every pattern (default 1: the render's own)\n"
    "  --resolution WxH      override the film size\n"
    "  --disk-warp W         polar | concentric | rejection | naive (naive is WRONG: planted bias)\n"
    "  --triangle-warp W     conditional | heitz | naive (naive is WRONG: planted bias)\n"
    "  --threads T           worker threads (default: all CPUs); output does not depend on T\n"
    "  --visibility V        shadow-ray back-end: auto | brute-force | bvh | embree (default auto:\n"
    "                        chosen per scene); the image does not depend on it statistically\n"
    "  --png OUT.png         also write an sRGB preview\n"
    "  --exposure STOPS      preview exposure (default 0)\n"
    "  --json OUT.json       metadata path (default: OUT with extension .json)\n"
    "  --quiet               no progress bar\n"
    "  --max-memory SIZE     refuse to start when the run needs more (e.g. 512M, 8G, none;\n"
    "                        default: half of the physical memory or of the cgroup limit)\n"
    "  --partial-on-interrupt  on SIGINT/SIGTERM finish the tiles in progress and write the\n"
    "                        image so far, marked partial (exit 130); without it: no output\n";

enum {
    OPT_SPP = 256, OPT_SHADOW, OPT_LS, OPT_PATTERN, OPT_FIXED, OPT_RANDOM, OPT_PIXEL, OPT_SEL, OPT_MIS,
    OPT_SEED, OPT_RES, OPT_DISK, OPT_TRI, OPT_THREADS, OPT_PNG, OPT_EXPOSURE, OPT_JSON, OPT_QUIET, OPT_PROBES, OPT_VIS,
    OPT_MAXMEM, OPT_PARTIAL, OPT_SASWITCH, OPT_REPLICATES, OPT_PSASWITCH
};

static const struct option long_opts[] = {
    {"output", required_argument, 0, 'o'},        {"spp", required_argument, 0, OPT_SPP},
    {"shadow-rays", required_argument, 0, OPT_SHADOW}, {"light-sampling", required_argument, 0, OPT_LS},
    {"pattern", required_argument, 0, OPT_PATTERN}, {"fixed-pattern", no_argument, 0, OPT_FIXED},
    {"random-pattern", no_argument, 0, OPT_RANDOM}, {"pixel-sampling", required_argument, 0, OPT_PIXEL},
    {"light-selection", required_argument, 0, OPT_SEL}, {"mis-heuristic", required_argument, 0, OPT_MIS},
    {"seed", required_argument, 0, OPT_SEED},     {"resolution", required_argument, 0, OPT_RES},
    {"disk-warp", required_argument, 0, OPT_DISK}, {"triangle-warp", required_argument, 0, OPT_TRI},
    {"threads", required_argument, 0, OPT_THREADS}, {"png", required_argument, 0, OPT_PNG},
    {"exposure", required_argument, 0, OPT_EXPOSURE}, {"json", required_argument, 0, OPT_JSON},
    {"quiet", no_argument, 0, OPT_QUIET},         {"probes", required_argument, 0, OPT_PROBES},
    {"visibility", required_argument, 0, OPT_VIS}, {"max-memory", required_argument, 0, OPT_MAXMEM},
    {"partial-on-interrupt", no_argument, 0, OPT_PARTIAL}, {"help", no_argument, 0, 'h'},
    {"solid-angle-switch", required_argument, 0, OPT_SASWITCH},
    {"replicates", required_argument, 0, OPT_REPLICATES},
    {"psa-switch", required_argument, 0, OPT_PSASWITCH},
    {0, 0, 0, 0}};

/* What the user asked for on the command line; -1 / NULL = not given (scene default). */
typedef struct render_args {
    const char *scene, *out, *png, *json, *probes;
    int spp, shadow_rays, threads, width, height, replicates;
    int light_sampling, pattern, pixel_sampling, light_selection, mis_heuristic, fixed;
    bool seed_given, quiet, partial, max_memory_given;
    uint64_t seed, max_memory; /* max_memory 0: no limit */
    double exposure;
    double sa_switch; /* --solid-angle-switch (default PN_SA_SWITCH_DEFAULT) */
    double psa_switch; /* --psa-switch (default PN_PSA_SWITCH_DEFAULT) */
    pn_disk_warp disk_warp;
    pn_triangle_warp tri_warp;
    pn_visibility visibility;
} render_args;

static int bad_choice(pn_error *err, const char *opt, const char *v, const char *choices) {
    return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: unknown value '%s' (expected %s)", opt, v, choices);
}

static int parse_args(int argc, char **argv, render_args *a, pn_error *err) {
    memset(a, 0, sizeof *a);
    a->spp = a->shadow_rays = a->threads = a->width = -1;
    a->light_sampling = a->pattern = a->pixel_sampling = a->light_selection = a->mis_heuristic = a->fixed = -1;
    a->sa_switch = PN_SA_SWITCH_DEFAULT;
    a->replicates = 1;
    a->psa_switch = PN_PSA_SWITCH_DEFAULT;
    if (pn_cli_check_long_options("render", argc, argv, long_opts, err)) return -1;
    optind = 1;
    opterr = 0;
    int c;
    while ((c = getopt_long(argc, argv, ":o:h", long_opts, NULL)) != -1) {
        const char *v = optarg;
        int rc = 0;
        switch (c) {
        case 'o': a->out = v; break;
        case OPT_SPP: rc = pn_cli_int("--spp", v, 1, PN_MAX_SAMPLES, &a->spp, err); break;
        case OPT_SHADOW: rc = pn_cli_int("--shadow-rays", v, 1, PN_MAX_SAMPLES, &a->shadow_rays, err); break;
        case OPT_LS: {
            pn_light_sampling x;
            rc = pn_light_sampling_parse(v, &x) ? bad_choice(err, "--light-sampling", v, "area|solid-angle|hemisphere|cosine|mis|projected-solid-angle") : (a->light_sampling = (int)x, 0);
            break;
        }
        case OPT_PATTERN: {
            pn_pattern x;
            rc = pn_pattern_parse(v, &x) ? bad_choice(err, "--pattern", v, "independent|grid|stratified|halton|sobol") : (a->pattern = (int)x, 0);
            break;
        }
        case OPT_FIXED: a->fixed = 1; break;
        case OPT_RANDOM: a->fixed = 0; break;
        case OPT_PIXEL: {
            pn_pixel_sampling x;
            rc = pn_pixel_sampling_parse(v, &x) ? bad_choice(err, "--pixel-sampling", v, "center|jittered") : (a->pixel_sampling = (int)x, 0);
            break;
        }
        case OPT_SEL: {
            pn_light_selection x;
            rc = pn_light_selection_parse(v, &x) ? bad_choice(err, "--light-selection", v, "power|uniform|all") : (a->light_selection = (int)x, 0);
            break;
        }
        case OPT_MIS: {
            pn_mis_heuristic x;
            rc = pn_mis_heuristic_parse(v, &x) ? bad_choice(err, "--mis-heuristic", v, "balance|power") : (a->mis_heuristic = (int)x, 0);
            break;
        }
        case OPT_SEED: rc = pn_cli_u64("--seed", v, &a->seed, err); a->seed_given = true; break;
        case OPT_RES: rc = pn_cli_resolution("--resolution", v, &a->width, &a->height, err); break;
        case OPT_DISK: rc = pn_disk_warp_parse(v, &a->disk_warp) ? bad_choice(err, "--disk-warp", v, "polar|concentric|rejection|naive") : 0; break;
        case OPT_TRI: rc = pn_triangle_warp_parse(v, &a->tri_warp) ? bad_choice(err, "--triangle-warp", v, "conditional|heitz|naive") : 0; break;
        case OPT_THREADS: rc = pn_cli_int("--threads", v, 1, 1024, &a->threads, err); break;
        case OPT_PNG: a->png = v; break;
        case OPT_EXPOSURE: rc = pn_cli_double("--exposure", v, -64, 64, &a->exposure, err); break;
        case OPT_JSON: a->json = v; break;
        case OPT_QUIET: a->quiet = true; break;
        case OPT_PROBES: a->probes = v; break;
        case OPT_MAXMEM: rc = pn_cli_size("--max-memory", v, &a->max_memory, err); a->max_memory_given = true; break;
        case OPT_PARTIAL: a->partial = true; break;
        case OPT_REPLICATES: rc = pn_cli_int("--replicates", v, 1, PN_MAX_REPLICATES, &a->replicates, err); break;
        case OPT_SASWITCH: rc = pn_cli_double("--solid-angle-switch", v, 1.0, 1e12, &a->sa_switch, err); break;
        case OPT_PSASWITCH: rc = pn_cli_double("--psa-switch", v, 1.0, 1e12, &a->psa_switch, err); break;
        case OPT_VIS: rc = pn_visibility_parse(v, &a->visibility) ? bad_choice(err, "--visibility", v, "auto|brute-force|bvh|embree") : 0; break;
        case 'h': fputs(usage, stdout); exit(0);
        case ':': return pn_error_set(err, PN_EXIT_BAD_INPUT, "option %s needs a value", argv[optind - 1]);
        default: return pn_error_set(err, PN_EXIT_BAD_INPUT, "unknown option '%s' (see penumbra render --help)", argv[optind - 1]);
        }
        if (rc) return -1;
    }
    if (optind >= argc) return pn_error_set(err, PN_EXIT_BAD_INPUT, "missing SCENE.json (see penumbra render --help)");
    a->scene = argv[optind++];
    if (optind < argc) return pn_error_set(err, PN_EXIT_BAD_INPUT, "unexpected argument '%s'", argv[optind]);
    if (!a->out) return pn_error_set(err, PN_EXIT_BAD_INPUT, "missing -o OUT (.exr for images, .csv with --probes)");
    if (a->probes && a->png) return pn_error_set(err, PN_EXIT_BAD_INPUT, "--png makes no sense with --probes");
    if (a->probes && a->partial)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "--partial-on-interrupt is for images, not --probes");
    if (!a->max_memory_given) a->max_memory = pn_cli_default_max_memory();
    return 0;
}

static void apply_overrides(const render_args *a, pn_scene *sc) {
    pn_render_settings *s = &sc->render;
    if (a->spp > 0) s->spp = a->spp;
    if (a->shadow_rays > 0) s->shadow_rays = a->shadow_rays;
    if (a->light_sampling >= 0) s->light_sampling = (pn_light_sampling)a->light_sampling;
    if (a->pattern >= 0) s->pattern = (pn_pattern)a->pattern;
    if (a->pixel_sampling >= 0) s->pixel_sampling = (pn_pixel_sampling)a->pixel_sampling;
    if (a->light_selection >= 0) s->light_selection = (pn_light_selection)a->light_selection;
    if (a->mis_heuristic >= 0) s->mis_heuristic = (pn_mis_heuristic)a->mis_heuristic;
    if (a->fixed >= 0) s->fixed_pattern = a->fixed == 1;
    if (a->seed_given) s->seed = a->seed;
    if (a->width > 0) sc->film.width = a->width, sc->film.height = a->height;
}

/* The up-front memory estimate (--max-memory): the world's part from render.c, then ours. */
#define MEM_PER_THREAD ((uint64_t)1 << 20) /* stack pages touched, sample blocks, malloc arena */

static void render_memory(const pn_scene *sc, const render_args *a, size_t nprobes, int threads,
                          pn_mem_estimate *m) {
    memset(m, 0, sizeof *m);
    pn_render_memory_world(sc, a->visibility, m);
    if (a->probes) {
        pn_mem_add(m, "probes", nprobes * (sizeof(pn_probe) + 6 * sizeof(double)));
        if (a->replicates > 1) pn_mem_add(m, "replicate sums", nprobes * 3 * (2 * sizeof(double) + 1));
    } else {
        uint64_t px = (uint64_t)sc->film.width * (uint64_t)sc->film.height;
        pn_mem_add(m, "image planes", px * 6 * sizeof(float)); /* RGB + variance */
        if (a->replicates > 1) pn_mem_add(m, "replicate sums", px * 3 * (2 * sizeof(double) + 1));
        if (a->png) pn_mem_add(m, "PNG preview", px * 3);
    }
    pn_mem_add(m, "threads", (uint64_t)threads * MEM_PER_THREAD);
}

static json_t *options_json(const pn_scene *sc, const render_args *a) {
    const pn_render_settings *s = &sc->render;
    json_t *o = json_pack("{s:i, s:i, s:s, s:s, s:b, s:s, s:s, s:s, s:I, s:s, s:s, s:i, s:i}",
                     "spp", s->spp, "shadow_rays", s->shadow_rays, "light_sampling",
                     pn_light_sampling_name(s->light_sampling), "pattern", pn_pattern_name(s->pattern),
                     "fixed_pattern", s->fixed_pattern, "pixel_sampling", pn_pixel_sampling_name(s->pixel_sampling),
                     "light_selection", pn_light_selection_name(s->light_selection), "mis_heuristic",
                     pn_mis_heuristic_name(s->mis_heuristic), "seed", (json_int_t)s->seed, "disk_warp",
                     pn_disk_warp_name(a->disk_warp), "triangle_warp", pn_triangle_warp_name(a->tri_warp),
                     "width", sc->film.width, "height", sc->film.height);
    json_object_set_new(o, "solid_angle_switch", json_real(a->sa_switch));
    json_object_set_new(o, "replicates", json_integer(a->replicates));
    json_object_set_new(o, "psa_switch", json_real(a->psa_switch));
    return o;
}

static int write_json(pn_atomic *f, json_t *root, pn_error *err) {
    if (json_dumpf(root, f->fp, JSON_INDENT(2) | JSON_REAL_PRECISION(17)) != 0 || fputc('\n', f->fp) == EOF)
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot write: write failed", f->final_path);
    return 0;
}

/* The outputs of one run: begun together before any work (so an unwritable path fails at once,
 * not after an hour of rendering), committed together at the end, or all aborted: a failed run
 * leaves no new file and every old one untouched. */
enum { OUT_MAIN, OUT_PNG, OUT_JSON, OUT_COUNT };
typedef struct outputs {
    pn_atomic f[OUT_COUNT];
    bool used[OUT_COUNT];
} outputs;

static int outputs_begin(outputs *o, const char *paths[OUT_COUNT], pn_error *err) {
    for (int i = 0; i < OUT_COUNT; ++i) {
        o->used[i] = false;
        if (!paths[i]) continue;
        for (int k = 0; k < i; ++k)
            if (o->used[k] && strcmp(o->f[k].final_path, paths[i]) == 0)
                return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: named as two outputs", paths[i]);
        if (pn_atomic_begin(&o->f[i], paths[i], err)) return -1;
        o->used[i] = true;
    }
    return 0;
}

static void outputs_abort(outputs *o) {
    for (int i = 0; i < OUT_COUNT; ++i)
        if (o->used[i]) pn_atomic_abort(&o->f[i]), o->used[i] = false;
}

static int outputs_commit(outputs *o, pn_error *err) {
    for (int i = 0; i < OUT_COUNT; ++i) {
        if (!o->used[i]) continue;
        o->used[i] = false;
        if (pn_atomic_commit(&o->f[i], err)) {
            outputs_abort(o);
            return -1;
        }
    }
    return 0;
}

/* Mean relative variance of an image: mean over pixels and channels of the variance of the pixel
 * estimate, divided by the squared mean pixel value. A single figure for the image's noise that
 * dark pixels cannot blow up (a per-pixel ratio would divide by ~0 in the umbra). */
static double mean_relative_variance(const pn_image *img) {
    size_t n = pn_image_plane_floats(img);
    double sv = 0.0, sx = 0.0;
    for (size_t i = 0; i < n; ++i) sv += img->var[i], sx += img->rgb[i];
    double mean = sx / (double)n;
    return mean > 0.0 ? (sv / (double)n) / (mean * mean) : 0.0;
}

static json_t *stats_json(const pn_render_stats *st, int threads) {
    double sps = st->wall_s > 0 ? (double)st->shadow_rays / st->wall_s : 0.0;
    json_t *o = json_pack("{s:i, s:f, s:f, s:I, s:I, s:f, s:s, s:I}", "threads", threads, "wall_seconds", st->wall_s,
                     "cpu_seconds", st->cpu_s, "eye_rays", (json_int_t)st->eye_rays, "shadow_rays",
                     (json_int_t)st->shadow_rays, "samples_per_second", sps, "variance_estimator",
                     st->variance_estimator, "solid_angle_fallbacks", (json_int_t)st->fallbacks);
    /* Shading points the solid-angle estimator sent to the area kernel; null if not counted. */
    json_object_set_new(o, "solid_angle_switched_points", st->switched_points == PN_RENDER_NOT_COUNTED
                                                              ? json_null() : json_integer((json_int_t)st->switched_points));
    return o;
}

static int write_probes_csv(pn_atomic *f, const pn_probe *pr, size_t n, double (*E)[3], double (*se)[3],
                            pn_error *err) {
    fputs("x,y,z,nx,ny,nz,E_r,E_g,E_b,stderr_r,stderr_g,stderr_b\n", f->fp);
    for (size_t i = 0; i < n; ++i)
        fprintf(f->fp, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", pr[i].p.x,
                pr[i].p.y, pr[i].p.z, pr[i].n.x, pr[i].n.y, pr[i].n.z, E[i][0], E[i][1], E[i][2], se[i][0],
                se[i][1], se[i][2]);
    if (ferror(f->fp)) return pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot write: write failed", f->final_path);
    return 0;
}

static char *command_line(int argc, char **argv) {
    size_t len = 16;
    for (int i = 0; i < argc; ++i) len += strlen(argv[i]) + 1;
    char *s = malloc(len);
    if (!s) return NULL;
    strcpy(s, "penumbra");
    for (int i = 0; i < argc; ++i) strcat(s, " "), strcat(s, argv[i]);
    return s;
}

/* ---- --partial-on-interrupt ------------------------------------------------------------------
 * The first SIGINT/SIGTERM asks the render to stop (no new tile; tiles in progress finish), and
 * the command then writes what it has, marked partial. A second signal gives up at once: temp
 * files removed, no output, exit 130, as without the flag. Everything here is
 * async-signal-safe: an atomic store, unlink(2), write(2), _exit(2). */
static volatile sig_atomic_t interrupted_by;

static void say(const char *s) {
    size_t n = strlen(s);
    while (n > 0) {
        ssize_t w = write(STDERR_FILENO, s, n);
        if (w <= 0) return;
        s += w, n -= (size_t)w;
    }
}

static void on_interrupt(int sig) {
    if (interrupted_by) {
        pn_atomic_unlink_all_live();
        say("penumbra render: second signal: stopped at once, incomplete output files removed\n");
        _exit(PN_EXIT_INTERRUPTED);
    }
    interrupted_by = sig;
    pn_render_request_stop();
}

static void install_partial_handler(void) {
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_interrupt;
    sigemptyset(&sa.sa_mask);
    sigaddset(&sa.sa_mask, SIGINT);
    sigaddset(&sa.sa_mask, SIGTERM);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

static const char *signal_name(int sig) { return sig == SIGTERM ? "SIGTERM" : "SIGINT"; }

/* One line on stderr for a render with NaN/Inf values (never for a valid scene: a bug). */
static void report_non_finite(const pn_render_stats *st, int width, bool probes) {
    if (st->non_finite_pixels == 0 && st->non_finite_samples == 0) return;
    long long f = (long long)st->first_non_finite;
    if (probes)
        fprintf(stderr, "penumbra render: WARNING: %llu non-finite (NaN/Inf) probe estimates (first: probe %lld)%s\n",
                (unsigned long long)st->non_finite_pixels, f, st->planted_non_finite ? " [planted]" : "");
    else
        fprintf(stderr,
                "penumbra render: WARNING: %llu non-finite (NaN/Inf) samples, %llu non-finite pixels (first at "
                "pixel (%lld, %lld))%s\n",
                (unsigned long long)st->non_finite_samples, (unsigned long long)st->non_finite_pixels,
                f < 0 ? -1 : f % width, f < 0 ? -1 : f / width, st->planted_non_finite ? " [planted]" : "");
}

static json_t *work_json(const pn_render_stats *st, bool partial) {
    return json_pack("{s:b, s:I, s:I, s:I, s:I, s:I, s:I}", "partial", partial, "tiles_done",
                     (json_int_t)st->items_done, "tiles_total", (json_int_t)st->items_total, "pixels_done",
                     (json_int_t)st->pixels_done, "pixels_total", (json_int_t)st->pixels_total,
                     "non_finite_samples", (json_int_t)st->non_finite_samples, "non_finite_pixels",
                     (json_int_t)st->non_finite_pixels);
}

#ifdef PN_TEST_DEFECTS
/* Test-hooks build only (defect.h): the planted defect named by PENUMBRA_TEST_DEFECT, handed
 * to the library before anything renders; an unknown name is bad input. */
static int test_defect_from_env(pn_error *err) {
    const char *v = getenv("PENUMBRA_TEST_DEFECT");
    pn_defect d = PN_DEFECT_NONE;
    if (v && *v && pn_defect_parse(v, &d))
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "PENUMBRA_TEST_DEFECT: unknown defect '%s' (see penumbra test-defects)", v);
    pn_defect_set(d);
    return 0;
}
#endif

int pn_cmd_render(int argc, char **argv, pn_error *err) { return pn_cmd_render_dist(argc, argv, NULL, err); }

/* The identity every rank of a distributed run must share (dist.h): what it renders. */
/* PENUMBRA_PLANT_NONFINITE=X,Y (render.h), into the integrator: the pixel index, -1 when unset. */
static int planted_pixel(int width, int height, int64_t *out, pn_error *err) {
    *out = -1;
    const char *v = getenv("PENUMBRA_PLANT_NONFINITE");
    if (!v || !*v) return 0;
    const char *comma = strchr(v, ',');
    char xs[32];
    int x, y;
    pn_error e = {0};
    if (!comma || (size_t)(comma - v) >= sizeof xs)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "PENUMBRA_PLANT_NONFINITE: expected X,Y, got '%s'", v);
    memcpy(xs, v, (size_t)(comma - v));
    xs[comma - v] = '\0';
    if (pn_cli_int("PENUMBRA_PLANT_NONFINITE x", xs, 0, width - 1, &x, &e) ||
        pn_cli_int("PENUMBRA_PLANT_NONFINITE y", comma + 1, 0, height - 1, &y, &e))
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s", e.msg);
    *out = (int64_t)y * width + x;
    return 0;
}

static void run_identity(const pn_scene *sc, const pn_world *world, const pn_probe *probes, size_t nprobes,
                         char *buf, size_t len) {
    snprintf(buf, len, "scene %s, film %dx%d, %zu probes %016llx, visibility %s", sc->hash, sc->film.width,
             sc->film.height, nprobes, (unsigned long long)pn_dist_hash(probes, nprobes * sizeof *probes),
             pn_visibility_name(pn_world_visibility(world)));
}

int pn_cmd_render_dist(int argc, char **argv, pn_dist *d, pn_error *err) {
    render_args a;
    char *cmd = command_line(argc, argv); /* before getopt permutes argv */
    if (parse_args(argc, argv, &a, err)) {
        free(cmd);
        return -1;
    }
#ifdef PN_TEST_DEFECTS
    if (test_defect_from_env(err)) {
        free(cmd);
        return -1;
    }
#endif
    pn_scene sc;
    int load_rc = pn_scene_load(a.scene, &sc, err);
    if (pn_dist_check(d, "the scene", load_rc, load_rc ? NULL : sc.hash, err)) {
        if (!load_rc) pn_scene_free(&sc);
        free(cmd);
        return -1;
    }
    apply_overrides(&a, &sc);
    int threads = a.threads > 0 ? a.threads : d ? d->default_threads : pn_cli_default_threads();
    bool root = !d || d->rank == 0; /* the process that writes the outputs */
    pn_world *world = NULL;
    pn_integrator it;
    bool it_ok = false;
    pn_probe *probes = NULL;
    size_t nprobes = 0;
    double(*E)[3] = NULL, (*se)[3] = NULL;
    pn_image img = {0};
    char *json_path = a.json ? strdup(a.json) : pn_cli_replace_ext(a.out, ".json");
    json_t *meta = NULL;
    int rc = -1;
    bool partial = false;
    pn_render_stats st;
    st.switched_points = PN_RENDER_NOT_COUNTED;
    outputs out;
    memset(&out, 0, sizeof out);
    if (!json_path || !cmd) {
        pn_error_set(err, PN_EXIT_RUNTIME, "out of memory");
        goto set_up_failed;
    }
    if (a.probes && pn_probes_load(a.probes, &probes, &nprobes, err)) goto set_up_failed;
    pn_mem_estimate mem;
    render_memory(&sc, &a, nprobes, threads, &mem);
    if (pn_mem_check(&mem, a.max_memory, a.max_memory_given, err)) goto set_up_failed;
    if (pn_world_build_ex(&sc, a.visibility, &world, err)) goto set_up_failed;
    if (pn_integrator_init(&it, &sc, world, &sc.render, a.disk_warp, a.tri_warp, err)) goto set_up_failed;
    it_ok = true;
    {   /* the test hooks of the environment (integrator.h, render.h); the library reads none */
        pn_planted_bias pb;
        if (pn_planted_bias_parse(getenv("PENUMBRA_PLANT_BIAS"), &pb, err)) goto set_up_failed;
        pb.drop_light_cos |= it.bias.drop_light_cos; /* a planted defect may have set it */
        it.bias = pb;
        int w = sc.film.width, h = sc.film.height;
        if (a.probes) w = nprobes > 0 ? (int)(nprobes < PN_MAX_PROBES ? nprobes : PN_MAX_PROBES) : 1, h = 1;
        if (planted_pixel(w, h, &it.plant_nonfinite, err)) goto set_up_failed;
    }
    it.sa_switch_ratio = a.sa_switch;
    it.psa_switch_ratio = a.psa_switch;
    if (a.partial) install_partial_handler();
    else if (root) pn_atomic_install_signal_cleanup(); /* the other ranks write no file */
    const char *paths[OUT_COUNT] = {a.out, a.png, json_path};
    if (root && outputs_begin(&out, paths, err)) goto set_up_failed;
    if (d) {
        /* Every rank checks in with what it is about to render (dist.h). */
        char identity[256];
        run_identity(&sc, world, probes, nprobes, identity, sizeof identity);
        if (pn_dist_check(d, "the set-up", 0, identity, err)) goto done;
    }
    if (0) {
    set_up_failed:
        pn_dist_check(d, "the set-up", -1, NULL, err);
        goto done;
    }
    if (it.bias.text && !a.quiet && root)
        fprintf(stderr, "penumbra render: WARNING: planted bias active (PENUMBRA_PLANT_BIAS=%s): output is wrong on purpose\n", it.bias.text);
    meta = json_pack("{s:s, s:s, s:s, s:s, s:o}", "format", "penumbra-render/1", "command", cmd, "scene", a.scene,
                     "scene_hash", sc.hash, "options", options_json(&sc, &a));
    if (it.bias.text) json_object_set_new(meta, "planted_bias", json_string(it.bias.text));
#ifdef PN_TEST_DEFECTS
    if (pn_defect_active != PN_DEFECT_NONE) {
        const char *name = pn_defect_name(pn_defect_active);
        if (!a.quiet)
            fprintf(stderr, "penumbra render: WARNING: planted defect active (PENUMBRA_TEST_DEFECT=%s): output is wrong on purpose\n", name);
        json_object_set_new(meta, "test_defect", json_string(name));
        if (!it.bias.text) {
            char text[96];
            snprintf(text, sizeof text, "test-defect=%s", name);
            json_object_set_new(meta, "planted_bias", json_string(text));
        }
    }
    json_object_set_new(meta, "test_hooks", json_true());
#endif
    json_object_set_new(meta, "visibility", json_string(pn_visibility_name(pn_world_visibility(world))));
    if (a.probes) {
        E = calloc(nprobes ? nprobes : 1, sizeof *E);
        se = calloc(nprobes ? nprobes : 1, sizeof *se);
        if (!E || !se) {
            pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for %zu probes", nprobes);
            goto done;
        }
        if (pn_render_probes_replicated(&it, a.replicates, d, probes, nprobes, threads, a.quiet, E, se, &st, err))
            goto done;
        if (!root) goto other_rank;
        if (write_probes_csv(&out.f[OUT_MAIN], probes, nprobes, E, se, err)) goto done;
        json_object_set_new(meta, "probes", json_pack("{s:s, s:I}", "file", a.probes, "count", (json_int_t)nprobes));
        json_object_update_new(meta, stats_json(&st, threads));
        json_object_set_new(meta, "non_finite_samples", json_integer((json_int_t)st.non_finite_samples));
        json_object_set_new(meta, "non_finite_probes", json_integer((json_int_t)st.non_finite_pixels));
        report_non_finite(&st, 0, true);
    } else {
        if (pn_render_image_replicated(&it, a.replicates, d, threads, a.quiet, &img, &st, err)) goto done;
        if (!root) goto other_rank;
        partial = st.items_done < st.items_total;
        char seed[32], done_text[64];
        snprintf(seed, sizeof seed, "%llu", (unsigned long long)sc.render.seed);
        snprintf(done_text, sizeof done_text, "%llu of %llu tiles", (unsigned long long)st.items_done,
                 (unsigned long long)st.items_total);
        /* A partial image says so in its header (penumbra compare refuses it) and its unrendered
         * pixels have variance +inf (render.h), which compare refuses too. */
        pn_exr_attr attrs[] = {{"penumbra:scene_hash", sc.hash}, {"penumbra:command", cmd}, {"penumbra:seed", seed},
                               {"penumbra:variance", "variance of the pixel mean, estimator in the .json"},
                               {"penumbra:partial", done_text}};
        size_t nattrs = sizeof attrs / sizeof attrs[0] - (partial ? 0 : 1);
        if (pn_exr_write_to(&out.f[OUT_MAIN], &img, attrs, nattrs, PN_EXR_DEFAULT_COMPRESSION, err)) goto done;
        if (a.png && pn_png_write_preview_to(&out.f[OUT_PNG], &img, a.exposure, err)) goto done;
        json_t *stats = stats_json(&st, threads);
        double relvar = partial ? NAN : mean_relative_variance(&img);
        bool ok = isfinite(relvar) && st.non_finite_pixels == 0;
        json_object_set_new(stats, "mean_relative_variance", ok ? json_real(relvar) : json_null());
        json_object_set_new(stats, "efficiency",
                            ok && relvar > 0 && st.wall_s > 0 ? json_real(1.0 / (relvar * st.wall_s)) : json_null());
        json_object_update_new(meta, stats);
        json_object_update_new(meta, work_json(&st, partial));
        json_object_set_new(meta, "outputs", json_pack("{s:s, s:s?}", "exr", a.out, "png", a.png));
        report_non_finite(&st, img.width, false);
    }
    if (d) json_object_set_new(meta, "distributed", pn_dist_json(d));
    if (write_json(&out.f[OUT_JSON], meta, err) || outputs_commit(&out, err)) goto done;
    if (d && partial && !interrupted_by) {
        pn_error_set(err, PN_EXIT_INTERRUPTED, "another rank was interrupted: wrote a PARTIAL image %s (%llu of %llu "
                     "tiles; marked penumbra:partial, not comparable)", a.out, (unsigned long long)st.items_done,
                     (unsigned long long)st.items_total);
        goto done;
    }
    if (interrupted_by) {
        /* Only with --partial-on-interrupt: otherwise the signal ended the process already. */
        if (partial)
            pn_error_set(err, PN_EXIT_INTERRUPTED, "interrupted (%s): wrote a PARTIAL image %s (%llu of %llu tiles, "
                         "%llu of %llu pixels; marked penumbra:partial, not comparable)",
                         signal_name(interrupted_by), a.out, (unsigned long long)st.items_done,
                         (unsigned long long)st.items_total, (unsigned long long)st.pixels_done,
                         (unsigned long long)st.pixels_total);
        else
            pn_error_set(err, PN_EXIT_INTERRUPTED, "interrupted (%s) after the last tile: %s is complete",
                         signal_name(interrupted_by), a.out);
        goto done;
    }
    if (!a.quiet)
        fprintf(stderr, "penumbra render: %s (%.3f s, %.1f M shadow rays/s)\n", a.out, st.wall_s,
                st.wall_s > 0 ? 1e-6 * (double)st.shadow_rays / st.wall_s : 0.0);
other_rank:
    rc = 0;
done:
    outputs_abort(&out);
    json_decref(meta);
    free(json_path);
    free(cmd);
    free(E);
    free(se);
    free(probes);
    pn_image_free(&img);
    if (it_ok) pn_integrator_free(&it);
    pn_world_free(world);
    pn_scene_free(&sc);
    return rc;
}
