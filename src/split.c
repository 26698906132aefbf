/*
 * split.c - partitions turned a little apart: one piece or two.
 *
 * A bump that turns the robot by a degree or two leaves a piece of the map
 * beside the one before it, and within the distance tolerance of the
 * masking each lies on R under the other's pose as well: a round grows
 * both into one region, often under a pose between the two, or the final
 * labelling gives one partition the cells of the other. Here such
 * partitions are tested as two rigid pieces (two_pieces): the cells go, a
 * small block of the map at a time, to the pose under which they lie
 * nearer to R, and each pose is placed again on its own cells. They are
 * two when each piece keeps the minimum size, the cells of each lie nearer
 * to R under its own pose than under the other's by SPLIT_GAIN cells on
 * the mean, those of the piece that one pose for all of them fits less lie
 * nearer under their own pose than under that one by SPLIT_BETTER, and the
 * poses are turned SPLIT_MIN_DEG or more apart (||T|| measures turns).
 *  - brki_split_pair(): two partitions about to be merged as one piece
 *    (analyze.c, merge_alike), turned less than SPLIT_DEG apart;
 *  - brki_split_off(): each partition after the final labelling, the
 *    second pose registered from its cells that lie SEED_COST cells or
 *    more from R.
 */
#include "analyze_internal.h"
#include "similarity.h"
#include "registration.h"

#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846
/* The constants below can be set at build time to measure alternatives
 * (bench/README.md lists what was measured). */
#ifndef SPLIT
#define SPLIT 1 /* 0: no pair tested (brki_split_pair merges nothing apart) */
#endif
#ifndef SPLIT_ONE
#define SPLIT_ONE 1 /* 0: no partition tested alone (brki_split_off)      */
#endif
#ifndef SPLIT_DEG
#define SPLIT_DEG 5.0 /* degrees: pairs turned less apart are tested      */
#endif
#ifndef SPLIT_MIN_DEG
#define SPLIT_MIN_DEG 0.5 /* degrees: two pieces are turned at least this */
#endif                    /* far apart (||T|| 0.28%)                       */
#ifndef SPLIT_SHIFT
#define SPLIT_SHIFT 4.0 /* cells: how far a piece's pose may move          */
#endif
#ifndef SPLIT_ITERS
#define SPLIT_ITERS 3 /* rounds of assigning the cells and placing each   */
#endif
#ifndef SPLIT_BLOCK
#define SPLIT_BLOCK 2 /* cells: the side of the blocks assigned together  */
#endif
#ifndef SPLIT_GAIN
#define SPLIT_GAIN 0.6 /* cells: how much nearer to R each piece's cells  */
#endif                 /* lie under its own pose than under the other's  */
#ifndef SPLIT_BETTER
#define SPLIT_BETTER 0.75 /* cells: how much nearer to R the piece that one */
#endif                    /* pose fits less lies under its own pose       */
#ifndef SPLIT_EARLY
#define SPLIT_EARLY 0.5 /* cells: the first assignment's SPLIT_BETTER that */
#endif                  /* placing the poses again is worth trying for   */
#ifndef SPLIT_OTHER
#define SPLIT_OTHER 0.5 /* share of a piece that another partition's pose */
#endif                  /* may lay onto R for it to be a piece           */
#ifndef SEED_COST
#define SEED_COST 1.5 /* cells: a cell this far from R under its pose may */
#endif                /* be of a piece turned a little from it           */

/* How far apart the turns of two poses are, degrees (0 to 180). */
static double turn_deg(const brk_pose2 *a, const brk_pose2 *b)
{
    return fabs(remainder(a->theta - b->theta, 2.0 * PI)) * 180.0 / PI;
}

/* The distance from R (the cost image of a level-0 brki_sim, truncated at
 * dist_max) of map cell `cell` under pose c, sn, tx, ty. */
static double cell_cost(const brki_sim *s, size_t width, uint32_t cell,
                        double c, double sn, const brk_pose2 *p)
{
    double x = (double)(cell % width), y = (double)(cell / width);
    return brki_sim_cost_cell(s, c * x - sn * y + p->tx,
                              sn * x + c * y + p->ty);
}

