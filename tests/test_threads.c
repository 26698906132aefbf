/* test_threads.c - distinct contexts share nothing: brk_analyze and
 * brk_register_arw run by two threads at once, each on its own context,
 * give the same bytes as the same calls run one after the other on one
 * thread. Small synthetic maps, so that the test also runs under
 * ThreadSanitizer (scripts/sanitize.sh tsan) in a few seconds. POSIX
 * threads. */
#define _POSIX_C_SOURCE 200809L

#include "brk_test.h"

#include <math.h>
#include <pthread.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define W 96
#define H 72

static void fill(brk_grid *g, long x0, long y0, long x1, long y1,
                 brk_cell c)
{
    long x, y;
    for (y = y0; y <= y1; y++)
        for (x = x0; x <= x1; x++)
            if (x >= 0 && y >= 0 && x < (long)brk_grid_width(g) &&
                y < (long)brk_grid_height(g))
                brk_grid_set(g, (size_t)x, (size_t)y, c);
}

/* Outer walls, three rooms with doors, furniture and a slanted wall: no
 * symmetry. `v` moves the inner walls so that the two jobs differ. Runs in
 * the threads, so no cmocka call: NULL on failure. */
static brk_grid *rooms(brk_ctx *ctx, int v)
{
    brk_grid *g = NULL;
    long t;
    if (brk_grid_new(ctx, W, H, &g) != BRK_OK)
        return NULL;
    fill(g, 0, 0, W - 1, 0, BRK_CELL_OCCUPIED);
    fill(g, 0, H - 1, W - 1, H - 1, BRK_CELL_OCCUPIED);
    fill(g, 0, 0, 0, H - 1, BRK_CELL_OCCUPIED);
    fill(g, W - 1, 0, W - 1, H - 1, BRK_CELL_OCCUPIED);
    fill(g, 30 + v, 0, 30 + v, H - 1, BRK_CELL_OCCUPIED);
    fill(g, 30 + v, 20, 30 + v, 27, BRK_CELL_FREE);
    fill(g, 62, 30 - v, W - 1, 30 - v, BRK_CELL_OCCUPIED);
    fill(g, 75, 30 - v, 81, 30 - v, BRK_CELL_FREE);
    fill(g, 8, 8, 16, 8, BRK_CELL_OCCUPIED);
    fill(g, 8, 8, 8, 14, BRK_CELL_OCCUPIED);
    fill(g, 45, 50, 55, 50, BRK_CELL_OCCUPIED);
    fill(g, 55, 44, 55, 50, BRK_CELL_OCCUPIED);
    fill(g, 70 + v, 50, 72 + v, 52, BRK_CELL_OCCUPIED);
    for (t = 0; t < 18; t++)
        fill(g, 5 + t, H - 8 - t / 2, 5 + t, H - 8 - t / 2,
             BRK_CELL_OCCUPIED);
    return g;
}

/* The map: the reference with the cells right of x = 60 turned by `deg`
 * degrees about (60, 36) and shifted, as after a bump. */
static brk_grid *broken(brk_ctx *ctx, const brk_grid *ref, double deg)
{
    brk_grid *m = NULL;
    size_t x, y;
    double c = cos(deg * M_PI / 180.0), s = sin(deg * M_PI / 180.0);
    if (!ref || brk_grid_new(ctx, W, H, &m) != BRK_OK)
        return NULL;
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            double dx = (double)x - 60.0, dy = (double)y - 36.0;
            long qx, qy;
            if (brk_grid_get(ref, x, y) != BRK_CELL_OCCUPIED)
                continue;
            if (x < 60) {
                brk_grid_set(m, x, y, BRK_CELL_OCCUPIED);
                continue;
            }
            qx = lround(60.0 + c * dx - s * dy + 2.0);
            qy = lround(36.0 + s * dx + c * dy - 1.0);
            if (qx >= 0 && qy >= 0 && qx < W && qy < H)
                brk_grid_set(m, (size_t)qx, (size_t)qy, BRK_CELL_OCCUPIED);
        }
    return m;
}

/* One job: analysis of a broken map and a registration of a turned map,
 * on a context of its own; the results as text. */
typedef struct job {
    uint64_t seed;
    int variant;
    double deg;
    brk_status st_analyze, st_register;
    char *report;      /* brk_report_json without times, then labels */
    char *registration;
    char err[256];
} job;

static char *report_text(const brk_report *rep)
{
    size_t n = brk_report_json(rep, 0.05, 0, NULL, 0);
    size_t cells = brk_report_width(rep) * brk_report_height(rep), i;
    uint16_t *lab = malloc(cells * sizeof *lab);
    char *s = malloc(n + 1 + cells * 6 + 1), *p;
    if (!s || !lab) {
        free(s);
        free(lab);
        return NULL;
    }
    brk_report_json(rep, 0.05, 0, s, n + 1);
    p = s + n;
    if (brk_report_labels(rep, lab, cells, 0, 0) == BRK_OK)
        for (i = 0; i < cells; i++)
            p += sprintf(p, "%u,", (unsigned)lab[i]);
    *p = '\0';
    free(lab);
    return s;
}

