/* register_arw.c - brk_register_arw(): the rigid transform that lays a map
 * onto a reference, maximising Psi_1 (similarity.c).
 *
 * Three stages, each on the objective of similarity.c (brk_register_arw(3)):
 *  1. Global: on a coarse level g (blocks of 2^g cells, chosen so that the
 *     map spans GLOBAL_SPAN blocks or more, blocks of at most 128 cells),
 *     every rotation at angle_step
 *     degrees (automatic: a step that moves the farthest block by one
 *     block) and every shift on the block lattice, by branch and bound over
 *     the shifts with max-pooled copies of the level's value image (the
 *     bound of a node is the score of its points on the max-pooled image,
 *     an upper bound of every shift inside the node). The best distinct
 *     (rotation, shift) leaves are kept.
 *  2. Adaptive Random Walk (Carpin and Pillonetto) from each of the best
 *     arw_restarts hypotheses, through the levels g-1 .. 1: Gaussian steps
 *     over (theta, u) - u the image of the map's centroid, so that turning
 *     does not also shift - whose covariance is the second moment of the
 *     last arw_history accepted steps (scaled by 2.38^2 / 3, with a floor
 *     from the level's cell size); a step is accepted when the score does
 *     not drop. The walks form a beam: after each level the better half
 *     goes on, down to KEEP_WALKS; those that stop stay alternatives.
 *  3. Polish on level 0 with Psi_1 itself (the truncated DT score, not
 *     point-to-point ICP): a compass search on (theta, u) on the map-side
 *     score, then on Psi_1 with interpolated distances, down to 1/8 cell.
 * The polished hypotheses are ranked by Psi_1; near duplicates merge. */
#include "pose.h"
#include "registration.h"
#include "rng.h"

#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif


/* The map spans at least this many blocks (bounding-box diagonal) on the
 * level of the global stage. */
#define GLOBAL_SPAN 16.0
/* ... but on blocks of at most 2^GLOBAL_MAX_LEVEL = 128 cells: coarser
 * blocks are larger than rooms (6 m at 5 cm a cell), and on them a large
 * map's global stage aligns the blurred outline of the building instead
 * of its rooms. */
#define GLOBAL_MAX_LEVEL 7
/* After each level the better half of the walks goes on, at least
 * KEEP_WALKS (the runner-up gives the margin of the confidence). */
#define KEEP_WALKS 2
#define SMALL_CELLS 4000
/* A part of the map whose bounding-box diagonal is under DENSE_PART of the
 * reference's (a window of T) takes no global level on which more than
 * DENSE_SHARE of R's known blocks hold a wall: there every block agrees
 * and the global stage has nothing to go by, so a window locks onto no
 * partition, or onto a room next door. In a building of rooms 4 to 5 m
 * wide that is blocks of 64 cells and up. T as a whole keeps the coarse
 * level: its outline is what it goes by, and the finer level would cost
 * tens of times as much. */
#define DENSE_SHARE 0.85
#define DENSE_PART 0.65
/* On such a finer level the automatic rotation step moves the farthest
 * block by the tuning's reg.dense_rot blocks (tuning.h; by one elsewhere):
 * still finer than one block of the level the rule passed over, and half
 * the rotations to bound at the default of 2. */
/* Points of the global stage, at most: every k-th block, weighted k times
 * (the walks and the polish then take every point). */
#define GLOBAL_POINTS 256

#define MEMO 8

/* A hypothesis in search coordinates: rotation and image of the centroid. */
typedef struct hyp {
    double th, ux, uy;
    double score; /* on the level it was last scored on */
    int polished; /* went through the full polish (not an alternative) */
} hyp;

typedef struct search {
    brk_ctx *ctx;
    brki_sim *s;
    brki_rng rng;
    double evals, max_evals;
    /* distinct-hypothesis list */
    hyp *list;
    size_t nlist, cap;
    double same_th, same_u;
    double none; /* score of a pose that puts every map block off R */
    const uint8_t *turns; /* brki_map_part's: the rotations tried first */
    /* angle_range and shift_range about the guess: every stage stays
     * inside (clamp_range); ar >= BRKI_PI and sr <= 0 leave it open */
    double ar, sr;
    hyp guess;
    /* the last full evaluations, by pose: the best hypothesis is scored
     * once more for its parts at the end */
    hyp memo_h[MEMO];
    brki_sim_terms memo_t[MEMO];
    size_t nmemo;
} search;

static void to_pose(const brki_sim *s, const hyp *h, brk_pose2 *p)
{
    double c = cos(h->th), sn = sin(h->th);
    p->theta = h->th;
    p->tx = h->ux - (c * s->cx - sn * s->cy);
    p->ty = h->uy - (sn * s->cx + c * s->cy);
}

static void from_pose(const brki_sim *s, const brk_pose2 *p, hyp *h)
{
    double c = cos(p->theta), sn = sin(p->theta);
    h->th = p->theta;
    h->polished = 0;
    h->ux = c * s->cx - sn * s->cy + p->tx;
    h->uy = sn * s->cx + c * s->cy + p->ty;
}

/* h moved to the nearest pose within angle_range and shift_range of the
 * guess, where every stage of the search stays: the global stage's
 * lattice may reach a block beyond, the walks and the polish anywhere. */
static double within(double v, double c, double r)
{
    return v > c + r ? c + r : v < c - r ? c - r : v;
}

static void clamp_range(const search *S, hyp *h)
{
    if (S->ar < BRKI_PI) {
        double d = brki_wrap(h->th - S->guess.th);
        if (d > S->ar || d < -S->ar)
            h->th = S->guess.th + within(d, 0.0, S->ar);
    }
    if (S->sr > 0.0) {
        h->ux = within(h->ux, S->guess.ux, S->sr);
        h->uy = within(h->uy, S->guess.uy, S->sr);
    }
}

static double eval_level(search *S, int l, const hyp *h)
{
    brk_pose2 p;
    to_pose(S->s, h, &p);
    S->evals += 1.0;
    return brki_sim_eval_level(S->s, l, &p);
}

static double eval_full(search *S, const hyp *h, brki_sim_terms *t)
{
    brk_pose2 p;
    brki_sim_terms tmp;
    size_t k, n = S->nmemo < MEMO ? S->nmemo : MEMO;
    if (!t)
        t = &tmp;
    S->evals += 1.0; /* counted as an evaluation either way */
    for (k = 0; k < n; k++)
        if (S->memo_h[k].th == h->th && S->memo_h[k].ux == h->ux &&
            S->memo_h[k].uy == h->uy) {
            *t = S->memo_t[k];
            return t->score;
        }
    to_pose(S->s, h, &p);
    brki_sim_eval(S->s, &p, t);
    S->memo_h[S->nmemo % MEMO] = *h;
    S->memo_t[S->nmemo % MEMO] = *t;
    S->nmemo++;
    return t->score;
}

static int same_hyp(const search *S, const hyp *a, const hyp *b)
{
    double dx = a->ux - b->ux, dy = a->uy - b->uy;
    return fabs(brki_wrap(a->th - b->th)) <= S->same_th &&
           dx * dx + dy * dy <= S->same_u * S->same_u;
}

/* Keeps the best `cap` distinct hypotheses, sorted by score. */
static void list_insert(search *S, const hyp *h)
{
    size_t i, pos;
    for (i = 0; i < S->nlist; i++)
        if (same_hyp(S, &S->list[i], h)) {
            if (h->score <= S->list[i].score)
                return;
            /* replace and move up */
            pos = i;
            while (pos > 0 && S->list[pos - 1].score < h->score) {
                S->list[pos] = S->list[pos - 1];
                pos--;
            }
            S->list[pos] = *h;
            return;
        }
    if (S->nlist == S->cap && h->score <= S->list[S->nlist - 1].score)
        return;
    pos = S->nlist < S->cap ? S->nlist++ : S->nlist - 1;
    while (pos > 0 && S->list[pos - 1].score < h->score) {
        S->list[pos] = S->list[pos - 1];
        pos--;
    }
    S->list[pos] = *h;
}

/* Nodes at or below this bound cannot enter the list or matter: the K-th
 * best distinct score, or CUTOFF of the way from the score of no overlap
 * (`none`) to the best, whichever is higher. A hypothesis below the cutoff
 * leaves the best a margin that the confidence treats as clear anyway. */
