/*
 * perturb.c - broken maps with ground truth by the paper's bump-noise model
 * (Birk, section 1): a simulated robot with a 2D range sensor drives through
 * the free space of an environment; the reference is built from its true
 * poses, the map from poses that suffer bump noise.
 *
 * Stages: (1) the path: random waypoints on the free cells with clearance,
 * joined by BFS shortest paths, each waypoint the nearest of a few random
 * cells no scan has seen yet (a coverage-like walk); poses every `step`
 * cells of path, heading along the path. (2) ray casting: `beams` beams over
 * 180 degrees (-90 .. +90 inclusive) up to `range` cells against the
 * environment's occupied and unknown cells. (3) bump noise and map building
 * (brki_perturb_build, shared with brk_perturb_carmen). See brk_perturb(3).
 */
#include "perturb.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Hard limits of the walk, so that no map makes it run away. */
#define MAX_WAYPOINTS 2000
#define MAX_POSES 200000
#define TARGET_SAMPLES 4
#define COVERAGE_DONE 0.97
/* A cell is occupied when a beam ended in it and at most OCC_RATIO beams
 * passed through it per beam that ended there (as log-odds mappers weigh
 * a hit against about three passes): noisy real scans keep their walls. */
#define OCC_RATIO 3

/* ---- scan streams ------------------------------------------------------ */

void brki_scans_free(const brk_allocator *a, brki_scans *s)
{
    brki_free(a, s->px);
    brki_free(a, s->py);
    brki_free(a, s->pth);
    brki_free(a, s->first);
    brki_free(a, s->ex);
    brki_free(a, s->ey);
    brki_free(a, s->hit);
    memset(s, 0, sizeof *s);
}

static int grow(const brk_allocator *a, void **p, size_t n, size_t size)
{
    void *q;
    if (n > (size_t)-1 / size)
        return -1;
    q = brki_realloc(a, *p, n * size);
    if (!q)
        return -1;
    *p = q;
    return 0;
}

brk_status brki_scans_pose(brk_ctx *ctx, brki_scans *s, size_t *cap,
                           double x, double y, double theta)
{
    const brk_allocator *a = &ctx->alloc;
    if (s->n_poses + 1 >= *cap || !s->first) {
        size_t nc = *cap ? *cap * 2 : 256;
        if (grow(a, (void **)&s->px, nc, sizeof *s->px) ||
            grow(a, (void **)&s->py, nc, sizeof *s->py) ||
            grow(a, (void **)&s->pth, nc, sizeof *s->pth) ||
            grow(a, (void **)&s->first, nc + 1, sizeof *s->first))
            return brki_error(ctx, BRK_E_NO_MEMORY,
                              "perturb: no memory for %zu poses", nc);
        *cap = nc;
        if (s->n_poses == 0)
            s->first[0] = 0;
    }
    s->px[s->n_poses] = x;
    s->py[s->n_poses] = y;
    s->pth[s->n_poses] = theta;
    s->n_poses++;
    s->first[s->n_poses] = s->n_beams;
    return BRK_OK;
}

brk_status brki_scans_beam(brk_ctx *ctx, brki_scans *s, double ex, double ey,
                           int hit)
{
    const brk_allocator *a = &ctx->alloc;
    if (s->n_beams >= s->cap_beams) {
        size_t nc = s->cap_beams ? s->cap_beams * 2 : 4096;
        if (grow(a, (void **)&s->ex, nc, sizeof *s->ex) ||
            grow(a, (void **)&s->ey, nc, sizeof *s->ey) ||
            grow(a, (void **)&s->hit, nc, sizeof *s->hit))
            return brki_error(ctx, BRK_E_NO_MEMORY,
                              "perturb: no memory for %zu beams", nc);
        s->cap_beams = nc;
    }
    s->ex[s->n_beams] = ex;
    s->ey[s->n_beams] = ey;
    s->hit[s->n_beams] = (uint8_t)(hit != 0);
    s->n_beams++;
    if (s->n_poses)
        s->first[s->n_poses] = s->n_beams;
    return BRK_OK;
}

static long cell_of(double v) { return (long)floor(v + 0.5); }

/* ---- ray casting and rendering ----------------------------------------- */

/* Cell accumulators of one grid being built. */
typedef struct acc {
    size_t w, h;
    uint16_t *hits, *frees;
    /* label tracking (map only): segments render in order, so the hits of
     * one segment on a cell are contiguous in time. */
    uint32_t *cur_seg, *best_seg;
    uint16_t *cur_cnt, *best_cnt;
} acc;

static void mark(acc *A, long x, long y, int hit, uint32_t seg)
{
    size_t i;
    if (x < 0 || y < 0 || (size_t)x >= A->w || (size_t)y >= A->h)
        return;
    i = (size_t)y * A->w + (size_t)x;
    if (!hit) {
        if (A->frees[i] < UINT16_MAX)
            A->frees[i]++;
        return;
    }
    if (A->hits[i] < UINT16_MAX)
        A->hits[i]++;
    if (A->cur_seg) {
        if (A->cur_seg[i] != seg) {
            A->cur_seg[i] = seg;
            A->cur_cnt[i] = 0;
        }
        if (A->cur_cnt[i] < UINT16_MAX)
            A->cur_cnt[i]++;
        if (A->cur_cnt[i] > A->best_cnt[i]) { /* ties: the earlier one */
            A->best_cnt[i] = A->cur_cnt[i];
            A->best_seg[i] = seg;
        }
    }
}

/* Cells from the sensor (sx, sy) to the end point (ex, ey): every cell the
 * segment crosses is free, the end cell occupied if `hit`. A grid walk
 * (Amanatides and Woo) that always arrives at the end cell. */
