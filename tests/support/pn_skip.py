"""pn_skip.py - a missing test dependency is a skip (exit 77, the tests' SKIP_RETURN_CODE), never
a pass, and with CI=true a failure: the rule of pn_skip.sh, for the Python test drivers."""
import os

SKIP = 77


def ci_true():
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def hidden(what):
    """True when PN_TEST_MISSING lists WHAT: run the test as if WHAT were not installed."""
    return what in os.environ.get("PN_TEST_MISSING", "").replace(",", " ").split()


def missing(name, what):
    """Prints the one-line reason; returns the exit status (77, or 1 with CI=true)."""
    if ci_true():
        print("%s: FAILED: missing dependency %s (CI=true: a skip is a failure)" % (name, what), flush=True)
        return 1
    print("%s: SKIPPED: missing dependency %s" % (name, what), flush=True)
    return SKIP