#define CUTOFF 0.3
static double list_threshold(const search *S)
{
    double t = S->nlist == S->cap ? S->list[S->nlist - 1].score : -DBL_MAX;
    if (S->nlist && S->list[0].score > S->none) {
        double c = S->list[0].score - CUTOFF * (S->list[0].score - S->none);
        if (c > t)
            t = c;
    }
    return t;
}

/* ---- stage 1: branch and bound over shifts, every rotation ---------- */

/* A rotation's state: the angle, its cosine and sine, the range of
 * shifts (bnb_range); kept for the descents (descend_all). */
typedef struct bnb_rot {
    double th, c, sn;
    long ilo, ihi, jlo, jhi;
    int made;
} bnb_rot;

typedef struct bnb {
    search *S;
    const brki_sim_level *lv;
    int H;             /* top height                                    */
    long E;            /* padding of the pooled images, blocks          */
    size_t pw, ph;     /* padded size                                   */
    float *pool;       /* H+1 images of pw*ph                           */
    int *ox, *oy;      /* offsets of the rotated points (current θ)     */
    ptrdiff_t *off;    /* the same in the padded images: (oy+E) pw + ox+E */
    bnb_rot r;         /* the current rotation                          */
    int stop;
    /* the rotations tried: nrot of them, th0 + (rot_lo + k) step          */
    double th0, step;
    long nrot, rot_lo;
    const hyp *guess;  /* the shift range is cut about it (bnb_range)      */
    double shift_range;
} bnb;

static double bnb_bound(bnb *B, int h, long i, long j)
{
    const float *img = B->pool + (size_t)h * B->pw * B->ph;
    const double *w = B->lv->pw;
    const ptrdiff_t *off = B->off;
    ptrdiff_t base = (ptrdiff_t)j * (ptrdiff_t)B->pw + (ptrdiff_t)i;
    size_t k, n = B->lv->n;
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    /* off[k] + base = (oy[k] + j + E) pw + ox[k] + i + E; four sums, so
     * that the additions do not wait on each other */
    if (w) {
        for (k = 0; k + 4 <= n; k += 4) {
            s0 += w[k] * img[off[k] + base];
            s1 += w[k + 1] * img[off[k + 1] + base];
            s2 += w[k + 2] * img[off[k + 2] + base];
            s3 += w[k + 3] * img[off[k + 3] + base];
        }
        for (; k < n; k++)
            s0 += w[k] * img[off[k] + base];
    } else {
        for (k = 0; k + 4 <= n; k += 4) {
            s0 += img[off[k] + base];
            s1 += img[off[k + 1] + base];
            s2 += img[off[k + 2] + base];
            s3 += img[off[k + 3] + base];
        }
        for (; k < n; k++)
            s0 += img[off[k] + base];
    }
    B->S->evals += 1.0;
    if (B->S->evals >= B->S->max_evals)
        B->stop = 1;
    return (s0 + s1) + (s2 + s3);
}

/* The bounds of the four children (i, j), (i + d, j), (i, j + d),
 * (i + d, j + d) of a node at height h + 1, in one pass over the points:
 * each the same sum, in the same order, as bnb_bound(B, h, ...). All four
 * lie inside the padded images (E exceeds the span of the points by
 * 2^H). */
static void bnb_bound4(bnb *B, int h, long i, long j, long d, double *out)
{
    const float *img = B->pool + (size_t)h * B->pw * B->ph;
    const double *w = B->lv->pw;
    const ptrdiff_t *off = B->off;
    ptrdiff_t base = (ptrdiff_t)j * (ptrdiff_t)B->pw + (ptrdiff_t)i;
    ptrdiff_t dx = (ptrdiff_t)d, dy = (ptrdiff_t)d * (ptrdiff_t)B->pw;
    const float *p0 = img + base, *p1 = p0 + dx, *p2 = p0 + dy,
                *p3 = p0 + dx + dy;
    size_t k, n = B->lv->n;
    /* a_r, b_r, c_r, e_r: the r-th of the four sums of each child */
    double a0 = 0, a1 = 0, a2 = 0, a3 = 0, b0 = 0, b1 = 0, b2 = 0, b3 = 0;
    double c0 = 0, c1 = 0, c2 = 0, c3 = 0, e0 = 0, e1 = 0, e2 = 0, e3 = 0;
#ifdef __SSE2__
    if (d == 1) {
        /* Children of a height-1 node (most of the bounds taken): (i, j)
         * and (i + 1, j) lie side by side, as do the two of the row
         * below, so one load gives two children, in two lanes. Each lane
         * adds the same products in the same order as the code below. */
        __m128d u0 = _mm_setzero_pd(), u1 = u0, u2 = u0, u3 = u0;
        __m128d l0 = u0, l1 = u0, l2 = u0, l3 = u0;
        double tu[4][2], tl[4][2];
        int r;
#define BNB_PAIR(p) _mm_cvtps_pd(_mm_loadl_pi(_mm_setzero_ps(), (const __m64 *)(const void *)(p)))
#define BNB_ADD2(u, l, q, wv)                                              \
    do {                                                                   \
        ptrdiff_t o_ = off[q];                                             \
        u = _mm_add_pd(u, _mm_mul_pd(wv, BNB_PAIR(p0 + o_)));              \
        l = _mm_add_pd(l, _mm_mul_pd(wv, BNB_PAIR(p2 + o_)));              \
    } while (0)
        if (w) {
            for (k = 0; k + 4 <= n; k += 4) {
                BNB_ADD2(u0, l0, k, _mm_set1_pd(w[k]));
                BNB_ADD2(u1, l1, k + 1, _mm_set1_pd(w[k + 1]));
                BNB_ADD2(u2, l2, k + 2, _mm_set1_pd(w[k + 2]));
                BNB_ADD2(u3, l3, k + 3, _mm_set1_pd(w[k + 3]));
            }
            for (; k < n; k++)
                BNB_ADD2(u0, l0, k, _mm_set1_pd(w[k]));
        } else {
            const __m128d one = _mm_set1_pd(1.0);
            for (k = 0; k + 4 <= n; k += 4) {
                BNB_ADD2(u0, l0, k, one);
                BNB_ADD2(u1, l1, k + 1, one);
                BNB_ADD2(u2, l2, k + 2, one);
                BNB_ADD2(u3, l3, k + 3, one);
            }
            for (; k < n; k++)
                BNB_ADD2(u0, l0, k, one);
        }
#undef BNB_ADD2
#undef BNB_PAIR
        _mm_storeu_pd(tu[0], u0);
        _mm_storeu_pd(tu[1], u1);
        _mm_storeu_pd(tu[2], u2);
        _mm_storeu_pd(tu[3], u3);
        _mm_storeu_pd(tl[0], l0);
        _mm_storeu_pd(tl[1], l1);
        _mm_storeu_pd(tl[2], l2);
        _mm_storeu_pd(tl[3], l3);
        for (r = 0; r < 2; r++) {
            out[r] = (tu[0][r] + tu[1][r]) + (tu[2][r] + tu[3][r]);
            out[2 + r] = (tl[0][r] + tl[1][r]) + (tl[2][r] + tl[3][r]);
        }
        (void)p1;
        (void)p3;
        goto counted;
    }
#endif
#define BNB_ADD(acc_a, acc_b, acc_c, acc_e, q, wk)                          \
    do {                                                                   \
        ptrdiff_t o_ = off[q];                                             \
        acc_a += (wk) * p0[o_];                                            \
        acc_b += (wk) * p1[o_];                                            \
        acc_c += (wk) * p2[o_];                                            \
        acc_e += (wk) * p3[o_];                                            \
    } while (0)
    if (w) {
        for (k = 0; k + 4 <= n; k += 4) {
            BNB_ADD(a0, b0, c0, e0, k, w[k]);
            BNB_ADD(a1, b1, c1, e1, k + 1, w[k + 1]);
            BNB_ADD(a2, b2, c2, e2, k + 2, w[k + 2]);
            BNB_ADD(a3, b3, c3, e3, k + 3, w[k + 3]);
        }
        for (; k < n; k++)
            BNB_ADD(a0, b0, c0, e0, k, w[k]);
    } else {
        for (k = 0; k + 4 <= n; k += 4) {
            BNB_ADD(a0, b0, c0, e0, k, 1.0);
            BNB_ADD(a1, b1, c1, e1, k + 1, 1.0);
            BNB_ADD(a2, b2, c2, e2, k + 2, 1.0);
            BNB_ADD(a3, b3, c3, e3, k + 3, 1.0);
        }
        for (; k < n; k++)
            BNB_ADD(a0, b0, c0, e0, k, 1.0);
    }
#undef BNB_ADD
    out[0] = (a0 + a1) + (a2 + a3);
    out[1] = (b0 + b1) + (b2 + b3);
    out[2] = (c0 + c1) + (c2 + c3);
    out[3] = (e0 + e1) + (e2 + e3);
#ifdef __SSE2__
counted:
#endif
    B->S->evals += 4.0;
    if (B->S->evals >= B->S->max_evals)
        B->stop = 1;
}

