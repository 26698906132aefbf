/* test_similarity.c - Psi_1 and its parts (similarity.c) on small grids:
 * the terms of a hand-made case counted out, a map against itself scored
 * best at the identity, the level-0 cost read at points (brki_sim_cost_cell,
 * brki_sim_cost_at), and the cached reference side giving the same terms
 * as one prepared for a single registration. */
#include "brk_test.h"
#include "similarity.h"
#include "registration.h" /* brki_map_part */

#include <math.h>
#include <string.h>

static brk_grid *grid_of(brk_ctx *ctx, size_t w, size_t h, brk_cell c)
{
    brk_grid *g = NULL;
    size_t x, y;
    assert_status_ok(ctx, brk_grid_new(ctx, w, h, &g));
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            assert_status_ok(ctx, brk_grid_set(g, x, y, c));
    return g;
}

static void set(brk_grid *g, size_t x, size_t y, brk_cell c)
{
    assert_int_equal(brk_grid_set(g, x, y, c), BRK_OK);
}

/* R: 10 x 6, free but for a wall along row 2 (x = 1..8) and an unknown
 * column x = 9. M, the same size, unknown but for four occupied cells:
 * two on the wall, one on free space two cells off it, one on unknown
 * space three cells off it. */
static void hand_made(brk_ctx *ctx, brk_grid **ref, brk_grid **map)
{
    size_t x, y;
    *ref = grid_of(ctx, 10, 6, BRK_CELL_FREE);
    for (x = 1; x <= 8; x++)
        set(*ref, x, 2, BRK_CELL_OCCUPIED);
    for (y = 0; y < 6; y++)
        set(*ref, 9, y, BRK_CELL_UNKNOWN);
    *map = grid_of(ctx, 10, 6, BRK_CELL_UNKNOWN);
    set(*map, 2, 2, BRK_CELL_OCCUPIED);
    set(*map, 3, 2, BRK_CELL_OCCUPIED);
    set(*map, 4, 4, BRK_CELL_OCCUPIED);
    set(*map, 9, 4, BRK_CELL_OCCUPIED);
}

/* Every term of the hand-made case at the identity, as counted by hand
 * (dist_max 10, c_lock 1: the defaults). */
static void test_similarity_hand_made_terms(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref, *map;
    brki_sim s;
    brki_sim_terms t;
    brk_pose2 id = {0.0, 0.0, 0.0};
    hand_made(ctx, &ref, &map);
    assert_status_ok(ctx, brki_sim_init(ctx, &s, ref, NULL, map, NULL, 1));
    assert_int_equal(s.n0, 4);
    brki_sim_eval(&s, &id, &t);
    /* map to R: 0 + 0 + 2 (two rows off the wall) + 3 (to (8, 2)) */
    assert_true(t.d_map == 5.0);
    /* R to map, wall cells x = 1..8: 1 0 0 1 2 3 4 3 */
    assert_true(t.d_ref == 14.0);
    assert_true(t.d_psi == 19.0);
    assert_true(t.agr == 2.0); /* the two on the wall        */
    assert_true(t.dis == 1.0); /* the one on free space      */
    assert_true(t.overlap == 0.75); /* three on known cells  */
    assert_true(t.inlier == 0.5);   /* two within 1 of R     */
    assert_true(t.score == -19.0 + 1.0 * (2.0 - 1.0));
    /* the map side alone, as the search reads level 0 */
    assert_true(brki_sim_eval_level(&s, 0, &id) == -5.0 + 1.0 * (2.0 - 1.0));
    /* the whole map one cell down: the wall cells land on free space,
     * the others on free space (1 and 3 off the wall) and unknown */
    {
        brk_pose2 down = {0.0, 0.0, 1.0};
        brki_sim_eval(&s, &down, &t);
        assert_true(t.agr == 0.0);
        assert_true(t.dis == 3.0);
        assert_true(t.d_map == 1.0 + 1.0 + 3.0 + 4.0);
        assert_true(t.overlap == 0.75);
    }
    brki_sim_free(&s);
    brk_grid_free(ref);
    brk_grid_free(map);
}

/* A small building of rooms, walls with doors and a few boxes: not
 * symmetric under any shift or quarter turn. */
