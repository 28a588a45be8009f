/* ref_scene.c - the scene walk of the reference: emitters, occluder gathering, pixels. */
#include "ref_scene.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "penumbra/lights/light_sampler.h"
#include "ref_arc.h"
#include "ref_dirs.h"
#include "ref_emitter.h"
#include "ref_polygon.h"

/* A disk occluder counts as parallel to the light when the unit normals agree to this: the
 * representation error of a unit vector in double is ~1e-16, so a tilt below it is noise. */
#define PN_REF_PARALLEL_TOL 1e-14

static int prim_vertices(const pn_prim *p, pn_vec3 *v);

/* Range of heights m.(q - o) over primitive p. */
static void height_range(const pn_prim *p, pn_vec3 o, pn_vec3 m, double *lo, double *hi) {
    if (p->type == PN_PRIM_SPHERE || p->type == PN_PRIM_DISK) {
        double h = pn_dot(m, pn_sub(p->p, o));
        double c = p->type == PN_PRIM_DISK ? pn_dot(m, p->n) : 0.0;
        double e = p->r * sqrt(fmax(0.0, 1.0 - c * c)) * (1.0 + 1e-12);
        *lo = h - e;
        *hi = h + e;
        return;
    }
    pn_vec3 v[4];
    int n = prim_vertices(p, v);
    *lo = INFINITY;
    *hi = -INFINITY;
    for (int i = 0; i < n; i++) {
        double h = pn_dot(m, pn_sub(v[i], o));
        *lo = fmin(*lo, h);
        *hi = fmax(*hi, h);
    }
}

static bool may_ever_occlude(const pn_ref_scene *rs, size_t light, size_t occ) {
    const pn_prim *l = &rs->prims[light], *o = &rs->prims[occ];
    if (l->type == PN_PRIM_SPHERE) return true;
    bool two = rs->scene->lights[l->light].two_sided;
    double lo, hi;
    height_range(o, l->p, l->n, &lo, &hi);
    return hi > rs->tol || (two && lo < -rs->tol);
}

static int build_candidates(pn_ref_scene *rs, pn_error *err) {
    size_t total = 0, n = rs->nprims;
    rs->cand_off = calloc(n + 1, sizeof *rs->cand_off);
    if (!rs->cand_off) return pn_error_set(err, PN_EXIT_RUNTIME, "reference: out of memory");
    for (int pass = 0; pass < 2; pass++) {
        total = 0;
        for (size_t k = 0; k < n; k++) {
            rs->cand_off[k] = total;
            if (rs->prims[k].light < 0) continue;
            for (size_t j = 0; j < n; j++)
                if (j != k && may_ever_occlude(rs, k, j)) {
                    if (pass) rs->cand[total] = j;
                    total++;
                }
        }
        rs->cand_off[n] = total;
        if (!pass && !(rs->cand = malloc((total ? total : 1) * sizeof *rs->cand)))
            return pn_error_set(err, PN_EXIT_RUNTIME, "reference: out of memory for %zu occluder candidates", total);
    }
    return 0;
}

int pn_ref_scene_init(pn_ref_scene *rs, const pn_scene *scene, pn_error *err) {
    memset(rs, 0, sizeof *rs);
    rs->scene = scene;
    const char *file = scene->path ? scene->path : "scene";
    for (size_t i = 0; i < scene->nlights; i++) {
        const pn_light *l = &scene->lights[i];
        if (l->emission == PN_EMISSION_ISOTROPIC &&
            (l->geom.type == PN_SHAPE_DISK || l->geom.type == PN_SHAPE_SPHERE))
            return pn_error_set(err, PN_EXIT_BAD_INPUT,
                                "%s: lights[%zu].emission: \"isotropic\" on a %s has no elementary closed form "
                                "(elliptic integrals); the exact reference supports isotropic polygons only",
                                file, i, pn_shape_type_name(l->geom.type));
    }
    if (pn_world_build(scene, &rs->world, err)) return -1;
    rs->prims = pn_world_prims(rs->world);
    rs->nprims = pn_world_prim_count(rs->world);
    rs->tol = 1e-10 * pn_world_scale(rs->world);
    return build_candidates(rs, err);
}

void pn_ref_scene_free(pn_ref_scene *rs) {
    free(rs->cand_off);
    free(rs->cand);
    rs->cand_off = rs->cand = NULL;
    pn_world_free(rs->world);
    rs->world = NULL;
}