static void bnb_leaf(bnb *B, long i, long j, double score)
{
    search *S = B->S;
    const brki_sim *s = S->s;
    double f = (double)B->lv->f, c = B->r.c, sn = B->r.sn;
    hyp h;
    h.polished = 0;
    h.th = B->r.th;
    h.ux = c * s->cx - sn * s->cy + f * (double)i;
    h.uy = sn * s->cx + c * s->cy + f * (double)j;
    h.score = score;
    list_insert(S, &h);
}

static void bnb_descend(bnb *B, int h, long i, long j, double bound)
{
    long d, ci[4], cj[4];
    double cb[4];
    int n = 0, a, b;
    if (B->stop || bound <= list_threshold(B->S))
        return;
    if (h == 0) {
        bnb_leaf(B, i, j, bound);
        return;
    }
    d = 1L << (h - 1);
    if (i + d <= B->r.ihi && j + d <= B->r.jhi) {
        /* all four children, in the order of the loop below */
        double q[4];
        bnb_bound4(B, h - 1, i, j, d, q);
        ci[0] = i; cj[0] = j; cb[0] = q[0];
        ci[1] = i; cj[1] = j + d; cb[1] = q[2];
        ci[2] = i + d; cj[2] = j; cb[2] = q[1];
        ci[3] = i + d; cj[3] = j + d; cb[3] = q[3];
        n = 4;
    } else {
        for (a = 0; a < 2; a++)
            for (b = 0; b < 2; b++) {
                long ii = i + a * d, jj = j + b * d;
                if (ii > B->r.ihi || jj > B->r.jhi)
                    continue;
                ci[n] = ii;
                cj[n] = jj;
                cb[n] = bnb_bound(B, h - 1, ii, jj);
                n++;
            }
    }
    /* best child first */
    for (a = 1; a < n; a++)
        for (b = a; b > 0 && cb[b] > cb[b - 1]; b--) {
            double t = cb[b]; long ti = ci[b], tj = cj[b];
            cb[b] = cb[b - 1]; ci[b] = ci[b - 1]; cj[b] = cj[b - 1];
            cb[b - 1] = t; ci[b - 1] = ti; cj[b - 1] = tj;
        }
    for (a = 0; a < n; a++)
        bnb_descend(B, h - 1, ci[a], cj[a], cb[a]);
}

#define BNB_KEEP_OFFSETS ((size_t)1 << 20)

typedef struct topnode {
    double bound;
    int k;
    long i, j;
} topnode;

static int topnode_cmp(const void *pa, const void *pb)
{
    const topnode *a = pa, *b = pb;
    if (a->bound != b->bound)
        return a->bound < b->bound ? 1 : -1;
    if (a->k != b->k)
        return a->k < b->k ? -1 : 1;
    if (a->i != b->i)
        return a->i < b->i ? -1 : 1;
    return (a->j > b->j) - (a->j < b->j);
}

/* Rotated block offsets of the level's points. */
static void bnb_rotate(bnb *B, double th)
{
    const brki_sim_level *lv = B->lv;
    double c = cos(th), sn = sin(th), inv = 1.0 / (double)lv->f;
    size_t k;
    B->r.th = th;
    B->r.c = c;
    B->r.sn = sn;
    for (k = 0; k < lv->n; k++) {
        double x = (c * lv->px[k] - sn * lv->py[k] + 0.5) * inv;
        double y = (sn * lv->px[k] + c * lv->py[k] + 0.5) * inv;
        B->ox[k] = (int)floor(x);
        B->oy[k] = (int)floor(y);
        B->off[k] = ((ptrdiff_t)B->oy[k] + B->E) * (ptrdiff_t)B->pw +
                    (ptrdiff_t)B->ox[k] + B->E;
    }
}

/* Shift range of the current rotation: every shift that puts at least one
 * point on R, cut to shift_range around the guess when one is set. */
static int bnb_range(bnb *B, const hyp *guess, double shift_range)
{
    const brki_sim_level *lv = B->lv;
    const brki_sim *s = B->S->s;
    long minx = LONG_MAX, maxx = LONG_MIN, miny = LONG_MAX, maxy = LONG_MIN;
    size_t k;
    for (k = 0; k < lv->n; k++) {
        if (B->ox[k] < minx) minx = B->ox[k];
        if (B->ox[k] > maxx) maxx = B->ox[k];
        if (B->oy[k] < miny) miny = B->oy[k];
        if (B->oy[k] > maxy) maxy = B->oy[k];
    }
    B->r.ilo = -maxx;
    B->r.ihi = (long)lv->w - 1 - minx;
    B->r.jlo = -maxy;
    B->r.jhi = (long)lv->h - 1 - miny;
    if (shift_range > 0 && guess) {
        double c = B->r.c, sn = B->r.sn, f = (double)lv->f;
        double tx = guess->ux - (c * s->cx - sn * s->cy);
        double ty = guess->uy - (sn * s->cx + c * s->cy);
        long a = (long)floor((tx - shift_range) / f);
        long b = (long)ceil((tx + shift_range) / f);
        if (a > B->r.ilo) B->r.ilo = a;
        if (b < B->r.ihi) B->r.ihi = b;
        a = (long)floor((ty - shift_range) / f);
        b = (long)ceil((ty + shift_range) / f);
        if (a > B->r.jlo) B->r.jlo = a;
        if (b < B->r.jhi) B->r.jhi = b;
    }
    return B->r.ilo <= B->r.ihi && B->r.jlo <= B->r.jhi;
}

/* Max-pooled images: pool_h(X) = max of level values over
 * [X, X + 2^h) x [Y, Y + 2^h), vout off the reference. */
static void bnb_pool(bnb *B)
{
    const brki_sim_level *lv = B->lv;
    size_t pw = B->pw, ph = B->ph, x, y, n = pw * ph;
    long E = B->E;
    float *p0 = B->pool;
    int h;
    for (y = 0; y < ph; y++)
        for (x = 0; x < pw; x++) {
            long gx = (long)x - E, gy = (long)y - E;
            float v = lv->vout;
            if (gx >= 0 && gy >= 0 && gx < (long)lv->w && gy < (long)lv->h)
                v = lv->v[(size_t)gy * lv->w + (size_t)gx];
            p0[y * pw + x] = v;
        }
    for (h = 1; h <= B->H; h++) {
        const float *src = B->pool + (size_t)(h - 1) * n;
        float *dst = B->pool + (size_t)h * n;
        size_t d = (size_t)1 << (h - 1);
        /* rows then columns, into dst via a pass in place */
        for (y = 0; y < ph; y++)
            for (x = 0; x < pw; x++) {
                float v = src[y * pw + x];
                if (x + d < pw && src[y * pw + x + d] > v)
                    v = src[y * pw + x + d];
                dst[y * pw + x] = v;
            }
        for (y = 0; y < ph; y++)
            for (x = 0; x < pw; x++) {
                float v = dst[y * pw + x];
                if (y + d < ph && dst[(y + d) * pw + x] > v)
                    v = dst[(y + d) * pw + x];
                dst[y * pw + x] = v;
            }
    }
}

/* brki_sim_thin() of lv into a shallow copy of lv with its own px, py, pw
 * (free them). */
static brk_status thin_points(brk_ctx *ctx, const brki_sim_level *lv,
                              size_t most, brki_sim_level *out)
{
    *out = *lv;
    out->px = brki_alloc_n(&ctx->alloc, lv->n, sizeof *out->px);
    out->py = brki_alloc_n(&ctx->alloc, lv->n, sizeof *out->py);
    out->pw = brki_alloc_n(&ctx->alloc, lv->n, sizeof *out->pw);
    if (!out->px || !out->py || !out->pw) {
        brki_free(&ctx->alloc, out->px);
        brki_free(&ctx->alloc, out->py);
        brki_free(&ctx->alloc, out->pw);
        out->px = out->py = out->pw = NULL;
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory (global stage)");
    }
    out->n = brki_sim_thin(lv, most, out->px, out->py, out->pw);
    return BRK_OK;
}

