/* test_perturb.c - the generator of broken maps: brk_perturb,
 * brk_perturb_carmen and the brk_scenario ground truth. White-box: reads
 * the absolute transforms of the truth from the scenario struct. */
#define _POSIX_C_SOURCE 200809L
#include "brk_test.h"

#include <math.h>
#include <unistd.h>

#include "perturb.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- fixtures ---------------------------------------------------------- */

static void wall(brk_grid *g, size_t x0, size_t y0, size_t x1, size_t y1)
{
    size_t x, y;
    for (y = y0; y <= y1; y++)
        for (x = x0; x <= x1; x++)
            brk_grid_set(g, x, y, BRK_CELL_OCCUPIED);
}

/* A 140 x 100 floor plan: outer walls, rooms with doors, a few pillars
 * and an unknown margin outside. */
static brk_grid *floor_plan(brk_ctx *ctx)
{
    brk_grid *g = NULL;
    size_t x, y;
    assert_status_ok(ctx, brk_grid_new(ctx, 140, 100, &g));
    for (y = 0; y < 100; y++)
        for (x = 0; x < 140; x++)
            if (x < 3 || y < 3 || x > 136 || y > 96)
                brk_grid_set(g, x, y, BRK_CELL_UNKNOWN);
    wall(g, 3, 3, 136, 4);
    wall(g, 3, 95, 136, 96);
    wall(g, 3, 3, 4, 96);
    wall(g, 135, 3, 136, 96);
    wall(g, 50, 3, 51, 40);    /* room 1, door at y 41..52 */
    wall(g, 50, 53, 51, 96);
    wall(g, 51, 60, 90, 61);   /* room 2, door at x 91..104 */
    wall(g, 105, 60, 136, 61);
    wall(g, 90, 4, 91, 30);
    wall(g, 20, 20, 24, 24);   /* pillars */
    wall(g, 70, 25, 73, 40);
    wall(g, 115, 15, 118, 18);
    wall(g, 20, 70, 35, 72);
    assert_status_ok(ctx, brk_grid_set_resolution(g, 0.05));
    return g;
}

static brk_scenario *run(brk_ctx *ctx, const brk_grid *env)
{
    brk_scenario *sc = NULL;
    assert_status_ok(ctx, brk_perturb(ctx, env, &sc));
    assert_non_null(sc);
    return sc;
}

static uint8_t *cells(const brk_grid *g)
{
    size_t n = brk_grid_width(g) * brk_grid_height(g);
    uint8_t *b = malloc(n);
    assert_non_null(b);
    assert_int_equal(brk_grid_export(g, b, n, 0, 0), BRK_OK);
    return b;
}

static uint16_t *labels(const brk_scenario *sc)
{
    const brk_grid *m = brk_scenario_map(sc);
    size_t n = brk_grid_width(m) * brk_grid_height(m);
    uint16_t *l = malloc(n * sizeof *l);
    assert_non_null(l);
    assert_int_equal(brk_scenario_labels(sc, l, n, 0, 0), BRK_OK);
    return l;
}

static char *json(const brk_scenario *sc)
{
    size_t n = brk_scenario_json(sc, NULL, 0);
    char *s = malloc(n + 1);
    assert_non_null(s);
    assert_int_equal(brk_scenario_json(sc, s, n + 1), n);
    assert_int_equal(strlen(s), n);
    return s;
}

/* Share of the cells labelled `label` that land within one cell of an
 * occupied reference cell under the map -> reference transform t. */
