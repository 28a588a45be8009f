#!/usr/bin/python3
"""calibrate_bands.py - writes tools/povray/bands/NAME.<form>.bands.json for the POV-Ray cross-check.

    tools/povray/calibrate_bands.py --bin build/bin [--work DIR] [--only NAME ...] [--dry-run]

For every canonical scene and comparison form (tools/povray/pov_pipeline.py) it runs the
comparison once at the test configuration (_test), reads the figures, and stores bands

    band = max(floor, 1.5 x measured), rounded up to two significant digits

with the floors of the half-float output POV-Ray writes (2^-11 = 4.9e-4 relative at most per
pixel, a median of about 1.8e-4): brightness 1e-4, median 3e-4, p99 7e-4. Both sides are
deterministic (POV-Ray +WT1 without jitter; the exact reference; our renderer with a fixed
seed), so the figures repeat exactly on this platform; the factor 1.5 leaves room for other
compilers and POV-Ray builds and is far below what the planted-bias tests need to be caught
(a 0.2 % colour scale error, a missing emitter cosine, unscaled area_light axes, half a pixel
of camera shift: tests/cmake/povray.cmake). The measured figures and the reasons are kept in
the file (keys starting with "_" are ignored by penumbra compare).
"""
import argparse
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import pov_pipeline as P  # noqa: E402

ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
SCENES = ["soft_shadow", "disk_triangle", "triangle_square", "sphere_horizon", "two_lights",
          "large_light_near", "cornell_box", "blinds"]

CONFIG = {
    "spotgrid": {"resolution": 64, "grid": 32},
    "native": {"resolution": 64, "grid": 17, "spp": 4, "shadow_rays": 1024},
    "native-lambertian": {"resolution": 64, "grid": 17},
}
# The large light close to the receiver: the near field needs a finer POV-Ray grid (n = 17:
# p99 3e-2) and more of our samples (4 x 1024: p99 1.4e-2 from our noise alone).
OVERRIDES = {
    ("large_light_near", "native"): {"grid": 33, "spp": 16},
    ("large_light_near", "native-lambertian"): {"grid": 33},
}
FLOORS = {"brightness_tol": 1e-4, "median_rel": 3e-4, "p99_rel": 7e-4}

WHY = {
    "spotgrid": "POV-Ray spotgrid form (N x N point lights at cell centres, one shadow ray each: a midpoint rule "
                "of our integral) vs the exact analytic reference. Differences: half-float output (<= 4.9e-4 "
                "relative per pixel, median ~1.8e-4), the midpoint rule's O(h^2) error in smooth regions and "
                "O(1/N) where a shadow edge crosses cells, the fade trick's fd^2/d^2 (< 2e-4 at the nearest "
                "receiver of large_light_near, ~1e-7 elsewhere). Pixels near steps of the reference are masked "
                "by penumbra compare (edge_px 2).",
    "native": "POV-Ray native area_light form of the scene with isotropic emission (POV-Ray's own light model) vs "
              "our renderer on the same isotropic scene (light_selection all), outside penumbrae, silhouettes and "
              "isotropic emitters seen by the camera (penumbra-pov-mask: POV-Ray's shadows are separable there "
              "only). Differences: half float, POV-Ray's n x n midpoint rule (O(1/n^2)), for disks POV-Ray's "
              "`circular` square-to-disc map whose unequal angular weights leave ~5e-4..1e-3 relative that does "
              "not shrink with n, and our Monte Carlo noise.",
    "native-lambertian": "POV-Ray native area_light form of the scene as it is (tightness-1 spotlight: the emitter "
                         "cosine per sub-light under area_illumination) vs the exact analytic reference, outside "
                         "penumbrae and silhouettes (penumbra-pov-mask). Differences: half float, POV-Ray's n x n "
                         "midpoint rule, the `circular` map of disk lights.",
}


def round_up(x):
    """Up to two significant digits."""
    if x <= 0:
        return 0.0
    e = math.floor(math.log10(x)) - 1
    return math.ceil(x / 10 ** e - 1e-9) * 10 ** e


def forms_of(scene_path):
    forms = ["spotgrid"]
    if P.has_native_form(scene_path):
        forms += ["native", "native-lambertian"]
    return forms


def run_form(bindir, scene, form, cfg, work):
    w = os.path.join(work, os.path.splitext(os.path.basename(scene))[0] + "_" + form)
    if form == "spotgrid":
        _, rep, meta = P.spotgrid_case(bindir, scene, w, cfg["resolution"], cfg["grid"])
    elif form == "native":
        _, rep, meta, _, _ = P.native_case(bindir, scene, w, cfg["resolution"], cfg["grid"], cfg["spp"],
                                           cfg["shadow_rays"])
    else:
        _, rep, meta, _ = P.native_lambertian_case(bindir, scene, w, cfg["resolution"], cfg["grid"])
    return P.figures(rep), meta


def bands_from(fig):
    b = {
        "brightness_tol": max(FLOORS["brightness_tol"], round_up(1.5 * abs(fig["brightness"] - 1))),
        "median_rel": max(FLOORS["median_rel"], round_up(1.5 * fig["median"])),
        "p99_rel": max(FLOORS["p99_rel"], round_up(1.5 * fig["p99"])),
    }
    return {k: float("%.2g" % v) for k, v in b.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", default="/tmp/penumbra-calibrate-bands")
    ap.add_argument("--only", nargs="*", help="scene names (default: all canonical)")
    ap.add_argument("--dry-run", action="store_true", help="print, do not write")
    a = ap.parse_args()
    for name in a.only or SCENES:
        scene = os.path.join(ROOT, "scenes", name + ".json")
        for form in forms_of(scene):
            cfg = dict(CONFIG[form], **OVERRIDES.get((name, form), {}))
            fig, meta = run_form(a.bin, scene, form, cfg, a.work)
            out = {"comment": "penumbra compare --mode pov bands; written by tools/povray/calibrate_bands.py"}
            out.update(bands_from(fig))
            out["_test"] = cfg
            out["_measured"] = {k: fig[k] for k in ("brightness", "median", "p99", "max", "frac_large",
                                                     "compared", "masked")}
            out["_measured"]["pov_wall_s"] = round(meta["wall_s"], 2)
            out["_why"] = WHY[form]
            text = json.dumps(out, indent=2) + "\n"
            print("%-18s %-18s %s" % (name, form, {k: out[k] for k in ("brightness_tol", "median_rel", "p99_rel")}),
                  flush=True)
            if not a.dry_run:
                with open(P.bands_path(scene, form), "w") as f:
                    f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
