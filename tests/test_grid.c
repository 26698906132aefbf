/* test_grid.c - brk_grid_new/wrap/copy/get/set/count/export/transform. */
#include "brk_test.h"

#include <math.h>

#define W 7
#define H 5

/* A deterministic pattern of the three codes. */
static uint8_t pattern(size_t x, size_t y)
{
    return (uint8_t)((x * 3 + y * 5 + x * y) % 3);
}

static brk_grid *make_pattern(brk_ctx *ctx)
{
    brk_grid *g = NULL;
    size_t x, y;
    assert_status_ok(ctx, brk_grid_new(ctx, W, H, &g));
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++)
            assert_status_ok(ctx, brk_grid_set(g, x, y, (brk_cell)pattern(x, y)));
    return g;
}

static void assert_same_cells(const brk_grid *a, const brk_grid *b)
{
    size_t x, y;
    assert_int_equal(brk_grid_width(a), brk_grid_width(b));
    assert_int_equal(brk_grid_height(a), brk_grid_height(b));
    for (y = 0; y < brk_grid_height(a); y++)
        for (x = 0; x < brk_grid_width(a); x++)
            assert_int_equal(brk_grid_get(a, x, y), brk_grid_get(b, x, y));
}

static void test_grid_new_all_free(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = NULL;
    double ox = 1, oy = 1, oyaw = 1;
    assert_status_ok(ctx, brk_grid_new(ctx, W, H, &g));
    assert_int_equal(brk_grid_width(g), W);
    assert_int_equal(brk_grid_height(g), H);
    assert_int_equal(brk_grid_count(g, BRK_CELL_FREE), W * H);
    assert_int_equal(brk_grid_count(g, BRK_CELL_OCCUPIED), 0);
    assert_true(brk_grid_resolution(g) == 0.0);
    brk_grid_origin(g, &ox, &oy, &oyaw);
    assert_true(ox == 0.0 && oy == 0.0 && oyaw == 0.0);
    assert_int_equal(brk_grid_get(g, W, 0), -1);
    assert_int_equal(brk_grid_get(g, 0, H), -1);
    brk_grid_free(g);
    brk_grid_free(NULL);
}

static void test_grid_new_refuses_bad_sizes(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = (brk_grid *)1;
    assert_status(BRK_E_INVALID_ARGUMENT, brk_grid_new(ctx, 0, 3, &g));
    assert_null(g);
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_MAX_CELLS, 100));
    assert_status(BRK_E_TOO_LARGE, brk_grid_new(ctx, 11, 10, &g));
    assert_non_null(strstr(brk_ctx_last_error(ctx), "max_cells"));
    assert_status(BRK_E_TOO_LARGE,
                  brk_grid_new(ctx, (size_t)-1 / 2, (size_t)-1 / 2, &g));
    assert_status_ok(ctx, brk_grid_new(ctx, 10, 10, &g));
    brk_grid_free(g);
    brk_param_reset(ctx);
}

static void test_grid_set_get_count(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = make_pattern(ctx);
    size_t x, y, n[3] = {0, 0, 0};
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            assert_int_equal(brk_grid_get(g, x, y), pattern(x, y));
            n[pattern(x, y)]++;
        }
    assert_int_equal(brk_grid_count(g, BRK_CELL_FREE), n[0]);
    assert_int_equal(brk_grid_count(g, BRK_CELL_OCCUPIED), n[1]);
    assert_int_equal(brk_grid_count(g, BRK_CELL_UNKNOWN), n[2]);
    assert_status(BRK_E_OUT_OF_RANGE, brk_grid_set(g, W, 0, BRK_CELL_FREE));
    assert_status(BRK_E_OUT_OF_RANGE, brk_grid_set(g, 0, 0, (brk_cell)3));
    assert_status(BRK_E_INVALID_ARGUMENT, brk_grid_set(NULL, 0, 0, 0));
    brk_grid_free(g);
}

