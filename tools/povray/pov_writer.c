/* pov_writer.c - penumbra scene -> POV-Ray 3.7 scene text; see pov_writer.h. */
#define _POSIX_C_SOURCE 200809L
#include "pov_writer.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "penumbra/geometry/camera.h"
#include "pov_cells.h"

static const char *const form_names[] = {"native", "spotgrid"};

const char *pn_pov_form_name(pn_pov_form f) { return form_names[f]; }

int pn_pov_form_parse(const char *s, pn_pov_form *out) {
    for (int i = 0; i < 2; ++i)
        if (strcmp(s, form_names[i]) == 0) return *out = (pn_pov_form)i, 0;
    return -1;
}

void pn_pov_opts_default(pn_pov_opts *o, pn_pov_form form) {
    memset(o, 0, sizeof *o);
    o->form = form;
    o->grid = form == PN_POV_NATIVE ? PN_POV_DEFAULT_GRID_NATIVE : PN_POV_DEFAULT_GRID_SPOTGRID;
    o->plant.scale = 1.0;
}

bool pn_pov_plant_active(const pn_pov_plant *p) {
    return p->scale != 1.0 || p->no_light_cos || p->no_axis_scale || p->pixel_shift != 0.0;
}

int pn_pov_plant_parse(const char *spec, pn_pov_plant *p, pn_error *err) {
    memset(p, 0, sizeof *p);
    p->scale = 1.0;
    char buf[256];
    if (strlen(spec) >= sizeof buf)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "--plant-bias: too long");
    strcpy(buf, spec);
    for (char *save = NULL, *it = strtok_r(buf, ",", &save); it; it = strtok_r(NULL, ",", &save)) {
        char *end;
        if (strncmp(it, "scale=", 6) == 0) {
            p->scale = strtod(it + 6, &end);
            if (end == it + 6 || *end || !(p->scale > 0.0) || !isfinite(p->scale))
                return pn_error_set(err, PN_EXIT_BAD_INPUT, "--plant-bias: scale=F needs F > 0, got '%s'", it + 6);
        } else if (strncmp(it, "pixel-shift=", 12) == 0) {
            p->pixel_shift = strtod(it + 12, &end);
            if (end == it + 12 || *end || !isfinite(p->pixel_shift))
                return pn_error_set(err, PN_EXIT_BAD_INPUT, "--plant-bias: pixel-shift=F needs a number, got '%s'", it + 12);
        } else if (strcmp(it, "no-light-cos") == 0) {
            p->no_light_cos = true;
        } else if (strcmp(it, "no-axis-scale") == 0) {
            p->no_axis_scale = true;
        } else {
            return pn_error_set(err, PN_EXIT_BAD_INPUT,
                                "--plant-bias: unknown item '%s' (expected scale=F, no-light-cos, no-axis-scale, pixel-shift=F)", it);
        }
    }
    return 0;
}

/* ---- text helpers ------------------------------------------------------------------------ */

/* A point or direction: ours (X, Y, Z) is POV's <X, Z, Y>. %.17g: POV parses doubles, so the
 * geometry arrives bit-exact. */
static void put_vec(FILE *fp, pn_vec3 v) { fprintf(fp, "<%.17g, %.17g, %.17g>", v.x + 0.0, v.z + 0.0, v.y + 0.0); }

static void put_rgb(FILE *fp, const double c[3], double s) {
    fprintf(fp, "rgb <%.17g, %.17g, %.17g>", c[0] * s, c[1] * s, c[2] * s);
}

/* A name from the scene in a // comment: printable ASCII only, so it cannot end the comment. */
static void put_comment_name(FILE *fp, const char *s) {
    for (; *s; ++s) fputc(*s >= 32 && *s < 127 ? *s : '?', fp);
}

/* Opens the POV-Ray object for g (the caller adds texture and flags, then "}"). Parallelograms
 * are polygons listed clockwise seen from their front: POV-Ray's polygon exterior (texture, not
 * interior_texture) is then our front side, as for triangles, mesh2 and disc (checked). */