static double landing(const brk_scenario *sc, const uint16_t *l,
                      uint16_t label, double theta, double tx, double ty)
{
    const brk_grid *m = brk_scenario_map(sc), *r = brk_scenario_reference(sc);
    size_t w = brk_grid_width(m), h = brk_grid_height(m), x, y;
    size_t n = 0, good = 0;
    double c = cos(theta), s = sin(theta);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double rx, ry;
            long cx, cy, dx, dy;
            int ok = 0;
            if (l[y * w + x] != label)
                continue;
            n++;
            rx = c * (double)x - s * (double)y + tx;
            ry = s * (double)x + c * (double)y + ty;
            cx = (long)floor(rx + 0.5);
            cy = (long)floor(ry + 0.5);
            for (dy = -1; dy <= 1 && !ok; dy++)
                for (dx = -1; dx <= 1 && !ok; dx++)
                    if (cx + dx >= 0 && cy + dy >= 0 &&
                        brk_grid_get(r, (size_t)(cx + dx), (size_t)(cy + dy)) ==
                            BRK_CELL_OCCUPIED)
                        ok = 1;
            good += ok;
        }
    return n ? (double)good / (double)n : 0.0;
}

/* ---- simulation -------------------------------------------------------- */

static void test_perturb_deterministic(void **state)
{
    brk_ctx *ctx = *state, *ctx2 = NULL;
    brk_grid *env = floor_plan(ctx);
    brk_scenario *a, *b, *c;
    uint8_t *ma, *mb, *mc;
    uint16_t *la, *lb;
    char *ja, *jb;
    size_t n;
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 2));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_SHIFT_MAX, 4));
    a = run(ctx, env);
    /* a fresh context with the same seed and parameters */
    assert_int_equal(brk_ctx_new(&ctx2, 42), BRK_OK);
    assert_status_ok(ctx2, brk_param_set(ctx2, BRK_PARAM_PERTURB_BUMPS, 2));
    assert_status_ok(ctx2,
                     brk_param_set(ctx2, BRK_PARAM_PERTURB_SHIFT_MAX, 4));
    b = run(ctx2, env);
    n = brk_grid_width(brk_scenario_map(a)) *
        brk_grid_height(brk_scenario_map(a));
    assert_int_equal(brk_grid_width(brk_scenario_map(b)),
                     brk_grid_width(brk_scenario_map(a)));
    assert_int_equal(brk_grid_height(brk_scenario_map(b)),
                     brk_grid_height(brk_scenario_map(a)));
    ma = cells(brk_scenario_map(a));
    mb = cells(brk_scenario_map(b));
    assert_memory_equal(ma, mb, n);
    la = labels(a);
    lb = labels(b);
    assert_memory_equal(la, lb, n * sizeof *la);
    ja = json(a);
    jb = json(b);
    assert_string_equal(ja, jb);
    { /* snprintf-style: a short buffer gets a terminated prefix */
        char small[16];
        memset(small, 'x', sizeof small);
        assert_int_equal(brk_scenario_json(a, small, sizeof small),
                         strlen(ja));
        assert_int_equal(small[15], '\0');
        assert_memory_equal(small, ja, 15);
    }
    /* another seed gives another map */
    brk_ctx_seed(ctx2, 43);
    c = run(ctx2, env);
    mc = cells(brk_scenario_map(c));
    assert_true(brk_grid_width(brk_scenario_map(c)) != brk_grid_width(
                    brk_scenario_map(a)) ||
                brk_grid_height(brk_scenario_map(c)) !=
                    brk_grid_height(brk_scenario_map(a)) ||
                memcmp(ma, mc, n) != 0);
    free(ma);
    free(mb);
    free(mc);
    free(la);
    free(lb);
    free(ja);
    free(jb);
    brk_scenario_free(a);
    brk_scenario_free(b);
    brk_scenario_free(c);
    brk_ctx_free(ctx2);
    brk_grid_free(env);
}

