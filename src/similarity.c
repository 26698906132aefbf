/* similarity.c - Psi_1 = -D_psi + c_lock (agr - dis) (Birk and Carpin 2006)
 * from Manhattan distance transforms, and the coarse levels the search
 * runs on. What exactly is computed is written down in brk_register_arw(3);
 * the comments here refer to it.
 *
 * Reference side. A reference cell has weight w = ref_weight (255 without
 * one) when it is occupied, 0 otherwise. The cost image is
 *   C(q) = min(dist_max, min over r with w_r > 0 of |q - r|_1 + pen(w_r)),
 *   pen(w) = (1 - w / 255) dist_max,
 * the Manhattan distance transform seeded with pen() instead of 0, so that
 * down-weighted (already explained) cells attract less: brki_dt_l1_seeded
 * (dt.h) gives it exactly; with weights 255 and 0 only it equals
 * brki_dt_l1() truncated at dist_max, and a few distinct weights take one
 * brki_dt_l1() each (ref_cost).
 *
 * Map side. The participating cells (occupied, and map_mask nonzero) and the
 * truncated Manhattan distance transform of them (brki_dt_l1_u8 or _u16)
 * in the map's own frame, for the reference-to-map half of D_psi. */
#include "similarity.h"
#include "dt.h"
#include "registration.h" /* brki_map_part */
#include "simd.h"

#include <math.h>
#include <stddef.h>
#include <string.h>


/* The loops of ref_cost. */
BRKI_HOT static void mask_of_weight(const uint8_t *restrict wv, size_t n,
                                    uint8_t w, uint8_t *restrict out)
{
    size_t i;
    for (i = 0; i < n; i++)
        out[i] = wv[i] == w;
}

BRKI_HOT static void lower_cost(const uint32_t *restrict dt, size_t n,
                                float pen, float *restrict cost)
{
    size_t i;
    for (i = 0; i < n; i++) {
        float c = (float)dt[i] + pen;
        cost[i] = c < cost[i] ? c : cost[i];
    }
}

/* The weighted cost image (see the top of the file) from the weights wv
 * (nw distinct nonzero ones, seen[w] set for each) into cost: one exact L1
 * transform (brki_dt_l1) per distinct weight when there are few, combined
 * as min(d + pen(w)); the seeded two-pass transform else. A single weight
 * is transformed in cost's own memory and left there as integer
 * distances d, to be taken as min(dist_max, d + *pen_out): then 1 is
 * returned; two or three need dt and scratch (n elements each). */
static int ref_cost(const brki_sim *s, const uint8_t *wv, size_t nw,
                    const unsigned char *seen, float *cost,
                    uint8_t *scratch, uint32_t *dt, float *pen_out)
{
    size_t n = s->rw * s->rh, i;
    float dm = (float)s->dist_max;
    int w;
    if (nw > 3) {
        for (i = 0; i < n; i++)
            cost[i] = wv[i] ? (float)((1.0 - wv[i] / 255.0) * s->dist_max)
                            : dm;
        brki_dt_l1_seeded(cost, s->rw, s->rh, dm);
        return 0;
    }
    if (nw == 1) {
        float pen = 0.0f;
        for (w = 255; w > 0; w--)
            if (seen[w])
                pen = (float)((1.0 - w / 255.0) * s->dist_max);
        /* the distances as integers in cost's memory: the caller takes
         * each as min(dist_max, d + pen) as it passes */
        brki_dt_l1(wv, s->rw, s->rh, (uint32_t)s->dist_max,
                   (uint32_t *)(void *)cost);
        *pen_out = pen;
        return 1;
    }
    for (i = 0; i < n; i++)
        cost[i] = dm;
    for (w = 255; w > 0; w--) {
        float pen;
        if (!seen[w])
            continue;
        pen = (float)((1.0 - w / 255.0) * s->dist_max);
        mask_of_weight(wv, n, (uint8_t)w, scratch);
        brki_dt_l1(scratch, s->rw, s->rh, (uint32_t)s->dist_max, dt);
        lower_cost(dt, n, pen, cost);
    }
    return 0;
}

void brki_sim_free(brki_sim *s)
{
    int l;
    const brk_allocator *a;
    if (!s || !s->alloc)
        return;
    a = s->alloc;
    for (l = 0; l < BRKI_SIM_MAX_LEVELS; l++) {
        brki_sim_level *lv = &s->lv[l];
        if (!s->ref_borrowed)
            brki_free(a, lv->v);
        brki_free(a, lv->fx);
        brki_free(a, lv->fy);
        if (lv->px != s->mx) {
            brki_free(a, lv->px);
            brki_free(a, lv->py);
            brki_free(a, lv->pw);
        }
    }
    if (!s->ref_borrowed) {
        brki_free(a, s->rc);
        brki_free(a, s->refx);
        brki_free(a, s->refy);
        brki_free(a, s->refw);
        brki_free(a, s->bstart);
    }
    brki_free(a, s->mx);
    brki_free(a, s->my);
    brki_free(a, s->ex);
    brki_free(a, s->ey);
    if (!s->mdt_borrowed) {
        brki_free(a, s->mdt);
        brki_free(a, s->mdt8);
    }
    memset(s, 0, sizeof *s);
}

/* share[w] = w / 255, the agreement a reference cell of weight w gives
 * (a table: a division per cell is slow). */
static void weight_shares(double *share)
{
    int w;
    for (w = 0; w < 256; w++)
        share[w] = w / 255.0;
}

/* Reference-side images of coarse level l from the block weights and
 * flags of that level (bwmax: largest weight in the block; bflag: union of
 * the cells' flags). */
static brk_status build_ref_level(brk_ctx *ctx, brki_sim *s, int l,
                                  const uint8_t *bwmax, const uint8_t *bflag,
                                  size_t bw, size_t bh, int all_full)
{
    brki_sim_level *lv = &s->lv[l];
    size_t f = (size_t)1 << l, i, n = bw * bh;
    double share[256];
    float dmax;
    weight_shares(share);
    lv->f = (int)f;
    lv->w = bw;
    lv->h = bh;
    if (!lv->v) /* else kept from an earlier build of this size */
        lv->v = brki_alloc_n(&ctx->alloc, n, sizeof *lv->v);
    if (!lv->v)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory (level %d)", l);
    dmax = (float)(s->dist_max / (double)f);
    if (dmax < 3.0f)
        dmax = 3.0f;
    if (all_full) {
        /* every weight 255: the plain transform, truncated, computed in
         * the value image's memory and converted in place */
        uint32_t cap = (uint32_t)ceil(dmax);
        brki_dt_l1(bwmax, bw, bh, cap, (uint32_t *)(void *)lv->v);
        for (i = 0; i < n; i++) {
            uint32_t d;
            memcpy(&d, &lv->v[i], sizeof d);
            lv->v[i] = (float)d < dmax ? (float)d : dmax;
        }
    } else {
        for (i = 0; i < n; i++)
            lv->v[i] = bwmax[i] ? (float)(1.0 - share[bwmax[i]]) * dmax
                                : dmax;
        brki_dt_l1_seeded(lv->v, bw, bh, dmax);
    }
    {
        size_t known = 0, walls = 0;
        for (i = 0; i < n; i++) {
            double agree = 0.0;
            if (bwmax[i])
                agree = share[bwmax[i]];
            else if (bflag[i] & BRKI_SIM_FREE)
                agree = -1.0;
            lv->v[i] = (float)(-lv->v[i] + s->c_lock * agree);
            known += (bflag[i] & BRKI_SIM_KNOWN) != 0;
            walls += (bflag[i] & BRKI_SIM_KNOWN) && bwmax[i];
        }
        lv->wall_share = known ? (float)((double)walls / (double)known)
                               : 0.0f;
    }
    lv->vout = -dmax;
    return BRK_OK;
}

/* One row of halve(): out[x] the largest (max) or the union (else) of
 * r0 and r1 at 2x and 2x + 1 (2x alone at the end of an odd row). out may
 * be r0 itself: it never overtakes what is still to be read. */
BRKI_HOT static void halve_row(const uint8_t *r0, const uint8_t *r1, size_t w,
                               uint8_t *out, int max)
{
    size_t x, n = w / 2;
    if (max) {
        for (x = 0; x < n; x++) {
            uint8_t a = r0[2 * x] > r0[2 * x + 1] ? r0[2 * x] : r0[2 * x + 1];
            uint8_t b = r1[2 * x] > r1[2 * x + 1] ? r1[2 * x] : r1[2 * x + 1];
            out[x] = a > b ? a : b;
        }
        if (w & 1u)
            out[n] = r0[2 * n] > r1[2 * n] ? r0[2 * n] : r1[2 * n];
    } else {
        for (x = 0; x < n; x++)
            out[x] = (uint8_t)(r0[2 * x] | r0[2 * x + 1] | r1[2 * x] |
                               r1[2 * x + 1]);
        if (w & 1u)
            out[n] = (uint8_t)(r0[2 * n] | r1[2 * n]);
    }
}