static void trace(acc *A, double sx, double sy, double ex, double ey,
                  int hit, uint32_t seg)
{
    long cx = cell_of(sx), cy = cell_of(sy);
    long tx = cell_of(ex), ty = cell_of(ey);
    double dx = ex - sx, dy = ey - sy;
    long stx = dx > 0 ? 1 : -1, sty = dy > 0 ? 1 : -1;
    double tmx = HUGE_VAL, tmy = HUGE_VAL, tdx = HUGE_VAL, tdy = HUGE_VAL;
    long n = labs(tx - cx) + labs(ty - cy), k;
    if (dx != 0) {
        tmx = ((double)cx + 0.5 * (double)stx - sx) / dx;
        tdx = 1.0 / fabs(dx);
    }
    if (dy != 0) {
        tmy = ((double)cy + 0.5 * (double)sty - sy) / dy;
        tdy = 1.0 / fabs(dy);
    }
    if (tx != cx)
        stx = tx > cx ? 1 : -1;
    if (ty != cy)
        sty = ty > cy ? 1 : -1;
    for (k = 0; k < n; k++) {
        mark(A, cx, cy, 0, seg);
        if (cx != tx && (cy == ty || tmx < tmy)) {
            cx += stx;
            tmx += tdx;
        } else {
            cy += sty;
            tmy += tdy;
        }
    }
    mark(A, tx, ty, hit, seg);
}

/* Casts one beam from (px, py) at angle a against env, at most `range`
 * cells. Occupied and unknown cells both stop it and return it: unknown
 * space is the environment's frontier, and a simulated world must be
 * closed (maps with graded walls classify many wall cells unknown). The
 * end point lies in the middle of the hit cell's stretch of the ray, so
 * that rendering it marks that very cell. */
static int cast(const brk_grid *env, double px, double py, double a,
                double range, uint8_t *seen, double *ex, double *ey)
{
    double dx = cos(a), dy = sin(a);
    long cx = cell_of(px), cy = cell_of(py);
    long stx = dx > 0 ? 1 : -1, sty = dy > 0 ? 1 : -1;
    double tmx = HUGE_VAL, tmy = HUGE_VAL, tdx = HUGE_VAL, tdy = HUGE_VAL;
    double t_enter = 0.0;
    long w = (long)env->width, h = (long)env->height;
    if (fabs(dx) > 1e-12) {
        tmx = ((double)cx + 0.5 * (double)stx - px) / dx;
        tdx = 1.0 / fabs(dx);
    }
    if (fabs(dy) > 1e-12) {
        tmy = ((double)cy + 0.5 * (double)sty - py) / dy;
        tdy = 1.0 / fabs(dy);
    }
    for (;;) {
        double t_exit = tmx < tmy ? tmx : tmy;
        if (cx < 0 || cy < 0 || cx >= w || cy >= h)
            break;
        if (t_enter > 0 &&
            brki_cell(env, (size_t)cx, (size_t)cy) != BRK_CELL_FREE) {
            double t = 0.5 * (t_enter + t_exit);
            if (t > range)
                t = range;
            *ex = px + t * dx;
            *ey = py + t * dy;
            /* A ray through a cell corner crosses it in no length: end in
             * the cell's centre instead, so that it is the cell marked. */
            if (cell_of(*ex) != cx || cell_of(*ey) != cy) {
                *ex = (double)cx;
                *ey = (double)cy;
            }
            return 1;
        }
        if (seen)
            seen[(size_t)cy * env->width + (size_t)cx] = 1;
        if (t_exit > range)
            break;
        t_enter = t_exit;
        if (tmx < tmy) {
            cx += stx;
            tmx += tdx;
        } else {
            cy += sty;
            tmy += tdy;
        }
    }
    *ex = px + range * dx;
    *ey = py + range * dy;
    return 0;
}

/* ---- the path ---------------------------------------------------------- */

typedef struct walk {
    brk_ctx *ctx;
    const brk_grid *env;
    size_t w, h, n;
    uint8_t *clr;      /* clearance                                      */
    uint8_t *ok;       /* traversable: free with clearance               */
    uint8_t *seen;     /* touched by a scan                              */
    int32_t *dist;     /* BFS                                            */
    uint32_t *parent;
    uint32_t *queue;
    uint32_t *path;    /* cells of the current leg                       */
    double range, step;
    int beams;
    brki_scans *scans;
    size_t cap_poses;
    double carry;      /* path length since the last pose                */
    double last_theta;
} walk;

/* L1 distance of every cell to the nearest cell that is not free (or the
 * border), truncated at 255: two passes. */
static void clearance(const brk_grid *env, uint8_t *out)
{
    size_t w = env->width, h = env->height, x, y;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            unsigned v = 0;
            if (brki_cell(env, x, y) == BRK_CELL_FREE) {
                unsigned l = x ? out[y * w + x - 1] : 0;
                unsigned u = y ? out[(y - 1) * w + x] : 0;
                v = (l < u ? l : u) + 1;
                if (v > 255)
                    v = 255;
            }
            out[y * w + x] = (uint8_t)v;
        }
    for (y = h; y-- > 0;)
        for (x = w; x-- > 0;) {
            unsigned v = out[y * w + x];
            unsigned r = x + 1 < w ? out[y * w + x + 1] : 0;
            unsigned d = y + 1 < h ? out[(y + 1) * w + x] : 0;
            unsigned m = (r < d ? r : d) + 1;
            if (m < v)
                out[y * w + x] = (uint8_t)m;
        }
}

static const int NX[8] = {1, -1, 0, 0, 1, 1, -1, -1};
static const int NY[8] = {0, 0, 1, -1, 1, -1, 1, -1};

/* BFS over traversable cells from `src`; returns the cells reached (in
 * queue order, queue[0 .. count-1]). dist -1 where not reached. */
static size_t bfs(walk *W, uint32_t src)
{
    size_t head = 0, tail = 0, i;
    for (i = 0; i < W->n; i++)
        W->dist[i] = -1;
    W->dist[src] = 0;
    W->parent[src] = src;
    W->queue[tail++] = src;
    while (head < tail) {
        uint32_t c = W->queue[head++];
        long x = (long)(c % W->w), y = (long)(c / W->w);
        int k;
        for (k = 0; k < 8; k++) {
            long nx = x + NX[k], ny = y + NY[k];
            uint32_t nc;
            if (nx < 0 || ny < 0 || nx >= (long)W->w || ny >= (long)W->h)
                continue;
            nc = (uint32_t)((size_t)ny * W->w + (size_t)nx);
            if (!W->ok[nc] || W->dist[nc] >= 0)
                continue;
            /* no corner cutting between two blocked cells */
            if (k >= 4 && !W->ok[(size_t)y * W->w + (size_t)nx] &&
                !W->ok[(size_t)ny * W->w + (size_t)x])
                continue;
            W->dist[nc] = W->dist[c] + 1;
            W->parent[nc] = c;
            W->queue[tail++] = nc;
        }
    }
    return tail;
}