/* Counts of a grid wide enough for the word-at-a-time count, owned and
 * wrapped with padded rows, against a cell-by-cell count. */
static void test_grid_count_wide(void **state)
{
    brk_ctx *ctx = *state;
    enum { CW = 37, CH = 11, PAD = 43 };
    static uint8_t buf[CH * PAD];
    brk_grid *g = NULL, *w = NULL;
    size_t x, y, n[3] = {0, 0, 0};
    unsigned v = 12345u;
    int c;
    assert_status_ok(ctx, brk_grid_new(ctx, CW, CH, &g));
    memset(buf, 0x7e, sizeof buf); /* padding: no cell code */
    for (y = 0; y < CH; y++)
        for (x = 0; x < CW; x++) {
            v = v * 1103515245u + 12345u;
            c = (int)((v >> 16) % 3u);
            assert_status_ok(ctx, brk_grid_set(g, x, y, (brk_cell)c));
            buf[y * PAD + x] = (uint8_t)c;
            n[c]++;
        }
    assert_status_ok(ctx, brk_grid_wrap(ctx, buf, CW, CH, PAD, 1,
                                        BRK_WRAP_CODES, &w));
    for (c = 0; c < 3; c++) {
        assert_int_equal(brk_grid_count(g, (brk_cell)c), n[c]);
        assert_int_equal(brk_grid_count(w, (brk_cell)c), n[c]);
    }
    assert_int_equal(brk_grid_count(g, (brk_cell)7), 0);
    assert_int_equal(brk_grid_count(g, (brk_cell)(256 + BRK_CELL_FREE)), 0);
    assert_int_equal(brk_grid_count(w, (brk_cell)(256 + BRK_CELL_FREE)), 0);
    brk_grid_free(w);
    brk_grid_free(g);
}

static void test_grid_wrap_row_major(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = make_pattern(ctx), *w = NULL;
    uint8_t buf[H][W];
    size_t x, y;
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++)
            buf[y][x] = pattern(x, y);
    assert_status_ok(ctx, brk_grid_wrap(ctx, buf, W, H, W, 1,
                                        BRK_WRAP_CODES, &w));
    assert_same_cells(ref, w);
    assert_int_equal(brk_grid_count(w, BRK_CELL_OCCUPIED),
                     brk_grid_count(ref, BRK_CELL_OCCUPIED));
    brk_grid_free(w);
    brk_grid_free(ref);
}

static void test_grid_wrap_column_major(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = make_pattern(ctx), *w = NULL, *c = NULL;
    uint8_t buf[W * H]; /* MATLAB H x W: element (row y, col x) at x*H + y */
    size_t x, y;
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++)
            buf[x * H + y] = pattern(x, y);
    assert_status_ok(ctx, brk_grid_wrap(ctx, buf, W, H, 1, H,
                                        BRK_WRAP_CODES, &w));
    assert_same_cells(ref, w);
    assert_status_ok(ctx, brk_grid_copy(ctx, w, &c));
    assert_same_cells(ref, c);
    brk_grid_free(c);
    brk_grid_free(w);
    brk_grid_free(ref);
}

static void test_grid_wrap_negative_strides(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = make_pattern(ctx), *w = NULL;
    uint8_t buf[H][W];
    size_t x, y;
    /* Stored flipped both ways; the view starts at the last byte. */
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++)
            buf[H - 1 - y][W - 1 - x] = pattern(x, y);
    assert_status_ok(ctx, brk_grid_wrap(ctx, &buf[H - 1][W - 1], W, H, -W,
                                        -1, BRK_WRAP_CODES, &w));
    assert_same_cells(ref, w);
    brk_grid_free(w);
    brk_grid_free(ref);
}

