/*
 * mask.c - the masking step of Algorithm 1: which cells of the remaining
 * map T lie on the reference under a found transform, grown into the
 * largest consistent region (Psi_2 = Psi_1, read cell by cell: a cell
 * agrees when it lands within the distance tolerance of an occupied
 * reference cell, so it adds to agr and adds little to D_psi).
 *
 * Two things that a distance test alone gets wrong (docs/design.md,
 * "Lessons measured"):
 *  - crossing walls of different partitions lie on R at the crossing, and
 *    region growing glues them together. A cell agrees only if its local
 *    wall direction, turned by theta, also agrees with the wall direction
 *    of the nearest occupied reference cell (within direction_tol), where
 *    both have a clear direction (corners and blobs have none);
 *  - sparse maps are dots, not lines: the gap region growing bridges and
 *    the window that measures directions come from the median spacing of
 *    the map's own occupied cells, not from a constant.
 * Where partitions overlap, cells that lie on R under two partitions'
 * transforms are given, after the loop, to the partition whose uncontested
 * cells reach them first (brki_mask_resolve), not to whichever came first.
 */
#include "mask.h"
#include "dt.h"
#include "simd.h"

#include <math.h>
#include <string.h>

#define DIR_NONE 255u      /* no clear local wall direction            */
#define COHERENCE_MIN 0.5  /* anisotropy below which a direction is none */
#define SPACING_MAX 12     /* spacing search radius, cells             */
#define DIST_CAP 255       /* the distance field saturates here        */
#define SPECK_REACH 4      /* specks join partitions this many gaps away */
/* Whether the final labelling also compares wall directions, the local
 * agreement rate of a consistent region and its smallest component (in
 * gaps) are the context's tuning (tuning.h, brki_tune_mask), copied into
 * the masker when it is made. */

struct brki_masker {
    brk_allocator alloc;
    size_t rw, rh, mw, mh;
    uint64_t *rnear; /* rw*rh bits: an occupied R cell lies within
                        dist_tol (L1); a bit test keeps most lookups of a
                        wrong pose out of rdir                            */
    uint8_t *rdir;   /* rw*rh: wall direction (deg, 0..179, or DIR_NONE)
                        of the nearest occupied R cell (L1); read only
                        where rnear is set                                */
    uint8_t *odir;   /* n_occ: wall direction of each occupied map cell,
                        in the order of occ                              */
    uint8_t *flag;   /* mw*mh scratch, all zero between calls             */
    size_t n_occ;
    uint32_t *occ;   /* the occupied map cells, raster order             */
    uint32_t *occx, *occy, *occb; /* their column, row and block (bt, ba) */
    uint32_t *row0;  /* mh + 1: the first occupied cell (in occ) of each
                        row, and n_occ: row y's are row0[y] .. row0[y+1]  */
    uint8_t *in_t;   /* n_occ: 1 while the k-th occupied cell is in T   */
    uint32_t *queue; /* n_occ scratch                                    */
    uint32_t *cand;  /* n_occ scratch                                    */
    int dist_tol, gap;
    size_t min_island; /* smallest component taken into a region       */
    double rate_min; /* local agreement rate of a consistent region     */
    int resolve_directions; /* the final labelling compares directions */
    int block;       /* side of the blocks agreement rates are taken in  */
    size_t bw, bh;   /* the map in blocks                               */
    uint32_t *bt, *ba; /* per block: cells of T, agreeing cells of T     */
    uint8_t *bdec;   /* per block scratch: rate test 0 not yet, 1 met, 2 not */
    double dir_tol;  /* degrees */
    double inv_mw;   /* 1 / mw, for cell_xy()                            */
    double drw, drh; /* rw, rh                                           */
    double spacing_m, spacing_r;
    size_t rhist[180]; /* occupied R cells of each wall direction        */
};

/* 1 for each occupied cell of a row of codes; returns how many. */
BRKI_HOT static size_t occupied_row(const uint8_t *restrict row,
                                    uint8_t *restrict out, size_t w)
{
    size_t x, n = 0;
    for (x = 0; x < w; x++) {
        uint8_t v = row[x] == BRK_CELL_OCCUPIED;
        out[x] = v;
        n += v;
    }
    return n;
}

/* Occupancy of a grid as one byte per cell, row-major. */
static uint8_t *occupancy(const brk_allocator *a, const brk_grid *g,
                          size_t *count)
{
    size_t y, n = 0;
    uint8_t *o = brki_malloc(a, g->width * g->height);
    uint8_t *rowbuf = brki_malloc(a, g->width + 1);
    if (!o || !rowbuf) {
        brki_free(a, o);
        brki_free(a, rowbuf);
        return NULL;
    }
    for (y = 0; y < g->height; y++) {
        n += occupied_row(brki_row_codes(g, y, rowbuf), o + y * g->width,
                          g->width);
    }
    brki_free(a, rowbuf);
    *count = n;
    return o;
}

/* Median Chebyshev distance from an occupied cell to its nearest other
 * occupied cell (SPACING_MAX + 1 when none is that close). */
