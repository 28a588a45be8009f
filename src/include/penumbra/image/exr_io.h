/* exr_io.h - the renderer's EXR files, through OpenEXR's C API (OpenEXRCore).
 *
 * Layout written (docs/output-files.md): one scanline part, float32, lossless (NONE by default),
 * data window = display window = (0,0)-(w-1,h-1), increasing y (row 0 = top), channels
 *     R, G, B                          linear radiance (mean of the pixel estimate)
 *     variance.R, variance.G, variance.B   variance of that mean, only when img->var is set
 * ("variance" is an EXR layer: OIIO, Nuke, etc. show it as one), and string attributes given by
 * the caller (penumbra:scene_hash, penumbra:command, penumbra:seed, ...). The file is written
 * through pn_atomic (temp file + rename): it appears complete or not at all.
 *
 * The reader accepts any scanline EXR whose first part has R, G, B (half or float); channels
 * are matched by name (the library lists them sorted: B, G, R, ...), other channels are
 * ignored. It is also the image reader of the comparison tool, so it is strict: a truncated
 * or corrupt file is an error, never a partly black image. */
#ifndef PN_EXR_IO_H
#define PN_EXR_IO_H

#include <stddef.h>

#include "penumbra/util/atomic_file.h"
#include "penumbra/util/error.h"
#include "penumbra/image/image.h"

typedef struct pn_exr_attr {
    const char *name, *value;
} pn_exr_attr;

/* Lossless compressions only (B44 loses float data, PXR24 rounds it, DWA is lossy). */
typedef enum pn_exr_compression {
    PN_EXR_NONE,
    PN_EXR_RLE,
    PN_EXR_ZIPS,
    PN_EXR_ZIP,
    PN_EXR_PIZ
} pn_exr_compression;

/* What pn_exr_write uses. Monte Carlo noise fills the float mantissas, so renders do not
 * compress: measured at 512x512 with variance, NONE writes in ~21 ms, ZIPS in ~110 ms for the
 * same 6.3 MB (the library stores incompressible chunks raw). Smooth images (the analytic
 * reference) shrink to 18 % with ZIPS (~84 ms): pass PN_EXR_ZIPS for those. Details in
 * docs/output-files.md. */
#define PN_EXR_DEFAULT_COMPRESSION PN_EXR_NONE

/* Writes img (and img->var when non-NULL) to path with nattrs string attributes. */
int pn_exr_write(const char *path, const pn_image *img, const pn_exr_attr *attrs, size_t nattrs,
                 pn_error *err);
/* The same with an explicit compression (benchmarks, tests). */
int pn_exr_write_compressed(const char *path, const pn_image *img, const pn_exr_attr *attrs,
                            size_t nattrs, pn_exr_compression compression, pn_error *err);

/* Writes into an output already begun with pn_atomic_begin, leaving commit or abort to the
 * caller: a command with several outputs begins them all (which checks every path before any
 * work), writes them, and commits them together, so a failure leaves none of them. */
int pn_exr_write_to(pn_atomic *af, const pn_image *img, const pn_exr_attr *attrs, size_t nattrs,
                    pn_exr_compression compression, pn_error *err);

/* Reads path into *img (allocated here; pn_image_free it). img->var is NULL when the file has
 * no variance layer; a partial variance layer (e.g. only variance.R) is an error. On failure
 * *img is empty. Errors: "PATH: cannot read: <strerror>", "PATH: not an OpenEXR file",
 * "PATH: no channel R (channels: ...)", "PATH: corrupt or truncated EXR: ...". */
int pn_exr_read(const char *path, pn_image *img, pn_error *err);

/* The same from a file image in memory (fuzzing, embedded data); name stands for the file in
 * error messages. data is not modified and need not outlive the call. */
int pn_exr_read_memory(const void *data, size_t size, const char *name, pn_image *img,
                       pn_error *err);

/* Copies the string attribute name of path's first part into buf (NUL-terminated).
 * Returns 0 when found, 1 when the file has no such attribute (err untouched), -1 on error
 * (unreadable file, attribute not a string, value longer than size - 1). */
int pn_exr_read_attr(const char *path, const char *name, char *buf, size_t size, pn_error *err);

#endif
