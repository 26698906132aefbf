/*
 * report.c - the brk_report object: partitions, norms, labels, the trace of
 * the rounds, and its JSON form (docs/design.md, "Interfaces").
 *
 * Norms (docs/design.md, decision 5): ||T_i|| = |wrap(theta_i)| / pi with
 * theta_i the rotation of partition i relative to partition 0 and wrap into
 * (-pi, pi]; T_G = sum over i >= 1. This corrects the paper's printed
 * |theta - pi|/pi. Relative transform (decision 6): T_rel,i = T_0^-1 o T_i,
 * which maps the cells of partition i into the frame in which partition 0
 * is correct.
 */
#include "report.h"
#include "pose.h"
#include "strided.h"

#include <inttypes.h>
#include <math.h>
#include <string.h>

struct brk_report {
    brk_allocator alloc;
    size_t width, height;      /* the map's size                       */
    /* The labels of the occupied cells only: every other cell is 0, and a
     * map is mostly other cells */
    size_t n_cells;
    uint32_t *cells;           /* the occupied cells, row-major indices
                                  ascending                              */
    uint16_t *labels;          /* n_cells: the label of each            */
    size_t n_parts, cap_parts;
    brki_report_part *parts;
    size_t n_rounds, cap_rounds;
    brki_report_round *rounds;
    size_t unassigned;         /* occupied cells in no partition       */
    double time;               /* seconds, whole run                   */
    brk_verdict verdict;
    uint64_t seed;
    double resolution;         /* metres per cell, 0 if unknown        */
    double scale;              /* map cells -> reference cells         */
};

brk_status brki_report_new(brk_ctx *ctx, size_t width, size_t height,
                           const uint32_t *cells, size_t n,
                           double resolution, brk_report **out)
{
    brk_report *r = brki_calloc(&ctx->alloc, 1, sizeof *r);
    size_t k;
    *out = NULL;
    if (!r)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    r->alloc = ctx->alloc;
    r->width = width;
    r->height = height;
    r->n_cells = n;
    r->cells = brki_alloc_n(&ctx->alloc, n ? n : 1, sizeof *r->cells);
    r->labels = brki_alloc_n(&ctx->alloc, n ? n : 1, sizeof *r->labels);
    if (!r->cells || !r->labels) {
        brki_free(&ctx->alloc, r->cells);
        brki_free(&ctx->alloc, r->labels);
        brki_free(&ctx->alloc, r);
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_analyze: out of memory for the labels of a "
                          "%zu x %zu map",
                          width, height);
    }
    if (n)
        memcpy(r->cells, cells, n * sizeof *cells);
    for (k = 0; k < n; k++)
        r->labels[k] = BRKI_LABEL_REMAINING;
    r->seed = ctx->seed;
    r->resolution = resolution;
    r->verdict = BRK_VERDICT_NO_MATCH; /* until brki_report_finish */
    r->scale = 1.0;
    *out = r;
    return BRK_OK;
}

void brki_report_set_scale(brk_report *r, double scale) { r->scale = scale; }

brk_status brki_report_remap(brk_ctx *ctx, const brk_report *src,
                             size_t width, size_t height,
                             const uint32_t *cells, const size_t *image,
                             size_t n, double resolution, double scale,
                             brk_report **out)
{
    brk_report *r;
    size_t k;
    brk_status st = brki_report_new(ctx, width, height, cells, n, resolution,
                                    &r);
    *out = NULL;
    if (st != BRK_OK)
        return st;
    for (k = 0; k < n; k++)
        r->labels[k] = image[k] < src->n_cells
                           ? src->labels[image[k]]
                           : (uint16_t)BRK_LABEL_UNASSIGNED;
    for (k = 0; st == BRK_OK && k < src->n_parts; k++)
        st = brki_report_add_part(ctx, r, &src->parts[k]);
    for (k = 0; st == BRK_OK && k < src->n_rounds; k++)
        st = brki_report_add_round(ctx, r, &src->rounds[k]);
    if (st != BRK_OK) {
        brk_report_free(r);
        return st;
    }
    r->seed = src->seed;
    r->time = src->time;
    r->scale = scale;
    *out = r;
    return BRK_OK;
}

size_t brki_report_n_parts(const brk_report *r) { return r->n_parts; }

brki_report_part *brki_report_part_at(brk_report *r, size_t i)
{
    return &r->parts[i];
}

