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
 * down-weighted (already explained) cells attract less. Two raster passes
 * with the 4-neighbour mask give it exactly (Rosenfeld and Pfaltz 1966);
 * with weights 255 and 0 only it equals brki_dt_l1() truncated at dist_max.
 *
 * Map side. The participating cells (occupied, and map_mask nonzero) and the
 * truncated Manhattan distance transform of them (brki_dt_l1) in the map's
 * own frame, for the reference-to-map half of D_psi. */
#include "similarity.h"

#include <math.h>
#include <string.h>

/* Exact L1 distance transform with initial values: c[i] becomes
 * min_j(c[j] + |i - j|_1), then min(.., cap). */
static void wdt_l1(float *c, size_t w, size_t h, float cap)
{
    size_t x, y;
    for (y = 0; y < h; y++) {
        float *row = c + y * w;
        const float *up = y ? row - w : NULL;
        for (x = 0; x < w; x++) {
            float v = row[x];
            if (x && row[x - 1] + 1.0f < v)
                v = row[x - 1] + 1.0f;
            if (up && up[x] + 1.0f < v)
                v = up[x] + 1.0f;
            row[x] = v;
        }
    }
    for (y = h; y-- > 0;) {
        float *row = c + y * w;
        const float *down = y + 1 < h ? row + w : NULL;
        for (x = w; x-- > 0;) {
            float v = row[x];
            if (x + 1 < w && row[x + 1] + 1.0f < v)
                v = row[x + 1] + 1.0f;
            if (down && down[x] + 1.0f < v)
                v = down[x] + 1.0f;
            row[x] = v < cap ? v : cap;
        }
    }
}

void brki_sim_free(brki_sim *s)
{
    int l;
    const brk_allocator *a;
    if (!s || !s->alloc)
        return;
    a = s->alloc;
    for (l = 0; l < s->nlevels; l++) {
        brki_sim_level *lv = &s->lv[l];
        if (lv->v != s->cost)
            brki_free(a, lv->v);
        if (l > 0) {
            brki_free(a, lv->px);
            brki_free(a, lv->py);
            brki_free(a, lv->pw);
        }
    }
    brki_free(a, s->cost);
    brki_free(a, s->agrw);
    brki_free(a, s->rflag);
    brki_free(a, s->refx);
    brki_free(a, s->refy);
    brki_free(a, s->refw);
    brki_free(a, s->bstart);
    brki_free(a, s->mx);
    brki_free(a, s->my);
    brki_free(a, s->mdt);
    memset(s, 0, sizeof *s);
}

/* Reference-side images of one coarse level from the level-0 weights. */
static brk_status build_ref_level(brk_ctx *ctx, brki_sim *s, int l,
                                  const uint8_t *wv)
{
    brki_sim_level *lv = &s->lv[l];
    size_t f = (size_t)1 << l, bw, bh, x, y, i, n;
    uint8_t *bwmax, *bflag;
    float dmax, pen;
    const brk_allocator *a = &ctx->alloc;
    bw = (s->rw + f - 1) / f;
    bh = (s->rh + f - 1) / f;
    n = bw * bh;
    lv->f = (int)f;
    lv->w = bw;
    lv->h = bh;
    lv->v = brki_alloc_n(a, n, sizeof *lv->v);
    bwmax = brki_calloc(a, n, 2);
    if (!lv->v || !bwmax) {
        brki_free(a, bwmax);
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory (level %d)", l);
    }
    bflag = bwmax + n;
    for (y = 0; y < s->rh; y++) {
        const uint8_t *wr = wv + y * s->rw;
        const uint8_t *fr = s->rflag + y * s->rw;
        size_t row = (y / f) * bw;
        for (x = 0; x < s->rw; x++) {
            size_t b = row + x / f;
            if (wr[x] > bwmax[b])
                bwmax[b] = wr[x];
            bflag[b] |= fr[x];
        }
    }
    dmax = (float)(s->dist_max / (double)f);
    if (dmax < 3.0f)
        dmax = 3.0f;
    for (i = 0; i < n; i++) {
        pen = (float)(1.0 - bwmax[i] / 255.0) * dmax;
        lv->v[i] = bwmax[i] ? pen : dmax;
    }
    wdt_l1(lv->v, bw, bh, dmax);
    for (i = 0; i < n; i++) {
        double agree = 0.0;
        if (bwmax[i])
            agree = bwmax[i] / 255.0;
        else if (bflag[i] & BRKI_SIM_FREE)
            agree = -1.0;
        lv->v[i] = (float)(-lv->v[i] + s->c_lock * agree);
    }
    lv->vout = -dmax;
    brki_free(a, bwmax);
    return BRK_OK;
}