static void open_geometry(FILE *fp, const pn_geometry *g) {
    switch (g->type) {
    case PN_SHAPE_PARALLELOGRAM: {
        pn_vec3 o = g->u.parallelogram.origin, a = g->u.parallelogram.edge1, b = g->u.parallelogram.edge2;
        pn_vec3 q[5] = {o, pn_add(o, b), pn_add(pn_add(o, a), b), pn_add(o, a), o};
        fputs("polygon { 5", fp);
        for (int i = 0; i < 5; ++i) fputs(", ", fp), put_vec(fp, q[i]);
        fputc('\n', fp);
        break;
    }
    case PN_SHAPE_TRIANGLE:
        fputs("triangle { ", fp);
        for (int i = 0; i < 3; ++i) fputs(i ? ", " : "", fp), put_vec(fp, g->u.triangle.v[i]);
        fputc('\n', fp);
        break;
    case PN_SHAPE_DISK:
        fputs("disc { ", fp), put_vec(fp, g->u.disk.center), fputs(", ", fp);
        put_vec(fp, g->u.disk.normal), fprintf(fp, ", %.17g\n", g->u.disk.radius);
        break;
    case PN_SHAPE_SPHERE:
        fputs("sphere { ", fp), put_vec(fp, g->u.sphere.center);
        fprintf(fp, ", %.17g\n", g->u.sphere.radius);
        break;
    case PN_SHAPE_MESH:
        fprintf(fp, "mesh2 {\n  vertex_vectors { %zu", g->u.mesh.npositions);
        for (size_t i = 0; i < g->u.mesh.npositions; ++i)
            fputs(i % 4 ? ", " : ",\n    ", fp), put_vec(fp, g->u.mesh.positions[i]);
        fprintf(fp, " }\n  face_indices { %zu", g->u.mesh.ntriangles);
        for (size_t t = 0; t < g->u.mesh.ntriangles; ++t) {
            const uint32_t *ix = g->u.mesh.indices[t];
            fprintf(fp, "%s<%u, %u, %u>", t % 8 ? ", " : ",\n    ", ix[0], ix[1], ix[2]);
        }
        fputs(" }\n", fp);
        break;
    }
}

/* ---- camera -------------------------------------------------------------------------------- */

/* POV-Ray's rays: origin (orthographic) or direction (perspective) = location/direction +
 * x right + y up with x = (i + 0.5)/W - 1/2, y = 1/2 - (j + 0.5)/H: the same as camera.h when
 * |right| = 2 half_w and |up| = 2 half_h. */
static void write_camera(FILE *fp, const pn_scene *s, const pn_pov_opts *o) {
    pn_film film = {o->width, o->height};
    pn_camera_frame f;
    pn_camera_frame_init(&f, &s->camera, &film);
    pn_vec3 right = pn_scale(f.right, 2.0 * f.half_w), up = pn_scale(f.up, 2.0 * f.half_h);
    pn_vec3 loc = f.eye, dir = f.forward;
    double shift = o->plant.pixel_shift / o->width; /* fraction of the view width */
    if (f.type == PN_CAMERA_ORTHOGRAPHIC)
        loc = pn_madd(loc, right, shift);
    else
        dir = pn_madd(dir, right, shift);
    fprintf(fp, "camera {\n  %s\n  location ", f.type == PN_CAMERA_ORTHOGRAPHIC ? "orthographic" : "perspective");
    put_vec(fp, loc), fputs("\n  direction ", fp), put_vec(fp, dir);
    fputs("\n  right ", fp), put_vec(fp, right), fputs("\n  up ", fp), put_vec(fp, up);
    fputs("\n}\n\n", fp);
}

/* ---- lights ------------------------------------------------------------------------------------ */

/* How a light's emission is expressed per point: up to two spotlights (one per emitting side),
 * or one plain point light (two-sided isotropic: no direction at all). */
typedef struct emit_sides {
    int n;           /* number of light_source statements per point (1 or 2) */
    bool spot;       /* spotlights (false: plain point lights) */
    int tightness;   /* 1: emitter cosine (Lambertian); 0: front side only */
    double sign[2];  /* spotlight direction = sign * front normal */
} emit_sides;

static emit_sides sides_of(const pn_light *l, const pn_pov_plant *plant) {
    bool lambert = l->emission == PN_EMISSION_LAMBERTIAN && !plant->no_light_cos;
    bool two = l->two_sided && l->geom.type != PN_SHAPE_SPHERE; /* spheres emit outward only */
    emit_sides e = {1, true, lambert ? 1 : 0, {1.0, -1.0}};
    if (two && lambert) e.n = 2;
    if (two && !lambert) e.spot = false;
    return e;
}

