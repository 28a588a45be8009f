// image_io.cpp - OpenImageIO reading and the hard input checks (see image_io.h).
#include "image_io.h"
#include "cmp_gates.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <openexr.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <utility>

using namespace OIIO;

namespace pn {
namespace {

// Refuses images whose float copy would not fit comfortably in memory (16 Gi values would
// be 64 GiB).
constexpr long long kMaxValues = 1LL << 31;
constexpr int kMaxSide = 16384;             // PN_MAX_FILM_DIM
// The fuzz targets build this file with a lower pixel limit (PN_MAX_READ_PIXELS,
// tests/cmake/fuzz.cmake): a few hundred bytes of TIFF can declare, and decode to, tens of
// Mpixel (strips sharing one deflated strip), ~0.5 s a Mpixel under ASan, and the fuzzer
// then spends its time there (measured: ~100 inputs/s).
#ifndef PN_MAX_READ_PIXELS
#define PN_MAX_READ_PIXELS (1LL << 26) // PN_MAX_FILM_PIXELS
#endif
constexpr long long kMaxPixels = PN_MAX_READ_PIXELS;

// Messages embed names read from the file (channel names, attribute values), which may hold
// line breaks: a PNG signature in a channel name split a message in two (fuzz_oiio,
// tests/fuzz/regressions/oiio/channel_name_newline.exr). The one-line contract is kept here.
[[noreturn]] void fail(std::string msg)
{
    for (char &c : msg)
        if (c == '\n' || c == '\r') c = ' ';
    throw InputError{msg};
}

std::string one_line(std::string s)
{
    for (char &c : s)
        if (c == '\n' || c == '\r') c = ' ';
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s.empty() ? std::string("unknown error") : s;
}

std::string join(const std::vector<std::string> &v)
{
    std::string s;
    for (const auto &n : v) s += (s.empty() ? "" : ",") + n;
    return s;
}

const std::string kVarPrefix = "variance.";

// The first bytes of a file, for the header pre-checks below: one read(2) with no stream
// buffer (two std::ifstream opens, 8 KiB buffers each, were 5 % of fuzz_oiio's time).
constexpr size_t kHeadBytes = 64;
size_t read_head(const std::string &path, unsigned char (&head)[kHeadBytes])
{
    int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return 0; // unreadable: OpenImageIO's open says why
    size_t n = 0;
    while (n < kHeadBytes) {
        ssize_t r = ::read(fd, head + n, kHeadBytes - n);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) break;
        n += (size_t)r;
    }
    ::close(fd);
    return n;
}

// ---- EXR header pre-check ----------------------------------------------------------------
// OpenEXR's C++ reader (under OpenImageIO) trusts the sizes in a header: a 440-byte file that
// declares a 1.6 GB string attribute made it allocate 1.7 GB and spend 13-50 s before failing
// (tests/fuzz/regressions/oiio/). OpenEXRCore checks every declared size against the file and
// the limits below, so a file with the EXR magic is first parsed by it, header only, and
// refused at once when it is malformed.
constexpr int kMaxExrSide = 1 << 16; // per side; the value count is limited by kMaxValues
thread_local std::string exr_message;

void capture_exr_error(exr_const_context_t, exr_result_t code, const char *msg)
{
    if (exr_message.empty()) exr_message = msg ? msg : exr_get_default_error_message(code);
}

// head, n: the file's first bytes (read_head).
void precheck_exr_header(const std::string &path, const unsigned char *magic, size_t n)
{
    if (n < 4) return; // too short: OIIO says why
    if (!(magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01)) return;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = capture_exr_error;
    init.max_image_width = kMaxExrSide;
    init.max_image_height = kMaxExrSide;
    init.max_tile_width = kMaxExrSide;
    init.max_tile_height = kMaxExrSide;
    exr_context_t ctx = nullptr;
    exr_message.clear();
    exr_result_t rv = exr_start_read(&ctx, path.c_str(), &init);
    // exr_start_read skips a malformed attribute with a message but still succeeds: that
    // attribute is exactly what the C++ reader would trust, so any message is a refusal.
    if (rv == EXR_ERR_SUCCESS && exr_message.empty()) {
        // The chunk offset table of every part (read and range-checked on first use).
        int nparts = 0;
        rv = exr_get_count(ctx, &nparts);
        for (int p = 0; rv == EXR_ERR_SUCCESS && p < nparts; p++) {
            exr_storage_t storage;
            exr_attr_box2i_t dw;
            exr_chunk_info_t ci;
            if ((rv = exr_get_storage(ctx, p, &storage)) || (rv = exr_get_data_window(ctx, p, &dw))) break;
            if (storage == EXR_STORAGE_SCANLINE)
                rv = exr_read_scanline_chunk_info(ctx, p, dw.min.y, &ci);
            else if (storage == EXR_STORAGE_TILED)
                rv = exr_read_tile_chunk_info(ctx, p, 0, 0, 0, 0, &ci);
            // deep parts: refused later with their own message
        }
    }
    if (ctx) exr_finish(&ctx);
    if (rv != EXR_ERR_SUCCESS || !exr_message.empty())
        fail(path + ": cannot read: not a valid OpenEXR file: " +
             one_line(exr_message.empty() ? exr_get_default_error_message(rv) : exr_message));
}

// The renderer's film limits (scene.h): no render is larger.
void check_film_limits(const std::string &path, long long width, long long height)
{
    if (width > kMaxSide || height > kMaxSide || width * height > kMaxPixels)
        fail(path + ": image too large (" + std::to_string(width) + "x" + std::to_string(height) +
             "; at most " + std::to_string(kMaxSide) + " per side and " +
             std::to_string(kMaxPixels) + " pixels)");
}

// ---- WebP header pre-check --------------------------------------------------------------
// OpenImageIO's WebP reader allocates and decodes the whole canvas inside open(): a 30-byte
// lossless header declaring 7681 x 14801 cost 455 MB and 0.4 s (fuzz_oiio) before our size
// check refused it. The canvas size is read here the way libwebp's WebPGetInfo reads it (a
// RIFF container with a VP8X, VP8L or "VP8 " chunk, or a bare VP8L or VP8 key-frame
// bitstream), and a canvas beyond the film limits is refused with the same message first.
// Anything else, and every canvas within the limits, is left to OpenImageIO.
unsigned le(const unsigned char *p, int n)
{
    unsigned v = 0;
    for (int i = n - 1; i >= 0; i--) v = v << 8 | p[i];
    return v;
}

// n: the bytes at p; chunk: the bitstream's size (its RIFF chunk size, or the file's).
bool webp_bitstream_size(const unsigned char *p, size_t n, size_t chunk, long long *w, long long *h)
{
    if (n >= 5 && p[0] == 0x2f && (p[4] >> 5) == 0) { // VP8L: 14-bit width-1, height-1
        unsigned bits = le(p + 1, 4);
        *w = (bits & 0x3fff) + 1;
        *h = ((bits >> 14) & 0x3fff) + 1;
        return true;
    }
    if (n >= 10 && p[3] == 0x9d && p[4] == 0x01 && p[5] == 0x2a) { // VP8: libwebp's VP8GetInfo
        unsigned bits = le(p, 3);
        bool key_frame = !(bits & 1), profile_ok = ((bits >> 1) & 7) <= 3, shown = (bits >> 4) & 1;
        *w = le(p + 6, 2) & 0x3fff;
        *h = le(p + 8, 2) & 0x3fff;
        return key_frame && profile_ok && shown && (bits >> 5) < chunk && *w > 0 && *h > 0;
    }
    return false;
}

// The fuzz targets build this file with a lower limit (PN_WEBP_MAX_PIXELS, tests/cmake/fuzz.cmake),
// as libwebp's own fuzzers skip canvases beyond a pixel limit (kFuzzPxLimit): a 20-byte VP8L
// declaring 1-4 Mpixel decodes in full in 0.2-0.7 s under ASan, and the fuzzer kept mutating
// a dozen such inputs, which cut fuzz_oiio from ~2500 to ~200 executions a second.
#ifndef PN_WEBP_MAX_PIXELS
#define PN_WEBP_MAX_PIXELS (1LL << 22)
#endif
constexpr long long kMaxWebpPixels = PN_WEBP_MAX_PIXELS;

void precheck_webp_header(const std::string &path, const unsigned char *b, size_t n)
{
    long long w = 0, h = 0;
    bool known = false;
    if (n >= 20 && !std::memcmp(b, "RIFF", 4) && !std::memcmp(b + 8, "WEBP", 4)) {
        if (!std::memcmp(b + 12, "VP8X", 4) && n >= 30) {
            w = (long long)le(b + 24, 3) + 1;
            h = (long long)le(b + 27, 3) + 1;
            known = true;
        } else if (!std::memcmp(b + 12, "VP8L", 4) || !std::memcmp(b + 12, "VP8 ", 4)) {
            known = webp_bitstream_size(b + 20, n - 20, le(b + 16, 4), &w, &h);
        }
    } else {
        known = webp_bitstream_size(b, n, n, &w, &h);
    }
    if (!known) return;
    check_film_limits(path, w, h);
    // Within the film limits, OpenImageIO still decodes the whole canvas as 8-bit RGBA and
    // premultiplies it before our banded read can fail on missing data: a 34-byte VP8L header
    // declaring 4610 x 14337 cost 3 CPU-s and 386 MB in the Release build, over 12 s under
    // ASan (fuzz_oiio; tests/fuzz/regressions/oiio/webp_4610x14337_slow.webp). A 217-byte
    // VP8L declaring 13826 x 1025 (14 Mpixel, inside the first limit of 16 Mpixel) decodes in
    // full: 3.1 s and 500 MB in the Release build, over 10 s under ASan
    // (webp_13826x1025_slow.webp). So a WebP (an 8-bit format, never a render's output) is
    // refused beyond 4 Mpixel (2048 x 2048; 16 MiB of canvas).
    if (w * h > kMaxWebpPixels)
        fail(path + ": WebP canvas too large (" + std::to_string(w) + "x" + std::to_string(h) +
             "; OpenImageIO decodes a WebP whole before any check: at most " +
             std::to_string(kMaxWebpPixels) + " pixels)");
}

// ---- Which reader ------------------------------------------------------------------------
// Only the reader the file's extension names, when OpenImageIO knows that extension. By default
// OpenImageIO offers a file its extension's reader refuses to every other plugin in turn: a
// file named .exr holding PNG bytes was then compared as a PNG (a guess the user never asked
// for), and an unreadable one cost ~10 ms under ASan in LibRaw's and OpenJPEG's set-up alone
// (fuzz_oiio: half its time). A file whose extension OpenImageIO does not know (none, .img,
// .json...) is still identified by its content, as before.
//
// Every reader is opened with "oiio:RawColor" = 1: a TIFF in a non-RGB colour model (CMYK,
// "separated") is read as stored instead of converted to RGB. OpenImageIO's conversion path has
// an open heap overflow (upstream issue 5315: TIFFInput::bit_convert, tiled CMYK below 8 bits),
// and fuzz_oiio met separated TIFFs of 5-273 channels; it is the suspect (unproven) for the
// heap corruption that stopped fuzz_oiio runs (docs/hardening.md). Such a file then has no
// R, G, B channels and color_names refuses it, one line, exit 2; RGB files read the same.
const ImageSpec &raw_color_config()
{
    static const ImageSpec config = [] {
        ImageSpec c;
        c.attribute("oiio:RawColor", 1);
        return c;
    }();
    return config;
}

std::unique_ptr<ImageInput> open_input(const std::string &path)
{
    std::string ext = std::filesystem::path(path).extension().string();
    if (!ext.empty()) ext.erase(0, 1);
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return (char)std::tolower(c); });
    static const std::map<std::string, std::string> by_ext = [] {
        std::map<std::string, std::string> m; // extension -> format name
        for (const auto &f : OIIO::get_extension_map())
            for (const auto &e : f.second) m.emplace(e, f.first);
        return m;
    }();
    auto it = ext.empty() ? by_ext.end() : by_ext.find(ext);
    if (it == by_ext.end()) {
        auto in = ImageInput::open(path, &raw_color_config());
        if (!in) fail(path + ": cannot read: " + one_line(OIIO::geterror()));
        return in;
    }
    // A format name, not a file name: create() returns that reader unopened, tries no other.
    auto in = ImageInput::create(it->second);
    if (!in) fail(path + ": cannot read: " + one_line(OIIO::geterror()));
    ImageSpec spec;
    if (!in->open(path, spec, raw_color_config())) {
        std::string why = one_line(in->geterror());
        if (why == "unknown error") why = "not a valid " + it->second + " file"; // pnm says nothing
        fail(path + ": cannot read: " + why + " (read as " + it->second + ", the format its extension ." +
             ext + " names; no other reader is tried)");
    }
    return in;
}

