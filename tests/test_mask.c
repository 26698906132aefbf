/* test_mask.c - masking (mask.c): the masker's list of occupied cells,
 * its wall directions, the distance test, and the growing, estimating and
 * explaining of regions of T, on rooms() against themselves. */
#define BRK_TEST_ROOMS /* rooms() */
#include "brk_test.h"
#include "mask.h"

#include <math.h>

/* brki_masker_index() finds each occupied cell's place in the list of
 * them, and no place for any other cell. */
static void test_mask_index(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 300, 220, 5);
    brki_masker *mk = NULL;
    const uint32_t *occ;
    size_t n, k, i, others = 0;
    assert_status_ok(ctx, brki_masker_new(ctx, r, r, 0.0, 12.0, &mk));
    n = brki_masker_occupied(mk, &occ);
    assert_true(n > 1000);
    for (k = 0; k < n; k++)
        assert_int_equal(brki_masker_index(mk, occ[k]), k);
    for (i = 0, k = 0; i < 300 * 220; i++) {
        if (k < n && occ[k] == i) {
            k++;
            continue;
        }
        assert_true(brki_masker_index(mk, i) == (size_t)-1);
        others++;
    }
    assert_int_equal(k, n);
    assert_int_equal(others, 300 * 220 - n);
    assert_true(brki_masker_index(mk, 300 * 220) == (size_t)-1);
    assert_true(brki_masker_index(mk, (size_t)-2) == (size_t)-1);
    brki_masker_free(mk);
    brk_grid_free(r);
}

/* The sampled estimate that spares growing hypotheses that cannot win
 * follows the exact number of agreeing cells: all of R under the identity,
 * none far off, and a share in between for a part of the map. */
static void test_mask_estimate(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 300, 220, 5);
    brki_masker *mk = NULL;
    const uint32_t *occ;
    uint32_t *taken;
    size_t n, k, exact = 0, ntaken = 0, est, grown;
    brk_pose2 id = {0.0, 0.0, 0.0}, far = {0.0, 5000.0, 0.0};
    assert_status_ok(ctx, brki_masker_new(ctx, r, r, 0.0, 12.0, &mk));
    n = brki_masker_occupied(mk, &occ);
    assert_true(n > 1000);
    taken = calloc(n, sizeof *taken);
    assert_non_null(taken);
    est = brki_mask_estimate(mk, &id, 8);
    assert_true((double)est > 0.85 * (double)n &&
                (double)est < 1.15 * (double)n);
    assert_int_equal(brki_mask_estimate(mk, &far, 8), 0);
    /* half of the cells taken by an earlier partition (and a cell that is
     * not occupied, which brki_mask_take ignores) */
    for (k = 0; k < n; k++)
        if ((occ[k] % 300) < 150)
            taken[ntaken++] = occ[k];
        else
            exact++;
    brki_mask_take(mk, taken, ntaken);
    taken[0] = 150 * 300 + 150; /* free: inside a room */
    assert_int_equal(brk_grid_get(r, 150, 150), BRK_CELL_FREE);
    brki_mask_take(mk, taken, 1);
    est = brki_mask_estimate(mk, &id, 8);
    assert_true((double)est > 0.8 * (double)exact &&
                (double)est < 1.2 * (double)exact);
    /* growing takes only what is left of T */
    grown = brki_mask_grow(mk, &id, taken);
    assert_true(grown > 0 && grown <= exact);
    for (k = 0; k < grown; k++)
        assert_true(taken[k] % 300 >= 150);
    free(taken);
    brki_masker_free(mk);
    brk_grid_free(r);
}

/* A window's cells less those a found partition explains: under the
 * identity every cell of R against itself lies on R, far off none does,
 * and the cells kept keep their order. */
