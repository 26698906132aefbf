/*
 * analyze.c - brk_analyze(): Birk's Algorithm 1, register -> mask -> count.
 *
 *   T = L^M
 *   repeat
 *     poses that earlier registrations proposed and no round took yet are
 *     grown on T first; when one still makes a region worth taking, the
 *     round registers nothing
 *     register T against R      (brk_register_arw_masked: map_mask = T,
 *                                ref_weight: explained reference cells
 *                                weighted by explained_weight, never
 *                                deleted, DESIGN decision 9); when that
 *                                gives no region worth taking, windows of T
 *                                around its densest unexplained parts
 *                                (only their cells of one turn of R's wall
 *                                directions, when R's walls run in few,
 *                                and then only that turn is tried; and
 *                                only their cells that no partition found
 *                                so far explains, when enough are left)
 *     mask: grow the cells of T that agree with R under the transform into
 *           the largest consistent region (mask.c); of the registrations'
 *           ranked hypotheses the one with the largest region is taken
 *     the region leaves T and becomes partition k (or joins the partition
 *     found earlier under the same transform: one rigid piece may take
 *     more than one round when it is cut by gaps)
 *   until the largest region is smaller than TENTATIVE of the minimum
 *   partition size or max_partitions are found. A rejected
 *   registration is still masked; its region has to win on size (see
 *   brk_analyze(3)).
 *
 * Afterwards partitions found twice (the second time under a transform that
 * fits by symmetry) are merged, cells that lie on R under two partitions'
 * transforms are labelled by connectivity (brki_mask_resolve), partitions
 * that fall under the minimum size are dissolved, and whatever is left is
 * "unassigned".
 */
#include "analyze_internal.h"
#include "similarity.h"
#include "registration.h"

#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846
#ifndef MERGE_SHARE
#define MERGE_SHARE 0.6 /* share of a partition that another's transform  */
#endif                  /* must explain for the two to be one piece       */
#ifndef TENTATIVE
#define TENTATIVE 0.75 /* share of the minimum size that a round's region */
#endif                 /* needs (brk_analyze)                            */

/* Largest displacement, over the corners of the region's bounding box,
 * between placing it with pose a and with pose b (cells). */
static double pose_gap(const brk_pose2 *a, const brk_pose2 *b, double x0,
                       double y0, double x1, double y1)
{
    double xs[2], ys[2], worst = 0.0;
    double ca = cos(a->theta), sa = sin(a->theta);
    double cb = cos(b->theta), sb = sin(b->theta);
    int i, j;
    xs[0] = x0;
    xs[1] = x1;
    ys[0] = y0;
    ys[1] = y1;
    for (i = 0; i < 2; i++)
        for (j = 0; j < 2; j++) {
            double x = xs[i], y = ys[j];
            double dx = (ca * x - sa * y + a->tx) - (cb * x - sb * y + b->tx);
            double dy = (sa * x + ca * y + a->ty) - (sb * x + cb * y + b->ty);
            double d = sqrt(dx * dx + dy * dy);
            if (d > worst)
                worst = d;
        }
    return worst;
}

/* The partition found earlier whose transform places this region where
 * `pose` does (within two distance tolerances), or -1. */
static long same_partition(const brk_report *r, const brk_pose2 *pose,
                           const uint32_t *region, size_t n, size_t width,
                           double tol)
{
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300, best = tol;
    size_t k;
    long found = -1;
    for (k = 0; k < n; k++) {
        double x = (double)(region[k] % width), y = (double)(region[k] / width);
        if (x < x0)
            x0 = x;
        if (x > x1)
            x1 = x;
        if (y < y0)
            y0 = y;
        if (y > y1)
            y1 = y;
    }
    for (k = 0; k < r->n_parts; k++) {
        double d = pose_gap(pose, &r->parts[k].pose, x0, y0, x1, y1);
        if (d <= best) {
            best = d;
            found = (long)k;
        }
    }
    return found;
}

/* Counts the cells of every partition, dissolves those under min_cells
 * into "unassigned", renumbers the rest in the order found. */
static brk_status finish_labels(brk_ctx *ctx, brk_report *r,
                                size_t n_occ, size_t min_cells)
{
    size_t *count, k, kept = 0, n_found;
    uint16_t *map_to;
    count = brki_calloc(&ctx->alloc, r->n_parts + 1, sizeof *count);
    map_to = brki_calloc(&ctx->alloc, r->n_parts + 1, sizeof *map_to);
    if (!count || !map_to) {
        brki_free(&ctx->alloc, count);
        brki_free(&ctx->alloc, map_to);
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    }
    for (k = 0; k < n_occ; k++) {
        uint16_t l = r->labels[k];
        if (l >= 1 && l <= r->n_parts)
            count[l - 1]++;
    }
    n_found = r->n_parts;
    for (k = 0; k < n_found; k++) {
        if (count[k] >= min_cells) {
            map_to[k] = (uint16_t)(kept + 1);
            r->parts[kept] = r->parts[k];
            r->parts[kept].cells = count[k];
            kept++;
        } else {
            map_to[k] = (uint16_t)BRK_LABEL_UNASSIGNED;
        }
    }
    r->n_parts = kept;
    r->unassigned = 0;
    for (k = 0; k < n_occ; k++) {
        uint16_t *l = &r->labels[k];
        if (*l != BRK_LABEL_UNASSIGNED && *l >= 1)
            *l = map_to[*l - 1];
        if (*l == BRK_LABEL_UNASSIGNED)
            r->unassigned++;
    }
    brki_free(&ctx->alloc, count);
    brki_free(&ctx->alloc, map_to);
    return BRK_OK;
}

/* ---- one registration and its masking ----------------------------------- */

/* A pose that a registration proposed (one of its ranked hypotheses) and
 * that grew a region of the minimum size, kept for the rounds after: one
 * registration of T often lays several partitions onto R at once, in its
 * different hypotheses, and only one of them is taken per round. */
typedef struct pending {
    brk_pose2 pose;
    double score, confidence;
    int rejected;
    size_t len; /* region when last grown */
} pending;

#ifndef KEPT_REJ
#define KEPT_REJ 2 /* a kept pose of a rejected registration is taken */
#endif             /* when its region is twice what is worth taking   */
#ifndef MAX_PENDING
#define MAX_PENDING 16
#endif

/* The best region of a round over its registrations (region and
 * best_region are swapped as better ones come). */
typedef struct attempt {
    uint32_t *region, *best_region;
    size_t best_len;
    brk_pose2 best_pose;
    double best_score, confidence;
    int best_rejected; /* the best region came from a rejected registration */
    size_t agreeing;   /* registrations whose region of `enough` cells or
                          more lies at the best pose (same_pose) */
    size_t enough;     /* a region worth taking, this round */
    size_t windows;
    /* The reference side of the registrations, for ref_weight and for
     * the windows' win_weight alike: rebuilt in place when the weights
     * change (a second cache for win_weight cost more in first touches of
     * its memory than the rebuilds it saves) */
    brki_sim_cache *cache;
    double *reg_time; /* seconds spent registering, whole run */
    size_t *reg_calls;
    uint32_t *cells;     /* room for n_occ: the cells to register     */
    size_t min_cells;
    pending seen[2 * MAX_PENDING]; /* this round's proposals */
    size_t nseen;
    size_t registrations; /* of T as a whole, this round (0 or 1) */
    const brk_report *rep; /* the partitions found so far */
    brk_pose2 *poses;      /* room for their poses (max_partitions) */
} attempt;

/* Notes a proposal of this round (the largest ones are kept). */
static void note_seen(attempt *at, const brk_pose2 *pose, double score,
                      double confidence, int rejected, size_t len)
{
    size_t k, worst = 0;
    pending p;
    if (len < at->min_cells)
        return;
    p.pose = *pose;
    p.score = score;
    p.confidence = confidence;
    p.rejected = rejected;
    p.len = len;
    if (at->nseen < sizeof at->seen / sizeof at->seen[0]) {
        at->seen[at->nseen++] = p;
        return;
    }
    for (k = 1; k < at->nseen; k++)
        if (at->seen[k].len < at->seen[worst].len)
            worst = k;
    if (at->seen[worst].len < len)
        at->seen[worst] = p;
}

/* Whether two poses are the same within a degree and two cells. */
static int same_pose(const brk_pose2 *a, const brk_pose2 *b)
{
    double d = fabs(a->theta - b->theta);
    if (d > PI)
        d = 2.0 * PI - d;
    return d <= PI / 180.0 && fabs(a->tx - b->tx) <= 2.0 &&
           fabs(a->ty - b->ty) <= 2.0;
}

#define ESTIMATE_STRIDE 8 /* every 8th cell for brki_mask_estimate() */

/* Whether a region of len cells from a registration that was (not)
 * rejected beats the best so far: the larger region, but an accepted
 * registration wins over a rejected one unless it is much smaller. */
static int better(size_t len, int rejected, const attempt *at)
{
    double l = (double)len, b = (double)at->best_len;
    if (at->best_len == 0)
        return len > 0;
    if (at->best_rejected && !rejected)
        return l >= 0.8 * b;
    if (!at->best_rejected && rejected)
        return l > 1.25 * b;
    return len > at->best_len;
}


