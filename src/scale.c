/*
 * scale.c - the map's scale, for maps of a wrong or unknown resolution
 * (scale_range > 0; brk_analyze(3), brk_register_arw(3)).
 *
 * The map M is resampled by candidate scales s (brki_grid_scaled: M_s has
 * ceil(w s) x ceil(h s) cells and an image of every occupied cell of M)
 * and M_s is registered against R as a whole. A scale is scored by the
 * share of M_s's occupied cells that lie within one cell of R's under the
 * registration's pose (BRK_REG_INLIER_FRACTION): a share, so it does not
 * grow with the number of cells that scaling up makes.
 *
 *  1. s = 1: a whole-map registration with the context's parameters
 *     (every rotation and shift unless angle_range / shift_range say
 *     otherwise). Its pose is the guess of the others.
 *  2. Candidates over [1 - S, 1 + S], both ends included, in steps of at
 *     most SCALE_STEP: each a local registration about the pose of its
 *     neighbour towards 1, its shift moved by what the scale moves the
 *     map's centroid (x' = s R x + t), with few walks and steps.
 *  3. Golden-section search in the step either side of the best, down to
 *     SCALE_TOL.
 *
 * Local registrations cost a fraction of a global one, so the estimate is
 * about as dear as a few registrations of the whole map. Not installed.
 */
#include "dt.h"
#include "registration.h"

#include <math.h>
#include <string.h>

#define SCALE_STEP 0.01
#define SCALE_TOL 0.001
/* The local registrations: within this many degrees and cells (plus what
 * a step of scale moves the farthest cell) of the guess, with these
 * walks and steps. */
#define LOCAL_DEG 4.0
#define LOCAL_CELLS 4.0
#define LOCAL_RESTARTS 2
#define LOCAL_ITERATIONS 60

typedef struct scale_run {
    brk_ctx *ctx;
    const brk_grid *reference, *map;
    double cx, cy;   /* the centroid of M's occupied cells             */
    double extent;   /* the largest distance of one from the centroid  */
    size_t evals;
    uint32_t *dt;    /* R's L1 distance transform, up to DT_CAP        */
    uint32_t *mx, *my; /* M's occupied cells                          */
    size_t n;
} scale_run;

/* The figure: the mean distance to R's walls, up to DT_CAP cells. */
#define DT_CAP 6

/* The mean of R's distance transform, interpolated, at M's occupied
 * cells under x' = s R x + t (cells off R count DT_CAP): the map's own
 * cells, so the resampling of M_s adds nothing to it. Lower is better. */
static double figure(const scale_run *sr, double s, const brk_pose2 *p)
{
    const brk_grid *r = sr->reference;
    double c = s * cos(p->theta), sn = s * sin(p->theta), sum = 0.0;
    size_t k, w = r->width, h = r->height;
    for (k = 0; k < sr->n; k++) {
        double x = (double)sr->mx[k], y = (double)sr->my[k];
        double u = c * x - sn * y + p->tx, v = sn * x + c * y + p->ty;
        double fu = floor(u), fv = floor(v), a = u - fu, b = v - fv;
        if (fu < 0.0 || fv < 0.0 || fu + 1.0 >= (double)w ||
            fv + 1.0 >= (double)h) {
            sum += DT_CAP;
            continue;
        }
        {
            const uint32_t *d = sr->dt + (size_t)fv * w + (size_t)fu;
            sum += (1.0 - b) * ((1.0 - a) * d[0] + a * d[1]) +
                   b * ((1.0 - a) * d[w] + a * d[w + 1]);
        }
    }
    return sr->n ? sum / (double)sr->n : (double)DT_CAP;
}

/* The pose under scale s2 that lays M's centroid where p (under s1) does. */
static brk_pose2 moved(const scale_run *sr, const brk_pose2 *p, double s1,
                       double s2)
{
    brk_pose2 q = *p;
    double c = cos(p->theta), sn = sin(p->theta), d = s1 - s2;
    q.tx += d * (c * sr->cx - sn * sr->cy);
    q.ty += d * (sn * sr->cx + c * sr->cy);
    return q;
}