/* Halves block weights and flags: (w, h) -> (ceil(w/2), ceil(h/2)), in
 * place (the output never overtakes the input). */
static void halve(uint8_t *bw8, uint8_t *bf, size_t w, size_t h, size_t *ow,
                  size_t *oh)
{
    size_t nw = (w + 1) / 2, nh = (h + 1) / 2, y;
    for (y = 0; y < nh; y++) {
        size_t b1 = 2 * y + 1 < h ? 2 * y + 1 : 2 * y; /* the last row alone */
        halve_row(bw8 + 2 * y * w, bw8 + b1 * w, w, bw8 + y * nw, 1);
        halve_row(bf + 2 * y * w, bf + b1 * w, w, bf + y * nw, 0);
    }
    *ow = nw;
    *oh = nh;
}

size_t brki_sim_thin(const brki_sim_level *lv, size_t most, double *px,
                     double *py, double *pw)
{
    size_t k = lv->n > most ? (lv->n + most - 1) / most : 1, i, j;
    for (i = 0, j = 0; i < lv->n; i += k, j++) {
        px[j] = lv->px[i];
        py[j] = lv->py[i];
        if (pw)
            pw[j] = (lv->pw ? lv->pw[i] : 1.0) * (double)k;
    }
    return j;
}

/* Keeps every k-th point of a level so that at most BRKI_SIM_SEARCH_CAP
 * remain (the search needs the shape, not every cell; Psi_1 itself always
 * takes every cell). Order, and so the rows, are kept. */
static void thin_level(brki_sim_level *lv)
{
    if (lv->n > BRKI_SIM_SEARCH_CAP)
        lv->n = brki_sim_thin(lv, BRKI_SIM_SEARCH_CAP, lv->px, lv->py,
                              lv->pw);
}

/* Map blocks of level l from the points of level l-1, which come in rows
 * of blocks (raster order of their rows): weighted centroids and weights. */
static brk_status build_map_level(brk_ctx *ctx, brki_sim *s, int l,
                                  const brki_sim_level *pv)
{
    brki_sim_level *lv = &s->lv[l];
    size_t f = (size_t)1 << l, bw, i, n = 0, k, ntouch = 0;
    double inv_f = 1.0 / (double)f; /* a power of two: x * inv_f == x / f */
    double *acc;
    size_t *touch;
    long row = -1;
    const brk_allocator *a = &ctx->alloc;
    bw = (s->mw + f - 1) / f;
    acc = brki_calloc(a, bw, 3 * sizeof *acc);
    touch = brki_alloc_n(a, bw, sizeof *touch);
    lv->px = brki_alloc_n(a, pv->n, sizeof *lv->px);
    lv->py = brki_alloc_n(a, pv->n, sizeof *lv->py);
    lv->pw = brki_alloc_n(a, pv->n, sizeof *lv->pw);
    if (!acc || !touch || !lv->px || !lv->py || !lv->pw) {
        brki_free(a, acc);
        brki_free(a, touch);
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory (level %d)", l);
    }
    for (i = 0; i <= pv->n; i++) {
        long r = i < pv->n ? (long)(pv->py[i] * inv_f) : -2;
        double w;
        size_t b;
        if (r != row) {
            for (k = 0; k < ntouch; k++) {
                double *c = acc + 3 * touch[k];
                lv->pw[n] = c[0];
                lv->px[n] = c[1] / c[0];
                lv->py[n] = c[2] / c[0];
                n++;
                c[0] = c[1] = c[2] = 0.0;
            }
            ntouch = 0;
            row = r;
        }
        if (i == pv->n)
            break;
        w = pv->pw ? pv->pw[i] : 1.0;
        b = (size_t)(pv->px[i] * inv_f);
        if (acc[3 * b] == 0.0)
            touch[ntouch++] = b;
        acc[3 * b] += w;
        acc[3 * b + 1] += w * pv->px[i];
        acc[3 * b + 2] += w * pv->py[i];
    }
    lv->n = n;
    brki_free(a, acc);
    brki_free(a, touch);
    return BRK_OK;
}

/* The passes of ref_init over the reference's cells, level 0. */

/* A row of the reference's cell codes as weights (wrow's, or 255 without
 * it, on occupied cells; 0 elsewhere) and flags. */
BRKI_HOT static void ref_row(const uint8_t *restrict row,
                             const uint8_t *restrict wrow, size_t w,
                             uint8_t *restrict wo, uint8_t *restrict fo)
{
    size_t x;
    for (x = 0; x < w; x++) {
        uint8_t occ = row[x] == BRK_CELL_OCCUPIED;
        uint8_t fr = row[x] == BRK_CELL_FREE;
        wo[x] = (uint8_t)(occ * 255u);
        fo[x] = (uint8_t)((occ | fr) * BRKI_SIM_KNOWN + fr * BRKI_SIM_FREE);
    }
    if (wrow)
        for (x = 0; x < w; x++)
            wo[x] = wo[x] ? wrow[x] : 0;
}

/* ref_cost's integer distances d (in cost's memory) as min(dm, d + pen). */
BRKI_HOT static void int_cost(float *cost, size_t n, float pen, float dm)
{
    size_t i;
    for (i = 0; i < n; i++) {
        uint32_t d;
        float c;
        memcpy(&d, &cost[i], sizeof d);
        c = (float)d + pen;
        cost[i] = c < dm ? c : dm;
    }
}

/* BRKI_SIM_INLIER into the flags bf: dt <= 1 (the distance to a cell of
 * any nonzero weight), or cost <= 1 when dt is NULL (every weight the
 * same). */
BRKI_HOT static void inlier_flags(const float *restrict cost,
                                  const uint32_t *restrict dt, size_t n,
                                  uint8_t *restrict bf)
{
    size_t i;
    if (dt)
        for (i = 0; i < n; i++)
            bf[i] |= dt[i] <= 1u ? BRKI_SIM_INLIER : 0;
    else
        for (i = 0; i < n; i++)
            bf[i] |= cost[i] <= 1.0f ? BRKI_SIM_INLIER : 0;
}

/* The level-0 cells packed (brki_sim_rcell): cost, weight and flags. */
BRKI_HOT static void pack_cells(const float *restrict cost,
                                const uint8_t *restrict wv,
                                const uint8_t *restrict bf, size_t n,
                                brki_sim_rcell *restrict rc)
{
    size_t i;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    if (sizeof *rc == 8 && offsetof(brki_sim_rcell, w) == 4 &&
        offsetof(brki_sim_rcell, fl) == 5) {
        /* a cell as one 64-bit word, which the compiler vectorizes */
        for (i = 0; i < n; i++) {
            uint32_t cb;
            uint64_t v;
            memcpy(&cb, &cost[i], sizeof cb);
            v = cb | (uint64_t)wv[i] << 32 | (uint64_t)bf[i] << 40;
            memcpy(&rc[i], &v, sizeof v);
        }
        return;
    }
#endif
    for (i = 0; i < n; i++) {
        rc[i].cost = cost[i];
        rc[i].w = wv[i];
        rc[i].fl = bf[i];
        rc[i].pad[0] = rc[i].pad[1] = 0;
    }
}

/* The value of a map cell landing on each cell: -cost + c_lock * agree,
 * where agree is the share of the cell's weight, or -1 on known free
 * cells of weight 0. v is cost's memory. */
BRKI_HOT static void level0_values(const uint8_t *restrict wv,
                                   const uint8_t *restrict bf,
                                   const double *share, double c_lock,
                                   size_t n, float *v)
{
    size_t i;
    for (i = 0; i < n; i++) {
        double agree = share[wv[i]];
        if (!wv[i] && (bf[i] & BRKI_SIM_FREE))
            agree = -1.0;
        v[i] = (float)(-v[i] + c_lock * agree);
    }
}

BRKI_HOT static void count_known(const uint8_t *bf, size_t n, size_t *known,
                                 size_t *kin)
{
    size_t i, k = 0, ki = 0;
    for (i = 0; i < n; i++) {
        k += (bf[i] & BRKI_SIM_KNOWN) != 0;
        ki += (bf[i] & (BRKI_SIM_KNOWN | BRKI_SIM_INLIER)) ==
              (BRKI_SIM_KNOWN | BRKI_SIM_INLIER);
    }
    *known = k;
    *kin = ki;
}

/* What ref_init works in: the reference's weights and flags, a byte a
 * cell (halved in place for the coarse levels), a row of codes and the
 * distance scratch - the cache's when it lends them (sc). */
