/* ref_run.h - the two jobs of `penumbra reference`: a reference image, and probe irradiances. */
#ifndef PN_REF_RUN_H
#define PN_REF_RUN_H

#include <stdbool.h>

#include "penumbra/render/dist.h"
#include "penumbra/image/image.h"
#include "penumbra/scene/probes.h"
#include "ref_parallel.h"
#include "ref_scene.h"

/* The reference image of the scene's camera and film: pixel centres only, variance plane
 * allocated and zero (an exact value has no estimator variance). img is allocated here. */
int pn_ref_render(const pn_ref_scene *rs, int procs, bool quiet, pn_image *img, pn_par_report *rep, pn_error *err);

/* Pixel classes (`penumbra reference --classes`): what decides each pixel's value, from the
 * exact visibility of every emitter seen above the pixel point's horizon. The attribution of a
 * biased render (compare --classes) splits its statistics by these. */
typedef enum pn_ref_class {
    PN_REF_CLASS_BACKGROUND = 0, /* the camera ray hits nothing */
    PN_REF_CLASS_LIT = 1,        /* every emitter that reaches the point is fully visible */
    PN_REF_CLASS_PENUMBRA = 2,   /* some emitter partly visible, or some visible and some hidden */
    PN_REF_CLASS_UMBRA = 3,      /* emitters reach the point's hemisphere, all fully hidden */
    PN_REF_CLASS_UNLIT = 4,      /* no emitter above the horizon (or only backs of one-sided ones) */
    PN_REF_CLASS_EMITTER = 5,    /* the camera sees a light */
    PN_REF_NCLASS = 6
} pn_ref_class;

/* pn_ref_render, and when classes is not NULL the class of each pixel (width x height codes,
 * row 0 at the top); when visible is not NULL each pixel's visible fraction E / E0 of the
 * unoccluded irradiance E0 (summed over lights and channels; 1 where the pixel point has no
 * light above its horizon or the camera sees a light or nothing). */
int pn_ref_render_ex(const pn_ref_scene *rs, int procs, bool quiet, pn_image *img, unsigned char *classes,
                     float *visible, pn_par_report *rep, pn_error *err);
/* The same as one rank of a distributed run (d, not NULL; ref_dist.h): img (and classes, if not
 * NULL) hold the whole image on rank 0 only. */
int pn_ref_render_dist(pn_dist *d, const pn_ref_scene *rs, int procs, pn_image *img, unsigned char *classes,
                       float *visible, pn_par_report *rep, pn_error *err);

/* Irradiance at each probe, per light: E[(i * nlights + l) * 3 + c]. Visibility against all
 * geometry; a probe on a surface sees that surface edge-on (ref_scene.h), i.e. as its front side. */
int pn_ref_probe_values(const pn_ref_scene *rs, const pn_probe *probes, size_t n, int procs, bool quiet, double *E,
                        pn_par_report *rep, pn_error *err);
int pn_ref_probe_values_dist(pn_dist *d, const pn_ref_scene *rs, const pn_probe *probes, size_t n, int procs,
                             double *E, pn_par_report *rep, pn_error *err);

#endif