/* n listed cells of the map as the cells of a registration
 * (brki_map_part: T and its windows are a small share of a large map,
 * which the registration then need not scan; turns and piece as there). */
static brki_map_part listed_cells(const uint32_t *cells, size_t n,
                                  const uint8_t *turns, int piece)
{
    brki_map_part part;
    part.mask = NULL;
    part.cells = cells;
    part.ncells = n;
    part.turns = turns;
    part.piece = piece;
    part.angle_range = part.shift_range = 0.0;
    return part;
}

/* Registers n listed cells of the map against R (listed_cells). */
static brk_status register_cells(brk_ctx *ctx, const brk_grid *reference,
                                 const uint8_t *ref_weight,
                                 const brk_grid *map, const uint32_t *cells,
                                 size_t n, const uint8_t *turns, int piece,
                                 brki_sim_cache *cache,
                                 brk_registration **reg)
{
    brki_map_part part = listed_cells(cells, n, turns, piece);
    return brki_register_arw_cached(ctx, reference, ref_weight, map, &part,
                                    NULL, cache, reg);
}

#ifndef WHOLE_T_MAX
#define WHOLE_T_MAX 100000 /* occupied cells: on larger maps the rounds */
#endif                     /* start with windows                        */
#ifndef SECONDED
#define SECONDED 2 /* registrations at one pose settle a rejected best */
#endif
#ifndef SECONDED_CELLS
#define SECONDED_CELLS 10000 /* of regions this large                  */
#endif

/* Registers the ncells map cells of at->cells against R (over the turns
 * of brki_map_part, NULL: all; a window of T when piece is set) and grows,
 * over all of T, the region of each ranked hypothesis; keeps the
 * largest. */
static brk_status try_register(brk_ctx *ctx, brki_masker *mk,
                               const brk_grid *reference,
                               const uint8_t *ref_weight,
                               const brk_grid *map, size_t ncells,
                               const uint8_t *turns, int piece,
                               brki_sim_cache *cache, attempt *at)
{
    brk_registration *reg = NULL;
    double t0 = brki_now();
    brk_status st;
    size_t nh, h;
    int seconded;
    st = register_cells(ctx, reference, ref_weight, map, at->cells, ncells,
                        turns, piece, cache, &reg);
    *at->reg_time += brki_now() - t0;
    (*at->reg_calls)++;
    brki_log(ctx, BRK_LOG_DEBUG, "  registration of %zu cells: %.3f s%s",
             ncells, brki_now() - t0,
             st == BRK_E_REJECTED ? ", rejected" : "");
    if (st == BRK_E_EMPTY)
        return BRK_OK; /* nothing of the window takes part */
    if (st != BRK_OK && st != BRK_E_REJECTED)
        return st;
    nh = brk_registration_hypothesis_count(reg);
    seconded = 0;
    for (h = 0; h < (nh ? nh : 1); h++) {
        brk_pose2 pose;
        double score;
        size_t len;
        if (!brki_reg_hypothesis(reg, nh, h, &pose, &score))
            continue;
        /* A hypothesis whose agreeing cells, estimated on a sample, come
         * nowhere near what it needs to beat the best region so far is not
         * grown: its region could not win (a region is made of agreeing
         * cells), and most alternatives of a registration are such. */
        if (at->best_len > 0) {
            double need = (double)at->best_len *
                          (at->best_rejected && st != BRK_E_REJECTED ? 0.8
                           : !at->best_rejected && st == BRK_E_REJECTED
                               ? 1.25
                               : 1.0);
            size_t est = brki_mask_estimate(mk, &pose, ESTIMATE_STRIDE);
            if (1.5 * (double)est + 16.0 * ESTIMATE_STRIDE < need) {
                if (brki_reg_polished(reg, h))
                    note_seen(at, &pose, score,
                              brk_registration_get(reg, BRK_REG_CONFIDENCE),
                              st == BRK_E_REJECTED, est);
                brki_log(ctx, BRK_LOG_DEBUG,
                         "  hypothesis %zu: %.2f deg, (%.1f, %.1f), score "
                         "%g, about %zu agreeing cells: not grown",
                         h, pose.theta * 180.0 / PI, pose.tx, pose.ty, score,
                         est);
                continue;
            }
        }
        len = brki_mask_grow(mk, &pose, at->region);
        brki_log(ctx, BRK_LOG_DEBUG,
                 "  hypothesis %zu: %.2f deg, (%.1f, %.1f), score %g, "
                 "region %zu cells",
                 h, pose.theta * 180.0 / PI, pose.tx, pose.ty, score, len);
        /* kept for later rounds: only poses refined to the end (the
         * coarser alternatives are a few degrees off, and their regions
         * are pieces of a partition, not partitions) */
        if (brki_reg_polished(reg, h))
            note_seen(at, &pose, score,
                      brk_registration_get(reg, BRK_REG_CONFIDENCE),
                      st == BRK_E_REJECTED, len);
        if (better(len, st == BRK_E_REJECTED, at)) {
            uint32_t *tmp = at->region;
            if (!(at->best_len > 0 && same_pose(&pose, &at->best_pose)))
                at->agreeing = seconded = 0;
            at->region = at->best_region;
            at->best_region = tmp;
            at->best_len = len;
            at->best_pose = pose;
            at->best_score = score;
            at->confidence = brk_registration_get(reg, BRK_REG_CONFIDENCE);
            at->best_rejected = st == BRK_E_REJECTED;
        }
        if (!seconded && len >= at->enough && len >= SECONDED_CELLS &&
            same_pose(&pose, &at->best_pose)) {
            seconded = 1;
            at->agreeing++;
        }
    }
    brk_registration_free(reg);
    return BRK_OK;
}

/* Grows the poses kept from earlier rounds on what is left of T; those
 * that no longer reach the minimum size go. */
static void try_pending(brk_ctx *ctx, brki_masker *mk, pending *pend,
                        size_t *npend, attempt *at)
{
    size_t k, n = 0;
    for (k = 0; k < *npend; k++) {
        pending p = pend[k];
        size_t len;
        if (p.len < at->enough)
            continue; /* regions only shrink: not worth taking; dropped */
        len = brki_mask_grow(mk, &p.pose, at->region);
        brki_log(ctx, BRK_LOG_DEBUG,
                 "  kept pose %.2f deg, (%.1f, %.1f): region %zu cells",
                 p.pose.theta * 180.0 / PI, p.pose.tx, p.pose.ty, len);
        if (len < at->min_cells)
            continue;
        p.len = len;
        pend[n++] = p;
        if (better(len, p.rejected, at)) {
            uint32_t *tmp = at->region;
            at->region = at->best_region;
            at->best_region = tmp;
            at->best_len = len;
            at->best_pose = p.pose;
            at->best_score = p.score;
            at->confidence = p.confidence;
            at->best_rejected = p.rejected;
        }
    }
    *npend = n;
}

/* The poses to keep after a round: the survivors and this round's
 * proposals, the largest first, none like the pose just taken (or like a
 * larger one kept). */
static void keep_pending(pending *pend, size_t *npend, const attempt *at,
                         const brk_pose2 *taken)
{
    pending all[3 * MAX_PENDING];
    size_t n = 0, k, j, out = 0;
    for (k = 0; k < *npend && n < 3 * MAX_PENDING; k++)
        all[n++] = pend[k];
    for (k = 0; k < at->nseen && n < 3 * MAX_PENDING; k++)
        all[n++] = at->seen[k];
    /* largest first, stable */
    for (k = 1; k < n; k++)
        for (j = k; j > 0 && all[j].len > all[j - 1].len; j--) {
            pending t = all[j];
            all[j] = all[j - 1];
            all[j - 1] = t;
        }
    for (k = 0; k < n && out < MAX_PENDING; k++) {
        int dup = taken && same_pose(&all[k].pose, taken);
        for (j = 0; j < out && !dup; j++)
            dup = same_pose(&all[k].pose, &pend[j].pose);
        if (!dup)
            pend[out++] = all[k];
    }
    *npend = out;
}

/* A region taken, to be explained in win_weight later: cells
 * xcells[off .. off + len) under pose. */
typedef struct explained {
    size_t off, len;
    brk_pose2 pose;
} explained;

/* ---- windows of T -------------------------------------------------------- */

#ifndef MAX_WINDOWS
#define MAX_WINDOWS 6   /* windows tried in a round after T as a whole */
#endif
#ifndef WINDOW_WEIGHT
#define WINDOW_WEIGHT 64 /* weight (of 255) of explained reference cells  */
#endif                   /* in the last-resort window registration         */
#ifndef SMALL_SHARE
#define SMALL_SHARE 0.1 /* a region under this share of T is a sliver   */
#endif
#ifndef WINDOW_SHARE
#define WINDOW_SHARE 8  /* a window holds this share of T (1/n) */
#endif
#define SEED_BLOCK 16   /* cells per side of the blocks seeds are counted in */
#define SEED_MIN 8      /* unexplained cells of T around a seed, at least */

