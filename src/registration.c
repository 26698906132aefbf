/* registration.c - the result of brk_register_arw(): pose, Psi_1 and its
 * parts, confidence, the verdict and the ranked distinct hypotheses. */
#include "registration.h"
#include "pose.h"

#include <math.h>
#include <string.h>

brk_status brki_registration_new(brk_ctx *ctx, size_t nhyp,
                                 brk_registration **out)
{
    brk_registration *r;
    size_t i;
    *out = NULL;
    r = brki_malloc(&ctx->alloc, sizeof *r);
    if (!r)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory (result)");
    memset(r, 0, sizeof *r);
    r->alloc = ctx->alloc;
    for (i = 0; i < BRKI_REG_NVALUES; i++)
        r->values[i] = NAN;
    if (nhyp) {
        r->hyp = brki_alloc_n(&ctx->alloc, nhyp, sizeof *r->hyp);
        if (!r->hyp) {
            brki_free(&ctx->alloc, r);
            return brki_error(ctx, BRK_E_NO_MEMORY,
                              "brk_register_arw: out of memory (result)");
        }
    }
    *out = r;
    return BRK_OK;
}

void brk_registration_free(brk_registration *reg)
{
    brk_allocator a;
    if (!reg)
        return;
    a = reg->alloc;
    brki_free(&a, reg->hyp);
    brki_free(&a, reg);
}

void brk_registration_pose(const brk_registration *reg, brk_pose2 *pose)
{
    if (!pose)
        return;
    if (!reg) {
        pose->theta = pose->tx = pose->ty = NAN;
        return;
    }
    *pose = reg->pose;
}

double brk_registration_get(const brk_registration *reg, brk_reg_value what)
{
    if (!reg || (int)what < 0 || (int)what >= BRKI_REG_NVALUES)
        return NAN;
    return reg->values[what];
}

int brk_registration_accepted(const brk_registration *reg)
{
    return reg ? reg->accepted : 0;
}

const char *brk_registration_reason(const brk_registration *reg)
{
    if (!reg)
        return "no registration";
    return reg->accepted ? "" : reg->reason;
}

size_t brk_registration_hypothesis_count(const brk_registration *reg)
{
    return reg ? reg->nhyp : 0;
}

brk_status brk_registration_hypothesis(const brk_registration *reg,
                                       size_t index, brk_pose2 *pose,
                                       double *score)
{
    if (!reg)
        return BRK_E_INVALID_ARGUMENT;
    if (index >= reg->nhyp)
        return BRK_E_OUT_OF_RANGE;
    if (pose)
        *pose = reg->hyp[index].pose;
    if (score)
        *score = reg->hyp[index].score;
    return BRK_OK;
}

static void json_pose(brki_buf *b, const brk_pose2 *p, double resolution)
{
    brki_buf_printf(b, "\"theta_deg\": ");
    brki_buf_number(b, brki_wrap(p->theta) * (180.0 / BRKI_PI));
    brki_buf_printf(b, ", \"tx\": ");
    brki_buf_number(b, p->tx);
    brki_buf_printf(b, ", \"ty\": ");
    brki_buf_number(b, p->ty);
    if (resolution > 0) {
        brki_buf_printf(b, ", \"tx_m\": ");
        brki_buf_number(b, p->tx * resolution);
        brki_buf_printf(b, ", \"ty_m\": ");
        brki_buf_number(b, p->ty * resolution);
    }
}

static void json_string(brki_buf *b, const char *s)
{
    brki_buf_printf(b, "\"");
    for (; *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\')
            brki_buf_printf(b, "\\%c", ch);
        else if (ch < 0x20)
            brki_buf_printf(b, "\\u%04x", ch);
        else
            brki_buf_printf(b, "%c", ch);
    }
    brki_buf_printf(b, "\"");
}

size_t brk_registration_json(const brk_registration *reg, double resolution,
                             char *buffer, size_t capacity)
{
    static const char *const names[BRKI_REG_NVALUES] = {
        "score", "d_psi", "agr", "dis", "overlap", "confidence",
        "evaluations", "map_cells", "inlier_fraction", "scale"};
    brki_buf b;
    size_t i;
    b.out = buffer;
    b.cap = buffer ? capacity : 0;
    b.len = 0;
    if (!reg) {
        brki_buf_printf(&b, "null\n");
        return brki_buf_finish(&b);
    }
    brki_buf_printf(&b, "{");
    json_pose(&b, &reg->pose, resolution);
    brki_buf_printf(&b, ", \"theta\": ");
    brki_buf_number(&b, brki_wrap(reg->pose.theta));
    if (resolution > 0) {
        brki_buf_printf(&b, ", \"resolution\": ");
        brki_buf_number(&b, resolution);
    }
    for (i = 0; i < BRKI_REG_NVALUES; i++) {
        brki_buf_printf(&b, ", \"%s\": ", names[i]);
        brki_buf_number(&b, reg->values[i]);
    }
    brki_buf_printf(&b, ", \"accepted\": %s, \"reason\": ",
                    reg->accepted ? "true" : "false");
    json_string(&b, reg->accepted ? "" : reg->reason);
    brki_buf_printf(&b, ", \"hypotheses\": [");
    for (i = 0; i < reg->nhyp; i++) {
        brki_buf_printf(&b, "%s{", i ? ", " : "");
        json_pose(&b, &reg->hyp[i].pose, resolution);
        brki_buf_printf(&b, ", \"score\": ");
        brki_buf_number(&b, reg->hyp[i].score);
        brki_buf_printf(&b, "}");
    }
    brki_buf_printf(&b, "]}\n");
    return brki_buf_finish(&b);
}

int brki_reg_hypothesis(const brk_registration *reg, size_t nh, size_t h,
                        brk_pose2 *pose, double *score)
{
    if (nh == 0) {
        brk_registration_pose(reg, pose);
        *score = brk_registration_get(reg, BRK_REG_SCORE);
        return 1;
    }
    return brk_registration_hypothesis(reg, h, pose, score) == BRK_OK;
}

int brki_reg_polished(const brk_registration *reg, size_t h)
{
    return reg && h < reg->nhyp && reg->hyp[h].polished;
}
