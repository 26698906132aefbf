/* test_params.c - the parameter table: names, bounds, defaults, checks. */
#include "brk_test.h"

#include <math.h>

/* Every parameter of brk.h, in enum order, with its name. */
static const struct {
    brk_param id;
    const char *name;
} all_params[] = {
    {BRK_PARAM_MAX_CELLS, "max_cells"},
    {BRK_PARAM_OCCUPIED_THRESH, "occupied_thresh"},
    {BRK_PARAM_FREE_THRESH, "free_thresh"},
    {BRK_PARAM_WALLS, "walls"},
    {BRK_PARAM_C_LOCK, "c_lock"},
    {BRK_PARAM_DIST_MAX, "dist_max"},
    {BRK_PARAM_ARW_ITERATIONS, "arw_iterations"},
    {BRK_PARAM_ARW_RESTARTS, "arw_restarts"},
    {BRK_PARAM_ARW_HISTORY, "arw_history"},
    {BRK_PARAM_ANGLE_STEP, "angle_step"},
    {BRK_PARAM_LEVELS, "levels"},
    {BRK_PARAM_HYPOTHESES, "hypotheses"},
    {BRK_PARAM_MIN_CONFIDENCE, "min_confidence"},
    {BRK_PARAM_MIN_OVERLAP, "min_overlap"},
    {BRK_PARAM_MAX_EVALUATIONS, "max_evaluations"},
    {BRK_PARAM_ANGLE_RANGE, "angle_range"},
    {BRK_PARAM_SHIFT_RANGE, "shift_range"},
    {BRK_PARAM_SCALE_RANGE, "scale_range"},
    {BRK_PARAM_MIN_PARTITION, "min_partition"},
    {BRK_PARAM_MIN_PARTITION_CELLS, "min_partition_cells"},
    {BRK_PARAM_MAX_PARTITIONS, "max_partitions"},
    {BRK_PARAM_EXPLAINED_WEIGHT, "explained_weight"},
    {BRK_PARAM_MASK_DIST, "mask_dist"},
    {BRK_PARAM_DIRECTION_TOL, "direction_tol"},
    {BRK_PARAM_MAX_CONFLICT, "max_conflict"},
    {BRK_PARAM_MAX_CHANCE, "max_chance"},
    {BRK_PARAM_MIN_EXPLAINED, "min_explained"},
    {BRK_PARAM_PERTURB_BUMPS, "bumps"},
    {BRK_PARAM_PERTURB_PB, "pb"},
    {BRK_PARAM_PERTURB_THETA_MAX, "theta_max"},
    {BRK_PARAM_PERTURB_SHIFT_MAX, "shift_max"},
    {BRK_PARAM_PERTURB_RANGE, "range"},
    {BRK_PARAM_PERTURB_BEAMS, "beams"},
    {BRK_PARAM_PERTURB_STEP, "step"},
    {BRK_PARAM_PERTURB_FRAME_THETA, "frame_theta"},
    {BRK_PARAM_PERTURB_FRAME_TX, "frame_tx"},
    {BRK_PARAM_PERTURB_FRAME_TY, "frame_ty"},
    {BRK_PARAM_PERTURB_SALT, "salt"},
};
#define NPARAMS (sizeof all_params / sizeof all_params[0])

static double get(brk_ctx *ctx, brk_param p)
{
    double v = NAN;
    assert_status_ok(ctx, brk_param_get(ctx, p, &v));
    return v;
}

/* brk_param_at lists exactly the parameters of brk.h, in enum order. */
static void test_params_listing_matches_header(void **state)
{
    size_t i;
    brk_param p;
    (void)state;
    for (i = 0; i < NPARAMS; i++) {
        assert_status(BRK_OK, brk_param_at(i, &p));
        assert_int_equal(p, all_params[i].id);
    }
    assert_status(BRK_E_OUT_OF_RANGE, brk_param_at(NPARAMS, &p));
    assert_status(BRK_E_OUT_OF_RANGE, brk_param_at((size_t)-1, &p));
    assert_status(BRK_E_INVALID_ARGUMENT, brk_param_at(0, NULL));
}