/* The rotation step of the global stage: angle_step (no finer than a
 * tenth of a block at the farthest block), or (automatic, when it is 0 or
 * less) the step of which half turns the farthest block by
 * half of rot_blocks blocks at most, kept within 0.5 to 10 degrees. */
static double rotation_step(const brki_sim *s, const brki_sim_level *lv,
                            double step, double rot_blocks)
{
    double r = 0.0, f = (double)lv->f;
    size_t k;
    for (k = 0; k < lv->n; k++) {
        double dx = (lv->px[k] - s->cx) / f, dy = (lv->py[k] - s->cy) / f;
        double d = sqrt(dx * dx + dy * dy);
        if (d > r)
            r = d;
    }
    if (!(step <= 0.0)) {
        /* A step that moves the farthest block by less than a tenth of a
         * block tries no pose a coarser one misses: the finest step the
         * level resolves bounds the rotation count (and keeps it within
         * a long). */
        double finest = r > 0.1 / BRKI_PI ? 0.1 / r : 2.0 * BRKI_PI;
        return step < finest ? finest : step;
    }
    step = r > rot_blocks ? rot_blocks / r : 1.0;
    if (step < 0.5 * BRKI_DEG)
        step = 0.5 * BRKI_DEG;
    if (step > 10.0 * BRKI_DEG)
        step = 10.0 * BRKI_DEG;
    return step;
}

/* The rotations tried, B->nrot of them at bnb_angle(B, k): the full circle
 * in equal steps (the step rounded to divide it), or the steps within
 * angle_range (degrees) on either side of th0. */
static void bnb_rotations(bnb *B, double angle_range)
{
    if (angle_range >= 180.0) {
        B->nrot = (long)floor(2.0 * BRKI_PI / B->step + 0.5);
        if (B->nrot < 1)
            B->nrot = 1;
        B->step = 2.0 * BRKI_PI / (double)B->nrot;
        B->rot_lo = 0;
    } else {
        long half = (long)floor(angle_range * BRKI_DEG / B->step + 0.5);
        B->nrot = 2 * half + 1;
        B->rot_lo = -half;
    }
}

/* Rotation k of those tried. */
static double bnb_angle(const bnb *B, long k)
{
    return B->th0 + (double)(B->rot_lo + k) * B->step;
}

/* Whether the global stage tries the turn th: every turn, unless the part
 * names the turns its wall directions allow (whole degrees modulo 180). */
static int turn_tried(const search *S, double th)
{
    double deg;
    long q;
    if (!S->turns)
        return 1;
    deg = fmod(th / BRKI_DEG, 180.0);
    if (deg < 0.0)
        deg += 180.0;
    q = (long)floor(deg + 0.5) % 180;
    return S->turns[q] != 0;
}

/* The pooled images and the rotated offsets. The top height H makes the
 * widest shift range (the level, plus the span of the rotated points - at
 * most the bounding-box diagonal - or the shift_range) some 6 top nodes
 * across; the padding E takes every point of every node inside the
 * images. */
static brk_status bnb_alloc(bnb *B, brk_ctx *ctx)
{
    const brki_sim *s = B->S->s;
    const brki_sim_level *lv = B->lv;
    size_t n = lv->n ? lv->n : 1;
    double span = sqrt((s->bx1 - s->bx0) * (s->bx1 - s->bx0) +
                       (s->by1 - s->by0) * (s->by1 - s->by0)) /
                      (double)lv->f + 3.0;
    long range_max = (long)(lv->w > lv->h ? lv->w : lv->h) + (long)span;
    if (B->shift_range > 0 && 2.0 * B->shift_range / lv->f + 2 < range_max)
        range_max = (long)(2.0 * B->shift_range / lv->f) + 2;
    B->H = 0;
    while (B->H < 7 && (range_max >> B->H) > 6)
        B->H++;
    B->E = (long)span + (1L << B->H) + 2;
    B->pw = lv->w + 2 * (size_t)B->E;
    B->ph = lv->h + 2 * (size_t)B->E;
    B->pool = brki_alloc_n(&ctx->alloc, B->pw * B->ph * (size_t)(B->H + 1),
                           sizeof *B->pool);
    B->ox = brki_alloc_n(&ctx->alloc, n, sizeof *B->ox);
    B->oy = brki_alloc_n(&ctx->alloc, n, sizeof *B->oy);
    B->off = brki_alloc_n(&ctx->alloc, n, sizeof *B->off);
    if (!B->pool || !B->ox || !B->oy || !B->off)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory (global stage)");
    return BRK_OK;
}

/* Frees what bnb_alloc made, and the thinned points when B->lv is thin
 * (they are not brki_sim_free's). */
static void bnb_free(bnb *B, brk_ctx *ctx, brki_sim_level *thin)
{
    if (B->lv == thin) {
        brki_free(&ctx->alloc, thin->px);
        brki_free(&ctx->alloc, thin->py);
        brki_free(&ctx->alloc, thin->pw);
    }
    brki_free(&ctx->alloc, B->pool);
    brki_free(&ctx->alloc, B->ox);
    brki_free(&ctx->alloc, B->oy);
    brki_free(&ctx->alloc, B->off);
}

/* The score of a pose that puts every point off R (search.none). */
static double no_overlap(const brki_sim_level *lv)
{
    double none = 0.0;
    size_t k;
    for (k = 0; k < lv->n; k++)
        none += (lv->pw ? lv->pw[k] : 1.0) * lv->vout;
    return none;
}

/* Appends a top node to *top (capacity *cap, doubled when full). */
static brk_status push_top(brk_ctx *ctx, topnode **top, size_t *ntop,
                           size_t *cap, const topnode *node)
{
    if (*ntop == *cap) {
        size_t nc = *cap ? 2 * *cap : 1024;
        topnode *nt = brki_realloc(&ctx->alloc, *top, nc * sizeof **top);
        if (!nt)
            return brki_error(ctx, BRK_E_NO_MEMORY, "brk_register_arw: out "
                              "of memory (global stage)");
        *top = nt;
        *cap = nc;
    }
    (*top)[(*ntop)++] = *node;
    return BRK_OK;
}

/* The top nodes (height H: every 2^H-th shift of the range) of every
 * rotation tried, with their bounds, into *top (*ntop of them; the caller
 * frees *top, also on failure). */
static brk_status top_nodes(bnb *B, brk_ctx *ctx, topnode **top,
                            size_t *ntop)
{
    size_t cap = 0;
    long k, i, j, d = 1L << B->H;
    for (k = 0; k < B->nrot; k++) {
        if (!turn_tried(B->S, bnb_angle(B, k)))
            continue;
        bnb_rotate(B, bnb_angle(B, k));
        if (!bnb_range(B, B->guess, B->shift_range))
            continue;
        for (j = B->r.jlo; j <= B->r.jhi; j += d)
            for (i = B->r.ilo; i <= B->r.ihi; i += d) {
                topnode node;
                brk_status st;
                node.k = (int)k;
                node.i = i;
                node.j = j;
                node.bound = bnb_bound(B, B->H, i, j);
                st = push_top(ctx, top, ntop, &cap, &node);
                if (st != BRK_OK)
                    return st;
            }
    }
    return BRK_OK;
}

/* The descents from the top nodes (sorted), best bound first, while a
 * bound can still enter the list and the budget lasts. They come in the
 * order of their bounds, so that rotations alternate: each rotation's
 * offsets are made once, on first use, and kept (when they fit in
 * BNB_KEEP_OFFSETS entries and their memory is there; else made again). */
static void descend_all(bnb *B, brk_ctx *ctx, const topnode *top,
                        size_t ntop)
{
    const brki_sim_level *lv = B->lv;
    ptrdiff_t *kept = NULL, *own_off = B->off;
    bnb_rot *kept_rng = NULL;
    size_t t;
    if ((size_t)B->nrot * lv->n <= BNB_KEEP_OFFSETS) {
        kept = brki_alloc_n(&ctx->alloc,
                            (size_t)B->nrot * (lv->n ? lv->n : 1),
                            sizeof *kept);
        kept_rng = brki_calloc(&ctx->alloc, (size_t)B->nrot,
                               sizeof *kept_rng);
    }
    for (t = 0; t < ntop && !B->stop; t++) {
        int tk = top[t].k;
        if (top[t].bound <= list_threshold(B->S))
            break;
        if (kept && kept_rng && kept_rng[tk].made) {
            B->r = kept_rng[tk];
            B->off = kept + (size_t)tk * lv->n;
        } else {
            B->off = own_off;
            bnb_rotate(B, bnb_angle(B, tk));
            bnb_range(B, B->guess, B->shift_range);
            if (kept && kept_rng) {
                kept_rng[tk] = B->r;
                kept_rng[tk].made = 1;
                memcpy(kept + (size_t)tk * lv->n, B->off,
                       lv->n * sizeof *kept);
            }
        }
        bnb_descend(B, B->H, top[t].i, top[t].j, top[t].bound);
    }
    B->off = own_off;
    brki_free(&ctx->alloc, kept);
    brki_free(&ctx->alloc, kept_rng);
}

