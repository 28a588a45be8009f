/* test_image_io.c - pn_image allocation limits, EXR round trips (bit-exact, with and without the
 * variance layer, every lossless compression, odd sizes, special values), attributes, reader
 * errors, files from other writers (half channels, extra channels, offset data window), and the
 * sRGB PNG preview checked against hand-computed 8-bit values. */
#define _POSIX_C_SOURCE 200809L

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <dirent.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <openexr.h>

#include "pn_skip.h"

#include "penumbra/image/exr_io.h"
#include "penumbra/image/image.h"
#include "penumbra/image/png_io.h"

/* ---- scratch directory, one per test run ------------------------------------------------------ */

static char scratch[64];

static int make_scratch(void **state) {
    (void)state;
    snprintf(scratch, sizeof scratch, "/tmp/pn_imageio_XXXXXX");
    return mkdtemp(scratch) ? 0 : -1;
}

static int remove_scratch(void **state) {
    (void)state;
    DIR *d = opendir(scratch);
    if (d) {
        struct dirent *e;
        char p[sizeof scratch + 256];
        while ((e = readdir(d))) {
            if (e->d_name[0] == '.' && (!e->d_name[1] || (e->d_name[1] == '.' && !e->d_name[2])))
                continue;
            snprintf(p, sizeof p, "%s/%s", scratch, e->d_name);
            unlink(p);
        }
        closedir(d);
    }
    return rmdir(scratch);
}

static const char *spath(const char *name) {
    static char p[4][256];
    static int next;
    char *out = p[next++ % 4];
    snprintf(out, 256, "%s/%s", scratch, name);
    return out;
}

/* Hidden entries (our temp files start with '.') left in the scratch dir. */
static int hidden_entries(void) {
    DIR *d = opendir(scratch);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (e->d_name[0] == '.' && strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) ++n;
    closedir(d);
    return n;
}

/* ---- pn_image --------------------------------------------------------------------------------- */

static void test_image_alloc_limits(void **state) {
    (void)state;
    pn_image img;
    pn_error err = {0};
    assert_int_equal(pn_image_alloc(&img, 3, 5, true, &err), 0);
    assert_int_equal(pn_image_plane_floats(&img), 45);
    assert_non_null(img.var);
    for (int i = 0; i < 45; ++i) assert_true(img.rgb[i] == 0.0f && img.var[i] == 0.0f);
    pn_image_free(&img);
    assert_null(img.rgb);
    pn_image_free(&img); /* twice: harmless */

    assert_int_equal(pn_image_alloc(&img, 4, 4, false, &err), 0);
    assert_null(img.var);
    pn_image_free(&img);

    const int bad[][2] = {{0, 5}, {5, -1}, {PN_IMAGE_MAX_DIM + 1, 1}, {1, 1 << 30},
                          {PN_IMAGE_MAX_DIM, PN_IMAGE_MAX_DIM} /* 2^28 pixels > 2^26 */};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        pn_error_clear(&err);
        assert_int_equal(pn_image_alloc(&img, bad[i][0], bad[i][1], true, &err), -1);
        assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
        char prefix[64];
        snprintf(prefix, sizeof prefix, "image %dx%d: ", bad[i][0], bad[i][1]);
        assert_int_equal(strncmp(err.msg, prefix, strlen(prefix)), 0);
        assert_null(img.rgb);
        assert_null(img.var);
    }
}

/* ---- EXR round trips -------------------------------------------------------------------------- */

/* xorshift64*: a fixed stream of bit patterns, so every float class (normals, denormals, +-0,
 * +-Inf, NaNs with payloads) turns up, each pixel different, placed at known positions. */
static uint64_t rng_state;
static uint32_t next_bits(void) {
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (uint32_t)((rng_state * 2685821657736338717ull) >> 32);
}

