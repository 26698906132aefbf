/* test_analyze.c - brk_analyze: the degree of brokenness of maps whose
 * partitions are known because the test breaks them itself. */
#define BRK_TEST_ROOMS /* rooms(), break_map() */
#include "brk_test.h"
#include "analysis.h" /* the stages, against exact counts */
#include "similarity.h" /* brki_register_arw_cached: a window's turns */
#include "registration.h" /* brki_map_part */
#include "building.h"   /* dense_building(), as bench_analyze makes them */

#include <math.h>

#define PI BRK_TEST_PI

/* ---- checks ------------------------------------------------------------- */

static double wrapd(double t)
{
    t = fmod(t, 2.0 * PI);
    if (t <= -PI)
        t += 2.0 * PI;
    else if (t > PI)
        t -= 2.0 * PI;
    return t;
}

/* Labels agree with the partition cell counts and the unassigned share,
 * and mark exactly the occupied cells. */
static void check_labels(const brk_report *rep, const brk_grid *map)
{
    size_t w = brk_grid_width(map), h = brk_grid_height(map), i, n;
    size_t counts[64], unassigned = 0, occupied = 0;
    uint16_t *lab = malloc(w * h * sizeof *lab);
    assert_non_null(lab);
    n = brk_report_partition_count(rep);
    assert_true(n < 64);
    memset(counts, 0, sizeof counts);
    assert_int_equal(brk_report_width(rep), w);
    assert_int_equal(brk_report_height(rep), h);
    assert_status(BRK_OK, brk_report_labels(rep, lab, w * h, 0, 0));
    for (i = 0; i < w * h; i++) {
        int occ = brk_grid_get(map, i % w, i / w) == BRK_CELL_OCCUPIED;
        if (!occ) {
            assert_int_equal(lab[i], BRK_LABEL_NONE);
            continue;
        }
        occupied++;
        if (lab[i] == BRK_LABEL_UNASSIGNED) {
            unassigned++;
        } else {
            assert_true(lab[i] >= 1 && lab[i] <= n);
            counts[lab[i] - 1]++;
        }
    }
    assert_int_equal(occupied, brk_report_occupied_cells(rep));
    for (i = 0; i < n; i++)
        assert_int_equal(counts[i],
                         (size_t)brk_report_partition(rep, i, BRK_PART_CELLS));
    assert_true(fabs(brk_report_unassigned_fraction(rep) -
                     (double)unassigned / (double)occupied) < 1e-12);
    free(lab);
}

static int cmp_desc(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? 1 : x > y ? -1 : 0;
}

/* n_BN exact; partition sizes (sorted) within 3 points of the truth; every
 * true rotation found within a degree; T_G accordingly. */
static void check_against(const brk_report *rep, const broken *b)
{
    double found[64], truth[8], tg = 0.0, occupied = 0.0;
    size_t n = brk_report_partition_count(rep), i, j;
    for (i = 0; i < b->n; i++)
        occupied += (double)b->cells[i];
    if (brk_report_n_bn(rep) != b->n - 1) {
        for (i = 0; i < n; i++)
            print_message("partition %zu: %.0f cells, %.2f deg\n", i,
                          brk_report_partition(rep, i, BRK_PART_CELLS),
                          brk_report_partition(rep, i, BRK_PART_REL_THETA) *
                              180 / PI);
    }
    assert_int_equal(brk_report_n_bn(rep), b->n - 1);
    assert_int_equal(n, b->n);
    for (i = 0; i < n; i++) {
        found[i] = brk_report_partition(rep, i, BRK_PART_FRACTION);
        truth[i] = (double)b->cells[i] / occupied;
    }
    qsort(found, n, sizeof *found, cmp_desc);
    qsort(truth, n, sizeof *truth, cmp_desc);
    for (i = 0; i < n; i++)
        if (fabs(found[i] - truth[i]) > 0.03)
            fail_msg("partition size %zu: %.3f found, %.3f true", i,
                     found[i], truth[i]);
    /* Rotations relative to the anchor: the anchor is one of the pieces;
     * every piece's rotation relative to it must be among those found. */
    for (j = 0; j < b->n; j++) {
        double a0 = brk_report_partition(rep, 0, BRK_PART_THETA);
        double want = wrapd(b->truth[j].theta - a0);
        int ok = 0;
        for (i = 0; i < n; i++)
            if (fabs(wrapd(brk_report_partition(rep, i, BRK_PART_REL_THETA) -
                           want)) < PI / 180.0)
                ok = 1;
        if (!ok)
            fail_msg("piece %zu: relative rotation %.2f deg not found", j,
                     want * 180 / PI);
        tg += fabs(want) / PI;
    }
    assert_true(fabs(brk_report_t_global(rep) - tg) < 0.02);
}

/* ---- tests -------------------------------------------------------------- */

/* A building of 320 x 240 cells whose right part the 360 x 300 map draws
 * turned by 20 degrees about the point where the robot bumped. */
