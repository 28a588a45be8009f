#!/usr/bin/env bash
# CLI contract of `penumbra render`: outputs, metadata, exit statuses and one-line errors.
# Usage: test_render_cli.sh PENUMBRA_BINARY SOURCE_DIR
set -u
BIN=$1
SRC=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
SKIP_SH=$(dirname "$0")/../support/pn_skip.sh
no_compare=false
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

# expect STATUS REGEX -- command...: exit status and a stderr line matching REGEX.
expect() {
  local want=$1 re=$2
  shift 3
  "$@" >"$T/out" 2>"$T/err"
  local got=$?
  if [ "$got" -ne "$want" ]; then bad "$* -> exit $got, want $want; stderr: $(cat "$T/err")"; return; fi
  if [ -n "$re" ] && ! grep -Eq -- "$re" "$T/err"; then bad "$* -> stderr '$(cat "$T/err")' does not match /$re/"; return; fi
  if [ "$want" -ne 0 ] && [ "$(grep -c . "$T/err")" -ne 1 ]; then bad "$* -> error is not one line: $(cat "$T/err")"; return; fi
  ok
}

S=$SRC/scenes/soft_shadow.json
# Outputs: EXR, JSON metadata next to it, PNG.
expect 0 "" -- "$BIN" render "$S" -o "$T/a.exr" --png "$T/a.png" --quiet --resolution 32x24 --spp 2 --shadow-rays 4
for f in a.exr a.json a.png; do [ -s "$T/$f" ] && ok || bad "missing output $f"; done
/usr/bin/python3 - "$T/a.json" "$S" "$T" <<'PY' && ok || bad "metadata keys"
import json, sys
m = json.load(open(sys.argv[1]))
need = ["scene_hash", "command", "options", "threads", "wall_seconds", "cpu_seconds", "eye_rays",
        "shadow_rays", "samples_per_second", "mean_relative_variance", "efficiency", "variance_estimator"]
missing = [k for k in need if k not in m]
assert not missing, missing
o = m["options"]
assert o["spp"] == 2 and o["shadow_rays"] == 4 and o["width"] == 32 and o["height"] == 24, o
assert m["eye_rays"] == 32 * 24 * 2, m["eye_rays"]
assert m["shadow_rays"] <= 32 * 24 * 2 * 4
# The command line as given, in order (argv[0] recorded as "penumbra").
want = "penumbra render %s -o %s/a.exr --png %s/a.png --quiet --resolution 32x24 --spp 2 --shadow-rays 4" % (
    sys.argv[2], sys.argv[3], sys.argv[3])
assert m["command"] == want, (m["command"], want)
PY
grep -q 'render .*soft_shadow.json -o' "$T/a.json" && ok || bad "command line not recorded in order"
# --json elsewhere.
expect 0 "" -- "$BIN" render "$S" -o "$T/b.exr" --json "$T/meta.json" --quiet --resolution 8x8
[ -s "$T/meta.json" ] && [ ! -e "$T/b.json" ] && ok || bad "--json path not honoured"

# Probe mode: exact CSV header, one row per probe.
printf '# probes\n0 0 0 0 0 1\n0.5, 0.5, 0, 0, 0, 1\n' >"$T/p.txt"
expect 0 "" -- "$BIN" render "$S" --probes "$T/p.txt" -o "$T/p.csv" --quiet
[ "$(head -1 "$T/p.csv")" = "x,y,z,nx,ny,nz,E_r,E_g,E_b,stderr_r,stderr_g,stderr_b" ] && ok || bad "probe CSV header"
[ "$(wc -l <"$T/p.csv")" -eq 3 ] && ok || bad "probe CSV rows"

# Planted bias (PENUMBRA_PLANT_BIAS): announced, recorded, and it really scales the estimate.
PENUMBRA_PLANT_BIAS=scale=1.5 "$BIN" render "$S" --probes "$T/p.txt" -o "$T/pb.csv" 2>"$T/err"
grep -q "WARNING: planted bias active" "$T/err" && grep -q '"planted_bias": "scale=1.5"' "$T/pb.json" && ok || bad "planted bias not announced/recorded"
/usr/bin/python3 -c "
import csv,sys
a=list(csv.DictReader(open('$T/p.csv'))); b=list(csv.DictReader(open('$T/pb.csv')))
r=[float(y['E_r'])/float(x['E_r']) for x,y in zip(a,b) if float(x['E_r'])>0]
sys.exit(0 if r and all(abs(q-1.5)<1e-12 for q in r) else 1)" && ok || bad "planted bias scale=1.5 did not scale the probes"
grep -q planted_bias "$T/p.json" && bad "metadata names a planted bias without one" || ok
expect 2 "PENUMBRA_PLANT_BIAS: unknown item 'bogus'" -- env PENUMBRA_PLANT_BIAS=bogus "$BIN" render "$S" -o "$T/x.exr"

