/* bench_dt.c - speed of brk_dt_manhattan() in nanoseconds per cell.
 *
 *   make bench && build/bench/bench_dt [--sizes 1024,2048,4096,8192]
 *       [--runs N] [--write DIR] [--tsv]
 *
 * For each size N, three N x N grids from a fixed-seed generator:
 *   sparse  independent random occupied cells, 1%;
 *   map     a synthetic floor plan: rooms split recursively, walls one or
 *           two cells thick with doors, furniture outlines and a little
 *           salt noise, about 3% occupied (real maps: 2-5%);
 *   dense   independent random occupied cells, 4% (the worst case for the
 *           row sweeps, which skip empty stretches).
 * Each is wrapped (no copy, BRK_WRAP_CODES) and transformed into a
 * row-major uint32 buffer. The floor plan is also timed in MATLAB's layout
 * (a column-major copy of the grid into a column-major buffer: "map-cm")
 * and from the row-major grid into a column-major buffer ("map-rc", which
 * reads the grid across its rows); the best of --runs runs is printed, both in
 * wall-clock time and in CPU time of the process (which on a busy shared
 * machine leaves out the time other programs held the core). --write DIR
 * stores every grid as DIR/<kind>_<N>.u8 (N*N bytes, 1 = occupied, row-
 * major) so that bench/bench_dt_opencv.py can time OpenCV on the same
 * cells. Figures are printed, never asserted.
 */
#define _POSIX_C_SOURCE 200809L
#include <brk.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Wall-clock time, and the CPU time of the process: on a shared machine
 * the second leaves out the time other programs had the core. */
