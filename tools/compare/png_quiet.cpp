// png_quiet.cpp - keeps libpng from printing its own error line, so that a corrupt PNG gets
// compare's one line and nothing else (docs/hardening.md, the one-line contract).
//
// OpenImageIO 2.4 installs a libpng error handler (png_set_error_fn) that records the message
// ("PNG read error: IHDR: CRC error") and returns. libpng's png_error then falls through to
// its default handler, which prints "libpng error: IHDR: CRC error" on stderr and longjmps.
// The default handler is static inside libpng, so the print cannot be switched off there.
// Instead this file defines png_set_error_fn in the executable, which the dynamic linker binds
// OpenImageIO's call to (an executable's global symbol interposes a shared library's): it
// installs a handler that calls OpenImageIO's, then does the longjmp the default handler would
// have done, without the print. libpng warnings (a recoverable oddity, never a refusal) are
// dropped for the same reason when the caller installs no warning handler of its own.
#include <dlfcn.h>
#include <png.h>

#include <atomic>

namespace {

using SetErrorFn = void (*)(png_structp, png_voidp, png_error_ptr, png_error_ptr);

// OpenImageIO's error handler: one static function, the same for every file.
std::atomic<png_error_ptr> inner_error{nullptr};

void quiet_error(png_structp png, png_const_charp msg)
{
    png_error_ptr inner = inner_error.load(std::memory_order_relaxed);
    if (inner) inner(png, msg);
    png_longjmp(png, 1); // what libpng's default handler does after its fprintf
}

void quiet_warning(png_structp, png_const_charp) {}

SetErrorFn real_set_error_fn()
{
    static SetErrorFn real = reinterpret_cast<SetErrorFn>(dlvsym(RTLD_NEXT, "png_set_error_fn", "PNG16_0"));
    return real;
}

} // namespace

extern "C" void png_set_error_fn(png_structp png, png_voidp error_ptr, png_error_ptr error_fn,
                                 png_error_ptr warning_fn)
{
    SetErrorFn real = real_set_error_fn();
    if (!real) return; // no libpng 1.6 behind us: nothing can call the handlers either
    png_error_ptr expected = nullptr;
    bool wrap = error_fn && (inner_error.compare_exchange_strong(expected, error_fn) || expected == error_fn);
    // A second, different handler (never seen with OpenImageIO 2.4) is installed unchanged.
    real(png, error_ptr, wrap ? quiet_error : error_fn, warning_fn ? warning_fn : quiet_warning);
}