typedef struct light_text {
    pn_vec3 p;            /* position */
    double colour[3];     /* POV colour (already scaled) */
    bool spot;
    pn_vec3 dir;          /* spotlight direction (unit) */
    int tightness;
    const char *area;     /* area_light block text or NULL */
} light_text;

static void put_light(FILE *fp, const light_text *t) {
    fputs("light_source { ", fp), put_vec(fp, t->p), fputs(" color ", fp), put_rgb(fp, t->colour, 1.0);
    if (t->spot) {
        fputs(" spotlight point_at ", fp), put_vec(fp, pn_add(t->p, t->dir));
        fprintf(fp, " radius 90 falloff 90 tightness %d", t->tightness);
    }
    if (t->area) fprintf(fp, "\n  %s", t->area);
    fprintf(fp, " fade_distance %.17g fade_power 2 }\n", PN_POV_FADE_DISTANCE);
}

/* POV colour per unit radiance and unit area: 1/(2 pi fd^2) (docs/povray.md, "grid of
 * spotlights"): the 1/pi of the BRDF and the 1/(2 fd^2) of the fade trick. */
static double colour_per_radiance_area(const pn_pov_opts *o) {
    return o->plant.scale / (2.0 * PN_PI * PN_POV_FADE_DISTANCE * PN_POV_FADE_DISTANCE);
}

static int write_spotgrid_light(FILE *fp, const pn_scene *s, size_t li, int grid, const pn_pov_opts *o,
                                pn_pov_summary *sum, pn_error *err) {
    const pn_light *l = &s->lights[li];
    if (pn_pov_cell_count(&l->geom, grid) == 0)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: lights[%zu]: --grid %d gives more than %u point lights",
                            s->path ? s->path : "scene", li, grid, PN_POV_MAX_CELLS);
    pn_pov_cell *cells;
    size_t n;
    if (pn_pov_cells(&l->geom, grid, &cells, &n, err)) return -1;
    emit_sides e = sides_of(l, &o->plant);
    double k = colour_per_radiance_area(o);
    fprintf(fp, "// %zu cells of total area %.17g, %d light_source each\n", n,
            pn_pov_geometry_area(&l->geom), e.n);
    for (size_t c = 0; c < n; ++c) {
        light_text t = {cells[c].p, {0}, e.spot, cells[c].n, e.tightness, NULL};
        for (int ch = 0; ch < 3; ++ch) t.colour[ch] = l->radiance[ch] * cells[c].area * k;
        for (int side = 0; side < e.n; ++side) {
            t.dir = pn_scale(cells[c].n, e.sign[side]);
            put_light(fp, &t);
        }
    }
    sum->point_lights += n * (size_t)e.n;
    sum->shadow_rays += n * (size_t)e.n;
    free(cells);
    return 0;
}

/* Native area_light. Sub-light u of n sits at (u/(n-1) - 1/2) * axis; axes scaled by (n-1)/n
 * put the nodes at the n cell centres (u + 1/2)/n - 1/2. For `circular` the nodes lie on rings
 * of radius 2mR/n, m = 0..(n-1)/2, 8m nodes each: equal weights are then the exact ring areas. */