static void test_perturb_no_bumps_gives_reference(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *env = floor_plan(ctx);
    brk_scenario *sc;
    const brk_grid *r, *m;
    uint8_t *rc, *mc;
    uint16_t *l;
    size_t i, n, occ = 0;
    uint64_t seed;
    for (seed = 40; seed < 44; seed++) {
        occ = 0;
        brk_ctx_seed(ctx, seed);
        assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 0));
        sc = run(ctx, env);
        r = brk_scenario_reference(sc);
        m = brk_scenario_map(sc);
        assert_int_equal(brk_grid_width(m), brk_grid_width(r));
        assert_int_equal(brk_grid_height(m), brk_grid_height(r));
        assert_int_equal(brk_grid_width(r), brk_grid_width(env));
        n = brk_grid_width(r) * brk_grid_height(r);
        rc = cells(r);
        mc = cells(m);
        assert_memory_equal(rc, mc, n);
        l = labels(sc);
        for (i = 0; i < n; i++) {
            assert_int_equal(l[i], mc[i] == BRK_CELL_OCCUPIED ? 1 : 0);
            occ += mc[i] == BRK_CELL_OCCUPIED;
    }
    /* the scans saw a good part of the walls, and only walls */
    assert_true(occ > 300);
    for (i = 0; i < n; i++)
        if (rc[i] == BRK_CELL_OCCUPIED)
            assert_int_not_equal(
                brk_grid_get(env, i % brk_grid_width(r), i / brk_grid_width(r)),
                BRK_CELL_FREE);
    assert_int_equal(brk_scenario_n_bn(sc), 0);
    assert_int_equal(brk_scenario_partition_count(sc), 1);
    assert_true(brk_scenario_partition(sc, 0, BRK_PART_CELLS) == (double)occ);
    assert_true(brk_scenario_partition(sc, 0, BRK_PART_FRACTION) == 1.0);
    assert_true(brk_scenario_partition(sc, 0, BRK_PART_NORM) == 0.0);
    assert_true(isnan(brk_scenario_partition(sc, 1, BRK_PART_CELLS)));
    assert_true(isnan(brk_scenario_partition(sc, 0, BRK_PART_SCORE)));
    assert_int_equal(sc->n_bumps, 0);
    free(rc);
    free(mc);
    free(l);
    brk_scenario_free(sc);
    }
    brk_grid_free(env);
}

static void test_perturb_labels_cover_map(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *env = floor_plan(ctx);
    brk_scenario *sc;
    const brk_grid *m;
    uint8_t *mc;
    uint16_t *l;
    size_t i, n, k, occ = 0, unassigned = 0, sum = 0;
    double fsum = 0;
    uint64_t seed;
    for (seed = 1; seed <= 3; seed++) {
        brk_ctx_seed(ctx, seed);
        assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 3));
        assert_status_ok(ctx,
                         brk_param_set(ctx, BRK_PARAM_PERTURB_SHIFT_MAX, 5));
        sc = run(ctx, env);
        m = brk_scenario_map(sc);
        n = brk_grid_width(m) * brk_grid_height(m);
        mc = cells(m);
        l = labels(sc);
        occ = unassigned = sum = 0;
        fsum = 0;
        for (i = 0; i < n; i++) {
            int o = mc[i] == BRK_CELL_OCCUPIED;
            occ += o;
            assert_int_equal(l[i] != 0, o);
            if (l[i] == BRK_LABEL_UNASSIGNED)
                unassigned++;
            else if (l[i])
                assert_true(l[i] <= brk_scenario_partition_count(sc));
        }
        for (k = 0; k < brk_scenario_partition_count(sc); k++) {
            double c = brk_scenario_partition(sc, k, BRK_PART_CELLS);
            size_t counted = 0;
            for (i = 0; i < n; i++)
                counted += l[i] == k + 1;
            assert_true(c == (double)counted);
            if (k > 0) /* largest first */
                assert_true(c <= brk_scenario_partition(sc, k - 1,
                                                        BRK_PART_CELLS));
            sum += (size_t)c;
            fsum += brk_scenario_partition(sc, k, BRK_PART_FRACTION);
        }
        assert_int_equal(sum + unassigned, occ);
        assert_int_equal(sc->occupied, occ);
        assert_int_equal(sc->unassigned, unassigned);
        assert_true(fabs(fsum + (double)unassigned / (double)occ - 1.0) <
                    1e-9);
        assert_int_equal(sc->n_bumps, 3);
        assert_true(brk_scenario_n_bn(sc) <= 3);
        assert_int_equal(brk_scenario_n_bn(sc) + 1,
                         brk_scenario_partition_count(sc));
        free(mc);
        free(l);
        brk_scenario_free(sc);
    }
    brk_grid_free(env);
}

