/* test_ctx.c - contexts: allocator routing, seed, last error, log, NULL. */
#include "brk_test.h"
#include "brk_internal.h"

/* A counting allocator on top of malloc; can be told to fail. */
typedef struct counting {
    size_t mallocs, reallocs, frees;
    size_t live;       /* blocks handed out and not yet freed */
    long fail_after;   /* fail the n-th allocation from now; -1 never */
} counting;

static int counting_should_fail(counting *c)
{
    if (c->fail_after < 0)
        return 0;
    if (c->fail_after == 0)
        return 1;
    c->fail_after--;
    return 0;
}

static void *counting_malloc(void *ud, size_t n)
{
    counting *c = ud;
    void *p;
    if (counting_should_fail(c))
        return NULL;
    p = malloc(n);
    if (p) {
        c->mallocs++;
        c->live++;
    }
    return p;
}

static void *counting_realloc(void *ud, void *ptr, size_t n)
{
    counting *c = ud;
    void *p;
    if (counting_should_fail(c))
        return NULL;
    p = realloc(ptr, n);
    if (p) {
        c->reallocs++;
        if (!ptr)
            c->live++;
    }
    return p;
}

static void counting_free(void *ud, void *p)
{
    counting *c = ud;
    if (p) {
        c->frees++;
        c->live--;
    }
    free(p);
}

static brk_allocator counting_allocator(counting *c)
{
    brk_allocator a;
    memset(c, 0, sizeof *c);
    c->fail_after = -1;
    a.malloc_fn = counting_malloc;
    a.realloc_fn = counting_realloc;
    a.free_fn = counting_free;
    a.userdata = c;
    return a;
}

static void test_ctx_new_and_free(void **state)
{
    brk_ctx *ctx = NULL;
    double v;
    (void)state;
    assert_status(BRK_OK, brk_ctx_new(&ctx, 7));
    assert_non_null(ctx);
    assert_int_equal(brk_ctx_get_seed(ctx), 7);
    assert_string_equal(brk_ctx_last_error(ctx), "");
    /* Parameters start at their defaults. */
    assert_status_ok(ctx, brk_param_get(ctx, BRK_PARAM_C_LOCK, &v));
    assert_true(v == 1.0);
    brk_ctx_free(ctx);
}

static void test_ctx_free_null(void **state)
{
    (void)state;
    brk_ctx_free(NULL); /* must not crash */
    brk_ctx_seed(NULL, 3);
    brk_ctx_set_log(NULL, NULL, NULL);
    assert_int_equal(brk_ctx_get_seed(NULL), 0);
    assert_non_null(brk_ctx_last_error(NULL));
}

static void test_ctx_new_rejects_bad_arguments(void **state)
{
    brk_allocator a;
    counting c;
    brk_ctx *ctx = (brk_ctx *)&c; /* must be reset to NULL */
    (void)state;
    assert_status(BRK_E_INVALID_ARGUMENT, brk_ctx_new(NULL, 1));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_ctx_new_with_allocator(NULL, 1, NULL));
    a = counting_allocator(&c);
    a.free_fn = NULL;
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_ctx_new_with_allocator(&ctx, 1, &a));
    assert_null(ctx);
    a = counting_allocator(&c);
    a.malloc_fn = NULL;
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_ctx_new_with_allocator(&ctx, 1, &a));
    a = counting_allocator(&c);
    a.realloc_fn = NULL;
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_ctx_new_with_allocator(&ctx, 1, &a));
    assert_int_equal(c.mallocs, 0);
}

/* Every allocation of the context and of the objects made with it goes
 * through the allocator, and is freed through it. */
static void test_ctx_allocator_sees_everything(void **state)
{
    counting c;
    brk_allocator a = counting_allocator(&c);
    brk_ctx *ctx = NULL;
    brk_grid *g = NULL, *h = NULL;
    (void)state;
    assert_status(BRK_OK, brk_ctx_new_with_allocator(&ctx, 1, &a));
    assert_true(c.mallocs >= 1);
    assert_status_ok(ctx, brk_grid_new(ctx, 40, 30, &g));
    assert_status_ok(ctx, brk_grid_set(g, 3, 4, BRK_CELL_OCCUPIED));
    assert_status_ok(ctx, brk_grid_copy(ctx, g, &h));
    assert_true(c.mallocs + c.reallocs >= 3);
    brk_grid_free(h);
    brk_grid_free(g);
    brk_ctx_free(ctx);
    assert_int_equal(c.live, 0);
    assert_int_equal(c.frees, c.mallocs);
}

