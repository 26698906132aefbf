/*
 * windows.c - windows of T: where a round looks when T as a whole does
 * not register well.
 *
 * A registration of several partitions at once often locks onto none of
 * them, while one partition alone registers well. So a round also
 * registers windows of T: squares of blocks of the map (seed_block cells a
 * side) grown around the block with the most cells of T near it, until
 * they hold 1/window_share of T (at least two minimum sizes). Seeds go
 * where T is dense and little has been explained yet: the cells that
 * earlier rounds left behind around their regions are not the place to
 * look for a new partition, and a window most of whose T lies in blocks
 * where partitions found so far dominate is skipped.
 *
 * A window's cells are narrowed before they are registered:
 *  - when partitions have been found, to the cells that lie on R under
 *    none of their transforms, if at least unexplained_min minimum sizes
 *    and unexplained_floor cells are left (a window of a partition a few
 *    degrees from a found one would otherwise lose its cells to the
 *    test);
 *  - when R's walls run in few directions (brki_window_turns), to the
 *    cells of one turn of them (brki_window_one_turn), and the
 *    registration then tries only that turn and its equals by R's
 *    symmetry: where partitions overlap on the map their walls run in
 *    different directions, so the window then holds mostly one partition.
 *
 * When windows and T as a whole find nothing, the cells left behind around
 * the regions taken leave T (brki_drop_left_behind) and windows are tried
 * again on what is left.
 */
#include "analysis.h"

#include <string.h>

brk_status brki_seeder_init(brk_ctx *ctx, brki_seeder *sd, size_t width,
                            size_t height, size_t block)
{
    size_t n;
    sd->bw = (width + block - 1) / block;
    sd->bh = (height + block - 1) / block;
    n = sd->bw * sd->bh;
    sd->count = brki_alloc_n(&ctx->alloc, n, sizeof *sd->count);
    sd->taken = brki_alloc_n(&ctx->alloc, n, sizeof *sd->taken);
    sd->used = brki_malloc(&ctx->alloc, n);
    sd->v = brki_alloc_n(&ctx->alloc, n, sizeof *sd->v);
    sd->taken3 = brki_alloc_n(&ctx->alloc, n, sizeof *sd->taken3);
    if (!sd->count || !sd->taken || !sd->used || !sd->v || !sd->taken3)
        return BRK_E_NO_MEMORY;
    return BRK_OK;
}

