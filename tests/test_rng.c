/* test_rng.c - PCG32 (brki_rng_*): reference vectors, bounds, determinism. */
#include "brk_test.h"
#include "../src/rng.c" /* white-box: brki_rng_u32 is static */

#include <math.h>

/* The published pcg32 demo (pcg32-demo.c of pcg-c-basic): initstate 42,
 * initseq 54, first six outputs of pcg32_random_r. */
static void test_rng_reference_vectors(void **state)
{
    static const uint32_t expect[6] = {0xa15c02b7u, 0x7b47f409u, 0xba1d3330u,
                                       0x83d2f293u, 0xbfa4784bu, 0xcbed606eu};
    brki_rng r;
    int i;
    (void)state;
    brki_rng_seed(&r, 42u, 54u);
    for (i = 0; i < 6; i++)
        assert_int_equal(brki_rng_u32(&r), expect[i]);
}

static void test_rng_same_seed_same_stream(void **state)
{
    brki_rng a, b;
    int i;
    (void)state;
    brki_rng_seed(&a, 12345u, BRKI_RNG_STREAM);
    brki_rng_seed(&b, 12345u, BRKI_RNG_STREAM);
    for (i = 0; i < 1000; i++) {
        assert_int_equal(brki_rng_u32(&a), brki_rng_u32(&b));
        assert_true(brki_rng_uniform(&a) == brki_rng_uniform(&b));
        assert_true(brki_rng_normal(&a) == brki_rng_normal(&b));
        assert_int_equal(brki_rng_below(&a, 77u), brki_rng_below(&b, 77u));
    }
}

static void test_rng_seeds_and_streams_differ(void **state)
{
    brki_rng a, b, c;
    int i, same_seed = 0, same_stream = 0;
    (void)state;
    brki_rng_seed(&a, 1u, BRKI_RNG_STREAM);
    brki_rng_seed(&b, 2u, BRKI_RNG_STREAM);
    brki_rng_seed(&c, 1u, 55u);
    for (i = 0; i < 64; i++) {
        uint32_t x = brki_rng_u32(&a);
        same_seed += x == brki_rng_u32(&b);
        same_stream += x == brki_rng_u32(&c);
    }
    assert_true(same_seed < 4);
    assert_true(same_stream < 4);
}

static void test_rng_below_bounds(void **state)
{
    static const uint32_t bounds[] = {1u, 2u, 3u, 7u, 10u, 1000u,
                                      0x80000001u, 0xffffffffu};
    brki_rng r;
    size_t k;
    int i;
    (void)state;
    brki_rng_seed(&r, 7u, BRKI_RNG_STREAM);
    for (k = 0; k < sizeof bounds / sizeof bounds[0]; k++)
        for (i = 0; i < 2000; i++)
            assert_true(brki_rng_below(&r, bounds[k]) < bounds[k]);
    /* bound 0 and 1 both give 0 (documented: bound >= 1). */
    assert_int_equal(brki_rng_below(&r, 1u), 0);
    assert_int_equal(brki_rng_below(&r, 0u), 0);
}

/* Every value of a small bound is hit, with roughly equal counts. */
static void test_rng_below_covers_range(void **state)
{
    unsigned counts[6] = {0};
    brki_rng r;
    int i;
    (void)state;
    brki_rng_seed(&r, 99u, BRKI_RNG_STREAM);
    for (i = 0; i < 60000; i++)
        counts[brki_rng_below(&r, 6u)]++;
    for (i = 0; i < 6; i++) {
        assert_true(counts[i] > 9000);
        assert_true(counts[i] < 11000);
    }
}

static void test_rng_uniform_in_unit_interval(void **state)
{
    brki_rng r;
    double sum = 0.0, lo = 1.0, hi = 0.0;
    int i, n = 100000;
    (void)state;
    brki_rng_seed(&r, 3u, BRKI_RNG_STREAM);
    for (i = 0; i < n; i++) {
        double u = brki_rng_uniform(&r);
        assert_true(u >= 0.0);
        assert_true(u < 1.0);
        sum += u;
        if (u < lo)
            lo = u;
        if (u > hi)
            hi = u;
    }
    assert_true(fabs(sum / n - 0.5) < 0.01);
    assert_true(lo < 0.001);
    assert_true(hi > 0.999);
}

/* Uses 53 bits: values are multiples of 2^-53 and not all multiples of
 * 2^-32 (which a 32-bit construction would give). */
static void test_rng_uniform_has_53_bits(void **state)
{
    brki_rng r;
    int i, fine = 0;
    (void)state;
    brki_rng_seed(&r, 5u, BRKI_RNG_STREAM);
    for (i = 0; i < 100; i++) {
        double u = brki_rng_uniform(&r) * 9007199254740992.0;
        assert_true(u == floor(u));
        fine += fmod(u, 2097152.0) != 0.0;
    }
    assert_true(fine > 90);
}

static void test_rng_normal_moments(void **state)
{
    brki_rng r;
    double sum = 0.0, sq = 0.0;
    int i, n = 100000;
    (void)state;
    brki_rng_seed(&r, 11u, BRKI_RNG_STREAM);
    for (i = 0; i < n; i++) {
        double z = brki_rng_normal(&r);
        assert_true(isfinite(z));
        sum += z;
        sq += z * z;
    }
    assert_true(fabs(sum / n) < 0.02);
    assert_true(fabs(sq / n - 1.0) < 0.03);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rng_reference_vectors),
        cmocka_unit_test(test_rng_same_seed_same_stream),
        cmocka_unit_test(test_rng_seeds_and_streams_differ),
        cmocka_unit_test(test_rng_below_bounds),
        cmocka_unit_test(test_rng_below_covers_range),
        cmocka_unit_test(test_rng_uniform_in_unit_interval),
        cmocka_unit_test(test_rng_uniform_has_53_bits),
        cmocka_unit_test(test_rng_normal_moments),
    };
    return cmocka_run_group_tests_name("rng", tests, NULL, NULL);
}
