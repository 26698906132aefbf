/* brk_test.h - shared helpers of the cmocka unit tests. */
#ifndef BRK_TEST_H
#define BRK_TEST_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <brk.h>

/* Fails with the status text and the context's message. */
#define assert_status_ok(ctx, expr)                                        \
    do {                                                                   \
        brk_status st_ = (expr);                                           \
        if (st_ != BRK_OK)                                                 \
            fail_msg("%s: %s (%s)", #expr, brk_strerror(st_),              \
                     brk_ctx_last_error(ctx));                             \
    } while (0)

#define assert_status(expected, expr) \
    assert_int_equal((int)(expected), (int)(expr))

/* Directory of tests/data (BRK_TEST_DATA, set by both builds). */
static inline const char *brk_test_data(void)
{
    const char *d = getenv("BRK_TEST_DATA");
    return d ? d : "tests/data";
}

/* Path of ../shared/maps when it exists (tests may use it but must not fail
 * without it): BRK_SHARED_MAPS, else ../shared/maps. NULL if absent. */
static inline const char *brk_test_shared_maps(void)
{
    const char *d = getenv("BRK_SHARED_MAPS");
    FILE *f;
    static char buf[4096];
    if (!d)
        d = "../shared/maps";
    snprintf(buf, sizeof buf, "%s/SOURCES.md", d);
    f = fopen(buf, "r");
    if (!f)
        return NULL;
    fclose(f);
    snprintf(buf, sizeof buf, "%s", d);
    return buf;
}

/* A context with a fixed seed for a group or test state. */
static inline int brk_test_ctx_setup(void **state)
{
    brk_ctx *ctx = NULL;
    if (brk_ctx_new(&ctx, 42) != BRK_OK)
        return -1;
    *state = ctx;
    return 0;
}

static inline int brk_test_ctx_teardown(void **state)
{
    brk_ctx_free((brk_ctx *)*state);
    return 0;
}

/* ---- rooms and broken maps ---------------------------------------------
 * For the tests of the analysis (test_analyze, test_mask, test_split),
 * which define BRK_TEST_ROOMS before including this header: rooms() makes
 * a reference, break_map() a map whose pieces are drawn from it under
 * rigid motions of their own, with the true label of every cell. Other
 * tests have helpers of the same names. */
#ifdef BRK_TEST_ROOMS

#include <math.h>

#define BRK_TEST_PI 3.14159265358979323846

/* ---- a room-like reference ------------------------------------------ */

/* A small LCG for the layouts, independent of the library's PRNG. */
static inline uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static inline void fill(brk_grid *g, long x0, long y0, long x1, long y1,
                        brk_cell c)
{
    long x, y, w = (long)brk_grid_width(g), h = (long)brk_grid_height(g);
    for (y = y0; y <= y1; y++)
        for (x = x0; x <= x1; x++)
            if (x >= 0 && y >= 0 && x < w && y < h)
                brk_grid_set(g, (size_t)x, (size_t)y, c);
}

static inline void outline(brk_grid *g, long x0, long y0, long x1,
                           long y1)
{
    fill(g, x0, y0, x1, y0, BRK_CELL_OCCUPIED);
    fill(g, x0, y1, x1, y1, BRK_CELL_OCCUPIED);
    fill(g, x0, y0, x0, y1, BRK_CELL_OCCUPIED);
    fill(g, x1, y0, x1, y1, BRK_CELL_OCCUPIED);
}

/* Walls 2 cells thick, rooms of uneven size with doors, furniture
 * outlines, pillars and a slanted wall: no symmetry to confuse a match. */
static inline brk_grid *rooms(brk_ctx *ctx, size_t w, size_t h,
                               uint32_t seed)
{
    brk_grid *g = NULL;
    long W = (long)w, H = (long)h, i, t;
    long vx[3], hy[2];
    uint32_t s = seed;
    assert_status_ok(ctx, brk_grid_new(ctx, w, h, &g));
    fill(g, 0, 0, W - 1, 1, BRK_CELL_OCCUPIED);
    fill(g, 0, H - 2, W - 1, H - 1, BRK_CELL_OCCUPIED);
    fill(g, 0, 0, 1, H - 1, BRK_CELL_OCCUPIED);
    fill(g, W - 2, 0, W - 1, H - 1, BRK_CELL_OCCUPIED);
    vx[0] = W * 27 / 100;
    vx[1] = W * 52 / 100;
    vx[2] = W * 78 / 100;
    hy[0] = H * 40 / 100;
    hy[1] = H * 63 / 100;
    /* vertical walls, the middle one only in the upper half */
    fill(g, vx[0], 0, vx[0] + 1, H - 1, BRK_CELL_OCCUPIED);
    fill(g, vx[1], 0, vx[1] + 1, hy[1], BRK_CELL_OCCUPIED);
    fill(g, vx[2], hy[0], vx[2] + 1, H - 1, BRK_CELL_OCCUPIED);
    /* horizontal walls of different extent */
    fill(g, 0, hy[0], vx[1], hy[0] + 1, BRK_CELL_OCCUPIED);
    fill(g, vx[1], hy[1], W - 1, hy[1] + 1, BRK_CELL_OCCUPIED);
    /* doors */
    for (i = 0; i < 3; i++) {
        long y = 8 + (long)(lcg(&s) % (uint32_t)(H - 30));
        fill(g, vx[i], y, vx[i] + 1, y + 11, BRK_CELL_FREE);
    }
    for (i = 0; i < 2; i++) {
        long x0 = i ? vx[1] : 0, x1 = i ? W : vx[1];
        long x = x0 + 6 + (long)(lcg(&s) % (uint32_t)(x1 - x0 - 24));
        fill(g, x, hy[i], x + 11, hy[i] + 1, BRK_CELL_FREE);
    }
    /* furniture outlines and pillars */
    for (i = 0; i < 14; i++) {
        long x = 6 + (long)(lcg(&s) % (uint32_t)(W - 40));
        long y = 6 + (long)(lcg(&s) % (uint32_t)(H - 40));
        long bw = 5 + (long)(lcg(&s) % 20), bh = 4 + (long)(lcg(&s) % 14);
        outline(g, x, y, x + bw, y + bh);
    }
    for (i = 0; i < 10; i++) {
        long x = 4 + (long)(lcg(&s) % (uint32_t)(W - 10));
        long y = 4 + (long)(lcg(&s) % (uint32_t)(H - 10));
        fill(g, x, y, x + 2, y + 2, BRK_CELL_OCCUPIED);
    }
    /* a slanted wall in the lower left room */
    for (t = 0; t < W / 5; t++) {
        long x = 8 + t, y = H - 10 - t / 2;
        fill(g, x, y, x + 1, y, BRK_CELL_OCCUPIED);
    }
    return g;
}

