/* lowdisc.c - scrambled Halton and Owen-scrambled Sobol sequences (see lowdisc.h). */
#include "penumbra/sampling/lowdisc.h"

#include "penumbra/util/rng.h"
/* Generated at build time by tools/dev/gen_sobol (in the build tree, never committed). */
#include "pn_sobol_table.h"

static const unsigned pn_primes[PN_HALTON_MAX_DIMS] = {
    2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89,
    97, 101, 103, 107, 109, 113, 127, 131, 137, 139, 149, 151, 157, 163, 167, 173, 179, 181,
    191, 193, 197, 199, 211, 223, 227, 229, 233, 239, 241, 251, 257, 263, 269, 271, 277, 281,
    283, 293, 307, 311, 313, 317, 331, 337, 347, 349, 353, 359, 367, 373, 379, 383, 389, 397,
    401, 409, 419, 421, 431, 433, 439, 443, 449, 457, 461, 463, 467, 479, 487, 491, 499, 503,
    509, 521, 523, 541, 547, 557, 563, 569, 571, 577, 587, 593, 599, 601, 607, 613, 617, 619,
    631, 641, 643, 647, 653, 659, 661, 673, 677, 683, 691, 701, 709, 719};

/* Key tags, so that the scrambles of different jobs drawn from one key never coincide. */
enum { TAG_X = 0x51, TAG_Y = 0x52, TAG_SHUFFLE = 0x53, TAG_DIM = 0x54, TAG_TAIL = 0x55 };

#define ONE_MINUS_EPS 0x1.fffffffffffffp-1

int pn_sobol_dims(void) { return PN_SOBOL_DIMS; }

unsigned pn_prime(int dim) {
    return (dim >= 0 && dim < PN_HALTON_MAX_DIMS) ? pn_primes[dim] : 0u;
}

/* ---- Permutations ---- */

/* One bijection of [0, mask] (mask = 2^bits - 1) named by a well-mixed 64-bit key: xor with key
 * bits, multiplication by an odd number modulo 2^bits, and an xorshift that carries the high bits
 * back down (the multiplications only carry upwards). Each step is invertible on bits-wide values,
 * so the composition is a permutation; three rounds with differently derived keys mix well enough
 * for digit permutations and index shuffles (tests/unit/test_lowdisc.c checks that the
 * permutations of small sets are uniformly distributed). */
static inline uint64_t perm_pow2(uint64_t i, uint64_t mask, int shift, uint64_t key) {
    uint64_t k = key;
    for (int r = 0; r < 3; ++r) {
        i ^= k & mask;
        i = (i * ((k >> 29) | 1u)) & mask;
        i ^= i >> shift;
        k = k * 0xD1342543DE82EF95ull + 0x9E3779B97F4A7C15ull; /* next round key (LCG step) */
        k ^= k >> 31;
    }
    return i;
}

/* Small sets (n <= 16, every Halton digit up to base 13): a Fisher-Yates shuffle whose swaps are
 * the mixed-radix digits of the key, i.e. the permutation of rank (key mod n!) - uniform over all
 * n! permutations up to a bias of n!/2^64 < 2e-6 (the hash family below does not reach every
 * permutation of tiny sets with equal probability). */
static uint64_t perm_small(uint64_t i, unsigned n, uint64_t key) {
    unsigned char a[16];
    for (unsigned k = 0; k < n; ++k) a[k] = (unsigned char)k;
    for (unsigned k = n - 1; k > 0; --k) {
        unsigned j = (unsigned)(key % (k + 1));
        key /= k + 1;
        unsigned char t = a[k];
        a[k] = a[j];
        a[j] = t;
    }
    return a[i];
}