static float from_bits(uint32_t u) {
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* Special values first (at fixed pixels), random bit patterns after. */
static void fill_special(float *p, size_t n, uint64_t seed) {
    const uint32_t specials[] = {
        0x00000000u, /* +0 */ 0x80000000u, /* -0 */ 0x00000001u, /* smallest denormal */
        0x007fffffu, /* largest denormal */ 0x80000005u, /* negative denormal */
        0x7f7fffffu, /* FLT_MAX */ 0xff7fffffu, /* -FLT_MAX */ 0x7149f2cau, /* 1e30 */
        0x7f800000u, /* +Inf */ 0xff800000u, /* -Inf */ 0x7fc00000u, /* quiet NaN */
        0x7fc12345u, /* NaN with payload */ 0x3f800000u, /* 1 */ 0x3e4ccccdu, /* 0.2 */
    };
    rng_state = seed;
    for (size_t i = 0; i < n; ++i)
        p[i] = from_bits(i < sizeof specials / sizeof specials[0] ? specials[i] : next_bits());
}

static void assert_bits_equal(const float *a, const float *b, size_t n) {
    for (size_t i = 0; i < n; ++i) {
        uint32_t x, y;
        memcpy(&x, a + i, 4);
        memcpy(&y, b + i, 4);
        if (x != y) fail_msg("float %zu: wrote 0x%08x, read 0x%08x", i, x, y);
    }
}

static void roundtrip(int w, int h, bool with_var, pn_exr_compression comp) {
    pn_image img, back;
    pn_error err = {0};
    assert_int_equal(pn_image_alloc(&img, w, h, with_var, &err), 0);
    fill_special(img.rgb, pn_image_plane_floats(&img), 0x9e3779b97f4a7c15ull + (uint64_t)w * h);
    if (with_var) fill_special(img.var, pn_image_plane_floats(&img), 12345u + (uint64_t)w);
    const char *p = spath("rt.exr");
    if (pn_exr_write_compressed(p, &img, NULL, 0, comp, &err)) fail_msg("%s", err.msg);
    if (pn_exr_read(p, &back, &err)) fail_msg("%s", err.msg);
    assert_int_equal(back.width, w);
    assert_int_equal(back.height, h);
    assert_bits_equal(img.rgb, back.rgb, pn_image_plane_floats(&img));
    if (with_var) {
        assert_non_null(back.var);
        assert_bits_equal(img.var, back.var, pn_image_plane_floats(&img));
    } else {
        assert_null(back.var);
    }
    assert_int_equal(hidden_entries(), 0);
    pn_image_free(&img);
    pn_image_free(&back);
}

static void test_exr_roundtrip_sizes(void **state) {
    (void)state;
    const int sizes[][2] = {{1, 1}, {3, 5}, {257, 3}, {5, 40} /* > 32 rows: multi-line chunks */};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; ++i) {
        roundtrip(sizes[i][0], sizes[i][1], true, PN_EXR_DEFAULT_COMPRESSION);
        roundtrip(sizes[i][0], sizes[i][1], false, PN_EXR_DEFAULT_COMPRESSION);
    }
}

/* Every compression we offer is lossless on arbitrary float bits, including the multi-line
 * ones (ZIP: 16 rows per chunk, PIZ: 32) with a partial last chunk. */
static void test_exr_roundtrip_compressions(void **state) {
    (void)state;
    const pn_exr_compression all[] = {PN_EXR_NONE, PN_EXR_RLE, PN_EXR_ZIPS, PN_EXR_ZIP,
                                      PN_EXR_PIZ};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; ++i) {
        roundtrip(257, 3, true, all[i]);
        roundtrip(7, 41, true, all[i]);
    }
}

/* Pixel positions: row 0 is the top row of the file (EXR y = 0), and R/G/B/variance are not
 * swapped (the library lists channels B, G, R: matching must be by name). */