static void write_native_light(FILE *fp, const pn_light *l, const pn_pov_opts *o, pn_pov_summary *sum) {
    int n = o->grid;
    double s = o->plant.no_axis_scale ? 1.0 : (double)(n - 1) / n;
    const pn_geometry *g = &l->geom;
    pn_vec3 c, a1, a2, nrm = pn_v3(0, 0, 1);
    const char *shape = "";
    double area = pn_pov_geometry_area(g);
    if (g->type == PN_SHAPE_PARALLELOGRAM) {
        a1 = g->u.parallelogram.edge1, a2 = g->u.parallelogram.edge2;
        c = pn_madd(pn_madd(g->u.parallelogram.origin, a1, 0.5), a2, 0.5);
        nrm = pn_normalize(pn_cross(a1, a2));
    } else if (g->type == PN_SHAPE_DISK) {
        c = g->u.disk.center, nrm = g->u.disk.normal;
        pn_basis(nrm, &a1, &a2);
        a1 = pn_scale(a1, 2.0 * g->u.disk.radius), a2 = pn_scale(a2, 2.0 * g->u.disk.radius);
        shape = " circular";
    } else { /* sphere: a disc of radius R facing each shaded point, isotropic sub-lights */
        c = g->u.sphere.center;
        pn_basis(nrm, &a1, &a2);
        a1 = pn_scale(a1, 2.0 * g->u.sphere.radius), a2 = pn_scale(a2, 2.0 * g->u.sphere.radius);
        shape = " circular orient";
        /* Far-field intensity of the sphere: L pi R^2 (Lambertian) or L 2 pi R^2 (isotropic,
         * the visible hemisphere's area): the colour of an equivalent flat light of that area. */
        area = (l->emission == PN_EMISSION_LAMBERTIAN ? 1.0 : 2.0) * PN_PI * g->u.sphere.radius * g->u.sphere.radius;
    }
    char block[512], v1[128], v2[128];
    pn_vec3 b1 = pn_scale(a1, s), b2 = pn_scale(a2, s);
    snprintf(v1, sizeof v1, "<%.17g, %.17g, %.17g>", b1.x, b1.z, b1.y);
    snprintf(v2, sizeof v2, "<%.17g, %.17g, %.17g>", b2.x, b2.z, b2.y);
    snprintf(block, sizeof block, "area_light %s, %s, %d, %d area_illumination on%s", v1, v2, n, n, shape);
    emit_sides e = sides_of(l, &o->plant);
    if (g->type == PN_SHAPE_SPHERE) e.n = 1, e.spot = false; /* no fixed emitter normal */
    light_text t = {c, {0}, e.spot, nrm, e.tightness, block};
    double k = colour_per_radiance_area(o) * area;
    for (int ch = 0; ch < 3; ++ch) t.colour[ch] = l->radiance[ch] * k;
    fprintf(fp, "// area_light %dx%d, axes scaled by %.17g\n", n, n, s);
    for (int side = 0; side < e.n; ++side) {
        t.dir = pn_scale(nrm, e.sign[side]);
        put_light(fp, &t);
    }
    sum->point_lights += (size_t)e.n;
    sum->area_lights += (size_t)e.n;
    sum->shadow_rays += (size_t)e.n * (size_t)n * (size_t)n;
}

static bool has_native_form(const pn_geometry *g) {
    return g->type == PN_SHAPE_PARALLELOGRAM || g->type == PN_SHAPE_DISK || g->type == PN_SHAPE_SPHERE;
}

/* The light's surface as an object: seen by the camera with its radiance (front side only for
 * one-sided lights; POV's `emission` shows the pigment unlit), and a shadow caster for the other
 * lights. Its own point lights are not blocked by it: they lie on its surface, and POV-Ray
 * ignores hits within SHADOW_TOLERANCE (1e-3) of the light. A native sphere's sub-lights lie on
 * a disc inside the sphere, so that object casts no shadow at all. */
static void write_light_object(FILE *fp, const pn_light *l, const pn_scene *s, const pn_pov_opts *o) {
    bool shadows = s->nlights > 1 && !(o->form == PN_POV_NATIVE && l->geom.type == PN_SHAPE_SPHERE);
    if (!l->visible_to_camera && !shadows) return;
    static const double black[3] = {0, 0, 0};
    open_geometry(fp, &l->geom);
    fputs("  texture { pigment { ", fp), put_rgb(fp, l->visible_to_camera ? l->radiance : black, 1.0);
    fputs(" } finish { ambient 0 diffuse 0 emission 1 } }\n", fp);
    bool one_sided = !l->two_sided && l->geom.type != PN_SHAPE_SPHERE;
    if (one_sided) fputs("  interior_texture { pigment { rgb 0 } finish { ambient 0 diffuse 0 } }\n", fp);
    if (!l->visible_to_camera) fputs("  no_image\n", fp);
    if (!shadows) fputs("  no_shadow\n", fp);
    fputs("}\n", fp);
}

