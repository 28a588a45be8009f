/* test_reference_scenes.c - the reference on the canonical scenes and through its CLI.
 *
 * Expected values: Howell B-3 (by superposition of corner rectangles) at the point below the
 * soft-shadow light, the pixel mapping of docs/scene-format.md written out by hand, exit statuses
 * and the probe CSV header (docs/output-files.md). Every pixel of the soft-shadow and triangle-square scenes
 * against Lambert's polygon formula, evaluated here: both have a light and an occluder parallel
 * to the ground, so from a ground point p the occluder hides exactly its central projection onto
 * the light's plane (a convex polygon), and E(p) = L (Lambert(light) - Lambert(light clipped to
 * that projection)) in closed form. PN_REF_FULL=1 (ctest label "full") renders every canonical
 * scene at its own film size through the CLI, checks the two scenes' full-size images the same
 * way, and renders the soft-shadow scene at 512x512; without it that case is not run (it is not
 * reported as a skip or a pass). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include <cmocka.h>

#include "penumbra/image/exr_io.h"
#include "penumbra/scene/probes.h"
#include "ref_run.h"

static const char *canonical[] = {"soft_shadow",   "disk_triangle", "triangle_square", "sphere_horizon",
                                  "two_lights",    "large_light_near", "cornell_box",  "blinds"};

static double b3(double a, double b, double c) {
    double A = a / c, B = b / c;
    return 1.0 / (2.0 * PN_PI) *
           (A / sqrt(1 + A * A) * atan(B / sqrt(1 + A * A)) + B / sqrt(1 + B * B) * atan(A / sqrt(1 + B * B)));
}
static double corner(double a, double b, double h) {
    if (a == 0 || b == 0) return 0;
    return copysign(1.0, a) * copysign(1.0, b) * b3(fabs(a), fabs(b), h);
}
/* E/L of the rectangle [x0,x1] x [y0,y1] (relative to the receiver's foot) at height h. */
static double rect_E(double x0, double x1, double y0, double y1, double h) {
    return PN_PI * (corner(x1, y1, h) - corner(x0, y1, h) - corner(x1, y0, h) + corner(x0, y0, h));
}

/* ---- Lambert's polygon formula (Lambert 1760; e.g. Arvo, SIGGRAPH 1994, eq. 1) --------------
 * Irradiance at p (normal +z) from a uniform Lambertian polygon of radiance 1 above p's horizon,
 * facing p: E = 1/2 |sum_k theta_k (n . g_k)|, theta_k the angle at p between the vertices k and
 * k+1, g_k the unit normal of the plane through p and that edge. */
typedef struct {
    int n;
    double x[16], y[16]; /* vertices in a plane z = const */
} poly2;

