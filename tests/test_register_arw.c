/* test_register_arw.c - brk_register_arw(): known transforms recovered over
 * the full circle, with salt noise and partial overlap, on synthetic
 * buildings and (when present) the shared real maps; determinism; rejection
 * of unrelated and empty maps; masks; the result object. */
#include "brk_test.h"
#include "similarity.h"   /* brki_sim: the levels a map is registered on */
#include "registration.h" /* brki_register_arw_cached: brk_analyze's entry */
#include "building.h"   /* dense_building(), as bench_analyze makes them */

#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846

/* ---- synthetic buildings -------------------------------------------- */

/* A small LCG of the test's own, so the maps do not depend on libbrk. */
static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static void fill(brk_grid *g, long x0, long y0, long x1, long y1, brk_cell c)
{
    long x, y, w = (long)brk_grid_width(g), h = (long)brk_grid_height(g);
    for (y = y0; y <= y1; y++)
        for (x = x0; x <= x1; x++)
            if (x >= 0 && y >= 0 && x < w && y < h)
                brk_grid_set(g, (size_t)x, (size_t)y, c);
}

/* Outer walls, a few rows and columns of rooms with doors, some clutter;
 * outside the building is unknown. Not symmetric, thanks to the seed. */
static brk_grid *building(brk_ctx *ctx, size_t w, size_t h, uint32_t seed)
{
    brk_grid *g = NULL;
    long x, y, W = (long)w, H = (long)h, m = 6;
    int k;
    assert_status_ok(ctx, brk_grid_new(ctx, w, h, &g));
    fill(g, 0, 0, W - 1, H - 1, BRK_CELL_UNKNOWN);
    fill(g, m, m, W - 1 - m, H - 1 - m, BRK_CELL_OCCUPIED);
    fill(g, m + 2, m + 2, W - 3 - m, H - 3 - m, BRK_CELL_FREE);
    /* interior walls at irregular spacing, with doors */
    for (x = m + 25 + (long)(lcg(&seed) % 15); x < W - m - 20;
         x += 28 + (long)(lcg(&seed) % 30)) {
        long door = m + 10 + (long)(lcg(&seed) % (unsigned)(H - 2 * m - 30));
        fill(g, x, m, x + 1, H - 1 - m, BRK_CELL_OCCUPIED);
        fill(g, x, door, x + 1, door + 8, BRK_CELL_FREE);
        door = m + 10 + (long)(lcg(&seed) % (unsigned)(H - 2 * m - 30));
        fill(g, x, door, x + 1, door + 6, BRK_CELL_FREE);
    }
    for (y = m + 30 + (long)(lcg(&seed) % 20); y < H - m - 25;
         y += 35 + (long)(lcg(&seed) % 25)) {
        long x0 = m + (long)(lcg(&seed) % (unsigned)(W / 3));
        long x1 = W - 1 - m - (long)(lcg(&seed) % (unsigned)(W / 4));
        long door = x0 + 5 + (long)(lcg(&seed) % (unsigned)(x1 - x0 - 15));
        fill(g, x0, y, x1, y + 1, BRK_CELL_OCCUPIED);
        fill(g, door, y, door + 7, y + 1, BRK_CELL_FREE);
    }
    /* clutter: boxes and pillars */
    for (k = 0; k < 14; k++) {
        long cx = m + 4 + (long)(lcg(&seed) % (unsigned)(W - 2 * m - 12));
        long cy = m + 4 + (long)(lcg(&seed) % (unsigned)(H - 2 * m - 12));
        long sx = 1 + (long)(lcg(&seed) % 5), sy = 1 + (long)(lcg(&seed) % 5);
        fill(g, cx, cy, cx + sx, cy + sy, BRK_CELL_OCCUPIED);
    }
    return g;
}

static brk_pose2 pose_inverse(brk_pose2 p)
{
    brk_pose2 q;
    double c = cos(p.theta), s = sin(p.theta);
    q.theta = -p.theta;
    q.tx = -(c * p.tx + s * p.ty);
    q.ty = -(-s * p.tx + c * p.ty);
    return q;
}

/* A map of size mw x mh that shows the reference such that `truth` maps
 * its cells onto the reference: the map's centre lands on the reference's
 * centre plus (dx, dy), turned by theta. */
static brk_grid *make_map(brk_ctx *ctx, const brk_grid *ref, double theta,
                          double dx, double dy, size_t mw, size_t mh,
                          brk_pose2 *truth)
{
    brk_grid *m = NULL;
    brk_pose2 inv;
    double c = cos(theta), s = sin(theta);
    double mcx = (double)(mw - 1) / 2, mcy = (double)(mh - 1) / 2;
    double rcx = (double)(brk_grid_width(ref) - 1) / 2 + dx;
    double rcy = (double)(brk_grid_height(ref) - 1) / 2 + dy;
    truth->theta = theta;
    truth->tx = rcx - (c * mcx - s * mcy);
    truth->ty = rcy - (s * mcx + c * mcy);
    inv = pose_inverse(*truth);
    assert_status_ok(ctx, brk_grid_transform(ctx, ref, &inv, mw, mh, &m));
    return m;
}

static void add_salt(brk_grid *g, double share, uint32_t seed)
{
    size_t x, y;
    for (y = 0; y < brk_grid_height(g); y++)
        for (x = 0; x < brk_grid_width(g); x++)
            if (brk_grid_get(g, x, y) == BRK_CELL_FREE &&
                (double)(lcg(&seed) % 100000u) < share * 100000.0)
                brk_grid_set(g, x, y, BRK_CELL_OCCUPIED);
}

/* Everything outside [x0,x1] x [y0,y1] becomes unknown. */
static void crop(brk_grid *g, size_t x0, size_t y0, size_t x1, size_t y1)
{
    size_t x, y;
    for (y = 0; y < brk_grid_height(g); y++)
        for (x = 0; x < brk_grid_width(g); x++)
            if (x < x0 || x > x1 || y < y0 || y > y1)
                brk_grid_set(g, x, y, BRK_CELL_UNKNOWN);
}

