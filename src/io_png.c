/* io_png.c - PNG reading and writing through libpng: the decoder, the
 * encoder io_write.c calls, and brk_grid_read_png{,_mem}. The only file
 * that includes <png.h>. libpng's setjmp/longjmp error handling stays
 * inside this file: each job keeps every resource in a struct owned by the
 * caller of the function that calls setjmp, so nothing is lost on a
 * longjmp and the same cleanup runs on every path. Without BRK_HAVE_PNG
 * every entry point still exists and returns BRK_E_NOT_SUPPORTED. */
#include "io_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PNG_SIG_LEN 8

int brki_is_png(const void *data, size_t size)
{
    static const uint8_t sig[PNG_SIG_LEN] = {0x89, 'P', 'N', 'G',
                                             '\r', '\n', 0x1a, '\n'};
    return data && size >= PNG_SIG_LEN && memcmp(data, sig, PNG_SIG_LEN) == 0;
}

#if defined(BRK_HAVE_PNG)

#include <errno.h>
#include <png.h>
#include <setjmp.h>

typedef struct png_job {
    brk_ctx *ctx;
    const char *name;
    png_structp png;
    png_infop info;
    int oom;          /* an allocation through the context failed */
    char msg[200];    /* libpng's message */
    /* reading */
    const uint8_t *in;
    size_t in_size, in_pos;
    uint8_t *pixels;  /* the whole image (interlaced) or one row */
    uint8_t **rowptr; /* row pointers into pixels (interlaced) */
    brk_grid *grid;
    /* writing */
    FILE *file;
} png_job;

static png_voidp job_malloc(png_structp png, png_alloc_size_t n)
{
    png_job *j = png_get_mem_ptr(png);
    void *p = brki_malloc(&j->ctx->alloc, n);
    if (!p)
        j->oom = 1;
    return p;
}

static void job_free(png_structp png, png_voidp p)
{
    png_job *j = png_get_mem_ptr(png);
    brki_free(&j->ctx->alloc, p);
}

static void job_error(png_structp png, png_const_charp msg)
{
    png_job *j = png_get_error_ptr(png);
    if (j && !j->msg[0])
        snprintf(j->msg, sizeof j->msg, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}

static void job_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg; /* ancillary-chunk trouble; the image is still usable */
}

static void job_read(png_structp png, png_bytep out, size_t n)
{
    png_job *j = png_get_io_ptr(png);
    size_t left = j->in_size - j->in_pos;
    if (n > left) {
        snprintf(j->msg, sizeof j->msg,
                 "truncated: expected %zu more bytes at offset %zu, got %zu",
                 n, j->in_pos, left);
        png_error(png, j->msg);
    }
    memcpy(out, j->in + j->in_pos, n);
    j->in_pos += n;
}

static void job_write(png_structp png, png_bytep data, size_t n)
{
    png_job *j = png_get_io_ptr(png);
    if (fwrite(data, 1, n, j->file) != n) {
        snprintf(j->msg, sizeof j->msg, "cannot write: %s", strerror(errno));
        png_error(png, j->msg);
    }
}

static void job_flush(png_structp png)
{
    png_job *j = png_get_io_ptr(png);
    fflush(j->file);
}

static brk_status job_fail(png_job *j, brk_status st_default)
{
    if (j->oom)
        return brki_error(j->ctx, BRK_E_NO_MEMORY, "%s: out of memory",
                          j->name);
    return brki_error(j->ctx, st_default, "%s: %s", j->name,
                      j->msg[0] ? j->msg : "PNG error");
}

/* Destroys j's libpng structs (reading or writing), those it has. */
static void job_end(png_job *j, int writing)
{
    if (writing)
        png_destroy_write_struct(&j->png, &j->info);
    else
        png_destroy_read_struct(&j->png, &j->info, NULL);
}

/* j's libpng read or write struct and its info struct, with j's error,
 * warning and memory functions; BRK_E_NO_MEMORY, nothing left to
 * destroy, when libpng cannot start. */