typedef struct seeder {
    size_t bw, bh;
    uint32_t *count; /* cells of T per block                     */
    uint32_t *taken; /* cells of partitions found so far, per block */
    uint8_t *used;   /* blocks inside windows tried this round   */
    uint32_t *v;     /* cells of T over those of partitions, in the 3 x 3
                        blocks around each (0 when fewer)        */
    uint32_t *taken3; /* scratch: taken over the 3 x 3 blocks     */
} seeder;

/* out: the sums of in (w x h) over the 3 x 3 blocks around each block,
 * cut at the edges. */
static void box3(const uint32_t *in, size_t w, size_t h, uint32_t *out)
{
    size_t x, y, dy;
    for (y = 0; y < h; y++) {
        uint32_t *o = out + y * w;
        memset(o, 0, w * sizeof *o);
        for (dy = y ? y - 1 : 0; dy <= y + 1 && dy < h; dy++) {
            const uint32_t *r = in + dy * w;
            for (x = 0; x < w; x++)
                o[x] += r[x] + (x ? r[x - 1] : 0) +
                        (x + 1 < w ? r[x + 1] : 0);
        }
    }
}

/* Cells of T in the blocks at Chebyshev distance exactly r from block
 * (bx, by) (r >= 1), inside the grid: what the square of side 2r + 1 adds
 * to that of side 2r - 1. */
static size_t ring_sum(const seeder *sd, long bx, long by, long r)
{
    long x, y, x0 = bx - r, x1 = bx + r, y0 = by - r, y1 = by + r;
    long cx0 = x0 < 0 ? 0 : x0;
    long cx1 = x1 >= (long)sd->bw ? (long)sd->bw - 1 : x1;
    size_t sum = 0;
    for (y = y0 < 0 ? 0 : y0; y <= y1 && y < (long)sd->bh; y++) {
        const uint32_t *row = sd->count + (size_t)y * sd->bw;
        if (y == y0 || y == y1) {
            for (x = cx0; x <= cx1; x++)
                sum += row[x];
        } else {
            if (x0 >= 0)
                sum += row[x0];
            if (x1 < (long)sd->bw)
                sum += row[x1];
        }
    }
    return sum;
}

/* Cells of T in the blocks [x0, x1] x [y0, y1] where T outnumbers the
 * cells of partitions found so far. */
static size_t dominant_sum(const seeder *sd, long x0, long y0, long x1,
                           long y1)
{
    long x, y;
    size_t sum = 0;
    for (y = y0; y <= y1; y++)
        for (x = x0; x <= x1; x++) {
            size_t b = (size_t)y * sd->bw + (size_t)x;
            if (sd->count[b] > sd->taken[b])
                sum += sd->count[b];
        }
    return sum;
}

/* The cells of T (in_t: one byte an occupied cell, the masker's) into
 * cells; returns how many. */
static size_t list_t(const uint32_t *occ, const uint8_t *in_t, size_t n_occ,
                     uint32_t *cells)
{
    size_t k, n = 0;
    for (k = 0; k < n_occ; k++)
        if (in_t[k])
            cells[n++] = occ[k];
    return n;
}

/* Registers T as a whole (try_register) and counts it. */
static brk_status try_whole_t(brk_ctx *ctx, brki_masker *mk,
                              const brk_grid *reference,
                              const uint8_t *ref_weight, const brk_grid *map,
                              attempt *at)
{
    const uint32_t *occ;
    size_t n_occ = brki_masker_occupied(mk, &occ);
    at->registrations++;
    return try_register(ctx, mk, reference, ref_weight, map,
                        list_t(occ, brki_masker_in_t(mk), n_occ, at->cells),
                        NULL, 0, at->cache, at);
}

/* The next window of T: around the unused block with the most cells of T
 * near it, grown in rings of blocks until it holds a quarter of T (at least
 * three minimum partitions). Lists its cells of T in cells and sets *n;
 * 0 when no window is left that would differ from T as a whole. */
static int next_window(brk_ctx *ctx_of_log, seeder *sd,
                       const brki_masker *mk, int first, size_t remaining,
                       size_t min_cells, uint32_t *cells, size_t *n)
{
    const uint32_t *occ, *ox, *oy;
    const uint8_t *in_t = brki_masker_in_t(mk);
    size_t n_occ = brki_masker_occupied(mk, &occ);
    size_t k, b, best = (size_t)-1, bestv = 0, target, sum = 0;
    long bx, by, r, x, y, x0, y0, x1, y1;
    brki_masker_coords(mk, &ox, &oy);
    if (first) {
        memset(sd->count, 0, sd->bw * sd->bh * sizeof *sd->count);
        memset(sd->taken, 0, sd->bw * sd->bh * sizeof *sd->taken);
        memset(sd->used, 0, sd->bw * sd->bh);
        for (k = 0; k < n_occ; k++) {
            size_t bk = (oy[k] / SEED_BLOCK) * sd->bw + ox[k] / SEED_BLOCK;
            if (in_t[k])
                sd->count[bk]++;
            else
                sd->taken[bk]++;
        }
        box3(sd->count, sd->bw, sd->bh, sd->v);
        box3(sd->taken, sd->bw, sd->bh, sd->taken3);
        for (b = 0; b < sd->bw * sd->bh; b++)
            sd->v[b] = sd->v[b] > sd->taken3[b] ? sd->v[b] - sd->taken3[b] : 0;
    }
    target = remaining / WINDOW_SHARE > 2 * min_cells
                 ? remaining / WINDOW_SHARE
                 : 2 * min_cells;
    for (;;) {
        /* Seeds where T is dense and little has been explained yet: the
         * cells that earlier rounds left behind around their regions are
         * not the place to look for a new partition. */
        best = (size_t)-1;
        bestv = 0;
        for (b = 0; b < sd->bw * sd->bh; b++) {
            size_t v;
            if (sd->used[b] || sd->count[b] == 0)
                continue;
            v = sd->v[b];
            if (v > bestv) {
                bestv = v;
                best = b;
            }
        }
        if (best == (size_t)-1 || bestv < SEED_MIN)
            return 0;
        bx = (long)(best % sd->bw);
        by = (long)(best / sd->bw);
        sum = sd->count[best];
        for (r = 1;; r++) {
            sum += ring_sum(sd, bx, by, r);
            if (sum >= target ||
                (bx - r <= 0 && by - r <= 0 && bx + r >= (long)sd->bw - 1 &&
                 by + r >= (long)sd->bh - 1))
                break;
        }
        x0 = bx - r < 0 ? 0 : bx - r;
        y0 = by - r < 0 ? 0 : by - r;
        x1 = bx + r >= (long)sd->bw ? (long)sd->bw - 1 : bx + r;
        y1 = by + r >= (long)sd->bh ? (long)sd->bh - 1 : by + r;
        for (y = y0; y <= y1; y++)
            for (x = x0; x <= x1; x++)
                sd->used[(size_t)y * sd->bw + (size_t)x] = 1;
        if (sum >= remaining)
            return 0; /* the window is T as a whole, already tried */
        /* Enough of the window's T must lie in blocks that T dominates:
         * what earlier rounds left behind around their regions (the last
         * round's usual content) is not worth a registration. */
        if (sum >= min_cells &&
            dominant_sum(sd, x0, y0, x1, y1) >= min_cells)
            break;
    }
    brki_log(ctx_of_log, BRK_LOG_DEBUG,
             "  window (%ld, %ld) - (%ld, %ld): %zu cells of T", x0 * SEED_BLOCK,
             y0 * SEED_BLOCK, (x1 + 1) * SEED_BLOCK - 1,
             (y1 + 1) * SEED_BLOCK - 1, sum);
    *n = 0;
    for (k = 0; k < n_occ; k++) {
        long cx = (long)(ox[k] / SEED_BLOCK), cy = (long)(oy[k] / SEED_BLOCK);
        if (in_t[k] && cx >= x0 && cx <= x1 && cy >= y0 && cy <= y1)
            cells[(*n)++] = occ[k];
    }
    return 1;
}

#ifndef DIR_FILTER
#define DIR_FILTER 1   /* windows keep the cells of one turn of R's walls */
#endif
#ifndef DIR_HALF
#define DIR_HALF 9     /* degrees either side of a wall direction of R */
#endif
#ifndef DIR_SIG
#define DIR_SIG 0.25   /* R's wall directions: from this share of the most */
#endif                 /* common one (summed over 2 DIR_HALF + 1 degrees)  */
#ifndef DIR_SIG_MAX
#define DIR_SIG_MAX 60 /* no filter when they cover more degrees than this */
#endif

int brki_window_turns(const size_t *rhist, uint8_t *sig)
{
    size_t sm[180], most = 0;
    int d, e, on = 0;
    for (d = 0; d < 180; d++) {
        sm[d] = 0;
        for (e = -DIR_HALF; e <= DIR_HALF; e++)
            sm[d] += rhist[(d + e + 180) % 180];
        if (sm[d] > most)
            most = sm[d];
    }
    for (d = 0; d < 180; d++) {
        sig[d] = most > 0 && (double)sm[d] >= DIR_SIG * (double)most;
        on += sig[d];
    }
    if (on > DIR_SIG_MAX || !DIR_FILTER) {
        memset(sig, 0, 180);
        return 0;
    }
    return on;
}