/* The cost of a map cell landing at (u, v) in R, interpolated bilinearly
 * between the cells around it (cell centres at integer coordinates):
 * continuous in the pose, for placing a piece to a fraction of a cell. */
static double cost_at(const brki_sim *s, double u, double v)
{
    return brki_sim_cost_at(s, u, v);
}

/* The summed cost_at() of n listed cells (x, y: the cells less their
 * centroid) turned by th about the centroid and placed at (ux, uy). */
static double piece_cost(const brki_sim *s, const double *x, const double *y,
                         size_t n, double th, double ux, double uy)
{
    double c = cos(th), sn = sin(th), sum = 0.0;
    size_t k;
    for (k = 0; k < n; k++)
        sum += cost_at(s, c * x[k] - sn * y[k] + ux, sn * x[k] + c * y[k] + uy);
    return sum;
}

/* Places n listed cells (every k-th of more than POLISH_MAX) from *pose to
 * the nearest pose (a pattern search, steps halved down to POLISH_DEG and
 * POLISH_CELLS) where their summed
 * cost in R (cost_at) is least, within SPLIT_DEG and SPLIT_SHIFT (of their
 * centroid) of where they were: the cost two_pieces() assigns the cells
 * by, so that assigning and placing lower about the same sum. */
#define POLISH_DEG 0.01
#define POLISH_CELLS 0.05
#ifndef POLISH_MAX
#define POLISH_MAX 1000 /* cells: a larger piece is placed on every k-th */
#endif
static brk_status polish(brk_ctx *ctx, const brki_sim *s, size_t width,
                         const uint32_t *cells, size_t n, brk_pose2 *pose)
{
    size_t stride = n > POLISH_MAX ? (n + POLISH_MAX - 1) / POLISH_MAX : 1;
    size_t m = (n + stride - 1) / stride, k, j;
    double *x, *y;
    double cx = 0, cy = 0, th, ux, uy, th0, ux0, uy0, best, dth, dt;
    if (n == 0)
        return BRK_OK;
    x = brki_alloc_n(&ctx->alloc, 2 * m, sizeof *x);
    if (!x)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    y = x + m;
    for (k = 0, j = 0; k < n; k += stride, j++) {
        x[j] = (double)(cells[k] % width);
        y[j] = (double)(cells[k] / width);
        cx += x[j];
        cy += y[j];
    }
    n = m;
    cx /= (double)n;
    cy /= (double)n;
    for (k = 0; k < n; k++) {
        x[k] -= cx;
        y[k] -= cy;
    }
    th = th0 = pose->theta;
    ux = ux0 = cos(th) * cx - sin(th) * cy + pose->tx;
    uy = uy0 = sin(th) * cx + cos(th) * cy + pose->ty;
    best = piece_cost(s, x, y, n, th, ux, uy);
    dth = 0.25 * PI / 180.0;
    dt = 1.0;
    while (dth >= POLISH_DEG * PI / 180.0 || dt >= POLISH_CELLS) {
        int moved = 0, i;
        for (i = 0; i < 6; i++) {
            double t2 = th, u2 = ux, v2 = uy, c;
            double sg = i & 1 ? -1.0 : 1.0;
            if (i < 2)
                t2 += sg * dth;
            else if (i < 4)
                u2 += sg * dt;
            else
                v2 += sg * dt;
            if (fabs(t2 - th0) > SPLIT_DEG * PI / 180.0 ||
                fabs(u2 - ux0) > SPLIT_SHIFT || fabs(v2 - uy0) > SPLIT_SHIFT)
                continue;
            c = piece_cost(s, x, y, n, t2, u2, v2);
            if (c < best) {
                best = c;
                th = t2;
                ux = u2;
                uy = v2;
                moved = 1;
            }
        }
        if (!moved) {
            dth *= 0.5;
            dt *= 0.5;
        }
    }
    pose->theta = th;
    pose->tx = ux - (cos(th) * cx - sin(th) * cy);
    pose->ty = uy - (sin(th) * cx + cos(th) * cy);
    brki_free(&ctx->alloc, x);
    return BRK_OK;
}

