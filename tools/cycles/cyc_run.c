/* cyc_run.c - penumbra-cycles: renders a scene with Blender 3.4 Cycles and stores the result as
 * our EXR and JSON metadata (`penumbra cycles`).
 *
 * The scene is exported (cyc_writer.h) into a fresh temporary directory, which is also Blender's
 * HOME (no user preferences or scripts change the run), and rendered by
 *     blender -b --factory-startup --python scene.py -- --out DIR --spp N --seeds S,...
 *             --threads T --resolution WxH
 * One Blender process renders every seed of a --batch (start-up is ~2 s, a small render 0.1 s).
 * Blender's float32 EXR (R, G, B) is read back and written in our layout (exr_io.h) with the
 * provenance as attributes; the JSON has the Blender version, every Cycles setting as Blender
 * reports it after the script set it, and the timings. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "penumbra/util/atomic_file.h"
#include "penumbra/cli/cli.h"
#include "cyc_cli.h"
#include "cyc_writer.h"
#include "penumbra/image/exr_io.h"
#include "peer_run.h"
#include "penumbra/scene/scene.h"

#define PN_CYC_MAX_BATCH (PN_ATOMIC_MAX_LIVE - 2) /* every output is begun before any is committed */

static const char usage[] =
    "usage: penumbra cycles SCENE.json -o OUT.exr [--spp N] [--seed K] [--batch B] [--threads T]\n"
    "           [--resolution WxH] [--pattern pmj|sobol] [--branch mis|nee|bsdf] [--json OUT.json]\n"
    "           [--blender PATH]\n"
    "           [--keep-temp] [--quiet]\n"
    "Renders with Blender 3.4 Cycles (the scene exported as by penumbra export-cycles; direct\n"
    "light only, unbiased pixel-centre estimate: docs/cycles.md) and writes OUT.exr (float32\n"
    "R,G,B; no variance layer) and OUT.json (Blender version, Cycles settings, timings).\n"
    "  --spp N           samples per pixel (default 64)\n"
    "  --seed K          Cycles seed (default 1)\n"
    "  --batch B         render seeds K .. K+B-1 in one Blender process; writes OUT.seed<S>.exr\n"
    "                    for each seed S (and one OUT.json) instead of OUT.exr\n"
    "  --threads T       Cycles render threads (default 1)\n"
    "  --resolution WxH  image size (default: the scene's film)\n"
    "  --pattern P       pmj (progressive multi-jitter, Cycles' default) | sobol\n"
    "  --branch B        mis (default) | nee (lamps only) | bsdf (emissive meshes only): as for\n"
    "                    penumbra export-cycles\n"
    "  --json FILE       metadata path (default: OUT.exr with extension .json)\n"
    "  --blender PATH    the Blender binary (default: $PENUMBRA_BLENDER or blender on PATH;\n"
    "                    Debian package blender)\n"
    "  --keep-temp       keep Blender's working directory (script, log, raw EXRs) and name it\n"
    "  --set GROUP.KEY=V one Cycles setting changed after the peer's own (GROUP: cycles, render,\n"
    "                    view_settings, lamps; V a Python literal), to measure what a setting\n"
    "                    does; recorded in the JSON (overrides) and the EXR; repeatable\n"
    "  --sphere-as-point NOT EXACT, for measuring: a sphere light as a POINT lamp of its radius\n"
    "                    (a disc facing the shaded point in Cycles 3.4); docs/cycles.md\n"
    "  --plant-power-scale F  TEST ONLY, DELIBERATELY WRONG: lamp energies and emission x F\n";

enum { OPT_BATCH = PN_CYC_OPT_FIRST_OWN, OPT_THREADS, OPT_JSON, OPT_BLENDER, OPT_KEEP, OPT_SET, OPT_QUIET };
#define PN_CYC_MAX_SET 16

static const struct option long_opts[] = {
    PN_CYC_SHARED_LONG_OPTS,
    {"output", required_argument, 0, 'o'},          {"batch", required_argument, 0, OPT_BATCH},
    {"threads", required_argument, 0, OPT_THREADS}, {"json", required_argument, 0, OPT_JSON},
    {"blender", required_argument, 0, OPT_BLENDER}, {"keep-temp", no_argument, 0, OPT_KEEP},
    {"set", required_argument, 0, OPT_SET},         {"quiet", no_argument, 0, OPT_QUIET},
    {"help", no_argument, 0, 'h'},                  {0, 0, 0, 0}};

