/* fuzz_probes.c - fuzz target: the probe file reader (pn_probes_parse).
 *
 * Input: the bytes of a probe file (not NUL-terminated: the parser takes a length). Checked:
 *   - rejected input: status PN_EXIT_BAD_INPUT (or a runtime error naming memory), a one-line
 *     message starting with the file name, *out NULL and *count 0;
 *   - accepted input: at least one probe, at most PN_MAX_PROBES, every coordinate finite with
 *     magnitude <= 1e12, every normal of unit length. */
#include <math.h>

#include "fuzz_common.h"
#include "penumbra/scene/probes.h"

#define NAME "fuzz.txt"

int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size) {
    /* An exact-size copy, so a read one byte past the end is caught by ASan. */
    char *copy = malloc(size ? size : 1);
    if (!copy) return 0;
    if (size) memcpy(copy, data, size);
    pn_probe *pr = (pn_probe *)copy; /* a non-NULL value the parser must overwrite */
    size_t n = 12345;
    pn_error err = {0};
    if (pn_probes_parse(copy, size, NAME, &pr, &n, &err) != 0) {
        PN_FUZZ_REQUIRE(err.status == PN_EXIT_BAD_INPUT ||
                            (err.status == PN_EXIT_RUNTIME && strstr(err.msg, "memory")), err.msg);
        pn_fuzz_check_message(err.msg, NAME);
        PN_FUZZ_REQUIRE(pr == NULL && n == 0, "output not cleared after an error");
    } else {
        PN_FUZZ_REQUIRE(err.status == 0, err.msg);
        PN_FUZZ_REQUIRE(pr != NULL && n >= 1 && n <= PN_MAX_PROBES, "probe count");
        for (size_t i = 0; i < n; ++i) {
            const double v[6] = {pr[i].p.x, pr[i].p.y, pr[i].p.z, pr[i].n.x, pr[i].n.y, pr[i].n.z};
            for (int k = 0; k < 6; ++k) PN_FUZZ_REQUIRE(isfinite(v[k]) && fabs(v[k]) <= 1e12, "probe value");
            PN_FUZZ_REQUIRE(fabs(pn_length(pr[i].n) - 1.0) < 1e-12, "probe normal not unit");
        }
        free(pr);
    }
    free(copy);
    return 0;
}