typedef struct ref_work {
    const brk_allocator *a;
    brki_sim_cache *sc;
    uint8_t *wv, *bf, *rowbuf;
    uint32_t *dt;
    unsigned char seen[256]; /* the weights that occur                 */
    size_t nw;               /* how many distinct nonzero ones          */
    int full;                /* every weight 255, or no ref_weight      */
} ref_work;

static void ref_work_free(ref_work *rw)
{
    if (!rw->sc) {
        brki_free(rw->a, rw->wv);
        brki_free(rw->a, rw->bf);
        brki_free(rw->a, rw->dt);
    }
    brki_free(rw->a, rw->rowbuf);
}

/* The reference's size and agreement table, its level-0 images (filled
 * anew when reuse: a cache rebuilt for a reference of this size) and the
 * buffers of rw. */
static brk_status ref_alloc(brk_ctx *ctx, brki_sim *s, const brk_grid *ref,
                            int reuse, ref_work *rw)
{
    const brk_allocator *a = rw->a;
    double share[256];
    size_t n;
    int w;
    s->rw = ref->width;
    s->rh = ref->height;
    n = s->rw * s->rh;
    weight_shares(share);
    for (w = 0; w < 256; w++)
        s->agr[w] = (float)share[w];
    rw->rowbuf = brki_malloc(a, s->rw + 1);
    if (rw->sc) {
        rw->wv = rw->sc->wv;
        rw->bf = rw->sc->bf;
    } else {
        rw->wv = brki_malloc(a, n ? n : 1);
        rw->bf = brki_malloc(a, n ? n : 1);
    }
    s->bw = (s->rw + BRKI_SIM_BUCKET - 1) / BRKI_SIM_BUCKET;
    s->bh = (s->rh + BRKI_SIM_BUCKET - 1) / BRKI_SIM_BUCKET;
    if (reuse) {
        memset(s->bstart, 0, (s->bw * s->bh + 1) * sizeof *s->bstart);
    } else {
        s->rc = brki_alloc_n(a, n ? n : 1, sizeof *s->rc);
        s->lv[0].v = brki_alloc_n(a, n ? n : 1, sizeof *s->lv[0].v);
        s->bstart = brki_calloc(a, s->bw * s->bh + 1, sizeof *s->bstart);
    }
    s->nlevels = 1;
    if (!rw->rowbuf || !rw->wv || !rw->bf || !s->rc || !s->lv[0].v ||
        !s->bstart)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory (%zu x %zu "
                          "reference)", s->rw, s->rh);
    return BRK_OK;
}

/* The weights and flags of the reference row by row (ref_row); the cells
 * of nonzero weight counted by bucket, the counts then made offsets
 * (bstart, nref the total), and the weights that occur. */
static void ref_scan(brki_sim *s, const brk_grid *ref,
                     const uint8_t *ref_weight, ref_work *rw)
{
    size_t x, y, i;
    int w;
    memset(rw->seen, 0, sizeof rw->seen);
    for (y = 0; y < s->rh; y++) {
        const uint8_t *row = brki_row_codes(ref, y, rw->rowbuf);
        const uint8_t *wrow = ref_weight ? ref_weight + y * s->rw : NULL;
        uint8_t *wo = rw->wv + y * s->rw, *fo = rw->bf + y * s->rw;
        size_t *bcount = s->bstart + (y / BRKI_SIM_BUCKET) * s->bw + 1;
        ref_row(row, wrow, s->rw, wo, fo);
        for (x = brki_next_set(wo, 0, s->rw); x < s->rw;
             x = brki_next_set(wo, x + 1, s->rw)) {
            bcount[x / BRKI_SIM_BUCKET]++;
            rw->seen[wo[x]] = 1;
        }
    }
    rw->nw = 0;
    for (w = 1; w < 256; w++)
        rw->nw += rw->seen[w];
    for (i = 0; i < s->bw * s->bh; i++)
        s->bstart[i + 1] += s->bstart[i];
    s->nref = s->bstart[s->bw * s->bh];
}

/* Every weight 255 is the same as no ref_weight (brk_analyze then passes
 * none): cost <= 1 tells the inliers, and the coarse levels take the
 * plain transform. Other weights need the distance scratch, for the
 * inliers and for ref_cost of 2 or 3 weights. */
static brk_status ref_weights(brk_ctx *ctx, const brki_sim *s,
                              const uint8_t *ref_weight, ref_work *rw)
{
    size_t n = s->rw * s->rh;
    rw->full = !ref_weight || (rw->nw == 1 && rw->seen[255]);
    if (s->dist_max < 2.0)
        rw->full = !ref_weight;
    if (rw->full)
        return BRK_OK;
    if (rw->sc) {
        if (!rw->sc->dt)
            rw->sc->dt = brki_alloc_n(rw->a, n ? n : 1, sizeof *rw->sc->dt);
        rw->dt = rw->sc->dt;
    } else {
        rw->dt = brki_alloc_n(rw->a, n ? n : 1, sizeof *rw->dt);
    }
    if (!rw->dt)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory");
    return BRK_OK;
}

/* The level-0 cost image, made in the level-0 value image's memory (each
 * cell then takes it over in place, level0_cells), with the packed cells'
 * memory, filled only afterwards, as the transforms' scratch; and, with
 * weights other than 255, the distance to a cell of any nonzero weight
 * (the inliers: within 1 cell) in dt. Returns ref_cost's value, *pen its
 * penalty. */
static int ref_level0_cost(brki_sim *s, ref_work *rw, float *pen)
{
    int ints = ref_cost(s, rw->wv, rw->nw, rw->seen, s->lv[0].v,
                        (uint8_t *)(void *)s->rc, rw->dt, pen);
    if (!rw->full)
        brki_dt_l1(rw->wv, s->rw, s->rh, 2u, rw->dt);
    return ints;
}

/* Room for the nref cells of nonzero weight in refx, refy, refw (a
 * rebuild's are kept when large enough). */
static brk_status ref_lists(brk_ctx *ctx, brki_sim *s, int reuse)
{
    const brk_allocator *a = &ctx->alloc;
    if (!reuse || s->nref_cap < s->nref) {
        brki_free(a, s->refx);
        brki_free(a, s->refy);
        brki_free(a, s->refw);
        s->refx = brki_alloc_n(a, s->nref, sizeof *s->refx);
        s->refy = brki_alloc_n(a, s->nref, sizeof *s->refy);
        s->refw = brki_alloc_n(a, s->nref, sizeof *s->refw);
        s->nref_cap = s->nref;
    }
    if (!s->refx || !s->refy || !s->refw) {
        s->nref_cap = 0;
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory (reference "
                          "cells)");
    }
    return BRK_OK;
}

/* Each level-0 cell's cost (ref_cost's integer distances taken as
 * min(dist_max, d + pen) when ints), inlier flag, packed cell and value,
 * in passes simple enough to vectorize; and the share of known cells that
 * are inliers (the chance of a map cell landing on one). */
static void level0_cells(brki_sim *s, ref_work *rw, float pen, int ints)
{
    size_t n = s->rw * s->rh, known = 0, kin = 0;
    float *cost = s->lv[0].v;
    double share[256];
    weight_shares(share);
    if (ints)
        int_cost(cost, n, pen, (float)s->dist_max);
    inlier_flags(cost, rw->full ? NULL : rw->dt, n, rw->bf);
    pack_cells(cost, rw->wv, rw->bf, n, s->rc);
    level0_values(rw->wv, rw->bf, share, s->c_lock, n, s->lv[0].v);
    count_known(rw->bf, n, &known, &kin);
    s->chance_inlier = known ? (double)kin / (double)known : 0.0;
}

/* The cells of nonzero weight by bucket (raster order inside each), for
 * the reference-to-map half: coordinates and agreement. */
static brk_status bucket_cells(brk_ctx *ctx, brki_sim *s, const uint8_t *wv)
{
    size_t x, y, *fill;
    fill = brki_alloc_n(&ctx->alloc, s->bw * s->bh + 1, sizeof *fill);
    if (!fill)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory (reference "
                          "cells)");
    memcpy(fill, s->bstart, (s->bw * s->bh + 1) * sizeof *fill);
    for (y = 0; y < s->rh; y++) {
        size_t *frow = fill + (y / BRKI_SIM_BUCKET) * s->bw;
        const uint8_t *wrow = wv + y * s->rw;
        for (x = brki_next_set(wrow, 0, s->rw); x < s->rw;
             x = brki_next_set(wrow, x + 1, s->rw)) {
            size_t k = frow[x / BRKI_SIM_BUCKET]++;
            s->refx[k] = (int32_t)x;
            s->refy[k] = (int32_t)y;
            s->refw[k] = s->agr[wrow[x]];
        }
    }
    brki_free(&ctx->alloc, fill);
    return BRK_OK;
}

/* Level 0 as blocks of one cell, then the coarse levels 1..levels-1 as
 * far as the grid halves: the weights and flags halved level by level (in
 * place), each level's images built from them. */
