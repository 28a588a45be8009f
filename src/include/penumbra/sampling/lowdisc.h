/* lowdisc.h - low-discrepancy sequences: scrambled Halton and Owen-scrambled Sobol.
 *
 * Every value is a pure function of (index, dimension, key): no state, so sample i of pixel p is
 * the same for any thread count or tile order. Keys come from rng.h (pn_rng_key(seed, pixel,
 * purpose)); a key fixes one random scramble, and distinct keys give independent scrambles (so
 * neighbouring pixels are decorrelated).
 *
 * Halton (Halton 1960): radical inverse of the index in the dim-th prime base. Scrambled by
 * nested random digit permutations (Owen 1995, "Randomly permuted (t,m,s)-nets and
 * (t,s)-sequences"): the permutation applied to digit k is drawn from a hash of the key, k and
 * the k lower digits of the index, so every elementary interval is permuted independently.
 * Permutations of up to 16 digits are exactly uniform (the shuffle of rank key mod n!). Only the
 * levels at which two indices of the pattern can share a node need explicit permutations (those
 * below a pattern of `count` points: ceil(log_b count) levels; without a count, enough for any
 * pattern of up to 2^32 points); past them every point has a node of its own, whose scrambled
 * digits are independent uniform digits, generated in one step as a uniform fraction (the same
 * distribution as the full scramble, one hash instead of ~30 permutations).
 *
 * Sobol (Sobol 1967) with the Joe-Kuo direction numbers generated at build time (tools/dev/gen_sobol),
 * Gray-code order (Antonov & Saleev 1979; the order of scipy.stats.qmc.Sobol and of Joe-Kuo's
 * reference code: dim 0 runs 0, 1/2, 3/4, 1/4, 3/8, ...). Indices are taken modulo 2^32.
 * Owen scrambling by a hash-based nested uniform scramble (Laine & Karras 2011 "Stratified
 * sampling for stochastic transparency"; Burley 2020 "Practical hash-based Owen scrambling",
 * JCGT 9(4)): a bijection of the 32 bits in which bit k (from the most significant) only depends
 * on the bits above it, i.e. a nested permutation; the remaining 21 bits of the double are the
 * scramble of the all-zero tail, i.e. uniform. Scrambling preserves the (t,m,s)-net property:
 * every 2^m prefix of dimensions (0,1) is a (0,m,2)-net in base 2.
 *
 * Padded 2D patterns (Kollig & Keller 2002, "Efficient multidimensional sampling"): each 2D pair
 * of a path (eye-pixel point, shadow-light point, ...) uses the same best 2D sequence - Halton
 * bases (2, 3) or Sobol dimensions (0, 1) - with its own scramble AND its own random permutation
 * of the sample indices within the pattern (a Fisher-Yates shuffle by the key's mixed-radix
 * digits for up to 16 points; above, a cycle-walking hash permutation in the style of Kensler
 * 2013, "Correlated multi-jittered sampling").
 * Without the index permutation two pairs with independent digit scrambles would still be
 * correlated (their first digits come from the same index bits). The pair's key carries the
 * purpose: pn_rng_key(seed, pixel, purpose). */
#ifndef PN_LOWDISC_H
#define PN_LOWDISC_H

#include <stdint.h>

#include "penumbra/sampling/sampling.h"

/* Number of primes (so Halton dimensions) available: dim in [0, PN_HALTON_MAX_DIMS). */
#define PN_HALTON_MAX_DIMS 128
/* Sobol dimensions compiled in (set by tools/dev/gen_sobol, default 1024). */
int pn_sobol_dims(void);

/* The dim-th prime: 2, 3, 5, ... */
unsigned pn_prime(int dim);

/* Unscrambled radical inverse of a in base >= 2 (digits of a mirrored about the radix point),
 * in [0, 1). */
double pn_radical_inverse(uint64_t a, unsigned base);
/* Owen-scrambled radical inverse of a in `base` under the scramble named by key. */
double pn_radical_inverse_owen(uint64_t a, unsigned base, uint64_t key);
/* Scrambled Halton: dimension dim (base pn_prime(dim)), scramble from seed_hash and dim. */
double pn_halton(uint64_t index, int dim, uint64_t seed_hash);

/* Unscrambled Sobol point `index` of dimension dim as a 32-bit fraction (value / 2^32). */
uint32_t pn_sobol_u32(uint64_t index, int dim);
double pn_sobol(uint64_t index, int dim); /* pn_sobol_u32 / 2^32 */
/* The nested uniform scramble of a 32-bit fraction (MSB = first binary digit) under seed. */
uint32_t pn_owen_scramble_u32(uint32_t v, uint32_t seed);
/* Owen-scrambled Sobol in [0, 1): dimension dim, scramble from seed_hash and dim. */
double pn_sobol_owen(uint64_t index, int dim, uint64_t seed_hash);

/* A pseudo-random permutation of [0, n) named by key (n >= 1; i < n): the image of i. */
uint64_t pn_permute_index(uint64_t i, uint64_t n, uint64_t key);

/* Padded 2D points: point `index` of a pattern of `count` points for the 2D pair whose stream
 * key is `key` (pn_rng_key(seed, pixel, purpose)); the pattern is the first `count` points of an
 * Owen-scrambled sequence, in a key-dependent order. count = 0 (or index >= count): no index
 * permutation, the scrambled sequence itself. For Sobol, count = 2^m gives a (0,m,2)-net. */
pn_vec2 pn_halton_2d(uint64_t index, uint64_t count, uint64_t key);
pn_vec2 pn_sobol_2d(uint64_t index, uint64_t count, uint64_t key);

#endif