/* Stage 1 on level g: the level's points (thinned to GLOBAL_POINTS), the
 * rotations about the guess, the pooled images; then the bounds of every
 * rotation's top nodes, and the descents from them. */
static brk_status global_stage(search *S, int g, const hyp *guess,
                               double angle_range, double shift_range,
                               double rot_blocks)
{
    brk_ctx *ctx = S->ctx;
    bnb B;
    topnode *top = NULL;
    size_t ntop = 0;
    brk_status st = BRK_OK;
    brki_sim_level thin;

    memset(&B, 0, sizeof B);
    B.S = S;
    B.lv = &S->s->lv[g];
    B.guess = guess;
    B.shift_range = shift_range;
    if (B.lv->n > GLOBAL_POINTS) {
        st = thin_points(ctx, B.lv, GLOBAL_POINTS, &thin);
        if (st != BRK_OK)
            return st;
        B.lv = &thin;
    }
    B.th0 = guess ? guess->th : 0.0;
    B.step = rotation_step(S->s, B.lv,
                           brki_param(ctx, BRKI_P_ANGLE_STEP) * BRKI_DEG,
                           rot_blocks);
    bnb_rotations(&B, angle_range);
    st = bnb_alloc(&B, ctx);
    if (st == BRK_OK) {
        bnb_pool(&B);
        S->none = no_overlap(B.lv);
        st = top_nodes(&B, ctx, &top, &ntop);
    }
    if (st == BRK_OK) {
        B.stop = 0; /* the top level always completes */
        if (ntop > 0) /* none when no rotation puts a point on R */
            qsort(top, ntop, sizeof *top, topnode_cmp);
        descend_all(&B, ctx, top, ntop);
    }
    brki_free(&ctx->alloc, top);
    bnb_free(&B, ctx, &thin);
    return st;
}

/* ---- stage 2: adaptive random walk ---------------------------------- */

/* Cholesky factor of a 3x3 SPD matrix (lower, row-major); 0 if not SPD. */
static int chol3(const double *A, double *L)
{
    int i, j, k;
    memset(L, 0, 9 * sizeof *L);
    for (i = 0; i < 3; i++)
        for (j = 0; j <= i; j++) {
            double sum = A[i * 3 + j];
            for (k = 0; k < j; k++)
                sum -= L[i * 3 + k] * L[j * 3 + k];
            if (i == j) {
                if (sum <= 0.0)
                    return 0;
                L[i * 3 + i] = sqrt(sum);
            } else {
                L[i * 3 + j] = sum / L[j * 3 + j];
            }
        }
    return 1;
}

typedef struct walk {
    double *steps; /* ring of the last `hist` accepted steps, 3 each */
    size_t hist, nsteps, head;
} walk;

static void arw_level(search *S, walk *W, int l, hyp *x, long iters)
{
    const brki_sim *s = S->s;
    double f = (double)s->lv[l].f;
    double base[3], cov[9], L[9];
    long it, fails = 0;
    double scale = 1.0;
    size_t k;
    base[0] = f / s->radius;
    base[1] = base[2] = f;
    clamp_range(S, x);
    x->score = eval_level(S, l, x);
    for (it = 0; it < iters && S->evals < S->max_evals; it++) {
        double z[3], d[3];
        hyp y;
        int a, b;
        /* covariance: second moment of accepted steps, floored */
        memset(cov, 0, sizeof cov);
        if (W->nsteps >= 3) {
            for (k = 0; k < W->nsteps; k++) {
                const double *st = W->steps + 3 * k;
                for (a = 0; a < 3; a++)
                    for (b = 0; b < 3; b++)
                        cov[a * 3 + b] += st[a] * st[b];
            }
            for (a = 0; a < 9; a++)
                cov[a] *= (2.38 * 2.38 / 3.0) / (double)W->nsteps;
        }
        for (a = 0; a < 3; a++)
            cov[a * 4] += 0.25 * base[a] * base[a];
        if (W->nsteps < 3)
            for (a = 0; a < 3; a++)
                cov[a * 4] += base[a] * base[a];
        for (a = 0; a < 9; a++)
            cov[a] *= scale * scale;
        if (!chol3(cov, L)) {
            memset(L, 0, sizeof L);
            for (a = 0; a < 3; a++)
                L[a * 4] = base[a] * scale;
        }
        for (a = 0; a < 3; a++)
            z[a] = brki_rng_normal(&S->rng);
        for (a = 0; a < 3; a++) {
            d[a] = 0.0;
            for (b = 0; b <= a; b++)
                d[a] += L[a * 3 + b] * z[b];
        }
        y = *x;
        y.th = x->th + d[0];
        y.ux = x->ux + d[1];
        y.uy = x->uy + d[2];
        clamp_range(S, &y);
        y.score = eval_level(S, l, &y);
        if (y.score >= x->score) {
            double *slot = W->steps + 3 * W->head;
            slot[0] = d[0];
            slot[1] = d[1];
            slot[2] = d[2];
            W->head = (W->head + 1) % W->hist;
            if (W->nsteps < W->hist)
                W->nsteps++;
            *x = y;
            fails = 0;
            if (scale < 1.0)
                scale *= 1.25;
        } else if (++fails >= 16) {
            scale *= 0.5;
            if (scale < 1.0 / 64.0)
                scale = 1.0 / 64.0;
            fails = 0;
        }
    }
    x->th = brki_wrap(x->th);
}

/* ---- stage 3: polish on Psi_1 ---------------------------------------- */

/* Points of each side in the last polish (interpolated Psi_1), at most:
 * 2000 place a map to about a tenth of a degree, and each evaluation
 * costs in proportion to them. */
#define POLISH_CAP 2000
/* Psi_1, interpolated, on thinned cells (at most about POLISH_CAP of
 * each). */
static double eval_thin(search *S, const hyp *h)
{
    brk_pose2 p;
    const brki_sim *s = S->s;
    size_t ms = (s->n0 + POLISH_CAP - 1) / POLISH_CAP;
    size_t rs = (s->nref + POLISH_CAP - 1) / POLISH_CAP;
    to_pose(s, h, &p);
    S->evals += 1.0;
    return brki_sim_eval_smooth(s, &p, ms ? ms : 1, rs ? rs : 1);
}

/* Compass search on (theta, u): the six moves of the current step, the
 * best improving one taken, the step halved when none improves. */
static void compass(search *S, hyp *x, double su, double su_min,
                    double (*f)(search *, const hyp *))
{
    double sth = su / S->s->radius;
    int last = -1; /* the move just taken at this step, -1 if none */
    clamp_range(S, x);
    x->score = f(S, x);
    while (su >= su_min && S->evals < S->max_evals) {
        hyp best = *x;
        int m, best_m = -1;
        for (m = 0; m < 6; m++) {
            hyp y = *x;
            double sg = (m & 1) ? -1.0 : 1.0;
            if (last >= 0 && m == (last ^ 1)) {
                /* the move back leads to the point just left, which scored
                 * below x: not evaluated, but counted as an evaluation, so
                 * that the budget (max_evaluations) stops the search after
                 * the same moves as when every move is scored */
                S->evals += 1.0;
                continue;
            }
            if (m < 2)
                y.th += sg * sth;
            else if (m < 4)
                y.ux += sg * su;
            else
                y.uy += sg * su;
            clamp_range(S, &y);
            y.score = f(S, &y);
            if (y.score > best.score) {
                best = y;
                best_m = m;
            }
        }
        if (best.score > x->score) {
            *x = best;
            last = best_m;
        } else {
            su *= 0.5;
            sth *= 0.5;
            last = -1;
        }
    }
}

static double eval_map_side(search *S, const hyp *h)
{
    return eval_level(S, 0, h);
}

