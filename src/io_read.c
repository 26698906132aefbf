/* io_read.c - brk_grid_read: a map file of any format, told by its
 * content (PNG or PGM signature, else map_server YAML). The top of the io
 * files: it calls the readers of io_png.c, io_pgm.c and io_yaml.c. */
#include "io_internal.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

brk_status brk_grid_read(brk_ctx *ctx, const char *path, brk_grid **out)
{
    uint8_t head[8];
    size_t n;
    FILE *f;
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_read: out is NULL");
    *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!path)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_read: path is NULL");
    f = fopen(path, "rb");
    if (!f)
        return brki_error(ctx, BRK_E_IO, "%s: cannot open: %s", path,
                          strerror(errno));
    n = fread(head, 1, sizeof head, f);
    if (n < sizeof head && ferror(f)) {
        int e = errno;
        fclose(f);
        return brki_error(ctx, BRK_E_IO, "%s: cannot read: %s", path,
                          strerror(e));
    }
    fclose(f);
    if (brki_is_png(head, n))
        return brk_grid_read_png(ctx, path, out);
    if (brki_is_pgm(head, n))
        return brk_grid_read_pgm(ctx, path, out);
    return brk_grid_read_yaml(ctx, path, out);
}