static double angle_error_deg(double a, double b)
{
    double d = fmod(a - b, 2 * PI);
    if (d > PI)
        d -= 2 * PI;
    if (d < -PI)
        d += 2 * PI;
    return fabs(d) * 180.0 / PI;
}

/* How far apart the two transforms put map point (x, y), cells. */
static double point_off(brk_pose2 a, brk_pose2 b, double x, double y)
{
    double ax = cos(a.theta) * x - sin(a.theta) * y + a.tx;
    double ay = sin(a.theta) * x + cos(a.theta) * y + a.ty;
    double bx = cos(b.theta) * x - sin(b.theta) * y + b.tx;
    double by = sin(b.theta) * x + cos(b.theta) * y + b.ty;
    return hypot(ax - bx, ay - by);
}

/* Largest displacement between the two transforms over the occupied cells
 * of the map (cells). */
static double cell_error(const brk_grid *map, brk_pose2 a, brk_pose2 b)
{
    size_t x, y;
    double worst = 0.0;
    for (y = 0; y < brk_grid_height(map); y++)
        for (x = 0; x < brk_grid_width(map); x++)
            if (brk_grid_get(map, x, y) == BRK_CELL_OCCUPIED) {
                double d = point_off(a, b, (double)x, (double)y);
                if (d > worst)
                    worst = d;
            }
    return worst;
}

/* Registers and checks the pose against truth: within 0.5 degree and, over
 * the map's occupied cells, within `cells` (1 unless a map is much larger
 * than the tolerance allows at its rim). */
static void expect_pose(brk_ctx *ctx, const brk_grid *ref, const brk_grid *map,
                        const brk_pose2 *truth, double cells)
{
    brk_registration *reg = NULL;
    brk_pose2 p;
    brk_status st = brk_register_arw(ctx, ref, map, NULL, &reg);
    if (st != BRK_OK)
        fail_msg("register: %s (%s)", brk_strerror(st),
                 brk_ctx_last_error(ctx));
    assert_non_null(reg);
    brk_registration_pose(reg, &p);
    if (angle_error_deg(p.theta, truth->theta) > 0.5 ||
        cell_error(map, p, *truth) > cells)
        fail_msg("pose (%.3f deg, %.2f, %.2f), truth (%.3f deg, %.2f, %.2f):"
                 " angle error %.3f deg, cell error %.2f",
                 p.theta * 180 / PI, p.tx, p.ty, truth->theta * 180 / PI,
                 truth->tx, truth->ty, angle_error_deg(p.theta, truth->theta),
                 cell_error(map, p, *truth));
    assert_true(brk_registration_accepted(reg));
    assert_true(brk_registration_get(reg, BRK_REG_CONFIDENCE) > 0.3);
    brk_registration_free(reg);
}

/* ---- tests ------------------------------------------------------------ */

static void test_register_arw_full_circle(void **state)
{
    brk_ctx *ctx = *state;
    static const double angles[] = {0.0, 37.3, 90.0, 143.6, 180.0, -121.7,
                                    271.2, -8.9};
    brk_grid *ref = building(ctx, 220, 170, 7u);
    size_t i;
    for (i = 0; i < sizeof angles / sizeof angles[0]; i++) {
        brk_pose2 truth;
        brk_grid *map = make_map(ctx, ref, angles[i] * PI / 180.0,
                                 3.5 - (double)i, 2.0 * (double)i - 5.0, 280,
                                 280, &truth);
        expect_pose(ctx, ref, map, &truth, 1.5);
        brk_grid_free(map);
    }
    brk_grid_free(ref);
}

static void test_register_arw_salt_noise(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 200, 180, 11u);
    brk_pose2 truth;
    brk_grid *map = make_map(ctx, ref, 2.2, -6.0, 4.0, 270, 270, &truth);
    add_salt(map, 0.02, 5u);
    expect_pose(ctx, ref, map, &truth, 1.5);
    brk_grid_free(map);
    brk_grid_free(ref);
}

static void test_register_arw_partial_overlap(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 240, 180, 23u);
    brk_pose2 truth;
    brk_grid *map = make_map(ctx, ref, -1.1, 10.0, -7.0, 300, 300, &truth);
    /* keep about half of the building */
    crop(map, 60, 40, 200, 250);
    expect_pose(ctx, ref, map, &truth, 1.5);
    brk_grid_free(map);
    brk_grid_free(ref);
}

static void test_register_arw_real_maps(void **state)
{
    brk_ctx *ctx = *state;
    static const char *const files[] = {"tb3-world/map.yaml",
                                        "intel-gondsm/intel.pgm"};
    const char *dir = brk_test_shared_maps();
    char path[4200];
    size_t i;
    if (!dir)
        skip();
    for (i = 0; i < sizeof files / sizeof files[0]; i++) {
        brk_grid *ref = NULL, *map;
        brk_pose2 truth;
        size_t side;
        snprintf(path, sizeof path, "%s/%s", dir, files[i]);
        if (brk_grid_read(ctx, path, &ref) != BRK_OK)
            continue;
        side = (size_t)(hypot((double)brk_grid_width(ref),
                              (double)brk_grid_height(ref)) + 4);
        map = make_map(ctx, ref, 1.9 + (double)i * 2.1, 5.0, -3.0, side, side,
                       &truth);
        expect_pose(ctx, ref, map, &truth, 1.5);
        brk_grid_free(map);
        brk_grid_free(ref);
    }
}

/* On thick walls every shift inside the wall lays the map's cells on
 * occupied cells; the reference-to-map half of D_psi and the interpolated
 * polish still centre the map: a map against itself gives the identity. */