typedef struct run_args {
    const char *scene, *out, *json, *blender;
    pn_cyc_opts opts;
    int batch, threads, nset;
    const char *set[PN_CYC_MAX_SET];
    bool keep, quiet;
} run_args;

static int fail(const pn_error *err) {
    fprintf(stderr, "penumbra cycles: %s\n", err->msg[0] ? err->msg : "failed");
    return err->status ? err->status : PN_EXIT_RUNTIME;
}

static int parse_args(int argc, char **argv, run_args *a, pn_error *err) {
    memset(a, 0, sizeof *a);
    pn_cyc_opts_default(&a->opts);
    a->batch = 1, a->threads = 1;
    if (pn_cli_check_long_options("cycles", argc, argv, long_opts, err)) return -1;
    optind = 1;
    opterr = 0;
    int c;
    while ((c = getopt_long(argc, argv, ":o:h", long_opts, NULL)) != -1) {
        const char *v = optarg;
        int rc = 0;
        if ((rc = pn_cyc_shared_option(c, v, &a->opts, err)) <= 0) {
            if (rc) return -1;
            continue;
        }
        rc = 0;
        switch (c) {
        case 'o': a->out = v; break;
        case OPT_BATCH: rc = pn_cli_int("--batch", v, 1, PN_CYC_MAX_BATCH, &a->batch, err); break;
        case OPT_THREADS: rc = pn_cli_int("--threads", v, 1, 512, &a->threads, err); break;
        case OPT_JSON: a->json = v; break;
        case OPT_BLENDER: a->blender = v; break;
        case OPT_KEEP: a->keep = true; break;
        case OPT_SET:
            if (a->nset == PN_CYC_MAX_SET)
                rc = pn_error_set(err, PN_EXIT_BAD_INPUT, "--set: at most %d", PN_CYC_MAX_SET);
            else if (!strchr(v, '=') || !strchr(v, '.') || strchr(v, '.') > strchr(v, '='))
                rc = pn_error_set(err, PN_EXIT_BAD_INPUT, "--set: expected GROUP.KEY=VALUE, got '%s'", v);
            else
                a->set[a->nset++] = v;
            break;
        case OPT_QUIET: a->quiet = true; break;
        case 'h': fputs(usage, stdout); return 1;
        case ':': return pn_error_set(err, PN_EXIT_BAD_INPUT, "option '%s' needs a value", argv[optind - 1]);
        default:
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "unknown option '%s' (see penumbra cycles --help)", argv[optind - 1]);
        }
        if (rc) return -1;
    }
    if (optind >= argc) return pn_error_set(err, PN_EXIT_BAD_INPUT, "missing SCENE.json (see --help)");
    if (argc - optind > 1)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "unexpected argument '%s' (one scene only)", argv[optind + 1]);
    a->scene = argv[optind];
    if (!a->out) return pn_error_set(err, PN_EXIT_BAD_INPUT, "missing -o OUT.exr");
    if (!a->blender) a->blender = getenv("PENUMBRA_BLENDER");
    if (!a->blender || !*a->blender) a->blender = "blender";
    return 0;
}

/* OUT.exr for a single render, OUT.seed<S>.exr in a batch. */
static char *output_path(const run_args *a, unsigned long seed) {
    if (a->batch == 1) return strdup(a->out);
    char ext[48];
    snprintf(ext, sizeof ext, ".seed%lu.exr", seed);
    return pn_cli_replace_ext(a->out, ext);
}

static json_t *read_json(const char *path, pn_error *err) {
    json_error_t je;
    json_t *j = json_load_file(path, 0, &je);
    if (!j) pn_error_set(err, PN_EXIT_RUNTIME, "%s: %s", path, je.text);
    return j;
}

typedef struct run_info {
    char dir[PN_PATH_MAX];
    char hash[17];
    int width, height;
    pn_cyc_summary sum;
    pn_peer_result proc;
    json_t *meta; /* meta.json written by the script */
} run_info;