static void right_part_turned(brk_ctx *ctx, brk_grid **r, broken *b)
{
    static const piece p[2] = {{0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                               {200, 0, 319, 239, 20.0, 200, 120, 4, -3, 0}};
    *r = rooms(ctx, 320, 240, 3);
    break_map(ctx, *r, p, 2, 360, 300, b);
}

/* Rings of every radius: walls in every direction. */
static brk_grid *rings(brk_ctx *ctx, size_t side)
{
    brk_grid *g = NULL;
    double rad, a;
    assert_status_ok(ctx, brk_grid_new(ctx, side, side, &g));
    for (rad = 12.0; rad < 0.48 * (double)side; rad += 9.0)
        for (a = 0.0; a < 2.0 * PI; a += 0.2 / rad)
            brk_grid_set(g, (size_t)(0.5 * (double)side + rad * cos(a)),
                         (size_t)(0.5 * (double)side + rad * sin(a)),
                         BRK_CELL_OCCUPIED);
    return g;
}

/* Degrees between two turns, modulo 180. */
static double turn_gap(double a_deg, double b_deg)
{
    double d = fmod(fabs(a_deg - b_deg), 180.0);
    return d > 90.0 ? 180.0 - d : d;
}

/* The turns a window's registration tries (brki_window_one_turn's last
 * argument): those of the piece it keeps, the same plus 90 degrees for a
 * right-angled reference, not those of the other piece; a registration
 * that tries them finds the piece's turn, one that tries only the other
 * piece's does not. */
static void window_turns_registered(brk_ctx *ctx, const brk_grid *r,
                                    const broken *b, const brki_masker *mk,
                                    const uint8_t *sig, uint32_t *cells,
                                    const uint32_t *occ, size_t n)
{
    uint8_t tu[180], other[180];
    double t_true = b->truth[1].theta * 180.0 / PI;
    size_t kept, k, on = 0;
    brki_map_part part;
    brk_registration *reg = NULL;
    brk_pose2 pose;
    brk_status st;
    assert_true(n >= 4000); /* smaller windows try every turn */
    memcpy(cells, occ, n * sizeof *cells);
    kept = brki_window_one_turn(&ctx->tuning.windows, mk, sig, cells, n, 1, tu);
    assert_true(kept < n);
    for (k = 0; k < 180; k++) {
        on += tu[k];
        /* those laying 0.9 of the best's cells (here within 8 degrees),
         * and 6 degrees either side */
        if (tu[k])
            assert_true(turn_gap((double)k, t_true) <= 16.0 ||
                        turn_gap((double)k, t_true + 90.0) <= 16.0);
        other[k] = turn_gap((double)k, 0.0) <= 3.0 ||
                   turn_gap((double)k, 90.0) <= 3.0;
    }
    assert_true(on >= 7 && on <= 60);
    assert_false(tu[0] || tu[90]); /* the other piece's */
    assert_true(tu[((long)floor(t_true + 0.5) % 180 + 180) % 180]);
    part.mask = NULL;
    part.cells = cells;
    part.ncells = kept;
    part.turns = tu;
    part.piece = 1;
    part.angle_range = part.shift_range = 0.0;
    st = brki_register_arw_cached(ctx, r, NULL, b->map, &part, NULL, NULL,
                                  &reg);
    assert_true(st == BRK_OK || st == BRK_E_REJECTED);
    brk_registration_pose(reg, &pose);
    assert_true(turn_gap(pose.theta * 180.0 / PI, t_true) <= 1.0);
    brk_registration_free(reg);
    part.turns = other;
    st = brki_register_arw_cached(ctx, r, NULL, b->map, &part, NULL, NULL,
                                  &reg);
    assert_true(st == BRK_OK || st == BRK_E_REJECTED);
    brk_registration_pose(reg, &pose);
    assert_true(turn_gap(pose.theta * 180.0 / PI, t_true) > 5.0);
    brk_registration_free(reg);
}

/* The cells an earlier round left behind next to its region leave T; the
 * cells of a piece turned against it stay, and no label changes. */
static void test_analyze_drop_left_behind(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = NULL;
    broken b;
    brki_masker *mk = NULL;
    brk_report *rep = NULL;
    brki_report_part part;
    brki_analysis an;
    brk_pose2 poses[1];
    const uint32_t *occ;
    const uint8_t *in_t;
    uint32_t *taken, *cells;
    uint16_t *before, *labels;
    size_t n, k, nt = 0, nd = 0, band = 0, band_out = 0, other = 0,
              other_out = 0;
    right_part_turned(ctx, &r, &b);
    assert_status_ok(ctx, brki_mask_new(ctx, r, b.map, 0.0, 12.0, &mk));
    n = brki_mask_occupied(mk, &occ);
    assert_status_ok(ctx, brki_report_new(ctx, 360, 300, occ, n, 0.0, &rep));
    taken = calloc(n, sizeof *taken);
    cells = calloc(n, sizeof *cells);
    before = calloc(n, sizeof *before);
    assert_true(taken && cells && before);
    labels = brki_report_labels_of(rep);
    /* the run state of an analysis, as much of it as the stage reads */
    memset(&an, 0, sizeof an);
    an.ctx = ctx;
    an.tune = &ctx->tuning;
    an.mk = mk;
    an.rep = rep;
    an.occ = occ;
    an.n_occ = n;
    an.cells = cells;
    an.poses = poses;
    /* piece 0 taken as partition 0, but for a band of its cells */
    for (k = 0; k < n; k++) {
        size_t x = occ[k] % 360;
        if (b.labels[occ[k]] == 1 && (x < 150 || x >= 165)) {
            labels[k] = 1;
            taken[nt++] = occ[k];
        } else {
            labels[k] = BRKI_LABEL_REMAINING;
        }
        before[k] = labels[k];
    }
    brki_mask_take(mk, taken, nt);
    part.pose = b.truth[0];
    part.cells = nt;
    part.score = 0.0;
    part.confidence = 1.0;
    assert_status_ok(ctx, brki_report_add_part(ctx, rep, &part));
    assert_status_ok(ctx,
                     brki_drop_left_behind(&an, &nd));
    in_t = brki_mask_in_t(mk);
    for (k = 0; k < nd; k++) { /* listed: occupied cells that were in T */
        size_t i = brki_mask_index(mk, cells[k]);
        assert_true(i < n);
        assert_int_equal(labels[i], BRKI_LABEL_REMAINING);
    }
    for (k = 0; k < n; k++) {
        assert_int_equal(labels[k], before[k]);
        if (before[k] != BRKI_LABEL_REMAINING) {
            assert_int_equal(in_t[k], 0);
        } else if (b.labels[occ[k]] == 1) {
            band++;
            band_out += !in_t[k];
        } else {
            other++;
            other_out += !in_t[k];
        }
    }
    assert_int_equal(band_out + other_out, nd);
    assert_true(band > 100 && other > 1000);
    if (band_out < 0.9 * (double)band || other_out > 0.1 * (double)other)
        fail_msg("%zu of %zu band cells and %zu of %zu cells of the turned "
                 "piece left T", band_out, band, other_out, other);
    /* once more: the cells that left T are not listed again (brk_analyze
     * takes the count off the cells remaining in T) */
    assert_status_ok(ctx,
                     brki_drop_left_behind(&an, &nd));
    assert_int_equal(nd, 0);
    free(taken);
    free(cells);
    free(before);
    brk_report_free(rep);
    brki_mask_free(mk);
    broken_free(&b);
    brk_grid_free(r);
}

/* The directions of R's walls: the two of a building of rooms, none when
 * walls run every way. A window over two partitions that overlap, turned
 * by 30 degrees against each other, keeps the cells of the larger. */
static void test_analyze_window_one_turn(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 320, 240, 9), *o = rings(ctx, 240);
    brki_masker *mk = NULL;
    uint8_t sig[180];
    const uint32_t *occ;
    uint32_t *cells;
    size_t n, k, kept, dirs[3] = {0, 0, 0}, kept_dirs[3] = {0, 0, 0};
    int turns;
    /* the turned piece is the larger one here, and drawn exclusively */
    piece p[2] = {{0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                  {60, 0, 319, 239, 30.0, 190, 120, 0, 0, 0}};
    broken b;

    assert_status_ok(ctx, brki_mask_new(ctx, o, o, 0.0, 12.0, &mk));
    assert_int_equal(brki_window_turns(&ctx->tuning.windows,
                                       brki_mask_ref_directions(mk), sig),
                     0);
    for (k = 0; k < 180; k++)
        assert_int_equal(sig[k], 0);
    brki_mask_free(mk);

    break_map(ctx, r, p, 2, 380, 330, &b);
    assert_status_ok(ctx, brki_mask_new(ctx, r, b.map, 0.0, 12.0, &mk));
    turns = brki_window_turns(&ctx->tuning.windows,
                                       brki_mask_ref_directions(mk), sig);
    assert_true(turns >= 19 && turns <= 60);
    assert_true(sig[0] && sig[179] && sig[90] && !sig[45] && !sig[135]);
    n = brki_mask_occupied(mk, &occ);
    cells = malloc(n * sizeof *cells);
    assert_non_null(cells);
    memcpy(cells, occ, n * sizeof *cells);
    kept = brki_window_one_turn(&ctx->tuning.windows, mk, sig, cells, n, 1, NULL);
    assert_true(kept < n);
    for (k = 0; k < n; k++)
        if (brki_mask_direction(mk, occ[k]) < 180)
            dirs[b.labels[occ[k]]]++;
    for (k = 0; k < kept; k++) {
        if (k > 0)
            assert_true(cells[k] > cells[k - 1]); /* in order */
        if (brki_mask_direction(mk, cells[k]) < 180)
            kept_dirs[b.labels[cells[k]]]++;
    }
    assert_true(dirs[2] > dirs[1]);
    assert_true(kept_dirs[2] > 0.8 * (double)dirs[2]);
    assert_true(kept_dirs[1] < 0.2 * (double)dirs[1]);
    /* all stay when too few would */
    memcpy(cells, occ, n * sizeof *cells);
    assert_int_equal(brki_window_one_turn(&ctx->tuning.windows, mk, sig, cells, n, n, NULL), n);
    window_turns_registered(ctx, r, &b, mk, sig, cells, occ, n);
    free(cells);
    brki_mask_free(mk);
    broken_free(&b);
    brk_grid_free(r);
    brk_grid_free(o);
}

static void test_analyze_self_is_whole(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 300, 230, 7);
    brk_report *rep = NULL;
    assert_status_ok(ctx, brk_analyze(ctx, r, r, &rep));
    assert_int_equal(brk_report_n_bn(rep), 0);
    assert_int_equal(brk_report_partition_count(rep), 1);
    assert_true(brk_report_t_global(rep) == 0.0);
    assert_true(brk_report_partition(rep, 0, BRK_PART_FRACTION) > 0.98);
    assert_true(fabs(brk_report_partition(rep, 0, BRK_PART_THETA)) < 0.01);
    assert_true(fabs(brk_report_partition(rep, 0, BRK_PART_TX)) < 1.0);
    assert_true(brk_report_partition(rep, 0, BRK_PART_NORM) == 0.0);
    check_labels(rep, r);
    assert_true(brk_report_round_count(rep) >= 1);
    assert_true(brk_report_round(rep, 0, BRK_ROUND_ACCEPTED) == 1.0);
    assert_true(isnan(brk_report_partition(rep, 1, BRK_PART_CELLS)));
    assert_true(isnan(brk_report_round(rep, 99, BRK_ROUND_SCORE)));
    brk_report_free(rep);
    brk_grid_free(r);
}