static void test_register_arw_self_is_identity(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 200, 150, 29u);
    brk_registration *reg = NULL;
    brk_pose2 p;
    size_t x, y;
    /* thicken every wall to 4 cells */
    brk_grid *thick = NULL;
    assert_status_ok(ctx, brk_grid_copy(ctx, ref, &thick));
    for (y = 0; y + 3 < 150; y++)
        for (x = 0; x + 3 < 200; x++)
            if (brk_grid_get(ref, x, y) == BRK_CELL_OCCUPIED)
                fill(thick, (long)x, (long)y, (long)x + 3, (long)y + 3,
                     BRK_CELL_OCCUPIED);
    assert_status_ok(ctx, brk_register_arw(ctx, thick, thick, NULL, &reg));
    brk_registration_pose(reg, &p);
    assert_true(fabs(p.theta) < 0.1 * PI / 180);
    assert_true(fabs(p.tx) < 0.3 && fabs(p.ty) < 0.3);
    assert_true(brk_registration_get(reg, BRK_REG_D_PSI) == 0.0);
    brk_registration_free(reg);
    brk_grid_free(thick);
    brk_grid_free(ref);
}

static void test_register_arw_same_seed_same_bits(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 180, 150, 3u);
    brk_pose2 truth, p1, p2;
    brk_grid *map = make_map(ctx, ref, 0.7, 2.0, 1.0, 240, 240, &truth);
    brk_registration *a = NULL, *b = NULL;
    double s1, s2;
    add_salt(map, 0.01, 9u);
    brk_ctx_seed(ctx, 1234);
    assert_status_ok(ctx, brk_register_arw(ctx, ref, map, NULL, &a));
    brk_ctx_seed(ctx, 1234);
    assert_status_ok(ctx, brk_register_arw(ctx, ref, map, NULL, &b));
    brk_registration_pose(a, &p1);
    brk_registration_pose(b, &p2);
    assert_memory_equal(&p1, &p2, sizeof p1);
    s1 = brk_registration_get(a, BRK_REG_SCORE);
    s2 = brk_registration_get(b, BRK_REG_SCORE);
    assert_memory_equal(&s1, &s2, sizeof s1);
    brk_registration_free(a);
    brk_registration_free(b);
    brk_ctx_seed(ctx, 42);
    brk_grid_free(map);
    brk_grid_free(ref);
}

static void test_register_arw_seeds_agree(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 180, 150, 5u);
    brk_pose2 truth, p[3];
    brk_grid *map = make_map(ctx, ref, -2.5, -3.0, 6.0, 240, 240, &truth);
    uint64_t seeds[3] = {1, 99, 123456789};
    int i;
    for (i = 0; i < 3; i++) {
        brk_registration *r = NULL;
        brk_ctx_seed(ctx, seeds[i]);
        assert_status_ok(ctx, brk_register_arw(ctx, ref, map, NULL, &r));
        brk_registration_pose(r, &p[i]);
        brk_registration_free(r);
    }
    for (i = 1; i < 3; i++) {
        assert_true(angle_error_deg(p[i].theta, p[0].theta) < 0.2);
        assert_true(cell_error(map, p[i], p[0]) < 0.5);
    }
    brk_ctx_seed(ctx, 42);
    brk_grid_free(map);
    brk_grid_free(ref);
}

static void test_register_arw_rejects_noise(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 200, 160, 13u), *noise = NULL;
    brk_registration *reg = NULL;
    uint32_t seed = 77u;
    size_t x, y;
    assert_status_ok(ctx, brk_grid_new(ctx, 150, 150, &noise));
    for (y = 0; y < 150; y++)
        for (x = 0; x < 150; x++)
            if (lcg(&seed) % 100u < 6u)
                brk_grid_set(noise, x, y, BRK_CELL_OCCUPIED);
    assert_status(BRK_E_REJECTED,
                  brk_register_arw(ctx, ref, noise, NULL, &reg));
    assert_non_null(reg);
    assert_false(brk_registration_accepted(reg));
    assert_true(strlen(brk_registration_reason(reg)) > 0);
    assert_true(brk_registration_get(reg, BRK_REG_CONFIDENCE) < 0.3);
    brk_registration_free(reg);
    brk_grid_free(noise);
    brk_grid_free(ref);
}

static void test_register_arw_rejects_empty(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 120, 100, 2u), *empty = NULL;
    brk_registration *reg = (brk_registration *)1;
    uint8_t *zero;
    assert_status_ok(ctx, brk_grid_new(ctx, 80, 80, &empty));
    assert_status(BRK_E_EMPTY, brk_register_arw(ctx, ref, empty, NULL, &reg));
    assert_null(reg);
    assert_true(strstr(brk_ctx_last_error(ctx), "map") != NULL);
    reg = (brk_registration *)1;
    assert_status(BRK_E_EMPTY, brk_register_arw(ctx, empty, ref, NULL, &reg));
    assert_null(reg);
    assert_true(strstr(brk_ctx_last_error(ctx), "reference") != NULL);
    /* a reference whose every cell has weight 0 is empty too */
    zero = calloc(120 * 100, 1);
    assert_non_null(zero);
    assert_status(BRK_E_EMPTY, brk_register_arw_masked(ctx, ref, zero, ref,
                                                       NULL, NULL, &reg));
    assert_null(reg);
    free(zero);
    brk_grid_free(empty);
    brk_grid_free(ref);
}

/* A map made of two pieces under different transforms: the mask that keeps
 * one piece registers that piece. */
