/*
 * analyze.c - brk_analyze(): Birk's Algorithm 1, register -> mask -> count.
 *
 *   T = L^M
 *   repeat
 *     register T against R      (brk_register_arw_masked: map_mask = T,
 *                                ref_weight: explained reference cells
 *                                down-weighted by explained_weight, never
 *                                deleted, DESIGN decision 9)
 *     mask: grow the cells of T that agree with R under the transform into
 *           the largest consistent region (mask.c); of the registration's
 *           ranked hypotheses the one with the largest region is taken
 *     the region leaves T and becomes partition k (or joins the partition
 *     found earlier under the same transform: one rigid piece may take
 *     more than one round when it is cut by gaps)
 *   until the region is smaller than the minimum partition size, the
 *   registration is rejected, or max_partitions are found.
 *
 * Afterwards cells that lie on R under two partitions' transforms are
 * labelled by connectivity (brki_mask_resolve), partitions that fall under
 * the minimum size are dissolved, and whatever is left is "unassigned".
 */
#include "analyze_internal.h"

#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846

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
                                const uint32_t *occ, size_t n_occ,
                                size_t min_cells)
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
        uint16_t l = r->labels[occ[k]];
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
        uint16_t *l = &r->labels[occ[k]];
        if (*l != BRK_LABEL_UNASSIGNED && *l >= 1)
            *l = map_to[*l - 1];
        if (*l == BRK_LABEL_UNASSIGNED)
            r->unassigned++;
    }
    brki_free(&ctx->alloc, count);
    brki_free(&ctx->alloc, map_to);
    return BRK_OK;
}

