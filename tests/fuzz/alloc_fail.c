/* alloc_fail.c - every allocation of a call fails in turn: the k-th
 * allocation through the context allocator returns NULL, for every k up to
 * 150 and about 300 spread over the rest of what the call asks for. Each call must then return an error status
 * (BRK_E_NO_MEMORY, or another error for a file it cannot read), leave its
 * out-parameter NULL, free what it took (ASan/valgrind see leaks) and never
 * crash. Covers the map readers (YAML, PNG, PGM), brk_dt_manhattan,
 * brk_register_arw, brk_analyze and the JSON of their results.
 *
 *   alloc_fail DATA_DIR      (tests/data: room.yaml, room.pgm)
 *
 * Built with ASan + UBSan by `make -C tests/fuzz alloc-fail`. */
#define _POSIX_C_SOURCE 200809L

#include <brk.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct budget {
    long left;   /* allocations that still succeed; < 0: no limit */
    long count;  /* allocations asked for */
    long live;   /* allocations not yet freed */
} budget;

static void *b_malloc(void *ud, size_t n)
{
    budget *b = ud;
    void *p;
    b->count++;
    if (b->left == 0)
        return NULL;
    if (b->left > 0)
        b->left--;
    p = malloc(n ? n : 1);
    if (p)
        b->live++;
    return p;
}

static void *b_realloc(void *ud, void *ptr, size_t n)
{
    budget *b = ud;
    void *p;
    b->count++;
    if (b->left == 0)
        return NULL;
    if (b->left > 0)
        b->left--;
    p = realloc(ptr, n ? n : 1);
    if (p && !ptr)
        b->live++;
    return p;
}

static void b_free(void *ud, void *ptr)
{
    budget *b = ud;
    if (ptr)
        b->live--;
    free(ptr);
}

static int failures;

static void bad(const char *what, long k, const char *why)
{
    fprintf(stderr, "alloc_fail: %s, allocation %ld failing: %s\n", what, k,
            why);
    failures++;
}

/* The operations, each on a fresh context with the given budget. */
enum { OP_YAML, OP_PGM, OP_PNG_MEM, OP_DT, OP_REGISTER, OP_ANALYZE, OP_N };
static const char *const op_name[OP_N] = {
    "brk_grid_read (YAML)", "brk_grid_read_pgm", "brk_grid_read_png_mem",
    "brk_dt_manhattan", "brk_register_arw", "brk_analyze"};

static char yaml_path[1024], pgm_path[1024];
static uint8_t png_data[4096];
static size_t png_size;

/* A small broken map: a room, and a copy with its right part turned, on
 * grids of their own (the analysis finds two partitions). */
static brk_status make_pair(brk_ctx *ctx, brk_grid **ref, brk_grid **map)
{
    size_t x, y, w = 48, h = 36;
    brk_status st = brk_grid_new(ctx, w, h, ref);
    if (st != BRK_OK)
        return st;
    st = brk_grid_new(ctx, w, h, map);
    if (st != BRK_OK) {
        brk_grid_free(*ref);
        *ref = NULL;
        return st;
    }
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int wall = x == 0 || y == 0 || x == w - 1 || y == h - 1 ||
                       (x == 20 && y < 25) || (y == 12 && x > 28) ||
                       (x > 6 && x < 12 && y == 28);
            if (!wall)
                continue;
            brk_grid_set(*ref, x, y, BRK_CELL_OCCUPIED);
            if (x < 24) {
                brk_grid_set(*map, x, y, BRK_CELL_OCCUPIED);
            } else {
                /* the right part turned by 20 degrees about (24, 18) */
                double dx = (double)x - 24.0, dy = (double)y - 18.0;
                long qx = lround(24.0 + 0.9397 * dx - 0.3420 * dy);
                long qy = lround(18.0 + 0.3420 * dx + 0.9397 * dy);
                if (qx >= 0 && qy >= 0 && qx < (long)w && qy < (long)h)
                    brk_grid_set(*map, (size_t)qx, (size_t)qy,
                                 BRK_CELL_OCCUPIED);
            }
        }
    return BRK_OK;
}

/* Runs op with the budget; returns the status; *made says whether an
 * object came back. */
