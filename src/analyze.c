/*
 * analyze.c - brk_analyze(): Birk's Algorithm 1, register -> mask -> count.
 *
 *   T = L^M (every occupied map cell)
 *   repeat                                       (a round: round.c)
 *     register T, or windows of it (windows.c), against R
 *     mask: grow the cells of T that agree with R under the transform into
 *           the largest consistent region (mask.c)
 *     the region leaves T and becomes partition k, or joins the partition
 *     found earlier under the same transform
 *   until no region of the size a round needs is left, or max_partitions
 *   are found
 *
 * Then, in this order: partitions that are pieces of one under aliases of
 * its pose are joined, small partitions are placed again from their own
 * cells, partitions found twice are merged (merge.c; pairs turned a little
 * apart are tested as two pieces, split.c), cells that lie on R under
 * several partitions' transforms are labelled by connectivity
 * (brki_mask_resolve), a partition holding a second piece turned a little
 * from its own gives it up (split.c), and partitions that fall under the
 * minimum size are dissolved; whatever is left is "unassigned".
 *
 * The run state of all stages is one brki_analysis (analysis.h), made by
 * analysis_init() and freed by analysis_free() whatever happened.
 */
#include "analysis.h"

#include <math.h>
#include <string.h>

/* The arguments, before anything is allocated. */
static brk_status check_inputs(brk_ctx *ctx, const brk_grid *reference,
                               const brk_grid *map)
{
    brk_status st;
    if (!reference || !map)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_analyze: %s is NULL",
                          reference ? "map" : "reference");
    st = brki_check_resolutions(ctx, "brk_analyze", reference, map);
    if (st != BRK_OK)
        return st;
    if (brk_grid_count(reference, BRK_CELL_OCCUPIED) == 0)
        return brki_error(ctx, BRK_E_EMPTY,
                          "brk_analyze: the reference has no occupied cell");
    if (brk_grid_count(map, BRK_CELL_OCCUPIED) == 0)
        return brki_error(ctx, BRK_E_EMPTY,
                          "brk_analyze: the map has no occupied cell");
    if (map->width * map->height > (size_t)UINT32_MAX)
        return brki_error(ctx, BRK_E_TOO_LARGE,
                          "brk_analyze: a %zu x %zu map is too large",
                          map->width, map->height);
    return BRK_OK;
}

/* The minimum partition size in cells: min_partition of #L^M, at least
 * min_partition_cells. */
static size_t min_partition(const brk_ctx *ctx, size_t n_occ)
{
    double frac = ceil(brki_param(ctx, BRKI_P_MIN_PARTITION) * (double)n_occ);
    size_t cells = (size_t)brki_param(ctx, BRKI_P_MIN_PARTITION_CELLS);
    return frac > (double)cells ? (size_t)frac : cells;
}

static void analysis_free(brki_analysis *an)
{
    brk_ctx *ctx = an->ctx;
    brki_seeder_free(ctx, &an->sd);
    brki_free(&ctx->alloc, an->ref_weight);
    brki_free(&ctx->alloc, an->win_weight);
    brki_free(&ctx->alloc, an->xcells);
    brki_free(&ctx->alloc, an->xr);
    brki_free(&ctx->alloc, an->region);
    brki_free(&ctx->alloc, an->best_region);
    brki_free(&ctx->alloc, an->cells);
    brki_free(&ctx->alloc, an->poses);
    brki_free(&ctx->alloc, an->tent);
    brki_free(&ctx->alloc, an->near_bits);
    brki_free(&ctx->alloc, (void *)an->near);
    brki_significance_free(an);
    brki_mask_free(an->mk);
    brki_sim_cache_free(&an->cache);
    brk_report_free(an->rep);
    memset(an, 0, sizeof *an);
}