# Bad options: exit 2, one line naming the option.
expect 2 "usage|missing SCENE" -- "$BIN" render
expect 2 "unknown option '--sp'" -- "$BIN" render "$S" -o "$T/x.exr" --sp 3
expect 2 "--spp: must be in \[1, 1048576\], got 0" -- "$BIN" render "$S" -o "$T/x.exr" --spp 0
expect 2 "--spp: expected an integer, got '4x'" -- "$BIN" render "$S" -o "$T/x.exr" --spp 4x
expect 2 "--shadow-rays: must be in" -- "$BIN" render "$S" -o "$T/x.exr" --shadow-rays 99999999
expect 2 "--pattern: unknown value 'sobel'" -- "$BIN" render "$S" -o "$T/x.exr" --pattern sobel
expect 2 "--light-sampling: unknown value" -- "$BIN" render "$S" -o "$T/x.exr" --light-sampling areas
expect 2 "--seed: must be a non-negative integer" -- "$BIN" render "$S" -o "$T/x.exr" --seed -1
expect 2 "--resolution: .*exceeds" -- "$BIN" render "$S" -o "$T/x.exr" --resolution 16384x16384
expect 2 "--resolution width: must be in" -- "$BIN" render "$S" -o "$T/x.exr" --resolution 0x5
expect 2 "--threads: must be in" -- "$BIN" render "$S" -o "$T/x.exr" --threads 0
expect 2 "--exposure: expected a finite number" -- "$BIN" render "$S" -o "$T/x.exr" --exposure nan
expect 2 "--solid-angle-switch: must be in \[1, 1e\+12\], got 0.5" -- "$BIN" render "$S" -o "$T/x.exr" --solid-angle-switch 0.5
expect 2 "--solid-angle-switch: expected a finite number, got 'nan'" -- "$BIN" render "$S" -o "$T/x.exr" --solid-angle-switch nan
expect 2 "--solid-angle-switch: expected a finite number, got 'x'" -- "$BIN" render "$S" -o "$T/x.exr" --solid-angle-switch x
# --solid-angle-switch recorded (options.solid_angle_switch; default when not given) with the
# count of switched shading points (an integer, or null when the render loop does not count).
expect 0 "" -- "$BIN" render "$S" -o "$T/sw.exr" --quiet --resolution 8x8 --light-sampling solid-angle --solid-angle-switch 2.5
expect 0 "" -- "$BIN" render "$S" -o "$T/sd.exr" --quiet --resolution 8x8 --light-sampling solid-angle
/usr/bin/python3 - "$T/sw.json" "$T/sd.json" <<'PY' && ok || bad "solid_angle_switch metadata"
import json, sys
a, d = (json.load(open(p)) for p in sys.argv[1:3])
assert a["options"]["solid_angle_switch"] == 2.5, a["options"]
assert d["options"]["solid_angle_switch"] >= 1.0, d["options"]
for m in (a, d):
    v = m["solid_angle_switched_points"]
    assert v is None or (isinstance(v, int) and 0 <= v <= m["eye_rays"]), v