static brk_status ref_coarse(brk_ctx *ctx, brki_sim *s, ref_work *rw,
                             int levels)
{
    size_t cw = s->rw, ch = s->rh;
    int l;
    s->lv[0].f = 1;
    s->lv[0].w = s->rw;
    s->lv[0].h = s->rh;
    s->lv[0].vout = (float)-s->dist_max;
    if (levels > BRKI_SIM_MAX_LEVELS)
        levels = BRKI_SIM_MAX_LEVELS;
    for (l = 1; l < levels; l++) {
        brk_status st;
        if (cw == 1 && ch == 1)
            break;
        halve(rw->wv, rw->bf, cw, ch, &cw, &ch);
        s->nlevels = l + 1;
        st = build_ref_level(ctx, s, l, rw->wv, rw->bf, cw, ch, rw->full);
        if (st != BRK_OK)
            return st;
    }
    return BRK_OK;
}

/* The reference side (level 0 and coarse levels 1..levels-1 as far as the
 * grid halves): s->rw .. s->bstart, s->lv[l].f, w, h, v, vout, s->nlevels.
 * Depends on the reference, ref_weight, dist_max and c_lock only. When s
 * already holds the images of a reference of this size (a cache being
 * rebuilt), they are filled anew instead of allocated. sc, when not
 * NULL, lends its scratch (sc->scratch_n == the reference's cells). */
static brk_status ref_init(brk_ctx *ctx, brki_sim *s, const brk_grid *ref,
                           const uint8_t *ref_weight, int levels,
                           brki_sim_cache *sc)
{
    ref_work rw;
    brk_status st;
    float pen = 0.0f;
    int ints = 0;
    int reuse = s->rc && s->rw == ref->width && s->rh == ref->height;

    if (!reuse && s->rc) /* another size: start afresh */
        return brki_error(ctx, BRK_E_INTERNAL,
                          "brk_register_arw: reference side of another size");
    memset(&rw, 0, sizeof rw);
    rw.a = &ctx->alloc;
    rw.sc = sc;
    st = ref_alloc(ctx, s, ref, reuse, &rw);
    if (st == BRK_OK) {
        ref_scan(s, ref, ref_weight, &rw);
        if (s->nref == 0)
            st = brki_error(ctx, BRK_E_EMPTY,
                            "brk_register_arw: the reference has no "
                            "occupied cell%s",
                            ref_weight ? " of nonzero weight" : "");
    }
    if (st == BRK_OK)
        st = ref_weights(ctx, s, ref_weight, &rw);
    if (st == BRK_OK) {
        ints = ref_level0_cost(s, &rw, &pen);
        st = ref_lists(ctx, s, reuse);
    }
    if (st == BRK_OK) {
        level0_cells(s, &rw, pen, ints);
        st = bucket_cells(ctx, s, rw.wv);
    }
    if (st == BRK_OK)
        st = ref_coarse(ctx, s, &rw, levels);
    ref_work_free(&rw);
    return st;
}

/* Frees the reference side, keeps the scratch. */
static void cache_drop_ref(brki_sim_cache *c)
{
    if (c->alloc)
        brki_free(c->alloc, c->weight);
    c->weight = NULL;
    brki_sim_free(&c->ref);
    c->grid = NULL;
    c->valid = 0;
}

void brki_sim_cache_free(brki_sim_cache *c)
{
    if (!c)
        return;
    cache_drop_ref(c);
    if (c->alloc) {
        brki_free(c->alloc, c->mdt);
        brki_free(c->alloc, c->part);
        brki_free(c->alloc, c->wv);
        brki_free(c->alloc, c->bf);
        brki_free(c->alloc, c->dt);
    }
    memset(c, 0, sizeof *c);
}

/* Scratch of at least n elements of size sz in *buf (capacity *cap):
 * kept when large enough, else replaced (contents lost). zero: a new
 * buffer is zeroed. */
static void *cache_scratch(const brk_allocator *a, void **buf, size_t *cap,
                           size_t n, size_t sz, int zero)
{
    if (*buf && *cap >= n)
        return *buf;
    brki_free(a, *buf);
    *buf = zero ? brki_calloc(a, n ? n : 1, sz) : brki_alloc_n(a, n ? n : 1, sz);
    *cap = *buf ? n : 0;
    return *buf;
}

/* Whether the cache holds the reference side for these inputs. */
static int cache_fits(const brki_sim_cache *c, const brk_ctx *ctx,
                      const brk_grid *ref, const uint8_t *ref_weight)
{
    if (!c->valid || c->grid != ref || c->ref.rw != ref->width ||
        c->ref.rh != ref->height ||
        c->ref.dist_max != brki_param(ctx, BRKI_P_DIST_MAX) ||
        c->ref.c_lock != brki_param(ctx, BRKI_P_C_LOCK) ||
        (c->weight != NULL) != (ref_weight != NULL))
        return 0;
    return !ref_weight ||
           memcmp(c->weight, ref_weight, ref->width * ref->height) == 0;
}

/* (Re)builds the cache for these inputs, every level. The images of an
 * earlier build for a reference of the same size are filled anew, not
 * allocated again (brk_analyze rebuilds its cache for each window it
 * registers against the explained cells weighted down, and again for the
 * registrations after it). */
static brk_status cache_build(brk_ctx *ctx, brki_sim_cache *c,
                              const brk_grid *ref, const uint8_t *ref_weight)
{
    brk_status st;
    const brk_allocator *a = &ctx->alloc;
    size_t n = ref->width * ref->height;
    if (c->alloc && c->alloc != a) /* another context's */
        brki_sim_cache_free(c);
    c->valid = 0;
    c->grid = NULL;
    if (c->ref.rc && (c->ref.rw != ref->width || c->ref.rh != ref->height))
        cache_drop_ref(c);
    c->alloc = a;
    c->ref.alloc = a;
    c->ref.dist_max = brki_param(ctx, BRKI_P_DIST_MAX);
    c->ref.c_lock = brki_param(ctx, BRKI_P_C_LOCK);
    if (c->scratch_n != n || !c->wv || !c->bf) {
        brki_free(a, c->wv);
        brki_free(a, c->bf);
        brki_free(a, c->dt);
        c->dt = NULL;
        c->scratch_n = 0;
        c->wv = brki_malloc(a, n ? n : 1);
        c->bf = brki_malloc(a, n ? n : 1);
        if (!c->wv || !c->bf) {
            cache_drop_ref(c);
            return brki_error(ctx, BRK_E_NO_MEMORY,
                              "brk_register_arw: out of memory");
        }
        c->scratch_n = n;
    }
    if (ref_weight) {
        if (!c->weight)
            c->weight = brki_malloc(a, n ? n : 1);
        if (!c->weight) {
            cache_drop_ref(c);
            return brki_error(ctx, BRK_E_NO_MEMORY,
                              "brk_register_arw: out of memory");
        }
        memcpy(c->weight, ref_weight, n);
    } else {
        brki_free(a, c->weight);
        c->weight = NULL;
    }
    st = ref_init(ctx, &c->ref, ref, ref_weight, BRKI_SIM_MAX_LEVELS, c);
    if (st != BRK_OK) {
        cache_drop_ref(c);
        return st;
    }
    c->grid = ref;
    c->valid = 1;
    return BRK_OK;
}

brk_status brki_sim_cache_ref(brk_ctx *ctx, brki_sim_cache *c,
                              const brk_grid *ref, const uint8_t *ref_weight,
                              const brki_sim **out)
{
    if (!cache_fits(c, ctx, ref, ref_weight)) {
        brk_status st = cache_build(ctx, c, ref, ref_weight);
        if (st != BRK_OK)
            return st;
    }
    *out = &c->ref;
    return BRK_OK;
}

/* Points s at the cache's reference side, levels 0..levels-1. */
static void borrow_ref(brki_sim *s, const brki_sim_cache *c, int levels)
{
    const brki_sim *r = &c->ref;
    int l;
    s->ref_borrowed = 1;
    s->rw = r->rw;
    s->rh = r->rh;
    s->rc = r->rc;
    memcpy(s->agr, r->agr, sizeof s->agr);
    s->chance_inlier = r->chance_inlier;
    s->nref = r->nref;
    s->refx = r->refx;
    s->refy = r->refy;
    s->refw = r->refw;
    s->bw = r->bw;
    s->bh = r->bh;
    s->bstart = r->bstart;
    if (levels > BRKI_SIM_MAX_LEVELS)
        levels = BRKI_SIM_MAX_LEVELS;
    s->nlevels = levels < r->nlevels ? levels : r->nlevels;
    if (s->nlevels < 1)
        s->nlevels = 1;
    for (l = 0; l < s->nlevels; l++) {
        s->lv[l].f = r->lv[l].f;
        s->lv[l].w = r->lv[l].w;
        s->lv[l].h = r->lv[l].h;
        s->lv[l].v = r->lv[l].v;
        s->lv[l].vout = r->lv[l].vout;
        s->lv[l].wall_share = r->lv[l].wall_share;
    }
}

