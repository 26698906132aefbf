/* grid.c - the occupancy grid: owned cells or a borrowed strided view;
 * and the check of strided output buffers (strided.h). */
#include "brk_internal.h"
#include "strided.h"

#include <math.h>
#include <string.h>

/* The largest |offset| a view may reach, checked so that the offset
 * arithmetic in brki_cell() can never overflow ptrdiff_t. */
#define BRKI_PTRDIFF_MAX ((ptrdiff_t)(((size_t)-1) >> 1))

/* |n * s| <= limit without overflow; the product goes to *prod. */
static int mul_fits(size_t n, ptrdiff_t s, size_t *prod)
{
    size_t a = s < 0 ? (size_t)0 - (size_t)s : (size_t)s;
    if (a && n > ((size_t)BRKI_PTRDIFF_MAX) / a)
        return 0;
    *prod = n * a;
    return 1;
}

/* Whether (w-1)*|cs| + (h-1)*|rs| fits in ptrdiff_t. */
static int strides_fit(size_t w, size_t h, ptrdiff_t rs, ptrdiff_t cs)
{
    size_t a, b;
    if (!mul_fits(w - 1, cs, &a) || !mul_fits(h - 1, rs, &b))
        return 0;
    return a <= (size_t)BRKI_PTRDIFF_MAX - b;
}

brk_status brki_strided_out(brk_ctx *ctx, const char *fn, size_t w,
                            size_t h, size_t count, ptrdiff_t *row_stride,
                            ptrdiff_t *col_stride)
{
    ptrdiff_t rs, cs;
    size_t a, b;
    if (*row_stride == 0 && *col_stride == 0) {
        if (w > (size_t)BRKI_PTRDIFF_MAX)
            return brki_error(ctx, BRK_E_SIZE_MISMATCH,
                              "%s: rows of %zu cells overflow the offsets",
                              fn, w);
        *row_stride = (ptrdiff_t)w;
        *col_stride = 1;
    }
    rs = *row_stride;
    cs = *col_stride;
    if (w == 0 || h == 0)
        return BRK_OK;
    /* Offsets y*rs + x*cs from 0 to (h-1)*rs + (w-1)*cs: a negative
     * stride along more than one cell reaches below 0. */
    if ((w > 1 && cs < 0) || (h > 1 && rs < 0))
        return brki_error(ctx, BRK_E_SIZE_MISMATCH,
                          "%s: strides (%td, %td) reach before the start of "
                          "the buffer",
                          fn, rs, cs);
    if (!mul_fits(w - 1, cs, &a) || !mul_fits(h - 1, rs, &b) ||
        a > (size_t)BRKI_PTRDIFF_MAX - b)
        return brki_error(ctx, BRK_E_SIZE_MISMATCH,
                          "%s: strides (%td, %td) overflow the offsets of "
                          "%zu x %zu cells",
                          fn, rs, cs, w, h);
    if (a + b >= count)
        return brki_error(ctx, BRK_E_SIZE_MISMATCH,
                          "%s: out_count %zu is smaller than the %zu "
                          "elements a %zu x %zu grid with strides (%td, %td) "
                          "needs",
                          fn, count, a + b + 1, w, h, rs, cs);
    return BRK_OK;
}

static brk_grid *grid_alloc(brk_ctx *ctx)
{
    brk_grid *g = brki_malloc(&ctx->alloc, sizeof *g);
    if (!g)
        return NULL;
    memset(g, 0, sizeof *g);
    g->alloc = ctx->alloc;
    g->flags = BRK_WRAP_CODES;
    return g;
}

brk_status brk_grid_new(brk_ctx *ctx, size_t width, size_t height,
                        brk_grid **out)
{
    brk_grid *g;
    brk_status st;
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_new: out is NULL");
    *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    st = brki_check_size(ctx, width, height, "brk_grid_new");
    if (st != BRK_OK)
        return st;
    g = grid_alloc(ctx);
    if (!g)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_grid_new: out of memory");
    /* BRK_CELL_FREE is 0. */
    g->owned = brki_calloc(&ctx->alloc, width, height);
    if (!g->owned) {
        brki_free(&ctx->alloc, g);
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_grid_new: out of memory for %zu x %zu cells",
                          width, height);
    }
    g->data = g->owned;
    g->width = width;
    g->height = height;
    g->row_stride = (ptrdiff_t)width;
    g->col_stride = 1;
    *out = g;
    return BRK_OK;
}