/* The allocator is copied: the caller's struct may go away. */
static void test_ctx_allocator_is_copied(void **state)
{
    counting c;
    brk_allocator *a = malloc(sizeof *a);
    brk_ctx *ctx = NULL;
    brk_grid *g = NULL;
    (void)state;
    assert_non_null(a);
    *a = counting_allocator(&c);
    assert_status(BRK_OK, brk_ctx_new_with_allocator(&ctx, 1, a));
    memset(a, 0, sizeof *a);
    free(a);
    assert_status_ok(ctx, brk_grid_new(ctx, 8, 8, &g));
    brk_grid_free(g);
    brk_ctx_free(ctx);
    assert_int_equal(c.live, 0);
}

static void test_ctx_out_of_memory(void **state)
{
    counting c;
    brk_allocator a = counting_allocator(&c);
    brk_ctx *ctx = NULL;
    brk_grid *g = (brk_grid *)&c;
    long n;
    (void)state;
    c.fail_after = 0;
    assert_status(BRK_E_NO_MEMORY, brk_ctx_new_with_allocator(&ctx, 1, &a));
    assert_null(ctx);
    c.fail_after = -1;
    assert_status(BRK_OK, brk_ctx_new_with_allocator(&ctx, 1, &a));
    /* Fail each allocation of brk_grid_new in turn: NO_MEMORY, a message,
     * no leak, *out NULL. */
    for (n = 0; n < 8; n++) {
        brk_status st;
        size_t live = c.live;
        c.fail_after = n;
        st = brk_grid_new(ctx, 16, 16, &g);
        c.fail_after = -1;
        if (st == BRK_OK) {
            brk_grid_free(g);
            break;
        }
        assert_status(BRK_E_NO_MEMORY, st);
        assert_null(g);
        assert_true(brk_ctx_last_error(ctx)[0] != '\0');
        assert_int_equal(c.live, live);
    }
    assert_true(n >= 1);
    brk_ctx_free(ctx);
    assert_int_equal(c.live, 0);
}

static void test_ctx_seed_get_set(void **state)
{
    brk_ctx *ctx = *state;
    assert_int_equal(brk_ctx_get_seed(ctx), 42);
    brk_ctx_seed(ctx, 0);
    assert_int_equal(brk_ctx_get_seed(ctx), 0);
    brk_ctx_seed(ctx, UINT64_MAX);
    assert_true(brk_ctx_get_seed(ctx) == UINT64_MAX);
    brk_ctx_seed(ctx, 42);
    assert_int_equal(brk_ctx_get_seed(ctx), 42);
}

static void test_ctx_last_error_on_failure(void **state)
{
    brk_ctx *ctx = *state;
    const char *e;
    assert_status(BRK_E_UNKNOWN_PARAM,
                  brk_param_set_by_name(ctx, "no_such_param", 1.0));
    e = brk_ctx_last_error(ctx);
    assert_non_null(e);
    assert_non_null(strstr(e, "no_such_param"));
    assert_status(BRK_E_OUT_OF_RANGE,
                  brk_param_set(ctx, BRK_PARAM_C_LOCK, -5.0));
    assert_non_null(strstr(brk_ctx_last_error(ctx), "c_lock"));
    /* A grid over the max_cells limit: the message says which limit. */
    {
        brk_grid *g = NULL;
        assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_MAX_CELLS, 100));
        assert_status(BRK_E_TOO_LARGE, brk_grid_new(ctx, 11, 10, &g));
        assert_null(g);
        assert_non_null(strstr(brk_ctx_last_error(ctx), "max_cells"));
        brk_param_reset(ctx);
    }
}