/* A scan at path cell c heading theta. */
static brk_status scan_at(walk *W, uint32_t c, double theta)
{
    double px = (double)(c % W->w), py = (double)(c / W->w);
    brk_status st;
    int j;
    if (W->scans->n_poses >= MAX_POSES)
        return BRK_OK;
    st = brki_scans_pose(W->ctx, W->scans, &W->cap_poses, px, py, theta);
    if (st != BRK_OK)
        return st;
    for (j = 0; j < W->beams; j++) {
        double a = brki_beam_angle(theta, (size_t)j, (size_t)W->beams);
        double ex, ey;
        int hit = cast(W->env, px, py, a, W->range, W->seen, &ex, &ey);
        st = brki_scans_beam(W->ctx, W->scans, ex, ey, hit);
        if (st != BRK_OK)
            return st;
    }
    return BRK_OK;
}

/* Drives along path[0 .. len-1] (path[0] is where the robot stands),
 * scanning every `step` cells. */
static brk_status drive(walk *W, size_t len, int first)
{
    size_t i, look = (size_t)ceil(W->step);
    if (look < 3)
        look = 3;
    for (i = 0; i < len; i++) {
        uint32_t c = W->path[i];
        int scan = 0;
        W->seen[c] = 1;
        if (i == 0) {
            scan = first;
        } else {
            uint32_t p = W->path[i - 1];
            int diag = (p % W->w != c % W->w) && (p / W->w != c / W->w);
            W->carry += diag ? 1.4142135623730951 : 1.0;
            if (W->carry + 1e-9 >= W->step) {
                W->carry -= W->step;
                if (W->carry > W->step)
                    W->carry = 0;
                scan = 1;
            }
        }
        if (scan) {
            size_t j = i + look < len ? i + look : len - 1;
            uint32_t a = W->path[j];
            double theta = W->last_theta;
            if (a != c) {
                double dx = (double)(a % W->w) - (double)(c % W->w);
                double dy = (double)(a / W->w) - (double)(c / W->w);
                theta = atan2(dy, dx);
            }
            W->last_theta = theta;
            if (scan_at(W, c, theta) != BRK_OK)
                return BRK_E_NO_MEMORY;
        }
    }
    return BRK_OK;
}

static void walk_free(const brk_allocator *al, walk *W)
{
    brki_free(al, W->clr);
    brki_free(al, W->ok);
    brki_free(al, W->seen);
    brki_free(al, W->dist);
    brki_free(al, W->parent);
    brki_free(al, W->queue);
    brki_free(al, W->path);
}

/* The walk's settings from the parameters and its cell tables. */
static brk_status walk_init(walk *W, brk_ctx *ctx, const brk_grid *env,
                            brki_scans *scans)
{
    const brk_allocator *al = &ctx->alloc;
    memset(W, 0, sizeof *W);
    W->ctx = ctx;
    W->env = env;
    W->w = env->width;
    W->h = env->height;
    W->n = W->w * W->h;
    W->range = brki_param(ctx, BRKI_P_PERTURB_RANGE);
    W->step = brki_param(ctx, BRKI_P_PERTURB_STEP);
    W->beams = (int)brki_param(ctx, BRKI_P_PERTURB_BEAMS);
    W->scans = scans;
    if (W->n > UINT32_MAX - 1)
        return brki_error(ctx, BRK_E_TOO_LARGE,
                          "perturb: environment of %zu cells is too large",
                          W->n);
    W->clr = brki_malloc(al, W->n);
    W->ok = brki_calloc(al, W->n, 1);
    W->seen = brki_calloc(al, W->n, 1);
    W->dist = brki_alloc_n(al, W->n, sizeof *W->dist);
    W->parent = brki_alloc_n(al, W->n, sizeof *W->parent);
    W->queue = brki_alloc_n(al, W->n, sizeof *W->queue);
    W->path = brki_alloc_n(al, W->n, sizeof *W->path);
    if (!W->clr || !W->ok || !W->seen || !W->dist || !W->parent ||
        !W->queue || !W->path)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "perturb: no memory for a %zu x %zu environment",
                          W->w, W->h);
    return BRK_OK;
}

/* The region to drive through: the largest 8-connected region of cells
 * with clearance >= c, for the largest c <= 3 that leaves a region of at
 * least 16 cells. Its cells become the traversable ones, and W->queue
 * holds them; returns their number, 0 when there is no such region. */
static size_t choose_region(walk *W)
{
    size_t i, reach, comp, best = 0;
    uint32_t cur = 0;
    int c;

    clearance(W->env, W->clr);
    for (c = 3; c >= 1; c--) {
        for (i = 0; i < W->n; i++)
            W->ok[i] = W->clr[i] >= c;
        memset(W->seen, 0, W->n);
        best = 0;
        for (i = 0; i < W->n; i++) {
            if (!W->ok[i] || W->seen[i])
                continue;
            reach = bfs(W, (uint32_t)i);
            for (comp = 0; comp < reach; comp++)
                W->seen[W->queue[comp]] = 1;
            if (reach > best) {
                best = reach;
                cur = (uint32_t)i;
            }
        }
        if (best >= 16)
            break;
    }
    if (best < 16)
        return 0;
    /* Keep only the chosen region. */
    reach = bfs(W, cur);
    for (i = 0; i < W->n; i++)
        W->ok[i] = W->dist[i] >= 0;
    return reach;
}

/* The next leg from cur, into W->path[0 .. *len-1]: to the nearest of a
 * few random cells no scan has seen yet. 0 when the walk has seen enough
 * of the n_ok cells of the region. */
