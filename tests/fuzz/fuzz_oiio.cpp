// fuzz_oiio.cpp - fuzz target: the comparison tool's image reader (tools/compare/image_io.cpp,
// OpenImageIO and the C++ OpenEXR library), compiled into this target from its sources.
//
// pn::read_image takes a path, and `penumbra compare` reads a file only with the reader its
// extension names (docs/compare.md), so each input is written to one scratch file
// NAME.<ext> (in $TMPDIR, default /tmp; /dev/shm when it exists) and read back through that
// same entry. The extension is chosen from the input, among the formats compare documents
// (pick_extension): by its magic bytes when it has those of one (EXR, PNG, Radiance HDR,
// TIFF, PFM, WebP in a RIFF container or as a bare VP8L / VP8 bitstream), else by its first
// byte, so every reader also meets bytes it must refuse. Checked: the only exception is
// pn::InputError, whose message is one line naming the file; an accepted image has R, G, B
// first, at most 4 colour channels, a variance plane of the same shape or none; check_values
// either accepts or throws InputError. OpenImageIO itself is not instrumented (Debian's
// build): coverage guidance sees only image_io.cpp, but ASan still catches heap misuse
// through its malloc and crashes are crashes. Not fuzzed: a file whose extension OpenImageIO
// does not know, which compare still identifies by content (every plugin's set-up, ~10 ms).
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <OpenImageIO/imageio.h>

#include "fuzz_common.h"
#include "image_io.h"

static const char *const kExt[] = {"exr", "png", "hdr", "tif", "pfm", "webp"};
enum { kExr, kPng, kHdr, kTif, kPfm, kWebp, kNumExt };

static bool starts(const unsigned char *d, size_t n, const char *magic, size_t m)
{
    return n >= m && memcmp(d, magic, m) == 0;
}

static int pick_extension(const unsigned char *d, size_t n)
{
    if (starts(d, n, "\x76\x2f\x31\x01", 4)) return kExr;
    if (starts(d, n, "\x89PNG", 4)) return kPng;
    if (starts(d, n, "#?", 2)) return kHdr;
    if (starts(d, n, "II*\0", 4) || starts(d, n, "MM\0*", 4) || starts(d, n, "II+\0", 4) || starts(d, n, "MM\0+", 4))
        return kTif;
    if (starts(d, n, "PF", 2) || starts(d, n, "Pf", 2)) return kPfm;
    if ((n >= 12 && starts(d, n, "RIFF", 4) && memcmp(d + 8, "WEBP", 4) == 0) || starts(d, n, "\x2f", 1) ||
        (n >= 6 && d[3] == 0x9d && d[4] == 0x01 && d[5] == 0x2a))
        return kWebp;
    return n ? d[0] % kNumExt : kExr;
}

static std::string scratch_path(int ext)
{
    const char *dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : getenv("TMPDIR");
    return std::string(dir ? dir : "/tmp") + "/pn_fuzz_oiio_" + std::to_string(getpid()) + "." + kExt[ext];
}

// PN_FUZZ_RING=DIR: input n is written to DIR/<n, 10 digits>.<ext> instead of the scratch
// file, read from there and kept; input n - 8192 is deleted. A heap corruption that only a
// later input trips over (ASan's allocator check, in the 18 December 2026 campaigns) leaves
// no artifact of its writer; with the ring, the last 8192 inputs replay in order in one process
// (tests/fuzz/replay_ring.sh), which is how the MinIsWhite TIFF was found (docs/hardening.md,
// finding 12). DIR should be a tmpfs: on ext4 each close after a rewrite flushed the file
// (measured 18 December 2026, with a copying shim: ~1650 inputs/s against ~3300).
static std::string ring_path(const char *dir, int ext)
{
    static unsigned long n = 0;
    static signed char old_ext[8192]; // input n - 8192's extension + 1; 0: none
    char name[48];
    unsigned long k = n % 8192;
    if (old_ext[k]) {
        snprintf(name, sizeof name, "/%010lu.%s", n - 8192, kExt[old_ext[k] - 1]);
        unlink((std::string(dir) + name).c_str());
    }
    old_ext[k] = (signed char)(ext + 1);
    snprintf(name, sizeof name, "/%010lu.%s", n++, kExt[ext]);
    return std::string(dir) + name;
}

static void write_file(const std::string &path, const unsigned char *data, size_t size)
{
    FILE *f = fopen(path.c_str(), "wb");
    if (!f || fwrite(data, 1, size, f) != size || fclose(f) != 0) pn_fuzz_fail("cannot write", path.c_str());
}

extern "C" int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size)
{
    static std::string paths[kNumExt];
    static bool once = false;
    if (!once) {
        // OpenEXR's thread pool would otherwise be started and stopped around every file
        // (~0.2 s each): decode in the calling thread. The decoding itself is the same code.
        OIIO::attribute("exr_threads", -1);
        OIIO::attribute("threads", 1);
        for (int e = 0; e < kNumExt; e++) paths[e] = scratch_path(e);
        once = true;
    }
    static const char *ring = getenv("PN_FUZZ_RING");
    int ext = pick_extension(data, size);
    const std::string path = ring ? ring_path(ring, ext) : paths[ext];
    write_file(path, data, size);
    try {
        pn::Image img = pn::read_image(path);
        const pn::Plane &c = img.color;
        PN_FUZZ_REQUIRE(c.nchan >= 3 && c.nchan <= 4, "colour channels");
        PN_FUZZ_REQUIRE(c.names[0] == "R" && c.names[1] == "G" && c.names[2] == "B", "channel order");
        PN_FUZZ_REQUIRE(c.width > 0 && c.height > 0 && (long)c.px.size() == c.values(), "colour plane size");
        const pn::Plane &v = img.variance;
        PN_FUZZ_REQUIRE(v.empty() || (v.width == c.width && v.height == c.height && v.nchan == c.nchan &&
                                      v.px.size() == c.px.size()),
                        "variance plane shape");
        pn::check_values(img, "test", 1);
    } catch (const pn::InputError &e) {
        pn_fuzz_check_message(e.msg.c_str(), path.c_str());
    }
    if (!ring) unlink(path.c_str());
    return 0;
}
