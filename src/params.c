/* params.c - the parameter table (names, bounds, defaults, help), made
 * from the list in params.h, and the brk_param_* functions on it. */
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

/* Indexed by BRKI_P_*: a row for each entry of BRKI_PARAMS (params.h). */
#define PARAM_ROW(id, name, lower, upper, def, integer, help)               \
    [BRKI_P_##id] = {BRK_PARAM_##id, name, lower, upper, def, integer, help},
static const param_def table[] = {BRKI_PARAMS(PARAM_ROW)};
#undef PARAM_ROW

/* Compile-time check: the table has exactly BRKI_P_COUNT rows (a row
 * indexed past the list would lengthen it). */
typedef char table_has_a_row_for_each_parameter
    [sizeof table / sizeof table[0] == BRKI_P_COUNT ? 1 : -1];

void brki_params_init(double *params)
{
    int i;
    for (i = 0; i < BRKI_P_COUNT; i++)
        params[i] = table[i].def;
}

/* The dense index of a public id, -1 for none. A switch, so that the
 * compiler checks the mapping: two entries of one id are duplicate case
 * labels (an error), and a brk_param of brk.h missing from the list is an
 * unhandled enumerator (-Wswitch, in -Wall; -Werror in both builds). */
static int find_id(brk_param id)
{
    switch (id) {
#define PARAM_CASE(id, name, lower, upper, def, integer, help)              \
    case BRK_PARAM_##id:                                                    \
        return BRKI_P_##id;
        BRKI_PARAMS(PARAM_CASE)
#undef PARAM_CASE
    }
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