const brki_report_part *brki_report_part_get(const brk_report *r, size_t i)
{
    return &r->parts[i];
}

size_t brki_report_n_cells(const brk_report *r) { return r->n_cells; }
const uint32_t *brki_report_cells(const brk_report *r) { return r->cells; }
uint16_t *brki_report_labels_of(brk_report *r) { return r->labels; }

void brki_report_join(brk_report *r, size_t keep, size_t drop)
{
    size_t k;
    r->parts[keep].cells += r->parts[drop].cells;
    for (k = 0; k < r->n_cells; k++) {
        uint16_t *l = &r->labels[k];
        if (*l == BRK_LABEL_UNASSIGNED || *l == BRK_LABEL_NONE)
            continue; /* BRKI_LABEL_REMAINING as well */
        if (*l == drop + 1)
            *l = (uint16_t)(keep + 1);
        else if (*l > drop + 1)
            (*l)--;
    }
    for (k = drop; k + 1 < r->n_parts; k++)
        r->parts[k] = r->parts[k + 1];
    r->n_parts--;
}

void brki_report_reject(brk_report *r, size_t i)
{
    size_t k;
    for (k = 0; k < r->n_cells; k++)
        if (r->labels[k] == i + 1)
            r->labels[k] = (uint16_t)BRK_LABEL_UNASSIGNED;
    r->parts[i].cells = 0;
}

/* The order of the partitions kept: largest first, equal sizes in the
 * order found (an insertion sort: a few dozen partitions at most). */
static void by_size(const size_t *count, const size_t *kept, size_t n,
                    size_t *order)
{
    size_t i, j;
    for (i = 0; i < n; i++) {
        size_t k = kept[i];
        for (j = i; j > 0 && count[order[j - 1]] < count[k]; j--)
            order[j] = order[j - 1];
        order[j] = k;
    }
}

brk_status brki_report_finish(brk_ctx *ctx, brk_report *r,
                              size_t min_cells, double min_explained,
                              double seconds)
{
    size_t *count, *kept, *order, k, n_kept = 0, n_found = r->n_parts;
    size_t explained = 0;
    uint16_t *map_to;
    brki_report_part *parts;
    count = brki_calloc(&ctx->alloc, 3 * (n_found + 1), sizeof *count);
    map_to = brki_calloc(&ctx->alloc, n_found + 1, sizeof *map_to);
    parts = brki_alloc_n(&ctx->alloc, n_found + 1, sizeof *parts);
    if (!count || !map_to || !parts) {
        brki_free(&ctx->alloc, count);
        brki_free(&ctx->alloc, map_to);
        brki_free(&ctx->alloc, parts);
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    }
    kept = count + n_found + 1;
    order = kept + n_found + 1;
    for (k = 0; k < r->n_cells; k++) {
        uint16_t l = r->labels[k];
        if (l >= 1 && l <= n_found)
            count[l - 1]++;
    }
    for (k = 0; k < n_found; k++)
        if (count[k] >= min_cells)
            kept[n_kept++] = k;
    by_size(count, kept, n_kept, order);
    for (k = 0; k < n_found; k++)
        map_to[k] = (uint16_t)BRK_LABEL_UNASSIGNED;
    for (k = 0; k < n_kept; k++) {
        map_to[order[k]] = (uint16_t)(k + 1);
        parts[k] = r->parts[order[k]];
        parts[k].cells = count[order[k]];
        explained += parts[k].cells;
    }
    if (n_kept > 0) /* r->parts is NULL when none was ever added */
        memcpy(r->parts, parts, n_kept * sizeof *parts);
    r->n_parts = n_kept;
    r->unassigned = 0;
    for (k = 0; k < r->n_cells; k++) {
        uint16_t *l = &r->labels[k];
        if (*l != BRK_LABEL_UNASSIGNED && *l >= 1 && *l <= n_found)
            *l = map_to[*l - 1];
        else if (*l != BRK_LABEL_NONE)
            *l = (uint16_t)BRK_LABEL_UNASSIGNED;
        if (*l == BRK_LABEL_UNASSIGNED)
            r->unassigned++;
    }
    if (n_kept == 0)
        r->verdict = BRK_VERDICT_NO_MATCH;
    else if ((double)explained < min_explained * (double)r->n_cells)
        r->verdict = BRK_VERDICT_PARTIAL;
    else
        r->verdict = BRK_VERDICT_OK;
    brki_free(&ctx->alloc, count);
    brki_free(&ctx->alloc, map_to);
    brki_free(&ctx->alloc, parts);
    r->time = seconds;
    return BRK_OK;
}