// ---- PNG chunk pre-check ----------------------------------------------------------------
// OpenImageIO 2.4's PNG reader leaks its error string whenever libpng asks it for bytes past
// the end of the file (PngReadCallback builds the message, then libpng's longjmp skips its
// destructor: fuzz_oiio, tests/fuzz/regressions/oiio/png_truncated_leak.png). So a file with
// the PNG signature is walked chunk by chunk first (length, type, data, CRC; seeks only, no
// data read) and refused when a chunk runs past the end or the file ends before IEND: then
// libpng never reads past the end. Chunk contents are left to libpng.
void precheck_png_chunks(const std::string &path, const unsigned char *head, size_t n)
{
    static const unsigned char kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (n < 8 || std::memcmp(head, kSig, 8) != 0) return;
    int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return; // OpenImageIO's open says why
    struct stat st;
    const long long size = ::fstat(fd, &st) == 0 ? (long long)st.st_size : -1;
    long long off = 8;
    std::string bad;
    for (;;) {
        unsigned char c[8];
        if (off + 8 > size || ::pread(fd, c, 8, off) != 8) {
            bad = "the file ends before its IEND chunk";
            break;
        }
        const long long len = (long long)c[0] << 24 | c[1] << 16 | c[2] << 8 | c[3];
        if (off + 12 + len > size) {
            bad = "chunk '" + one_line(std::string(reinterpret_cast<char *>(c + 4), 4)) + "' at byte " +
                  std::to_string(off) + " declares " + std::to_string(len) + " bytes, past the end (" +
                  std::to_string(size) + " bytes)";
            break;
        }
        if (!std::memcmp(c + 4, "IEND", 4)) break;
        off += 12 + len;
    }
    ::close(fd);
    if (!bad.empty()) fail(path + ": cannot read: truncated PNG file: " + bad);
}

