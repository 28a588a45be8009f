/* pov_run.c - penumbra-pov: renders a scene with POV-Ray 3.7 and stores the result as our EXR
 * (`penumbra pov`).
 *
 * POV-Ray runs in a fresh temporary directory that is also its HOME (so no user povray.ini or
 * povray.conf changes the run, and its I/O restrictions allow the output), with
 *     +I<scene.pov> +Oout.exr +FE +W<w> +H<h> -D -P -V -A +WT<threads>
 * (-D: the system povray.ini turns the display on; -A: one ray through each pixel centre; +WT1
 * by default: deterministic, and timing comparable with one of our threads). Its EXR is half
 * float (2^-11 relative quantisation, docs/povray.md); we read it and write float32 in our
 * layout (exr_io.h) with the provenance as attributes, plus a JSON sidecar with the timing. */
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
#include "penumbra/image/exr_io.h"
#include "peer_run.h"
#include "pov_cli.h"
#include "pov_writer.h"
#include "penumbra/scene/scene.h"

static const char usage[] =
    "usage: penumbra pov SCENE.json|SCENE.pov -o POV.exr [--form native|spotgrid] [--grid N]\n"
    "           [--resolution WxH] [--threads T] [--json OUT.json] [--povray PATH] [--keep-temp]\n"
    "           [--plant-bias X] [--quiet]\n"
    "Renders with POV-Ray 3.7 (SCENE.json is exported first, as by penumbra export-pov) and\n"
    "writes POV.exr (float32 R,G,B from POV-Ray's half-float EXR) and POV.json (timing).\n"
    "  --form, --grid, --plant-bias   as for penumbra export-pov (SCENE.json only)\n"
    "  --resolution WxH  image size (default: the scene's film, or the film= of the .pov header)\n"
    "  --threads T       POV-Ray render threads (+WT, default 1: deterministic)\n"
    "  --json FILE       metadata path (default: POV.exr with extension .json)\n"
    "  --povray PATH     the POV-Ray binary (default: $PENUMBRA_POVRAY or povray on PATH)\n"
    "  --keep-temp       keep POV-Ray's working directory (scene, log, raw EXR) and name it\n";

enum { OPT_FORM = 256, OPT_GRID, OPT_RES, OPT_THREADS, OPT_JSON, OPT_POVRAY, OPT_KEEP, OPT_PLANT, OPT_QUIET };

static const struct option long_opts[] = {
    {"output", required_argument, 0, 'o'},       {"form", required_argument, 0, OPT_FORM},
    {"grid", required_argument, 0, OPT_GRID},    {"resolution", required_argument, 0, OPT_RES},
    {"threads", required_argument, 0, OPT_THREADS}, {"json", required_argument, 0, OPT_JSON},
    {"povray", required_argument, 0, OPT_POVRAY}, {"keep-temp", no_argument, 0, OPT_KEEP},
    {"plant-bias", required_argument, 0, OPT_PLANT}, {"quiet", no_argument, 0, OPT_QUIET},
    {"help", no_argument, 0, 'h'},               {0, 0, 0, 0}};

typedef struct run_args {
    const char *input, *out, *json, *povray;
    pn_pov_opts opts;
    bool grid_given, form_given, plant_given, keep, quiet, is_pov;
    int grid, threads;
} run_args;

typedef struct run_info {
    char dir[PN_PATH_MAX];
    char scene_hash[64], form[16], version[128];
    int grid, width, height;
    pn_pov_summary sum;
    double wall_s, cpu_s, parse_s, trace_s;
} run_info;

static bool ends_with(const char *s, const char *suf) {
    size_t n = strlen(s), m = strlen(suf);
    return n >= m && strcmp(s + n - m, suf) == 0;
}