static void test_exr_channel_and_row_order(void **state) {
    (void)state;
    pn_image img, back;
    pn_error err = {0};
    assert_int_equal(pn_image_alloc(&img, 2, 3, true, &err), 0);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 2; ++x)
            for (int c = 0; c < 3; ++c) {
                img.rgb[(y * 2 + x) * 3 + c] = (float)(100 * y + 10 * x + c);
                img.var[(y * 2 + x) * 3 + c] = (float)(-1000 - 100 * y - 10 * x - c);
            }
    const char *p = spath("order.exr");
    assert_int_equal(pn_exr_write(p, &img, NULL, 0, &err), 0);
    assert_int_equal(pn_exr_read(p, &back, &err), 0);
    /* pixel (x=1, y=2): R = 210, G = 211, B = 212, variance.B = -1212 */
    assert_true(back.rgb[(2 * 2 + 1) * 3 + 0] == 210.0f);
    assert_true(back.rgb[(2 * 2 + 1) * 3 + 1] == 211.0f);
    assert_true(back.rgb[(2 * 2 + 1) * 3 + 2] == 212.0f);
    assert_true(back.var[(2 * 2 + 1) * 3 + 2] == -1212.0f);
    pn_image_free(&back);
    pn_image_free(&img);

    /* The header as the raw OpenEXR API sees it: our six channels, all float32. */
    exr_context_t ctx;
    assert_int_equal(exr_start_read(&ctx, p, NULL), EXR_ERR_SUCCESS);
    const exr_attr_chlist_t *ch;
    assert_int_equal(exr_get_channels(ctx, 0, &ch), EXR_ERR_SUCCESS);
    assert_int_equal(ch->num_channels, 6);
    const char *want[] = {"B", "G", "R", "variance.B", "variance.G", "variance.R"};
    for (int i = 0; i < 6; ++i) assert_string_equal(ch->entries[i].name.str, want[i]);
    for (int i = 0; i < 6; ++i) assert_int_equal(ch->entries[i].pixel_type, EXR_PIXEL_FLOAT);
    exr_compression_t comp;
    assert_int_equal(exr_get_compression(ctx, 0, &comp), EXR_ERR_SUCCESS);
    assert_int_equal(comp, EXR_COMPRESSION_NONE); /* the documented default */
    exr_finish(&ctx);
}

/* The compression asked for is the one in the file. */
static void test_exr_compression_recorded(void **state) {
    (void)state;
    const pn_exr_compression ours[] = {PN_EXR_NONE, PN_EXR_RLE, PN_EXR_ZIPS, PN_EXR_ZIP,
                                       PN_EXR_PIZ};
    const exr_compression_t theirs[] = {EXR_COMPRESSION_NONE, EXR_COMPRESSION_RLE,
                                        EXR_COMPRESSION_ZIPS, EXR_COMPRESSION_ZIP,
                                        EXR_COMPRESSION_PIZ};
    pn_image img;
    pn_error err = {0};
    assert_int_equal(pn_image_alloc(&img, 3, 3, false, &err), 0);
    const char *p = spath("comp.exr");
    for (int i = 0; i < 5; ++i) {
        assert_int_equal(pn_exr_write_compressed(p, &img, NULL, 0, ours[i], &err), 0);
        exr_context_t ctx;
        assert_int_equal(exr_start_read(&ctx, p, NULL), EXR_ERR_SUCCESS);
        exr_compression_t comp;
        assert_int_equal(exr_get_compression(ctx, 0, &comp), EXR_ERR_SUCCESS);
        assert_int_equal(comp, theirs[i]);
        exr_finish(&ctx);
    }
    pn_image_free(&img);
}

/* ---- attributes ------------------------------------------------------------------------------ */

static void test_exr_attributes(void **state) {
    (void)state;
    pn_image img;
    pn_error err = {0};
    assert_int_equal(pn_image_alloc(&img, 4, 2, false, &err), 0);
    const char *longname = "penumbra:a_name_longer_than_thirty_one_bytes";
    const pn_exr_attr attrs[] = {
        {"penumbra:scene_hash", "sha256:0123456789abcdef"},
        {"penumbra:command", "penumbra render \"scenes/soft shadow.json\" -o out.exr --seed 7"},
        {"penumbra:seed", "7"},
        {"penumbra:empty", ""},
        {longname, "long names need the EXR long-name flag"},
    };
    const char *p = spath("attrs.exr");
    if (pn_exr_write(p, &img, attrs, 5, &err)) fail_msg("%s", err.msg);
    char buf[256];
    for (int i = 0; i < 5; ++i) {
        assert_int_equal(pn_exr_read_attr(p, attrs[i].name, buf, sizeof buf, &err), 0);
        assert_string_equal(buf, attrs[i].value);
    }
    assert_int_equal(pn_exr_read_attr(p, "penumbra:absent", buf, sizeof buf, &err), 1);
    assert_int_equal(err.status, 0);
    /* A standard attribute that is not a string. */
    assert_int_equal(pn_exr_read_attr(p, "pixelAspectRatio", buf, sizeof buf, &err), -1);
    char want[512];
    snprintf(want, sizeof want, "%s: attribute pixelAspectRatio: not a string", p);
    assert_string_equal(err.msg, want);
    pn_error_clear(&err);
    /* Buffer one byte too small for "7" + NUL is refused, not truncated. */
    assert_int_equal(pn_exr_read_attr(p, "penumbra:seed", buf, 1, &err), -1);
    assert_non_null(strstr(err.msg, "does not fit"));
    pn_error_clear(&err);

    /* A malformed attribute list fails the write and leaves nothing behind. */
    const pn_exr_attr bad[] = {{"", "x"}};
    assert_int_equal(pn_exr_write(spath("bad_attr.exr"), &img, bad, 1, &err), -1);
    assert_non_null(strstr(err.msg, "attribute"));
    assert_int_equal(access(spath("bad_attr.exr"), F_OK), -1);
    assert_int_equal(hidden_entries(), 0);
    pn_image_free(&img);
}