static int run_blender(const run_args *a, run_info *ri, pn_error *err) {
    char script[PN_PATH_MAX + 16], log_path[PN_PATH_MAX + 16], outdir[PN_PATH_MAX + 16], meta[PN_PATH_MAX + 16];
    char spp[32], threads[32], res[64], seeds[PN_CYC_MAX_BATCH * 12];
    snprintf(script, sizeof script, "%s/scene.py", ri->dir);
    snprintf(log_path, sizeof log_path, "%s/blender.log", ri->dir);
    snprintf(outdir, sizeof outdir, "%s/out", ri->dir);
    snprintf(meta, sizeof meta, "%s/out/meta.json", ri->dir);
    snprintf(spp, sizeof spp, "%d", a->opts.spp);
    snprintf(threads, sizeof threads, "%d", a->threads);
    snprintf(res, sizeof res, "%dx%d", ri->width, ri->height);
    seeds[0] = '\0';
    for (int i = 0; i < a->batch; ++i)
        snprintf(seeds + strlen(seeds), sizeof seeds - strlen(seeds), "%s%lu", i ? "," : "", a->opts.seed + (unsigned long)i);
    char *argv[24 + 2 * PN_CYC_MAX_SET] = {(char *)a->blender, "-b", "--factory-startup", "--python", script, "--",
                                           "--out", outdir, "--spp", spp, "--seeds", seeds, "--threads", threads,
                                           "--resolution", res};
    int n = 16;
    for (int i = 0; i < a->nset; ++i) argv[n++] = "--set", argv[n++] = (char *)a->set[i];
    argv[n] = NULL;
    if (pn_peer_run(argv, ri->dir, log_path, true, &ri->proc, err)) return -1;
    char *log = pn_peer_read_text(log_path);
    if (!pn_peer_ok(&ri->proc)) {
        const int st = ri->proc.status;
        if (WIFEXITED(st) && WEXITSTATUS(st) == 127) {
            free(log);
            return pn_error_set(err, PN_EXIT_RUNTIME,
                                "cannot run Blender '%s': not found (install the Debian package blender, as "
                                "tools/dev/setup-deps.sh does, or give --blender PATH)",
                                a->blender);
        }
        char why[400];
        const char *line = log ? strstr(log, "penumbra cycles script:") : NULL;
        if (line)
            snprintf(why, sizeof why, "%.*s", (int)strcspn(line, "\n"), line);
        else
            pn_peer_failure_line(log ? log : "", why, sizeof why);
        free(log);
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s failed (%s %d) on %s: %s", a->blender,
                            WIFEXITED(st) ? "exit" : "signal", WIFEXITED(st) ? WEXITSTATUS(st) : WTERMSIG(st), a->scene, why);
    }
    free(log);
    ri->meta = read_json(meta, err);
    return ri->meta ? 0 : -1;
}

static int export_scene(const run_args *a, run_info *ri, pn_error *err) {
    pn_scene s;
    if (pn_scene_load(a->scene, &s, err)) return -1;
    char path[PN_PATH_MAX + 16];
    snprintf(path, sizeof path, "%s/scene.py", ri->dir);
    int rc = pn_cyc_check(&s, &a->opts, err);
    FILE *fp = rc ? NULL : fopen(path, "w");
    if (!rc && !fp) rc = pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot write: %s", path, strerror(errno));
    if (fp) {
        rc = pn_cyc_write(fp, &s, &a->opts, &ri->sum, err);
        if (fclose(fp) && !rc) rc = pn_error_set(err, PN_EXIT_RUNTIME, "%s: write error", path);
    }
    snprintf(ri->hash, sizeof ri->hash, "%s", s.hash);
    ri->width = a->opts.width > 0 ? a->opts.width : s.film.width;
    ri->height = a->opts.height > 0 ? a->opts.height : s.film.height;
    pn_scene_free(&s);
    return rc;
}

static void command_line(int argc, char **argv, char *buf, size_t size) {
    buf[0] = '\0';
    for (int i = 0; i < argc; ++i) snprintf(buf + strlen(buf), size - strlen(buf), "%s%s", i ? " " : "", argv[i]);
}