static int plan_leg(walk *W, brki_rng *rng, uint32_t cur, size_t n_ok,
                    uint32_t *target, size_t *len)
{
    size_t unseen = 0, k, reach = bfs(W, cur), j;
    int32_t tdist = -1;
    uint32_t q;

    *target = cur;
    for (k = 0; k < reach; k++)
        if (!W->seen[W->queue[k]])
            W->queue[unseen++] = W->queue[k]; /* compacts in place */
    if (unseen == 0 || (double)unseen < (1.0 - COVERAGE_DONE) * (double)n_ok)
        return 0;
    for (k = 0; k < TARGET_SAMPLES; k++) {
        uint32_t t = W->queue[brki_rng_below(rng, (uint32_t)unseen)];
        if (tdist < 0 || W->dist[t] < tdist) {
            tdist = W->dist[t];
            *target = t;
        }
    }
    *len = (size_t)tdist + 1;
    for (q = *target, j = *len; j-- > 0;) {
        W->path[j] = q;
        q = W->parent[q];
    }
    return 1;
}

/* Stages (1) and (2): the walk through the region from a random start,
 * leg by leg, scanning as it goes. */
static brk_status simulate(brk_ctx *ctx, brki_rng *rng, const brk_grid *env,
                           brki_scans *scans)
{
    walk W;
    size_t waypoints = 0, n_ok;
    uint32_t cur;
    brk_status st = walk_init(&W, ctx, env, scans);

    if (st != BRK_OK)
        goto done;
    n_ok = choose_region(&W);
    if (n_ok == 0) {
        st = brki_error(ctx, BRK_E_EMPTY,
                        "perturb: the environment has no free space to "
                        "drive through (no 16 connected free cells)");
        goto done;
    }
    memset(W.seen, 0, W.n);
    /* Start at a random cell of the region. */
    cur = W.queue[brki_rng_below(rng, (uint32_t)n_ok)];
    W.path[0] = cur;
    W.last_theta = 2.0 * BRKI_PI * brki_rng_uniform(rng) - BRKI_PI;
    st = drive(&W, 1, 1);
    if (st != BRK_OK)
        goto done;

    while (waypoints < MAX_WAYPOINTS && scans->n_poses < MAX_POSES) {
        uint32_t target;
        size_t len;
        if (!plan_leg(&W, rng, cur, n_ok, &target, &len))
            break;
        st = drive(&W, len, 0);
        if (st != BRK_OK)
            goto done;
        cur = target;
        waypoints++;
    }
    if (scans->n_poses >= MAX_POSES)
        brki_log(ctx, BRK_LOG_WARNING,
                 "perturb: the walk stopped at %d poses", MAX_POSES);
    brki_log(ctx, BRK_LOG_INFO, "perturb: %zu waypoints, %zu poses",
             waypoints, scans->n_poses);
done:
    walk_free(&ctx->alloc, &W);
    return st;
}

/* ---- bumps, rendering and the ground truth ----------------------------- */

static int cmp_size(const void *a, const void *b)
{
    const size_t *x = a, *y = b;
    return *x < *y ? -1 : *x > *y;
}

typedef struct group {
    brk_pose2 abs;     /* map -> reference                              */
    size_t cells;
    size_t first_segment, segments;
    long index;        /* partition index after sorting, -1 = small     */
} group;

/* Sort keys of the groups: larger first, then the earlier segment. */
typedef struct gkey {
    size_t cells, first, idx;
} gkey;
static int cmp_gkey(const void *a, const void *b)
{
    const gkey *x = a, *y = b;
    if (x->cells != y->cells)
        return x->cells > y->cells ? -1 : 1;
    return x->first < y->first ? -1 : x->first > y->first;
}

static void acc_free(const brk_allocator *a, acc *A)
{
    brki_free(a, A->hits);
    brki_free(a, A->frees);
    brki_free(a, A->cur_seg);
    brki_free(a, A->best_seg);
    brki_free(a, A->cur_cnt);
    brki_free(a, A->best_cnt);
}

static int acc_init(const brk_allocator *a, acc *A, size_t w, size_t h,
                    int labels)
{
    memset(A, 0, sizeof *A);
    A->w = w;
    A->h = h;
    A->hits = brki_calloc(a, w * h, sizeof *A->hits);
    A->frees = brki_calloc(a, w * h, sizeof *A->frees);
    if (!A->hits || !A->frees)
        return -1;
    if (labels) {
        A->cur_seg = brki_calloc(a, w * h, sizeof *A->cur_seg);
        A->best_seg = brki_calloc(a, w * h, sizeof *A->best_seg);
        A->cur_cnt = brki_calloc(a, w * h, sizeof *A->cur_cnt);
        A->best_cnt = brki_calloc(a, w * h, sizeof *A->best_cnt);
        if (!A->cur_seg || !A->best_seg || !A->cur_cnt || !A->best_cnt)
            return -1;
    }
    return 0;
}

/* Occupied where some beam ended and passes are at most OCC_RATIO per
 * hit; free where beams passed; unknown where none came. */
static void classify(const acc *A, uint8_t *cells)
{
    size_t i, n = A->w * A->h;
    for (i = 0; i < n; i++) {
        if (A->hits[i] && (uint32_t)A->hits[i] * OCC_RATIO >= A->frees[i])
            cells[i] = BRK_CELL_OCCUPIED;
        else if (A->frees[i])
            cells[i] = BRK_CELL_FREE;
        else
            cells[i] = BRK_CELL_UNKNOWN;
    }
}

static brk_status new_grid(brk_ctx *ctx, size_t w, size_t h, brk_grid **g)
{
    brk_status st = brk_grid_new(ctx, w, h, g);
    if (st != BRK_OK)
        return st;
    if (!(*g)->owned) {
        brk_grid_free(*g);
        *g = NULL;
        return brki_error(ctx, BRK_E_INTERNAL, "perturb: grid not owned");
    }
    return BRK_OK;
}

/* The state of one build, shared by its steps. */
typedef struct build {
    brk_ctx *ctx;
    const brk_allocator *al;
    const brki_scans *S;
    size_t ref_w, ref_h;       /* the reference's size                    */
    size_t nb;                 /* bumps                                   */
    brki_bump *bumps;          /* nb, in pose order                       */
    brk_pose2 *seg_tf;         /* per segment (nb + 1): world -> map      */
                               /* canvas                                  */
    long x0, y0, x1, y1;       /* the canvas, in reference cells          */
    size_t mw, mh;             /* the map's size                          */
    acc R, M;                  /* reference and map being rendered        */
    brk_scenario *sc;
} build;