static double lambert_E(const poly2 *P, double z, double px, double py) {
    double sum = 0;
    for (int k = 0; k < P->n; k++) {
        int l = (k + 1) % P->n;
        double a[3] = {P->x[k] - px, P->y[k] - py, z}, b[3] = {P->x[l] - px, P->y[l] - py, z};
        double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
        double cn = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        if (cn == 0) continue;
        double theta = atan2(cn, a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
        sum += theta * c[2] / cn;
    }
    return 0.5 * fabs(sum);
}

/* The part of P inside the convex polygon C (Sutherland-Hodgman; C counter-clockwise). */
static poly2 clip_convex(poly2 P, const poly2 *C) {
    for (int e = 0; e < C->n && P.n > 0; e++) {
        int f = (e + 1) % C->n;
        double ex = C->x[f] - C->x[e], ey = C->y[f] - C->y[e];
        poly2 out = {0};
        for (int k = 0; k < P.n; k++) {
            int l = (k + 1) % P.n;
            double dk = ex * (P.y[k] - C->y[e]) - ey * (P.x[k] - C->x[e]);
            double dl = ex * (P.y[l] - C->y[e]) - ey * (P.x[l] - C->x[e]);
            if (dk >= 0) out.x[out.n] = P.x[k], out.y[out.n++] = P.y[k];
            if ((dk >= 0) != (dl >= 0)) {
                double t = dk / (dk - dl);
                out.x[out.n] = P.x[k] + t * (P.x[l] - P.x[k]), out.y[out.n++] = P.y[k] + t * (P.y[l] - P.y[k]);
            }
        }
        P = out;
    }
    return P;
}

static poly2 ccw(poly2 P) {
    double a = 0;
    for (int k = 0; k < P.n; k++) a += P.x[k] * P.y[(k + 1) % P.n] - P.x[(k + 1) % P.n] * P.y[k];
    if (a < 0)
        for (int k = 0; k < P.n / 2; k++) {
            double tx = P.x[k], ty = P.y[k];
            P.x[k] = P.x[P.n - 1 - k], P.y[k] = P.y[P.n - 1 - k];
            P.x[P.n - 1 - k] = tx, P.y[P.n - 1 - k] = ty;
        }
    return P;
}

/* A light polygon at height zl over the ground z = 0 and one occluder polygon at height zo
 * (0 < zo < zl), both parallel to the ground, as the scene file gives them (read here from the
 * JSON numbers, not through the renderer's scene structures). */
typedef struct {
    const char *name;
    poly2 light, occ;
    double zl, zo, L, rho;
} flat_scene;

static const flat_scene flat_scenes[] = {
    /* scenes/soft_shadow.json: light origin (-0.5,-0.5,2), edges (0,1,0), (1,0,0); occluder
     * origin (-0.0129,-0.2363,1), edges (0.5,0,0), (0,0.5,0); L = 20, albedo 0.5 */
    {"soft_shadow",
     {4, {-0.5, 0.5, 0.5, -0.5}, {-0.5, -0.5, 0.5, 0.5}},
     {4, {-0.0129, 0.4871, 0.4871, -0.0129}, {-0.2363, -0.2363, 0.2637, 0.2637}},
     2, 1, 20, 0.5},
    /* scenes/triangle_square.json: light (-0.55,-0.45,2), (0.05,0.65,2), (0.6,-0.35,2), L = 25;
     * occluder origin (-0.3097586636,-0.1885427566,1), edges (0.4299014201,0.132984093,0),
     * (-0.132984093,0.4299014201,0) */
    {"triangle_square",
     {3, {-0.55, 0.05, 0.6}, {-0.45, 0.65, -0.35}},
     {4, {-0.3097586636, -0.3097586636 + 0.4299014201, -0.3097586636 + 0.4299014201 - 0.132984093,
          -0.3097586636 - 0.132984093},
      {-0.1885427566, -0.1885427566 + 0.132984093, -0.1885427566 + 0.132984093 + 0.4299014201,
       -0.1885427566 + 0.4299014201}},
     2, 1, 25, 0.5},
};

/* The pixel value rho/pi E at the ground point (px, py). */
static double flat_pixel(const flat_scene *fs, double px, double py) {
    poly2 light = ccw(fs->light), proj = fs->occ;
    double s = fs->zl / fs->zo; /* the occluder's central projection from p onto z = zl */
    for (int k = 0; k < proj.n; k++) proj.x[k] = px + s * (proj.x[k] - px), proj.y[k] = py + s * (proj.y[k] - py);
    proj = ccw(proj);
    poly2 hidden = clip_convex(light, &proj);
    double E = lambert_E(&light, fs->zl, px, py) - (hidden.n >= 3 ? lambert_E(&hidden, fs->zl, px, py) : 0);
    return fs->rho / PN_PI * fs->L * fmax(E, 0);
}

/* Every pixel of an image of the scene (orthographic top-down view of [-2,2]^2) against the
 * closed form; returns the number of pixels that differ by more than 1e-5 relative (float
 * output) plus 1e-6 of the peak. Also counts the pixels that are full-lit, penumbra and umbra,
 * so that a test can require penumbra pixels (else it would not test the occlusion). */
static int flat_scene_mismatches(const flat_scene *fs, const pn_image *img, int *lit, int *pen, int *umb) {
    int bad = 0, W = img->width, H = img->height;
    double peak = 0;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) peak = fmax(peak, flat_pixel(fs, -2 + 4 * (i + 0.5) / W, 2 - 4 * (j + 0.5) / H));
    *lit = *pen = *umb = 0;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            double px = -2 + 4 * (i + 0.5) / W, py = 2 - 4 * (j + 0.5) / H;
            double want = flat_pixel(fs, px, py);
            poly2 light = ccw(fs->light);
            double full = fs->rho / PN_PI * fs->L * lambert_E(&light, fs->zl, px, py);
            if (want >= full * (1 - 1e-12)) ++*lit;
            else if (want <= 1e-12 * full) ++*umb;
            else ++*pen;
            for (int c = 0; c < 3; c++) {
                double got = img->rgb[3 * ((size_t)j * W + i) + c];
                if (!(fabs(got - want) <= 1e-5 * want + 1e-6 * peak)) {
                    if (bad < 5) print_error("%s %dx%d pixel (%d, %d) channel %d: %.9g, closed form %.9g\n", fs->name, W, H, i, j, c, got, want);
                    bad++;
                }
            }
        }
    return bad;
}

