/*
 * brk_read_map.c - MEX gateway: MAP = brk_read_map(FILE, 'name', value, ...)
 * Help text: brk_read_map.m.
 */
#include "brk_mexutils.h"

#define FN "brk_read_map"

enum { IN_FILE = 0, IN_END };
enum { OUT_MAP = 0, OUT_END };

static const char *const fields[] = {"occupancy", "occupied", "free",
                                     "unknown",   "resolution", "origin",
                                     "width",     "height",   "file"};

void mexFunction(int nout, mxArray *out[], int nin, const mxArray *in[])
{
    brk_ctx *ctx;
    brk_mx_log log;
    brk_grid *g;
    brk_status st;
    char *path;
    const mxArray *value = NULL;
    int next = IN_END;
    size_t w, h, n, i;
    mxArray *codes, *occ, *fre, *unk, *res, *org;
    uint8_t *c;
    mxLogical *po, *pf, *pu;
    double ox = 0, oy = 0, oyaw = 0;

    if (nin < 1)
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, FN,
                    "usage: MAP = brk_read_map(FILE, 'name', value, ...)");
    if (nout > OUT_END)
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, FN, "at most one output");
    ctx = brk_mx_context(FN, &log);
    /* Only library parameters (occupied_thresh, free_thresh, max_cells). */
    (void)brk_mx_next_option(ctx, FN, NULL, nin, in, &next, &value);

    path = brk_mx_string(IN(FILE), FN, "FILE");
    g = NULL;
    st = brk_grid_read(ctx, path, &g);
    brk_mx_flush(&log, FN);
    if (st != BRK_OK)
        brk_mx_error(ctx, st, FN);

    w = brk_grid_width(g);
    h = brk_grid_height(g);
    n = w * h;
    /* H x W, column-major: cell (x, y) at byte y + x * H. */
    codes = mxCreateNumericMatrix((mwSize)h, (mwSize)w, mxUINT8_CLASS, mxREAL);
    c = (uint8_t *)mxGetData(codes);
    st = brk_grid_export(g, c, n, 1, (ptrdiff_t)h);
    if (st != BRK_OK)
        brk_mx_error(ctx, st, FN);
    occ = mxCreateLogicalMatrix((mwSize)h, (mwSize)w);
    fre = mxCreateLogicalMatrix((mwSize)h, (mwSize)w);
    unk = mxCreateLogicalMatrix((mwSize)h, (mwSize)w);
    po = mxGetLogicals(occ);
    pf = mxGetLogicals(fre);
    pu = mxGetLogicals(unk);
    for (i = 0; i < n; i++) {
        po[i] = c[i] == BRK_CELL_OCCUPIED;
        pf[i] = c[i] == BRK_CELL_FREE;
        pu[i] = c[i] == BRK_CELL_UNKNOWN;
    }
    res = brk_mx_double(brk_grid_resolution(g));
    brk_grid_origin(g, &ox, &oy, &oyaw);
    org = mxCreateDoubleMatrix(1, 3, mxREAL);
    mxGetPr(org)[0] = ox;
    mxGetPr(org)[1] = oy;
    mxGetPr(org)[2] = oyaw;

    OUT(MAP) = mxCreateStructMatrix(1, 1, BRK_MX_NFIELDS(fields),
                                    (const char **)fields);
    mxSetField(OUT(MAP), 0, "occupancy", codes);
    mxSetField(OUT(MAP), 0, "occupied", occ);
    mxSetField(OUT(MAP), 0, "free", fre);
    mxSetField(OUT(MAP), 0, "unknown", unk);
    mxSetField(OUT(MAP), 0, "resolution", res);
    mxSetField(OUT(MAP), 0, "origin", org);
    mxSetField(OUT(MAP), 0, "width", brk_mx_double((double)w));
    mxSetField(OUT(MAP), 0, "height", brk_mx_double((double)h));
    mxSetField(OUT(MAP), 0, "file", mxCreateString(path));

    mxFree(path);
    brk_grid_free(g);
    brk_ctx_free(ctx);
}