static brk_grid *building(brk_ctx *ctx)
{
    brk_grid *g = grid_of(ctx, 64, 48, BRK_CELL_UNKNOWN);
    size_t x, y;
    for (y = 4; y < 44; y++)
        for (x = 4; x < 60; x++)
            set(g, x, y, (x == 4 || x == 59 || y == 4 || y == 43)
                             ? BRK_CELL_OCCUPIED
                             : BRK_CELL_FREE);
    for (y = 5; y < 43; y++)
        if (y < 20 || y > 25)
            set(g, 23, y, BRK_CELL_OCCUPIED);
    for (x = 24; x < 59; x++)
        if (x < 40 || x > 45)
            set(g, x, 30, BRK_CELL_OCCUPIED);
    for (y = 10; y < 14; y++)
        for (x = 12; x < 15; x++)
            set(g, x, y, BRK_CELL_OCCUPIED);
    set(g, 50, 12, BRK_CELL_OCCUPIED);
    set(g, 51, 12, BRK_CELL_OCCUPIED);
    return g;
}

/* A map against itself: the identity scores Psi_1 = c_lock * (occupied
 * cells) with D_psi 0, and every shift of up to three cells and every
 * turn of a few degrees scores less. */
static void test_similarity_self_best_at_identity(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = building(ctx);
    brki_sim s;
    brki_sim_terms t0, t;
    brk_pose2 id = {0.0, 0.0, 0.0};
    int dx, dy, k;
    assert_status_ok(ctx, brki_sim_init(ctx, &s, g, NULL, g, NULL, 3));
    brki_sim_eval(&s, &id, &t0);
    assert_true(t0.d_psi == 0.0);
    assert_true(t0.agr == (double)s.n0);
    assert_true(t0.dis == 0.0);
    assert_true(t0.overlap == 1.0 && t0.inlier == 1.0);
    for (dy = -3; dy <= 3; dy++)
        for (dx = -3; dx <= 3; dx++) {
            brk_pose2 p = {0.0, (double)dx, (double)dy};
            if (!dx && !dy)
                continue;
            brki_sim_eval(&s, &p, &t);
            if (!(t.score < t0.score))
                fail_msg("shift (%d, %d) scores %g, the identity %g", dx, dy,
                         t.score, t0.score);
        }
    for (k = -4; k <= 4; k++) {
        /* turned about the building's centre */
        double th = k * 1.5 * 3.14159265358979323846 / 180.0;
        double c = cos(th), sn = sin(th);
        brk_pose2 p;
        if (!k)
            continue;
        p.theta = th;
        p.tx = s.cx - (c * s.cx - sn * s.cy);
        p.ty = s.cy - (sn * s.cx + c * s.cy);
        brki_sim_eval(&s, &p, &t);
        assert_true(t.score < t0.score);
        assert_true(brki_sim_eval_smooth(&s, &p, 1, 1) <
                    brki_sim_eval_smooth(&s, &id, 1, 1));
    }
    brki_sim_free(&s);
    brk_grid_free(g);
}

static double cost_of(const brki_sim *s, long x, long y)
{
    if (x < 0 || y < 0 || x >= (long)s->rw || y >= (long)s->rh)
        return s->dist_max;
    return s->rc[(size_t)y * s->rw + (size_t)x].cost;
}

/* brki_sim_cost_cell() is the cost of the cell a point lies in;
 * brki_sim_cost_at() the cost at cell centres and linear between them,
 * with dist_max for the cells off R. */
static void test_similarity_cost_at_points(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref, *map;
    brki_sim s;
    long x, y;
    hand_made(ctx, &ref, &map);
    assert_status_ok(ctx, brki_sim_init(ctx, &s, ref, NULL, map, NULL, 1));
    /* the cost field itself: L1 distance to the wall, truncated */
    assert_true(cost_of(&s, 4, 2) == 0.0);
    assert_true(cost_of(&s, 4, 5) == 3.0);
    assert_true(cost_of(&s, 0, 0) == 3.0);
    assert_true(cost_of(&s, 9, 5) == 4.0);
    for (y = -1; y <= (long)s.rh; y++)
        for (x = -1; x <= (long)s.rw; x++) {
            double c = cost_of(&s, x, y), u = (double)x, v = (double)y;
            double r = cost_of(&s, x + 1, y), d = cost_of(&s, x, y + 1);
            double rd = cost_of(&s, x + 1, y + 1);
            assert_true(brki_sim_cost_at(&s, u, v) == c);
            assert_true(brki_sim_cost_cell(&s, u, v) == c);
            /* rounded to the nearest cell, halves up */
            assert_true(brki_sim_cost_cell(&s, u + 0.49, v - 0.5) == c);
            assert_true(brki_sim_cost_cell(&s, u + 0.5, v) == r);
            /* halfway along x and y, and at a quarter of both */
            assert_true(brki_sim_cost_at(&s, u + 0.5, v) == 0.5 * c + 0.5 * r);
            assert_true(brki_sim_cost_at(&s, u, v + 0.5) == 0.5 * c + 0.5 * d);
            assert_true(fabs(brki_sim_cost_at(&s, u + 0.25, v + 0.75) -
                             (0.25 * (0.75 * c + 0.25 * r) +
                              0.75 * (0.75 * d + 0.25 * rd))) < 1e-12);
        }
    brki_sim_free(&s);
    brk_grid_free(ref);
    brk_grid_free(map);
}