static brk_status run(int op, budget *b, int *made)
{
    brk_allocator a = {b_malloc, b_realloc, b_free, NULL};
    brk_ctx *ctx = NULL;
    brk_grid *g = NULL, *ref = NULL, *map = NULL;
    brk_status st;
    a.userdata = b;
    *made = 0;
    st = brk_ctx_new_with_allocator(&ctx, 3, &a);
    if (st != BRK_OK)
        return st;
    brk_param_set(ctx, BRK_PARAM_ARW_ITERATIONS, 40);
    brk_param_set(ctx, BRK_PARAM_ARW_RESTARTS, 2);
    switch (op) {
    case OP_YAML:
        st = brk_grid_read(ctx, yaml_path, &g);
        *made = g != NULL;
        brk_grid_free(g);
        break;
    case OP_PGM:
        st = brk_grid_read_pgm(ctx, pgm_path, &g);
        *made = g != NULL;
        brk_grid_free(g);
        break;
    case OP_PNG_MEM:
        st = brk_grid_read_png_mem(ctx, png_data, png_size, &g);
        *made = g != NULL;
        brk_grid_free(g);
        break;
    case OP_DT: {
        uint32_t out[48 * 36];
        st = make_pair(ctx, &ref, &map);
        if (st == BRK_OK)
            st = brk_dt_manhattan(ctx, ref, BRK_DT_INFINITY, out,
                                  48 * 36, 0, 0);
        *made = st == BRK_OK;
        break;
    }
    case OP_REGISTER: {
        brk_registration *r = NULL;
        st = make_pair(ctx, &ref, &map);
        if (st == BRK_OK)
            st = brk_register_arw(ctx, ref, map, NULL, &r);
        *made = r != NULL;
        if (r) {
            char buf[64];
            (void)brk_registration_json(r, 0.05, buf, sizeof buf);
        }
        brk_registration_free(r);
        if (st == BRK_E_REJECTED)
            st = BRK_OK;
        break;
    }
    case OP_ANALYZE: {
        brk_report *r = NULL;
        st = make_pair(ctx, &ref, &map);
        if (st == BRK_OK)
            st = brk_analyze(ctx, ref, map, &r);
        *made = r != NULL;
        if (r) {
            char buf[64];
            (void)brk_report_json(r, 0.05, 0, buf, sizeof buf);
        }
        brk_report_free(r);
        break;
    }
    }
    brk_grid_free(ref);
    brk_grid_free(map);
    brk_ctx_free(ctx);
    return st;
}

int main(int argc, char **argv)
{
    int op;
    FILE *f;
    if (argc != 2) {
        fprintf(stderr, "usage: alloc_fail DATA_DIR\n");
        return 2;
    }
    snprintf(yaml_path, sizeof yaml_path, "%s/room.yaml", argv[1]);
    snprintf(pgm_path, sizeof pgm_path, "%s/room.pgm", argv[1]);
    /* A PNG of the room, written and read back through the library. */
    {
        brk_ctx *ctx = NULL;
        brk_grid *g = NULL;
        char png_path[1100];
        snprintf(png_path, sizeof png_path, "%s/brk-alloc-fail-%ld.png",
                 getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp",
                 (long)getpid());
        if (brk_ctx_new(&ctx, 1) != BRK_OK ||
            brk_grid_read(ctx, yaml_path, &g) != BRK_OK) {
            fprintf(stderr, "alloc_fail: cannot read %s: %s\n", yaml_path,
                    ctx ? brk_ctx_last_error(ctx) : "");
            return 1;
        }
        if (brk_has_feature(BRK_FEATURE_PNG) &&
            brk_grid_write_png(ctx, g, png_path) == BRK_OK &&
            (f = fopen(png_path, "rb")) != NULL) {
            png_size = fread(png_data, 1, sizeof png_data, f);
            fclose(f);
        }
        remove(png_path);
        brk_grid_free(g);
        brk_ctx_free(ctx);
    }
    for (op = 0; op < OP_N; op++) {
        budget b = {-1, 0, 0};
        long k, total;
        int made;
        brk_status st;
        if (op == OP_PNG_MEM && png_size == 0)
            continue;
        st = run(op, &b, &made);
        if (st != BRK_OK || !made) {
            fprintf(stderr, "alloc_fail: %s fails without a limit: %s\n",
                    op_name[op], brk_strerror(st));
            failures++;
            continue;
        }
        if (b.live != 0)
            bad(op_name[op], -1, "allocations left unfreed");
        total = b.count;
        /* Every one of the first 150, then about 300 spread over the rest
         * (an analysis makes thousands). */
        for (k = 0; k < total;
             k += k < 150 ? 1 : (total / 300 > 1 ? total / 300 : 1)) {
            budget c = {k, 0, 0};
            st = run(op, &c, &made);
            if (c.live != 0)
                bad(op_name[op], k + 1, "allocations left unfreed");
            if (st == BRK_OK && c.count > k)
                bad(op_name[op], k + 1, "BRK_OK although an allocation "
                                        "failed");
            if (st != BRK_OK && made)
                bad(op_name[op], k + 1, "an object came back with an "
                                        "error");
        }
        printf("alloc_fail: %s: %ld allocations, failed in turn\n",
               op_name[op], total);
    }
    if (failures) {
        printf("alloc_fail: %d problems\n", failures);
        return 1;
    }
    return 0;
}