static void test_analyze_salt_and_pepper_is_whole(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 300, 230, 11), *m = NULL;
    brk_report *rep = NULL;
    size_t x, y;
    uint32_t s = 99;
    assert_status_ok(ctx, brk_grid_copy(ctx, r, &m));
    for (y = 0; y < 230; y++)
        for (x = 0; x < 300; x++) {
            uint32_t v = lcg(&s) % 1000;
            int occ = brk_grid_get(m, x, y) == BRK_CELL_OCCUPIED;
            if (occ && v < 30) /* pepper: 3% of the walls lost */
                brk_grid_set(m, x, y, BRK_CELL_FREE);
            else if (!occ && v < 3) /* salt: 0.3% of the free cells */
                brk_grid_set(m, x, y, BRK_CELL_OCCUPIED);
        }
    assert_status_ok(ctx, brk_analyze(ctx, r, m, &rep));
    assert_int_equal(brk_report_n_bn(rep), 0);
    assert_true(brk_report_partition(rep, 0, BRK_PART_FRACTION) > 0.8);
    assert_true(brk_report_unassigned_fraction(rep) > 0.0);
    check_labels(rep, m);
    brk_report_free(rep);
    brk_grid_free(m);
    brk_grid_free(r);
}

static void test_analyze_global_frame_is_whole(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 280, 220, 5);
    broken b;
    piece p = {0, 0, 0, 0, 25.0, 140, 110, 60, 50, 0};
    brk_report *rep = NULL;
    break_map(ctx, r, &p, 1, 400, 340, &b);
    assert_status_ok(ctx, brk_analyze(ctx, r, b.map, &rep));
    assert_int_equal(brk_report_n_bn(rep), 0);
    assert_true(brk_report_t_global(rep) == 0.0);
    assert_true(brk_report_partition(rep, 0, BRK_PART_FRACTION) > 0.95);
    assert_true(fabs(wrapd(brk_report_partition(rep, 0, BRK_PART_THETA) -
                           b.truth[0].theta)) < 0.5 * PI / 180);
    assert_true(fabs(brk_report_partition(rep, 0, BRK_PART_TX) -
                     b.truth[0].tx) < 2.0);
    assert_true(fabs(brk_report_partition(rep, 0, BRK_PART_TY) -
                     b.truth[0].ty) < 2.0);
    check_labels(rep, b.map);
    brk_report_free(rep);
    broken_free(&b);
    brk_grid_free(r);
}

static void test_analyze_one_room_turned(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = NULL;
    broken b;
    brk_report *rep = NULL;
    right_part_turned(ctx, &r, &b);
    assert_status_ok(ctx, brk_analyze(ctx, r, b.map, &rep));
    check_against(rep, &b);
    check_labels(rep, b.map);
    assert_true(fabs(brk_report_partition(rep, 1, BRK_PART_NORM) -
                     20.0 / 180.0) < 0.01);
    brk_report_free(rep);
    broken_free(&b);
    brk_grid_free(r);
}

static void test_analyze_three_bumps_small_partition(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 360, 260, 21);
    broken b;
    /* rotations of -35, 52 and 14 degrees; the last piece is small (a few
     * per cent of the cells). */
    piece p[4] = {{0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                  {0, 150, 150, 259, -35.0, 75, 150, 0, 0, 0},
                  {260, 0, 359, 259, 52.0, 260, 130, 0, 0, 0},
                  {160, 0, 215, 45, 14.0, 160, 45, 0, 0, 0}};
    brk_report *rep = NULL;
    break_map(ctx, r, p, 4, 420, 340, &b);
    assert_true((double)b.cells[3] <
                0.08 * (double)(b.cells[0] + b.cells[1] + b.cells[2] +
                                b.cells[3]));
    /* the small piece is a corner of rectangular rooms, all alike: it
     * agrees with R at chance poses nearly as well as at its own, and its
     * significance test rejects it */
    assert_status_ok(ctx, brk_analyze(ctx, r, b.map, &rep));
    assert_int_equal(brk_report_n_bn(rep), 2);
    assert_int_equal(brk_report_verdict(rep), BRK_VERDICT_OK);
    check_labels(rep, b.map);
    brk_report_free(rep);
    /* without the test it is found, with its size and turn */
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_MAX_CONFLICT, 1.0));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_MAX_CHANCE, 1.0));
    assert_status_ok(ctx, brk_analyze(ctx, r, b.map, &rep));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_MAX_CONFLICT, 0.06));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_MAX_CHANCE, 0.3));
    check_against(rep, &b);
    check_labels(rep, b.map);
    assert_true(isnan(brk_report_partition(rep, 3, BRK_PART_CHANCE)));
    brk_report_free(rep);
    broken_free(&b);
    brk_grid_free(r);
}