/* 1. Where the bumps strike: at each pose after the first with
 * probability pb, or else at exactly `bumps` poses. Sets B->nb and *bpose
 * (the caller frees it, also on failure). */
static brk_status bump_poses(build *B, brki_rng *rng, size_t **bpose)
{
    brk_ctx *ctx = B->ctx;
    size_t n = B->S->n_poses, i, nb = 0, cap_b = 0;
    double pb = brki_param(ctx, BRKI_P_PERTURB_PB);
    double K = brki_param(ctx, BRKI_P_PERTURB_BUMPS);

    if (pb > 0) {
        for (i = 1; i < n; i++)
            if (brki_rng_uniform(rng) < pb) {
                if (nb == cap_b &&
                    grow(B->al, (void **)bpose,
                         cap_b = cap_b ? 2 * cap_b : 16, sizeof **bpose))
                    return brki_error(ctx, BRK_E_NO_MEMORY,
                                      "perturb: bumps");
                (*bpose)[nb++] = i;
            }
    } else if (K > 0) {
        size_t kk = (size_t)K, g, slack;
        if (n < kk + 1)
            return brki_error(ctx, BRK_E_OUT_OF_RANGE,
                              "perturb: %zu bumps need at least %zu poses, "
                              "the path has %zu (lower step or bumps)",
                              kk, kk + 1, n);
        /* No segment shorter than a quarter of the average: K sorted draws
         * from the slack, spread by the minimum gap g. */
        g = n / (4 * (kk + 1));
        if (g < 1)
            g = 1;
        slack = n - (kk + 1) * g;
        *bpose = brki_alloc_n(B->al, kk, sizeof **bpose);
        if (!*bpose)
            return brki_error(ctx, BRK_E_NO_MEMORY, "perturb: bumps");
        for (i = 0; i < kk; i++)
            (*bpose)[i] =
                slack + 1 > UINT32_MAX
                    ? (size_t)(brki_rng_uniform(rng) * (double)(slack + 1))
                    : brki_rng_below(rng, (uint32_t)(slack + 1));
        qsort(*bpose, kk, sizeof **bpose, cmp_size);
        for (i = 0; i < kk; i++)
            (*bpose)[i] += (i + 1) * g;
        nb = kk;
    }
    B->nb = nb;
    return BRK_OK;
}

/* The bumps at the poses bpose[0 .. nb-1]: a turn from U[-theta_max/2,
 * theta_max/2], a shift from U[0, shift_max] in a direction from
 * U[-pi, pi]. Allocates the transforms of the segments too. */
static brk_status draw_bumps(build *B, brki_rng *rng, const size_t *bpose)
{
    double theta_max =
        brki_param(B->ctx, BRKI_P_PERTURB_THETA_MAX) * BRKI_DEG;
    double shift_max = brki_param(B->ctx, BRKI_P_PERTURB_SHIFT_MAX);
    size_t i, nb = B->nb;

    B->bumps = brki_calloc(B->al, nb ? nb : 1, sizeof *B->bumps);
    B->seg_tf = brki_alloc_n(B->al, nb + 1, sizeof *B->seg_tf);
    if (!B->bumps || !B->seg_tf)
        return brki_error(B->ctx, BRK_E_NO_MEMORY, "perturb: bumps");
    for (i = 0; i < nb; i++) {
        brki_bump *b = &B->bumps[i];
        b->pose = bpose[i];
        b->theta = (brki_rng_uniform(rng) - 0.5) * theta_max;
        b->shift = brki_rng_uniform(rng) * shift_max;
        b->direction = brki_rng_uniform(rng) * 2.0 * BRKI_PI - BRKI_PI;
    }
    return BRK_OK;
}

/* 2. The error of every segment (accumulated: each bump turns about the
 * bumped pose where the earlier errors put it, then shifts), then the
 * frame change of the whole map. */
static void segment_errors(build *B)
{
    const brki_scans *S = B->S;
    double ft = brki_param(B->ctx, BRKI_P_PERTURB_FRAME_THETA) * BRKI_DEG;
    double cx = 0.5 * (double)(B->ref_w - 1);
    double cy = 0.5 * (double)(B->ref_h - 1);
    brk_pose2 rc = brki_chain_about(ft, cx, cy);
    brk_pose2 sh = brki_pose(0, brki_param(B->ctx, BRKI_P_PERTURB_FRAME_TX),
                             brki_param(B->ctx, BRKI_P_PERTURB_FRAME_TY));
    brk_pose2 E = brki_pose(0, 0, 0);
    brk_pose2 F = ft == 0 ? sh : brki_chain_compose(&sh, &rc);
    size_t k;

    for (k = 0; k <= B->nb; k++) {
        if (k > 0) {
            const brki_bump *b = &B->bumps[k - 1];
            double qx, qy;
            brk_pose2 rot, shift, t;
            brki_chain_apply(&E, S->px[b->pose], S->py[b->pose], &qx, &qy);
            rot = brki_chain_about(b->theta, qx, qy);
            shift = brki_pose(0, b->shift * cos(b->direction),
                              b->shift * sin(b->direction));
            t = brki_chain_compose(&rot, &E);
            E = brki_chain_compose(&shift, &t);
        }
        B->seg_tf[k] = brki_chain_compose(&F, &E);
    }
}

/* The segment of pose k, from seg, the segment of the pose before (0 for
 * the first): segment s holds the poses from bump s-1 up to bump s. */
static size_t segment_at(const build *B, size_t seg, size_t k)
{
    while (seg < B->nb && B->bumps[seg].pose <= k)
        seg++;
    return seg;
}

/* 3. The canvas of the map: the reference's, grown so that no end point
 * falls off; the segments' transforms then lead onto it. */
