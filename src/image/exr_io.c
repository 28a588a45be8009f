/* exr_io.c - EXR writer and reader on OpenEXRCore's chunk encode/decode pipelines. */
#define _POSIX_C_SOURCE 200809L

#include "penumbra/image/exr_io.h"

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include <openexr.h>

#include "penumbra/util/atomic_file.h"

/* ---- error capture ---------------------------------------------------------------------------
 * OpenEXRCore reports details through a callback (default: print to stderr) and returns only a
 * code. We keep the first message of the current operation, per thread (the callback runs on
 * the thread that failed), and put it into our one-line error instead of printing. */
static _Thread_local char exr_msg[512];

static void capture_exr_error(exr_const_context_t ctxt, exr_result_t code, const char *msg) {
    (void)ctxt;
    if (exr_msg[0]) return;
    snprintf(exr_msg, sizeof exr_msg, "%s", msg ? msg : exr_get_default_error_message(code));
}

static const char *exr_detail(exr_result_t rv) {
    return exr_msg[0] ? exr_msg : exr_get_default_error_message(rv);
}

/* ---- plane/channel mapping -------------------------------------------------------------------- */

/* The six channels we know, with the plane (0 = rgb, 1 = var) and component they map to. */
static const struct {
    const char *name;
    int plane, comp;
} known_channels[6] = {{"R", 0, 0},          {"G", 0, 1},          {"B", 0, 2},
                       {"variance.R", 1, 0}, {"variance.G", 1, 1}, {"variance.B", 1, 2}};

static int known_channel_index(const char *name) {
    for (int i = 0; i < 6; ++i)
        if (strcmp(name, known_channels[i].name) == 0) return i;
    return -1;
}

static float *plane_of(const pn_image *img, int plane) { return plane ? img->var : img->rgb; }

/* Where channel k of the row `row` (0 = top) starts; pixels are 3 floats apart. */
static uint8_t *channel_row(const pn_image *img, int k, int row) {
    float *p = plane_of(img, known_channels[k].plane);
    return (uint8_t *)(p + ((size_t)row * (size_t)img->width * 3u + (size_t)known_channels[k].comp));
}

static void set_user_layout(exr_coding_channel_info_t *c, const pn_image *img) {
    c->user_data_type = EXR_PIXEL_FLOAT;
    c->user_bytes_per_element = (int16_t)sizeof(float);
    c->user_pixel_stride = (int32_t)(3 * sizeof(float));
    c->user_line_stride = (int32_t)(3 * sizeof(float)) * img->width;
}

/* ---- writer --------------------------------------------------------------------------------- */

/* Writes go straight to the descriptor of the pn_atomic temp file, so OpenEXR never opens (or,
 * on error, deletes) a file by name: pn_atomic alone owns the temp file's life. */
static int64_t fd_write(exr_const_context_t ctxt, void *userdata, const void *buffer, uint64_t sz,
                        uint64_t offset, exr_stream_error_func_ptr_t error_cb) {
    int fd = *(const int *)userdata;
    const uint8_t *p = buffer;
    uint64_t left = sz;
    while (left > 0) {
        ssize_t w = pwrite(fd, p, (size_t)left, (off_t)offset);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            int e = w < 0 ? errno : EIO;
            if (error_cb) error_cb(ctxt, EXR_ERR_WRITE_IO, "write failed: %s", strerror(e));
            return -1;
        }
        p += w;
        offset += (uint64_t)w;
        left -= (uint64_t)w;
    }
    return (int64_t)sz;
}

static exr_compression_t to_exr_compression(pn_exr_compression c) {
    switch (c) {
    case PN_EXR_NONE: return EXR_COMPRESSION_NONE;
    case PN_EXR_RLE: return EXR_COMPRESSION_RLE;
    case PN_EXR_ZIPS: return EXR_COMPRESSION_ZIPS;
    case PN_EXR_ZIP: return EXR_COMPRESSION_ZIP;
    case PN_EXR_PIZ: return EXR_COMPRESSION_PIZ;
    }
    return EXR_COMPRESSION_LAST_TYPE;
}

/* Header: part, required attributes, channels, caller attributes. Returns the failing step's
 * description, or NULL. */