/* s->ex, s->ey: the cells of s->mx, s->my (box x0..x1, y0..y1) tile by
 * tile (rows of tiles, raster order inside each), by counting. */
static brk_status tile_cells(brki_sim *s, size_t x0, size_t y0, size_t x1,
                             size_t y1)
{
    size_t tw = (x1 - x0) / BRKI_SIM_TILE + 1;
    size_t nt = tw * ((y1 - y0) / BRKI_SIM_TILE + 1), i, t, sum = 0;
    size_t *at = brki_calloc(s->alloc, nt + 1, sizeof *at);
    s->ex = brki_alloc_n(s->alloc, s->n0, sizeof *s->ex);
    s->ey = brki_alloc_n(s->alloc, s->n0, sizeof *s->ey);
    if (!at || !s->ex || !s->ey) {
        brki_free(s->alloc, at);
        return BRK_E_NO_MEMORY;
    }
#define TILE_OF(i)                                                         \
    ((((size_t)s->my[i] - y0) / BRKI_SIM_TILE) * tw +                       \
     ((size_t)s->mx[i] - x0) / BRKI_SIM_TILE)
    for (i = 0; i < s->n0; i++)
        at[TILE_OF(i)]++;
    for (t = 0; t < nt; t++) {
        size_t c = at[t];
        at[t] = sum;
        sum += c;
    }
    for (i = 0; i < s->n0; i++) {
        size_t k = at[TILE_OF(i)]++;
        s->ex[k] = s->mx[i];
        s->ey[k] = s->my[i];
    }
#undef TILE_OF
    brki_free(s->alloc, at);
    return BRK_OK;
}

/* The participation image: a bit a cell, rows of ws words. */
static void set_bit(uint64_t *b, size_t ws, size_t x, size_t y)
{
    b[y * ws + (x >> 6)] |= (uint64_t)1 << (x & 63);
}

static int get_bit(const uint64_t *b, size_t ws, size_t x, size_t y)
{
    return (int)(b[y * ws + (x >> 6)] >> (x & 63) & 1u);
}

/* Takes map cell (x, y) as participating cell *i of s: its coordinates,
 * the centroid's sums and the participation image wv. */
static void add_cell(brki_sim *s, uint64_t *wv, size_t ws, size_t x,
                     size_t y, size_t *i, double *sx, double *sy)
{
    s->mx[*i] = (double)x;
    s->my[*i] = (double)y;
    (*i)++;
    *sx += (double)x;
    *sy += (double)y;
    set_bit(wv, ws, x - s->mdx0, y - s->mdy0);
}

brk_status brki_sim_init(brk_ctx *ctx, brki_sim *s, const brk_grid *ref,
                         const uint8_t *ref_weight, const brk_grid *map,
                         const uint8_t *map_mask, int levels)
{
    brki_map_part part = brki_map_part_mask(map_mask);
    return brki_sim_init_cached(ctx, s, NULL, ref, ref_weight, map, &part,
                                levels);
}

/* Grows b by the cell (x, y). */
static void box_add(brki_cell_box *b, size_t x, size_t y)
{
    if (x < b->x0) b->x0 = x;
    if (x > b->x1) b->x1 = x;
    if (y < b->y0) b->y0 = y;
    if (y > b->y1) b->y1 = y;
}

size_t brki_map_part_box(const brk_grid *map, const brki_map_part *part,
                         uint8_t *rowbuf, brki_cell_box *b)
{
    const uint8_t *mask = part ? part->mask : NULL;
    const uint32_t *cells = part ? part->cells : NULL;
    size_t w = map->width, h = map->height, n = 0, k, x, y;
    /* listed cells are occupied ones (brki_map_part): taken as they come */
    for (k = 0; cells && k < part->ncells; k++) {
        x = cells[k] % w;
        y = cells[k] / w;
        if (y < h) {
            n++;
            box_add(b, x, y);
        }
    }
    for (y = 0; !cells && y < h; y++) {
        const uint8_t *mrow = mask ? mask + y * w : NULL;
        const uint8_t *row;
        size_t xs = mrow ? brki_next_set(mrow, 0, w) : 0;
        if (xs == w)
            continue;
        row = brki_row_codes(map, y, rowbuf);
        for (x = xs; x < w; x++) {
            if (mrow && !mrow[x] && (x = brki_next_set(mrow, x, w)) == w)
                break;
            if (row[x] == BRK_CELL_OCCUPIED) {
                n++;
                box_add(b, x, y);
            }
        }
    }
    return n;
}

/* The participation image: a bit a cell of mdt's window, rows of ws
 * words; the cache's scratch (zero between uses) when borrowed. */
typedef struct part_bits {
    uint64_t *b;
    size_t ws;
    int borrowed;
} part_bits;

/* mdt's window: the box of the cells grown by dist_max + 1, cut to the
 * map. */
static void mdt_window(brki_sim *s, const brki_cell_box *b)
{
    size_t D = (size_t)s->dist_max + 1;
    s->mdx0 = b->x0 > D ? b->x0 - D : 0;
    s->mdy0 = b->y0 > D ? b->y0 - D : 0;
    s->mdw = (b->x1 + D < s->mw ? b->x1 + D + 1 : s->mw) - s->mdx0;
    s->mdh = (b->y1 + D < s->mh ? b->y1 + D + 1 : s->mh) - s->mdy0;
}

/* The cells' coordinates, mdt (8 bits when dist_max allows) and the
 * participation image: the last two the cache's scratch when there is
 * one, which keeps the large windows of T from being allocated (and
 * faulted in) anew for every registration. */
static brk_status map_alloc(brk_ctx *ctx, brki_sim *s, brki_sim_cache *cache,
                            part_bits *pb)
{
    const brk_allocator *a = &ctx->alloc;
    size_t esz = s->dist_max <= 255.0 ? 1 : sizeof *s->mdt; /* an mdt cell */
    pb->ws = (s->mdw + 63) / 64;
    s->mx = brki_alloc_n(a, s->n0, sizeof *s->mx);
    s->my = brki_alloc_n(a, s->n0, sizeof *s->my);
    if (cache) {
        void *d;
        if (cache->alloc && cache->alloc != a)
            brki_sim_cache_free(cache); /* another context's */
        cache->alloc = a;
        d = cache_scratch(a, &cache->mdt, &cache->mdt_cap, s->mdw * s->mdh,
                          esz, 0);
        if (esz == 1)
            s->mdt8 = d;
        else
            s->mdt = d;
        s->mdt_borrowed = d != NULL;
        pb->b = cache_scratch(a, (void **)&cache->part, &cache->part_cap,
                              pb->ws * s->mdh, sizeof *pb->b, 1);
        pb->borrowed = pb->b != NULL;
    } else {
        if (esz == 1)
            s->mdt8 = brki_malloc(a, s->mdw * s->mdh);
        else
            s->mdt = brki_alloc_n(a, s->mdw * s->mdh, sizeof *s->mdt);
        pb->b = brki_calloc(a, pb->ws * s->mdh, sizeof *pb->b);
    }
    if (!s->mx || !s->my || (!s->mdt && !s->mdt8) || !pb->b)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_register_arw: out of "
                          "memory (%zu x %zu map)", s->mw, s->mh);
    return BRK_OK;
}

/* The participating cells (listed ones in their order, else in raster
 * order inside the box b) into s->mx, s->my and the participation image;
 * *sx, *sy the sums of their coordinates. */
static void map_cells(brki_sim *s, const brk_grid *map,
                      const brki_map_part *part, const brki_cell_box *b,
                      uint8_t *rowbuf, const part_bits *pb, double *sx,
                      double *sy)
{
    const uint8_t *mask = part ? part->mask : NULL;
    const uint32_t *cells = part ? part->cells : NULL;
    size_t i = 0, k, x, y;
    for (k = 0; cells && k < part->ncells; k++) {
        x = cells[k] % s->mw;
        y = cells[k] / s->mw;
        if (y < s->mh)
            add_cell(s, pb->b, pb->ws, x, y, &i, sx, sy);
    }
    for (y = b->y0; !cells && y <= b->y1; y++) {
        const uint8_t *mrow = mask ? mask + y * s->mw : NULL;
        const uint8_t *row;
        size_t xs = mrow ? brki_next_set(mrow, b->x0, b->x1 + 1) : b->x0;
        if (xs > b->x1)
            continue;
        row = brki_row_codes(map, y, rowbuf);
        for (x = xs; x <= b->x1; x++) {
            if (mrow && !mrow[x] &&
                (x = brki_next_set(mrow, x, b->x1 + 1)) > b->x1)
                break;
            if (row[x] == BRK_CELL_OCCUPIED)
                add_cell(s, pb->b, pb->ws, x, y, &i, sx, sy);
        }
    }
}

