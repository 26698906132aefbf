/*
 * rng.h - PCG32, the one pseudo-random generator of libbrk (rng.c). Not
 * installed. Included by the randomized parts: the generator (perturb.h,
 * so perturb.c and carmen.c) and the registration (register_arw.c).
 *
 * PCG32 (O'Neill, pcg-random.org, "pcg32_random_r"): 64-bit LCG state,
 * XSH-RR output. Seeding: initstate = seed, initseq = BRKI_RNG_STREAM.
 */
#ifndef BRK_RNG_H
#define BRK_RNG_H

#include <stdint.h>

#define BRKI_RNG_STREAM 0x853c49e6748fea9bULL
typedef struct brki_rng {
    uint64_t state;
    uint64_t inc;
} brki_rng;

void brki_rng_seed(brki_rng *rng, uint64_t initstate, uint64_t initseq);
/* Uniform in [0, 1) with 53 random bits. */
double brki_rng_uniform(brki_rng *rng);
/* Uniform integer in [0, bound) without modulo bias; bound >= 1. */
uint32_t brki_rng_below(brki_rng *rng, uint32_t bound);
/* Standard normal (Box-Muller on brki_rng_uniform; deterministic). */
double brki_rng_normal(brki_rng *rng);

#endif /* BRK_RNG_H */
