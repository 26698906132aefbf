/*
 * significance.c - does a partition beat chance? The test every partition
 * must pass before it counts (docs/design.md, decision 11).
 *
 * A partition is found by searching for the pose under which most of its
 * cells agree with R, and it is grown from the cells that agree: its own
 * agreement is high by construction, for a partition of an unrelated
 * building as much as for a real one. Two things the search never looks at
 * tell them apart:
 *
 *  1. Conflicts. Under the partition's pose, the cells around it (windows
 *     of (2r+1)^2 cells about its cells) must not contradict R: an
 *     occupied map cell (of the partition, or in none) landing on free
 *     space of R with no wall of R within the distance tolerance, or a free
 *     map cell away from the map's walls (no occupied 4-neighbour) landing
 *     on a wall of R. `conflict` is the share of such cells among those
 *     that land on known cells of R. A wrong pose that lays walls onto
 *     walls lays free space onto walls as well.
 *  2. Chance agreement. Periodic or generic structure (shelves, the corner
 *     of a room) agrees with R at many poses. The partition's cells (at
 *     most null_cells of them) are placed at null_poses poses chosen by
 *     chance but aligned with R's walls (one of its cells with a wall
 *     direction onto a wall cell of R, the two directions made one), each
 *     improved by a local search; `chance` is the mean of the best shares
 *     of agreeing cells (masking's test, on its cells with a wall direction)
 *     found so. A real piece of a
 *     building fits R at its own pose and hardly anywhere else.
 *
 * A partition passes when
 *  - conflict <= max_conflict and chance <= max_chance (the parameters), or
 *  - conflict <= unique_conflict * max_conflict and chance <= unique_chance
 *    * max_chance: it fits nowhere else, and maps of one building made at
 *    different times differ in doors and furniture;
 *  - a partition under chance_min_cells cells (a few dozen cells fit many
 *    poses, real or not), or one without wall directions to place it by,
 *    is held to the conflict test alone, at small_conflict * max_conflict
 *    when small.
 * With fewer than min_known cells of evidence it fails. A partition that
 * fails is rejected: its cells become unassigned. The chance poses come
 * from a generator of the partition's own, seeded from the context's seed
 * and the partition's index, so the result is deterministic and does not
 * depend on the other partitions.
 *
 * The rounds (analyze.c) test each new partition as it is found, and end
 * when stop_after of them in a row fail: what is left then matches R by
 * chance at best, and an unrelated pair ends in a few rounds.
 */
#include "analysis.h"
#include "pose.h"
#include "rng.h"

#include <math.h>
#include <string.h>

/* The reference cell that map point (x, y) lands on under p (c, s: its
 * cosine and sine), rounded as masking rounds; 0 when it falls outside R. */
static int land(const brk_grid *ref, const brk_pose2 *p, double c, double s,
                double x, double y, size_t *u, size_t *v)
{
    double xr = floor(c * x - s * y + p->tx + 0.5);
    double yr = floor(s * x + c * y + p->ty + 0.5);
    if (!(xr >= 0.0 && yr >= 0.0 && xr < (double)ref->width &&
          yr < (double)ref->height))
        return 0;
    *u = (size_t)xr;
    *v = (size_t)yr;
    return 1;
}

/* Whether map cell (x, y) has an occupied 4-neighbour. */
static int by_wall(const brk_grid *g, size_t x, size_t y)
{
    return (x > 0 && brki_occupied(g, x - 1, y)) ||
           (x + 1 < g->width && brki_occupied(g, x + 1, y)) ||
           (y > 0 && brki_occupied(g, x, y - 1)) ||
           (y + 1 < g->height && brki_occupied(g, x, y + 1));
}

/* Map cell (x, y) as evidence for partition i under pose: adds to *known
 * and *conflicts. */
