/* test_report.c - the brk_report object: what the analysis writes into it
 * (report.h: partitions, rounds, labels, joining two partitions, the end
 * of a run) and what the public getters read back (n_BN, T_G, the
 * transforms relative to partition 0 and their norms, the labels at any
 * strides, the JSON form), against values worked out by hand. */
#include "brk_test.h"
#include "report.h"

#include <math.h>

#define PI 3.14159265358979323846

/* A 5 x 4 map whose occupied cells are these (row-major indices). */
#define W 5
#define H 4
#define NC 12
static const uint32_t cells[NC] = {0, 1, 2, 4, 6, 8, 10, 11, 13, 15, 17, 19};

static brk_report *new_report(brk_ctx *ctx)
{
    brk_report *r = NULL;
    assert_status_ok(ctx, brki_report_new(ctx, W, H, cells, NC, 0.05, &r));
    assert_non_null(r);
    return r;
}

static brki_report_part part_of(double theta, double tx, double ty,
                                size_t n, double score, double conf)
{
    brki_report_part p;
    p.pose.theta = theta;
    p.pose.tx = tx;
    p.pose.ty = ty;
    p.cells = n;
    p.score = score;
    p.confidence = conf;
    return p;
}

static void add_part(brk_ctx *ctx, brk_report *r, double theta, double tx,
                     double ty, size_t n)
{
    brki_report_part p = part_of(theta, tx, ty, n, 0.5, 0.25);
    assert_status_ok(ctx, brki_report_add_part(ctx, r, &p));
}

/* Labels of the occupied cells, in order. */
static void set_labels(brk_report *r, const uint16_t *l)
{
    memcpy(brki_report_labels_of(r), l, NC * sizeof *l);
}

/* A new report: the occupied cells copied, every label "still in T",
 * nothing found. */
static void test_report_new(void **state)
{
    brk_ctx *ctx = *state;
    uint32_t mine[NC];
    brk_report *r = NULL, *empty = NULL;
    size_t k;
    memcpy(mine, cells, sizeof mine);
    assert_status_ok(ctx, brki_report_new(ctx, W, H, mine, NC, 0.0, &r));
    mine[0] = 3; /* the report keeps its own copy */
    assert_int_equal(brki_report_n_cells(r), NC);
    assert_int_equal(brk_report_occupied_cells(r), NC);
    assert_int_equal(brk_report_width(r), W);
    assert_int_equal(brk_report_height(r), H);
    for (k = 0; k < NC; k++) {
        assert_int_equal(brki_report_cells(r)[k], cells[k]);
        assert_int_equal(brki_report_labels_of(r)[k], BRKI_LABEL_REMAINING);
    }
    assert_int_equal(BRKI_LABEL_REMAINING, BRK_LABEL_UNASSIGNED);
    assert_int_equal(brki_report_n_parts(r), 0);
    assert_int_equal(brk_report_partition_count(r), 0);
    /* no partition (yet): n_BN undefined, verdict no_match */
    assert_int_equal(brk_report_n_bn(r), BRK_N_BN_UNDEFINED);
    assert_true(isnan(brk_report_t_global(r)));
    assert_int_equal(brk_report_verdict(r), BRK_VERDICT_NO_MATCH);
    assert_true(brk_report_scale(r) == 1.0);
    assert_int_equal(brk_report_round_count(r), 0);
    assert_true(isnan(brk_report_partition(r, 0, BRK_PART_CELLS)));
    assert_true(isnan(brk_report_round(r, 0, BRK_ROUND_SCORE)));
    brk_report_free(r);
    /* no occupied cell at all */
    assert_status_ok(ctx, brki_report_new(ctx, W, H, NULL, 0, 0.0, &empty));
    assert_int_equal(brk_report_occupied_cells(empty), 0);
    assert_true(brk_report_unassigned_fraction(empty) == 0.0);
    brk_report_free(empty);
}

/* Partitions and rounds are appended in order, past the first capacity
 * (8), and read back as they were given. */