/* Reads every seed's EXR and begins our outputs (all or none are committed). */
static int write_outputs(const run_args *a, run_info *ri, const char *json_path, int argc, char **argv, pn_error *err) {
    json_t *renders = json_object_get(ri->meta, "renders");
    if (!json_is_array(renders) || (int)json_array_size(renders) != a->batch)
        return pn_error_set(err, PN_EXIT_RUNTIME, "Blender's meta.json lists %zu renders, expected %d",
                            json_array_size(renders), a->batch);
    pn_atomic *outs = calloc((size_t)a->batch + 1, sizeof *outs);
    char **paths = calloc((size_t)a->batch, sizeof *paths);
    if (!outs || !paths) return free(outs), free(paths), pn_error_set(err, PN_EXIT_RUNTIME, "out of memory");
    for (int i = 0; i <= a->batch; ++i) outs[i].slot = -1;
    int rc = 0;
    char cmdline[4096], spp[32], seedtxt[32], version[64], plant[32], overrides[2048] = "";
    for (int i = 0; i < a->nset; ++i)
        snprintf(overrides + strlen(overrides), sizeof overrides - strlen(overrides), "%s%s", i ? " " : "", a->set[i]);
    command_line(argc, argv, cmdline, sizeof cmdline);
    snprintf(spp, sizeof spp, "%d", a->opts.spp);
    snprintf(version, sizeof version, "%s", json_string_value(json_object_get(ri->meta, "blender_version")) ?: "unknown");
    snprintf(plant, sizeof plant, "%.17g", a->opts.plant_power_scale);
    json_t *files = json_array();
    for (int i = 0; i < a->batch && !rc; ++i) {
        json_t *r = json_array_get(renders, (size_t)i);
        const char *raw = json_string_value(json_object_get(r, "file"));
        unsigned long seed = a->opts.seed + (unsigned long)i;
        paths[i] = output_path(a, seed);
        pn_image img;
        if (!raw) {
            rc = pn_error_set(err, PN_EXIT_RUNTIME, "Blender's meta.json: renders[%d] has no file", i);
            break;
        }
        if (pn_exr_read(raw, &img, err)) {
            rc = -1;
            break;
        }
        if (img.width != ri->width || img.height != ri->height) {
            pn_image_free(&img);
            rc = pn_error_set(err, PN_EXIT_RUNTIME, "Blender wrote %dx%d, asked for %dx%d", img.width, img.height,
                              ri->width, ri->height);
            break;
        }
        snprintf(seedtxt, sizeof seedtxt, "%lu", seed);
        pn_exr_attr attrs[] = {{"penumbra:scene_hash", ri->hash},      {"penumbra:command", cmdline},
                               {"penumbra:renderer", "blender-cycles"}, {"penumbra:blender_version", version},
                               {"penumbra:cycles_spp", spp},           {"penumbra:seed", seedtxt},
                               {"penumbra:cycles_overrides", overrides}, {"penumbra:plant_power_scale", plant}};
        size_t nattrs = sizeof attrs / sizeof attrs[0] - (a->opts.plant_power_scale == 1.0 ? 1 : 0);
        if (pn_atomic_begin(&outs[i], paths[i], err)) {
            pn_image_free(&img);
            rc = -1;
            break;
        }
        rc = pn_exr_write_to(&outs[i], &img, attrs, nattrs, PN_EXR_DEFAULT_COMPRESSION, err);
        pn_image_free(&img);
        json_array_append_new(files, json_pack("{s:s,s:I,s:O}", "file", paths[i], "seed", (json_int_t)seed,
                                               "render_s", json_object_get(r, "render_s")));
    }
    json_t *cmd = json_array();
    for (int i = 0; i < argc; ++i) json_array_append_new(cmd, json_string(argv[i]));
    json_t *j = rc ? NULL
                   : json_pack("{s:s,s:s,s:s,s:s,s:s,s:o,s:i,s:i,s:i,s:I,s:i,s:i,s:O,s:o,s:O,s:O,s:f,s:f,s:f,s:b}",
                               "tool", "penumbra cycles", "renderer", "blender-cycles", "input", a->scene,
                               "scene_hash", ri->hash, "blender", a->blender, "command", cmd, "width", ri->width,
                               "height", ri->height, "spp", a->opts.spp, "seed", (json_int_t)a->opts.seed, "batch",
                               a->batch, "threads", a->threads, "blender_version",
                               json_object_get(ri->meta, "blender_version"), "outputs", files, "cycles_settings",
                               json_object_get(ri->meta, "cycles_settings"), "build_s",
                               json_object_get(ri->meta, "build_s"), "render_s",
                               json_number_value(json_object_get(ri->meta, "render_s")), "process_wall_s",
                               ri->proc.wall_s, "process_cpu_s", ri->proc.cpu_s, "planted_bias",
                               a->opts.plant_power_scale != 1.0);
    if (rc) json_decref(files), json_decref(cmd);
    if (j) {
        json_object_set_new(j, "plant_power_scale", json_real(a->opts.plant_power_scale));
        json_object_set_new(j, "sampling_pattern", json_string(a->opts.pattern));
        json_object_set_new(j, "branch", json_string(a->opts.branch));
        json_object_set_new(j, "overrides", json_deep_copy(json_object_get(ri->meta, "overrides")));
        json_object_set_new(j, "exported",
                            json_pack("{s:I,s:I,s:I,s:I}", "lamps", (json_int_t)ri->sum.lamps, "emissive_meshes",
                                      (json_int_t)ri->sum.emissive_meshes, "meshes", (json_int_t)ri->sum.meshes,
                                      "triangles", (json_int_t)ri->sum.triangles));
        json_object_set_new(j, "variance", json_string("none: Cycles writes no variance; use batch means over seeds"));
        pn_atomic *jo = &outs[a->batch];
        if (pn_atomic_begin(jo, json_path, err)) {
            rc = -1;
        } else {
            if (json_dumpf(j, jo->fp, JSON_INDENT(2) | JSON_SORT_KEYS | JSON_REAL_PRECISION(17)) ||
                fputc('\n', jo->fp) == EOF)
                rc = pn_error_set(err, PN_EXIT_RUNTIME, "%s: write error", json_path);
        }
        json_decref(j);
    } else if (!rc) {
        rc = pn_error_set(err, PN_EXIT_RUNTIME, "cannot build the JSON metadata");
    }
    /* commit all or abort all */
    for (int i = 0; i <= a->batch; ++i) {
        if (outs[i].slot < 0) continue;
        if (!rc) {
            if (pn_atomic_commit(&outs[i], err)) rc = -1;
        } else {
            pn_atomic_abort(&outs[i]);
        }
    }
    for (int i = 0; i < a->batch; ++i) free(paths[i]);
    free(paths);
    free(outs);
    return rc;
}

