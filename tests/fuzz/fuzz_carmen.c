/* fuzz_carmen.c - libFuzzer harness of the CARMEN log reader behind
 * brk_perturb_carmen. Grids are capped at 4096 cells so that forged extents
 * are refused quickly and the simulation stays short (about 9000 exec/s;
 * run with TMPDIR=/dev/shm so that the log file stays in memory). */
#define _POSIX_C_SOURCE 200809L /* mkdir, getpid in fuzz_file.h */

#include <brk.h>

#include <stddef.h>
#include <stdint.h>

#include "fuzz_file.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[512];
    brk_ctx *ctx = NULL;
    brk_scenario *s = NULL;
    if (!fuzz_write_file("log.txt", data, size, path, sizeof path))
        return 0;
    if (brk_ctx_new(&ctx, 1) != BRK_OK)
        return 0;
    brk_param_set(ctx, BRK_PARAM_MAX_CELLS, 1 << 12);
    if (brk_perturb_carmen(ctx, path, 0.5, &s) == BRK_OK)
        brk_scenario_free(s);
    else if (s)
        __builtin_trap();
    brk_ctx_free(ctx);
    return 0;
}
