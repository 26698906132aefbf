/* io_util.c - what the map-file sources share, below all of them:
 * locale-independent number text, whole-file reading within a bound,
 * atomic output files, the owned grid a decoder fills, the map_server
 * classification of pixel values into cells (docs/design.md, decision 1), and
 * the front ends that read, decode and classify an image with the default
 * classification. Calls no other io_*.c (io_internal.h: the order). */
#define _POSIX_C_SOURCE 200809L
#define _XOPEN_SOURCE 700
#include "io_internal.h"
#include "simd.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if !defined(_WIN32)
#include <fcntl.h>
#include <stdint.h>
#include <sys/stat.h>
#include <time.h>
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

#if !defined(_WIN32)
/* A name in the directory of `target` that no one can predict:
 * "<dir>/.brkXXXXXX" (short, so that it fits wherever the target's name
 * does). */
static void out_tmp_name(char *buf, const char *target, unsigned n)
{
    static const char chars[] =
        "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
    static unsigned long counter;
    const char *slash = strrchr(target, '/');
    size_t dlen = slash ? (size_t)(slash - target) + 1 : 0;
    unsigned long long r;
    struct timespec ts;
    int i;
    clock_gettime(CLOCK_REALTIME, &ts);
    r = (unsigned long long)ts.tv_nsec * 6364136223846793005ull ^
        (unsigned long long)getpid() << 32 ^ (unsigned long long)ts.tv_sec ^
        (unsigned long long)(uintptr_t)buf ^ (++counter * 0x9e3779b97f4a7c15ull) ^
        n;
    memcpy(buf, target, dlen);
    memcpy(buf + dlen, ".brk", 4);
    for (i = 0; i < 6; i++) {
        r ^= r >> 29;
        r *= 0xbf58476d1ce4e5b9ull;
        r ^= r >> 32;
        buf[dlen + 4 + i] = chars[r % 62];
    }
    buf[dlen + 10] = '\0';
}
#endif

/* Stages the output: a temporary file created exclusively (O_EXCL,
 * O_NOFOLLOW: never through a planted link) beside the target, with the
 * target's mode when it exists, else 0666 less the umask. A target that
 * is a symbolic link to a file is replaced where the link points; a
 * device or FIFO (/dev/null, /dev/stdout on a pipe) is written in place;
 * a directory is refused before anything is written. */
brk_status brki_out_open(brk_ctx *ctx, brki_out *o, const char *path)
{
    unsigned n;
    if (!o)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT, "brki_out_open: NULL");
    memset(o, 0, sizeof *o);
    if (!ctx || !path || !*path)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "output path is NULL or empty");
    o->path = path;
    o->alloc = &ctx->alloc;
#if defined(_WIN32)
    o->tmp_path = brki_malloc(o->alloc, strlen(path) + 16);
    if (!o->tmp_path)
        return brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory", path);
    for (n = 0; n < 1000; n++) {
        FILE *f;
        sprintf(o->tmp_path, "%s.brk%u", path, n);
        f = fopen(o->tmp_path, "rb");
        if (f) {
            fclose(f);
            continue;
        }
        f = fopen(o->tmp_path, "wb");
        if (!f)
            break;
        o->file = f;
        return BRK_OK;
    }
    brki_free(o->alloc, o->tmp_path);
    o->tmp_path = NULL;
    return brki_error(ctx, BRK_E_IO, "%s: cannot create: %s", path,
                      strerror(errno));
#else
    {
        struct stat sb;
        const char *target = path;
        int have = 0, fd = -1, e = 0;
        if (lstat(path, &sb) == 0) {
            have = 1;
            if (S_ISLNK(sb.st_mode)) {
                have = stat(path, &sb) == 0;
                if (have && S_ISREG(sb.st_mode)) {
                    o->target = realpath(path, NULL);
                    if (!o->target)
                        return brki_error(ctx, BRK_E_IO,
                                          "%s: cannot resolve: %s", path,
                                          strerror(errno));
                    target = o->target;
                }
            }
        }
        if (have && S_ISDIR(sb.st_mode))
            return brki_error(ctx, BRK_E_IO, "%s: cannot write: %s", path,
                              strerror(EISDIR));
        if (have && (!S_ISREG(sb.st_mode) || strncmp(path, "/dev/", 5) == 0 ||
                     strncmp(path, "/proc/", 6) == 0)) {
            /* a device or FIFO, or /dev/stdout and its kin even when they
             * lead to a file: written in place, never replaced */
            free(o->target);
            o->target = NULL;
            FILE *f;
            fd = open(path, O_WRONLY | O_NOCTTY |
                                (S_ISREG(sb.st_mode) ? O_APPEND : 0));
            f = fd >= 0 ? fdopen(fd, "wb") : NULL;
            if (!f) {
                e = errno;
                if (fd >= 0)
                    close(fd);
                return brki_error(ctx, BRK_E_IO, "%s: cannot open: %s", path,
                                  strerror(e));
            }
            o->file = f;
            return BRK_OK;
        }
        o->tmp_path = brki_malloc(o->alloc, strlen(target) + 16);
        if (!o->tmp_path) {
            free(o->target);
            o->target = NULL;
            return brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory",
                              path);
        }
        for (n = 0; n < 100; n++) {
            out_tmp_name(o->tmp_path, target, n);
            fd = open(o->tmp_path,
                      O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_NOCTTY,
                      have ? 0600 : 0666);
            if (fd >= 0 || errno != EEXIST)
                break;
        }
        e = errno;
        if (fd >= 0) {
            FILE *f = NULL;
            if (!have || fchmod(fd, sb.st_mode & 07777) == 0)
                f = fdopen(fd, "wb");
            if (f) {
                o->file = f;
                return BRK_OK;
            }
            e = errno;
            close(fd);
            remove(o->tmp_path);
        }
        brki_free(o->alloc, o->tmp_path);
        o->tmp_path = NULL;
        free(o->target);
        o->target = NULL;
        return brki_error(ctx, BRK_E_IO, "%s: cannot create: %s", path,
                          n == 100 ? "too many temporary files"
                                   : strerror(e));
    }
