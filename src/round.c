/*
 * round.c - one round of the analysis: find the largest consistent region
 * of T and make it a partition.
 *
 * A round looks at candidate poses in turn, each grown into a region of T
 * by masking (brki_mask_grow), and keeps the best region:
 *
 *   1. the poses earlier registrations proposed and no round took yet:
 *      one registration of T often lays several partitions onto R in its
 *      ranked hypotheses. When one of them still grows a region worth
 *      taking (a share small_share of T, at least the minimum size), the
 *      round registers nothing of its own;
 *   2. a registration of T as a whole against R (explained reference cells
 *      weighted down by explained_weight, never deleted: docs/design.md,
 *      decision 9). Not on maps of whole_t_max occupied cells or more, and
 *      not again once it fell short: T as a whole then mostly falls short
 *      again, at the cost of several windows;
 *   3. windows of T around its densest unexplained parts (windows.c), when
 *      T as a whole gave no region worth taking, or only a sliver, or one
 *      from a rejected registration (its transform may fit by chance);
 *   4. still only rejected registrations: the densest window once more
 *      with the explained reference cells weighted down to window_weight,
 *      which prefers structure no partition explains yet;
 *   5. nothing worth a partition in the windows: T as a whole once more;
 *   6. still nothing: the cells left behind around the regions taken leave
 *      T (brki_drop_left_behind), and the windows are tried again.
 *
 * A region beats another by size, but one from an accepted registration
 * wins over one from a rejected registration unless it is much smaller. A
 * rejected registration is still masked: rejection often means that two
 * hypotheses score alike (the leftovers of a partition found earlier
 * against a new one), and the region decides between them.
 *
 * The region taken joins the partition found earlier under the same
 * transform (one rigid piece can take more than one round when gaps cut
 * it), or becomes a new partition. A round needs tentative times the
 * minimum size: regions grow short of their partitions (growing checks
 * wall directions and stops at wide gaps), and the final labelling keeps
 * a partition only at the minimum size.
 */
#include "analysis.h"
#include "pose.h"

#include <math.h>
#include <string.h>

brk_status brki_register_cells(brki_analysis *an, const uint8_t *weight,
                               const uint32_t *cells, size_t n,
                               const uint8_t *turns, int piece,
                               brk_registration **reg)
{
    brki_map_part part = brki_map_part_cells(cells, n, turns, piece);
    return brki_register_arw_cached(an->ctx, an->reference, weight, an->map,
                                    &part, NULL, &an->cache, reg);
}

/* Notes a proposal of this round (the largest ones are kept). */
static void note_seen(const brki_analysis *an, brki_round *at,
                      const brk_pose2 *pose, double score, double confidence,
                      int rejected, size_t len)
{
    size_t k, worst = 0;
    brki_pending p;
    if (len < an->min_cells)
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
    if (d > BRKI_PI)
        d = 2.0 * BRKI_PI - d;
    return d <= BRKI_DEG && fabs(a->tx - b->tx) <= 2.0 &&
           fabs(a->ty - b->ty) <= 2.0;
}

/* How many times the best region's size a region must have to beat it:
 * an accepted registration wins over a rejected one unless it is much
 * smaller. */
static double beat_factor(int rejected, const brki_round *at)
{
    if (at->best_rejected && !rejected)
        return 0.8;
    if (!at->best_rejected && rejected)
        return 1.25;
    return 1.0;
}

/* Whether a region of len cells from a registration that was (not)
 * rejected beats the best so far. */
static int better(size_t len, int rejected, const brki_round *at)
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

/* The region just grown (an->region, len cells) becomes the round's best. */
static void take_best(brki_analysis *an, brki_round *at, size_t len,
                      const brk_pose2 *pose, double score, double confidence,
                      int rejected)
{
    uint32_t *tmp = an->region;
    an->region = an->best_region;
    an->best_region = tmp;
    at->best_len = len;
    at->best_pose = *pose;
    at->best_score = score;
    at->confidence = confidence;
    at->best_rejected = rejected;
}

