"""images.py - reading and writing images with OpenImageIO's Python binding, and the descriptive
error figures of the report (relative MSE, RMSE). No pass/fail decision is made here: every
gate is penumbra compare's.
"""
import os

import numpy as np
import OpenImageIO as oiio

from .runner import BadInput

RGB = ("R", "G", "B")
VAR = ("variance.R", "variance.G", "variance.B")


def _open(path):
    if not os.path.exists(path):
        raise BadInput("%s: no such file" % path)
    buf = oiio.ImageBuf(path)
    if buf.has_error or buf.spec().width == 0:
        raise BadInput("%s: cannot read: %s" % (path, buf.geterror().strip() or "unknown format"))
    return buf


def size(path):
    s = _open(path).spec()
    return s.width, s.height


# Pixel formats that hold radiance as it was computed (floating point); an integer format is
# quantised and, in practice, display-encoded.
FLOAT_FORMATS = ("half", "float", "double")


def encoding_problem(path):
    """Why the pixels of path cannot be taken as linear radiance, or None: integer (quantised,
    usually display-encoded: 8-bit PNG/JPEG/TIFF) pixels, or a colour space OpenImageIO reports
    as non-linear (sRGB, Rec709, a gamma)."""
    spec = _open(path).spec()
    fmt = str(spec.format)
    if fmt not in FLOAT_FORMATS:
        bits = spec.get_int_attribute("oiio:BitsPerSample", 0) or {"uint8": 8, "uint16": 16}.get(fmt, 0)
        return ("%s: %s integer pixels (%s): a verdict needs linear floating-point radiance "
                "(OpenEXR, PFM or float TIFF); an integer image is quantised and display-encoded"
                % (path, "%d-bit" % bits if bits else "quantised", fmt))
    cs = spec.get_string_attribute("oiio:ColorSpace", "")
    if cs and cs.lower() not in ("linear", "scene_linear", "lin_srgb", "linear_srgb", "lin_rec709", "raw"):
        return ("%s: colour space %s (non-linear): a verdict needs linear radiance; write the "
                "renderer's linear output" % (path, cs))
    return None


def channels(path):
    return tuple(_open(path).spec().channelnames)


def read(path, want_variance=False):
    """(rgb, variance or None) as float64 arrays (H, W, 3); channels matched by name."""
    buf = _open(path)
    names = list(buf.spec().channelnames)
    for c in RGB:
        if c not in names:
            raise BadInput("%s: no channel %s (channels: %s)" % (path, c, ", ".join(names)))
    px = buf.get_pixels(oiio.FLOAT)
    if px is None:
        raise BadInput("%s: cannot read pixels: %s" % (path, buf.geterror().strip()))
    px = np.asarray(px, dtype=np.float64).reshape(buf.spec().height, buf.spec().width, len(names))
    rgb = px[..., [names.index(c) for c in RGB]]
    var = None
    if want_variance and all(c in names for c in VAR):
        var = px[..., [names.index(c) for c in VAR]]
    return rgb, var


def has_variance(path):
    names = channels(path)
    return all(c in names for c in VAR)


def rel_mse(test, ref):
    """Mean squared error over pixels and channels relative to the squared mean of the reference:
    the same normalisation as the renderer's mean_relative_variance (mean V / mean(value)^2), so
    for an unbiased render the two estimate the same number."""
    m = float(np.mean(ref))
    return float(np.mean((test - ref) ** 2)) / (m * m) if m > 0 else float("nan")


def rmse(test, ref):
    return float(np.sqrt(np.mean((test - ref) ** 2)))


def _srgb(v):
    v = np.clip(v, 0.0, 1.0)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1 / 2.4) - 0.055)


def write_png(rgb, path, scale):
    """An 8-bit sRGB preview of linear rgb times scale (the reference's exposure for every image
    of a comparison, so brightness differences stay visible)."""
    h, w, _ = rgb.shape
    spec = oiio.ImageSpec(w, h, 3, oiio.UINT8)
    out = oiio.ImageBuf(spec)
    # set_pixels silently writes zeros from a non-contiguous array (OIIO 2.4): copy first.
    out.set_pixels(oiio.ROI(0, w, 0, h), np.ascontiguousarray((_srgb(rgb * scale) * 255.0 + 0.5).astype(np.uint8)))
    tmp = path + ".tmp.png"
    if not out.write(tmp):
        raise RuntimeError("%s: cannot write: %s" % (path, out.geterror()))
    os.replace(tmp, path)


def exposure_scale(ref):
    """1 / the 99th percentile of the reference's channel mean (compare's strip does the same)."""
    p = float(np.percentile(np.mean(ref, axis=2), 99))
    return 1.0 / p if p > 0 else 1.0


def write_exr(path, rgb, var=None):
    """Float32 EXR with R,G,B and, when given, the variance layer (the renderer's layout)."""
    h, w, _ = rgb.shape
    names = list(RGB) + (list(VAR) if var is not None else [])
    data = rgb if var is None else np.concatenate([rgb, var], axis=2)
    spec = oiio.ImageSpec(w, h, len(names), oiio.FLOAT)
    spec.channelnames = tuple(names)
    spec.attribute("compression", "none")
    out = oiio.ImageBuf(spec)
    out.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, len(names)), np.ascontiguousarray(data, dtype=np.float32))
    tmp = path + ".tmp.exr"
    if not out.write(tmp):
        raise RuntimeError("%s: cannot write: %s" % (path, out.geterror()))
    os.replace(tmp, path)


def residual_variance(test, ref, block):
    """The documented fallback for a single image without variance (docs/validate.md): the
    variance of each pixel estimated from the spread of the residual d = test - ref over its
    block x block block, (1/(n-1)) sum (d - mean_block d)^2, per channel. A bias constant over a
    block does not enter it, so the global and block gates of compare keep their power against
    such biases; pixels must be independent (see the report's note)."""
    d = test - ref
    h, w, c = d.shape
    var = np.zeros_like(d)
    for y0 in range(0, h, block):
        for x0 in range(0, w, block):
            b = d[y0:y0 + block, x0:x0 + block, :].reshape(-1, c)
            n = b.shape[0]
            v = b.var(axis=0, ddof=1) if n > 1 else np.zeros(c)
            var[y0:y0 + block, x0:x0 + block, :] = v
    return var