static const char *define_header(exr_context_t ctx, const pn_image *img, const pn_exr_attr *attrs,
                                 size_t nattrs, exr_compression_t comp, exr_result_t *rv,
                                 char *what, size_t what_size) {
    int part = 0;
    if ((*rv = exr_add_part(ctx, NULL, EXR_STORAGE_SCANLINE, &part))) return "add part";
    if ((*rv = exr_initialize_required_attr_simple(ctx, part, img->width, img->height, comp)))
        return "required attributes";
    int nch = img->var ? 6 : 3;
    for (int k = 0; k < nch; ++k) {
        /* pLinear only matters to lossy B44; RGB are conventionally "logarithmic" (0). */
        exr_perceptual_treatment_t percept =
            known_channels[k].plane ? EXR_PERCEPTUALLY_LINEAR : EXR_PERCEPTUALLY_LOGARITHMIC;
        if ((*rv = exr_add_channel(ctx, part, known_channels[k].name, EXR_PIXEL_FLOAT, percept, 1,
                                   1))) {
            snprintf(what, what_size, "channel %s", known_channels[k].name);
            return what;
        }
    }
    for (size_t i = 0; i < nattrs; ++i) {
        const char *name = attrs[i].name, *value = attrs[i].value;
        snprintf(what, what_size, "attribute %s", name ? name : "(null)");
        if (!name || !name[0] || !value) {
            *rv = EXR_ERR_INVALID_ARGUMENT;
            return what;
        }
        /* Names beyond 31 bytes need the "long names" file flag. */
        if (strlen(name) > 31 && (*rv = exr_set_longname_support(ctx, 1))) return what;
        if ((*rv = exr_attr_set_string(ctx, part, name, value))) return what;
    }
    if ((*rv = exr_write_header(ctx))) return "header";
    return NULL;
}

static const char *write_chunks(exr_context_t ctx, const pn_image *img, exr_result_t *rv) {
    int32_t lines = 1;
    if ((*rv = exr_get_scanlines_per_chunk(ctx, 0, &lines))) return "scanlines per chunk";
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    const char *fail = NULL;
    for (int y = 0; y < img->height && !fail; y += lines) {
        exr_chunk_info_t cinfo;
        if ((*rv = exr_write_scanline_chunk_info(ctx, 0, y, &cinfo))) {
            fail = "chunk info";
            break;
        }
        *rv = y == 0 ? exr_encoding_initialize(ctx, 0, &cinfo, &enc)
                     : exr_encoding_update(ctx, 0, &cinfo, &enc);
        if (*rv) {
            fail = "encoder set-up";
            break;
        }
        for (int c = 0; c < enc.channel_count; ++c) {
            int k = known_channel_index(enc.channels[c].channel_name);
            set_user_layout(&enc.channels[c], img);
            enc.channels[c].encode_from_ptr = channel_row(img, k, cinfo.start_y);
        }
        if (y == 0 && (*rv = exr_encoding_choose_default_routines(ctx, 0, &enc))) {
            fail = "encoder set-up";
            break;
        }
        if ((*rv = exr_encoding_run(ctx, 0, &enc))) fail = "encoding";
    }
    exr_encoding_destroy(ctx, &enc);
    return fail;
}

int pn_exr_write_to(pn_atomic *af, const pn_image *img, const pn_exr_attr *attrs, size_t nattrs,
                    pn_exr_compression compression, pn_error *err) {
    const char *path = af->final_path;
    exr_compression_t comp = to_exr_compression(compression);
    if (!img || !img->rgb || img->width <= 0 || img->height <= 0 ||
        comp == EXR_COMPRESSION_LAST_TYPE)
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: internal error: invalid image or options",
                            path);
    int fd = fileno(af->fp);
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = capture_exr_error;
    init.user_data = &fd;
    init.write_fn = fd_write;
    exr_msg[0] = '\0';
    exr_context_t ctx = NULL;
    char what[128];
    const char *fail = NULL;
    exr_result_t rv = exr_start_write(&ctx, af->tmp_path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv) fail = "start";
    if (!fail) fail = define_header(ctx, img, attrs, nattrs, comp, &rv, what, sizeof what);
    if (!fail) fail = write_chunks(ctx, img, &rv);
    /* exr_finish writes the chunk offset table: its failure is a failed write too. */
    exr_result_t frv = ctx ? exr_finish(&ctx) : EXR_ERR_SUCCESS;
    if (!fail && frv) {
        rv = frv;
        fail = "offset table";
    }
    if (fail)
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot write EXR: %s: %s", path, fail,
                            exr_detail(rv));
    return 0;
}

int pn_exr_write_compressed(const char *path, const pn_image *img, const pn_exr_attr *attrs,
                            size_t nattrs, pn_exr_compression compression, pn_error *err) {
    pn_atomic af;
    if (pn_atomic_begin(&af, path, err)) return -1;
    if (pn_exr_write_to(&af, img, attrs, nattrs, compression, err)) {
        pn_atomic_abort(&af);
        return -1;
    }
    return pn_atomic_commit(&af, err);
}