static void test_perturb_truth_matches_bump(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *env = floor_plan(ctx);
    brk_scenario *sc;
    uint16_t *l;
    double bump, rel, want;
    size_t k;
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 1));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_SHIFT_MAX, 6));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_THETA_MAX, 120));
    sc = run(ctx, env);
    assert_int_equal(sc->n_bumps, 1);
    assert_int_equal(brk_scenario_partition_count(sc), 2);
    assert_int_equal(brk_scenario_n_bn(sc), 1);
    bump = sc->bumps[0].theta;
    assert_true(fabs(bump) <= 60.0 * M_PI / 180.0 + 1e-12);
    assert_true(sc->bumps[0].shift >= 0 && sc->bumps[0].shift <= 6);
    /* partition 1 is turned against partition 0 by the bump; the sign
     * depends on which of the two segments is larger. */
    rel = brk_scenario_partition(sc, 1, BRK_PART_REL_THETA);
    want = sc->parts[0].first_segment == 1 ? -bump : bump;
    assert_true(fabs(brki_wrap(rel - want)) < 1e-9);
    assert_true(fabs(brk_scenario_partition(sc, 1, BRK_PART_NORM) -
                     fabs(bump) / M_PI) < 1e-9);
    /* the absolute transforms lay every partition onto the reference */
    l = labels(sc);
    for (k = 0; k < 2; k++)
        assert_true(landing(sc, l, (uint16_t)(k + 1), sc->parts[k].theta,
                            sc->parts[k].tx, sc->parts[k].ty) > 0.9);
    /* and the relative transform takes partition 1 to partition 0's
     * frame: composing it with partition 0's lands it too */
    {
        double t0 = sc->parts[0].theta, c = cos(t0), s = sin(t0);
        double rtx = brk_scenario_partition(sc, 1, BRK_PART_REL_TX);
        double rty = brk_scenario_partition(sc, 1, BRK_PART_REL_TY);
        double tx = c * rtx - s * rty + sc->parts[0].tx;
        double ty = s * rtx + c * rty + sc->parts[0].ty;
        assert_true(landing(sc, l, 2, t0 + rel, tx, ty) > 0.9);
        /* while partition 0's transform does not fit partition 1 */
        assert_true(landing(sc, l, 2, t0, sc->parts[0].tx, sc->parts[0].ty) <
                    0.6);
    }
    free(l);
    brk_scenario_free(sc);
    brk_grid_free(env);
}

static void test_perturb_frame_change_is_not_broken(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *env = floor_plan(ctx);
    brk_scenario *sc;
    uint16_t *l;
    const brk_grid *m;
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 0));
    assert_status_ok(ctx,
                     brk_param_set(ctx, BRK_PARAM_PERTURB_FRAME_THETA, 30));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_FRAME_TX, 7));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_FRAME_TY, -4));
    sc = run(ctx, env);
    m = brk_scenario_map(sc);
    assert_int_equal(brk_scenario_n_bn(sc), 0);
    assert_int_equal(brk_scenario_partition_count(sc), 1);
    assert_int_equal(sc->unassigned, 0);
    /* the canvas grew so that the turned map fits */
    assert_true(brk_grid_width(m) > brk_grid_width(env));
    assert_true(brk_grid_height(m) > brk_grid_height(env));
    /* map -> reference turns back by 30 degrees */
    assert_true(fabs(sc->parts[0].theta + 30.0 * M_PI / 180.0) < 1e-9);
    l = labels(sc);
    assert_true(landing(sc, l, 1, sc->parts[0].theta, sc->parts[0].tx,
                        sc->parts[0].ty) > 0.9);
    free(l);
    brk_scenario_free(sc);
    brk_grid_free(env);
}