brk_status brk_analyze(brk_ctx *ctx, const brk_grid *reference,
                       const brk_grid *map, brk_report **out)
{
    brk_status st;
    brki_masker *mk = NULL;
    brk_report *rep = NULL;
    brk_registration *reg = NULL;
    uint8_t *tmask = NULL, *ref_weight = NULL;
    uint32_t *region = NULL, *best_region = NULL;
    brk_pose2 *poses = NULL;
    const uint32_t *occ;
    size_t n_occ, n_ref, remaining, min_cells, k;
    size_t max_parts, max_rounds, round_no;
    double t_start, rr, mr, minfrac;
    uint8_t ew;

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
    st = brki_report_new(ctx, map->width, map->height, &rep);
    if (st != BRK_OK)
        goto done;
    rep->occupied = n_occ;
    rep->resolution = mr > 0.0 ? mr : rr;
    tmask = brki_calloc(&ctx->alloc, map->width * map->height, 1);
    ref_weight = brki_malloc(&ctx->alloc, reference->width * reference->height);
    region = brki_alloc_n(&ctx->alloc, n_occ, sizeof *region);
    best_region = brki_alloc_n(&ctx->alloc, n_occ, sizeof *best_region);
    max_parts = (size_t)brki_param(ctx, BRKI_P_MAX_PARTITIONS);
    poses = brki_alloc_n(&ctx->alloc, max_parts, sizeof *poses);
    if (!tmask || !ref_weight || !region || !best_region || !poses) {
        st = brki_error(ctx, BRK_E_NO_MEMORY,
                        "brk_analyze: out of memory for a %zu x %zu map",
                        map->width, map->height);
        goto done;
    }
    memset(ref_weight, 255, reference->width * reference->height);
    for (k = 0; k < n_occ; k++) {
        rep->labels[occ[k]] = BRKI_LABEL_REMAINING;
        tmask[occ[k]] = 1;
    }
    minfrac = ceil(brki_param(ctx, BRKI_P_MIN_PARTITION) * (double)n_occ);
    min_cells = (size_t)brki_param(ctx, BRKI_P_MIN_PARTITION_CELLS);
    if (minfrac > (double)min_cells)
        min_cells = (size_t)minfrac;
    ew = (uint8_t)floor(brki_param(ctx, BRKI_P_EXPLAINED_WEIGHT) * 255.0 +
                        0.5);
    max_rounds = 2 * max_parts + 8;
    remaining = n_occ;
    brki_log(ctx, BRK_LOG_INFO,
             "analyze: %zu occupied cells, partitions of at least %zu "
             "cells; mask within %d cells, gaps up to %d",
             n_occ, min_cells, brki_masker_dist_tol(mk), brki_masker_gap(mk));

    for (round_no = 0; round_no < max_rounds; round_no++) {
        brki_report_round rd;
        brk_pose2 pose, best_pose;
        double score, best_score = NAN, t0 = brki_now();
        size_t nh, h, best_len = 0;
        long target;
        int rejected;
        uint32_t *tmp;

        if (remaining < min_cells || rep->n_parts >= max_parts)
            break;
        st = brk_register_arw_masked(ctx, reference, ref_weight, map, tmask,
                                     NULL, &reg);
        if (st != BRK_OK && st != BRK_E_REJECTED)
            goto done;
        rejected = st == BRK_E_REJECTED;
        st = BRK_OK;
        nh = brk_registration_hypothesis_count(reg);
        brk_registration_pose(reg, &best_pose);
        if (nh == 0) {
            best_len = brki_mask_grow(mk, rep->labels, &best_pose, best_region);
            best_score = brk_registration_get(reg, BRK_REG_SCORE);
        }
        for (h = 0; h < nh; h++) {
            size_t len;
            if (brk_registration_hypothesis(reg, h, &pose, &score) != BRK_OK)
                continue;
            len = brki_mask_grow(mk, rep->labels, &pose, region);
            if (len > best_len) {
                best_len = len;
                best_pose = pose;
                best_score = score;
                tmp = region;
                region = best_region;
                best_region = tmp;
            }
        }
        rd.score = best_score;
        rd.region_cells = (double)best_len;
        rd.confidence = brk_registration_get(reg, BRK_REG_CONFIDENCE);
        rd.accepted = 0.0;
        if (rejected || best_len < min_cells) {
            rd.time = brki_now() - t0;
            brki_log(ctx, BRK_LOG_INFO,
                     "round %zu: %s (largest consistent region %zu cells)",
                     round_no,
                     rejected ? brk_registration_reason(reg)
                              : "region under the minimum partition size",
                     best_len);
            brk_registration_free(reg);
            reg = NULL;
            st = brki_report_add_round(ctx, rep, &rd);
            goto resolve;
        }
        target = same_partition(rep, &best_pose, best_region, best_len,
                                map->width,
                                2.0 * brki_masker_dist_tol(mk));
        if (target < 0) {
            brki_report_part part;
            part.pose = best_pose;
            part.cells = 0;
            part.score = best_score;
            part.confidence = rd.confidence;
            st = brki_report_add_part(ctx, rep, &part);
            if (st != BRK_OK)
                goto done;
            target = (long)rep->n_parts - 1;
        }
        for (k = 0; k < best_len; k++) {
            rep->labels[best_region[k]] = (uint16_t)(target + 1);
            tmask[best_region[k]] = 0;
        }
        rep->parts[target].cells += best_len;
        remaining -= best_len;
        brki_mask_explain(mk, best_region, best_len, &best_pose, ew,
                          ref_weight);
        rd.accepted = 1.0;
        rd.time = brki_now() - t0;
        brki_log(ctx, BRK_LOG_INFO,
                 "round %zu: %zu cells at %.2f deg, (%.1f, %.1f) -> "
                 "partition %ld (%.2f s)",
                 round_no, best_len, best_pose.theta * 180.0 / PI,
                 best_pose.tx, best_pose.ty, target, rd.time);
        brk_registration_free(reg);
        reg = NULL;
        st = brki_report_add_round(ctx, rep, &rd);
        if (st != BRK_OK)
            goto done;
    }
resolve:
    if (st != BRK_OK)
        goto done;
    for (k = 0; k < rep->n_parts; k++)
        poses[k] = rep->parts[k].pose;
    st = brki_mask_resolve(ctx, mk, poses, rep->n_parts, rep->labels);
    if (st != BRK_OK)
        goto done;
    st = finish_labels(ctx, rep, occ, n_occ, min_cells);
    if (st != BRK_OK)
        goto done;
    rep->time = brki_now() - t_start;
    brki_log(ctx, BRK_LOG_INFO,
             "analyze: n_BN = %u, %zu partitions, %.1f%% unassigned, %.2f s",
             brk_report_n_bn(rep), rep->n_parts,
             100.0 * brk_report_unassigned_fraction(rep), rep->time);
done:
    brk_registration_free(reg);
    brki_free(&ctx->alloc, tmask);
    brki_free(&ctx->alloc, ref_weight);
    brki_free(&ctx->alloc, region);
    brki_free(&ctx->alloc, best_region);
    brki_free(&ctx->alloc, poses);
    brki_masker_free(mk);
    if (st != BRK_OK) {
        brk_report_free(rep);
        return st;
    }
    brki_clear_error(ctx);
    *out = rep;
    return BRK_OK;
}
