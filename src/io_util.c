/* io_util.c - what the map-file sources share, below all of them:
 * locale-independent number text, whole-file reading within a bound,
 * atomic output files, the owned grid a decoder fills, the map_server
 * classification of pixel values into cells (docs/design.md, decision 1), and
 * the front ends that read, decode and classify an image with the default
 * classification. Calls no other io_*.c (io_internal.h: the order). */
#define _POSIX_C_SOURCE 200809L
#include "io_internal.h"
#include "simd.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if !defined(_WIN32)
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#endif

/* ---- locale-independent numbers --------------------------------------- */

int brki_parse_double(const char *s, size_t len, double *out)
{
    /* Mantissa digits without the point and a decimal exponent, handed to
     * strtod without any '.', so LC_NUMERIC never matters. */
    char buf[80];
    size_t i = 0, nd = 0, b = 0;
    long exp10 = 0, e = 0;
    int any = 0, esign = 1;
    char *end;
    if (len == 0)
        return -1;
    if (s[i] == '+' || s[i] == '-') {
        if (s[i] == '-')
            buf[b++] = '-';
        i++;
    }
    for (; i < len && s[i] >= '0' && s[i] <= '9'; i++) {
        any = 1;
        if (nd == 0 && s[i] == '0')
            continue;
        if (nd < 40)
            buf[b++] = s[i], nd++;
        else
            exp10++;
    }
    if (i < len && s[i] == '.') {
        for (i++; i < len && s[i] >= '0' && s[i] <= '9'; i++) {
            any = 1;
            if (nd == 0 && s[i] == '0') {
                exp10--;
                continue;
            }
            if (nd < 40)
                buf[b++] = s[i], nd++, exp10--;
        }
    }
    if (!any)
        return -1;
    if (i < len && (s[i] == 'e' || s[i] == 'E')) {
        int digits = 0;
        i++;
        if (i < len && (s[i] == '+' || s[i] == '-')) {
            if (s[i] == '-')
                esign = -1;
            i++;
        }
        for (; i < len && s[i] >= '0' && s[i] <= '9'; i++) {
            digits = 1;
            if (e < 100000)
                e = e * 10 + (s[i] - '0');
        }
        if (!digits)
            return -1;
    }
    if (i != len)
        return -1;
    if (nd == 0)
        buf[b++] = '0';
    sprintf(buf + b, "e%ld", exp10 + esign * e);
    *out = strtod(buf, &end);
    return *end == '\0' ? 0 : -1;
}

void brki_format_double(char *buf, size_t cap, double v)
{
    int prec, fixed;
    char tmp[64];
    if (cap == 0)
        return;
    if (!isfinite(v)) {
        snprintf(buf, cap, "%s", isnan(v) ? ".nan" : v > 0 ? ".inf" : "-.inf");
        return;
    }
    /* Plain decimals for ordinary magnitudes (-10, not -1e+01). */
    fixed = v == 0.0 || (fabs(v) >= 1e-5 && fabs(v) < 1e15);
    for (prec = fixed ? 0 : 1; prec <= (fixed ? 25 : 17); prec++) {
        double back;
        char *p;
        snprintf(tmp, sizeof tmp, fixed ? "%.*f" : "%.*g", prec, v);
        for (p = tmp; *p; p++)
            if (*p == ',')
                *p = '.';
        if (brki_parse_double(tmp, strlen(tmp), &back) == 0 && back == v)
            break;
    }
    /* YAML 1.1 floats in exponent form need a point: 1e-05 -> 1.0e-05. */
    {
        char *ep = strchr(tmp, 'e');
        if (ep && !strchr(tmp, '.')) {
            char rest[64];
            snprintf(rest, sizeof rest, "%s", ep);
            snprintf(ep, sizeof tmp - (size_t)(ep - tmp), ".0%s", rest);
        }
    }
    snprintf(buf, cap, "%s", tmp);
}

/* ---- whole files ----------------------------------------------------- */

size_t brki_image_file_max(const brk_ctx *ctx)
{
    /* 8 bytes a cell (16-bit RGBA, uncompressed) and 1 MiB of chunks,
     * comments and header: no image of max_cells cells is larger. */
    double m = brki_param(ctx, BRKI_P_MAX_CELLS) * 8.0 + 1048576.0;
    return m < (double)((size_t)-1 / 2) ? (size_t)m : (size_t)-1 / 2;
}