brk_status brk_grid_wrap(brk_ctx *ctx, const void *data, size_t width,
                         size_t height, ptrdiff_t row_stride,
                         ptrdiff_t col_stride, unsigned flags,
                         brk_grid **out)
{
    brk_grid *g;
    brk_status st;
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_wrap: out is NULL");
    *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!data)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_wrap: data is NULL");
    if (flags != BRK_WRAP_CODES && flags != BRK_WRAP_NONZERO)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_wrap: unknown flags 0x%x", flags);
    st = brki_check_size(ctx, width, height, "brk_grid_wrap");
    if (st != BRK_OK)
        return st;
    if (!strides_fit(width, height, row_stride, col_stride))
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_wrap: strides (%td, %td) overflow for "
                          "%zu x %zu cells",
                          row_stride, col_stride, width, height);
    g = grid_alloc(ctx);
    if (!g)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_grid_wrap: out of memory");
    g->data = data;
    g->width = width;
    g->height = height;
    g->row_stride = row_stride;
    g->col_stride = col_stride;
    g->flags = flags;
    if (flags == BRK_WRAP_CODES) {
        size_t x, y;
        for (y = 0; y < height; y++)
            for (x = 0; x < width; x++) {
                int v = brki_cell(g, x, y);
                if (v > BRK_CELL_UNKNOWN) {
                    brki_free(&ctx->alloc, g);
                    return brki_error(
                        ctx, BRK_E_INVALID_ARGUMENT,
                        "brk_grid_wrap: cell (%zu, %zu) is %d, not a "
                        "brk_cell code 0, 1 or 2 (use BRK_WRAP_NONZERO for "
                        "0/nonzero masks)",
                        x, y, v);
                }
            }
    }
    *out = g;
    return BRK_OK;
}

brk_status brk_grid_copy(brk_ctx *ctx, const brk_grid *src, brk_grid **out)
{
    brk_grid *g;
    brk_status st;
    size_t x, y;
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_copy: out is NULL");
    *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!src)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_copy: src is NULL");
    st = brk_grid_new(ctx, src->width, src->height, &g);
    if (st != BRK_OK)
        return st;
    if (src->owned) {
        memcpy(g->owned, src->owned, src->width * src->height);
    } else {
        for (y = 0; y < src->height; y++)
            for (x = 0; x < src->width; x++)
                g->owned[y * src->width + x] = (uint8_t)brki_cell(src, x, y);
    }
    g->resolution = src->resolution;
    g->origin_x = src->origin_x;
    g->origin_y = src->origin_y;
    g->origin_yaw = src->origin_yaw;
    *out = g;
    return BRK_OK;
}

brk_status brk_grid_walls(brk_ctx *ctx, const brk_grid *grid,
                          brk_grid **out)
{
    brk_grid *g;
    brk_status st;
    size_t x, y, w, h;
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_walls: out is NULL");
    *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    st = brk_grid_copy(ctx, grid, &g);
    if (st != BRK_OK)
        return st;
    w = grid->width;
    h = grid->height;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            if (brki_cell(grid, x, y) != BRK_CELL_UNKNOWN)
                continue;
            if ((x > 0 && brki_cell(grid, x - 1, y) == BRK_CELL_FREE) ||
                (x + 1 < w && brki_cell(grid, x + 1, y) == BRK_CELL_FREE) ||
                (y > 0 && brki_cell(grid, x, y - 1) == BRK_CELL_FREE) ||
                (y + 1 < h && brki_cell(grid, x, y + 1) == BRK_CELL_FREE))
                g->owned[y * w + x] = BRK_CELL_OCCUPIED;
        }
    *out = g;
    return BRK_OK;
}

brk_status brki_walls_of(brk_ctx *ctx, const brk_grid **reference,
                         const brk_grid **map, brk_grid **ref_walls,
                         brk_grid **map_walls)
{
    brk_status st;
    *ref_walls = *map_walls = NULL;
    if (brki_param(ctx, BRKI_P_WALLS) < 1.0 || !*reference || !*map)
        return BRK_OK;
    st = brk_grid_walls(ctx, *reference, ref_walls);
    if (st == BRK_OK)
        st = brk_grid_walls(ctx, *map, map_walls);
    if (st != BRK_OK) {
        brk_grid_free(*ref_walls);
        *ref_walls = NULL;
        return st;
    }
    *reference = *ref_walls;
    *map = *map_walls;
    return BRK_OK;
}

