/* ref_run.h - the two jobs of `penumbra reference`: a reference image, and probe irradiances. */
#ifndef PN_REF_RUN_H
#define PN_REF_RUN_H

#include <stdbool.h>

#include "dist.h"
#include "image.h"
#include "probes.h"
#include "ref_parallel.h"
#include "ref_scene.h"

/* The reference image of the scene's camera and film: pixel centres only, variance plane
 * allocated and zero (an exact value has no estimator variance). img is allocated here. */
int pn_ref_render(const pn_ref_scene *rs, int procs, bool quiet, pn_image *img, pn_par_report *rep, pn_error *err);
/* The same as one rank of a distributed run (d, not NULL; ref_dist.h): img is the whole image on
 * rank 0 only. */
int pn_ref_render_dist(pn_dist *d, const pn_ref_scene *rs, int procs, pn_image *img, pn_par_report *rep,
                       pn_error *err);

/* Irradiance at each probe, per light: E[(i * nlights + l) * 3 + c]. Visibility against all
 * geometry; a probe on a surface sees that surface edge-on (ref_scene.h), i.e. as its front side. */
int pn_ref_probe_values(const pn_ref_scene *rs, const pn_probe *probes, size_t n, int procs, bool quiet, double *E,
                        pn_par_report *rep, pn_error *err);
int pn_ref_probe_values_dist(pn_dist *d, const pn_ref_scene *rs, const pn_probe *probes, size_t n, int procs,
                             double *E, pn_par_report *rep, pn_error *err);

#endif