static int parse_args(int argc, char **argv, run_args *a, pn_error *err) {
    memset(a, 0, sizeof *a);
    a->threads = 1;
    pn_pov_opts_default(&a->opts, PN_POV_SPOTGRID);
    if (pn_cli_check_long_options("pov", argc, argv, long_opts, err)) return -1;
    optind = 1;
    opterr = 0;
    int c;
    while ((c = getopt_long(argc, argv, ":o:h", long_opts, NULL)) != -1) {
        const char *v = optarg;
        int rc = 0;
        switch (c) {
        case 'o': a->out = v; break;
        case OPT_FORM:
            a->form_given = true;
            if (pn_pov_form_parse(v, &a->opts.form))
                rc = pn_error_set(err, PN_EXIT_BAD_INPUT, "--form: unknown value '%s' (expected native|spotgrid)", v);
            break;
        case OPT_GRID: rc = pn_cli_int("--grid", v, 1, 2048, &a->grid, err); a->grid_given = true; break;
        case OPT_RES: rc = pn_cli_resolution("--resolution", v, &a->opts.width, &a->opts.height, err); break;
        case OPT_THREADS: rc = pn_cli_int("--threads", v, 1, 512, &a->threads, err); break;
        case OPT_JSON: a->json = v; break;
        case OPT_POVRAY: a->povray = v; break;
        case OPT_KEEP: a->keep = true; break;
        case OPT_PLANT: rc = pn_pov_plant_parse(v, &a->opts.plant, err); a->plant_given = true; break;
        case OPT_QUIET: a->quiet = true; break;
        case 'h': fputs(usage, stdout); return 1;
        case ':': return pn_error_set(err, PN_EXIT_BAD_INPUT, "option '%s' needs a value", argv[optind - 1]);
        default:
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "unknown option '%s' (see penumbra pov --help)", argv[optind - 1]);
        }
        if (rc) return -1;
    }
    if (optind >= argc) return pn_error_set(err, PN_EXIT_BAD_INPUT, "missing SCENE.json or SCENE.pov (see --help)");
    if (argc - optind > 1)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "unexpected argument '%s' (one scene only)", argv[optind + 1]);
    a->input = argv[optind];
    if (!a->out) return pn_error_set(err, PN_EXIT_BAD_INPUT, "missing -o POV.exr");
    a->is_pov = ends_with(a->input, ".pov");
    if (a->is_pov && (a->form_given || a->grid_given || a->plant_given))
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: --form, --grid and --plant-bias apply to a SCENE.json only", a->input);
    pn_pov_plant plant = a->opts.plant;
    int w = a->opts.width, h = a->opts.height;
    pn_pov_opts_default(&a->opts, a->opts.form);
    a->opts.width = w, a->opts.height = h, a->opts.plant = plant;
    if (a->grid_given) a->opts.grid = a->grid;
    if (!a->povray) a->povray = getenv("PENUMBRA_POVRAY");
    if (!a->povray || !*a->povray) a->povray = "povray";
    return 0;
}

/* ---- the scene file in the work directory ----------------------------------------------- */

static int export_scene(const run_args *a, const char *path, run_info *ri, pn_error *err) {
    pn_scene s;
    if (pn_scene_load(a->input, &s, err)) return -1;
    pn_pov_opts o = a->opts;
    if (o.width <= 0) o.width = s.film.width, o.height = s.film.height;
    FILE *fp = fopen(path, "w");
    int rc = fp ? pn_pov_write(fp, &s, &o, &ri->sum, err)
                : pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot write: %s", path, strerror(errno));
    if (fp && fclose(fp) && !rc) rc = pn_error_set(err, PN_EXIT_RUNTIME, "%s: write error", path);
    snprintf(ri->scene_hash, sizeof ri->scene_hash, "%s", s.hash);
    snprintf(ri->form, sizeof ri->form, "%s", pn_pov_form_name(o.form));
    ri->grid = o.grid, ri->width = o.width, ri->height = o.height;
    pn_scene_free(&s);
    return rc;
}

/* Copies a .pov file into the work directory and takes form, grid, film and hash from the
 * header line penumbra export-pov writes (film only when --resolution is not given). */
