/* cyc_export_main.c - penumbra-export-cycles: a scene as a Blender 3.4 Python script that
 * builds it for Cycles and renders it (`penumbra export-cycles`). */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "penumbra/util/atomic_file.h"
#include "penumbra/cli/cli.h"
#include "cyc_cli.h"
#include "cyc_writer.h"
#include "penumbra/scene/scene.h"

static const char usage[] =
    "usage: penumbra export-cycles SCENE.json -o SCENE.py [--resolution WxH] [--spp N] [--seed K]\n"
    "           [--pattern pmj|sobol] [--branch mis|nee|bsdf] [--quiet]\n"
    "Writes the scene as a Blender 3.4 Python script that builds it for Cycles, direct light only\n"
    "with an unbiased pixel-centre estimate (mapping and settings: docs/cycles.md). Run it with\n"
    "  blender -b --factory-startup --python SCENE.py -- [--out DIR] [--spp N] [--seeds K,...]\n"
    "Scenes Cycles cannot express exactly are refused (exit 2, one line why).\n"
    "  --resolution WxH  film size (default: the scene's)\n"
    "  --spp N           the script's default samples per pixel (default 64)\n"
    "  --seed K          the script's default seed (default 1)\n"
    "  --pattern P       Cycles sampling pattern: pmj (progressive multi-jitter, default) | sobol\n"
    "  --branch B        sampling branches: mis (default: light and BSDF sampling, MIS-weighted),\n"
    "                    nee (light sampling only: area lamps only), bsdf (BSDF sampling only:\n"
    "                    emissive meshes only); for locating a bias\n"
    "  --sphere-as-point NOT EXACT, for measuring: a sphere light as a POINT lamp of its radius\n"
    "                    (a disc facing the shaded point in Cycles 3.4); docs/cycles.md\n"
    "  --plant-power-scale F  TEST ONLY, DELIBERATELY WRONG output: every lamp energy and\n"
    "                    emission times F (the gates must catch it)\n"
    "  --quiet           no summary line\n";

enum { OPT_QUIET = PN_CYC_OPT_FIRST_OWN };

static const struct option long_opts[] = {
    PN_CYC_SHARED_LONG_OPTS,          {"output", required_argument, 0, 'o'},
    {"quiet", no_argument, 0, OPT_QUIET}, {"help", no_argument, 0, 'h'},
    {0, 0, 0, 0}};

static int fail(const pn_error *err) {
    fprintf(stderr, "penumbra export-cycles: %s\n", err->msg[0] ? err->msg : "failed");
    return err->status ? err->status : PN_EXIT_RUNTIME;
}

int main(int argc, char **argv) {
    pn_error err = {0};
    pn_cyc_opts o;
    pn_cyc_opts_default(&o);
    const char *scene_path = NULL, *out_path = NULL;
    bool quiet = false;
    if (pn_cli_check_long_options("export-cycles", argc, argv, long_opts, &err)) return fail(&err);
    optind = 1;
    opterr = 0;
    int c;
    while ((c = getopt_long(argc, argv, ":o:h", long_opts, NULL)) != -1) {
        const char *v = optarg;
        int rc = 0;
        if ((rc = pn_cyc_shared_option(c, v, &o, &err)) <= 0) {
            if (rc) return fail(&err);
            continue;
        }
        rc = 0;
        switch (c) {
        case 'o': out_path = v; break;
        case OPT_QUIET: quiet = true; break;
        case 'h': fputs(usage, stdout); return 0;
        case ':': rc = pn_error_set(&err, PN_EXIT_BAD_INPUT, "option '%s' needs a value", argv[optind - 1]); break;
        default:
            rc = pn_error_set(&err, PN_EXIT_BAD_INPUT, "unknown option '%s' (see penumbra export-cycles --help)",
                              argv[optind - 1]);
        }
        if (rc) return fail(&err);
    }
    if (optind >= argc) return pn_error_set(&err, PN_EXIT_BAD_INPUT, "missing SCENE.json (see --help)"), fail(&err);
    if (argc - optind > 1)
        return pn_error_set(&err, PN_EXIT_BAD_INPUT, "unexpected argument '%s' (one scene only)", argv[optind + 1]),
               fail(&err);
    scene_path = argv[optind];
    if (!out_path) return pn_error_set(&err, PN_EXIT_BAD_INPUT, "missing -o SCENE.py"), fail(&err);
    pn_atomic_install_signal_cleanup();
    pn_scene scene;
    if (pn_scene_load(scene_path, &scene, &err)) return fail(&err);
    pn_atomic out;
    pn_cyc_summary sum;
    if (pn_cyc_check(&scene, &o, &err) || pn_atomic_begin(&out, out_path, &err)) {
        pn_scene_free(&scene);
        return fail(&err);
    }
    if (pn_cyc_write(out.fp, &scene, &o, &sum, &err) || pn_atomic_commit(&out, &err)) {
        pn_atomic_abort(&out);
        pn_scene_free(&scene);
        return fail(&err);
    }
    if (!quiet)
        fprintf(stderr, "penumbra export-cycles: wrote %s (%zu area lamps, %zu emissive meshes, %zu meshes, %zu triangles)%s\n",
                out_path, sum.lamps, sum.emissive_meshes, sum.meshes, sum.triangles,
                o.plant_power_scale != 1.0 ? " WITH A PLANTED POWER ERROR" : "");
    pn_scene_free(&scene);
    return 0;
}