static void evidence(const brki_analysis *an, size_t i, const brk_pose2 *p,
                     double c, double s, size_t x, size_t y, size_t *known,
                     size_t *conflicts)
{
    const brk_grid *map = an->map, *ref = an->reference;
    const uint16_t *labels = brki_report_labels_of(an->rep);
    int code = brki_cell(map, x, y), rc;
    size_t u, v;
    if (code == BRK_CELL_OCCUPIED) {
        uint16_t l = labels[brki_mask_index(an->mk, y * map->width + x)];
        int near;
        if (l != i + 1 && l != BRKI_LABEL_REMAINING)
            return; /* another partition's */
        if (!land(ref, p, c, s, (double)x, (double)y, &u, &v))
            return;
        rc = brki_cell(ref, u, v);
        near = brki_mask_ref_near(an->mk, u, v);
        *conflicts += rc == BRK_CELL_FREE && !near;
        *known += rc != BRK_CELL_UNKNOWN || near;
    } else if (code == BRK_CELL_FREE && !by_wall(map, x, y)) {
        if (!land(ref, p, c, s, (double)x, (double)y, &u, &v))
            return;
        rc = brki_cell(ref, u, v);
        *conflicts += rc == BRK_CELL_OCCUPIED;
        *known += rc != BRK_CELL_UNKNOWN;
    }
}

/* Test 1: the share of conflicts among the known cells around the n cells
 * of partition i (seen: a byte per map cell, all 0, and left so; visited:
 * room for the windows' cells). */
static double conflict_rate(brki_analysis *an, size_t i, const uint32_t *cells,
                            size_t n, uint8_t *seen, uint32_t *visited,
                            size_t *known)
{
    const brki_tune_significance *ts = &an->tune->sig;
    const brk_pose2 *p = &brki_report_part_get(an->rep, i)->pose;
    size_t w = an->map->width, h = an->map->height, k, q, nv = 0;
    size_t step = (n + ts->window_cells - 1) / ts->window_cells;
    size_t conflicts = 0;
    double c = cos(p->theta), s = sin(p->theta);
    long r = ts->radius, dx, dy;
    *known = 0;
    for (k = 0; k < n; k += step) {
        long x0 = (long)(cells[k] % w), y0 = (long)(cells[k] / w);
        for (dy = -r; dy <= r; dy++)
            for (dx = -r; dx <= r; dx++) {
                long x = x0 + dx, y = y0 + dy;
                size_t j;
                if (x < 0 || y < 0 || x >= (long)w || y >= (long)h)
                    continue;
                j = (size_t)y * w + (size_t)x;
                if (seen[j])
                    continue;
                seen[j] = 1;
                visited[nv++] = (uint32_t)j;
                evidence(an, i, p, c, s, (size_t)x, (size_t)y, known,
                         &conflicts);
            }
    }
    for (q = 0; q < nv; q++)
        seen[visited[q]] = 0;
    return *known ? (double)conflicts / (double)*known : 1.0;
}

/* The share of the ns cells of S that agree with R under pose (masking's
 * test; scratch: room for ns cells). */
static double agree_share(const brki_analysis *an, const uint32_t *S,
                          size_t ns, const brk_pose2 *pose, uint32_t *scratch)
{
    size_t left;
    memcpy(scratch, S, ns * sizeof *S);
    left = brki_mask_unexplained(an->mk, pose, 1, scratch, ns);
    return (double)(ns - left) / (double)ns;
}

/* The best agree_share() near pose: turned by -+null_turn about the
 * centroid (cx, cy) of S, shifted by up to null_shift cells. */
static double best_near(const brki_analysis *an, const uint32_t *S, size_t ns,
                        double cx, double cy, const brk_pose2 *pose,
                        uint32_t *scratch)
{
    const brki_tune_significance *ts = &an->tune->sig;
    double best = 0.0, px, py;
    int t, dx, dy;
    brki_pose_apply(pose, cx, cy, &px, &py);
    for (t = -1; t <= 1; t++) {
        brk_pose2 q;
        double qx, qy;
        q.theta = pose->theta + t * ts->null_turn * BRKI_DEG;
        q.tx = q.ty = 0.0;
        brki_pose_apply(&q, cx, cy, &qx, &qy);
        for (dy = -ts->null_shift; dy <= ts->null_shift; dy++)
            for (dx = -ts->null_shift; dx <= ts->null_shift; dx++) {
                double a;
                q.tx = px - qx + dx;
                q.ty = py - qy + dy;
                a = agree_share(an, S, ns, &q, scratch);
                if (a > best)
                    best = a;
            }
    }
    return best;
}

/* Test 2: the mean best share of agreeing cells at null_poses chance poses
 * aligned with R's walls (rwall: the nr occupied R cells with a wall
 * direction); NaN when neither side has a wall direction. S: every k-th of
 * the nd cells of partition i that have a wall direction (ascending),
 * scratch for as many again. */
