/* ref_cmd.h - `penumbra reference` as a function: argv[0] is the command's name; returns 0, or
 * -1 with err set (err->status is the exit status). d: NULL for one process, else this rank of a
 * distributed run (dist.h; only rank 0 writes files, and its err speaks for the run). */
#ifndef PN_REF_CMD_H
#define PN_REF_CMD_H

#include "penumbra/render/dist.h"
#include "penumbra/util/error.h"

int pn_ref_cmd_dist(int argc, char **argv, pn_dist *d, pn_error *err);

#endif
