/* io_write.c - atomic output files and brk_image_write (PNG, PGM, PPM). */
#define _POSIX_C_SOURCE 200809L
#include "io_internal.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#if !defined(_WIN32)
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#endif

/* ---- atomic output ---------------------------------------------------- */

/* Creates the temporary file exclusively: "<path>.tmp<pid>-<n>", in the
 * directory of path so that rename() stays on one file system. The mode is
 * 0666 less the umask, as for any file the program would create. */
brk_status brki_out_open(brk_ctx *ctx, brki_out *o, const char *path)
{
    size_t len;
    unsigned n;
    long pid;
    if (!o)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT, "brki_out_open: NULL");
    memset(o, 0, sizeof *o);
    if (!ctx || !path || !*path)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "output path is NULL or empty");
    o->path = path;
    o->alloc = &ctx->alloc;
    len = strlen(path);
    o->tmp_path = brki_malloc(o->alloc, len + 48);
    if (!o->tmp_path)
        return brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory", path);
#if defined(_WIN32)
    pid = 0;
#else
    pid = (long)getpid();
#endif
    for (n = 0; n < 1000; n++) {
        FILE *f;
        sprintf(o->tmp_path, "%s.tmp%ld-%u", path, pid, n);
#if defined(_WIN32)
        f = fopen(o->tmp_path, "rb");
        if (f) {
            fclose(f);
            continue;
        }
        f = fopen(o->tmp_path, "wb");
        if (!f)
            break;
#else
        {
            int fd = open(o->tmp_path, O_WRONLY | O_CREAT | O_EXCL, 0666);
            if (fd < 0) {
                if (errno == EEXIST)
                    continue;
                break;
            }
            f = fdopen(fd, "wb");
            if (!f) {
                int e = errno;
                close(fd);
                remove(o->tmp_path);
                errno = e;
                break;
            }
        }
#endif
        o->file = f;
        return BRK_OK;
    }
    {
        int e = errno;
        brki_free(o->alloc, o->tmp_path);
        o->tmp_path = NULL;
        return brki_error(ctx, BRK_E_IO, "%s: cannot create: %s", path,
                          n == 1000 ? "too many temporary files"
                                    : strerror(e));
    }
}

static void out_release(brki_out *o)
{
    if (o->tmp_path)
        brki_free(o->alloc, o->tmp_path);
    o->tmp_path = NULL;
    o->file = NULL;
}

void brki_out_abort(brki_out *o)
{
    if (!o)
        return;
    if (o->file)
        fclose((FILE *)o->file);
    if (o->tmp_path)
        remove(o->tmp_path);
    out_release(o);
}

brk_status brki_out_commit(brk_ctx *ctx, brki_out *o)
{
    FILE *f;
    int bad;
    if (!o || !o->file)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brki_out_commit: no open output");
    f = (FILE *)o->file;
    errno = 0;
    bad = fflush(f) != 0 || ferror(f);
    if (bad) {
        int e = errno ? errno : EIO;
        brki_out_abort(o);
        return brki_error(ctx, BRK_E_IO, "%s: cannot write: %s", o->path,
                          strerror(e));
    }
    o->file = NULL;
    if (fclose(f) != 0) {
        int e = errno;
        remove(o->tmp_path);
        out_release(o);
        return brki_error(ctx, BRK_E_IO, "%s: cannot write: %s", o->path,
                          strerror(e));
    }
#if defined(_WIN32)
    remove(o->path);
#endif
    if (rename(o->tmp_path, o->path) != 0) {
        int e = errno;
        remove(o->tmp_path);
        out_release(o);
        return brki_error(ctx, BRK_E_IO, "%s: cannot rename into place: %s",
                          o->path, strerror(e));
    }
    out_release(o);
    return BRK_OK;
}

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

brk_status brki_image_write(brk_ctx *ctx, const char *path, int format,
                            const void *pixels, size_t width, size_t height,
                            int channels, int bit_depth, size_t row_stride)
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
    return brki_out_commit(ctx, &o);
}

brk_status brk_image_write(brk_ctx *ctx, const char *path,
                           const void *pixels, size_t width, size_t height,
                           int channels, int bit_depth, size_t row_stride)
{
    return brki_image_write(ctx, path, BRKI_IMG_AUTO, pixels, width, height,
                            channels, bit_depth, row_stride);
}

/* ---- grids as map_saver images ----------------------------------------- */

brk_status brki_grid_to_grey(brk_ctx *ctx, const brk_grid *grid,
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
