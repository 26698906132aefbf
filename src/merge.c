/*
 * merge.c - the passes after the rounds: partitions that are one rigid
 * piece become one.
 *
 * The rounds can find one piece of the map as more than one partition:
 * where rooms are alike, a piece fits R turned by 90 or 180 degrees as
 * well as in place, and symmetric structure (a corridor turned by 180
 * degrees fits its own walls) lets a second transform explain part of a
 * partition found before. Three passes, in this order (analyze.c):
 *
 *  - brki_merge_aliases(): the cells of two small partitions (or of one
 *    whose first region was under the minimum size, a "tentative" one, and
 *    any other) are registered together; when one hypothesis lays
 *    alias_share of the cells of each onto R and the turn of each is that
 *    hypothesis' turn plus a multiple of 90 degrees, they are one
 *    partition under that pose;
 *  - brki_recheck_poses(): a small partition that an unsure registration
 *    found is registered alone, from its own cells, and takes the pose
 *    found so when that is a different turn that lays its cells onto R
 *    and fits them better by Psi_1;
 *  - brki_merge_alike(): a partition whose cells mostly (merge_share) lie
 *    on R under another partition's transform as well is the same piece;
 *    the union keeps the transform that lays more of its cells on R.
 *    A pair turned a little apart may instead be two pieces side by side
 *    (split.c): such a pair is kept apart.
 */
#include "analysis.h"
#include "pose.h"

#include <math.h>
#include <string.h>

/* Partition drop joins partition keep (brki_report_join); an->near and
 * an->tent follow (keep stays tentative only if both were). */
static void join(brki_analysis *an, size_t keep, size_t drop)
{
    size_t k, n = brki_report_n_parts(an->rep);
    an->tent[keep] = an->tent[keep] && an->tent[drop];
    for (k = drop; k + 1 < n; k++) {
        an->tent[k] = an->tent[k + 1];
        if (an->near)
            an->near[k] = an->near[k + 1];
    }
    brki_report_join(an->rep, keep, drop);
}

/* How far turn a is from turn b plus the nearest multiple of 90 degrees,
 * in degrees. */
static double off_quarter(double a, double b)
{
    double d = fmod(fabs(a - b) * 180.0 / BRKI_PI, 90.0);
    return d > 45.0 ? 90.0 - d : d;
}

/* The cells of partition i (label i + 1) into out; returns how many. */
static size_t cells_of(const brki_analysis *an, size_t i, uint32_t *out)
{
    const uint16_t *labels = brki_report_labels_of(an->rep);
    size_t k, n = 0;
    for (k = 0; k < an->n_occ; k++)
        if (labels[k] == i + 1)
            out[n++] = an->occ[k];
    return n;
}

/* Of the n cells `cells`, how many of those labelled `label` agree with R
 * under pose (*total gets how many are so labelled). */
static size_t agreeing(brki_analysis *an, const uint32_t *cells, size_t n,
                       uint16_t label, const brk_pose2 *pose, size_t *total)
{
    const uint16_t *labels = brki_report_labels_of(an->rep);
    uint32_t *scratch = an->region;
    size_t q, m = 0;
    for (q = 0; q < n; q++)
        if (labels[brki_mask_index(an->mk, cells[q])] == label)
            scratch[m++] = cells[q];
    *total = m;
    return m - brki_mask_unexplained(an->mk, pose, 1, scratch, m);
}

/* Whether partitions i and j are two aliases of one pose (into *best);
 * see the header. */