brk_status brki_round_try(brki_analysis *an, brki_round *at,
                          const uint8_t *weight, size_t ncells,
                          const uint8_t *turns, int piece)
{
    brk_ctx *ctx = an->ctx;
    const brki_tune_round *tr = &an->tune->round;
    brk_registration *reg = NULL;
    double t0 = brki_now(), conf;
    brk_status st;
    size_t nh, h;
    int seconded, rejected;
    st = brki_register_cells(an, weight, an->cells, ncells, turns, piece,
                             &reg);
    an->reg_time += brki_now() - t0;
    an->reg_calls++;
    brki_log(ctx, BRK_LOG_DEBUG, "  registration of %zu cells: %.3f s%s",
             ncells, brki_now() - t0,
             st == BRK_E_REJECTED ? ", rejected" : "");
    if (st == BRK_E_EMPTY)
        return BRK_OK; /* nothing of the window takes part */
    if (st != BRK_OK && st != BRK_E_REJECTED)
        return st;
    rejected = st == BRK_E_REJECTED;
    conf = brk_registration_get(reg, BRK_REG_CONFIDENCE);
    nh = brk_registration_hypothesis_count(reg);
    seconded = 0;
    for (h = 0; h < (nh ? nh : 1); h++) {
        brk_pose2 pose;
        double score;
        size_t len;
        /* only poses refined to the end are kept for later rounds (the
         * coarser alternatives are a few degrees off, and their regions
         * are pieces of a partition, not partitions) */
        int keep = brki_reg_polished(reg, h);
        if (!brki_reg_hypothesis(reg, nh, h, &pose, &score))
            continue;
        /* A hypothesis whose agreeing cells, estimated on a sample, come
         * nowhere near what it needs to beat the best region so far is not
         * grown: its region could not win (a region is made of agreeing
         * cells), and most alternatives of a registration are such. */
        if (at->best_len > 0) {
            double need = (double)at->best_len * beat_factor(rejected, at);
            size_t est = brki_mask_estimate(an->mk, &pose,
                                            tr->estimate_stride);
            if (1.5 * (double)est + 16.0 * (double)tr->estimate_stride <
                need) {
                if (keep)
                    note_seen(an, at, &pose, score, conf, rejected, est);
                brki_log(ctx, BRK_LOG_DEBUG,
                         "  hypothesis %zu: %.2f deg, (%.1f, %.1f), score "
                         "%g, about %zu agreeing cells: not grown",
                         h, pose.theta / BRKI_DEG, pose.tx, pose.ty, score,
                         est);
                continue;
            }
        }
        len = brki_mask_grow(an->mk, &pose, an->region);
        brki_log(ctx, BRK_LOG_DEBUG,
                 "  hypothesis %zu: %.2f deg, (%.1f, %.1f), score %g, "
                 "region %zu cells",
                 h, pose.theta / BRKI_DEG, pose.tx, pose.ty, score, len);
        if (keep)
            note_seen(an, at, &pose, score, conf, rejected, len);
        if (better(len, rejected, at)) {
            if (!(at->best_len > 0 && same_pose(&pose, &at->best_pose)))
                at->agreeing = seconded = 0;
            take_best(an, at, len, &pose, score, conf, rejected);
        }
        if (!seconded && len >= at->enough && len >= tr->seconded_cells &&
            same_pose(&pose, &at->best_pose)) {
            seconded = 1;
            at->agreeing++;
        }
    }
    brk_registration_free(reg);
    return BRK_OK;
}

int brki_round_settled(const brki_analysis *an, const brki_round *at)
{
    size_t need = an->tune->round.seconded;
    if (need > 0 && at->agreeing >= need)
        return 1;
    return !at->best_rejected;
}

/* Registers T as a whole (brki_round_try) and counts it. */
static brk_status try_whole_t(brki_analysis *an, brki_round *at)
{
    const uint8_t *in_t = brki_mask_in_t(an->mk);
    size_t k, n = 0;
    for (k = 0; k < an->n_occ; k++)
        if (in_t[k])
            an->cells[n++] = an->occ[k];
    at->registrations++;
    return brki_round_try(an, at, an->ref_weight, n, NULL, 0);
}

/* Grows the poses kept from earlier rounds on what is left of T; those
 * that no longer reach the minimum size go. */
static void try_pending(brki_analysis *an, brki_round *at)
{
    size_t k, n = 0;
    for (k = 0; k < an->npend; k++) {
        brki_pending p = an->pend[k];
        size_t len;
        if (p.len < at->enough)
            continue; /* regions only shrink: not worth taking; dropped */
        len = brki_mask_grow(an->mk, &p.pose, an->region);
        brki_log(an->ctx, BRK_LOG_DEBUG,
                 "  kept pose %.2f deg, (%.1f, %.1f): region %zu cells",
                 p.pose.theta / BRKI_DEG, p.pose.tx, p.pose.ty, len);
        if (len < an->min_cells)
            continue;
        p.len = len;
        an->pend[n++] = p;
        if (better(len, p.rejected, at))
            take_best(an, at, len, &p.pose, p.score, p.confidence,
                      p.rejected);
    }
    an->npend = n;
}

/* The poses to keep after a round: the survivors and this round's
 * proposals, the largest first, none like the pose just taken (or like a
 * larger one kept). */