static void test_register_arw_map_mask(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 220, 160, 31u);
    brk_pose2 ta, tb, p;
    brk_grid *a = make_map(ctx, ref, 0.4, 0.0, 0.0, 280, 280, &ta);
    brk_grid *b = make_map(ctx, ref, -1.3, 8.0, -5.0, 280, 280, &tb);
    brk_grid *map = NULL;
    brk_registration *reg = NULL;
    uint8_t *mask = calloc(280 * 280, 1);
    size_t x, y;
    assert_non_null(mask);
    assert_status_ok(ctx, brk_grid_new(ctx, 280, 280, &map));
    /* left part from a, right part from b */
    for (y = 0; y < 280; y++)
        for (x = 0; x < 280; x++) {
            int c = x < 140 ? brk_grid_get(a, x, y) : brk_grid_get(b, x, y);
            brk_grid_set(map, x, y, (brk_cell)c);
            mask[y * 280 + x] = x >= 140;
        }
    assert_status_ok(ctx, brk_register_arw_masked(ctx, ref, NULL, map, mask,
                                                  NULL, &reg));
    brk_registration_pose(reg, &p);
    assert_true(angle_error_deg(p.theta, tb.theta) <= 0.5);
    assert_true(brk_registration_get(reg, BRK_REG_MAP_CELLS) <
                (double)brk_grid_count(map, BRK_CELL_OCCUPIED));
    brk_registration_free(reg);
    for (y = 0; y < 280; y++)
        for (x = 0; x < 280; x++)
            mask[y * 280 + x] = x < 140;
    assert_status_ok(ctx, brk_register_arw_masked(ctx, ref, NULL, map, mask,
                                                  NULL, &reg));
    brk_registration_pose(reg, &p);
    assert_true(angle_error_deg(p.theta, ta.theta) <= 0.5);
    brk_registration_free(reg);
    free(mask);
    brk_grid_free(map);
    brk_grid_free(a);
    brk_grid_free(b);
    brk_grid_free(ref);
}

/* brki_register_arw_cached() of part with cache under seed gives the
 * JSON want. */
static void expect_cached(brk_ctx *ctx, const brk_grid *ref,
                          const uint8_t *weight, const brk_grid *map,
                          const brki_map_part *part, brki_sim_cache *cache,
                          uint64_t seed, const char *want)
{
    brk_registration *reg = NULL;
    char got[4096];
    brk_ctx_seed(ctx, seed);
    assert_status_ok(ctx, brki_register_arw_cached(ctx, ref, weight, map,
                                                   part, NULL, cache, &reg));
    assert_true(brk_registration_json(reg, 0.05, got, sizeof got) <
                sizeof got);
    assert_string_equal(want, got);
    brk_registration_free(reg);
}

/* brk_analyze registers T through a list of cells and a cache kept
 * between registrations (reference side and map-side scratch): the same
 * bytes as brk_register_arw_masked() with the equivalent mask, whether the
 * cache is new or was used for other cells before. */
static void test_register_arw_cells_and_cache_same_bits(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 220, 160, 31u);
    brk_pose2 t;
    brk_grid *map = make_map(ctx, ref, -1.1, 6.0, 3.0, 280, 280, &t);
    brk_registration *reg = NULL;
    uint8_t *mask[2];
    uint32_t *cells[2];
    char want[2][4096];
    size_t x, y, n[2] = {0, 0}, k, j;
    brki_sim_cache cache;
    brki_map_part part;
    const int order[5] = {0, 1, 0, 0, 1};
    memset(&cache, 0, sizeof cache);
    for (j = 0; j < 2; j++) {
        mask[j] = calloc(280 * 280, 1);
        cells[j] = calloc(280 * 280, sizeof *cells[j]);
        assert_non_null(mask[j]);
        assert_non_null(cells[j]);
    }
    /* two overlapping parts: the right 4/5 and the upper 3/5 */
    for (y = 0; y < 280; y++)
        for (x = 0; x < 280; x++) {
            if (brk_grid_get(map, x, y) != BRK_CELL_OCCUPIED)
                continue;
            if (x >= 60) {
                mask[0][y * 280 + x] = 1;
                cells[0][n[0]++] = (uint32_t)(y * 280 + x);
            }
            if (y < 170) {
                mask[1][y * 280 + x] = 1;
                cells[1][n[1]++] = (uint32_t)(y * 280 + x);
            }
        }
    for (j = 0; j < 2; j++) {
        brk_ctx_seed(ctx, 77);
        assert_status_ok(ctx, brk_register_arw_masked(ctx, ref, NULL, map,
                                                      mask[j], NULL, &reg));
        assert_true(brk_registration_json(reg, 0.05, want[j],
                                          sizeof want[j]) < sizeof want[j]);
        brk_registration_free(reg);
    }
    assert_true(strcmp(want[0], want[1]) != 0);
    for (k = 0; k < 5; k++) {
        j = (size_t)order[k];
        /* the cells and their mask; once the mask alone */
        part = brki_map_part_cells(k == 3 ? NULL : cells[j], n[j], NULL, 0);
        part.mask = mask[j];
        expect_cached(ctx, ref, NULL, map, &part, &cache, 77, want[j]);
    }
    brki_sim_cache_free(&cache);
    brk_ctx_seed(ctx, 42);
    for (j = 0; j < 2; j++) {
        free(mask[j]);
        free(cells[j]);
    }
    brk_grid_free(map);
    brk_grid_free(ref);
}

/* One cache for registrations against changing reference weights (what
 * brk_analyze does for its window against the explained cells weighted
 * down): each rebuild in the cache's own memory gives the same bytes as a
 * registration without a cache, whatever weights the cache held before,
 * among them weights of 0 (fewer reference cells than the build before). */
