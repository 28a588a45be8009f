"""golden.py - the golden references in tests/golden/: what they are, how they are made
(tools/dev/update-goldens) and how a build is checked against them (tests/validate/golden_check.py).

A golden is a small stored render (float32 EXR with its variance layer, < 100 KiB). Two checks:
  exact  the same command with the same seed on the same renderer sources gives the same bits
         (compare --mode golden --exact, pixel data not file bytes). "The same renderer" is the
         digest of every file that decides the numbers (renderer_digest); after a change of
         those the exact check is skipped, naming the two digests.
  mc     a render with another seed against the golden, two-sample gates (compare --mode mc):
         statistically the same image, whatever changed in between (the check across changes).
"""
import hashlib
import glob
import json
import os
import subprocess

FORMAT = "penumbra-golden/1"
RES = "48x48"          # 48 x 48 x 6 float channels = 55 KiB per file
MAX_BYTES = 100 * 1024
MC_SEED_OFFSET = 1000  # the mc check's seed: independent streams from the golden's

# name, scene, estimator, pattern, spp, shadow rays[, extra options]: every estimator, every
# randomised pattern, every light shape (parallelogram, disk, triangle, sphere, mesh), both camera
# types. The solid-angle goldens pin the solid-angle samplers themselves, so they turn the
# cost-aware switch to the area kernel off (--solid-angle-switch 1): at the default it sends
# every shading point of these two scenes to the area kernel, which the area goldens pin.
SPECS = [
    ("soft_shadow-area-stratified", "soft_shadow", "area", "stratified", 4, 16),
    ("disk_triangle-solid-angle-independent", "disk_triangle", "solid-angle", "independent", 1, 64,
     ("--solid-angle-switch", "1")),
    ("sphere_horizon-mis-sobol", "sphere_horizon", "mis", "sobol", 1, 64),
    ("two_lights-cosine-stratified", "two_lights", "cosine", "stratified", 1, 256),
    ("triangle_square-area-halton", "triangle_square", "area", "halton", 1, 32),
    ("large_light_near-hemisphere-independent", "large_light_near", "hemisphere", "independent", 1, 256),
    ("cornell_box-area-grid", "cornell_box", "area", "grid", 1, 16),
    ("blinds-solid-angle-independent", "blinds", "solid-angle", "independent", 1, 16,
     ("--solid-angle-switch", "1")),
]


def renderer_digest(source_dir):
    """sha256 over the files that decide a render's numbers: the renderer's sources, its build
    flags and the Sobol table generator."""
    files = sorted(glob.glob(os.path.join(source_dir, "src", "**", "*.[ch]"), recursive=True))
    files += [os.path.join(source_dir, p) for p in
              ("CMakeLists.txt", "src/CMakeLists.txt", "tools/dev/gen_sobol/gen_sobol.py")]
    h = hashlib.sha256()
    for f in files:
        if os.path.exists(f):
            h.update(os.path.relpath(f, source_dir).encode() + b"\0")
            with open(f, "rb") as fh:
                h.update(fh.read())
            h.update(b"\0")
    return h.hexdigest()[:16]


def render_args(spec, seed=1):
    name, scene, est, pat, spp, m = spec[:6]
    extra = list(spec[6]) if len(spec) > 6 else []
    return ["scenes/%s.json" % scene, "--spp", str(spp), "--shadow-rays", str(m),
            "--light-sampling", est, "--pattern", pat, "--random-pattern", "--pixel-sampling",
            "center", "--seed", str(seed), "--resolution", RES, "--threads", "1", "--quiet"] + extra


def render(bindir, source_dir, entry, out, seed=None, env=None):
    """Renders a manifest entry (args as stored, seed replaced if given) into out."""
    args = list(entry["args"])
    if seed is not None:
        args[args.index("--seed") + 1] = str(seed)
    args[0] = os.path.join(source_dir, args[0])
    cmd = [os.path.join(bindir, "penumbra"), "render"] + args + ["-o", out]
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    return cmd


def load_manifest(golden_dir):
    with open(os.path.join(golden_dir, "manifest.json")) as f:
        m = json.load(f)
    if m.get("format") != FORMAT:
        raise ValueError("%s/manifest.json: format %r, expected %s" % (golden_dir, m.get("format"), FORMAT))
    return m


def compare(bindir, golden, new, json_out, mode, alpha=None):
    """penumbra compare golden new; returns (exit status, report)."""
    cmd = [os.path.join(bindir, "penumbra-compare"), "--mode", mode, golden, new, "--json", json_out, "--quiet"]
    if mode == "golden":
        cmd.append("--exact")
    if alpha is not None:
        a = "%.6g" % alpha
        cmd += ["--alpha-global", a, "--alpha-block", a, "--p-chi2", a]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rep = {}
    if os.path.exists(json_out):
        with open(json_out) as f:
            rep = json.load(f)
    if p.returncode == 2:
        rep.setdefault("error", p.stderr.strip())
    return p.returncode, rep


def family_alpha(n, family=0.01):
    """Per-gate alpha for n two-sample comparisons x 3 calibrated gates (Sidak)."""
    return 1.0 - (1.0 - family) ** (1.0 / (3 * max(1, n)))
