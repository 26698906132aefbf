/*
 * brk_register_arw.c - MEX gateway:
 *   R = brk_register_arw(REFERENCE, MAP, 'name', value, ...)
 * Help text: brk_register_arw.m.
 */
#include "brk_mexutils.h"

#define FN "brk_register_arw"

enum { IN_REF = 0, IN_MAP, IN_END };
enum { OUT_RESULT = 0, OUT_END };

enum { OPT_SEED = 1, OPT_INITIAL, OPT_ACCEPT_REJECTED };
static const brk_mx_option options[] = {{"seed", OPT_SEED},
                                        {"initial", OPT_INITIAL},
                                        {"accept_rejected",
                                         OPT_ACCEPT_REJECTED},
                                        {NULL, 0}};

static const char *const fields[] = {
    "theta",      "theta_deg",  "tx",        "ty",
    "score",      "confidence", "accepted",  "reason",
    "d_psi",      "agree",      "disagree",  "overlap",
    "inlier_fraction", "map_cells", "evaluations", "matrix",
    "hypotheses", "json"};

static const char *const hyp_fields[] = {"theta", "theta_deg", "tx", "ty",
                                         "score", "matrix"};

static const double rad2deg = 57.295779513082320876798154814105;

void mexFunction(int nout, mxArray *out[], int nin, const mxArray *in[])
{
    brk_ctx *ctx;
    brk_mx_log log;
    brk_grid *ref, *map;
    brk_registration *reg = NULL;
    brk_status st;
    const mxArray *value = NULL;
    int next = IN_END, opt, accept_rejected = 0, have_initial = 0;
    brk_pose2 initial = {0, 0, 0}, pose = {0, 0, 0};
    size_t k, nh, len;
    mxArray *r, *hyp;
    char *json;
    double res;

    if (nin < 2)
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, FN,
                    "usage: R = brk_register_arw(REFERENCE, MAP, 'name', "
                    "value, ...)");
    if (nout > OUT_END)
        brk_mx_fail(BRK_E_INVALID_ARGUMENT, FN, "at most one output");
    ctx = brk_mx_context(FN, &log);
    while ((opt = brk_mx_next_option(ctx, FN, options, nin, in, &next,
                                     &value)) != 0) {
        switch (opt) {
        case OPT_SEED:
            brk_ctx_seed(ctx, brk_mx_seed(value, FN));
            break;
        case OPT_INITIAL: {
            const double *p;
            if (mxGetClassID(value) != mxDOUBLE_CLASS || mxIsComplex(value) ||
                mxIsSparse(value) || mxGetNumberOfElements(value) != 3)
                brk_mx_fail(BRK_E_INVALID_ARGUMENT, FN,
                            "option 'initial' must be a real double vector "
                            "[theta tx ty] (radians, cells)");
            p = mxGetPr(value);
            if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]))
                brk_mx_fail(BRK_E_OUT_OF_RANGE, FN,
                            "option 'initial' must be finite");
            initial.theta = p[0];
            initial.tx = p[1];
            initial.ty = p[2];
            have_initial = 1;
            break;
        }
        case OPT_ACCEPT_REJECTED:
            accept_rejected =
                brk_mx_flag(value, FN, "option 'accept_rejected'");
            break;
        default:
            break;
        }
    }
    ref = brk_mx_grid(ctx, &log, IN(REF), FN, "REFERENCE");
    map = brk_mx_grid(ctx, &log, IN(MAP), FN, "MAP");

    st = brk_register_arw(ctx, ref, map, have_initial ? &initial : NULL, &reg);
    brk_mx_flush(&log, FN);
    if (st == BRK_E_REJECTED && !accept_rejected) {
        char why[BRK_MX_MSG_LEN];
        snprintf(why, sizeof why, "%s", brk_registration_reason(reg));
        brk_mx_fail(BRK_E_REJECTED, FN,
                    "registration rejected as unreliable: %s (pass "
                    "'accept_rejected', true to get the result anyway)",
                    why[0] ? why : brk_ctx_last_error(ctx));
    }
    if (st != BRK_OK && st != BRK_E_REJECTED)
        brk_mx_error(ctx, st, FN);

    brk_registration_pose(reg, &pose);
    r = mxCreateStructMatrix(1, 1, BRK_MX_NFIELDS(fields),
                             (const char **)fields);
    mxSetField(r, 0, "theta", brk_mx_double(pose.theta));
    mxSetField(r, 0, "theta_deg", brk_mx_double(pose.theta * rad2deg));
    mxSetField(r, 0, "tx", brk_mx_double(pose.tx));
    mxSetField(r, 0, "ty", brk_mx_double(pose.ty));
    mxSetField(r, 0, "score",
               brk_mx_double(brk_registration_get(reg, BRK_REG_SCORE)));
    mxSetField(r, 0, "confidence",
               brk_mx_double(brk_registration_get(reg, BRK_REG_CONFIDENCE)));
    mxSetField(r, 0, "accepted",
               mxCreateLogicalScalar(brk_registration_accepted(reg) != 0));
    mxSetField(r, 0, "reason", mxCreateString(brk_registration_reason(reg)));
    mxSetField(r, 0, "d_psi",
               brk_mx_double(brk_registration_get(reg, BRK_REG_D_PSI)));
    mxSetField(r, 0, "agree",
               brk_mx_double(brk_registration_get(reg, BRK_REG_AGREE)));
    mxSetField(r, 0, "disagree",
               brk_mx_double(brk_registration_get(reg, BRK_REG_DISAGREE)));
    mxSetField(r, 0, "overlap",
               brk_mx_double(brk_registration_get(reg, BRK_REG_OVERLAP)));
    mxSetField(r, 0, "inlier_fraction",
               brk_mx_double(
                   brk_registration_get(reg, BRK_REG_INLIER_FRACTION)));
    mxSetField(r, 0, "map_cells",
               brk_mx_double(brk_registration_get(reg, BRK_REG_MAP_CELLS)));
    mxSetField(r, 0, "evaluations",
               brk_mx_double(brk_registration_get(reg, BRK_REG_EVALUATIONS)));
    mxSetField(r, 0, "matrix", brk_mx_matrix(&pose));

    nh = brk_registration_hypothesis_count(reg);
    hyp = mxCreateStructMatrix(1, (mwSize)nh,
                               BRK_MX_NFIELDS(hyp_fields),
                               (const char **)hyp_fields);
    for (k = 0; k < nh; k++) {
        brk_pose2 hp = {0, 0, 0};
        double score = 0;
        st = brk_registration_hypothesis(reg, k, &hp, &score);
        if (st != BRK_OK)
            brk_mx_error(ctx, st, FN);
        mxSetField(hyp, (mwIndex)k, "theta", brk_mx_double(hp.theta));
        mxSetField(hyp, (mwIndex)k, "theta_deg",
                   brk_mx_double(hp.theta * rad2deg));
        mxSetField(hyp, (mwIndex)k, "tx", brk_mx_double(hp.tx));
        mxSetField(hyp, (mwIndex)k, "ty", brk_mx_double(hp.ty));
        mxSetField(hyp, (mwIndex)k, "score", brk_mx_double(score));
        mxSetField(hyp, (mwIndex)k, "matrix", brk_mx_matrix(&hp));
    }
    mxSetField(r, 0, "hypotheses", hyp);

    /* The same JSON as `brk register`: metres when the pair has a
     * resolution. */
    res = brk_grid_pair_resolution(ref, map);
    len = brk_registration_json(reg, res, NULL, 0);
    json = (char *)mxMalloc(len + 1);
    brk_registration_json(reg, res, json, len + 1);
    mxSetField(r, 0, "json", mxCreateString(json));
    mxFree(json);

    OUT(RESULT) = r;
    brk_registration_free(reg);
    brk_grid_free(map);
    brk_grid_free(ref);
    brk_ctx_free(ctx);
}
