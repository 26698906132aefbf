/* params.c - the parameter table: names, bounds, defaults, help. */
#include "brk_internal.h"

#include <math.h>
#include <string.h>

typedef struct param_def {
    brk_param id;
    const char *name;
    double lower, upper, def;
    int integer;
    const char *help;
} param_def;

/* Indexed by BRKI_P_*; must stay in the order of that enum. */
static const param_def table[BRKI_P_COUNT] = {
    {BRK_PARAM_MAX_CELLS, "max_cells", 1, 1099511627776.0, 268435456.0, 1,
     "refuse grids of more cells than this, before allocating"},
    {BRK_PARAM_OCCUPIED_THRESH, "occupied_thresh", 0, 1, 0.65, 0,
     "images without YAML: occupied if (255 - v) / 255 > this"},
    {BRK_PARAM_FREE_THRESH, "free_thresh", 0, 1, 0.196, 0,
     "images without YAML: free if (255 - v) / 255 < this"},
    {BRK_PARAM_C_LOCK, "c_lock", 0, 1000, 1.0, 0,
     "weight of agr - dis against D_psi in Psi_1"},
    {BRK_PARAM_DIST_MAX, "dist_max", 1, 65535, 10, 1,
     "Manhattan distances are truncated at this many cells in D_psi"},
    {BRK_PARAM_ARW_ITERATIONS, "arw_iterations", 1, 1e7, 300, 1,
     "steps of each adaptive random walk on its first level"},
    {BRK_PARAM_ARW_RESTARTS, "arw_restarts", 1, 1000, 8, 1,
     "random walks started from the best coarse hypotheses"},
    {BRK_PARAM_ARW_HISTORY, "arw_history", 2, 1000, 20, 1,
     "accepted steps the proposal distribution adapts to"},
    {BRK_PARAM_ANGLE_STEP, "angle_step", 0, 45, 0, 0,
     "rotation step of the coarse global stage, degrees (0 = automatic)"},
    {BRK_PARAM_LEVELS, "levels", 0, 8, 0, 1,
     "coarse-to-fine levels (0 = automatic)"},
    {BRK_PARAM_HYPOTHESES, "hypotheses", 1, 64, 5, 1,
     "distinct hypotheses kept and reported"},
    {BRK_PARAM_MIN_CONFIDENCE, "min_confidence", 0, 1, 0.3, 0,
     "registrations of lower confidence are rejected"},
    {BRK_PARAM_MIN_OVERLAP, "min_overlap", 0, 1, 0.1, 0,
     "registrations where fewer map cells overlap R are rejected"},
    {BRK_PARAM_MAX_EVALUATIONS, "max_evaluations", 1, 1e9, 1e6, 1,
     "upper bound on objective evaluations of one registration"},
    {BRK_PARAM_ANGLE_RANGE, "angle_range", 0, 180, 180, 0,
     "search rotations within this many degrees of the initial guess"},
    {BRK_PARAM_SHIFT_RANGE, "shift_range", 0, 1e6, 0, 0,
     "search shifts within this many cells of the guess (0 = all)"},
    {BRK_PARAM_MIN_PARTITION, "min_partition", 0, 1, 0.02, 0,
     "smallest partition, as a share of the map's occupied cells"},
    {BRK_PARAM_MIN_PARTITION_CELLS, "min_partition_cells", 1, 1e9, 30, 1,
     "smallest partition, in cells"},
    {BRK_PARAM_MAX_PARTITIONS, "max_partitions", 1, 1000, 16, 1,
     "stop after this many partitions"},
    {BRK_PARAM_EXPLAINED_WEIGHT, "explained_weight", 0, 1, 1.0, 0,
     "weight of already explained reference cells in later searches "
     "(1 = kept whole: later partitions often see the same walls)"},
    {BRK_PARAM_MASK_DIST, "mask_dist", 0, 1000, 0, 0,
     "cells within this distance of R agree (0 = from the map's spacing)"},
    {BRK_PARAM_DIRECTION_TOL, "direction_tol", 0, 90, 12, 0,
     "local wall directions must agree within this many degrees"},
    {BRK_PARAM_PERTURB_BUMPS, "bumps", 0, 1000, 2, 1,
     "bumps at random poses of the path (used when pb is 0)"},
    {BRK_PARAM_PERTURB_PB, "pb", 0, 1, 0, 0,
     "probability of a bump at each pose (0 = use bumps)"},
    {BRK_PARAM_PERTURB_THETA_MAX, "theta_max", 0, 360, 360, 0,
     "bump rotations are drawn from U[-theta_max/2, theta_max/2], degrees"},
    {BRK_PARAM_PERTURB_SHIFT_MAX, "shift_max", 0, 1e6, 2, 0,
     "bump shifts are drawn from U[0, shift_max], cells"},
    {BRK_PARAM_PERTURB_RANGE, "range", 1, 1e6, 160, 0,
     "range of the (simulated or logged) sensor, cells"},
    {BRK_PARAM_PERTURB_BEAMS, "beams", 1, 100000, 181, 1,
     "beams of each simulated scan, -90 to +90 degrees inclusive"},
    {BRK_PARAM_PERTURB_STEP, "step", 0.1, 1e6, 4, 0,
     "distance between simulated poses, cells"},
    {BRK_PARAM_PERTURB_FRAME_THETA, "frame_theta", -360, 360, 0, 0,
     "turn the whole broken map by this many degrees"},
    {BRK_PARAM_PERTURB_FRAME_TX, "frame_tx", -1e6, 1e6, 0, 0,
     "shift the whole broken map by this many cells in x"},
    {BRK_PARAM_PERTURB_FRAME_TY, "frame_ty", -1e6, 1e6, 0, 0,
     "shift the whole broken map by this many cells in y"},
    {BRK_PARAM_PERTURB_SALT, "salt", 0, 1, 0, 0,
     "share of the map's free cells turned occupied (salt noise)"},
};

