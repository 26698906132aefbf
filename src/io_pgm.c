/* io_pgm.c - PGM maps (netpbm P2 ASCII and P5 binary, 8 and 16 bit): the
 * decoder and brk_grid_read_pgm{,_mem}. PGM files are written by
 * io_write.c. */
#include "io_internal.h"

#include <string.h>

int brki_is_pgm(const void *data, size_t size)
{
    const uint8_t *d = data;
    if (!d || size < 3 || d[0] != 'P' || (d[1] != '2' && d[1] != '5'))
        return 0;
    return d[2] == ' ' || d[2] == '\t' || d[2] == '\n' || d[2] == '\r' ||
           d[2] == '#';
}

typedef struct pgm_scan {
    const uint8_t *d;
    size_t size, pos;
} pgm_scan;

static int is_space(uint8_t c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' ||
           c == '\f';
}

/* Skips whitespace and '#' comments (to the end of the line). */
static void skip_space(pgm_scan *s)
{
    while (s->pos < s->size) {
        uint8_t c = s->d[s->pos];
        if (c == '#') {
            while (s->pos < s->size && s->d[s->pos] != '\n' &&
                   s->d[s->pos] != '\r')
                s->pos++;
        } else if (is_space(c)) {
            s->pos++;
        } else {
            break;
        }
    }
}

/* An unsigned decimal number; 1 on success, 0 at the end of the data,
 * -1 on junk or a value over 2^32. */
static int read_uint(pgm_scan *s, unsigned long *out)
{
    unsigned long v = 0;
    size_t start;
    skip_space(s);
    if (s->pos >= s->size)
        return 0;
    start = s->pos;
    while (s->pos < s->size && s->d[s->pos] >= '0' && s->d[s->pos] <= '9') {
        v = v * 10 + (unsigned long)(s->d[s->pos] - '0');
        if (v > 0xffffffffUL)
            return -1;
        s->pos++;
    }
    if (s->pos == start)
        return -1;
    if (s->pos < s->size && !is_space(s->d[s->pos]) && s->d[s->pos] != '#')
        return -1;
    *out = v;
    return 1;
}

static brk_status header_error(brk_ctx *ctx, const char *name, int r,
                               const char *what)
{
    if (r == 0)
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s: truncated: the PGM header ends before the %s",
                          name, what);
    return brki_error(ctx, BRK_E_FORMAT, "%s: bad PGM header: the %s is not a "
                      "number below 2^32", name, what);
}