static void test_report_add(void **state)
{
    brk_ctx *ctx = *state;
    brk_report *r = new_report(ctx);
    size_t i;
    for (i = 0; i < 20; i++) {
        brki_report_part p = part_of(0.01 * (double)i, (double)i, -(double)i,
                                     100 + i, 0.5 + 0.01 * (double)i, 0.9);
        brki_report_round rd;
        rd.score = 0.1 * (double)i;
        rd.region_cells = (double)(10 * i);
        rd.time = 0.001 * (double)i;
        rd.confidence = 0.5;
        rd.accepted = (double)(i % 2);
        assert_status_ok(ctx, brki_report_add_part(ctx, r, &p));
        assert_status_ok(ctx, brki_report_add_round(ctx, r, &rd));
    }
    assert_int_equal(brki_report_n_parts(r), 20);
    assert_int_equal(brk_report_partition_count(r), 20);
    assert_int_equal(brk_report_n_bn(r), 19);
    assert_int_equal(brk_report_round_count(r), 20);
    for (i = 0; i < 20; i++) {
        const brki_report_part *p = brki_report_part_get(r, i);
        assert_ptr_equal(p, brki_report_part_at(r, i));
        assert_true(p->pose.theta == 0.01 * (double)i);
        assert_true(p->pose.tx == (double)i && p->pose.ty == -(double)i);
        assert_int_equal(p->cells, 100 + i);
        assert_true(brk_report_partition(r, i, BRK_PART_CELLS) ==
                    (double)(100 + i));
        assert_true(brk_report_partition(r, i, BRK_PART_SCORE) ==
                    0.5 + 0.01 * (double)i);
        assert_true(brk_report_partition(r, i, BRK_PART_CONFIDENCE) == 0.9);
        assert_true(brk_report_round(r, i, BRK_ROUND_SCORE) ==
                    0.1 * (double)i);
        assert_true(brk_report_round(r, i, BRK_ROUND_REGION_CELLS) ==
                    (double)(10 * i));
        assert_true(brk_report_round(r, i, BRK_ROUND_TIME) ==
                    0.001 * (double)i);
        assert_true(brk_report_round(r, i, BRK_ROUND_CONFIDENCE) == 0.5);
        assert_true(brk_report_round(r, i, BRK_ROUND_ACCEPTED) ==
                    (double)(i % 2));
    }
    assert_true(isnan(brk_report_partition(r, 20, BRK_PART_CELLS)));
    assert_true(isnan(brk_report_partition(r, 0, (brk_part_value)99)));
    assert_true(isnan(brk_report_round(r, 20, BRK_ROUND_SCORE)));
    assert_true(isnan(brk_report_round(r, 0, (brk_round_value)99)));
    brk_report_free(r);
}

/* brki_report_join(r, 1, 2): partition 2's cells become partition 1's,
 * partitions 3 and 4 move up one (labels 4 and 5 become 3 and 4), and
 * partition 1 keeps its pose. Cells still in T keep their label. */
static void test_report_join(void **state)
{
    brk_ctx *ctx = *state;
    brk_report *r = new_report(ctx);
    static const uint16_t before[NC] = {1, 2, 3, 4, 5, 3, 2, 65535,
                                        5, 4, 1, 3};
    static const uint16_t after[NC] = {1, 2, 2, 3, 4, 2, 2, 65535,
                                       4, 3, 1, 2};
    size_t i;
    for (i = 0; i < 5; i++)
        add_part(ctx, r, 0.1 * (double)i, (double)i, 0.0, 10 * (i + 1));
    set_labels(r, before);
    brki_report_join(r, 1, 2);
    assert_memory_equal(brki_report_labels_of(r), after, sizeof after);
    assert_int_equal(brki_report_n_parts(r), 4);
    assert_int_equal(brki_report_part_get(r, 0)->cells, 10);
    assert_int_equal(brki_report_part_get(r, 1)->cells, 20 + 30);
    assert_true(brki_report_part_get(r, 1)->pose.theta == 0.1);
    assert_true(brki_report_part_get(r, 1)->pose.tx == 1.0);
    assert_true(brki_report_part_get(r, 2)->pose.tx == 3.0);
    assert_int_equal(brki_report_part_get(r, 2)->cells, 40);
    assert_true(brki_report_part_get(r, 3)->pose.tx == 4.0);
    /* the last two: partition 3 joins partition 0 */
    brki_report_join(r, 0, 3);
    assert_int_equal(brki_report_n_parts(r), 3);
    assert_int_equal(brki_report_part_get(r, 0)->cells, 10 + 50);
    assert_true(brki_report_labels_of(r)[4] == 1 &&
                brki_report_labels_of(r)[8] == 1);
    assert_true(brki_report_labels_of(r)[3] == 3 &&
                brki_report_labels_of(r)[9] == 3);
    brk_report_free(r);
}