static double median_spacing(const uint8_t *occ, size_t w, size_t h,
                             size_t n_occ)
{
    size_t hist[SPACING_MAX + 2];
    size_t x, y, acc = 0;
    int d;
    memset(hist, 0, sizeof hist);
    if (n_occ < 2)
        return 1.0;
    for (y = 0; y < h; y++)
        for (x = brki_next_set(occ + y * w, 0, w); x < w;
             x = brki_next_set(occ + y * w, x + 1, w)) {
            int found = SPACING_MAX + 1;
            if (x > 0 && y > 0 && x + 1 < w && y + 1 < h) {
                /* ring 1 off the border, the common case, at once */
                const uint8_t *u = occ + (y - 1) * w + x - 1;
                const uint8_t *c = u + w, *b = c + w;
                if (u[0] | u[1] | u[2] | c[0] | c[2] | b[0] | b[1] | b[2]) {
                    hist[1]++;
                    continue;
                }
            }
            for (d = 1; d <= SPACING_MAX && found > SPACING_MAX; d++) {
                long yy, xx;
                long y0 = (long)y - d, y1 = (long)y + d;
                long x0 = (long)x - d, x1 = (long)x + d;
                for (yy = y0; yy <= y1 && found > SPACING_MAX; yy++) {
                    long step = (yy == y0 || yy == y1) ? 1 : (x1 - x0);
                    if (yy < 0 || yy >= (long)h)
                        continue;
                    for (xx = x0; xx <= x1; xx += step) {
                        if (xx < 0 || xx >= (long)w)
                            continue;
                        if (occ[(size_t)yy * w + (size_t)xx]) {
                            found = d;
                            break;
                        }
                    }
                }
            }
            hist[found]++;
        }
    for (d = 1; d <= SPACING_MAX + 1; d++) {
        acc += hist[d];
        if (2 * acc >= n_occ)
            return (double)d;
    }
    return (double)(SPACING_MAX + 1);
}

/* Local wall direction from the moments of the n occupied cells of a
 * window about its centre (sums of dx, dy, dx^2, dy^2, dx dy): principal
 * axis in whole degrees 0..179 (x right, y down, angle from +x towards
 * +y), DIR_NONE if the cells are too few or not elongated. */
static uint8_t direction_of(long n, long sx, long sy, long sxx, long syy,
                            long sxy)
{
    double mx, my, cxx, cyy, cxy, tr, an, deg;
    int q;
    if (n < 3)
        return DIR_NONE;
    mx = (double)sx / (double)n;
    my = (double)sy / (double)n;
    cxx = (double)sxx / (double)n - mx * mx;
    cyy = (double)syy / (double)n - my * my;
    cxy = (double)sxy / (double)n - mx * my;
    tr = cxx + cyy;
    if (tr <= 1e-12)
        return DIR_NONE;
    an = sqrt((cxx - cyy) * (cxx - cyy) + 4.0 * cxy * cxy);
    if (an < COHERENCE_MIN * tr)
        return DIR_NONE;
    deg = 0.5 * atan2(2.0 * cxy, cxx - cyy) * (180.0 / 3.14159265358979323846);
    if (deg < 0.0)
        deg += 180.0;
    q = (int)floor(deg + 0.5);
    if (q >= 180)
        q -= 180;
    return (uint8_t)q;
}

/* Adds (sign 1) or removes (sign -1) the occupied cells of row y to or
 * from the column sums of a band: cols holds count, sum of rows and sum of
 * squared rows, w columns each. */
static void band_row(const uint8_t *occ, size_t w, size_t y, int64_t sign,
                     int64_t *cols)
{
    const uint8_t *row = occ + y * w;
    int64_t yy = (int64_t)y;
    size_t x;
    for (x = brki_next_set(row, 0, w); x < w;
         x = brki_next_set(row, x + 1, w)) {
        cols[x] += sign;
        cols[w + x] += sign * yy;
        cols[2 * w + x] += sign * yy * yy;
    }
}

/* The wall direction of every occupied cell: the principal axis of the
 * occupied cells in the (2r+1)^2 window around it (cut at the edges of
 * the grid), into dir at the cell's index (other cells are not written),
 * or, when packed, into dir[k] for the k-th occupied cell in raster order.
 * The window's moments come from sums over the columns of the band of
 * rows y-r..y+r, kept as the band moves down: integers, so exactly what
 * summing the window cell by cell gives. cols: room for 3 w. */
static void directions(const uint8_t *occ, size_t w, size_t h, int r,
                       int64_t *cols, uint8_t *dir, int packed)
{
    int64_t *cn = cols, *cy = cols + w, *cyy = cols + 2 * w;
    size_t x, y, ry = (size_t)r, k = 0;
    memset(cols, 0, 3 * w * sizeof *cols);
    for (y = 0; y < h + ry; y++) {
        /* row y enters the band; the band then holds rows y-2r..y, and
         * the cells of its middle row, y - r, are looked at */
        if (y < h)
            band_row(occ, w, y, 1, cols);
        if (y >= 2 * ry + 1) /* row y - 2r - 1 leaves */
            band_row(occ, w, y - 2 * ry - 1, -1, cols);
        if (y >= ry) {
            size_t yc = y - ry;
            const uint8_t *row = occ + yc * w;
            int64_t cy0 = (int64_t)yc;
            for (x = brki_next_set(row, 0, w); x < w;
                 x = brki_next_set(row, x + 1, w)) {
                size_t x0 = x > ry ? x - ry : 0,
                       x1 = x + ry < w ? x + ry : w - 1, xx;
                int64_t n = 0, sy = 0, syy = 0, sx = 0, sxx = 0, sxy = 0,
                        cx0 = (int64_t)x;
                for (xx = x0; xx <= x1; xx++) {
                    int64_t c = cn[xx], xi = (int64_t)xx;
                    n += c;
                    sy += cy[xx];
                    syy += cyy[xx];
                    sx += xi * c;
                    sxx += xi * xi * c;
                    sxy += xi * cy[xx];
                }
                /* about the centre: dx = xx - x, dy = yy - y */
                dir[packed ? k++ : yc * w + x] = direction_of(
                    (long)n, (long)(sx - n * cx0), (long)(sy - n * cy0),
                    (long)(sxx - 2 * cx0 * sx + n * cx0 * cx0),
                    (long)(syy - 2 * cy0 * sy + n * cy0 * cy0),
                    (long)(sxy - cy0 * sx - cx0 * sy + n * cx0 * cy0));
            }
        }
    }
}