/* Registers n listed cells (ascending) near `initial`: within SPLIT_DEG
 * and SPLIT_SHIFT of it. The best hypothesis goes to *pose; 0 when there
 * is none. */
static brk_status place_near(brk_ctx *ctx, const brk_grid *reference,
                             const brk_grid *map, const uint32_t *cells,
                             size_t n, brki_sim_cache *cache, brk_pose2 *pose,
                             int *have)
{
    brk_registration *reg = NULL;
    brki_map_part part;
    brk_status st;
    brk_pose2 start = *pose;
    part.mask = NULL;
    part.cells = cells;
    part.ncells = n;
    part.turns = NULL;
    part.piece = 1;
    part.angle_range = SPLIT_DEG;
    part.shift_range = SPLIT_SHIFT;
    st = brki_register_arw_cached(ctx, reference, NULL, map, &part, &start,
                                  cache, &reg);
    *have = 0;
    if (st == BRK_E_EMPTY || st == BRK_E_REJECTED || st == BRK_OK) {
        double score;
        if (reg)
            *have = brki_reg_hypothesis(
                reg, brk_registration_hypothesis_count(reg), 0, pose, &score);
        st = BRK_OK;
    }
    brk_registration_free(reg);
    return st;
}

/* Index of cell c among n listed cells (ascending), or n. */
static size_t find_cell(const uint32_t *cells, size_t n, uint32_t c)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (cells[mid] < c)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < n && cells[lo] == c ? lo : n;
}

/* What two_pieces() found. */
typedef struct pieces {
    brk_pose2 pa, pb; /* the two poses                                    */
    size_t na, nb;    /* cells of each                                    */
    double ga, gb;    /* how much nearer to R the cells of each lie under
                         its own pose than under the other's (mean, cells) */
    double ia, ib;    /* and than under the one pose that places all of
                         them best                                        */
    int two;          /* two pieces                                       */
} pieces;

/* n listed cells (ascending) as two rigid pieces under poses near pc->pa
 * and pc->pb. First one pose is placed on all of them (polish), from pa.
 * Then each cell goes to the pose under which it lies nearer to R (by
 * blocks of SPLIT_BLOCK^2 cells) and each pose is placed again on its
 * cells alone, SPLIT_ITERS times. *grp (n bytes, the caller's to free,
 * NULL on failure) is then 1 where cell k went to pb. Two pieces when each
 * keeps min_cells, the cells of each lie nearer to R under its own pose
 * than under the other's by SPLIT_GAIN cells on the mean, those of the
 * piece the one pose fits less lie nearer under their own pose than under
 * the one by SPLIT_BETTER, and the poses are turned SPLIT_MIN_DEG or more
 * apart. */