#endif
}

static void out_release(brki_out *o)
{
    if (o->tmp_path)
        brki_free(o->alloc, o->tmp_path);
    free(o->target);
    o->target = NULL;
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

/* Flushes and closes the staged file; BRK_OK or the error (o aborted). */
static brk_status out_close(brk_ctx *ctx, brki_out *o)
{
    FILE *f = (FILE *)o->file;
    int bad;
    errno = 0;
    bad = fflush(f) != 0 || ferror(f);
    o->file = NULL;
    if (fclose(f) != 0 && !bad)
        bad = 1;
    if (bad) {
        int e = errno ? errno : EIO;
        brki_out_abort(o);
        return brki_error(ctx, BRK_E_IO, "%s: cannot write: %s", o->path,
                          strerror(e));
    }
    return BRK_OK;
}

brk_status brki_out_commit_all(brk_ctx *ctx, brki_out *const *outs,
                               size_t n)
{
    size_t i, j;
    char *backup[8] = {NULL};
    brk_status st = BRK_OK;
    if (n > 8)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brki_out_commit_all: too many outputs");
    for (i = 0; i < n; i++)
        if (!outs[i] || !outs[i]->file) {
            for (j = 0; j < n; j++)
                if (outs[j])
                    brki_out_abort(outs[j]);
            return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                              "brki_out_commit: no open output");
        }
    for (i = 0; i < n && st == BRK_OK; i++)
        st = out_close(ctx, outs[i]);
    if (st != BRK_OK) {
        for (j = 0; j < n; j++)
            brki_out_abort(outs[j]);
        return st;
    }
    for (i = 0; i < n; i++) {
        brki_out *o = outs[i];
        const char *target = o->target ? o->target : o->path;
        if (!o->tmp_path)
            continue; /* written in place */
#if !defined(_WIN32)
        if (n > 1 && access(target, F_OK) == 0) {
            /* a link to the old file, to put it back if a later rename
             * fails */
            unsigned k;
            backup[i] = brki_malloc(o->alloc, strlen(target) + 16);
            for (k = 0; backup[i] && k < 100; k++) {
                out_tmp_name(backup[i], target, k + 100);
                if (link(target, backup[i]) == 0)
                    break;
                if (errno != EEXIST)
                    k = 100;
            }
            if (backup[i] && k >= 100) {
                brki_free(o->alloc, backup[i]);
                backup[i] = NULL;
            }
        }
#else
        remove(target);
#endif
        if (rename(o->tmp_path, target) != 0) {
            int e = errno;
            st = brki_error(ctx, BRK_E_IO,
                            "%s: cannot rename into place: %s", o->path,
                            strerror(e));
            /* put back what the earlier renames replaced */
            for (j = i; j-- > 0;) {
                const char *tj = outs[j]->target ? outs[j]->target
                                                 : outs[j]->path;
                if (!outs[j]->tmp_path)
                    continue;
                if (backup[j])
                    rename(backup[j], tj);
                else
                    remove(tj);
            }
            break;
        }
    }
    for (j = 0; j < n; j++) {
        if (backup[j]) {
            remove(backup[j]); /* a no-op once renamed back */
            brki_free(outs[j]->alloc, backup[j]);
        }
        if (st != BRK_OK && outs[j]->tmp_path && j >= i)
            remove(outs[j]->tmp_path);
        out_release(outs[j]);
    }
    return st;
}

brk_status brki_out_commit(brk_ctx *ctx, brki_out *o)
{
    brki_out *outs[1];
    outs[0] = o;
    return brki_out_commit_all(ctx, outs, 1);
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
