/*
 * strided.h - the one rule for the caller's output buffers (brk.h,
 * "Output buffers"): brk_grid_export, brk_dt_manhattan, brk_report_labels
 * and brk_scenario_labels check their strides with it. Not installed.
 */
#ifndef BRK_STRIDED_H
#define BRK_STRIDED_H

#include "brk_internal.h"

/* Checks an output of w x h cells into a buffer of `count` elements, cell
 * (x, y) at element y * *row_stride + x * *col_stride. Strides (0, 0)
 * become row-major (w, 1), written back. Then every offset must lie in
 * [0, count) and fit in ptrdiff_t: a stride may be negative only along a
 * dimension of one cell. An output of no cells fits any buffer. BRK_OK,
 * or BRK_E_SIZE_MISMATCH with a message that starts with fn (none when
 * ctx is NULL). All of it is computed without overflow, and after BRK_OK
 * neither y * row_stride + x * col_stride nor its size_t counterpart can
 * overflow for x < w, y < h. */
brk_status brki_strided_out(brk_ctx *ctx, const char *fn, size_t w,
                            size_t h, size_t count, ptrdiff_t *row_stride,
                            ptrdiff_t *col_stride);

#endif
