/* brk_test.h - shared helpers of the cmocka unit tests. */
#ifndef BRK_TEST_H
#define BRK_TEST_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <brk.h>

/* Fails with the status text and the context's message. */
#define assert_status_ok(ctx, expr)                                        \
    do {                                                                   \
        brk_status st_ = (expr);                                           \
        if (st_ != BRK_OK)                                                 \
            fail_msg("%s: %s (%s)", #expr, brk_strerror(st_),              \
                     brk_ctx_last_error(ctx));                             \
    } while (0)

#define assert_status(expected, expr) \
    assert_int_equal((int)(expected), (int)(expr))

/* Directory of tests/data (BRK_TEST_DATA, set by both builds). */
static inline const char *brk_test_data(void)
{
    const char *d = getenv("BRK_TEST_DATA");
    return d ? d : "tests/data";
}

/* Path of ../shared/maps when it exists (tests may use it but must not fail
 * without it): BRK_SHARED_MAPS, else ../shared/maps. NULL if absent. */
static inline const char *brk_test_shared_maps(void)
{
    const char *d = getenv("BRK_SHARED_MAPS");
    FILE *f;
    static char buf[4096];
    if (!d)
        d = "../shared/maps";
    snprintf(buf, sizeof buf, "%s/SOURCES.md", d);
    f = fopen(buf, "r");
    if (!f)
        return NULL;
    fclose(f);
    snprintf(buf, sizeof buf, "%s", d);
    return buf;
}

/* A context with a fixed seed for a group or test state. */
static inline int brk_test_ctx_setup(void **state)
{
    brk_ctx *ctx = NULL;
    if (brk_ctx_new(&ctx, 42) != BRK_OK)
        return -1;
    *state = ctx;
    return 0;
}

static inline int brk_test_ctx_teardown(void **state)
{
    brk_ctx_free((brk_ctx *)*state);
    return 0;
}

#endif
