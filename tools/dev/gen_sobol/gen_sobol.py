#!/usr/bin/python3
"""gen_sobol.py - writes the Sobol direction numbers penumbra compiles in, at build time.

The Joe-Kuo direction numbers ("new-joe-kuo-6.21201", S. Joe and F. Y. Kuo, "Constructing Sobol
sequences with better two-dimensional projections", SIAM J. Sci. Comput. 30, 2008) ship with
Debian's python3-scipy as scipy/stats/_sobol_direction_numbers.npz: arrays `poly` (the primitive
polynomial of each dimension, leading and trailing 1 bits included, so degree s = bit_length - 1)
and `vinit` (the initial m_1..m_s). We expand them here with the Bratley-Fox recurrence
    m_j = 2 a_1 m_{j-1} ^ 4 a_2 m_{j-2} ^ ... ^ 2^(s-1) a_(s-1) m_(j-s+1) ^ 2^s m_(j-s) ^ m_(j-s)
into 32 direction integers v_j = m_j << (32 - j) per dimension (dimension 0 is van der Corput,
m_j = 1), rather than copying any table into the repository.

Outputs (both in the build tree, never committed):
  <out>/pn_sobol_table.h     static const uint32_t pn_sobol_matrix[DIMS][32] for src/sampling/lowdisc.c
  <out>/pn_sobol_expected.h  the first points of the unscrambled sequence as computed by
                             scipy.stats.qmc.Sobol (an independent implementation, Gray-code order)
                             for tests/unit/test_lowdisc.c; omitted checks if scipy is missing.
Before writing, the expanded table is cross-checked against scipy's own generator: the build fails
if they disagree on any of the checked points.
"""
import argparse
import os
import sys

import numpy as np

BITS = 32


def direction_integers(poly, vinit, dims):
    table = np.zeros((dims, BITS), dtype=np.uint64)
    for d in range(dims):
        p = int(poly[d])
        s = p.bit_length() - 1
        m = [0] * (BITS + 1)  # 1-based m_j
        if s == 0:
            for j in range(1, BITS + 1):
                m[j] = 1
        else:
            for j in range(1, s + 1):
                m[j] = int(vinit[d][j - 1])
            for j in range(s + 1, BITS + 1):
                v = m[j - s] ^ (m[j - s] << s)
                for k in range(1, s):
                    if (p >> (s - k)) & 1:
                        v ^= m[j - k] << k
                m[j] = v
        for j in range(1, BITS + 1):
            if m[j] % 2 == 0 or m[j] >= (1 << j):
                sys.exit(f"gen_sobol: dimension {d}: m_{j} = {m[j]} is not odd and < 2^{j}")
            table[d][j - 1] = m[j] << (BITS - j)
    return table


def points_from_table(table, n, dims):
    """Gray-code order, as scipy and Joe-Kuo's sobol.cc: point i uses the bits of i ^ (i >> 1)."""
    out = np.zeros((n, dims), dtype=np.uint64)
    for i in range(n):
        g = i ^ (i >> 1)
        for d in range(dims):
            x = 0
            b = 0
            gg = g
            while gg:
                if gg & 1:
                    x ^= int(table[d][b])
                gg >>= 1
                b += 1
            out[i][d] = x
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--npz", required=True)
    ap.add_argument("--dims", type=int, default=1024)
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--expected-points", type=int, default=256)
    ap.add_argument("--expected-dims", type=int, default=16)
    args = ap.parse_args()

    data = np.load(args.npz)
    poly, vinit = data["poly"], data["vinit"]
    if args.dims > len(poly):
        sys.exit(f"gen_sobol: {args.npz}: only {len(poly)} dimensions, {args.dims} requested")
    table = direction_integers(poly, vinit, args.dims)

    os.makedirs(args.out, exist_ok=True)
    expected = None
    try:
        from scipy.stats import qmc
    except ImportError:
        qmc = None
    if qmc is not None:
        n, ed = args.expected_points, min(args.expected_dims, args.dims)
        ref = qmc.Sobol(d=ed, scramble=False).random(n)
        ours = points_from_table(table, n, ed).astype(np.float64) / 2.0**BITS
        if not np.array_equal(ref, ours):
            bad = np.argwhere(ref != ours)[0]
            sys.exit(f"gen_sobol: table disagrees with scipy.stats.qmc.Sobol at point {bad[0]}, "
                     f"dimension {bad[1]}: {ours[bad[0]][bad[1]]} vs {ref[bad[0]][bad[1]]}")
        # A deeper check of the high bits (indices near 2^16) in a few dimensions.
        eng = qmc.Sobol(d=ed, scramble=False, bits=32)
        eng.fast_forward(65530)
        deep = eng.random(12)
        mine = np.zeros_like(deep)
        for k in range(12):
            i = 65530 + k
            g = i ^ (i >> 1)
            for d in range(ed):
                x, b, gg = 0, 0, g
                while gg:
                    if gg & 1:
                        x ^= int(table[d][b])
                    gg >>= 1
                    b += 1
                mine[k][d] = x / 2.0**BITS
        if not np.array_equal(deep, mine):
            sys.exit("gen_sobol: table disagrees with scipy.stats.qmc.Sobol near index 2^16")
        expected = ref

    tmp = os.path.join(args.out, "pn_sobol_table.h.tmp")
    with open(tmp, "w") as f:
        f.write("/* Generated by tools/dev/gen_sobol/gen_sobol.py from scipy's copy of the Joe-Kuo\n"
                " * direction numbers (new-joe-kuo-6.21201). Do not edit, do not commit. */\n")
        f.write("#include <stdint.h>\n")
        f.write(f"#define PN_SOBOL_DIMS {args.dims}\n#define PN_SOBOL_BITS {BITS}\n")
        f.write(f"static const uint32_t pn_sobol_matrix[{args.dims}][{BITS}] = {{\n")
        for d in range(args.dims):
            f.write("{" + ",".join(f"0x{int(v):08x}u" for v in table[d]) + "},\n")
        f.write("};\n")
    os.replace(tmp, os.path.join(args.out, "pn_sobol_table.h"))

    tmp = os.path.join(args.out, "pn_sobol_expected.h.tmp")
    with open(tmp, "w") as f:
        f.write("/* Generated by tools/dev/gen_sobol/gen_sobol.py: the first points of the unscrambled\n"
                " * Sobol sequence computed by scipy.stats.qmc.Sobol (independent of penumbra's\n"
                " * code), for tests. Do not edit, do not commit. */\n")
        if expected is None:
            f.write("#define PN_SOBOL_EXPECTED_N 0\n#define PN_SOBOL_EXPECTED_DIMS 0\n")
            f.write("static const double pn_sobol_expected[1][1] = {{0}};\n")
        else:
            n, ed = expected.shape
            f.write(f"#define PN_SOBOL_EXPECTED_N {n}\n#define PN_SOBOL_EXPECTED_DIMS {ed}\n")
            f.write(f"static const double pn_sobol_expected[{n}][{ed}] = {{\n")
            for row in expected:
                f.write("{" + ",".join(repr(float(x)) for x in row) + "},\n")
            f.write("};\n")
    os.replace(tmp, os.path.join(args.out, "pn_sobol_expected.h"))


if __name__ == "__main__":
    main()