static void keep_pending(brki_analysis *an, const brki_round *at,
                         const brk_pose2 *taken)
{
    brki_pending all[3 * BRKI_MAX_PENDING];
    size_t n = 0, k, j, out = 0;
    for (k = 0; k < an->npend && n < 3 * BRKI_MAX_PENDING; k++)
        all[n++] = an->pend[k];
    for (k = 0; k < at->nseen && n < 3 * BRKI_MAX_PENDING; k++)
        all[n++] = at->seen[k];
    /* largest first, stable */
    for (k = 1; k < n; k++)
        for (j = k; j > 0 && all[j].len > all[j - 1].len; j--) {
            brki_pending t = all[j];
            all[j] = all[j - 1];
            all[j - 1] = t;
        }
    for (k = 0; k < n && out < BRKI_MAX_PENDING; k++) {
        int dup = taken && same_pose(&all[k].pose, taken);
        for (j = 0; j < out && !dup; j++)
            dup = same_pose(&all[k].pose, &an->pend[j].pose);
        if (!dup)
            an->pend[out++] = all[k];
    }
    an->npend = out;
}

/* Step 4: the densest window once more, with the explained reference
 * cells weighted down to window_weight (a small piece such as a wall
 * junction fits many places of the reference, and the one it came from is
 * the unexplained one). */
static brk_status try_weighted_window(brki_analysis *an, brki_round *at,
                                      size_t nw)
{
    brk_ctx *ctx = an->ctx;
    int ww = an->tune->windows.window_weight;
    size_t k, nref = an->reference->width * an->reference->height;
    brki_log(ctx, BRK_LOG_DEBUG,
             "  once more against the reference with the explained cells "
             "weighted down");
    if (!an->win_weight) { /* most analyses never come here */
        an->win_weight = brki_malloc(&ctx->alloc, nref);
        if (!an->win_weight)
            return brki_error(ctx, BRK_E_NO_MEMORY,
                              "brk_analyze: out of memory");
        memset(an->win_weight, 255, nref);
    }
    for (k = 0; k < an->nxr; k++)
        brki_mask_explain(an->mk, an->xcells + an->xr[k].off, an->xr[k].len,
                          &an->xr[k].pose,
                          (uint8_t)(an->ew < ww ? an->ew : ww),
                          an->win_weight);
    an->nxr = 0;
    an->nx = 0;
    return brki_window_try(an, at, an->win_weight, nw);
}

/* Steps 1 to 6 of the header: the round's best region into at (and
 * an->best_region). */
static brk_status search(brki_analysis *an, brki_round *at)
{
    const brki_tuning *tu = an->tune;
    brk_status st = BRK_OK;
    size_t nw;
    int kept;

    try_pending(an, at);
    /* A kept pose of a rejected registration is taken only when its
     * region is kept_rejected times what is worth taking: a rejected
     * registration of T is mostly one that laid two partitions onto R in
     * its first two hypotheses, which makes its margin small. */
    kept = at->best_len >= at->enough &&
           (!at->best_rejected ||
            at->best_len >= tu->round.kept_rejected * at->enough);
    if (kept)
        return BRK_OK;
    /* not worth taking: the round starts afresh */
    at->best_len = 0;
    at->best_rejected = 0;
    at->best_score = NAN;
    at->confidence = NAN;
    if (an->t_short) {
        brki_log(an->ctx, BRK_LOG_DEBUG,
                 "  T as a whole: not again, it fell short before");
    } else {
        st = try_whole_t(an, at);
        if (st != BRK_OK)
            return st;
        an->t_short = at->best_len < at->enough || at->best_rejected;
    }
    st = brki_windows_try(an, at);
    /* Not when no region reaches the minimum size: that is the last
     * round, and there this registration finds none. */
    if (st == BRK_OK && !brki_round_settled(an, at) && at->windows > 0 &&
        at->best_len >= an->min_cells && an->ew > tu->windows.window_weight &&
        brki_window_next(an, 1, &nw))
        st = try_weighted_window(an, at, nw);
    /* Not when no window was left to try: T is then what earlier rounds
     * left around their regions. */
    if (st == BRK_OK && an->t_short && at->registrations == 0 &&
        at->windows > 0 && at->best_len < an->min_cells)
        st = try_whole_t(an, at);
    if (st == BRK_OK && at->best_len < an->min_cells && at->windows > 0 &&
        brki_report_n_parts(an->rep) > an->dropped_at) {
        size_t n_drop;
        an->dropped_at = brki_report_n_parts(an->rep);
        st = brki_drop_left_behind(an, &n_drop);
        if (st != BRK_OK)
            return st;
        an->remaining -= n_drop;
        brki_log(an->ctx, BRK_LOG_DEBUG,
                 "  %zu cells left behind around the regions taken leave T; "
                 "%zu remain", n_drop, an->remaining);
        if (n_drop > 0)
            st = brki_windows_try(an, at);
    }
    return st;
}

/* Largest displacement, over the corners of the region's bounding box,
 * between placing it with pose a and with pose b (cells). */
