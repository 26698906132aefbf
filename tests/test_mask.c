/* test_mask.c - masking (mask.c): the masker's list of occupied cells,
 * its wall directions, the distance test, and the growing, estimating and
 * explaining of regions of T, on rooms() against themselves. */
#define BRK_TEST_ROOMS /* rooms() */
#include "brk_test.h"
#include "mask.h"
#include "brk_internal.h" /* brki_free */

#include <math.h>

/* brki_mask_index() finds each occupied cell's place in the list of
 * them, and no place for any other cell. */
static void test_mask_index(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 300, 220, 5);
    brki_masker *mk = NULL;
    const uint32_t *occ;
    size_t n, k, i, others = 0;
    assert_status_ok(ctx, brki_mask_new(ctx, r, r, 0.0, 12.0, &mk));
    n = brki_mask_occupied(mk, &occ);
    assert_true(n > 1000);
    for (k = 0; k < n; k++)
        assert_int_equal(brki_mask_index(mk, occ[k]), k);
    for (i = 0, k = 0; i < 300 * 220; i++) {
        if (k < n && occ[k] == i) {
            k++;
            continue;
        }
        assert_true(brki_mask_index(mk, i) == (size_t)-1);
        others++;
    }
    assert_int_equal(k, n);
    assert_int_equal(others, 300 * 220 - n);
    assert_true(brki_mask_index(mk, 300 * 220) == (size_t)-1);
    assert_true(brki_mask_index(mk, (size_t)-2) == (size_t)-1);
    brki_mask_free(mk);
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
    assert_status_ok(ctx, brki_mask_new(ctx, r, r, 0.0, 12.0, &mk));
    n = brki_mask_occupied(mk, &occ);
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
    brki_mask_free(mk);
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
    assert_status_ok(ctx, brki_mask_new(ctx, r, r, 0.0, 12.0, &mk));
    n = brki_mask_occupied(mk, &occ);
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
    brki_mask_free(mk);
    /* the same rooms with a short wall inside a room that R lacks: under
     * the identity only its cells are left */
    {
        brk_grid *m2 = rooms(ctx, 300, 220, 5);
        size_t x;
        for (x = 140; x <= 160; x++) {
            assert_int_equal(brk_grid_get(m2, x, 150), BRK_CELL_FREE);
            brk_grid_set(m2, x, 150, BRK_CELL_OCCUPIED);
        }
        assert_status_ok(ctx, brki_mask_new(ctx, r, m2, 0.0, 12.0, &mk));
        n = brki_mask_occupied(mk, &occ);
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
    brki_mask_free(mk);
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
    assert_status_ok(ctx, brki_mask_new(ctx, g, g, 0.0, 12.0, &mk));
    n = brki_mask_occupied(mk, &occ);
    r = (long)ceil(2.0 * brki_mask_spacing(mk, 0));
    r = r < 3 ? 3 : r > 24 ? 24 : r;
    assert_true(n > 500);
    for (k = 0; k < n; k++) {
        long x = (long)(occ[k] % 160), y = (long)(occ[k] / 160);
        unsigned d = brki_mask_direction(mk, occ[k]);
        assert_int_equal(d, direction_by_cells(g, x, y, r));
        clear += d != 255;
    }
    assert_true(clear > n / 2); /* mostly walls with a clear direction */
    assert_int_equal(brki_mask_direction(mk, 60 * 160 + 60), 255);
    brki_mask_free(mk);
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
    assert_status_ok(ctx, brki_mask_new(ctx, r, r, 0.0, 12.0, &mk));
    n = brki_mask_occupied(mk, &occ);
    tol = brki_mask_dist_tol(mk);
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
    brki_mask_free(mk);
    brk_grid_free(r);
}

/* Growing takes the cells of T that agree under the pose, as connected
 * pieces: every piece of at least the gap (in cells), never a smaller
 * one beside them. The map is R with its top wall cleared but for a piece
 * of `gap` cells and one of a cell less, far from each other and from
 * every other cell: under the identity the first is in the region, the
 * second not; with mask.island_gaps = 2 (pieces of two gaps), neither
 * is.
 * Taken, the region leaves T, and growing returns none of its cells
 * again. */
