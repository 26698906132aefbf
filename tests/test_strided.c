/* test_strided.c - the one rule of the caller's output buffers (brk.h,
 * "Output buffers"; src/strided.h): brki_strided_out itself, and through
 * it brk_grid_export, brk_dt_manhattan, brk_report_labels and
 * brk_scenario_labels. Strides whose offsets overflow ptrdiff_t (or
 * size_t) are refused before anything is written, also when the caller
 * claims a buffer of SIZE_MAX elements. */
#include "brk_test.h"
#include "strided.h"

#define W 6
#define H 5
#define HUGE_COUNT ((size_t)-1)

static const ptrdiff_t huge[][2] = {
    /* (row_stride, col_stride) */
    {PTRDIFF_MAX / 2, 1},
    {1, PTRDIFF_MAX / 2},
    {PTRDIFF_MAX / 3, PTRDIFF_MAX / 3},
    {PTRDIFF_MAX / 4 + 1, 1},
    {PTRDIFF_MAX, 1},
    {1, PTRDIFF_MAX},
    {PTRDIFF_MAX, PTRDIFF_MAX},
    {PTRDIFF_MIN, 1},
    {1, PTRDIFF_MIN},
    {PTRDIFF_MIN, PTRDIFF_MIN},
};
#define N_FIXED (sizeof huge / sizeof huge[0])
#define N_HUGE (N_FIXED + 4)

/* Case k of the refused strides of a w x h output: the fixed ones, then
 * the ones whose last offset lies just past PTRDIFF_MAX, or between it and
 * SIZE_MAX (the offsets the old checks let through). */
static void huge_case(size_t k, size_t w, size_t h, ptrdiff_t *rs,
                      ptrdiff_t *cs)
{
    ptrdiff_t r = PTRDIFF_MAX / (ptrdiff_t)(h - 1);
    ptrdiff_t c = PTRDIFF_MAX / (ptrdiff_t)(w - 1);
    if (k < N_FIXED) {
        *rs = huge[k][0];
        *cs = huge[k][1];
        return;
    }
    switch (k - N_FIXED) {
    case 0: *rs = r; *cs = (ptrdiff_t)h; break; /* just past   */
    case 1: *rs = 1; *cs = c + 1; break;
    case 2: *rs = r + r / 2; *cs = 1; break;    /* 1.5 x       */
    default: *rs = 2; *cs = c + c / 2; break;
    }
}

/* ---- the rule itself ---------------------------------------------------- */

static brk_status check(brk_ctx *ctx, size_t w, size_t h, size_t count,
                        ptrdiff_t rs, ptrdiff_t cs)
{
    return brki_strided_out(ctx, "t", w, h, count, &rs, &cs);
}