uint64_t pn_permute_index(uint64_t i, uint64_t n, uint64_t key) {
    if (n <= 1) return 0;
    if (n == 2) return i ^ (key & 1u); /* a fair random swap, without perm_small's division */
    if (n <= 16) return perm_small(i, (unsigned)n, key);
    int bits = 64 - __builtin_clzll(n - 1);
    uint64_t mask = bits == 64 ? ~0ull : (1ull << bits) - 1;
    int shift = (bits + 1) / 2;
    /* Cycle walking: iterate the power-of-two permutation until it lands inside [0, n); as it
     * is a bijection of the larger set, this is a bijection of [0, n) (Black & Rogaway 2002).
     * At most half of the larger set lies outside, so the expected number of steps is < 2. */
    do {
        i = perm_pow2(i, mask, shift, key);
    } while (i >= n);
    return i;
}

/* ---- Radical inverse and Halton ---- */

double pn_radical_inverse(uint64_t a, unsigned base) {
    if (base == 2) {
        /* Exact: the bits of a mirrored (53 significant bits kept). */
        uint64_t r = 0;
        for (int k = 0; k < 64; ++k) r |= ((a >> k) & 1u) << (63 - k);
        double v = (double)(r >> 11) * 0x1.0p-53;
        return v;
    }
    const double inv_base = 1.0 / base;
    uint64_t reversed = 0;
    double inv_base_n = 1.0;
    /* Stop before reversed * base overflows; the digits dropped are below double precision. */
    const uint64_t limit = ~0ull / base - base;
    while (a != 0 && reversed < limit) {
        uint64_t next = a / base;
        reversed = reversed * base + (a - next * base);
        inv_base_n *= inv_base;
        a = next;
    }
    double v = (double)reversed * inv_base_n;
    return v < 1.0 ? v : ONE_MINUS_EPS;
}

/* Number of base-b digits needed for indices below n (n >= 1): the levels at which two indices
 * of [0, n) can share a tree node. From that level on every index of [0, n) has a node of its
 * own, so the scrambled digits there are, for the points of the pattern, independent uniform
 * digits: they are generated as one uniform fraction (exactly the Owen distribution, one hash
 * instead of a permutation per digit). */
static int levels_below(uint64_t n, unsigned base) {
    int levels = 0;
    for (uint64_t p = 1; p < n; ++levels) {
        if (p > UINT64_MAX / base) return levels + 1;
        p *= base;
    }
    return levels;
}

/* The key of the permutation at tree node (level, prefix), prefix = the index modulo base^level.
 * node_key(level) = mix(prefix_key + level * gamma): one mix per level once prefix_key is known,
 * and the prefix stays fixed once the index's digits are exhausted. */
static inline uint64_t prefix_key(uint64_t key, uint64_t prefix) {
    return key + pn_mix64(prefix * 0xA0761D6478BD642Full + 0xE7037ED1A0B428DBull);
}

/* Owen-scrambled radical inverse with exact nested permutations on the first `levels` digits. */
static double owen_ri(uint64_t a, unsigned base, uint64_t key, int levels) {
    const double inv_base = 1.0 / base;
    double v = 0.0, scale = inv_base;
    uint64_t prefix = 0, bk = 1, rest = a;
    uint64_t pk = prefix_key(key, 0);
    for (int k = 0; k < levels; ++k) {
        uint64_t d = rest % base;
        rest /= base;
        uint64_t nk = pn_mix64(pk + (uint64_t)(k + 1) * PN_RNG_GAMMA);
        v += (double)pn_permute_index(d, base, nk) * scale;
        scale *= inv_base;
        if (d != 0) {
            prefix += d * bk;
            pk = prefix_key(key, prefix);
        }
        bk *= base; /* may wrap once rest == 0; then d == 0 and it is never used again */
    }
    /* The digits below the exactly scrambled levels: uniform, named by the full index. */
    double tail = (double)(pn_mix64(pn_rng_key(key, TAG_TAIL, a)) >> 11) * 0x1.0p-53;
    v += tail * scale * base;
    return v < 1.0 ? v : ONE_MINUS_EPS;
}

/* Without a pattern size, digits are scrambled exactly as far as any pattern of up to 2^32
 * points can resolve. */