/* The wall direction of map cell `cell` (255: none, or not occupied) from
 * the masker's occupied cells occ and their directions odir, looked for
 * from *j on and left there: cells asked in ascending order take one walk
 * over occ in all. */
static unsigned walk_direction(const uint32_t *occ, const uint8_t *odir,
                               size_t n_occ, size_t *j, uint32_t cell)
{
    while (*j < n_occ && occ[*j] < cell)
        (*j)++;
    return *j < n_occ && occ[*j] == cell ? odir[*j] : 255u;
}

#ifndef TURN_FILTER
#define TURN_FILTER 1  /* a window's registration tries only its turns */
#endif
#ifndef TURN_MIN_CELLS
#define TURN_MIN_CELLS 4000 /* smaller windows try every turn: they are */
#endif                      /* cheap, and their turn is less certain     */
#ifndef TURN_KEEP
#define TURN_KEEP 0.9  /* turns tried: laying this share of the best's */
#endif                 /* cells onto R's directions                    */
#ifndef TURN_MARGIN
#define TURN_MARGIN 6  /* and this many degrees either side of those   */
#endif

size_t brki_window_one_turn(const brki_masker *mk, const uint8_t *sig,
                            uint32_t *cells, size_t n, size_t min_cells,
                            uint8_t *turns)
{
    size_t hist[180], on_t[180], k, j, m = 0, best = 0, none = 0, n_occ;
    const uint32_t *occ;
    const uint8_t *odir = brki_masker_directions(mk);
    int d, t, turn = 0;
    n_occ = brki_masker_occupied(mk, &occ);
    if (turns)
        memset(turns, 1, 180);
    memset(hist, 0, sizeof hist);
    for (k = 0, j = 0; k < n; k++) {
        unsigned dir = walk_direction(occ, odir, n_occ, &j, cells[k]);
        if (dir < 180)
            hist[dir]++;
        else
            none++;
    }
    /* the turn that lays the most cells onto R's wall directions */
    for (t = 0; t < 180; t++) {
        size_t on = 0;
        for (d = 0; d < 180; d++)
            if (sig[(d + t) % 180])
                on += hist[d];
        on_t[t] = on;
        if (on > best) {
            best = on;
            turn = t;
        }
    }
    if (best + none < min_cells || best + none == n)
        return n;
    if (turns && TURN_FILTER && n >= TURN_MIN_CELLS) {
        /* the turns that lay about as many cells onto R's directions:
         * the one found and its equals by R's symmetry */
        memset(turns, 0, 180);
        for (t = 0; t < 180; t++)
            if ((double)on_t[t] >= TURN_KEEP * (double)best)
                for (d = -TURN_MARGIN; d <= TURN_MARGIN; d++)
                    turns[(t + d + 180) % 180] = 1;
    }
    for (k = 0, j = 0; k < n; k++) {
        unsigned dir = walk_direction(occ, odir, n_occ, &j, cells[k]);
        if (dir >= 180 || sig[(dir + (unsigned)turn) % 180])
            cells[m++] = cells[k];
    }
    return m;
}

/* Which occupied cells lie on R under each partition's transform
 * (brki_mask_near), for merging and labelling, which ask it of every cell
 * again and again: *bits gets rep->n_parts bit sets, (*near)[j] points at
 * partition j's. The caller frees both, also on failure. */
static brk_status near_parts(brk_ctx *ctx, const brki_masker *mk,
                             const brk_report *rep, uint64_t **bits,
                             const uint64_t ***near)
{
    size_t words = brki_mask_near_words(mk), j;
    *bits = brki_alloc_n(&ctx->alloc, rep->n_parts * words, sizeof **bits);
    *near = brki_alloc_n(&ctx->alloc, rep->n_parts, sizeof **near);
    if (!*bits || !*near)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    for (j = 0; j < rep->n_parts; j++) {
        (*near)[j] = *bits + j * words;
        brki_mask_near(mk, &rep->parts[j].pose, *bits + j * words);
    }
    return BRK_OK;
}

brk_status brki_drop_left_behind(brk_ctx *ctx, brki_masker *mk,
                                 brk_report *rep, brk_pose2 *poses,
                                 uint32_t *cells, size_t *n)
{
    const uint32_t *occ;
    size_t n_occ = brki_masker_occupied(mk, &occ), j, k;
    const uint8_t *in_t = brki_masker_in_t(mk);
    uint64_t *bits = NULL;
    const uint64_t **near = NULL;
    uint16_t *save = brki_alloc_n(&ctx->alloc, n_occ, sizeof *save);
    brk_status st;
    *n = 0;
    st = near_parts(ctx, mk, rep, &bits, &near);
    if (st == BRK_OK && !save)
        st = brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    if (st != BRK_OK)
        goto done;
    for (j = 0; j < rep->n_parts; j++)
        poses[j] = rep->parts[j].pose;
    for (k = 0; k < n_occ; k++)
        save[k] = rep->labels[k];
    st = brki_mask_resolve(ctx, mk, poses, near, rep->n_parts, rep->labels);
    for (k = 0; k < n_occ; k++) {
        if (st == BRK_OK && save[k] == BRKI_LABEL_REMAINING && in_t[k] &&
            rep->labels[k] != BRKI_LABEL_REMAINING)
            cells[(*n)++] = occ[k];
        rep->labels[k] = save[k];
    }
    if (st == BRK_OK)
        brki_mask_take(mk, cells, *n);
done:
    brki_free(&ctx->alloc, bits);
    brki_free(&ctx->alloc, (void *)near);
    brki_free(&ctx->alloc, save);
    return st;
}

#ifndef UNEXPLAINED_MIN
#define UNEXPLAINED_MIN 2     /* minimum partitions a window keeps, */
#endif                        /* and at least so many cells:        */
#ifndef UNEXPLAINED_FLOOR
#define UNEXPLAINED_FLOOR 400
#endif

/* A window's cells less those that lie on R under the transform of a
 * partition found so far: cells an earlier round left behind around its
 * region, which belong to a partition already found while the window
 * looks for a new one. Only when at least UNEXPLAINED_MIN minimum
 * partitions and UNEXPLAINED_FLOOR cells are left; a smaller window keeps
 * them all (without the floor the small maps lost cases: a partition a
 * few degrees from a found one loses its cells to the test,
 * bench/README.md). Returns the new count of at->cells. */
static size_t unexplained_only(brk_ctx *ctx, const brki_masker *mk,
                               attempt *at, size_t n)
{
    size_t k, m;
    uint32_t *keep = at->region; /* scratch: regions are grown afresh */
    for (k = 0; k < at->rep->n_parts; k++)
        at->poses[k] = at->rep->parts[k].pose;
    memcpy(keep, at->cells, n * sizeof *keep);
    m = brki_mask_unexplained(mk, at->poses, at->rep->n_parts, keep, n);
    if (m < UNEXPLAINED_MIN * at->min_cells || m < UNEXPLAINED_FLOOR ||
        m == n)
        return n;
    brki_log(ctx, BRK_LOG_DEBUG,
             "  window: %zu of its %zu cells lie on R under no partition "
             "found; those are registered", m, n);
    memcpy(at->cells, keep, m * sizeof *keep);
    return m;
}

/* Registers a window of n cells of T (at->cells, next_window()): when R's
 * walls run in few directions (nsig of them in sig), only its cells of one
 * turn of them, and over that turn alone (brki_window_one_turn); counts
 * it. */
static brk_status try_window(brk_ctx *ctx, brki_masker *mk,
                             const uint8_t *sig, int nsig,
                             const brk_grid *reference,
                             const uint8_t *weight, const brk_grid *map,
                             size_t n, brki_sim_cache *cache, attempt *at)
{
    uint8_t turns[180];
    brk_status st;
    if (at->rep->n_parts > 0)
        n = unexplained_only(ctx, mk, at, n);
    if (nsig)
        n = brki_window_one_turn(mk, sig, at->cells, n, at->min_cells,
                                 turns);
    st = try_register(ctx, mk, reference, weight, map, n,
                      nsig ? turns : NULL, 1, cache, at);
    if (st == BRK_OK)
        at->windows++;
    return st;
}

/* Whether the round's best region needs no more windows: it came from a
 * registration that was not rejected, or SECONDED registrations (of
 * different cells) grew a region worth taking, of SECONDED_CELLS or more,
 * at its pose. */
static int settled(const attempt *at)
{
#if SECONDED
    if (at->agreeing >= SECONDED)
        return 1;
#endif
    return !at->best_rejected;
}

/* Windows of T, one after the other (next_window, try_window), up to
 * MAX_WINDOWS, while the best region of the round is under at->enough cells
 * or is not settled. */
static brk_status try_windows(brk_ctx *ctx, seeder *sd, brki_masker *mk,
                              const uint8_t *sig, int nsig,
                              const brk_grid *reference,
                              const uint8_t *weight, const brk_grid *map,
                              size_t remaining, attempt *at)
{
    size_t w, nw;
    for (w = 0; w < MAX_WINDOWS &&
                (at->best_len < at->enough || !settled(at));
         w++) {
        brk_status st;
        if (!next_window(ctx, sd, mk, w == 0, remaining, at->min_cells,
                         at->cells, &nw))
            break;
        st = try_window(ctx, mk, sig, nsig, reference, weight, map, nw,
                        at->cache, at);
        if (st != BRK_OK)
            return st;
        if (at->best_rejected && settled(at))
            brki_log(ctx, BRK_LOG_DEBUG,
                     "  %zu registrations agree on the best region's pose, "
                     "though rejected: settled", at->agreeing);
    }
    return BRK_OK;
}

