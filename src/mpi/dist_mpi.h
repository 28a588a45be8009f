/* dist_mpi.h - the Open MPI implementation of dist.h (penumbra-mpi only). */
#ifndef PN_DIST_MPI_H
#define PN_DIST_MPI_H

#include <stdbool.h>

#include "penumbra/render/dist.h"

/* After MPI_Init_thread (MPI_THREAD_SERIALIZED or more): d for MPI_COMM_WORLD. cmd names the
 * command in messages; timeout_s bounds every wait for a sign of life from a rank;
 * static_split: rank r takes blocks r, r + N, r + 2N, ... (no hand-out) instead of rank 0's
 * guided chunks. */
int pn_dist_mpi_init(pn_dist *d, const char *cmd, double timeout_s, bool static_split);
void pn_dist_mpi_free(pn_dist *d);

#endif