/* The box, centroid (from the sums sx, sy) and RMS radius (at least 1)
 * of the cells. */
static void map_shape(brki_sim *s, const brki_cell_box *b, double sx,
                      double sy)
{
    double r2 = 0;
    size_t i;
    s->bx0 = (double)b->x0;
    s->by0 = (double)b->y0;
    s->bx1 = (double)b->x1;
    s->by1 = (double)b->y1;
    s->cx = sx / (double)s->n0;
    s->cy = sy / (double)s->n0;
    for (i = 0; i < s->n0; i++)
        r2 += (s->mx[i] - s->cx) * (s->mx[i] - s->cx) +
              (s->my[i] - s->cy) * (s->my[i] - s->cy);
    s->radius = sqrt(r2 / (double)s->n0);
    if (s->radius < 1.0)
        s->radius = 1.0;
}

/* iso[i]: whether cell i is isolated - no other participating cell in the
 * 5 x 5 square about it: salt noise; the dots of a sparse map's walls lie
 * closer together - all 0 when most cells are. The coarse levels leave
 * isolated cells out. */
static void isolated_cells(const brki_sim *s, const part_bits *pb,
                           uint8_t *iso)
{
    /* the 24 neighbours, nearest first: a wall cell mostly has one right
     * beside it */
    static const signed char nb[24][2] = {
        {-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-1, -1}, {1, -1}, {-1, 1},
        {1, 1}, {-2, 0}, {2, 0}, {0, -2}, {0, 2}, {-2, -1}, {2, -1},
        {-2, 1}, {2, 1}, {-1, -2}, {1, -2}, {-1, 2}, {1, 2}, {-2, -2},
        {2, -2}, {-2, 2}, {2, 2}};
    size_t niso = 0, i;
    for (i = 0; i < s->n0; i++) {
        long cx = (long)s->mx[i] - (long)s->mdx0;
        long cy = (long)s->my[i] - (long)s->mdy0;
        int alone = 1, q;
        for (q = 0; q < 24 && alone; q++) {
            long xx = cx + nb[q][0], yy = cy + nb[q][1];
            if (xx >= 0 && yy >= 0 && xx < (long)s->mdw &&
                yy < (long)s->mdh &&
                get_bit(pb->b, pb->ws, (size_t)xx, (size_t)yy))
                alone = 0;
        }
        iso[i] = (uint8_t)alone;
        niso += (size_t)alone;
    }
    if (2 * niso > s->n0)
        memset(iso, 0, s->n0);
}

/* Gives the participation image back: the cache's zeroed (word by word
 * under the cells, or whole after an error on the way), else freed. */
static void part_bits_release(const brk_allocator *a, const brki_sim *s,
                              part_bits *pb, int complete)
{
    size_t i;
    if (pb->borrowed && complete) {
        for (i = 0; i < s->n0; i++)
            pb->b[((size_t)s->my[i] - s->mdy0) * pb->ws +
                  (((size_t)s->mx[i] - s->mdx0) >> 6)] = 0;
    } else if (pb->borrowed) {
        memset(pb->b, 0, pb->ws * s->mdh * sizeof *pb->b);
    } else {
        brki_free(a, pb->b);
    }
    pb->b = NULL;
}

/* The map side, level 0: the participating cells, their shape, the
 * tiled copy, the truncated distance transform of them in the map's
 * frame (mdt) and, in *iso, the cells the coarse levels leave out. */
static brk_status map_side(brk_ctx *ctx, brki_sim *s, brki_sim_cache *cache,
                           const brk_grid *map, const brki_map_part *part,
                           uint8_t **iso)
{
    const brk_allocator *a = &ctx->alloc;
    brki_cell_box b = {(size_t)-1, (size_t)-1, 0, 0};
    part_bits pb = {NULL, 0, 0};
    double sx = 0, sy = 0;
    brk_status st = BRK_OK;
    uint8_t *rowbuf = brki_malloc(a, s->mw + 1);
    if (!rowbuf)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_register_arw: out of "
                          "memory");
    s->n0 = brki_map_part_box(map, part, rowbuf, &b);
    if (s->n0 == 0) {
        brki_free(a, rowbuf);
        return brki_error(ctx, BRK_E_EMPTY,
                          "brk_register_arw: the map has no occupied cell%s",
                          part && (part->mask || part->cells)
                              ? " inside map_mask" : "");
    }
    mdt_window(s, &b);
    st = map_alloc(ctx, s, cache, &pb);
    if (st == BRK_OK) {
        map_cells(s, map, part, &b, rowbuf, &pb, &sx, &sy);
        map_shape(s, &b, sx, sy);
        st = tile_cells(s, b.x0, b.y0, b.x1, b.y1);
        if (st != BRK_OK)
            st = brki_error(ctx, st, "brk_register_arw: out of memory");
    }
    if (st == BRK_OK) {
        if (s->mdt8)
            brki_dt_l1_u8(pb.b, pb.ws, s->mdw, s->mdh, (uint8_t)s->dist_max,
                          s->mdt8);
        else
            brki_dt_l1_u16(pb.b, pb.ws, s->mdw, s->mdh,
                           (uint16_t)s->dist_max, s->mdt);
        *iso = brki_alloc_n(a, s->n0, sizeof **iso);
        if (*iso)
            isolated_cells(s, &pb, *iso);
        else
            st = brki_error(ctx, BRK_E_NO_MEMORY, "brk_register_arw: out "
                            "of memory");
    }
    part_bits_release(a, s, &pb, st == BRK_OK);
    brki_free(a, rowbuf);
    return st;
}

/* The reference side: the cache's (built first when it holds another),
 * or prepared here. */
static brk_status sim_reference(brk_ctx *ctx, brki_sim *s,
                                brki_sim_cache *cache, const brk_grid *ref,
                                const uint8_t *ref_weight, int levels)
{
    if (!cache)
        return ref_init(ctx, s, ref, ref_weight, levels, NULL);
    if (!cache_fits(cache, ctx, ref, ref_weight)) {
        brk_status st = cache_build(ctx, cache, ref, ref_weight);
        if (st != BRK_OK)
            return st;
    }
    borrow_ref(s, cache, levels);
    return BRK_OK;
}

/* Level 0's points: the cells themselves, or a copy of them when there
 * are more than the search takes (thin_level then thins the copy). */
static brk_status level0_points(brk_ctx *ctx, brki_sim *s)
{
    brki_sim_level *lv = &s->lv[0];
    lv->n = s->n0;
    lv->px = s->mx;
    lv->py = s->my;
    lv->pw = NULL;
    if (s->n0 <= BRKI_SIM_SEARCH_CAP)
        return BRK_OK;
    lv->px = brki_alloc_n(&ctx->alloc, s->n0, sizeof *lv->px);
    lv->py = brki_alloc_n(&ctx->alloc, s->n0, sizeof *lv->py);
    if (!lv->px || !lv->py)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_register_arw: out "
                          "of memory");
    memcpy(lv->px, s->mx, s->n0 * sizeof *s->mx);
    memcpy(lv->py, s->my, s->n0 * sizeof *s->my);
    return BRK_OK;
}

/* The coarse map levels, as many as the reference has: level 1 from the
 * cells that are not isolated, each further level from the one below. */
static brk_status map_levels(brk_ctx *ctx, brki_sim *s, const uint8_t *iso)
{
    const brk_allocator *a = &ctx->alloc;
    brki_sim_level coarse0;
    brk_status st = BRK_OK;
    double *cpx = brki_alloc_n(a, s->n0, sizeof *cpx);
    double *cpy = brki_alloc_n(a, s->n0, sizeof *cpy);
    size_t i;
    int l;
    memset(&coarse0, 0, sizeof coarse0);
    if (!cpx || !cpy)
        st = brki_error(ctx, BRK_E_NO_MEMORY, "brk_register_arw: out of "
                        "memory");
    for (i = 0; st == BRK_OK && i < s->n0; i++)
        if (!iso[i]) {
            cpx[coarse0.n] = s->mx[i];
            cpy[coarse0.n] = s->my[i];
            coarse0.n++;
        }
    coarse0.px = cpx;
    coarse0.py = cpy;
    for (l = 1; st == BRK_OK && l < s->nlevels; l++)
        st = build_map_level(ctx, s, l, l == 1 ? &coarse0 : &s->lv[l - 1]);
    brki_free(a, cpx);
    brki_free(a, cpy);
    return st;
}

/* Every level's points thinned for the search (only now: each level is
 * built from the full one below) and as float, for its evaluations. */