/* The share of the occupied cells labelled `label` (labels: the label of
 * each, in the order of the masker's cells) that lie on R under the
 * transform whose brki_mask_near() bits are `near`. */
static double share(const uint16_t *labels, size_t n_occ, uint16_t label,
                    const uint64_t *near)
{
    size_t k, n = 0, a = 0;
    for (k = 0; k < n_occ; k++) {
        if (labels[k] != label)
            continue;
        n++;
        a += (size_t)brki_bit(near, k);
    }
    return n ? (double)a / (double)n : 0.0;
}

/* Partition drop joins partition keep (keep < drop): its cells and
 * labels go to keep, and the partitions after it move up one. near and
 * tent (a flag a partition: keep stays flagged only if both were) follow
 * when not NULL. The caller chooses keep's transform. */
static void join_parts(brk_report *r, size_t n_occ, size_t keep,
                       size_t drop, const uint64_t **near, uint8_t *tent)
{
    size_t k;
    r->parts[keep].cells += r->parts[drop].cells;
    for (k = 0; k < n_occ; k++) {
        uint16_t *l = &r->labels[k];
        if (*l == BRK_LABEL_UNASSIGNED || *l == BRK_LABEL_NONE)
            continue; /* BRKI_LABEL_REMAINING as well */
        if (*l == drop + 1)
            *l = (uint16_t)(keep + 1);
        else if (*l > drop + 1)
            (*l)--;
    }
    if (tent)
        tent[keep] = tent[keep] && tent[drop];
    for (k = drop; k + 1 < r->n_parts; k++) {
        r->parts[k] = r->parts[k + 1];
        if (near)
            near[k] = near[k + 1];
        if (tent)
            tent[k] = tent[k + 1];
    }
    r->n_parts--;
}

/* One partition is one rigid piece: a partition whose cells mostly lie on R
 * under another partition's transform as well is the same piece, found
 * under a second transform that also fits part of it (symmetric structure:
 * a corridor turned by 180 degrees fits its own reference walls). Merges
 * such pairs, the smallest partition first. The union keeps the transform
 * of the two that lays more of its cells on R, and the place of the one
 * found first. A pair turned a little apart may be two pieces side by
 * side instead (brki_split_pair): such a pair is kept apart. cells and
 * scratch: n_occ each. */
static brk_status merge_alike(brk_ctx *ctx, brki_masker *mk,
                              const brk_grid *reference, const brk_grid *map,
                              brk_report *r, size_t n_occ, uint32_t *cells,
                              uint32_t *scratch, size_t min_cells,
                              const uint64_t **near, brki_sim_cache *cache)
{
    size_t stride = r->n_parts;
    uint8_t *apart = brki_calloc(&ctx->alloc, stride * stride + 1, 1);
    if (!apart)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    for (;;) {
        size_t j, i, cj = 0, ci = 0, keep, drop, q;
        double ca = 0.0, b, nj, ni;
        int found = 0;
        for (j = 0; j < r->n_parts; j++)
            for (i = 0; i < r->n_parts; i++) {
                double a;
                if (i == j || apart[j * stride + i] ||
                    (found && r->parts[j].cells > r->parts[cj].cells))
                    continue;
                a = share(r->labels, n_occ, (uint16_t)(j + 1), near[i]);
                if (a < MERGE_SHARE)
                    continue;
                if (found && r->parts[j].cells == r->parts[cj].cells &&
                    a <= ca)
                    continue;
                cj = j;
                ci = i;
                ca = a;
                found = 1;
            }
        if (!found)
            break;
        {
            int split;
            brk_status st = brki_split_pair(
                ctx, mk, reference, map, r, cells, scratch, min_cells, ci, cj,
                cache, (uint64_t *)near[ci], (uint64_t *)near[cj], &split);
            if (st != BRK_OK) {
                brki_free(&ctx->alloc, apart);
                return st;
            }
            if (split) {
                apart[cj * stride + ci] = apart[ci * stride + cj] = 1;
                continue;
            }
        }
        b = share(r->labels, n_occ, (uint16_t)(ci + 1), near[cj]);
        nj = (double)r->parts[cj].cells;
        ni = (double)r->parts[ci].cells;
        keep = ci < cj ? ci : cj;
        drop = ci < cj ? cj : ci;
        if (ni + nj * ca < ni * b + nj) {
            /* cj's transform explains the union better */
            r->parts[keep].pose = r->parts[cj].pose;
            r->parts[keep].score = r->parts[cj].score;
            r->parts[keep].confidence = r->parts[cj].confidence;
            near[keep] = near[cj];
        } else {
            r->parts[keep].pose = r->parts[ci].pose;
            r->parts[keep].score = r->parts[ci].score;
            r->parts[keep].confidence = r->parts[ci].confidence;
            near[keep] = near[ci];
        }
        join_parts(r, n_occ, keep, drop, near, NULL);
        /* the pairs kept apart follow the partitions' places */
        for (q = 0; q < r->n_parts + 1; q++) {
            if (q == drop)
                continue;
            apart[keep * stride + q] |= apart[drop * stride + q];
            apart[q * stride + keep] |= apart[q * stride + drop];
        }
        for (i = drop; i < r->n_parts; i++)
            for (q = 0; q < stride; q++)
                apart[i * stride + q] = apart[(i + 1) * stride + q];
        for (i = 0; i < stride; i++)
            for (q = drop; q + 1 < stride; q++)
                apart[i * stride + q] = apart[i * stride + q + 1];
    }
    brki_free(&ctx->alloc, apart);
    return BRK_OK;
}

#ifndef ALIAS_SMALL
#define ALIAS_SMALL 4 /* pairs of partitions under this many minimum sizes */
#endif
#ifndef ALIAS_SHARE
#define ALIAS_SHARE 0.75 /* share of each that one pose must explain       */
#endif
#ifndef TENT_PAIRS
#define TENT_PAIRS 1 /* 0: no pairs with a partition taken under the     */
#endif               /* minimum size (for tests of what they do)          */
#ifndef TENT_TURN
#define TENT_TURN 2.0 /* such a partition's turn may be this many times   */
#endif                /* ALIAS_TURN from the pose's (its pose is a small  */
                      /* piece's, less certain)                            */
#ifndef ALIAS_TURN
#define ALIAS_TURN 3.0 /* degrees: how far each one's turn may be from that
                          pose's turn plus a multiple of 90 degrees       */
#endif

/* How far turn a is from turn b plus the nearest multiple of 90 degrees,
 * in degrees. */
static double off_quarter(double a, double b)
{
    double d = fmod(fabs(a - b) * 180.0 / PI, 90.0);
    return d > 45.0 ? 90.0 - d : d;
}

/* Two small partitions that are pieces of one: where rooms are alike, a
 * piece fits R turned by 90 or 180 degrees as well as in place, and two
 * pieces of one partition come out as two partitions under two aliases of
 * its pose. The cells of each pair of partitions under ALIAS_SMALL times
 * the minimum size (partition 0 aside) are registered together; when one
 * hypothesis lays ALIAS_SHARE of the cells of each onto R, and the turn of
 * each is that hypothesis' turn plus a multiple of 90 degrees (within
 * ALIAS_TURN: an alias of it), the two are one partition under that pose.
 * A pose that merely fits two small pieces at once (a few dozen cells on a
 * small map fit many poses) is no such alias.
 * A partition whose first region was under the minimum size (tent[], a
 * round takes TENTATIVE of it) pairs so with every other partition,
 * partition 0 and large ones included, and its own turn may be off by
 * TENT_TURN times as much: such a region is often a piece of a partition
 * found under a pose a little off, placed by a pose of its own that fits
 * it alone. */
