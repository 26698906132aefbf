/*
 * analysis.h - the run state of one brk_analyze() call, shared by its
 * stages:
 *
 *   analyze.c  the entry: checks, the loop of rounds, the passes after it
 *   round.c    one round: the candidate poses (kept ones, T as a whole,
 *              windows) and the choice of the region that becomes, or
 *              joins, a partition
 *   windows.c  windows of T: where to look when T as a whole registers
 *              badly, and which of a window's cells and turns to register
 *   merge.c    the passes after the rounds: partitions that are one piece
 *              (aliases, a pose placed again, pieces found twice)
 *   split.c    partitions turned a little apart: one piece or two
 *   mask.c     masking (mask.h), the stage all of them stand on
 *
 * In the paper's terms (Algorithm 1): T is the remaining map, the occupied
 * map cells no partition has taken yet; a round registers (part of) T
 * against R, masks the largest consistent region, and that region leaves
 * T as a partition L_k. Not installed.
 */
#ifndef BRK_ANALYSIS_H
#define BRK_ANALYSIS_H

#include "brk_internal.h"
#include "mask.h"
#include "registration.h"
#include "report.h"
#include "similarity.h"

/* Poses kept from earlier rounds, at most. */
#define BRKI_MAX_PENDING 16

/* A pose that a registration proposed (one of its ranked hypotheses) and
 * that grew a region of the minimum size, kept for the rounds after: one
 * registration of T often lays several partitions onto R at once, in its
 * different hypotheses, and only one of them is taken per round. */
typedef struct brki_pending {
    brk_pose2 pose;
    double score, confidence;
    int rejected;
    size_t len; /* region when last grown */
} brki_pending;

/* A region taken, to be explained in win_weight when a window needs it:
 * cells xcells[off .. off + len) under pose. */
typedef struct brki_explained {
    size_t off, len;
    brk_pose2 pose;
} brki_explained;

/* Where windows of T are seeded (windows.c): counts over blocks of the
 * map. */
typedef struct brki_seeder {
    size_t bw, bh;
    uint32_t *count;  /* cells of T per block                        */
    uint32_t *taken;  /* cells of partitions found so far, per block */
    uint8_t *used;    /* blocks inside windows tried this round      */
    uint32_t *v;      /* cells of T over those of partitions, in the 3 x 3
                         blocks around each (0 when fewer)           */
    uint32_t *taken3; /* scratch: taken over the 3 x 3 blocks        */
} brki_seeder;

typedef struct brki_analysis {
    brk_ctx *ctx;
    const brki_tuning *tune;
    const brk_grid *reference, *map;
    brki_masker *mk;
    brk_report *rep;
    brki_sim_cache cache; /* the reference side of the registrations */
    const uint32_t *occ;  /* the occupied map cells (the masker's)    */
    size_t n_occ;
    size_t min_cells;     /* the minimum partition size               */
    size_t take_min;      /* the region a round needs                 */
    size_t remaining;     /* cells of T                               */
    size_t max_parts, max_rounds;
    /* Reference weights of the registrations: explained cells weighted
     * by explained_weight (ew; ref_weight NULL: every weight 255), and
     * for the last-resort window lower still (win_weight, made when
     * first needed from the regions in xcells / xr) */
    uint8_t ew;
    uint8_t *ref_weight, *win_weight;
    uint32_t *xcells;
    brki_explained *xr;
    size_t nx, nxr;
    /* scratch of n_occ cells each: a region being grown, the best one
     * of the round, and the cells to register */
    uint32_t *region, *best_region, *cells;
    brki_seeder sd;
    uint8_t sig[180]; /* R's wall directions (brki_window_turns) */
    int turns;        /* how many; 0: windows keep all their cells */
    brk_pose2 *poses; /* room for max_parts poses                 */
    uint8_t *tent;    /* partitions whose first region was under the
                         minimum size                             */
    uint64_t *near_bits; /* brki_mask_near() of each partition, for the
                            passes after the rounds                */
    const uint64_t **near;
    brki_pending pend[BRKI_MAX_PENDING];
    size_t npend;
    int t_short;       /* a registration of T as a whole fell short (no
                          region worth taking, or rejected), or T is too
                          large for one: later rounds start with windows */
    size_t dropped_at; /* partitions at the last brki_drop_left_behind */
    double t_start, reg_time;
    size_t reg_calls;
    /* the significance test's scratch (significance.c), made when first
     * needed: a byte per map cell, cell lists, R's wall cells */
    uint8_t *sig_seen;
    uint32_t *sig_cells, *sig_rwall;
    size_t sig_nr;
    size_t failed_in_row; /* new partitions that failed the test, in a row */
} brki_analysis;

/* The best region of one round over its registrations. */
typedef struct brki_round {
    size_t best_len;     /* in an->best_region */
    brk_pose2 best_pose;
    double best_score, confidence;
    int best_rejected;   /* it came from a rejected registration */
    size_t agreeing;     /* registrations whose region of `enough` cells
                            or more lies at the best pose */
    size_t enough;       /* a region worth taking, this round */
    size_t windows;      /* windows registered */
    size_t registrations; /* of T as a whole (0, 1 or 2) */
    brki_pending seen[2 * BRKI_MAX_PENDING]; /* this round's proposals */
    size_t nseen;
} brki_round;

/* The index of cell c among the n ascending cells, or n (a binary
 * search). */
static inline size_t brki_find_cell(const uint32_t *cells, size_t n,
                                    uint32_t c)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (cells[mid] < c)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < n && cells[lo] == c ? lo : n;
}

