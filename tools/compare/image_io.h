// image_io.h - reading comparison inputs with OpenImageIO, and the hard input checks.
//
// Layout written by `penumbra render`: float32 EXR with channels R, G, B and a `variance`
// layer variance.R, variance.G, variance.B holding the per-pixel variance of the pixel mean.
// Any other file OpenImageIO reads (HDR, PFM, PNG, TIFF...) is accepted as colour only; a
// variance may then come from a sibling image (--test-var / --ref-var) whose channels are
// either R,G,B or variance.R,G,B. Values are compared as stored (a PNG is not linearised).
//
// Every failure here is bad input (exit status 2) and comes back as one line naming the file.
#ifndef PN_IMAGE_IO_H
#define PN_IMAGE_IO_H

#include <string>
#include <vector>

namespace pn {

// An interleaved float image: nchan values per pixel, row-major.
struct Plane {
    int width = 0, height = 0, nchan = 0;
    std::vector<std::string> names;
    std::vector<float> px;
    bool empty() const { return px.empty(); }
    long values() const { return (long)width * height * nchan; }
};

struct Image {
    std::string path;
    std::string format; // OIIO format name ("openexr", "png", ...)
    Plane color;        // the compared channels: R, G, B first, then any other non-variance
    Plane variance;     // variance of the pixel mean, channel k for color channel k; or empty
    std::string variance_from; // where the variance came from: the file holding it, or ""
};

// Thrown for bad input; what() is the one-line message.
struct InputError {
    std::string msg;
};

// Reads path: colour channels and, when present, the variance layer.
Image read_image(const std::string &path);

// Replaces img.variance by the sibling variance image at path (size and channels must match).
void attach_variance(Image &img, const std::string &path);

// A mask image of any channels (pov mode): a pixel is masked out where any channel is
// nonzero. Its size must be width x height.
std::vector<unsigned char> read_mask(const std::string &path, int width, int height);

// The hard checks, each throwing InputError. match_layout: same size and the same colour
// channel names (test's channels are put in the reference's order). check_values: finite
// colour values, finite and non-negative variance; `role` names the image in the message.
// A class map written by `penumbra reference --classes` (codes in channel 0); the same size as
// the images; a value that is not a class code is an input error naming the pixel.
std::vector<unsigned char> read_classes(const std::string &path, int width, int height);
// A visible-fraction map written by `penumbra reference --visible-fraction` (channel 0, each
// value in [0, 1]); the same size as the images, else InputError.
std::vector<float> read_visible(const std::string &path, int width, int height);
void match_layout(const Image &ref, Image &test);
void check_values(const Image &img, const char *role, int nthreads);

} // namespace pn

#endif