/* Map blocks of one coarse level: centroid and number of cells. */
static brk_status build_map_level(brk_ctx *ctx, brki_sim *s, int l)
{
    brki_sim_level *lv = &s->lv[l];
    size_t f = (size_t)1 << l, bw, bh, i, n, k;
    double *acc;
    const brk_allocator *a = &ctx->alloc;
    bw = (s->mw + f - 1) / f;
    bh = (s->mh + f - 1) / f;
    acc = brki_calloc(a, bw * bh, 3 * sizeof *acc);
    if (!acc)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory (level %d)", l);
    for (i = 0; i < s->n0; i++) {
        size_t b = ((size_t)s->my[i] / f) * bw + (size_t)s->mx[i] / f;
        acc[3 * b] += 1.0;
        acc[3 * b + 1] += s->mx[i];
        acc[3 * b + 2] += s->my[i];
    }
    n = 0;
    for (i = 0; i < bw * bh; i++)
        n += acc[3 * i] > 0.0;
    lv->n = n;
    lv->px = brki_alloc_n(a, n, sizeof *lv->px);
    lv->py = brki_alloc_n(a, n, sizeof *lv->py);
    lv->pw = brki_alloc_n(a, n, sizeof *lv->pw);
    if (!lv->px || !lv->py || !lv->pw) {
        brki_free(a, acc);
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory (level %d)", l);
    }
    for (i = 0, k = 0; i < bw * bh; i++) {
        if (acc[3 * i] > 0.0) {
            lv->pw[k] = acc[3 * i];
            lv->px[k] = acc[3 * i + 1] / acc[3 * i];
            lv->py[k] = acc[3 * i + 2] / acc[3 * i];
            k++;
        }
    }
    brki_free(a, acc);
    return BRK_OK;
}