static void test_perturb_salt_is_unassigned(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *env = floor_plan(ctx);
    brk_scenario *sc0, *sc;
    size_t free0, occ0, occ;
    uint16_t *l;
    size_t i, n, unassigned = 0;
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 0));
    sc0 = run(ctx, env);
    free0 = brk_grid_count(brk_scenario_map(sc0), BRK_CELL_FREE);
    occ0 = brk_grid_count(brk_scenario_map(sc0), BRK_CELL_OCCUPIED);
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_SALT, 0.01));
    sc = run(ctx, env);
    occ = brk_grid_count(brk_scenario_map(sc), BRK_CELL_OCCUPIED);
    assert_int_equal(occ - occ0, (size_t)floor(0.01 * (double)free0 + 0.5));
    n = brk_grid_width(brk_scenario_map(sc)) *
        brk_grid_height(brk_scenario_map(sc));
    l = labels(sc);
    for (i = 0; i < n; i++)
        unassigned += l[i] == BRK_LABEL_UNASSIGNED;
    assert_int_equal(unassigned, occ - occ0);
    assert_int_equal(brk_scenario_n_bn(sc), 0);
    /* the reference keeps no salt */
    assert_int_equal(brk_grid_count(brk_scenario_reference(sc),
                                    BRK_CELL_OCCUPIED),
                     occ0);
    free(l);
    brk_scenario_free(sc0);
    brk_scenario_free(sc);
    brk_grid_free(env);
}

static void test_perturb_probability_mode(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *env = floor_plan(ctx);
    brk_scenario *sc;
    char *j;
    size_t i;
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_PB, 0.1));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 0));
    sc = run(ctx, env);
    assert_true(sc->n_bumps > 0);
    for (i = 1; i < sc->n_bumps; i++)
        assert_true(sc->bumps[i].pose > sc->bumps[i - 1].pose);
    assert_true(brk_scenario_n_bn(sc) <= sc->n_bumps);
    j = json(sc);
    assert_non_null(strstr(j, "\"n_bn\": "));
    assert_non_null(strstr(j, "\"bumps\": ["));
    assert_non_null(strstr(j, "\"pb\": 0.1"));
    free(j);
    brk_scenario_free(sc);
    brk_grid_free(env);
}

static void test_perturb_errors(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *env = floor_plan(ctx), *solid = NULL;
    brk_scenario *sc = (brk_scenario *)&sc;
    size_t x, y;
    assert_int_equal(brk_perturb(ctx, NULL, &sc), BRK_E_INVALID_ARGUMENT);
    assert_null(sc);
    assert_int_equal(brk_perturb(ctx, env, NULL), BRK_E_INVALID_ARGUMENT);
    assert_int_equal(brk_perturb(NULL, env, &sc), BRK_E_INVALID_ARGUMENT);
    /* nowhere to drive */
    assert_status_ok(ctx, brk_grid_new(ctx, 30, 30, &solid));
    for (y = 0; y < 30; y++)
        for (x = 0; x < 30; x++)
            brk_grid_set(solid, x, y, BRK_CELL_OCCUPIED);
    assert_int_equal(brk_perturb(ctx, solid, &sc), BRK_E_EMPTY);
    assert_null(sc);
    assert_non_null(strstr(brk_ctx_last_error(ctx), "free space"));
    /* more bumps than poses */
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_STEP, 1e5));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 5));
    assert_int_equal(brk_perturb(ctx, env, &sc), BRK_E_OUT_OF_RANGE);
    assert_null(sc);
    /* a canvas past max_cells */
    brk_param_reset(ctx);
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_FRAME_TX, 1e5));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_MAX_CELLS, 1e6));
    assert_int_equal(brk_perturb(ctx, env, &sc), BRK_E_TOO_LARGE);
    assert_null(sc);
    /* getters on NULL */
    assert_null(brk_scenario_map(NULL));
    assert_int_equal(brk_scenario_n_bn(NULL), 0);
    assert_true(isnan(brk_scenario_partition(NULL, 0, BRK_PART_CELLS)));
    brk_scenario_free(NULL);
    brk_grid_free(solid);
    brk_grid_free(env);
}

