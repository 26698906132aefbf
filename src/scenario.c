/*
 * scenario.c - the brk_scenario object made by brk_perturb() and
 * brk_perturb_carmen(): the reference, the broken map, the label of every
 * occupied map cell and the true partitions, and truth.json.
 */
#include "perturb.h"
#include "strided.h"

#include <inttypes.h>
#include <math.h>
#include <string.h>

void brk_scenario_free(brk_scenario *sc)
{
    brk_allocator a;
    if (!sc)
        return;
    a = sc->alloc;
    brk_grid_free(sc->reference);
    brk_grid_free(sc->map);
    brki_free(&a, sc->labels);
    brki_free(&a, sc->parts);
    brki_free(&a, sc->bumps);
    brki_free(&a, sc);
}

const brk_grid *brk_scenario_reference(const brk_scenario *sc)
{
    return sc ? sc->reference : NULL;
}

const brk_grid *brk_scenario_map(const brk_scenario *sc)
{
    return sc ? sc->map : NULL;
}

brk_status brk_scenario_labels(const brk_scenario *sc, uint16_t *out,
                               size_t out_count, ptrdiff_t row_stride,
                               ptrdiff_t col_stride)
{
    size_t x, y;
    brk_status st;
    if (!sc || !out)
        return BRK_E_INVALID_ARGUMENT;
    st = brki_strided_out(NULL, "brk_scenario_labels", sc->width,
                          sc->height, out_count, &row_stride, &col_stride);
    if (st != BRK_OK)
        return st;
    for (y = 0; y < sc->height; y++)
        for (x = 0; x < sc->width; x++)
            out[(ptrdiff_t)y * row_stride + (ptrdiff_t)x * col_stride] =
                sc->labels[y * sc->width + x];
    return BRK_OK;
}

unsigned brk_scenario_n_bn(const brk_scenario *sc)
{
    return (sc && sc->n_parts > 0) ? (unsigned)(sc->n_parts - 1) : 0;
}

size_t brk_scenario_partition_count(const brk_scenario *sc)
{
    return sc ? sc->n_parts : 0;
}

double brk_scenario_partition(const brk_scenario *sc, size_t index,
                              brk_part_value what)
{
    const brki_part *p;
    if (!sc || index >= sc->n_parts)
        return NAN;
    p = &sc->parts[index];
    switch (what) {
    case BRK_PART_CELLS: return (double)p->cells;
    case BRK_PART_FRACTION: return p->fraction;
    case BRK_PART_THETA: return p->theta;
    case BRK_PART_TX: return p->tx;
    case BRK_PART_TY: return p->ty;
    case BRK_PART_REL_THETA: return p->rel_theta;
    case BRK_PART_REL_TX: return p->rel_tx;
    case BRK_PART_REL_TY: return p->rel_ty;
    case BRK_PART_NORM: return p->norm;
    default: return NAN;
    }
}

static void key_num(brki_buf *b, const char *key, double v, int comma)
{
    brki_buf_printf(b, "\"%s\": ", key);
    if (v == floor(v) && fabs(v) < 1e15)
        brki_buf_printf(b, "%.0f", v == 0 ? 0.0 : v); /* integers as such */
    else
        brki_buf_number(b, v);
    if (comma)
        brki_buf_printf(b, ", ");
}

