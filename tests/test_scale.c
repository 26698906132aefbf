/* test_scale.c - scale_range: maps of a wrong resolution (scale.c, the
 * scaled path of brk_analyze and brk_register_arw), brki_grid_scaled. */
#include "brk_test.h"
#include "brk_internal.h" /* brki_grid_scaled */

#include <math.h>

/* A map resampled by `by` and declared at the reference's resolution. */
static brk_grid *resampled(brk_ctx *ctx, const brk_grid *r, double by)
{
    brk_grid *m = NULL;
    assert_status_ok(ctx, brki_grid_scaled(ctx, r, by, &m));
    assert_status_ok(ctx, brk_grid_set_resolution(m, brk_grid_resolution(r)));
    return m;
}

static void log_to_stderr(void *ud, brk_log_level level, const char *msg)
{
    (void)ud;
    (void)level;
    fprintf(stderr, "# %s\n", msg);
}

static brk_grid *tb3(brk_ctx *ctx)
{
    if (getenv("BRK_TEST_LOG"))
        brk_ctx_set_log(ctx, log_to_stderr, NULL);
    brk_grid *g = NULL;
    assert_status_ok(ctx, brk_grid_read(ctx, "examples/tb3-world/map.yaml",
                                        &g));
    return g;
}

/* Every occupied cell has an occupied image; the size is ceil(w s). */
static void test_grid_scaled(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = tb3(ctx), *m;
    size_t x, y;
    double s = 0.93;
    assert_status_ok(ctx, brki_grid_scaled(ctx, r, s, &m));
    assert_int_equal(brk_grid_width(m),
                     (size_t)ceil((double)brk_grid_width(r) * s));
    assert_int_equal(brk_grid_height(m),
                     (size_t)ceil((double)brk_grid_height(r) * s));
    assert_true(fabs(brk_grid_resolution(m) - brk_grid_resolution(r) / s) <
                1e-12);
    for (y = 0; y < brk_grid_height(r); y++)
        for (x = 0; x < brk_grid_width(r); x++)
            if (brk_grid_get(r, x, y) == BRK_CELL_OCCUPIED)
                assert_int_equal(
                    brk_grid_get(m, brki_scaled_coord(x, s, brk_grid_width(m)),
                                 brki_scaled_coord(y, s, brk_grid_height(m))),
                    BRK_CELL_OCCUPIED);
    brk_grid_free(m);
    assert_status_ok(ctx, brki_grid_scaled(ctx, r, 1.0, &m));
    for (y = 0; y < brk_grid_height(r); y++)
        for (x = 0; x < brk_grid_width(r); x++)
            assert_int_equal(brk_grid_get(m, x, y), brk_grid_get(r, x, y));
    brk_grid_free(m);
    brk_grid_free(r);
}

/* tb3-world resampled by 1.03: with scale_range 0.05 one partition and
 * the scale 1 / 1.03 (map cells -> reference cells) within 0.5 %. */
static void test_analyze_scaled_map(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = tb3(ctx), *m = resampled(ctx, r, 1.03);
    brk_report *rigid = NULL, *rep = NULL;
    double truth = 1.0 / 1.03, s, t0, t_rigid, t_scale;
    uint16_t *labels;
    size_t n = brk_grid_width(m) * brk_grid_height(m), k, occ = 0;
    t0 = brki_now();
    assert_status_ok(ctx, brk_analyze(ctx, r, m, &rigid));
    t_rigid = brki_now() - t0;
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_SCALE_RANGE, 0.05));
    t0 = brki_now();
    assert_status_ok(ctx, brk_analyze(ctx, r, m, &rep));
    t_scale = brki_now() - t0;
    s = brk_report_scale(rep);
    fprintf(stderr,
            "# rigid: n_BN %u, unassigned %.3f, %.2f s; scale_range 0.05: "
            "n_BN %u, unassigned %.3f, scale %.5f (error %.3f %%), %.2f s\n",
            brk_report_n_bn(rigid), brk_report_unassigned_fraction(rigid),
            t_rigid, brk_report_n_bn(rep),
            brk_report_unassigned_fraction(rep), s,
            100.0 * fabs(s / truth - 1.0), t_scale);
    assert_int_equal(brk_report_n_bn(rep), 0);
    assert_true(fabs(s / truth - 1.0) < 0.005);
    assert_true(brk_report_unassigned_fraction(rep) <
                brk_report_unassigned_fraction(rigid));
    assert_true(brk_report_scale(rigid) == 1.0);
    /* the report is over the map */
    assert_int_equal(brk_report_occupied_cells(rep),
                     brk_grid_count(m, BRK_CELL_OCCUPIED));
    labels = malloc(n * sizeof *labels);
    assert_non_null(labels);
    assert_status_ok(ctx, brk_report_labels(rep, labels, n, 0, 0));
    for (k = 0; k < n; k++)
        occ += labels[k] != BRK_LABEL_NONE;
    assert_int_equal(occ, brk_grid_count(m, BRK_CELL_OCCUPIED));
    free(labels);
    brk_report_free(rigid);
    brk_report_free(rep);
    brk_grid_free(m);
    brk_grid_free(r);
}

/* brk_register_arw under scale_range: the scale and a pose under it. */
static void test_register_scaled_map(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *r = tb3(ctx), *m = resampled(ctx, r, 1.03);
    brk_registration *reg = NULL;
    brk_pose2 p;
    double s;
    brk_register_arw(ctx, r, m, NULL, &reg); /* may be rejected */
    assert_non_null(reg);
    assert_true(brk_registration_get(reg, BRK_REG_SCALE) == 1.0);
    brk_registration_free(reg);
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_SCALE_RANGE, 0.05));
    assert_status_ok(ctx, brk_register_arw(ctx, r, m, NULL, &reg));
    s = brk_registration_get(reg, BRK_REG_SCALE);
    assert_true(fabs(s * 1.03 - 1.0) < 0.005);
    brk_registration_pose(reg, &p);
    assert_true(fabs(p.theta) < 0.02);
    assert_true(fabs(p.tx) < 2.0 && fabs(p.ty) < 2.0);
    brk_registration_free(reg);
    brk_grid_free(m);
    brk_grid_free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_grid_scaled, brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_analyze_scaled_map,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_register_scaled_map,
                                        brk_test_ctx_setup,
                                        brk_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
