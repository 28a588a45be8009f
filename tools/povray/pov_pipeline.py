"""pov_pipeline.py - the POV-Ray cross-check steps, shared by tests/povray and report.py.

Every step runs one of our executables (bin/penumbra-*) and returns what it wrote; nothing
here computes an image. The two comparisons (docs/povray.md):

  spotgrid  POV-Ray's spotgrid form of SCENE vs our analytic reference of SCENE (Lambertian):
            the same integral, evaluated by quadrature; compare's own edge mask.
  native    POV-Ray's native area_light form of ISO (SCENE with every light's emission switched
            to isotropic: POV-Ray's own light model) vs our renderer on ISO, outside penumbrae
            and silhouettes (penumbra-pov-mask): POV-Ray's separable shadows differ from the
            true integral only inside penumbrae, which are reported, not gated.

  native-lambertian
            POV-Ray's native form of SCENE itself (spotlight factor for the emitter cosine) vs our
            analytic reference, outside penumbrae and silhouettes: exact on both sides there.

Runs with /usr/bin/python3 or any python3: standard library only.
"""
import json
import os
import subprocess
import time

# Only the canonical scenes POV-Ray can express natively get the native comparisons (triangle and
# mesh lights have no area_light form; a sphere's `orient` disc is another light model).
FORMS = ("spotgrid", "native", "native-lambertian")
NATIVE_SHAPES = ("parallelogram", "disk")


class StepError(RuntimeError):
    pass


def run(cmd, expect=(0,), env=None):
    """Runs cmd; returns (exit status, stdout, stderr, wall seconds)."""
    t0 = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    dt = time.monotonic() - t0
    if expect is not None and p.returncode not in expect:
        raise StepError("%s: exit %d\n%s%s" % (" ".join(cmd), p.returncode, p.stdout, p.stderr))
    return p.returncode, p.stdout, p.stderr, dt


def exe(bindir, name):
    return os.path.join(bindir, name)


def load_json(path):
    with open(path) as f:
        return json.load(f)


def light_types(scene_path):
    return [l["type"] for l in load_json(scene_path)["lights"]]


def has_native_form(scene_path):
    return all(t in NATIVE_SHAPES for t in light_types(scene_path))


def iso_copy(scene_path, out_path):
    """SCENE with every light's emission isotropic (POV-Ray's area_light model)."""
    s = load_json(scene_path)
    for light in s["lights"]:
        light["emission"] = "isotropic"
    with open(out_path, "w") as f:
        json.dump(s, f, indent=1)
    return out_path


def res_arg(res):
    return "%dx%d" % (res, res) if isinstance(res, int) else res


def reference(bindir, scene, out, res, threads=2):
    run([exe(bindir, "penumbra-reference"), scene, "-o", out, "--resolution", res_arg(res),
         "--threads", str(threads), "--quiet"])
    return out


def render(bindir, scene, out, res, spp, shadow_rays, threads=2, seed=1, extra=()):
    """Our renderer; returns (out, its JSON metadata + process_s, the whole process's wall time)."""
    _, _, _, dt = run([exe(bindir, "penumbra"), "render", scene, "-o", out, "--resolution", res_arg(res),
                       "--spp", str(spp), "--shadow-rays", str(shadow_rays), "--threads", str(threads),
                       "--seed", str(seed), "--quiet"] + list(extra))
    meta = load_json(os.path.splitext(out)[0] + ".json")
    meta["process_s"] = dt
    return out, meta


def pov(bindir, scene, out, form, grid, res, threads=1, plant=None):
    """POV-Ray through penumbra pov; returns (out, its JSON metadata with the timing)."""
    cmd = [exe(bindir, "penumbra-pov"), scene, "-o", out, "--form", form, "--grid", str(grid),
           "--resolution", res_arg(res), "--threads", str(threads), "--quiet"]
    if plant:
        cmd += ["--plant-bias", plant]
    run(cmd)
    return out, load_json(os.path.splitext(out)[0] + ".json")


def mask(bindir, scene, out, res, grid=64, dilate=1, edges=1, penumbra_only=False):
    _, so, _, _ = run([exe(bindir, "penumbra-pov-mask"), scene, "-o", out, "--resolution", res_arg(res),
                       "--grid", str(grid), "--dilate", str(dilate), "--edges", str(edges)]
                      + (["--penumbra-only"] if penumbra_only else []))
    # "lit=L penumbra=P umbra=U edge=E masked=M of N (...)"
    counts = dict(kv.split("=") for kv in so.split("(")[0].split() if "=" in kv)
    return out, {k: int(v) for k, v in counts.items()}