/* The run state: the masker, an empty report, the scratch memory. */
static brk_status analysis_init(brki_analysis *an, brk_ctx *ctx,
                                const brk_grid *reference,
                                const brk_grid *map)
{
    size_t nref = reference->width * reference->height, n;
    double res = brk_grid_pair_resolution(reference, map);
    brk_status st;
    memset(an, 0, sizeof *an);
    an->ctx = ctx;
    an->tune = &ctx->tuning;
    an->reference = reference;
    an->map = map;
    an->t_start = brki_now();
    st = brki_mask_new(ctx, reference, map,
                         brki_param(ctx, BRKI_P_MASK_DIST),
                         brki_param(ctx, BRKI_P_DIRECTION_TOL), &an->mk);
    if (st != BRK_OK)
        return st;
    n = an->n_occ = brki_mask_occupied(an->mk, &an->occ);
    an->turns = brki_window_turns(&an->tune->windows,
                                  brki_mask_ref_directions(an->mk), an->sig);
    st = brki_report_new(ctx, map->width, map->height, an->occ, n, res,
                         &an->rep);
    if (st != BRK_OK)
        return st;
    an->min_cells = min_partition(ctx, n);
    an->take_min = (size_t)ceil(an->tune->round.tentative *
                                (double)an->min_cells);
    an->remaining = n;
    an->t_short = n >= an->tune->round.whole_t_max;
    an->max_parts = (size_t)brki_param(ctx, BRKI_P_MAX_PARTITIONS);
    an->max_rounds = 2 * an->max_parts + 8;
    an->ew = (uint8_t)floor(brki_param(ctx, BRKI_P_EXPLAINED_WEIGHT) * 255.0 +
                            0.5);
    /* Weights of 255 everywhere register as no weights (similarity.c),
     * except under a dist_max below 2: then none are made, which spares
     * the registrations a copy and a comparison of a byte a cell. */
    if (an->ew < 255 || brki_param(ctx, BRKI_P_DIST_MAX) < 2.0) {
        an->ref_weight = brki_malloc(&ctx->alloc, nref);
        if (an->ref_weight)
            memset(an->ref_weight, 255, nref);
        else
            st = BRK_E_NO_MEMORY;
    }
    an->region = brki_alloc_n(&ctx->alloc, n, sizeof *an->region);
    an->best_region = brki_alloc_n(&ctx->alloc, n, sizeof *an->best_region);
    an->cells = brki_alloc_n(&ctx->alloc, n, sizeof *an->cells);
    an->xcells = brki_alloc_n(&ctx->alloc, n, sizeof *an->xcells);
    an->poses = brki_alloc_n(&ctx->alloc, an->max_parts, sizeof *an->poses);
    an->tent = brki_calloc(&ctx->alloc, an->max_parts, 1);
    an->xr = brki_alloc_n(&ctx->alloc, an->max_rounds, sizeof *an->xr);
    if (brki_seeder_init(ctx, &an->sd, map->width, map->height,
                         an->tune->windows.seed_block) != BRK_OK ||
        st != BRK_OK || !an->region || !an->best_region || !an->cells ||
        !an->xcells || !an->poses || !an->tent || !an->xr)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_analyze: out of memory for a %zu x %zu map",
                          map->width, map->height);
    brki_log(ctx, BRK_LOG_INFO,
             "analyze: %zu occupied cells, partitions of at least %zu "
             "cells (regions of %zu); mask within %d cells, gaps up to %d",
             n, an->min_cells, an->take_min, brki_mask_dist_tol(an->mk),
             brki_mask_gap(an->mk));
    if (an->turns)
        brki_log(ctx, BRK_LOG_DEBUG,
                 "analyze: the reference's walls run in %d of 180 "
                 "directions: windows keep the cells of one turn of them",
                 an->turns);
    return BRK_OK;
}

/* The final labelling: every occupied cell to the partition whose cells
 * reach it first through cells that agree (brki_mask_resolve). */
static brk_status resolve(brki_analysis *an)
{
    size_t k, n = brki_report_n_parts(an->rep);
    for (k = 0; k < n; k++)
        an->poses[k] = brki_report_part_get(an->rep, k)->pose;
    return brki_mask_resolve(an->ctx, an->mk, an->poses, an->near, n,
                             brki_report_labels_of(an->rep));
}