static void test_strided_rule(void **state)
{
    brk_ctx *ctx = *state;
    ptrdiff_t rs = 0, cs = 0;
    /* (0, 0) is row-major, written back */
    assert_status_ok(ctx, brki_strided_out(ctx, "t", 5, 4, 20, &rs, &cs));
    assert_int_equal(rs, 5);
    assert_int_equal(cs, 1);
    assert_status(BRK_E_SIZE_MISMATCH, check(ctx, 5, 4, 19, 0, 0));
    assert_non_null(strstr(brk_ctx_last_error(ctx), "t: "));
    assert_non_null(strstr(brk_ctx_last_error(ctx), "out_count 19"));
    /* column-major and padded rows: the last offset + 1 is the need */
    assert_status_ok(ctx, check(ctx, 5, 4, 20, 1, 4));
    assert_status(BRK_E_SIZE_MISMATCH, check(ctx, 5, 4, 19, 1, 4));
    assert_status_ok(ctx, check(ctx, 5, 4, 29, 8, 1));
    assert_status(BRK_E_SIZE_MISMATCH, check(ctx, 5, 4, 28, 8, 1));
    /* cells that share elements are the caller's business here */
    assert_status_ok(ctx, check(ctx, 5, 4, 8, 1, 1));
    /* no cells: any buffer */
    assert_status_ok(ctx, check(ctx, 0, 4, 0, 7, 7));
    assert_status_ok(ctx, check(ctx, 5, 0, 0, -7, -7));
    /* a negative stride only along a dimension of one cell */
    assert_status(BRK_E_SIZE_MISMATCH, check(ctx, 5, 4, 100, -5, 1));
    assert_non_null(strstr(brk_ctx_last_error(ctx), "before the start"));
    assert_status(BRK_E_SIZE_MISMATCH, check(ctx, 5, 4, 100, 20, -1));
    assert_status_ok(ctx, check(ctx, 1, 4, 4, 1, -9));
    assert_status_ok(ctx, check(ctx, 5, 1, 5, -9, 1));
    assert_status_ok(ctx, check(ctx, 1, 1, 1, PTRDIFF_MIN, PTRDIFF_MIN));
    /* offsets up to PTRDIFF_MAX, not one more */
    assert_status_ok(ctx, check(ctx, 1, 2, HUGE_COUNT, PTRDIFF_MAX, 1));
    assert_status_ok(ctx, check(ctx, 2, 3, HUGE_COUNT, PTRDIFF_MAX / 2, 1));
    assert_status(BRK_E_SIZE_MISMATCH,
                  check(ctx, 3, 3, HUGE_COUNT, PTRDIFF_MAX / 2, 1));
    assert_non_null(strstr(brk_ctx_last_error(ctx), "overflow"));
    assert_status(BRK_E_SIZE_MISMATCH,
                  check(ctx, 2, 2, HUGE_COUNT, PTRDIFF_MAX, 1));
    assert_status(BRK_E_SIZE_MISMATCH,
                  check(ctx, 2, 2, (size_t)PTRDIFF_MAX, PTRDIFF_MAX, 0));
    assert_status_ok(ctx, check(ctx, 2, 2, (size_t)PTRDIFF_MAX + 1,
                                PTRDIFF_MAX, 0));
    /* products that overflow size_t as well */
    assert_status(BRK_E_SIZE_MISMATCH,
                  check(ctx, HUGE_COUNT, 2, HUGE_COUNT, 1, 2));
    assert_status(BRK_E_SIZE_MISMATCH,
                  check(ctx, 2, HUGE_COUNT, HUGE_COUNT, PTRDIFF_MAX, 1));
    /* rows too long for row-major strides */
    assert_status(BRK_E_SIZE_MISMATCH, check(ctx, HUGE_COUNT, 1,
                                             HUGE_COUNT, 0, 0));
    /* without a context: the status alone */
    assert_status(BRK_E_SIZE_MISMATCH, check(NULL, 5, 4, 19, 0, 0));
}

/* ---- the output APIs --------------------------------------------------- */

static brk_grid *rooms(brk_ctx *ctx, size_t w, size_t h)
{
    brk_grid *g = NULL;
    size_t x, y;
    assert_status_ok(ctx, brk_grid_new(ctx, w, h, &g));
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            if (x == 0 || y == 0 || x == w - 1 || y == h - 1 ||
                (x == w / 3 && y != h / 2) || (y == h / 3 && x > w / 2) ||
                (x == 2 * w / 3 && y > 2 * h / 3 && y < h - 3))
                assert_status_ok(ctx,
                                 brk_grid_set(g, x, y, BRK_CELL_OCCUPIED));
    return g;
}

static void test_strided_grid_export(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = rooms(ctx, W, H), *line = rooms(ctx, W, 1);
    uint8_t buf[4 * W * H];
    ptrdiff_t rs, cs;
    size_t i, k;
    memset(buf, 0xAB, sizeof buf);
    for (k = 0; k < N_HUGE; k++) {
        huge_case(k, W, H, &rs, &cs);
        assert_status(BRK_E_SIZE_MISMATCH,
                      brk_grid_export(g, buf, HUGE_COUNT, rs, cs));
    }
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_grid_export(g, buf, sizeof buf, -W, 1));
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_grid_export(g, buf, W * H - 1, 0, 0));
    for (i = 0; i < sizeof buf; i++)
        assert_int_equal(buf[i], 0xAB);
    /* a stride along a dimension of one cell is never used */
    assert_status_ok(ctx, brk_grid_export(line, buf, W, -1000, 1));
    for (i = 0; i < W; i++)
        assert_int_equal(buf[i], brk_grid_get(line, i, 0));
    assert_status_ok(ctx, brk_grid_export(g, buf, W * H, 0, 0));
    brk_grid_free(line);
    brk_grid_free(g);
}

