/* ref_cmd.c - the `penumbra reference` command: options, outputs, metadata; in one process or
 * as one rank of a distributed run (dist.h). */
#define _GNU_SOURCE
#include "ref_cmd.h"

#include <getopt.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "penumbra/util/atomic_file.h"
#include "penumbra/cli/cli.h"
#include "penumbra/image/exr_io.h"
#include "penumbra/scene/probes.h"
#include "ref_run.h"
#include "penumbra/render/render.h"

static const char usage[] =
    "usage: penumbra reference SCENE.json -o REF.exr [options]\n"
    "       penumbra reference SCENE.json --probes PROBES.txt -o OUT.csv [--json OUT.json] [options]\n"
    "Exact direct irradiance: closed forms with CGAL-exact visibility, no Monte Carlo.\n"
    "options:\n"
    "  --threads T        worker processes (default: all CPUs); output does not depend on T\n"
    "  --resolution WxH   override the film size\n"
    "  --json OUT.json    metadata (image) or per-light values (probes)\n"
    "  --exact            clip and project in exact arithmetic too (slow; the hybrid default\n"
    "                     agrees with it to ~1e-15)\n"
    "  --classes OUT.exr  also write each pixel's class (R = G = B = code: 0 background, 1 lit,\n"
    "                     2 penumbra, 3 umbra, 4 unlit, 5 light seen by the camera)\n"
    "  --visible-fraction OUT.exr  also write each pixel's visible fraction E / E0 of its\n"
    "                     unoccluded irradiance (R = G = B; compare --visible-fraction)\n"
    "  --stats            print timing and counters (key=value) on stdout\n"
    "  --quiet            no progress bar\n"
    "  --max-memory SIZE  refuse to start when the run needs more (e.g. 512M, 8G, none;\n"
    "                     default: half of the physical memory or of the cgroup limit)\n";

enum { OPT_THREADS = 256, OPT_RES, OPT_JSON, OPT_EXACT, OPT_STATS, OPT_QUIET, OPT_PROBES, OPT_MAXMEM, OPT_CLASSES,
       OPT_VISIBLE };

static const struct option long_opts[] = {
    {"output", required_argument, 0, 'o'},   {"threads", required_argument, 0, OPT_THREADS},
    {"resolution", required_argument, 0, OPT_RES}, {"json", required_argument, 0, OPT_JSON},
    {"exact", no_argument, 0, OPT_EXACT},    {"stats", no_argument, 0, OPT_STATS},
    {"quiet", no_argument, 0, OPT_QUIET},    {"probes", required_argument, 0, OPT_PROBES},
    {"max-memory", required_argument, 0, OPT_MAXMEM}, {"help", no_argument, 0, 'h'},
    {"classes", required_argument, 0, OPT_CLASSES}, {"visible-fraction", required_argument, 0, OPT_VISIBLE},
    {0, 0, 0, 0}};

typedef struct ref_args {
    const char *scene, *out, *json, *probes, *classes, *visible;
    int threads, width, height;
    bool exact, stats, quiet, help, max_memory_given;
    uint64_t max_memory; /* 0: no limit */
} ref_args;

