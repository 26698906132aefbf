/* test_abi.c - the ABI as a client sees it: only <brk.h>, linked against
 * the SHARED library (both builds make sure of that). The version macros
 * must equal the run-time values, and every exported function must resolve
 * and be callable. Keep the list of functions in step with src/libbrk.map
 * (scripts/check-exports.sh checks the map against brk.h). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <brk.h>

static void test_abi_version_macros_match_runtime(void **state)
{
    char buf[32];
    (void)state;
    assert_int_equal(brk_version_number(), BRK_VERSION_NUMBER);
    assert_string_equal(brk_version_string(), BRK_VERSION_STRING);
    snprintf(buf, sizeof buf, "%d.%d.%d", BRK_VERSION_MAJOR,
             BRK_VERSION_MINOR, BRK_VERSION_PATCH);
    assert_string_equal(brk_version_string(), buf);
    assert_int_equal(BRK_VERSION_NUMBER, BRK_VERSION_MAJOR * 10000 +
                                             BRK_VERSION_MINOR * 100 +
                                             BRK_VERSION_PATCH);
    /* A client built against major M runs with libbrk.so.M only. */
    assert_int_equal(brk_version_number() / 10000, BRK_VERSION_MAJOR);
}

/* Frozen structs keep their layout. */
static void test_abi_frozen_structs(void **state)
{
    (void)state;
    assert_int_equal(sizeof(brk_pose2), 3 * sizeof(double));
    assert_int_equal(offsetof(brk_pose2, theta), 0);
    assert_int_equal(offsetof(brk_pose2, tx), sizeof(double));
    assert_int_equal(offsetof(brk_pose2, ty), 2 * sizeof(double));
    assert_int_equal(sizeof(brk_bounds), 2 * sizeof(double));
    assert_int_equal(offsetof(brk_allocator, malloc_fn), 0);
    assert_int_equal(offsetof(brk_allocator, userdata), 3 * sizeof(void *));
    assert_int_equal(BRK_OK, 0);
    assert_int_equal(BRK_E_RESOLUTION, 13);
    assert_int_equal(BRK_PARAM_MAX_CELLS, 100);
    assert_int_equal(BRK_PARAM_PERTURB_SALT, 410);
    assert_int_equal(BRK_LABEL_UNASSIGNED, 65535);
}

static void test_abi_status_and_features(void **state)
{
    (void)state;
    assert_non_null(brk_strerror(BRK_E_IO));
    assert_non_null(brk_strerror((brk_status)777));
    assert_string_equal(brk_status_name(BRK_E_IO), "io");
    assert_string_equal(brk_status_name((brk_status)777), "unknown");
    assert_true(brk_has_feature(BRK_FEATURE_PNG) == 0 ||
                brk_has_feature(BRK_FEATURE_PNG) == 1);
    assert_int_equal(brk_has_feature((brk_feature)777), 0);
}

static void *my_malloc(void *ud, size_t n)
{
    ++*(int *)ud;
    return malloc(n);
}
static void *my_realloc(void *ud, void *p, size_t n)
{
    (void)ud;
    return realloc(p, n);
}
static void my_free(void *ud, void *p)
{
    (void)ud;
    free(p);
}
static void my_log(void *ud, brk_log_level level, const char *msg)
{
    (void)ud;
    (void)level;
    (void)msg;
}

static void test_abi_context_and_params(void **state)
{
    brk_ctx *ctx = NULL;
    brk_allocator a;
    brk_param p;
    brk_bounds b;
    double v, def;
    int count = 0;
    size_t i;
    (void)state;
    a.malloc_fn = my_malloc;
    a.realloc_fn = my_realloc;
    a.free_fn = my_free;
    a.userdata = &count;
    assert_int_equal(brk_ctx_new_with_allocator(&ctx, 5, &a), BRK_OK);
    assert_true(count > 0);
    brk_ctx_free(ctx);
    assert_int_equal(brk_ctx_new(&ctx, 9), BRK_OK);
    assert_int_equal(brk_ctx_get_seed(ctx), 9);
    brk_ctx_seed(ctx, 10);
    assert_int_equal(brk_ctx_get_seed(ctx), 10);
    brk_ctx_set_log(ctx, my_log, NULL);
    assert_string_equal(brk_ctx_last_error(ctx), "");
    for (i = 0; brk_param_at(i, &p) == BRK_OK; i++) {
        assert_non_null(brk_param_name(p));
        assert_non_null(brk_param_description(p));
        assert_int_equal(brk_param_bounds(p, &b, &def), BRK_OK);
        assert_int_equal(brk_param_get(ctx, p, &v), BRK_OK);
        assert_true(v == def);
        (void)brk_param_is_integer(p);
    }
    assert_true(i >= 33);
    assert_int_equal(brk_param_from_name("c_lock", &p), BRK_OK);
    assert_int_equal(brk_param_set(ctx, p, 2.0), BRK_OK);
    assert_int_equal(brk_param_set_by_name(ctx, "c_lock", 3.0), BRK_OK);
    assert_int_equal(brk_param_get_by_name(ctx, "c_lock", &v), BRK_OK);
    assert_true(v == 3.0);
    brk_param_reset(ctx);
    assert_int_equal(brk_param_get(ctx, BRK_PARAM_C_LOCK, &v), BRK_OK);
    assert_true(v == 1.0);
    brk_ctx_free(ctx);
}

