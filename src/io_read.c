/* io_read.c - brk_grid_read (format by content) and what the readers
 * share: whole-file reading and the map_server classification of pixel
 * values into cells (DESIGN.md decision 1). */
#include "io_internal.h"
#include "simd.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

brk_status brki_read_file(brk_ctx *ctx, const char *path, uint8_t **data,
                          size_t *size)
{
    return brki_read_file_max(ctx, path, (size_t)-1, data, size);
}

size_t brki_image_file_max(const brk_ctx *ctx)
{
    /* 8 bytes a cell (16-bit RGBA, uncompressed) and 1 MiB of chunks,
     * comments and header: no image of max_cells cells is larger. */
    double m = brki_param(ctx, BRKI_P_MAX_CELLS) * 8.0 + 1048576.0;
    return m < (double)((size_t)-1 / 2) ? (size_t)m : (size_t)-1 / 2;
}

brk_status brki_read_file_max(brk_ctx *ctx, const char *path, size_t max,
                              uint8_t **data, size_t *size)
{
    FILE *f;
    uint8_t *buf = NULL;
    size_t cap = 0, len = 0;
    *data = NULL;
    *size = 0;
    f = fopen(path, "rb");
    if (!f)
        return brki_error(ctx, BRK_E_IO, "%s: cannot open: %s", path,
                          strerror(errno));
    for (;;) {
        size_t got;
        if (len == cap) {
            size_t ncap = cap ? cap * 2 : 65536;
            uint8_t *nbuf;
            if (max < (size_t)-1 && ncap > max + 1 && max + 1 > len)
                ncap = max + 1; /* one byte over max tells it is too large */
            if (ncap < cap) {
                fclose(f);
                brki_free(&ctx->alloc, buf);
                return brki_error(ctx, BRK_E_TOO_LARGE, "%s: file too large",
                                  path);
            }
            nbuf = buf ? brki_realloc(&ctx->alloc, buf, ncap)
                       : brki_malloc(&ctx->alloc, ncap);
            if (!nbuf) {
                fclose(f);
                brki_free(&ctx->alloc, buf);
                return brki_error(ctx, BRK_E_NO_MEMORY,
                                  "%s: out of memory reading the file", path);
            }
            buf = nbuf;
            cap = ncap;
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (len > max) {
            /* /dev/zero, or a file no map of max_cells cells needs */
            fclose(f);
            brki_free(&ctx->alloc, buf);
            return brki_error(ctx, BRK_E_TOO_LARGE,
                              "%s: larger than %zu bytes, which no map file "
                              "of this kind needs",
                              path, max);
        }
        if (got == 0 || len < cap) {
            if (ferror(f)) {
                int e = errno;
                fclose(f);
                brki_free(&ctx->alloc, buf);
                return brki_error(ctx, BRK_E_IO, "%s: cannot read: %s", path,
                                  strerror(e));
            }
            if (feof(f))
                break;
        }
    }
    fclose(f);
    *data = buf;
    *size = len;
    return BRK_OK;
}

brk_status brki_grid_for_image(brk_ctx *ctx, size_t width, size_t height,
                               const char *name, brk_grid **out)
{
    brk_status st = brki_check_size(ctx, width, height, name);
    if (st != BRK_OK)
        return st;
    st = brk_grid_new(ctx, width, height, out);
    if (st == BRK_E_NO_MEMORY)
        return brki_error(ctx, st, "%s: out of memory for %zu x %zu cells",
                          name, width, height);
    return st;
}

uint8_t *brki_grid_cells(brk_grid *grid) { return grid->owned; }

void brki_classify_default(brk_ctx *ctx, brki_classify *c, const char *name)
{
    c->occupied_thresh = brki_param(ctx, BRKI_P_OCCUPIED_THRESH);
    c->free_thresh = brki_param(ctx, BRKI_P_FREE_THRESH);
    c->negate = 0;
    c->mode = BRKI_MODE_TRINARY;
    c->name = name;
}

/* The cell of colour average v (alpha aside). */
static uint8_t classify_value(const brki_classify *c, double v, double max)
{
    if (c->mode == BRKI_MODE_RAW) {
        /* The value is the occupancy in per cent (map_server raw). */
        if (v > 100.0)
            return BRK_CELL_UNKNOWN;
        if (v > c->occupied_thresh * 100.0)
            return BRK_CELL_OCCUPIED;
        if (v < c->free_thresh * 100.0)
            return BRK_CELL_FREE;
        return BRK_CELL_UNKNOWN;
    } else {
        double p = c->negate ? v / max : (max - v) / max;
        if (p > c->occupied_thresh)
            return BRK_CELL_OCCUPIED;
        if (p < c->free_thresh)
            return BRK_CELL_FREE;
        return BRK_CELL_UNKNOWN;
    }
}

void brki_classify_begin(brki_classify_stats *stats)
{
    memset(stats, 0, sizeof *stats);
}

/* Whether stats->lut is at most three runs of one code each (a threshold
 * classification always is), and which. */
static void lut_runs(brki_classify_stats *st)
{
    int v, n = 0;
    st->run_end[0] = st->run_end[1] = 255;
    st->run_code[0] = st->run_code[1] = st->run_code[2] = st->lut[0];
    for (v = 1; v < 256; v++) {
        if (st->lut[v] == st->lut[v - 1])
            continue;
        if (n == 2) {
            st->runs_ok = 0;
            return;
        }
        st->run_end[n] = (uint8_t)(v - 1);
        st->run_code[++n] = st->lut[v];
    }
    st->runs_ok = 1;
}

BRKI_HOT static void classify_runs(const uint8_t *restrict row, size_t n,
                                   const uint8_t *end, const uint8_t *code,
                                   uint8_t *restrict out)
{
    uint8_t e0 = end[0], e1 = end[1], c0 = code[0], c1 = code[1],
            c2 = code[2];
    size_t x;
    for (x = 0; x < n; x++) {
        uint8_t v = row[x];
        out[x] = v <= e0 ? c0 : v <= e1 ? c1 : c2;
    }
}

BRKI_HOT static size_t count_205(const uint8_t *row, size_t n)
{
    size_t x, k = 0;
    for (x = 0; x < n; x++)
        k += row[x] == 205;
    return k;
}

void brki_classify_row(const brki_classify *c, const uint8_t *row,
                       size_t width, int channels, int bytes, unsigned maxval,
                       uint8_t *out, brki_classify_stats *stats)
{
    int has_alpha = channels == 2 || channels == 4;
    int ncol = has_alpha ? channels - 1 : channels;
    double max = (double)maxval;
    size_t x;
    if (maxval == 255)
        stats->eight_bit = 1;
    if (channels == 1 && bytes == 1 && width >= 256) {
        /* 8-bit grey, the usual map: a table of the 256 values, made on
         * the image's first such row */
        if (!stats->lut_ready) {
            int v;
            for (v = 0; v < 256; v++)
                stats->lut[v] = classify_value(c, (double)v, max);
            lut_runs(stats);
            stats->lut_ready = 1;
        }
        if (stats->runs_ok)
            classify_runs(row, width, stats->run_end, stats->run_code, out);
        else
            for (x = 0; x < width; x++)
                out[x] = stats->lut[row[x]];
        /* grey 205 is counted only where brki_classify_warn() would tell
         * of it: when it reads as FREE */
        if (maxval == 255 && stats->lut[205] == BRK_CELL_FREE)
            stats->grey205 += count_205(row, width);
        return;
    }
    for (x = 0; x < width; x++) {
        unsigned s[4] = {0, 0, 0, 0}, sum = 0;
        int k;
        double v;
        for (k = 0; k < channels; k++) {
            s[k] = bytes == 2 ? (unsigned)row[0] << 8 | row[1] : row[0];
            row += bytes;
        }
        for (k = 0; k < ncol; k++)
            sum += s[k];
        if (maxval == 255 && sum == 205u * (unsigned)ncol)
            stats->grey205++;
        v = ncol == 1 ? (double)sum : (double)sum / (double)ncol;
        if (c->mode == BRKI_MODE_SCALE && has_alpha && s[ncol] < maxval)
            out[x] = BRK_CELL_UNKNOWN;
        else
            out[x] = classify_value(c, v, max);
    }
}

void brki_classify_warn(brk_ctx *ctx, const brki_classify *c,
                        const brki_classify_stats *stats)
{
    char ft[64];
    if (c->mode != BRKI_MODE_TRINARY || !stats->eight_bit ||
        stats->grey205 == 0)
        return;
    if (classify_value(c, 205.0, 255.0) != BRK_CELL_FREE)
        return;
    brki_format_double(ft, sizeof ft, c->free_thresh);
    brki_log(ctx, BRK_LOG_WARNING,
             "%s: %zu cells of grey 205, which map_saver writes for unknown "
             "space, are read as FREE because free_thresh is %s (over "
             "50/255 = 0.196; the nav2 map_saver trap); if 205 means "
             "unknown, set free_thresh to 0.196 (in the YAML, or -P "
             "free_thresh=0.196 for plain images)",
             c->name, stats->grey205, ft);
}

static brk_status decode(brk_ctx *ctx, brki_decode_fn fn, const void *data,
                         size_t size, const char *name, brk_grid **out)
{
    brki_classify c;
    brki_classify_stats stats;
    brk_status st;
    brki_classify_default(ctx, &c, name);
    st = fn(ctx, data, size, &c, out, &stats);
    if (st == BRK_OK)
        brki_classify_warn(ctx, &c, &stats);
    return st;
}

brk_status brki_decode_mem(brk_ctx *ctx, const char *api,
                           brki_decode_fn fn, const void *data, size_t size,
                           brk_grid **out)
{
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT, "%s: out is NULL",
                          api);
    *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!data)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT, "%s: data is NULL",
                          api);
    return decode(ctx, fn, data, size, "<memory>", out);
}

brk_status brki_decode_file(brk_ctx *ctx, const char *api,
                            brki_decode_fn fn, const char *path,
                            brk_grid **out)
{
    brk_status st;
    uint8_t *data = NULL;
    size_t size = 0;
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT, "%s: out is NULL",
                          api);
    *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!path)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT, "%s: path is NULL",
                          api);
    st = brki_read_file_max(ctx, path, brki_image_file_max(ctx), &data,
                            &size);
    if (st != BRK_OK)
        return st;
    st = decode(ctx, fn, data, size, path, out);
    brki_free(&ctx->alloc, data);
    return st;
}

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