void pn_ref_work_free(pn_ref_work *w) {
    free(w->occ);
    free(w->dirs);
    w->occ = NULL;
    w->dirs = NULL;
    w->cap = w->dcap = 0;
    pn_vis_result_free(&w->vis);
}

static int prim_vertices(const pn_prim *p, pn_vec3 *v) {
    v[0] = p->p;
    v[1] = pn_add(p->p, p->a);
    if (p->type == PN_PRIM_TRIANGLE) {
        v[2] = pn_add(p->p, p->b);
        return 3;
    }
    v[2] = pn_add(v[1], p->b);
    v[3] = pn_add(p->p, p->b);
    return 4;
}

static void prim_name(const pn_prim *p, char *buf, size_t size) {
    const char *kind = p->shape >= 0 ? "shapes" : "lights";
    int idx = p->shape >= 0 ? p->shape : p->light;
    if (p->tri >= 0)
        snprintf(buf, size, "%s[%d] (mesh triangle %d)", kind, idx, p->tri);
    else
        snprintf(buf, size, "%s[%d] (%s)", kind, idx,
                 p->type == PN_PRIM_SPHERE ? "sphere" : p->type == PN_PRIM_DISK ? "disk" : "polygon");
}

static int refuse(const pn_ref_scene *rs, const pn_prim *occ, const pn_prim *light, pn_vec3 x,
                  const char *why, pn_error *err) {
    char a[96], b[96];
    prim_name(occ, a, sizeof a);
    prim_name(light, b, sizeof b);
    return pn_error_set(err, PN_EXIT_BAD_INPUT,
                        "%s: %s can shadow %s as seen from (%.9g, %.9g, %.9g): %s; the exact reference "
                        "supports polygonal occluders, disks parallel to the light, and spheres in front of "
                        "polygon and sphere lights",
                        rs->scene->path ? rs->scene->path : "scene", a, b, x.x, x.y, x.z, why);
}

static int push_occluder(pn_ref_work *w, size_t *n, const pn_vis_occluder *o, pn_error *err) {
    if (*n == w->cap) {
        size_t cap = w->cap ? 2 * w->cap : 64;
        pn_vis_occluder *p = realloc(w->occ, cap * sizeof *p);
        if (!p) return pn_error_set(err, PN_EXIT_RUNTIME, "reference: out of memory for occluders");
        w->occ = p;
        w->cap = cap;
    }
    w->occ[(*n)++] = *o;
    return 0;
}

static int push_dir(pn_ref_work *w, size_t *n, const pn_vis_dir_region *d, pn_error *err) {
    if (*n == w->dcap) {
        size_t cap = w->dcap ? 2 * w->dcap : 16;
        pn_vis_dir_region *p = realloc(w->dirs, cap * sizeof *p);
        if (!p) return pn_error_set(err, PN_EXIT_RUNTIME, "reference: out of memory for occluders");
        w->dirs = p;
        w->dcap = cap;
    }
    w->dirs[(*n)++] = *d;
    return 0;
}

/* A sphere occluder as the cap of directions it covers; x on its surface gives a hemisphere. */
static pn_vis_dir_region sphere_cap(pn_vec3 x, pn_vec3 c, double r) {
    pn_vis_dir_region d;
    memset(&d, 0, sizeof d);
    d.type = PN_VIS_DIR_CAP;
    pn_vec3 w = pn_sub(c, x);
    double len = pn_length(w);
    d.axis = pn_scale(w, 1.0 / len);
    d.cos_radius = len > r ? sqrt((len - r) * (len + r)) / len : 0.0;
    return d;
}

/* The occluders of one emitter seen from x: polygons and disks in w->occ (count), spheres as
 * caps in w->dirs (ncaps). Sets *disks when a disk occluder is among them. */