static void scene_path(char *buf, size_t n, const char *name) {
    snprintf(buf, n, "%s/scenes/%s.json", PN_SOURCE_DIR, name);
}

static void load(const char *name, pn_scene *sc, pn_ref_scene *rs) {
    char path[512];
    pn_error err = {0};
    scene_path(path, sizeof path, name);
    if (pn_scene_load(path, sc, &err) || pn_ref_scene_init(rs, sc, &err)) {
        print_error("%s: %s\n", name, err.msg);
        fail();
    }
}

/* Every canonical scene renders (at 24 x 24 here): finite, non-negative, lit somewhere, zero
 * variance plane. */
static void test_canonical_scenes_render(void **state) {
    (void)state;
    for (size_t s = 0; s < sizeof canonical / sizeof canonical[0]; s++) {
        pn_scene sc;
        pn_ref_scene rs;
        load(canonical[s], &sc, &rs);
        sc.film.width = sc.film.height = 24;
        pn_image img;
        pn_par_report rep;
        pn_error err = {0};
        if (pn_ref_render(&rs, 2, true, &img, &rep, &err)) {
            print_error("%s: %s\n", canonical[s], err.msg);
            fail();
        }
        double maxv = 0;
        for (size_t i = 0; i < pn_image_plane_floats(&img); i++) {
            assert_true(isfinite(img.rgb[i]) && img.rgb[i] >= 0);
            assert_true(img.var[i] == 0.0f);
            maxv = fmax(maxv, img.rgb[i]);
        }
        assert_true(maxv > 0);
        print_message("%-17s 24x24: %6.1f us/pixel (cpu), %llu Boolean, %llu umbra, %llu closed form\n", canonical[s],
                      1e6 * rep.cpu_s / 576.0, (unsigned long long)rep.stats.boolean,
                      (unsigned long long)rep.stats.umbra, (unsigned long long)rep.stats.closed);
        pn_image_free(&img);
        pn_ref_scene_free(&rs);
        pn_scene_free(&sc);
    }
}

/* The soft-shadow scene below the light centre: without the occluder E = 4 L pi F(1/2, 1/2, 2);
 * with it, the occluder's shadow from (0,0,0) is its square scaled by 2, and the visible part of
 * the light is known exactly, so E follows from Howell's corners as well. */
static void test_soft_shadow_below_light_centre(void **state) {
    (void)state;
    pn_scene sc;
    pn_ref_scene rs;
    load("soft_shadow", &sc, &rs);
    pn_probe p = {pn_v3(0, 0, 0), pn_v3(0, 0, 1)};
    double E[3];
    pn_par_report rep;
    pn_error err = {0};
    assert_int_equal(pn_ref_probe_values(&rs, &p, 1, 1, true, E, &rep, &err), 0);
    const pn_vec3 o = sc.shapes[1].geom.u.parallelogram.origin; /* occluder [ox, ox+0.5] x [oy, oy+0.5] at z=1 */
    double L = sc.lights[0].radiance[0];
    double full = 4 * PN_PI * b3(0.5, 0.5, 2);
    double hidden = rect_E(fmax(2 * o.x, -0.5), fmin(2 * o.x + 1, 0.5), fmax(2 * o.y, -0.5), fmin(2 * o.y + 1, 0.5), 2);
    double want = L * (full - hidden);
    if (!(fabs(E[0] - want) <= 1e-12 * want)) {
        print_error("occluded: %.17g want %.17g\n", E[0], want);
        fail();
    }
    pn_ref_scene_free(&rs);
    sc.nshapes = 1; /* drop the occluder (the ground stays) */
    assert_int_equal(pn_ref_scene_init(&rs, &sc, &err), 0);
    assert_int_equal(pn_ref_probe_values(&rs, &p, 1, 1, true, E, &rep, &err), 0);
    if (!(fabs(E[0] - L * full) <= 1e-12 * L * full)) {
        print_error("unoccluded: %.17g want %.17g\n", E[0], L * full);
        fail();
    }
    sc.nshapes = 2;
    pn_ref_scene_free(&rs);
    pn_scene_free(&sc);
}