bool is_variance(const std::string &name) { return name.rfind(kVarPrefix, 0) == 0; }

// Uncompressed pixels are stored whole, so they cannot need more bytes than the file has. A
// 328-byte TIFF declaring 190 x 770 x 244 uncompressed channels was read "successfully" by
// OpenImageIO (2 CPU-s, 400 MB in the Release build, a timeout under ASan; fuzz_oiio,
// tests/fuzz/regressions/oiio/tiff_244ch_truncated.tif): such a file is truncated, refused
// before reading. Sizes at the stored bit depth (a 1-bit TIFF mask is 1/8 of its uint8 size).
void check_stored_size(const std::string &path, const ImageSpec &spec)
{
    if (spec.get_string_attribute("compression") != "none") return;
    if (spec.get_int_attribute("tiff:PhotometricInterpretation", -1) == 6) return; // YCbCr: subsampled
    std::error_code ec;
    const auto have = std::filesystem::file_size(path, ec);
    if (ec) return;
    const int bits = spec.get_int_attribute("oiio:BitsPerSample", 0);
    const long long npix = (long long)spec.width * spec.height;
    const long long need = bits > 0 ? (npix * spec.nchannels * bits + 7) / 8 : npix * (long long)spec.pixel_bytes(true);
    if (need > (long long)have)
        fail(path + ": cannot read: truncated file: " + std::to_string(spec.width) + "x" +
             std::to_string(spec.height) + "x" + std::to_string(spec.nchannels) + " uncompressed pixels need " +
             std::to_string(need) + " bytes, the file has " + std::to_string(have));
}