static brk_status merge_aliases(brk_ctx *ctx, brki_masker *mk,
                                const brk_grid *reference,
                                const brk_grid *map, brk_report *r,
                                const uint32_t *occ, size_t n_occ,
                                uint32_t *cells, uint32_t *scratch,
                                size_t min_cells, uint8_t *tent,
                                brki_sim_cache *cache)
{
    size_t i, j, k;
    for (i = 0; i < r->n_parts; i++)
        for (j = i + 1; j < r->n_parts; j++) {
            brk_registration *reg = NULL;
            brk_status st;
            size_t n = 0, ni = 0, nj = 0, nh, h, best_e = 0;
            brk_pose2 best;
            int have = 0;
            int tp = TENT_PAIRS && (tent[i] || tent[j]);
            double turn_i = ALIAS_TURN * (tp && tent[i] ? TENT_TURN : 1.0);
            double turn_j = ALIAS_TURN * (tp && tent[j] ? TENT_TURN : 1.0);
            memset(&best, 0, sizeof best);
            if (!tp && (i == 0 ||
                        r->parts[i].cells >= ALIAS_SMALL * min_cells ||
                        r->parts[j].cells >= ALIAS_SMALL * min_cells))
                continue;
            /* two aliases of one pose are a multiple of 90 degrees apart
             * (the test below, which this spares a registration) */
            if (off_quarter(r->parts[i].pose.theta, r->parts[j].pose.theta) >
                2.0 * ALIAS_TURN)
                continue;
            for (k = 0; k < n_occ; k++) {
                uint16_t l = r->labels[k];
                if (l == i + 1 || l == j + 1)
                    cells[n++] = occ[k];
            }
            brki_log(ctx, BRK_LOG_DEBUG,
                     "  partitions %zu and %zu registered together, %s", i, j,
                     tp ? "one of them taken under the minimum size"
                        : "for an alias");
            st = register_cells(ctx, reference, NULL, map, cells, n, NULL, 1,
                                cache, &reg);
            if (st == BRK_E_EMPTY)
                continue;
            if (st != BRK_OK && st != BRK_E_REJECTED)
                return st;
            nh = brk_registration_hypothesis_count(reg);
            for (h = 0; h < (nh ? nh : 1); h++) {
                brk_pose2 pose;
                double score;
                size_t ei = 0, ej = 0, m = 0, q;
                if (!brki_reg_hypothesis(reg, nh, h, &pose, &score))
                    continue;
                if (off_quarter(r->parts[i].pose.theta, pose.theta) >
                        turn_i ||
                    off_quarter(r->parts[j].pose.theta, pose.theta) >
                        turn_j)
                    continue;
                /* the cells of i under pose, then those of j */
                for (q = 0; q < n; q++)
                    if (r->labels[brki_masker_index(mk, cells[q])] == i + 1)
                        scratch[m++] = cells[q];
                ni = m;
                ei = ni - brki_mask_unexplained(mk, &pose, 1, scratch, m);
                for (q = m = 0; q < n; q++)
                    if (r->labels[brki_masker_index(mk, cells[q])] == j + 1)
                        scratch[m++] = cells[q];
                nj = m;
                ej = nj - brki_mask_unexplained(mk, &pose, 1, scratch, m);
                if ((double)ei >= ALIAS_SHARE * (double)ni &&
                    (double)ej >= ALIAS_SHARE * (double)nj &&
                    ei + ej > best_e) {
                    best_e = ei + ej;
                    best = pose;
                    have = 1;
                }
            }
            brk_registration_free(reg);
            if (!have)
                continue;
            brki_log(ctx, BRK_LOG_DEBUG,
                     "  partitions %zu and %zu (%zu and %zu cells) are one "
                     "under %.2f deg, (%.1f, %.1f): %zu of their cells agree",
                     i, j, ni, nj, best.theta * 180.0 / PI, best.tx, best.ty,
                     best_e);
            r->parts[i].pose = best;
            join_parts(r, n_occ, i, j, NULL, tent);
            j = i; /* i has grown: its pairs again */
        }
    return BRK_OK;
}

#ifndef RECHECK
#define RECHECK 1
#endif
#ifndef RECHECK_SMALL
#define RECHECK_SMALL 8 /* partitions under this many minimum sizes      */
#endif
#ifndef RECHECK_MAX
#define RECHECK_MAX 4000 /* cells: a partition this large spans more than a
                            few rooms alike                               */
#endif
#ifndef RECHECK_CONF
#define RECHECK_CONF 0.7 /* partitions found by registrations less sure  */
#endif
#ifndef RECHECK_DEG
#define RECHECK_DEG 10.0 /* degrees: a pose this far off is another one  */
#endif

/* The pose of a small partition once more, from its own cells. Its
 * region was grown under the pose of a registration of a window, where
 * other cells had their say, and where rooms are alike a turn by 90 or
 * 180 degrees lays the region onto R as well as its own pose does. The
 * cells of each partition but 0 under RECHECK_SMALL minimum sizes and
 * RECHECK_MAX cells (and of at least one minimum size) that a registration
 * of confidence under RECHECK_CONF found (NaN included) are registered
 * alone, as a piece. The partition takes the best hypothesis when that is
 * turned more than RECHECK_DEG from its pose, lays ALIAS_SHARE of its
 * cells onto R by the masking test, and fits them better by Psi_1 than the
 * pose does. A few dozen cells alone
 * often fit an alias better than their own pose (they agree with it only
 * in part then); the whole of a partition of a hundred cells and more
 * alone mostly fits its own. A rejected registration places nothing. A
 * partition so placed takes the score and the confidence of that
 * registration; cells do not change here, the final labelling follows the
 * new poses. */
static brk_status recheck_poses(brk_ctx *ctx, brki_masker *mk,
                                const brk_grid *reference,
                                const brk_grid *map, brk_report *r,
                                const uint32_t *occ, size_t n_occ,
                                uint32_t *cells, uint32_t *scratch,
                                size_t min_cells, brki_sim_cache *cache)
{
    size_t i, k;
    for (i = 1; i < r->n_parts; i++) {
        brk_registration *reg = NULL;
        brki_sim sim;
        brki_map_part part;
        brki_sim_terms now, then;
        brk_pose2 pose, cur = r->parts[i].pose;
        double score, conf, d;
        size_t n = 0, agree;
        brk_status st;
        int have;
        if (r->parts[i].cells >= RECHECK_SMALL * min_cells ||
            r->parts[i].cells >= RECHECK_MAX ||
            r->parts[i].cells < min_cells ||
            r->parts[i].confidence >= RECHECK_CONF)
            continue;
        for (k = 0; k < n_occ; k++)
            if (r->labels[k] == i + 1)
                cells[n++] = occ[k];
        st = register_cells(ctx, reference, NULL, map, cells, n, NULL, 1,
                            cache, &reg);
        if (st == BRK_E_EMPTY || st == BRK_E_REJECTED) {
            brk_registration_free(reg);
            continue;
        }
        if (st != BRK_OK)
            return st;
        have = brki_reg_hypothesis(reg, brk_registration_hypothesis_count(reg),
                              0, &pose, &score);
        conf = brk_registration_get(reg, BRK_REG_CONFIDENCE);
        brk_registration_free(reg);
        if (!have)
            continue;
        d = fabs(remainder(pose.theta - cur.theta, 2.0 * PI)) * 180.0 / PI;
        if (d <= RECHECK_DEG)
            continue;
        memcpy(scratch, cells, n * sizeof *cells);
        agree = n - brki_mask_unexplained(mk, &pose, 1, scratch, n);
        if ((double)agree < ALIAS_SHARE * (double)n) {
            brki_log(ctx, BRK_LOG_DEBUG,
                     "  partition %zu (%zu cells) alone: %.2f deg, (%.1f, "
                     "%.1f), where %zu of them agree: not taken", i, n,
                     pose.theta * 180.0 / PI, pose.tx, pose.ty, agree);
            continue;
        }
        part = listed_cells(cells, n, NULL, 1);
        st = brki_sim_init_cached(ctx, &sim, cache, reference, NULL, map,
                                  &part, 1);
        if (st != BRK_OK)
            return st;
        brki_sim_eval(&sim, &cur, &now);
        brki_sim_eval(&sim, &pose, &then);
        brki_sim_free(&sim);
        brki_log(ctx, BRK_LOG_DEBUG,
                 "  partition %zu (%zu cells) alone: %.2f deg, (%.1f, %.1f), "
                 "where %zu of them agree; Psi %.6g against %.6g at %.2f "
                 "deg%s", i, n, pose.theta * 180.0 / PI, pose.tx, pose.ty,
                 agree, then.score, now.score, cur.theta * 180.0 / PI,
                 then.score > now.score ? ": taken" : "");
        if (then.score > now.score) {
            r->parts[i].pose = pose;
            r->parts[i].score = score;
            r->parts[i].confidence = conf;
        }
    }
    return BRK_OK;
}