brk_status brki_pgm_decode(brk_ctx *ctx, const void *data, size_t size,
                           const brki_classify *c, brk_grid **out,
                           brki_classify_stats *stats)
{
    pgm_scan s;
    unsigned long w, h, maxval;
    int r, ascii, bps;
    brk_grid *g = NULL;
    brk_status st;
    size_t y, x;
    uint8_t *cells;
    *out = NULL;
    brki_classify_begin(stats);
    if (!brki_is_pgm(data, size))
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s: not a PGM file (no P2 or P5 magic)", c->name);
    s.d = data;
    s.size = size;
    s.pos = 2;
    ascii = s.d[1] == '2';
    if ((r = read_uint(&s, &w)) != 1)
        return header_error(ctx, c->name, r, "width");
    if ((r = read_uint(&s, &h)) != 1)
        return header_error(ctx, c->name, r, "height");
    if ((r = read_uint(&s, &maxval)) != 1)
        return header_error(ctx, c->name, r, "maxval");
    if (maxval < 1 || maxval > 65535)
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s: PGM maxval %lu is outside 1..65535", c->name,
                          maxval);
    /* Before any pixel memory: the dimensions may be forged. */
    st = brki_check_size(ctx, (size_t)w, (size_t)h, c->name);
    if (st != BRK_OK)
        return st;
    bps = maxval > 255 ? 2 : 1;
    if (!ascii) {
        size_t need, got;
        if ((size_t)w * (size_t)h > (size_t)-1 / 2)
            return brki_error(ctx, BRK_E_TOO_LARGE, "%s: too large", c->name);
        need = (size_t)w * (size_t)h * (size_t)bps;
        /* Exactly one whitespace byte ends the header; then the pixels. */
        if (s.pos < s.size)
            s.pos++;
        got = s.size - s.pos;
        if (got < need)
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s: truncated: expected %zu bytes, got %zu",
                              c->name, need, got);
        st = brki_grid_for_image(ctx, w, h, c->name, &g);
        if (st != BRK_OK)
            return st;
        cells = brki_grid_cells(g);
        for (y = 0; y < h; y++) {
            const uint8_t *row = s.d + s.pos + y * (size_t)w * (size_t)bps;
            if (maxval != 255 && maxval != 65535)
                for (x = 0; x < w; x++) {
                    unsigned v = bps == 2 ? (unsigned)row[2 * x] << 8 |
                                                row[2 * x + 1]
                                          : row[x];
                    if (v > maxval) {
                        brk_grid_free(g);
                        return brki_error(ctx, BRK_E_FORMAT,
                                          "%s: pixel (%zu, %zu) is %u, over "
                                          "maxval %lu",
                                          c->name, x, y, v, maxval);
                    }
                }
            brki_classify_row(c, row, w, 1, bps, (unsigned)maxval,
                              cells + y * (size_t)w, stats);
        }
    } else {
        uint8_t *row;
        size_t got = 0, n = (size_t)w * (size_t)h;
        /* n samples need 2n - 1 bytes at least (a digit each and a blank
         * between): a shorter file is counted out, for the message, before
         * the grid's memory is taken (a 30-byte P2 claiming 10000 x 10000
         * took 100 MB). */
        if (n > 0 && s.size - s.pos < 2 * n - 1) {
            pgm_scan t = s;
            unsigned long v;
            size_t k = 0;
            while ((r = read_uint(&t, &v)) == 1 && v <= maxval)
                k++;
            if (r == 0)
                return brki_error(ctx, BRK_E_FORMAT,
                                  "%s: truncated: expected %zu samples, got "
                                  "%zu",
                                  c->name, n, k);
        }
        st = brki_grid_for_image(ctx, w, h, c->name, &g);
        if (st != BRK_OK)
            return st;
        cells = brki_grid_cells(g);
        row = brki_alloc_n(&ctx->alloc, w, 2);
        if (!row) {
            brk_grid_free(g);
            return brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory",
                              c->name);
        }
        for (y = 0; y < h; y++) {
            for (x = 0; x < w; x++) {
                unsigned long v;
                r = read_uint(&s, &v);
                if (r != 1 || v > maxval) {
                    brki_free(&ctx->alloc, row);
                    brk_grid_free(g);
                    if (r == 0)
                        return brki_error(
                            ctx, BRK_E_FORMAT,
                            "%s: truncated: expected %zu samples, got %zu",
                            c->name, (size_t)w * (size_t)h, got);
                    if (r < 0)
                        return brki_error(ctx, BRK_E_FORMAT,
                                          "%s: bad sample at (%zu, %zu)",
                                          c->name, x, y);
                    return brki_error(ctx, BRK_E_FORMAT,
                                      "%s: pixel (%zu, %zu) is %lu, over "
                                      "maxval %lu",
                                      c->name, x, y, v, maxval);
                }
                got++;
                if (bps == 2) {
                    row[2 * x] = (uint8_t)(v >> 8);
                    row[2 * x + 1] = (uint8_t)(v & 0xff);
                } else {
                    row[x] = (uint8_t)v;
                }
            }
            brki_classify_row(c, row, w, 1, bps, (unsigned)maxval,
                              cells + y * (size_t)w, stats);
        }
        brki_free(&ctx->alloc, row);
    }
    *out = g;
    return BRK_OK;
}

brk_status brk_grid_read_pgm_mem(brk_ctx *ctx, const void *data, size_t size,
                                 brk_grid **out)
{
    return brki_decode_mem(ctx, "brk_grid_read_pgm_mem", brki_pgm_decode,
                           data, size, out);
}

brk_status brk_grid_read_pgm(brk_ctx *ctx, const char *path, brk_grid **out)
{
    return brki_decode_file(ctx, "brk_grid_read_pgm", brki_pgm_decode, path,
                            out);
}
