#!/bin/sh
# pn_skip.sh - the one rule for a test whose dependency is missing: a skip (exit 77, the tests'
# SKIP_RETURN_CODE, so ctest reports "Skipped", never "Passed") that names what is missing on one
# line, and with CI=true a failure (exit 1): CI installs every dependency (tools/dev/setup-deps.sh).
# pn_skip.h (cmocka tests) and pn_skip.py (Python drivers) apply the same rule.
#
#   pn_skip.sh NAME WHAT               exit as test NAME lacking WHAT (CMake stand-in tests, scripts)
#   pn_skip.sh --wrap NAME WHAT -- CMD...
#                                      run CMD; its exit 77 (its own skip) becomes the same
#                                      skip, or the failure under CI=true; other statuses pass through
#   pn_skip.sh --hidden WHAT           exit 0 when WHAT is listed in PN_TEST_MISSING (a space- or
#                                      comma-separated list: "embree oiiotool"), so a test can be
#                                      run as if WHAT were not installed; else exit 1
ci_true() {
  case $(printf '%s' "${CI:-}" | tr 'A-Z' 'a-z') in 1|true|yes) return 0 ;; esac
  return 1
}
missing() {
  if ci_true; then
    echo "$1: FAILED: missing dependency $2 (CI=true: a skip is a failure)"
    exit 1
  fi
  echo "$1: SKIPPED: missing dependency $2"
  exit 77
}
case ${1:-} in
  --hidden)
    [ $# -eq 2 ] || { echo "usage: pn_skip.sh --hidden WHAT" >&2; exit 2; }
    case " $(printf '%s' "${PN_TEST_MISSING:-}" | tr ',' ' ') " in *" $2 "*) exit 0 ;; esac
    exit 1 ;;
  --wrap)
    [ $# -ge 5 ] && [ "$4" = "--" ] || { echo "usage: pn_skip.sh --wrap NAME WHAT -- CMD..." >&2; exit 2; }
    name=$2 what=$3
    shift 4
    "$@"
    rc=$?
    [ "$rc" -eq 77 ] && missing "$name" "$what"
    exit "$rc" ;;
  *)
    [ $# -eq 2 ] || { echo "usage: pn_skip.sh NAME WHAT" >&2; exit 2; }
    missing "$1" "$2" ;;
esac