static int write_lights(FILE *fp, const pn_scene *s, const pn_pov_opts *o, pn_pov_summary *sum, pn_error *err) {
    for (size_t i = 0; i < s->nlights; ++i) {
        const pn_light *l = &s->lights[i];
        bool native = o->form == PN_POV_NATIVE && has_native_form(&l->geom);
        fprintf(fp, "\n// lights[%zu]: %s, %s%s, radiance (%.17g, %.17g, %.17g): %s\n", i,
                pn_shape_type_name(l->geom.type), l->emission == PN_EMISSION_LAMBERTIAN ? "lambertian" : "isotropic",
                l->two_sided ? ", two-sided" : "", l->radiance[0], l->radiance[1], l->radiance[2],
                native ? "native area_light" : o->form == PN_POV_NATIVE ? "no native form in POV-Ray: spotgrid" : "spotgrid");
        if (native)
            write_native_light(fp, l, o, sum);
        else if (write_spotgrid_light(fp, s, i, o->grid, o, sum, err))
            return -1;
        write_light_object(fp, l, s, o);
    }
    return 0;
}

/* ---- the file ------------------------------------------------------------------------------------ */

int pn_pov_write(FILE *fp, const pn_scene *s, const pn_pov_opts *in, pn_pov_summary *sum, pn_error *err) {
    memset(sum, 0, sizeof *sum);
    pn_pov_opts o = *in;
    if (o.width <= 0 || o.height <= 0) o.width = s->film.width, o.height = s->film.height;
    if (o.form == PN_POV_NATIVE && (o.grid < 2 || o.grid > 257))
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "--grid: native area_light size must be in [2, 257], got %d", o.grid);
    if (o.form == PN_POV_SPOTGRID && (o.grid < 1 || o.grid > 2048))
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "--grid: spotgrid size must be in [1, 2048], got %d", o.grid);
    fprintf(fp, "// penumbra-export-pov form=%s grid=%d film=%dx%d scene_hash=%s%s\n", pn_pov_form_name(o.form),
            o.grid, o.width, o.height, s->hash, pn_pov_plant_active(&o.plant) ? " PLANTED-BIAS" : "");
    fputs("// scene: ", fp), put_comment_name(fp, s->path ? s->path : "?"), fputc('\n', fp);
    if (pn_pov_plant_active(&o.plant))
        fprintf(fp, "// DELIBERATELY WRONG (--plant-bias): scale %g%s%s pixel-shift %g\n", o.plant.scale,
                o.plant.no_light_cos ? " no-light-cos" : "", o.plant.no_axis_scale ? " no-axis-scale" : "",
                o.plant.pixel_shift);
    fputs("// Model and numbers: docs/povray.md. Ours (X, Y, Z) z-up = POV <X, Z, Y>.\n"
          "// Render: povray +I<this> +O<out>.exr +FE +W<w> +H<h> -D -P -V -A +WT1 (or penumbra pov)\n"
          "#version 3.7;\n"
          "global_settings { assumed_gamma 1.0 ambient_light rgb <0, 0, 0> }\n\n",
          fp);
    write_camera(fp, s, &o);
    for (size_t m = 0; m < s->nmaterials; ++m) {
        fprintf(fp, "#declare PN_M%zu = texture { pigment { ", m);
        put_rgb(fp, s->materials[m].albedo, 1.0);
        fputs(" } finish { ambient 0 diffuse 1 } } // ", fp);
        put_comment_name(fp, s->materials[m].name), fputc('\n', fp);
    }
    for (size_t i = 0; i < s->nshapes; ++i) {
        const pn_shape *sh = &s->shapes[i];
        fprintf(fp, "\n// shapes[%zu]: %s\n", i, pn_shape_type_name(sh->geom.type));
        open_geometry(fp, &sh->geom);
        fprintf(fp, "  texture { PN_M%zu }\n%s}\n", sh->material, sh->visible_to_camera ? "" : "  no_image\n");
    }
    if (write_lights(fp, s, &o, sum, err)) return -1;
    fprintf(fp, "\n// %zu light_source statements (%zu area lights), %zu shadow rays per shaded point\n",
            sum->point_lights, sum->area_lights, sum->shadow_rays);
    if (fflush(fp) || ferror(fp)) return pn_error_set(err, PN_EXIT_RUNTIME, "write error");
    return 0;
}