// The pixels of one part, grown band by band as they are read (memory follows the data actually
// read, never the declared size alone): new elements are not zeroed (the conversion writes each
// right after; a std::vector's resize value-initialised them, 15 % of reading a large image)
// and growth moves the contents with one memcpy, the capacity doubling up to the declared size.
class FloatBuf {
public:
    void resize(size_t n, size_t limit)
    {
        if (n > cap_) {
            size_t cap = std::max(n, std::min(2 * cap_, limit));
            std::unique_ptr<float[]> q(new float[cap]);
            if (n_) std::memcpy(q.get(), p_.get(), n_ * sizeof(float));
            p_ = std::move(q);
            cap_ = cap;
        }
        n_ = n;
    }
    float *data() { return p_.get(); }
    const float *data() const { return p_.get(); }
    float operator[](size_t i) const { return p_[i]; }

private:
    std::unique_ptr<float[]> p_;
    size_t n_ = 0, cap_ = 0;
};

// Every channel of every subimage (EXR parts) that has the size of the first, as float: the
// parts read (subimages of the image's size), each interleaved as stored; channel i of the
// image is channel offset[i] of part part[i]. Channels are gathered from here once, into the
// planes compare uses (no per-channel copy in between).
struct Raw {
    int width = 0, height = 0;
    std::vector<std::string> names;
    std::vector<FloatBuf> parts;
    std::vector<int> stride;     // channels of each part
    std::vector<int> part, offset; // per channel
    std::string format;
    float at(int channel, size_t pixel) const
    {
        return parts[part[channel]][pixel * stride[part[channel]] + offset[channel]];
    }
};