static brk_status grow(brk_ctx *ctx, brk_report *r, void **array,
                       size_t *cap, size_t n, size_t size)
{
    size_t ncap;
    void *p;
    if (n < *cap)
        return BRK_OK;
    ncap = *cap ? 2 * *cap : 8;
    p = brki_realloc(&r->alloc, *array, ncap * size);
    if (!p)
        return brki_error(ctx, BRK_E_NO_MEMORY, "brk_analyze: out of memory");
    *array = p;
    *cap = ncap;
    return BRK_OK;
}

brk_status brki_report_add_part(brk_ctx *ctx, brk_report *r,
                                const brki_report_part *part)
{
    void *a = r->parts;
    brk_status st = grow(ctx, r, &a, &r->cap_parts, r->n_parts, sizeof *part);
    r->parts = a;
    if (st != BRK_OK)
        return st;
    r->parts[r->n_parts++] = *part;
    return BRK_OK;
}

brk_status brki_report_add_round(brk_ctx *ctx, brk_report *r,
                                 const brki_report_round *round)
{
    void *a = r->rounds;
    brk_status st =
        grow(ctx, r, &a, &r->cap_rounds, r->n_rounds, sizeof *round);
    r->rounds = a;
    if (st != BRK_OK)
        return st;
    r->rounds[r->n_rounds++] = *round;
    return BRK_OK;
}

void brk_report_free(brk_report *report)
{
    brk_allocator a;
    if (!report)
        return;
    a = report->alloc;
    brki_free(&a, report->cells);
    brki_free(&a, report->labels);
    brki_free(&a, report->parts);
    brki_free(&a, report->rounds);
    brki_free(&a, report);
}

/* T_0^-1 o T_i; under a scale s (x' = s R x + t) the shift of T_0^-1 is
 * divided by s, the scales cancel. */
static void relative(const brk_report *r, size_t i, brk_pose2 *rel)
{
    const brk_pose2 *p0 = &r->parts[0].pose, *pi = &r->parts[i].pose;
    double c = cos(p0->theta), s = sin(p0->theta);
    double dx = (pi->tx - p0->tx) / r->scale;
    double dy = (pi->ty - p0->ty) / r->scale;
    if (i == 0) {
        rel->theta = rel->tx = rel->ty = 0.0;
        return;
    }
    rel->theta = brki_wrap(pi->theta - p0->theta);
    rel->tx = c * dx + s * dy;
    rel->ty = -s * dx + c * dy;
}

static double norm_of(const brk_report *r, size_t i)
{
    brk_pose2 rel;
    relative(r, i, &rel);
    return fabs(rel.theta) / BRKI_PI;
}

unsigned brk_report_n_bn(const brk_report *report)
{
    if (!report || report->n_parts == 0)
        return BRK_N_BN_UNDEFINED;
    return (unsigned)(report->n_parts - 1);
}

double brk_report_t_global(const brk_report *report)
{
    double t = 0.0;
    size_t i;
    if (!report || report->n_parts == 0)
        return NAN;
    for (i = 1; i < report->n_parts; i++)
        t += norm_of(report, i);
    return t;
}

double brk_report_scale(const brk_report *report)
{
    return report ? report->scale : NAN;
}

brk_verdict brk_report_verdict(const brk_report *report)
{
    return report ? report->verdict : BRK_VERDICT_NO_MATCH;
}

const char *brk_verdict_name(brk_verdict verdict)
{
    switch (verdict) {
    case BRK_VERDICT_OK:
        return "ok";
    case BRK_VERDICT_PARTIAL:
        return "partial";
    case BRK_VERDICT_NO_MATCH:
        return "no_match";
    }
    return "unknown";
}

size_t brk_report_partition_count(const brk_report *report)
{
    return report ? report->n_parts : 0;
}

size_t brk_report_occupied_cells(const brk_report *report)
{
    return report ? report->n_cells : 0;
}

double brk_report_unassigned_fraction(const brk_report *report)
{
    if (!report)
        return NAN;
    if (report->n_cells == 0)
        return 0.0;
    return (double)report->unassigned / (double)report->n_cells;
}

