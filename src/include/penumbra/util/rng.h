/* rng.h - counter-based random numbers.
 *
 * A uniform is a pure function of (key, counter): the key names a stream (seed, pixel, purpose),
 * the counter a position in it (sample index x dimensions + dimension). No generator state moves
 * between threads or pixels, so an image is bit-identical for any thread count, tile order or
 * batch size. The mixer is SplitMix64's finaliser (Steele, Lea & Flood 2014), applied to
 * key + counter * golden gamma: for a fixed key that is exactly the SplitMix64 sequence, which
 * passes BigCrush; distinct keys are made by hashing, so streams do not overlap in practice. */
#ifndef PN_RNG_H
#define PN_RNG_H

#include <stdint.h>
#include <string.h>

#define PN_RNG_GAMMA 0x9E3779B97F4A7C15ull

static inline uint64_t pn_mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* A stream key from up to three integers (e.g. seed, pixel index, purpose tag), hashed in three
 * stages so a loop can hoist the stages it shares: pn_rng_key(a, b, c) ==
 * pn_rng_key_c(pn_rng_key_b(pn_rng_key_a(a), b), c) (the render does the seed stage once per
 * image and the pixel stage once per pixel). */
static inline uint64_t pn_rng_key_a(uint64_t a) { return pn_mix64(a + PN_RNG_GAMMA); }
static inline uint64_t pn_rng_key_b(uint64_t ha, uint64_t b) { return pn_mix64(ha ^ (b + 0x632BE59BD9B4E019ull)); }
static inline uint64_t pn_rng_key_c(uint64_t hb, uint64_t c) { return pn_mix64(hb ^ (c + 0x8CB92BA72F3D8DD7ull)); }
static inline uint64_t pn_rng_key(uint64_t a, uint64_t b, uint64_t c) {
    return pn_rng_key_c(pn_rng_key_b(pn_rng_key_a(a), b), c);
}

static inline uint64_t pn_rng_bits(uint64_t key, uint64_t counter) {
    return pn_mix64(key + (counter + 1) * PN_RNG_GAMMA);
}

/* Uniform double in [0, 1) with 53 random bits. */
static inline double pn_rng_uniform(uint64_t key, uint64_t counter) {
    return (double)(pn_rng_bits(key, counter) >> 11) * 0x1.0p-53;
}

/* The same uniform from the mixer's input z = key + (counter + 1) * PN_RNG_GAMMA: loops over
 * consecutive counters step z by PN_RNG_GAMMA (an add per uniform instead of a 64-bit
 * multiply; the values are identical). pn_rng_input gives the first z. */
static inline uint64_t pn_rng_input(uint64_t key, uint64_t counter) { return key + (counter + 1) * PN_RNG_GAMMA; }
static inline double pn_rng_uniform_input(uint64_t z) { return (double)(pn_mix64(z) >> 11) * 0x1.0p-53; }

/* Two uniforms from ONE mixer output (the 2D pattern points, pattern.c): the high and the low 32
 * bits, each h giving (h + 1/2) 2^-32, placed in the mantissa of a double in [1, 2) and shifted
 * down by the subtraction of 1 (exact; integer operations and one subtraction, which every
 * vector width does, unlike a 64-bit integer to double conversion). Resolution 2^-32 = 2.3e-10
 * per coordinate: on a 1 m light that is a 0.2 nm lattice, far below any pixel footprint, light
 * or occluder size, and below the 1e-9 margins of the block culling; the midpoint offset makes
 * the values lie strictly inside (0, 1) with mean exactly 1/2, so a warp sees neither end point
 * and a linear integrand is integrated without bias. One mixer call per 2D point instead of
 * two halves the pattern's cost, the largest item of the shadow kernel. */
static inline double pn_rng_half_to_unit(uint64_t half) {
    uint64_t m = 0x3FF0000000000000ull | (half << 20) | (1ull << 19);
    double d;
    memcpy(&d, &m, sizeof d);
    return d - 1.0;
}
static inline double pn_rng_hi32(uint64_t bits) { return pn_rng_half_to_unit(bits >> 32); }
static inline double pn_rng_lo32(uint64_t bits) { return pn_rng_half_to_unit(bits & 0xFFFFFFFFull); }

/* A sequential generator for code that just wants "the next number" (tests, rejection loops):
 * still counter-based underneath, so it is reproducible from (key, start). */
typedef struct pn_rng { uint64_t key, counter; } pn_rng;

static inline pn_rng pn_rng_make(uint64_t key) { pn_rng r = {key, 0}; return r; }
static inline double pn_rng_next(pn_rng *r) { return pn_rng_uniform(r->key, r->counter++); }
static inline uint64_t pn_rng_next_bits(pn_rng *r) { return pn_rng_bits(r->key, r->counter++); }

#endif