/* The passes after the rounds, in the order of the header. */
static brk_status after_rounds(brki_analysis *an)
{
    const brki_tune_merge *tm = &an->tune->merge;
    brk_status st = BRK_OK;
    size_t k, n0;
    if (tm->aliases && brki_report_n_parts(an->rep) > 1)
        st = brki_merge_aliases(an);
    if (st == BRK_OK && tm->recheck && brki_report_n_parts(an->rep) > 1)
        st = brki_recheck_poses(an);
    if (st != BRK_OK || brki_report_n_parts(an->rep) == 0)
        return st;
    for (k = 0; k < brki_report_n_parts(an->rep); k++)
        an->poses[k] = brki_report_part_get(an->rep, k)->pose;
    st = brki_mask_near_all(an->ctx, an->mk, an->poses,
                            brki_report_n_parts(an->rep), &an->near_bits,
                            &an->near);
    if (st == BRK_OK)
        st = brki_merge_alike(an);
    if (st == BRK_OK)
        st = resolve(an);
    /* after the final labelling: the pieces keep the cells that lie nearer
     * to R under their own poses */
    n0 = brki_report_n_parts(an->rep);
    for (k = 0; st == BRK_OK && k < n0 &&
                brki_report_n_parts(an->rep) < an->max_parts;
         k++) {
        int added;
        st = brki_split_off(an, k, n0, &added);
    }
    return st;
}

/* The rounds, until one finds no region worth taking, max_partitions are
 * found, or stop_after new partitions in a row fail the significance test
 * (what is left then matches the reference by chance at best). */
static brk_status rounds(brki_analysis *an)
{
    size_t round_no, stop = an->tune->sig.stop_after;
    brk_status st = BRK_OK;
    int more = 1;
    for (round_no = 0; st == BRK_OK && more && round_no < an->max_rounds;
         round_no++) {
        size_t before = brki_report_n_parts(an->rep);
        int pass = 1;
        if (an->remaining < an->min_cells || before >= an->max_parts)
            break;
        st = brki_round_run(an, round_no, &more);
        if (st != BRK_OK || stop == 0 ||
            brki_report_n_parts(an->rep) == before)
            continue;
        st = brki_significance_one(an, before, &pass);
        an->failed_in_row = pass ? 0 : an->failed_in_row + 1;
        if (an->failed_in_row >= stop) {
            brki_log(an->ctx, BRK_LOG_INFO,
                     "round %zu: %zu new partitions in a row fail the "
                     "significance test: the rounds end", round_no,
                     an->failed_in_row);
            break;
        }
    }
    return st;
}

/* The analysis of map against reference, both checked, into a finished
 * report. */
static brk_status analyze_rigid(brk_ctx *ctx, const brk_grid *reference,
                                const brk_grid *map, brk_report **out)
{
    brki_analysis an;
    brk_status st = analysis_init(&an, ctx, reference, map);
    if (st == BRK_OK)
        st = rounds(&an);
    if (st == BRK_OK)
        st = after_rounds(&an);
    if (st == BRK_OK)
        st = brki_significance(&an);
    if (st == BRK_OK)
        st = brki_report_finish(ctx, an.rep, an.min_cells,
                                brki_param(ctx, BRKI_P_MIN_EXPLAINED),
                                brki_now() - an.t_start);
    if (st == BRK_OK) {
        brki_log(ctx, BRK_LOG_DEBUG,
                 "analyze: %zu registrations took %.3f s of %.3f s",
                 an.reg_calls, an.reg_time, brk_report_time(an.rep));
        brki_log(ctx, BRK_LOG_INFO,
                 "analyze: n_BN = %u, %zu partitions, %.1f%% unassigned, "
                 "%.2f s",
                 brk_report_n_bn(an.rep), brki_report_n_parts(an.rep),
                 100.0 * brk_report_unassigned_fraction(an.rep),
                 brk_report_time(an.rep));
        *out = an.rep;
        an.rep = NULL;
    }
    analysis_free(&an);
    return st;
}

