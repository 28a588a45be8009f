/* eye_rows.h - the first hits of a row of camera rays at once, in scenes small enough for the
 * world's flat primitive loop (no BVH).
 *
 * pn_world_intersect tests one ray against every primitive in index order (world.c's flat loop);
 * here the loop is turned inside out, primitives outer and the row's rays inner, so each
 * primitive's test over the row is a straight loop over structure-of-arrays rays that the
 * compiler vectorises (intersect.h's routines, inlined: the same IEEE operations per ray). Every
 * ray sees the primitives in the same order with the same running tmax and the same strict
 * "t < best" rule, so the hits are the ones pn_world_intersect(w, org, dir, 0, INFINITY, -1,
 * true, &h) gives, bit for bit (test_throughput checks them on random rows): a tile row's eye
 * rays were ~12 % of a soft-shadow frame, one scalar call chain per pixel. */
#ifndef PN_EYE_ROWS_H
#define PN_EYE_ROWS_H

#include <stdbool.h>
#include <stdint.h>

#include "penumbra/geometry/camera.h"
#include "penumbra/geometry/world.h"

#define PN_EYE_ROW_MAX 16 /* rays per call: a tile row (render.h PN_RENDER_TILE) */

/* The camera rays through film positions (px[k], py[k]), k < n: pn_camera_ray's values, in one
 * loop per camera type (orthographic: vectorised; its divisions per ray were a dependent chain
 * at the head of every pixel). */
void pn_eye_row_rays(const pn_camera_frame *f, int n, const double *px, const double *py, double *ox, double *oy,
                     double *oz, double *dx, double *dy, double *dz);

/* Camera rays k < n (n <= PN_EYE_ROW_MAX), origins o and directions d as coordinate arrays.
 * Returns false (and does nothing) when the world's first hits go through its BVH: the caller
 * then traces ray by ray. Else t[k] is the nearest hit parameter (INFINITY: none) and prim[k]
 * its primitive (-1: none), for camera rays (primitives not visible to the camera skipped). */
bool pn_eye_row_intersect(const pn_world *w, int n, const double *ox, const double *oy, const double *oz,
                          const double *dx, const double *dy, const double *dz, double *t, int32_t *prim);

#endif