static void test_register_arw_cache_weights_alternate(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 220, 160, 31u);
    brk_pose2 t;
    brk_grid *map = make_map(ctx, ref, 0.7, -4.0, 5.0, 260, 260, &t);
    brk_registration *reg = NULL;
    uint8_t *w[3];
    char want[3][4096];
    size_t x, y, k, j;
    brki_sim_cache cache;
    brki_map_part part;
    const int order[7] = {0, 1, 0, 2, 1, 1, 0};
    memset(&cache, 0, sizeof cache);
    w[0] = NULL;
    w[1] = malloc(220 * 160);
    w[2] = malloc(220 * 160);
    assert_non_null(w[1]);
    assert_non_null(w[2]);
    /* the left half lowered to 64 of 255, or the left strip to nothing */
    for (y = 0; y < 160; y++)
        for (x = 0; x < 220; x++) {
            w[1][y * 220 + x] = x < 110 ? 64 : 255;
            w[2][y * 220 + x] = x < 40 ? 0 : 255;
        }
    for (j = 0; j < 3; j++) {
        brk_ctx_seed(ctx, 78);
        assert_status_ok(ctx, brk_register_arw_masked(ctx, ref, w[j], map,
                                                      NULL, NULL, &reg));
        assert_true(brk_registration_json(reg, 0.05, want[j],
                                          sizeof want[j]) < sizeof want[j]);
        brk_registration_free(reg);
    }
    assert_true(strcmp(want[0], want[1]) != 0);
    assert_true(strcmp(want[1], want[2]) != 0);
    for (k = 0; k < 7; k++) {
        j = (size_t)order[k];
        part = brki_map_part_mask(NULL);
        expect_cached(ctx, ref, w[j], map, &part, &cache, 78, want[j]);
    }
    brki_sim_cache_free(&cache);
    brk_ctx_seed(ctx, 42);
    free(w[1]);
    free(w[2]);
    brk_grid_free(map);
    brk_grid_free(ref);
}

/* A small part - the occupied cells within a disc, about 6% of the map -
 * registers through map_mask (what brk_analyze does with what is left). */
static void test_register_arw_small_part(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 240, 180, 37u);
    brk_pose2 truth, p;
    brk_grid *map = make_map(ctx, ref, -2.2, 3.0, 2.0, 300, 300, &truth);
    brk_registration *reg = NULL;
    uint8_t *mask = calloc(300 * 300, 1);
    size_t x, y, part = 0, all = 0;
    double worst = 0.0;
    assert_non_null(mask);
    for (y = 0; y < 300; y++)
        for (x = 0; x < 300; x++)
            if (brk_grid_get(map, x, y) == BRK_CELL_OCCUPIED) {
                double dx = (double)x - 120.0, dy = (double)y - 170.0;
                all++;
                if (dx * dx + dy * dy <= 45.0 * 45.0) {
                    mask[y * 300 + x] = 1;
                    part++;
                }
            }
    assert_true(part > 0 && part < all / 8);
    assert_status_ok(ctx, brk_register_arw_masked(ctx, ref, NULL, map, mask,
                                                  NULL, &reg));
    brk_registration_pose(reg, &p);
    assert_true(brk_registration_get(reg, BRK_REG_MAP_CELLS) == (double)part);
    for (y = 0; y < 300; y++)
        for (x = 0; x < 300; x++)
            if (mask[y * 300 + x]) {
                double d = point_off(p, truth, (double)x, (double)y);
                if (d > worst)
                    worst = d;
            }
    if (angle_error_deg(p.theta, truth.theta) > 1.0 || worst > 1.5)
        fail_msg("part of %zu cells: angle error %.3f deg, worst cell %.2f",
                 part, angle_error_deg(p.theta, truth.theta), worst);
    brk_registration_free(reg);
    free(mask);
    brk_grid_free(map);
    brk_grid_free(ref);
}

/* A window of the dense building centred at (cx, cy), registered: status
 * OK, the rotation within 0.5 degrees, the centre within 3 cells of where
 * the true pose puts it. */
static void check_window(brk_status st, brk_pose2 p, brk_pose2 truth,
                         double cx, double cy)
{
    double off = point_off(p, truth, cx, cy);
    if (st != BRK_OK || angle_error_deg(p.theta, truth.theta) > 0.5 ||
        off > 3.0)
        fail_msg("window at (%.0f, %.0f): status %d, %.2f deg (%.1f, "
                 "%.1f) against %.2f deg (%.1f, %.1f); its centre %.1f "
                 "cells off",
                 cx, cy, (int)st, p.theta * 180.0 / PI, p.tx, p.ty,
                 truth.theta * 180.0 / PI, truth.tx, truth.ty, off);
}

/* Windows of a large building of small rooms (parts of the map, as
 * brk_analyze registers them): on the level their size alone would give
 * (blocks of 64 cells), nearly every block of R holds a wall, and the
 * global stage has nothing to go by; the registration takes the finer
 * level and finds each window's pose. With the coarse level, these four
 * windows of 760 x 760 cells come out 330 to 940 cells off. */
static void test_register_arw_dense_windows(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = dense_building(ctx, 1600, 1600, 5u);
    assert_non_null(ref);
    brk_pose2 truth, p;
    brk_grid *map = make_map(ctx, ref, 0.7, 40.0, -30.0, 1900, 1900, &truth);
    const long centre[4][2] = {{1272, 430}, {430, 847}, {1272, 847},
                               {430, 1264}};
    brki_sim sim;
    uint8_t *mask = calloc(1900 * 1900, 1);
    int k;
    assert_non_null(mask);
    /* the premise: walls in almost every 64-cell block, not in 32-cell */
    assert_status_ok(ctx, brki_sim_init(ctx, &sim, ref, NULL, ref, NULL, 8));
    assert_true(sim.nlevels > 6);
    if (!(sim.lv[6].wall_share > 0.9f && sim.lv[5].wall_share < 0.8f))
        fail_msg("wall share %.2f on 64-cell blocks, %.2f on 32-cell",
                 (double)sim.lv[6].wall_share, (double)sim.lv[5].wall_share);
    brki_sim_free(&sim);
    for (k = 0; k < 4; k++) {
        long cx = centre[k][0], cy = centre[k][1], x, y;
        size_t part = 0;
        brk_registration *reg = NULL;
        brk_status st;
        memset(mask, 0, 1900 * 1900);
        for (y = cy - 380; y < cy + 380; y++)
            for (x = cx - 380; x < cx + 380; x++)
                if (brk_grid_get(map, (size_t)x, (size_t)y) ==
                    BRK_CELL_OCCUPIED) {
                    mask[y * 1900 + x] = 1;
                    part++;
                }
        assert_true(part > 20000);
        brk_ctx_seed(ctx, 3);
        st = brk_register_arw_masked(ctx, ref, NULL, map, mask, NULL, &reg);
        assert_non_null(reg);
        brk_registration_pose(reg, &p);
        check_window(st, p, truth, (double)cx, (double)cy);
        brk_registration_free(reg);
    }
    free(mask);
    brk_grid_free(map);
    brk_grid_free(ref);
}

