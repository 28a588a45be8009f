/* integrator_impl.h - the estimators' loops, one file per strategy family (internal to the
 * integrator: integrator.c dispatches, integrator_area.c samples by area, integrator_sa.c by
 * solid angle and MIS). Same contract as pn_integrator_sample (integrator.h). */
#ifndef PN_INTEGRATOR_IMPL_H
#define PN_INTEGRATOR_IMPL_H

#include "penumbra/integrators/integrator.h"

/* Returns the shadow rays cast. */
uint64_t pn_integrator_sample_area(const pn_integrator *it, pn_vec3 x, pn_vec3 n, int32_t self,
                                   const pn_pattern_gen *pattern, uint64_t select_key, const double scale[3],
                                   pn_accum3 *acc);
/* The fast case of pn_integrator_sample_points: whether it applies (no planted bias is
 * checked here), and the kernel, for any m (the same bits as pn_integrator_sample_area per point).
 * Returns the shadow rays cast. */
bool pn_integrator_area_points_apply(const pn_integrator *it);
uint64_t pn_integrator_sample_area_points(const pn_integrator *it, int m, const pn_shade_point *pts,
                                          const pn_pattern_gen *pattern, bool randomise, pn_accum3 *acc);
/* Adds its rays and fallbacks to *cnt. */
void pn_integrator_sample_sa_mis(const pn_integrator *it, pn_vec3 x, pn_vec3 n, int32_t self,
                                 const pn_pattern_gen *pattern, uint64_t select_key, const double scale[3],
                                 pn_accum3 *acc, pn_sample_counts *cnt);
/* The projected-solid-angle estimator (integrator_psa.c). Adds its rays and fallbacks to *cnt. */
void pn_integrator_sample_psa(const pn_integrator *it, pn_vec3 x, pn_vec3 n, int32_t self,
                              const pn_pattern_gen *pattern, uint64_t select_key, const double scale[3],
                              pn_accum3 *acc, pn_sample_counts *cnt);
/* Whether the solid-angle estimator sends the shading point x to the area kernel: every
 * primitive of every light has a Jacobian spread bound (solid_angle.h) <= it->sa_switch_ratio > 1
 * (spheres never). Reads only (x, lights), so it is deterministic per shading point. */
bool pn_sa_point_to_area(const pn_integrator *it, pn_vec3 x);

#endif
