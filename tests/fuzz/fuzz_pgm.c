/* fuzz_pgm.c - libFuzzer harness of the PGM reader (brk_grid_read_pgm_mem). */
#include <brk.h>

#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    brk_ctx *ctx = NULL;
    brk_grid *g = NULL;
    if (brk_ctx_new(&ctx, 1) != BRK_OK)
        return 0;
    /* Keep forged dimensions cheap: the reader must refuse them first. */
    brk_param_set(ctx, BRK_PARAM_MAX_CELLS, 1 << 22);
    if (brk_grid_read_pgm_mem(ctx, data, size, &g) == BRK_OK) {
        (void)brk_grid_count(g, BRK_CELL_OCCUPIED);
        brk_grid_free(g);
    } else if (g) {
        __builtin_trap(); /* a failure must leave *out NULL */
    }
    brk_ctx_free(ctx);
    return 0;
}