static double chance_agreement(brki_analysis *an, size_t i, size_t nd,
                               const uint32_t *rwall, size_t nr, uint32_t *S,
                               uint32_t *scratch)
{
    const brki_tune_significance *ts = &an->tune->sig;
    const uint16_t *labels = brki_report_labels_of(an->rep);
    const uint8_t *odir = brki_mask_directions(an->mk);
    size_t w = an->map->width, rw = an->reference->width;
    size_t step, ns = 0, k, m = 0;
    double cx = 0.0, cy = 0.0, sum = 0.0;
    brki_rng rng;
    /* only cells on a wall (with a direction) tell a pose: the inside of a
     * solid blob agrees anywhere over another */
    step = (nd + ts->null_cells - 1) / (ts->null_cells ? ts->null_cells : 1);
    for (k = 0; k < an->n_occ && step > 0; k++) {
        if (labels[k] != i + 1 || odir[k] >= 180 || m++ % step)
            continue;
        S[ns++] = an->occ[k];
        cx += (double)(an->occ[k] % w);
        cy += (double)(an->occ[k] / w);
    }
    if (ns == 0 || nr == 0 || nr > UINT32_MAX)
        return NAN;
    cx /= (double)ns;
    cy /= (double)ns;
    brki_rng_seed(&rng, an->ctx->seed + 0x9E3779B97F4A7C15ULL * (i + 1),
                  BRKI_RNG_STREAM + 2);
    for (k = 0; k < ts->null_poses; k++) {
        size_t a = brki_rng_below(&rng, (uint32_t)ns); /* all have one */
        uint32_t j = rwall[brki_rng_below(&rng, (uint32_t)nr)];
        unsigned da = brki_mask_direction(an->mk, S[a]), dr;
        double xa, ya, xr = (double)(j % rw), yr = (double)(j / rw), ax, ay;
        brk_pose2 pose;
        dr = brki_mask_ref_direction(an->mk, j % rw, j / rw);
        xa = (double)(S[a] % w);
        ya = (double)(S[a] / w);
        pose.theta = ((double)dr - (double)da +
                      180.0 * (double)brki_rng_below(&rng, 2)) *
                     BRKI_DEG;
        pose.tx = pose.ty = 0.0;
        brki_pose_apply(&pose, xa, ya, &ax, &ay);
        pose.tx = xr - ax;
        pose.ty = yr - ay;
        sum += best_near(an, S, ns, cx, cy, &pose, scratch);
    }
    return sum / (double)ts->null_poses;
}

/* The occupied reference cells with a wall direction, into an->sig_rwall,
 * and the other scratch of the test, when first needed. */
static brk_status scratch(brki_analysis *an)
{
    brk_ctx *ctx = an->ctx;
    const brki_tune_significance *ts = &an->tune->sig;
    const brk_grid *ref = an->reference;
    size_t u, v, m = 0, total = brk_grid_count(ref, BRK_CELL_OCCUPIED);
    size_t side = 2 * (size_t)ts->radius + 1;
    if (an->sig_seen)
        return BRK_OK;
    an->sig_seen = brki_calloc(&ctx->alloc, an->map->width * an->map->height,
                               1);
    an->sig_cells = brki_alloc_n(&ctx->alloc,
                                 side * side * ts->window_cells +
                                     2 * ts->null_cells + an->n_occ,
                                 sizeof *an->sig_cells);
    an->sig_rwall = brki_alloc_n(&ctx->alloc, total ? total : 1,
                                 sizeof *an->sig_rwall);
    if (!an->sig_seen || !an->sig_cells || !an->sig_rwall) {
        brki_significance_free(an);
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_analyze: out of memory");
    }
    for (v = 0; v < ref->height; v++)
        for (u = 0; u < ref->width; u++)
            if (brki_occupied(ref, u, v) &&
                brki_mask_ref_direction(an->mk, u, v) < 180)
                an->sig_rwall[m++] = (uint32_t)(v * ref->width + u);
    an->sig_nr = m;
    return BRK_OK;
}

void brki_significance_free(brki_analysis *an)
{
    brki_free(&an->ctx->alloc, an->sig_seen);
    brki_free(&an->ctx->alloc, an->sig_cells);
    brki_free(&an->ctx->alloc, an->sig_rwall);
    an->sig_seen = NULL;
    an->sig_cells = an->sig_rwall = NULL;
}

/* The test of the header: conflicts up to max_conflict with chance
 * agreement up to max_chance, or conflicts up to unique_conflict times
 * max_conflict when the chance agreement is at most unique_chance times
 * max_chance; small partitions: conflicts up to small_conflict times
 * max_conflict. A limit of 1 turns its test off; NaN (no evidence) fails. */