brk_status brki_sim_init(brk_ctx *ctx, brki_sim *s, const brk_grid *ref,
                         const uint8_t *ref_weight, const brk_grid *map,
                         const uint8_t *map_mask, int levels)
{
    const brk_allocator *a = &ctx->alloc;
    size_t x, y, i, n, known = 0, kin = 0;
    uint8_t *wv = NULL;
    uint32_t *dt = NULL;
    brk_status st = BRK_OK;
    double sx = 0, sy = 0, r2 = 0;
    int l;

    memset(s, 0, sizeof *s);
    s->alloc = a;
    s->dist_max = brki_param(ctx, BRKI_P_DIST_MAX);
    s->c_lock = brki_param(ctx, BRKI_P_C_LOCK);
    s->rw = ref->width;
    s->rh = ref->height;
    s->mw = map->width;
    s->mh = map->height;
    n = s->rw * s->rh;

    /* ---- reference, level 0 ---- */
    wv = brki_malloc(a, n ? n : 1);
    s->rflag = brki_malloc(a, n ? n : 1);
    s->cost = brki_alloc_n(a, n ? n : 1, sizeof *s->cost);
    s->agrw = brki_alloc_n(a, n ? n : 1, sizeof *s->agrw);
    dt = brki_alloc_n(a, n ? n : 1, sizeof *dt);
    if (!wv || !s->rflag || !s->cost || !s->agrw || !dt) {
        st = brki_error(ctx, BRK_E_NO_MEMORY,
                        "brk_register_arw: out of memory (%zu x %zu "
                        "reference)", s->rw, s->rh);
        goto done;
    }
    for (y = 0; y < s->rh; y++) {
        for (x = 0; x < s->rw; x++) {
            int c = brki_cell(ref, x, y);
            uint8_t w = 0, fl = 0;
            i = y * s->rw + x;
            if (c == BRK_CELL_OCCUPIED) {
                w = ref_weight ? ref_weight[i] : 255;
                fl = BRKI_SIM_KNOWN;
            } else if (c == BRK_CELL_FREE) {
                fl = BRKI_SIM_KNOWN | BRKI_SIM_FREE;
            }
            wv[i] = w;
            s->rflag[i] = fl;
            s->nref += w > 0;
        }
    }
    if (s->nref == 0) {
        st = brki_error(ctx, BRK_E_EMPTY,
                        "brk_register_arw: the reference has no occupied "
                        "cell%s", ref_weight ? " of nonzero weight" : "");
        goto done;
    }
    brki_dt_l1(wv, s->rw, s->rh, 2u, dt);
    for (i = 0; i < n; i++) {
        if (dt[i] <= 1u)
            s->rflag[i] |= BRKI_SIM_INLIER;
        if (s->rflag[i] & BRKI_SIM_KNOWN) {
            known++;
            kin += dt[i] <= 1u;
        }
        s->cost[i] = wv[i] ? (float)((1.0 - wv[i] / 255.0) * s->dist_max)
                           : (float)s->dist_max;
        s->agrw[i] = (float)(wv[i] / 255.0);
    }
    wdt_l1(s->cost, s->rw, s->rh, (float)s->dist_max);
    s->chance_inlier = known ? (double)kin / (double)known : 0.0;

    /* reference cells bucketed for the reference-to-map half */
    s->bw = (s->rw + BRKI_SIM_BUCKET - 1) / BRKI_SIM_BUCKET;
    s->bh = (s->rh + BRKI_SIM_BUCKET - 1) / BRKI_SIM_BUCKET;
    s->bstart = brki_calloc(a, s->bw * s->bh + 1, sizeof *s->bstart);
    s->refx = brki_alloc_n(a, s->nref, sizeof *s->refx);
    s->refy = brki_alloc_n(a, s->nref, sizeof *s->refy);
    s->refw = brki_alloc_n(a, s->nref, sizeof *s->refw);
    if (!s->bstart || !s->refx || !s->refy || !s->refw) {
        st = brki_error(ctx, BRK_E_NO_MEMORY,
                        "brk_register_arw: out of memory (reference cells)");
        goto done;
    }
    for (i = 0; i < n; i++)
        if (wv[i]) {
            size_t b = (i / s->rw / BRKI_SIM_BUCKET) * s->bw +
                       (i % s->rw) / BRKI_SIM_BUCKET;
            s->bstart[b + 1]++;
        }
    for (i = 0; i < s->bw * s->bh; i++)
        s->bstart[i + 1] += s->bstart[i];
    {
        size_t *fill = brki_alloc_n(a, s->bw * s->bh + 1, sizeof *fill);
        if (!fill) {
            st = brki_error(ctx, BRK_E_NO_MEMORY,
                            "brk_register_arw: out of memory");
            goto done;
        }
        memcpy(fill, s->bstart, (s->bw * s->bh + 1) * sizeof *fill);
        for (i = 0; i < n; i++)
            if (wv[i]) {
                size_t b = (i / s->rw / BRKI_SIM_BUCKET) * s->bw +
                           (i % s->rw) / BRKI_SIM_BUCKET;
                size_t k = fill[b]++;
                s->refx[k] = (int32_t)(i % s->rw);
                s->refy[k] = (int32_t)(i / s->rw);
                s->refw[k] = (float)(wv[i] / 255.0);
            }
        brki_free(a, fill);
    }

    /* ---- map, level 0 ---- */
    brki_free(a, dt);
    dt = NULL;
    brki_free(a, wv);
    n = s->mw * s->mh;
    wv = brki_malloc(a, n ? n : 1);
    if (!wv) {
        st = brki_error(ctx, BRK_E_NO_MEMORY, "brk_register_arw: out of "
                        "memory (%zu x %zu map)", s->mw, s->mh);
        goto done;
    }
    for (y = 0; y < s->mh; y++)
        for (x = 0; x < s->mw; x++) {
            i = y * s->mw + x;
            wv[i] = brki_occupied(map, x, y) && (!map_mask || map_mask[i]);
            s->n0 += wv[i];
        }
    if (s->n0 == 0) {
        st = brki_error(ctx, BRK_E_EMPTY,
                        "brk_register_arw: the map has no occupied cell%s",
                        map_mask ? " inside map_mask" : "");
        goto done;
    }
    s->mx = brki_alloc_n(a, s->n0, sizeof *s->mx);
    s->my = brki_alloc_n(a, s->n0, sizeof *s->my);
    s->mdt = brki_alloc_n(a, n, sizeof *s->mdt);
    if (!s->mx || !s->my || !s->mdt) {
        st = brki_error(ctx, BRK_E_NO_MEMORY, "brk_register_arw: out of "
                        "memory (%zu x %zu map)", s->mw, s->mh);
        goto done;
    }
    s->bx0 = s->by0 = 1e300;
    s->bx1 = s->by1 = -1e300;
    for (i = 0, x = 0; i < n; i++)
        if (wv[i]) {
            double px = (double)(i % s->mw), py = (double)(i / s->mw);
            s->mx[x] = px;
            s->my[x] = py;
            x++;
            sx += px;
            sy += py;
            if (px < s->bx0) s->bx0 = px;
            if (px > s->bx1) s->bx1 = px;
            if (py < s->by0) s->by0 = py;
            if (py > s->by1) s->by1 = py;
        }
    s->cx = sx / (double)s->n0;
    s->cy = sy / (double)s->n0;
    for (i = 0; i < s->n0; i++)
        r2 += (s->mx[i] - s->cx) * (s->mx[i] - s->cx) +
              (s->my[i] - s->cy) * (s->my[i] - s->cy);
    s->radius = sqrt(r2 / (double)s->n0);
    if (s->radius < 1.0)
        s->radius = 1.0;
    brki_dt_l1(wv, s->mw, s->mh, (uint32_t)s->dist_max, s->mdt);

    /* ---- level 0 as the first level ---- */
    s->lv[0].f = 1;
    s->lv[0].w = s->rw;
    s->lv[0].h = s->rh;
    s->lv[0].n = s->n0;
    s->lv[0].px = s->mx;
    s->lv[0].py = s->my;
    s->lv[0].pw = NULL;
    s->lv[0].vout = (float)-s->dist_max;
    s->lv[0].v = brki_alloc_n(a, s->rw * s->rh, sizeof *s->lv[0].v);
    s->nlevels = 1;
    if (!s->lv[0].v) {
        st = brki_error(ctx, BRK_E_NO_MEMORY, "brk_register_arw: out of "
                        "memory");
        goto done;
    }
    for (i = 0; i < s->rw * s->rh; i++) {
        double agree = s->agrw[i];
        if (agree == 0.0 && (s->rflag[i] & BRKI_SIM_FREE))
            agree = -1.0;
        s->lv[0].v[i] = (float)(-s->cost[i] + s->c_lock * agree);
    }

    /* ---- coarse levels ---- */
    brki_free(a, wv);
    wv = brki_malloc(a, s->rw * s->rh);
    if (!wv) {
        st = brki_error(ctx, BRK_E_NO_MEMORY, "brk_register_arw: out of "
                        "memory");
        goto done;
    }
    for (i = 0; i < s->rw * s->rh; i++)
        wv[i] = (uint8_t)(s->agrw[i] * 255.0f + 0.5f);
    if (levels > BRKI_SIM_MAX_LEVELS)
        levels = BRKI_SIM_MAX_LEVELS;
    for (l = 1; l < levels; l++) {
        size_t f = (size_t)1 << l;
        if (f > 2 * (s->rw > s->rh ? s->rw : s->rh))
            break;
        s->nlevels = l + 1;
        st = build_ref_level(ctx, s, l, wv);
        if (st == BRK_OK)
            st = build_map_level(ctx, s, l);
        if (st != BRK_OK)
            goto done;
    }
done:
    brki_free(a, wv);
    brki_free(a, dt);
    if (st != BRK_OK)
        brki_sim_free(s);
    return st;
}