brk_status brk_analyze(brk_ctx *ctx, const brk_grid *reference,
                       const brk_grid *map, brk_report **out)
{
    brk_status st;
    brki_masker *mk = NULL;
    brk_report *rep = NULL;
    uint8_t *ref_weight = NULL;
    uint8_t *win_weight = NULL; /* for windows: explained cells lowered */
    /* the regions taken and their poses, written into win_weight only
     * when the window that reads it comes (most analyses never need it) */
    uint32_t *xcells = NULL;
    explained *xr = NULL;
    size_t nx = 0, nxr = 0;
    seeder sd;
    brki_sim_cache cache;
    uint32_t *region = NULL, *best_region = NULL, *cells = NULL;
    brk_pose2 *poses = NULL;
    uint8_t *tent = NULL; /* partitions whose first region was under the
                             minimum size */
    uint64_t *near_bits = NULL; /* brki_mask_near() of each partition */
    const uint64_t **near = NULL;
    uint8_t sig[180]; /* R's wall directions (brki_window_turns) */
    int turns;        /* how many; 0: windows keep all their cells */
    const uint32_t *occ;
    size_t n_occ, n_ref, remaining, min_cells, take_min, k, nw;
    size_t max_parts, max_rounds, round_no;
    double t_start, rr, mr, minfrac, reg_time = 0.0;
    size_t reg_calls = 0;
    size_t dropped_at = 0; /* partitions at the last brki_drop_left_behind */
    int t_short; /* a registration of T as a whole fell short (no region
                    worth taking, or rejected), or T is too large for one */
    uint8_t ew;
    int weighted; /* ref_weight is made (else NULL: every weight 255) */
    pending pend[MAX_PENDING];
    size_t npend = 0;

    memset(&sd, 0, sizeof sd);
    memset(&cache, 0, sizeof cache);
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_analyze: out is NULL");
    *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!reference || !map)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_analyze: %s is NULL",
                          reference ? "map" : "reference");
    rr = reference->resolution;
    mr = map->resolution;
    if (rr > 0.0 && mr > 0.0 &&
        fabs(rr - mr) > 1e-6 * (rr > mr ? rr : mr))
        return brki_error(ctx, BRK_E_RESOLUTION,
                          "brk_analyze: the reference has %g m per cell and "
                          "the map %g m per cell; resample one of them",
                          rr, mr);
    n_ref = brk_grid_count(reference, BRK_CELL_OCCUPIED);
    if (n_ref == 0)
        return brki_error(ctx, BRK_E_EMPTY,
                          "brk_analyze: the reference has no occupied cell");
    if (brk_grid_count(map, BRK_CELL_OCCUPIED) == 0)
        return brki_error(ctx, BRK_E_EMPTY,
                          "brk_analyze: the map has no occupied cell");
    if (map->width * map->height > (size_t)UINT32_MAX)
        return brki_error(ctx, BRK_E_TOO_LARGE,
                          "brk_analyze: a %zu x %zu map is too large",
                          map->width, map->height);

    t_start = brki_now();
    st = brki_masker_new(ctx, reference, map,
                         brki_param(ctx, BRKI_P_MASK_DIST),
                         brki_param(ctx, BRKI_P_DIRECTION_TOL), &mk);
    if (st != BRK_OK)
        return st;
    n_occ = brki_masker_occupied(mk, &occ);
    turns = brki_window_turns(brki_masker_ref_directions(mk), sig);
    st = brki_report_new(ctx, map->width, map->height, occ, n_occ, &rep);
    if (st != BRK_OK)
        goto done;
    rep->occupied = n_occ;
    rep->resolution = mr > 0.0 ? mr : rr;
    sd.bw = (map->width + SEED_BLOCK - 1) / SEED_BLOCK;
    sd.bh = (map->height + SEED_BLOCK - 1) / SEED_BLOCK;
    sd.count = brki_alloc_n(&ctx->alloc, sd.bw * sd.bh, sizeof *sd.count);
    sd.taken = brki_alloc_n(&ctx->alloc, sd.bw * sd.bh, sizeof *sd.taken);
    sd.used = brki_malloc(&ctx->alloc, sd.bw * sd.bh);
    sd.v = brki_alloc_n(&ctx->alloc, sd.bw * sd.bh, sizeof *sd.v);
    sd.taken3 = brki_alloc_n(&ctx->alloc, sd.bw * sd.bh, sizeof *sd.taken3);
    ew = (uint8_t)floor(brki_param(ctx, BRKI_P_EXPLAINED_WEIGHT) * 255.0 +
                        0.5);
    /* Weights of 255 everywhere register as no weights (similarity.c),
     * except under a dist_max below 2: then none are made, which spares
     * the registrations a copy and a comparison of a byte a cell. */
    weighted = ew < 255 || brki_param(ctx, BRKI_P_DIST_MAX) < 2.0;
    if (weighted)
        ref_weight =
            brki_malloc(&ctx->alloc, reference->width * reference->height);
    region = brki_alloc_n(&ctx->alloc, n_occ, sizeof *region);
    best_region = brki_alloc_n(&ctx->alloc, n_occ, sizeof *best_region);
    cells = brki_alloc_n(&ctx->alloc, n_occ, sizeof *cells);
    xcells = brki_alloc_n(&ctx->alloc, n_occ, sizeof *xcells);
    max_parts = (size_t)brki_param(ctx, BRKI_P_MAX_PARTITIONS);
    poses = brki_alloc_n(&ctx->alloc, max_parts, sizeof *poses);
    tent = brki_calloc(&ctx->alloc, max_parts, 1);
    max_rounds = 2 * max_parts + 8;
    xr = brki_alloc_n(&ctx->alloc, max_rounds, sizeof *xr);
    if ((weighted && !ref_weight) || !region || !best_region || !xcells ||
        !xr ||
        !poses || !tent || !cells ||
        !sd.count || !sd.taken || !sd.used || !sd.v || !sd.taken3) {
        st = brki_error(ctx, BRK_E_NO_MEMORY,
                        "brk_analyze: out of memory for a %zu x %zu map",
                        map->width, map->height);
        goto done;
    }
    if (weighted)
        memset(ref_weight, 255, reference->width * reference->height);
    for (k = 0; k < n_occ; k++)
        rep->labels[k] = BRKI_LABEL_REMAINING;
    minfrac = ceil(brki_param(ctx, BRKI_P_MIN_PARTITION) * (double)n_occ);
    min_cells = (size_t)brki_param(ctx, BRKI_P_MIN_PARTITION_CELLS);
    if (minfrac > (double)min_cells)
        min_cells = (size_t)minfrac;
    /* A partition grows short of its size in its regions: growing checks
     * wall directions, which mix where partitions are drawn over each
     * other, and a region ends at gaps wider than the masker's. So a round
     * takes a region of TENTATIVE times the minimum size, and the final
     * labelling, which checks neither, keeps the partition only at the
     * minimum size (bench/README.md has the figures). */
    take_min = (size_t)ceil(TENTATIVE * (double)min_cells);
    remaining = n_occ;
    /* On a large map, windows from the first round on: a registration
     * of T as a whole costs there as much as five to ten windows and was
     * mostly rejected (bench/README.md); on small maps it found more */
    t_short = n_occ >= WHOLE_T_MAX;
    brki_log(ctx, BRK_LOG_INFO,
             "analyze: %zu occupied cells, partitions of at least %zu "
             "cells (regions of %zu); mask within %d cells, gaps up to %d",
             n_occ, min_cells, take_min, brki_masker_dist_tol(mk),
             brki_masker_gap(mk));
    brki_log(ctx, BRK_LOG_DEBUG, "analyze: masker set up in %.3f s",
             brki_now() - t_start);
    if (turns)
        brki_log(ctx, BRK_LOG_DEBUG,
                 "analyze: the reference's walls run in %d of 180 "
                 "directions: windows keep the cells of one turn of them",
                 turns);

    for (round_no = 0; round_no < max_rounds; round_no++) {
        brki_report_round rd;
        attempt at;
        double t0 = brki_now();
        long target;
        size_t enough;
        int kept;

        if (remaining < min_cells || rep->n_parts >= max_parts)
            break;
        memset(&at, 0, sizeof at);
        at.cache = &cache;
        at.reg_time = &reg_time;
        at.reg_calls = &reg_calls;
        at.region = region;
        at.best_region = best_region;
        at.cells = cells;
        at.min_cells = min_cells;
        at.best_score = NAN;
        at.confidence = NAN;
        at.rep = rep;
        at.poses = poses;
        /* T as a whole first; when no hypothesis of that grows a region of
         * the minimum size, windows of T around its densest parts (a
         * registration of several partitions at once often locks onto
         * none; one partition alone registers well). */
        /* Windows also when T as a whole gave only a sliver of what is
         * left (the registration then locked onto a small piece while a
         * larger one waits, and partitions should come largest first), or
         * when the best region so far comes from a registration that was
         * rejected (its transform may fit by chance). */
        enough = (size_t)(SMALL_SHARE * (double)remaining);
        if (enough < min_cells)
            enough = min_cells;
        at.enough = enough;
        /* First the poses earlier registrations proposed: when one still
         * grows a region worth taking, this round needs no registration of
         * its own. Also when that registration was rejected, if the region
         * is twice that: a rejected registration of T is mostly one that
         * laid two partitions onto R in its first two hypotheses, which
         * makes its margin small, and the second is the one kept
         * (bench/README.md has the figures). */
        try_pending(ctx, mk, pend, &npend, &at);
        kept = at.best_len >= enough &&
               (!at.best_rejected || at.best_len >= KEPT_REJ * enough);
        if (!kept) {
            /* not worth taking: the round starts afresh */
            at.best_len = 0;
            at.best_rejected = 0;
            at.best_score = NAN;
            at.confidence = NAN;
            /* Once a registration of T as a whole has fallen short, later
             * rounds go to the windows straight away: T as a whole then
             * mostly falls short again, each time at the cost of two to
             * four windows (bench/README.md) */
            if (t_short) {
                brki_log(ctx, BRK_LOG_DEBUG,
                         "  T as a whole: not again, it fell short before");
            } else {
                st = try_whole_t(ctx, mk, reference, ref_weight, map, &at);
                if (st != BRK_OK)
                    goto done;
                t_short = at.best_len < enough || at.best_rejected;
            }
        }
        if (!kept) {
            st = try_windows(ctx, &sd, mk, sig, turns, reference,
                             ref_weight, map, remaining, &at);
            if (st != BRK_OK)
                goto done;
        }
        /* Still nothing but rejected registrations: once more the densest
         * window with the explained reference cells weighted down, which
         * prefers structure no partition explains yet (a small piece such
         * as a wall junction fits many places of the reference, and the
         * one it came from is the unexplained one). Not when no region
         * reaches the minimum size: that is the last round, and there
         * this registration never found one (bench/README.md). */
        if (!kept && !settled(&at) && at.windows > 0 &&
            at.best_len >= min_cells && ew > WINDOW_WEIGHT &&
            next_window(ctx, &sd, mk, 1, remaining, min_cells, cells, &nw)) {
            brki_log(ctx, BRK_LOG_DEBUG,
                     "  once more against the reference with the explained "
                     "cells weighted down");
            if (!win_weight) { /* most analyses never come here */
                win_weight = brki_malloc(&ctx->alloc, reference->width *
                                                          reference->height);
                if (!win_weight) {
                    st = brki_error(ctx, BRK_E_NO_MEMORY,
                                    "brk_analyze: out of memory");
                    goto done;
                }
                memset(win_weight, 255, reference->width * reference->height);
            }
            for (k = 0; k < nxr; k++)
                brki_mask_explain(mk, xcells + xr[k].off, xr[k].len,
                                  &xr[k].pose,
                                  ew < WINDOW_WEIGHT ? ew : WINDOW_WEIGHT,
                                  win_weight);
            nxr = 0;
            nx = 0;
            st = try_window(ctx, mk, sig, turns, reference, win_weight,
                            map, nw, at.cache, &at);
            if (st != BRK_OK)
                goto done;
        }
        /* Nothing worth a partition in the windows tried: T as a whole
         * once more before the analysis ends there (what is left may be a
         * partition that no window holds enough of). Not when no window
         * was left to try: T is then what earlier rounds left around
         * their regions. */
        if (!kept && t_short && at.registrations == 0 && at.windows > 0 &&
            at.best_len < min_cells) {
            st = try_whole_t(ctx, mk, reference, ref_weight, map, &at);
            if (st != BRK_OK)
                goto done;
        }
        /* Still nothing, after windows and T as a whole: the cells left
         * behind around the regions taken leave T (brki_drop_left_behind),
         * once for each set of partitions found, and the windows are tried
         * again on what is left. A partition that overlaps others on the
         * map comes out so where every window held more leftovers than of
         * it. */
        if (!kept && at.best_len < min_cells && at.windows > 0 &&
            rep->n_parts > dropped_at) {
            size_t n_drop;
            dropped_at = rep->n_parts;
            st = brki_drop_left_behind(ctx, mk, rep, poses, cells, &n_drop);
            if (st != BRK_OK)
                goto done;
            remaining -= n_drop;
            brki_log(ctx, BRK_LOG_DEBUG,
                     "  %zu cells left behind around the regions taken "
                     "leave T; %zu remain", n_drop, remaining);
            if (n_drop > 0) {
                st = try_windows(ctx, &sd, mk, sig, turns, reference,
                                 ref_weight, map, remaining, &at);
                if (st != BRK_OK)
                    goto done;
            }
        }
        region = at.region;
        best_region = at.best_region;
        keep_pending(pend, &npend, &at,
                     at.best_len >= take_min ? &at.best_pose : NULL);
        rd.score = at.best_score;
        rd.region_cells = (double)at.best_len;
        rd.confidence = at.confidence;
        rd.accepted = 0.0;
        /* A rejected registration is still masked: rejection often means
         * that two hypotheses score alike (the leftovers of a partition
         * found earlier against a new one), and the region decides between
         * them. The loop ends when no hypothesis grows a region of
         * take_min cells. */
        if (at.best_len < take_min) {
            rd.time = brki_now() - t0;
            brki_log(ctx, BRK_LOG_INFO,
                     "round %zu: largest consistent region %zu cells, under "
                     "the %zu a round needs (%zu registrations)",
                     round_no, at.best_len, take_min,
                     at.windows + at.registrations);
            st = brki_report_add_round(ctx, rep, &rd);
            goto resolve;
        }
        target = same_partition(rep, &at.best_pose, best_region, at.best_len,
                                map->width,
                                2.0 * brki_masker_dist_tol(mk));
        if (target < 0) {
            brki_report_part part;
            part.pose = at.best_pose;
            part.cells = 0;
            part.score = at.best_score;
            part.confidence = at.confidence;
            st = brki_report_add_part(ctx, rep, &part);
            if (st != BRK_OK)
                goto done;
            target = (long)rep->n_parts - 1;
            tent[target] = at.best_len < min_cells;
        }
        for (k = 0; k < at.best_len; k++)
            rep->labels[brki_masker_index(mk, best_region[k])] =
                (uint16_t)(target + 1);
        brki_mask_take(mk, best_region, at.best_len);
        rep->parts[target].cells += at.best_len;
        remaining -= at.best_len;
        if (ew < 255) /* at 255 (the default) nothing changes */
            brki_mask_explain(mk, best_region, at.best_len, &at.best_pose,
                              ew, ref_weight);
        /* regions are disjoint (each leaves T), so xcells holds them */
        memcpy(xcells + nx, best_region, at.best_len * sizeof *xcells);
        xr[nxr].off = nx;
        xr[nxr].len = at.best_len;
        xr[nxr].pose = at.best_pose;
        nx += at.best_len;
        nxr++;
        rd.accepted = 1.0;
        rd.time = brki_now() - t0;
        brki_log(ctx, BRK_LOG_INFO,
                 "round %zu: %zu cells at %.2f deg, (%.1f, %.1f) -> "
                 "partition %ld (%zu registrations, %.2f s)",
                 round_no, at.best_len, at.best_pose.theta * 180.0 / PI,
                 at.best_pose.tx, at.best_pose.ty, target,
                 at.windows + at.registrations,
                 rd.time);
        st = brki_report_add_round(ctx, rep, &rd);
        if (st != BRK_OK)
            goto done;
    }