static brk_status two_pieces(brk_ctx *ctx, const brk_grid *reference,
                             const brk_grid *map, const uint32_t *cells,
                             size_t n, uint32_t *scratch, size_t min_cells,
                             brki_sim_cache *cache, uint8_t **grp_out,
                             pieces *pc)
{
    const brki_sim *sim;
    size_t k, it, a = 0, b = 0, x0 = (size_t)-1, y0 = (size_t)-1,
                  w = map->width;
    double *da, *db, *d1, ga = 0, gb = 0, ia = 0, ib = 0;
    brk_pose2 *pa = &pc->pa, *pb = &pc->pb, one = pc->pa;
    uint8_t *grp;
    brk_status st;
    pc->two = 0;
    pc->na = pc->nb = 0;
    for (k = 0; k < n; k++) {
        size_t x = cells[k] % w, y = cells[k] / w;
        if (x < x0)
            x0 = x;
        if (y < y0)
            y0 = y;
    }
    grp = *grp_out = brki_malloc(&ctx->alloc, n);
    da = brki_alloc_n(&ctx->alloc, 3 * n, sizeof *da);
    if (!da || !grp) {
        brki_free(&ctx->alloc, da);
        brki_free(&ctx->alloc, grp);
        *grp_out = NULL;
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    }
    db = da + n;
    d1 = db + n;
    st = brki_sim_cache_ref(ctx, cache, reference, NULL, &sim);
    if (st == BRK_OK)
        st = polish(ctx, sim, w, cells, n, &one);
    if (st == BRK_OK) {
        double co = cos(one.theta), so = sin(one.theta);
        for (k = 0; k < n; k++)
            d1[k] = cell_cost(sim, w, cells[k], co, so, &one);
    }
    for (it = 0; st == BRK_OK; it++) {
        double ca = cos(pa->theta), sa = sin(pa->theta);
        double cb = cos(pb->theta), sb = sin(pb->theta);
        for (k = 0; k < n; k++) {
            da[k] = cell_cost(sim, w, cells[k], ca, sa, pa);
            db[k] = cell_cost(sim, w, cells[k], cb, sb, pb);
        }
        a = b = 0;
        ga = gb = ia = ib = 0.0;
        for (k = 0; k < n; k++) {
            /* the block of SPLIT_BLOCK^2 cells (from x0, y0) holding cell
             * k: how much nearer to R its cells lie under pb */
            size_t x = cells[k] % w, y = cells[k] / w;
            size_t bx = x0 + (x - x0) / SPLIT_BLOCK * SPLIT_BLOCK;
            size_t by = y0 + (y - y0) / SPLIT_BLOCK * SPLIT_BLOCK, u, v;
            double sum = 0.0;
            for (v = by; v < by + SPLIT_BLOCK && v < map->height; v++)
                for (u = bx; u < bx + SPLIT_BLOCK && u < w; u++) {
                    size_t j = find_cell(cells, n, (uint32_t)(v * w + u));
                    if (j < n)
                        sum += da[j] - db[j];
                }
            grp[k] = sum > 0.0;
            if (grp[k]) {
                b++;
                gb += da[k] - db[k];
                ib += d1[k] - db[k];
            } else {
                a++;
                ga += db[k] - da[k];
                ia += d1[k] - da[k];
            }
        }
        if (a < min_cells || b < min_cells || it == SPLIT_ITERS)
            break;
        /* pieces that the one pose fits about as well as their own do not
         * come apart when placed again (the gain grows by a few hundredths
         * of a cell then): the large partitions of clean maps stop here */
        if (it == 0 && (a ? ia / (double)a : 0.0) < SPLIT_EARLY &&
            (b ? ib / (double)b : 0.0) < SPLIT_EARLY)
            break;
        for (k = 0, a = 0; k < n; k++)
            if (!grp[k])
                scratch[a++] = cells[k];
        st = polish(ctx, sim, w, scratch, a, pa);
        if (st != BRK_OK)
            break;
        for (k = 0, b = 0; k < n; k++)
            if (grp[k])
                scratch[b++] = cells[k];
        st = polish(ctx, sim, w, scratch, b, pb);
    }
    brki_free(&ctx->alloc, da);
    pc->na = a;
    pc->nb = b;
    pc->ga = a ? ga / (double)a : 0.0;
    pc->gb = b ? gb / (double)b : 0.0;
    pc->ia = a ? ia / (double)a : 0.0;
    pc->ib = b ? ib / (double)b : 0.0;
    pc->two = st == BRK_OK && a >= min_cells && b >= min_cells &&
              pc->ga >= SPLIT_GAIN && pc->gb >= SPLIT_GAIN &&
              (pc->ia > pc->ib ? pc->ia : pc->ib) >= SPLIT_BETTER &&
              turn_deg(pa, pb) >= SPLIT_MIN_DEG;
    return st;
}

/* The debug log line of a test: partitions i and j, or partition i and
 * its j cells far from R. */