static int copy_pov(const run_args *a, const char *path, run_info *ri, pn_error *err) {
    FILE *in = fopen(a->input, "rb");
    if (!in) return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot read: %s", a->input, strerror(errno));
    FILE *out = fopen(path, "wb");
    if (!out) {
        fclose(in);
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot write: %s", path, strerror(errno));
    }
    char line[512] = "";
    if (!fgets(line, sizeof line, in)) line[0] = '\0';
    fputs(line, out);
    char buf[1 << 16];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0) fwrite(buf, 1, n, out);
    int bad = ferror(in) || ferror(out);
    fclose(in);
    if (fclose(out) || bad) return pn_error_set(err, PN_EXIT_RUNTIME, "%s: copy failed", path);
    int w = 0, h = 0;
    const char *p;
    if ((p = strstr(line, " form="))) sscanf(p, " form=%15s", ri->form);
    if ((p = strstr(line, " grid="))) sscanf(p, " grid=%d", &ri->grid);
    if ((p = strstr(line, " scene_hash="))) sscanf(p, " scene_hash=%63s", ri->scene_hash);
    if ((p = strstr(line, " film="))) sscanf(p, " film=%dx%d", &w, &h);
    if (a->opts.width > 0) w = a->opts.width, h = a->opts.height;
    if (w <= 0 || h <= 0)
        return pn_error_set(err, PN_EXIT_BAD_INPUT,
                            "%s: no film size in its first line (not written by penumbra export-pov): give --resolution WxH", a->input);
    ri->width = w, ri->height = h;
    return 0;
}

/* ---- running POV-Ray ------------------------------------------------------------------------ */

/* The "(S seconds)" figure of the first log line containing key ("Parse Time", "Trace Time"). */
static double log_seconds(const char *log, const char *key) {
    const char *p = strstr(log, key);
    if (!p) return -1.0;
    const char *q = strchr(p, '(');
    const char *eol = strchr(p, '\n');
    return q && (!eol || q < eol) ? strtod(q + 1, NULL) : -1.0;
}

static int run_povray(const run_args *a, run_info *ri, pn_error *err) {
    char w[32], h[32], wt[32], log_path[PN_PATH_MAX + 16];
    snprintf(w, sizeof w, "+W%d", ri->width);
    snprintf(h, sizeof h, "+H%d", ri->height);
    snprintf(wt, sizeof wt, "+WT%d", a->threads);
    snprintf(log_path, sizeof log_path, "%s/povray.log", ri->dir);
    char *argv[] = {(char *)a->povray, "+Iscene.pov", "+Oout.exr", "+FE", w, h, "-D", "-P", "-V", "-A", wt, NULL};
    pn_peer_result pr;
    if (pn_peer_run(argv, ri->dir, log_path, true, &pr, err)) return -1;
    int status = pr.status;
    ri->wall_s = pr.wall_s;
    ri->cpu_s = pr.cpu_s;
    char *log = pn_peer_read_text(log_path);
    ri->parse_s = log ? log_seconds(log, "Parse Time") : -1.0;
    ri->trace_s = log ? log_seconds(log, "Trace Time") : -1.0;
    const char *ver = log ? strstr(log, "Ray Tracer Version ") : NULL;
    snprintf(ri->version, sizeof ri->version, "%.*s", ver ? (int)strcspn(ver + 19, " \n") : 7, ver ? ver + 19 : "unknown");
    int ok = pn_peer_ok(&pr);
    if (!ok) {
        char why[400];
        pn_peer_failure_line(log ? log : "", why, sizeof why);
        free(log);
        if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
            return pn_error_set(err, PN_EXIT_RUNTIME, "%s", why);
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s failed (%s %d) on %s: %s", a->povray,
                            WIFEXITED(status) ? "exit" : "signal", WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status),
                            a->input, why);
    }
    free(log);
    return 0;
}

/* ---- outputs ------------------------------------------------------------------------------------- */

static int write_json(const char *path, const run_args *a, const run_info *ri, int argc, char **argv, pn_error *err) {
    json_t *cmd = json_array();
    for (int i = 0; i < argc; ++i) json_array_append_new(cmd, json_string(argv[i]));
    json_t *j = json_pack("{s:s, s:s, s:s, s:s, s:i, s:i, s:i, s:i, s:s, s:s, s:o, s:f, s:f, s:f, s:f, s:s}",
                          "tool", "penumbra pov", "input", a->input, "scene_hash", ri->scene_hash, "form", ri->form,
                          "grid", ri->grid, "width", ri->width, "height", ri->height, "threads", a->threads,
                          "povray", a->povray, "povray_version", ri->version, "command", cmd,
                          "wall_s", ri->wall_s, "cpu_s", ri->cpu_s, "parse_s", ri->parse_s, "trace_s", ri->trace_s,
                          "precision", "POV-Ray EXR is half float: 2^-11 relative");
    if (!j) return pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot build JSON", path);
    if (!a->is_pov) {
        json_object_set_new(j, "light_sources", json_integer((json_int_t)ri->sum.point_lights));
        json_object_set_new(j, "shadow_rays_per_point", json_integer((json_int_t)ri->sum.shadow_rays));
    }
    json_object_set_new(j, "planted_bias", json_boolean(pn_pov_plant_active(&a->opts.plant)));
    pn_atomic at;
    if (pn_atomic_begin(&at, path, err)) return json_decref(j), -1;
    if (json_dumpf(j, at.fp, JSON_INDENT(2) | JSON_SORT_KEYS) || fputc('\n', at.fp) == EOF) {
        json_decref(j);
        pn_atomic_abort(&at);
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: write error", path);
    }
    json_decref(j);
    return pn_atomic_commit(&at, err);
}

