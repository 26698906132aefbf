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
 * to R under its own pose than under the other's by split.gain cells on
 * the mean, those of the piece that one pose for all of them fits less lie
 * nearer under their own pose than under that one by split.better, and the
 * poses are turned split.min_deg or more apart (||T|| measures turns).
 *  - brki_split_pair(): two partitions about to be merged as one piece
 *    (merge.c, brki_merge_alike), turned less than split.deg apart;
 *  - brki_split_off(): each partition after the final labelling, the
 *    second pose registered from its cells that lie split.seed_cost cells
 *    or more from R.
 */
#include "analysis.h"
#include "pose.h"

#include <math.h>
#include <string.h>

/* How far apart the turns of two poses are, degrees (0 to 180). */
static double turn_deg(const brk_pose2 *a, const brk_pose2 *b)
{
    return fabs(remainder(a->theta - b->theta, 2.0 * BRKI_PI)) * 180.0 / BRKI_PI;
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

/* Places n listed cells (every k-th of more than split.polish_max) from
 * *pose to the nearest pose (a pattern search, steps halved down to
 * POLISH_DEG and POLISH_CELLS) where their summed cost in R (cost_at) is
 * least, within split.deg and split.shift (of their centroid) of where they
 * were: the cost two_pieces() assigns the cells by, so that assigning and
 * placing lower about the same sum. */
#define POLISH_DEG 0.01
#define POLISH_CELLS 0.05
static brk_status polish(brk_ctx *ctx, const brki_tune_split *ts,
                         const brki_sim *s, size_t width,
                         const uint32_t *cells, size_t n, brk_pose2 *pose)
{
    size_t pm = ts->polish_max;
    size_t stride = n > pm ? (n + pm - 1) / pm : 1;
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
    dth = 0.25 * BRKI_PI / 180.0;
    dt = 1.0;
    while (dth >= POLISH_DEG * BRKI_PI / 180.0 || dt >= POLISH_CELLS) {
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
            if (fabs(t2 - th0) > ts->deg * BRKI_PI / 180.0 ||
                fabs(u2 - ux0) > ts->shift || fabs(v2 - uy0) > ts->shift)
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

/* Registers n listed cells (ascending) near *pose: within split.deg and
 * split.shift of it. The best hypothesis goes to *pose; *have is 0 when
 * there is none. */
static brk_status place_near(brki_analysis *an, const uint32_t *cells,
                             size_t n, brk_pose2 *pose, int *have)
{
    brk_registration *reg = NULL;
    brki_map_part part;
    brk_status st;
    brk_pose2 start = *pose;
    part = brki_map_part_cells(cells, n, NULL, 1);
    part.angle_range = an->tune->split.deg;
    part.shift_range = an->tune->split.shift;
    st = brki_register_arw_cached(an->ctx, an->reference, NULL, an->map,
                                  &part, &start, &an->cache, &reg);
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
 * blocks of split.block^2 cells) and each pose is placed again on its
 * cells alone, split.iters times. *grp (n bytes, the caller's to free,
 * NULL on failure) is then 1 where cell k went to pb. Two pieces when each
 * keeps min_cells, the cells of each lie nearer to R under its own pose
 * than under the other's by split.gain cells on the mean, those of the
 * piece the one pose fits less lie nearer under their own pose than under
 * the one by split.better, and the poses are turned split.min_deg or more
 * apart. an->region is scratch. */
static brk_status two_pieces(brki_analysis *an, const uint32_t *cells,
                             size_t n, uint8_t **grp_out, pieces *pc)
{
    brk_ctx *ctx = an->ctx;
    const brki_tune_split *ts = &an->tune->split;
    const brk_grid *map = an->map;
    uint32_t *scratch = an->region;
    size_t min_cells = an->min_cells, block = (size_t)ts->block;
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
    st = brki_sim_cache_ref(ctx, &an->cache, an->reference, NULL, &sim);
    if (st == BRK_OK)
        st = polish(ctx, ts, sim, w, cells, n, &one);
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
            /* the block of split.block^2 cells (from x0, y0) holding cell
             * k: how much nearer to R its cells lie under pb */
            size_t x = cells[k] % w, y = cells[k] / w;
            size_t bx = x0 + (x - x0) / block * block;
            size_t by = y0 + (y - y0) / block * block, u, v;
            double sum = 0.0;
            for (v = by; v < by + block && v < map->height; v++)
                for (u = bx; u < bx + block && u < w; u++) {
                    size_t j = brki_find_cell(cells, n, (uint32_t)(v * w + u));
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
        if (a < min_cells || b < min_cells || it == (size_t)ts->iters)
            break;
        /* pieces that the one pose fits about as well as their own do not
         * come apart when placed again (the gain grows by a few hundredths
         * of a cell then): the large partitions of clean maps stop here */
        if (it == 0 && (a ? ia / (double)a : 0.0) < ts->early &&
            (b ? ib / (double)b : 0.0) < ts->early)
            break;
        for (k = 0, a = 0; k < n; k++)
            if (!grp[k])
                scratch[a++] = cells[k];
        st = polish(ctx, ts, sim, w, scratch, a, pa);
        if (st != BRK_OK)
            break;
        for (k = 0, b = 0; k < n; k++)
            if (grp[k])
                scratch[b++] = cells[k];
        st = polish(ctx, ts, sim, w, scratch, b, pb);
    }
    brki_free(&ctx->alloc, da);
    pc->na = a;
    pc->nb = b;
    pc->ga = a ? ga / (double)a : 0.0;
    pc->gb = b ? gb / (double)b : 0.0;
    pc->ia = a ? ia / (double)a : 0.0;
    pc->ib = b ? ib / (double)b : 0.0;
    pc->two = st == BRK_OK && a >= min_cells && b >= min_cells &&
              pc->ga >= ts->gain && pc->gb >= ts->gain &&
              (pc->ia > pc->ib ? pc->ia : pc->ib) >= ts->better &&
              turn_deg(pa, pb) >= ts->min_deg;
    return st;
}

/* The debug log line of a test: partitions i and j, or partition i and
 * its j cells far from R. */
static void log_pieces(const brki_analysis *an, const pieces *pc, int pair,
                       size_t i, size_t j)
{
    brk_ctx *ctx = an->ctx;
    const brk_report *r = an->rep;
    if (pair)
        brki_log(ctx, BRK_LOG_DEBUG,
                 "  partitions %zu and %zu (%.2f and %.2f deg) as two pieces:",
                 i, j, brki_report_part_get(r, i)->pose.theta * 180.0 / BRKI_PI,
                 brki_report_part_get(r, j)->pose.theta * 180.0 / BRKI_PI);
    else
        brki_log(ctx, BRK_LOG_DEBUG,
                 "  partition %zu (%.2f deg; %zu cells %g or more from R) as "
                 "two pieces:", i,
                 brki_report_part_get(r, i)->pose.theta * 180.0 / BRKI_PI, j,
                 an->tune->split.seed_cost);
    brki_log(ctx, BRK_LOG_DEBUG,
             "    %zu cells at %.2f deg and %zu at %.2f deg, %.2f and %.2f "
             "cells nearer to R than under the other's pose, %.2f and %.2f "
             "than under one pose",
             pc->na, pc->pa.theta * 180.0 / BRKI_PI, pc->nb,
             pc->pb.theta * 180.0 / BRKI_PI, pc->ga, pc->gb, pc->ia, pc->ib);
}

/* Partitions i and j, turned less than split.deg apart, where j's cells
 * also lie on R under i's transform: one piece found under two poses, or
 * two pieces side by side (the robot was bumped by a degree or two), each
 * of which lies on R within the distance tolerance under the pose of the
 * other as well. Tested as two_pieces() from their two poses; when they
 * are two, i and j take the poses and the cells (the larger piece the
 * place found first), and *split is set. */
brk_status brki_split_pair(brki_analysis *an, size_t i, size_t j,
                           int *split)
{
    brk_ctx *ctx = an->ctx;
    brk_report *r = an->rep;
    uint16_t *labels = brki_report_labels_of(r);
    const uint32_t *occ = brki_report_cells(r);
    size_t n_cells = brki_report_n_cells(r);
    uint32_t *cells = an->cells;
    brki_report_part *pi = brki_report_part_at(r, i);
    brki_report_part *pj = brki_report_part_at(r, j);
    pieces pc;
    size_t k, n = 0;
    uint8_t *grp;
    brk_status st;
    *split = 0;
    pc.pa = pi->pose;
    pc.pb = pj->pose;
    if (!an->tune->split.pairs ||
        turn_deg(&pc.pa, &pc.pb) >= an->tune->split.deg)
        return BRK_OK;
    for (k = 0; k < n_cells; k++)
        if (labels[k] == i + 1 || labels[k] == j + 1)
            cells[n++] = occ[k];
    if (n < 2 * an->min_cells)
        return BRK_OK;
    st = two_pieces(an, cells, n, &grp, &pc);
    if (st == BRK_OK) {
        log_pieces(an, &pc, 1, i, j);
        brki_log(ctx, BRK_LOG_DEBUG, "    %s",
                 pc.two ? "two partitions" : "one");
    }
    if (st == BRK_OK && pc.two) {
        /* the larger piece takes the place found first */
        size_t q = 0, first = i < j ? i : j, second = i < j ? j : i;
        int a_first = pc.na >= pc.nb;
        brki_report_part *pf = brki_report_part_at(r, first);
        brki_report_part *ps = brki_report_part_at(r, second);
        pf->pose = a_first ? pc.pa : pc.pb;
        ps->pose = a_first ? pc.pb : pc.pa;
        pf->cells = a_first ? pc.na : pc.nb;
        ps->cells = a_first ? pc.nb : pc.na;
        for (k = 0; k < n_cells; k++)
            if (labels[k] == i + 1 || labels[k] == j + 1)
                labels[k] =
                    (uint16_t)((grp[q++] == !a_first ? first : second) + 1);
        brki_mask_near(an->mk, &pi->pose, (uint64_t *)an->near[i]);
        brki_mask_near(an->mk, &pj->pose, (uint64_t *)an->near[j]);
        *split = 1;
    }
    brki_free(&ctx->alloc, grp);
    return st;
}

/* A partition that holds a second piece turned a little from its own (a
 * degree or two: within the distance tolerance, the final labelling gave
 * it those cells): its cells that lie split.seed_cost or more from R under
 * its pose are registered alone near that pose, and the partition is
 * tested as two_pieces() from the two poses. The smaller piece becomes a
 * new partition, the last found; *added is set. */
brk_status brki_split_off(brki_analysis *an, size_t i, size_t n_near,
                          int *added)
{
    brk_ctx *ctx = an->ctx;
    const brki_tune_split *ts = &an->tune->split;
    brk_report *r = an->rep;
    uint16_t *labels = brki_report_labels_of(r);
    const uint32_t *occ = brki_report_cells(r);
    size_t n_cells = brki_report_n_cells(r);
    uint32_t *cells = an->cells, *scratch = an->region;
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
    if (!ts->one)
        return BRK_OK;
    pc.pa = pc.pb = brki_report_part_get(r, i)->pose;
    c = cos(pc.pa.theta);
    sn = sin(pc.pa.theta);
    for (k = 0; k < n_cells; k++)
        if (labels[k] == i + 1)
            cells[n++] = occ[k];
    if (n < 2 * an->min_cells)
        return BRK_OK;
    st = brki_sim_cache_ref(ctx, &an->cache, an->reference, NULL, &sim);
    if (st != BRK_OK)
        return st;
    for (k = 0; k < n; k++)
        if (cell_cost(sim, an->map->width, cells[k], c, sn, &pc.pa) >=
            ts->seed_cost)
            scratch[ns++] = cells[k];
    if (2 * ns < an->min_cells)
        return BRK_OK;
    t0 = brki_now();
    st = place_near(an, scratch, ns, &pc.pb, &have);
    t1 = brki_now();
    if (st != BRK_OK || !have)
        return st;
    st = two_pieces(an, cells, n, &grp, &pc);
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
        for (k = 0, q = 0; k < n_cells; k++)
            if (labels[k] == i + 1 && grp[q++] == b_new)
                on += (size_t)brki_bit(an->near[o], k);
        if (on > most) {
            most = on;
            other = o;
        }
    }
    verdict = !pc.two ? ONE
              : (double)most < ts->other * (double)piece ? NEW_PART
              : turn_deg(&brki_report_part_get(r, other)->pose,
                         b_new ? &pc.pb : &pc.pa) < ts->min_deg
                  ? TO_OTHER
                  : ONE_ALIKE;
    log_pieces(an, &pc, 0, i, ns);
    brki_log(ctx, BRK_LOG_DEBUG, "    (%.3f s to register the %zu cells, %.3f s "
             "for the rest)", t1 - t0, ns, brki_now() - t1);
    brki_log(ctx, BRK_LOG_DEBUG,
             "    %zu of the piece's %zu cells lie on R under the pose of "
             "another partition (%zu): %s", most, piece, other,
             verdict_text[verdict]);
    if (verdict == NEW_PART) {
        brki_report_part np = *brki_report_part_get(r, i);
        np.pose = b_new ? pc.pb : pc.pa;
        np.cells = piece;
        other = brki_report_n_parts(r);
        st = brki_report_add_part(ctx, r, &np);
    } else if (verdict == TO_OTHER) {
        brki_report_part_at(r, other)->cells += piece;
    }
    if (st == BRK_OK && (verdict == NEW_PART || verdict == TO_OTHER)) {
        /* the piece's cells go to partition `other`, new or found */
        brki_report_part *p = brki_report_part_at(r, i);
        p->pose = b_new ? pc.pa : pc.pb;
        p->cells = n - piece;
        for (k = 0, q = 0; k < n_cells; k++)
            if (labels[k] == i + 1 && grp[q++] == b_new)
                labels[k] = (uint16_t)(other + 1);
        *added = verdict == NEW_PART;
    }
    brki_free(&ctx->alloc, grp);
    return st;
}