static brk_status search_points(brk_ctx *ctx, brki_sim *s)
{
    size_t i;
    int l;
    for (l = 0; l < s->nlevels; l++) {
        brki_sim_level *lv = &s->lv[l];
        thin_level(lv);
        lv->fx = brki_alloc_n(&ctx->alloc, lv->n ? lv->n : 1, sizeof *lv->fx);
        lv->fy = brki_alloc_n(&ctx->alloc, lv->n ? lv->n : 1, sizeof *lv->fy);
        if (!lv->fx || !lv->fy)
            return brki_error(ctx, BRK_E_NO_MEMORY, "brk_register_arw: out "
                              "of memory");
        for (i = 0; i < lv->n; i++) {
            lv->fx[i] = (float)lv->px[i];
            lv->fy[i] = (float)lv->py[i];
        }
    }
    return BRK_OK;
}

brk_status brki_sim_init_cached(brk_ctx *ctx, brki_sim *s,
                                brki_sim_cache *cache, const brk_grid *ref,
                                const uint8_t *ref_weight,
                                const brk_grid *map,
                                const brki_map_part *part, int levels)
{
    uint8_t *iso = NULL;
    brk_status st;

    memset(s, 0, sizeof *s);
    s->alloc = &ctx->alloc;
    s->dist_max = brki_param(ctx, BRKI_P_DIST_MAX);
    s->c_lock = brki_param(ctx, BRKI_P_C_LOCK);
    s->mw = map->width;
    s->mh = map->height;
    st = map_side(ctx, s, cache, map, part, &iso);
    if (st == BRK_OK)
        st = sim_reference(ctx, s, cache, ref, ref_weight, levels);
    if (st == BRK_OK)
        st = level0_points(ctx, s);
    if (st == BRK_OK)
        st = map_levels(ctx, s, iso);
    if (st == BRK_OK)
        st = search_points(ctx, s);
    brki_free(&ctx->alloc, iso);
    if (st != BRK_OK)
        brki_sim_free(s);
    return st;
}

/* Point (x, y) of type T under the transform a, b, tx, ty (in scope):
 * into cx[i], cy[i] the cell of the W x H image it lands in, or -1 (and 0)
 * off it; computed in T, the precision of the caller. */
#define LEVEL_CELL(T, x, y, i)                                             \
    do {                                                                   \
        T gx_ = a * (x) - b * (y) + tx;                                    \
        T gy_ = b * (x) + a * (y) + ty;                                    \
        int in_ = (gx_ >= (T)0) & (gy_ >= (T)0) & (gx_ < W) & (gy_ < H);   \
        cx[i] = in_ ? (int32_t)gx_ : -1;                                   \
        cy[i] = in_ ? (int32_t)gy_ : 0;                                    \
    } while (0)

/* The cell of the value image under each of n points (-1 off the image):
 * the arithmetic of the evaluation, apart from its sum, so that it can run
 * in vector registers. */
BRKI_HOT static void level_cells(const double *restrict px,
                                const double *restrict py, size_t n,
                                size_t stride,
                                double a, double b, double tx, double ty,
                                double W, double H, int32_t *restrict cx,
                                int32_t *restrict cy)
{
    size_t i;
    for (i = 0; i < n; i++)
        LEVEL_CELL(double, px[i * stride], py[i * stride], i);
}

/* The same in single precision, for the search's evaluations of a level
 * (at most BRKI_SIM_SEARCH_CAP points): twice the lanes of a vector, and a
 * cell's coordinates are off by 1e-3 cells at most. */
BRKI_HOT static void level_cells_f(const float *restrict px,
                                  const float *restrict py, size_t n,
                                  float a, float b, float tx, float ty,
                                  float W, float H, int32_t *restrict cx,
                                  int32_t *restrict cy)
{
    size_t i;
    for (i = 0; i < n; i++)
        LEVEL_CELL(float, px[i], py[i], i);
}
#undef LEVEL_CELL

/* The same for reference cells into the map's distance window: the
 * inverse transform (c, sn, tx, ty of the pose), offset by (ox, oy). */
BRKI_HOT static void ref_cells(const int32_t *restrict rx,
                              const int32_t *restrict ry, size_t n,
                              size_t stride, double c, double sn, double tx,
                              double ty, double ox, double oy, double W,
                              double H, int32_t *restrict cx,
                              int32_t *restrict cy)
{
    size_t i;
    for (i = 0; i < n; i++) {
        double dx = rx[i * stride] - tx;
        double dy = ry[i * stride] - ty;
        double mx = c * dx + sn * dy + 0.5 - ox;
        double my = -sn * dx + c * dy + 0.5 - oy;
        int in = (mx >= 0.0) & (my >= 0.0) & (mx < W) & (my < H);
        cx[i] = in ? (int32_t)mx : -1;
        cy[i] = in ? (int32_t)my : 0;
    }
}

double brki_sim_eval_level(const brki_sim *s, int l, const brk_pose2 *pose)
{
    const brki_sim_level *lv = &s->lv[l];
    double c = cos(pose->theta), sn = sin(pose->theta);
    double inv = 1.0 / (double)lv->f;
    double tx = (pose->tx + 0.5) * inv, ty = (pose->ty + 0.5) * inv;
    double a = c * inv, b = sn * inv;
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    double W = (double)lv->w, H = (double)lv->h;
    size_t i, j, n = lv->n, w = lv->w;
    const float *px = lv->fx, *py = lv->fy;
    const double *pw = lv->pw;
    const float *v = lv->v;
    double out = lv->vout;
    int32_t cx[256], cy[256];
    /* four sums, so that the additions do not wait on each other */
#define LEVEL_V(i)                                                         \
    (cx[i] < 0 ? out : (double)v[(size_t)cy[i] * w + (size_t)cx[i]])
    for (j = 0; j < n; j += 256) {
        size_t m = n - j < 256 ? n - j : 256;
        const double *q = pw ? pw + j : NULL;
        level_cells_f(px + j, py + j, m, (float)a, (float)b, (float)tx,
                      (float)ty, (float)W, (float)H, cx, cy);
        if (q) {
            for (i = 0; i + 4 <= m; i += 4) {
                s0 += q[i] * LEVEL_V(i);
                s1 += q[i + 1] * LEVEL_V(i + 1);
                s2 += q[i + 2] * LEVEL_V(i + 2);
                s3 += q[i + 3] * LEVEL_V(i + 3);
            }
            for (; i < m; i++)
                s0 += q[i] * LEVEL_V(i);
        } else {
            for (i = 0; i + 4 <= m; i += 4) {
                s0 += LEVEL_V(i);
                s1 += LEVEL_V(i + 1);
                s2 += LEVEL_V(i + 2);
                s3 += LEVEL_V(i + 3);
            }
            for (; i < m; i++)
                s0 += LEVEL_V(i);
        }
    }
#undef LEVEL_V
    return (s0 + s1) + (s2 + s3);
}

void brki_sim_eval(const brki_sim *s, const brk_pose2 *pose,
                   brki_sim_terms *t)
{
    brki_sim_eval_thin(s, pose, 1, 1, t);
}
/* The buckets of reference cells that can lie within dist_max of the map
 * under `pose` (c, sn its cosine and sine): the map's box turned and
 * shifted, grown by 1.5 dist_max + 1. 0 when no bucket meets it. */
static int near_buckets(const brki_sim *s, double c, double sn,
                        const brk_pose2 *pose, long *bx0, long *by0,
                        long *bx1, long *by1)
{
    double xs[4], ys[4], minx = 1e300, maxx = -1e300, miny = 1e300,
           maxy = -1e300, ext, W = (double)s->rw, H = (double)s->rh;
    int i;
    xs[0] = s->bx0; ys[0] = s->by0;
    xs[1] = s->bx1; ys[1] = s->by0;
    xs[2] = s->bx0; ys[2] = s->by1;
    xs[3] = s->bx1; ys[3] = s->by1;
    for (i = 0; i < 4; i++) {
        double gx = c * xs[i] - sn * ys[i] + pose->tx;
        double gy = sn * xs[i] + c * ys[i] + pose->ty;
        if (gx < minx) minx = gx;
        if (gx > maxx) maxx = gx;
        if (gy < miny) miny = gy;
        if (gy > maxy) maxy = gy;
    }
    ext = s->dist_max * 1.5 + 1.0;
    minx -= ext;
    miny -= ext;
    maxx += ext;
    maxy += ext;
    if (!(maxx >= 0 && maxy >= 0 && minx < W && miny < H))
        return 0;
    *bx0 = minx < 0 ? 0 : (long)(minx / BRKI_SIM_BUCKET);
    *by0 = miny < 0 ? 0 : (long)(miny / BRKI_SIM_BUCKET);
    *bx1 = maxx >= W ? (long)s->bw - 1 : (long)(maxx / BRKI_SIM_BUCKET);
    *by1 = maxy >= H ? (long)s->bh - 1 : (long)(maxy / BRKI_SIM_BUCKET);
    return 1;
}