static brk_status alias_pair(brki_analysis *an, size_t i, size_t j,
                             int *have, brk_pose2 *best)
{
    const brki_tune_merge *tm = &an->tune->merge;
    const brki_report_part *pi = brki_report_part_get(an->rep, i);
    const brki_report_part *pj = brki_report_part_get(an->rep, j);
    const uint16_t *labels = brki_report_labels_of(an->rep);
    brk_registration *reg = NULL;
    brk_status st;
    size_t n = 0, ni = 0, nj = 0, nh, h, k, best_e = 0;
    int tp = tm->tent_pairs && (an->tent[i] || an->tent[j]);
    double turn_i = tm->alias_turn * (tp && an->tent[i] ? tm->tent_turn : 1.0);
    double turn_j = tm->alias_turn * (tp && an->tent[j] ? tm->tent_turn : 1.0);
    *have = 0;
    memset(best, 0, sizeof *best);
    if (!tp && (i == 0 || pi->cells >= tm->alias_small * an->min_cells ||
                pj->cells >= tm->alias_small * an->min_cells))
        return BRK_OK;
    /* two aliases of one pose are a multiple of 90 degrees apart (the
     * test below, which this spares a registration) */
    if (off_quarter(pi->pose.theta, pj->pose.theta) > 2.0 * tm->alias_turn)
        return BRK_OK;
    for (k = 0; k < an->n_occ; k++)
        if (labels[k] == i + 1 || labels[k] == j + 1)
            an->cells[n++] = an->occ[k];
    brki_log(an->ctx, BRK_LOG_DEBUG,
             "  partitions %zu and %zu registered together, %s", i, j,
             tp ? "one of them taken under the minimum size"
                : "for an alias");
    st = brki_register_cells(an, NULL, an->cells, n, NULL, 1, &reg);
    if (st == BRK_E_EMPTY)
        return BRK_OK;
    if (st != BRK_OK && st != BRK_E_REJECTED)
        return st;
    nh = brk_registration_hypothesis_count(reg);
    for (h = 0; h < (nh ? nh : 1); h++) {
        brk_pose2 pose;
        double score;
        size_t ei, ej;
        if (!brki_reg_hypothesis(reg, nh, h, &pose, &score))
            continue;
        if (off_quarter(pi->pose.theta, pose.theta) > turn_i ||
            off_quarter(pj->pose.theta, pose.theta) > turn_j)
            continue;
        ei = agreeing(an, an->cells, n, (uint16_t)(i + 1), &pose, &ni);
        ej = agreeing(an, an->cells, n, (uint16_t)(j + 1), &pose, &nj);
        if ((double)ei >= tm->alias_share * (double)ni &&
            (double)ej >= tm->alias_share * (double)nj && ei + ej > best_e) {
            best_e = ei + ej;
            *best = pose;
            *have = 1;
        }
    }
    brk_registration_free(reg);
    if (*have)
        brki_log(an->ctx, BRK_LOG_DEBUG,
                 "  partitions %zu and %zu (%zu and %zu cells) are one "
                 "under %.2f deg, (%.1f, %.1f): %zu of their cells agree",
                 i, j, ni, nj, best->theta * 180.0 / BRKI_PI, best->tx,
                 best->ty, best_e);
    return BRK_OK;
}

brk_status brki_merge_aliases(brki_analysis *an)
{
    size_t i, j;
    for (i = 0; i < brki_report_n_parts(an->rep); i++)
        for (j = i + 1; j < brki_report_n_parts(an->rep); j++) {
            brk_pose2 best;
            int have;
            brk_status st = alias_pair(an, i, j, &have, &best);
            if (st != BRK_OK)
                return st;
            if (!have)
                continue;
            brki_report_part_at(an->rep, i)->pose = best;
            join(an, i, j);
            j = i; /* i has grown: its pairs again */
        }
    return BRK_OK;
}

/* Partition i registered alone: its pose replaced when the header's tests
 * hold. */
static brk_status recheck_one(brki_analysis *an, size_t i)
{
    const brki_tune_merge *tm = &an->tune->merge;
    brki_report_part *part = brki_report_part_at(an->rep, i);
    brk_registration *reg = NULL;
    brki_sim sim;
    brki_map_part mp;
    brki_sim_terms now, then;
    brk_pose2 pose, cur = part->pose;
    double score, conf, d;
    size_t n, agree;
    brk_status st;
    int have;
    if (part->cells >= tm->recheck_small * an->min_cells ||
        part->cells >= tm->recheck_max || part->cells < an->min_cells ||
        part->confidence >= tm->recheck_conf)
        return BRK_OK;
    n = cells_of(an, i, an->cells);
    st = brki_register_cells(an, NULL, an->cells, n, NULL, 1, &reg);
    if (st == BRK_E_EMPTY || st == BRK_E_REJECTED) {
        brk_registration_free(reg);
        return BRK_OK;
    }
    if (st != BRK_OK)
        return st;
    have = brki_reg_hypothesis(reg, brk_registration_hypothesis_count(reg),
                               0, &pose, &score);
    conf = brk_registration_get(reg, BRK_REG_CONFIDENCE);
    brk_registration_free(reg);
    if (!have)
        return BRK_OK;
    d = fabs(remainder(pose.theta - cur.theta, 2.0 * BRKI_PI)) * 180.0 /
        BRKI_PI;
    if (d <= tm->recheck_deg)
        return BRK_OK;
    memcpy(an->region, an->cells, n * sizeof *an->cells);
    agree = n - brki_mask_unexplained(an->mk, &pose, 1, an->region, n);
    if ((double)agree < tm->alias_share * (double)n) {
        brki_log(an->ctx, BRK_LOG_DEBUG,
                 "  partition %zu (%zu cells) alone: %.2f deg, (%.1f, "
                 "%.1f), where %zu of them agree: not taken", i, n,
                 pose.theta * 180.0 / BRKI_PI, pose.tx, pose.ty, agree);
        return BRK_OK;
    }
    mp = brki_map_part_cells(an->cells, n, NULL, 1);
    st = brki_sim_init_cached(an->ctx, &sim, &an->cache, an->reference, NULL,
                              an->map, &mp, 1);
    if (st != BRK_OK)
        return st;
    brki_sim_eval(&sim, &cur, &now);
    brki_sim_eval(&sim, &pose, &then);
    brki_sim_free(&sim);
    brki_log(an->ctx, BRK_LOG_DEBUG,
             "  partition %zu (%zu cells) alone: %.2f deg, (%.1f, %.1f), "
             "where %zu of them agree; Psi %.6g against %.6g at %.2f deg%s",
             i, n, pose.theta * 180.0 / BRKI_PI, pose.tx, pose.ty, agree,
             then.score, now.score, cur.theta * 180.0 / BRKI_PI,
             then.score > now.score ? ": taken" : "");
    if (then.score > now.score) {
        part->pose = pose;
        part->score = score;
        part->confidence = conf;
    }
    return BRK_OK;
}