static void log_pieces(brk_ctx *ctx, const pieces *pc, int pair, size_t i,
                       size_t j, const brk_report *r)
{
    if (pair)
        brki_log(ctx, BRK_LOG_DEBUG,
                 "  partitions %zu and %zu (%.2f and %.2f deg) as two pieces:",
                 i, j, r->parts[i].pose.theta * 180.0 / PI,
                 r->parts[j].pose.theta * 180.0 / PI);
    else
        brki_log(ctx, BRK_LOG_DEBUG,
                 "  partition %zu (%.2f deg; %zu cells %g or more from R) as "
                 "two pieces:", i, r->parts[i].pose.theta * 180.0 / PI, j,
                 (double)SEED_COST);
    brki_log(ctx, BRK_LOG_DEBUG,
             "    %zu cells at %.2f deg and %zu at %.2f deg, %.2f and %.2f "
             "cells nearer to R than under the other's pose, %.2f and %.2f "
             "than under one pose",
             pc->na, pc->pa.theta * 180.0 / PI, pc->nb,
             pc->pb.theta * 180.0 / PI, pc->ga, pc->gb, pc->ia, pc->ib);
}

/* Partitions i and j, turned less than SPLIT_DEG apart, where j's cells
 * also lie on R under i's transform: one piece found under two poses, or
 * two pieces side by side (the robot was bumped by a degree or two), each
 * of which lies on R within the distance tolerance under the pose of the
 * other as well. Tested as two_pieces() from their two poses; when they
 * are two, i and j take the poses and the cells (the larger piece the
 * place found first), and *split is set. */
brk_status brki_split_pair(brk_ctx *ctx, brki_masker *mk,
                           const brk_grid *reference, const brk_grid *map,
                           brk_report *r, uint32_t *cells, uint32_t *scratch,
                           size_t min_cells, size_t i, size_t j,
                           brki_sim_cache *cache, uint64_t *near_i,
                           uint64_t *near_j, int *split)
{
    pieces pc;
    size_t k, n = 0;
    uint8_t *grp;
    brk_status st;
    *split = 0;
    pc.pa = r->parts[i].pose;
    pc.pb = r->parts[j].pose;
    if (!SPLIT || turn_deg(&pc.pa, &pc.pb) >= SPLIT_DEG)
        return BRK_OK;
    for (k = 0; k < r->n_cells; k++)
        if (r->labels[k] == i + 1 || r->labels[k] == j + 1)
            cells[n++] = r->cells[k];
    if (n < 2 * min_cells)
        return BRK_OK;
    st = two_pieces(ctx, reference, map, cells, n, scratch, min_cells, cache,
                    &grp, &pc);
    if (st == BRK_OK) {
        log_pieces(ctx, &pc, 1, i, j, r);
        brki_log(ctx, BRK_LOG_DEBUG, "    %s",
                 pc.two ? "two partitions" : "one");
    }
    if (st == BRK_OK && pc.two) {
        /* the larger piece takes the place found first */
        size_t q = 0, first = i < j ? i : j, second = i < j ? j : i;
        int a_first = pc.na >= pc.nb;
        r->parts[first].pose = a_first ? pc.pa : pc.pb;
        r->parts[second].pose = a_first ? pc.pb : pc.pa;
        r->parts[first].cells = a_first ? pc.na : pc.nb;
        r->parts[second].cells = a_first ? pc.nb : pc.na;
        for (k = 0; k < r->n_cells; k++)
            if (r->labels[k] == i + 1 || r->labels[k] == j + 1)
                r->labels[k] =
                    (uint16_t)((grp[q++] == !a_first ? first : second) + 1);
        brki_mask_near(mk, &r->parts[i].pose, near_i);
        brki_mask_near(mk, &r->parts[j].pose, near_j);
        *split = 1;
    }
    brki_free(&ctx->alloc, grp);
    return st;
}

/* A partition that holds a second piece turned a little from its own (a
 * degree or two: within the distance tolerance, the final labelling gave
 * it those cells): its cells that lie SEED_COST or more from R under its
 * pose are registered alone near that pose, and the partition is tested
 * as two_pieces() from the two poses. The smaller piece becomes a new
 * partition, the last found; *added is set. */