static double clock_s(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* splitmix64: the generator of every grid. */
static uint64_t next(uint64_t *s)
{
    uint64_t z = (*s += UINT64_C(0x9e3779b97f4a7c15));
    z = (z ^ (z >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94d049bb133111eb);
    return z ^ (z >> 31);
}
static size_t below(uint64_t *s, size_t n) { return (size_t)(next(s) % n); }

static void salt(uint8_t *g, size_t n, uint64_t *s, unsigned ppm)
{
    size_t i;
    for (i = 0; i < n * n; i++)
        if (next(s) % 1000000u < ppm)
            g[i] = 1;
}

static void hline(uint8_t *g, size_t n, size_t y, size_t x0, size_t x1)
{
    for (; x0 < x1 && x0 < n; x0++)
        g[y * n + x0] = 1;
}
static void vline(uint8_t *g, size_t n, size_t x, size_t y0, size_t y1)
{
    for (; y0 < y1 && y0 < n; y0++)
        g[y0 * n + x] = 1;
}

/* Rooms by recursive splitting of [x0,x1) x [y0,y1). */
static void rooms(uint8_t *g, size_t n, uint64_t *s, size_t x0, size_t y0,
                  size_t x1, size_t y1, size_t depth)
{
    size_t w = x1 - x0, h = y1 - y0, t = 1 + below(s, 2), k;
    if (depth > 40 || (w < 160 && h < 160) || w < 40 || h < 40) {
        /* Furniture: a box outline in half of the rooms. */
        if (w > 30 && h > 30 && below(s, 2)) {
            size_t bw = 5 + below(s, w / 3), bh = 5 + below(s, h / 3);
            size_t bx = x0 + 5 + below(s, w - bw - 8);
            size_t by = y0 + 5 + below(s, h - bh - 8);
            hline(g, n, by, bx, bx + bw);
            hline(g, n, by + bh, bx, bx + bw);
            vline(g, n, bx, by, by + bh);
            vline(g, n, bx + bw, by, by + bh + 1);
        }
        return;
    }
    if (w >= h) {
        size_t x = x0 + w / 4 + below(s, w / 2), door = y0 + below(s, h - 16);
        for (k = 0; k < t; k++) {
            vline(g, n, x + k, y0, door);
            vline(g, n, x + k, door + 8 + below(s, 8), y1);
        }
        rooms(g, n, s, x0, y0, x, y1, depth + 1);
        rooms(g, n, s, x + t, y0, x1, y1, depth + 1);
    } else {
        size_t y = y0 + h / 4 + below(s, h / 2), door = x0 + below(s, w - 16);
        for (k = 0; k < t; k++) {
            hline(g, n, y + k, x0, door);
            hline(g, n, y + k, door + 8 + below(s, 8), x1);
        }
        rooms(g, n, s, x0, y0, x1, y, depth + 1);
        rooms(g, n, s, x0, y + t, x1, y1, depth + 1);
    }
}

static void make_grid(uint8_t *g, size_t n, int kind, uint64_t seed)
{
    uint64_t s = seed;
    memset(g, 0, n * n);
    if (kind == 0) {
        salt(g, n, &s, 10000);
    } else if (kind == 1) {
        /* The outer wall, the rooms, noise. */
        hline(g, n, 2, 2, n - 2);
        hline(g, n, n - 3, 2, n - 2);
        vline(g, n, 2, 2, n - 2);
        vline(g, n, n - 3, 2, n - 2);
        rooms(g, n, &s, 3, 3, n - 3, n - 3, 0);
        salt(g, n, &s, 1000);
    } else {
        salt(g, n, &s, 40000);
    }
}

static const char *kinds[] = {"sparse", "map", "dense"};

/* Best wall-clock and CPU seconds of `runs` transforms of g into out with
 * the given output strides. */
static int time_dt(brk_ctx *ctx, const brk_grid *g, uint32_t *out,
                   size_t cells, ptrdiff_t rs, ptrdiff_t cs, int runs,
                   double *wall, double *cpu)
{
    int r;
    *wall = *cpu = 1e30;
    for (r = 0; r < runs; r++) {
        double t = clock_s(CLOCK_MONOTONIC);
        double c = clock_s(CLOCK_PROCESS_CPUTIME_ID);
        if (brk_dt_manhattan(ctx, g, BRK_DT_INFINITY, out, cells, rs, cs) !=
            BRK_OK) {
            fprintf(stderr, "bench_dt: %s\n", brk_ctx_last_error(ctx));
            return -1;
        }
        c = clock_s(CLOCK_PROCESS_CPUTIME_ID) - c;
        t = clock_s(CLOCK_MONOTONIC) - t;
        if (t < *wall)
            *wall = t;
        if (c < *cpu)
            *cpu = c;
    }
    return 0;
}

static void report(int tsv, size_t n, const char *name, double dens,
                   double wall, double cpu)
{
    double cells = (double)n * (double)n;
    if (tsv)
        printf("%zu\t%s\t%.5f\t%.4f\t%.4f\n", n, name, dens,
               wall * 1e9 / cells, cpu * 1e9 / cells);
    else
        printf("%6zu %-7s %7.2f%% %10.2f %9.3f %9.3f\n", n, name,
               100.0 * dens, wall * 1e3, wall * 1e9 / cells,
               cpu * 1e9 / cells);
    fflush(stdout);
}

int main(int argc, char **argv)
{
    size_t sizes[16] = {1024, 2048, 4096, 8192}, nsizes = 4, si;
    int runs = 5, tsv = 0, i, kind;
    const char *write_dir = NULL;
    brk_ctx *ctx = NULL;

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--sizes") == 0 && i + 1 < argc) {
            char *p = argv[++i], *end;
            nsizes = 0;
            while (*p && nsizes < 16) {
                unsigned long v = strtoul(p, &end, 10);
                if (end == p || v < 16 || v > 65536) {
                    fprintf(stderr, "bench_dt: bad --sizes\n");
                    return 2;
                }
                sizes[nsizes++] = v;
                p = *end == ',' ? end + 1 : end;
            }
        } else if (strcmp(argv[i], "--runs") == 0 && i + 1 < argc) {
            runs = atoi(argv[++i]);
            if (runs < 1)
                runs = 1;
        } else if (strcmp(argv[i], "--write") == 0 && i + 1 < argc) {
            write_dir = argv[++i];
        } else if (strcmp(argv[i], "--tsv") == 0) {
            tsv = 1;
        } else {
            fprintf(stderr,
                    "usage: bench_dt [--sizes N,N,...] [--runs N] "
                    "[--write DIR] [--tsv]\n");
            return strcmp(argv[i], "-h") == 0 ? 0 : 2;
        }
    }
    if (brk_ctx_new(&ctx, 1) != BRK_OK)
        return 1;
    if (!tsv)
        printf("libbrk %s brk_dt_manhattan, best of %d runs\n"
               "%6s %-7s %8s %10s %9s %9s\n"
               "%6s %-7s %8s %10s %9s %9s\n",
               brk_version_string(), runs, "size", "grid", "occupied",
               "wall", "wall", "cpu", "", "", "", "ms", "ns/cell",
               "ns/cell");
    for (si = 0; si < nsizes; si++) {
        size_t n = sizes[si], cells = n * n, occ, j;
        uint8_t *g = malloc(cells);
        uint32_t *out = malloc(cells * sizeof *out);
        if (!g || !out) {
            fprintf(stderr, "bench_dt: out of memory at %zu\n", n);
            return 1;
        }
        /* Touch the output once so that page faults are not timed. */
        memset(out, 0, cells * sizeof *out);
        for (kind = 0; kind < 3; kind++) {
            brk_grid *grid = NULL;
            double best, best_cpu;
            make_grid(g, n, kind, UINT64_C(0x5eed) + (uint64_t)kind);
            for (occ = 0, j = 0; j < cells; j++)
                occ += g[j];
            if (write_dir) {
                char path[4096];
                FILE *f;
                snprintf(path, sizeof path, "%s/%s_%zu.u8", write_dir,
                         kinds[kind], n);
                f = fopen(path, "wb");
                if (!f || fwrite(g, 1, cells, f) != cells || fclose(f)) {
                    fprintf(stderr, "bench_dt: cannot write %s\n", path);
                    return 1;
                }
            }
            if (brk_grid_wrap(ctx, g, n, n, (ptrdiff_t)n, 1, BRK_WRAP_CODES,
                              &grid) != BRK_OK) {
                fprintf(stderr, "bench_dt: %s\n", brk_ctx_last_error(ctx));
                return 1;
            }
            if (time_dt(ctx, grid, out, cells, 0, 0, runs, &best,
                        &best_cpu) != 0)
                return 1;
            report(tsv, n, kinds[kind], (double)occ / (double)cells, best,
                   best_cpu);
            if (kind == 1 && !tsv) {
                /* MATLAB: column-major grid, column-major distances. */
                uint8_t *cm = malloc(cells);
                brk_grid *cg = NULL;
                size_t x, y;
                if (!cm)
                    return 1;
                for (y = 0; y < n; y++)
                    for (x = 0; x < n; x++)
                        cm[x * n + y] = g[y * n + x];
                if (brk_grid_wrap(ctx, cm, n, n, 1, (ptrdiff_t)n,
                                  BRK_WRAP_CODES, &cg) != BRK_OK ||
                    time_dt(ctx, cg, out, cells, 1, (ptrdiff_t)n, runs,
                            &best, &best_cpu) != 0)
                    return 1;
                report(tsv, n, "map-cm", (double)occ / (double)cells, best,
                       best_cpu);
                brk_grid_free(cg);
                free(cm);
                if (time_dt(ctx, grid, out, cells, 1, (ptrdiff_t)n, runs,
                            &best, &best_cpu) != 0)
                    return 1;
                report(tsv, n, "map-rc", (double)occ / (double)cells, best,
                       best_cpu);
            }
            brk_grid_free(grid);
        }
        free(g);
        free(out);
    }
    brk_ctx_free(ctx);
    return 0;
}
