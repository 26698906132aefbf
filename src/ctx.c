/* ctx.c - the context (allocator, seed, log callback, last error),
 * allocation through its allocator, errors and logging, the size check
 * against max_cells, and the clock for reports. */
#if defined(__linux__)
#define _DEFAULT_SOURCE /* madvise, MADV_HUGEPAGE */
#endif
#define _POSIX_C_SOURCE 200809L
#include "brk_internal.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

/* The default allocator is malloc, but on Linux a block of 4 MiB or more
 * (the images of a large map) is offered to transparent huge pages where
 * the system leaves them to madvise(2): such a block is written all over
 * soon after, and 2 MiB pages fault it in with 1/512 of the page faults.
 * A hint only; where the kernel or the system says no, nothing changes. */
#if defined(__linux__) && defined(MADV_HUGEPAGE)
#define HUGE_PAGE ((uintptr_t)2 << 20)
#define HUGE_BLOCK ((size_t)4 << 20) /* holds a whole 2 MiB page */
static void *huge_hint(void *p, size_t n)
{
    if (p && n >= HUGE_BLOCK) {
        uintptr_t b = ((uintptr_t)p + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1);
        uintptr_t e = ((uintptr_t)p + n) & ~(HUGE_PAGE - 1);
        if (e > b)
            (void)madvise((void *)b, (size_t)(e - b), MADV_HUGEPAGE);
    }
    return p;
}
#else
static void *huge_hint(void *p, size_t n) { (void)n; return p; }
#endif

static void *std_malloc(void *ud, size_t n)
{
    (void)ud;
    return huge_hint(malloc(n), n);
}
static void *std_realloc(void *ud, void *p, size_t n)
{
    (void)ud;
    return huge_hint(realloc(p, n), n);
}
static void std_free(void *ud, void *p) { (void)ud; free(p); }

static const brk_allocator std_alloc = {std_malloc, std_realloc, std_free,
                                        NULL};

void *brki_malloc(const brk_allocator *a, size_t size)
{
    return a->malloc_fn(a->userdata, size ? size : 1);
}

void *brki_alloc_n(const brk_allocator *a, size_t n, size_t size)
{
    if (size && n > (size_t)-1 / size)
        return NULL;
    return brki_malloc(a, n * size);
}

void *brki_calloc(const brk_allocator *a, size_t n, size_t size)
{
    void *p = brki_alloc_n(a, n, size);
    if (p)
        memset(p, 0, n * size);
    return p;
}

void *brki_realloc(const brk_allocator *a, void *p, size_t size)
{
    return a->realloc_fn(a->userdata, p, size ? size : 1);
}

void brki_free(const brk_allocator *a, void *p)
{
    if (p)
        a->free_fn(a->userdata, p);
}

brk_status brk_ctx_new_with_allocator(brk_ctx **out, uint64_t seed,
                                      const brk_allocator *allocator)
{
    brk_ctx *ctx;
    if (!out)
        return BRK_E_INVALID_ARGUMENT;
    *out = NULL;
    if (!allocator)
        allocator = &std_alloc;
    if (!allocator->malloc_fn || !allocator->realloc_fn || !allocator->free_fn)
        return BRK_E_INVALID_ARGUMENT;
    ctx = allocator->malloc_fn(allocator->userdata, sizeof *ctx);
    if (!ctx)
        return BRK_E_NO_MEMORY;
    memset(ctx, 0, sizeof *ctx);
    ctx->alloc = *allocator;
    ctx->seed = seed;
    brki_params_init(ctx->params);
    brki_tuning_default(&ctx->tuning);
    *out = ctx;
    return BRK_OK;
}

brk_status brk_ctx_new(brk_ctx **out, uint64_t seed)
{
    return brk_ctx_new_with_allocator(out, seed, NULL);
}

void brk_ctx_free(brk_ctx *ctx)
{
    if (ctx) {
        brk_allocator a = ctx->alloc;
        a.free_fn(a.userdata, ctx);
    }
}

void brk_ctx_seed(brk_ctx *ctx, uint64_t seed)
{
    if (ctx)
        ctx->seed = seed;
}

uint64_t brk_ctx_get_seed(const brk_ctx *ctx) { return ctx ? ctx->seed : 0; }

const char *brk_ctx_last_error(const brk_ctx *ctx)
{
    return ctx ? ctx->err : "";
}

void brk_ctx_set_log(brk_ctx *ctx, brk_log_fn fn, void *userdata)
{
    if (ctx) {
        ctx->log_fn = fn;
        ctx->log_ud = userdata;
    }
}

brk_status brki_error(brk_ctx *ctx, brk_status status, const char *fmt, ...)
{
    va_list ap;
    if (!ctx)
        return status;
    va_start(ap, fmt);
    vsnprintf(ctx->err, sizeof ctx->err, fmt, ap);
    va_end(ap);
    return status;
}

void brki_clear_error(brk_ctx *ctx)
{
    if (ctx)
        ctx->err[0] = '\0';
}

void brki_log(brk_ctx *ctx, brk_log_level level, const char *fmt, ...)
{
    char msg[BRKI_ERR_LEN];
    va_list ap;
    if (!ctx || !ctx->log_fn)
        return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    ctx->log_fn(ctx->log_ud, level, msg);
}

brk_status brki_check_size(brk_ctx *ctx, size_t width, size_t height,
                           const char *what)
{
    double limit = ctx ? brki_param(ctx, BRKI_P_MAX_CELLS) : 268435456.0;
    if (width == 0 || height == 0)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "%s: empty grid (%zu x %zu)", what, width, height);
    if (width > (size_t)-1 / height ||
        (double)width * (double)height > limit)
        return brki_error(ctx, BRK_E_TOO_LARGE,
                          "%s: %zu x %zu cells is over the limit of %.0f "
                          "cells (parameter max_cells)",
                          what, width, height, limit);
    return BRK_OK;
}

double brki_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

brk_status brki_check_args(brk_ctx *ctx, const char *api, int have_out,
                           const void *source, const char *what)
{
    if (!have_out) /* brki_error leaves a NULL ctx alone */
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT, "%s: out is NULL",
                          api);
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    if (!source)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT, "%s: %s is NULL", api,
                          what);
    return BRK_OK;
}
