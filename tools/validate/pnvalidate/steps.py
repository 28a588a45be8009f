"""steps.py - one function per executable: render, reference (cached), compare.

Each returns what the executable wrote (its JSON metadata or report); none computes an image.
"""
import hashlib
import os
import shutil
import tempfile

from .runner import BadInput, StepError, load_json


def res_arg(res):
    return "%dx%d" % res


def render(runner, scene, out, spp, shadow_rays, estimator, pattern, fixed=False, seed=1,
           res=None, png=None, exposure=None, threads=None, replicates=1):
    """penumbra render with every sampling option explicit; returns its metadata (OUT.json)."""
    args = [runner.exe("penumbra"), "render", scene, "-o", out, "--quiet",
            "--spp", str(spp), "--shadow-rays", str(shadow_rays), "--light-sampling", estimator,
            "--pattern", pattern, "--fixed-pattern" if fixed else "--random-pattern",
            "--pixel-sampling", "center", "--seed", str(seed),
            "--threads", str(threads or runner.threads)]
    if estimator == "solid-angle":
        # Validation tests PURE solid-angle sampling against the reference: no shading point
        # handed to the area kernel by the cost-aware switch (area sampling is tested on its own).
        args += ["--solid-angle-switch", "1"]
    if res:
        args += ["--resolution", res_arg(res)]
    if replicates > 1:
        args += ["--replicates", str(replicates)]
    if png:
        args += ["--png", png]
        if exposure is not None:
            args += ["--exposure", "%g" % exposure]
    runner.run(args)
    return load_json(os.path.splitext(out)[0] + ".json")


def scene_info(runner, scene, tmpdir):
    """The scene's hash and film size as the renderer sees them (a 1x1 render: ~10 ms). A scene
    the loader rejects is bad input: its one-line message is passed on."""
    out = os.path.join(tmpdir, "probe_%s.exr" % hashlib.sha1(scene.encode()).hexdigest()[:8])
    args = [runner.exe("penumbra"), "render", scene, "-o", out, "--quiet", "--spp", "1",
            "--shadow-rays", "1", "--resolution", "1x1", "--threads", "1"]
    rc, _, err, _ = runner.run(args, expect=None)
    if rc == 2:
        raise BadInput(err.strip().splitlines()[-1] if err.strip() else "%s: rejected" % scene)
    if rc != 0:
        raise StepError("penumbra render %s exited %d: %s" % (scene, rc, err.strip()))
    meta = load_json(os.path.splitext(out)[0] + ".json")
    os.remove(out)
    os.remove(os.path.splitext(out)[0] + ".json")
    scn = load_json(scene)
    film = scn.get("film", {})
    return meta["scene_hash"], (int(film.get("width", 128)), int(film.get("height", 128)))


def file_digest(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()[:12]


class ReferenceCache:
    """Analytic references keyed by (scene hash, resolution, reference binary): a changed scene,
    size or reference program never reuses a stale image. A refusal (exit 2: unsupported scene)
    is cached too, as a .refused file holding the message."""

    def __init__(self, runner, cache_dir, threads):
        self.runner = runner
        self.threads = threads
        self.dir = cache_dir
        os.makedirs(cache_dir, exist_ok=True)
        exe = runner.require("penumbra-reference")
        self.version = file_digest(exe)

    def key(self, scene_hash, res):
        return "ref_%s_%s_%s" % (scene_hash, res_arg(res), self.version)

    def get(self, scene, scene_hash, res):
        """Returns {"status": "ok"|"unavailable", "path", "classes", "visible", "cached",
        "seconds", "message"}; "classes" is the pixel-class map (reference --classes) beside the
        image, "visible" the visible-fraction map (reference --visible-fraction)."""
        base = os.path.join(self.dir, self.key(scene_hash, res))
        path, refused, classes = base + ".exr", base + ".refused", base + ".classes.exr"
        visible = base + ".visible.exr"
        if os.path.exists(path) and os.path.exists(classes) and os.path.exists(visible):
            return {"status": "ok", "path": path, "classes": classes, "visible": visible, "cached": True,
                    "seconds": None, "message": None}
        if os.path.exists(refused):
            with open(refused) as f:
                msg = f.read().strip()
            return {"status": "unavailable", "path": None, "cached": True, "seconds": None, "message": msg}
        # Written in the cache directory under a temporary name, then renamed: two validate runs
        # sharing the cache never see half a reference.
        fd, tmp = tempfile.mkstemp(prefix=".tmp_", suffix=".exr", dir=self.dir)
        os.close(fd)
        tmp_cls, tmp_vis = tmp[:-4] + ".classes.exr", tmp[:-4] + ".visible.exr"
        args = [self.runner.exe("penumbra-reference"), scene, "-o", tmp, "--resolution", res_arg(res),
                "--threads", str(self.threads), "--quiet", "--classes", tmp_cls, "--visible-fraction", tmp_vis]
        rc, _, err, dt = self.runner.run(args, expect=None)
        if rc == 0:
            os.replace(tmp_cls, classes)   # the maps first: the image marks a complete entry
            os.replace(tmp_vis, visible)
            os.replace(tmp, path)
            meta = os.path.splitext(tmp)[0] + ".json"
            if os.path.exists(meta):
                os.remove(meta)
            return {"status": "ok", "path": path, "classes": classes, "visible": visible, "cached": False,
                    "seconds": dt, "message": None}
        for t in (tmp, tmp_cls, tmp_vis):
            if os.path.exists(t):
                os.remove(t)
        msg = err.strip().splitlines()[-1] if err.strip() else "exit %d" % rc
        if rc == 2:
            with open(refused, "w") as f:
                f.write(msg + "\n")
            return {"status": "unavailable", "path": None, "cached": False, "seconds": dt, "message": msg}
        raise StepError("penumbra reference %s exited %d: %s" % (scene, rc, msg))


def compare(runner, ref, test, json_out, strip=None, mode="analytic", batch=None, test_var=None,
            extra=(), classes=None):
    """penumbra compare; returns (exit status, report). Exit 1 (a gate failed) and 2 (bad input)
    are results, not errors: both come back with the report compare wrote."""
    args = [runner.exe("penumbra-compare"), "--mode", mode, ref]
    if batch:
        args += ["--test-batch"] + list(batch)
    else:
        args.append(test)
    if test_var:
        args += ["--test-var", test_var]
    if classes:
        args += ["--classes", classes]
    args += ["--json", json_out, "--quiet", "--threads", str(runner.threads)]
    if strip:
        args += ["--strip", strip]
    args += list(extra)
    rc, out, err, _ = runner.run(args, expect=(0, 1, 2))
    if not os.path.exists(json_out):
        raise StepError("penumbra compare wrote no report (exit %d): %s" % (rc, err.strip()))
    rep = load_json(json_out)
    if rc == 2 and "error" not in rep:
        rep["error"] = err.strip()
    return rc, rep


def remove_render(exr):
    for p in (exr, os.path.splitext(exr)[0] + ".json"):
        if os.path.exists(p):
            os.remove(p)


def copy_into(src, dst_dir, name=None):
    dst = os.path.join(dst_dir, name or os.path.basename(src))
    shutil.copyfile(src, dst)
    return dst