static void test_analyze_overlapping_partitions(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 320, 240, 9);
    broken b;
    /* After a bump the robot came back and drew the middle rooms again,
     * turned by 30 degrees, over what it had drawn before. */
    piece p[2] = {{0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                  {80, 0, 250, 239, 30.0, 165, 120, 0, 0, 1}};
    brk_report *rep = NULL;
    break_map(ctx, r, p, 2, 360, 300, &b);
    assert_status_ok(ctx, brk_analyze(ctx, r, b.map, &rep));
    check_against(rep, &b);
    check_labels(rep, b.map);
    brk_report_free(rep);
    broken_free(&b);
    brk_grid_free(r);
}

static void test_analyze_json_deterministic(void **state)
{
    brk_ctx *ctx = *state, *ctx2 = NULL;
    brk_grid *r = rooms(ctx, 300, 230, 3);
    broken b;
    piece p[2] = {{0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                  {190, 0, 299, 229, -24.0, 190, 100, 0, 0, 0}};
    brk_report *r1 = NULL, *r2 = NULL;
    char *j1, *j2;
    size_t n1, n2;
    break_map(ctx, r, p, 2, 340, 280, &b);
    assert_status_ok(ctx, brk_ctx_new(&ctx2, brk_ctx_get_seed(ctx)));
    assert_status_ok(ctx, brk_analyze(ctx, r, b.map, &r1));
    assert_status_ok(ctx2, brk_analyze(ctx2, r, b.map, &r2));
    n1 = brk_report_json(r1, 0.05, 0, NULL, 0);
    n2 = brk_report_json(r2, 0.05, 0, NULL, 0);
    assert_int_equal(n1, n2);
    j1 = malloc(n1 + 1);
    j2 = malloc(n2 + 1);
    assert_int_equal(brk_report_json(r1, 0.05, 0, j1, n1 + 1), n1);
    assert_int_equal(brk_report_json(r2, 0.05, 0, j2, n2 + 1), n2);
    assert_string_equal(j1, j2);
    assert_non_null(strstr(j1, "\"n_bn\": 1"));
    assert_non_null(strstr(j1, "\"t_global\": "));
    assert_non_null(strstr(j1, "\"unassigned_fraction\": "));
    assert_non_null(strstr(j1, "\"absolute\": {"));
    assert_non_null(strstr(j1, "\"tx_m\": "));
    assert_non_null(strstr(j1, "\"seed\": 42"));
    assert_null(strstr(j1, "time"));
    /* truncated output is NUL-terminated and reports the full length */
    assert_int_equal(brk_report_json(r1, 0.05, 0, j2, 10), n1);
    assert_int_equal(strlen(j2), 9);
    /* no metres without a resolution; times only on request */
    n2 = brk_report_json(r1, 0, 1, NULL, 0);
    free(j2);
    j2 = malloc(n2 + 1);
    brk_report_json(r1, 0, 1, j2, n2 + 1);
    assert_null(strstr(j2, "tx_m"));
    assert_non_null(strstr(j2, "\"time_s\": "));
    free(j1);
    free(j2);
    brk_report_free(r1);
    brk_report_free(r2);
    brk_ctx_free(ctx2);
    broken_free(&b);
    brk_grid_free(r);
}

static void test_analyze_resolution_mismatch(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 120, 100, 1), *m = NULL;
    brk_report *rep = (brk_report *)1;
    assert_status_ok(ctx, brk_grid_copy(ctx, r, &m));
    assert_status_ok(ctx, brk_grid_set_resolution(r, 0.05));
    assert_status_ok(ctx, brk_grid_set_resolution(m, 0.1));
    assert_status(BRK_E_RESOLUTION, brk_analyze(ctx, r, m, &rep));
    assert_null(rep);
    assert_non_null(strstr(brk_ctx_last_error(ctx), "0.05"));
    assert_non_null(strstr(brk_ctx_last_error(ctx), "0.1"));
    brk_grid_free(m);
    brk_grid_free(r);
}

static void test_analyze_empty(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 120, 100, 1), *e = NULL;
    brk_report *rep = NULL;
    assert_status_ok(ctx, brk_grid_new(ctx, 120, 100, &e));
    assert_status(BRK_E_EMPTY, brk_analyze(ctx, r, e, &rep));
    assert_non_null(strstr(brk_ctx_last_error(ctx), "map"));
    assert_status(BRK_E_EMPTY, brk_analyze(ctx, e, r, &rep));
    assert_non_null(strstr(brk_ctx_last_error(ctx), "reference"));
    assert_null(rep);
    assert_status(BRK_E_INVALID_ARGUMENT, brk_analyze(ctx, NULL, r, &rep));
    assert_status(BRK_E_INVALID_ARGUMENT, brk_analyze(ctx, r, r, NULL));
    brk_grid_free(e);
    brk_grid_free(r);
}

static void test_analyze_null_report(void **state)
{
    uint16_t lab[4];
    char buf[16];
    (void)state;
    brk_report_free(NULL);
    assert_int_equal(brk_report_n_bn(NULL), BRK_N_BN_UNDEFINED);
    assert_int_equal(brk_report_verdict(NULL), BRK_VERDICT_NO_MATCH);
    assert_true(isnan(brk_report_scale(NULL)));
    assert_true(isnan(brk_report_t_global(NULL)));
    assert_int_equal(brk_report_partition_count(NULL), 0);
    assert_true(isnan(brk_report_partition(NULL, 0, BRK_PART_CELLS)));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_report_labels(NULL, lab, 4, 0, 0));
    assert_int_equal(brk_report_json(NULL, 0, 0, buf, sizeof buf), 5);
}

static void test_analyze_labels_strided(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = rooms(ctx, 90, 70, 4);
    brk_report *rep = NULL;
    uint16_t *a, *b;
    size_t x, y;
    assert_status_ok(ctx, brk_analyze(ctx, r, r, &rep));
    a = malloc(90 * 70 * sizeof *a);
    b = malloc(90 * 70 * sizeof *b);
    assert_status(BRK_OK, brk_report_labels(rep, a, 90 * 70, 0, 0));
    /* column-major (MATLAB) */
    assert_status(BRK_OK, brk_report_labels(rep, b, 90 * 70, 1, 70));
    for (y = 0; y < 70; y++)
        for (x = 0; x < 90; x++)
            assert_int_equal(a[y * 90 + x], b[x * 70 + y]);
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_report_labels(rep, b, 90 * 70 - 1, 0, 0));
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_report_labels(rep, b, 90 * 70, -90, 1));
    free(a);
    free(b);
    brk_report_free(rep);
    brk_grid_free(r);
}