// Reads all channels of subimage s as float: band by band (whole scanlines; whole tile rows
// for a tiled file), in the file's own channel formats, converted here. The values are those
// read_image gives (the same conversions), but without its scratch buffer: asked for floats,
// OpenImageIO reads ~64 MB of native scanlines at a time into a buffer of that size, even for a
// 3x2 image; and read_image sizes the output for the declared image before reading a byte, so
// a few hundred bytes declaring 8000 x 8000 cost hundreds of MB before failing. Here memory
// grows with the data actually read: a file with a missing band fails at that band.
bool read_pixels(ImageInput &in, int s, const ImageSpec &spec, FloatBuf &px)
{
    const int nch = spec.nchannels;
    const size_t row = (size_t)spec.width * (size_t)nch;      // floats per scanline
    const size_t native_row = spec.scanline_bytes(true);      // bytes per scanline, as stored
    const int unit = spec.tile_width > 0 && spec.tile_height > 0 ? spec.tile_height : 1;
    // About 256 KiB of native data per band (at least one unit), so the band buffer is reused.
    const size_t kBandBytes = (size_t)1 << 18;
    const long long band = (long long)unit * (long long)std::max<size_t>(1, kBandBytes / (native_row * (size_t)unit + 1));
    std::vector<unsigned char> raw;
    std::vector<size_t> offset(nch + 1, 0); // byte offset of each channel in a native pixel
    for (int c = 0; c < nch; c++) offset[c + 1] = offset[c] + spec.channel_bytes(c, true);
    for (long long y = 0; y < spec.height; y += band) {
        const int y0 = (int)y, y1 = (int)std::min<long long>(spec.height, y + band);
        raw.resize((size_t)(y1 - y0) * native_row);
        bool ok = spec.tile_width > 0
                      ? in.read_tiles(s, 0, spec.x, spec.x + spec.width, spec.y + y0, spec.y + y1, spec.z,
                                      spec.z + 1, 0, nch, TypeDesc::UNKNOWN, raw.data())
                      : in.read_scanlines(s, 0, spec.y + y0, spec.y + y1, spec.z, 0, nch, TypeDesc::UNKNOWN,
                                          raw.data());
        if (!ok) return false;
        px.resize((size_t)y1 * row, (size_t)spec.height * row);
        float *dst = px.data() + (size_t)y0 * row;
        const size_t nval = (size_t)(y1 - y0) * row;
        if (spec.channelformats.empty()) {
            const size_t kStep = (size_t)1 << 24, esize = spec.format.size(); // n is an int
            for (size_t k = 0; ok && k < nval; k += kStep)
                ok = convert_pixel_values(spec.format, &raw[k * esize], TypeDesc::FLOAT, dst + k,
                                          (int)std::min(kStep, nval - k));
        } else { // per-channel formats (EXR with half and float channels): channel by channel
            const size_t npix = nval / (size_t)nch, pixel = offset[nch];
            for (int c = 0; ok && c < nch; c++)
                for (size_t i = 0; ok && i < npix; i++)
                    ok = convert_pixel_values(spec.channelformat(c), &raw[i * pixel + offset[c]],
                                              TypeDesc::FLOAT, &dst[i * nch + c], 1);
        }
        if (!ok) return false;
    }
    return true;
}

int find(const Raw &raw, const std::string &name);
std::vector<std::string> color_names(const Raw &raw, const std::string &path);