static int write_exr(const run_args *a, const run_info *ri, int argc, char **argv, pn_error *err) {
    char raw[PN_PATH_MAX + 16], wall[32], grid[16], cmdline[2048] = "";
    snprintf(raw, sizeof raw, "%s/out.exr", ri->dir);
    pn_image img;
    if (pn_exr_read(raw, &img, err)) return -1;
    if (img.width != ri->width || img.height != ri->height) {
        pn_image_free(&img);
        return pn_error_set(err, PN_EXIT_RUNTIME, "POV-Ray wrote %dx%d, asked for %dx%d", img.width, img.height,
                            ri->width, ri->height);
    }
    for (int i = 0; i < argc; ++i)
        snprintf(cmdline + strlen(cmdline), sizeof cmdline - strlen(cmdline), "%s%s", i ? " " : "", argv[i]);
    snprintf(wall, sizeof wall, "%.6f", ri->wall_s);
    snprintf(grid, sizeof grid, "%d", ri->grid);
    pn_exr_attr attrs[] = {{"penumbra:scene_hash", ri->scene_hash}, {"penumbra:command", cmdline},
                           {"penumbra:pov_form", ri->form},         {"penumbra:pov_grid", grid},
                           {"penumbra:povray_version", ri->version}, {"penumbra:pov_wall_s", wall}};
    int rc = pn_exr_write(a->out, &img, attrs, sizeof attrs / sizeof attrs[0], err);
    pn_image_free(&img);
    return rc;
}

int main(int argc, char **argv) {
    pn_error err = {0};
    run_args a;
    /* getopt_long permutes argv; the provenance records the command as it was typed. */
    char **typed = malloc((size_t)(argc + 1) * sizeof *typed);
    if (!typed) return pn_error_set(&err, PN_EXIT_RUNTIME, "out of memory"), pn_pov_fail("pov", &err);
    memcpy(typed, argv, (size_t)(argc + 1) * sizeof *typed);
    int rc = parse_args(argc, argv, &a, &err);
    if (rc) free(typed);
    if (rc > 0) return 0;
    if (rc) return pn_pov_fail("pov", &err);
    pn_atomic_install_signal_cleanup();
    run_info ri;
    memset(&ri, 0, sizeof ri);
    if (pn_peer_mkdtemp(ri.dir, sizeof ri.dir, "penumbra-pov", &err)) {
        free(typed);
        return pn_pov_fail("pov", &err);
    }
    char scene_path[PN_PATH_MAX + 16];
    snprintf(scene_path, sizeof scene_path, "%s/scene.pov", ri.dir);
    char *json = a.json ? strdup(a.json) : pn_cli_replace_ext(a.out, ".json");
    rc = a.is_pov ? copy_pov(&a, scene_path, &ri, &err) : export_scene(&a, scene_path, &ri, &err);
    if (!rc) rc = run_povray(&a, &ri, &err);
    if (!rc) rc = write_exr(&a, &ri, argc, typed, &err);
    if (!rc) rc = write_json(json, &a, &ri, argc, typed, &err);
    if (a.keep)
        fprintf(stderr, "penumbra pov: kept %s\n", ri.dir);
    else
        pn_peer_remove_tree(ri.dir);
    free(json);
    free(typed);
    if (rc) return pn_pov_fail("pov", &err);
    if (!a.quiet)
        fprintf(stderr, "penumbra pov: %s (%s grid %d, %dx%d) in %.2f s wall (parse %.2f s, trace %.2f s)\n", a.out,
                ri.form, ri.grid, ri.width, ri.height, ri.wall_s, ri.parse_s, ri.trace_s);
    return 0;
}
