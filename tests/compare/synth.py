"""synth.py - synthetic references and unbiased Monte Carlo "renders" for penumbra-compare.

Every render is built from explicit per-pixel samples, so its pixel mean and the variance of
that mean (s^2 / n, unbiased) are exactly what `penumbra render` writes, and the true pixel
value is known in closed form. Scenarios (all with RGB channels that are scaled copies of one
sample stream, i.e. perfectly correlated, as for a white light on a coloured surface):

  smooth   no occlusion; sample = E(x,y) * (0.5 + U): mild, symmetric noise.
  shadow   a penumbra ramp across the image with an umbra and a lit part: each sample is
           E * (0.5 + U) * V with V ~ Bernoulli(p(x,y)) (shadow-ray visibility). In the
           umbra every sample is 0 (variance 0, reference 0); near it s^2 is correlated with
           the mean - the case where per-pixel tests fail (docs/validate.md).
  skewed   V ~ Bernoulli(p) with p in [0.02, 0.3] everywhere and an exponential (skewness 2)
           magnitude: heavy right tail, most pixels see few non-zero samples.

Mutations plant the errors the gates must catch: a global scale, a 3 % bias in one square
region, a missing cosine factor (a smooth cos-like field), and a radial redistribution with
zero net change (what a wrong disk warp r = R U does to a disk light's irradiance).
Uses /usr/bin/python3 with Debian's python3-openimageio and numpy.
"""
import numpy as np
import OpenImageIO as oiio

ALBEDO = np.array([0.8, 0.6, 0.4])
CHANNELS = ["R", "G", "B"]
VAR_CHANNELS = ["variance.R", "variance.G", "variance.B"]


def irradiance(w, h):
    """A smooth positive field like the irradiance under an area light: E(0) = 1."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    cx, cy, s = 0.45 * w, 0.55 * h, 0.6 * max(w, h)
    return 1.0 / (1.0 + ((x - cx) ** 2 + (y - cy) ** 2) / s**2) ** 2


def visibility(w, h, scenario):
    """Probability that a shadow ray is unblocked, per pixel."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    if scenario == "smooth":
        return np.ones((h, w))
    if scenario == "shadow":
        # umbra for x < 0.3 w, linear penumbra up to 0.7 w, lit beyond, tilted a little
        t = (x + 0.15 * (y - h / 2) - 0.3 * w) / (0.4 * w)
        return np.clip(t, 0.0, 1.0)
    if scenario == "skewed":
        return 0.02 + 0.28 * (x / max(w - 1, 1))
    raise ValueError(scenario)


def render(scenario, seed, w=128, h=96, spp=16):
    """Returns (reference, mean, variance of the mean), each h x w x 3 float64."""
    rng = np.random.default_rng(seed)
    e = irradiance(w, h)
    p = visibility(w, h, scenario)
    u = rng.random((h, w, spp))
    vis = rng.random((h, w, spp)) < p[:, :, None]
    if scenario == "skewed":
        mag = -np.log1p(-u)  # exponential, mean 1
    else:
        mag = 0.5 + u  # uniform on [0.5, 1.5], mean 1
    s = e[:, :, None] * mag * vis
    mean = s.mean(axis=2)
    var = s.var(axis=2, ddof=1) / spp
    ref = e * p
    a = ALBEDO[None, None, :]
    return ref[:, :, None] * a, mean[:, :, None] * a, var[:, :, None] * a**2


def mutate(kind, mean, var, w, h):
    """Plants an error in the render (mean and its variance scale together)."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    if kind == "none":
        f = np.ones((h, w))
    elif kind == "bias":
        f = np.full((h, w), 1.005)
    elif kind == "region":
        f = np.ones((h, w))
        f[h // 2 - 16 : h // 2 + 16, w - 48 : w - 16] = 1.03
    elif kind == "cosine":
        # estimator missing cos(theta) with theta up to ~0.5 rad at the corners
        rho = np.hypot(x - w / 2, y - h / 2) / np.hypot(w / 2, h / 2)
        f = np.cos(0.5 * rho)
    elif kind == "warp":
        # radial redistribution, +-2 %, net zero over the image (weighted by the render)
        rho = np.hypot(x - w / 2, y - h / 2) / np.hypot(w / 2, h / 2)
        g = np.cos(np.pi * rho)
        wgt = mean[:, :, 0]
        g = g - (g * wgt).sum() / wgt.sum()
        f = 1.0 + 0.02 * g / np.abs(g).max()
    else:
        raise ValueError(kind)
    return mean * f[:, :, None], var * (f**2)[:, :, None]


def write_exr(path, rgb, var=None, channels=None):
    """float32 EXR: R,G,B (+ variance.R,G,B), the layout `penumbra render` writes."""
    planes = [rgb] if var is None else [rgb, var]
    data = np.concatenate(planes, axis=2).astype(np.float32)
    h, w, n = data.shape
    names = channels or (CHANNELS if var is None else CHANNELS + VAR_CHANNELS)
    spec = oiio.ImageSpec(w, h, n, "float")
    spec.channelnames = tuple(names)
    spec.attribute("compression", "none")
    out = oiio.ImageOutput.create(path)
    if not out or not out.open(path, spec):
        raise RuntimeError("cannot write " + path + ": " + oiio.geterror())
    out.write_image(np.ascontiguousarray(data))
    out.close()


def write_case(dirname, name, scenario, seed, mutation="none", w=128, h=96, spp=16):
    """Writes dirname/name.ref.exr and dirname/name.exr; returns their paths."""
    ref, mean, var = render(scenario, seed, w, h, spp)
    mean, var = mutate(mutation, mean, var, w, h)
    rp, tp = f"{dirname}/{name}.ref.exr", f"{dirname}/{name}.exr"
    write_exr(rp, ref)
    write_exr(tp, mean, var)
    return rp, tp