static void test_grid_wrap_is_read_only(void **state)
{
    brk_ctx *ctx = *state;
    uint8_t buf[4] = {0, 1, 2, 0};
    brk_grid *w = NULL, *c = NULL;
    assert_status_ok(ctx, brk_grid_wrap(ctx, buf, 2, 2, 2, 1, BRK_WRAP_CODES,
                                        &w));
    assert_status(BRK_E_NOT_SUPPORTED,
                  brk_grid_set(w, 0, 0, BRK_CELL_OCCUPIED));
    assert_int_equal(buf[0], 0);
    assert_status_ok(ctx, brk_grid_copy(ctx, w, &c));
    assert_status_ok(ctx, brk_grid_set(c, 0, 0, BRK_CELL_OCCUPIED));
    assert_int_equal(brk_grid_get(c, 0, 0), BRK_CELL_OCCUPIED);
    assert_int_equal(brk_grid_get(w, 0, 0), BRK_CELL_FREE);
    brk_grid_free(c);
    brk_grid_free(w);
}

static void test_grid_wrap_codes_validated(void **state)
{
    brk_ctx *ctx = *state;
    uint8_t buf[4] = {0, 1, 3, 0};
    brk_grid *w = (brk_grid *)1;
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_grid_wrap(ctx, buf, 2, 2, 2, 1, BRK_WRAP_CODES, &w));
    assert_null(w);
    assert_non_null(strstr(brk_ctx_last_error(ctx), "(0, 1)"));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_grid_wrap(ctx, NULL, 2, 2, 2, 1, BRK_WRAP_CODES, &w));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_grid_wrap(ctx, buf, 2, 2, 2, 1, 7u, &w));
}

static void test_grid_wrap_nonzero(void **state)
{
    brk_ctx *ctx = *state;
    uint8_t buf[6] = {0, 255, 7, 0, 1, 0};
    brk_grid *w = NULL;
    assert_status_ok(ctx, brk_grid_wrap(ctx, buf, 3, 2, 3, 1,
                                        BRK_WRAP_NONZERO, &w));
    assert_int_equal(brk_grid_get(w, 0, 0), BRK_CELL_FREE);
    assert_int_equal(brk_grid_get(w, 1, 0), BRK_CELL_OCCUPIED);
    assert_int_equal(brk_grid_get(w, 2, 0), BRK_CELL_OCCUPIED);
    assert_int_equal(brk_grid_get(w, 1, 1), BRK_CELL_OCCUPIED);
    assert_int_equal(brk_grid_count(w, BRK_CELL_OCCUPIED), 3);
    assert_int_equal(brk_grid_count(w, BRK_CELL_FREE), 3);
    assert_int_equal(brk_grid_count(w, BRK_CELL_UNKNOWN), 0);
    brk_grid_free(w);
}

static void test_grid_pair_resolution(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = make_pattern(ctx), *m = make_pattern(ctx);
    /* neither known, or no grids */
    assert_true(brk_grid_pair_resolution(r, m) == 0.0);
    assert_true(brk_grid_pair_resolution(NULL, NULL) == 0.0);
    /* only the map's */
    assert_status_ok(ctx, brk_grid_set_resolution(m, 0.1));
    assert_true(brk_grid_pair_resolution(r, m) == 0.1);
    assert_true(brk_grid_pair_resolution(NULL, m) == 0.1);
    /* the reference's first: the transforms' shifts are its cells */
    assert_status_ok(ctx, brk_grid_set_resolution(r, 0.05));
    assert_true(brk_grid_pair_resolution(r, m) == 0.05);
    assert_true(brk_grid_pair_resolution(m, r) == 0.1);
    assert_true(brk_grid_pair_resolution(r, NULL) == 0.05);
    brk_grid_free(m);
    brk_grid_free(r);
}