static double pose_gap(const brk_pose2 *a, const brk_pose2 *b, double x0,
                       double y0, double x1, double y1)
{
    double xs[2], ys[2], worst = 0.0;
    int i, j;
    xs[0] = x0;
    xs[1] = x1;
    ys[0] = y0;
    ys[1] = y1;
    for (i = 0; i < 2; i++)
        for (j = 0; j < 2; j++) {
            double ax, ay, bx, by, d;
            brki_pose_apply(a, xs[i], ys[j], &ax, &ay);
            brki_pose_apply(b, xs[i], ys[j], &bx, &by);
            d = sqrt((ax - bx) * (ax - bx) + (ay - by) * (ay - by));
            if (d > worst)
                worst = d;
        }
    return worst;
}

/* The partition found earlier whose transform places this region where
 * `pose` does (within tol cells), or -1. */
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
    for (k = 0; k < brki_report_n_parts(r); k++) {
        double d = pose_gap(pose, &brki_report_part_get(r, k)->pose, x0, y0,
                            x1, y1);
        if (d <= best) {
            best = d;
            found = (long)k;
        }
    }
    return found;
}

/* The round's best region leaves T and joins its partition, or starts a
 * new one; *target gets the partition's index. */
static brk_status take_region(brki_analysis *an, const brki_round *at,
                              long *target)
{
    brk_report *rep = an->rep;
    uint16_t *labels = brki_report_labels_of(rep);
    const uint32_t *region = an->best_region;
    size_t k, len = at->best_len;
    brk_status st;
    *target = same_partition(rep, &at->best_pose, region, len,
                             an->map->width,
                             2.0 * brki_mask_dist_tol(an->mk));
    if (*target < 0) {
        brki_report_part part;
        part.pose = at->best_pose;
        part.cells = 0;
        part.score = at->best_score;
        part.confidence = at->confidence;
        part.conflict = part.chance = NAN;
        st = brki_report_add_part(an->ctx, rep, &part);
        if (st != BRK_OK)
            return st;
        *target = (long)brki_report_n_parts(rep) - 1;
        an->tent[*target] = len < an->min_cells;
    }
    for (k = 0; k < len; k++)
        labels[brki_mask_index(an->mk, region[k])] =
            (uint16_t)(*target + 1);
    brki_mask_take(an->mk, region, len);
    brki_report_part_at(rep, (size_t)*target)->cells += len;
    an->remaining -= len;
    if (an->ew < 255) /* at 255 (the default) nothing changes */
        brki_mask_explain(an->mk, region, len, &at->best_pose, an->ew,
                          an->ref_weight);
    /* regions are disjoint (each leaves T), so xcells holds them all */
    memcpy(an->xcells + an->nx, region, len * sizeof *an->xcells);
    an->xr[an->nxr].off = an->nx;
    an->xr[an->nxr].len = len;
    an->xr[an->nxr].pose = at->best_pose;
    an->nx += len;
    an->nxr++;
    return BRK_OK;
}

brk_status brki_round_run(brki_analysis *an, size_t round_no, int *more)
{
    brki_round at;
    brki_report_round rd;
    double t0 = brki_now();
    size_t enough;
    long target;
    brk_status st;

    *more = 0;
    memset(&at, 0, sizeof at);
    at.best_score = NAN;
    at.confidence = NAN;
    enough = (size_t)(an->tune->round.small_share * (double)an->remaining);
    at.enough = enough < an->min_cells ? an->min_cells : enough;
    st = search(an, &at);
    if (st != BRK_OK)
        return st;
    keep_pending(an, &at, at.best_len >= an->take_min ? &at.best_pose : NULL);
    rd.score = at.best_score;
    rd.region_cells = (double)at.best_len;
    rd.confidence = at.confidence;
    rd.accepted = 0.0;
    if (at.best_len < an->take_min) {
        rd.time = brki_now() - t0;
        brki_log(an->ctx, BRK_LOG_INFO,
                 "round %zu: largest consistent region %zu cells, under the "
                 "%zu a round needs (%zu registrations)",
                 round_no, at.best_len, an->take_min,
                 at.windows + at.registrations);
        return brki_report_add_round(an->ctx, an->rep, &rd);
    }
    st = take_region(an, &at, &target);
    if (st != BRK_OK)
        return st;
    rd.accepted = 1.0;
    rd.time = brki_now() - t0;
    brki_log(an->ctx, BRK_LOG_INFO,
             "round %zu: %zu cells at %.2f deg, (%.1f, %.1f) -> partition %ld "
             "(%zu registrations, %.2f s)",
             round_no, at.best_len, at.best_pose.theta / BRKI_DEG,
             at.best_pose.tx, at.best_pose.ty, target,
             at.windows + at.registrations, rd.time);
    *more = 1;
    return brki_report_add_round(an->ctx, an->rep, &rd);
}
