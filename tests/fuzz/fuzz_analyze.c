/* fuzz_analyze.c - libFuzzer harness of brk_analyze on small grids. The
 * input's first two bytes give the width and height (1..32) of both the
 * reference and the map (low five bits); the following bytes are their
 * cells (low two bits: free, occupied, unknown, occupied). The top three
 * bits of the two first bytes pick parameters (all 0: the defaults):
 *   byte 0: 1 short walks (arw_iterations 30, arw_restarts 2),
 *           2 tiny partitions (min_partition 0, min_partition_cells 1),
 *           4 one hypothesis, one level;
 *   byte 1: 1 dist_max 1, 2 explained_weight 0,
 *           4 mask_dist 1 and direction_tol 90. */
#include <brk.h>

#include <stddef.h>
#include <stdint.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t cells[2][32 * 32];
    size_t w, h, i, k;
    unsigned p, q;
    brk_ctx *ctx = NULL;
    brk_grid *g[2] = {NULL, NULL};
    brk_report *r = NULL;
    static const uint8_t code[4] = {BRK_CELL_FREE, BRK_CELL_OCCUPIED,
                                    BRK_CELL_UNKNOWN, BRK_CELL_OCCUPIED};
    if (size < 2)
        return 0;
    w = 1 + data[0] % 32;
    h = 1 + data[1] % 32;
    p = data[0] >> 5;
    q = data[1] >> 5;
    data += 2;
    size -= 2;
    memset(cells, 0, sizeof cells);
    for (k = 0; k < 2; k++)
        for (i = 0; i < w * h; i++) {
            size_t j = k * w * h + i;
            cells[k][i] = j < size ? code[data[j] & 3] : BRK_CELL_FREE;
        }
    if (brk_ctx_new(&ctx, 7) != BRK_OK)
        return 0;
    {
        if (p & 1) {
            brk_param_set(ctx, BRK_PARAM_ARW_ITERATIONS, 30);
            brk_param_set(ctx, BRK_PARAM_ARW_RESTARTS, 2);
        }
        if (p & 2) {
            brk_param_set(ctx, BRK_PARAM_MIN_PARTITION, 0);
            brk_param_set(ctx, BRK_PARAM_MIN_PARTITION_CELLS, 1);
        }
        if (p & 4) {
            brk_param_set(ctx, BRK_PARAM_HYPOTHESES, 1);
            brk_param_set(ctx, BRK_PARAM_LEVELS, 1);
        }
        if (q & 1)
            brk_param_set(ctx, BRK_PARAM_DIST_MAX, 1);
        if (q & 2)
            brk_param_set(ctx, BRK_PARAM_EXPLAINED_WEIGHT, 0);
        if (q & 4) {
            brk_param_set(ctx, BRK_PARAM_MASK_DIST, 1);
            brk_param_set(ctx, BRK_PARAM_DIRECTION_TOL, 90);
        }
    }
    for (k = 0; k < 2; k++)
        if (brk_grid_wrap(ctx, cells[k], w, h, (ptrdiff_t)w, 1,
                          BRK_WRAP_CODES, &g[k]) != BRK_OK)
            __builtin_trap();
    if (brk_analyze(ctx, g[0], g[1], &r) == BRK_OK) {
        size_t n = brk_report_partition_count(r), cells_sum = 0;
        for (i = 0; i < n; i++)
            cells_sum += (size_t)brk_report_partition(r, i, BRK_PART_CELLS);
        if (cells_sum > brk_report_occupied_cells(r))
            __builtin_trap();
        brk_report_free(r);
    } else if (r) {
        __builtin_trap();
    }
    brk_grid_free(g[0]);
    brk_grid_free(g[1]);
    brk_ctx_free(ctx);
    return 0;
}
