#!/usr/bin/python3
"""make_corpus.py - the seed corpus of the fuzz targets (tests/fuzz, docs/hardening.md).

    make_corpus.py OUTDIR
        Fills OUTDIR/<target>/ (scene, probes, exr, oiio) with the seeds: the canonical scenes
        (scenes/, without files over 64 KiB: bench_heavy's 4 MB mesh would make every
        execution slow), tests/data/, and the checked-in extra seeds of tests/fuzz/seeds/.
    make_corpus.py --write-seeds PENUMBRA_BINARY
        Regenerates the checked-in extra seeds in tests/fuzz/seeds/: scenes that reach what the
        canonical ones do not (perspective camera, meshes, sphere/triangle/disk lights, every
        estimator and pattern name), probe files, and tiny EXR files rendered by penumbra and
        re-encoded by oiiotool in every compression, half floats, tiled, without variance;
        and for fuzz_oiio the same render in each other format `penumbra compare` documents
        (PNG, Radiance HDR, TIFF, PFM, WebP), which fuzz_oiio names by their magic bytes.

Seeds are inputs, not expected values: a fuzz target checks its own properties on them.
"""
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
MAX_SEED_BYTES = 64 * 1024


def base_scene():
    return {
        "format": "penumbra-scene/1",
        "camera": {"type": "orthographic", "eye": [0, 0, 10], "look_at": [0, 0, 0], "up": [0, 1, 0],
                   "width": 4, "height": 4},
        "film": {"width": 8, "height": 8},
        "materials": {"m": {"albedo": [0.5, 0.25, 1]}},
        "shapes": [{"type": "parallelogram", "origin": [-2, -2, 0], "edge1": [4, 0, 0],
                    "edge2": [0, 4, 0], "material": "m"}],
        "lights": [{"type": "parallelogram", "origin": [-0.5, -0.5, 2], "edge1": [0, 1, 0],
                    "edge2": [1, 0, 0], "radiance": [20, 20, 20]}],
    }


def extra_scenes():
    """Small scenes covering the loader's branches the canonical scenes leave out."""
    out = {}
    s = base_scene()
    s["camera"] = {"type": "perspective", "eye": [3, -4, 5], "look_at": [0, 0, 0.5],
                   "up": [0, 0, 1], "fov_y": 40}
    s["shapes"].append({"type": "mesh", "material": "m", "visible_to_camera": False,
                        "positions": [[0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1.2]],
                        "indices": [[0, 1, 2], [1, 3, 2]]})
    s["shapes"].append({"type": "sphere", "center": [-1, 1, 0.5], "radius": 0.3, "material": "m"})
    s["lights"] = [
        {"type": "triangle", "vertices": [[0, 0, 3], [1, 0, 3], [0, 1, 3]], "radiance": [5, 0, 1],
         "two_sided": True, "emission": "isotropic"},
        {"type": "disk", "center": [1, 1, 2], "normal": [0, 0, -2], "radius": 0.25,
         "radiance": [1, 2, 3], "visible_to_camera": False},
        {"type": "sphere", "center": [-1, -1, 2], "radius": 0.2, "radiance": [3, 3, 3]},
    ]
    s["render"] = {"spp": 2, "shadow_rays": 3, "light_sampling": "mis", "pattern": "sobol",
                   "fixed_pattern": True, "pixel_sampling": "jittered",
                   "light_selection": "uniform", "mis_heuristic": "balance", "seed": 7}
    out["mixed_perspective.json"] = s
    for ls, pat, sel in [("solid-angle", "halton", "all"), ("hemisphere", "grid", "power"),
                         ("cosine", "independent", "uniform")]:
        t = json.loads(json.dumps(s))
        t["render"].update({"light_sampling": ls, "pattern": pat, "light_selection": sel,
                            "mis_heuristic": "power", "fixed_pattern": False})
        out["mixed_%s.json" % ls] = t
    m = base_scene()
    m["purpose"] = "a mesh light"
    m["notes"] = "free text"
    m["lights"] = [{"type": "mesh", "radiance": [1, 1, 1],
                    "positions": [[-1, -1, 2], [1, -1, 2], [1, 1, 2], [-1, 1, 2]],
                    "indices": [[0, 2, 1], [0, 3, 2]]}]
    out["mesh_light.json"] = m
    return out


PROBES = {
    "commas_crlf.txt": "# x,y,z,nx,ny,nz\r\n0,0,0,0,0,1\r\n1.5, -2.25, 0.125, 0, 0, 2\r\n",
    "tabs_comments.txt": "\t-1\t0.5\t3e-1\t3\t0\t-4  # a comment\n\n# only a comment\n1e-3 2E2 -0 0 -1e-200 1",
    "many.txt": "".join("%g %g %g 0 0 1\n" % (0.1 * i, -0.05 * i, 0.0) for i in range(40)),
}