/* Real maps against themselves (when ../shared/maps is there). */
static void test_analyze_real_maps_self(void **state)
{
    static const char *maps[] = {"tb3-world/map.yaml",
                                 "aws-bookstore/map.yaml",
                                 "nav2-depot/depot.yaml"};
    brk_ctx *ctx = *state;
    const char *dir = brk_test_shared_maps();
    size_t i;
    if (!dir)
        dir = "examples"; /* all three are in the repository */
    for (i = 0; i < sizeof maps / sizeof *maps; i++) {
        char path[4200];
        brk_grid *g = NULL;
        brk_report *rep = NULL;
        snprintf(path, sizeof path, "%s/%s", dir, maps[i]);
        if (brk_grid_read(ctx, path, &g) != BRK_OK)
            continue;
        assert_status_ok(ctx, brk_analyze(ctx, g, g, &rep));
        if (brk_report_n_bn(rep) != 0)
            fail_msg("%s against itself: n_bn %u", path,
                     brk_report_n_bn(rep));
        assert_true(brk_report_partition(rep, 0, BRK_PART_FRACTION) > 0.95);
        check_labels(rep, g);
        brk_report_free(rep);
        brk_grid_free(g);
    }
}

/* ---- broken maps of brk_perturb ------------------------------------------
 * Maps of the paper's kind from brk_perturb (a simulated lidar robot with
 * bump noise through a real building, in the repository's examples/).
 * Each case is analysed with the default tuning and comes out right
 * (expect_right(): n_BN exactly, partition sizes within 3 points of the
 * truth, each partition's turn within 2 degrees). Where a pass or a
 * threshold of ctx->tuning (tuning.h) is what makes it right, the case is
 * analysed once more with that changed (outcome_with()), and what the
 * analysis then gets wrong is asserted (expect_with()). */

/* What an analysis found, against the truth of its scenario. */
typedef struct outcome {
    unsigned n_bn, true_n_bn;
    size_t n, nt;                /* partitions found, true            */
    double found[64], truth[64]; /* their shares, largest first       */
    double size_off;             /* the largest |found - true| share, in
                                    that order (one missing: 0)       */
    size_t size_at;
    double turn_off;             /* degrees: the largest of the true
                                    partitions' (turn_error())        */
    size_t turn_at;
    double turn_true, turn_found;
} outcome;

/* Each true partition's turn against that of the found partition that
 * holds most of its cells. A partition found under a turn by 90 or 180
 * degrees of its pose (an alias where rooms are alike) has the right size
 * but the wrong ||T_i||. 180 for a true partition none holds any of. */
static void turn_error(const brk_report *rep, const brk_scenario *sc,
                       outcome *o)
{
    const brk_grid *map = brk_scenario_map(sc);
    size_t w = brk_grid_width(map), h = brk_grid_height(map), i, t, f;
    size_t nt = brk_scenario_partition_count(sc);
    size_t nf = brk_report_partition_count(rep);
    size_t *common = calloc((nt + 1) * (nf + 1), sizeof *common);
    uint16_t *tl = malloc(w * h * sizeof *tl);
    uint16_t *fl = malloc(w * h * sizeof *fl);
    assert_non_null(common);
    assert_non_null(tl);
    assert_non_null(fl);
    assert_status(BRK_OK, brk_scenario_labels(sc, tl, w * h, 0, 0));
    assert_status(BRK_OK, brk_report_labels(rep, fl, w * h, 0, 0));
    for (i = 0; i < w * h; i++)
        if (tl[i] >= 1 && tl[i] <= nt && fl[i] >= 1 && fl[i] <= nf)
            common[(tl[i] - 1) * (nf + 1) + fl[i] - 1]++;
    o->turn_off = 0.0;
    o->turn_at = 0;
    for (t = 0; t < nt; t++) {
        size_t best = 0, bf = nf;
        double d = 180.0;
        for (f = 0; f < nf; f++)
            if (common[t * (nf + 1) + f] > best) {
                best = common[t * (nf + 1) + f];
                bf = f;
            }
        if (bf < nf)
            d = fabs(remainder(brk_report_partition(rep, bf, BRK_PART_THETA) -
                                   brk_scenario_partition(sc, t,
                                                          BRK_PART_THETA),
                               2.0 * PI)) *
                180.0 / PI;
        if (d > o->turn_off || t == 0) {
            o->turn_off = d;
            o->turn_at = t;
            o->turn_true =
                brk_scenario_partition(sc, t, BRK_PART_THETA) * 180.0 / PI;
            o->turn_found =
                bf < nf ? brk_report_partition(rep, bf, BRK_PART_THETA) *
                              180.0 / PI
                        : NAN;
        }
    }
    free(common);
    free(tl);
    free(fl);
}

static void outcome_of(const brk_report *rep, const brk_scenario *sc,
                       outcome *o)
{
    size_t i, m;
    memset(o, 0, sizeof *o);
    o->n_bn = brk_report_n_bn(rep);
    o->true_n_bn = brk_scenario_n_bn(sc);
    o->n = brk_report_partition_count(rep);
    o->nt = brk_scenario_partition_count(sc);
    assert_true(o->n < 64 && o->nt < 64);
    for (i = 0; i < o->n; i++)
        o->found[i] = brk_report_partition(rep, i, BRK_PART_FRACTION);
    for (i = 0; i < o->nt; i++)
        o->truth[i] = brk_scenario_partition(sc, i, BRK_PART_FRACTION);
    qsort(o->found, o->n, sizeof *o->found, cmp_desc);
    qsort(o->truth, o->nt, sizeof *o->truth, cmp_desc);
    m = o->n > o->nt ? o->n : o->nt;
    for (i = 0; i < m; i++) {
        double d = fabs(o->found[i] - o->truth[i]); /* past the end: 0 */
        if (d > o->size_off) {
            o->size_off = d;
            o->size_at = i;
        }
    }
    turn_error(rep, sc, o);
}

static void print_outcome(const outcome *o, const char *what,
                          const char *change)
{
    size_t i;
    print_message("%s with %s: n_bn %u (true %u); shares found / true:",
                  what, change, o->n_bn, o->true_n_bn);
    for (i = 0; i < (o->n > o->nt ? o->n : o->nt); i++)
        print_message(" %.3f/%.3f", o->found[i], o->truth[i]);
    print_message("; turn %.2f deg off (true partition %zu at %.2f)\n",
                  o->turn_off, o->turn_at, o->turn_true);
}

/* A scenario and its name in messages. */
typedef struct scenario_case {
    brk_scenario *sc;
    char what[4300];
} scenario_case;

/* Breaks env (named env_path in messages) with the generator's parameters
 * as these tests were written against. */
static void case_from(brk_ctx *ctx, scenario_case *c, const brk_grid *env,
                      const char *env_path, unsigned bumps, uint64_t seed)
{
    brk_ctx_seed(ctx, seed);
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, bumps));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_RANGE, 160));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BEAMS, 181));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_STEP, 4));
    assert_status_ok(ctx,
                     brk_param_set(ctx, BRK_PARAM_PERTURB_SHIFT_MAX, 2));
    assert_status_ok(ctx,
                     brk_param_set(ctx, BRK_PARAM_PERTURB_THETA_MAX, 360));
    c->sc = NULL;
    assert_status_ok(ctx, brk_perturb(ctx, env, &c->sc));
    snprintf(c->what, sizeof c->what, "%s, %u bumps, seed %llu", env_path,
             bumps, (unsigned long long)seed);
}

