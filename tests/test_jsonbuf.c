/* test_jsonbuf.c - the snprintf-style text buffer behind every JSON writer. */
#include "brk_test.h"

#include "brk_internal.h"

#include <math.h>

static const char *number(double v, char *out, size_t cap)
{
    brki_buf b = {out, cap, 0};
    brki_buf_number(&b, v);
    brki_buf_finish(&b);
    return out;
}

static void test_jsonbuf_numbers_read_back(void **state)
{
    static const double values[] = {0.1,     1.0 / 3.0, -2.5e-7, 123.456,
                                    1e300,   -1e-300,   6.02214076e23,
                                    0.30000000000000004};
    char s[64];
    size_t i;
    (void)state;
    for (i = 0; i < sizeof values / sizeof values[0]; i++)
        assert_true(strtod(number(values[i], s, sizeof s), NULL) == values[i]);
}

static void test_jsonbuf_integers_plain(void **state)
{
    char s[64];
    (void)state;
    assert_string_equal(number(90, s, sizeof s), "90");
    assert_string_equal(number(100, s, sizeof s), "100");
    assert_string_equal(number(-3, s, sizeof s), "-3");
    assert_string_equal(number(-0.0, s, sizeof s), "0");
    assert_string_equal(number(0.5, s, sizeof s), "0.5");
}

static void test_jsonbuf_non_finite_is_null(void **state)
{
    char s[64];
    (void)state;
    assert_string_equal(number(NAN, s, sizeof s), "null");
    assert_string_equal(number(INFINITY, s, sizeof s), "null");
    assert_string_equal(number(-INFINITY, s, sizeof s), "null");
}

static void test_jsonbuf_truncation_reports_full_length(void **state)
{
    char s[8];
    brki_buf b = {s, sizeof s, 0};
    (void)state;
    brki_buf_printf(&b, "%s", "{\"n_bn\": 12345}");
    assert_int_equal(brki_buf_finish(&b), 15);
    assert_int_equal(strlen(s), sizeof s - 1);
    assert_memory_equal(s, "{\"n_bn\"", 7);
    b.out = NULL;
    b.cap = 0;
    b.len = 0;
    brki_buf_printf(&b, "abc");
    assert_int_equal(brki_buf_finish(&b), 3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_jsonbuf_numbers_read_back),
        cmocka_unit_test(test_jsonbuf_integers_plain),
        cmocka_unit_test(test_jsonbuf_non_finite_is_null),
        cmocka_unit_test(test_jsonbuf_truncation_reports_full_length),
    };
    return cmocka_run_group_tests_name("jsonbuf", tests, NULL, NULL);
}
