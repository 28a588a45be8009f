#!/usr/bin/env bash
# replay_ring.sh FUZZ_BINARY RING_DIR: replays the inputs a fuzz_oiio run kept with
# PN_FUZZ_RING=RING_DIR (fuzz_oiio.cpp), oldest first, all in one process, so that a heap
# corruption which an earlier input caused and a later one tripped over happens again (the ring
# keeps the last 8192 inputs, named by their number). Exit status: the binary's (0 = every input
# read cleanly).
# To find the writer: bisect the printed list (replay a prefix ending at the input that failed,
# then that input alone).
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: replay_ring.sh FUZZ_BINARY RING_DIR" >&2; exit 2; }
bin=$1 dir=$2
[ -x "$bin" ] || { echo "replay_ring.sh: $bin: not an executable" >&2; exit 2; }
[ -d "$dir" ] || { echo "replay_ring.sh: $dir: no such directory" >&2; exit 2; }
mapfile -t files < <(ls "$dir" | grep -E '^[0-9]{10}\.' | sort | sed "s|^|$dir/|")
[ ${#files[@]} -gt 0 ] || { echo "replay_ring.sh: $dir is empty" >&2; exit 2; }
echo "replay_ring.sh: ${#files[@]} inputs, ${files[0]} .. ${files[${#files[@]}-1]}" >&2
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}
exec "$bin" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 "${files[@]}"