/* The same from the map file env_path; 0 when it cannot be read (the test
 * is then skipped). */
static int case_open(brk_ctx *ctx, scenario_case *c, const char *env_path,
                     unsigned bumps, uint64_t seed)
{
    brk_grid *env = NULL;
    if (brk_grid_read(ctx, env_path, &env) != BRK_OK) {
        print_message("skipping %s: %s\n", env_path, brk_ctx_last_error(ctx));
        return 0;
    }
    case_from(ctx, c, env, env_path, bumps, seed);
    brk_grid_free(env);
    return 1;
}

static void case_close(scenario_case *c)
{
    brk_scenario_free(c->sc);
}

/* Analyses the case under ctx->tuning as it is; the labels are checked
 * against the report whatever the tuning. *rep gets the report when not
 * NULL (the caller frees it). */
static void analyze_case(brk_ctx *ctx, const scenario_case *c, outcome *o,
                         brk_report **rep_out)
{
    brk_report *rep = NULL;
    assert_status_ok(ctx, brk_analyze(ctx, brk_scenario_reference(c->sc),
                                      brk_scenario_map(c->sc), &rep));
    check_labels(rep, brk_scenario_map(c->sc));
    outcome_of(rep, c->sc, o);
    if (rep_out)
        *rep_out = rep;
    else
        brk_report_free(rep);
}

/* n_BN exactly, partition sizes within 3 points of the truth, and each
 * partition's turn within 2 degrees. */
static void assert_right(const outcome *o, const char *what)
{
    if (o->n_bn != o->true_n_bn)
        fail_msg("%s: n_bn %u found, %u true", what, o->n_bn, o->true_n_bn);
    if (o->size_off > 0.03)
        fail_msg("%s: partition %zu of %.3f, true %.3f", what, o->size_at,
                 o->found[o->size_at], o->truth[o->size_at]);
    if (o->turn_off > 2.0)
        fail_msg("%s: true partition %zu at %.2f deg is mostly a partition "
                 "at %.2f deg", what, o->turn_at, o->turn_true,
                 o->turn_found);
}

static void expect_right(brk_ctx *ctx, const scenario_case *c)
{
    outcome o;
    analyze_case(ctx, c, &o, NULL);
    assert_right(&o, c->what);
}

/* The case analysed under ctx->tuning as the caller changed it; the
 * defaults are restored after. *rep as for analyze_case(). */
static void outcome_with(brk_ctx *ctx, const scenario_case *c, outcome *o,
                         brk_report **rep)
{
    analyze_case(ctx, c, o, rep);
    brki_tuning_default(&ctx->tuning);
}

/* Fails, showing the outcome, unless cond holds of an analysis of case c
 * with `change` to its tuning. */