static void test_perturb_labels_strides(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *env = floor_plan(ctx);
    brk_scenario *sc = run(ctx, env);
    size_t w = brk_grid_width(brk_scenario_map(sc));
    size_t h = brk_grid_height(brk_scenario_map(sc)), x, y;
    uint16_t *rm = labels(sc), *cm = malloc(w * h * sizeof *cm);
    assert_non_null(cm);
    /* column-major (MATLAB) */
    assert_int_equal(
        brk_scenario_labels(sc, cm, w * h, 1, (ptrdiff_t)h), BRK_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            assert_int_equal(cm[x * h + y], rm[y * w + x]);
    assert_int_equal(brk_scenario_labels(sc, cm, w * h - 1, 0, 0),
                     BRK_E_SIZE_MISMATCH);
    free(rm);
    free(cm);
    brk_scenario_free(sc);
    brk_grid_free(env);
}

/* ---- CARMEN logs ------------------------------------------------------- */

static void test_perturb_carmen_room(void **state)
{
    brk_ctx *ctx = *state;
    char path[4096];
    brk_scenario *sc = NULL;
    const brk_grid *r;
    size_t x, y, minx = (size_t)-1, maxx = 0, miny = (size_t)-1, maxy = 0;
    uint8_t *rc, *mc;
    snprintf(path, sizeof path, "%s/perturb_room.log", brk_test_data());
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 0));
    assert_status_ok(ctx, brk_perturb_carmen(ctx, path, 0.1, &sc));
    assert_int_equal(sc->n_poses, 6);
    r = brk_scenario_reference(sc);
    assert_true(brk_grid_resolution(r) == 0.1);
    for (y = 0; y < brk_grid_height(r); y++)
        for (x = 0; x < brk_grid_width(r); x++)
            if (brk_grid_get(r, x, y) == BRK_CELL_OCCUPIED) {
                if (x < minx) minx = x;
                if (x > maxx) maxx = x;
                if (y < miny) miny = y;
                if (y > maxy) maxy = y;
            }
    /* the room is 6 m x 4 m: 60 x 40 cells between the wall centres */
    assert_true(maxx - minx >= 58 && maxx - minx <= 62);
    assert_true(maxy - miny >= 38 && maxy - miny <= 42);
    rc = cells(r);
    mc = cells(brk_scenario_map(sc));
    assert_int_equal(brk_grid_width(brk_scenario_map(sc)), brk_grid_width(r));
    assert_memory_equal(rc, mc, brk_grid_width(r) * brk_grid_height(r));
    assert_int_equal(brk_scenario_n_bn(sc), 0);
    free(rc);
    free(mc);
    brk_scenario_free(sc);
    /* with a bump the map breaks, and the same seed repeats it */
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 1));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_MIN_PARTITION, 0));
    assert_status_ok(ctx,
                     brk_param_set(ctx, BRK_PARAM_MIN_PARTITION_CELLS, 1));
    assert_status_ok(ctx, brk_perturb_carmen(ctx, path, 0.1, &sc));
    assert_int_equal(sc->n_bumps, 1);
    assert_true(sc->bumps[0].pose >= 1 && sc->bumps[0].pose <= 5);
    assert_int_equal(brk_scenario_n_bn(sc), 1);
    brk_scenario_free(sc);
}

