/* fuzz_yaml.c - libFuzzer harness of the map_server YAML reader, on the
 * text in memory (brki_grid_read_yaml_text, which brk_grid_read_yaml calls
 * after reading the file): no file is written per input. The image the
 * YAML names is looked up in a scratch directory where a tiny valid PGM
 * "img.pgm" and PNG "img.png" exist, so that the whole path is exercised. */
#define _POSIX_C_SOURCE 200809L /* mkdir, getpid in fuzz_file.h */

#include "io_internal.h"

#include <stddef.h>
#include <stdint.h>

#include "fuzz_file.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int have_image;
    static char dir[512];
    static const uint8_t pgm[] = "P5\n4 3\n255\n\0\xfe\xcd\0\xfe\xfe\xfe\0"
                                 "\xcd\xcd\0\0";
    static const uint8_t png[] = { /* corpus/png/grey8.png, 8 x 6 */
        0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d,
        0x49, 0x48, 0x44, 0x52, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x06,
        0x08, 0x00, 0x00, 0x00, 0x00, 0xdb, 0x6e, 0x80, 0x27, 0x00, 0x00, 0x00,
        0x25, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x1d, 0x88, 0x87, 0x09, 0x00,
        0x00, 0x0c, 0xc2, 0xf2, 0xff, 0x6f, 0xbe, 0x24, 0x4d, 0x35, 0xe0, 0xa2,
        0x11, 0x05, 0x41, 0xd3, 0xa5, 0xab, 0x25, 0xbf, 0xbe, 0x75, 0x31, 0xf9,
        0xf5, 0x00, 0xd3, 0x3d, 0x16, 0x83, 0xdc, 0xe6, 0xa2, 0x32, 0x00, 0x00,
        0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
    brk_ctx *ctx = NULL;
    brk_grid *g = NULL;
    if (!have_image) {
        char img[512];
        if (!fuzz_write_file("img.pgm", pgm, 4 * 3 + 11, img, sizeof img) ||
            !fuzz_write_file("img.png", png, sizeof png, img, sizeof img) ||
            !fuzz_scratch_dir(dir, sizeof dir))
            return 0;
        have_image = 1;
    }
    if (brk_ctx_new(&ctx, 1) != BRK_OK)
        return 0;
    brk_param_set(ctx, BRK_PARAM_MAX_CELLS, 1 << 22);
    if (brki_grid_read_yaml_text(ctx, "map.yaml", (const char *)data, size,
                                 dir, &g) == BRK_OK) {
        (void)brk_grid_count(g, BRK_CELL_OCCUPIED);
        brk_grid_free(g);
    } else if (g) {
        __builtin_trap(); /* a failure must leave *out NULL */
    }
    brk_ctx_free(ctx);
    return 0;
}
