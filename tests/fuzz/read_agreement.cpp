// read_agreement.cpp - pn::read_image (tools/compare/image_io.cpp) must give exactly the values
// OpenImageIO's own whole-image read gives.
//
// `read_agreement FILE...`: for each file, reads it with pn::read_image (which reads band by
// band in the file's own channel formats and converts them itself, to keep its memory
// proportional to the data; docs/hardening.md) and with ImageInput::read_image (subimage 0,
// all channels, as float, OpenImageIO's conversion), and compares the colour and variance
// planes bit for bit by channel name. Exit 0 when every file agrees, 1 on the first value
// that differs (file, pixel, channel and both values printed), 2 on a usage or read error.
// tests/fuzz/read_agreement.sh makes the inputs: every layout the banded reader handles
// differently (tiled, per-channel formats, data-window origin, decreasing-Y line order, TIFF
// strips, several bands, 8/16-bit integers).
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "image_io.h"

static int compare_plane(const char *path, const pn::Plane &p, const OIIO::ImageSpec &spec,
                         const std::vector<float> &all, const std::string &prefix)
{
    long npix = (long)p.width * p.height;
    for (int c = 0; c < p.nchan; c++) {
        int k = spec.channelindex(prefix + p.names[c]);
        if (k < 0) {
            std::fprintf(stderr, "%s: channel %s%s not in subimage 0\n", path, prefix.c_str(),
                         p.names[c].c_str());
            return 2;
        }
        for (long i = 0; i < npix; i++) {
            float a = p.px[(size_t)i * p.nchan + c], b = all[(size_t)i * spec.nchannels + k];
            if (std::memcmp(&a, &b, sizeof a) != 0) {
                std::fprintf(stderr, "%s: pixel (%ld, %ld) channel %s%s: pn::read_image %.9g, OpenImageIO %.9g\n",
                             path, i % p.width, i / p.width, prefix.c_str(), p.names[c].c_str(), a, b);
                return 1;
            }
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: read_agreement FILE...\n");
        return 2;
    }
    for (int i = 1; i < argc; i++) {
        pn::Image img;
        try {
            img = pn::read_image(argv[i]);
        } catch (const pn::InputError &e) {
            std::fprintf(stderr, "%s\n", e.msg.c_str());
            return 2;
        }
        auto in = OIIO::ImageInput::open(argv[i]);
        if (!in) {
            std::fprintf(stderr, "%s: OpenImageIO cannot open it: %s\n", argv[i], OIIO::geterror().c_str());
            return 2;
        }
        const OIIO::ImageSpec spec = in->spec();
        std::vector<float> all((size_t)spec.image_pixels() * spec.nchannels);
        if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data())) {
            std::fprintf(stderr, "%s: OpenImageIO cannot read it: %s\n", argv[i], in->geterror().c_str());
            return 2;
        }
        if (img.color.width != spec.width || img.color.height != spec.height) {
            std::fprintf(stderr, "%s: size %dx%d, OpenImageIO %dx%d\n", argv[i], img.color.width,
                         img.color.height, spec.width, spec.height);
            return 1;
        }
        int rc = compare_plane(argv[i], img.color, spec, all, "");
        if (!rc && !img.variance.empty()) rc = compare_plane(argv[i], img.variance, spec, all, "variance.");
        if (rc) return rc;
        std::printf("%s: %dx%d, %d colour channel(s)%s, %s: identical\n", argv[i], spec.width,
                    spec.height, img.color.nchan, img.variance.empty() ? "" : " + variance",
                    img.format.c_str());
    }
    return 0;
}