def compare(bindir, ref, test, json_out, bands=None, mask_path=None, extra=()):
    """penumbra compare --mode pov; returns (exit status, report dict). Exit 1 = a gate failed."""
    cmd = [exe(bindir, "penumbra-compare"), "--mode", "pov", ref, test, "--json", json_out, "--quiet"]
    if bands:
        cmd += ["--bands", bands]
    if mask_path:
        cmd += ["--mask", mask_path]
    rc, so, se, _ = run(cmd + list(extra), expect=(0, 1))
    return rc, load_json(json_out)


def figures(report):
    """The pov-mode figures of a compare report, flat."""
    p = report["pov"]
    return {"brightness": p["brightness_ratio"], "median": p["median_rel"], "p99": p["p99_rel"],
            "frac_large": p["frac_large"], "max": p["max_rel"], "compared": p["compared"],
            "masked": p["masked"]}


def failed_gates(report):
    return sorted(g["name"] for g in report["gates"] if not g["passed"])


# The calibrated bands of the canonical scenes: tools/povray/bands/NAME.FORM.bands.json.
BANDS_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "bands")
SCENES_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                          "scenes")


def bands_path(scene_path, form):
    """The bands file of a scene and form: in BANDS_DIR for a canonical scene (scenes/NAME.json),
    else next to the scene (NAME.FORM.bands.json)."""
    stem = os.path.splitext(scene_path)[0]
    if os.path.realpath(os.path.dirname(os.path.abspath(scene_path))) == os.path.realpath(SCENES_DIR):
        return os.path.join(BANDS_DIR, os.path.basename(stem) + "." + form + ".bands.json")
    return stem + "." + form + ".bands.json"


def test_config(bands_file):
    """The `_test` block of a bands file: the configuration the bands were calibrated for."""
    return load_json(bands_file)["_test"]


def spotgrid_case(bindir, scene, work, res, grid, bands=None, plant=None, threads=1):
    """Spotgrid POV-Ray vs the analytic reference. Returns (compare exit, report, pov meta)."""
    os.makedirs(work, exist_ok=True)
    ref = reference(bindir, scene, os.path.join(work, "ref.exr"), res)
    test, meta = pov(bindir, scene, os.path.join(work, "pov_spotgrid.exr"), "spotgrid", grid, res,
                     threads, plant)
    rc, rep = compare(bindir, ref, test, os.path.join(work, "cmp_spotgrid.json"), bands=bands)
    return rc, rep, meta


def native_case(bindir, scene, work, res, grid, spp, shadow_rays, bands=None, plant=None,
                threads=1):
    """Native POV-Ray vs our isotropic render outside penumbrae and silhouettes.
    Returns (compare exit, report, pov meta, mask counts, paths)."""
    os.makedirs(work, exist_ok=True)
    iso = iso_copy(scene, os.path.join(work, "iso.json"))
    # Every light sampled in every pass: light selection by power would add selection noise.
    ours, _ = render(bindir, iso, os.path.join(work, "ours_iso.exr"), res, spp, shadow_rays,
                     extra=("--light-selection", "all"))
    test, meta = pov(bindir, iso, os.path.join(work, "pov_native.exr"), "native", grid, res,
                     threads, plant)
    m, counts = mask(bindir, iso, os.path.join(work, "mask.exr"), res)
    rc, rep = compare(bindir, ours, test, os.path.join(work, "cmp_native.json"), bands=bands,
                      mask_path=m)
    return rc, rep, meta, counts, {"iso": iso, "ours": ours, "pov": test, "mask": m}


def native_lambertian_case(bindir, scene, work, res, grid, bands=None, plant=None, threads=1):
    """Native POV-Ray of SCENE vs the analytic reference outside penumbrae and silhouettes.
    Returns (compare exit, report, pov meta, mask counts)."""
    os.makedirs(work, exist_ok=True)
    ref = reference(bindir, scene, os.path.join(work, "ref.exr"), res)
    test, meta = pov(bindir, scene, os.path.join(work, "pov_native_lambertian.exr"), "native", grid, res,
                     threads, plant)
    m, counts = mask(bindir, scene, os.path.join(work, "mask_lambertian.exr"), res)
    rc, rep = compare(bindir, ref, test, os.path.join(work, "cmp_native_lambertian.json"), bands=bands,
                      mask_path=m)
    return rc, rep, meta, counts