static brk_status place_canvas(build *B)
{
    const brki_scans *S = B->S;
    brki_box bb;
    size_t k, seg;
    brk_status st;

    bb.minx = 0;
    bb.miny = 0;
    bb.maxx = (double)B->ref_w - 1;
    bb.maxy = (double)B->ref_h - 1;
    for (k = 0, seg = 0; k < S->n_poses; k++) {
        size_t b;
        double x, y;
        seg = segment_at(B, seg, k);
        brki_chain_apply(&B->seg_tf[seg], S->px[k], S->py[k], &x, &y);
        brki_box_add(&bb, x, y);
        for (b = S->first[k]; b < S->first[k + 1]; b++) {
            brki_chain_apply(&B->seg_tf[seg], S->ex[b], S->ey[b], &x, &y);
            brki_box_add(&bb, x, y);
        }
    }
    if (!(bb.minx > -1e8 && bb.miny > -1e8 && bb.maxx < 1e8 &&
          bb.maxy < 1e8))
        return brki_error(B->ctx, BRK_E_TOO_LARGE,
                          "perturb: the broken map would span more than 1e8 "
                          "cells (shift_max or frame_tx/ty too large)");
    B->x0 = cell_of(bb.minx);
    B->y0 = cell_of(bb.miny);
    B->x1 = cell_of(bb.maxx);
    B->y1 = cell_of(bb.maxy);
    B->mw = (size_t)(B->x1 - B->x0 + 1);
    B->mh = (size_t)(B->y1 - B->y0 + 1);
    st = brki_check_size(B->ctx, B->mw, B->mh, "perturb: broken map");
    if (st != BRK_OK)
        return st;
    if (B->x0 || B->y0) {
        brk_pose2 C = brki_pose(0, -(double)B->x0, -(double)B->y0);
        for (k = 0; k <= B->nb; k++)
            B->seg_tf[k] = brki_chain_compose(&C, &B->seg_tf[k]);
    }
    return BRK_OK;
}

/* 4. Render the reference from the true poses and the map from the
 * bumped ones; the map's hits count by segment (1-based) for the labels. */
static brk_status render(build *B)
{
    const brki_scans *S = B->S;
    size_t k, seg;

    if (acc_init(B->al, &B->R, B->ref_w, B->ref_h, 0) ||
        acc_init(B->al, &B->M, B->mw, B->mh, 1))
        return brki_error(B->ctx, BRK_E_NO_MEMORY,
                          "perturb: no memory for a %zu x %zu map", B->mw,
                          B->mh);
    for (k = 0, seg = 0; k < S->n_poses; k++) {
        size_t b;
        double sx, sy;
        seg = segment_at(B, seg, k);
        brki_chain_apply(&B->seg_tf[seg], S->px[k], S->py[k], &sx, &sy);
        for (b = S->first[k]; b < S->first[k + 1]; b++) {
            double ex, ey;
            trace(&B->R, S->px[k], S->py[k], S->ex[b], S->ey[b], S->hit[b],
                  0);
            brki_chain_apply(&B->seg_tf[seg], S->ex[b], S->ey[b], &ex, &ey);
            trace(&B->M, sx, sy, ex, ey, S->hit[b], (uint32_t)seg + 1);
        }
    }
    return BRK_OK;
}

/* The scenario with its two grids drawn from the rendered cells, and room
 * for the labels. */
static brk_status draw_grids(build *B)
{
    brk_scenario *sc;
    brk_status st;

    sc = B->sc = brki_calloc(B->al, 1, sizeof *sc);
    if (!sc)
        return brki_error(B->ctx, BRK_E_NO_MEMORY, "perturb: scenario");
    sc->alloc = B->ctx->alloc;
    st = new_grid(B->ctx, B->ref_w, B->ref_h, &sc->reference);
    if (st == BRK_OK)
        st = new_grid(B->ctx, B->mw, B->mh, &sc->map);
    if (st != BRK_OK)
        return st;
    sc->labels = brki_calloc(B->al, B->mw * B->mh, sizeof *sc->labels);
    if (!sc->labels)
        return brki_error(B->ctx, BRK_E_NO_MEMORY, "perturb: labels");
    classify(&B->R, sc->reference->owned);
    classify(&B->M, sc->map->owned);
    sc->width = B->mw;
    sc->height = B->mh;
    sc->offset_x = B->x0;
    sc->offset_y = B->y0;
    return BRK_OK;
}

/* 5. Salt: a share of the map's free cells turned occupied (partial
 * Fisher-Yates over the free cells, drawn after everything else); those
 * cells come from no segment. */
static brk_status add_salt(build *B, brki_rng *rng)
{
    uint8_t *cells = B->sc->map->owned;
    size_t n = B->mw * B->mh, nfree = 0, salt_n, i, j;
    double salt = brki_param(B->ctx, BRKI_P_PERTURB_SALT);
    uint32_t *idx;

    if (!(salt > 0))
        return BRK_OK;
    for (i = 0; i < n; i++)
        nfree += cells[i] == BRK_CELL_FREE;
    salt_n = (size_t)floor(salt * (double)nfree + 0.5);
    if (salt_n == 0)
        return BRK_OK;
    idx = brki_alloc_n(B->al, nfree, sizeof *idx);
    if (!idx)
        return brki_error(B->ctx, BRK_E_NO_MEMORY, "perturb: salt");
    for (i = 0, j = 0; i < n; i++)
        if (cells[i] == BRK_CELL_FREE)
            idx[j++] = (uint32_t)i;
    for (j = 0; j < salt_n; j++) {
        size_t r = j + brki_rng_below(rng, (uint32_t)(nfree - j));
        uint32_t t = idx[r];
        idx[r] = idx[j];
        idx[j] = t;
        cells[t] = BRK_CELL_OCCUPIED;
        B->M.best_seg[t] = 0; /* made by no segment */
    }
    brki_free(B->al, idx);
    return BRK_OK;
}

/* The working tables of the ground truth: per segment (1 .. n_seg) its
 * occupied cells, their centroid sums and its group; the groups of
 * segments with (nearly) the same error and their sort keys. */
typedef struct truth {
    size_t n_seg;
    size_t *seg_cells, *seg_group;
    double *seg_cx, *seg_cy;
    group *groups;
    gkey *keys;
    size_t n_groups, n_parts;
} truth;

static void truth_free(const brk_allocator *al, truth *T)
{
    brki_free(al, T->groups);
    brki_free(al, T->keys);
    brki_free(al, T->seg_cells);
    brki_free(al, T->seg_group);
    brki_free(al, T->seg_cx);
    brki_free(al, T->seg_cy);
}