static void test_mask_grow_take(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 300, 220, 5), *m = NULL;
    brki_masker *mk = NULL;
    const uint32_t *occ;
    const uint8_t *in_t;
    uint32_t *region, *again;
    uint8_t *in_region;
    brk_pose2 id = {0.0, 0.0, 0.0}, far = {0.0, 5000.0, 0.0};
    size_t n, k, grown, rest, n_t = 0;
    long g, a0 = 110, b0 = 140, yy, xx;
    assert_status_ok(ctx, brki_mask_new(ctx, r, r, 0.0, 12.0, &mk));
    g = brki_mask_gap(mk);
    brki_mask_free(mk);
    assert_true(g >= 2 && g <= 4);
    assert_status_ok(ctx, brk_grid_copy(ctx, r, &m));
    fill(m, 100, 0, 160, 1, BRK_CELL_FREE);
    fill(m, a0, 0, a0 + g - 1, 0, BRK_CELL_OCCUPIED);
    fill(m, b0, 0, b0 + g - 2, 0, BRK_CELL_OCCUPIED);
    /* nothing else within three gaps of either piece */
    for (yy = 0; yy <= 3 * g; yy++)
        for (xx = a0 - 3 * g; xx <= b0 + 3 * g; xx++) {
            int a = yy == 0 && xx >= a0 && xx < a0 + g;
            int b = yy == 0 && xx >= b0 && xx < b0 + g - 1;
            assert_int_equal(brk_grid_get(m, (size_t)xx, (size_t)yy),
                             a || b ? BRK_CELL_OCCUPIED : BRK_CELL_FREE);
        }
    assert_status_ok(ctx, brki_mask_new(ctx, r, m, 0.0, 12.0, &mk));
    assert_int_equal(brki_mask_gap(mk), g);
    n = brki_mask_occupied(mk, &occ);
    region = calloc(n, sizeof *region);
    again = calloc(n, sizeof *again);
    in_region = calloc(300 * 220, 1);
    assert_true(region && again && in_region);
    in_t = brki_mask_in_t(mk);
    for (k = 0; k < n; k++)
        assert_int_equal(in_t[k], 1); /* T is every occupied cell at first */
    assert_int_equal(brki_mask_grow(mk, &far, region), 0);
    grown = brki_mask_grow(mk, &id, region);
    assert_true((double)grown > 0.95 * (double)n && grown <= n);
    for (k = 0; k < grown; k++) { /* occupied cells, each once */
        assert_true(brki_mask_index(mk, region[k]) < n);
        assert_int_equal(in_region[region[k]], 0);
        in_region[region[k]] = 1;
    }
    for (xx = a0; xx < a0 + g; xx++)
        assert_int_equal(in_region[xx], 1);
    for (xx = b0; xx < b0 + g - 1; xx++)
        assert_int_equal(in_region[xx], 0);
    assert_int_equal(brki_mask_grow(mk, &id, again), grown); /* the same */
    /* taken, the region leaves T */
    brki_mask_take(mk, region, grown);
    for (k = 0; k < n; k++) {
        assert_int_equal(in_t[k], !in_region[occ[k]]);
        n_t += in_t[k];
    }
    assert_int_equal(n_t, n - grown);
    rest = brki_mask_grow(mk, &id, again);
    assert_true(rest >= 1 && rest <= n_t); /* the piece of g - 1 at least */
    for (k = 0; k < rest; k++) {
        size_t i = brki_mask_index(mk, again[k]);
        assert_true(i < n && in_t[i]);
    }
    /* the estimate on every cell is the exact count of T's agreeing cells
     * (here all of them: the map is R, less what it lacks) */
    assert_int_equal(brki_mask_estimate(mk, &id, 1), n_t);
    brki_mask_free(mk);
    /* pieces of two gaps at least: neither piece */
    ctx->tuning.mask.island_gaps = 2;
    assert_status_ok(ctx, brki_mask_new(ctx, r, m, 0.0, 12.0, &mk));
    brki_tuning_default(&ctx->tuning);
    memset(in_region, 0, 300 * 220);
    grown = brki_mask_grow(mk, &id, region);
    for (k = 0; k < grown; k++)
        in_region[region[k]] = 1;
    for (xx = a0; xx < a0 + g; xx++)
        assert_int_equal(in_region[xx], 0);
    for (xx = b0; xx < b0 + g - 1; xx++)
        assert_int_equal(in_region[xx], 0);
    free(region);
    free(again);
    free(in_region);
    brki_mask_free(mk);
    brk_grid_free(m);
    brk_grid_free(r);
}

/* The reference cells a region explains: each within the distance
 * tolerance (a square of that half side) of a region cell's image under
 * the pose gets the weight, and a weight is never raised. */
static void test_mask_explain(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 200, 150, 3);
    brki_masker *mk = NULL;
    const uint32_t *occ;
    uint32_t *region;
    uint8_t *w, *want;
    brk_pose2 shift = {0.0, 7.0, -3.0};
    size_t n, k, m = 0, lowered = 0;
    long tol, dx, dy;
    assert_status_ok(ctx, brki_mask_new(ctx, r, r, 0.0, 12.0, &mk));
    n = brki_mask_occupied(mk, &occ);
    tol = brki_mask_dist_tol(mk);
    region = malloc(n * sizeof *region);
    w = malloc(200 * 150);
    want = malloc(200 * 150);
    assert_true(region && w && want);
    for (k = 0; k < n; k++) /* the left half */
        if (occ[k] % 200 < 100)
            region[m++] = occ[k];
    memset(w, 255, 200 * 150);
    memset(want, 255, 200 * 150);
    for (k = 0; k < m; k++) {
        long x = (long)(region[k] % 200) + 7, y = (long)(region[k] / 200) - 3;
        for (dy = -tol; dy <= tol; dy++)
            for (dx = -tol; dx <= tol; dx++)
                if (x + dx >= 0 && x + dx < 200 && y + dy >= 0 &&
                    y + dy < 150)
                    want[(y + dy) * 200 + x + dx] = 64;
    }
    brki_mask_explain(mk, region, m, &shift, 64, w);
    for (k = 0; k < 200 * 150; k++) {
        assert_int_equal(w[k], want[k]);
        lowered += w[k] == 64;
    }
    assert_true(lowered > m && lowered < 200 * 150 / 2);
    /* a higher weight changes nothing; a lower one lowers again */
    brki_mask_explain(mk, region, m, &shift, 200, w);
    assert_memory_equal(w, want, 200 * 150);
    brki_mask_explain(mk, region, 1, &shift, 10, w);
    for (k = 0; k < 200 * 150; k++) {
        long x = (long)(k % 200), y = (long)(k / 200);
        long x0 = (long)(region[0] % 200) + 7, y0 = (long)(region[0] / 200) - 3;
        int in = labs(x - x0) <= tol && labs(y - y0) <= tol;
        assert_int_equal(w[k], in ? 10 : want[k]);
    }
    free(region);
    free(w);
    free(want);
    brki_mask_free(mk);
    brk_grid_free(r);
}

