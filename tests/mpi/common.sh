# common.sh - shared by the MPI tests: the launcher, temp dir, pass/fail counters, rank pids.
# Sourced with BIN (the directory of penumbra), SRC (the source tree) and MPIRUN set.
set -u
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# No core binding: a run of 2 ranks x 2 threads must not pin both threads of a rank on one CPU.
MPI=("$MPIRUN" --oversubscribe --bind-to none)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
finish() {
  echo "$pass passed, $fail failed"
  [ "$fail" -eq 0 ]
}
# The pid of rank R among mpirun's children (Open MPI starts local ranks as its children).
rank_pid() {
  local mp=$1 r=$2 p
  for p in $(pgrep -P "$mp"); do
    if tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$r"; then echo "$p"; return; fi
  done
}
# 300 probes over the soft-shadow floor (5 blocks of 64, so that every rank gets some).
make_probes() {
  /usr/bin/python3 -c "
for i in range(300):
    print(-1.9 + 3.8 * (i % 20) / 19, -1.9 + 3.8 * (i // 20) / 14, 0, 0, 0, 1)" >"$1"
}
# Pixels of two EXR files (every channel, as bits) are the same.
same_pixels() { /usr/bin/python3 "$(dirname "${BASH_SOURCE[0]}")/same_pixels.py" "$1" "$2"; }
