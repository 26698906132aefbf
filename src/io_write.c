/* io_write.c - image files: brk_image_write (PNG through io_png.c, PGM
 * and PPM here) and the map_saver images of grids, brk_grid_write_pgm and
 * brk_grid_write_png (the YAML writer's image too). */
#include "io_internal.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

/* ---- PGM / PPM -------------------------------------------------------- */

static brk_status pnm_encode(brk_ctx *ctx, brki_out *o, const uint8_t *px,
                             size_t w, size_t h, int channels, int bit_depth,
                             size_t row_stride)
{
    FILE *f = (FILE *)o->file;
    size_t y, x, n = w * (size_t)channels;
    size_t bps = bit_depth == 16 ? 2 : 1;
    uint8_t *row;
    brk_status st = BRK_OK;
    if (fprintf(f, "P%c\n%zu %zu\n%u\n", channels == 1 ? '5' : '6', w, h,
                bit_depth == 16 ? 65535u : 255u) < 0)
        return brki_error(ctx, BRK_E_IO, "%s: cannot write: %s", o->path,
                          strerror(errno));
    row = brki_alloc_n(o->alloc, n, bps);
    if (!row)
        return brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory", o->path);
    for (y = 0; y < h && st == BRK_OK; y++) {
        const uint8_t *src = px + y * row_stride;
        if (bps == 1) {
            memcpy(row, src, n);
        } else {
            /* Native uint16_t samples to big-endian. */
            for (x = 0; x < n; x++) {
                uint16_t v;
                memcpy(&v, src + 2 * x, 2);
                row[2 * x] = (uint8_t)(v >> 8);
                row[2 * x + 1] = (uint8_t)(v & 0xff);
            }
        }
        if (fwrite(row, bps, n, f) != n)
            st = brki_error(ctx, BRK_E_IO, "%s: cannot write: %s", o->path,
                            strerror(errno));
    }
    brki_free(o->alloc, row);
    return st;
}

/* ---- brk_image_write --------------------------------------------------- */

static int ext_is(const char *path, const char *ext)
{
    size_t lp = strlen(path), le = strlen(ext), i;
    if (lp < le)
        return 0;
    for (i = 0; i < le; i++) {
        char c = path[lp - le + i];
        if (c >= 'A' && c <= 'Z')
            c = (char)(c - 'A' + 'a');
        if (c != ext[i])
            return 0;
    }
    return 1;
}

/* brk_image_write() with the format chosen by the caller (BRKI_IMG_*). */
static brk_status image_write(brk_ctx *ctx, const char *path, int format,
                              const void *pixels, size_t width,
                              size_t height, int channels, int bit_depth,
                              size_t row_stride, brki_out *staged)
{
    brki_out o;
    brk_status st;
    size_t packed;
    int flat = (format & BRKI_IMG_FLAT) != 0;
    format &= ~BRKI_IMG_FLAT;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!path || !*path)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_image_write: path is NULL or empty");
    if (!pixels)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "%s: pixels is NULL", path);
    if (channels != 1 && channels != 3)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "%s: channels must be 1 (grey) or 3 (RGB), not %d",
                          path, channels);
    if (bit_depth != 8 && bit_depth != 16)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "%s: bit_depth must be 8 or 16, not %d", path,
                          bit_depth);
    st = brki_check_size(ctx, width, height, path);
    if (st != BRK_OK)
        return st;
    if (width > (size_t)-1 / 6)
        return brki_error(ctx, BRK_E_TOO_LARGE, "%s: too wide", path);
    packed = width * (size_t)channels * (size_t)(bit_depth / 8);
    if (row_stride == 0)
        row_stride = packed;
    if (row_stride < packed)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "%s: row_stride %zu is less than a row (%zu bytes)",
                          path, row_stride, packed);
    if (format == BRKI_IMG_AUTO) {
        if (ext_is(path, ".png"))
            format = BRKI_IMG_PNG;
        else if (ext_is(path, ".pgm") || ext_is(path, ".ppm") ||
                 ext_is(path, ".pnm"))
            format = BRKI_IMG_PNM;
        else
            return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                              "%s: unknown image extension (use .png, .pgm "
                              "or .ppm)",
                              path);
    }
    if (format == BRKI_IMG_PNM) {
        if (ext_is(path, ".pgm") && channels != 1)
            return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                              "%s: a PGM holds grey images; use .ppm for RGB",
                              path);
        if (ext_is(path, ".ppm") && channels != 3)
            return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                              "%s: a PPM holds RGB images; use .pgm for grey",
                              path);
    }
    if (format == BRKI_IMG_PNG && !brk_has_feature(BRK_FEATURE_PNG))
        return brki_error(ctx, BRK_E_NOT_SUPPORTED,
                          "%s: PNG support is not built in (libpng); write "
                          ".pgm instead",
                          path);
    st = brki_out_open(ctx, &o, path);
    if (st != BRK_OK)
        return st;
    if (format == BRKI_IMG_PNG)
        st = brki_png_encode(ctx, &o, pixels, width, height, channels,
                             bit_depth, row_stride, flat);
    else
        st = pnm_encode(ctx, &o, pixels, width, height, channels, bit_depth,
                        row_stride);
    if (st != BRK_OK) {
        brki_out_abort(&o);
        return st;
    }
    if (staged) {
        *staged = o;
        return BRK_OK;
    }
    return brki_out_commit(ctx, &o);
}