/* ---- reader errors --------------------------------------------------------------------------- */

static void expect_read_error(const char *path, const char *want_msg) {
    pn_image img;
    pn_error err = {0};
    assert_int_equal(pn_exr_read(path, &img, &err), -1);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    if (strncmp(err.msg, want_msg, strlen(want_msg)) != 0)
        fail_msg("message \"%s\", expected it to start with \"%s\"", err.msg, want_msg);
    assert_null(strchr(err.msg, '\n'));
    assert_null(img.rgb);
    assert_null(img.var);
}

static void write_bytes(const char *path, const void *data, size_t n) {
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, n, f), n);
    fclose(f);
}

static void test_exr_read_errors(void **state) {
    (void)state;
    char want[512];
    const char *missing = spath("missing.exr");
    snprintf(want, sizeof want, "%s: cannot read: No such file or directory", missing);
    expect_read_error(missing, want);

    const char *garbage = spath("garbage.exr");
    write_bytes(garbage, "this is not an image at all, just some text\n", 44);
    snprintf(want, sizeof want, "%s: not an OpenEXR file", garbage);
    expect_read_error(garbage, want);

    const char *empty = spath("empty.exr");
    write_bytes(empty, "", 0);
    snprintf(want, sizeof want, "%s: not ", empty);
    expect_read_error(empty, want);

    /* Right magic number, then garbage: a header error, not a crash. */
    const unsigned char magic[] = {0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0, 'x', 'y', 'z', 0, 1, 2};
    const char *badhdr = spath("badheader.exr");
    write_bytes(badhdr, magic, sizeof magic);
    snprintf(want, sizeof want, "%s: not a valid OpenEXR file: ", badhdr);
    expect_read_error(badhdr, want);
}

/* A file cut short: the chunk table is intact but pixel data is missing. The reader must fail
 * rather than return a partly filled image. */