static void write_file(const char *path, const char *text, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

static void expect_carmen(brk_ctx *ctx, const char *text, size_t n,
                          brk_status want, const char *msg_part)
{
    char path[] = "/tmp/brk-test-perturb-XXXXXX";
    brk_scenario *sc = (brk_scenario *)&sc;
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    write_file(path, text, n);
    assert_int_equal(brk_perturb_carmen(ctx, path, 0.1, &sc), want);
    assert_null(sc);
    if (msg_part && !strstr(brk_ctx_last_error(ctx), msg_part))
        fail_msg("'%s' lacks '%s'", brk_ctx_last_error(ctx), msg_part);
    assert_non_null(strstr(brk_ctx_last_error(ctx), path));
    remove(path);
}

#define T(s) s, sizeof s - 1

static void test_perturb_carmen_malformed(void **state)
{
    brk_ctx *ctx = *state;
    brk_scenario *sc = (brk_scenario *)&sc;
    expect_carmen(ctx,
                  T("# comment\nFLASER 3 1.0 2.0\n"),
                  BRK_E_FORMAT, ":2:");
    expect_carmen(ctx,
                  T("FLASER 3 1 1 1 0 0 0 0 0 0 1 h 1\n"
                    "FLASER 3 1 x 1 0 0 0 0 0 0 1 h 1\n"),
                  BRK_E_FORMAT, ":2:");
    expect_carmen(ctx, T("FLASER 99999999999999999999999 1 2 3\n"),
                  BRK_E_FORMAT, "refused");
    expect_carmen(ctx, T("FLASER 1000000 1 2 3\n"), BRK_E_FORMAT,
                  "refused");
    expect_carmen(ctx, T("FLASER -3 1 1 1 0 0 0 0 0 0\n"), BRK_E_FORMAT,
                  ":1:");
    expect_carmen(ctx, T("FLASER 0 0 0 0 0 0 0\n"), BRK_E_FORMAT, ":1:");
    expect_carmen(ctx, T("FLASER 2 1 nan 0 0 0 0 0 0\n"), BRK_E_FORMAT,
                  ":1:");
    expect_carmen(ctx, T("ODOM 1 2 3 0 0 0 0 h 0\n"), BRK_E_FORMAT,
                  "no FLASER");
    expect_carmen(ctx, T(""), BRK_E_FORMAT, "no FLASER");
    expect_carmen(ctx, T("\x1f\x8b\x08\x00 compressed"),
                  BRK_E_NOT_SUPPORTED, "gzip");
    expect_carmen(ctx, T("FLASER 2 1 1\0 0 0 0 0 0 0\n"), BRK_E_FORMAT,
                  "NUL");
    assert_int_equal(brk_perturb_carmen(ctx, "/nonexistent/x.log", 0.1, &sc),
                     BRK_E_IO);
    assert_null(sc);
    assert_int_equal(brk_perturb_carmen(ctx, "/nonexistent/x.log", 0, &sc),
                     BRK_E_OUT_OF_RANGE);
    assert_int_equal(brk_perturb_carmen(ctx, NULL, 0.1, &sc),
                     BRK_E_INVALID_ARGUMENT);
}

static void test_perturb_carmen_real_log(void **state)
{
    brk_ctx *ctx = *state;
    const char *maps = brk_test_shared_maps();
    char gz[4200], cmd[8500], path[] = "/tmp/brk-test-orebro-XXXXXX";
    brk_scenario *sc = NULL;
    uint8_t *rc, *mc;
    size_t n;
    FILE *f;
    int fd;
    if (!maps) {
        skip();
        return;
    }
    snprintf(gz, sizeof gz,
             "%s/../logs/orebro-corrected/orebro-corrected.log.gz", maps);
    f = fopen(gz, "rb");
    if (!f) {
        skip();
        return;
    }
    fclose(f);
    fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    snprintf(cmd, sizeof cmd, "gzip -dc '%s' > '%s'", gz, path);
    if (system(cmd) != 0) {
        remove(path);
        skip();
        return;
    }
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 0));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_RANGE, 150));
    assert_status_ok(ctx, brk_perturb_carmen(ctx, path, 0.1, &sc));
    assert_true(sc->n_poses > 100);
    n = brk_grid_width(brk_scenario_reference(sc)) *
        brk_grid_height(brk_scenario_reference(sc));
    rc = cells(brk_scenario_reference(sc));
    mc = cells(brk_scenario_map(sc));
    assert_memory_equal(rc, mc, n);
    assert_true(brk_grid_count(brk_scenario_reference(sc),
                               BRK_CELL_OCCUPIED) > 1000);
    free(rc);
    free(mc);
    brk_scenario_free(sc);
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 2));
    assert_status_ok(ctx, brk_perturb_carmen(ctx, path, 0.1, &sc));
    assert_true(brk_scenario_n_bn(sc) >= 1 && brk_scenario_n_bn(sc) <= 2);
    brk_scenario_free(sc);
    remove(path);
}


/* ---- allocation failures ----------------------------------------------- */

