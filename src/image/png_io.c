/* png_io.c - PNG previews through libpng's simplified API (png_image), which does its own
 * setjmp/longjmp error handling and reports a message in png_image.message. */
#define _POSIX_C_SOURCE 200809L

#include "penumbra/image/png_io.h"

#include <errno.h>
#include <math.h>
#include <png.h>
#include <stdlib.h>
#include <string.h>

#include "penumbra/util/atomic_file.h"

unsigned char pn_png_srgb8(double v) {
    if (!(v > 0.0)) return 0; /* also NaN */
    double s = v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
    if (s >= 1.0) return 255;
    return (unsigned char)(s * 255.0 + 0.5);
}

int pn_png_write_preview_to(pn_atomic *af, const pn_image *img, double exposure_stops, pn_error *err) {
    const char *path = af->final_path;
    if (!img || !img->rgb || img->width <= 0 || img->height <= 0)
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: internal error: empty image", path);
    if (!isfinite(exposure_stops))
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: exposure must be finite", path);
    const double scale = exp2(exposure_stops);
    const size_t npix = (size_t)img->width * (size_t)img->height;
    unsigned char *buf = malloc(npix * 3u);
    if (!buf)
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: out of memory for the PNG preview", path);
    for (size_t i = 0; i < npix; ++i) {
        const float *px = img->rgb + 3 * i;
        unsigned char *out = buf + 3 * i;
        if (isnan(px[0]) || isnan(px[1]) || isnan(px[2])) {
            out[0] = 255, out[1] = 0, out[2] = 255;
            continue;
        }
        for (int c = 0; c < 3; ++c) out[c] = pn_png_srgb8((double)px[c] * scale);
    }

    png_image pimg;
    memset(&pimg, 0, sizeof pimg);
    pimg.version = PNG_IMAGE_VERSION;
    pimg.width = (png_uint_32)img->width;
    pimg.height = (png_uint_32)img->height;
    pimg.format = PNG_FORMAT_RGB; /* 8-bit, non-linear: libpng tags it sRGB */
    int ok = png_image_write_to_stdio(&pimg, af->fp, 0, buf, 0, NULL);
    free(buf);
    if (!ok) {
        int st = pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot write PNG: %s", path,
                              pimg.message[0] ? pimg.message : "libpng error");
        png_image_free(&pimg);
        return st;
    }
    return 0;
}

int pn_png_write_preview(const char *path, const pn_image *img, double exposure_stops,
                         pn_error *err) {
    pn_atomic af;
    if (pn_atomic_begin(&af, path, err)) return -1;
    if (pn_png_write_preview_to(&af, img, exposure_stops, err)) {
        pn_atomic_abort(&af);
        return -1;
    }
    return pn_atomic_commit(&af, err);
}

int pn_png_read_rgb8(const char *path, int *width, int *height, unsigned char **rgb,
                     pn_error *err) {
    *rgb = NULL;
    *width = *height = 0;
    FILE *f = fopen(path, "rb");
    if (!f) return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot read PNG: %s", path,
                                strerror(errno));
    png_image pimg;
    memset(&pimg, 0, sizeof pimg);
    pimg.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_stdio(&pimg, f)) {
        fclose(f);
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot read PNG: %s", path,
                            pimg.message);
    }
    if (pimg.width == 0 || pimg.height == 0 || pimg.width > PN_IMAGE_MAX_DIM ||
        pimg.height > PN_IMAGE_MAX_DIM) {
        png_image_free(&pimg);
        fclose(f);
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot read PNG: size %ux%u not "
                            "supported", path, (unsigned)pimg.width, (unsigned)pimg.height);
    }
    pimg.format = PNG_FORMAT_RGB;
    unsigned char *buf = malloc(PNG_IMAGE_SIZE(pimg));
    if (!buf) {
        png_image_free(&pimg);
        fclose(f);
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: out of memory reading PNG", path);
    }
    int ok = png_image_finish_read(&pimg, NULL, buf, 0, NULL);
    fclose(f);
    if (!ok) {
        free(buf);
        int st = pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot read PNG: %s", path,
                              pimg.message);
        png_image_free(&pimg);
        return st;
    }
    *width = (int)pimg.width;
    *height = (int)pimg.height;
    *rgb = buf;
    return 0;
}