/* Level 2 where there is one (blocks of 4 cells), for alternatives. */
static double eval_level1(search *S, const hyp *h)
{
    return eval_level(S, S->s->nlevels > 2 ? 2 : S->s->nlevels - 1, h);
}

/* Level 0: first the map-side DT score, then Psi_1 itself with both halves
 * of D_psi - the reference-to-map half is what centres a map on thick
 * walls, where every shift inside the wall scores the same map-side. */
static void polish(search *S, hyp *x, double su)
{
    compass(S, x, su, 0.25, eval_map_side);
    compass(S, x, 0.25, 1.0 / 8.0, eval_thin);
    x->th = brki_wrap(x->th);
    x->score = eval_full(S, x, NULL);
}

/* ---- entry points ----------------------------------------------------- */

static int choose_level(const brki_sim *s, int levels_param, int have,
                        int piece, int *lowered)
{
    double diag = sqrt((s->bx1 - s->bx0) * (s->bx1 - s->bx0) +
                       (s->by1 - s->by0) * (s->by1 - s->by0)) + 1.0;
    int g = 0;
    /* small maps can afford a finer global level */
    double span = s->n0 < SMALL_CELLS ? 1.5 * GLOBAL_SPAN : GLOBAL_SPAN;
    if (levels_param > 0) {
        g = levels_param - 1;
    } else {
        while (g + 1 < BRKI_SIM_MAX_LEVELS &&
               diag / (double)(1 << (g + 1)) >= span)
            g++;
    }
    if (levels_param <= 0 && g > GLOBAL_MAX_LEVEL)
        g = GLOBAL_MAX_LEVEL;
    if (g >= have)
        g = have - 1;
    if (levels_param <= 0) {
        double rdiag = sqrt((double)s->rw * (double)s->rw +
                            (double)s->rh * (double)s->rh);
        while (g > 1 && (piece || diag < DENSE_PART * rdiag) &&
               s->lv[g].wall_share > DENSE_SHARE) {
            g--;
            (*lowered)++;
        }
    }
    return g;
}

/* The bounding-box diagonal of the part's cells (plus one), which sets
 * the levels; BRK_E_EMPTY when no cell takes part. */
static brk_status part_diagonal(brk_ctx *ctx, const brk_grid *map,
                                const brki_map_part *part, double *diag)
{
    brki_cell_box b = {(size_t)-1, (size_t)-1, 0, 0};
    uint8_t *rowbuf = brki_malloc(&ctx->alloc, map->width + 1);
    size_t n;
    if (!rowbuf)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory");
    n = brki_map_part_box(map, part, rowbuf, &b);
    brki_free(&ctx->alloc, rowbuf);
    if (n == 0)
        return brki_error(ctx, BRK_E_EMPTY,
                          "brk_register_arw: the map has no occupied cell%s",
                          part->mask || part->cells ? " inside map_mask" : "");
    *diag = sqrt((double)(b.x1 - b.x0) * (double)(b.x1 - b.x0) +
                 (double)(b.y1 - b.y0) * (double)(b.y1 - b.y0)) + 1.0;
    return BRK_OK;
}

brk_status brk_register_arw_masked(brk_ctx *ctx, const brk_grid *reference,
                                   const uint8_t *ref_weight,
                                   const brk_grid *map,
                                   const uint8_t *map_mask,
                                   const brk_pose2 *initial,
                                   brk_registration **out)
{
    brki_map_part part = brki_map_part_mask(map_mask);
    brk_grid *ref_walls = NULL, *map_walls = NULL;
    brk_status st = BRK_OK;
    if (ctx) /* walls = 1: the grids as brk_grid_walls() reads them */
        st = brki_walls_of(ctx, &reference, &map, &ref_walls, &map_walls);
    if (st == BRK_OK)
        st = brki_register_arw_cached(ctx, reference, ref_weight, map, &part,
                                      initial, NULL, out);
    brk_grid_free(ref_walls);
    brk_grid_free(map_walls);
    return st;
}

/* The checks of brk_register_arw's arguments before any work: the grids
 * and out given, a finite initial pose, the same resolution. */
static brk_status check_args(brk_ctx *ctx, const brk_grid *reference,
                             const brk_grid *map, const brk_pose2 *initial,
                             brk_registration **out)
{
    if (!reference || !map || !out)
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_register_arw: %s is NULL",
                          !reference ? "reference" : !map ? "map" : "out");
    if (initial && (!isfinite(initial->theta) || !isfinite(initial->tx) ||
                    !isfinite(initial->ty)))
        return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                          "brk_register_arw: initial pose is not finite");
    if (initial) {
        /* A shift beyond a few reference extents plus the map's diagonal
         * puts no cell of the map near the reference: refused before any
         * conversion of it to a cell index can overflow. */
        double rw = (double)reference->width, rh = (double)reference->height;
        double mw = (double)map->width, mh = (double)map->height;
        double lim = 4.0 * (rw > rh ? rw : rh) + sqrt(mw * mw + mh * mh);
        if (fabs(initial->tx) > lim || fabs(initial->ty) > lim)
            return brki_error(ctx, BRK_E_INVALID_ARGUMENT,
                              "brk_register_arw: initial shift (%g, %g) "
                              "is farther than %g cells, where no cell of "
                              "the map can meet the reference",
                              initial->tx, initial->ty, lim);
    }
    return brki_check_resolutions(ctx, "brk_register_arw", reference, map);
}

/* Levels to prepare: the levels parameter, or (automatic) enough that the
 * map, diag cells across, spans fewer than GLOBAL_SPAN blocks on the
 * coarsest. */
static int pyramid_levels(brk_ctx *ctx, double diag)
{
    int levels = (int)brki_param(ctx, BRKI_P_LEVELS);
    if (levels <= 0) {
        levels = 1;
        while (levels < BRKI_SIM_MAX_LEVELS &&
               diag / (double)(1 << levels) >= GLOBAL_SPAN)
            levels++;
    }
    return levels;
}

/* The search on sim: context, budget and generator, and the level of the
 * global stage (choose_level), which it returns. */
static int search_start(search *S, brk_ctx *ctx, brki_sim *sim,
                        const brki_map_part *part, int *lowered)
{
    int g;
    memset(S, 0, sizeof *S);
    S->ctx = ctx;
    S->s = sim;
    S->turns = part->turns;
    S->max_evals = brki_param(ctx, BRKI_P_MAX_EVALUATIONS);
    brki_rng_seed(&S->rng, ctx->seed, BRKI_RNG_STREAM);
    g = choose_level(sim, (int)brki_param(ctx, BRKI_P_LEVELS), sim->nlevels,
                     part->piece, lowered);
    brki_log(ctx, BRK_LOG_DEBUG,
             "register: %zu cells, global level %d (blocks of %d cells)%s",
             sim->n0, g, 1 << g,
             *lowered ? ", taken finer for a dense reference" : "");
    return g;
}

/* The walks of stages 2 and 3 and what they leave: the hypotheses they
 * carry (then the results), the alternatives the beam lets go, with the
 * block side of the level each reached. */
typedef struct beam {
    int nwalks;      /* walks started (walks[] holds that many)           */
    size_t hist;     /* arw_history                                       */
    size_t K;        /* room in res and drop, and the global stage's list */
    walk *walks;
    hyp *res;
    size_t nres;
    hyp *drop;
    double *drop_f;
    size_t ndrop;
} beam;

/* The walks to start - arw_restarts; small maps (a part of a map, through
 * map_mask) are cheap and ambiguous: up to four times as many, as many as
 * a map of SMALL_CELLS cells would cost - and K, the distinct hypotheses
 * kept: the hypotheses parameter, at least the walks and 2. Makes the
 * search's list and the beam's arrays. */
static brk_status beam_alloc(search *S, beam *bm)
{
    brk_ctx *ctx = S->ctx;
    size_t n0 = S->s->n0;
    memset(bm, 0, sizeof *bm);
    bm->K = (size_t)brki_param(ctx, BRKI_P_HYPOTHESES);
    bm->nwalks = (int)brki_param(ctx, BRKI_P_ARW_RESTARTS);
    if (n0 < SMALL_CELLS) {
        double more = (double)SMALL_CELLS / (double)n0;
        bm->nwalks = (int)((double)bm->nwalks * (more < 4.0 ? more : 4.0));
    }
    if ((size_t)bm->nwalks > bm->K)
        bm->K = (size_t)bm->nwalks;
    if (bm->K < 2)
        bm->K = 2;
    bm->hist = (size_t)brki_param(ctx, BRKI_P_ARW_HISTORY);
    S->cap = bm->K;
    S->list = brki_alloc_n(&ctx->alloc, bm->K, sizeof *S->list);
    bm->res = brki_alloc_n(&ctx->alloc, bm->K, sizeof *bm->res);
    bm->drop = brki_alloc_n(&ctx->alloc, bm->K, sizeof *bm->drop);
    bm->drop_f = brki_alloc_n(&ctx->alloc, bm->K, sizeof *bm->drop_f);
    if (!S->list || !bm->res || !bm->drop || !bm->drop_f)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory");
    return BRK_OK;
}

