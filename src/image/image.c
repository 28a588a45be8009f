/* image.c - allocation of RGB float images and their variance planes, on huge pages when possible
 * (see image.h). */
#define _GNU_SOURCE
#include "penumbra/image/image.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#define HUGE_PAGE ((size_t)2 << 20)

size_t pn_image_plane_floats(const pn_image *img) {
    return (size_t)img->width * (size_t)img->height * 3u;
}

/* The mapping length of a plane: whole huge pages. */
static size_t map_len(size_t bytes) { return (bytes + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1); }

/* A zeroed plane of `bytes` bytes at a 2 MiB boundary, or NULL. Anonymous mappings are zero
 * filled by the kernel on first touch, done here (image.h says why); the over-mapped head and tail are cut
 * off so the plane starts on a huge-page boundary, which THP needs. MADV_HUGEPAGE failing (THP
 * "never", old kernels) is harmless: the plane is then made of small pages. */
static float *map_plane(size_t bytes) {
    size_t len = map_len(bytes);
    char *p = mmap(NULL, len + HUGE_PAGE, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) return NULL;
    size_t head = (HUGE_PAGE - ((uintptr_t)p & (HUGE_PAGE - 1))) & (HUGE_PAGE - 1);
    if (head) munmap(p, head);
    if (HUGE_PAGE - head) munmap(p + head + len, HUGE_PAGE - head);
#ifdef MADV_HUGEPAGE
    (void)madvise(p + head, len, MADV_HUGEPAGE);
#endif
    for (size_t off = 0; off < len; off += 4096) ((volatile char *)(p + head))[off] = 0; /* stays zero */
    return (float *)(p + head);
}

static void free_plane(float *p, size_t bytes, bool mapped) {
    if (!p) return;
    if (mapped) munmap(p, map_len(bytes));
    else free(p);
}

int pn_image_alloc(pn_image *img, int width, int height, bool with_var, pn_error *err) {
    memset(img, 0, sizeof *img);
    if (width <= 0 || height <= 0)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "image %dx%d: width and height must be > 0",
                            width, height);
    if (width > PN_IMAGE_MAX_DIM || height > PN_IMAGE_MAX_DIM)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "image %dx%d: too large (at most %d per side)",
                            width, height, PN_IMAGE_MAX_DIM);
    /* 64-bit arithmetic: both factors are <= 2^14, so the product cannot overflow here, and
     * the byte count check below stays valid on a 32-bit size_t. */
    uint64_t pixels = (uint64_t)width * (uint64_t)height;
    if (pixels > PN_IMAGE_MAX_PIXELS)
        return pn_error_set(err, PN_EXIT_BAD_INPUT,
                            "image %dx%d: too large (%llu pixels, at most %u)", width, height,
                            (unsigned long long)pixels, PN_IMAGE_MAX_PIXELS);
    uint64_t bytes = pixels * 3u * sizeof(float);
    if (bytes > SIZE_MAX / 2)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "image %dx%d: byte count overflows", width,
                            height);
    float *rgb = NULL, *var = NULL;
    bool mapped = false;
    if ((size_t)bytes >= PN_IMAGE_HUGE_MIN) {
        rgb = map_plane((size_t)bytes);
        var = with_var && rgb ? map_plane((size_t)bytes) : NULL;
        mapped = rgb && (var || !with_var);
        if (!mapped) {
            free_plane(rgb, (size_t)bytes, true);
            rgb = NULL;
        }
    }
    if (!mapped) {
        rgb = calloc((size_t)pixels * 3u, sizeof(float));
        var = with_var ? calloc((size_t)pixels * 3u, sizeof(float)) : NULL;
    }
    if (!rgb || (with_var && !var)) {
        free_plane(rgb, (size_t)bytes, mapped);
        free_plane(var, (size_t)bytes, mapped);
        return pn_error_set(err, PN_EXIT_RUNTIME, "image %dx%d: out of memory (%llu bytes)",
                            width, height,
                            (unsigned long long)(bytes * (with_var ? 2u : 1u)));
    }
    img->width = width;
    img->height = height;
    img->rgb = rgb;
    img->var = var;
    img->mapped = mapped;
    return 0;
}

void pn_image_free(pn_image *img) {
    if (!img) return;
    size_t bytes = pn_image_plane_floats(img) * sizeof(float);
    free_plane(img->rgb, bytes, img->mapped);
    free_plane(img->var, bytes, img->mapped);
    memset(img, 0, sizeof *img);
}