// Every part's header is checked, and the parts that are layers of the image (the first part's
// size) are chosen, before any pixel is read. colour_rule (read_image): color_names' refusals
// (no R, G, B; more than 4 colour channels) come then too, from the chosen parts' channel
// names, instead of after reading every pixel: a 179-byte TIFF declaring 512 x 770 x 244
// channels cost 3 CPU-s (tests/fuzz/regressions/oiio/tiff_244ch_codec1025.tif), and a
// 179-byte one-channel TIFF declaring 11522 x 893 cost 1.8 s and 191 MB in the Release build,
// 5.5 s under ASan, only to be refused for having no R, G, B (tiff_grey_11522x893_slow.tif;
// both found by fuzz_oiio).
Raw read_raw(const std::string &path, bool colour_rule = false)
{
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) fail(path + ": no such file");
    if (std::filesystem::is_directory(path, ec)) fail(path + ": is a directory, not an image");
    unsigned char head[kHeadBytes] = {0};
    size_t nhead = read_head(path, head);
    precheck_exr_header(path, head, nhead);
    precheck_webp_header(path, head, nhead);
    precheck_png_chunks(path, head, nhead);
    auto in = open_input(path);
    Raw raw;
    raw.format = in->format_name();
    std::vector<int> layers; // the subimages read, in file order
    for (int s = 0; in->seek_subimage(s, 0); s++) {
        const ImageSpec spec = in->spec();
        if (spec.deep) fail(path + ": deep images are not supported");
        if (spec.depth > 1) fail(path + ": volume images are not supported");
        // penumbra render --partial-on-interrupt: the pixels of unrendered tiles are 0 with
        // variance +inf. Such a file must never pass as a render (docs/hardening.md).
        std::string partial = spec.get_string_attribute("penumbra:partial");
        if (!partial.empty())
            fail(path + ": a partial render (penumbra:partial = \"" + one_line(partial) +
                 "\", written after an interrupt): refusing to compare it");
        if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
            fail(path + ": empty image");
        // The renderer's film limits (scene.h): no render is larger, and a 43-byte WebP file
        // declaring 7681 x 14457 x 4 made us allocate 1.7 GB (fuzz_oiio; regressions/oiio/).
        // Checked before the value count is formed: a PFM declaring 2147483647 x 2147483647
        // x 3 overflowed it (UBSan; regressions/oiio/pfm_2147483647_overflow.pfm).
        check_film_limits(path, spec.width, spec.height);
        long long nval = (long long)spec.width * spec.height * spec.nchannels;
        if (nval > kMaxValues)
            fail(path + ": image too large (" + std::to_string(spec.width) + "x" +
                 std::to_string(spec.height) + "x" + std::to_string(spec.nchannels) + ")");
        check_stored_size(path, spec);
        // OpenImageIO 2.4's TIFF reader frees a pointer it does not own (an address inside or
        // past the caller's pixel buffer) when it reads a MinIsWhite TIFF of 3 channels: ASan's
        // "attempting free on address which was not malloc()-ed", silent heap corruption in a
        // Release build (found by fuzz_oiio; tests/fuzz/regressions/oiio/tiff_miniswhite_3x512.tif,
        // likely the writer behind an earlier allocator check, docs/hardening.md). MinIsWhite is a
        // grey-scale convention no render uses, so such a file is refused before its pixels.
        if (raw.format == "tiff" && spec.get_int_attribute("tiff:PhotometricInterpretation", -1) == 0)
            fail(path + ": a MinIsWhite TIFF (PhotometricInterpretation 0) is not read: OpenImageIO 2.4 frees "
                        "memory it does not own on such files");
        if (s == 0) {
            raw.width = spec.width;
            raw.height = spec.height;
        } else if (spec.width != raw.width || spec.height != raw.height) {
            continue; // a part of another size is not a layer of this image
        }
        for (int c = 0; c < spec.nchannels; c++) {
            raw.names.push_back(spec.channelnames[c]);
            raw.part.push_back((int)layers.size());
            raw.offset.push_back(c);
        }
        raw.stride.push_back(spec.nchannels);
        layers.push_back(s);
    }
    if (colour_rule) color_names(raw, path); // throws: no R, G, B, or more than 4
    for (int s : layers) {
        if (!in->seek_subimage(s, 0)) fail(path + ": cannot read pixels: " + one_line(in->geterror()));
        const ImageSpec spec = in->spec();
        FloatBuf px;
        if (!read_pixels(*in, s, spec, px))
            fail(path + ": cannot read pixels: " + one_line(in->geterror()));
        raw.parts.push_back(std::move(px));
    }
    return raw;
}

int find(const Raw &raw, const std::string &name)
{
    for (size_t i = 0; i < raw.names.size(); i++)
        if (raw.names[i] == name) return (int)i;
    return -1;
}

// The fuzz build instruments every comparison for coverage; this copy loop's only comparison
// is its counter, whose callback cost 27 % of reading a large image under fuzz_oiio.
#if defined(__clang__)
#define PN_NO_COVERAGE __attribute__((no_sanitize("coverage")))
#else
#define PN_NO_COVERAGE
#endif

// Interleaves the named channels of raw (all must exist) into a Plane.
PN_NO_COVERAGE Plane gather(const Raw &raw, const std::vector<int> &idx, const std::vector<std::string> &names)
{
    Plane p;
    p.width = raw.width;
    p.height = raw.height;
    p.nchan = (int)idx.size();
    p.names = names;
    const size_t npix = (size_t)p.width * (size_t)p.height;
    p.px.resize(npix * (size_t)p.nchan);
    for (int c = 0; c < p.nchan; c++) {
        const int part = raw.part[idx[c]], from = raw.offset[idx[c]], stride = raw.stride[part];
        const float *src = raw.parts[part].data() + from;
        float *dst = p.px.data() + c;
        for (size_t i = 0; i < npix; i++) dst[i * (size_t)p.nchan] = src[i * (size_t)stride];
    }
    return p;
}