static void beam_free(brk_ctx *ctx, beam *bm)
{
    int w;
    if (bm->walks)
        for (w = 0; w < bm->nwalks; w++)
            brki_free(&ctx->alloc, bm->walks[w].steps);
    brki_free(&ctx->alloc, bm->walks);
    brki_free(&ctx->alloc, bm->res);
    brki_free(&ctx->alloc, bm->drop);
    brki_free(&ctx->alloc, bm->drop_f);
}

/* Stage 1 about the guess (initial, or the identity), in the part's
 * angle_range and shift_range, or the parameters': global_stage, then the
 * guess itself as a hypothesis when there is one. */
static brk_status stage_global(search *S, int g, const brki_map_part *part,
                               const brk_pose2 *initial, int lowered)
{
    brk_ctx *ctx = S->ctx;
    double ar = part->angle_range > 0.0 ? part->angle_range
                                        : brki_param(ctx, BRKI_P_ANGLE_RANGE);
    double sr = part->shift_range > 0.0 ? part->shift_range
                                        : brki_param(ctx, BRKI_P_SHIFT_RANGE);
    brk_pose2 p0 = {0.0, 0.0, 0.0};
    hyp guess;
    brk_status st;
    if (initial)
        p0 = *initial;
    from_pose(S->s, &p0, &guess);
    S->ar = ar >= 180.0 ? BRKI_PI : ar * BRKI_DEG;
    S->sr = sr;
    S->guess = guess;
    S->same_th = 6.0 * BRKI_DEG;
    S->same_u = 2.0 * S->s->lv[g].f + 2.0;
    st = global_stage(S, g, &guess, ar, sr,
                      lowered ? ctx->tuning.reg.dense_rot : 1.0);
    if (st != BRK_OK || !initial)
        return st;
    guess.score = eval_level(S, g, &guess);
    list_insert(S, &guess);
    return BRK_OK;
}

/* A walk from each of the best hypotheses of the list, as many as were
 * asked for and the list holds. */
static brk_status beam_start(search *S, beam *bm)
{
    brk_ctx *ctx = S->ctx;
    int w;
    if ((size_t)bm->nwalks > S->nlist)
        bm->nwalks = (int)S->nlist;
    bm->walks = brki_calloc(&ctx->alloc,
                            (size_t)(bm->nwalks ? bm->nwalks : 1),
                            sizeof *bm->walks);
    if (!bm->walks)
        return brki_error(ctx, BRK_E_NO_MEMORY,
                          "brk_register_arw: out of memory");
    for (w = 0; w < bm->nwalks; w++) {
        bm->walks[w].hist = bm->hist;
        bm->walks[w].steps = brki_alloc_n(&ctx->alloc, bm->hist,
                                          3 * sizeof *bm->walks[w].steps);
        if (!bm->walks[w].steps)
            return brki_error(ctx, BRK_E_NO_MEMORY,
                              "brk_register_arw: out of memory");
        bm->res[w] = S->list[w];
    }
    bm->nres = (size_t)bm->nwalks;
    return BRK_OK;
}

/* Sorts the n hypotheses best first (stable), and the walks, when not
 * NULL, along with them. */
static void rank_by_score(hyp *res, walk *walks, size_t n)
{
    size_t i, j;
    for (i = 1; i < n; i++)
        for (j = i; j > 0 && res[j].score > res[j - 1].score; j--) {
            hyp th = res[j];
            res[j] = res[j - 1];
            res[j - 1] = th;
            if (walks) {
                walk tw = walks[j];
                walks[j] = walks[j - 1];
                walks[j - 1] = tw;
            }
        }
}

/* Drops the hypotheses that are near duplicates (same_hyp) of one before
 * them, keeping the order; returns how many remain. The walks, when not
 * NULL, follow, and those dropped move behind (still to be freed). */
static size_t drop_duplicates(const search *S, hyp *res, walk *walks,
                              size_t n)
{
    size_t i, j, k;
    for (i = 0, j = 0; i < n; i++) {
        int dup = 0;
        for (k = 0; k < j && !dup; k++)
            dup = same_hyp(S, &res[k], &res[i]);
        if (dup)
            continue;
        res[j] = res[i];
        if (walks) {
            walk tw = walks[j];
            walks[j] = walks[i];
            walks[i] = tw;
        }
        j++;
    }
    return j;
}

/* After a level of block side f the better half of the (ranked) walks
 * goes on, at least KEEP_WALKS; those that stop stay alternatives. */
static void beam_halve(beam *bm, int f)
{
    size_t i, keep;
    if (bm->nres <= KEEP_WALKS)
        return;
    keep = (bm->nres + 1) / 2 > KEEP_WALKS ? (bm->nres + 1) / 2 : KEEP_WALKS;
    for (i = keep; i < bm->nres; i++)
        if (bm->ndrop < bm->K) {
            bm->drop[bm->ndrop] = bm->res[i];
            bm->drop_f[bm->ndrop] = (double)f;
            bm->ndrop++;
        }
    bm->nres = keep;
}

/* Stage 2: the beam through levels g-1 .. 1 (level 0 when g is 1). On each
 * level every walk runs (its steps then halved, for a level of half the
 * block side), with fewer iterations level by level; then the walks are
 * ranked, near duplicates of a better one go, and the beam is halved. */
static void beam_descend(search *S, beam *bm, int g)
{
    long iters = (long)brki_param(S->ctx, BRKI_P_ARW_ITERATIONS);
    int l, first = g - 1 >= 1 ? g - 1 : 0;
    size_t i, k;
    for (l = first; l >= 0; l--) {
        if (l == 0 && first != 0)
            break;
        for (i = 0; i < bm->nres; i++) {
            walk *W = &bm->walks[i];
            arw_level(S, W, l, &bm->res[i], iters);
            for (k = 0; k < 3 * W->nsteps; k++)
                W->steps[k] *= 0.5;
        }
        iters = iters / 2 > 40 ? iters / 2 : 40;
        rank_by_score(bm->res, bm->walks, bm->nres);
        S->same_th = 3.0 * BRKI_DEG;
        S->same_u = 2.0 * S->s->lv[l].f + 2.0;
        bm->nres = drop_duplicates(S, bm->res, bm->walks, bm->nres);
        beam_halve(bm, S->s->lv[l].f);
    }
}

/* Sorts the alternatives: those that went furthest (smallest block)
 * first, then by score (stable). */
static void rank_alternatives(hyp *drop, double *drop_f, size_t n)
{
    size_t i, j;
    for (i = 1; i < n; i++)
        for (j = i; j > 0 && (drop_f[j] < drop_f[j - 1] ||
                              (drop_f[j] == drop_f[j - 1] &&
                               drop[j].score > drop[j - 1].score));
             j--) {
            hyp th = drop[j];
            double tf = drop_f[j];
            drop[j] = drop[j - 1];
            drop_f[j] = drop_f[j - 1];
            drop[j - 1] = th;
            drop_f[j - 1] = tf;
        }
}

/* Stage 3: the full polish of the walks that went to the end; the
 * alternatives, best first, get the map-side polish only and fill the list
 * up to K and nhyp_max. Then everything is ranked by Psi_1 and near
 * duplicates merge. */
static void beam_finish(search *S, beam *bm, size_t nhyp_max)
{
    size_t i;
    for (i = 0; i < bm->nres; i++) {
        polish(S, &bm->res[i], 1.0);
        bm->res[i].polished = 1;
    }
    rank_alternatives(bm->drop, bm->drop_f, bm->ndrop);
    for (i = 0; i < bm->ndrop && bm->nres < bm->K && bm->nres < nhyp_max;
         i++) {
        hyp x = bm->drop[i];
        compass(S, &x, bm->drop_f[i], 1.0, eval_level1);
        x.th = brki_wrap(x.th);
        x.score = eval_full(S, &x, NULL);
        bm->res[bm->nres++] = x;
    }
    rank_by_score(bm->res, NULL, bm->nres);
    S->same_th = 2.0 * BRKI_DEG;
    S->same_u = 3.0;
    bm->nres = drop_duplicates(S, bm->res, NULL, bm->nres);
}