double brk_report_time(const brk_report *report)
{
    return report ? report->time : NAN;
}

double brk_report_partition(const brk_report *report, size_t index,
                            brk_part_value what)
{
    const brki_report_part *p;
    brk_pose2 rel;
    if (!report || index >= report->n_parts)
        return NAN;
    p = &report->parts[index];
    switch (what) {
    case BRK_PART_CELLS:
        return (double)p->cells;
    case BRK_PART_FRACTION:
        return report->n_cells
                   ? (double)p->cells / (double)report->n_cells
                   : 0.0;
    case BRK_PART_THETA:
        return p->pose.theta;
    case BRK_PART_TX:
        return p->pose.tx;
    case BRK_PART_TY:
        return p->pose.ty;
    case BRK_PART_REL_THETA:
        relative(report, index, &rel);
        return rel.theta;
    case BRK_PART_REL_TX:
        relative(report, index, &rel);
        return rel.tx;
    case BRK_PART_REL_TY:
        relative(report, index, &rel);
        return rel.ty;
    case BRK_PART_NORM:
        return norm_of(report, index);
    case BRK_PART_SCORE:
        return p->score;
    case BRK_PART_CONFIDENCE:
        return p->confidence;
    case BRK_PART_CONFLICT:
        return p->conflict;
    case BRK_PART_CHANCE:
        return p->chance;
    }
    return NAN;
}

size_t brk_report_round_count(const brk_report *report)
{
    return report ? report->n_rounds : 0;
}

double brk_report_round(const brk_report *report, size_t index,
                        brk_round_value what)
{
    const brki_report_round *r;
    if (!report || index >= report->n_rounds)
        return NAN;
    r = &report->rounds[index];
    switch (what) {
    case BRK_ROUND_SCORE:
        return r->score;
    case BRK_ROUND_REGION_CELLS:
        return r->region_cells;
    case BRK_ROUND_TIME:
        return r->time;
    case BRK_ROUND_CONFIDENCE:
        return r->confidence;
    case BRK_ROUND_ACCEPTED:
        return r->accepted;
    }
    return NAN;
}

brk_status brk_report_labels(const brk_report *report, uint16_t *out,
                             size_t out_count, ptrdiff_t row_stride,
                             ptrdiff_t col_stride)
{
    size_t x, y, w, h, k;
    brk_status st;
    if (!report || !out)
        return BRK_E_INVALID_ARGUMENT;
    w = report->width;
    h = report->height;
    st = brki_strided_out(NULL, "brk_report_labels", w, h, out_count,
                          &row_stride, &col_stride);
    if (st != BRK_OK)
        return st;
    if (row_stride == (ptrdiff_t)w && col_stride == 1) {
        memset(out, 0, w * h * sizeof *out);
    } else {
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++)
                out[(ptrdiff_t)y * row_stride + (ptrdiff_t)x * col_stride] =
                    0;
    }
    for (k = 0; k < report->n_cells; k++) {
        y = report->cells[k] / w;
        x = report->cells[k] - y * w;
        out[(ptrdiff_t)y * row_stride + (ptrdiff_t)x * col_stride] =
            report->labels[k];
    }
    return BRK_OK;
}

size_t brk_report_width(const brk_report *report)
{
    return report ? report->width : 0;
}

size_t brk_report_height(const brk_report *report)
{
    return report ? report->height : 0;
}

static void key_number(brki_buf *b, const char *key, double v)
{
    brki_buf_printf(b, "\"%s\": ", key);
    brki_buf_number(b, v);
}

static void transform_json(brki_buf *b, const brk_pose2 *p, double res,
                           const char *indent)
{
    brki_buf_printf(b, "%s", indent);
    key_number(b, "theta_deg", p->theta * (180.0 / BRKI_PI));
    brki_buf_printf(b, ",\n%s", indent);
    key_number(b, "tx", p->tx);
    brki_buf_printf(b, ",\n%s", indent);
    key_number(b, "ty", p->ty);
    if (res > 0.0) {
        brki_buf_printf(b, ",\n%s", indent);
        key_number(b, "tx_m", p->tx * res);
        brki_buf_printf(b, ",\n%s", indent);
        key_number(b, "ty_m", p->ty * res);
    }
}