static int passes(const brki_tune_significance *ts, double max_conflict,
                  double max_chance, size_t known, size_t n,
                  const brki_report_part *p)
{
    int small = n < ts->chance_min_cells;
    /* NaN: neither side has a wall direction to place cells by */
    int chance_off = max_chance >= 1.0 || small || isnan(p->chance);
    int conflict_off = max_conflict >= 1.0;
    if (!conflict_off && known < ts->min_known)
        return 0;
    if ((conflict_off ||
         p->conflict <= (small ? ts->small_conflict : 1.0) * max_conflict) &&
        (chance_off || p->chance <= max_chance))
        return 1;
    return !conflict_off && max_chance < 1.0 &&
           p->conflict <= ts->unique_conflict * max_conflict &&
           p->chance <= ts->unique_chance * max_chance;
}

/* Partition i's two figures into its report entry; *pass: its outcome. */
static brk_status test_one(brki_analysis *an, size_t i, int *pass)
{
    const brki_tune_significance *ts = &an->tune->sig;
    brki_report_part *p = brki_report_part_at(an->rep, i);
    const uint16_t *labels = brki_report_labels_of(an->rep);
    const uint8_t *odir = brki_mask_directions(an->mk);
    size_t side = 2 * (size_t)ts->radius + 1;
    uint32_t *visited, *S, *cells;
    size_t n = 0, nd = 0, known = 0, k;
    brk_status st = scratch(an);
    *pass = 0;
    if (st != BRK_OK)
        return st;
    visited = an->sig_cells;
    S = visited + side * side * ts->window_cells;
    cells = S + 2 * ts->null_cells;
    for (k = 0; k < an->n_occ; k++)
        if (labels[k] == i + 1) {
            cells[n++] = an->occ[k];
            nd += odir[k] < 180;
        }
    if (n == 0)
        return BRK_OK;
    p->conflict = conflict_rate(an, i, cells, n, an->sig_seen, visited,
                                &known);
    p->chance = chance_agreement(an, i, nd, an->sig_rwall, an->sig_nr, S,
                                 S + ts->null_cells);
    *pass = passes(ts, brki_param(an->ctx, BRKI_P_MAX_CONFLICT),
                   brki_param(an->ctx, BRKI_P_MAX_CHANCE), known, n, p);
    brki_log(an->ctx, BRK_LOG_DEBUG,
             "  partition %zu (%zu cells): %zu known cells around it, %.3f "
             "of them conflicting; %.3f agreeing at chance poses%s",
             i, n, known, p->conflict, p->chance, *pass ? "" : ": fails");
    return BRK_OK;
}

brk_status brki_significance_one(brki_analysis *an, size_t i, int *pass)
{
    if (brki_param(an->ctx, BRKI_P_MAX_CONFLICT) >= 1.0 &&
        brki_param(an->ctx, BRKI_P_MAX_CHANCE) >= 1.0) {
        *pass = 1;
        return BRK_OK;
    }
    return test_one(an, i, pass);
}

brk_status brki_significance(brki_analysis *an)
{
    brk_ctx *ctx = an->ctx;
    size_t np = brki_report_n_parts(an->rep), i;
    uint8_t *fails;
    brk_status st = BRK_OK;
    if (np == 0 || (brki_param(ctx, BRKI_P_MAX_CONFLICT) >= 1.0 &&
                    brki_param(ctx, BRKI_P_MAX_CHANCE) >= 1.0))
        return BRK_OK;
    fails = brki_calloc(&ctx->alloc, np, 1);
    if (!fails)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    for (i = 0; st == BRK_OK && i < np; i++) {
        int pass;
        st = test_one(an, i, &pass);
        fails[i] = !pass;
        if (st == BRK_OK && !pass)
            brki_log(ctx, BRK_LOG_INFO,
                     "partition %zu: %.3f of the known cells around it "
                     "conflict, %.3f agree at chance poses: rejected",
                     i, brki_report_part_get(an->rep, i)->conflict,
                     brki_report_part_get(an->rep, i)->chance);
    }
    /* all tested on the labels as they came, then the rejected go */
    for (i = 0; st == BRK_OK && i < np; i++)
        if (fails[i])
            brki_report_reject(an->rep, i);
    brki_free(&ctx->alloc, fails);
    return st;
}