double brki_sim_eval_level(const brki_sim *s, int l, const brk_pose2 *pose)
{
    const brki_sim_level *lv = &s->lv[l];
    double c = cos(pose->theta), sn = sin(pose->theta);
    double inv = 1.0 / (double)lv->f;
    double tx = (pose->tx + 0.5) * inv, ty = (pose->ty + 0.5) * inv;
    double a = c * inv, b = sn * inv, sum = 0.0;
    double W = (double)lv->w, H = (double)lv->h;
    size_t i, n = lv->n;
    const double *px = lv->px, *py = lv->py, *pw = lv->pw;
    const float *v = lv->v;
    double out = lv->vout;
    if (pw) {
        for (i = 0; i < n; i++) {
            double gx = a * px[i] - b * py[i] + tx;
            double gy = b * px[i] + a * py[i] + ty;
            double val = out;
            if (gx >= 0.0 && gy >= 0.0 && gx < W && gy < H)
                val = v[(size_t)gy * lv->w + (size_t)gx];
            sum += pw[i] * val;
        }
    } else {
        for (i = 0; i < n; i++) {
            double gx = a * px[i] - b * py[i] + tx;
            double gy = b * px[i] + a * py[i] + ty;
            double val = out;
            if (gx >= 0.0 && gy >= 0.0 && gx < W && gy < H)
                val = v[(size_t)gy * lv->w + (size_t)gx];
            sum += val;
        }
    }
    return sum;
}