int main(int argc, char **argv) {
    pn_error err = {0};
    run_args a;
    char **typed = malloc((size_t)(argc + 1) * sizeof *typed); /* getopt permutes argv */
    if (!typed) return pn_error_set(&err, PN_EXIT_RUNTIME, "out of memory"), fail(&err);
    memcpy(typed, argv, (size_t)(argc + 1) * sizeof *typed);
    int rc = parse_args(argc, argv, &a, &err);
    if (rc) free(typed);
    if (rc > 0) return 0;
    if (rc) return fail(&err);
    pn_atomic_install_signal_cleanup();
    run_info ri;
    memset(&ri, 0, sizeof ri);
    if (pn_peer_mkdtemp(ri.dir, sizeof ri.dir, "penumbra-cycles", &err)) return free(typed), fail(&err);
    char *json = a.json ? strdup(a.json) : pn_cli_replace_ext(a.out, ".json");
    rc = export_scene(&a, &ri, &err);
    if (!rc) rc = run_blender(&a, &ri, &err);
    if (!rc) rc = write_outputs(&a, &ri, json, argc, typed, &err);
    if (a.keep)
        fprintf(stderr, "penumbra cycles: kept %s\n", ri.dir);
    else
        pn_peer_remove_tree(ri.dir);
    double render_s = ri.meta ? json_number_value(json_object_get(ri.meta, "render_s")) : 0.0;
    json_decref(ri.meta);
    free(json);
    free(typed);
    if (rc) return fail(&err);
    if (!a.quiet)
        fprintf(stderr, "penumbra cycles: %s (%dx%d, %d spp, %d seed%s) in %.2f s wall (render %.2f s)\n", a.out,
                ri.width, ri.height, a.opts.spp, a.batch, a.batch > 1 ? "s" : "", ri.proc.wall_s, render_s);
    return 0;
}