static int gather(const pn_ref_scene *rs, const pn_ref_view *view, size_t self, pn_vec3 x, int32_t skip,
                  pn_ref_work *w, size_t *count, size_t *ncaps, bool *disks, pn_error *err) {
    *count = 0;
    *ncaps = 0;
    *disks = false;
    for (size_t c = rs->cand_off[self]; c < rs->cand_off[self + 1]; c++) {
        size_t k = rs->cand[c];
        if ((int32_t)k == skip) continue;
        const pn_prim *p = &rs->prims[k];
        pn_vis_occluder o;
        memset(&o, 0, sizeof o);
        if (p->type == PN_PRIM_SPHERE) {
            if (!pn_ref_view_may_block_ball(view, x, p->p, p->r, rs->tol)) continue;
            if (view->kind == PN_REF_DISK)
                return refuse(rs, p, &rs->prims[self], x,
                              "a sphere's shadow on a disk light needs conics (the disk seen from x is no "
                              "circle of directions)", err);
            if (pn_dot(view->m, pn_sub(p->p, view->vis.o)) - p->r < 0.0)
                return refuse(rs, p, &rs->prims[self], x, "the sphere crosses the light's plane", err);
            pn_vis_dir_region cap = sphere_cap(x, p->p, p->r);
            if (push_dir(w, ncaps, &cap, err)) return -1;
            continue;
        }
        if (fabs(pn_dot(p->n, pn_sub(x, p->p))) <= rs->tol) continue; /* plane through x */
        if (p->type == PN_PRIM_DISK) {
            if (!pn_ref_view_may_block_ball(view, x, p->p, p->r, rs->tol)) continue;
            if (view->kind == PN_REF_SPHERE || pn_length(pn_cross(p->n, view->m)) > PN_REF_PARALLEL_TOL)
                return refuse(rs, p, &rs->prims[self], x,
                              "the shadow of a disk not parallel to the light is an ellipse", err);
            o.type = PN_VIS_OCC_DISK;
            o.center = p->p;
            o.radius = p->r;
            *disks = true;
        } else {
            o.type = PN_VIS_OCC_POLYGON;
            o.nverts = prim_vertices(p, o.v);
            if (!pn_ref_view_may_block(view, x, o.v, o.nverts, rs->tol)) continue;
        }
        if (push_occluder(w, count, &o, err)) return -1;
    }
    return 0;
}

/* E/L when spheres occlude: everything as regions of directions (pn_vis_directions). The caps
 * are w->dirs[0 .. ncaps); polygons are clipped here (in double) to the part between x's level
 * and the light's plane, as the planar engine does. */
static int directions_irradiance(const pn_ref_scene *rs, const pn_ref_view *view, size_t self, pn_vec3 x,
                                 pn_vec3 n, pn_ref_work *w, size_t nocc, size_t ncaps, bool disks, double *out,
                                 pn_error *err) {
    const pn_prim *lp = &rs->prims[self];
    if (disks || view->isotropic) {
        const pn_prim *sp = NULL;
        for (size_t c = rs->cand_off[self]; c < rs->cand_off[self + 1] && !sp; c++)
            if (rs->prims[rs->cand[c]].type == PN_PRIM_SPHERE) sp = &rs->prims[rs->cand[c]];
        return refuse(rs, sp, lp, x,
                      disks ? "spheres and disk occluders together are not supported"
                            : "isotropic emission with sphere occluders has no closed form here",
                      err);
    }
    size_t nd = ncaps;
    for (size_t i = 0; i < nocc; i++) {
        pn_vec3 a[PN_REF_MAX_POLY], b[PN_REF_MAX_POLY];
        size_t k = pn_ref_clip_halfspace(view->vis.o, view->m, w->occ[i].v, (size_t)w->occ[i].nverts, a);
        k = k >= 3 ? pn_ref_clip_halfspace(x, pn_neg(view->m), a, k, b) : 0;
        if (k < 3) continue;
        pn_vis_dir_region d;
        memset(&d, 0, sizeof d);
        d.type = PN_VIS_DIR_POLYGON;
        d.nverts = (int)k;
        memcpy(d.v, b, k * sizeof *b);
        if (push_dir(w, &nd, &d, err)) return -1;
    }
    pn_vis_dir_region light;
    memset(&light, 0, sizeof light);
    if (view->kind == PN_REF_SPHERE) {
        light = sphere_cap(x, view->sphere_c, view->sphere_r);
    } else {
        light.type = PN_VIS_DIR_POLYGON;
        light.nverts = view->noutline;
        memcpy(light.v, view->outline, sizeof view->outline);
    }
    pn_vec3 t, b;
    pn_ref_disk_frame(n, &t, &b);
    if (pn_vis_directions(x, t, b, n, &light, w->dirs, nd, rs->vis_flags, &w->vis, err)) return -1;
    w->stats.boolean++;
    *out = w->vis.status == PN_VIS_EDGES ? pn_ref_dirs_integrate(x, t, b, n, &w->vis) : 0.0;
    return 0;
}