/* Registers M_s against R: about *guess when it is not NULL (a local
 * search with few walks), else with the context's parameters. *score is
 * figure() (negated: higher is better), *pose the pose found. */
static brk_status score_at(scale_run *sr, double s, const brk_pose2 *guess,
                           double ds, double *score, brk_pose2 *pose)
{
    brk_ctx *ctx = sr->ctx;
    double saved[BRKI_P_COUNT];
    brki_map_part part = brki_map_part_mask(NULL);
    brk_registration *reg = NULL;
    brk_grid *ms = NULL;
    brk_status st = brki_grid_scaled(ctx, sr->map, s, &ms);
    if (st != BRK_OK)
        return st;
    ms->resolution = 0.0; /* M_s is taken to be at R's resolution */
    memcpy(saved, ctx->params, sizeof saved);
    if (guess) {
        part.angle_range = LOCAL_DEG;
        part.shift_range = LOCAL_CELLS + ds * sr->extent;
        ctx->params[BRKI_P_ARW_RESTARTS] = LOCAL_RESTARTS;
        if (ctx->params[BRKI_P_ARW_ITERATIONS] > LOCAL_ITERATIONS)
            ctx->params[BRKI_P_ARW_ITERATIONS] = LOCAL_ITERATIONS;
        ctx->params[BRKI_P_HYPOTHESES] = 1;
    }
    st = brki_register_arw_cached(ctx, sr->reference, NULL, ms, &part, guess,
                                  NULL, &reg);
    memcpy(ctx->params, saved, sizeof saved);
    if (reg) {
        brk_registration_pose(reg, pose);
        *score = -figure(sr, s, pose);
        if (st == BRK_E_REJECTED)
            st = BRK_OK;
    }
    sr->evals++;
    brki_log(ctx, BRK_LOG_DEBUG, "scale %.4f: %.4f cells from R on the mean",
             s, reg ? -*score : 0.0);
    brk_registration_free(reg);
    brk_grid_free(ms);
    return st;
}

static brk_status centroid(scale_run *sr)
{
    const brk_grid *m = sr->map, *r = sr->reference;
    brk_ctx *ctx = sr->ctx;
    double sx = 0.0, sy = 0.0, n = 0.0, e = 0.0;
    size_t x, y, cnt = brk_grid_count(m, BRK_CELL_OCCUPIED);
    uint8_t *mask = brki_malloc(&ctx->alloc, r->width * r->height);
    sr->dt = brki_alloc_n(&ctx->alloc, r->width * r->height, sizeof *sr->dt);
    sr->mx = brki_alloc_n(&ctx->alloc, cnt ? cnt : 1, sizeof *sr->mx);
    sr->my = brki_alloc_n(&ctx->alloc, cnt ? cnt : 1, sizeof *sr->my);
    if (!mask || !sr->dt || !sr->mx || !sr->my) {
        brki_free(&ctx->alloc, mask);
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "scale: out of memory for a %zu x %zu reference",
                          r->width, r->height);
    }
    for (y = 0; y < r->height; y++)
        for (x = 0; x < r->width; x++)
            mask[y * r->width + x] = (uint8_t)brki_occupied(r, x, y);
    brki_dt_l1(mask, r->width, r->height, DT_CAP, sr->dt);
    brki_free(&ctx->alloc, mask);
    for (y = 0; y < m->height; y++)
        for (x = 0; x < m->width; x++)
            if (brki_occupied(m, x, y) && sr->n < cnt) {
                sr->mx[sr->n] = (uint32_t)x;
                sr->my[sr->n++] = (uint32_t)y;
                sx += (double)x;
                sy += (double)y;
                n += 1.0;
            }
    if (n == 0.0)
        return brki_error(sr->ctx, BRK_E_EMPTY,
                          "the map has no occupied cell");
    sr->cx = sx / n;
    sr->cy = sy / n;
    for (y = 0; y < m->height; y++)
        for (x = 0; x < m->width; x++)
            if (brki_occupied(m, x, y)) {
                double d = hypot((double)x - sr->cx, (double)y - sr->cy);
                if (d > e)
                    e = d;
            }
    sr->extent = e;
    return BRK_OK;
}