void brki_sim_eval(const brki_sim *s, const brk_pose2 *pose,
                   brki_sim_terms *t)
{
    double c = cos(pose->theta), sn = sin(pose->theta);
    double tx = pose->tx + 0.5, ty = pose->ty + 0.5;
    double W = (double)s->rw, H = (double)s->rh;
    double d_map = 0, d_ref = 0, agr = 0, dis = 0;
    size_t i, ov = 0, inl = 0;
    double xs[4], ys[4], minx = 1e300, maxx = -1e300, miny = 1e300,
           maxy = -1e300, ext;
    long bx0, bx1, by0, by1, bx, by;
    for (i = 0; i < s->n0; i++) {
        double gx = c * s->mx[i] - sn * s->my[i] + tx;
        double gy = sn * s->mx[i] + c * s->my[i] + ty;
        if (gx >= 0.0 && gy >= 0.0 && gx < W && gy < H) {
            size_t k = (size_t)gy * s->rw + (size_t)gx;
            uint8_t fl = s->rflag[k];
            d_map += s->cost[k];
            agr += s->agrw[k];
            dis += (fl & BRKI_SIM_FREE) ? 1.0 : 0.0;
            ov += (fl & BRKI_SIM_KNOWN) != 0;
            inl += (fl & BRKI_SIM_INLIER) != 0;
        } else {
            d_map += s->dist_max;
        }
    }
    /* R cells near the transformed map: buckets that meet its box. */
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
    if (maxx >= 0 && maxy >= 0 && minx < W && miny < H) {
        double MW = (double)s->mw, MH = (double)s->mh;
        uint32_t dmax = (uint32_t)s->dist_max;
        bx0 = minx < 0 ? 0 : (long)(minx / BRKI_SIM_BUCKET);
        by0 = miny < 0 ? 0 : (long)(miny / BRKI_SIM_BUCKET);
        bx1 = maxx >= W ? (long)s->bw - 1 : (long)(maxx / BRKI_SIM_BUCKET);
        by1 = maxy >= H ? (long)s->bh - 1 : (long)(maxy / BRKI_SIM_BUCKET);
        for (by = by0; by <= by1; by++)
            for (bx = bx0; bx <= bx1; bx++) {
                size_t b = (size_t)by * s->bw + (size_t)bx, k;
                for (k = s->bstart[b]; k < s->bstart[b + 1]; k++) {
                    double rx = s->refx[k] - pose->tx;
                    double ry = s->refy[k] - pose->ty;
                    double mx = c * rx + sn * ry + 0.5;
                    double my = -sn * rx + c * ry + 0.5;
                    if (mx >= 0.0 && my >= 0.0 && mx < MW && my < MH) {
                        uint32_t d = s->mdt[(size_t)my * s->mw + (size_t)mx];
                        if (d < dmax)
                            d_ref += s->refw[k] * (double)d;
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
    t->overlap = (double)ov / (double)s->n0;
    t->inlier = (double)inl / (double)s->n0;
}