/* The end of a run: partitions are counted from the labels (not from what
 * they said), those under min_cells dissolve into "unassigned", the rest
 * are numbered largest first, the unassigned cells (dissolved ones and
 * those left in T) are counted, and the verdict follows from what the
 * partitions hold. */
static void test_report_finish(void **state)
{
    brk_ctx *ctx = *state;
    brk_report *r = new_report(ctx);
    /* partition 1: 4 cells, 2: 2, 3: 3, 4: 1; two cells still in T */
    static const uint16_t before[NC] = {1, 2, 3, 1, 4, 3, 65535, 1,
                                        2, 3, 1, 65535};
    static const uint16_t after[NC] = {1, 65535, 2, 1, 65535, 2, 65535, 1,
                                       65535, 2, 1, 65535};
    brk_report *all = new_report(ctx);
    size_t i;
    for (i = 0; i < 4; i++)
        add_part(ctx, r, 0.1 * (double)i, (double)i, 0.0, 1000);
    set_labels(r, before);
    assert_status_ok(ctx, brki_report_finish(ctx, r, 3, 0.5, 1.25));
    assert_memory_equal(brki_report_labels_of(r), after, sizeof after);
    assert_int_equal(brk_report_partition_count(r), 2);
    assert_int_equal(brk_report_n_bn(r), 1);
    assert_true(brk_report_partition(r, 0, BRK_PART_CELLS) == 4.0);
    assert_true(brk_report_partition(r, 1, BRK_PART_CELLS) == 3.0);
    assert_true(brk_report_partition(r, 1, BRK_PART_TX) == 2.0); /* partition 2 before */
    assert_true(fabs(brk_report_partition(r, 1, BRK_PART_FRACTION) -
                     3.0 / NC) < 1e-15);
    assert_true(fabs(brk_report_unassigned_fraction(r) - 5.0 / NC) < 1e-15);
    assert_true(brk_report_time(r) == 1.25);
    assert_int_equal(brk_report_verdict(r), BRK_VERDICT_OK); /* 7 of 12 */
    brk_report_free(r);
    /* min_cells 0 keeps every partition, also one without cells */
    for (i = 0; i < 5; i++)
        add_part(ctx, all, 0.0, (double)i, 0.0, 1000);
    set_labels(all, before);
    assert_status_ok(ctx, brki_report_finish(ctx, all, 0, 0.5, 0.0));
    assert_int_equal(brk_report_partition_count(all), 5);
    /* largest first: 4, 3, 2, 1 and 0 cells */
    assert_true(brk_report_partition(all, 1, BRK_PART_CELLS) == 3.0);
    assert_true(brk_report_partition(all, 1, BRK_PART_TX) == 2.0);
    assert_true(brk_report_partition(all, 2, BRK_PART_CELLS) == 2.0);
    assert_true(brk_report_partition(all, 2, BRK_PART_TX) == 1.0);
    assert_true(brk_report_partition(all, 3, BRK_PART_CELLS) == 1.0);
    assert_true(brk_report_partition(all, 4, BRK_PART_CELLS) == 0.0);
    {
        static const uint16_t sorted[NC] = {1, 3, 2, 1, 4, 2, 65535, 1,
                                            3, 2, 1, 65535};
        assert_memory_equal(brki_report_labels_of(all), sorted,
                            sizeof sorted);
    }
    assert_true(fabs(brk_report_unassigned_fraction(all) - 2.0 / NC) < 1e-15);
    /* a second finish under a higher minimum dissolves all */
    assert_status_ok(ctx, brki_report_finish(ctx, all, 5, 0.5, 0.0));
    assert_int_equal(brk_report_partition_count(all), 0);
    assert_int_equal(brk_report_n_bn(all), BRK_N_BN_UNDEFINED);
    assert_int_equal(brk_report_verdict(all), BRK_VERDICT_NO_MATCH);
    assert_true(isnan(brk_report_t_global(all)));
    assert_true(brk_report_unassigned_fraction(all) == 1.0);
    brk_report_free(all);
}