brk_status brki_scale_estimate(brk_ctx *ctx, const brk_grid *reference,
                               const brk_grid *map, double range,
                               double *scale)
{
    scale_run sr;
    brk_status st;
    double f[64], s_of[64], step, best_f, a, b, c1, c2, f1, f2, t0;
    brk_pose2 p[64], p1, p2, pb;
    int n, i, k, k0, ib;
    const double g = 0.5 * (sqrt(5.0) - 1.0);
    *scale = 1.0;
    if (!(range > 0.0))
        return BRK_OK;
    memset(&sr, 0, sizeof sr);
    sr.ctx = ctx;
    sr.reference = reference;
    sr.map = map;
    t0 = brki_now();
    st = centroid(&sr);
    if (st != BRK_OK)
        goto done;
    n = (int)ceil(2.0 * range / SCALE_STEP - 1e-9);
    if (n < 2)
        n = 2;
    if (n > 62)
        n = 62;
    step = 2.0 * range / n;
    /* the candidate nearest 1 first, with the context's search */
    k0 = (int)floor(range / step + 0.5);
    for (k = 0; k <= n; k++)
        s_of[k] = 1.0 - range + step * k;
    st = score_at(&sr, s_of[k0], NULL, 0.0, &f[k0], &p[k0]);
    /* then outwards, each about its neighbour's pose */
    for (k = k0 + 1; st == BRK_OK && k <= n; k++) {
        brk_pose2 q = moved(&sr, &p[k - 1], s_of[k - 1], s_of[k]);
        st = score_at(&sr, s_of[k], &q, step, &f[k], &p[k]);
    }
    for (k = k0 - 1; st == BRK_OK && k >= 0; k--) {
        brk_pose2 q = moved(&sr, &p[k + 1], s_of[k + 1], s_of[k]);
        st = score_at(&sr, s_of[k], &q, step, &f[k], &p[k]);
    }
    if (st != BRK_OK)
        goto done;
    ib = k0;
    for (k = 0; k <= n; k++)
        if (f[k] > f[ib])
            ib = k;
    best_f = f[ib];
    pb = p[ib];
    *scale = s_of[ib];
    /* golden section in [s_ib - step, s_ib + step] */
    a = ib > 0 ? s_of[ib - 1] : s_of[ib];
    b = ib < n ? s_of[ib + 1] : s_of[ib];
    c1 = b - g * (b - a);
    c2 = a + g * (b - a);
    p1 = moved(&sr, &pb, s_of[ib], c1);
    st = score_at(&sr, c1, &p1, step, &f1, &p1);
    p2 = moved(&sr, &pb, s_of[ib], c2);
    if (st == BRK_OK)
        st = score_at(&sr, c2, &p2, step, &f2, &p2);
    for (i = 0; st == BRK_OK && b - a > SCALE_TOL && i < 20; i++) {
        if (f1 > best_f) {
            best_f = f1;
            *scale = c1;
        }
        if (f2 > best_f) {
            best_f = f2;
            *scale = c2;
        }
        if (f1 >= f2) { /* the best lies in [a, c2] */
            b = c2;
            c2 = c1;
            f2 = f1;
            p2 = p1;
            c1 = b - g * (b - a);
            p1 = moved(&sr, &p2, c2, c1);
            st = score_at(&sr, c1, &p1, step, &f1, &p1);
        } else {
            a = c1;
            c1 = c2;
            f1 = f2;
            p1 = p2;
            c2 = a + g * (b - a);
            p2 = moved(&sr, &p1, c1, c2);
            st = score_at(&sr, c2, &p2, step, &f2, &p2);
        }
    }
    if (st == BRK_OK) {
        if (f1 > best_f) {
            best_f = f1;
            *scale = c1;
        }
        if (f2 > best_f) {
            best_f = f2;
            *scale = c2;
        }
    }
    brki_log(ctx, BRK_LOG_INFO,
             "scale: %.4f (%.3f cells from R on the mean; %zu "
             "registrations, %.2f s)",
             *scale, -best_f, sr.evals, brki_now() - t0);
done:
    brki_free(&ctx->alloc, sr.dt);
    brki_free(&ctx->alloc, sr.mx);
    brki_free(&ctx->alloc, sr.my);
    return st;
}