/* E/L of one emitter primitive at x. */
static int emitter_irradiance(const pn_ref_scene *rs, size_t self, pn_vec3 x, pn_vec3 n, int32_t skip,
                              pn_ref_work *w, double *out, double *unocc, pn_error *err) {
    const pn_prim *lp = &rs->prims[self];
    const pn_light *l = &rs->scene->lights[lp->light];
    *out = *unocc = 0.0;
    pn_ref_view view;
    if (!pn_ref_view_init(&view, lp, l->two_sided, l->emission == PN_EMISSION_ISOTROPIC, x)) return 0;
    bool above = false; /* some point of the outline above the horizon */
    for (int i = 0; i < view.noutline && !above; i++) above = pn_dot(n, pn_sub(view.outline[i], x)) > 0.0;
    if (!above) return 0;
    size_t nocc, ncaps;
    bool disks;
    if (gather(rs, &view, self, x, skip, w, &nocc, &ncaps, &disks, err)) return -1;
    *unocc = pn_ref_view_unoccluded(&view, x, n);
    if (ncaps > 0) return directions_irradiance(rs, &view, self, x, n, w, nocc, ncaps, disks, out, err);
    if (nocc == 0) {
        w->stats.closed++;
        *out = *unocc;
        return 0;
    }
    if (disks) pn_ref_view_conformal(&view);
    if (pn_vis_visible(&view.vis, x, n, w->occ, nocc, rs->vis_flags, &w->vis, err)) return -1;
    switch (w->vis.status) {
    case PN_VIS_FULL:
        w->stats.closed++;
        *out = pn_ref_view_unoccluded(&view, x, n);
        break;
    case PN_VIS_EMPTY:
        w->stats.umbra++;
        break;
    case PN_VIS_EDGES:
        w->stats.boolean++;
        *out = pn_ref_view_integrate(&view, x, n, &w->vis);
        break;
    }
    return 0;
}

int pn_ref_irradiance(const pn_ref_scene *rs, pn_vec3 x, pn_vec3 n, int32_t skip, double *E,
                      pn_ref_work *w, pn_error *err) {
    const pn_scene *sc = rs->scene;
    memset(E, 0, 3 * sc->nlights * sizeof *E);
    w->stats.points++;
    for (size_t k = 0; k < rs->nprims; k++) {
        const pn_prim *p = &rs->prims[k];
        if (p->light < 0 || (int32_t)k == skip) continue;
        double e, e0;
        if (emitter_irradiance(rs, k, x, n, skip, w, &e, &e0, err)) return -1;
        for (int c = 0; c < 3; c++) {
            E[3 * p->light + c] += sc->lights[p->light].radiance[c] * e;
            w->unoccluded += sc->lights[p->light].radiance[c] * e0;
        }
    }
    return 0;
}

int pn_ref_pixel(const pn_ref_scene *rs, const pn_camera_frame *cam, int i, int j, double rgb[3],
                 double *E, pn_ref_work *w, pn_error *err) {
    bool emitter;
    return pn_ref_pixel_seen(rs, cam, i, j, rgb, E, &emitter, w, err);
}

int pn_ref_pixel_seen(const pn_ref_scene *rs, const pn_camera_frame *cam, int i, int j, double rgb[3],
                      double *E, bool *emitter, pn_ref_work *w, pn_error *err) {
    const pn_scene *sc = rs->scene;
    *emitter = false;
    rgb[0] = rgb[1] = rgb[2] = 0.0;
    pn_vec3 org, dir;
    pn_camera_ray(cam, i + 0.5, j + 0.5, &org, &dir);
    pn_hit h;
    if (!pn_world_intersect(rs->world, org, dir, 0.0, INFINITY, -1, true, &h)) return 0;
    const pn_prim *p = &rs->prims[h.prim];
    double cos_v = -pn_dot(h.n, dir);
    if (p->light >= 0) { /* the camera sees the light's emission, or black from behind */
        *emitter = true;
        const pn_light *l = &sc->lights[p->light];
        double f = pn_light_emission_factor(l, p->type == PN_PRIM_SPHERE, cos_v);
        for (int c = 0; c < 3; c++) rgb[c] = l->radiance[c] * f;
        return 0;
    }
    const double *rho = sc->materials[sc->shapes[p->shape].material].albedo;
    pn_vec3 n = cos_v >= 0.0 ? h.n : pn_neg(h.n);
    if (pn_ref_irradiance(rs, h.p, n, h.prim, E, w, err)) return -1;
    for (size_t l = 0; l < sc->nlights; l++)
        for (int c = 0; c < 3; c++) rgb[c] += E[3 * l + c];
    for (int c = 0; c < 3; c++) rgb[c] *= rho[c] * PN_INV_PI;
    return 0;
}
