/* export_main.c - penumbra-export-pov: a scene as a POV-Ray 3.7 file (`penumbra export-pov`). */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "penumbra/util/atomic_file.h"
#include "penumbra/cli/cli.h"
#include "pov_cli.h"
#include "pov_writer.h"
#include "penumbra/scene/scene.h"

static const char usage[] =
    "usage: penumbra export-pov SCENE.json -o SCENE.pov [--form native|spotgrid] [--grid N]\n"
    "           [--resolution WxH] [--quiet]\n"
    "Writes the scene as a POV-Ray 3.7 scene (model and numbers: docs/povray.md).\n"
    "  --form spotgrid   (default) every light as N x N point lights at cell centres (triangles,\n"
    "                    disks, spheres, meshes: cells of known area), tightness-1 spotlights for\n"
    "                    Lambertian emission: POV-Ray then computes our integral by quadrature\n"
    "  --form native     area_light n x n per parallelogram/disk/sphere light, as a POV-Ray user\n"
    "                    writes it (separable shadows); triangle and mesh lights as spotgrid\n"
    "  --grid N          spotgrid: N x N nodes per light (default 64); native: n (default 17)\n"
    "  --resolution WxH  film size (default: the scene's); sets a perspective camera's aspect\n"
    "  --plant-bias X    DELIBERATELY WRONG output for validation tests: scale=F, no-light-cos,\n"
    "                    no-axis-scale, pixel-shift=F (comma-separated)\n"
    "  --quiet           no summary line\n";

enum { OPT_FORM = 256, OPT_GRID, OPT_RES, OPT_PLANT, OPT_QUIET };

static const struct option long_opts[] = {
    {"output", required_argument, 0, 'o'}, {"form", required_argument, 0, OPT_FORM},
    {"grid", required_argument, 0, OPT_GRID}, {"resolution", required_argument, 0, OPT_RES},
    {"plant-bias", required_argument, 0, OPT_PLANT}, {"quiet", no_argument, 0, OPT_QUIET},
    {"help", no_argument, 0, 'h'}, {0, 0, 0, 0}};

typedef struct export_args {
    const char *scene, *out;
    pn_pov_opts opts;
    bool grid_given, quiet;
} export_args;

static int parse_args(int argc, char **argv, export_args *a, pn_error *err) {
    memset(a, 0, sizeof *a);
    pn_pov_opts_default(&a->opts, PN_POV_SPOTGRID);
    pn_pov_plant plant = a->opts.plant;
    int grid = 0;
    if (pn_cli_check_long_options("export-pov", argc, argv, long_opts, err)) return -1;
    optind = 1;
    opterr = 0;
    int c;
    while ((c = getopt_long(argc, argv, ":o:h", long_opts, NULL)) != -1) {
        const char *v = optarg;
        int rc = 0;
        switch (c) {
        case 'o': a->out = v; break;
        case OPT_FORM:
            if (pn_pov_form_parse(v, &a->opts.form))
                rc = pn_error_set(err, PN_EXIT_BAD_INPUT, "--form: unknown value '%s' (expected native|spotgrid)", v);
            break;
        case OPT_GRID: rc = pn_cli_int("--grid", v, 1, 2048, &grid, err); a->grid_given = true; break;
        case OPT_RES: rc = pn_cli_resolution("--resolution", v, &a->opts.width, &a->opts.height, err); break;
        case OPT_PLANT: rc = pn_pov_plant_parse(v, &plant, err); break;
        case OPT_QUIET: a->quiet = true; break;
        case 'h': fputs(usage, stdout); return 1;
        case ':':
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "option '%s' needs a value", argv[optind - 1]);
        default:
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "unknown option '%s' (see penumbra export-pov --help)",
                                argv[optind - 1]);
        }
        if (rc) return -1;
    }
    if (optind >= argc) return pn_error_set(err, PN_EXIT_BAD_INPUT, "missing SCENE.json (see --help)");
    if (argc - optind > 1)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "unexpected argument '%s' (one scene only)", argv[optind + 1]);
    a->scene = argv[optind];
    if (!a->out) return pn_error_set(err, PN_EXIT_BAD_INPUT, "missing -o SCENE.pov");
    int w = a->opts.width, h = a->opts.height;
    pn_pov_opts_default(&a->opts, a->opts.form); /* the form's default grid */
    a->opts.width = w, a->opts.height = h;
    if (a->grid_given) a->opts.grid = grid;
    a->opts.plant = plant;
    return 0;
}

int main(int argc, char **argv) {
    pn_error err = {0};
    export_args a;
    int rc = parse_args(argc, argv, &a, &err);
    if (rc > 0) return 0;
    if (rc) return pn_pov_fail("export-pov", &err);
    pn_atomic_install_signal_cleanup();
    pn_scene scene;
    if (pn_scene_load(a.scene, &scene, &err)) return pn_pov_fail("export-pov", &err);
    pn_atomic out;
    pn_pov_summary sum;
    if (pn_atomic_begin(&out, a.out, &err)) {
        pn_scene_free(&scene);
        return pn_pov_fail("export-pov", &err);
    }
    if (pn_pov_write(out.fp, &scene, &a.opts, &sum, &err) || pn_atomic_commit(&out, &err)) {
        pn_atomic_abort(&out);
        pn_scene_free(&scene);
        return pn_pov_fail("export-pov", &err);
    }
    if (!a.quiet)
        fprintf(stderr, "penumbra export-pov: wrote %s (%s, grid %d: %zu light_source, %zu shadow rays per point)%s\n",
                a.out, pn_pov_form_name(a.opts.form), a.opts.grid, sum.point_lights, sum.shadow_rays,
                pn_pov_plant_active(&a.opts.plant) ? " WITH A PLANTED BIAS" : "");
    pn_scene_free(&scene);
    return 0;
}
