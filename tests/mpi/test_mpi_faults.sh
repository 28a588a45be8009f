#!/usr/bin/env bash
# Faults of a distributed run: a rank killed mid-render, a rank that cannot read the scene, a
# scene, binary or command line that differs between ranks, a rank that stops answering. Each
# ends with a clear line from rank 0, a non-zero exit, no output file and no hang (every mpirun
# runs under `timeout`); --partial-on-interrupt writes a partial image, marked.
# Usage: test_mpi_faults.sh BIN_DIR SOURCE_DIR MPIRUN SKEW_BINARY
BIN=$1 SRC=$2 MPIRUN=$3 SKEW=$4
. "$(dirname "$0")/common.sh"
S=$SRC/scenes/soft_shadow.json
LIMIT=60 # seconds: a run still going after this has hung
# A render of ~3-6 s on this machine, so that a rank can be hit mid-render.
LONG=(render s.json -o o.exr --resolution 512x512 --spp 64 --quiet --threads 1)
SHORT=(render s.json -o o.exr --resolution 32x32 --spp 2 --quiet --threads 1)
for r in 0 1 2; do mkdir -p "$T/d$r" && cp "$S" "$T/d$r/s.json"; done
no_outputs() { ! ls -A "$1" | grep -qv '^s.json$'; } # nothing but the scene: no file, no temp file
clean() { find "$T"/d[012] -mindepth 1 ! -name s.json -delete; } # each case starts from the scenes alone

# expect_fail NAME REGEX -- mpirun args...: non-zero exit, rank 0's line matching REGEX, no output.
expect_fail() {
  local name=$1 re=$2
  shift 3
  clean
  (cd "$T/d0" && timeout $LIMIT "$@") >"$T/out" 2>"$T/err"
  local rc=$?
  if [ $rc -eq 0 ] || [ $rc -eq 124 ]; then bad "$name: exit $rc (124: hung); stderr: $(cat "$T/err")"; return; fi
  grep -Eq -- "^penumbra render: $re" "$T/err" || { bad "$name: no line /$re/ from rank 0 in: $(cat "$T/err")"; return; }
  [ "$(grep -c '^penumbra' "$T/err")" -eq 1 ] || { bad "$name: not one line of ours: $(grep '^penumbra' "$T/err")"; return; }
  for r in 0 1 2; do no_outputs "$T/d$r" || { bad "$name: files left in d$r: $(ls -A "$T/d$r")"; return; }; done
  ok
}

# A rank that cannot read the scene (missing in its working directory).
rm "$T/d1/s.json"
expect_fail "unreadable scene" "rank 1: s\.json: cannot open" -- \
  "${MPI[@]}" -n 1 -wdir "$T/d0" "$BIN/penumbra" "${SHORT[@]}" : -n 1 -wdir "$T/d1" "$BIN/penumbra" "${SHORT[@]}"
cp "$S" "$T/d1/s.json"
# A rank whose scene differs (another light radiance).
/usr/bin/python3 -c "
import json, sys
s = json.load(open(sys.argv[1])); s['lights'][0]['radiance'] = [2 * v for v in s['lights'][0]['radiance']]
json.dump(s, open(sys.argv[2], 'w'))" "$S" "$T/d2/s.json"
expect_fail "scene hash" "rank 2 differs from rank 0 in the scene: '[0-9a-f]{16}' vs '[0-9a-f]{16}'" -- \
  "${MPI[@]}" -n 2 -wdir "$T/d0" "$BIN/penumbra" "${SHORT[@]}" : -n 1 -wdir "$T/d2" "$BIN/penumbra" "${SHORT[@]}"
cp "$S" "$T/d2/s.json"
# A rank of another build (the test binary that reports another version).
expect_fail "binary" "rank 1 differs from rank 0 in the binary and command line: 'penumbra [^ ]*-skew" -- \
  "${MPI[@]}" -n 1 -wdir "$T/d0" "$BIN/penumbra" "${SHORT[@]}" : -n 1 -wdir "$T/d1" "$SKEW" "${SHORT[@]}"