static brk_status job_start(png_job *j, int writing)
{
    j->png = writing
                 ? png_create_write_struct_2(PNG_LIBPNG_VER_STRING, j,
                                             job_error, job_warning, j,
                                             job_malloc, job_free)
                 : png_create_read_struct_2(PNG_LIBPNG_VER_STRING, j,
                                            job_error, job_warning, j,
                                            job_malloc, job_free);
    if (j->png)
        j->info = png_create_info_struct(j->png);
    if (!j->info) {
        job_end(j, writing);
        return brki_error(j->ctx, BRK_E_NO_MEMORY,
                          "%s: cannot start libpng", j->name);
    }
    return BRK_OK;
}

/* Everything that may longjmp; resources go into *j only. */
static brk_status decode_run(png_job *j, const brki_classify *c,
                             brki_classify_stats *stats)
{
    png_uint_32 w, h, y;
    int depth, color, interlace, passes, channels;
    size_t rowbytes;
    brk_status st;
    if (setjmp(png_jmpbuf(j->png)))
        return job_fail(j, BRK_E_FORMAT);
    png_set_read_fn(j->png, j, job_read);
    /* Our own limit (max_cells) decides; libpng's 1e6 default would refuse
     * some legal maps with a less helpful message. */
    png_set_user_limits(j->png, 0x7fffffffU, 0x7fffffffU);
    /* Decompressed text and profile chunks are bounded (they are not
     * needed; over the bound libpng drops them with a warning), and few
     * ancillary chunks are kept. Chunk lengths: see check_chunks(). */
    png_set_chunk_malloc_max(j->png, j->in_size > ((size_t)1 << 20)
                                         ? j->in_size
                                         : ((size_t)1 << 20));
    png_set_chunk_cache_max(j->png, 256);
#if defined(PNG_IGNORE_ADLER32)
    /* Every IDAT chunk's CRC is still checked (a corrupt chunk is an
     * error); the Adler-32 of the inflated stream on top of that costs a
     * sum over every pixel of a map-sized image. */
    png_set_option(j->png, PNG_IGNORE_ADLER32, PNG_OPTION_ON);
#endif
    png_read_info(j->png, j->info);
    png_get_IHDR(j->png, j->info, &w, &h, &depth, &color, &interlace, NULL,
                 NULL);
    st = brki_check_size(j->ctx, w, h, j->name);
    if (st != BRK_OK)
        return st;
    if (color == PNG_COLOR_TYPE_PALETTE)
        png_set_palette_to_rgb(j->png);
    if (color == PNG_COLOR_TYPE_GRAY && depth < 8)
        png_set_expand_gray_1_2_4_to_8(j->png);
    if (png_get_valid(j->png, j->info, PNG_INFO_tRNS))
        png_set_tRNS_to_alpha(j->png);
    passes = png_set_interlace_handling(j->png);
    png_read_update_info(j->png, j->info);
    channels = png_get_channels(j->png, j->info);
    depth = png_get_bit_depth(j->png, j->info);
    rowbytes = png_get_rowbytes(j->png, j->info);
    if (channels < 1 || channels > 4 || (depth != 8 && depth != 16) ||
        rowbytes != (size_t)w * (size_t)channels * (size_t)(depth / 8)) {
        snprintf(j->msg, sizeof j->msg,
                 "unsupported PNG layout (%d channels, %d bits)", channels,
                 depth);
        return job_fail(j, BRK_E_FORMAT);
    }
    st = brki_grid_for_image(j->ctx, w, h, j->name, &j->grid);
    if (st != BRK_OK)
        return st;
    if (passes > 1) {
        j->pixels = brki_alloc_n(&j->ctx->alloc, rowbytes, h);
        j->rowptr = brki_alloc_n(&j->ctx->alloc, h, sizeof *j->rowptr);
        if (!j->pixels || !j->rowptr) {
            j->oom = 1;
            return job_fail(j, BRK_E_NO_MEMORY);
        }
        for (y = 0; y < h; y++)
            j->rowptr[y] = j->pixels + (size_t)y * rowbytes;
        png_read_image(j->png, j->rowptr);
        for (y = 0; y < h; y++)
            brki_classify_row(c, j->rowptr[y], w, channels, depth / 8,
                              depth == 16 ? 65535u : 255u,
                              brki_grid_cells(j->grid) + (size_t)y * w,
                              stats);
    } else {
        j->pixels = brki_malloc(&j->ctx->alloc, rowbytes);
        if (!j->pixels) {
            j->oom = 1;
            return job_fail(j, BRK_E_NO_MEMORY);
        }
        for (y = 0; y < h; y++) {
            png_read_row(j->png, j->pixels, NULL);
            brki_classify_row(c, j->pixels, w, channels, depth / 8,
                              depth == 16 ? 65535u : 255u,
                              brki_grid_cells(j->grid) + (size_t)y * w,
                              stats);
        }
    }
    /* The trailing chunks (after the image data) are not needed. */
    return BRK_OK;
}