// Colour channel names: R, G, B first, then the other non-variance channels in file order.
std::vector<std::string> color_names(const Raw &raw, const std::string &path)
{
    std::vector<std::string> names;
    for (const char *n : {"R", "G", "B"})
        if (find(raw, n) >= 0) names.push_back(n);
    if (names.size() != 3)
        fail(path + ": no R, G, B channels (has " + join(raw.names) + ")");
    for (const auto &n : raw.names)
        if (!is_variance(n) && n != "R" && n != "G" && n != "B") names.push_back(n);
    if (names.size() > 4)
        fail(path + ": too many colour channels " + join(names) + " (at most 4 are compared)");
    return names;
}

// The pixel and channel of the first value for which bad(v) holds.
template <class Pred> std::string first_where(const Plane &p, Pred bad, double *value)
{
    long n = p.values();
    for (long i = 0; i < n; i++) {
        if (!bad(p.px[i])) continue;
        long pix = i / p.nchan;
        if (value) *value = p.px[i];
        return "pixel (" + std::to_string(pix % p.width) + ", " + std::to_string(pix / p.width) +
               ") channel " + p.names[i % p.nchan];
    }
    return "?";
}

void check_finite(const Plane &p, const std::string &what, int nthreads)
{
    ImageSpec spec(p.width, p.height, p.nchan, TypeDesc::FLOAT);
    ImageBuf buf(spec, const_cast<float *>(p.px.data()));
    ImageBufAlgo::PixelStats st = ImageBufAlgo::computePixelStats(buf, {}, nthreads);
    unsigned long long nan = 0, inf = 0;
    for (size_t c = 0; c < st.nancount.size(); c++) {
        nan += st.nancount[c];
        inf += st.infcount[c];
    }
    if (st.nancount.empty()) { // OIIO failed: count by hand rather than skip the check
        for (float v : p.px) {
            nan += std::isnan(v);
            inf += std::isinf(v);
        }
    }
    if (nan + inf == 0) return;
    std::string where = first_where(p, [](float v) { return !std::isfinite(v); }, nullptr);
    fail(what + ": " + std::to_string(nan) + " NaN and " + std::to_string(inf) +
         " Inf values in " + join(p.names) + " (first at " + where + ")");
}

} // namespace

Image read_image(const std::string &path)
{
    Raw raw = read_raw(path, true);
    Image img;
    img.path = path;
    img.format = raw.format;
    std::vector<std::string> names = color_names(raw, path);
    std::vector<int> idx;
    for (const auto &n : names) idx.push_back(find(raw, n));
    img.color = gather(raw, idx, names);
    bool has_layer = false;
    for (const auto &n : raw.names) has_layer |= is_variance(n);
    if (!has_layer) return img;
    std::vector<int> vidx;
    for (const auto &n : names) {
        int i = find(raw, kVarPrefix + n);
        if (i < 0)
            fail(path + ": variance layer has no " + kVarPrefix + n + " (has " + join(raw.names) +
                 ")");
        vidx.push_back(i);
    }
    img.variance = gather(raw, vidx, names);
    img.variance_from = path;
    return img;
}

void attach_variance(Image &img, const std::string &path)
{
    Raw raw = read_raw(path);
    if (raw.width != img.color.width || raw.height != img.color.height)
        fail(path + ": variance image is " + std::to_string(raw.width) + "x" +
             std::to_string(raw.height) + ", its image " + img.path + " is " +
             std::to_string(img.color.width) + "x" + std::to_string(img.color.height));
    std::vector<int> idx;
    for (const auto &n : img.color.names) {
        int i = find(raw, kVarPrefix + n);
        if (i < 0) i = find(raw, n);
        if (i < 0)
            fail(path + ": variance image has neither " + kVarPrefix + n + " nor " + n +
                 " (has " + join(raw.names) + ")");
        idx.push_back(i);
    }
    img.variance = gather(raw, idx, img.color.names);
    img.variance_from = path;
}

