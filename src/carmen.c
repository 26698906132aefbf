/*
 * carmen.c - brk_perturb_carmen(): the pose and scan stream of a CARMEN log
 * with corrected poses (FLASER lines), rendered into a reference from the
 * logged poses and into a broken map from the same poses with bump noise.
 *
 * Format (one message per line):
 *   FLASER n r1 .. rn x y theta odom_x odom_y odom_theta ts host logger_ts
 * ranges in metres, angles in radians, beams spread evenly over 180 degrees
 * from -90 to +90 (first and last beam on those bounds). Other messages
 * and '#' comments are skipped; the trailing timestamps and host are not
 * needed. The file must be plain text: gzip-compressed logs are refused
 * with BRK_E_NOT_SUPPORTED (libbrk has no zlib dependency; decompress with
 * gzip -dc first; brk perturb --carmen does that itself).
 */
#include "perturb.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_BEAMS 65536          /* more beams on one line are refused   */
#define MAX_LINE (64u << 20)     /* bytes of one line                    */
#define MARGIN 2                 /* free cells around the scans' extent  */

typedef struct raw {
    size_t n_scans, cap_scans;
    double *pose;    /* 3 per scan, metres and radians                  */
    size_t *first;   /* cap_scans + 1                                    */
    size_t n_r, cap_r;
    float *r;
} raw;

static void raw_free(const brk_allocator *a, raw *w)
{
    brki_free(a, w->pose);
    brki_free(a, w->first);
    brki_free(a, w->r);
}

/* Reads one line into *buf; 1 = a line, 0 = end of file, -1 = error. */
static int read_line(brk_ctx *ctx, FILE *f, char **buf, size_t *cap,
                     size_t *len, const char *path, size_t lineno,
                     brk_status *st)
{
    int c;
    *len = 0;
    while ((c = getc(f)) != EOF) {
        if (*len + 1 >= *cap) {
            size_t nc = *cap ? *cap * 2 : 4096;
            char *nb;
            if (nc > MAX_LINE) {
                *st = brki_error(ctx, BRK_E_FORMAT,
                                 "%s:%zu: line longer than %u bytes", path,
                                 lineno, MAX_LINE);
                return -1;
            }
            nb = brki_realloc(&ctx->alloc, *buf, nc);
            if (!nb) {
                *st = brki_error(ctx, BRK_E_NO_MEMORY, "%s:%zu: out of memory",
                                 path, lineno);
                return -1;
            }
            *buf = nb;
            *cap = nc;
        }
        if (c == '\n')
            break;
        if (c == '\0') {
            *st = brki_error(ctx, BRK_E_FORMAT,
                             "%s:%zu: NUL byte: not a text log", path,
                             lineno);
            return -1;
        }
        (*buf)[(*len)++] = (char)c;
    }
    if (ferror(f)) {
        *st = brki_error(ctx, BRK_E_IO, "%s: read error: %s", path,
                         strerror(errno));
        return -1;
    }
    if (c == EOF && *len == 0)
        return 0;
    if (*len && (*buf)[*len - 1] == '\r')
        (*len)--;
    (*buf)[*len] = '\0';
    return 1;
}

/* A finite number at *p, moving *p past it. */
static int number(char **p, double *v)
{
    char *end;
    while (**p == ' ' || **p == '\t')
        (*p)++;
    if (!**p)
        return -1;
    errno = 0;
    *v = strtod(*p, &end);
    if (end == *p || (*end && *end != ' ' && *end != '\t') ||
        !isfinite(*v))
        return -1;
    *p = end;
    return 0;
}