brk_status brk_image_write(brk_ctx *ctx, const char *path,
                           const void *pixels, size_t width, size_t height,
                           int channels, int bit_depth, size_t row_stride)
{
    return image_write(ctx, path, BRKI_IMG_AUTO, pixels, width, height,
                       channels, bit_depth, row_stride, NULL);
}

/* ---- grids as map_saver images ----------------------------------------- */

/* The map_saver grey values of a grid (occupied 0, free 254, unknown 205),
 * row-major, from the context allocator. */
static brk_status grid_to_grey(brk_ctx *ctx, const brk_grid *grid,
                               uint8_t **pixels)
{
    static const uint8_t grey[3] = {254, 0, 205}; /* free, occupied, unknown */
    size_t x, y, w, h;
    uint8_t *p;
    *pixels = NULL;
    if (!grid)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT, "grid is NULL");
    w = grid->width;
    h = grid->height;
    p = brki_alloc_n(&ctx->alloc, w, h);
    if (!p)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "out of memory for a %zu x %zu image", w, h);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            p[y * w + x] = grey[brki_cell(grid, x, y)];
    *pixels = p;
    return BRK_OK;
}

brk_status brki_grid_write_grey(brk_ctx *ctx, const brk_grid *grid,
                                const char *path, int format,
                                brki_out *staged)
{
    uint8_t *px;
    brk_status st = grid_to_grey(ctx, grid, &px);
    if (st != BRK_OK)
        return st;
    st = image_write(ctx, path, format, px, grid->width, grid->height, 1,
                     8, 0, staged);
    brki_free(&ctx->alloc, px);
    return st;
}

/* brk_grid_write_pgm / brk_grid_write_png: the argument checks (messages
 * name `api`), then the grid's image in `format`. */
static brk_status grid_write(brk_ctx *ctx, const brk_grid *grid,
                             const char *path, const char *api, int format)
{
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!path)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT, "%s: path is NULL",
                          api);
#if !defined(BRK_HAVE_PNG)
    if ((format & ~BRKI_IMG_FLAT) == BRKI_IMG_PNG)
        return brki_png_unsupported(ctx, path);
#endif
    return brki_grid_write_grey(ctx, grid, path, format, NULL);
}

brk_status brk_grid_write_pgm(brk_ctx *ctx, const brk_grid *grid,
                              const char *path)
{
    return grid_write(ctx, grid, path, "brk_grid_write_pgm", BRKI_IMG_PNM);
}

brk_status brk_grid_write_png(brk_ctx *ctx, const brk_grid *grid,
                              const char *path)
{
    return grid_write(ctx, grid, path, "brk_grid_write_png",
                      BRKI_IMG_PNG | BRKI_IMG_FLAT);
}