/* Every free function accepts NULL. */
static void test_abi_free_null(void **state)
{
    (void)state;
    brk_ctx_free(NULL);
    brk_grid_free(NULL);
    brk_registration_free(NULL);
    brk_report_free(NULL);
    brk_scenario_free(NULL);
}

/* A small room: two walls that give the registration something to lock. */
static brk_grid *room(brk_ctx *ctx)
{
    brk_grid *g = NULL;
    size_t i;
    assert_int_equal(brk_grid_new(ctx, 40, 30, &g), BRK_OK);
    for (i = 2; i < 38; i++) {
        brk_grid_set(g, i, 2, BRK_CELL_OCCUPIED);
        brk_grid_set(g, i, 27, BRK_CELL_OCCUPIED);
    }
    for (i = 2; i < 28; i++) {
        brk_grid_set(g, 2, i, BRK_CELL_OCCUPIED);
        brk_grid_set(g, 37, i, BRK_CELL_OCCUPIED);
    }
    for (i = 10; i < 20; i++)
        brk_grid_set(g, 15, i, BRK_CELL_OCCUPIED);
    return g;
}

static void test_abi_grid_functions(void **state)
{
    brk_ctx *ctx = NULL;
    brk_grid *g, *c = NULL, *t = NULL, *w = NULL, *r = NULL;
    uint8_t cells[40 * 30], raw[6] = {0, 1, 0, 1, 1, 0};
    uint32_t dt[40 * 30];
    double x, y, yaw;
    brk_pose2 id = {0.0, 0.0, 0.0};
    (void)state;
    assert_int_equal(brk_ctx_new(&ctx, 1), BRK_OK);
    g = room(ctx);
    assert_int_equal(brk_grid_width(g), 40);
    assert_int_equal(brk_grid_height(g), 30);
    assert_true(brk_grid_count(g, BRK_CELL_OCCUPIED) > 100);
    assert_int_equal(brk_grid_get(g, 2, 2), BRK_CELL_OCCUPIED);
    assert_int_equal(brk_grid_get(g, 1000, 2), -1);
    assert_int_equal(brk_grid_set_resolution(g, 0.05), BRK_OK);
    assert_true(brk_grid_resolution(g) == 0.05);
    assert_int_equal(brk_grid_set_origin(g, 1.0, 2.0, 0.0), BRK_OK);
    brk_grid_origin(g, &x, &y, &yaw);
    assert_true(x == 1.0 && y == 2.0 && yaw == 0.0);
    assert_int_equal(brk_grid_export(g, cells, sizeof cells, 0, 0), BRK_OK);
    assert_int_equal(cells[2 * 40 + 2], BRK_CELL_OCCUPIED);
    assert_int_equal(brk_grid_copy(ctx, g, &c), BRK_OK);
    assert_int_equal(brk_grid_transform(ctx, g, &id, 40, 30, &t), BRK_OK);
    assert_int_equal(brk_grid_get(t, 2, 2), BRK_CELL_OCCUPIED);
    /* t has no resolution (brk_grid_transform copies no metadata) */
    assert_true(brk_grid_pair_resolution(t, g) == 0.05);
    assert_true(brk_grid_pair_resolution(t, t) == 0.0);
    {
        brk_grid *wl = NULL;
        assert_int_equal(brk_grid_walls(ctx, g, &wl), BRK_OK);
        assert_true(brk_grid_count(wl, BRK_CELL_OCCUPIED) >=
                    brk_grid_count(g, BRK_CELL_OCCUPIED));
        brk_grid_free(wl);
    }
    assert_int_equal(brk_grid_wrap(ctx, raw, 3, 2, 3, 1, BRK_WRAP_NONZERO,
                                   &w), BRK_OK);
    assert_int_equal(brk_grid_get(w, 1, 0), BRK_CELL_OCCUPIED);
    assert_int_equal(brk_dt_manhattan(ctx, g, BRK_DT_INFINITY, dt,
                                      40 * 30, 0, 0), BRK_OK);
    assert_int_equal(dt[2 * 40 + 2], 0);
    assert_int_equal(dt[3 * 40 + 4], 1);
    /* Files: a missing file is an error that names it. */
    assert_int_not_equal(brk_grid_read(ctx, "/nonexistent/m.yaml", &r),
                         BRK_OK);
    assert_null(r);
    assert_int_not_equal(brk_grid_read_yaml(ctx, "/nonexistent/m.yaml", &r),
                         BRK_OK);
    assert_int_not_equal(brk_grid_read_png(ctx, "/nonexistent/m.png", &r),
                         BRK_OK);
    assert_int_not_equal(brk_grid_read_pgm(ctx, "/nonexistent/m.pgm", &r),
                         BRK_OK);
    assert_int_not_equal(brk_grid_read_png_mem(ctx, "junk", 4, &r), BRK_OK);
    assert_int_not_equal(brk_grid_read_pgm_mem(ctx, "junk", 4, &r), BRK_OK);
    assert_int_not_equal(
        brk_grid_write_png(ctx, g, "/nonexistent/dir/m.png"), BRK_OK);
    assert_int_not_equal(
        brk_grid_write_pgm(ctx, g, "/nonexistent/dir/m.pgm"), BRK_OK);
    assert_int_not_equal(brk_grid_write_yaml(ctx, g,
                                             "/nonexistent/dir/m.yaml",
                                             "m.pgm"), BRK_OK);
    assert_int_not_equal(brk_image_write(ctx, "/nonexistent/dir/i.pgm",
                                         cells, 40, 30, 1, 8, 0), BRK_OK);
    brk_grid_free(w);
    brk_grid_free(t);
    brk_grid_free(c);
    brk_grid_free(g);
    brk_ctx_free(ctx);
}