void brki_sim_eval_thin(const brki_sim *s, const brk_pose2 *pose,
                        size_t mstride, size_t rstride, brki_sim_terms *t)
{
    double c = cos(pose->theta), sn = sin(pose->theta);
    double tx = pose->tx + 0.5, ty = pose->ty + 0.5;
    double W = (double)s->rw, H = (double)s->rh;
    double d_map = 0, d_ref = 0, agr = 0, dis = 0;
    size_t i, j, ov = 0, inl = 0;
    int32_t cx[256], cy[256];
    long bx0, bx1, by0, by1, bx, by;
    /* every cell: in tiles (the sums are the same in any order when the
     * reference's weights are all 255, and deterministic always) */
    const double *px = mstride == 1 && s->ex ? s->ex : s->mx;
    const double *py = mstride == 1 && s->ey ? s->ey : s->my;
    for (j = 0; j < s->n0; j += 256 * mstride) {
        size_t m = (s->n0 - j + mstride - 1) / mstride;
        if (m > 256)
            m = 256;
        level_cells(px + j, py + j, m, mstride, c, sn, tx, ty, W, H, cx,
                    cy);
        for (i = 0; i < m; i++) {
            if (cx[i] >= 0) {
                const brki_sim_rcell *rc =
                    &s->rc[(size_t)cy[i] * s->rw + (size_t)cx[i]];
                uint8_t fl = rc->fl;
                d_map += rc->cost;
                agr += s->agr[rc->w];
                dis += (fl & BRKI_SIM_FREE) ? 1.0 : 0.0;
                ov += (fl & BRKI_SIM_KNOWN) != 0;
                inl += (fl & BRKI_SIM_INLIER) != 0;
            } else {
                d_map += s->dist_max;
            }
        }
    }
    /* R cells near the transformed map: buckets that meet its box. */
    if (near_buckets(s, c, sn, pose, &bx0, &by0, &bx1, &by1)) {
        double MW = (double)s->mdw, MH = (double)s->mdh;
        double ox = (double)s->mdx0, oy = (double)s->mdy0;
        uint32_t dmax = (uint32_t)s->dist_max;
        for (by = by0; by <= by1; by++)
            for (bx = bx0; bx <= bx1; bx++) {
                size_t b = (size_t)by * s->bw + (size_t)bx, k;
                for (k = s->bstart[b]; k < s->bstart[b + 1];
                     k += 256 * rstride) {
                    size_t m = (s->bstart[b + 1] - k + rstride - 1) / rstride;
                    if (m > 256)
                        m = 256;
                    ref_cells(s->refx + k, s->refy + k, m, rstride, c, sn,
                              pose->tx, pose->ty, ox, oy, MW, MH, cx, cy);
                    for (i = 0; i < m; i++)
                        if (cx[i] >= 0) {
                            uint32_t d = brki_sim_mdt(
                                s, (size_t)cy[i] * s->mdw + (size_t)cx[i]);
                            if (d < dmax)
                                d_ref += s->refw[k + i * rstride] *
                                         (double)d;
                        }
                }
            }
    }
    t->d_map = d_map;
    t->d_ref = d_ref;
    t->d_psi = d_map + d_ref;
    t->agr = agr;
    t->dis = dis;
    t->score = -t->d_psi + s->c_lock * (agr - dis);
    {
        double nm = (double)((s->n0 + mstride - 1) / mstride);
        t->overlap = (double)ov / nm;
        t->inlier = (double)inl / nm;
    }
}

/* The bilinear blend of the values c[0] at (x0, y0), c[1] at (x0 + 1, y0),
 * c[2] at (x0, y0 + 1) and c[3] at (x0 + 1, y0 + 1) at (x0 + a, y0 + b),
 * 0 <= a, b <= 1: the arithmetic of every interpolation here. */
static double blend4(const double c[4], double a, double b)
{
    return (1 - b) * ((1 - a) * c[0] + a * c[1]) +
           b * ((1 - a) * c[2] + a * c[3]);
}

double brki_sim_cost_cell(const brki_sim *s, double u, double v)
{
    double fx = floor(u + 0.5), fy = floor(v + 0.5);
    if (fx < 0 || fy < 0 || fx >= (double)s->rw || fy >= (double)s->rh)
        return s->dist_max;
    return s->rc[(size_t)fy * s->rw + (size_t)fx].cost;
}

double brki_sim_cost_at(const brki_sim *s, double u, double v)
{
    double fu = floor(u), fv = floor(v), c[4];
    long x = (long)fu, y = (long)fv;
    int i;
    for (i = 0; i < 4; i++) {
        long xx = x + (i & 1), yy = y + (i >> 1);
        c[i] = xx < 0 || yy < 0 || xx >= (long)s->rw || yy >= (long)s->rh
                   ? s->dist_max
                   : s->rc[(size_t)yy * s->rw + (size_t)xx].cost;
    }
    return blend4(c, u - fu, v - fv);
}

/* Bilinear value of img (w x h) at continuous cell coordinates (x, y) -
 * cell centres at integers - with `out` off the image (the whole point,
 * unlike brki_sim_cost_at: a map cell there lands outside R). */
static double bilinear(const float *img, size_t w, size_t h, double x,
                       double y, double out)
{
    double fx, fy, c[4];
    long ix, iy;
    if (!(x >= 0.0 && y >= 0.0 && x <= (double)(w - 1) &&
          y <= (double)(h - 1)))
        return out;
    ix = (long)x;
    iy = (long)y;
    fx = x - (double)ix;
    fy = y - (double)iy;
    if ((size_t)ix + 1 >= w) {
        ix = (long)w - 2 < 0 ? 0 : (long)w - 2;
        fx = x - (double)ix;
    }
    if ((size_t)iy + 1 >= h) {
        iy = (long)h - 2 < 0 ? 0 : (long)h - 2;
        fy = y - (double)iy;
    }
    if (w < 2 || h < 2)
        return img[(size_t)iy * w + (size_t)ix];
    c[0] = img[(size_t)iy * w + (size_t)ix];
    c[1] = img[(size_t)iy * w + (size_t)ix + 1];
    c[2] = img[((size_t)iy + 1) * w + (size_t)ix];
    c[3] = img[((size_t)iy + 1) * w + (size_t)ix + 1];
    return blend4(c, fx, fy);
}

static double bilinear_mdt(const brki_sim *s, double x, double y,
                           double cap)
{
    size_t w = s->mdw, h = s->mdh;
    double v[4];
    size_t ix, iy, k;
    if (!(x >= 0.0 && y >= 0.0 && x < (double)(w - 1) &&
          y < (double)(h - 1)))
        return cap;
    ix = (size_t)x;
    iy = (size_t)y;
    v[0] = brki_sim_mdt(s, iy * w + ix);
    v[1] = brki_sim_mdt(s, iy * w + ix + 1);
    v[2] = brki_sim_mdt(s, (iy + 1) * w + ix);
    v[3] = brki_sim_mdt(s, (iy + 1) * w + ix + 1);
    for (k = 0; k < 4; k++)
        if (v[k] > cap)
            v[k] = cap;
    return blend4(v, x - (double)ix, y - (double)iy);
}

double brki_sim_eval_smooth(const brki_sim *s, const brk_pose2 *pose,
                            size_t mstride, size_t rstride)
{
    double c = cos(pose->theta), sn = sin(pose->theta);
    double sum = 0.0, dref = 0.0, dm = s->dist_max;
    size_t i;
    long bx0, bx1, by0, by1, bx, by;
    const float *v = s->lv[0].v;
    for (i = 0; i < s->n0; i += mstride) {
        double gx = c * s->mx[i] - sn * s->my[i] + pose->tx;
        double gy = sn * s->mx[i] + c * s->my[i] + pose->ty;
        sum += bilinear(v, s->rw, s->rh, gx, gy, -dm);
    }
    if (near_buckets(s, c, sn, pose, &bx0, &by0, &bx1, &by1)) {
        double ox = (double)s->mdx0, oy = (double)s->mdy0;
        for (by = by0; by <= by1; by++)
            for (bx = bx0; bx <= bx1; bx++) {
                size_t b = (size_t)by * s->bw + (size_t)bx, k;
                for (k = s->bstart[b]; k < s->bstart[b + 1]; k += rstride) {
                    double rx = s->refx[k] - pose->tx;
                    double ry = s->refy[k] - pose->ty;
                    double mx = c * rx + sn * ry - ox;
                    double my = -sn * rx + c * ry - oy;
                    double d = bilinear_mdt(s, mx, my, dm);
                    if (d < dm)
                        dref += s->refw[k] * d;
                }
            }
    }
    return sum * (double)mstride - dref * (double)rstride;
}