void brki_seeder_free(brk_ctx *ctx, brki_seeder *sd)
{
    brki_free(&ctx->alloc, sd->count);
    brki_free(&ctx->alloc, sd->v);
    brki_free(&ctx->alloc, sd->taken3);
    brki_free(&ctx->alloc, sd->used);
    brki_free(&ctx->alloc, sd->taken);
    memset(sd, 0, sizeof *sd);
}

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
static size_t ring_sum(const brki_seeder *sd, long bx, long by, long r)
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
static size_t dominant_sum(const brki_seeder *sd, long x0, long y0, long x1,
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

/* The block counts of T and of the partitions found, at a round's first
 * window. */
static void count_blocks(brki_analysis *an)
{
    brki_seeder *sd = &an->sd;
    const uint32_t *ox, *oy;
    const uint8_t *in_t = brki_mask_in_t(an->mk);
    size_t k, b, block = an->tune->windows.seed_block;
    brki_mask_coords(an->mk, &ox, &oy);
    memset(sd->count, 0, sd->bw * sd->bh * sizeof *sd->count);
    memset(sd->taken, 0, sd->bw * sd->bh * sizeof *sd->taken);
    memset(sd->used, 0, sd->bw * sd->bh);
    for (k = 0; k < an->n_occ; k++) {
        size_t bk = (oy[k] / block) * sd->bw + ox[k] / block;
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

int brki_window_next(brki_analysis *an, int first, size_t *n)
{
    const brki_tune_windows *tw = &an->tune->windows;
    brki_seeder *sd = &an->sd;
    const uint32_t *ox, *oy;
    const uint8_t *in_t = brki_mask_in_t(an->mk);
    size_t k, b, best, bestv, target, sum = 0, min_cells = an->min_cells;
    size_t block = tw->seed_block, remaining = an->remaining;
    long bx, by, r, x, y, x0, y0, x1, y1;
    brki_mask_coords(an->mk, &ox, &oy);
    if (first)
        count_blocks(an);
    target = remaining / tw->window_share > 2 * min_cells
                 ? remaining / tw->window_share
                 : 2 * min_cells;
    for (;;) {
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
        if (best == (size_t)-1 || bestv < tw->seed_min)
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
        if (sum >= min_cells &&
            dominant_sum(sd, x0, y0, x1, y1) >= min_cells)
            break;
    }
    brki_log(an->ctx, BRK_LOG_DEBUG,
             "  window (%ld, %ld) - (%ld, %ld): %zu cells of T",
             x0 * (long)block, y0 * (long)block, (x1 + 1) * (long)block - 1,
             (y1 + 1) * (long)block - 1, sum);
    *n = 0;
    for (k = 0; k < an->n_occ; k++) {
        long cx = (long)(ox[k] / block), cy = (long)(oy[k] / block);
        if (in_t[k] && cx >= x0 && cx <= x1 && cy >= y0 && cy <= y1)
            an->cells[(*n)++] = an->occ[k];
    }
    return 1;
}

int brki_window_turns(const brki_tune_windows *tw, const size_t *rhist,
                      uint8_t *sig)
{
    size_t sm[180], most = 0;
    int d, e, on = 0;
    for (d = 0; d < 180; d++) {
        sm[d] = 0;
        for (e = -tw->dir_half; e <= tw->dir_half; e++)
            sm[d] += rhist[(d + e + 180) % 180];
        if (sm[d] > most)
            most = sm[d];
    }
    for (d = 0; d < 180; d++) {
        sig[d] = most > 0 && (double)sm[d] >= tw->dir_sig * (double)most;
        on += sig[d];
    }
    if (on > tw->dir_sig_max || !tw->dir_filter) {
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

size_t brki_window_one_turn(const brki_tune_windows *tw,
                            const brki_masker *mk, const uint8_t *sig,
                            uint32_t *cells, size_t n, size_t min_cells,
                            uint8_t *turns)
{
    size_t hist[180], on_t[180], k, j, m = 0, best = 0, none = 0, n_occ;
    const uint32_t *occ;
    const uint8_t *odir = brki_mask_directions(mk);
    int d, t, turn = 0;
    n_occ = brki_mask_occupied(mk, &occ);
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
    if (turns && tw->turn_filter && n >= tw->turn_min_cells) {
        /* the turns that lay about as many cells onto R's directions:
         * the one found and its equals by R's symmetry */
        memset(turns, 0, 180);
        for (t = 0; t < 180; t++)
            if ((double)on_t[t] >= tw->turn_keep * (double)best)
                for (d = -tw->turn_margin; d <= tw->turn_margin; d++)
                    turns[(t + d + 180) % 180] = 1;
    }
    for (k = 0, j = 0; k < n; k++) {
        unsigned dir = walk_direction(occ, odir, n_occ, &j, cells[k]);
        if (dir >= 180 || sig[(dir + (unsigned)turn) % 180])
            cells[m++] = cells[k];
    }
    return m;
}

/* The poses of the partitions found so far into an->poses; returns how
 * many. */
static size_t part_poses(brki_analysis *an)
{
    size_t j, n = brki_report_n_parts(an->rep);
    for (j = 0; j < n; j++)
        an->poses[j] = brki_report_part_get(an->rep, j)->pose;
    return n;
}

brk_status brki_drop_left_behind(brki_analysis *an, size_t *n)
{
    brk_ctx *ctx = an->ctx;
    uint16_t *labels = brki_report_labels_of(an->rep);
    const uint8_t *in_t = brki_mask_in_t(an->mk);
    uint64_t *bits = NULL;
    const uint64_t **near = NULL;
    uint16_t *save = brki_alloc_n(&ctx->alloc, an->n_occ, sizeof *save);
    size_t k, np = part_poses(an);
    brk_status st;
    *n = 0;
    st = brki_mask_near_all(ctx, an->mk, an->poses, np, &bits, &near);
    if (st == BRK_OK && !save)
        st = brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    if (st == BRK_OK) {
        memcpy(save, labels, an->n_occ * sizeof *save);
        st = brki_mask_resolve(ctx, an->mk, an->poses, near, np, labels);
        for (k = 0; k < an->n_occ; k++) {
            if (st == BRK_OK && save[k] == BRKI_LABEL_REMAINING && in_t[k] &&
                labels[k] != BRKI_LABEL_REMAINING)
                an->cells[(*n)++] = an->occ[k];
            labels[k] = save[k];
        }
        if (st == BRK_OK)
            brki_mask_take(an->mk, an->cells, *n);
    }
    brki_free(&ctx->alloc, bits);
    brki_free(&ctx->alloc, (void *)near);
    brki_free(&ctx->alloc, save);
    return st;
}

/* The n cells of an->cells less those that lie on R under the transform
 * of a partition found so far (brki_mask_unexplained): the cells an
 * earlier round left behind around its region, which belong to a
 * partition already found while the window looks for a new one. Returns
 * the new count. */
static size_t unexplained_only(brki_analysis *an, size_t n)
{
    const brki_tune_windows *tw = &an->tune->windows;
    uint32_t *keep = an->region; /* scratch: regions are grown afresh */
    size_t m, np = part_poses(an);
    memcpy(keep, an->cells, n * sizeof *keep);
    m = brki_mask_unexplained(an->mk, an->poses, np, keep, n);
    if (m < tw->unexplained_min * an->min_cells || m < tw->unexplained_floor ||
        m == n)
        return n;
    brki_log(an->ctx, BRK_LOG_DEBUG,
             "  window: %zu of its %zu cells lie on R under no partition "
             "found; those are registered", m, n);
    memcpy(an->cells, keep, m * sizeof *keep);
    return m;
}

brk_status brki_window_try(brki_analysis *an, brki_round *at,
                           const uint8_t *weight, size_t n)
{
    uint8_t turns[180];
    brk_status st;
    if (brki_report_n_parts(an->rep) > 0)
        n = unexplained_only(an, n);
    if (an->turns)
        n = brki_window_one_turn(&an->tune->windows, an->mk, an->sig,
                                 an->cells, n, an->min_cells, turns);
    st = brki_round_try(an, at, weight, n, an->turns ? turns : NULL, 1);
    if (st == BRK_OK)
        at->windows++;
    return st;
}

brk_status brki_windows_try(brki_analysis *an, brki_round *at)
{
    size_t w, nw;
    for (w = 0; w < an->tune->windows.max_windows &&
                (at->best_len < at->enough || !brki_round_settled(an, at));
         w++) {
        brk_status st;
        if (!brki_window_next(an, w == 0, &nw))
            break;
        st = brki_window_try(an, at, an->ref_weight, nw);
        if (st != BRK_OK)
            return st;
        if (at->best_rejected && brki_round_settled(an, at))
            brki_log(an->ctx, BRK_LOG_DEBUG,
                     "  %zu registrations agree on the best region's pose, "
                     "though rejected: settled", at->agreeing);
    }
    return BRK_OK;
}