size_t brk_report_json(const brk_report *report, double resolution,
                       int with_times, char *buffer, size_t capacity)
{
    brki_buf b;
    size_t i;
    b.out = buffer;
    b.cap = buffer ? capacity : 0;
    b.len = 0;
    if (!report) {
        brki_buf_printf(&b, "null\n");
        return brki_buf_finish(&b);
    }
    if (!(resolution > 0.0) || !isfinite(resolution))
        resolution = 0.0;
    brki_buf_printf(&b, "{\n  \"verdict\": \"%s\",\n  ",
                    brk_verdict_name(report->verdict));
    key_number(&b, "n_bn", report->n_parts
                               ? (double)brk_report_n_bn(report)
                               : NAN); /* null: undefined */
    brki_buf_printf(&b, ",\n  ");
    key_number(&b, "t_global", brk_report_t_global(report));
    brki_buf_printf(&b, ",\n  ");
    key_number(&b, "unassigned_fraction",
               brk_report_unassigned_fraction(report));
    brki_buf_printf(&b, ",\n  ");
    key_number(&b, "occupied_cells", (double)report->n_cells);
    brki_buf_printf(&b, ",\n  ");
    key_number(&b, "unassigned_cells", (double)report->unassigned);
    brki_buf_printf(&b, ",\n  ");
    key_number(&b, "width", (double)report->width);
    brki_buf_printf(&b, ",\n  ");
    key_number(&b, "height", (double)report->height);
    brki_buf_printf(&b, ",\n  \"seed\": %" PRIu64, report->seed);
    brki_buf_printf(&b, ",\n  ");
    key_number(&b, "scale", report->scale);
    if (resolution > 0.0) {
        brki_buf_printf(&b, ",\n  ");
        key_number(&b, "resolution", resolution);
    }
    brki_buf_printf(&b, ",\n  \"partitions\": [");
    for (i = 0; i < report->n_parts; i++) {
        const brki_report_part *p = &report->parts[i];
        brk_pose2 rel;
        relative(report, i, &rel);
        brki_buf_printf(&b, "%s\n    {\n      \"index\": %zu,\n      ",
                        i ? "," : "", i);
        key_number(&b, "cells", (double)p->cells);
        brki_buf_printf(&b, ",\n      ");
        key_number(&b, "fraction",
                   brk_report_partition(report, i, BRK_PART_FRACTION));
        brki_buf_printf(&b, ",\n");
        transform_json(&b, &rel, resolution, "      ");
        brki_buf_printf(&b, ",\n      ");
        key_number(&b, "norm", norm_of(report, i));
        brki_buf_printf(&b, ",\n      ");
        key_number(&b, "score", p->score);
        brki_buf_printf(&b, ",\n      ");
        key_number(&b, "confidence", p->confidence);
        brki_buf_printf(&b, ",\n      ");
        key_number(&b, "conflict", p->conflict);
        brki_buf_printf(&b, ",\n      ");
        key_number(&b, "chance", p->chance);
        brki_buf_printf(&b, ",\n      \"absolute\": {\n");
        transform_json(&b, &p->pose, resolution, "        ");
        brki_buf_printf(&b, "\n      }\n    }");
    }
    brki_buf_printf(&b, "%s],\n  \"rounds\": [", report->n_parts ? "\n  " : "");
    for (i = 0; i < report->n_rounds; i++) {
        const brki_report_round *r = &report->rounds[i];
        brki_buf_printf(&b, "%s\n    {", i ? "," : "");
        key_number(&b, "score", r->score);
        brki_buf_printf(&b, ", ");
        key_number(&b, "region_cells", r->region_cells);
        brki_buf_printf(&b, ", ");
        key_number(&b, "confidence", r->confidence);
        brki_buf_printf(&b, ", \"accepted\": %s",
                        r->accepted != 0.0 ? "true" : "false");
        if (with_times) {
            brki_buf_printf(&b, ", ");
            key_number(&b, "time_s", r->time);
        }
        brki_buf_printf(&b, "}");
    }
    brki_buf_printf(&b, "%s]", report->n_rounds ? "\n  " : "");
    if (with_times) {
        brki_buf_printf(&b, ",\n  ");
        key_number(&b, "time_s", report->time);
    }
    brki_buf_printf(&b, "\n}\n");
    return brki_buf_finish(&b);
}
