/* pov_mask.c - penumbra-pov-mask: which pixels see a point in a penumbra.
 *
 * POV-Ray's native area_light shades with separable shadows (visible fraction x unshadowed sum,
 * docs/povray.md), so it equals our integral only where a receiver sees all of every light or
 * none of it. This tool classifies the point seen through each pixel centre (camera.h, world.h)
 * by testing a shadow segment to every node of the light's cells (pov_cells.h, the same nodes
 * as the spotgrid form): lit (no node blocked), umbra (all blocked), penumbra (some), and
 * writes an EXR mask, 1 on
 * penumbra pixels dilated by K pixels (a partial occlusion between nodes can only sit next to a
 * detected one), 0 elsewhere; `--shadowed` masks umbra pixels too. Silhouettes are masked as
 * well (`--edges E`: pixels whose centre sees another object than a 4-neighbour's, dilated by
 * E - 1), since a mask given to `penumbra compare --mode pov --mask MASK.exr` replaces its own
 * edge mask; it then compares the rest. Pixels that see an isotropic light are masked too: we
 * show its radiance L / |cos|, POV-Ray's `emission` can only show a constant. */
#define _GNU_SOURCE
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "penumbra/geometry/camera.h"
#include "penumbra/cli/cli.h"
#include "penumbra/image/exr_io.h"
#include "pov_cells.h"
#include "pov_cli.h"
#include "penumbra/scene/scene.h"
#include "penumbra/geometry/world.h"

static const char usage[] =
    "usage: penumbra-pov-mask SCENE.json -o MASK.exr [--resolution WxH] [--grid N] [--dilate K]\n"
    "           [--edges E] [--shadowed] [--penumbra-only] [--quiet]\n"
    "Masks (value 1) the pixels whose centre sees a receiver point in a penumbra of any light,\n"
    "tested against N x N nodes per light (default 64), dilated by K pixels (default 1);\n"
    "--shadowed also masks fully shadowed (umbra) pixels; --edges E (default 1) masks pixels next\n"
    "to a silhouette (another object seen by a 4-neighbour), dilated by E - 1; 0: none.\n"
    "Pixels that see an isotropic light are always masked (POV-Ray cannot show L / cos).\n"
    "--penumbra-only inverts the selection: only (undilated) penumbra pixels stay unmasked.\n"
    "Prints the class counts.\n";

enum { OPT_RES = 256, OPT_GRID, OPT_DILATE, OPT_EDGES, OPT_SHADOWED, OPT_PENUMBRA_ONLY, OPT_QUIET };

static const struct option long_opts[] = {
    {"output", required_argument, 0, 'o'},      {"resolution", required_argument, 0, OPT_RES},
    {"grid", required_argument, 0, OPT_GRID},   {"dilate", required_argument, 0, OPT_DILATE},
    {"edges", required_argument, 0, OPT_EDGES}, {"shadowed", no_argument, 0, OPT_SHADOWED},
    {"penumbra-only", no_argument, 0, OPT_PENUMBRA_ONLY}, {"quiet", no_argument, 0, OPT_QUIET},
    {"help", no_argument, 0, 'h'},              {0, 0, 0, 0}};

enum { CLASS_LIT, CLASS_PENUMBRA, CLASS_UMBRA, CLASS_EMITTER };

typedef struct light_nodes {
    const pn_light *light;
    pn_pov_cell *cells;
    size_t n;
    int32_t *prim; /* the primitive each node lies on (excluded from its shadow segment) */
} light_nodes;

/* Finds the primitive of every node: a light is one primitive, or (mesh) one per triangle with
 * its cells made triangle by triangle, n / ntriangles each (pov_cells.h). */
static int find_prims(const pn_world *w, light_nodes *ln, int32_t light, pn_error *err) {
    ln->prim = malloc((ln->n ? ln->n : 1) * sizeof *ln->prim);
    if (!ln->prim) return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory");
    const pn_prim *pr = pn_world_prims(w);
    size_t np = pn_world_prim_count(w), ntri = ln->light->geom.type == PN_SHAPE_MESH ? ln->light->geom.u.mesh.ntriangles : 1;
    size_t per = ln->n / ntri;
    for (size_t i = 0; i < np; ++i) {
        if (pr[i].light != light) continue;
        size_t t = pr[i].tri < 0 ? 0 : (size_t)pr[i].tri;
        for (size_t k = t * per; k < (t + 1) * per && k < ln->n; ++k) ln->prim[k] = pr[i].id;
    }
    return 0;
}