void brk_grid_free(brk_grid *grid)
{
    brk_allocator a;
    if (!grid)
        return;
    a = grid->alloc;
    brki_free(&a, grid->owned);
    brki_free(&a, grid);
}

size_t brk_grid_width(const brk_grid *grid) { return grid ? grid->width : 0; }

size_t brk_grid_height(const brk_grid *grid)
{
    return grid ? grid->height : 0;
}

/* Bytes of p[0..n) equal to c, eight at a time: a byte of v ^ pattern is
 * zero exactly where p matches, and ((x & 0x7f..) + 0x7f..) | x has the
 * top bit of every nonzero byte set. */
static size_t count_bytes(const uint8_t *p, size_t n, uint8_t c)
{
    const uint64_t ones = 0x0101010101010101u, low7 = 0x7f7f7f7f7f7f7f7fu;
    uint64_t pat = ones * c;
    size_t i = 0, k = 0;
    for (; i + 8 <= n; i += 8) {
        uint64_t v, x, t;
        memcpy(&v, p + i, 8);
        x = v ^ pat;
        t = ~(((x & low7) + low7) | x) & ~low7; /* top bit: byte was 0 */
        k += (size_t)(((t >> 7) * ones) >> 56);
    }
    for (; i < n; i++)
        k += p[i] == c;
    return k;
}

size_t brk_grid_count(const brk_grid *grid, brk_cell cell)
{
    size_t x, y, n = 0;
    if (!grid)
        return 0;
    if ((unsigned)cell > 255u)
        return 0;
    if (grid->owned)
        return count_bytes(grid->owned, grid->width * grid->height,
                           (uint8_t)cell);
    if (brki_rows_are_codes(grid)) {
        for (y = 0; y < grid->height; y++)
            n += count_bytes(grid->data + (ptrdiff_t)y * grid->row_stride,
                             grid->width, (uint8_t)cell);
        return n;
    }
    for (y = 0; y < grid->height; y++)
        for (x = 0; x < grid->width; x++)
            n += brki_cell(grid, x, y) == (int)cell;
    return n;
}

int brk_grid_get(const brk_grid *grid, size_t x, size_t y)
{
    if (!grid || x >= grid->width || y >= grid->height)
        return -1;
    return brki_cell(grid, x, y);
}

brk_status brk_grid_set(brk_grid *grid, size_t x, size_t y, brk_cell cell)
{
    if (!grid)
        return BRK_E_INVALID_ARGUMENT;
    if (!grid->owned)
        return BRK_E_NOT_SUPPORTED;
    if (x >= grid->width || y >= grid->height ||
        (cell != BRK_CELL_FREE && cell != BRK_CELL_OCCUPIED &&
         cell != BRK_CELL_UNKNOWN))
        return BRK_E_OUT_OF_RANGE;
    grid->owned[y * grid->width + x] = (uint8_t)cell;
    return BRK_OK;
}

brk_status brk_grid_export(const brk_grid *grid, uint8_t *dst,
                           size_t dst_size, ptrdiff_t row_stride,
                           ptrdiff_t col_stride)
{
    size_t x, y, w, h;
    brk_status st;
    if (!grid || !dst)
        return BRK_E_INVALID_ARGUMENT;
    w = grid->width;
    h = grid->height;
    st = brki_strided_out(NULL, "brk_grid_export", w, h, dst_size,
                          &row_stride, &col_stride);
    if (st != BRK_OK)
        return st;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            dst[y * (size_t)row_stride + x * (size_t)col_stride] =
                (uint8_t)brki_cell(grid, x, y);
    return BRK_OK;
}

double brk_grid_resolution(const brk_grid *grid)
{
    return grid ? grid->resolution : 0.0;
}

void brk_grid_origin(const brk_grid *grid, double *x, double *y, double *yaw)
{
    if (x)
        *x = grid ? grid->origin_x : 0.0;
    if (y)
        *y = grid ? grid->origin_y : 0.0;
    if (yaw)
        *yaw = grid ? grid->origin_yaw : 0.0;
}

double brk_grid_pair_resolution(const brk_grid *reference,
                                const brk_grid *map)
{
    double r = brk_grid_resolution(reference);
    return r > 0.0 ? r : brk_grid_resolution(map);
}