static brk_status parse_flaser(brk_ctx *ctx, raw *w, char *p,
                               const char *path, size_t lineno)
{
    const brk_allocator *a = &ctx->alloc;
    double v, pose[3], odom[3];
    size_t n, i;
    char *end;
    while (*p == ' ' || *p == '\t')
        p++;
    errno = 0;
    if (*p == '-' || *p == '+')
        return brki_error(ctx, BRK_E_FORMAT,
                          "%s:%zu: FLASER: bad beam count", path, lineno);
    {
        unsigned long long nn = strtoull(p, &end, 10);
        if (end == p || (*end && *end != ' ' && *end != '\t'))
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s:%zu: FLASER: bad beam count", path, lineno);
        if (errno == ERANGE || nn > MAX_BEAMS)
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s:%zu: FLASER: %.20s beams: more than %d "
                              "refused",
                              path, lineno, p, MAX_BEAMS);
        if (nn == 0)
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s:%zu: FLASER: no beams", path, lineno);
        n = (size_t)nn;
    }
    p = end;
    if (w->n_r + n > w->cap_r) {
        size_t nc = w->cap_r ? w->cap_r : 65536;
        float *nr;
        while (nc < w->n_r + n)
            nc *= 2;
        nr = brki_realloc(a, w->r, nc * sizeof *nr);
        if (!nr)
            return brki_error(ctx, BRK_E_NO_MEMORY, "%s:%zu: out of memory",
                              path, lineno);
        w->r = nr;
        w->cap_r = nc;
    }
    for (i = 0; i < n; i++) {
        if (number(&p, &v))
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s:%zu: FLASER: range %zu of %zu missing or "
                              "not a number",
                              path, lineno, i + 1, n);
        w->r[w->n_r + i] = (float)v;
    }
    for (i = 0; i < 3; i++)
        if (number(&p, &pose[i]))
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s:%zu: FLASER: pose (x y theta) missing or "
                              "not a number after %zu ranges",
                              path, lineno, n);
    for (i = 0; i < 3; i++)
        if (number(&p, &odom[i]))
            return brki_error(ctx, BRK_E_FORMAT,
                              "%s:%zu: FLASER: odometry pose missing or not "
                              "a number",
                              path, lineno);
    if (w->n_scans + 1 >= w->cap_scans) {
        size_t nc = w->cap_scans ? w->cap_scans * 2 : 1024;
        double *np = brki_realloc(a, w->pose, nc * 3 * sizeof *np);
        size_t *nf;
        if (!np)
            return brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory",
                              path);
        w->pose = np;
        nf = brki_realloc(a, w->first, (nc + 1) * sizeof *nf);
        if (!nf)
            return brki_error(ctx, BRK_E_NO_MEMORY, "%s: out of memory",
                              path);
        w->first = nf;
        w->cap_scans = nc;
        if (w->n_scans == 0)
            w->first[0] = 0;
    }
    memcpy(&w->pose[3 * w->n_scans], pose, sizeof pose);
    w->n_r += n;
    w->n_scans++;
    w->first[w->n_scans] = w->n_r;
    return BRK_OK;
}

static brk_status read_log(brk_ctx *ctx, const char *path, raw *w)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t cap = 0, len, lineno = 0;
    brk_status st = BRK_OK;
    int c1, c2, r;
    if (!f)
        return brki_error(ctx, BRK_E_IO, "%s: cannot open: %s", path,
                          strerror(errno));
    c1 = getc(f);
    c2 = getc(f);
    if (c1 == 0x1f && c2 == 0x8b) {
        fclose(f);
        return brki_error(ctx, BRK_E_NOT_SUPPORTED,
                          "%s: gzip-compressed; decompress it first "
                          "(gzip -dc)",
                          path);
    }
    rewind(f);
    while ((r = read_line(ctx, f, &buf, &cap, &len, path, lineno + 1, &st)) >
           0) {
        char *p = buf;
        lineno++;
        while (*p == ' ' || *p == '\t')
            p++;
        if (strncmp(p, "FLASER", 6) != 0 || (p[6] != ' ' && p[6] != '\t'))
            continue;
        st = parse_flaser(ctx, w, p + 6, path, lineno);
        if (st != BRK_OK)
            break;
    }
    if (r < 0 || st != BRK_OK) {
        fclose(f);
        brki_free(&ctx->alloc, buf);
        return st;
    }
    fclose(f);
    brki_free(&ctx->alloc, buf);
    if (w->n_scans == 0)
        return brki_error(ctx, BRK_E_FORMAT, "%s: no FLASER line", path);
    return BRK_OK;
}

/* How the log lies on the grid. */
typedef struct layout {
    double resolution;   /* metres per cell                               */
    double range_m;      /* the range parameter, in metres                */
    double max_r;        /* the log's largest reading                     */
    double xmin, ymax;   /* metres at the centres of the left and top     */
                         /* cells                                         */
    size_t gw, gh;       /* the grid's size                               */
} layout;

/* Whether a reading counts: those <= 0 and those at the log's largest
 * value, which in these logs is the sensor's "no return" code (81.91,
 * 81.83, 32.767, ...), do not. */
static int usable(double r, const layout *L)
{
    return r > 0 && !(r >= L->max_r - 1e-6);
}

/* The grid: the extent of poses and end points (readings cut at the
 * range), in metres, with MARGIN free cells around. */