static void test_params_name_round_trip(void **state)
{
    brk_ctx *ctx = *state;
    size_t i;
    for (i = 0; i < NPARAMS; i++) {
        brk_param p;
        double a, b;
        const char *d = brk_param_description(all_params[i].id);
        assert_string_equal(brk_param_name(all_params[i].id),
                            all_params[i].name);
        assert_status(BRK_OK, brk_param_from_name(all_params[i].name, &p));
        assert_int_equal(p, all_params[i].id);
        assert_non_null(d);
        assert_true(strlen(d) > 10);
        /* get by name and by id agree */
        assert_status_ok(ctx, brk_param_get_by_name(ctx, all_params[i].name,
                                                    &a));
        assert_status_ok(ctx, brk_param_get(ctx, all_params[i].id, &b));
        assert_true(a == b);
    }
}

/* Defaults lie within the bounds, are integral for integer parameters,
 * and a fresh context starts at them. */
static void test_params_defaults_within_bounds(void **state)
{
    brk_ctx *ctx = *state;
    size_t i;
    for (i = 0; i < NPARAMS; i++) {
        brk_bounds b;
        double def;
        assert_status(BRK_OK, brk_param_bounds(all_params[i].id, &b, &def));
        assert_true(b.lower <= b.upper);
        assert_true(def >= b.lower && def <= b.upper);
        if (brk_param_is_integer(all_params[i].id))
            assert_true(def == floor(def));
        assert_true(get(ctx, all_params[i].id) == def);
        /* either output may be NULL */
        assert_status(BRK_OK, brk_param_bounds(all_params[i].id, NULL, NULL));
    }
}

/* The bounds themselves are accepted, through both setters. */
static void test_params_accept_bounds(void **state)
{
    brk_ctx *ctx = *state;
    size_t i;
    for (i = 0; i < NPARAMS; i++) {
        brk_param p = all_params[i].id;
        brk_bounds b;
        double def;
        brk_param_bounds(p, &b, &def);
        assert_status_ok(ctx, brk_param_set(ctx, p, b.lower));
        assert_true(get(ctx, p) == b.lower);
        assert_status_ok(ctx,
                         brk_param_set_by_name(ctx, all_params[i].name,
                                               b.upper));
        assert_true(get(ctx, p) == b.upper);
        assert_status_ok(ctx, brk_param_set(ctx, p, def));
    }
}

/* NaN, values past either bound, infinities and fractions for integer
 * parameters are rejected with OUT_OF_RANGE, leave the value unchanged
 * and name the parameter in the message. */
static void test_params_reject_bad_values(void **state)
{
    brk_ctx *ctx = *state;
    size_t i;
    for (i = 0; i < NPARAMS; i++) {
        brk_param p = all_params[i].id;
        brk_bounds b;
        double def, bad[5];
        int k, nbad = 0;
        brk_param_bounds(p, &b, &def);
        bad[nbad++] = NAN;
        bad[nbad++] = b.lower - fmax(1.0, fabs(b.lower) * 1e-3);
        bad[nbad++] = b.upper + fmax(1.0, fabs(b.upper) * 1e-3);
        bad[nbad++] = -INFINITY;
        if (brk_param_is_integer(p))
            bad[nbad++] = (b.lower + 1.5 <= b.upper) ? b.lower + 0.5
                                                     : b.lower - 0.5;
        for (k = 0; k < nbad; k++) {
            brk_ctx_seed(ctx, 42); /* a call that leaves the error alone */
            assert_status(BRK_E_OUT_OF_RANGE, brk_param_set(ctx, p, bad[k]));
            assert_true(get(ctx, p) == def);
            assert_non_null(strstr(brk_ctx_last_error(ctx),
                                   all_params[i].name));
            assert_status(BRK_E_OUT_OF_RANGE,
                          brk_param_set_by_name(ctx, all_params[i].name,
                                                bad[k]));
            assert_true(get(ctx, p) == def);
        }
    }
}

static void test_params_integer_flags(void **state)
{
    (void)state;
    assert_int_equal(brk_param_is_integer(BRK_PARAM_MAX_CELLS), 1);
    assert_int_equal(brk_param_is_integer(BRK_PARAM_ARW_ITERATIONS), 1);
    assert_int_equal(brk_param_is_integer(BRK_PARAM_PERTURB_BEAMS), 1);
    assert_int_equal(brk_param_is_integer(BRK_PARAM_C_LOCK), 0);
    assert_int_equal(brk_param_is_integer(BRK_PARAM_MIN_PARTITION), 0);
    assert_int_equal(brk_param_is_integer((brk_param)12345), 0);
}