/* The global level a registration logs ("global level %d"), -1 if none. */
static void level_log(void *ud, brk_log_level level, const char *msg)
{
    const char *p = strstr(msg, "global level ");
    (void)level;
    if (p)
        *(int *)ud = atoi(p + strlen("global level "));
}

/* One window of the dense building as brk_analyze registers it (listed
 * cells, brki_map_part.piece set), with or without a few cells about the
 * occupied cell farthest from it; returns the global level logged and sets
 * *st and *p. */
static int register_window(brk_ctx *ctx, const brk_grid *ref,
                           const brk_grid *map, uint32_t *cells, int far,
                           brk_status *st, brk_pose2 *p)
{
    size_t n = 0, nfar = 0, x, y, fx = 0, fy = 0;
    double fd = 0.0;
    brki_map_part part;
    brk_registration *reg = NULL;
    int level = -1;
    for (y = 0; far && y < 1900; y++)
        for (x = 0; x < 1900; x++)
            if (brk_grid_get(map, x, y) == BRK_CELL_OCCUPIED &&
                hypot((double)x - 1272.0, (double)y - 430.0) > fd) {
                fd = hypot((double)x - 1272.0, (double)y - 430.0);
                fx = x;
                fy = y;
            }
    for (y = 0; y < 1900; y++)
        for (x = 0; x < 1900; x++) {
            int in = x >= 892 && x < 1652 && y >= 50 && y < 810;
            int out = far && x + 30 >= fx && x <= fx + 30 && y + 30 >= fy &&
                      y <= fy + 30;
            if ((in || out) &&
                brk_grid_get(map, x, y) == BRK_CELL_OCCUPIED) {
                cells[n++] = (uint32_t)(y * 1900 + x);
                nfar += (size_t)out;
            }
        }
    /* the premise: a few cells far out, most in the window */
    if (far)
        assert_true(nfar >= 5 && nfar * 50 < n);
    part = brki_map_part_cells(cells, n, NULL, 1);
    brk_ctx_seed(ctx, 3);
    brk_ctx_set_log(ctx, level_log, &level);
    *st = brki_register_arw_cached(ctx, ref, NULL, map, &part, NULL, NULL,
                                   &reg);
    brk_ctx_set_log(ctx, NULL, NULL);
    assert_non_null(reg);
    brk_registration_pose(reg, p);
    brk_registration_free(reg);
    return level;
}

/* A window of brk_analyze with a few cells far out, which stretch its
 * bounding box past the dense rule's bound (0.65 of the reference's
 * diagonal), takes the same finer global level as without them, and
 * registers. */
static void test_register_arw_piece_far_cells(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = dense_building(ctx, 1600, 1600, 5u);
    assert_non_null(ref);
    brk_pose2 truth, p;
    brk_grid *map = make_map(ctx, ref, 0.7, 40.0, -30.0, 1900, 1900, &truth);
    uint32_t *cells = malloc(1900 * 1900 / 4 * sizeof *cells);
    brk_status st;
    int near_level, far_level;
    assert_non_null(cells);
    near_level = register_window(ctx, ref, map, cells, 0, &st, &p);
    far_level = register_window(ctx, ref, map, cells, 1, &st, &p);
    assert_true(near_level >= 1);
    assert_int_equal(far_level, near_level);
    check_window(st, p, truth, 1272.0, 430.0);
    free(cells);
    brk_grid_free(map);
    brk_grid_free(ref);
}

/* A reference with two identical copies of a building side by side: a map
 * of the building fits both. Weight 0 on the left copy leaves only the
 * right one; a low weight (what brk_analyze gives explained cells) makes
 * the right one win; full weight everywhere finds one of the two. */
static void test_register_arw_ref_weight(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *one = building(ctx, 160, 120, 41u), *ref = NULL, *map;
    brk_pose2 truth, right, p;
    brk_registration *reg = NULL;
    size_t W = 2 * 160 + 12, x, y;
    uint8_t *wt = malloc(W * 120);
    static const uint8_t low[2] = {0, 64};
    int k;
    assert_non_null(wt);
    assert_status_ok(ctx, brk_grid_new(ctx, W, 120, &ref));
    for (y = 0; y < 120; y++)
        for (x = 0; x < W; x++) {
            int c = BRK_CELL_UNKNOWN;
            if (x < 160)
                c = brk_grid_get(one, x, y);
            else if (x >= 172)
                c = brk_grid_get(one, x - 172, y);
            brk_grid_set(ref, x, y, (brk_cell)c);
        }
    map = make_map(ctx, one, 2.8, 0.0, 0.0, 210, 210, &truth);
    right = truth;
    right.tx += 172;
    for (k = 0; k < 2; k++) {
        for (y = 0; y < 120; y++)
            for (x = 0; x < W; x++)
                wt[y * W + x] = x < 166 ? low[k] : 255;
        assert_status_ok(ctx, brk_register_arw_masked(ctx, ref, wt, map,
                                                      NULL, NULL, &reg));
        brk_registration_pose(reg, &p);
        if (angle_error_deg(p.theta, right.theta) > 0.5 ||
            cell_error(map, p, right) > 1.5)
            fail_msg("weight %d on the left copy: pose (%.2f deg, %.1f, "
                     "%.1f), want the right copy (%.2f deg, %.1f, %.1f)",
                     low[k], p.theta * 180 / PI, p.tx, p.ty,
                     right.theta * 180 / PI, right.tx, right.ty);
        brk_registration_free(reg);
        reg = NULL;
    }
    /* full weight: either copy, and the other one is the runner-up */
    assert_int_equal(brk_register_arw(ctx, ref, map, NULL, &reg),
                     brk_registration_accepted(reg) ? BRK_OK
                                                    : BRK_E_REJECTED);
    brk_registration_pose(reg, &p);
    assert_true(cell_error(map, p, right) <= 1.5 ||
                cell_error(map, p, truth) <= 1.5);
    assert_true(brk_registration_hypothesis_count(reg) >= 2);
    brk_registration_free(reg);
    free(wt);
    brk_grid_free(map);
    brk_grid_free(ref);
    brk_grid_free(one);
}