/* Class of receiver point x (normal n, on primitive self) for one light, in POV-Ray's terms:
 * its visible fraction is taken over ALL sub-lights, also those below x's horizon or behind the
 * emitter (they add nothing to the unshadowed sum, but a closed occluder that x lies on blocks
 * them, which darkens x: a block's side lit by a light partly behind its plane). So every node
 * is tested; a point that no node lights at all is "lit" (0 in both renderers). */
static int classify(const pn_world *w, const light_nodes *ln, pn_vec3 x, pn_vec3 n, int32_t self) {
    size_t contributing = 0, blocked = 0;
    bool sphere = ln->light->geom.type == PN_SHAPE_SPHERE;
    for (size_t k = 0; k < ln->n; ++k) {
        pn_vec3 d = pn_sub(ln->cells[k].p, x);
        double cy = -pn_dot(ln->cells[k].n, d);
        bool faces = cy > 0.0 || (cy < 0.0 && ln->light->two_sided && !sphere);
        contributing += pn_dot(n, d) > 0.0 && faces;
        blocked += pn_world_occluded(w, x, ln->cells[k].p, self, ln->prim[k]);
    }
    if (contributing == 0 || blocked == 0) return CLASS_LIT;
    return blocked == ln->n ? CLASS_UMBRA : CLASS_PENUMBRA;
}

static void dilate(unsigned char *m, int W, int H, int k) {
    if (k <= 0) return;
    unsigned char *src = malloc((size_t)W * H);
    if (!src) return;
    memcpy(src, m, (size_t)W * H);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            int hit = 0;
            for (int dj = -k; dj <= k && !hit; ++dj)
                for (int di = -k; di <= k && !hit; ++di) {
                    int a = i + di, b = j + dj;
                    hit = a >= 0 && a < W && b >= 0 && b < H && src[(size_t)b * W + a];
                }
            m[(size_t)j * W + i] = (unsigned char)hit;
        }
    free(src);
}