/* Walks the chunk headers: a chunk (other than IDAT, which libpng reads
 * piece by piece) whose length runs past the end of the data is refused
 * before libpng would allocate that length. Without this check a forged
 * 44-byte PNG made libpng ask for 2 GB for one sPLT chunk (fuzz_png,
 * tests/fuzz/corpus/png/oom-splt-2gb.png). */
static brk_status check_chunks(brk_ctx *ctx, const char *name,
                               const uint8_t *d, size_t size)
{
    size_t pos = PNG_SIG_LEN, idat = 0;
    double need = 0; /* bytes the image data must inflate to, at least */
    while (size - pos >= 8) {
        size_t len = (size_t)d[pos] << 24 | (size_t)d[pos + 1] << 16 |
                     (size_t)d[pos + 2] << 8 | (size_t)d[pos + 3];
        const uint8_t *type = d + pos + 4;
        size_t left = size - pos - 8;
        int printable = 1, k;
        if (memcmp(type, "IEND", 4) == 0)
            break;
        if (len > left || left - len < 4) {
            if (memcmp(type, "IDAT", 4) == 0)
                break; /* libpng reports what is missing */
            for (k = 0; k < 4; k++)
                if (!((type[k] >= 'A' && type[k] <= 'Z') ||
                      (type[k] >= 'a' && type[k] <= 'z')))
                    printable = 0;
            if (printable)
                return brki_error(ctx, BRK_E_FORMAT,
                                  "%s: truncated: chunk '%.4s' at offset %zu "
                                  "claims %zu bytes, %zu follow",
                                  name, (const char *)type, pos, len, left);
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s: corrupt chunk at offset %zu (claims %zu "
                              "bytes, %zu follow)",
                              name, pos, len, left);
        }
        if (memcmp(type, "IHDR", 4) == 0 && len == 13) {
            /* Bits per pixel by colour type: grey, -, RGB, palette, grey +
             * alpha, -, RGBA. */
            static const int samples[7] = {1, 0, 3, 1, 2, 0, 4};
            const uint8_t *h = type + 4;
            double w = (double)((size_t)h[0] << 24 | (size_t)h[1] << 16 |
                                (size_t)h[2] << 8 | h[3]);
            double ht = (double)((size_t)h[4] << 24 | (size_t)h[5] << 16 |
                                 (size_t)h[6] << 8 | h[7]);
            int bpp = h[9] < 7 ? samples[h[9]] * h[8] : 0;
            need = ht * floor(w * bpp / 8.0);
            if (w * ht > brki_param(ctx, BRKI_P_MAX_CELLS))
                need = 0; /* refused by size later, with that message */
        }
        if (memcmp(type, "IDAT", 4) == 0)
            idat += len;
        pos += 12 + len;
    }
    /* Deflate expands at most 1032 times: image data far too short for
     * the size in the header is refused before the grid is allocated
     * (a 250 MB grid for a 100-byte PNG otherwise). */
    if (need > 0 && (double)idat * 1032.0 + 4096.0 < need)
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s: truncated: %zu bytes of image data cannot "
                          "hold the %.0f bytes of pixels the header "
                          "announces",
                          name, idat, need);
    return BRK_OK;
}

brk_status brki_png_decode(brk_ctx *ctx, const void *data, size_t size,
                           const brki_classify *c, brk_grid **out,
                           brki_classify_stats *stats)
{
    png_job j;
    brk_status st;
    *out = NULL;
    memset(&j, 0, sizeof j);
    j.ctx = ctx;
    j.name = c->name;
    j.in = data;
    j.in_size = size;
    if (!brki_is_png(data, size))
        return brki_error(ctx, BRK_E_FORMAT, "%s: not a PNG file", c->name);
    st = check_chunks(ctx, c->name, data, size);
    if (st != BRK_OK)
        return st;
    st = job_start(&j, 0);
    if (st != BRK_OK)
        return st;
    brki_classify_begin(stats);
    st = decode_run(&j, c, stats);
    job_end(&j, 0);
    brki_free(&ctx->alloc, j.rowptr);
    brki_free(&ctx->alloc, j.pixels);
    if (st != BRK_OK) {
        brk_grid_free(j.grid);
        return st;
    }
    *out = j.grid;
    return BRK_OK;
}