/* The confidence of the best hypothesis (terms best; res[1], when there
 * is one, the next distinct): inliers above chance, times the margin over
 * the next hypothesis (see brk_register_arw(3)), *margin that margin. */
static double confidence(const brki_sim *sim, const brki_sim_terms *best,
                         const hyp *res, size_t nres, double *margin)
{
    double s_none = -(double)sim->n0 * sim->dist_max;
    double s2 = nres > 1 ? res[1].score : s_none, m, q;
    m = best->score > s_none ? (best->score - s2) / (best->score - s_none)
                             : 0.0;
    if (m < 0) m = 0;
    if (m > 1) m = 1;
    q = sim->chance_inlier < 1.0
            ? (best->inlier - sim->chance_inlier) / (1.0 - sim->chance_inlier)
            : 0.0;
    if (q < 0) q = 0;
    if (q > 1) q = 1;
    *margin = m;
    return q * (m >= 0.25 ? 1.0 : m / 0.25);
}

/* Accepted, or why not: the overlap below min_overlap, or the confidence
 * below min_confidence. BRK_E_REJECTED when not. */
static brk_status verdict(brk_ctx *ctx, brk_registration *reg,
                          const brki_sim_terms *best, double conf,
                          double margin, double chance_inlier)
{
    double min_conf = brki_param(ctx, BRKI_P_MIN_CONFIDENCE);
    double min_ov = brki_param(ctx, BRKI_P_MIN_OVERLAP);
    reg->accepted = 1;
    if (best->overlap < min_ov) {
        reg->accepted = 0;
        snprintf(reg->reason, sizeof reg->reason,
                 "overlap %.3f is below min_overlap %.3f", best->overlap,
                 min_ov);
    } else if (conf < min_conf) {
        reg->accepted = 0;
        snprintf(reg->reason, sizeof reg->reason,
                 "confidence %.3f is below min_confidence %.3f (inlier "
                 "fraction %.3f against %.3f by chance, margin %.3f over "
                 "the next hypothesis)",
                 conf, min_conf, best->inlier, chance_inlier, margin);
    }
    if (!reg->accepted)
        return brki_error(ctx, BRK_E_REJECTED,
                          "brk_register_arw: rejected: %s", reg->reason);
    return BRK_OK;
}

/* The result of the nres ranked hypotheses: the best's pose and Psi_1
 * parts, the hypotheses (at most the hypotheses parameter), confidence
 * and verdict. *out is set also when the registration is rejected. */
static brk_status make_result(search *S, const hyp *res, size_t nres,
                              brk_registration **out)
{
    brk_ctx *ctx = S->ctx;
    const brki_sim *sim = S->s;
    brk_registration *reg;
    brki_sim_terms best;
    double margin, conf;
    size_t i, nmax = (size_t)brki_param(ctx, BRKI_P_HYPOTHESES);
    brk_status st = brki_registration_new(ctx, nres, &reg);
    if (st != BRK_OK)
        return st;
    eval_full(S, &res[0], &best);
    to_pose(sim, &res[0], &reg->pose);
    for (i = 0; i < nres && i < nmax; i++) {
        to_pose(sim, &res[i], &reg->hyp[i].pose);
        reg->hyp[i].score = res[i].score;
        reg->hyp[i].polished = res[i].polished;
    }
    reg->nhyp = i;
    conf = confidence(sim, &best, res, nres, &margin);
    reg->values[BRK_REG_SCORE] = best.score;
    reg->values[BRK_REG_D_PSI] = best.d_psi;
    reg->values[BRK_REG_AGREE] = best.agr;
    reg->values[BRK_REG_DISAGREE] = best.dis;
    reg->values[BRK_REG_OVERLAP] = best.overlap;
    reg->values[BRK_REG_CONFIDENCE] = conf;
    reg->values[BRK_REG_EVALUATIONS] = S->evals;
    reg->values[BRK_REG_MAP_CELLS] = (double)sim->n0;
    reg->values[BRK_REG_INLIER_FRACTION] = best.inlier;
    reg->values[BRK_REG_SCALE] = 1.0; /* register_scaled sets its own */
    st = verdict(ctx, reg, &best, conf, margin, sim->chance_inlier);
    *out = reg;
    return st;
}

brk_status brki_register_arw_cached(brk_ctx *ctx, const brk_grid *reference,
                                    const uint8_t *ref_weight,
                                    const brk_grid *map,
                                    const brki_map_part *part,
                                    const brk_pose2 *initial,
                                    brki_sim_cache *cache,
                                    brk_registration **out)
{
    brki_sim sim;
    search S;
    beam bm;
    brk_status st;
    double diag = 0.0;
    int g, lowered = 0;

    if (out)
        *out = NULL;
    if (!ctx)
        return BRK_E_INVALID_ARGUMENT;
    st = check_args(ctx, reference, map, initial, out);
    if (st != BRK_OK)
        return st;
    st = part_diagonal(ctx, map, part, &diag);
    if (st != BRK_OK)
        return st;
    st = brki_sim_init_cached(ctx, &sim, cache, reference, ref_weight, map,
                              part, pyramid_levels(ctx, diag));
    if (st != BRK_OK)
        return st;
    g = search_start(&S, ctx, &sim, part, &lowered);
    st = beam_alloc(&S, &bm);
    if (st == BRK_OK)
        st = stage_global(&S, g, part, initial, lowered);
    if (st == BRK_OK)
        st = beam_start(&S, &bm);
    if (st == BRK_OK) {
        beam_descend(&S, &bm, g);
        beam_finish(&S, &bm, (size_t)brki_param(ctx, BRKI_P_HYPOTHESES));
        st = bm.nres ? make_result(&S, bm.res, bm.nres, out)
                     : brki_error(ctx, BRK_E_INTERNAL, "brk_register_arw: "
                                  "the search found no hypothesis");
    }
    beam_free(ctx, &bm);
    brki_free(&ctx->alloc, S.list);
    brki_sim_free(&sim);
    return st;
}

/* scale_range > 0: the map's scale s (scale.c), then the registration of
 * the map resampled by s; the pose is under the scale (x' = s R x + t on
 * the map's cells) and BRK_REG_SCALE holds s. */
static brk_status register_scaled(brk_ctx *ctx, const brk_grid *reference,
                                  const brk_grid *map,
                                  const brk_pose2 *initial, double range,
                                  brk_registration **out)
{
    brki_map_part part = brki_map_part_mask(NULL);
    brk_grid *ref_walls = NULL, *map_walls = NULL, *ms = NULL;
    double s = 1.0;
    brk_status st = check_args(ctx, reference, map, initial, out);
    if (st == BRK_OK)
        st = brki_walls_of(ctx, &reference, &map, &ref_walls, &map_walls);
    if (st == BRK_OK && brk_grid_count(map, BRK_CELL_OCCUPIED) == 0)
        st = brki_error(ctx, BRK_E_EMPTY,
                        "brk_register_arw: the map has no occupied cell");
    if (st == BRK_OK)
        st = brki_scale_estimate(ctx, reference, map, range, &s);
    if (st == BRK_OK)
        st = brki_grid_scaled(ctx, map, s, &ms);
    if (st == BRK_OK) {
        ms->resolution = 0.0; /* taken to be at R's resolution */
        st = brki_register_arw_cached(ctx, reference, NULL, ms, &part,
                                      initial, NULL, out);
    }
    if (*out)
        (*out)->values[BRK_REG_SCALE] = s;
    brk_grid_free(ms);
    brk_grid_free(ref_walls);
    brk_grid_free(map_walls);
    return st;
}

brk_status brk_register_arw(brk_ctx *ctx, const brk_grid *reference,
                            const brk_grid *map, const brk_pose2 *initial,
                            brk_registration **out)
{
    if (ctx && out && brki_param(ctx, BRKI_P_SCALE_RANGE) > 0.0) {
        *out = NULL;
        return register_scaled(ctx, reference, map, initial,
                               brki_param(ctx, BRKI_P_SCALE_RANGE), out);
    }
    return brk_register_arw_masked(ctx, reference, NULL, map, NULL, initial,
                                   out);
}