int pn_exr_write(const char *path, const pn_image *img, const pn_exr_attr *attrs, size_t nattrs,
                 pn_error *err) {
    return pn_exr_write_compressed(path, img, attrs, nattrs, PN_EXR_DEFAULT_COMPRESSION, err);
}

/* ---- reader --------------------------------------------------------------------------------- */

/* An in-memory file (pn_exr_read_memory): pread semantics over a buffer. */
typedef struct {
    const uint8_t *data;
    size_t size;
} mem_file;

static int64_t mem_read(exr_const_context_t ctxt, void *userdata, void *buffer, uint64_t sz,
                        uint64_t offset, exr_stream_error_func_ptr_t error_cb) {
    (void)ctxt, (void)error_cb;
    const mem_file *m = userdata;
    if (offset >= m->size) return 0;
    uint64_t n = m->size - offset < sz ? m->size - offset : sz;
    memcpy(buffer, m->data + offset, (size_t)n);
    return (int64_t)n;
}

static int64_t mem_size(exr_const_context_t ctxt, void *userdata) {
    (void)ctxt;
    return (int64_t)((const mem_file *)userdata)->size;
}

/* Opens path (or, when mem is set, the buffer it describes, named path in messages) for
 * reading, with errors turned into our one-line form. */
static int open_read(const char *path, mem_file *mem, exr_context_t *ctx, pn_error *err) {
    *ctx = NULL;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    if (mem) {
        init.user_data = mem;
        init.read_fn = mem_read;
        init.size_fn = mem_size;
    } else {
        /* The library's "cannot open" message is generic: ask the OS for the real reason. */
        FILE *probe = fopen(path, "rb");
        if (!probe)
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot read: %s", path,
                                strerror(errno));
        fclose(probe);
    }
    init.error_handler_fn = capture_exr_error;
    init.max_image_width = PN_IMAGE_MAX_DIM;
    init.max_image_height = PN_IMAGE_MAX_DIM;
    /* A validator must not "reconstruct" a damaged file into a plausible image. */
    init.flags = EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
    exr_msg[0] = '\0';
    exr_result_t rv = exr_start_read(ctx, path, &init);
    if (rv == EXR_ERR_SUCCESS) return 0;
    if (*ctx) exr_finish(ctx);
    if (rv == EXR_ERR_FILE_BAD_HEADER && strstr(exr_detail(rv), "magic"))
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: not an OpenEXR file", path);
    return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: not a valid OpenEXR file: %s", path,
                        exr_detail(rv));
}

/* Finds our channels in the first part; fills chan[k] (or NULL) for the six known names. */
static int find_channels(const char *path, exr_context_t ctx,
                         const exr_attr_chlist_entry_t *chan[6], pn_error *err) {
    const exr_attr_chlist_t *list = NULL;
    exr_result_t rv = exr_get_channels(ctx, 0, &list);
    if (rv || !list)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: no channel list: %s", path,
                            exr_detail(rv));
    for (int k = 0; k < 6; ++k) chan[k] = NULL;
    for (int i = 0; i < list->num_channels; ++i) {
        const exr_attr_chlist_entry_t *e = &list->entries[i];
        int k = known_channel_index(e->name.str);
        if (k < 0) continue;
        if (e->pixel_type != EXR_PIXEL_HALF && e->pixel_type != EXR_PIXEL_FLOAT)
            return pn_error_set(err, PN_EXIT_BAD_INPUT,
                                "%s: channel %s: unsupported pixel type (need half or float)",
                                path, e->name.str);
        if (e->x_sampling != 1 || e->y_sampling != 1)
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: channel %s: subsampled channels "
                                "are not supported", path, e->name.str);
        chan[k] = e;
    }
    for (int k = 0; k < 3; ++k) {
        if (chan[k]) continue;
        char names[256] = "";
        for (int i = 0; i < list->num_channels; ++i) {
            size_t n = strlen(names);
            snprintf(names + n, sizeof names - n, "%s%s", i ? ", " : "", list->entries[i].name.str);
        }
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: no channel %s (channels: %s)", path,
                            known_channels[k].name, list->num_channels ? names : "none");
    }
    int nvar = !!chan[3] + !!chan[4] + !!chan[5];
    if (nvar != 0 && nvar != 3)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: incomplete variance layer (need "
                            "variance.R, variance.G and variance.B)", path);
    return 0;
}