static brk_status encode_run(png_job *j, const uint8_t *px, size_t w,
                             size_t h, int channels, int depth,
                             size_t row_stride, int flat)
{
    size_t y;
    const uint16_t one = 1;
    if (setjmp(png_jmpbuf(j->png)))
        return job_fail(j, BRK_E_IO);
    png_set_write_fn(j->png, j, job_write, job_flush);
    png_set_user_limits(j->png, 0x7fffffffU, 0x7fffffffU);
    png_set_IHDR(j->png, j->info, (png_uint_32)w, (png_uint_32)h, depth,
                 channels == 1 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    if (flat)
        png_set_filter(j->png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
    png_write_info(j->png, j->info);
    /* 16-bit samples are native uint16_t; PNG stores them big-endian. */
    if (depth == 16 && *(const uint8_t *)&one == 1)
        png_set_swap(j->png);
    for (y = 0; y < h; y++)
        png_write_row(j->png, px + y * row_stride);
    png_write_end(j->png, j->info);
    return BRK_OK;
}

brk_status brki_png_encode(brk_ctx *ctx, brki_out *o, const void *pixels,
                           size_t width, size_t height, int channels,
                           int bit_depth, size_t row_stride, int flat)
{
    png_job j;
    brk_status st;
    memset(&j, 0, sizeof j);
    j.ctx = ctx;
    j.name = o->path;
    j.file = (FILE *)o->file;
    if (width > 0x7fffffffU || height > 0x7fffffffU)
        return brki_error(ctx, BRK_E_TOO_LARGE,
                          "%s: %zu x %zu is too large for PNG", o->path,
                          width, height);
    st = job_start(&j, 1);
    if (st != BRK_OK)
        return st;
    st = encode_run(&j, pixels, width, height, channels, bit_depth,
                    row_stride, flat);
    job_end(&j, 1);
    return st;
}

#else /* !BRK_HAVE_PNG */

brk_status brki_png_unsupported(brk_ctx *ctx, const char *name)
{
    return brki_error(ctx, BRK_E_NOT_SUPPORTED,
                      "%s: PNG support is not built in (libbrk was built "
                      "without libpng)",
                      name ? name : "PNG");
}

brk_status brki_png_decode(brk_ctx *ctx, const void *data, size_t size,
                           const brki_classify *c, brk_grid **out,
                           brki_classify_stats *stats)
{
    (void)data;
    (void)size;
    (void)stats;
    *out = NULL;
    return brki_png_unsupported(ctx, c->name);
}

brk_status brki_png_encode(brk_ctx *ctx, brki_out *o, const void *pixels,
                           size_t width, size_t height, int channels,
                           int bit_depth, size_t row_stride, int flat)
{
    (void)flat;
    (void)pixels;
    (void)width;
    (void)height;
    (void)channels;
    (void)bit_depth;
    (void)row_stride;
    return brki_png_unsupported(ctx, o->path);
}

#endif /* BRK_HAVE_PNG */

/* ---- public entry points (both configurations) ------------------------- */

brk_status brk_grid_read_png_mem(brk_ctx *ctx, const void *data, size_t size,
                                 brk_grid **out)
{
    return brki_decode_mem(ctx, "brk_grid_read_png_mem", brki_png_decode,
                           data, size, out);
}

brk_status brk_grid_read_png(brk_ctx *ctx, const char *path, brk_grid **out)
{
#if !defined(BRK_HAVE_PNG)
    /* Refused before the file is read, whatever it holds. */
    if (out)
        *out = NULL;
    if (ctx && path && out)
        return brki_png_unsupported(ctx, path);
#endif
    return brki_decode_file(ctx, "brk_grid_read_png", brki_png_decode, path,
                            out);
}