static void test_exr_read_truncated(void **state) {
    (void)state;
    pn_image img;
    pn_error err = {0};
    assert_int_equal(pn_image_alloc(&img, 64, 64, true, &err), 0);
    for (size_t i = 0; i < pn_image_plane_floats(&img); ++i) img.rgb[i] = img.var[i] = 1.0f;
    const char *p = spath("trunc.exr");
    assert_int_equal(pn_exr_write_compressed(p, &img, NULL, 0, PN_EXR_NONE, &err), 0);
    pn_image_free(&img);
    FILE *f = fopen(p, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fclose(f);
    assert_int_equal(truncate(p, size * 6 / 10), 0);
    char want[512];
    snprintf(want, sizeof want, "%s: corrupt or truncated EXR: ", p);
    expect_read_error(p, want);
}

/* The in-memory reader (the fuzzing entry point) sees exactly what the file reader sees, and
 * every prefix of a valid file is an error, never a crash or a partial image. */
static void test_exr_read_memory(void **state) {
    (void)state;
    pn_image img, a, b;
    pn_error err = {0};
    assert_int_equal(pn_image_alloc(&img, 9, 4, true, &err), 0);
    fill_special(img.rgb, pn_image_plane_floats(&img), 5);
    fill_special(img.var, pn_image_plane_floats(&img), 6);
    const char *p = spath("mem.exr");
    assert_int_equal(pn_exr_write_compressed(p, &img, NULL, 0, PN_EXR_ZIPS, &err), 0);
    static unsigned char bytes[1 << 16];
    FILE *f = fopen(p, "rb");
    size_t n = fread(bytes, 1, sizeof bytes, f);
    fclose(f);
    assert_true(n > 0 && n < sizeof bytes);
    assert_int_equal(pn_exr_read(p, &a, &err), 0);
    if (pn_exr_read_memory(bytes, n, "mem", &b, &err)) fail_msg("%s", err.msg);
    assert_bits_equal(a.rgb, b.rgb, pn_image_plane_floats(&a));
    assert_bits_equal(img.var, b.var, pn_image_plane_floats(&a));
    pn_image_free(&a);
    pn_image_free(&b);
    for (size_t cut = 0; cut < n; cut += 7) {
        pn_error_clear(&err);
        assert_int_equal(pn_exr_read_memory(bytes, cut, "mem", &b, &err), -1);
        assert_int_equal(strncmp(err.msg, "mem: ", 5), 0);
        assert_null(b.rgb);
    }
    pn_image_free(&img);
}

/* ---- files from other writers ----------------------------------------------------------------
 * A minimal independent writer on the raw OpenEXRCore API, to make files ours never makes:
 * chosen channel names and types (half), and a data window not at the origin. Values are
 * v(c, x, y) = (c + 1) * 0.25 + x * 0.5 + y * 8, exact in half precision for these sizes. */
typedef struct {
    const char *name;
    exr_pixel_type_t type;
} fx_channel;

static float fx_value(int c, int x, int y) { return (float)(c + 1) * 0.25f + x * 0.5f + y * 8.0f; }

static void fx_write(const char *path, int x0, int y0, int w, int h, const fx_channel *ch, int nch) {
    exr_context_t ctx;
    int part;
    assert_int_equal(exr_start_write(&ctx, path, EXR_WRITE_FILE_DIRECTLY, NULL), EXR_ERR_SUCCESS);
    assert_int_equal(exr_add_part(ctx, NULL, EXR_STORAGE_SCANLINE, &part), EXR_ERR_SUCCESS);
    exr_attr_box2i_t dw;
    dw.min.x = x0, dw.min.y = y0, dw.max.x = x0 + w - 1, dw.max.y = y0 + h - 1;
    exr_attr_v2f_t swc;
    swc.x = swc.y = 0.f;
    assert_int_equal(exr_initialize_required_attr(ctx, part, &dw, &dw, 1.f, &swc, 1.f,
                                                  EXR_LINEORDER_INCREASING_Y,
                                                  EXR_COMPRESSION_NONE),
                     EXR_ERR_SUCCESS);
    for (int c = 0; c < nch; ++c)
        assert_int_equal(exr_add_channel(ctx, part, ch[c].name, ch[c].type,
                                         EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1),
                         EXR_ERR_SUCCESS);
    assert_int_equal(exr_write_header(ctx), EXR_ERR_SUCCESS);
    /* planar float source, one plane per channel, in the order given */
    float *src = malloc(sizeof(float) * (size_t)(w * h * nch));
    for (int c = 0; c < nch; ++c)
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) src[(c * h + y) * w + x] = fx_value(c, x, y);
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    for (int y = 0; y < h; ++y) {
        exr_chunk_info_t ci;
        assert_int_equal(exr_write_scanline_chunk_info(ctx, part, y0 + y, &ci), EXR_ERR_SUCCESS);
        assert_int_equal(y == 0 ? exr_encoding_initialize(ctx, part, &ci, &enc)
                                : exr_encoding_update(ctx, part, &ci, &enc),
                         EXR_ERR_SUCCESS);
        for (int k = 0; k < enc.channel_count; ++k) {
            int c = 0;
            while (strcmp(ch[c].name, enc.channels[k].channel_name)) ++c;
            enc.channels[k].encode_from_ptr = (const uint8_t *)(src + (c * h + y) * w);
            enc.channels[k].user_pixel_stride = sizeof(float);
            enc.channels[k].user_line_stride = sizeof(float) * w;
            enc.channels[k].user_data_type = EXR_PIXEL_FLOAT;
            enc.channels[k].user_bytes_per_element = sizeof(float);
        }
        if (y == 0)
            assert_int_equal(exr_encoding_choose_default_routines(ctx, part, &enc), EXR_ERR_SUCCESS);
        assert_int_equal(exr_encoding_run(ctx, part, &enc), EXR_ERR_SUCCESS);
    }
    exr_encoding_destroy(ctx, &enc);
    assert_int_equal(exr_finish(&ctx), EXR_ERR_SUCCESS);
    free(src);
}

