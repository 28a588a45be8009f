#!/usr/bin/env bash
# mpirun -n N penumbra render|reference gives the files one process gives, byte for byte, for
# N = 1, 2, 3 (3 oversubscribes this 2-core machine) and thread counts 1 and 2 per rank:
# images (EXR, PNG; one with --replicates), probes, references (image with its class map, and probes).
# Usage: test_mpi_identity.sh BIN_DIR SOURCE_DIR MPIRUN
BIN=$1 SRC=$2 MPIRUN=$3
. "$(dirname "$0")/common.sh"
S=$SRC/scenes/soft_shadow.json
S2=$SRC/scenes/two_lights.json
make_probes "$T/probes.txt"
# run DIR ARGS...: in DIR, so that the outputs' relative names (recorded in the EXR) are equal.
run() { local d=$1; shift; mkdir -p "$d" && (cd "$d" && "$@") >"$d.log" 2>&1; }
R_IMG=(render "$S" -o img.exr --png img.png --resolution 120x72 --spp 3 --shadow-rays 4 --quiet)
R_IMG2=(render "$S2" -o img2.exr --resolution 40x56 --spp 1 --shadow-rays 16 --light-sampling mis --pattern sobol --replicates 3 --quiet)
R_PRB=(render "$S" --probes "$T/probes.txt" -o prb.csv --spp 4 --shadow-rays 8 --quiet)
F_REF=(reference "$S" -o ref.exr --resolution 40x24 --quiet --json ref.json --classes cls.exr)
F_RPR=(reference "$S2" --probes "$T/probes.txt" -o rprb.csv --quiet)
for th in 1 2; do
  run "$T/one$th" "$BIN/penumbra" "${R_IMG[@]}" --threads $th || bad "one process, image: $(cat "$T/one$th.log")"
  run "$T/one$th" "$BIN/penumbra" "${R_IMG2[@]}" --threads $th || bad "one process, image 2"
  run "$T/one$th" "$BIN/penumbra" "${R_PRB[@]}" --threads $th || bad "one process, probes"
  run "$T/one$th" "$BIN/penumbra" "${F_REF[@]}" --threads $th || bad "one process, reference"
  run "$T/one$th" "$BIN/penumbra" "${F_RPR[@]}" --threads $th || bad "one process, reference probes"
done
for n in 1 2 3; do
  for th in 1 2; do
    [ $n -eq 1 ] && [ $th -eq 1 ] && continue
    d=$T/mpi$n-$th
    run "$d" "${MPI[@]}" -n $n "$BIN/penumbra" "${R_IMG[@]}" --threads $th || bad "n=$n t=$th image: $(cat "$d.log")"
    run "$d" "${MPI[@]}" -n $n "$BIN/penumbra" "${R_IMG2[@]}" --threads $th || bad "n=$n t=$th image 2: $(cat "$d.log")"
    run "$d" "${MPI[@]}" -n $n "$BIN/penumbra" "${R_PRB[@]}" --threads $th || bad "n=$n t=$th probes: $(cat "$d.log")"
    run "$d" "${MPI[@]}" -n $n "$BIN/penumbra" "${F_REF[@]}" --threads $th || bad "n=$n t=$th reference: $(cat "$d.log")"
    run "$d" "${MPI[@]}" -n $n "$BIN/penumbra" "${F_RPR[@]}" --threads $th || bad "n=$n t=$th reference probes"
    # Same command line: the same bytes. The other thread count: the same pixels (the EXR
    # records the command line, --threads included).
    for f in img.exr img.png img2.exr prb.csv ref.exr cls.exr rprb.csv; do
      cmp -s "$T/one$th/$f" "$d/$f" && ok || bad "n=$n threads=$th: $f differs from one process's"
    done
    o=$((3 - th))
    for f in img.exr img2.exr; do
      same_pixels "$T/one$o/$f" "$d/$f" && ok || bad "n=$n threads=$th: $f pixels differ from one process at $o threads"
    done
    cmp -s "$T/one$o/prb.csv" "$d/prb.csv" && ok || bad "n=$n threads=$th: probes differ from $o threads"
    # The metadata says how the run was shared, and its counts are the whole run's.
    /usr/bin/python3 - "$d/img.json" "$T/one$th/img.json" "$d/ref.json" $n $th <<'PY' && ok || bad "n=$n: metadata"
import json, sys
m, one, ref = (json.load(open(p)) for p in sys.argv[1:4])
n, th = int(sys.argv[4]), int(sys.argv[5])
d = m["distributed"]
assert d["ranks"] == n and d["threads"] == [th] * n, d
assert len(d["rank_seconds"]) == n and all(s > 0 for s in d["rank_seconds"]), d
assert sum(d["rank_items"]) == m["tiles_total"] == m["tiles_done"], d
for k in ["eye_rays", "shadow_rays", "solid_angle_fallbacks", "solid_angle_switched_points", "mean_relative_variance",
          "pixels_done", "partial", "non_finite_samples", "scene_hash", "options", "command"]:
    assert m[k] == one[k], (k, m[k], one[k])
r = ref["distributed"]
assert r["ranks"] == n and sum(r["rank_items"]) == 40 * 24 and ref["stats"]["points"] == 40 * 24, (r, ref["stats"])
PY
  done
done
# The static split (no hand-out) gives the same bytes too.
d=$T/static3
run "$d" "${MPI[@]}" -n 3 "$BIN/penumbra" "${R_IMG2[@]}" --threads 1 --mpi-schedule static || bad "static: $(cat "$d.log")"
run "$d" "${MPI[@]}" -n 3 "$BIN/penumbra" "${F_REF[@]}" --threads 1 --mpi-schedule static || bad "static reference"
for f in img2.exr ref.exr; do cmp -s "$T/one1/$f" "$d/$f" && ok || bad "static split: $f differs from one process's"; done
# Under mpirun, work reached more than one rank (a run where rank 0 did everything would pass
# the checks above without testing the gather): the 3-rank probe run of 5 blocks and the
# reference of 960 points spread.
/usr/bin/python3 - "$T/mpi3-1/ref.json" <<'PY' && ok || bad "3 ranks: the reference's points went to one rank only"
import json, sys
d = json.load(open(sys.argv[1]))["distributed"]
assert sum(1 for k in d["rank_items"] if k > 0) >= 2, d
PY
finish
