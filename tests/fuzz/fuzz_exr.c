/* fuzz_exr.c - fuzz target: the renderer's EXR reader (pn_exr_read_memory, OpenEXRCore).
 *
 * Input: the bytes of a file. Checked:
 *   - rejected input: status PN_EXIT_BAD_INPUT (or a runtime error naming memory), a one-line
 *     message starting with the file name, the image left empty;
 *   - accepted input: a size within PN_IMAGE_MAX_DIM / PN_IMAGE_MAX_PIXELS with its planes
 *     allocated, and every float of every plane readable (ASan checks the extent). Pixel values
 *     are not checked: an EXR may legitimately hold NaN; the comparison tool refuses those. */
#include <stdint.h>

#include "penumbra/image/exr_io.h"
#include "fuzz_common.h"

#define NAME "fuzz.exr"

int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size) {
    unsigned char *copy = malloc(size ? size : 1);
    if (!copy) return 0;
    if (size) memcpy(copy, data, size);
    pn_image img = {0};
    pn_error err = {0};
    if (pn_exr_read_memory(copy, size, NAME, &img, &err) != 0) {
        PN_FUZZ_REQUIRE(err.status == PN_EXIT_BAD_INPUT ||
                            (err.status == PN_EXIT_RUNTIME && strstr(err.msg, "memory")), err.msg);
        pn_fuzz_check_message(err.msg, NAME);
        PN_FUZZ_REQUIRE(img.rgb == NULL && img.var == NULL, "image not empty after an error");
    } else {
        PN_FUZZ_REQUIRE(err.status == 0, err.msg);
        PN_FUZZ_REQUIRE(img.width >= 1 && img.width <= PN_IMAGE_MAX_DIM, "width");
        PN_FUZZ_REQUIRE(img.height >= 1 && img.height <= PN_IMAGE_MAX_DIM, "height");
        PN_FUZZ_REQUIRE((uint64_t)img.width * (uint64_t)img.height <= PN_IMAGE_MAX_PIXELS, "pixels");
        PN_FUZZ_REQUIRE(img.rgb != NULL, "no colour plane");
        /* Touch every float (an undersized plane is an ASan report); sum the bits so the loop
         * is not optimised away. */
        size_t n = pn_image_plane_floats(&img);
        volatile uint32_t sink = 0;
        for (size_t i = 0; i < n; ++i) {
            uint32_t b;
            memcpy(&b, &img.rgb[i], 4);
            sink += b;
            if (img.var) {
                memcpy(&b, &img.var[i], 4);
                sink += b;
            }
        }
        (void)sink;
        pn_image_free(&img);
    }
    free(copy);
    return 0;
}