static const char *read_chunks(exr_context_t ctx, const pn_image *img, int y0, exr_result_t *rv) {
    int32_t lines = 1;
    if ((*rv = exr_get_scanlines_per_chunk(ctx, 0, &lines))) return "scanlines per chunk";
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    const char *fail = NULL;
    bool first = true;
    for (int y = y0; y < y0 + img->height; y += lines) {
        exr_chunk_info_t cinfo;
        if ((*rv = exr_read_scanline_chunk_info(ctx, 0, y, &cinfo))) {
            fail = "chunk table";
            break;
        }
        *rv = first ? exr_decoding_initialize(ctx, 0, &cinfo, &dec)
                    : exr_decoding_update(ctx, 0, &cinfo, &dec);
        if (*rv) {
            fail = "decoder set-up";
            break;
        }
        for (int c = 0; c < dec.channel_count; ++c) {
            int k = known_channel_index(dec.channels[c].channel_name);
            /* Unknown channels, and the variance layer when we do not keep it, are skipped. */
            if (k < 0 || !plane_of(img, known_channels[k].plane)) {
                dec.channels[c].decode_to_ptr = NULL;
                continue;
            }
            set_user_layout(&dec.channels[c], img);
            dec.channels[c].decode_to_ptr = channel_row(img, k, cinfo.start_y - y0);
        }
        if (first && (*rv = exr_decoding_choose_default_routines(ctx, 0, &dec))) {
            fail = "decoder set-up";
            break;
        }
        first = false;
        if ((*rv = exr_decoding_run(ctx, 0, &dec))) {
            fail = "pixel data";
            break;
        }
    }
    exr_decoding_destroy(ctx, &dec);
    return fail;
}

static int read_image(const char *path, mem_file *mem, pn_image *img, pn_error *err) {
    memset(img, 0, sizeof *img);
    exr_context_t ctx;
    if (open_read(path, mem, &ctx, err)) return -1;
    int status = -1;
    exr_storage_t storage;
    exr_attr_box2i_t dw;
    exr_result_t rv;
    const exr_attr_chlist_entry_t *chan[6];
    if ((rv = exr_get_storage(ctx, 0, &storage)) || storage != EXR_STORAGE_SCANLINE) {
        pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: only scanline EXR images are supported "
                     "(first part is tiled or deep)", path);
        goto done;
    }
    if ((rv = exr_get_data_window(ctx, 0, &dw))) {
        pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: no data window: %s", path, exr_detail(rv));
        goto done;
    }
    if (find_channels(path, ctx, chan, err)) goto done;
    int64_t w = (int64_t)dw.max.x - dw.min.x + 1, h = (int64_t)dw.max.y - dw.min.y + 1;
    if (w <= 0 || h <= 0 || w > PN_IMAGE_MAX_DIM || h > PN_IMAGE_MAX_DIM) {
        pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: data window %lldx%lld: unsupported size "
                     "(1 to %d per side)", path, (long long)w, (long long)h, PN_IMAGE_MAX_DIM);
        goto done;
    }
    pn_error aerr = {0};
    if (pn_image_alloc(img, (int)w, (int)h, chan[3] != NULL, &aerr)) {
        pn_error_set(err, aerr.status, "%s: %s", path, aerr.msg);
        goto done;
    }
    const char *fail = read_chunks(ctx, img, dw.min.y, &rv);
    if (fail) {
        pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: corrupt or truncated EXR: %s: %s", path, fail,
                     exr_detail(rv));
        goto done;
    }
    status = 0;
done:
    exr_finish(&ctx);
    if (status) pn_image_free(img);
    return status;
}

int pn_exr_read(const char *path, pn_image *img, pn_error *err) {
    return read_image(path, NULL, img, err);
}

int pn_exr_read_memory(const void *data, size_t size, const char *name, pn_image *img,
                       pn_error *err) {
    mem_file mem = {data, size};
    return read_image(name, &mem, img, err);
}

int pn_exr_read_attr(const char *path, const char *name, char *buf, size_t size, pn_error *err) {
    if (size) buf[0] = '\0';
    exr_context_t ctx;
    if (open_read(path, NULL, &ctx, err)) return -1;
    int32_t len = 0;
    const char *s = NULL;
    int status;
    exr_result_t rv = exr_attr_get_string(ctx, 0, name, &len, &s);
    if (rv == EXR_ERR_NO_ATTR_BY_NAME) {
        status = 1;
    } else if (rv == EXR_ERR_ATTR_TYPE_MISMATCH) {
        status = pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: attribute %s: not a string", path, name);
    } else if (rv || !s || len < 0) {
        status = pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: attribute %s: %s", path, name,
                              exr_detail(rv));
    } else if ((size_t)len >= size) {
        status = pn_error_set(err, PN_EXIT_RUNTIME, "%s: attribute %s: value of %d bytes does "
                              "not fit in %zu", path, name, (int)len, size);
    } else {
        memcpy(buf, s, (size_t)len);
        buf[len] = '\0';
        status = 0;
    }
    exr_finish(&ctx);
    return status;
}
