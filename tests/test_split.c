/* test_split.c - partitions turned a little apart (split.c): a pair about
 * to be merged as one piece, or a partition holding a second piece turned
 * a degree or two from its own, tested as two rigid pieces; on maps whose
 * right part is drawn turned by two degrees, and on maps that are one
 * piece. */
#define BRK_TEST_ROOMS /* rooms(), break_map() */
#include "brk_test.h"
#include "analysis.h"
#include "pose.h"

#include <math.h>

#define PI BRK_TEST_PI

/* The map of 330 x 260 cells that draws a building of 320 x 240 cells,
 * its right part (x >= 200) turned by `deg` degrees about the point where
 * the robot bumped and moved a cell to the right. */
static void right_part_turned(brk_ctx *ctx, double deg, brk_grid **r,
                              broken *b)
{
    const piece p[2] = {{0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                        {200, 0, 319, 239, deg, 200, 120, 1, 0, 0}};
    *r = rooms(ctx, 320, 240, 3);
    break_map(ctx, *r, p, 2, 330, 260, b);
}

/* The same building drawn whole, in place. */
static void one_piece(brk_ctx *ctx, brk_grid **r, broken *b)
{
    const piece p = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    *r = rooms(ctx, 320, 240, 3);
    break_map(ctx, *r, &p, 1, 330, 260, b);
}

/* The run state of an analysis, as much of it as split.c reads: the
 * masker, a report with n partitions at `poses` whose cells are those
 * `label` gives (one per map cell: k for partition k-1, 0 for still in
 * T), the brki_mask_near() bits of each partition, and scratch memory. */
typedef struct state {
    brki_analysis an;
    uint64_t *bits;
    brk_pose2 poses[4];
} state;

static void state_new(brk_ctx *ctx, state *s, const brk_grid *r,
                      const brk_grid *map, const uint16_t *label,
                      const brk_pose2 *poses, size_t n)
{
    brki_analysis *an = &s->an;
    uint16_t *labels;
    size_t k;
    memset(s, 0, sizeof *s);
    an->ctx = ctx;
    an->tune = &ctx->tuning;
    an->reference = r;
    an->map = map;
    assert_status_ok(ctx, brki_mask_new(ctx, r, map, 0.0, 12.0, &an->mk));
    an->n_occ = brki_mask_occupied(an->mk, &an->occ);
    assert_status_ok(ctx, brki_report_new(ctx, brk_grid_width(map),
                                          brk_grid_height(map), an->occ,
                                          an->n_occ, 0.0, &an->rep));
    /* min_partition (2 %) of the occupied cells, as brk_analyze takes it
     * by default */
    an->min_cells = (size_t)ceil(0.02 * (double)an->n_occ);
    an->max_parts = 4;
    an->cells = calloc(an->n_occ, sizeof *an->cells);
    an->region = calloc(an->n_occ, sizeof *an->region);
    assert_true(an->cells && an->region);
    labels = brki_report_labels_of(an->rep);
    for (k = 0; k < an->n_occ; k++) {
        uint16_t l = label[an->occ[k]];
        labels[k] = l ? l : BRKI_LABEL_REMAINING;
    }
    for (k = 0; k < n; k++) {
        brki_report_part p;
        p.pose = poses[k];
        p.cells = 0;
        p.score = 0.0;
        p.confidence = 1.0;
        assert_status_ok(ctx, brki_report_add_part(ctx, an->rep, &p));
        s->poses[k] = poses[k];
    }
    assert_status_ok(ctx, brki_mask_near_all(ctx, an->mk, s->poses, n,
                                             &s->bits, &an->near));
}

static void state_free(brk_ctx *ctx, state *s)
{
    brki_analysis *an = &s->an;
    brki_free(&ctx->alloc, s->bits);
    brki_free(&ctx->alloc, (void *)an->near);
    brki_sim_cache_free(&an->cache);
    brk_report_free(an->rep);
    brki_mask_free(an->mk);
    free(an->cells);
    free(an->region);
}

/* How many occupied cells have label l in the report and t in the truth. */
static size_t count(const state *s, const broken *b, uint16_t l, uint16_t t)
{
    const uint16_t *labels = brki_report_labels_of(s->an.rep);
    size_t k, n = 0;
    for (k = 0; k < s->an.n_occ; k++)
        n += labels[k] == l && b->labels[s->an.occ[k]] == t;
    return n;
}

/* Whether pose a is b within deg degrees and `cells` cells (the image of
 * the point (x, y) under each). */
static int near_pose(const brk_pose2 *a, const brk_pose2 *b, double deg,
                     double cells, double x, double y)
{
    double ax, ay, bx, by;
    brki_pose_apply(a, x, y, &ax, &ay);
    brki_pose_apply(b, x, y, &bx, &by);
    return brki_turn_between(a->theta, b->theta) <= deg * BRKI_DEG &&
           hypot(ax - bx, ay - by) <= cells;
}

/* p followed by a turn of deg degrees about the reference point (x, y). */
static brk_pose2 turned_about(const brk_pose2 *p, double deg, double x,
                              double y)
{
    brk_pose2 t, r;
    double c = cos(deg * BRKI_DEG), sn = sin(deg * BRKI_DEG);
    t.theta = deg * BRKI_DEG;
    t.tx = x - (c * x - sn * y);
    t.ty = y - (sn * x + c * y);
    r = brki_pose_compose(&t, p);
    return r;
}

static void print_state(const state *s, const broken *b, const char *what)
{
    size_t i, n = brki_report_n_parts(s->an.rep);
    print_message("%s: %zu partitions\n", what, n);
    for (i = 0; i < n; i++) {
        const brki_report_part *p = brki_report_part_get(s->an.rep, i);
        print_message("  %zu: %.3f deg (%.2f, %.2f), %zu cells; %zu of "
                      "piece 0, %zu of piece 1\n", i,
                      p->pose.theta * 180 / PI, p->pose.tx, p->pose.ty,
                      p->cells, count(s, b, (uint16_t)(i + 1), 1),
                      count(s, b, (uint16_t)(i + 1), 2));
    }
    print_message("  truth: %.3f deg (%.2f, %.2f), %.3f deg (%.2f, %.2f)\n",
                  b->truth[0].theta * 180 / PI, b->truth[0].tx,
                  b->truth[0].ty, b->truth[1].theta * 180 / PI,
                  b->truth[1].tx, b->truth[1].ty);
}

/* Labels of every occupied map cell (b's truth: 1 for piece 0, 2 for
 * piece 1): 1 left of column split_x, 2 from it on. */
static uint16_t *halves(const broken *b, size_t w, size_t h, size_t split_x)
{
    uint16_t *l = calloc(w * h, sizeof *l);
    size_t i;
    assert_non_null(l);
    for (i = 0; i < w * h; i++)
        if (b->labels[i])
            l[i] = i % w < split_x ? 1 : 2;
    return l;
}

/* The labels of the report (one per occupied cell) are those the state
 * was made with. */
static void assert_labels_kept(const state *s, const uint16_t *l)
{
    const uint16_t *labels = brki_report_labels_of(s->an.rep);
    size_t k;
    for (k = 0; k < s->an.n_occ; k++)
        assert_int_equal(labels[k], l[s->an.occ[k]]);
}

/* Each partition's count of cells is that of its labels, and the
 * brki_mask_near() bits (an->near) of the first n_near are those of their
 * poses. */
static void assert_parts_consistent(const state *s, size_t n_near)
{
    const brki_analysis *an = &s->an;
    size_t i, n = brki_report_n_parts(an->rep);
    size_t words = brki_mask_near_words(an->mk);
    uint64_t *bits = malloc(words * sizeof *bits);
    assert_non_null(bits);
    for (i = 0; i < n; i++) {
        const brki_report_part *p = brki_report_part_get(an->rep, i);
        const uint16_t *labels = brki_report_labels_of(an->rep);
        size_t k, c = 0;
        for (k = 0; k < an->n_occ; k++)
            c += labels[k] == i + 1;
        assert_int_equal(p->cells, c);
        if (i < n_near) {
            brki_mask_near(an->mk, &p->pose, bits);
            assert_memory_equal(bits, an->near[i], words * sizeof *bits);
        }
    }
    free(bits);
}

/* Two partitions about to be merged, one holding all of piece 0 and the
 * left part of piece 1 (which the map draws turned by 2 degrees), the
 * other the rest of piece 1, under the true poses: they are two pieces.
 * Partition 0 (the place found first, the larger piece) keeps piece 0 and
 * its pose, partition 1 takes most of piece 1 (the cells near the bump
 * lie on R under both poses) and a pose within 0.1 degrees of its own;
 * their cells and near bits follow. The same with the partitions given
 * the other way round. */
static void test_split_pair_two_pieces(void **state_)
{
    brk_ctx *ctx = *state_;
    brk_grid *r = NULL;
    broken b;
    state s;
    uint16_t *l;
    brk_pose2 poses[2];
    int split = -1, order;
    right_part_turned(ctx, 2.0, &r, &b);
    l = halves(&b, 330, 260, 240);
    for (order = 0; order < 2; order++) {
        const brki_report_part *p0, *p1;
        size_t first = order ? 1 : 0, second = order ? 0 : 1;
        poses[first] = b.truth[0];
        poses[second] = b.truth[1];
        if (order) { /* labels 1 and 2 swapped */
            size_t i;
            for (i = 0; i < 330 * 260; i++)
                if (l[i])
                    l[i] = (uint16_t)(3 - l[i]);
        }
        state_new(ctx, &s, r, b.map, l, poses, 2);
        /* as merge.c asks: partition i's pose lays j's cells onto R */
        assert_status_ok(ctx, brki_split_pair(&s.an, first, second,
                                              &split));
        assert_int_equal(split, 1);
        assert_int_equal(brki_report_n_parts(s.an.rep), 2);
        p0 = brki_report_part_get(s.an.rep, 0);
        p1 = brki_report_part_get(s.an.rep, 1);
        /* (0.00 and -1.97 degrees, 3044 and 1236 of piece 1's 1646 cells,
         * when written) */
        if (!near_pose(&p0->pose, &b.truth[0], 0.1, 0.5, 165, 130) ||
            !near_pose(&p1->pose, &b.truth[1], 0.1, 1.0, 260, 120) ||
            count(&s, &b, 1, 1) != b.cells[0] || count(&s, &b, 2, 1) != 0 ||
            count(&s, &b, 2, 2) < 0.65 * (double)b.cells[1]) {
            print_state(&s, &b, "partitions 0 and 1 after the split");
            fail_msg("not split as the pieces are");
        }
        assert_int_equal(count(&s, &b, 1, 2) + count(&s, &b, 2, 2),
                         b.cells[1]);
        assert_parts_consistent(&s, 2);
        state_free(ctx, &s);
    }
    free(l);
    broken_free(&b);
    brk_grid_free(r);
}

/* Counts the verdicts of split.c in the debug log. */
typedef struct verdicts {
    int two, to_other, alike, one;
} verdicts;

static void count_verdicts(void *userdata, brk_log_level level,
                           const char *message)
{
    verdicts *v = userdata;
    size_t n = strlen(message);
    (void)level;
    if (n >= 14 && strcmp(message + n - 14, "two partitions") == 0)
        v->two++;
    else if (strstr(message, "the piece goes to that partition"))
        v->to_other++;
    else if (strstr(message, "one (of rooms alike)"))
        v->alike++;
    else if ((n >= 5 && strcmp(message + n - 5, ": one") == 0) ||
             strcmp(message, "    one") == 0)
        v->one++;
}

/* A pair that is not tested: one that split.pairs = 0 switches off, and
 * one turned split.deg or more apart (here with split.deg at 1.5 degrees
 * the pair above); nothing changes. A map that is one piece, split in
 * the same place into two partitions whose poses are 1.5 degrees apart:
 * tested, the pair is one (placed on the cells that lie nearer to R under
 * it, partition 1's pose turns back to within min_deg of partition 0's),
 * and nothing changes either. */
static void test_split_pair_one_piece(void **state_)
{
    brk_ctx *ctx = *state_;
    brk_grid *r = NULL, *r1 = NULL;
    broken b, one;
    state s;
    uint16_t *l, *l1;
    brk_pose2 poses[2];
    verdicts v;
    int split, knob;
    right_part_turned(ctx, 2.0, &r, &b);
    l = halves(&b, 330, 260, 240);
    poses[0] = b.truth[0];
    poses[1] = b.truth[1];
    for (knob = 0; knob < 2; knob++) {
        if (knob == 0)
            ctx->tuning.split.pairs = 0;
        else
            ctx->tuning.split.deg = 1.5;
        state_new(ctx, &s, r, b.map, l, poses, 2);
        split = -1;
        assert_status_ok(ctx, brki_split_pair(&s.an, 0, 1, &split));
        assert_int_equal(split, 0);
        assert_labels_kept(&s, l);
        assert_true(brki_report_part_get(s.an.rep, 1)->pose.theta ==
                    b.truth[1].theta);
        state_free(ctx, &s);
        brki_tuning_default(&ctx->tuning);
    }
    one_piece(ctx, &r1, &one);
    l1 = halves(&one, 330, 260, 240);
    poses[0] = one.truth[0];
    poses[1] = turned_about(&one.truth[0], -1.5, 260, 120);
    state_new(ctx, &s, r1, one.map, l1, poses, 2);
    split = -1;
    memset(&v, 0, sizeof v);
    brk_ctx_set_log(ctx, count_verdicts, &v);
    assert_status_ok(ctx, brki_split_pair(&s.an, 0, 1, &split));
    brk_ctx_set_log(ctx, NULL, NULL);
    if (split != 0)
        print_state(&s, &one, "one piece split");
    assert_int_equal(split, 0);
    assert_int_equal(v.one, 1); /* tested */
    assert_labels_kept(&s, l1);
    assert_true(brki_report_part_get(s.an.rep, 1)->pose.theta ==
                poses[1].theta);
    state_free(ctx, &s);
    free(l);
    free(l1);
    broken_free(&b);
    broken_free(&one);
    brk_grid_free(r);
    brk_grid_free(r1);
}

/* One partition holding both pieces under piece 0's pose: its cells 1.5
 * cells or more from R, registered alone, give piece 1's pose, and piece
 * 1 becomes a new partition, the last, with most of its cells (those near
 * the bump stay) and a pose within 0.1 degrees of its own. With
 * split.one = 0, nothing is tested. */
static void test_split_off_new_partition(void **state_)
{
    brk_ctx *ctx = *state_;
    brk_grid *r = NULL;
    broken b;
    state s;
    uint16_t *l;
    verdicts v;
    int added = -1;
    right_part_turned(ctx, 2.0, &r, &b);
    l = halves(&b, 330, 260, 1000); /* all in partition 0 */
    state_new(ctx, &s, r, b.map, l, b.truth, 1);
    memset(&v, 0, sizeof v);
    brk_ctx_set_log(ctx, count_verdicts, &v);
    assert_status_ok(ctx, brki_split_off(&s.an, 0, 1, &added));
    brk_ctx_set_log(ctx, NULL, NULL);
    assert_int_equal(v.two, 1);
    assert_int_equal(added, 1);
    assert_int_equal(brki_report_n_parts(s.an.rep), 2);
    /* (3430 and 1260 cells, at 0.00 and -2.07 degrees, when written) */
    if (!near_pose(&brki_report_part_get(s.an.rep, 0)->pose, &b.truth[0],
                   0.1, 0.5, 165, 130) ||
        !near_pose(&brki_report_part_get(s.an.rep, 1)->pose, &b.truth[1],
                   0.1, 1.0, 260, 120) ||
        count(&s, &b, 1, 1) != b.cells[0] || count(&s, &b, 2, 1) != 0 ||
        count(&s, &b, 2, 2) < 0.65 * (double)b.cells[1]) {
        print_state(&s, &b, "partition 0 after split_off");
        fail_msg("the piece did not become a partition");
    }
    assert_parts_consistent(&s, 0);
    state_free(ctx, &s);

    ctx->tuning.split.one = 0;
    state_new(ctx, &s, r, b.map, l, b.truth, 1);
    added = -1;
    assert_status_ok(ctx, brki_split_off(&s.an, 0, 1, &added));
    brki_tuning_default(&ctx->tuning);
    assert_int_equal(added, 0);
    assert_int_equal(brki_report_n_parts(s.an.rep), 1);
    assert_labels_kept(&s, l);
    state_free(ctx, &s);
    free(l);
    broken_free(&b);
    brk_grid_free(r);
}

/* The piece split off when another partition's pose lays half of it onto
 * R as well: with that partition at piece 1's own pose, the piece's cells
 * go to it (no partition is added); with it turned 1 degree from that
 * pose, about the piece's middle, the piece is of rooms alike and stays.
 * A piece moved by a cell but not turned stays (split.c measures turns),
 * and a map that is one piece gives nothing to test. */
static void test_split_off_other(void **state_)
{
    brk_ctx *ctx = *state_;
    brk_grid *r = NULL, *r1 = NULL;
    broken b, one;
    state s;
    uint16_t *l, *l1;
    verdicts v;
    brk_pose2 poses[2];
    int added;
    right_part_turned(ctx, 2.0, &r, &b);
    l = halves(&b, 330, 260, 1000);
    poses[0] = b.truth[0];
    poses[1] = b.truth[1];
    state_new(ctx, &s, r, b.map, l, poses, 2); /* partition 1: no cells */
    memset(&v, 0, sizeof v);
    brk_ctx_set_log(ctx, count_verdicts, &v);
    added = -1;
    assert_status_ok(ctx, brki_split_off(&s.an, 0, 2, &added));
    brk_ctx_set_log(ctx, NULL, NULL);
    assert_int_equal(v.to_other, 1);
    assert_int_equal(added, 0);
    assert_int_equal(brki_report_n_parts(s.an.rep), 2);
    assert_int_equal(count(&s, &b, 2, 1), 0);
    assert_true(count(&s, &b, 2, 2) >= 0.65 * (double)b.cells[1]);
    assert_int_equal(brki_report_part_get(s.an.rep, 1)->cells,
                     count(&s, &b, 2, 2));
    /* partition 1 keeps its pose */
    assert_true(brki_report_part_get(s.an.rep, 1)->pose.theta ==
                b.truth[1].theta);
    state_free(ctx, &s);

    poses[1] = turned_about(&b.truth[1], 1.0, 260, 120);
    state_new(ctx, &s, r, b.map, l, poses, 2);
    memset(&v, 0, sizeof v);
    brk_ctx_set_log(ctx, count_verdicts, &v);
    added = -1;
    assert_status_ok(ctx, brki_split_off(&s.an, 0, 2, &added));
    brk_ctx_set_log(ctx, NULL, NULL);
    assert_int_equal(v.alike, 1);
    assert_int_equal(added, 0);
    assert_labels_kept(&s, l);
    state_free(ctx, &s);

    /* a piece moved by a cell, not turned: tested, one */
    broken_free(&b);
    brk_grid_free(r);
    free(l);
    right_part_turned(ctx, 0.0, &r, &b);
    l = halves(&b, 330, 260, 1000);
    state_new(ctx, &s, r, b.map, l, b.truth, 1);
    memset(&v, 0, sizeof v);
    brk_ctx_set_log(ctx, count_verdicts, &v);
    added = -1;
    assert_status_ok(ctx, brki_split_off(&s.an, 0, 1, &added));
    brk_ctx_set_log(ctx, NULL, NULL);
    assert_int_equal(v.one, 1);
    assert_int_equal(v.two + v.to_other + v.alike, 0);
    assert_int_equal(added, 0);
    assert_int_equal(brki_report_n_parts(s.an.rep), 1);
    assert_labels_kept(&s, l);
    state_free(ctx, &s);

    /* one piece: too few cells lie far from R to register, no test */
    one_piece(ctx, &r1, &one);
    l1 = halves(&one, 330, 260, 1000);
    state_new(ctx, &s, r1, one.map, l1, one.truth, 1);
    memset(&v, 0, sizeof v);
    brk_ctx_set_log(ctx, count_verdicts, &v);
    added = -1;
    assert_status_ok(ctx, brki_split_off(&s.an, 0, 1, &added));
    brk_ctx_set_log(ctx, NULL, NULL);
    assert_int_equal(v.one + v.two + v.to_other + v.alike, 0);
    assert_int_equal(added, 0);
    assert_int_equal(brki_report_n_parts(s.an.rep), 1);
    assert_labels_kept(&s, l1);
    state_free(ctx, &s);
    free(l);
    free(l1);
    broken_free(&b);
    broken_free(&one);
    brk_grid_free(r);
    brk_grid_free(r1);
}

/* brk_analyze on the map whose right part is turned by 2 degrees: the
 * rounds find one partition between the two poses (within the distance
 * tolerance each piece lies on R under the other's pose), and n_BN 1
 * comes from split.c alone. With both passes off, n_BN 0. The pair test
 * (merge.c finds the two about to be merged) gives the true sizes within
 * 3 points, alone or with the test of each partition after the final
 * labelling; that test alone finds the two as well, but with fewer of
 * piece 1's cells (the pieces keep the cells that lie nearer to R under
 * their own poses only where they were told apart). */
static void test_split_analyze(void **state_)
{
    brk_ctx *ctx = *state_;
    brk_grid *r = NULL;
    broken b;
    int v;
    double n = 0.0, truth1;
    right_part_turned(ctx, 2.0, &r, &b);
    n = (double)(b.cells[0] + b.cells[1]);
    truth1 = (double)b.cells[1] / n;
    for (v = 0; v < 4; v++) {
        int pairs = v & 1, one = v >> 1;
        brk_report *rep = NULL;
        double f1;
        ctx->tuning.split.pairs = pairs;
        ctx->tuning.split.one = one;
        assert_status_ok(ctx, brk_analyze(ctx, r, b.map, &rep));
        brki_tuning_default(&ctx->tuning);
        if (!pairs && !one) {
            assert_int_equal(brk_report_n_bn(rep), 0);
            brk_report_free(rep);
            continue;
        }
        assert_int_equal(brk_report_n_bn(rep), 1);
        assert_true(fabs(brk_report_partition(rep, 1, BRK_PART_REL_THETA) -
                         b.truth[1].theta) < 0.1 * BRKI_DEG);
        f1 = brk_report_partition(rep, 1, BRK_PART_FRACTION);
        /* (0.345 with the pair test, 0.260 without, true 0.351, when
         * written) */
        if (pairs)
            assert_true(fabs(f1 - truth1) < 0.03);
        else
            assert_true(truth1 - f1 > 0.05);
        brk_report_free(rep);
    }
    broken_free(&b);
    brk_grid_free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_split_pair_two_pieces,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_split_pair_one_piece,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_split_off_new_partition,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_split_off_other,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_split_analyze,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
    };
    return cmocka_run_group_tests_name("split", tests, NULL, NULL);
}