static void test_strided_dt_manhattan(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = rooms(ctx, W, H);
    uint32_t buf[4 * W * H];
    ptrdiff_t rs, cs;
    size_t i, k;
    for (i = 0; i < 4 * W * H; i++)
        buf[i] = 7;
    for (k = 0; k < N_HUGE; k++) {
        brk_status st;
        huge_case(k, W, H, &rs, &cs);
        st = brk_dt_manhattan(ctx, g, BRK_DT_INFINITY, buf, HUGE_COUNT, rs,
                              cs);
        /* negative strides, and strides that make cells share elements,
         * are INVALID_ARGUMENT here (brk_dt_manhattan(3)); the rest
         * reaches past any buffer */
        if (rs < 0 || cs < 0 || rs == cs)
            assert_status(BRK_E_INVALID_ARGUMENT, st);
        else
            assert_status(BRK_E_SIZE_MISMATCH, st);
    }
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_dt_manhattan(ctx, g, BRK_DT_INFINITY, buf, W * H - 1,
                                   0, 0));
    for (i = 0; i < 4 * W * H; i++)
        assert_int_equal(buf[i], 7);
    assert_status_ok(ctx, brk_dt_manhattan(ctx, g, BRK_DT_INFINITY, buf,
                                           2 * W * H, 1, 2 * H));
    brk_grid_free(g);
}

/* brk_report_labels and brk_scenario_labels through one signature. */
typedef brk_status (*labels_fn)(const void *obj, uint16_t *out,
                                size_t count, ptrdiff_t rs, ptrdiff_t cs);

static brk_status report_labels(const void *obj, uint16_t *out,
                                size_t count, ptrdiff_t rs, ptrdiff_t cs)
{
    return brk_report_labels(obj, out, count, rs, cs);
}

static brk_status scenario_labels(const void *obj, uint16_t *out,
                                  size_t count, ptrdiff_t rs, ptrdiff_t cs)
{
    return brk_scenario_labels(obj, out, count, rs, cs);
}

/* The labels of a w x h map: refused strides write nothing, column-major
 * strides that fit are taken. */
static void check_labels(brk_ctx *ctx, labels_fn fn, const void *obj,
                         size_t w, size_t h)
{
    size_t i, k, n = 4 * w * h;
    uint16_t *buf = malloc(n * sizeof *buf);
    ptrdiff_t rs, cs;
    assert_true(w >= 3 && h >= 3);
    assert_non_null(buf);
    for (i = 0; i < n; i++)
        buf[i] = 7;
    for (k = 0; k < N_HUGE; k++) {
        huge_case(k, w, h, &rs, &cs);
        assert_status(BRK_E_SIZE_MISMATCH, fn(obj, buf, HUGE_COUNT, rs, cs));
    }
    assert_status(BRK_E_SIZE_MISMATCH, fn(obj, buf, n, -(ptrdiff_t)w, 1));
    assert_status(BRK_E_SIZE_MISMATCH, fn(obj, buf, n, (ptrdiff_t)w, -1));
    assert_status(BRK_E_SIZE_MISMATCH, fn(obj, buf, w * h - 1, 0, 0));
    for (i = 0; i < n; i++)
        assert_int_equal(buf[i], 7);
    assert_status_ok(ctx, fn(obj, buf, w * h, 1, (ptrdiff_t)h));
    free(buf);
}

static void test_strided_report_labels(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = rooms(ctx, 60, 40);
    brk_report *rep = NULL;
    assert_status_ok(ctx, brk_analyze(ctx, g, g, &rep));
    assert_int_equal(brk_report_width(rep), 60);
    check_labels(ctx, report_labels, rep, 60, 40);
    brk_report_free(rep);
    brk_grid_free(g);
}

static void test_strided_scenario_labels(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = rooms(ctx, 60, 40);
    brk_scenario *sc = NULL;
    assert_status_ok(ctx, brk_perturb(ctx, g, &sc));
    check_labels(ctx, scenario_labels, sc,
                 brk_grid_width(brk_scenario_map(sc)),
                 brk_grid_height(brk_scenario_map(sc)));
    brk_scenario_free(sc);
    brk_grid_free(g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_strided_rule),
        cmocka_unit_test(test_strided_grid_export),
        cmocka_unit_test(test_strided_dt_manhattan),
        cmocka_unit_test(test_strided_report_labels),
        cmocka_unit_test(test_strided_scenario_labels),
    };
    return cmocka_run_group_tests(tests, brk_test_ctx_setup,
                                  brk_test_ctx_teardown);
}
