#!/usr/bin/python3
"""golden_check.py - checks a build against the stored goldens of tests/golden/ (see its README).

usage: golden_check.py BINDIR SOURCE_DIR WORKDIR exact|mc|mc-power|files

  files     every golden listed in manifest.json exists, is < 100 KiB, has the variance layer
            and the size the manifest says; the manifest names the command and version.
  exact     each golden's command re-run (same seed): bit-identical pixels (compare --mode
            golden --exact). Required for the renderer sources that made the goldens (same
            digest). After a change of those sources, identical bits still pass; differing bits
            give exit 77 (ctest SKIP) naming both digests: the mc check covers that case, and
            tools/dev/update-goldens makes new goldens on purpose.
  mc        each golden against a render with another seed (independent streams), two-sample
            gates (compare --mode mc). False-alarm rate: a family-wise 1 % over the goldens x 3
            gates (Sidak); the seeds are fixed, so the outcome is deterministic for a build.
  mc-power  the mc check has power: with PENUMBRA_PLANT_BIAS=scale=1.01 the soft-shadow golden's
            mc check fails (a 1 % bias is ~7 standard errors of the two-sample difference there).
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                                "tools", "validate"))
from pnvalidate import golden  # noqa: E402

SKIP = 77


def main(argv):
    if len(argv) != 5:
        sys.stderr.write(__doc__)
        return 2
    bindir, src, work, case = argv[1:]
    os.makedirs(work, exist_ok=True)
    gdir = os.path.join(src, "tests", "golden")
    m = golden.load_manifest(gdir)
    gs = m["goldens"]
    bad = []
    if case == "files":
        import OpenImageIO as oiio
        for k in ("tool", "git", "renderer_digest", "penumbra", "date"):
            if k not in m["made_by"]:
                bad.append("manifest made_by has no %s" % k)
        for g in gs:
            p = os.path.join(gdir, g["file"])
            if not os.path.exists(p):
                bad.append("%s: missing" % g["file"])
                continue
            size = os.path.getsize(p)
            spec = oiio.ImageInput.open(p).spec()
            w, h = map(int, g["resolution"].split("x"))
            if size >= golden.MAX_BYTES:
                bad.append("%s: %d bytes >= %d" % (g["file"], size, golden.MAX_BYTES))
            if (spec.width, spec.height) != (w, h):
                bad.append("%s: %dx%d, manifest says %s" % (g["file"], spec.width, spec.height, g["resolution"]))
            if not {"variance.R", "variance.G", "variance.B"} <= set(spec.channelnames):
                bad.append("%s: no variance layer" % g["file"])
            if spec.format != oiio.FLOAT:
                bad.append("%s: not float32" % g["file"])
            if not g.get("command", "").startswith("penumbra render "):
                bad.append("%s: manifest names no command" % g["name"])
    elif case == "exact":
        made, now = m["made_by"]["renderer_digest"], golden.renderer_digest(src)
        differ = []
        for g in gs:
            out = os.path.join(work, g["file"])
            golden.render(bindir, src, g, out)
            rc, rep = golden.compare(bindir, os.path.join(gdir, g["file"]), out, out + ".json", "golden")
            print("  %-42s %s" % (g["name"], "bit-exact" if rc == 0 else "DIFFERS (exit %d)" % rc))
            if rc != 0:
                differ.append("%s: %s" % (g["name"], rep.get("error") or
                                          [x["name"] for x in rep.get("gates", []) if not x["passed"]]))
        if differ and made != now:
            print("SKIP: %d golden(s) not bit-exact, and the renderer sources changed since they were made "
                  "(digest %s, now %s): bit-exactness is not expected; the mc check applies. If the change "
                  "of numbers is intended, run tools/dev/update-goldens BUILD and commit tests/golden/."
                  % (len(differ), made, now))
            return SKIP
        bad += ["not bit-exact for the same renderer sources and seed: " + d for d in differ]
        if made != now:
            print("note: renderer sources changed since the goldens (digest %s, now %s), numbers unchanged"
                  % (made, now))
    elif case in ("mc", "mc-power"):
        env = dict(os.environ)
        env.pop("PENUMBRA_PLANT_BIAS", None)
        sel = gs
        if case == "mc-power":
            env["PENUMBRA_PLANT_BIAS"] = "scale=1.01"
            sel = [g for g in gs if g["name"] == "soft_shadow-area-stratified"]
        alpha = golden.family_alpha(len(gs))
        for g in sel:
            out = os.path.join(work, case + "_" + g["file"])   # distinct names: ctest may run both at once
            golden.render(bindir, src, g, out, seed=g["seed"] + golden.MC_SEED_OFFSET, env=env)
            rc, rep = golden.compare(bindir, os.path.join(gdir, g["file"]), out, out + ".json", "mc", alpha)
            failed = [x["name"] for x in rep.get("gates", []) if not x["passed"]]
            print("  %-42s %s" % (g["name"], "pass" if rc == 0 else "FAIL %s" % (failed or rep.get("error"))))
            if case == "mc" and rc != 0:
                bad.append("%s: differs statistically from its golden (%s)" % (g["name"], ", ".join(failed) or rep.get("error")))
            if case == "mc-power" and (rc != 1 or "global" not in failed):
                bad.append("%s: a planted 1 %% bias passed the mc check (exit %d)" % (g["name"], rc))
    else:
        sys.stderr.write("unknown case %s\n" % case)
        return 2
    for b in bad:
        print("FAILED: " + b)
    if not bad:
        print("ok: golden %s (%d goldens)" % (case, len(gs)))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