static int parse_args(int argc, char **argv, ref_args *a, pn_error *err) {
    memset(a, 0, sizeof *a);
    if (pn_cli_check_long_options("reference", argc, argv, long_opts, err)) return -1;
    opterr = 0;
    optind = 1;
    int c;
    while ((c = getopt_long(argc, argv, ":o:h", long_opts, NULL)) != -1) {
        const char *v = optarg;
        switch (c) {
        case 'o': a->out = v; break;
        case 'h': a->help = true; return 0;
        case OPT_THREADS:
            if (pn_cli_int("--threads", v, 1, 256, &a->threads, err)) return -1;
            break;
        case OPT_RES:
            if (pn_cli_resolution("--resolution", v, &a->width, &a->height, err)) return -1;
            break;
        case OPT_JSON: a->json = v; break;
        case OPT_CLASSES: a->classes = v; break;
        case OPT_VISIBLE: a->visible = v; break;
        case OPT_EXACT: a->exact = true; break;
        case OPT_STATS: a->stats = true; break;
        case OPT_QUIET: a->quiet = true; break;
        case OPT_PROBES: a->probes = v; break;
        case OPT_MAXMEM:
            if (pn_cli_size("--max-memory", v, &a->max_memory, err)) return -1;
            a->max_memory_given = true;
            break;
        case ':':
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "option %s needs a value", argv[optind - 1]);
        default:
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "unknown option '%s' (see penumbra reference --help)", argv[optind - 1]);
        }
    }
    if (optind >= argc) return pn_error_set(err, PN_EXIT_BAD_INPUT, "missing SCENE.json (see penumbra reference --help)");
    a->scene = argv[optind++];
    if (optind < argc) return pn_error_set(err, PN_EXIT_BAD_INPUT, "unexpected argument '%s'", argv[optind]);
    if (!a->out) return pn_error_set(err, PN_EXIT_BAD_INPUT, "missing -o OUT (.exr, or .csv with --probes)");
    if (!a->max_memory_given) a->max_memory = pn_cli_default_max_memory();
    return 0;
}

/* Outputs are begun before any computing (an unwritable path fails at once) and committed
 * together at the end, or all aborted: a failed run leaves no new file (as in penumbra render). */
static int write_json(pn_atomic *f, json_t *root, pn_error *err) {
    if (!root) return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for JSON");
    if (json_dumpf(root, f->fp, JSON_INDENT(2) | JSON_REAL_PRECISION(17)) != 0 || fputc('\n', f->fp) == EOF)
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: write failed", f->final_path);
    return 0;
}

static json_t *stats_json(const pn_par_report *r, size_t items, int threads) {
    return json_pack("{s:i, s:I, s:f, s:f, s:f, s:I, s:I, s:I}", "threads", threads, "points", (json_int_t)items,
                     "wall_seconds", r->wall_s, "cpu_seconds", r->cpu_s, "us_per_point_cpu",
                     items ? 1e6 * r->cpu_s / (double)items : 0.0, "closed_form", (json_int_t)r->stats.closed,
                     "boolean", (json_int_t)r->stats.boolean, "umbra", (json_int_t)r->stats.umbra);
}

static void print_stats(const char *what, const pn_par_report *r, size_t items, int threads) {
    printf("reference stats: %s=%zu threads=%d wall_s=%.4f cpu_s=%.4f us_per_%s_wall=%.3f us_per_%s_cpu=%.3f "
           "closed_form=%llu boolean=%llu umbra=%llu\n",
           what, items, threads, r->wall_s, r->cpu_s, what, items ? 1e6 * r->wall_s / (double)items : 0.0, what,
           items ? 1e6 * r->cpu_s / (double)items : 0.0, (unsigned long long)r->stats.closed,
           (unsigned long long)r->stats.boolean, (unsigned long long)r->stats.umbra);
}

static int write_probe_csv(pn_atomic *out, const pn_scene *sc, const pn_probe *pr, size_t n, const double *E,
                           pn_error *err) {
    pn_atomic f = *out;
    fputs("x,y,z,nx,ny,nz,E_r,E_g,E_b,stderr_r,stderr_g,stderr_b", f.fp);
    for (size_t l = 0; l < sc->nlights; l++) fprintf(f.fp, ",E%zu_r,E%zu_g,E%zu_b", l, l, l);
    fputc('\n', f.fp);
    for (size_t i = 0; i < n; i++) {
        const double *e = E + i * 3 * sc->nlights;
        double t[3] = {0, 0, 0};
        for (size_t l = 0; l < sc->nlights; l++)
            for (int c = 0; c < 3; c++) t[c] += e[3 * l + c];
        fprintf(f.fp, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,0,0,0", pr[i].p.x, pr[i].p.y, pr[i].p.z,
                pr[i].n.x, pr[i].n.y, pr[i].n.z, t[0], t[1], t[2]);
        for (size_t l = 0; l < 3 * sc->nlights; l++) fprintf(f.fp, ",%.17g", e[l]);
        fputc('\n', f.fp);
    }
    if (ferror(f.fp)) return pn_error_set(err, PN_EXIT_RUNTIME, "%s: write failed", f.final_path);
    return 0;
}