typedef struct budget {
    long left; /* allocations still granted; < 0 = unlimited */
    long live;
} budget;

static void *b_malloc(void *ud, size_t n)
{
    budget *b = ud;
    void *p;
    if (b->left == 0)
        return NULL;
    if (b->left > 0)
        b->left--;
    p = malloc(n ? n : 1);
    if (p)
        b->live++;
    return p;
}

static void *b_realloc(void *ud, void *p, size_t n)
{
    budget *b = ud;
    void *q;
    if (b->left == 0)
        return NULL;
    if (b->left > 0)
        b->left--;
    q = realloc(p, n ? n : 1);
    if (q && !p)
        b->live++;
    return q;
}

static void b_free(void *ud, void *p)
{
    budget *b = ud;
    if (p)
        b->live--;
    free(p);
}

/* Every allocation that can fail fails once: a clean status, no scenario,
 * nothing left allocated. */
static void test_perturb_out_of_memory(void **state)
{
    budget b;
    brk_allocator a;
    brk_ctx *ctx = NULL;
    brk_grid *env = NULL;
    brk_scenario *sc = NULL;
    char path[4096];
    long k;
    int pass, done;
    size_t x, y;
    (void)state;
    a.malloc_fn = b_malloc;
    a.realloc_fn = b_realloc;
    a.free_fn = b_free;
    a.userdata = &b;
    snprintf(path, sizeof path, "%s/perturb_room.log", brk_test_data());
    for (pass = 0; pass < 2; pass++) {
        for (k = 0, done = 0; !done && k < 5000; k++) {
            brk_status st;
            b.left = -1;
            b.live = 0;
            assert_int_equal(brk_ctx_new_with_allocator(&ctx, 3, &a), BRK_OK);
            assert_int_equal(brk_param_set(ctx, BRK_PARAM_PERTURB_BUMPS, 2),
                             BRK_OK);
            assert_int_equal(brk_param_set(ctx, BRK_PARAM_PERTURB_SALT, 0.01),
                             BRK_OK);
            assert_int_equal(brk_grid_new(ctx, 48, 36, &env), BRK_OK);
            for (y = 0; y < 36; y++)
                for (x = 0; x < 48; x++)
                    if (x < 2 || y < 2 || x > 45 || y > 33 ||
                        (x == 20 && y < 24))
                        brk_grid_set(env, x, y, BRK_CELL_OCCUPIED);
            b.left = k;
            sc = (brk_scenario *)&sc;
            st = pass == 0 ? brk_perturb(ctx, env, &sc)
                           : brk_perturb_carmen(ctx, path, 0.1, &sc);
            b.left = -1;
            if (st == BRK_OK) {
                assert_non_null(sc);
                done = 1;
            } else {
                assert_int_equal(st, BRK_E_NO_MEMORY);
                assert_null(sc);
            }
            brk_scenario_free(sc == (brk_scenario *)&sc ? NULL : sc);
            brk_grid_free(env);
            brk_ctx_free(ctx);
            assert_int_equal(b.live, 0);
        }
        assert_true(done);
        assert_true(k > 5);
    }
}

#define T_(f) \
    cmocka_unit_test_setup_teardown(f, brk_test_ctx_setup, \
                                    brk_test_ctx_teardown)

int main(void)
{
    const struct CMUnitTest tests[] = {
        T_(test_perturb_deterministic),
        T_(test_perturb_no_bumps_gives_reference),
        T_(test_perturb_labels_cover_map),
        T_(test_perturb_truth_matches_bump),
        T_(test_perturb_frame_change_is_not_broken),
        T_(test_perturb_salt_is_unassigned),
        T_(test_perturb_probability_mode),
        T_(test_perturb_errors),
        T_(test_perturb_labels_strides),
        T_(test_perturb_carmen_room),
        T_(test_perturb_carmen_malformed),
        T_(test_perturb_carmen_real_log),
        T_(test_perturb_out_of_memory),
    };
    return cmocka_run_group_tests_name("perturb", tests, NULL, NULL);
}