static void *run_job(void *arg)
{
    job *j = arg;
    brk_ctx *ctx = NULL;
    brk_grid *ref = NULL, *map = NULL, *turned = NULL;
    brk_report *rep = NULL;
    brk_registration *reg = NULL;
    brk_pose2 t = {0.3, 3.0, -2.0};
    j->st_analyze = j->st_register = BRK_E_INTERNAL;
    if (brk_ctx_new(&ctx, j->seed) != BRK_OK)
        return NULL;
    /* The grids too are made in the thread, on its context. */
    ref = rooms(ctx, j->variant);
    map = broken(ctx, ref, j->deg);
    if (!ref || !map)
        goto done;
    j->st_analyze = brk_analyze(ctx, ref, map, &rep);
    if (j->st_analyze == BRK_OK)
        j->report = report_text(rep);
    else
        snprintf(j->err, sizeof j->err, "%s", brk_ctx_last_error(ctx));
    if (brk_grid_transform(ctx, ref, &t, W, H, &turned) != BRK_OK)
        goto done;
    j->st_register = brk_register_arw(ctx, ref, turned, NULL, &reg);
    if (reg) {
        size_t n = brk_registration_json(reg, 0.05, NULL, 0);
        j->registration = malloc(n + 1);
        if (j->registration)
            brk_registration_json(reg, 0.05, j->registration, n + 1);
    }
done:
    brk_report_free(rep);
    brk_registration_free(reg);
    brk_grid_free(turned);
    brk_grid_free(map);
    brk_grid_free(ref);
    brk_ctx_free(ctx);
    return NULL;
}

static void job_clear(job *j)
{
    free(j->report);
    free(j->registration);
    j->report = j->registration = NULL;
}

static void check_same(const job *serial, const job *threaded)
{
    assert_int_equal(serial->st_analyze, threaded->st_analyze);
    assert_int_equal(serial->st_register, threaded->st_register);
    assert_non_null(threaded->report);
    assert_non_null(threaded->registration);
    assert_string_equal(serial->report, threaded->report);
    assert_string_equal(serial->registration, threaded->registration);
}

static void test_threads_two_contexts_match_serial(void **state)
{
    job serial[2] = {{11, 0, 25.0, 0, 0, NULL, NULL, ""},
                     {12, 3, -15.0, 0, 0, NULL, NULL, ""}};
    job threaded[2];
    pthread_t th[2];
    int k;
    (void)state;
    for (k = 0; k < 2; k++) {
        run_job(&serial[k]);
        if (serial[k].st_analyze != BRK_OK)
            fail_msg("serial analysis %d: %s (%s)", k,
                     brk_strerror(serial[k].st_analyze), serial[k].err);
        /* The map is broken: the analysis must see it. */
        assert_non_null(strstr(serial[k].report, "\"n_bn\":"));
        threaded[k] = serial[k];
        threaded[k].report = threaded[k].registration = NULL;
    }
    assert_true(strcmp(serial[0].report, serial[1].report) != 0);
    for (k = 0; k < 2; k++)
        assert_int_equal(0, pthread_create(&th[k], NULL, run_job,
                                           &threaded[k]));
    for (k = 0; k < 2; k++)
        assert_int_equal(0, pthread_join(th[k], NULL));
    for (k = 0; k < 2; k++) {
        check_same(&serial[k], &threaded[k]);
        job_clear(&threaded[k]);
    }
    for (k = 0; k < 2; k++)
        job_clear(&serial[k]);
}

/* The same job on both threads at once (same seed, same inputs): both give
 * the serial bytes; nothing is shared between the contexts. */
static void test_threads_same_job_twice(void **state)
{
    job serial = {5, 1, 30.0, 0, 0, NULL, NULL, ""};
    job threaded[2];
    pthread_t th[2];
    int k;
    (void)state;
    run_job(&serial);
    assert_int_equal(BRK_OK, serial.st_analyze);
    for (k = 0; k < 2; k++) {
        threaded[k] = serial;
        threaded[k].report = threaded[k].registration = NULL;
        assert_int_equal(0, pthread_create(&th[k], NULL, run_job,
                                           &threaded[k]));
    }
    for (k = 0; k < 2; k++)
        assert_int_equal(0, pthread_join(th[k], NULL));
    for (k = 0; k < 2; k++) {
        check_same(&serial, &threaded[k]);
        job_clear(&threaded[k]);
    }
    job_clear(&serial);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_threads_two_contexts_match_serial),
        cmocka_unit_test(test_threads_same_job_twice),
    };
    return cmocka_run_group_tests_name("threads", tests, NULL, NULL);
}
