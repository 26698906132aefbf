/*
 * brk_analyze.c - MEX gateway:
 *   A = brk_analyze(REFERENCE, MAP, 'name', value, ...)
 * Help text: brk_analyze.m.
 */
#include "brk_mexutils.h"

#define FN "brk_analyze"

enum { IN_REF = 0, IN_MAP, IN_END };
enum { OUT_RESULT = 0, OUT_END };

enum { OPT_SEED = 1 };
static const brk_mx_option options[] = {{"seed", OPT_SEED}, {NULL, 0}};

/* The order of the JSON's keys: the verdict first. */
static const char *const fields[] = {
    "verdict", "n_bn", "t_global", "unassigned_fraction", "occupied_cells",
    "unassigned_cells", "seed", "scale", "partitions", "labels", "rounds",
    "time", "json"};

/* As in the JSON: the top-level transform of a partition is relative to
 * partition 1 (the anchor), the absolute one (onto the reference) is in
 * .absolute. */
static const char *const part_fields[] = {
    "cells", "fraction", "theta", "theta_deg", "tx", "ty", "norm",
    "score", "confidence", "conflict", "chance", "absolute"};

static const char *const abs_fields[] = {"theta", "theta_deg", "tx", "ty",
                                         "matrix"};

static const char *const round_fields[] = {"score", "region_cells",
                                           "confidence", "accepted", "time"};

static const double rad2deg = 57.295779513082320876798154814105;

/* A per-partition value as a double scalar. */
static mxArray *part(const brk_report *rep, size_t k, brk_part_value what)
{
    return brk_mx_double(brk_report_partition(rep, k, what));
}