static void test_register_arw_resolution_mismatch(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 100, 80, 1u), *map = NULL;
    brk_registration *reg = (brk_registration *)1;
    assert_status_ok(ctx, brk_grid_copy(ctx, ref, &map));
    assert_status_ok(ctx, brk_grid_set_resolution(ref, 0.05));
    assert_status_ok(ctx, brk_grid_set_resolution(map, 0.1));
    assert_status(BRK_E_RESOLUTION,
                  brk_register_arw(ctx, ref, map, NULL, &reg));
    assert_null(reg);
    assert_true(strstr(brk_ctx_last_error(ctx), "0.05") != NULL);
    assert_true(strstr(brk_ctx_last_error(ctx), "0.1") != NULL);
    brk_grid_free(map);
    brk_grid_free(ref);
}

static void test_register_arw_initial_guess_limits(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 200, 150, 17u);
    brk_pose2 truth, p, guess;
    brk_grid *map = make_map(ctx, ref, 0.9, 4.0, -4.0, 250, 250, &truth);
    brk_registration *reg = NULL;
    guess = truth;
    guess.theta += 3.0 * PI / 180;
    guess.tx += 4;
    guess.ty -= 3;
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_ANGLE_RANGE, 10));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_SHIFT_RANGE, 15));
    assert_status_ok(ctx, brk_register_arw(ctx, ref, map, &guess, &reg));
    brk_registration_pose(reg, &p);
    assert_true(angle_error_deg(p.theta, truth.theta) <= 0.5);
    assert_true(cell_error(map, p, truth) <= 1.5);
    brk_registration_free(reg);
    brk_param_reset(ctx);
    brk_grid_free(map);
    brk_grid_free(ref);
}

/* With angle_range and shift_range the result stays that close to the
 * guess, also when the true pose lies outside: every stage of the search
 * keeps to the range, not only the global one. */
static void test_register_arw_initial_range_holds(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 200, 150, 17u);
    brk_pose2 truth, p, guess;
    brk_grid *map = make_map(ctx, ref, 0.9, 4.0, -4.0, 250, 250, &truth);
    brk_registration *reg = NULL;
    double cx = 0.0, cy = 0.0, n = 0.0, gx, gy, rx, ry;
    size_t x, y;
    brk_status st;
    for (y = 0; y < map->height; y++)
        for (x = 0; x < map->width; x++)
            if (brk_grid_get(map, x, y) == BRK_CELL_OCCUPIED) {
                cx += (double)x;
                cy += (double)y;
                n += 1.0;
            }
    cx /= n;
    cy /= n;
    guess = truth;
    guess.theta += 30.0 * PI / 180;
    guess.tx += 40;
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_ANGLE_RANGE, 4));
    assert_status_ok(ctx, brk_param_set(ctx, BRK_PARAM_SHIFT_RANGE, 10));
    st = brk_register_arw(ctx, ref, map, &guess, &reg);
    assert_true(st == BRK_OK || st == BRK_E_REJECTED);
    brk_registration_pose(reg, &p);
    assert_true(angle_error_deg(p.theta, guess.theta) <= 4.0 + 1e-9);
    /* the image of the map's centroid, where shift_range applies */
    gx = cos(guess.theta) * cx - sin(guess.theta) * cy + guess.tx;
    gy = sin(guess.theta) * cx + cos(guess.theta) * cy + guess.ty;
    rx = cos(p.theta) * cx - sin(p.theta) * cy + p.tx;
    ry = sin(p.theta) * cx + cos(p.theta) * cy + p.ty;
    assert_true(fabs(rx - gx) <= 10.5 && fabs(ry - gy) <= 10.5);
    brk_registration_free(reg);
    brk_param_reset(ctx);
    brk_grid_free(map);
    brk_grid_free(ref);
}

static void test_register_arw_result_object(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 180, 140, 19u);
    brk_pose2 truth, p, h0;
    brk_grid *map = make_map(ctx, ref, -0.3, 0.0, 0.0, 230, 230, &truth);
    brk_registration *reg = NULL;
    char *json;
    size_t n, i;
    double score, prev, s;
    assert_status_ok(ctx, brk_register_arw(ctx, ref, map, NULL, &reg));
    brk_registration_pose(reg, &p);
    score = brk_registration_get(reg, BRK_REG_SCORE);
    assert_true(fabs(score - (-brk_registration_get(reg, BRK_REG_D_PSI) +
                              brk_registration_get(reg, BRK_REG_AGREE) -
                              brk_registration_get(reg, BRK_REG_DISAGREE))) <
                1e-6 * (1 + fabs(score)));
    assert_true(brk_registration_get(reg, BRK_REG_OVERLAP) > 0.9);
    assert_true(brk_registration_get(reg, BRK_REG_INLIER_FRACTION) > 0.8);
    assert_true(brk_registration_get(reg, BRK_REG_EVALUATIONS) > 0);
    assert_true(brk_registration_get(reg, BRK_REG_MAP_CELLS) ==
                (double)brk_grid_count(map, BRK_CELL_OCCUPIED));
    assert_true(isnan(brk_registration_get(reg, (brk_reg_value)99)));
    assert_string_equal(brk_registration_reason(reg), "");
    /* hypotheses: [0] is the result, ranked by score */
    assert_true(brk_registration_hypothesis_count(reg) >= 1);
    assert_status_ok(ctx, brk_registration_hypothesis(reg, 0, &h0, &prev));
    assert_memory_equal(&h0, &p, sizeof p);
    for (i = 1; i < brk_registration_hypothesis_count(reg); i++) {
        assert_status_ok(ctx, brk_registration_hypothesis(reg, i, NULL, &s));
        assert_true(s <= prev);
        prev = s;
    }
    assert_status(BRK_E_OUT_OF_RANGE,
                  brk_registration_hypothesis(
                      reg, brk_registration_hypothesis_count(reg), NULL, NULL));
    /* JSON, snprintf-style */
    n = brk_registration_json(reg, 0.05, NULL, 0);
    assert_true(n > 50);
    json = malloc(n + 1);
    assert_non_null(json);
    assert_int_equal(brk_registration_json(reg, 0.05, json, n + 1), n);
    assert_int_equal(strlen(json), n);
    assert_non_null(strstr(json, "\"theta_deg\": "));
    assert_non_null(strstr(json, "\"tx_m\": "));
    assert_non_null(strstr(json, "\"confidence\": "));
    assert_non_null(strstr(json, "\"accepted\": true"));
    assert_non_null(strstr(json, "\"hypotheses\": [{"));
    free(json);
    brk_registration_free(reg);
    brk_registration_free(NULL);
    brk_grid_free(map);
    brk_grid_free(ref);
}