static void test_grid_copy_keeps_metadata(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = make_pattern(ctx), *c = NULL;
    double x, y, yaw;
    assert_status_ok(ctx, brk_grid_set_resolution(g, 0.05));
    assert_status_ok(ctx, brk_grid_set_origin(g, -1.5, 2.25, 0.5));
    assert_status(BRK_E_OUT_OF_RANGE, brk_grid_set_resolution(g, -1));
    assert_status(BRK_E_OUT_OF_RANGE, brk_grid_set_resolution(g, NAN));
    assert_status(BRK_E_OUT_OF_RANGE, brk_grid_set_origin(g, NAN, 0, 0));
    assert_status_ok(ctx, brk_grid_copy(ctx, g, &c));
    assert_same_cells(g, c);
    assert_true(brk_grid_resolution(c) == 0.05);
    brk_grid_origin(c, &x, &y, &yaw);
    assert_true(x == -1.5 && y == 2.25 && yaw == 0.5);
    /* The copy is independent. */
    assert_status_ok(ctx, brk_grid_set(c, 0, 0, BRK_CELL_UNKNOWN));
    assert_status_ok(ctx, brk_grid_set(g, 0, 0, BRK_CELL_OCCUPIED));
    assert_int_equal(brk_grid_get(c, 0, 0), BRK_CELL_UNKNOWN);
    brk_grid_free(c);
    brk_grid_free(g);
}

static void test_grid_export_strides(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = make_pattern(ctx), *back = NULL;
    uint8_t rm[W * H], cm[W * H], big[W * H * 2];
    size_t x, y;
    assert_status_ok(ctx, brk_grid_export(g, rm, sizeof rm, 0, 0));
    assert_status_ok(ctx, brk_grid_export(g, cm, sizeof cm, 1, H));
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            assert_int_equal(rm[y * W + x], pattern(x, y));
            assert_int_equal(cm[x * H + y], pattern(x, y));
        }
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_grid_export(g, rm, sizeof rm - 1, 0, 0));
    assert_status(BRK_E_SIZE_MISMATCH, brk_grid_export(g, big, sizeof big,
                                                       2 * W + 1, 2));
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_grid_export(g, big, sizeof big, -W, 1));
    assert_status_ok(ctx, brk_grid_export(g, big, sizeof big, 2 * W, 1));
    assert_status_ok(ctx, brk_grid_wrap(ctx, big, W, H, 2 * W, 1,
                                        BRK_WRAP_CODES, &back));
    assert_same_cells(g, back);
    brk_grid_free(back);
    brk_grid_free(g);
}

static void test_grid_transform_identity_and_shift(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = make_pattern(ctx), *t = NULL;
    brk_pose2 id = {0, 0, 0}, sh = {0, 2, -1};
    size_t x, y;
    assert_status_ok(ctx, brk_grid_transform(ctx, g, &id, W, H, &t));
    assert_same_cells(g, t);
    brk_grid_free(t);
    assert_status_ok(ctx, brk_grid_transform(ctx, g, &sh, W, H, &t));
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            /* target (x, y) takes source (x - 2, y + 1) */
            long sx = (long)x - 2, sy = (long)y + 1;
            int want = (sx < 0 || sy >= H) ? BRK_CELL_UNKNOWN
                                           : pattern((size_t)sx, (size_t)sy);
            assert_int_equal(brk_grid_get(t, x, y), want);
        }
    brk_grid_free(t);
    brk_grid_free(g);
}

static void test_grid_transform_rotation_convention(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = NULL, *t = NULL;
    /* A single occupied cell at (3, 1); rotate +90 degrees about the
     * origin and shift by (10, 0): x' = -y + 10 = 9, y' = x = 3. */
    brk_pose2 p = {1.57079632679489661923, 10, 0};
    assert_status_ok(ctx, brk_grid_new(ctx, 5, 5, &g));
    assert_status_ok(ctx, brk_grid_set(g, 3, 1, BRK_CELL_OCCUPIED));
    assert_status_ok(ctx, brk_grid_transform(ctx, g, &p, 12, 12, &t));
    assert_int_equal(brk_grid_count(t, BRK_CELL_OCCUPIED), 1);
    assert_int_equal(brk_grid_get(t, 9, 3), BRK_CELL_OCCUPIED);
    /* Outside the rotated source: unknown. */
    assert_int_equal(brk_grid_get(t, 0, 0), BRK_CELL_UNKNOWN);
    assert_int_equal(brk_grid_get(t, 11, 11), BRK_CELL_UNKNOWN);
    assert_int_equal(brk_grid_get(t, 8, 2), BRK_CELL_FREE);
    assert_int_equal(brk_grid_count(t, BRK_CELL_FREE), 24);
    brk_grid_free(t);
    p.theta = NAN;
    assert_status(BRK_E_OUT_OF_RANGE,
                  brk_grid_transform(ctx, g, &p, 12, 12, &t));
    assert_null(t);
    brk_grid_free(g);
}