brk_status brki_split_off(brk_ctx *ctx, const brk_grid *reference,
                          const brk_grid *map, brk_report *r, uint32_t *cells,
                          uint32_t *scratch, size_t min_cells, size_t i,
                          const uint64_t *const *near, size_t n_near,
                          brki_sim_cache *cache, int *added)
{
    pieces pc;
    const brki_sim *sim;
    size_t k, n = 0, ns = 0, o, q, most = 0, other = 0, piece;
    uint8_t *grp = NULL;
    double c, sn, t0, t1;
    brk_status st;
    int have, b_new;
    enum { ONE, NEW_PART, TO_OTHER, ONE_ALIKE } verdict;
    static const char *const verdict_text[] = {
        "one", "two partitions", "the piece goes to that partition",
        "one (of rooms alike)"};
    *added = 0;
    if (!SPLIT_ONE)
        return BRK_OK;
    pc.pa = pc.pb = r->parts[i].pose;
    c = cos(pc.pa.theta);
    sn = sin(pc.pa.theta);
    for (k = 0; k < r->n_cells; k++)
        if (r->labels[k] == i + 1)
            cells[n++] = r->cells[k];
    if (n < 2 * min_cells)
        return BRK_OK;
    st = brki_sim_cache_ref(ctx, cache, reference, NULL, &sim);
    if (st != BRK_OK)
        return st;
    for (k = 0; k < n; k++)
        if (cell_cost(sim, map->width, cells[k], c, sn, &pc.pa) >= SEED_COST)
            scratch[ns++] = cells[k];
    if (2 * ns < min_cells)
        return BRK_OK;
    t0 = brki_now();
    st = place_near(ctx, reference, map, scratch, ns, cache, &pc.pb, &have);
    t1 = brki_now();
    if (st != BRK_OK || !have)
        return st;
    st = two_pieces(ctx, reference, map, cells, n, scratch, min_cells, cache,
                    &grp, &pc);
    if (st != BRK_OK) {
        brki_free(&ctx->alloc, grp);
        return st;
    }
    b_new = pc.na >= pc.nb; /* the smaller piece leaves */
    piece = b_new ? pc.nb : pc.na;
    /* A piece that another partition's pose lays onto R: cells of that
     * partition when the piece's pose is that partition's as well (the
     * final labelling gave them here, where they lie on R too), else cells
     * of rooms alike, no piece. */
    for (o = 0; pc.two && o < n_near; o++) {
        size_t on = 0;
        if (o == i)
            continue;
        for (k = 0, q = 0; k < r->n_cells; k++)
            if (r->labels[k] == i + 1 && grp[q++] == b_new)
                on += (size_t)brki_bit(near[o], k);
        if (on > most) {
            most = on;
            other = o;
        }
    }
    verdict = !pc.two ? ONE
              : (double)most < SPLIT_OTHER * (double)piece ? NEW_PART
              : turn_deg(&r->parts[other].pose, b_new ? &pc.pb : &pc.pa) <
                      SPLIT_MIN_DEG
                  ? TO_OTHER
                  : ONE_ALIKE;
    log_pieces(ctx, &pc, 0, i, ns, r);
    brki_log(ctx, BRK_LOG_DEBUG, "    (%.3f s to register the %zu cells, %.3f s "
             "for the rest)", t1 - t0, ns, brki_now() - t1);
    brki_log(ctx, BRK_LOG_DEBUG,
             "    %zu of the piece's %zu cells lie on R under the pose of "
             "another partition (%zu): %s", most, piece, other,
             verdict_text[verdict]);
    if (verdict == NEW_PART) {
        brki_report_part np = r->parts[i];
        np.pose = b_new ? pc.pb : pc.pa;
        np.cells = piece;
        other = r->n_parts;
        st = brki_report_add_part(ctx, r, &np);
    } else if (verdict == TO_OTHER) {
        r->parts[other].cells += piece;
    }
    if (st == BRK_OK && (verdict == NEW_PART || verdict == TO_OTHER)) {
        /* the piece's cells go to partition `other`, new or found */
        r->parts[i].pose = b_new ? pc.pa : pc.pb;
        r->parts[i].cells = n - piece;
        for (k = 0, q = 0; k < r->n_cells; k++)
            if (r->labels[k] == i + 1 && grp[q++] == b_new)
                r->labels[k] = (uint16_t)(other + 1);
        *added = verdict == NEW_PART;
    }
    brki_free(&ctx->alloc, grp);
    return st;
}