/* Every pixel of the soft-shadow and triangle-square scenes (32 x 32) equals Lambert's formula
 * for the part of the light the occluder leaves visible; both films have full-lit and penumbra
 * pixels (no umbra: soft_shadow's occluder is exactly as wide as the light's half-size
 * projection, so its umbra is a single point; triangle_square's, 0.9 wide projected, cannot
 * cover the light triangle). */
static void test_flat_scenes_closed_form(void **state) {
    (void)state;
    for (size_t k = 0; k < sizeof flat_scenes / sizeof flat_scenes[0]; k++) {
        pn_scene sc;
        pn_ref_scene rs;
        load(flat_scenes[k].name, &sc, &rs);
        sc.film.width = sc.film.height = 32;
        pn_image img;
        pn_par_report rep;
        pn_error err = {0};
        assert_int_equal(pn_ref_render(&rs, 2, true, &img, &rep, &err), 0);
        int lit, pen, umb;
        assert_int_equal(flat_scene_mismatches(&flat_scenes[k], &img, &lit, &pen, &umb), 0);
        print_message("%s 32x32: %d full-lit, %d penumbra, %d umbra pixels, all at the closed form\n", flat_scenes[k].name, lit, pen, umb);
        assert_true(lit > 0 && pen > 0);
        pn_image_free(&img);
        pn_ref_scene_free(&rs);
        pn_scene_free(&sc);
    }
}

/* Output does not depend on the number of worker processes: bit-identical. */
static void test_process_count_determinism(void **state) {
    (void)state;
    pn_scene sc;
    pn_ref_scene rs;
    load("triangle_square", &sc, &rs);
    sc.film.width = sc.film.height = 40;
    pn_image ref = {0};
    for (int procs = 1; procs <= 3; procs++) {
        pn_image img;
        pn_par_report rep;
        pn_error err = {0};
        assert_int_equal(pn_ref_render(&rs, procs, true, &img, &rep, &err), 0);
        if (procs == 1)
            ref = img;
        else {
            assert_memory_equal(ref.rgb, img.rgb, pn_image_plane_floats(&img) * sizeof(float));
            pn_image_free(&img);
        }
    }
    pn_image_free(&ref);
    pn_ref_scene_free(&rs);
    pn_scene_free(&sc);
}

/* Pixel (i, j) shows the point x = -2 + 4 (i + 0.5)/W, y = 2 - 4 (j + 0.5)/H of the top-down
 * view (docs/scene-format.md): its value is rho/pi E there. */
static void test_pixel_mapping(void **state) {
    (void)state;
    pn_scene sc;
    pn_ref_scene rs;
    load("disk_triangle", &sc, &rs);
    sc.film.width = 16;
    sc.film.height = 12;
    pn_image img;
    pn_par_report rep;
    pn_error err = {0};
    assert_int_equal(pn_ref_render(&rs, 1, true, &img, &rep, &err), 0);
    int pix[][2] = {{0, 0}, {15, 0}, {7, 5}, {8, 6}, {3, 11}};
    for (size_t k = 0; k < sizeof pix / sizeof pix[0]; k++) {
        int i = pix[k][0], j = pix[k][1];
        pn_probe p = {pn_v3(-2 + 4 * (i + 0.5) / 16, 2 - 4 * (j + 0.5) / 12, 0), pn_v3(0, 0, 1)};
        double E[3];
        assert_int_equal(pn_ref_probe_values(&rs, &p, 1, 1, true, E, &rep, &err), 0);
        double want = 0.5 / PN_PI * E[0];
        float got = img.rgb[3 * (j * 16 + i)];
        assert_true(fabs(got - want) <= 1e-6 * want + 1e-30);
    }
    pn_image_free(&img);
    pn_ref_scene_free(&rs);
    pn_scene_free(&sc);
}