/* Transforms relative to partition 0, T_0^-1 o T_i, their norms
 * |wrap(theta_i - theta_0)| / pi and T_G, their sum over i >= 1, worked
 * out by hand: T_0 = (0.3 rad, 10, -5), T_1 = (-0.5, 2, 7): a turn of
 * -0.8 rad and a shift of Rot(-0.3) (-8, 12) = (-4.0964494330687735,
 * 13.82819952279799); T_2 turned 2.7 rad from T_0; T_3 at -2.9 rad, -3.2
 * from T_0, which wraps to 2 pi - 3.2. */
static void test_report_relative(void **state)
{
    brk_ctx *ctx = *state;
    brk_report *r = new_report(ctx);
    double n1 = 0.8 / PI, n2 = 2.7 / PI, n3 = (2.0 * PI - 3.2) / PI;
    size_t i;
    add_part(ctx, r, 0.3, 10.0, -5.0, 3);
    add_part(ctx, r, -0.5, 2.0, 7.0, 3);
    add_part(ctx, r, 3.0, 0.0, 0.0, 3);
    add_part(ctx, r, -2.9, 1.0, 1.0, 3);
    assert_true(brk_report_partition(r, 0, BRK_PART_REL_THETA) == 0.0);
    assert_true(brk_report_partition(r, 0, BRK_PART_REL_TX) == 0.0);
    assert_true(brk_report_partition(r, 0, BRK_PART_REL_TY) == 0.0);
    assert_true(brk_report_partition(r, 0, BRK_PART_NORM) == 0.0);
    assert_true(brk_report_partition(r, 0, BRK_PART_THETA) == 0.3);
    assert_true(brk_report_partition(r, 0, BRK_PART_TX) == 10.0);
    assert_true(brk_report_partition(r, 0, BRK_PART_TY) == -5.0);
    assert_true(fabs(brk_report_partition(r, 1, BRK_PART_REL_THETA) + 0.8) <
                1e-12);
    assert_true(fabs(brk_report_partition(r, 1, BRK_PART_REL_TX) +
                     4.0964494330687735) < 1e-12);
    assert_true(fabs(brk_report_partition(r, 1, BRK_PART_REL_TY) -
                     13.82819952279799) < 1e-12);
    assert_true(fabs(brk_report_partition(r, 1, BRK_PART_NORM) - n1) < 1e-12);
    assert_true(fabs(brk_report_partition(r, 2, BRK_PART_REL_THETA) - 2.7) <
                1e-12);
    assert_true(fabs(brk_report_partition(r, 2, BRK_PART_NORM) - n2) < 1e-12);
    assert_true(fabs(brk_report_partition(r, 3, BRK_PART_REL_THETA) -
                     (2.0 * PI - 3.2)) < 1e-12);
    assert_true(fabs(brk_report_partition(r, 3, BRK_PART_NORM) - n3) < 1e-12);
    assert_true(fabs(brk_report_t_global(r) - (n1 + n2 + n3)) < 1e-12);
    /* T_0 o T_rel,i = T_i: a cell mapped by both lands on the same place */
    for (i = 1; i < 4; i++) {
        double t0 = 0.3, x = 7.0, y = -2.0, a, b, u, v;
        double tr = brk_report_partition(r, i, BRK_PART_REL_THETA);
        double ti = brk_report_partition(r, i, BRK_PART_THETA);
        a = cos(tr) * x - sin(tr) * y +
            brk_report_partition(r, i, BRK_PART_REL_TX);
        b = sin(tr) * x + cos(tr) * y +
            brk_report_partition(r, i, BRK_PART_REL_TY);
        u = cos(t0) * a - sin(t0) * b + 10.0;
        v = sin(t0) * a + cos(t0) * b - 5.0;
        assert_true(fabs(u - (cos(ti) * x - sin(ti) * y +
                              brk_report_partition(r, i, BRK_PART_TX))) <
                    1e-9);
        assert_true(fabs(v - (sin(ti) * x + cos(ti) * y +
                              brk_report_partition(r, i, BRK_PART_TY))) <
                    1e-9);
    }
    brk_report_free(r);
}