/* 0 at the occupied cells, DIST_CAP elsewhere. */
BRKI_HOT static void start_distance(const uint8_t *restrict occ, size_t n,
                                    uint8_t *restrict dist)
{
    size_t i;
    for (i = 0; i < n; i++)
        dist[i] = occ[i] ? 0 : DIST_CAP;
}

/* Bit i of bits: dist[i] <= tol (bits zeroed beforehand). */
BRKI_HOT static void near_bits(const uint8_t *restrict dist, size_t n,
                               unsigned tol, uint64_t *restrict bits)
{
    size_t k, b;
    for (k = 0; k < n / 64; k++) {
        const uint8_t *d = dist + 64 * k;
        uint64_t v = 0;
        for (b = 0; b < 64; b++)
            v |= (uint64_t)(d[b] <= tol) << b;
        bits[k] = v;
    }
    for (k = n / 64 * 64; k < n; k++)
        if (dist[k] <= tol)
            brki_bit_set(bits, k);
}

/* Truncated L1 distance to the nearest occupied cell and that cell's
 * direction: the occupied cells seeded with distance 0 and their own
 * direction, then the two raster passes of brki_dt_l1_u8_label. */
static void distance_direction(const uint8_t *occ, size_t w, size_t h,
                               int wr, int64_t *cols, uint8_t *dist,
                               uint8_t *dir)
{
    start_distance(occ, w * h, dist);
    memset(dir, DIR_NONE, w * h);
    directions(occ, w, h, wr, cols, dir, 0);
    brki_dt_l1_u8_label(dist, dir, w, h);
}