void brki_params_init(double *params)
{
    int i;
    for (i = 0; i < BRKI_P_COUNT; i++)
        params[i] = table[i].def;
}

static int find_id(brk_param id)
{
    int i;
    for (i = 0; i < BRKI_P_COUNT; i++)
        if (table[i].id == id)
            return i;
    return -1;
}

static int find_name(const char *name)
{
    int i;
    if (!name)
        return -1;
    for (i = 0; i < BRKI_P_COUNT; i++)
        if (strcmp(table[i].name, name) == 0)
            return i;
    return -1;
}

static brk_status set_index(brk_ctx *ctx, int i, double value)
{
    const param_def *d = &table[i];
    if (isnan(value) || value < d->lower || value > d->upper)
        return brki_error(ctx, BRK_E_OUT_OF_RANGE,
                          "parameter %s: %g is outside [%g, %g]", d->name,
                          value, d->lower, d->upper);
    if (d->integer && value != floor(value))
        return brki_error(ctx, BRK_E_OUT_OF_RANGE,
                          "parameter %s: %g is not an integer", d->name,
                          value);
    ctx->params[i] = value;
    return BRK_OK;
}

brk_status brk_param_set(brk_ctx *ctx, brk_param param, double value)
{
    int i;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    i = find_id(param);
    if (i < 0)
        return brki_error(ctx, BRK_E_UNKNOWN_PARAM, "unknown parameter %d",
                          (int)param);
    return set_index(ctx, i, value);
}

brk_status brk_param_get(const brk_ctx *ctx, brk_param param, double *value)
{
    int i;
    if (!ctx || !value)
        return BRK_E_INVALID_ARGUMENT;
    i = find_id(param);
    if (i < 0)
        return BRK_E_UNKNOWN_PARAM;
    *value = ctx->params[i];
    return BRK_OK;
}

brk_status brk_param_set_by_name(brk_ctx *ctx, const char *name, double value)
{
    int i;
    if (!ctx || !name)
        return BRK_E_INVALID_ARGUMENT;
    i = find_name(name);
    if (i < 0)
        return brki_error(ctx, BRK_E_UNKNOWN_PARAM,
                          "unknown parameter '%s' (see brk -P help)", name);
    return set_index(ctx, i, value);
}

brk_status brk_param_get_by_name(const brk_ctx *ctx, const char *name,
                                 double *value)
{
    int i;
    if (!ctx || !name || !value)
        return BRK_E_INVALID_ARGUMENT;
    i = find_name(name);
    if (i < 0)
        return BRK_E_UNKNOWN_PARAM;
    *value = ctx->params[i];
    return BRK_OK;
}

brk_status brk_param_bounds(brk_param param, brk_bounds *bounds,
                            double *default_value)
{
    int i = find_id(param);
    if (i < 0)
        return BRK_E_UNKNOWN_PARAM;
    if (bounds) {
        bounds->lower = table[i].lower;
        bounds->upper = table[i].upper;
    }
    if (default_value)
        *default_value = table[i].def;
    return BRK_OK;
}

const char *brk_param_name(brk_param param)
{
    int i = find_id(param);
    return i < 0 ? NULL : table[i].name;
}

const char *brk_param_description(brk_param param)
{
    int i = find_id(param);
    return i < 0 ? NULL : table[i].help;
}

int brk_param_is_integer(brk_param param)
{
    int i = find_id(param);
    return i < 0 ? 0 : table[i].integer;
}

brk_status brk_param_from_name(const char *name, brk_param *param)
{
    int i = find_name(name);
    if (i < 0 || !param)
        return i < 0 ? BRK_E_UNKNOWN_PARAM : BRK_E_INVALID_ARGUMENT;
    *param = table[i].id;
    return BRK_OK;
}

brk_status brk_param_at(size_t index, brk_param *param)
{
    if (!param)
        return BRK_E_INVALID_ARGUMENT;
    if (index >= BRKI_P_COUNT)
        return BRK_E_OUT_OF_RANGE;
    *param = table[index].id;
    return BRK_OK;
}

void brk_param_reset(brk_ctx *ctx)
{
    if (ctx)
        brki_params_init(ctx->params);
}