/* scale_range > 0: the map's scale s (scale.c), the analysis of the map
 * resampled by s (M_s, brki_grid_scaled), and its report carried back to
 * the map: each occupied cell takes the label of its image in M_s, the
 * partitions keep the poses found on M_s (x' = s R x + t on the map's
 * cells). */
static brk_status analyze_scaled(brk_ctx *ctx, const brk_grid *reference,
                                 const brk_grid *map, double range,
                                 brk_report **out)
{
    double t0 = brki_now(), s = 1.0;
    brk_grid *ms = NULL;
    brk_report *rs = NULL, *r = NULL;
    uint32_t *cells = NULL;
    size_t *image = NULL, n = brk_grid_count(map, BRK_CELL_OCCUPIED), k = 0;
    size_t x, y;
    brk_status st = brki_scale_estimate(ctx, reference, map, range, &s);
    if (st == BRK_OK)
        st = brki_grid_scaled(ctx, map, s, &ms);
    if (st == BRK_OK) {
        ms->resolution = 0.0; /* taken to be at R's resolution */
        st = check_inputs(ctx, reference, ms);
    }
    if (st == BRK_OK)
        st = analyze_rigid(ctx, reference, ms, &rs);
    if (st == BRK_OK) {
        cells = brki_alloc_n(&ctx->alloc, n, sizeof *cells);
        image = brki_alloc_n(&ctx->alloc, n, sizeof *image);
        if (!cells || !image)
            st = brki_error(ctx, BRK_E_NO_MEMORY,
                            "brk_analyze: out of memory for a %zu x %zu map",
                            map->width, map->height);
    }
    for (y = 0; st == BRK_OK && y < map->height; y++) {
        size_t v = brki_scaled_coord(y, s, ms->height);
        for (x = 0; x < map->width; x++) {
            size_t u;
            if (!brki_occupied(map, x, y) || k >= n)
                continue;
            u = brki_scaled_coord(x, s, ms->width);
            cells[k] = (uint32_t)(y * map->width + x);
            image[k++] = brki_find_cell(brki_report_cells(rs),
                                   brki_report_n_cells(rs),
                                   (uint32_t)(v * ms->width + u));
        }
    }
    if (st == BRK_OK)
        st = brki_report_remap(ctx, rs, map->width, map->height, cells,
                               image, k, brk_grid_pair_resolution(reference,
                                                                  map),
                               s, &r);
    if (st == BRK_OK)
        st = brki_report_finish(ctx, r, min_partition(ctx, k),
                                brki_param(ctx, BRKI_P_MIN_EXPLAINED),
                                brki_now() - t0);
    if (st == BRK_OK) {
        brki_log(ctx, BRK_LOG_INFO,
                 "analyze: scale %.4f, n_BN = %u, %zu partitions, %.1f%% "
                 "unassigned, %.2f s",
                 s, brk_report_n_bn(r), brki_report_n_parts(r),
                 100.0 * brk_report_unassigned_fraction(r),
                 brk_report_time(r));
        *out = r;
        r = NULL;
    }
    brk_report_free(r);
    brk_report_free(rs);
    brki_free(&ctx->alloc, cells);
    brki_free(&ctx->alloc, image);
    brk_grid_free(ms);
    return st;
}

brk_status brk_analyze(brk_ctx *ctx, const brk_grid *reference,
                       const brk_grid *map, brk_report **out)
{
    brk_grid *ref_walls = NULL, *map_walls = NULL;
    double range;
    brk_status st;
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_analyze: out is NULL");
    *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    st = brki_walls_of(ctx, &reference, &map, &ref_walls, &map_walls);
    if (st == BRK_OK)
        st = check_inputs(ctx, reference, map);
    range = brki_param(ctx, BRKI_P_SCALE_RANGE);
    if (st == BRK_OK)
        st = range > 0.0 ? analyze_scaled(ctx, reference, map, range, out)
                         : analyze_rigid(ctx, reference, map, out);
    if (st == BRK_OK)
        brki_clear_error(ctx);
    brk_grid_free(ref_walls);
    brk_grid_free(map_walls);
    return st;
}