/* A file of more than max bytes. */
static brk_status too_large(brk_ctx *ctx, const char *path, size_t max)
{
    return brki_error(ctx, BRK_E_TOO_LARGE,
                      "%s: larger than %zu bytes, which no map file of this "
                      "kind needs", path, max);
}

/* image: the file must be a PNG or PGM image; when it is no regular file
 * (a device, a pipe), whose size cannot be known before reading it, the
 * read stops after the first block unless that starts like one. */
static brk_status read_file(brk_ctx *ctx, const char *path, size_t max,
                            int image, uint8_t **data, size_t *size)
{
    FILE *f;
    uint8_t *buf = NULL;
    size_t cap = 0, len = 0, first = 65536;
    struct stat sb;
    int regular = 0;
    *data = NULL;
    *size = 0;
    f = fopen(path, "rb");
    if (!f)
        return brki_error(ctx, BRK_E_IO, "%s: cannot open: %s", path,
                          strerror(errno));
    if (fstat(fileno(f), &sb) == 0 && S_ISREG(sb.st_mode)) {
        regular = 1;
        if (sb.st_size > 0 && (uintmax_t)sb.st_size > (uintmax_t)max) {
            fclose(f);
            return too_large(ctx, path, max);
        }
        /* the whole file and one byte (to see the end) in one block */
        if (sb.st_size > 0 && (uintmax_t)sb.st_size < (uintmax_t)max)
            first = (size_t)sb.st_size + 1;
    }
    for (;;) {
        size_t got;
        if (!regular && image && len > 0 && !brki_is_png(buf, len) &&
            !brki_is_pgm(buf, len)) {
            fclose(f);
            brki_free(&ctx->alloc, buf);
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s: not a PNG or PGM image (no regular file: "
                              "read no further than its first %zu bytes)",
                              path, len);
        }
        if (len == cap) {
            size_t ncap = cap ? cap * 2 : first;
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
            return too_large(ctx, path, max);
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

brk_status brki_read_file_max(brk_ctx *ctx, const char *path, size_t max,
                              uint8_t **data, size_t *size)
{
    return read_file(ctx, path, max, 0, data, size);
}

brk_status brki_read_image_file(brk_ctx *ctx, const char *path,
                                uint8_t **data, size_t *size)
{
    return read_file(ctx, path, brki_image_file_max(ctx), 1, data, size);
}

/* ---- atomic output --------------------------------------------------- */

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

/* ---- grids for the decoders ------------------------------------------ */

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

/* ---- classification -------------------------------------------------- */

/* The classification of ctx's occupied_thresh / free_thresh, negate 0,
 * trinary: what images without a YAML use. */
static void classify_default(brk_ctx *ctx, brki_classify *c,
                             const char *name)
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

/* ---- decoder front ends ---------------------------------------------- */

static brk_status decode(brk_ctx *ctx, brki_decode_fn fn, const void *data,
                         size_t size, const char *name, brk_grid **out)
{
    brki_classify c;
    brki_classify_stats stats;
    brk_status st;
    classify_default(ctx, &c, name);
    st = fn(ctx, data, size, &c, out, &stats);
    if (st == BRK_OK)
        brki_classify_warn(ctx, &c, &stats);
    return st;
}

brk_status brki_decode_mem(brk_ctx *ctx, const char *api,
                           brki_decode_fn fn, const void *data, size_t size,
                           brk_grid **out)
{
    brk_status st;
    if (out)
        *out = NULL;
    st = brki_check_args(ctx, api, out != NULL, data, "data");
    if (st != BRK_OK)
        return st;
    return decode(ctx, fn, data, size, "<memory>", out);
}

brk_status brki_decode_file(brk_ctx *ctx, const char *api,
                            brki_decode_fn fn, const char *path,
                            brk_grid **out)
{
    uint8_t *data = NULL;
    size_t size = 0;
    brk_status st;
    if (out)
        *out = NULL;
    st = brki_check_args(ctx, api, out != NULL, path, "path");
    if (st != BRK_OK)
        return st;
    st = brki_read_image_file(ctx, path, &data, &size);
    if (st != BRK_OK)
        return st;
    st = decode(ctx, fn, data, size, path, out);
    brki_free(&ctx->alloc, data);
    return st;
}
