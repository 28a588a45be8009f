/* sa_math.h - sine and cosine for loops the compiler vectorises (the block solid-angle samplers,
 * sa_block.h).
 *
 * libm's sin and cos are calls, so a loop that uses them stays scalar. pn_sa_sincos is straight
 * -line code of multiplies, adds, bit operations and selects (no calls, no tables, no integer
 * conversions), so GCC vectorises it at every width that simd.h compiles for, and since it has no
 * fused operations (-ffp-contract=off) every width gives the same bits.
 *
 * Method (fdlibm's, Sun Microsystems 1993, freely redistributable): Cody-Waite reduction
 * r = x - q pi/2 with pi/2 split into a 33-bit head (q pi/2_head is exact for |q| < 2^20) and a
 * tail; q = round(2x/pi) by the 1.5 x 2^52 trick, whose low mantissa bits are q mod 4 (the
 * quadrant, also for negative q); then fdlibm's minimax kernels __kernel_sin (degree 13) and
 * __kernel_cos (degree 14, with the compensated 1 - x^2/2) on |r| <= pi/4, whose approximation
 * error is below 2^-58 relative, and the quadrant's swap and signs.
 *
 * Domain and accuracy: |x| <= 2^20 (the samplers use [-8, 8]); the error against libm (itself
 * within 1 ulp) is at most PN_SA_SINCOS_MAX_ERR = 2^-52 absolute (measured on 2e6 points of
 * [-8, 8] plus multiples of pi/4 and their neighbours: tests/unit/test_sampling.c). Outside the
 * domain the result is wrong, not NaN-safe: callers must stay inside. */
#ifndef PN_SA_MATH_H
#define PN_SA_MATH_H

#include <stdint.h>
#include <string.h>

#define PN_SA_SINCOS_MAX_ERR 0x1p-52

static inline uint64_t pn_sa_bits(double v) {
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    return b;
}
static inline double pn_sa_from_bits(uint64_t b) {
    double v;
    memcpy(&v, &b, sizeof v);
    return v;
}

static inline void pn_sa_sincos(double x, double *s, double *c) {
    const double two_over_pi = 6.36619772367581382433e-01;
    const double pio2_1 = 1.57079632673412561417e+00;  /* first 33 bits of pi/2 */
    const double pio2_1t = 6.07710050650619224932e-11; /* pi/2 - pio2_1 */
    const double magic = 0x1.8p52;
    double t = x * two_over_pi + magic; /* exact integer round(2x/pi) + magic */
    double q = t - magic;
    uint64_t quad = pn_sa_bits(t); /* low bits: q mod 4 */
    double r = (x - q * pio2_1) - q * pio2_1t;
    double z = r * r;
    /* __kernel_sin(r, 0, 0) */
    double ps = 8.33333333332248946124e-03 +
                z * (-1.98412698298579493134e-04 +
                     z * (2.75573137070700676789e-06 + z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)));
    double ks = r + (z * r) * (-1.66666666666666324348e-01 + z * ps);
    /* __kernel_cos(r, 0) */
    double pc = z * (4.16666666666666019037e-02 +
                     z * (-1.38888888888741095749e-03 +
                          z * (2.48015872894767294178e-05 +
                               z * (-2.75573143513906633035e-07 +
                                    z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
    double hz = 0.5 * z, w = 1.0 - hz;
    double kc = w + (((1.0 - w) - hz) + z * pc);
    /* Quadrant q: sin x = (sin r, cos r, -sin r, -cos r)[q], cos x = (cos r, -sin r, -cos r, sin r)[q]. */
    uint64_t swap = quad & 1u;
    uint64_t sflip = (quad & 2u) << 62;
    uint64_t cflip = ((quad + 1u) & 2u) << 62;
    double sv = swap ? kc : ks, cv = swap ? ks : kc;
    *s = pn_sa_from_bits(pn_sa_bits(sv) ^ sflip);
    *c = pn_sa_from_bits(pn_sa_bits(cv) ^ cflip);
}

#endif