static brk_status truth_init(build *B, truth *T)
{
    const brk_allocator *al = B->al;
    size_t m;
    memset(T, 0, sizeof *T);
    T->n_seg = B->nb + 1;
    m = T->n_seg + 1;
    T->seg_cells = brki_calloc(al, m, sizeof *T->seg_cells);
    T->seg_group = brki_calloc(al, m, sizeof *T->seg_group);
    T->seg_cx = brki_calloc(al, m, sizeof *T->seg_cx);
    T->seg_cy = brki_calloc(al, m, sizeof *T->seg_cy);
    T->groups = brki_calloc(al, m, sizeof *T->groups);
    T->keys = brki_calloc(al, m, sizeof *T->keys);
    if (!T->seg_cells || !T->seg_group || !T->seg_cx || !T->seg_cy ||
        !T->groups || !T->keys)
        return brki_error(B->ctx, BRK_E_NO_MEMORY, "perturb: partitions");
    return BRK_OK;
}

/* The occupied cells of the map: the salt's, and every segment's with
 * their centroid sums. */
static brk_status count_cells(build *B, truth *T)
{
    brk_scenario *sc = B->sc;
    size_t i;
    for (i = 0; i < B->mw * B->mh; i++) {
        size_t seg;
        if (sc->map->owned[i] != BRK_CELL_OCCUPIED)
            continue;
        sc->occupied++;
        seg = B->M.best_seg[i];
        if (seg == 0) {
            sc->salt_cells++;
            continue;
        }
        T->seg_cells[seg]++;
        T->seg_cx[seg] += (double)(i % B->mw);
        T->seg_cy[seg] += (double)(i / B->mw);
    }
    if (sc->occupied == sc->salt_cells)
        return brki_error(B->ctx, BRK_E_EMPTY,
                          "perturb: the scans hit no occupied cell of the "
                          "environment");
    return BRK_OK;
}

/* Segments whose errors turn by at most half a degree from each other and
 * move their centroid by less than a cell are one group. */
static void group_segments(build *B, truth *T)
{
    size_t seg;
    for (seg = 1; seg <= T->n_seg; seg++) {
        brk_pose2 a;
        double cx, cy;
        size_t g;
        if (!T->seg_cells[seg])
            continue;
        B->sc->segments++;
        a = brki_chain_inverse(&B->seg_tf[seg - 1]);
        cx = T->seg_cx[seg] / (double)T->seg_cells[seg];
        cy = T->seg_cy[seg] / (double)T->seg_cells[seg];
        for (g = 0; g < T->n_groups; g++) {
            double ax, ay, bx, by;
            if (brki_turn_between(a.theta, T->groups[g].abs.theta) >
                0.5 * BRKI_DEG)
                continue;
            brki_chain_apply(&a, cx, cy, &ax, &ay);
            brki_chain_apply(&T->groups[g].abs, cx, cy, &bx, &by);
            if (hypot(ax - bx, ay - by) < 1.0)
                break;
        }
        if (g == T->n_groups) {
            T->groups[g].abs = a;
            T->groups[g].first_segment = seg;
            T->n_groups++;
        }
        T->groups[g].cells += T->seg_cells[seg];
        T->groups[g].segments++;
        T->seg_group[seg] = g;
    }
}

/* The groups by size (ties: the earlier segment) are the partitions, all
 * but those below the minimum partition size, which count as small; the
 * largest group is a partition even when everything is small. */
static void rank_groups(build *B, truth *T)
{
    brk_scenario *sc = B->sc;
    double min_part;
    size_t i;
    min_part = brki_param(B->ctx, BRKI_P_MIN_PARTITION) * (double)sc->occupied;
    if (min_part < brki_param(B->ctx, BRKI_P_MIN_PARTITION_CELLS))
        min_part = brki_param(B->ctx, BRKI_P_MIN_PARTITION_CELLS);
    for (i = 0; i < T->n_groups; i++) {
        T->keys[i].cells = T->groups[i].cells;
        T->keys[i].first = T->groups[i].first_segment;
        T->keys[i].idx = i;
    }
    qsort(T->keys, T->n_groups, sizeof *T->keys, cmp_gkey);
    for (i = 0; i < T->n_groups; i++) {
        group *g = &T->groups[T->keys[i].idx];
        if ((double)g->cells >= min_part && T->n_parts < 65534) {
            g->index = (long)T->n_parts++;
        } else {
            g->index = -1;
            sc->small_segments += g->segments;
        }
    }
    if (T->n_parts == 0 && T->n_groups > 0) {
        T->groups[T->keys[0].idx].index = 0;
        sc->small_segments -= T->groups[T->keys[0].idx].segments;
        T->n_parts = 1;
    }
}

/* The partitions of the scenario: each one's error (map -> reference),
 * and its error relative to partition 0. */
static brk_status fill_parts(build *B, const truth *T)
{
    brk_scenario *sc = B->sc;
    brk_pose2 a0, inv0;
    size_t i, n_parts = T->n_parts;

    sc->parts = brki_calloc(B->al, n_parts ? n_parts : 1, sizeof *sc->parts);
    if (!sc->parts)
        return brki_error(B->ctx, BRK_E_NO_MEMORY, "perturb: partitions");
    sc->n_parts = n_parts;
    for (i = 0; i < T->n_groups; i++) {
        const group *g = &T->groups[i];
        brki_part *p;
        if (g->index < 0)
            continue;
        p = &sc->parts[g->index];
        p->cells = g->cells;
        p->fraction = (double)g->cells / (double)sc->occupied;
        p->theta = brki_wrap(g->abs.theta);
        p->tx = g->abs.tx;
        p->ty = g->abs.ty;
        p->first_segment = g->first_segment;
        p->segments = g->segments;
    }
    a0 = brki_pose(sc->parts[0].theta, sc->parts[0].tx, sc->parts[0].ty);
    inv0 = brki_chain_inverse(&a0);
    for (i = 0; i < n_parts; i++) {
        brki_part *p = &sc->parts[i];
        brk_pose2 ai = brki_pose(p->theta, p->tx, p->ty);
        brk_pose2 rel = brki_chain_compose(&inv0, &ai);
        p->rel_theta = i == 0 ? 0.0 : brki_wrap(rel.theta);
        p->rel_tx = i == 0 ? 0.0 : rel.tx;
        p->rel_ty = i == 0 ? 0.0 : rel.ty;
        p->norm = fabs(p->rel_theta) / BRKI_PI;
    }
    return BRK_OK;
}

