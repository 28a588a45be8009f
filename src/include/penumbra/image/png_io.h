/* png_io.h - 8-bit sRGB PNG previews of linear images (libpng).
 *
 * A preview is for eyes, not for measurement: the EXR is the result. Each linear value is
 * scaled by 2^exposure_stops, encoded with the sRGB transfer function (IEC 61966-2-1:
 *     s = 12.92 v                  for v <= 0.0031308
 *     s = 1.055 v^(1/2.4) - 0.055  otherwise),
 * clamped to [0, 1] and rounded to the nearest of 0..255. A pixel with a NaN in any channel is
 * written magenta (255, 0, 255) so that it stands out; +Inf saturates, -Inf gives 0. The file
 * carries an sRGB chunk and is written through pn_atomic (temp file + rename). */
#ifndef PN_PNG_IO_H
#define PN_PNG_IO_H

#include "penumbra/util/atomic_file.h"
#include "penumbra/util/error.h"
#include "penumbra/image/image.h"

int pn_png_write_preview(const char *path, const pn_image *img, double exposure_stops,
                         pn_error *err);

/* The same into an output begun with pn_atomic_begin; the caller commits or aborts. */
int pn_png_write_preview_to(pn_atomic *af, const pn_image *img, double exposure_stops, pn_error *err);

/* The 8-bit sRGB code of one linear value (already exposure-scaled); NaN gives 0. */
unsigned char pn_png_srgb8(double linear);

/* Reads any PNG as 8-bit RGB (for tests and tools): *rgb is malloc'ed, width*height*3 bytes,
 * row 0 = top. Returns 0, or -1 with "PATH: cannot read PNG: <reason>". */
int pn_png_read_rgb8(const char *path, int *width, int *height, unsigned char **rgb,
                     pn_error *err);

#endif