static json_t *probe_json(const pn_scene *sc, const pn_probe *pr, size_t n, const double *E) {
    json_t *arr = json_array();
    for (size_t i = 0; arr && i < n; i++) {
        const double *e = E + i * 3 * sc->nlights;
        json_t *lights = json_array();
        double t[3] = {0, 0, 0};
        for (size_t l = 0; l < sc->nlights; l++) {
            json_array_append_new(lights, json_pack("[f,f,f]", e[3 * l], e[3 * l + 1], e[3 * l + 2]));
            for (int c = 0; c < 3; c++) t[c] += e[3 * l + c];
        }
        json_array_append_new(arr, json_pack("{s:[f,f,f], s:[f,f,f], s:[f,f,f], s:o}", "point", pr[i].p.x, pr[i].p.y,
                                             pr[i].p.z, "normal", pr[i].n.x, pr[i].n.y, pr[i].n.z, "E", t[0], t[1],
                                             t[2], "E_per_light", lights));
    }
    return arr;
}

/* The up-front memory estimate (--max-memory; docs/hardening.md). Besides the world (as in
 * render): the occluder candidate lists (an upper bound: every light primitive x every
 * primitive), the results in double twice (the workers' shared mapping and the copy it is
 * gathered into) and the float image, and an allowance per worker process for CGAL's
 * arrangements and the pages a fork copies (measured: a whole run of a canonical scene at
 * 24x24 on one process peaks at 5.5-7 MB resident). */
#define MEM_PER_WORKER ((uint64_t)16 << 20)

static void reference_memory(const pn_scene *sc, size_t nprobes, bool probes, int procs, pn_mem_estimate *m) {
    memset(m, 0, sizeof *m);
    pn_render_memory_world(sc, PN_VIS_AUTO, m);
    uint64_t n = pn_render_scene_prims(sc, NULL), nl = 0;
    for (size_t i = 0; i < sc->nlights; i++)
        nl += sc->lights[i].geom.type == PN_SHAPE_MESH ? sc->lights[i].geom.u.mesh.ntriangles : 1;
    pn_mem_add(m, "occluder candidates", (nl * n + n + 1) * sizeof(size_t));
    if (probes) {
        pn_mem_add(m, "probes", nprobes * (sizeof(pn_probe) + 2 * 3 * (sc->nlights ? sc->nlights : 1) * sizeof(double)));
    } else {
        uint64_t px = (uint64_t)sc->film.width * (uint64_t)sc->film.height;
        pn_mem_add(m, "image", px * (6 * sizeof(float) + 2 * 3 * sizeof(double)));
    }
    pn_mem_add(m, "workers", (uint64_t)procs * MEM_PER_WORKER);
}

/* A per-pixel map (R = G = B) beside the reference image: the scene hash, its kind and one
 * attribute saying what the values are; the image is freed, written or not. */
static int write_map(pn_atomic *out, const pn_scene *sc, pn_image *map, const char *kind, const char *key,
                     const char *value, pn_error *err) {
    pn_exr_attr attrs[] = {{"penumbra:scene_hash", sc->hash}, {"penumbra:kind", kind}, {key, value}};
    int rc = pn_exr_write_to(out, map, attrs, sizeof attrs / sizeof attrs[0], PN_EXR_ZIPS, err);
    pn_image_free(map);
    return rc;
}