double pn_radical_inverse_owen(uint64_t a, unsigned base, uint64_t key) {
    return owen_ri(a, base, key, levels_below(1ull << 32, base));
}

double pn_halton(uint64_t index, int dim, uint64_t seed_hash) {
    unsigned base = pn_prime(dim);
    if (base == 0) return 0.0;
    return pn_radical_inverse_owen(index, base, pn_rng_key(seed_hash, TAG_DIM, (uint64_t)dim));
}

/* ---- Sobol ---- */

uint32_t pn_sobol_u32(uint64_t index, int dim) {
    if (dim < 0 || dim >= PN_SOBOL_DIMS) return 0;
    uint32_t i = (uint32_t)index;
    uint32_t g = i ^ (i >> 1); /* Gray code */
    uint32_t x = 0;
    const uint32_t *m = pn_sobol_matrix[dim];
    while (g) {
        int b = __builtin_ctz(g);
        x ^= m[b];
        g &= g - 1;
    }
    return x;
}

double pn_sobol(uint64_t index, int dim) { return pn_sobol_u32(index, dim) * 0x1.0p-32; }

static inline uint32_t reverse32(uint32_t v) {
    v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
    v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
    v = ((v >> 4) & 0x0F0F0F0Fu) | ((v & 0x0F0F0F0Fu) << 4);
    v = ((v >> 8) & 0x00FF00FFu) | ((v & 0x00FF00FFu) << 8);
    return (v >> 16) | (v << 16);
}

uint32_t pn_owen_scramble_u32(uint32_t v, uint32_t seed) {
    /* Burley 2020, s.3 (Laine-Karras hash with his improved constants). Bit-reversed, the first
     * binary digit is the lowest bit; adding the seed and x ^= x * even only carry upwards, so
     * each digit is flipped by a function of the digits before it: a nested scramble. */
    v = reverse32(v);
    v += seed;
    v ^= v * 0x6c50b47cu;
    v ^= v * 0xb82f1e52u;
    v ^= v * 0xc7afe638u;
    v ^= v * 0x8d22f6e6u;
    return reverse32(v);
}

static double sobol_owen_key(uint64_t index, int dim, uint64_t k) {
    uint32_t v = pn_sobol_u32(index, dim);
    uint32_t s = pn_owen_scramble_u32(v, (uint32_t)(k >> 32));
    /* Digits 33..53: the scramble of the all-zero tail under the node of v, i.e. uniform. */
    uint64_t tail = pn_mix64(k ^ ((uint64_t)v * 0x9FB21C651E98DF25ull)) >> 43; /* 21 bits */
    return (double)(((uint64_t)s << 21) | tail) * 0x1.0p-53;
}

double pn_sobol_owen(uint64_t index, int dim, uint64_t seed_hash) {
    return sobol_owen_key(index, dim, pn_rng_key(seed_hash, TAG_DIM, (uint64_t)dim));
}

/* ---- Padded 2D ---- */

static inline uint64_t shuffled(uint64_t index, uint64_t count, uint64_t key) {
    if (count == 0 || index >= count) return index;
    return pn_permute_index(index, count, pn_rng_key(key, TAG_SHUFFLE, count));
}

pn_vec2 pn_halton_2d(uint64_t index, uint64_t count, uint64_t key) {
    uint64_t j = shuffled(index, count, key);
    uint64_t n = (count == 0 || index >= count) ? (1ull << 32) : count;
    return pn_v2(owen_ri(j, 2, pn_rng_key(key, TAG_X, 0), levels_below(n, 2)),
                 owen_ri(j, 3, pn_rng_key(key, TAG_Y, 0), levels_below(n, 3)));
}

pn_vec2 pn_sobol_2d(uint64_t index, uint64_t count, uint64_t key) {
    uint64_t j = shuffled(index, count, key);
    return pn_v2(sobol_owen_key(j, 0, pn_rng_key(key, TAG_X, 1)),
                 sobol_owen_key(j, 1, pn_rng_key(key, TAG_Y, 1)));
}