brk_status brki_check_resolutions(brk_ctx *ctx, const char *fn,
                                  const brk_grid *reference,
                                  const brk_grid *map)
{
    double rr = reference->resolution, mr = map->resolution;
    if (rr > 0.0 && mr > 0.0 && fabs(rr - mr) > 1e-6 * (rr > mr ? rr : mr))
        return brki_error(ctx, BRK_E_RESOLUTION,
                          "%s: the reference has %g m per cell and the map "
                          "%g m per cell; resample one of them",
                          fn, rr, mr);
    return BRK_OK;
}

brk_status brk_grid_set_resolution(brk_grid *grid, double resolution)
{
    if (!grid)
        return BRK_E_INVALID_ARGUMENT;
    if (!(resolution >= 0.0) || isinf(resolution))
        return BRK_E_OUT_OF_RANGE;
    grid->resolution = resolution;
    return BRK_OK;
}

brk_status brk_grid_set_origin(brk_grid *grid, double x, double y, double yaw)
{
    if (!grid)
        return BRK_E_INVALID_ARGUMENT;
    if (!isfinite(x) || !isfinite(y) || !isfinite(yaw))
        return BRK_E_OUT_OF_RANGE;
    grid->origin_x = x;
    grid->origin_y = y;
    grid->origin_yaw = yaw;
    return BRK_OK;
}

brk_status brk_grid_transform(brk_ctx *ctx, const brk_grid *src,
                              const brk_pose2 *transform, size_t width,
                              size_t height, brk_grid **out)
{
    brk_grid *g;
    brk_status st;
    double c, s, tx, ty;
    size_t x, y;
    if (!out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_transform: out is NULL");
    *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!src || !transform)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_grid_transform: %s is NULL",
                          src ? "transform" : "src");
    if (!isfinite(transform->theta) || !isfinite(transform->tx) ||
        !isfinite(transform->ty))
        return brki_error(ctx, BRK_E_OUT_OF_RANGE,
                          "brk_grid_transform: transform is not finite");
    st = brk_grid_new(ctx, width, height, &g);
    if (st != BRK_OK)
        return st;
    c = cos(transform->theta);
    s = sin(transform->theta);
    tx = transform->tx;
    ty = transform->ty;
    /* Inverse mapping: p = R q + t  =>  q = R^T (p - t). */
    for (y = 0; y < height; y++) {
        double dy = (double)y - ty;
        for (x = 0; x < width; x++) {
            double dx = (double)x - tx;
            double sx = floor(c * dx + s * dy + 0.5);
            double sy = floor(-s * dx + c * dy + 0.5);
            uint8_t v = BRK_CELL_UNKNOWN;
            if (sx >= 0.0 && sy >= 0.0 && sx < (double)src->width &&
                sy < (double)src->height)
                v = (uint8_t)brki_cell(src, (size_t)sx, (size_t)sy);
            g->owned[y * width + x] = v;
        }
    }
    *out = g;
    return BRK_OK;
}

brk_status brki_grid_scaled(brk_ctx *ctx, const brk_grid *g, double s,
                            brk_grid **out)
{
    size_t w, h, u, v, x, y;
    brk_grid *o;
    brk_status st;
    *out = NULL;
    if (!(s > 0.0) || !isfinite(s))
        return brki_error(ctx, BRK_E_OUT_OF_RANGE,
                          "scale %g is not positive", s);
    w = (size_t)ceil((double)g->width * s - 1e-9);
    h = (size_t)ceil((double)g->height * s - 1e-9);
    if (w == 0)
        w = 1;
    if (h == 0)
        h = 1;
    st = brk_grid_new(ctx, w, h, &o);
    if (st != BRK_OK)
        return st;
    for (v = 0; v < h; v++) {
        size_t sy = brki_scaled_coord(v, 1.0 / s, g->height);
        for (u = 0; u < w; u++) {
            size_t sx = brki_scaled_coord(u, 1.0 / s, g->width);
            o->owned[v * w + u] = (uint8_t)brki_cell(g, sx, sy);
        }
    }
    for (y = 0; y < g->height; y++) {
        size_t iy = brki_scaled_coord(y, s, h);
        for (x = 0; x < g->width; x++)
            if (brki_occupied(g, x, y))
                o->owned[iy * w + brki_scaled_coord(x, s, w)] =
                    BRK_CELL_OCCUPIED;
    }
    o->resolution = g->resolution > 0.0 ? g->resolution / s : 0.0;
    o->origin_x = g->origin_x;
    o->origin_y = g->origin_y;
    o->origin_yaw = g->origin_yaw;
    *out = o;
    return BRK_OK;
}