/* brk_report_labels(): every map cell, 0 where not occupied, row-major by
 * default, column-major, with padded rows; too small an output, negative
 * strides and NULL are refused, and padding is left as it was. */
static void test_report_labels(void **state)
{
    brk_ctx *ctx = *state;
    brk_report *r = new_report(ctx);
    static const uint16_t l[NC] = {1, 2, 1, 2, 1, 65535, 2, 1,
                                   1, 2, 2, 1};
    uint16_t want[W * H], out[64];
    size_t k, x, y, rs = W + 3;
    add_part(ctx, r, 0.0, 0.0, 0.0, 0);
    add_part(ctx, r, 1.0, 0.0, 0.0, 0);
    set_labels(r, l);
    assert_status_ok(ctx, brki_report_finish(ctx, r, 1, 0.5, 0.0));
    memset(want, 0, sizeof want);
    for (k = 0; k < NC; k++)
        want[cells[k]] = l[k];
    memset(out, 0xff, sizeof out);
    assert_status(BRK_OK, brk_report_labels(r, out, W * H, 0, 0));
    assert_memory_equal(out, want, sizeof want);
    assert_int_equal(out[W * H], 0xffff); /* nothing past the end */
    assert_status(BRK_OK, brk_report_labels(r, out, W * H, W, 1));
    assert_memory_equal(out, want, sizeof want);
    /* column-major */
    assert_status(BRK_OK, brk_report_labels(r, out, W * H, 1, H));
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++)
            assert_int_equal(out[x * H + y], want[y * W + x]);
    /* rows of W + 3, the last one ending at its last cell */
    for (k = 0; k < 64; k++)
        out[k] = 7777;
    assert_status(BRK_OK,
                  brk_report_labels(r, out, (H - 1) * rs + W, (ptrdiff_t)rs,
                                    1));
    for (y = 0; y < H; y++)
        for (x = 0; x < rs; x++)
            assert_int_equal(out[y * rs + x],
                             x < W ? want[y * W + x] : 7777);
    assert_int_equal(out[(H - 1) * rs + W], 7777);
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_report_labels(r, out, (H - 1) * rs + W - 1,
                                    (ptrdiff_t)rs, 1));
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_report_labels(r, out, W * H - 1, 0, 0));
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_report_labels(r, out, 64, -(ptrdiff_t)W, 1));
    assert_status(BRK_E_SIZE_MISMATCH,
                  brk_report_labels(r, out, 64, 1, -(ptrdiff_t)H));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_report_labels(r, NULL, 64, 0, 0));
    brk_report_free(r);
}

/* The number after the n-th (from 0) "key": in json, or NAN. */
static double json_number(const char *json, const char *key, int n)
{
    char pat[64];
    const char *p = json;
    snprintf(pat, sizeof pat, "\"%s\": ", key);
    for (;;) {
        p = strstr(p, pat);
        if (!p)
            return NAN;
        p += strlen(pat);
        if (n-- == 0)
            return strtod(p, NULL);
    }
}

static int json_count(const char *json, const char *needle)
{
    int n = 0;
    const char *p = json;
    while ((p = strstr(p, needle)) != NULL) {
        n++;
        p += strlen(needle);
    }
    return n;
}

static char *json_of(const brk_report *r, double res, int times)
{
    size_t n = brk_report_json(r, res, times, NULL, 0);
    char *s = malloc(n + 1);
    assert_non_null(s);
    assert_int_equal(brk_report_json(r, res, times, s, n + 1), n);
    assert_int_equal(strlen(s), n);
    return s;
}

/* The JSON form: the run's figures, each partition (relative transform,
 * norm, score, confidence and absolute transform, in metres as well when
 * the resolution is known) and each round, with times only on request. */
