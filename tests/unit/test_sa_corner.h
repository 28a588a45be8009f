/* test_sa_corner.h - the corner-rectangle solid angle, the closed form both solid-angle test
 * files build rectangles from (by superposition). */
#ifndef PN_TEST_SA_CORNER_H
#define PN_TEST_SA_CORNER_H

#include <math.h>

/* Solid angle of the rectangle [0, A] x [0, B] at unit height with a corner above the point:
 * asin(A B / sqrt((1 + A^2)(1 + B^2))) = atan2(A B, sqrt(1 + A^2 + B^2)) (e.g. Khadjavi 1968,
 * J. Opt. Soc. Am. 58; it is the corner-rectangle form factor's solid-angle analogue). */
static inline double corner_rect(double A, double B) {
    double s = (A < 0) != (B < 0) ? -1.0 : 1.0;
    return s * atan2(fabs(A * B), sqrt(1.0 + A * A + B * B));
}

#endif