static void same_terms(const brki_sim_terms *a, const brki_sim_terms *b)
{
    assert_memory_equal(a, b, sizeof *a);
}

/* The reference side from a cache - built anew, kept, rebuilt for other
 * weights - gives the same terms, bit for bit, as one prepared for a
 * single registration; listed cells the same as their mask. */
static void test_similarity_cache_same_terms(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = building(ctx);
    size_t w = brk_grid_width(g), h = brk_grid_height(g), x, y, n = 0;
    uint8_t *weight = malloc(w * h), *mask = calloc(w * h, 1);
    uint32_t *cells = malloc(w * h * sizeof *cells);
    brki_sim_cache cache;
    const brk_pose2 poses[4] = {{0.0, 0.0, 0.0},
                                {0.05, -1.5, 2.0},
                                {-0.3, 4.0, -3.25},
                                {3.0, 60.0, 45.0}};
    int round, k;
    assert_non_null(weight);
    assert_non_null(mask);
    assert_non_null(cells);
    /* weights: four levels, so that the cost image is the seeded
     * transform (the left rooms explained, weighted down most) */
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            weight[y * w + x] = x < 23 ? 64 : x < 40 ? 255 : x < 50 ? 128
                                                                  : 200;
    /* the map's cells: those right of the first inner wall */
    for (y = 0; y < h; y++)
        for (x = 24; x < w; x++)
            if (brk_grid_get(g, x, y) == BRK_CELL_OCCUPIED) {
                mask[y * w + x] = 1;
                cells[n++] = (uint32_t)(y * w + x);
            }
    memset(&cache, 0, sizeof cache);
    for (round = 0; round < 4; round++) {
        /* no weights, weights, no weights again, weights again */
        const uint8_t *rw = round & 1 ? weight : NULL;
        brki_map_part part = brki_map_part_cells(cells, n, NULL, 0);
        brki_sim plain, cached;
        assert_status_ok(ctx,
                         brki_sim_init(ctx, &plain, g, rw, g, mask, 3));
        assert_status_ok(ctx, brki_sim_init_cached(ctx, &cached, &cache, g,
                                                   rw, g, &part, 3));
        assert_int_equal(plain.n0, n);
        assert_int_equal(cached.n0, n);
        for (k = 0; k < 4; k++) {
            brki_sim_terms a, b;
            brki_sim_eval(&plain, &poses[k], &a);
            brki_sim_eval(&cached, &poses[k], &b);
            same_terms(&a, &b);
            assert_true(brki_sim_eval_level(&plain, 2, &poses[k]) ==
                        brki_sim_eval_level(&cached, 2, &poses[k]));
            assert_true(brki_sim_eval_smooth(&plain, &poses[k], 1, 1) ==
                        brki_sim_eval_smooth(&cached, &poses[k], 1, 1));
        }
        brki_sim_free(&cached);
        brki_sim_free(&plain);
    }
    brki_sim_cache_free(&cache);
    free(weight);
    free(mask);
    free(cells);
    brk_grid_free(g);
}

/* An empty map, or a reference without a cell of nonzero weight, is
 * BRK_E_EMPTY. */
static void test_similarity_empty(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *g = building(ctx);
    brk_grid *none = grid_of(ctx, 64, 48, BRK_CELL_FREE);
    size_t n = brk_grid_width(g) * brk_grid_height(g);
    uint8_t *zero = calloc(n, 1);
    brki_sim s;
    assert_non_null(zero);
    assert_status(BRK_E_EMPTY, brki_sim_init(ctx, &s, g, NULL, none, NULL, 1));
    assert_status(BRK_E_EMPTY, brki_sim_init(ctx, &s, none, NULL, g, NULL, 1));
    assert_status(BRK_E_EMPTY, brki_sim_init(ctx, &s, g, zero, g, NULL, 1));
    assert_status(BRK_E_EMPTY, brki_sim_init(ctx, &s, g, NULL, g, zero, 1));
    free(zero);
    brk_grid_free(none);
    brk_grid_free(g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_similarity_hand_made_terms),
        cmocka_unit_test(test_similarity_self_best_at_identity),
        cmocka_unit_test(test_similarity_cost_at_points),
        cmocka_unit_test(test_similarity_cache_same_terms),
        cmocka_unit_test(test_similarity_empty),
    };
    return cmocka_run_group_tests_name("similarity", tests,
                                       brk_test_ctx_setup,
                                       brk_test_ctx_teardown);
}