/* ---- the command line ----------------------------------------------------------------------- */

static int run(const char *cmd) {
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static const char *tmpdir(void) {
    static char dir[256];
    if (!dir[0]) {
        /* separate directories: the default and the "full" runs may execute concurrently */
        snprintf(dir, sizeof dir, "%s/test_reference_tmp%s", PN_BINARY_DIR, getenv("PN_REF_FULL") ? "_full" : "");
        char cmd[512];
        snprintf(cmd, sizeof cmd, "mkdir -p '%s'", dir);
        assert_int_equal(run(cmd), 0);
    }
    return dir;
}

static void write_file(const char *path, const char *text) {
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void test_cli_exit_statuses_and_outputs(void **state) {
    (void)state;
    const char *d = tmpdir();
    char cmd[4096], scene[512], path[512];
    scene_path(scene, sizeof scene, "soft_shadow");
    /* bad input: missing scene, unknown option, bad thread count */
    snprintf(cmd, sizeof cmd, "%s/bin/penumbra-reference %s/nope.json -o %s/x.exr 2>/dev/null", PN_BINARY_DIR, d, d);
    assert_int_equal(run(cmd), 2);
    snprintf(cmd, sizeof cmd, "%s/bin/penumbra-reference %s -o %s/x.exr --thread 2 2>/dev/null", PN_BINARY_DIR, scene, d);
    assert_int_equal(run(cmd), 2);
    snprintf(cmd, sizeof cmd, "%s/bin/penumbra-reference %s -o %s/x.exr --threads 0 2>/dev/null", PN_BINARY_DIR, scene, d);
    assert_int_equal(run(cmd), 2);
    /* unsupported: a sphere occluder under a disk light */
    snprintf(path, sizeof path, "%s/sphere_occ.json", d);
    write_file(path, "{\"format\":\"penumbra-scene/1\",\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],\"look_at\":[0,0,0],"
                     "\"up\":[0,1,0],\"width\":4,\"height\":4},\"film\":{\"width\":8,\"height\":8},\"materials\":{\"m\":{\"albedo\":[0.5,0.5,0.5]}},"
                     "\"shapes\":[{\"type\":\"parallelogram\",\"origin\":[-2,-2,0],\"edge1\":[4,0,0],\"edge2\":[0,4,0],\"material\":\"m\"},"
                     "{\"type\":\"sphere\",\"center\":[0,0,1],\"radius\":0.2,\"material\":\"m\",\"visible_to_camera\":false}],"
                     "\"lights\":[{\"type\":\"disk\",\"center\":[0,0,2],\"normal\":[0,0,-1],\"radius\":0.5,\"radiance\":[1,1,1]}]}");
    snprintf(cmd, sizeof cmd, "%s/bin/penumbra-reference %s -o %s/x.exr --quiet 2>%s/err.txt", PN_BINARY_DIR, path, d, d);
    assert_int_equal(run(cmd), 2);
    /* probes: the documented header, then per-light columns; values equal the library's */
    snprintf(path, sizeof path, "%s/p.txt", d);
    write_file(path, "# two probes\n0 0 0 0 0 1\n0.9, -0.3, 0, 0, 0, 1\n");
    snprintf(cmd, sizeof cmd, "%s/bin/penumbra-reference %s --probes %s -o %s/p.csv --json %s/p.json --quiet", PN_BINARY_DIR,
             scene, path, d, d);
    assert_int_equal(run(cmd), 0);
    snprintf(path, sizeof path, "%s/p.csv", d);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char line[1024];
    assert_non_null(fgets(line, sizeof line, f));
    assert_string_equal(line, "x,y,z,nx,ny,nz,E_r,E_g,E_b,stderr_r,stderr_g,stderr_b,E0_r,E0_g,E0_b\n");
    assert_non_null(fgets(line, sizeof line, f));
    double v[15];
    assert_int_equal(sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3],
                            &v[4], &v[5], &v[6], &v[7], &v[8], &v[9], &v[10], &v[11], &v[12], &v[13], &v[14]),
                     15);
    fclose(f);
    pn_scene sc;
    pn_ref_scene rs;
    load("soft_shadow", &sc, &rs);
    pn_probe p = {pn_v3(0, 0, 0), pn_v3(0, 0, 1)};
    double E[3];
    pn_par_report rep;
    pn_error err = {0};
    assert_int_equal(pn_ref_probe_values(&rs, &p, 1, 1, true, E, &rep, &err), 0);
    assert_true(v[6] == E[0] && v[12] == E[0] && v[9] == 0 && v[11] == 0);
    pn_ref_scene_free(&rs);
    pn_scene_free(&sc);
    /* images: same bytes for 1 and 2 worker processes; reached through `penumbra reference` too */
    snprintf(cmd, sizeof cmd,
             "%s/bin/penumbra-reference %s -o %s/a.exr --threads 1 --resolution 24x20 --quiet && "
             "%s/bin/penumbra reference %s -o %s/b.exr --threads 2 --resolution 24x20 --quiet && cmp -s %s/a.exr %s/b.exr",
             PN_BINARY_DIR, scene, d, PN_BINARY_DIR, scene, d, d, d);
    assert_int_equal(run(cmd), 0);
    pn_image img;
    snprintf(path, sizeof path, "%s/a.exr", d);
    assert_int_equal(pn_exr_read(path, &img, &err), 0);
    assert_int_equal(img.width, 24);
    assert_int_equal(img.height, 20);
    assert_non_null(img.var); /* variance layer present, all zero */
    for (size_t i = 0; i < pn_image_plane_floats(&img); i++) assert_true(img.var[i] == 0.0f);
    pn_image_free(&img);
}