static void test_register_arw_bad_arguments(void **state)
{
    brk_ctx *ctx = *state;
    brk_grid *ref = building(ctx, 60, 60, 1u);
    brk_registration *reg = NULL;
    brk_pose2 bad = {NAN, 0, 0};
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_register_arw(ctx, NULL, ref, NULL, &reg));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_register_arw(ctx, ref, NULL, NULL, &reg));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_register_arw(ctx, ref, ref, NULL, NULL));
    assert_status(BRK_E_INVALID_ARGUMENT,
                  brk_register_arw(ctx, ref, ref, &bad, &reg));
    assert_null(reg);
    brk_grid_free(ref);
}

/* An allocator that fails the n-th allocation and counts live blocks. */
typedef struct failing {
    long countdown, live;
} failing;
static void *f_malloc(void *ud, size_t size)
{
    failing *f = ud;
    void *p;
    if (f->countdown-- == 0)
        return NULL;
    p = malloc(size ? size : 1);
    if (p)
        f->live++;
    return p;
}
static void *f_realloc(void *ud, void *ptr, size_t size)
{
    failing *f = ud;
    void *p;
    if (f->countdown-- == 0)
        return NULL;
    p = realloc(ptr, size ? size : 1);
    if (p && !ptr)
        f->live++;
    return p;
}
static void f_free(void *ud, void *ptr)
{
    failing *f = ud;
    if (ptr)
        f->live--;
    free(ptr);
}

/* Every allocation of a registration may fail: the call then returns
 * BRK_E_NO_MEMORY with *out NULL and leaks nothing. */
static void test_register_arw_out_of_memory(void **state)
{
    brk_ctx *ctx = *state, *fctx = NULL;
    brk_grid *ref = building(ctx, 90, 70, 3u), *map;
    brk_pose2 truth;
    long k;
    int succeeded = 0;
    map = make_map(ctx, ref, 1.0, 0.0, 0.0, 110, 110, &truth);
    for (k = 0; k < 400 && !succeeded; k++) {
        failing f;
        brk_allocator a;
        brk_registration *reg = (brk_registration *)1;
        brk_status st;
        f.countdown = -1;
        f.live = 0;
        a.malloc_fn = f_malloc;
        a.realloc_fn = f_realloc;
        a.free_fn = f_free;
        a.userdata = &f;
        assert_status_ok(ctx, brk_ctx_new_with_allocator(&fctx, 42, &a));
        f.countdown = k;
        st = brk_register_arw(fctx, ref, map, NULL, &reg);
        if (st == BRK_E_NO_MEMORY) {
            assert_null(reg);
        } else {
            assert_true(st == BRK_OK || st == BRK_E_REJECTED);
            assert_non_null(reg);
            brk_registration_free(reg);
            succeeded = 1;
        }
        brk_ctx_free(fctx);
        assert_int_equal(f.live, 0);
    }
    assert_true(succeeded);
    brk_grid_free(map);
    brk_grid_free(ref);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_register_arw_full_circle),
        cmocka_unit_test(test_register_arw_salt_noise),
        cmocka_unit_test(test_register_arw_partial_overlap),
        cmocka_unit_test(test_register_arw_real_maps),
        cmocka_unit_test(test_register_arw_self_is_identity),
        cmocka_unit_test(test_register_arw_same_seed_same_bits),
        cmocka_unit_test(test_register_arw_seeds_agree),
        cmocka_unit_test(test_register_arw_rejects_noise),
        cmocka_unit_test(test_register_arw_rejects_empty),
        cmocka_unit_test(test_register_arw_map_mask),
        cmocka_unit_test(test_register_arw_cells_and_cache_same_bits),
        cmocka_unit_test(test_register_arw_cache_weights_alternate),
        cmocka_unit_test(test_register_arw_small_part),
        cmocka_unit_test(test_register_arw_dense_windows),
        cmocka_unit_test(test_register_arw_piece_far_cells),
        cmocka_unit_test(test_register_arw_ref_weight),
        cmocka_unit_test(test_register_arw_resolution_mismatch),
        cmocka_unit_test(test_register_arw_initial_guess_limits),
        cmocka_unit_test(test_register_arw_initial_range_holds),
        cmocka_unit_test(test_register_arw_result_object),
        cmocka_unit_test(test_register_arw_bad_arguments),
        cmocka_unit_test(test_register_arw_out_of_memory),
    };
    return cmocka_run_group_tests_name("register_arw", tests,
                                       brk_test_ctx_setup,
                                       brk_test_ctx_teardown);
}