/* brki_error formats, truncates long messages and returns the status. */
static void test_ctx_error_formatting(void **state)
{
    brk_ctx *ctx = *state;
    char big[2 * BRKI_ERR_LEN];
    memset(big, 'x', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    assert_status(BRK_E_IO, brki_error(ctx, BRK_E_IO, "%s: %d", "f", 3));
    assert_string_equal(brk_ctx_last_error(ctx), "f: 3");
    assert_status(BRK_E_FORMAT, brki_error(ctx, BRK_E_FORMAT, "%s", big));
    assert_int_equal(strlen(brk_ctx_last_error(ctx)), BRKI_ERR_LEN - 1);
    brki_clear_error(ctx);
    assert_string_equal(brk_ctx_last_error(ctx), "");
    assert_status(BRK_E_IO, brki_error(NULL, BRK_E_IO, "no context"));
}

typedef struct log_seen {
    int calls;
    brk_log_level level;
    char message[128];
} log_seen;

static void record_log(void *ud, brk_log_level level, const char *message)
{
    log_seen *s = ud;
    s->calls++;
    s->level = level;
    snprintf(s->message, sizeof s->message, "%s", message);
}

static void test_ctx_set_log(void **state)
{
    brk_ctx *ctx = *state;
    log_seen seen;
    memset(&seen, 0, sizeof seen);
    brki_log(ctx, BRK_LOG_WARNING, "before %d", 1); /* no callback: dropped */
    brk_ctx_set_log(ctx, record_log, &seen);
    brki_log(ctx, BRK_LOG_WARNING, "cells %d", 205);
    assert_int_equal(seen.calls, 1);
    assert_int_equal(seen.level, BRK_LOG_WARNING);
    assert_string_equal(seen.message, "cells 205");
    brki_log(ctx, BRK_LOG_INFO, "round %d", 2);
    assert_int_equal(seen.calls, 2);
    assert_int_equal(seen.level, BRK_LOG_INFO);
    brk_ctx_set_log(ctx, NULL, NULL);
    brki_log(ctx, BRK_LOG_WARNING, "after");
    assert_int_equal(seen.calls, 2);
}

/* Two contexts share nothing. */
static void test_ctx_contexts_independent(void **state)
{
    brk_ctx *a = NULL, *b = NULL;
    double v;
    (void)state;
    assert_status(BRK_OK, brk_ctx_new(&a, 1));
    assert_status(BRK_OK, brk_ctx_new(&b, 2));
    assert_status_ok(a, brk_param_set(a, BRK_PARAM_C_LOCK, 5.0));
    assert_status_ok(b, brk_param_get(b, BRK_PARAM_C_LOCK, &v));
    assert_true(v == 1.0);
    brki_error(a, BRK_E_IO, "only a");
    assert_string_equal(brk_ctx_last_error(b), "");
    assert_int_equal(brk_ctx_get_seed(b), 2);
    brk_ctx_free(a);
    brk_ctx_free(b);
}

static void test_ctx_check_size(void **state)
{
    brk_ctx *ctx = *state;
    assert_status_ok(ctx, brki_check_size(ctx, 100, 100, "g"));
    assert_status(BRK_E_INVALID_ARGUMENT, brki_check_size(ctx, 0, 5, "g"));
    assert_status(BRK_E_TOO_LARGE,
                  brki_check_size(ctx, (size_t)-1, (size_t)-1, "g"));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_MAX_CELLS, 99));
    assert_status(BRK_E_TOO_LARGE, brki_check_size(ctx, 10, 10, "big"));
    assert_non_null(strstr(brk_ctx_last_error(ctx), "max_cells"));
    assert_status_ok(ctx, brki_check_size(ctx, 9, 11, "g"));
    brk_param_reset(ctx);
}

static void test_ctx_alloc_n_overflow(void **state)
{
    brk_ctx *ctx = *state;
    void *p;
    assert_null(brki_alloc_n(&ctx->alloc, (size_t)-1 / 2, 4));
    p = brki_calloc(&ctx->alloc, 10, 4);
    assert_non_null(p);
    assert_int_equal(((unsigned char *)p)[39], 0);
    p = brki_realloc(&ctx->alloc, p, 100);
    assert_non_null(p);
    brki_free(&ctx->alloc, p);
    brki_free(&ctx->alloc, NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ctx_new_and_free),
        cmocka_unit_test(test_ctx_free_null),
        cmocka_unit_test(test_ctx_new_rejects_bad_arguments),
        cmocka_unit_test(test_ctx_allocator_sees_everything),
        cmocka_unit_test(test_ctx_allocator_is_copied),
        cmocka_unit_test(test_ctx_out_of_memory),
        cmocka_unit_test_setup_teardown(test_ctx_seed_get_set,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_ctx_last_error_on_failure,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_ctx_error_formatting,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_ctx_set_log, brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test(test_ctx_contexts_independent),
        cmocka_unit_test_setup_teardown(test_ctx_check_size,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_ctx_alloc_n_overflow,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
    };
    return cmocka_run_group_tests_name("ctx", tests, NULL, NULL);
}