static int clampi(int v, int lo, int hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

/* Column and row of map cell i, by a multiplication instead of a
 * division: the product is off by less than 2^-20 (i < 2^32), so the row
 * it gives is off by one at most, and that is corrected. */
static void cell_xy(const brki_masker *m, size_t i, long *x, long *y)
{
    size_t r = (size_t)((double)i * m->inv_mw);
    if (r * m->mw > i)
        r--;
    else if ((r + 1) * m->mw <= i)
        r++;
    *y = (long)r;
    *x = (long)(i - r * m->mw);
}

void brki_mask_free(brki_masker *m)
{
    brk_allocator a;
    if (!m)
        return;
    a = m->alloc;
    brki_free(&a, m->rdir);
    brki_free(&a, m->odir);
    brki_free(&a, m->in_t);
    brki_free(&a, m->rnear);
    brki_free(&a, m->flag);
    brki_free(&a, m->occ);
    brki_free(&a, m->occx);
    brki_free(&a, m->occy);
    brki_free(&a, m->occb);
    brki_free(&a, m->row0);
    brki_free(&a, m->queue);
    brki_free(&a, m->cand);
    brki_free(&a, m->bt);
    brki_free(&a, m->ba);
    brki_free(&a, m->bdec);
    brki_free(&a, m);
}

/* The masker's sizes and the direction tolerance. */
static void masker_sizes(brki_masker *m, brk_ctx *ctx,
                         const brk_grid *reference, const brk_grid *map,
                         double direction_tol_deg)
{
    m->alloc = ctx->alloc;
    m->rw = reference->width;
    m->rh = reference->height;
    m->mw = map->width;
    m->mh = map->height;
    m->dir_tol = direction_tol_deg;
    m->inv_mw = 1.0 / (double)(m->mw ? m->mw : 1);
    m->drw = (double)m->rw;
    m->drh = (double)m->rh;
}

/* The tolerances from both maps' spacing (occupancy mocc, rocc; n_ref
 * occupied reference cells): bridge gaps of up to 1.5 times the map's
 * spacing (at least one missing cell); accept up to the coarser spacing,
 * plus one cell for resampling and registration error (or mask_dist when
 * it is > 0). The tuning's island size, rate and labelling, and the
 * blocks agreement rates are taken in. */
static void masker_tolerances(brki_masker *m, brk_ctx *ctx,
                              const uint8_t *mocc, const uint8_t *rocc,
                              size_t n_ref, double mask_dist)
{
    double s;
    m->spacing_m = median_spacing(mocc, m->mw, m->mh, m->n_occ);
    m->spacing_r = median_spacing(rocc, m->rw, m->rh, n_ref);
    m->gap = clampi((int)ceil(1.5 * m->spacing_m), 2, 16);
    s = m->spacing_m > m->spacing_r ? m->spacing_m : m->spacing_r;
    if (mask_dist > 0.0)
        m->dist_tol = clampi((int)ceil(mask_dist), 1, DIST_CAP - 1);
    else
        m->dist_tol = clampi((int)ceil(s) + 1, 2, 16);
    m->min_island = (size_t)(ctx->tuning.mask.island_gaps * m->gap);
    m->rate_min = ctx->tuning.mask.rate_min;
    m->resolve_directions = ctx->tuning.mask.resolve_directions;
    m->block = clampi(4 * m->gap, 8, 64);
    m->bw = (m->mw + (size_t)m->block - 1) / (size_t)m->block;
    m->bh = (m->mh + (size_t)m->block - 1) / (size_t)m->block;
}

/* The masker's images and lists (brki_mask_free frees what there is). */
static brk_status masker_alloc(brki_masker *m)
{
    const brk_allocator *a = &m->alloc;
    size_t n = m->n_occ ? m->n_occ : 1, nb = m->bw * m->bh;
    m->rdir = brki_malloc(a, m->rw * m->rh);
    m->odir = brki_malloc(a, n);
    m->in_t = brki_malloc(a, n);
    m->rnear = brki_calloc(a, (m->rw * m->rh + 63) / 64, sizeof *m->rnear);
    m->occ = brki_alloc_n(a, n, sizeof *m->occ);
    m->occx = brki_alloc_n(a, n, sizeof *m->occx);
    m->occy = brki_alloc_n(a, n, sizeof *m->occy);
    m->occb = brki_alloc_n(a, n, sizeof *m->occb);
    m->row0 = brki_alloc_n(a, m->mh + 1, sizeof *m->row0);
    m->queue = brki_alloc_n(a, n, sizeof *m->queue);
    m->cand = brki_alloc_n(a, n, sizeof *m->cand);
    m->bt = brki_calloc(a, nb, sizeof *m->bt);
    m->ba = brki_calloc(a, nb, sizeof *m->ba);
    m->bdec = brki_calloc(a, nb, 1);
    if (!m->rdir || !m->odir || !m->rnear || !m->in_t || !m->occ ||
        !m->occx || !m->occy || !m->occb || !m->row0 || !m->queue ||
        !m->cand || !m->bt || !m->ba || !m->bdec)
        return BRK_E_NO_MEMORY;
    return BRK_OK;
}

/* The wall directions: of the nearest occupied reference cell (with the
 * distance test's bits, rnear, and the count of each direction), and of
 * every occupied map cell; each measured in a window of twice its map's
 * spacing. */
static brk_status masker_directions(brki_masker *m, const uint8_t *rocc,
                                    const uint8_t *mocc)
{
    const brk_allocator *a = &m->alloc;
    int wr_m = clampi((int)ceil(2.0 * m->spacing_m), 3, 24);
    int wr_r = clampi((int)ceil(2.0 * m->spacing_r), 3, 24);
    uint8_t *rdist = brki_malloc(a, m->rw * m->rh);
    int64_t *cols = brki_alloc_n(a, 3 * (m->rw > m->mw ? m->rw : m->mw),
                                 sizeof *cols);
    size_t k;
    if (!rdist || !cols) {
        brki_free(a, rdist);
        brki_free(a, cols);
        return BRK_E_NO_MEMORY;
    }
    distance_direction(rocc, m->rw, m->rh, wr_r, cols, rdist, m->rdir);
    near_bits(rdist, m->rw * m->rh, (unsigned)m->dist_tol, m->rnear);
    for (k = 0; k < m->rw * m->rh; k++)
        if (rocc[k] && m->rdir[k] < 180)
            m->rhist[m->rdir[k]]++;
    brki_free(a, rdist);
    directions(mocc, m->mw, m->mh, wr_m, cols, m->odir, 1);
    brki_free(a, cols);
    return BRK_OK;
}

/* The occupied map cells in raster order - index, column, row, block -
 * each row's first, and T as all of them; mocc is left zero (it becomes
 * the flag image). */
static void masker_cells(brki_masker *m, uint8_t *mocc)
{
    size_t x, y, k = 0;
    memset(m->in_t, 1, m->n_occ);
    for (y = 0; y < m->mh; y++) {
        m->row0[y] = (uint32_t)k;
        for (x = brki_next_set(mocc + y * m->mw, 0, m->mw); x < m->mw;
             x = brki_next_set(mocc + y * m->mw, x + 1, m->mw)) {
            size_t i = y * m->mw + x;
            m->occx[k] = (uint32_t)x;
            m->occy[k] = (uint32_t)y;
            m->occb[k] = (uint32_t)((y / (size_t)m->block) * m->bw +
                                    x / (size_t)m->block);
            m->occ[k++] = (uint32_t)i;
            mocc[i] = 0;
        }
    }
    m->row0[m->mh] = (uint32_t)k;
}

brk_status brki_mask_new(brk_ctx *ctx, const brk_grid *reference,
                           const brk_grid *map, double mask_dist,
                           double direction_tol_deg, brki_masker **out)
{
    const brk_allocator *a = &ctx->alloc;
    brki_masker *m;
    uint8_t *rocc = NULL, *mocc = NULL;
    size_t n_ref = 0;
    brk_status st = BRK_E_NO_MEMORY;

    *out = NULL;
    m = brki_calloc(a, 1, sizeof *m);
    if (m) {
        masker_sizes(m, ctx, reference, map, direction_tol_deg);
        rocc = occupancy(a, reference, &n_ref);
        mocc = occupancy(a, map, &m->n_occ);
    }
    if (rocc && mocc)
        st = m->n_occ > UINT32_MAX || m->mw * m->mh > UINT32_MAX
                 ? BRK_E_TOO_LARGE
                 : BRK_OK;
    if (st == BRK_OK) {
        masker_tolerances(m, ctx, mocc, rocc, n_ref, mask_dist);
        st = masker_alloc(m);
    }
    if (st == BRK_OK)
        st = masker_directions(m, rocc, mocc);
    if (st == BRK_OK) {
        masker_cells(m, mocc);
        m->flag = mocc; /* zero again: the map-sized flag image, in memory */
        mocc = NULL;
    }
    brki_free(a, rocc);
    brki_free(a, mocc);
    if (st == BRK_OK) {
        *out = m;
        return BRK_OK;
    }
    brki_mask_free(m);
    if (st == BRK_E_TOO_LARGE)
        return brki_error(ctx, BRK_E_TOO_LARGE,
                          "brk_analyze: map of %zu x %zu cells is too "
                          "large to analyse",
                          map->width, map->height);
    return brki_error(ctx, BRK_E_NO_MEMORY,
                      "brk_analyze: out of memory for the masks of a %zu x "
                      "%zu map",
                      map->width, map->height);
}

size_t brki_mask_occupied(const brki_masker *m, const uint32_t **cells)
{
    if (cells)
        *cells = m->occ;
    return m->n_occ;
}

void brki_mask_coords(const brki_masker *m, const uint32_t **x,
                        const uint32_t **y)
{
    *x = m->occx;
    *y = m->occy;
}

size_t brki_mask_index(const brki_masker *m, size_t cell)
{
    size_t y, x, lo, hi;
    if (cell >= m->mw * m->mh)
        return (size_t)-1;
    y = cell / m->mw;
    x = cell - y * m->mw;
    lo = m->row0[y];
    hi = m->row0[y + 1];
    while (lo < hi) { /* the row's cells, by column */
        size_t mid = lo + (hi - lo) / 2;
        if (m->occx[mid] < x)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < m->row0[y + 1] && m->occx[lo] == x ? lo : (size_t)-1;
}

const uint8_t *brki_mask_in_t(const brki_masker *m) { return m->in_t; }
int brki_mask_dist_tol(const brki_masker *m) { return m->dist_tol; }
int brki_mask_gap(const brki_masker *m) { return m->gap; }
double brki_mask_spacing(const brki_masker *m, int of_reference)
{
    return of_reference ? m->spacing_r : m->spacing_m;
}

const uint8_t *brki_mask_directions(const brki_masker *m)
{
    return m->odir;
}

const size_t *brki_mask_ref_directions(const brki_masker *m)
{
    return m->rhist;
}

unsigned brki_mask_direction(const brki_masker *m, size_t cell)
{
    size_t lo = 0, hi = m->n_occ;
    while (lo < hi) { /* occ is ascending */
        size_t mid = lo + (hi - lo) / 2;
        if (m->occ[mid] < cell)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < m->n_occ && m->occ[lo] == cell ? m->odir[lo] : DIR_NONE;
}

/* A pose prepared for many agreement tests. */
typedef struct prepared {
    double c, s, tx, ty, deg;
    int directions; /* 0: the distance test alone */
} prepared;

static void prepare(prepared *p, const brk_pose2 *pose)
{
    double deg = fmod(pose->theta * (180.0 / 3.14159265358979323846), 180.0);
    p->c = cos(pose->theta);
    p->s = sin(pose->theta);
    p->tx = pose->tx;
    p->ty = pose->ty;
    p->deg = deg < 0.0 ? deg + 180.0 : deg;
    p->directions = 1;
}

/* Whether a map cell of wall direction dm at column x, row y agrees
 * under p. */
static int agrees_dir(const brki_masker *m, unsigned dm, double x, double y,
                      const prepared *p)
{
    /* the R cell is (floor(xr), floor(yr)); on the grid exactly when
     * 0 <= xr < rw and 0 <= yr < rh, and there floor is truncation */
    double xr = p->c * x - p->s * y + p->tx + 0.5;
    double yr = p->s * x + p->c * y + p->ty + 0.5;
    size_t j;
    unsigned dr;
    double diff;
    if (!(xr >= 0.0 && yr >= 0.0 && xr < m->drw && yr < m->drh))
        return 0;
    j = (size_t)yr * m->rw + (size_t)xr;
    if (!brki_bit(m->rnear, j))
        return 0; /* no occupied R cell within dist_tol */
    dr = m->rdir[j];
    if (!p->directions || dm == DIR_NONE || dr == DIR_NONE)
        return 1;
    /* fmod(v, 180) for v in [181, 720): each subtraction is exact (v and
     * 180 are multiples of ulp(v)), so this is fmod's value, cheaper */
    diff = (double)dm + p->deg - (double)dr + 360.0;
    while (diff >= 180.0)
        diff -= 180.0;
    if (diff > 90.0)
        diff = 180.0 - diff;
    return diff <= m->dir_tol;
}

static int agrees(const brki_masker *m, size_t cell, const prepared *p)
{
    long x, y;
    cell_xy(m, cell, &x, &y);
    return agrees_dir(m,
                      p->directions ? brki_mask_direction(m, cell)
                                    : DIR_NONE,
                      (double)x, (double)y, p);
}

/* The same for the k-th occupied cell. */
static int agrees_k(const brki_masker *m, size_t k, const prepared *p)
{
    return agrees_dir(m, m->odir[k], (double)m->occx[k], (double)m->occy[k],
                      p);
}

/* Pushes every neighbour of `i` within the gap whose flag is `from`,
 * setting it to `to`; returns the new tail. */
static size_t spread(brki_masker *m, size_t i, uint8_t from, uint8_t to,
                     size_t tail)
{
    long g = m->gap, x, y, dx, dy;
    cell_xy(m, i, &x, &y);
    for (dy = -g; dy <= g; dy++) {
        long yy = y + dy;
        uint8_t *row;
        if (yy < 0 || yy >= (long)m->mh)
            continue;
        row = m->flag + (size_t)yy * m->mw;
        for (dx = -g; dx <= g; dx++) {
            long xx = x + dx;
            if (xx < 0 || xx >= (long)m->mw || row[xx] != from)
                continue;
            row[xx] = to;
            m->queue[tail++] = (uint32_t)((size_t)yy * m->mw + (size_t)xx);
        }
    }
    return tail;
}

void brki_mask_take(brki_masker *m, const uint32_t *cells, size_t n)
{
    size_t k, mn = m->mw * m->mh;
    /* marked in the map-sized flag image, then read off in the order of
     * the occupied cells: no search per cell */
    for (k = 0; k < n; k++)
        if (cells[k] < mn)
            m->flag[cells[k]] = 1;
    for (k = 0; k < m->n_occ; k++)
        if (m->flag[m->occ[k]]) {
            m->in_t[k] = 0;
            m->flag[m->occ[k]] = 0;
        }
    for (k = 0; k < n; k++) /* cells that are not occupied */
        if (cells[k] < mn)
            m->flag[cells[k]] = 0;
}

size_t brki_mask_grow(brki_masker *m, const brk_pose2 *pose,
                      uint32_t *region)
{
    prepared p;
    size_t k, n_cand = 0, tail = 0, best_start = 0, best_len = 0;
    size_t n_region = 0;
    prepare(&p, pose);
    /* Agreement rate of T in blocks: where a transform is right for a
     * piece of the map, most of the piece's cells agree; elsewhere only a
     * chance share does (walls of other partitions that cross R's walls,
     * clutter). Agreeing cells count only where the rate over the 3 x 3
     * blocks around theirs reaches m->rate_min. */
    memset(m->bt, 0, m->bw * m->bh * sizeof *m->bt);
    memset(m->ba, 0, m->bw * m->bh * sizeof *m->ba);
    memset(m->bdec, 0, m->bw * m->bh);
    for (k = 0; k < m->n_occ; k++) {
        uint32_t b;
        if (!m->in_t[k])
            continue;
        b = m->occb[k];
        m->bt[b]++;
        if (agrees_k(m, k, &p)) {
            m->ba[b]++;
            m->cand[n_cand++] = (uint32_t)k; /* occupied cell k: i */
        }
    }
    for (k = 0; k < n_cand; k++) {
        uint32_t i = m->occ[m->cand[k]];
        size_t nt = 0, na = 0, b = m->occb[m->cand[k]];
        long bx, by, x, y;
        /* the test depends on the block alone: taken once per block */
        if (m->bdec[b]) {
            if (m->bdec[b] == 1)
                m->flag[i] = 1;
            continue;
        }
        bx = (long)(b % m->bw);
        by = (long)(b / m->bw);
        for (y = by - 1; y <= by + 1; y++)
            for (x = bx - 1; x <= bx + 1; x++)
                if (x >= 0 && y >= 0 && x < (long)m->bw && y < (long)m->bh) {
                    nt += m->bt[(size_t)y * m->bw + (size_t)x];
                    na += m->ba[(size_t)y * m->bw + (size_t)x];
                }
        m->bdec[b] = (double)na >= m->rate_min * (double)nt ? 1 : 2;
        if (m->bdec[b] == 1)
            m->flag[i] = 1;
    }
    /* Connected components (gaps up to m->gap bridged), in raster order of
     * their first cell. The region is every component of at least
     * min_island cells - one partition is everything the robot saw between
     * two bumps, furniture and far walls included, and a short stretch of
     * the path sees far walls as pieces of a few cells - and always the
     * largest one; smaller pieces (single cells on drawn maps) stay in T.
     * min_island is island_gaps (tuning.h) gaps: a larger bound leaves out
     * the pieces that small partitions are made of. */
    for (k = 0; k < n_cand; k++) {
        uint32_t seed = m->occ[m->cand[k]];
        size_t start = tail, head = tail;
        if (m->flag[seed] != 1)
            continue;
        m->flag[seed] = 2;
        m->queue[tail++] = seed;
        while (head < tail)
            tail = spread(m, m->queue[head++], 1, 2, tail);
        if (tail - start >= m->min_island) {
            memmove(region + n_region, m->queue + start,
                    (tail - start) * sizeof *region);
            n_region += tail - start;
        } else if (tail - start > best_len) {
            best_len = tail - start;
            best_start = start;
        }
    }
    if (n_region == 0 && best_len) {
        memcpy(region, m->queue + best_start, best_len * sizeof *region);
        n_region = best_len;
    }
    for (k = 0; k < n_cand; k++)
        m->flag[m->occ[m->cand[k]]] = 0;
    return n_region;
}

size_t brki_mask_unexplained(const brki_masker *m, const brk_pose2 *poses,
                             size_t n_poses, uint32_t *cells, size_t n)
{
    size_t j, k, out;
    /* pose by pose, the cells that pose explains go */
    for (j = 0; j < n_poses && n > 0; j++) {
        prepared p;
        size_t jo = 0;
        prepare(&p, &poses[j]);
        for (k = out = 0; k < n; k++) {
            /* occ is ascending as well: one walk finds every cell's number */
            while (jo < m->n_occ && m->occ[jo] < cells[k])
                jo++;
            if (jo == m->n_occ || m->occ[jo] != cells[k] ||
                !agrees_k(m, jo, &p))
                cells[out++] = cells[k];
        }
        n = out;
    }
    return n;
}

size_t brki_mask_estimate(const brki_masker *m, const brk_pose2 *pose,
                          size_t stride)
{
    prepared p;
    size_t k, n = 0;
    prepare(&p, pose);
    if (stride < 1)
        stride = 1;
    for (k = 0; k < m->n_occ; k += stride)
        if (m->in_t[k] && agrees_k(m, k, &p))
            n++;
    return n * stride;
}

/* Whether the k-th occupied cell agrees under pose j in the final
 * labelling: by pp[j], or by the distance test alone, near[j], unless the
 * tuning's resolve_directions is set. */
static int resolve_agrees(const brki_masker *m, size_t k,
                          const prepared *pp, const uint64_t *const *near,
                          size_t j)
{
    return m->resolve_directions ? agrees_k(m, k, &pp[j])
                                 : brki_bit(near[j], k);
}

/* The flags of the final labelling - 2: seed (an uncontested member of its
 * partition), 1: candidate (contested, or leftover that agrees under some
 * partition) - and the seeds queued by their index in occ; returns the
 * queue's tail. */
static size_t resolve_seeds(brki_masker *m, const prepared *pp,
                            const uint64_t *const *near, size_t n_poses,
                            const uint16_t *labels)
{
    size_t k, j, tail = 0;
    for (k = 0; k < m->n_occ; k++) {
        uint32_t i = m->occ[k];
        uint16_t l = labels[k];
        int other = 0;
        for (j = 0; j < n_poses && !other; j++)
            if (j + 1 != l && resolve_agrees(m, k, pp, near, j))
                other = 1;
        if (l != BRKI_LABEL_REMAINING && l >= 1 && l <= n_poses) {
            if (other) {
                m->flag[i] = 1;
            } else {
                m->flag[i] = 2;
                m->queue[tail++] = (uint32_t)k;
            }
        } else if (other) {
            m->flag[i] = 1;
        }
    }
    return tail;
}

/* Breadth first from every seed at once: a candidate goes to the
 * partition that reaches it first (within the gap) through cells agreeing
 * with it, and is settled (flag 2) and passed on in turn. */
static void resolve_spread(brki_masker *m, const prepared *pp, size_t tail,
                           uint16_t *labels)
{
    size_t head = 0;
    while (head < tail) {
        uint32_t kk = m->queue[head++];
        uint16_t l = labels[kk];
        const prepared *p = &pp[l - 1];
        long g = m->gap, x = (long)m->occx[kk], y = (long)m->occy[kk], dx,
             dy;
        for (dy = -g; dy <= g; dy++) {
            long yy = y + dy;
            if (yy < 0 || yy >= (long)m->mh)
                continue;
            for (dx = -g; dx <= g; dx++) {
                long xx = x + dx;
                size_t q, kq;
                if (xx < 0 || xx >= (long)m->mw)
                    continue;
                q = (size_t)yy * m->mw + (size_t)xx;
                if (m->flag[q] != 1 || !agrees(m, q, p))
                    continue;
                kq = brki_mask_index(m, q); /* flagged: occupied */
                m->flag[q] = 2;
                labels[kq] = l;
                m->queue[tail++] = (uint32_t)kq;
            }
        }
    }
}

/* The label of the nearest settled cell, ring by ring out to SPECK_REACH
 * gaps, under whose partition the k-th occupied cell agrees; 0 if none. */
static uint16_t nearest_settled(const brki_masker *m, size_t k,
                                const prepared *pp,
                                const uint64_t *const *near,
                                const uint16_t *labels)
{
    long reach = SPECK_REACH * (long)m->gap, r, dx, dy;
    long x = (long)m->occx[k], y = (long)m->occy[k];
    for (r = 1; r <= reach; r++)
        for (dy = -r; dy <= r; dy++) {
            long yy = y + dy, step = (dy == -r || dy == r) ? 1 : 2 * r;
            if (yy < 0 || yy >= (long)m->mh)
                continue;
            for (dx = -r; dx <= r; dx += step) {
                long xx = x + dx;
                size_t q;
                uint16_t lq;
                if (xx < 0 || xx >= (long)m->mw)
                    continue;
                q = (size_t)yy * m->mw + (size_t)xx;
                if (m->flag[q] != 2)
                    continue;
                lq = labels[brki_mask_index(m, q)];
                if (resolve_agrees(m, k, pp, near, lq - 1))
                    return lq;
            }
        }
    return 0;
}

/* Specks: leftover cells too small to be a region of their own (far beams
 * are dots) that agree under a partition whose settled cells lie within
 * SPECK_REACH gaps go to the nearest such partition. They do not pass
 * their label on. */
static void resolve_specks(brki_masker *m, const prepared *pp,
                           const uint64_t *const *near, uint16_t *labels)
{
    size_t k;
    for (k = 0; k < m->n_occ; k++) {
        uint32_t i = m->occ[k];
        uint16_t l;
        if (m->flag[i] != 1 || labels[k] != BRKI_LABEL_REMAINING)
            continue;
        l = nearest_settled(m, k, pp, near, labels);
        if (l) {
            labels[k] = l;
            m->flag[i] = 3;
        }
    }
}

brk_status brki_mask_resolve(brk_ctx *ctx, brki_masker *m,
                             const brk_pose2 *poses,
                             const uint64_t *const *near, size_t n_poses,
                             uint16_t *labels)
{
    prepared *pp;
    size_t k, j;
    if (n_poses == 0)
        return BRK_OK;
    pp = brki_alloc_n(&ctx->alloc, n_poses, sizeof *pp);
    if (!pp)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_analyze: out of memory");
    /* The final labelling tests distance alone (unless the tuning's
     * resolve_directions is set; it is not by default): wall directions
     * keep the growing of one partition's region from running along the
     * crossing walls of another, but cells are only passed on here next to
     * settled cells, and the local direction of a map cell where
     * partitions overlap is the mixture of both, which would leave a third
     * of them out. */
    for (j = 0; j < n_poses; j++) {
        prepare(&pp[j], &poses[j]);
        pp[j].directions = m->resolve_directions;
    }
    resolve_spread(m, pp, resolve_seeds(m, pp, near, n_poses, labels),
                   labels);
    resolve_specks(m, pp, near, labels);
    for (k = 0; k < m->n_occ; k++)
        m->flag[m->occ[k]] = 0;
    brki_free(&ctx->alloc, pp);
    return BRK_OK;
}

void brki_mask_explain(const brki_masker *m, const uint32_t *region,
                       size_t n, const brk_pose2 *pose, uint8_t weight,
                       uint8_t *ref_weight)
{
    prepared p;
    long r = m->dist_tol, dx, dy;
    size_t k;
    prepare(&p, pose);
    for (k = 0; k < n; k++) {
        long cx, cy;
        double x, y, fx, fy;
        cell_xy(m, region[k], &cx, &cy);
        x = (double)cx;
        y = (double)cy;
        fx = floor(p.c * x - p.s * y + p.tx + 0.5);
        long xr, yr;
        fy = floor(p.s * x + p.c * y + p.ty + 0.5);
        if (fx < -(double)r || fy < -(double)r ||
            fx > (double)(m->rw + (size_t)r) ||
            fy > (double)(m->rh + (size_t)r))
            continue;
        xr = (long)fx;
        yr = (long)fy;
        for (dy = -r; dy <= r; dy++) {
            long yy = yr + dy;
            if (yy < 0 || yy >= (long)m->rh)
                continue;
            for (dx = -r; dx <= r; dx++) {
                long xx = xr + dx;
                uint8_t *w;
                if (xx < 0 || xx >= (long)m->rw)
                    continue;
                w = &ref_weight[(size_t)yy * m->rw + (size_t)xx];
                if (*w > weight)
                    *w = weight;
            }
        }
    }
}

size_t brki_mask_near_words(const brki_masker *m)
{
    return (m->n_occ + 63) / 64;
}

void brki_mask_near(const brki_masker *m, const brk_pose2 *pose,
                    uint64_t *bits)
{
    prepared p;
    size_t k;
    prepare(&p, pose);
    p.directions = 0;
    memset(bits, 0, brki_mask_near_words(m) * sizeof *bits);
    for (k = 0; k < m->n_occ; k++)
        if (agrees_k(m, k, &p))
            brki_bit_set(bits, k);
}

brk_status brki_mask_near_all(brk_ctx *ctx, const brki_masker *m,
                              const brk_pose2 *poses, size_t n,
                              uint64_t **bits, const uint64_t ***near)
{
    size_t words = brki_mask_near_words(m), j;
    *bits = brki_alloc_n(&ctx->alloc, n * words, sizeof **bits);
    *near = brki_alloc_n(&ctx->alloc, n, sizeof **near);
    if (!*bits || !*near)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    for (j = 0; j < n; j++) {
        (*near)[j] = *bits + j * words;
        brki_mask_near(m, &poses[j], *bits + j * words);
    }
    return BRK_OK;
}

int brki_mask_ref_near(const brki_masker *m, size_t u, size_t v)
{
    return brki_bit(m->rnear, v * m->rw + u);
}

unsigned brki_mask_ref_direction(const brki_masker *m, size_t u, size_t v)
{
    return m->rdir[v * m->rw + u];
}
