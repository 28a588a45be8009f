/* image.h - an RGB float image with an optional per-pixel variance plane.
 *
 * The one in-memory image type shared by the renderer, the reference, the comparison tool and
 * the file writers. Pixels are stored row by row, row 0 is the TOP of the image (the EXR and
 * PNG convention, so files need no flipping), each pixel is three floats R, G, B. When present,
 * var has the same layout and holds the variance of each pixel's estimate (the variance of the
 * mean, s^2 / n), not the variance of single samples. */
#ifndef PN_IMAGE_H
#define PN_IMAGE_H

#include <stdbool.h>
#include <stddef.h>

#include "penumbra/util/error.h"

/* Limits, equal to the film limits of scene.h so every film we can render can be stored, and
 * small enough that a hostile file header cannot make a reader allocate gigabytes. */
#define PN_IMAGE_MAX_DIM 16384
#define PN_IMAGE_MAX_PIXELS (1u << 26)
#define PN_IMAGE_HUGE_MIN ((size_t)1 << 20)

typedef struct pn_image {
    int width, height;
    float *rgb; /* width * height * 3, interleaved RGB, row 0 = top */
    float *var; /* NULL, or same layout as rgb: variance of each pixel estimate */
    bool mapped; /* planes from pn_image_alloc's page mappings (pn_image_free unmaps them) */
} pn_image;

/* Allocates a zero-filled image (and a zero-filled variance plane when with_var). Planes of at
 * least PN_IMAGE_HUGE_MIN bytes are fresh anonymous mappings aligned to 2 MiB and marked for
 * transparent huge pages (falling back to calloc when mmap fails), and touched here, page by
 * page: the kernel zero-fills them now, one fault per 2 MiB, instead of in the render's tiles,
 * where two threads writing into the same fresh huge page wait for each other's fault (the
 * render's timed loop then measures shading, as the Embree baseline's does). Sizes that are
 * not positive, exceed the limits above or whose byte count would overflow are refused with
 * PN_EXIT_BAD_INPUT; an allocation failure is PN_EXIT_RUNTIME. On failure *img is left empty
 * (safe to pass to pn_image_free). */
int pn_image_alloc(pn_image *img, int width, int height, bool with_var, pn_error *err);

/* Frees the planes and empties *img; safe on an empty or already freed image. */
void pn_image_free(pn_image *img);

/* Number of floats in one plane (width * height * 3). */
size_t pn_image_plane_floats(const pn_image *img);

#endif