PY
# --light-sampling projected-solid-angle and --psa-switch: bad values are one-line errors, the
# value in effect is recorded (options.psa_switch, options.light_sampling).
expect 2 "--psa-switch: must be in \[1, 1e\+12\], got 0.5" -- "$BIN" render "$S" -o "$T/x.exr" --psa-switch 0.5
expect 2 "--psa-switch: expected a finite number, got 'nan'" -- "$BIN" render "$S" -o "$T/x.exr" --psa-switch nan
expect 0 "" -- "$BIN" render "$S" -o "$T/psa.exr" --quiet --resolution 8x8 --light-sampling projected-solid-angle --psa-switch 3
expect 0 "" -- "$BIN" render "$S" -o "$T/psd.exr" --quiet --resolution 8x8 --light-sampling projected-solid-angle
/usr/bin/python3 - "$T/psa.json" "$T/psd.json" <<'PY' && ok || bad "psa_switch metadata"
import json, sys
a, d = (json.load(open(p)) for p in sys.argv[1:3])
assert a["options"]["psa_switch"] == 3.0 and d["options"]["psa_switch"] == 1.0, (a["options"], d["options"])
assert a["options"]["light_sampling"] == d["options"]["light_sampling"] == "projected-solid-angle", a["options"]
PY
expect 2 "missing -o" -- "$BIN" render "$S"
expect 2 "unknown command 'rendr'" -- "$BIN" rendr "$S"
# Bad files: the scene path in the message.
expect 2 "nosuch.json: cannot open" -- "$BIN" render "$T/nosuch.json" -o "$T/x.exr"
printf '{"format": "penumbra-scene/1", "camera": {' >"$T/broken.json"
expect 2 "broken.json:1:[0-9]+" -- "$BIN" render "$T/broken.json" -o "$T/x.exr"
expect 2 "nosuch.txt" -- "$BIN" render "$S" --probes "$T/nosuch.txt" -o "$T/x.csv"
# Unwritable output: error, and nothing written (no final file, no temp file).
expect 2 "cannot write" -- "$BIN" render "$S" -o "$T/nodir/x.exr" --quiet --resolution 8x8
[ ! -e "$T/nodir" ] && ok || bad "unwritable output left something"
# All outputs or none: an unwritable PNG (or JSON) path fails before rendering and leaves no EXR.
expect 2 "nodir/p.png: cannot write" -- "$BIN" render "$S" -o "$T/set.exr" --png "$T/nodir/p.png" --quiet --resolution 8x8
[ ! -e "$T/set.exr" ] && [ ! -e "$T/set.json" ] && ok || bad "a failed run left a partial set of outputs"
expect 2 "nodir/m.json: cannot write" -- "$BIN" render "$S" -o "$T/set.exr" --json "$T/nodir/m.json" --quiet --resolution 8x8
[ ! -e "$T/set.exr" ] && ok || bad "a failed run left the EXR without its metadata"
expect 2 "named as two outputs" -- "$BIN" render "$S" -o "$T/same.exr" --json "$T/same.exr" --quiet --resolution 8x8
expect 2 "option --spp needs a value" -- "$BIN" render "$S" -o "$T/x.exr" --spp
expect 2 "missing command" -- "$BIN"
# A failing run leaves an existing output untouched.
cp "$T/a.exr" "$T/keep.exr"
expect 2 "" -- "$BIN" render "$S" -o "$T/a.exr" --spp 0
cmp -s "$T/a.exr" "$T/keep.exr" && ok || bad "existing output changed by a failed run"
[ -z "$(ls -A "$T" | grep '^\.')" ] && ok || bad "temp files left: $(ls -A "$T")"

# ---- non-finite values are counted and reported (test hook PENUMBRA_PLANT_NONFINITE) ----------
/usr/bin/python3 - "$T/a.json" <<'PY' && ok || bad "clean render: non-finite counts or partial flag wrong"
import json, sys
m = json.load(open(sys.argv[1]))
assert m["non_finite_samples"] == 0 and m["non_finite_pixels"] == 0, m
assert m["partial"] is False and m["tiles_done"] == m["tiles_total"] == 4, m
assert m["pixels_done"] == m["pixels_total"] == 32 * 24, m
PY
PENUMBRA_PLANT_NONFINITE=3,2 "$BIN" render "$S" -o "$T/nan.exr" --resolution 32x24 --spp 2 --shadow-rays 4 --quiet 2>"$T/err"
rc=$?
[ "$rc" -eq 0 ] && grep -q 'WARNING: 1 non-finite (NaN/Inf) samples, 1 non-finite pixels (first at pixel (3, 2)) \[planted\]' "$T/err" &&
  ok || bad "planted NaN not reported on stderr (exit $rc): $(cat "$T/err")"
