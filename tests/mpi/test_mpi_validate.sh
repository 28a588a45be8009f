#!/usr/bin/env bash
# penumbra validate under mpirun (3 ranks): the steps spread over the ranks and the report is
# the single-process one but for times, the output path and how it was spread - every
# statistic and verdict equal; also for a planted 1 % bias, which both must fail alike.
# Usage: test_mpi_validate.sh BIN_DIR SOURCE_DIR MPIRUN
BIN=$1 SRC=$2 MPIRUN=$3
. "$(dirname "$0")/common.sh"
# The POV-Ray cross-check starts penumbra itself (not through validate's runner): under mpirun
# that once ran a render as a second "rank 0", which failed; it stays in the first pair.
A=(soft_shadow --budget quick --estimators area,solid-angle --patterns independent,stratified
   --skip experiment,convergence --resolution 32x32 --quiet --jobs 1 --threads 1 --cache "$T/cache")
NOPOV=(--skip experiment,convergence,povray)
# same_report ONE MPI: equal but for the keys a run's timing and place change.
same_report() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
# "cached": the second run finds the first one's reference in the shared cache; render_s and
# process_wall_s are the Cycles peer's timings.
VOLATILE = {"wall_seconds", "cpu_seconds", "efficiency", "seconds", "pov_seconds", "created", "command", "jobs",
            "distributed", "cached", "render_s", "process_wall_s"}
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if k not in VOLATILE}
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o
def diff(x, y, path=""):
    if isinstance(x, dict) and isinstance(y, dict) and x.keys() == y.keys():
        return [d for k in x for d in diff(x[k], y[k], path + "/" + k)]
    if isinstance(x, list) and isinstance(y, list) and len(x) == len(y):
        return [d for i, (u, v) in enumerate(zip(x, y)) for d in diff(u, v, "%s[%d]" % (path, i))]
    return [] if x == y else [path]
bad = diff(strip(a), strip(b))
assert not bad, bad[:5]
assert len(a["scenes"][0]["configs"]) >= 4, len(a["scenes"][0]["configs"])
d = b["distributed"]
assert d["ranks"] == 3 and sum(1 for n in d["rank_commands"] if n > 0) >= 2, d
assert "distributed" not in a
PY
}
"$BIN/penumbra" validate "${A[@]}" --out "$T/one" >"$T/one.log" 2>&1
rc1=$?
(cd "$T" && "${MPI[@]}" -n 3 "$BIN/penumbra" validate "${A[@]}" --out "$T/mpi") >"$T/mpi.log" 2>&1
rc3=$?
{ [ $rc1 -eq 0 ] && [ $rc3 -eq 0 ]; } && ok || bad "exit $rc1 (one process), $rc3 (mpirun): $(tail -3 "$T/mpi.log")"
same_report "$T/one/report.json" "$T/mpi/report.json" && ok || bad "reports differ"
/usr/bin/python3 "$SRC/tests/validate/check_report.py" "$T/mpi" "$SRC/docs/report-schema.json" >"$T/schema.log" 2>&1 && ok ||
  bad "schema: $(cat "$T/schema.log")"
# A planted 1 % global bias (the test hook of the renderer): both fail, with the same failures.
PENUMBRA_PLANT_BIAS=scale=1.01 "$BIN/penumbra" validate "${A[@]}" "${NOPOV[@]}" --out "$T/one-b" >"$T/one-b.log" 2>&1
rc1=$?
(cd "$T" && PENUMBRA_PLANT_BIAS=scale=1.01 "${MPI[@]}" -n 3 "$BIN/penumbra" validate "${A[@]}" "${NOPOV[@]}" --out "$T/mpi-b") >"$T/mpi-b.log" 2>&1
rc3=$?
{ [ $rc1 -eq 1 ] && [ $rc3 -eq 1 ]; } && ok || bad "planted bias: exit $rc1 (one process), $rc3 (mpirun), want 1"
same_report "$T/one-b/report.json" "$T/mpi-b/report.json" && ok || bad "planted bias: reports differ"
finish
