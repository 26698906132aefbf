/* rng.c - PCG32, the one pseudo-random generator of libbrk.
 *
 * M.E. O'Neill, "PCG: A Family of Simple Fast Space-Efficient Statistically
 * Good Algorithms for Random Number Generation" (pcg32_random_r, XSH-RR).
 * Every randomized operation seeds its own generator from the context seed,
 * so results depend only on inputs, parameters and seed. */
#include "rng.h"

#include <math.h>

/* The next 32-bit output (pcg32_random_r). */
static uint32_t brki_rng_u32(brki_rng *rng)
{
    uint64_t old = rng->state;
    uint32_t xorshifted, rot;
    rng->state = old * 6364136223846793005ULL + rng->inc;
    xorshifted = (uint32_t)(((old >> 18u) ^ old) >> 27u);
    rot = (uint32_t)(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

void brki_rng_seed(brki_rng *rng, uint64_t initstate, uint64_t initseq)
{
    rng->state = 0u;
    rng->inc = (initseq << 1u) | 1u;
    brki_rng_u32(rng);
    rng->state += initstate;
    brki_rng_u32(rng);
}

double brki_rng_uniform(brki_rng *rng)
{
    uint64_t hi = brki_rng_u32(rng) >> 5;  /* 27 bits */
    uint64_t lo = brki_rng_u32(rng) >> 6;  /* 26 bits */
    return (double)(hi * 67108864u + lo) * (1.0 / 9007199254740992.0);
}

uint32_t brki_rng_below(brki_rng *rng, uint32_t bound)
{
    uint32_t threshold, r;
    if (bound <= 1u)
        return 0u;
    threshold = (uint32_t)(-bound) % bound;
    for (;;) {
        r = brki_rng_u32(rng);
        if (r >= threshold)
            return r % bound;
    }
}

double brki_rng_normal(brki_rng *rng)
{
    double u1, u2;
    do
        u1 = brki_rng_uniform(rng);
    while (u1 <= 0.0);
    u2 = brki_rng_uniform(rng);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}