void mexFunction(int nout, mxArray *out[], int nin, const mxArray *in[])
{
    brk_ctx *ctx;
    brk_mx_log log;
    brk_grid *ref, *map;
    brk_report *rep = NULL;
    brk_status st;
    const mxArray *value = NULL;
    int next = IN_END, opt;
    size_t k, np, nr, w, h, len;
    mxArray *a, *parts, *rounds, *labels;
    char *json;
    double res;

    if (nin < 2)
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, FN,
                    "usage: A = brk_analyze(REFERENCE, MAP, 'name', value, "
                    "...)");
    if (nout > OUT_END)
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, FN, "at most one output");
    ctx = brk_mx_context(FN, &log);
    while ((opt = brk_mx_next_option(ctx, FN, options, nin, in, &next,
                                     &value)) != 0) {
        if (opt == OPT_SEED)
            brk_ctx_seed(ctx, brk_mx_seed(value, FN));
    }
    ref = brk_mx_grid(ctx, &log, IN(REF), FN, "REFERENCE");
    map = brk_mx_grid(ctx, &log, IN(MAP), FN, "MAP");

    st = brk_analyze(ctx, ref, map, &rep);
    brk_mx_flush(&log, FN);
    if (st != BRK_OK)
        brk_mx_error(ctx, st, FN);

    a = mxCreateStructMatrix(1, 1, BRK_MX_NFIELDS(fields),
                             (const char **)fields);
    mxSetField(a, 0, "verdict",
               mxCreateString(brk_verdict_name(brk_report_verdict(rep))));
    {
        /* n_BN undefined (verdict no_match): NaN, as T_G, where the JSON
         * has null. */
        unsigned n_bn = brk_report_n_bn(rep);
        mxSetField(a, 0, "n_bn",
                   brk_mx_double(n_bn == BRK_N_BN_UNDEFINED ? mxGetNaN()
                                                            : (double)n_bn));
    }
    mxSetField(a, 0, "t_global", brk_mx_double(brk_report_t_global(rep)));
    mxSetField(a, 0, "scale", brk_mx_double(brk_report_scale(rep)));
    mxSetField(a, 0, "unassigned_fraction",
               brk_mx_double(brk_report_unassigned_fraction(rep)));
    mxSetField(a, 0, "occupied_cells",
               brk_mx_double((double)brk_report_occupied_cells(rep)));
    mxSetField(a, 0, "time", brk_mx_double(brk_report_time(rep)));
    {
        /* Unassigned cells are the occupied cells labelled 65535; counted
         * from the labels below. The seed is uint64, exactly. */
        mxArray *sd = mxCreateNumericMatrix(1, 1, mxUINT64_CLASS, mxREAL);
        uint64_t seed = brk_ctx_get_seed(ctx);
        memcpy(mxGetData(sd), &seed, sizeof seed);
        mxSetField(a, 0, "seed", sd);
    }

    np = brk_report_partition_count(rep);
    parts = mxCreateStructMatrix(1, (mwSize)np,
                                 BRK_MX_NFIELDS(part_fields),
                                 (const char **)part_fields);
    for (k = 0; k < np; k++) {
        mwIndex i = (mwIndex)k;
        brk_pose2 p;
        mxArray *ab;
        double rel = brk_report_partition(rep, k, BRK_PART_REL_THETA);
        mxSetField(parts, i, "cells",
                   part(rep, k, BRK_PART_CELLS));
        mxSetField(parts, i, "fraction",
                   part(rep, k, BRK_PART_FRACTION));
        mxSetField(parts, i, "theta", brk_mx_double(rel));
        mxSetField(parts, i, "theta_deg", brk_mx_double(rel * rad2deg));
        mxSetField(parts, i, "tx",
                   part(rep, k, BRK_PART_REL_TX));
        mxSetField(parts, i, "ty",
                   part(rep, k, BRK_PART_REL_TY));
        mxSetField(parts, i, "norm",
                   part(rep, k, BRK_PART_NORM));
        mxSetField(parts, i, "score",
                   part(rep, k, BRK_PART_SCORE));
        mxSetField(parts, i, "confidence",
                   part(rep, k, BRK_PART_CONFIDENCE));
        mxSetField(parts, i, "conflict", part(rep, k, BRK_PART_CONFLICT));
        mxSetField(parts, i, "chance", part(rep, k, BRK_PART_CHANCE));
        p.theta = brk_report_partition(rep, k, BRK_PART_THETA);
        p.tx = brk_report_partition(rep, k, BRK_PART_TX);
        p.ty = brk_report_partition(rep, k, BRK_PART_TY);
        ab = mxCreateStructMatrix(1, 1,
                                  BRK_MX_NFIELDS(abs_fields),
                                  (const char **)abs_fields);
        mxSetField(ab, 0, "theta", brk_mx_double(p.theta));
        mxSetField(ab, 0, "theta_deg", brk_mx_double(p.theta * rad2deg));
        mxSetField(ab, 0, "tx", brk_mx_double(p.tx));
        mxSetField(ab, 0, "ty", brk_mx_double(p.ty));
        mxSetField(ab, 0, "matrix", brk_mx_matrix(&p));
        mxSetField(parts, i, "absolute", ab);
    }
    mxSetField(a, 0, "partitions", parts);

    nr = brk_report_round_count(rep);
    rounds = mxCreateStructMatrix(1, (mwSize)nr,
                                  BRK_MX_NFIELDS(round_fields),
                                  (const char **)round_fields);
    for (k = 0; k < nr; k++) {
        mwIndex i = (mwIndex)k;
        mxSetField(rounds, i, "score",
                   brk_mx_double(brk_report_round(rep, k, BRK_ROUND_SCORE)));
        mxSetField(rounds, i, "region_cells",
                   brk_mx_double(
                       brk_report_round(rep, k, BRK_ROUND_REGION_CELLS)));
        mxSetField(rounds, i, "confidence",
                   brk_mx_double(
                       brk_report_round(rep, k, BRK_ROUND_CONFIDENCE)));
        mxSetField(rounds, i, "accepted",
                   mxCreateLogicalScalar(
                       brk_report_round(rep, k, BRK_ROUND_ACCEPTED) != 0));
        mxSetField(rounds, i, "time",
                   brk_mx_double(brk_report_round(rep, k, BRK_ROUND_TIME)));
    }
    mxSetField(a, 0, "rounds", rounds);

    /* uint16 H x W, filled in place: 0 not occupied, k partition k (the
     * k-th element of .partitions), 65535 occupied but unassigned. */
    w = brk_report_width(rep);
    h = brk_report_height(rep);
    labels = mxCreateNumericMatrix((mwSize)h, (mwSize)w, mxUINT16_CLASS,
                                   mxREAL);
    st = brk_report_labels(rep, (uint16_t *)mxGetData(labels), w * h, 1,
                           (ptrdiff_t)h);
    if (st != BRK_OK)
        brk_mx_error(ctx, st, FN);
    mxSetField(a, 0, "labels", labels);
    {
        const uint16_t *l = (const uint16_t *)mxGetData(labels);
        size_t i, un = 0;
        for (i = 0; i < w * h; i++)
            un += l[i] == BRK_LABEL_UNASSIGNED;
        mxSetField(a, 0, "unassigned_cells", brk_mx_double((double)un));
    }

    /* The same bytes as `brk analyze --json`: no times, metres when the
     * pair has a resolution. */
    res = brk_grid_pair_resolution(ref, map);
    len = brk_report_json(rep, res, 0, NULL, 0);
    json = (char *)mxMalloc(len + 1);
    brk_report_json(rep, res, 0, json, len + 1);
    mxSetField(a, 0, "json", mxCreateString(json));
    mxFree(json);

    OUT(RESULT) = a;
    brk_report_free(rep);
    brk_grid_free(map);
    brk_grid_free(ref);
    brk_ctx_free(ctx);
}