def write_format_seeds(oiio, src, out):
    """The render src in each other format compare reads (fuzz_oiio picks the extension by magic)."""
    os.makedirs(out, exist_ok=True)
    formats = {  # name: oiiotool arguments after the RGB channels of the render
        "rgb8.png": ["-d", "uint8"], "rgba16.png": ["--ch", "R,G,B,A=1.0", "-d", "uint16"],
        "rgbe.hdr": [], "float.tif": ["-d", "float"], "half_tiled.tif": ["-d", "half", "--tile", "16", "16"],
        "u16_zip.tif": ["-d", "uint16", "--compression", "zip"],
        "lossless.webp": ["-d", "uint8", "--attrib", "compression", "lossless"],
        "lossy.webp": ["-d", "uint8"],
    }
    for name, args in formats.items():
        subprocess.run([oiio, src, "--ch", "R,G,B"] + args + ["-o", os.path.join(out, name)], check=True)
    # Debian's OpenImageIO reads PFM (its pnm plugin) but cannot write it: the same pixels by
    # hand (a text header, then little-endian float rows from the bottom up).
    import OpenImageIO as oiio_py  # Debian's python3-openimageio, only for --write-seeds
    px = oiio_py.ImageInput.open(src)
    rgb = px.read_image(0, 3, oiio_py.FLOAT)  # (height, width, 3)
    px.close()
    h, w = rgb.shape[0], rgb.shape[1]
    with open(os.path.join(out, "float.pfm"), "wb") as f:
        f.write(b"PF\n%d %d\n-1.0\n" % (w, h))
        for y in reversed(range(h)):
            f.write(struct.pack("<%df" % (3 * w), *[float(v) for v in rgb[y].reshape(-1)]))


def write_seeds(penumbra):
    seeds = os.path.join(HERE, "seeds")
    for d in ("scene", "probes", "exr"):
        os.makedirs(os.path.join(seeds, d), exist_ok=True)
    for name, s in extra_scenes().items():
        with open(os.path.join(seeds, "scene", name), "w") as f:
            json.dump(s, f, indent=1)
            f.write("\n")
    for name, text in PROBES.items():
        with open(os.path.join(seeds, "probes", name), "w", newline="") as f:
            f.write(text)
    exr = os.path.join(seeds, "exr")
    with tempfile.TemporaryDirectory() as tmp:
        src = os.path.join(exr, "render_3x2.exr")
        subprocess.run([penumbra, "render", os.path.join(ROOT, "scenes", "soft_shadow.json"),
                        "-o", src, "--json", os.path.join(tmp, "m.json"), "--resolution", "3x2",
                        "--spp", "1", "--shadow-rays", "2", "--quiet"], check=True)
        oiio = shutil.which("oiiotool")
        if not oiio:
            print("make_corpus: no oiiotool, only %s written" % src)
            return
        variants = {
            "zip.exr": ["--compression", "zip"], "zips.exr": ["--compression", "zips"],
            "piz.exr": ["--compression", "piz"], "rle.exr": ["--compression", "rle"],
            "half_b44.exr": ["-d", "half", "--compression", "b44"],
            "tiled.exr": ["--tile", "2", "2"], "rgb_only.exr": ["--ch", "R,G,B"],
            "rgba_half.exr": ["--ch", "R,G,B,A=1.0", "-d", "half"],
        }
        for name, args in variants.items():
            subprocess.run([oiio, src] + args + ["-o", os.path.join(exr, name)], check=True)
        write_format_seeds(oiio, src, os.path.join(seeds, "oiio"))
    print("make_corpus: wrote seeds in %s" % seeds)


def copy_dir(src, dst, prefix):
    if not os.path.isdir(src):
        return 0
    n = 0
    for name in sorted(os.listdir(src)):
        p = os.path.join(src, name)
        if name.startswith(".") or not os.path.isfile(p) or os.path.getsize(p) > MAX_SEED_BYTES:
            continue
        shutil.copyfile(p, os.path.join(dst, prefix + name))
        n += 1
    return n


def make_corpus(out):
    sources = {
        "scene": ["scenes", "tests/data/scenes", "tests/fuzz/seeds/scene", "tests/fuzz/regressions/scene"],
        "probes": ["tests/data/probes", "tests/fuzz/seeds/probes", "tests/fuzz/regressions/probes"],
        "exr": ["tests/fuzz/seeds/exr", "tests/fuzz/regressions/exr"],
        "oiio": ["tests/fuzz/seeds/exr", "tests/fuzz/seeds/oiio", "tests/fuzz/regressions/oiio",
                 "tests/fuzz/regressions/exr"],
    }
    for target, dirs in sources.items():
        dst = os.path.join(out, target)
        shutil.rmtree(dst, ignore_errors=True)
        os.makedirs(dst)
        n = sum(copy_dir(os.path.join(ROOT, d), dst, "%d_" % i) for i, d in enumerate(dirs))
        print("make_corpus: %s: %d seeds" % (target, n))


def main(argv):
    if len(argv) == 3 and argv[1] == "--write-seeds":
        write_seeds(argv[2])
    elif len(argv) == 2 and not argv[1].startswith("-"):
        make_corpus(argv[1])
    else:
        sys.stderr.write(__doc__)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
