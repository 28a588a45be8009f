/* pov_cells.h - a light's surface cut into cells of known area, one quadrature node each.
 *
 * The "spotgrid" POV-Ray form (docs/povray.md) replaces a light by point lights at these
 * nodes, each weighted by its cell's area: POV-Ray then evaluates the midpoint-type rule
 *     E(x) ~ sum_k L A_k V(x, y_k) cos_x cos_y / r^2
 * of the physically based integral. Every rule here is a midpoint rule in a parameterisation
 * whose area element is constant, so the weights are exact areas, they sum to the light's area
 * (to rounding) and the error is O(h^2) for a smooth integrand:
 *   parallelogram  n x n cells, nodes at the cell centres;
 *   triangle       n^2 congruent sub-triangles (n rows), nodes at their centroids;
 *   disk           n rings of equal area x n sectors: node at (r, phi) = (R sqrt((i+1/2)/n),
 *                  2 pi (j+1/2)/n), the midpoint in (r^2, phi) where dA = 1/2 d(r^2) dphi;
 *   sphere         n bands of equal height (Archimedes: equal area) x n sectors, node at the
 *                  midpoint in (z, phi) where dA = R dz dphi, normal outward;
 *   mesh           each triangle split into k^2 sub-triangles, k = max(1, round(n/sqrt(T)))
 *                  for T triangles, so a mesh light also gets about n^2 nodes in all.
 * Each cell carries the unit front normal of the surface at its node. */
#ifndef PN_POV_CELLS_H
#define PN_POV_CELLS_H

#include <stddef.h>

#include "penumbra/util/error.h"
#include "penumbra/scene/scene.h"

typedef struct pn_pov_cell {
    pn_vec3 p;   /* quadrature node, on the surface */
    pn_vec3 n;   /* unit front normal there */
    double area; /* the cell's area (the node's weight) */
} pn_pov_cell;

/* Upper bound on the cells of one light, so a huge --grid fails cleanly instead of writing a
 * POV-Ray file nobody can render. */
#define PN_POV_MAX_CELLS (1u << 22)

/* Number of cells pn_pov_cells makes for g with parameter n (>= 1); 0 when over the limit. */
size_t pn_pov_cell_count(const pn_geometry *g, int n);

/* Cuts g into cells (about n x n of them; exact counts above). *out is malloc'ed (free it);
 * errors: n < 1, too many cells, out of memory. */
int pn_pov_cells(const pn_geometry *g, int n, pn_pov_cell **out, size_t *count, pn_error *err);

/* Area of a light's geometry (sum over a mesh's triangles). */
double pn_pov_geometry_area(const pn_geometry *g);

#endif