/usr/bin/python3 - "$T/nan.json" <<'PY' && ok || bad "planted NaN not counted in the metadata"
import json, sys
m = json.load(open(sys.argv[1]))
assert m["non_finite_samples"] == 1 and m["non_finite_pixels"] == 1, m
assert m["mean_relative_variance"] is None and m["efficiency"] is None, m
PY
printf '0 0 0 0 0 1\n1 0 0 0 0 1\n' >"$T/p2.txt"
PENUMBRA_PLANT_NONFINITE=1,0 "$BIN" render "$S" --probes "$T/p2.txt" -o "$T/pn.csv" --quiet 2>"$T/err"
grep -q 'WARNING: 1 non-finite (NaN/Inf) probe estimates (first: probe 1)' "$T/err" && grep -q '"non_finite_probes": 1' "$T/pn.json" &&
  ok || bad "planted NaN in probe mode not reported: $(cat "$T/err")"

# ---- --max-memory: refused before any work, nothing written -----------------------------------
expect 2 "needs about 97.0 MiB \(.*image planes 96.0 MiB.*\), more than --max-memory 64.0 MiB" -- \
  "$BIN" render "$S" -o "$T/mm.exr" --resolution 2048x2048 --max-memory 64M --threads 1
[ ! -e "$T/mm.exr" ] && ok || bad "--max-memory refusal wrote an output"
expect 0 "" -- "$BIN" render "$S" -o "$T/mm.exr" --resolution 8x8 --max-memory none --quiet
expect 2 "--max-memory: expected a size" -- "$BIN" render "$S" -o "$T/x.exr" --max-memory lots
for size in 1.5G 8GiB 512MB 2t 4194304; do
  expect 0 "" -- "$BIN" render "$S" -o "$T/mm.exr" --resolution 8x8 --max-memory "$size" --quiet
done
# 2048x2048 x 24 B = 96 MiB of image planes, + 1 MiB for the thread: 96.5M is not enough.
expect 2 "more than --max-memory 96.5 MiB" -- "$BIN" render "$S" -o "$T/mm.exr" --resolution 2048x2048 --max-memory 96.5M --threads 1

# ---- interrupts, with a real signal in the middle of a render ---------------------------------
# start_render NAME ARGS...: a render that would take minutes, in the background; returns once
# its temp output exists (outputs are begun right before the first tile).
start_render() {
  local name=$1; shift
  "$BIN" render "$S" -o "$T/$name.exr" --resolution 64x64 --threads 2 "$@" 2>"$T/$name.err" &
  rpid=$!
  for _ in $(seq 1 600); do
    ls -A "$T" | grep -q "^\.$name\.exr\." && return 0
    kill -0 "$rpid" 2>/dev/null || return 1
    sleep 0.05
  done
  return 1
}
# Without --partial-on-interrupt: no file, one clear line, exit 130.
for sig in INT TERM; do
  if start_render "int$sig" --spp 16384 --shadow-rays 1024; then
    kill -"$sig" "$rpid"; wait "$rpid"; rc=$?
    want="interrupted (SIGINT)"; [ "$sig" = TERM ] && want="terminated (SIGTERM)"
    [ "$rc" -eq 130 ] && grep -qF "penumbra: $want, incomplete output files removed" "$T/int$sig.err" &&
      [ -z "$(ls -A "$T" | grep "int$sig\.\(exr\|json\)")" ] && ok ||
      bad "SIG$sig without --partial-on-interrupt: exit $rc, $(cat "$T/int$sig.err"), files: $(ls -A "$T" | grep "int$sig")"
  else
    bad "SIG$sig test: the render did not start"; wait "$rpid"
  fi
