/*
 * brk_internal.h - what every library source shares:
 *   - the context, struct brk_ctx (allocator, seed, log callback, the
 *     parameter values, the tuning constants, the last error);
 *   - the grid, struct brk_grid, and inline access to its cells;
 *   - allocation through the context's allocator;
 *   - errors (the last error of a context) and logging;
 *   - parameter values by dense index (the list itself: params.h) and the
 *     size check against max_cells;
 *   - the L1 distance transform internals of dt_manhattan.c;
 *   - a clock for reports and the JSON text buffer (jsonbuf.c).
 * The rest has headers of its own, included where it is used: params.h,
 * tuning.h, rng.h (PCG32), simd.h (vectorized loops), pose.h,
 * io_internal.h (map files, atomic output), similarity.h,
 * analyze_internal.h, perturb.h.
 *
 * Not installed; brki_* symbols are never exported (see src/libbrk.map).
 */
#ifndef BRK_INTERNAL_H
#define BRK_INTERNAL_H

#include "brk.h"
#include "params.h"
#include "tuning.h"

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define BRKI_ERR_LEN 512

struct brk_ctx {
    brk_allocator alloc;
    uint64_t seed;
    brk_log_fn log_fn;
    void *log_ud;
    double params[BRKI_P_COUNT];
    brki_tuning tuning; /* tuning.h: defaults, changed by tests alone */
    char err[BRKI_ERR_LEN];
};

/* Grid storage: either owned codes (row-major, width bytes a row) or a
 * borrowed view with strides and an interpretation flag. */
struct brk_grid {
    brk_allocator alloc;
    size_t width, height;
    const uint8_t *data; /* cell (x,y) at data[y*row_stride + x*col_stride] */
    ptrdiff_t row_stride, col_stride;
    uint8_t *owned;      /* non-NULL for owned grids (== data)            */
    unsigned flags;      /* BRK_WRAP_CODES or BRK_WRAP_NONZERO            */
    double resolution;
    double origin_x, origin_y, origin_yaw;
};

/* The cell code at (x, y); no bounds check. */
static inline int brki_cell(const brk_grid *g, size_t x, size_t y)
{
    uint8_t v = g->data[(ptrdiff_t)y * g->row_stride +
                        (ptrdiff_t)x * g->col_stride];
    if (g->flags & BRK_WRAP_NONZERO)
        return v ? BRK_CELL_OCCUPIED : BRK_CELL_FREE;
    return v;
}

static inline int brki_occupied(const brk_grid *g, size_t x, size_t y)
{
    return brki_cell(g, x, y) == BRK_CELL_OCCUPIED;
}

/* Whether the rows of g are its own contiguous bytes of brk_cell codes
 * (no stride between cells, no nonzero mapping to decode). */
static inline int brki_rows_are_codes(const brk_grid *g)
{
    return g->col_stride == 1 && !(g->flags & BRK_WRAP_NONZERO);
}

/* The brk_cell codes of row y: the grid's own bytes when they are
 * contiguous codes, else decoded into buf (width bytes). */
static inline const uint8_t *brki_row_codes(const brk_grid *g, size_t y,
                                            uint8_t *buf)
{
    size_t x;
    if (brki_rows_are_codes(g))
        return g->data + (ptrdiff_t)y * g->row_stride;
    for (x = 0; x < g->width; x++)
        buf[x] = (uint8_t)brki_cell(g, x, y);
    return buf;
}

/* The first x in [x, end) with p[x] != 0, else end: for masks that are
 * mostly zeros (T or a window of it, a map's occupancy), skipped eight
 * bytes at a time. */
static inline size_t brki_next_set(const uint8_t *p, size_t x, size_t end)
{
    while (x < end && (x & 7u) && !p[x])
        x++;
    for (; x + 8 <= end; x += 8) {
        uint64_t v;
        memcpy(&v, p + x, 8);
        if (v)
            break;
    }
    while (x < end && !p[x])
        x++;
    return x;
}

