/* test_status.c - brk_strerror() and brk_status_name(). */
#include "brk_test.h"

#include <ctype.h>

/* Every status of brk.h, in order. */
static const brk_status all_statuses[] = {
    BRK_OK,         BRK_E_INVALID_ARGUMENT, BRK_E_NO_MEMORY,
    BRK_E_IO,       BRK_E_FORMAT,           BRK_E_SIZE_MISMATCH,
    BRK_E_NOT_SUPPORTED, BRK_E_REJECTED,    BRK_E_INTERNAL,
    BRK_E_TOO_LARGE, BRK_E_UNKNOWN_PARAM,   BRK_E_OUT_OF_RANGE,
    BRK_E_EMPTY,    BRK_E_RESOLUTION,
};
#define NSTATUS (sizeof all_statuses / sizeof all_statuses[0])

static void test_status_values_are_pinned(void **state)
{
    size_t i;
    (void)state;
    /* Append-only enum: the values never change. */
    for (i = 0; i < NSTATUS; i++)
        assert_int_equal((int)all_statuses[i], (int)i);
}

static void test_status_every_status_has_text(void **state)
{
    size_t i, j;
    (void)state;
    for (i = 0; i < NSTATUS; i++) {
        const char *t = brk_strerror(all_statuses[i]);
        assert_non_null(t);
        assert_true(strlen(t) > 3);
        assert_string_not_equal(t, brk_strerror((brk_status)9999));
        for (j = 0; j < i; j++)
            assert_string_not_equal(t, brk_strerror(all_statuses[j]));
    }
}

static void test_status_every_status_has_name(void **state)
{
    size_t i, j;
    (void)state;
    for (i = 0; i < NSTATUS; i++) {
        const char *n = brk_status_name(all_statuses[i]);
        const char *c;
        assert_non_null(n);
        assert_true(n[0] != '\0');
        assert_string_not_equal(n, "unknown");
        /* Usable in MATLAB error ids "libbrk:<name>". */
        for (c = n; *c; c++)
            assert_true(islower((unsigned char)*c) || *c == '_');
        for (j = 0; j < i; j++)
            assert_string_not_equal(n, brk_status_name(all_statuses[j]));
    }
    assert_string_equal(brk_status_name(BRK_OK), "ok");
    assert_string_equal(brk_status_name(BRK_E_IO), "io");
    assert_string_equal(brk_status_name(BRK_E_FORMAT), "format");
}

static void test_status_unknown_codes(void **state)
{
    static const int unknown[] = {-1, 14, 100, 9999, -2147483647};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof unknown / sizeof unknown[0]; i++) {
        assert_non_null(brk_strerror((brk_status)unknown[i]));
        assert_true(brk_strerror((brk_status)unknown[i])[0] != '\0');
        assert_string_equal(brk_status_name((brk_status)unknown[i]),
                            "unknown");
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_status_values_are_pinned),
        cmocka_unit_test(test_status_every_status_has_text),
        cmocka_unit_test(test_status_every_status_has_name),
        cmocka_unit_test(test_status_unknown_codes),
    };
    return cmocka_run_group_tests_name("status", tests, NULL, NULL);
}