static void test_exr_read_missing_R(void **state) {
    (void)state;
    const fx_channel ch[] = {{"G", EXR_PIXEL_FLOAT}, {"B", EXR_PIXEL_FLOAT}};
    const char *p = spath("noR.exr");
    fx_write(p, 0, 0, 3, 2, ch, 2);
    char want[512];
    snprintf(want, sizeof want, "%s: no channel R (channels: B, G)", p);
    expect_read_error(p, want);

    const fx_channel partial[] = {{"R", EXR_PIXEL_FLOAT}, {"G", EXR_PIXEL_FLOAT},
                                  {"B", EXR_PIXEL_FLOAT}, {"variance.R", EXR_PIXEL_FLOAT}};
    p = spath("partialvar.exr");
    fx_write(p, 0, 0, 3, 2, partial, 4);
    snprintf(want, sizeof want, "%s: incomplete variance layer", p);
    expect_read_error(p, want);

    const fx_channel uint_r[] = {{"R", EXR_PIXEL_UINT}, {"G", EXR_PIXEL_FLOAT},
                                 {"B", EXR_PIXEL_FLOAT}};
    p = spath("uintR.exr");
    fx_write(p, 0, 0, 3, 2, uint_r, 3);
    snprintf(want, sizeof want, "%s: channel R: unsupported pixel type", p);
    expect_read_error(p, want);
}

/* Half channels (as POV-Ray writes), extra channels to ignore (A, Z, a "diffuse" layer), and a
 * data window starting at (10, -3): read by name, converted to float, origin at the window. */
static void test_exr_read_foreign(void **state) {
    (void)state;
    const fx_channel ch[] = {{"A", EXR_PIXEL_HALF},       {"B", EXR_PIXEL_HALF},
                             {"G", EXR_PIXEL_HALF},       {"R", EXR_PIXEL_HALF},
                             {"Z", EXR_PIXEL_FLOAT},      {"diffuse.R", EXR_PIXEL_FLOAT}};
    const int w = 5, h = 4;
    const char *p = spath("foreign.exr");
    fx_write(p, 10, -3, w, h, ch, 6);
    pn_image img;
    pn_error err = {0};
    if (pn_exr_read(p, &img, &err)) fail_msg("%s", err.msg);
    assert_int_equal(img.width, w);
    assert_int_equal(img.height, h);
    assert_null(img.var);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float *px = img.rgb + (y * w + x) * 3;
            assert_true(px[0] == fx_value(3, x, y)); /* R is channel 3 above */
            assert_true(px[1] == fx_value(2, x, y));
            assert_true(px[2] == fx_value(1, x, y));
        }
    pn_image_free(&img);

    /* A variance layer in half precision is read too. */
    const fx_channel hv[] = {{"R", EXR_PIXEL_FLOAT},          {"G", EXR_PIXEL_FLOAT},
                             {"B", EXR_PIXEL_FLOAT},          {"variance.R", EXR_PIXEL_HALF},
                             {"variance.G", EXR_PIXEL_HALF},  {"variance.B", EXR_PIXEL_HALF}};
    p = spath("halfvar.exr");
    fx_write(p, 0, 0, 3, 2, hv, 6);
    if (pn_exr_read(p, &img, &err)) fail_msg("%s", err.msg);
    assert_non_null(img.var);
    assert_true(img.var[(1 * 3 + 2) * 3 + 0] == fx_value(3, 2, 1));
    assert_true(img.var[(1 * 3 + 2) * 3 + 2] == fx_value(5, 2, 1));
    assert_true(img.rgb[(1 * 3 + 2) * 3 + 1] == fx_value(1, 2, 1));
    pn_image_free(&img);
}

static void test_exr_write_errors(void **state) {
    (void)state;
    pn_image img;
    pn_error err = {0};
    assert_int_equal(pn_image_alloc(&img, 2, 2, false, &err), 0);
    char p[512], want[600];
    snprintf(p, sizeof p, "%s/no_dir/out.exr", scratch);
    assert_int_equal(pn_exr_write(p, &img, NULL, 0, &err), -1);
    snprintf(want, sizeof want, "%s: cannot write: No such file or directory", p);
    assert_string_equal(err.msg, want);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    pn_image_free(&img);
}

/* ---- another implementation ------------------------------------------------------------------
 * OpenImageIO reads EXR with the C++ OpenEXR library, an implementation independent of
 * OpenEXRCore. It must see our channels (the variance layer after R, G, B), our attributes,
 * and the same bits: it rewrites our file with PIZ, and our reader must get back every bit. */
