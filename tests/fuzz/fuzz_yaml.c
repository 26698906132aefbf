/* fuzz_yaml.c - libFuzzer harness of the map_server YAML reader. The input
 * is the YAML text; the image it names is looked up beside it, where a tiny
 * valid PGM "img.pgm" is provided so that the whole path is exercised. */
#include <brk.h>

#include <stddef.h>
#include <stdint.h>

#include "fuzz_file.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int have_image;
    static const uint8_t pgm[] = "P5\n4 3\n255\n\0\xfe\xcd\0\xfe\xfe\xfe\0"
                                 "\xcd\xcd\0\0";
    char path[512], img[512];
    brk_ctx *ctx = NULL;
    brk_grid *g = NULL;
    if (!have_image) {
        if (!fuzz_write_file("img.pgm", pgm, 4 * 3 + 11, img, sizeof img))
            return 0;
        have_image = 1;
    }
    if (!fuzz_write_file("map.yaml", data, size, path, sizeof path))
        return 0;
    if (brk_ctx_new(&ctx, 1) != BRK_OK)
        return 0;
    brk_param_set(ctx, BRK_PARAM_MAX_CELLS, 1 << 22);
    if (brk_grid_read_yaml(ctx, path, &g) == BRK_OK)
        brk_grid_free(g);
    else if (g)
        __builtin_trap();
    brk_ctx_free(ctx);
    return 0;
}