static void test_mask_unexplained(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 300, 220, 5);
    brki_masker *mk = NULL;
    const uint32_t *occ;
    uint32_t *cells;
    size_t n, k, m;
    brk_pose2 poses[2] = {{0.0, 5000.0, 0.0}, {0.0, 0.0, 0.0}};
    assert_status_ok(ctx, brki_masker_new(ctx, r, r, 0.0, 12.0, &mk));
    n = brki_masker_occupied(mk, &occ);
    assert_true(n > 1000);
    cells = calloc(n, sizeof *cells);
    assert_non_null(cells);
    /* every third cell, far off: all kept, in order */
    for (k = m = 0; k < n; k += 3)
        cells[m++] = occ[k];
    assert_int_equal(brki_mask_unexplained(mk, poses, 1, cells, m), m);
    for (k = 0; k < m; k++)
        assert_int_equal(cells[k], occ[3 * k]);
    /* no partition yet: all kept */
    memcpy(cells, occ, n * sizeof *cells);
    assert_int_equal(brki_mask_unexplained(mk, poses, 0, cells, n), n);
    /* the identity among the poses explains every cell */
    assert_int_equal(brki_mask_unexplained(mk, poses, 2, cells, n), 0);
    free(cells);
    brki_masker_free(mk);
    /* the same rooms with a short wall inside a room that R lacks: under
     * the identity only its cells are left */
    {
        brk_grid *m2 = rooms(ctx, 300, 220, 5);
        size_t x;
        for (x = 140; x <= 160; x++) {
            assert_int_equal(brk_grid_get(m2, x, 150), BRK_CELL_FREE);
            brk_grid_set(m2, x, 150, BRK_CELL_OCCUPIED);
        }
        assert_status_ok(ctx, brki_masker_new(ctx, r, m2, 0.0, 12.0, &mk));
        n = brki_masker_occupied(mk, &occ);
        cells = calloc(n, sizeof *cells);
        assert_non_null(cells);
        memcpy(cells, occ, n * sizeof *cells);
        m = brki_mask_unexplained(mk, &poses[1], 1, cells, n);
        assert_int_equal(m, 21);
        for (k = 0; k < m; k++)
            assert_int_equal(cells[k], 150 * 300 + 140 + k);
        brk_grid_free(m2);
    }
    free(cells);
    brki_masker_free(mk);
    brk_grid_free(r);
}

/* The wall direction of a map cell, summed over its window cell by cell:
 * the definition the masker's column sums must reproduce exactly. */
static unsigned direction_by_cells(const brk_grid *g, long x, long y, long r)
{
    long n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, xx, yy;
    double mx, my, cxx, cyy, cxy, tr, deg;
    int q;
    for (yy = y - r; yy <= y + r; yy++)
        for (xx = x - r; xx <= x + r; xx++) {
            long dx = xx - x, dy = yy - y;
            if (xx < 0 || yy < 0 || xx >= (long)brk_grid_width(g) ||
                yy >= (long)brk_grid_height(g) ||
                brk_grid_get(g, (size_t)xx, (size_t)yy) != BRK_CELL_OCCUPIED)
                continue;
            n++;
            sx += dx;
            sy += dy;
            sxx += dx * dx;
            syy += dy * dy;
            sxy += dx * dy;
        }
    if (n < 3)
        return 255;
    mx = (double)sx / (double)n;
    my = (double)sy / (double)n;
    cxx = (double)sxx / (double)n - mx * mx;
    cyy = (double)syy / (double)n - my * my;
    cxy = (double)sxy / (double)n - mx * my;
    tr = cxx + cyy;
    if (tr <= 1e-12 ||
        sqrt((cxx - cyy) * (cxx - cyy) + 4.0 * cxy * cxy) < 0.5 * tr)
        return 255;
    deg = 0.5 * atan2(2.0 * cxy, cxx - cyy) * (180.0 / 3.14159265358979323846);
    if (deg < 0.0)
        deg += 180.0;
    q = (int)floor(deg + 0.5);
    return q >= 180 ? (unsigned)(q - 180) : (unsigned)q;
}

/* The masker's wall directions (from sums over the columns of a moving
 * band of rows) are those of the window summed cell by cell, at every
 * occupied cell: walls at several angles, specks, cells at the edges. */