std::vector<unsigned char> read_mask(const std::string &path, int width, int height)
{
    Raw raw = read_raw(path);
    if (raw.width != width || raw.height != height)
        fail(path + ": mask is " + std::to_string(raw.width) + "x" + std::to_string(raw.height) +
             ", the images are " + std::to_string(width) + "x" + std::to_string(height));
    std::vector<unsigned char> mask((size_t)width * height, 0);
    for (size_t c = 0; c < raw.names.size(); c++)
        for (size_t i = 0; i < mask.size(); i++)
            if (raw.at((int)c, i) != 0.0f) mask[i] = 1;
    return mask;
}

namespace {

// Channel 0 of a per-pixel map written by penumbra reference (--classes, --visible-fraction),
// which must have the images' size; `what` names the map in the message.
std::vector<float> read_map(const std::string &path, int width, int height, const char *what)
{
    Raw raw = read_raw(path);
    if (raw.width != width || raw.height != height)
        fail(path + ": " + what + " is " + std::to_string(raw.width) + "x" +
             std::to_string(raw.height) + ", the images are " + std::to_string(width) + "x" +
             std::to_string(height));
    std::vector<float> v((size_t)width * height);
    for (size_t i = 0; i < v.size(); i++) v[i] = raw.at(0, i);
    return v;
}

// "path: pixel (x, y) has " for the message about map value i.
std::string map_pixel(const std::string &path, size_t i, int width)
{
    return path + ": pixel (" + std::to_string(i % (size_t)width) + ", " +
           std::to_string(i / (size_t)width) + ") has ";
}

}  // namespace

std::vector<unsigned char> read_classes(const std::string &path, int width, int height)
{
    std::vector<float> v = read_map(path, width, height, "class map");
    std::vector<unsigned char> cls(v.size(), 0);
    for (size_t i = 0; i < v.size(); i++) {
        if (!(v[i] >= 0.0f && v[i] < (float)PN_CMP_NCLASS) || v[i] != (float)(int)v[i])
            fail(map_pixel(path, i, width) + "class " + std::to_string(v[i]) +
                 " (expected an integer code 0.." + std::to_string(PN_CMP_NCLASS - 1) +
                 " from penumbra reference --classes)");
        cls[i] = (unsigned char)v[i];
    }
    return cls;
}

std::vector<float> read_visible(const std::string &path, int width, int height)
{
    std::vector<float> q = read_map(path, width, height, "visible-fraction map");
    for (size_t i = 0; i < q.size(); i++)
        if (!(q[i] >= 0.0f && q[i] <= 1.0f))
            fail(map_pixel(path, i, width) + "visible fraction " + std::to_string(q[i]) +
                 " (expected a value in [0, 1] from penumbra reference --visible-fraction)");
    return q;
}

void match_layout(const Image &ref, Image &test)
{
    const Plane &r = ref.color;
    Plane &t = test.color;
    if (r.width != t.width || r.height != t.height)
        fail(test.path + ": size " + std::to_string(t.width) + "x" + std::to_string(t.height) +
             " differs from the reference " + ref.path + " (" + std::to_string(r.width) + "x" +
             std::to_string(r.height) + ")");
    std::vector<int> perm;
    for (const auto &n : r.names) {
        int k = -1;
        for (int c = 0; c < t.nchan; c++)
            if (t.names[c] == n) k = c;
        perm.push_back(k);
    }
    bool same = r.nchan == t.nchan;
    for (int k : perm) same = same && k >= 0;
    if (!same)
        fail(test.path + ": channels " + join(t.names) + " differ from the reference " +
             ref.path + " (" + join(r.names) + ")");
    auto reorder = [&](Plane &p) {
        if (p.empty()) return;
        std::vector<float> px(p.px.size());
        long npix = (long)p.width * p.height;
        for (long i = 0; i < npix; i++)
            for (int c = 0; c < p.nchan; c++)
                px[(size_t)i * p.nchan + c] = p.px[(size_t)i * p.nchan + perm[c]];
        p.px.swap(px);
        p.names = r.names;
    };
    reorder(test.color);
    reorder(test.variance);
}

void check_values(const Image &img, const char *role, int nthreads)
{
    check_finite(img.color, img.path + ": " + role, nthreads);
    if (img.variance.empty()) return;
    std::string what = img.variance_from + ": " + role + " variance";
    check_finite(img.variance, what, nthreads);
    long neg = 0;
    for (float v : img.variance.px) neg += v < 0.0f;
    if (neg == 0) return;
    double value = 0.0;
    std::string where = first_where(img.variance, [](float v) { return v < 0.0f; }, &value);
    char num[32];
    std::snprintf(num, sizeof num, "%g", value);
    fail(what + ": " + std::to_string(neg) + " negative values (first " + num + " at " + where +
         ")");
}

} // namespace pn