resolve:
    if (st != BRK_OK)
        goto done;
    if (rep->n_parts > 1) {
        st = merge_aliases(ctx, mk, reference, map, rep, occ, n_occ, cells,
                           region, min_cells, tent, &cache);
        if (st != BRK_OK)
            goto done;
    }
    if (RECHECK && rep->n_parts > 1) {
        st = recheck_poses(ctx, mk, reference, map, rep, occ, n_occ, cells,
                           region, min_cells, &cache);
        if (st != BRK_OK)
            goto done;
    }
    if (rep->n_parts > 0) {
        st = near_parts(ctx, mk, rep, &near_bits, &near);
        if (st != BRK_OK)
            goto done;
        st = merge_alike(ctx, mk, reference, map, rep, n_occ, cells, region,
                         min_cells, near, &cache);
        if (st != BRK_OK)
            goto done;
        for (k = 0; k < rep->n_parts; k++)
            poses[k] = rep->parts[k].pose;
        st = brki_mask_resolve(ctx, mk, poses, near, rep->n_parts,
                               rep->labels);
        if (st != BRK_OK)
            goto done;
    }
    if (rep->n_parts > 0) {
        size_t n0 = rep->n_parts;
        /* after the final labelling: the pieces keep the cells that lie
         * nearer to R under their own poses (within the distance
         * tolerance both poses lay most of them onto R) */
        for (k = 0; k < n0 && rep->n_parts < max_parts; k++) {
            int added;
            st = brki_split_off(ctx, reference, map, rep, cells, region,
                                min_cells, k, near, n0, &cache, &added);
            if (st != BRK_OK)
                goto done;
        }
    }
    st = finish_labels(ctx, rep, n_occ, min_cells);
    if (st != BRK_OK)
        goto done;
    rep->time = brki_now() - t_start;
    brki_log(ctx, BRK_LOG_DEBUG,
             "analyze: %zu registrations took %.3f s of %.3f s", reg_calls,
             reg_time, rep->time);
    brki_log(ctx, BRK_LOG_INFO,
             "analyze: n_BN = %u, %zu partitions, %.1f%% unassigned, %.2f s",
             brk_report_n_bn(rep), rep->n_parts,
             100.0 * brk_report_unassigned_fraction(rep), rep->time);
done:
    brki_free(&ctx->alloc, sd.count);
    brki_free(&ctx->alloc, sd.v);
    brki_free(&ctx->alloc, sd.taken3);
    brki_free(&ctx->alloc, sd.used);
    brki_free(&ctx->alloc, sd.taken);
    brki_free(&ctx->alloc, ref_weight);
    brki_free(&ctx->alloc, win_weight);
    brki_free(&ctx->alloc, xcells);
    brki_free(&ctx->alloc, xr);
    brki_free(&ctx->alloc, region);
    brki_free(&ctx->alloc, best_region);
    brki_free(&ctx->alloc, cells);
    brki_free(&ctx->alloc, poses);
    brki_free(&ctx->alloc, tent);
    brki_free(&ctx->alloc, near_bits);
    brki_free(&ctx->alloc, (void *)near);
    brki_masker_free(mk);
    brki_sim_cache_free(&cache);
    if (st != BRK_OK) {
        brk_report_free(rep);
        return st;
    }
    brki_clear_error(ctx);
    *out = rep;
    return BRK_OK;
}