done
# With it: the tiles finished so far, marked partial, exit 130.
for sig in INT TERM; do
  n=part$sig
  # Signalled as soon as it starts: the tiles in progress (one per thread) finish, the rest are
  # never started, whatever the machine's speed (16 tiles, 2 threads).
  if start_render "$n" --spp 256 --shadow-rays 1024 --png "$T/$n.png" --partial-on-interrupt; then
    kill -"$sig" "$rpid"; wait "$rpid"; rc=$?
    [ "$rc" -eq 130 ] && [ "$(grep -c . "$T/$n.err")" -eq 1 ] &&
      grep -Eq "^penumbra render: interrupted \(SIG$sig\): wrote a PARTIAL image .*$n\.exr \([0-9]+ of 16 tiles, [0-9]+ of 4096 pixels; marked penumbra:partial, not comparable\)$" "$T/$n.err" &&
      ok || bad "SIG$sig with --partial-on-interrupt: exit $rc, stderr: $(cat "$T/$n.err")"
    [ -s "$T/$n.exr" ] && [ -s "$T/$n.png" ] && [ -s "$T/$n.json" ] && [ -z "$(ls -A "$T" | grep "^\.$n")" ] && ok ||
      bad "partial outputs missing or temp files left: $(ls -A "$T" | grep "$n")"
    # The image: done tiles finite with finite variance, the rest 0 with variance +inf, no NaN;
    # the counts in the JSON and the header agree with the pixels.
    /usr/bin/python3 - "$T/$n.exr" "$T/$n.json" <<'PY' && ok || bad "partial image content ($sig)"
import json, sys
import numpy as np
import OpenImageIO as oiio
m = json.load(open(sys.argv[2]))
assert m["partial"] is True and m["tiles_total"] == 16 and 0 <= m["tiles_done"] < 16, m
assert m["pixels_total"] == 4096 and m["pixels_done"] == 256 * m["tiles_done"], m
assert m["mean_relative_variance"] is None and m["efficiency"] is None, m
inp = oiio.ImageInput.open(sys.argv[1])
spec = inp.spec()
assert spec.get_string_attribute("penumbra:partial") == "%d of 16 tiles" % m["tiles_done"], spec.get_string_attribute("penumbra:partial")
px = inp.read_image(oiio.FLOAT)
names = list(spec.channelnames)
rgb = px[:, :, [names.index(c) for c in "RGB"]]
var = px[:, :, [names.index("variance." + c) for c in "RGB"]]
assert not np.isnan(px).any()
done = np.isfinite(var).all(axis=2)
assert done.sum() == m["pixels_done"], (done.sum(), m["pixels_done"])
assert (rgb[~done] == 0).all() and np.isposinf(var[~done]).all()
assert np.isfinite(rgb).all()
PY
    if [ -x "$(dirname "$BIN")/penumbra-compare" ] && ! sh "$SKIP_SH" --hidden penumbra-compare; then
      "$BIN" compare "$T/$n.exr" "$T/$n.exr" >/dev/null 2>"$T/cmp.err"; rc=$?
      [ "$rc" -eq 2 ] && grep -q "a partial render (penumbra:partial = " "$T/cmp.err" && ok ||
        bad "compare accepted a partial render: exit $rc, $(cat "$T/cmp.err")"
    else
      no_compare=true
    fi
  else
    bad "SIG$sig partial test: the render did not start"; wait "$rpid"
  fi
done
# A second signal gives up at once: no output. The first signal must find the threads inside
# their first tiles (which take minutes here), so that the render is still finishing them when
# the second arrives: a first signal that came before any tile was claimed ends the render at
# once with a 0-tile partial image (seen under ASan in CI). So the first signal waits a moment
# after the start, and an attempt whose render has already ended is repeated with a longer wait.
dbl_done=false
for wait_s in 0.5 1 2; do
  rm -f "$T"/dbl.*
  if ! start_render dbl --spp 16384 --shadow-rays 1024 --partial-on-interrupt; then
    bad "second-signal test: the render did not start"; wait "$rpid"; dbl_done=true; break
  fi
  sleep "$wait_s"; kill -INT "$rpid"; sleep 0.3
  if ! kill -INT "$rpid" 2>/dev/null; then wait "$rpid"; continue; fi # it had already ended
  wait "$rpid"; rc=$?
  [ "$rc" -eq 130 ] && grep -q "second signal: stopped at once, incomplete output files removed" "$T/dbl.err" &&
    [ -z "$(ls -A "$T" | grep 'dbl\.\(exr\|json\)')" ] && ok ||
    bad "second signal: exit $rc, $(cat "$T/dbl.err"), files: $(ls -A "$T" | grep dbl)"
  dbl_done=true
  break
done
$dbl_done || bad "second-signal test: the render ended before its second signal in 3 attempts: $(cat "$T/dbl.err")"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ] || exit 1
# Without penumbra-compare its check did not run: a skip (exit 77), or a failure with CI=true.
$no_compare && exec sh "$SKIP_SH" cli_render "penumbra-compare (not built next to $BIN)"
exit 0