static void test_params_unknown(void **state)
{
    brk_ctx *ctx = *state;
    brk_param p = BRK_PARAM_C_LOCK;
    brk_bounds b;
    double v = 3.0;
    static const char *names[] = {"", "C_LOCK", "c_lock ", "nope",
                                  "max_cells=1"};
    size_t i;
    assert_status(BRK_E_UNKNOWN_PARAM,
                  brk_param_set(ctx, (brk_param)12345, 1.0));
    assert_true(brk_ctx_last_error(ctx)[0] != '\0');
    assert_status(BRK_E_UNKNOWN_PARAM,
                  brk_param_get(ctx, (brk_param)0, &v));
    assert_true(v == 3.0);
    assert_status(BRK_E_UNKNOWN_PARAM,
                  brk_param_bounds((brk_param)99, &b, NULL));
    assert_null(brk_param_name((brk_param)99));
    assert_null(brk_param_description((brk_param)99));
    for (i = 0; i < sizeof names / sizeof names[0]; i++) {
        assert_status(BRK_E_UNKNOWN_PARAM, brk_param_from_name(names[i], &p));
        assert_int_equal(p, BRK_PARAM_C_LOCK);
        assert_status(BRK_E_UNKNOWN_PARAM,
                      brk_param_set_by_name(ctx, names[i], 1.0));
        assert_status(BRK_E_UNKNOWN_PARAM,
                      brk_param_get_by_name(ctx, names[i], &v));
    }
    assert_non_null(strstr(brk_ctx_last_error(ctx), "max_cells=1"));
    assert_status(BRK_E_UNKNOWN_PARAM, brk_param_from_name(NULL, &p));
}

static void test_params_null_arguments(void **state)
{
    brk_ctx *ctx = *state;
    double v;
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_param_set(NULL, BRK_PARAM_C_LOCK, 1.0));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_param_get(NULL, BRK_PARAM_C_LOCK, &v));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_param_get(ctx, BRK_PARAM_C_LOCK, NULL));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_param_set_by_name(NULL, "c_lock", 1.0));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_param_set_by_name(ctx, NULL, 1.0));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_param_get_by_name(ctx, "c_lock", NULL));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_param_from_name("c_lock", NULL));
    brk_param_reset(NULL);
}

static void test_params_reset(void **state)
{
    brk_ctx *ctx = *state;
    size_t i;
    for (i = 0; i < NPARAMS; i++) {
        brk_bounds b;
        brk_param_bounds(all_params[i].id, &b, NULL);
        assert_status_ok(ctx, brk_param_set(ctx, all_params[i].id,
                                            b.upper));
    }
    brk_param_reset(ctx);
    for (i = 0; i < NPARAMS; i++) {
        double def;
        brk_param_bounds(all_params[i].id, NULL, &def);
        assert_true(get(ctx, all_params[i].id) == def);
    }
}

/* The seed is not a parameter: reset leaves it alone. */
static void test_params_reset_keeps_seed(void **state)
{
    brk_ctx *ctx = *state;
    brk_ctx_seed(ctx, 1234);
    brk_param_reset(ctx);
    assert_int_equal(brk_ctx_get_seed(ctx), 1234);
    brk_ctx_seed(ctx, 42);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_params_listing_matches_header),
        cmocka_unit_test(test_params_name_round_trip),
        cmocka_unit_test(test_params_defaults_within_bounds),
        cmocka_unit_test(test_params_accept_bounds),
        cmocka_unit_test(test_params_reject_bad_values),
        cmocka_unit_test(test_params_integer_flags),
        cmocka_unit_test(test_params_unknown),
        cmocka_unit_test(test_params_null_arguments),
        cmocka_unit_test(test_params_reset),
        cmocka_unit_test(test_params_reset_keeps_seed),
    };
    return cmocka_run_group_tests_name("params", tests, brk_test_ctx_setup,
                                       brk_test_ctx_teardown);
}