static char *run_capture(const char *cmd) {
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    static char out[8192];
    size_t n = fread(out, 1, sizeof out - 1, p);
    out[n] = '\0';
    assert_int_equal(pclose(p), 0);
    return out;
}

/* Without oiiotool this case is skipped, and so is the test (pn_skip.h; a failure with CI=true). */
#define PN_OIIOTOOL_PKG "oiiotool (openimageio-tools)"

static void test_exr_oiio_interop(void **state) {
    (void)state;
#ifndef PN_OIIOTOOL
    PN_REQUIRE(false, "oiiotool", PN_OIIOTOOL_PKG); /* not found at configure time */
#else
    PN_REQUIRE(access(PN_OIIOTOOL, X_OK) == 0, "oiiotool", PN_OIIOTOOL_PKG);
    pn_image img, back;
    pn_error err = {0};
    assert_int_equal(pn_image_alloc(&img, 37, 11, true, &err), 0);
    fill_special(img.rgb, pn_image_plane_floats(&img), 77);
    fill_special(img.var, pn_image_plane_floats(&img), 78);
    const pn_exr_attr attrs[] = {{"penumbra:seed", "7"}, {"penumbra:scene_hash", "abc"}};
    const char *ours = spath("interop.exr"), *theirs = spath("interop_oiio.exr");
    assert_int_equal(pn_exr_write(ours, &img, attrs, 2, &err), 0);
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "'%s' --info -v '%s'", PN_OIIOTOOL, ours);
    const char *info = run_capture(cmd);
    assert_non_null(strstr(info, "37 x   11, 6 channel, float openexr"));
    assert_non_null(strstr(info, "channel list: R, G, B, variance.R, variance.G, variance.B\n"));
    assert_non_null(strstr(info, "penumbra:seed: \"7\""));
    assert_non_null(strstr(info, "penumbra:scene_hash: \"abc\""));
    snprintf(cmd, sizeof cmd, "'%s' '%s' --compression piz -o '%s'", PN_OIIOTOOL, ours, theirs);
    run_capture(cmd);
    if (pn_exr_read(theirs, &back, &err)) fail_msg("%s", err.msg);
    assert_int_equal(back.width, 37);
    assert_int_equal(back.height, 11);
    assert_non_null(back.var);
    assert_bits_equal(img.rgb, back.rgb, pn_image_plane_floats(&img));
    assert_bits_equal(img.var, back.var, pn_image_plane_floats(&img));
    pn_image_free(&back);
    pn_image_free(&img);
#endif
}

/* ---- PNG preview ------------------------------------------------------------------------------
 * Expected codes worked out by hand from the sRGB formula, s = 12.92 v (v <= 0.0031308), else
 * 1.055 v^(1/2.4) - 0.055, code = round(255 s):
 *   v = 0.001: 12.92 * 0.001 = 0.012920, * 255 = 3.29   -> 3
 *   v = 0.01 : 0.01^(1/2.4) = 0.146780, s = 0.099853, * 255 = 25.46 -> 25
 *   v = 0.18 : 0.18^(1/2.4) = 0.489437, s = 0.461356, * 255 = 117.65 -> 118
 *   v = 0.5  : 0.5^(1/2.4)  = 0.749154, s = 0.735357, * 255 = 187.52 -> 188
 *   v = 0.75 : 0.75^(1/2.4) = 0.887038, s = 0.880825, * 255 = 224.61 -> 225
 *   v >= 1 -> 255, v <= 0 -> 0, NaN anywhere in the pixel -> magenta (255, 0, 255). */
static void check_png(const char *name, const float *rgb, int w, int h, double exposure,
                      const unsigned char *want) {
    pn_image img;
    pn_error err = {0};
    assert_int_equal(pn_image_alloc(&img, w, h, false, &err), 0);
    memcpy(img.rgb, rgb, sizeof(float) * 3 * (size_t)(w * h));
    const char *p = spath(name);
    if (pn_png_write_preview(p, &img, exposure, &err)) fail_msg("%s", err.msg);
    pn_image_free(&img);
    int rw, rh;
    unsigned char *got;
    if (pn_png_read_rgb8(p, &rw, &rh, &got, &err)) fail_msg("%s", err.msg);
    assert_int_equal(rw, w);
    assert_int_equal(rh, h);
    for (int i = 0; i < 3 * w * h; ++i)
        if (got[i] != want[i])
            fail_msg("%s: byte %d (pixel %d, channel %d): got %d, expected %d", name, i, i / 3,
                     i % 3, got[i], want[i]);
    free(got);
    assert_int_equal(hidden_entries(), 0);
}

