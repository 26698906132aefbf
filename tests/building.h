/* building.h - a large building of small rooms, for the tests of
 * brk_analyze and brk_register_arw and for bench/bench_analyze.c, which all
 * generate the same maps from it: rows of rooms 80 to 199 cells wide along
 * corridors of 30 cells, walls 2 cells thick, two or three doors and three
 * pieces of furniture a room, unknown outside; 0.05 m a cell. Its own LCG,
 * so the maps do not depend on libbrk's PRNG. */
#ifndef BRK_TESTS_BUILDING_H
#define BRK_TESTS_BUILDING_H

#include <brk.h>
#include <stdint.h>

static uint32_t building_lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static void building_fill(brk_grid *g, long x0, long y0, long x1, long y1,
                          brk_cell c)
{
    long x, y, w = (long)brk_grid_width(g), h = (long)brk_grid_height(g);
    for (y = y0 < 0 ? 0 : y0; y <= y1 && y < h; y++)
        for (x = x0 < 0 ? 0 : x0; x <= x1 && x < w; x++)
            brk_grid_set(g, (size_t)x, (size_t)y, c);
}

/* The building of w x h cells (both at least 200) for `seed`; NULL when
 * the grid cannot be made. */
static brk_grid *dense_building(brk_ctx *ctx, size_t w, size_t h,
                                uint32_t seed)
{
    brk_grid *g = NULL;
    long W = (long)w, H = (long)h, x, y, i;
    uint32_t s = seed;
    if (brk_grid_new(ctx, w, h, &g) != BRK_OK)
        return NULL;
    brk_grid_set_resolution(g, 0.05);
    building_fill(g, 0, 0, W - 1, 1, BRK_CELL_OCCUPIED);
    building_fill(g, 0, H - 2, W - 1, H - 1, BRK_CELL_OCCUPIED);
    building_fill(g, 0, 0, 1, H - 1, BRK_CELL_OCCUPIED);
    building_fill(g, W - 2, 0, W - 1, H - 1, BRK_CELL_OCCUPIED);
    for (y = 2; y < H - 2;) {
        long bh = 80 + (long)(building_lcg(&s) % 120);
        if (y + bh > H - 40)
            bh = H - 2 - y;
        for (x = 2; x < W - 2;) {
            long bw = 80 + (long)(building_lcg(&s) % 120), d, e;
            if (x + bw > W - 40)
                bw = W - 2 - x;
            /* a room [x, x+bw) x [y, y+bh) with walls, two doors */
            building_fill(g, x, y, x + bw, y + 1, BRK_CELL_OCCUPIED);
            building_fill(g, x, y + bh - 1, x + bw, y + bh, BRK_CELL_OCCUPIED);
            building_fill(g, x, y, x + 1, y + bh, BRK_CELL_OCCUPIED);
            building_fill(g, x + bw - 1, y, x + bw, y + bh, BRK_CELL_OCCUPIED);
            d = x + 10 + (long)(building_lcg(&s) % (uint32_t)(bw - 30));
            e = y + 10 + (long)(building_lcg(&s) % (uint32_t)(bh - 30));
            building_fill(g, d, y + bh - 1, d + 14, y + bh, BRK_CELL_FREE);
            building_fill(g, x + bw - 1, e, x + bw, e + 14, BRK_CELL_FREE);
            if (building_lcg(&s) % 2)
                building_fill(g, d, y, d + 14, y + 1, BRK_CELL_FREE);
            for (i = 0; i < 3; i++) { /* furniture */
                long fx = x + 8 + (long)(building_lcg(&s) %
                                         (uint32_t)(bw - 30));
                long fy = y + 8 + (long)(building_lcg(&s) %
                                         (uint32_t)(bh - 30));
                long fw = 4 + (long)(building_lcg(&s) % 16);
                long fh = 4 + (long)(building_lcg(&s) % 12);
                building_fill(g, fx, fy, fx + fw, fy + fh, BRK_CELL_OCCUPIED);
            }
            x += bw + (building_lcg(&s) % 3 == 0 ? 30 : 0);
        }
        y += bh + 30;
    }
    return g;
}

#endif
