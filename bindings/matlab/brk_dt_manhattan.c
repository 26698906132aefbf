/*
 * brk_dt_manhattan.c - MEX gateway: D = brk_dt_manhattan(M, 'name', value)
 * Help text: brk_dt_manhattan.m.
 */
#include "brk_mexutils.h"

#define FN "brk_dt_manhattan"

enum { IN_MAP = 0, IN_END };
enum { OUT_DIST = 0, OUT_END };

/* The double output is filled in place through uint32 slots (see below). */
typedef char brk_mx_double_is_two_uint32[sizeof(double) == 8 ? 1 : -1];

enum { OPT_CLASS = 1, OPT_MAX_DIST };
static const brk_mx_option options[] = {
    {"class", OPT_CLASS}, {"max_dist", OPT_MAX_DIST}, {NULL, 0}};

void mexFunction(int nout, mxArray *out[], int nin, const mxArray *in[])
{
    brk_ctx *ctx;
    brk_mx_log log;
    brk_grid *g;
    brk_status st;
    const mxArray *value = NULL;
    int next = IN_END, opt, as_double = 1;
    uint32_t max_dist = BRK_DT_INFINITY;
    size_t w, h, n, i;

    if (nin < 1)
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, FN,
                    "usage: D = brk_dt_manhattan(M, 'name', value, ...)");
    if (nout > OUT_END)
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, FN, "at most one output");
    ctx = brk_mx_context(FN, &log);
    while ((opt = brk_mx_next_option(ctx, FN, options, nin, in, &next,
                                     &value)) != 0) {
        switch (opt) {
        case OPT_CLASS: {
            char *cls = brk_mx_string(value, FN, "option 'class'");
            if (strcmp(cls, "double") == 0)
                as_double = 1;
            else if (strcmp(cls, "uint32") == 0)
                as_double = 0;
            else
                brk_mx_fail(BRK_E_INVALID_ARGUMENT, FN,
                            "option 'class' must be 'double' or 'uint32', "
                            "not '%s'",
                            cls);
            mxFree(cls);
            break;
        }
        case OPT_MAX_DIST: {
            double d = brk_mx_scalar(value, FN, "option 'max_dist'");
            if (isinf(d) && d > 0)
                max_dist = BRK_DT_INFINITY;
            else if (isnan(d) || d < 0 || d != floor(d) ||
                     d >= (double)BRK_DT_INFINITY)
                brk_mx_fail(BRK_E_OUT_OF_RANGE, FN,
                            "option 'max_dist' must be Inf or an integer in "
                            "[0, 2^32-1), not %g",
                            d);
            else
                max_dist = (uint32_t)d;
            break;
        }
        default:
            break;
        }
    }
    g = brk_mx_grid(ctx, &log, IN(MAP), FN, "M");
    w = brk_grid_width(g);
    h = brk_grid_height(g);
    n = w * h;

    if (!as_double) {
        /* uint32 H x W, filled in place: cell (x, y) at element y + x H. */
        OUT(DIST) = mxCreateNumericMatrix((mwSize)h, (mwSize)w,
                                          mxUINT32_CLASS, mxREAL);
        st = brk_dt_manhattan(ctx, g, max_dist,
                              (uint32_t *)mxGetData(OUT(DIST)), n, 1,
                              (ptrdiff_t)h);
        if (st != BRK_OK)
            brk_mx_error(ctx, st, FN);
    } else {
        /* double H x W, also filled in place: the library writes its
         * uint32 for element i into the first four bytes of the double
         * slot i (strides doubled), then each slot is converted where it
         * lies. Slot i only ever touches its own eight bytes. */
        unsigned char *b;
        OUT(DIST) = mxCreateDoubleMatrix((mwSize)h, (mwSize)w, mxREAL);
        b = (unsigned char *)mxGetData(OUT(DIST));
        st = brk_dt_manhattan(ctx, g, max_dist, (uint32_t *)(void *)b, 2 * n,
                              2, 2 * (ptrdiff_t)h);
        if (st != BRK_OK)
            brk_mx_error(ctx, st, FN);
        for (i = 0; i < n; i++) {
            uint32_t u;
            double d;
            memcpy(&u, b + 8 * i, sizeof u);
            d = u == BRK_DT_INFINITY ? mxGetInf() : (double)u;
            memcpy(b + 8 * i, &d, sizeof d);
        }
    }
    brk_grid_free(g);
    brk_ctx_free(ctx);
}