/* ---- breaking it ---------------------------------------------------- */

/* A piece of R that the broken map draws with its own rigid motion A:
 * q = Rot(phi) (p - c) + c + d. Cells of R inside [x0, x1] x [y0, y1] go
 * to the first exclusive piece containing them, else to piece 0 (the rest);
 * an `again` piece draws its cells once more (the robot came back). */
typedef struct piece {
    long x0, y0, x1, y1;
    double phi_deg, cx, cy, dx, dy;
    int again;
} piece;

typedef struct broken {
    brk_grid *map;
    size_t n;            /* pieces                                */
    size_t cells[8];     /* map cells drawn by each piece          */
    brk_pose2 truth[8];  /* T = A^-1: map cells -> reference cells */
    uint16_t *labels;    /* truth label of every map cell          */
} broken;

static inline void apply(const piece *p, double x, double y, double *qx,
                         double *qy)
{
    double a = p->phi_deg * BRK_TEST_PI / 180.0, c = cos(a), s = sin(a);
    *qx = c * (x - p->cx) - s * (y - p->cy) + p->cx + p->dx;
    *qy = s * (x - p->cx) + c * (y - p->cy) + p->cy + p->dy;
}

static inline brk_pose2 inverse_of(const piece *p)
{
    /* A(p) = Rot p + (c + d - Rot c)  =>  A^-1(q) = Rot^T q - Rot^T (c + d
     * - Rot c) = Rot^T q + (c - Rot^T (c + d)). */
    double a = p->phi_deg * BRK_TEST_PI / 180.0, c = cos(a), s = sin(a);
    double ex = p->cx + p->dx, ey = p->cy + p->dy;
    brk_pose2 t;
    t.theta = -a;
    t.tx = p->cx - (c * ex + s * ey);
    t.ty = p->cy - (-s * ex + c * ey);
    return t;
}

static inline int inside(const piece *p, size_t x, size_t y)
{
    return (long)x >= p->x0 && (long)x <= p->x1 && (long)y >= p->y0 &&
           (long)y <= p->y1;
}

static inline void draw(broken *b, size_t k, const piece *p, double x,
                        double y)
{
    double qx, qy;
    long X, Y;
    size_t mw = brk_grid_width(b->map), mh = brk_grid_height(b->map);
    apply(p, x, y, &qx, &qy);
    X = (long)floor(qx + 0.5);
    Y = (long)floor(qy + 0.5);
    if (X < 0 || Y < 0 || X >= (long)mw || Y >= (long)mh)
        return;
    if (brk_grid_get(b->map, (size_t)X, (size_t)Y) == BRK_CELL_OCCUPIED)
        return;
    brk_grid_set(b->map, (size_t)X, (size_t)Y, BRK_CELL_OCCUPIED);
    b->labels[(size_t)Y * mw + (size_t)X] = (uint16_t)(k + 1);
    b->cells[k]++;
}

static inline void break_map(brk_ctx *ctx, const brk_grid *ref,
                             const piece *pieces, size_t n, size_t mw,
                             size_t mh, broken *b)
{
    size_t x, y, k;
    memset(b, 0, sizeof *b);
    b->n = n;
    assert_status_ok(ctx, brk_grid_new(ctx, mw, mh, &b->map));
    b->labels = calloc(mw * mh, sizeof *b->labels);
    assert_non_null(b->labels);
    for (k = 0; k < n; k++)
        b->truth[k] = inverse_of(&pieces[k]);
    for (y = 0; y < brk_grid_height(ref); y++)
        for (x = 0; x < brk_grid_width(ref); x++) {
            size_t owner = 0;
            if (brk_grid_get(ref, x, y) != BRK_CELL_OCCUPIED)
                continue;
            for (k = 1; k < n; k++)
                if (!pieces[k].again && inside(&pieces[k], x, y)) {
                    owner = k;
                    break;
                }
            draw(b, owner, &pieces[owner], (double)x, (double)y);
            for (k = 1; k < n; k++)
                if (pieces[k].again && inside(&pieces[k], x, y))
                    draw(b, k, &pieces[k], (double)x, (double)y);
        }
}

static inline void broken_free(broken *b)
{
    brk_grid_free(b->map);
    free(b->labels);
}

#endif /* BRK_TEST_ROOMS */

#endif