/* ---- round.c ------------------------------------------------------------ */

/* Round round_no: searches for the largest consistent region and takes it
 * into a partition. *more is 0 when the round found no region worth
 * taking: the loop ends. */
brk_status brki_round_run(brki_analysis *an, size_t round_no, int *more);

/* Registers the n map cells `cells` against R (weights: NULL, or one byte
 * per reference cell; turns: 180 flags or NULL for all; piece: a part of
 * the map, not T as a whole). */
brk_status brki_register_cells(brki_analysis *an, const uint8_t *weight,
                               const uint32_t *cells, size_t n,
                               const uint8_t *turns, int piece,
                               brk_registration **reg);

/* Registers the ncells cells of an->cells and grows, over all of T, the
 * region of each ranked hypothesis; the largest becomes the round's best
 * (see round.c for which region beats which). */
brk_status brki_round_try(brki_analysis *an, brki_round *at,
                          const uint8_t *weight, size_t ncells,
                          const uint8_t *turns, int piece);

/* Whether the round's best region needs no more windows. */
int brki_round_settled(const brki_analysis *an, const brki_round *at);

/* ---- windows.c ---------------------------------------------------------- */

brk_status brki_seeder_init(brk_ctx *ctx, brki_seeder *sd, size_t width,
                            size_t height, size_t block);
void brki_seeder_free(brk_ctx *ctx, brki_seeder *sd);

/* The next window of T (first: the first of this round) into an->cells;
 * 0 when no window is left that would differ from T as a whole. */
int brki_window_next(brki_analysis *an, int first, size_t *n);

/* Registers the window of n cells in an->cells (brki_window_next) with the
 * reference weights `weight`, and counts it. */
brk_status brki_window_try(brki_analysis *an, brki_round *at,
                           const uint8_t *weight, size_t n);

/* Windows one after the other while the round's best region is under
 * at->enough cells or is not settled, up to max_windows. */
brk_status brki_windows_try(brki_analysis *an, brki_round *at);

/* The directions R's walls run in: sig[d] = 1 (d = 0..179 degrees) where
 * many occupied reference cells (rhist: brki_mask_ref_directions) have a
 * wall direction within dir_half degrees of d. Returns how many degrees
 * are marked, or 0 with none marked when they are more than dir_sig_max:
 * walls in that many directions do not tell partitions apart. */
int brki_window_turns(const brki_tune_windows *tw, const size_t *rhist,
                      uint8_t *sig);

/* Of the n cells of a window of T (row-major indices), keeps those whose
 * wall direction, under the one turn that lays the most of them onto a
 * direction of sig, lies on one, and those without a direction; returns
 * how many are kept (in order, at the front of cells). Where partitions
 * overlap on the map their walls run in different directions, so the
 * window then holds mostly one partition. All are kept when fewer than
 * min_cells would be. turns, when not NULL, gets 180 flags for the
 * registration (brki_map_part): the turns within turn_margin degrees of
 * one that lays at least turn_keep times as many cells onto sig as the
 * best, for a window of turn_min_cells or more that was filtered; every
 * turn else. */
size_t brki_window_one_turn(const brki_tune_windows *tw,
                            const brki_masker *mk, const uint8_t *sig,
                            uint32_t *cells, size_t n, size_t min_cells,
                            uint8_t *turns);

/* The cells that earlier rounds left behind around their regions leave T
 * (brki_mask_take): those the final labelling (brki_mask_resolve) would
 * give to one of the partitions found so far, by distance to R under its
 * pose, reached from its cells. Their labels stay BRKI_LABEL_REMAINING,
 * and the final labelling gives them out. Lists those that were still in
 * T into an->cells and sets *n. Where the last partitions overlap others
 * on the map, such cells are most of T, and every window mixes them in. */
brk_status brki_drop_left_behind(brki_analysis *an, size_t *n);

/* ---- merge.c ------------------------------------------------------------ */

/* Pairs of small partitions that are two aliases of one pose become one
 * partition. */
brk_status brki_merge_aliases(brki_analysis *an);
/* Small partitions of unsure registrations placed again from their own
 * cells. */
brk_status brki_recheck_poses(brki_analysis *an);
/* Partitions whose cells mostly lie on R under another's pose as well are
 * one piece (an->near: each partition's brki_mask_near() bits). */
brk_status brki_merge_alike(brki_analysis *an);

/* ---- significance.c ----------------------------------------------------- */

/* Tests every partition against chance (conflicts around it under its
 * pose, agreement at chance poses); those that fail are rejected, their
 * cells unassigned. */
brk_status brki_significance(brki_analysis *an);
/* The same test of partition i alone, on the labels as they are; *pass
 * gets its outcome, nothing is rejected. */
brk_status brki_significance_one(brki_analysis *an, size_t i, int *pass);
void brki_significance_free(brki_analysis *an);

/* ---- split.c ------------------------------------------------------------ */

/* Partitions i and j of the report, about to be merged as one piece: when
 * they are turned less than split.deg apart and are two pieces side by
 * side, they take the two pieces' poses and cells (the larger piece the
 * place found first), an->near[i] and an->near[j] follow, and *split is
 * set. */
brk_status brki_split_pair(brki_analysis *an, size_t i, size_t j,
                           int *split);
/* Partition i after the final labelling: when it holds a second piece
 * turned a little from its own, that piece becomes a new partition, the
 * last, and *added is set; not when another partition's pose (an->near[o],
 * o < n_near) lays half of the piece onto R. */
brk_status brki_split_off(brki_analysis *an, size_t i, size_t n_near,
                          int *added);

#endif