/* Every occupied cell of the map gets its partition (1-based), or
 * unassigned when salt or in a small group. */
static void label_cells(build *B, const truth *T)
{
    brk_scenario *sc = B->sc;
    size_t i;
    for (i = 0; i < B->mw * B->mh; i++) {
        size_t seg;
        long gi;
        if (sc->map->owned[i] != BRK_CELL_OCCUPIED)
            continue;
        seg = B->M.best_seg[i];
        gi = seg ? T->groups[T->seg_group[seg]].index : -1;
        if (gi < 0) {
            sc->labels[i] = BRK_LABEL_UNASSIGNED;
            sc->unassigned++;
        } else {
            sc->labels[i] = (uint16_t)(gi + 1);
        }
    }
}

/* 6. The ground truth: segments with (nearly) the same error are one
 * partition; partitions below the minimum partition size are reported
 * as small and their cells unassigned. */
static brk_status ground_truth(build *B)
{
    truth T;
    brk_status st = truth_init(B, &T);
    if (st == BRK_OK)
        st = count_cells(B, &T);
    if (st == BRK_OK) {
        group_segments(B, &T);
        rank_groups(B, &T);
        st = fill_parts(B, &T);
    }
    if (st == BRK_OK)
        label_cells(B, &T);
    truth_free(B->al, &T);
    return st;
}

/* 7. Metadata: the bumps (their turns wrapped), the run's seed and
 * parameters, and the grids' resolution and origins (the map's moved by
 * the canvas offset). */
static void set_metadata(build *B, double resolution, double origin_x,
                         double origin_y, double origin_yaw, int from_carmen)
{
    brk_scenario *sc = B->sc;
    size_t i;
    sc->n_bumps = B->nb;
    sc->bumps = B->bumps;
    B->bumps = NULL;
    for (i = 0; i < sc->n_bumps; i++)
        sc->bumps[i].theta = brki_wrap(sc->bumps[i].theta);
    sc->n_poses = B->S->n_poses;
    sc->seed = B->ctx->seed;
    sc->from_carmen = from_carmen;
    sc->resolution = resolution;
    memcpy(sc->params, B->ctx->params, sizeof sc->params);
    if (resolution > 0) {
        double dx = (double)B->x0 * resolution;
        double dy = -(double)(B->y1 - ((long)B->ref_h - 1)) * resolution;
        brk_grid_set_resolution(sc->reference, resolution);
        brk_grid_set_resolution(sc->map, resolution);
        brk_grid_set_origin(sc->reference, origin_x, origin_y, origin_yaw);
        brk_grid_set_origin(sc->map,
                            origin_x + cos(origin_yaw) * dx -
                                sin(origin_yaw) * dy,
                            origin_y + sin(origin_yaw) * dx +
                                cos(origin_yaw) * dy,
                            origin_yaw);
    }
}

brk_status brki_perturb_build(brk_ctx *ctx, brki_rng *rng,
                              const brki_scans *S, size_t ref_w,
                              size_t ref_h, double resolution,
                              double origin_x, double origin_y,
                              double origin_yaw, int from_carmen,
                              brk_scenario **out)
{
    build B;
    size_t *bpose = NULL;
    brk_status st;

    *out = NULL;
    if (S->n_poses == 0)
        return brki_error(ctx, BRK_E_EMPTY, "perturb: no poses to map from");
    memset(&B, 0, sizeof B);
    B.ctx = ctx;
    B.al = &ctx->alloc;
    B.S = S;
    B.ref_w = ref_w;
    B.ref_h = ref_h;

    st = bump_poses(&B, rng, &bpose);
    if (st == BRK_OK)
        st = draw_bumps(&B, rng, bpose);
    if (st == BRK_OK) {
        segment_errors(&B);
        st = place_canvas(&B);
    }
    if (st == BRK_OK)
        st = render(&B);
    if (st == BRK_OK)
        st = draw_grids(&B);
    if (st == BRK_OK)
        st = add_salt(&B, rng);
    if (st == BRK_OK)
        st = ground_truth(&B);
    if (st == BRK_OK) {
        set_metadata(&B, resolution, origin_x, origin_y, origin_yaw,
                     from_carmen);
        *out = B.sc;
        B.sc = NULL;
    }
    acc_free(B.al, &B.R);
    acc_free(B.al, &B.M);
    brki_free(B.al, bpose);
    brki_free(B.al, B.bumps);
    brki_free(B.al, B.seg_tf);
    brk_scenario_free(B.sc);
    return st;
}

brk_status brk_perturb(brk_ctx *ctx, const brk_grid *environment,
                       brk_scenario **out)
{
    brki_rng rng;
    brki_scans scans;
    double ox, oy, oyaw;
    brk_status st;
    if (out)
        *out = NULL;
    st = brki_check_args(ctx, "brk_perturb", out != NULL, environment,
                         "environment");
    if (st != BRK_OK)
        return st;
    if (environment->width < 2 || environment->height < 2)
        return brki_error(ctx, BRK_E_EMPTY,
                          "perturb: the environment (%zu x %zu) is too small",
                          environment->width, environment->height);
    st = brki_check_size(ctx, environment->width, environment->height,
                         "perturb: environment");
    if (st != BRK_OK)
        return st;
    brki_rng_seed(&rng, ctx->seed, BRKI_RNG_STREAM);
    memset(&scans, 0, sizeof scans);
    st = simulate(ctx, &rng, environment, &scans);
    if (st == BRK_OK) {
        brk_grid_origin(environment, &ox, &oy, &oyaw);
        st = brki_perturb_build(ctx, &rng, &scans, environment->width,
                                environment->height,
                                brk_grid_resolution(environment), ox, oy,
                                oyaw, 0, out);
    }
    brki_scans_free(&ctx->alloc, &scans);
    return st;
}