int pn_ref_cmd_dist(int argc, char **argv, pn_dist *d, pn_error *err) {
    ref_args a;
    if (parse_args(argc, argv, &a, err)) return -1;
    if (a.help) {
        fputs(usage, stdout);
        return 0;
    }
    pn_scene sc;
    int load_rc = pn_scene_load(a.scene, &sc, err);
    if (pn_dist_check(d, "the scene", load_rc, load_rc ? NULL : sc.hash, err)) {
        if (!load_rc) pn_scene_free(&sc);
        return -1;
    }
    if (a.width) sc.film.width = a.width, sc.film.height = a.height;
    int threads = a.threads ? a.threads : d ? d->default_threads : pn_cli_default_threads();
    bool root = !d || d->rank == 0; /* the process that writes the outputs */
    pn_ref_scene rs;
    pn_probe *probes = NULL;
    double *E = NULL;
    pn_image img = {0};
    json_t *meta = NULL;
    int rc = -1;
    pn_atomic out_main, out_json, out_cls, out_vis;
    bool main_open = false, json_open = false, cls_open = false, vis_open = false;
    unsigned char *classes = NULL;
    float *visible = NULL;
    pn_image cls_img = {0};
    memset(&rs, 0, sizeof rs);
    size_t nprobes = 0;
    const char *outs[] = {a.out, a.json, a.classes, a.visible};
    for (int i = 0; i < 4; i++)
        for (int j = i + 1; j < 4; j++)
            if (outs[i] && outs[j] && strcmp(outs[i], outs[j]) == 0) {
                pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: named as two outputs", outs[j]);
                goto set_up_failed;
            }
    if ((a.classes || a.visible) && a.probes) {
        pn_error_set(err, PN_EXIT_BAD_INPUT, "%s is for images, not --probes", a.classes ? "--classes" : "--visible-fraction");
        goto set_up_failed;
    }
    if (a.probes && pn_probes_load(a.probes, &probes, &nprobes, err)) goto set_up_failed;
    pn_mem_estimate mem;
    reference_memory(&sc, nprobes, a.probes != NULL, threads, &mem);
    if (pn_mem_check(&mem, a.max_memory, a.max_memory_given, err)) goto set_up_failed;
    if (root) {
        pn_atomic_install_signal_cleanup(); /* the other ranks of a distributed run write no file */
        if (pn_atomic_begin(&out_main, a.out, err)) goto set_up_failed;
        main_open = true;
    }
    if (root && a.json) {
        if (pn_atomic_begin(&out_json, a.json, err)) goto set_up_failed;
        json_open = true;
    }
    if (root && a.classes) {
        if (pn_atomic_begin(&out_cls, a.classes, err)) goto set_up_failed;
        cls_open = true;
    }
    if (root && a.visible) {
        if (pn_atomic_begin(&out_vis, a.visible, err)) goto set_up_failed;
        vis_open = true;
    }
    if (a.classes && !(classes = malloc((size_t)sc.film.width * (size_t)sc.film.height))) {
        pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for the pixel classes");
        goto set_up_failed;
    }
    if (a.visible && !(visible = malloc((size_t)sc.film.width * (size_t)sc.film.height * sizeof *visible))) {
        pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for the visible fractions");
        goto set_up_failed;
    }
    if (pn_ref_scene_init(&rs, &sc, err)) goto set_up_failed;
    rs.vis_flags = a.exact ? PN_VIS_EXACT : 0;
    if (d) {
        char identity[160];
        snprintf(identity, sizeof identity, "scene %s, film %dx%d, %zu probes %016llx, exact %d", sc.hash,
                 sc.film.width, sc.film.height, nprobes,
                 (unsigned long long)pn_dist_hash(probes, nprobes * sizeof *probes), (int)a.exact);
        if (pn_dist_check(d, "the set-up", 0, identity, err)) goto done;
    }
    if (0) {
    set_up_failed:
        pn_dist_check(d, "the set-up", -1, NULL, err);
        goto done;
    }
    pn_par_report rep;
    size_t n_items_probe = 0;
    if (a.probes) {
        size_t n = nprobes;
        if (!(E = malloc(n * 3 * (sc.nlights ? sc.nlights : 1) * sizeof *E))) {
            pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for %zu probes", n);
            goto done;
        }
        n_items_probe = n;
        if (d ? pn_ref_probe_values_dist(d, &rs, probes, n, threads, E, &rep, err)
              : pn_ref_probe_values(&rs, probes, n, threads, a.quiet, E, &rep, err))
            goto done;
        if (!root) goto other_rank;
        if (write_probe_csv(&out_main, &sc, probes, n, E, err)) goto done;
        if (a.json) {
            meta = json_pack("{s:s, s:s, s:s, s:s, s:o, s:o}", "format", "penumbra-reference-probes/1", "scene",
                             a.scene, "scene_hash", sc.hash, "probes", a.probes, "stats", stats_json(&rep, n, threads),
                             "values", probe_json(&sc, probes, n, E));
            if (d) json_object_set_new(meta, "distributed", pn_dist_json(d));
            if (write_json(&out_json, meta, err)) goto done;
        }
    } else {
        if (d ? pn_ref_render_dist(d, &rs, threads, &img, classes, visible, &rep, err)
              : pn_ref_render_ex(&rs, threads, a.quiet, &img, classes, visible, &rep, err))
            goto done;
        if (!root) goto other_rank;
        size_t npx = (size_t)sc.film.width * (size_t)sc.film.height;
        if (a.classes) {
            if (pn_image_alloc(&cls_img, sc.film.width, sc.film.height, false, err)) goto done;
            for (size_t i = 0; i < 3 * npx; i++) cls_img.rgb[i] = (float)classes[i / 3];
            if (write_map(&out_cls, &sc, &cls_img, "pixel-classes", "penumbra:classes",
                          "0 background, 1 lit, 2 penumbra, 3 umbra, 4 unlit, 5 emitter", err))
                goto done;
        }
        if (a.visible) {
            if (pn_image_alloc(&cls_img, sc.film.width, sc.film.height, false, err)) goto done;
            for (size_t i = 0; i < 3 * npx; i++) cls_img.rgb[i] = visible[i / 3];
            if (write_map(&out_vis, &sc, &cls_img, "visible-fraction", "penumbra:visible-fraction",
                          "E / E0: irradiance over unoccluded irradiance", err))
                goto done;
        }
        pn_exr_attr attrs[] = {{"penumbra:scene_hash", sc.hash},
                               {"penumbra:command", "reference"},
                               {"penumbra:kind", "analytic-reference"},
                               {"penumbra:variance", "zero: exact values at pixel centres"}};
        if (pn_exr_write_to(&out_main, &img, attrs, sizeof attrs / sizeof attrs[0], PN_EXR_ZIPS, err)) goto done;
        size_t n = (size_t)sc.film.width * (size_t)sc.film.height;
        if (a.json) {
            meta = json_pack("{s:s, s:s, s:s, s:s, s:[i,i], s:b, s:o}", "format", "penumbra-reference/1", "scene",
                             a.scene, "scene_hash", sc.hash, "exr", a.out, "resolution", sc.film.width,
                             sc.film.height, "exact_projection", a.exact, "stats", stats_json(&rep, n, threads));
            if (d) json_object_set_new(meta, "distributed", pn_dist_json(d));
            if (write_json(&out_json, meta, err)) goto done;
        }
    }
    main_open = false;
    if (pn_atomic_commit(&out_main, err)) goto done;
    if (json_open) {
        json_open = false;
        if (pn_atomic_commit(&out_json, err)) goto done;
    }
    if (cls_open) {
        cls_open = false;
        if (pn_atomic_commit(&out_cls, err)) goto done;
    }
    if (vis_open) {
        vis_open = false;
        if (pn_atomic_commit(&out_vis, err)) goto done;
    }
    if (a.stats) {
        size_t items = a.probes ? n_items_probe : (size_t)sc.film.width * (size_t)sc.film.height;
        print_stats(a.probes ? "probe" : "pixel", &rep, items, threads);
    }
other_rank:
    rc = 0;
done:
    json_decref(meta);
    pn_image_free(&img);
    pn_image_free(&cls_img);
    free(classes);
    free(visible);
    free(E);
    pn_ref_scene_free(&rs);
    free(probes);
    if (main_open) pn_atomic_abort(&out_main);
    if (json_open) pn_atomic_abort(&out_json);
    if (cls_open) pn_atomic_abort(&out_cls);
    if (vis_open) pn_atomic_abort(&out_vis);
    pn_scene_free(&sc);
    return rc;
}