static void test_grid_wrap_refuses_overflowing_strides(void **state)
{
    brk_ctx *ctx = *state;
    uint8_t buf[4] = {0, 0, 0, 0};
    brk_grid *w = (brk_grid *)1;
    /* 2 * huge is one past PTRDIFF_MAX */
    ptrdiff_t huge = (ptrdiff_t)(((size_t)-1) >> 2) + 1;
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_grid_wrap(ctx, buf, 2, 3, huge, 1, BRK_WRAP_NONZERO,
                                &w));
    assert_null(w);
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_grid_wrap(ctx, buf, 3, 2, 1, -huge, BRK_WRAP_NONZERO,
                                &w));
    assert_non_null(strstr(brk_ctx_last_error(ctx), "strides"));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_grid_wrap(ctx, buf, 0, 2, 1, 1, BRK_WRAP_NONZERO, &w));
}

static void test_grid_transform_wrapped_equals_copy(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = make_pattern(ctx), *w = NULL, *a = NULL, *b = NULL;
    uint8_t buf[W * H];
    brk_pose2 p = {0.3, 1.5, -0.75};
    size_t x, y;
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++)
            buf[x * H + y] = pattern(x, y);
    assert_status_ok(ctx, brk_grid_wrap(ctx, buf, W, H, 1, H,
                                        BRK_WRAP_CODES, &w));
    assert_status_ok(ctx, brk_grid_transform(ctx, w, &p, W + 3, H + 2, &a));
    assert_status_ok(ctx, brk_grid_transform(ctx, ref, &p, W + 3, H + 2, &b));
    assert_same_cells(a, b);
    /* Nearest neighbour: every known target cell copies some source cell,
     * so no state appears that the source lacks. */
    assert_true(brk_grid_count(a, BRK_CELL_UNKNOWN) >=
                brk_grid_count(ref, BRK_CELL_UNKNOWN));
    brk_grid_free(a);
    brk_grid_free(b);
    brk_grid_free(w);
    brk_grid_free(ref);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grid_new_all_free),
        cmocka_unit_test(test_grid_new_refuses_bad_sizes),
        cmocka_unit_test(test_grid_set_get_count),
        cmocka_unit_test(test_grid_count_wide),
        cmocka_unit_test(test_grid_wrap_row_major),
        cmocka_unit_test(test_grid_wrap_column_major),
        cmocka_unit_test(test_grid_wrap_negative_strides),
        cmocka_unit_test(test_grid_wrap_is_read_only),
        cmocka_unit_test(test_grid_wrap_codes_validated),
        cmocka_unit_test(test_grid_wrap_nonzero),
        cmocka_unit_test(test_grid_copy_keeps_metadata),
        cmocka_unit_test(test_grid_pair_resolution),
        cmocka_unit_test(test_grid_export_strides),
        cmocka_unit_test(test_grid_transform_identity_and_shift),
        cmocka_unit_test(test_grid_transform_rotation_convention),
        cmocka_unit_test(test_grid_wrap_refuses_overflowing_strides),
        cmocka_unit_test(test_grid_transform_wrapped_equals_copy),
    };
    return cmocka_run_group_tests_name("grid", tests, brk_test_ctx_setup,
                                       brk_test_ctx_teardown);
}
