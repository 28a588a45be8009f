/* ref_run.c - images and probes over the parallel loop. */
#include "ref_run.h"

#include <stdlib.h>
#include <string.h>

#include "penumbra/geometry/camera.h"
#include "ref_dist.h"

/* Values per pixel of a reference image job: R, G, B, the class, the visible fraction. */
#define PIXEL_VALUES 5

typedef struct image_job {
    const pn_ref_scene *rs;
    pn_camera_frame cam;
} image_job;

static int pixel_item(void *ctx, size_t item, double *out, pn_ref_work *w, pn_error *err) {
    const image_job *job = ctx;
    int W = job->cam.width;
    double E[3 * 64], *Ebuf = E;
    size_t nl = job->rs->scene->nlights;
    if (nl > 64 && !(Ebuf = malloc(3 * nl * sizeof *Ebuf)))
        return pn_error_set(err, PN_EXIT_RUNTIME, "reference: out of memory");
    pn_ref_stats before = w->stats;
    double unocc0 = w->unoccluded;
    bool emitter = false;
    int rc = pn_ref_pixel_seen(job->rs, &job->cam, (int)(item % (size_t)W), (int)(item / (size_t)W), out, Ebuf,
                               &emitter, w, err);
    /* The visible fraction of the unoccluded irradiance (1 where nothing is evaluated). */
    double vis = 0.0, unocc = w->unoccluded - unocc0;
    if (!emitter && w->stats.points != before.points)
        for (size_t k = 0; k < 3 * nl; k++) vis += Ebuf[k];
    /* clamped: a Boolean evaluation's rounding can leave E a hair below 0 or above E0 */
    double q = unocc > 0.0 ? vis / unocc : 1.0;
    out[4] = q < 0.0 ? 0.0 : q > 1.0 ? 1.0 : q;
    if (Ebuf != E) free(Ebuf);
    /* The class from the emitter evaluations this pixel made (ref_scene.c counts each one as
     * closed form = fully visible, umbra = fully hidden, or boolean = partly visible). A partial
     * evaluation whose visible part has no measure (an edge-on contact) counts as hidden: a
     * penumbra pixel has some light. */
    uint64_t lit = w->stats.closed - before.closed, hid = w->stats.umbra - before.umbra,
             part = w->stats.boolean - before.boolean;
    bool dark = out[0] == 0.0 && out[1] == 0.0 && out[2] == 0.0;
    pn_ref_class c = emitter                        ? PN_REF_CLASS_EMITTER
                     : w->stats.points == before.points ? PN_REF_CLASS_BACKGROUND
                     : lit + hid + part == 0            ? PN_REF_CLASS_UNLIT
                     : dark                             ? PN_REF_CLASS_UMBRA
                     : part > 0 || (lit > 0 && hid > 0) ? PN_REF_CLASS_PENUMBRA
                                                        : PN_REF_CLASS_LIT;
    out[3] = (double)c;
    return rc;
}

/* One process (d NULL) or one rank of a distributed run; classes and visible may be NULL. */
static int render_image(pn_dist *d, const pn_ref_scene *rs, int procs, bool quiet, pn_image *img,
                        unsigned char *classes, float *visible, pn_par_report *rep, pn_error *err) {
    const pn_scene *sc = rs->scene;
    if (pn_image_alloc(img, sc->film.width, sc->film.height, true, err)) return -1;
    image_job job = {rs, {0}};
    pn_camera_frame_init(&job.cam, &sc->camera, &sc->film);
    size_t n = (size_t)sc->film.width * (size_t)sc->film.height;
    double *rgb = malloc(PIXEL_VALUES * n * sizeof *rgb);
    if (!rgb) {
        pn_image_free(img);
        return pn_error_set(err, PN_EXIT_RUNTIME, "reference: out of memory for %zu pixels", n);
    }
    int rc = d ? pn_par_run_dist(d, n, PIXEL_VALUES, procs, "reference", pixel_item, &job, rgb, rep, err)
               : pn_par_run(n, PIXEL_VALUES, procs, quiet, "reference", pixel_item, &job, rgb, rep, err);
    if (!rc) {
        for (size_t i = 0; i < n; i++) {
            const double *px = rgb + PIXEL_VALUES * i;
            for (int c = 0; c < 3; c++) img->rgb[3 * i + (size_t)c] = (float)px[c];
            if (classes) classes[i] = (unsigned char)px[3];
            if (visible) visible[i] = (float)px[4];
        }
    } else
        pn_image_free(img);
    free(rgb);
    return rc;
}

int pn_ref_render(const pn_ref_scene *rs, int procs, bool quiet, pn_image *img, pn_par_report *rep, pn_error *err) {
    return render_image(NULL, rs, procs, quiet, img, NULL, NULL, rep, err);
}

int pn_ref_render_ex(const pn_ref_scene *rs, int procs, bool quiet, pn_image *img, unsigned char *classes,
                     float *visible, pn_par_report *rep, pn_error *err) {
    return render_image(NULL, rs, procs, quiet, img, classes, visible, rep, err);
}

int pn_ref_render_dist(pn_dist *d, const pn_ref_scene *rs, int procs, pn_image *img, unsigned char *classes,
                       float *visible, pn_par_report *rep, pn_error *err) {
    return render_image(d, rs, procs, true, img, classes, visible, rep, err);
}

typedef struct probe_job {
    const pn_ref_scene *rs;
    const pn_probe *probes;
} probe_job;

static int probe_item(void *ctx, size_t item, double *out, pn_ref_work *w, pn_error *err) {
    const probe_job *job = ctx;
    const pn_probe *p = &job->probes[item];
    return pn_ref_irradiance(job->rs, p->p, p->n, -1, out, w, err);
}

int pn_ref_probe_values(const pn_ref_scene *rs, const pn_probe *probes, size_t n, int procs, bool quiet, double *E,
                        pn_par_report *rep, pn_error *err) {
    probe_job job = {rs, probes};
    return pn_par_run(n, 3 * rs->scene->nlights, procs, quiet, "reference probes", probe_item, &job, E, rep, err);
}

int pn_ref_probe_values_dist(pn_dist *d, const pn_ref_scene *rs, const pn_probe *probes, size_t n, int procs,
                             double *E, pn_par_report *rep, pn_error *err) {
    probe_job job = {rs, probes};
    return pn_par_run_dist(d, n, 3 * rs->scene->nlights, procs, "reference probes", probe_item, &job, E, rep, err);
}