static void test_png_srgb_values(void **state) {
    (void)state;
    const float inf = INFINITY, nan = NAN;
    /* 2 x 3 image: distinct rows check that row 0 is the top row of the PNG. */
    const float rgb[] = {0.001f, 0.18f, 0.75f,  0.5f, 2.0f, -1.0f,
                         nan,    0.5f,  0.5f,   inf,  -inf, 0.01f,
                         0.0f,   1.0f,  0.0f,   0.5f, 0.5f, nan};
    const unsigned char want[] = {3,   118, 225, 188, 255, 0,
                                  255, 0,   255, 255, 0,   25,
                                  0,   255, 0,   255, 0,   255};
    check_png("srgb.png", rgb, 2, 3, 0.0, want);
}

static void test_png_exposure(void **state) {
    (void)state;
    /* +1 stop doubles, -2 stops quarters: both land on 0.5, 0.18, 0.75 -> 188, 118, 225. */
    const float up[] = {0.25f, 0.09f, 0.375f};
    const float down[] = {2.0f, 0.72f, 3.0f};
    const unsigned char want[] = {188, 118, 225};
    check_png("exp_up.png", up, 1, 1, 1.0, want);
    check_png("exp_down.png", down, 1, 1, -2.0, want);
}

/* The preview is tagged sRGB (an "sRGB" chunk), so viewers do not guess. */
static void test_png_has_srgb_chunk(void **state) {
    (void)state;
    pn_image img;
    pn_error err = {0};
    assert_int_equal(pn_image_alloc(&img, 2, 2, false, &err), 0);
    const char *p = spath("tag.png");
    assert_int_equal(pn_png_write_preview(p, &img, 0.0, &err), 0);
    pn_image_free(&img);
    unsigned char buf[4096];
    FILE *f = fopen(p, "rb");
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    int found = 0;
    for (size_t i = 0; i + 4 <= n; ++i) found |= memcmp(buf + i, "sRGB", 4) == 0;
    assert_true(found);
}

static void test_png_errors(void **state) {
    (void)state;
    pn_error err = {0};
    int w, h;
    unsigned char *rgb;
    const char *garbage = spath("garbage.png");
    write_bytes(garbage, "not a png", 9);
    assert_int_equal(pn_png_read_rgb8(garbage, &w, &h, &rgb, &err), -1);
    assert_null(rgb);
    char want[512];
    snprintf(want, sizeof want, "%s: cannot read PNG: ", garbage);
    assert_int_equal(strncmp(err.msg, want, strlen(want)), 0);

    pn_image img;
    pn_error_clear(&err);
    assert_int_equal(pn_image_alloc(&img, 1, 1, false, &err), 0);
    assert_int_equal(pn_png_write_preview(spath("x.png"), &img, NAN, &err), -1);
    assert_non_null(strstr(err.msg, "exposure must be finite"));
    assert_int_equal(access(spath("x.png"), F_OK), -1);
    pn_image_free(&img);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_image_alloc_limits),
        cmocka_unit_test(test_exr_roundtrip_sizes),
        cmocka_unit_test(test_exr_roundtrip_compressions),
        cmocka_unit_test(test_exr_channel_and_row_order),
        cmocka_unit_test(test_exr_compression_recorded),
        cmocka_unit_test(test_exr_attributes),
        cmocka_unit_test(test_exr_read_errors),
        cmocka_unit_test(test_exr_read_truncated),
        cmocka_unit_test(test_exr_read_memory),
        cmocka_unit_test(test_exr_read_missing_R),
        cmocka_unit_test(test_exr_read_foreign),
        cmocka_unit_test(test_exr_write_errors),
        cmocka_unit_test(test_exr_oiio_interop),
        cmocka_unit_test(test_png_srgb_values),
        cmocka_unit_test(test_png_exposure),
        cmocka_unit_test(test_png_has_srgb_chunk),
        cmocka_unit_test(test_png_errors),
    };
    return pn_skip_exit("test_image_io", cmocka_run_group_tests(tests, make_scratch, remove_scratch));
}