#define expect_with(cond, o, c, change)                                    \
    do {                                                                   \
        if (!(cond)) {                                                     \
            print_outcome(o, (c)->what, change);                           \
            fail_msg("%s with %s: not %s", (c)->what, change, #cond);      \
        }                                                                  \
    } while (0)

/* A case that the library analyses right, and nothing more. */
static void perturbed(brk_ctx *ctx, const char *env_path, unsigned bumps,
                      uint64_t seed)
{
    scenario_case c;
    if (!case_open(ctx, &c, env_path, bumps, seed))
        return;
    expect_right(ctx, &c);
    case_close(&c);
}

#define WILLOW "examples/willow-2010-turtlebot/willow-2010-02-18-0.10.yaml"

static void test_analyze_perturbed_one_bump(void **state)
{
    perturbed(*state, "examples/aws-small-house/map.yaml", 1, 1);
}

static void test_analyze_perturbed_two_bumps(void **state)
{
    perturbed(*state, WILLOW, 2, 1);
}

static void test_analyze_perturbed_three_bumps(void **state)
{
    perturbed(*state, WILLOW, 3, 2);
}

/* Five bumps through a bookstore. Its smallest partition, 112 cells
 * (3.1 %), is what the robot saw from a short stretch of its path, and
 * far walls come out of its scans as pieces of two or three cells. A
 * region keeps every piece of at least the gap (2 cells here): with
 * pieces of twice the gap, as regions were first grown, that partition
 * grew to 24 cells and the analysis ended at n_BN 4. Now it grows to 69
 * cells, short of the minimum of 72 but above the three quarters of it
 * that a round takes (the final labelling gives it more). With
 * round.tentative = 1.0, a round taking only regions of the minimum size,
 * n_BN is 4, and so it is with mask.island_gaps = 2 (pieces of twice the
 * gap). */
static void test_analyze_perturbed_five_bumps(void **state)
{
    brk_ctx *ctx = *state;
    scenario_case c;
    outcome o;
    if (!case_open(ctx, &c, "examples/aws-bookstore/map.yaml", 5, 13))
        return;
    expect_right(ctx, &c);
    ctx->tuning.round.tentative = 1.0;
    outcome_with(ctx, &c, &o, NULL);
    expect_with(o.true_n_bn == 5 && o.n_bn == 4, &o, &c,
                "round.tentative = 1.0");
    ctx->tuning.mask.island_gaps = 2;
    outcome_with(ctx, &c, &o, NULL);
    expect_with(o.true_n_bn == 5 && o.n_bn == 4, &o, &c,
                "mask.island_gaps = 2");
    case_close(&c);
}

/* Five bumps through the willow garage, with the windows that register
 * only the cells no partition found so far explains (brk_analyze(3)):
 * n_BN 5, as true; with every window whole (windows.unexplained_floor =
 * 1000000000) the analysis ends at n_BN 4. The change acts through the
 * regions of the rounds before (from round 1 on they come out slightly
 * different; round 2 takes its partition at -8.21 degrees instead of
 * -8.40), after which the last round's windows grow the last partition to
 * 260 cells instead of 134. */
static void test_analyze_perturbed_window_unexplained(void **state)
{
    brk_ctx *ctx = *state;
    scenario_case c;
    outcome o;
    if (!case_open(ctx, &c, WILLOW, 5, 8))
        return;
    expect_right(ctx, &c);
    ctx->tuning.windows.unexplained_floor = 1000000000;
    outcome_with(ctx, &c, &o, NULL);
    expect_with(o.true_n_bn == 5 && o.n_bn == 4, &o, &c,
                "windows.unexplained_floor = 1000000000");
    case_close(&c);
}

/* Four bumps through a small house, whose rooms are rectangles. Its
 * partition turned by -130.12 degrees (265 cells, 10.8 %) comes out as two
 * pieces, each under an alias of its pose turned by 90 degrees (-41.48 and
 * -41.34 degrees, with different shifts). Registered together, the two
 * pieces give -130.10 degrees, under which 199 of their 211 cells agree,
 * and they are one partition: n_BN 4, as true. With merge.alias_small = 0,
 * which registers no pair of partitions for an alias, the piece under the
 * alias pose fails its significance test: n_BN is still 4, but that
 * partition holds 3 % of the cells instead of 11 % (and without the test,
 * n_BN would be 5). */
static void test_analyze_perturbed_alias_pieces(void **state)
{
    brk_ctx *ctx = *state;
    scenario_case c;
    outcome o;
    if (!case_open(ctx, &c, "examples/aws-small-house/map.yaml", 4, 5))
        return;
    expect_right(ctx, &c);
    ctx->tuning.merge.alias_small = 0;
    outcome_with(ctx, &c, &o, NULL);
    expect_with(o.true_n_bn == 4 && o.n_bn == 4 && o.size_off > 0.05, &o, &c,
                "merge.alias_small = 0");
    case_close(&c);
}

/* Five bumps through the willow garage. Its last partition, 351 cells
 * turned by -7.80 degrees, is registered at its true pose in the last
 * round, by a window whose registration is rejected, and its region grows
 * to 196 cells: under the minimum of 254 (growing checks wall directions
 * and ends at gaps), above the three quarters of it (191) that a round
 * takes. The final labelling gives it 337 cells: n_BN 5, as true. With
 * round.tentative = 1.0, n_BN is 4, as it was when only a round after the
 * cells left behind had left T took three quarters. */
static void test_analyze_perturbed_tentative_region(void **state)
{
    brk_ctx *ctx = *state;
    scenario_case c;
    outcome o;
    if (!case_open(ctx, &c, WILLOW, 5, 5))
        return;
    expect_right(ctx, &c);
    ctx->tuning.round.tentative = 1.0;
    outcome_with(ctx, &c, &o, NULL);
    expect_with(o.true_n_bn == 5 && o.n_bn == 4, &o, &c,
                "round.tentative = 1.0");
    case_close(&c);
}

/* Three bumps through the Nav2 depot. A region of 53 cells at 94.06
 * degrees is taken under the minimum of 60; it is a piece of the
 * partition turned by 97.61 degrees, found at 98.25 degrees, under which
 * only 28 of the 63 cells it ends with agree. Registered together, the two
 * give 97.57 degrees and are one partition: n_BN 3, as true. With
 * merge.tent_pairs = 0, which registers no pair of a region taken under
 * the minimum size, n_BN is 4: the piece keeps its 63 cells. */
static void test_analyze_perturbed_tentative_pair(void **state)
{
    brk_ctx *ctx = *state;
    scenario_case c;
    outcome o;
    brk_report *rep = NULL;
    size_t i, n63 = 0;
    if (!case_open(ctx, &c, "examples/nav2-depot/depot.yaml", 3, 3))
        return;
    expect_right(ctx, &c);
    ctx->tuning.merge.tent_pairs = 0;
    outcome_with(ctx, &c, &o, &rep);
    for (i = 0; i < brk_report_partition_count(rep); i++)
        n63 += brk_report_partition(rep, i, BRK_PART_CELLS) == 63.0;
    expect_with(o.true_n_bn == 3 && o.n_bn == 4 && n63 == 1, &o, &c,
                "merge.tent_pairs = 0");
    brk_report_free(rep);
    case_close(&c);
}

/* Four bumps through the bookstore. The window that finds the smallest
 * partition (182 cells, at 43.27 degrees) lays it onto R at 135.71
 * degrees, a turn by 92 degrees; its 132 cells alone fit their own pose
 * (brk_analyze(3): the poses of small partitions checked again). With
 * merge.recheck = 0 the partition keeps the turn by 92 degrees, and under
 * that pose it fails its significance test: n_BN is one short. */
static void test_analyze_perturbed_recheck_pose(void **state)
{
    brk_ctx *ctx = *state;
    scenario_case c;
    outcome o;
    if (!case_open(ctx, &c, "examples/aws-bookstore/map.yaml", 4, 1))
        return;
    expect_right(ctx, &c);
    ctx->tuning.merge.recheck = 0;
    outcome_with(ctx, &c, &o, NULL);
    expect_with(o.n_bn + 1 == o.true_n_bn,
                &o, &c, "merge.recheck = 0");
    case_close(&c);
}

static void count_weighted(void *userdata, brk_log_level level,
                           const char *message)
{
    (void)level;
    if (strstr(message, "explained cells weighted down"))
        ++*(int *)userdata;
}

/* Three bumps through a small house, a case whose analysis registers a
 * window once more against the reference with the explained cells
 * weighted down (brk_analyze(3)): the weights made only then, and the one
 * registration cache rebuilt for them and again for the registrations
 * after. The analysis is right (n_BN 3, sizes within 3 points), and the
 * test fails if that window is no longer reached, or (under the sanitizers
 * and valgrind of .ci/run) if its memory is misused. */
static void test_analyze_perturbed_weighted_window(void **state)
{
    brk_ctx *ctx = *state;
    scenario_case c;
    int n = 0;
    if (!case_open(ctx, &c, "examples/aws-small-house/map.yaml", 3, 6))
        return;
    brk_ctx_set_log(ctx, count_weighted, &n);
    expect_right(ctx, &c);
    brk_ctx_set_log(ctx, NULL, NULL);
    assert_true(n >= 1);
    case_close(&c);
}

/* Counts the tests of split.c that found two partitions (the debug line
 * of the verdict ends so). */
static void count_split(void *userdata, brk_log_level level,
                        const char *message)
{
    size_t n = strlen(message);
    (void)level;
    if (n >= 14 && strcmp(message + n - 14, "two partitions") == 0)
        ++*(int *)userdata;
}

/* The case is right, and split.c found two partitions once. */
static void expect_split_once(brk_ctx *ctx, const scenario_case *c)
{
    int n = 0;
    brk_ctx_set_log(ctx, count_split, &n);
    expect_right(ctx, c);
    brk_ctx_set_log(ctx, NULL, NULL);
    assert_int_equal(n, 1);
}

/* Four bumps through the Nav2 depot, two of whose partitions (1376 and
 * 820 cells) are turned only 1.4 degrees apart, side by side: the cells of
 * each lie on R within the distance tolerance under the other's pose as
 * well. T as a whole registers between the two (-61.03 degrees, true
 * -60.23 and -61.63), and a later round finds the larger one's own pose;
 * merged as one piece, n_BN would be 3. Placed again each on the cells
 * that lie nearer to R under it (brk_analyze(3): partitions turned a
 * little apart), they are two: n_BN 4, sizes within 3 points, turns
 * within 2 degrees. With split.pairs = 0 the test of each partition alone
 * after the final labelling still finds the two, but the larger with
 * 28.9 % of the cells (true 35.2 %). */
static void test_analyze_perturbed_near_turns(void **state)
{
    brk_ctx *ctx = *state;
    scenario_case c;
    outcome o;
    if (!case_open(ctx, &c, "examples/nav2-depot/depot.yaml", 4, 1))
        return;
    expect_split_once(ctx, &c);
    ctx->tuning.split.pairs = 0;
    outcome_with(ctx, &c, &o, NULL);
    expect_with(o.true_n_bn == 4 && o.n_bn == 4 && o.size_at == 0 &&
                    fabs(o.found[0] - 0.289) < 0.002 &&
                    fabs(o.truth[0] - 0.352) < 0.001,
                &o, &c, "split.pairs = 0");
    case_close(&c);
}

/* Five bumps through the small house, two of whose partitions (656 and
 * 176 cells) are turned 1.8 degrees apart. The larger is found at -71.35
 * degrees (true -71.52), and its region and then the final labelling take
 * nearly all of the smaller one's cells as well: no round is left with a
 * region of the smaller one. The 32 cells of that partition that lie 1.5
 * cells or more from R under its pose, registered alone, give a second
 * pose, and the partition is two pieces (brk_analyze(3)), of 687 cells at
 * -71.51 and 132 cells at -70.56 degrees (true -69.76): n_BN 5, sizes
 * within 3 points, turns within 2 degrees. With split.one = 0, n_BN 4. */
static void test_analyze_perturbed_near_piece(void **state)
{
    brk_ctx *ctx = *state;
    scenario_case c;
    outcome o;
    if (!case_open(ctx, &c, "examples/aws-small-house/map.yaml", 5, 21))
        return;
    expect_split_once(ctx, &c);
    ctx->tuning.split.one = 0;
    outcome_with(ctx, &c, &o, NULL);
    expect_with(o.true_n_bn == 5 && o.n_bn == 4, &o, &c, "split.one = 0");
    case_close(&c);
}

/* What the log of an analysis of a large map shows: its occupied cells,
 * whether T as a whole (all of them) was registered before the first
 * partition was taken, and how many rounds a pose that two registrations
 * agree on settled (the info and debug lines of analyze.c). */
typedef struct large_log {
    size_t occupied;
    int round0, whole_first, settled;
} large_log;

static void watch_large(void *userdata, brk_log_level level,
                        const char *message)
{
    large_log *lg = userdata;
    size_t n;
    (void)level;
    if (!lg->occupied &&
        sscanf(message, "analyze: %zu occupied cells", &n) == 1)
        lg->occupied = n;
    if (strncmp(message, "round 0:", 8) == 0)
        lg->round0 = 1;
    if (!lg->round0 &&
        sscanf(message, "  registration of %zu cells", &n) == 1 &&
        n == lg->occupied)
        lg->whole_first = 1;
    if (strstr(message, "agree on the best region's pose"))
        lg->settled++;
}

/* The case analysed under ctx->tuning as it is, watching the log; *json
 * gets the report's JSON (without times; the caller frees it). */
static void analyze_large(brk_ctx *ctx, const scenario_case *c,
                          outcome *o, large_log *lg, char **json)
{
    brk_report *rep = NULL;
    size_t n;
    memset(lg, 0, sizeof *lg);
    brk_ctx_set_log(ctx, watch_large, lg);
    analyze_case(ctx, c, o, &rep);
    brk_ctx_set_log(ctx, NULL, NULL);
    n = brk_report_json(rep, 0.05, 0, NULL, 0);
    *json = malloc(n + 1);
    assert_non_null(*json);
    brk_report_json(rep, 0.05, 0, *json, n + 1);
    brk_report_free(rep);
}

/* Three bumps through a building of 2000 x 2700 cells (bench_analyze's
 * timing case, seed 6): 258 343 occupied cells. A map of 100 000 or more
 * is registered in windows from the first round on, never as a whole
 * first (there a whole registration costs as much as five to ten windows
 * and was mostly rejected; brk_analyze(3)). Round 3 takes 13 181 cells of
 * the partition turned by -87.66 degrees under an alias of its pose, 142
 * cells off; in round 4 three windows in a row register the rest at its
 * true pose (13 923 cells) and are rejected, as each also holds leftovers
 * of other partitions: the second settles the round, and the windows and
 * the weighted-down registration after it are not tried. The two regions
 * end up one partition (their pair registered together): n_BN 3, sizes
 * within 3 points, turns within 2 degrees. With round.whole_t_max =
 * 1000000000 T is registered as a whole first, and with round.seconded =
 * 0 no round is settled so; both analyses give the same report (at up to
 * twice the time). The slowest test here: brk_perturb takes about 12 s to
 * simulate the robot through so large a building, and under valgrind many
 * minutes; BRK_TEST_NO_LARGE=1 in the environment skips it
 * (scripts/sanitize.sh sets it for valgrind). */
static void test_analyze_large_map_windows(void **state)
{
    brk_ctx *ctx = *state;
    const char *no_large = getenv("BRK_TEST_NO_LARGE");
    brk_grid *env;
    scenario_case c;
    large_log lg;
    outcome o;
    char *json, *other;
    if (no_large && strcmp(no_large, "1") == 0) {
        print_message("skipping the large map: BRK_TEST_NO_LARGE=1\n");
        skip();
    }
    env = dense_building(ctx, 2000, 2700, 99);
    assert_non_null(env);
    case_from(ctx, &c, env, "a 2000 x 2700 building", 3, 6);
    brk_grid_free(env);
    analyze_large(ctx, &c, &o, &lg, &json);
    assert_right(&o, c.what);
    assert_int_equal(lg.occupied, 258343);
    assert_true(lg.round0);
    assert_false(lg.whole_first);
    assert_int_equal(lg.settled, 1);

    ctx->tuning.round.whole_t_max = 1000000000;
    analyze_large(ctx, &c, &o, &lg, &other);
    brki_tuning_default(&ctx->tuning);
    assert_true(lg.whole_first);
    assert_string_equal(other, json);
    free(other);

    ctx->tuning.round.seconded = 0;
    analyze_large(ctx, &c, &o, &lg, &other);
    brki_tuning_default(&ctx->tuning);
    assert_int_equal(lg.settled, 0);
    assert_string_equal(other, json);
    free(other);
    free(json);
    case_close(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_analyze_self_is_whole,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_salt_and_pepper_is_whole,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_global_frame_is_whole,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_one_room_turned,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(
            test_analyze_three_bumps_small_partition, brk_test_ctx_setup,
            brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_drop_left_behind,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_window_one_turn,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_overlapping_partitions,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_json_deterministic,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_resolution_mismatch,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_empty,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test(test_analyze_null_report),
        cmocka_unit_test_setup_teardown(test_analyze_labels_strided,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_real_maps_self,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_perturbed_one_bump,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_perturbed_two_bumps,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_perturbed_three_bumps,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_large_map_windows,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_perturbed_five_bumps,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(
            test_analyze_perturbed_window_unexplained, brk_test_ctx_setup,
            brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(
            test_analyze_perturbed_weighted_window, brk_test_ctx_setup,
            brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(
            test_analyze_perturbed_alias_pieces, brk_test_ctx_setup,
            brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(
            test_analyze_perturbed_tentative_region, brk_test_ctx_setup,
            brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(
            test_analyze_perturbed_tentative_pair, brk_test_ctx_setup,
            brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(
            test_analyze_perturbed_recheck_pose, brk_test_ctx_setup,
            brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(
            test_analyze_perturbed_near_turns, brk_test_ctx_setup,
            brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(
            test_analyze_perturbed_near_piece, brk_test_ctx_setup,
            brk_test_ctx_teardown),
    };
    return cmocka_run_group_tests_name("analyze", tests, NULL, NULL);
}