brk_status brki_recheck_poses(brki_analysis *an)
{
    size_t i;
    for (i = 1; i < brki_report_n_parts(an->rep); i++) {
        brk_status st = recheck_one(an, i);
        if (st != BRK_OK)
            return st;
    }
    return BRK_OK;
}

/* The share of the occupied cells labelled `label` that lie on R under
 * the transform whose brki_mask_near() bits are `near`. */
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

/* The next pair to merge: the smallest partition cj whose cells mostly lie
 * on R under partition ci's transform (ties: the larger share); 0 when
 * none. apart: pairs kept apart (stride x stride). */
static int next_alike(const brki_analysis *an, const uint8_t *apart,
                      size_t stride, size_t *ci, size_t *cj, double *ca)
{
    brk_report *r = an->rep;
    const uint16_t *labels = brki_report_labels_of(r);
    size_t i, j, n = brki_report_n_parts(r);
    int found = 0;
    *ca = 0.0;
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) {
            double a;
            if (i == j || apart[j * stride + i] ||
                (found && brki_report_part_get(r, j)->cells >
                              brki_report_part_get(r, *cj)->cells))
                continue;
            a = share(labels, an->n_occ, (uint16_t)(j + 1), an->near[i]);
            if (a < an->tune->merge.merge_share)
                continue;
            if (found &&
                brki_report_part_get(r, j)->cells ==
                    brki_report_part_get(r, *cj)->cells &&
                a <= *ca)
                continue;
            *cj = j;
            *ci = i;
            *ca = a;
            found = 1;
        }
    return found;
}

/* Row and column `drop` leave the matrix of pairs kept apart, after their
 * flags went to `keep` (n: partitions before the merge). */
static void apart_join(uint8_t *apart, size_t stride, size_t n, size_t keep,
                       size_t drop)
{
    size_t i, q;
    for (q = 0; q < n; q++) {
        if (q == drop)
            continue;
        apart[keep * stride + q] |= apart[drop * stride + q];
        apart[q * stride + keep] |= apart[q * stride + drop];
    }
    for (i = drop; i + 1 < n; i++)
        for (q = 0; q < stride; q++)
            apart[i * stride + q] = apart[(i + 1) * stride + q];
    for (i = 0; i < stride; i++)
        for (q = drop; q + 1 < stride; q++)
            apart[i * stride + q] = apart[i * stride + q + 1];
}

brk_status brki_merge_alike(brki_analysis *an)
{
    brk_ctx *ctx = an->ctx;
    brk_report *r = an->rep;
    size_t stride = brki_report_n_parts(r);
    uint8_t *apart = brki_calloc(&ctx->alloc, stride * stride + 1, 1);
    brk_status st = BRK_OK;
    if (!apart)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    for (;;) {
        size_t ci = 0, cj = 0, keep, drop, from;
        double ca, b, nj, ni;
        int split;
        brki_report_part *pk;
        if (!next_alike(an, apart, stride, &ci, &cj, &ca))
            break;
        st = brki_split_pair(an, ci, cj, &split);
        if (st != BRK_OK)
            break;
        if (split) {
            apart[cj * stride + ci] = apart[ci * stride + cj] = 1;
            continue;
        }
        b = share(brki_report_labels_of(r), an->n_occ, (uint16_t)(ci + 1),
                  an->near[cj]);
        nj = (double)brki_report_part_get(r, cj)->cells;
        ni = (double)brki_report_part_get(r, ci)->cells;
        keep = ci < cj ? ci : cj;
        drop = ci < cj ? cj : ci;
        /* the transform that explains the union better */
        from = ni + nj * ca < ni * b + nj ? cj : ci;
        pk = brki_report_part_at(r, keep);
        pk->pose = brki_report_part_get(r, from)->pose;
        pk->score = brki_report_part_get(r, from)->score;
        pk->confidence = brki_report_part_get(r, from)->confidence;
        an->near[keep] = an->near[from];
        join(an, keep, drop);
        apart_join(apart, stride, brki_report_n_parts(r) + 1, keep, drop);
    }
    brki_free(&ctx->alloc, apart);
    return st;
}