int main(int argc, char **argv) {
    pn_error err = {0};
    const char *out = NULL;
    int W = 0, H = 0, grid = 64, dil = 1, edges = 1, c;
    bool shadowed = false, quiet = false, penumbra_only = false;
    if (pn_cli_check_long_options("pov-mask", argc, argv, long_opts, &err)) return pn_pov_fail("pov-mask", &err);
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":o:h", long_opts, NULL)) != -1) {
        int rc = 0;
        switch (c) {
        case 'o': out = optarg; break;
        case OPT_RES: rc = pn_cli_resolution("--resolution", optarg, &W, &H, &err); break;
        case OPT_GRID: rc = pn_cli_int("--grid", optarg, 1, 1024, &grid, &err); break;
        case OPT_DILATE: rc = pn_cli_int("--dilate", optarg, 0, 64, &dil, &err); break;
        case OPT_EDGES: rc = pn_cli_int("--edges", optarg, 0, 64, &edges, &err); break;
        case OPT_SHADOWED: shadowed = true; break;
        case OPT_PENUMBRA_ONLY: penumbra_only = true; break;
        case OPT_QUIET: quiet = true; break;
        case 'h': fputs(usage, stdout); return 0;
        case ':': rc = pn_error_set(&err, PN_EXIT_BAD_INPUT, "option '%s' needs a value", argv[optind - 1]); break;
        default: rc = pn_error_set(&err, PN_EXIT_BAD_INPUT, "unknown option '%s' (see --help)", argv[optind - 1]);
        }
        if (rc) return pn_pov_fail("pov-mask", &err);
    }
    if (argc - optind != 1 || !out) {
        pn_error_set(&err, PN_EXIT_BAD_INPUT, "expected SCENE.json and -o MASK.exr (see --help)");
        return pn_pov_fail("pov-mask", &err);
    }
    pn_scene s;
    if (pn_scene_load(argv[optind], &s, &err)) return pn_pov_fail("pov-mask", &err);
    pn_film film = s.film;
    if (W > 0) film.width = W, film.height = H;
    pn_world *w = NULL;
    light_nodes *ln = calloc(s.nlights, sizeof *ln);
    pn_image img = {0};
    int rc = ln ? pn_world_build(&s, &w, &err) : pn_error_set(&err, PN_EXIT_RUNTIME, "out of memory");
    for (size_t l = 0; !rc && l < s.nlights; ++l) {
        ln[l].light = &s.lights[l];
        rc = pn_pov_cells(&s.lights[l].geom, grid, &ln[l].cells, &ln[l].n, &err);
        if (!rc) rc = find_prims(w, &ln[l], (int32_t)l, &err);
    }
    size_t npix = (size_t)film.width * film.height;
    unsigned char *mask = rc ? NULL : calloc(npix, 1), *edge = rc ? NULL : calloc(npix, 1);
    long *object = rc ? NULL : calloc(npix, sizeof *object);
    if (!rc && (!mask || !edge || !object)) rc = pn_error_set(&err, PN_EXIT_RUNTIME, "out of memory");
    if (!rc) rc = pn_image_alloc(&img, film.width, film.height, false, &err);
    long counts[4] = {0, 0, 0, 0};
    if (!rc) {
        pn_camera_frame f;
        pn_camera_frame_init(&f, &s.camera, &film);
        for (int j = 0; j < film.height; ++j)
            for (int i = 0; i < film.width; ++i) {
                pn_vec3 org, dir;
                pn_hit hit;
                pn_camera_ray(&f, i + 0.5, j + 0.5, &org, &dir);
                int cls = CLASS_LIT;
                bool found = pn_world_intersect(w, org, dir, 0.0, INFINITY, -1, true, &hit);
                const pn_prim *pr = found ? &pn_world_prims(w)[hit.prim] : NULL;
                /* 0: nothing; 1 + shape index; 1 + nshapes + light index (mesh: one object). */
                object[(size_t)j * film.width + i] = !pr ? 0 : pr->light >= 0 ? 1 + (long)s.nshapes + pr->light : 1 + pr->shape;
                if (pr && pr->light >= 0 && s.lights[pr->light].emission == PN_EMISSION_ISOTROPIC) {
                    cls = CLASS_EMITTER;
                } else if (pr && pr->light < 0) {
                    pn_vec3 n = pn_dot(hit.n, dir) > 0.0 ? pn_neg(hit.n) : hit.n; /* faces the eye */
                    bool all_umbra = s.nlights > 0;
                    for (size_t l = 0; l < s.nlights && cls != CLASS_PENUMBRA; ++l) {
                        int k = classify(w, &ln[l], hit.p, n, hit.prim);
                        if (k == CLASS_PENUMBRA) cls = CLASS_PENUMBRA;
                        all_umbra = all_umbra && k == CLASS_UMBRA;
                    }
                    if (cls != CLASS_PENUMBRA && all_umbra) cls = CLASS_UMBRA;
                }
                counts[cls]++;
                mask[(size_t)j * film.width + i] =
                    penumbra_only ? cls != CLASS_PENUMBRA
                                  : cls == CLASS_PENUMBRA || cls == CLASS_EMITTER || (shadowed && cls == CLASS_UMBRA);
            }
        if (!penumbra_only) dilate(mask, film.width, film.height, dil);
        long n_edge = 0;
        for (int j = 0; edges > 0 && j < film.height; ++j)
            for (int i = 0; i < film.width; ++i) {
                size_t p = (size_t)j * film.width + i;
                if (i + 1 < film.width && object[p] != object[p + 1]) edge[p] = edge[p + 1] = 1;
                if (j + 1 < film.height && object[p] != object[p + film.width]) edge[p] = edge[p + film.width] = 1;
            }
        dilate(edge, film.width, film.height, edges - 1);
        long masked = 0;
        for (size_t p = 0; p < npix; ++p) {
            n_edge += edge[p];
            mask[p] |= edge[p];
            img.rgb[3 * p] = img.rgb[3 * p + 1] = img.rgb[3 * p + 2] = mask[p];
            masked += mask[p];
        }
        char grid_s[16];
        snprintf(grid_s, sizeof grid_s, "%d", grid);
        pn_exr_attr attrs[] = {{"penumbra:scene_hash", s.hash}, {"penumbra:mask", "penumbra pixels (1) dilated"},
                               {"penumbra:mask_grid", grid_s}};
        rc = pn_exr_write_compressed(out, &img, attrs, 3, PN_EXR_ZIPS, &err);
        if (!rc && !quiet)
            printf("lit=%ld penumbra=%ld umbra=%ld emitter=%ld edge=%ld masked=%ld of %ld (grid %d, dilate %d, edges %d%s)\n",
                   counts[0], counts[1], counts[2], counts[3], n_edge, masked, (long)npix, grid, dil, edges,
                   penumbra_only ? ", penumbra only" : shadowed ? ", umbra masked" : "");
    }
    for (size_t l = 0; ln && l < s.nlights; ++l) free(ln[l].cells), free(ln[l].prim);
    free(ln);
    free(mask);
    free(edge);
    free(object);
    pn_image_free(&img);
    pn_world_free(w);
    pn_scene_free(&s);
    return rc ? pn_pov_fail("pov-mask", &err) : 0;
}