size_t brk_scenario_json(const brk_scenario *sc, char *buffer,
                         size_t capacity)
{
    brki_buf b;
    size_t i;
    b.out = buffer;
    b.cap = capacity;
    b.len = 0;
    if (!sc) {
        brki_buf_printf(&b, "null");
        return brki_buf_finish(&b);
    }
    brki_buf_printf(&b, "{\n  \"generator\": \"%s\",\n",
                    sc->from_carmen ? "brk_perturb_carmen" : "brk_perturb");
    brki_buf_printf(&b, "  \"seed\": %" PRIu64 ",\n", sc->seed);
    brki_buf_printf(&b, "  \"n_bn\": %u,\n  ", brk_scenario_n_bn(sc));
    {
        double tg = 0;
        for (i = 1; i < sc->n_parts; i++)
            tg += sc->parts[i].norm;
        key_num(&b, "t_global", tg, 0);
        brki_buf_printf(&b, ",\n");
    }
    brki_buf_printf(&b, "  ");
    key_num(&b, "occupied_cells", (double)sc->occupied, 1);
    key_num(&b, "unassigned_cells", (double)sc->unassigned, 1);
    key_num(&b, "unassigned_fraction",
            sc->occupied ? (double)sc->unassigned / (double)sc->occupied : 0,
            1);
    key_num(&b, "salt_cells", (double)sc->salt_cells, 0);
    brki_buf_printf(&b, ",\n  ");
    key_num(&b, "poses", (double)sc->n_poses, 1);
    key_num(&b, "segments", (double)sc->segments, 1);
    key_num(&b, "small_segments", (double)sc->small_segments, 0);
    brki_buf_printf(&b, ",\n  \"map\": {");
    key_num(&b, "width", (double)sc->width, 1);
    key_num(&b, "height", (double)sc->height, 1);
    key_num(&b, "offset_x", (double)sc->offset_x, 1);
    key_num(&b, "offset_y", (double)sc->offset_y, 1);
    key_num(&b, "resolution", sc->resolution, 0);
    brki_buf_printf(&b, "},\n  \"reference\": {");
    key_num(&b, "width", (double)brk_grid_width(sc->reference), 1);
    key_num(&b, "height", (double)brk_grid_height(sc->reference), 0);
    brki_buf_printf(&b, "},\n  \"partitions\": [");
    for (i = 0; i < sc->n_parts; i++) {
        const brki_part *p = &sc->parts[i];
        brki_buf_printf(&b, "%s\n    {\"index\": %zu, \"label\": %zu, ",
                        i ? "," : "", i, i + 1);
        key_num(&b, "cells", (double)p->cells, 1);
        key_num(&b, "fraction", p->fraction, 1);
        key_num(&b, "theta_deg", brki_degrees(p->rel_theta), 1);
        key_num(&b, "tx", p->rel_tx, 1);
        key_num(&b, "ty", p->rel_ty, 1);
        key_num(&b, "norm", p->norm, 1);
        brki_buf_printf(&b, "\"absolute\": {");
        key_num(&b, "theta_deg", brki_degrees(p->theta), 1);
        key_num(&b, "tx", p->tx, 1);
        key_num(&b, "ty", p->ty, 0);
        brki_buf_printf(&b, "}, ");
        key_num(&b, "first_segment", (double)p->first_segment, 1);
        key_num(&b, "segments", (double)p->segments, 0);
        brki_buf_printf(&b, "}");
    }
    brki_buf_printf(&b, "%s],\n  \"bumps\": [", sc->n_parts ? "\n  " : "");
    for (i = 0; i < sc->n_bumps; i++) {
        const brki_bump *u = &sc->bumps[i];
        brki_buf_printf(&b, "%s\n    {", i ? "," : "");
        key_num(&b, "pose", (double)u->pose, 1);
        key_num(&b, "theta_deg", brki_degrees(u->theta), 1);
        key_num(&b, "shift", u->shift, 1);
        key_num(&b, "direction_deg", brki_degrees(u->direction),
                0);
        brki_buf_printf(&b, "}");
    }
    brki_buf_printf(&b, "%s],\n  \"parameters\": {", sc->n_bumps ? "\n  " : "");
    {
        static const int which[] = {
            BRKI_P_PERTURB_BUMPS,       BRKI_P_PERTURB_PB,
            BRKI_P_PERTURB_THETA_MAX,   BRKI_P_PERTURB_SHIFT_MAX,
            BRKI_P_PERTURB_RANGE,       BRKI_P_PERTURB_BEAMS,
            BRKI_P_PERTURB_STEP,        BRKI_P_PERTURB_FRAME_THETA,
            BRKI_P_PERTURB_FRAME_TX,    BRKI_P_PERTURB_FRAME_TY,
            BRKI_P_PERTURB_SALT,        BRKI_P_MIN_PARTITION,
            BRKI_P_MIN_PARTITION_CELLS};
        static const brk_param ids[] = {
            BRK_PARAM_PERTURB_BUMPS,       BRK_PARAM_PERTURB_PB,
            BRK_PARAM_PERTURB_THETA_MAX,   BRK_PARAM_PERTURB_SHIFT_MAX,
            BRK_PARAM_PERTURB_RANGE,       BRK_PARAM_PERTURB_BEAMS,
            BRK_PARAM_PERTURB_STEP,        BRK_PARAM_PERTURB_FRAME_THETA,
            BRK_PARAM_PERTURB_FRAME_TX,    BRK_PARAM_PERTURB_FRAME_TY,
            BRK_PARAM_PERTURB_SALT,        BRK_PARAM_MIN_PARTITION,
            BRK_PARAM_MIN_PARTITION_CELLS};
        size_t n = sizeof which / sizeof which[0];
        for (i = 0; i < n; i++)
            key_num(&b, brk_param_name(ids[i]), sc->params[which[i]],
                    i + 1 < n);
    }
    brki_buf_printf(&b, "}\n}\n");
    return brki_buf_finish(&b);
}