/* Allocation through the context's allocator. brki_alloc_n checks the
 * multiplication for overflow. All return NULL on failure and set no error
 * themselves; callers report BRK_E_NO_MEMORY with brki_error(). */
void *brki_malloc(const brk_allocator *a, size_t size);
void *brki_calloc(const brk_allocator *a, size_t n, size_t size);
void *brki_realloc(const brk_allocator *a, void *p, size_t size);
void brki_free(const brk_allocator *a, void *p);
void *brki_alloc_n(const brk_allocator *a, size_t n, size_t size);

/* Records a formatted message as the context's last error and returns
 * status, so that `return brki_error(ctx, BRK_E_IO, "%s: %s", path, why);`
 * reads naturally. ctx may be NULL. */
brk_status brki_error(brk_ctx *ctx, brk_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
void brki_clear_error(brk_ctx *ctx);
/* The argument checks of a constructor API: out (have_out: not NULL),
 * then ctx, then its source (`what`: "data", "path", "environment" ...),
 * with messages naming api; ctx.c. The caller sets *out to NULL first. */
brk_status brki_check_args(brk_ctx *ctx, const char *api, int have_out,
                           const void *source, const char *what);
/* Sends a message to the context's log callback, if any. */
void brki_log(brk_ctx *ctx, brk_log_level level, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Parameter value by dense index. */
static inline double brki_param(const brk_ctx *ctx, int index)
{
    return ctx->params[index];
}

/* BRK_E_RESOLUTION (with a message naming fn) when both grids have a
 * resolution and the two differ by more than 1e-6 of the larger; grid.c.
 * brk_grid_pair_resolution() is the one that counts for metres. */
brk_status brki_check_resolutions(brk_ctx *ctx, const char *fn,
                                  const brk_grid *reference,
                                  const brk_grid *map);

/* Under the parameter walls = 1, *reference and *map become their
 * brk_grid_walls() copies, returned in *ref_walls and *map_walls for the
 * caller to free; else nothing changes (both NULL). grid.c. */
brk_status brki_walls_of(brk_ctx *ctx, const brk_grid **reference,
                         const brk_grid **map, brk_grid **ref_walls,
                         brk_grid **map_walls);

/* g resampled by s > 0 into a new owned grid of ceil(w s) x ceil(h s)
 * cells (grid.c): cell (u, v) takes g's class at (floor(u / s + 0.5),
 * floor(v / s + 0.5)), clamped, and every occupied cell (x, y) of g is
 * also set occupied at (floor(s x + 0.5), floor(s y + 0.5)), its image,
 * so that none is lost where s < 1. Resolution g's / s (0 stays 0),
 * origin g's. */
brk_status brki_grid_scaled(brk_ctx *ctx, const brk_grid *g, double s,
                            brk_grid **out);

/* The image of map cell coordinate c under the scale s, clamped below n
 * (brki_grid_scaled's). */
static inline size_t brki_scaled_coord(size_t c, double s, size_t n)
{
    double v = floor(s * (double)c + 0.5);
    if (v < 0.0)
        return 0;
    return v >= (double)n ? n - 1 : (size_t)v;
}

/* Checks width * height against max_cells and overflow. */
brk_status brki_check_size(brk_ctx *ctx, size_t width, size_t height,
                           const char *what);

/* Every parameter to its default (params.c). */
void brki_params_init(double *params);


/* Monotonic wall-clock seconds (for reports only; never for results). */
double brki_now(void);

/* Growable text buffer for the JSON writers (snprintf-style front ends). */
typedef struct brki_buf {
    char *out;      /* caller buffer, may be NULL */
    size_t cap;     /* its capacity               */
    size_t len;     /* length the full text needs */
} brki_buf;
void brki_buf_printf(brki_buf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Prints a double in JSON: shortest round-trip form ("%.17g" trimmed),
 * "null" for NaN or infinities. */
void brki_buf_number(brki_buf *b, double v);
/* Terminates and returns the needed length. */
size_t brki_buf_finish(brki_buf *b);

#endif /* BRK_INTERNAL_H */
