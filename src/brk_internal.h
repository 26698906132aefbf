/*
 * brk_internal.h - definitions shared by the library's sources. Not
 * installed; brki_* symbols are never exported (see src/libbrk.map).
 */
#ifndef BRK_INTERNAL_H
#define BRK_INTERNAL_H

#include "brk.h"
#include "tuning.h"

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define BRKI_ERR_LEN 512

/* Vector versions of the hot loops (dt_manhattan.c, similarity.c,
 * register_arw.c), picked at load time where the toolchain can (GNU
 * ifunc): plain code for any x86-64, and AVX2. The arithmetic is the same
 * in both, so are the results, bit for bit. Build with -DBRK_NO_CLONES
 * (or the older -DBRK_DT_NO_CLONES) for the plain code alone. Sanitizer
 * builds get it too: an instrumented ifunc resolver runs during
 * relocation, before the sanitizer runtime is up, and crashes the process
 * at load. BRKI_CLONES is defined where the clones are made. */
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define BRKI_NO_CLONES 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define BRKI_NO_CLONES 1
#endif
#endif
#if defined(__GNUC__) && defined(__x86_64__) && defined(__linux__) &&      \
    defined(__GLIBC__) && !defined(BRKI_NO_CLONES) &&                       \
    !defined(BRK_NO_CLONES) && !defined(BRK_DT_NO_CLONES) &&                \
    (defined(__clang__) ? __clang_major__ >= 14 : __GNUC__ >= 6)
#define BRKI_CLONES 1
#endif
/* A function with an AVX2 clone, vectorized (gcc vectorizes at -O2 only
 * the cheapest loops). */
#ifdef BRKI_CLONES
#if defined(__clang__) /* vectorizes at -O2 by itself */
#define BRKI_HOT __attribute__((target_clones("avx2", "default")))
#else
#define BRKI_HOT                                                           \
    __attribute__((target_clones("avx2", "default"), optimize("tree-vectorize")))
#endif
#else
#define BRKI_HOT
#endif

/* Dense index of every parameter: the table in params.c. */
enum {
    BRKI_P_MAX_CELLS,
    BRKI_P_OCCUPIED_THRESH,
    BRKI_P_FREE_THRESH,
    BRKI_P_C_LOCK,
    BRKI_P_DIST_MAX,
    BRKI_P_ARW_ITERATIONS,
    BRKI_P_ARW_RESTARTS,
    BRKI_P_ARW_HISTORY,
    BRKI_P_ANGLE_STEP,
    BRKI_P_LEVELS,
    BRKI_P_HYPOTHESES,
    BRKI_P_MIN_CONFIDENCE,
    BRKI_P_MIN_OVERLAP,
    BRKI_P_MAX_EVALUATIONS,
    BRKI_P_ANGLE_RANGE,
    BRKI_P_SHIFT_RANGE,
    BRKI_P_MIN_PARTITION,
    BRKI_P_MIN_PARTITION_CELLS,
    BRKI_P_MAX_PARTITIONS,
    BRKI_P_EXPLAINED_WEIGHT,
    BRKI_P_MASK_DIST,
    BRKI_P_DIRECTION_TOL,
    BRKI_P_PERTURB_BUMPS,
    BRKI_P_PERTURB_PB,
    BRKI_P_PERTURB_THETA_MAX,
    BRKI_P_PERTURB_SHIFT_MAX,
    BRKI_P_PERTURB_RANGE,
    BRKI_P_PERTURB_BEAMS,
    BRKI_P_PERTURB_STEP,
    BRKI_P_PERTURB_FRAME_THETA,
    BRKI_P_PERTURB_FRAME_TX,
    BRKI_P_PERTURB_FRAME_TY,
    BRKI_P_PERTURB_SALT,
    BRKI_P_COUNT
};

/* PCG32 (O'Neill, pcg-random.org, "pcg32_random_r"): 64-bit LCG state,
 * XSH-RR output. Seeding: initstate = seed, initseq = BRKI_RNG_STREAM. */
#define BRKI_RNG_STREAM 0x853c49e6748fea9bULL
typedef struct brki_rng {
    uint64_t state;
    uint64_t inc;
} brki_rng;

void brki_rng_seed(brki_rng *rng, uint64_t initstate, uint64_t initseq);
uint32_t brki_rng_u32(brki_rng *rng);
/* Uniform in [0, 1) with 53 random bits. */
double brki_rng_uniform(brki_rng *rng);
/* Uniform integer in [0, bound) without modulo bias; bound >= 1. */
uint32_t brki_rng_below(brki_rng *rng, uint32_t bound);
/* Standard normal (Box-Muller on brki_rng_uniform; deterministic). */
double brki_rng_normal(brki_rng *rng);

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

/* Checks width * height against max_cells and overflow. */
brk_status brki_check_size(brk_ctx *ctx, size_t width, size_t height,
                           const char *what);

/* Every parameter to its default (params.c). */
void brki_params_init(double *params);

/* Atomic output (io_write.c): opens a temporary file beside `path`;
 * brki_out_commit() closes it and renames it into place, brki_out_abort()
 * closes and removes it. Errors name `path`. */
typedef struct brki_out {
    void *file; /* FILE* */
    char *tmp_path;
    const char *path;
    const brk_allocator *alloc;
} brki_out;
brk_status brki_out_open(brk_ctx *ctx, brki_out *o, const char *path);
brk_status brki_out_commit(brk_ctx *ctx, brki_out *o);
void brki_out_abort(brki_out *o);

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