static void test_abi_registration_and_analysis(void **state)
{
    brk_ctx *ctx = NULL;
    brk_grid *g;
    brk_registration *reg = NULL;
    brk_report *rep = NULL;
    brk_scenario *sc = NULL;
    brk_pose2 pose;
    uint16_t labels[40 * 30];
    double score;
    char buf[64];
    brk_status st;
    (void)state;
    assert_int_equal(brk_ctx_new(&ctx, 1), BRK_OK);
    g = room(ctx);

    st = brk_register_arw(ctx, g, g, NULL, &reg);
    assert_true(st == BRK_OK || st == BRK_E_REJECTED);
    assert_non_null(reg);
    brk_registration_pose(reg, &pose);
    (void)brk_registration_get(reg, BRK_REG_SCORE);
    assert_true(brk_registration_accepted(reg) == 0 ||
                brk_registration_accepted(reg) == 1);
    assert_non_null(brk_registration_reason(reg));
    if (brk_registration_hypothesis_count(reg) > 0)
        assert_int_equal(brk_registration_hypothesis(reg, 0, &pose, &score),
                         BRK_OK);
    assert_true(brk_registration_json(reg, 0.05, buf, sizeof buf) > 0);
    brk_registration_free(reg);
    reg = NULL;
    st = brk_register_arw_masked(ctx, g, NULL, g, NULL, &pose, &reg);
    assert_true(st == BRK_OK || st == BRK_E_REJECTED);
    brk_registration_free(reg);

    assert_int_equal(brk_analyze(ctx, g, g, &rep), BRK_OK);
    (void)brk_report_n_bn(rep);
    (void)brk_report_t_global(rep);
    assert_true(brk_report_partition_count(rep) >= 1);
    assert_int_equal(brk_report_verdict(rep), BRK_VERDICT_OK);
    assert_string_equal(brk_verdict_name(brk_report_verdict(rep)), "ok");
    assert_true(brk_report_scale(rep) == 1.0);
    assert_true(brk_report_occupied_cells(rep) > 0);
    (void)brk_report_unassigned_fraction(rep);
    (void)brk_report_time(rep);
    (void)brk_report_partition(rep, 0, BRK_PART_FRACTION);
    (void)brk_report_round_count(rep);
    (void)brk_report_round(rep, 0, BRK_ROUND_SCORE);
    assert_int_equal(brk_report_width(rep), 40);
    assert_int_equal(brk_report_height(rep), 30);
    assert_int_equal(brk_report_labels(rep, labels, 40 * 30, 0, 0), BRK_OK);
    assert_true(brk_report_json(rep, 0.05, 0, buf, sizeof buf) > 0);
    brk_report_free(rep);

    /* The generator: a missing log is an error; the simulated robot may or
     * may not find room to drive in a tiny grid, but must not crash. */
    assert_int_not_equal(brk_perturb_carmen(ctx, "/nonexistent.log", 0.05,
                                            &sc), BRK_OK);
    assert_null(sc);
    if (brk_perturb(ctx, g, &sc) == BRK_OK) {
        assert_non_null(brk_scenario_reference(sc));
        assert_non_null(brk_scenario_map(sc));
        (void)brk_scenario_n_bn(sc);
        (void)brk_scenario_partition_count(sc);
        (void)brk_scenario_partition(sc, 0, BRK_PART_CELLS);
        (void)brk_scenario_json(sc, buf, sizeof buf);
        (void)brk_scenario_labels(
            sc, labels,
            sizeof labels / sizeof labels[0], 0, 0);
        brk_scenario_free(sc);
    }
    brk_grid_free(g);
    brk_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_abi_version_macros_match_runtime),
        cmocka_unit_test(test_abi_frozen_structs),
        cmocka_unit_test(test_abi_status_and_features),
        cmocka_unit_test(test_abi_context_and_params),
        cmocka_unit_test(test_abi_free_null),
        cmocka_unit_test(test_abi_grid_functions),
        cmocka_unit_test(test_abi_registration_and_analysis),
    };
    return cmocka_run_group_tests_name("abi", tests, NULL, NULL);
}