static void test_report_json(void **state)
{
    brk_ctx *ctx = *state;
    brk_report *r = new_report(ctx), *e = new_report(ctx);
    static const uint16_t l[NC] = {1, 1, 1, 1, 1, 65535, 2, 2,
                                   2, 2, 1, 1};
    brki_report_round rd = {0.75, 120.0, 0.5, 0.875, 1.0};
    char *j;
    add_part(ctx, r, 0.3, 10.0, -5.0, 0);
    add_part(ctx, r, -0.5, 2.5, 7.0, 0);
    set_labels(r, l);
    assert_status_ok(ctx, brki_report_add_round(ctx, r, &rd));
    rd.accepted = 0.0;
    rd.time = 0.25;
    assert_status_ok(ctx, brki_report_add_round(ctx, r, &rd));
    assert_status_ok(ctx, brki_report_finish(ctx, r, 1, 0.5, 2.5));

    j = json_of(r, 0.5, 0);
    assert_true(json_number(j, "n_bn", 0) == 1.0);
    assert_true(fabs(json_number(j, "t_global", 0) - 0.8 / PI) < 1e-12);
    assert_true(json_number(j, "unassigned_fraction", 0) == 1.0 / NC);
    assert_true(json_number(j, "occupied_cells", 0) == NC);
    assert_true(json_number(j, "unassigned_cells", 0) == 1.0);
    assert_true(json_number(j, "width", 0) == W);
    assert_true(json_number(j, "height", 0) == H);
    assert_true(json_number(j, "seed", 0) == 42.0);
    assert_true(json_number(j, "resolution", 0) == 0.5);
    assert_non_null(strstr(j, "\"partitions\": ["));
    assert_true(json_number(j, "index", 1) == 1.0);
    assert_true(json_number(j, "cells", 0) == 7.0);
    assert_true(json_number(j, "cells", 1) == 4.0);
    assert_true(json_number(j, "fraction", 1) == 4.0 / NC);
    /* keys in order: relative theta_deg, tx, ty (tx_m, ty_m), then the
     * absolute ones; partition 0 relative to itself is the identity */
    assert_true(json_number(j, "theta_deg", 0) == 0.0);
    assert_true(json_number(j, "tx_m", 0) == 0.0);
    assert_true(fabs(json_number(j, "theta_deg", 1) - 0.3 * 180.0 / PI) <
                1e-9);
    assert_true(fabs(json_number(j, "theta_deg", 2) + 0.8 * 180.0 / PI) <
                1e-9);
    /* Rot(-0.3) (2.5 - 10, 7 + 5) */
    assert_true(fabs(json_number(j, "tx", 2) + 3.61878118850597) < 1e-12);
    assert_true(fabs(json_number(j, "ty_m", 2) - 0.5 * 13.68043941946732) <
                1e-12);
    assert_true(json_number(j, "tx", 3) == 2.5);
    assert_true(json_number(j, "tx_m", 3) == 1.25);
    assert_true(fabs(json_number(j, "norm", 1) - 0.8 / PI) < 1e-12);
    assert_true(json_number(j, "score", 0) == 0.5);
    assert_true(json_number(j, "confidence", 1) == 0.25);
    assert_int_equal(json_count(j, "\"absolute\": {"), 2);
    assert_non_null(strstr(j, "\"rounds\": ["));
    assert_true(json_number(j, "region_cells", 1) == 120.0);
    assert_true(json_number(j, "confidence", 2) == 0.875); /* round 0 */
    assert_int_equal(json_count(j, "\"accepted\": true"), 1);
    assert_int_equal(json_count(j, "\"accepted\": false"), 1);
    assert_null(strstr(j, "time"));
    free(j);

    /* times on request (each round's and the run's); no metres without a
     * resolution */
    j = json_of(r, 0.0, 1);
    assert_int_equal(json_count(j, "\"time_s\": "), 3);
    assert_true(json_number(j, "time_s", 1) == 0.25);
    assert_true(json_number(j, "time_s", 2) == 2.5);
    assert_null(strstr(j, "tx_m"));
    assert_null(strstr(j, "resolution"));
    free(j);

    /* nothing found */
    assert_status_ok(ctx, brki_report_finish(ctx, e, 1, 0.5, 0.0));
    j = json_of(e, 0.05, 0);
    assert_non_null(strstr(j, "\"partitions\": []"));
    assert_non_null(strstr(j, "\"rounds\": []"));
    assert_true(json_number(j, "n_bn", 0) == 0.0);
    assert_true(json_number(j, "unassigned_fraction", 0) == 1.0);
    free(j);
    brk_report_free(e);
    brk_report_free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_report_new, brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_report_add, brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_report_join, brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_report_finish,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_report_relative,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_report_labels,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_report_json, brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
    };
    return cmocka_run_group_tests_name("report", tests, NULL, NULL);
}