static void test_mask_directions(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = rooms(ctx, 160, 120, 9);
    brki_masker *mk = NULL;
    const uint32_t *occ;
    size_t n, k, clear = 0;
    long r, t;
    /* slanted walls, a speck and the grid's corners and edges */
    for (t = 0; t < 90; t++) {
        brk_grid_set(g, (size_t)(20 + t), (size_t)(10 + t / 3),
                     BRK_CELL_OCCUPIED);
        brk_grid_set(g, (size_t)(150 - t / 2), (size_t)(20 + t),
                     BRK_CELL_OCCUPIED);
    }
    brk_grid_set(g, 0, 0, BRK_CELL_OCCUPIED);
    brk_grid_set(g, 159, 119, BRK_CELL_OCCUPIED);
    brk_grid_set(g, 159, 60, BRK_CELL_OCCUPIED);
    brk_grid_set(g, 80, 0, BRK_CELL_OCCUPIED);
    brk_grid_set(g, 81, 0, BRK_CELL_OCCUPIED);
    assert_status_ok(ctx, brki_masker_new(ctx, g, g, 0.0, 12.0, &mk));
    n = brki_masker_occupied(mk, &occ);
    r = (long)ceil(2.0 * brki_masker_spacing(mk, 0));
    r = r < 3 ? 3 : r > 24 ? 24 : r;
    assert_true(n > 500);
    for (k = 0; k < n; k++) {
        long x = (long)(occ[k] % 160), y = (long)(occ[k] / 160);
        unsigned d = brki_masker_direction(mk, occ[k]);
        assert_int_equal(d, direction_by_cells(g, x, y, r));
        clear += d != 255;
    }
    assert_true(clear > n / 2); /* mostly walls with a clear direction */
    assert_int_equal(brki_masker_direction(mk, 60 * 160 + 60), 255);
    brki_masker_free(mk);
    brk_grid_free(g);
}

/* The distance test of every occupied cell under a transform, as bits:
 * the same as looking for an occupied reference cell within the masker's
 * tolerance (L1) of the cell's rounded image, one cell at a time. */
static void test_mask_near(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 200, 150, 3);
    brki_masker *mk = NULL;
    const uint32_t *occ;
    uint64_t *bits;
    brk_pose2 pose = {0.03, 4.4, -2.6};
    size_t n, k, on = 0, off = 0;
    long tol, dx, dy;
    double c = cos(pose.theta), sn = sin(pose.theta);
    assert_status_ok(ctx, brki_masker_new(ctx, r, r, 0.0, 12.0, &mk));
    n = brki_masker_occupied(mk, &occ);
    tol = brki_masker_dist_tol(mk);
    assert_int_equal(brki_mask_near_words(mk), (n + 63) / 64);
    bits = malloc(brki_mask_near_words(mk) * sizeof *bits);
    assert_non_null(bits);
    memset(bits, 0xa5, brki_mask_near_words(mk) * sizeof *bits);
    brki_mask_near(mk, &pose, bits);
    for (k = 0; k < n; k++) {
        double x = (double)(occ[k] % 200), y = (double)(occ[k] / 200);
        long X = (long)floor(c * x - sn * y + pose.tx + 0.5);
        long Y = (long)floor(sn * x + c * y + pose.ty + 0.5);
        int want = 0, got = (int)((bits[k / 64] >> (k % 64)) & 1u);
        for (dy = -tol; dy <= tol && !want; dy++)
            for (dx = -tol; dx <= tol && !want; dx++) {
                long xx = X + dx, yy = Y + dy;
                if (labs(dx) + labs(dy) > tol || xx < 0 || yy < 0 ||
                    xx >= 200 || yy >= 150 || X < 0 || Y < 0 || X >= 200 ||
                    Y >= 150)
                    continue;
                want = brk_grid_get(r, (size_t)xx, (size_t)yy) ==
                       BRK_CELL_OCCUPIED;
            }
        assert_int_equal(got, want);
        on += (size_t)got;
        off += (size_t)!got;
    }
    assert_true(on > n / 4 && off > n / 20); /* both kinds were tested */
    /* the bits past the last cell are clear */
    if (n % 64)
        assert_true((bits[n / 64] >> (n % 64)) == 0);
    free(bits);
    brki_masker_free(mk);
    brk_grid_free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_mask_index, brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mask_estimate,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mask_unexplained,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mask_directions,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mask_near, brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
    };
    return cmocka_run_group_tests_name("mask", tests, NULL, NULL);
}