# A rank given other options (MPMD launch).
expect_fail "command line" "rank 1 differs from rank 0 in the binary and command line" -- \
  "${MPI[@]}" -n 1 -wdir "$T/d0" "$BIN/penumbra" "${SHORT[@]}" : -n 1 -wdir "$T/d1" "$BIN/penumbra" "${SHORT[@]}" --seed 7
# The reference too.
rm "$T/d1/s.json"
clean
(cd "$T/d0" && timeout $LIMIT "${MPI[@]}" -n 1 -wdir "$T/d0" "$BIN/penumbra" reference s.json -o r.exr --resolution 16x16 --quiet \
  : -n 1 -wdir "$T/d1" "$BIN/penumbra" reference s.json -o r.exr --resolution 16x16 --quiet) >"$T/out" 2>"$T/err"
rc=$?
{ [ $rc -ne 0 ] && [ $rc -ne 124 ] && grep -q "^penumbra reference: rank 1: s.json: cannot open" "$T/err" && no_outputs "$T/d0"; } && ok ||
  bad "reference, unreadable scene on rank 1: exit $rc: $(cat "$T/err")"
cp "$S" "$T/d1/s.json"

# start_long ARGS...: the long render of 3 ranks in the background; waits until rank 0 has
# begun its outputs (the temp files exist: every rank has checked in and the loop runs).
start_long() {
  clean
  local mca=()
  if [ "${1:-}" = --slow-kill ]; then mca=(--mca odls_base_sigkill_timeout 10); shift; fi
  (cd "$T/d0" && exec timeout $LIMIT "${MPI[@]}" "${mca[@]}" -n 3 "$BIN/penumbra" "${LONG[@]}" "$@") >"$T/out" 2>"$T/err" &
  TP=$!
  for _ in $(seq 200); do ls -A "$T/d0" | grep -q '^\.o\.exr\.' && break; sleep 0.05; done
  sleep 0.5
  MP=$(pgrep -P $TP mpirun || pgrep -P $TP)
}

# A rank killed mid-render: mpirun ends the others (SIGTERM, then SIGKILL after
# odls_base_sigkill_timeout, 1 s by default: on this shared 2-core machine, at a load of 12,
# rank 0 was once not scheduled within that second, and SIGKILL leaves its hidden temp files;
# 10 s here); rank 0 says so and leaves nothing.
start_long --slow-kill
p=$(rank_pid "$MP" 1)
[ -n "$p" ] && kill -9 "$p"
wait $TP
rc=$?
{ [ $rc -ne 0 ] && [ $rc -ne 124 ] && grep -q "^penumbra render: stopped by a signal" "$T/err" && no_outputs "$T/d0"; } && ok ||
  bad "killed rank: exit $rc, files: $(ls -A "$T/d0"), stderr: $(cat "$T/err")"
# A rank that stops answering (SIGSTOP): rank 0 gives up after --mpi-timeout.
start_long --mpi-timeout 2
p=$(rank_pid "$MP" 2)
[ -n "$p" ] && kill -STOP "$p"
wait $TP
rc=$?
{ [ $rc -ne 0 ] && [ $rc -ne 124 ] && grep -q "^penumbra render: rank 2 gave no sign of life for [0-9]* s" "$T/err" && no_outputs "$T/d0"; } && ok ||
  bad "stopped rank: exit $rc, files: $(ls -A "$T/d0"), stderr: $(cat "$T/err")"
[ -n "$p" ] && kill -CONT "$p" 2>/dev/null
# --partial-on-interrupt: SIGINT to mpirun (which sends SIGTERM to every rank) writes the
# tiles finished so far, marked partial, and exits non-zero.
start_long --partial-on-interrupt
kill -INT "$MP"
wait $TP
rc=$?
/usr/bin/python3 - "$T/d0/o.json" <<'PY' && [ $rc -ne 0 ] && [ $rc -ne 124 ] && grep -q "PARTIAL" "$T/err" && ok || bad "partial: exit $rc: $(cat "$T/err")"
import json, sys
m = json.load(open(sys.argv[1]))
assert m["partial"] is True and 0 < m["tiles_done"] < m["tiles_total"], m
PY
finish