/* The final labelling, on a map whose right part is turned by 20 degrees
 * (two pieces, under their true poses): the cells of a band left in T
 * across both go to the piece they belong to, reached through the
 * agreeing cells of its partition, and cells of piece 0 labelled as
 * partition 2, which lie on R under partition 1's pose only, go to
 * partition 1. A cell no pose lays onto R keeps its label. */
static void test_mask_resolve(void **state)
{
    brk_ctx *ctx = *state;
    static const piece p[2] = {{0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                               {200, 0, 319, 239, 20.0, 200, 120, 4, -3, 0}};
    brk_grid *r = rooms(ctx, 320, 240, 3);
    broken b;
    brki_masker *mk = NULL;
    const uint32_t *occ;
    uint16_t *labels, *before;
    uint64_t *bits = NULL;
    const uint64_t **near = NULL;
    brk_pose2 poses[2];
    size_t n, k, band = 0, band_right = 0, band_wrong = 0, moved = 0,
              moved_right = 0, others = 0, others_changed = 0, unexplained = 0;
    break_map(ctx, r, p, 2, 360, 300, &b);
    poses[0] = b.truth[0];
    poses[1] = b.truth[1];
    assert_status_ok(ctx, brki_mask_new(ctx, r, b.map, 0.0, 12.0, &mk));
    n = brki_mask_occupied(mk, &occ);
    labels = malloc(n * sizeof *labels);
    before = malloc(n * sizeof *before);
    assert_true(labels && before);
    for (k = 0; k < n; k++) {
        size_t x = occ[k] % 360;
        labels[k] = b.labels[occ[k]];
        if (x >= 170 && x < 230)
            labels[k] = BRKI_LABEL_REMAINING; /* the band */
        else if (labels[k] == 1 && x >= 100 && x < 120)
            labels[k] = 2; /* cells of piece 0 under the other pose */
        before[k] = labels[k];
    }
    assert_status_ok(ctx, brki_mask_near_all(ctx, mk, poses, 2, &bits,
                                             &near));
    assert_status_ok(ctx, brki_mask_resolve(ctx, mk, poses, near, 2,
                                            labels));
    for (k = 0; k < n; k++) {
        size_t x = occ[k] % 360;
        uint16_t t = b.labels[occ[k]];
        assert_true(labels[k] == 1 || labels[k] == 2 ||
                    labels[k] == BRKI_LABEL_REMAINING);
        if (!brki_bit(near[0], k) && !brki_bit(near[1], k)) {
            assert_int_equal(labels[k], before[k]);
            unexplained++;
        } else if (x >= 170 && x < 230) {
            band++;
            band_right += labels[k] == t;
            band_wrong += labels[k] != t && labels[k] != BRKI_LABEL_REMAINING;
        } else if (t == 1 && x >= 100 && x < 120) {
            moved++;
            moved_right += labels[k] == 1;
        } else {
            others++;
            others_changed += labels[k] != t;
        }
    }
    /* (550 of 625, 21 and 120 of 129 when written; the wrong ones lie
     * where the pieces overlap) */
    if (band < 500 || band_right < 0.8 * (double)band ||
        band_wrong > 0.05 * (double)band || moved < 100 ||
        moved_right < 0.9 * (double)moved || others < 3000 ||
        others_changed > 0.01 * (double)others)
        fail_msg("band: %zu of %zu right, %zu wrong; moved: %zu of %zu; "
                 "others: %zu of %zu changed; %zu unexplained", band_right,
                 band, band_wrong, moved_right, moved, others_changed,
                 others, unexplained);
    brki_free(&ctx->alloc, bits);
    brki_free(&ctx->alloc, (void *)near);
    free(labels);
    free(before);
    brki_mask_free(mk);
    broken_free(&b);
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
        cmocka_unit_test_setup_teardown(test_mask_grow_take,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mask_explain,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mask_resolve,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
    };
    return cmocka_run_group_tests_name("mask", tests, NULL, NULL);
}