static brk_status place_grid(brk_ctx *ctx, const char *log_path,
                             const raw *w, layout *L)
{
    brki_box bb;
    size_t i, b;
    double fw, fh;

    bb.minx = bb.maxx = w->pose[0];
    bb.miny = bb.maxy = w->pose[1];
    for (i = 0; i < w->n_scans; i++) {
        double x = w->pose[3 * i], y = w->pose[3 * i + 1];
        double t = w->pose[3 * i + 2];
        size_t n = w->first[i + 1] - w->first[i];
        for (b = 0; b < n; b++) {
            double r = w->r[w->first[i] + b];
            double a = brki_beam_angle(t, b, n);
            if (!usable(r, L))
                continue;
            if (r > L->range_m)
                r = L->range_m;
            brki_box_add(&bb, x + r * cos(a), y + r * sin(a));
        }
        brki_box_add(&bb, x, y);
    }
    fw = (bb.maxx - bb.minx) / L->resolution + 1 + 2 * MARGIN;
    fh = (bb.maxy - bb.miny) / L->resolution + 1 + 2 * MARGIN;
    if (!(fw < 1e8 && fh < 1e8))
        return brki_error(ctx, BRK_E_TOO_LARGE,
                          "%s: the scans span %.0f x %.0f cells at %g m",
                          log_path, fw, fh, L->resolution);
    L->gw = (size_t)ceil(fw);
    L->gh = (size_t)ceil(fh);
    L->xmin = bb.minx - MARGIN * L->resolution;
    L->ymax = bb.maxy + MARGIN * L->resolution;
    return brki_check_size(ctx, L->gw, L->gh, log_path);
}

/* The log's scans in grid cells. Cell (0,0) is the top-left:
 * x = (X - xmin) / res, y = (ymax - Y) / res; y points down, so angles
 * change sign. A reading is a hit below the range; past it, it marks free
 * cells up to the range. */
static brk_status to_scans(brk_ctx *ctx, const raw *w, const layout *L,
                           brki_scans *scans)
{
    double res = L->resolution;
    size_t i, b, cap_poses = 0;
    brk_status st;

    for (i = 0; i < w->n_scans; i++) {
        double x = w->pose[3 * i], y = w->pose[3 * i + 1];
        double t = w->pose[3 * i + 2];
        size_t n = w->first[i + 1] - w->first[i];
        st = brki_scans_pose(ctx, scans, &cap_poses, (x - L->xmin) / res,
                             (L->ymax - y) / res, brki_wrap(-t));
        if (st != BRK_OK)
            return st;
        for (b = 0; b < n; b++) {
            double r = w->r[w->first[i] + b];
            double a = brki_beam_angle(t, b, n);
            int hit = 1;
            if (!usable(r, L))
                continue;
            if (r >= L->range_m) {
                hit = 0;
                r = L->range_m;
            }
            st = brki_scans_beam(ctx, scans, (x + r * cos(a) - L->xmin) / res,
                                 (L->ymax - (y + r * sin(a))) / res, hit);
            if (st != BRK_OK)
                return st;
        }
    }
    return BRK_OK;
}

brk_status brk_perturb_carmen(brk_ctx *ctx, const char *log_path,
                              double resolution, brk_scenario **out)
{
    raw w;
    brki_scans scans;
    brki_rng rng;
    layout L;
    size_t i;
    brk_status st;
    if (out)
        *out = NULL;
    st = brki_check_args(ctx, "brk_perturb_carmen", out != NULL, log_path,
                         "log_path");
    if (st != BRK_OK)
        return st;
    if (!(resolution > 0) || !isfinite(resolution))
        return brki_error(ctx, BRK_E_OUT_OF_RANGE,
                          "%s: resolution %g must be a positive number of "
                          "metres per cell",
                          log_path, resolution);
    memset(&w, 0, sizeof w);
    memset(&scans, 0, sizeof scans);
    st = read_log(ctx, log_path, &w);
    if (st != BRK_OK)
        goto done;
    memset(&L, 0, sizeof L);
    L.resolution = resolution;
    L.range_m = brki_param(ctx, BRKI_P_PERTURB_RANGE) * resolution;
    for (i = 0; i < w.n_r; i++)
        if (w.r[i] > L.max_r)
            L.max_r = w.r[i];
    st = place_grid(ctx, log_path, &w, &L);
    if (st == BRK_OK)
        st = to_scans(ctx, &w, &L, &scans);
    if (st != BRK_OK)
        goto done;
    brki_rng_seed(&rng, ctx->seed, BRKI_RNG_STREAM);
    /* ROS origin: the bottom-left corner of the bottom-left cell. */
    st = brki_perturb_build(ctx, &rng, &scans, L.gw, L.gh, resolution,
                            L.xmin - 0.5 * resolution,
                            L.ymax - ((double)L.gh - 0.5) * resolution, 0.0,
                            1, out);
done:
    raw_free(&ctx->alloc, &w);
    brki_scans_free(&ctx->alloc, &scans);
    return st;
}