/* Long (label "full", PN_REF_FULL=1): every canonical scene at its own film size, and the
 * 512 x 512 soft-shadow reference with its timing. */
static void test_full_resolution(void **state) {
    (void)state;
    const char *d = tmpdir();
    char cmd[4096], scene[512];
    for (size_t s = 0; s < sizeof canonical / sizeof canonical[0]; s++) {
        scene_path(scene, sizeof scene, canonical[s]);
        snprintf(cmd, sizeof cmd, "%s/bin/penumbra-reference %s -o %s/%s.exr --quiet --stats", PN_BINARY_DIR, scene, d,
                 canonical[s]);
        assert_int_equal(run(cmd), 0);
    }
    for (size_t k = 0; k < sizeof flat_scenes / sizeof flat_scenes[0]; k++) {
        char path[512];
        pn_image img;
        pn_error err = {0};
        snprintf(path, sizeof path, "%s/%s.exr", d, flat_scenes[k].name);
        assert_int_equal(pn_exr_read(path, &img, &err), 0);
        int lit, pen, umb;
        assert_int_equal(flat_scene_mismatches(&flat_scenes[k], &img, &lit, &pen, &umb), 0);
        assert_true(lit > 0 && pen > 0);
        pn_image_free(&img);
    }
    scene_path(scene, sizeof scene, "soft_shadow");
    snprintf(cmd, sizeof cmd, "%s/bin/penumbra-reference %s -o %s/soft512.exr --resolution 512x512 --threads 2 --quiet --stats",
             PN_BINARY_DIR, scene, d);
    assert_int_equal(run(cmd), 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_canonical_scenes_render),
        cmocka_unit_test(test_soft_shadow_below_light_centre),
        cmocka_unit_test(test_flat_scenes_closed_form),
        cmocka_unit_test(test_process_count_determinism),
        cmocka_unit_test(test_pixel_mapping),
        cmocka_unit_test(test_cli_exit_statuses_and_outputs),
        cmocka_unit_test(test_full_resolution), /* last: run with PN_REF_FULL only */
    };
    size_t n = sizeof tests / sizeof tests[0];
    if (!getenv("PN_REF_FULL")) {
        print_message("test_full_resolution: not run here (it is the test test_reference_scenes_full, PN_REF_FULL=1)\n");
        n--;
    }
    return _cmocka_run_group_tests("test_reference_scenes", tests, n, NULL, NULL);
}
