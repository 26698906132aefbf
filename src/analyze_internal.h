/*
 * analyze_internal.h - internals of the brokenness analysis, shared by
 * analyze.c (the loop of Algorithm 1), mask.c (masking by region growing)
 * and report.c (the brk_report object). Not installed.
 */
#ifndef BRK_ANALYZE_INTERNAL_H
#define BRK_ANALYZE_INTERNAL_H

#include "brk_internal.h"

/* ---- report ------------------------------------------------------------ */

typedef struct brki_report_part {
    brk_pose2 pose;    /* absolute: map cells -> reference cells */
    size_t cells;      /* #L_i after the final labelling          */
    double score;      /* Psi of the registration that found it  */
    double confidence;
} brki_report_part;

typedef struct brki_report_round {
    double score, region_cells, time, confidence, accepted;
} brki_report_round;

struct brk_report {
    brk_allocator alloc;
    size_t width, height;      /* the map's size                       */
    /* The labels of the occupied cells only: every other cell is 0, and a
     * map is mostly other cells (a width * height image of them was most
     * of the memory a large analysis touched first) */
    size_t n_cells;
    uint32_t *cells;           /* the occupied cells, row-major indices
                                  ascending (brki_masker_occupied)       */
    uint16_t *labels;          /* n_cells: the label of each            */
    size_t n_parts, cap_parts;
    brki_report_part *parts;
    size_t n_rounds, cap_rounds;
    brki_report_round *rounds;
    size_t occupied;           /* #L^M                                 */
    size_t unassigned;         /* occupied cells in no partition       */
    double time;               /* seconds, whole run                   */
    uint64_t seed;
    double resolution;         /* the map's, 0 if unknown              */
};

/* An empty report for a width x height map whose n occupied cells are
 * cells (copied; labels all zero). */
brk_status brki_report_new(brk_ctx *ctx, size_t width, size_t height,
                           const uint32_t *cells, size_t n,
                           brk_report **out);
/* Appends a partition / a round; BRK_E_NO_MEMORY on failure. */
brk_status brki_report_add_part(brk_ctx *ctx, brk_report *r,
                                const brki_report_part *part);
brk_status brki_report_add_round(brk_ctx *ctx, brk_report *r,
                                 const brki_report_round *round);

/* ---- masking ------------------------------------------------------------ */

/* Bit k of a bit set of 64-bit words (bit k % 64 of word k / 64). */
static inline int brki_bit(const uint64_t *bits, size_t k)
{
    return (int)((bits[k / 64] >> (k % 64)) & 1u);
}
static inline void brki_bit_set(uint64_t *bits, size_t k)
{
    bits[k / 64] |= (uint64_t)1 << (k % 64);
}

/* Label value of an occupied map cell that is still in T (unexplained). */
#define BRKI_LABEL_REMAINING ((uint16_t)BRK_LABEL_UNASSIGNED)

typedef struct brki_masker brki_masker;

/* Precomputes what masking needs: the reference's truncated L1 distance
 * field and the wall direction of its nearest occupied cell, the map's
 * local wall directions, both maps' cell spacing, and from them the
 * tolerances (mask_dist <= 0: automatic). */
brk_status brki_masker_new(brk_ctx *ctx, const brk_grid *reference,
                           const brk_grid *map, double mask_dist,
                           double direction_tol_deg, brki_masker **out);
void brki_masker_free(brki_masker *m);

/* The occupied map cells (row-major indices, raster order). */
size_t brki_masker_occupied(const brki_masker *m, const uint32_t **cells);
/* Their columns and rows, in the same order. */
void brki_masker_coords(const brki_masker *m, const uint32_t **x,
                        const uint32_t **y);
/* The index in brki_masker_occupied() of the map cell `cell`, or
 * (size_t)-1 when it is not an occupied cell (a search in its row). */
size_t brki_masker_index(const brki_masker *m, size_t cell);
/* The tolerances in use: L1 distance to R (cells) and the gap region
 * growing bridges (Chebyshev, cells); the measured median spacings. */
int brki_masker_dist_tol(const brki_masker *m);
int brki_masker_gap(const brki_masker *m);
double brki_masker_spacing(const brki_masker *m, int of_reference);
/* The wall direction of map cell `cell` (row-major index) in whole degrees
 * 0..179, 255 where there is none (not occupied, or no clear direction);
 * a binary search over the occupied cells. */
unsigned brki_masker_direction(const brki_masker *m, size_t cell);
/* The same for every occupied cell, in the order of
 * brki_masker_occupied(). */
const uint8_t *brki_masker_directions(const brki_masker *m);
/* How many occupied reference cells have each wall direction 0..179
 * (180 counts). */
const size_t *brki_masker_ref_directions(const brki_masker *m);

/* T, the cells not yet in a partition: every occupied cell of the map at
 * first; brki_mask_take() removes the given cells (row-major indices of
 * occupied cells; others are ignored). The masker keeps T itself, one
 * byte for each occupied cell in order, so that growing reads it in
 * sequence instead of a label per map cell. */
void brki_mask_take(brki_masker *m, const uint32_t *cells, size_t n);
/* T as the masker keeps it: n_occ bytes, in the order of the cells of
 * brki_masker_occupied(), 1 for a cell of T. */
const uint8_t *brki_masker_in_t(const brki_masker *m);

/* The largest region of cells of T that agree under `pose`, connected
 * across gaps up to the masker's gap. Writes its cell indices into region
 * (room for every occupied cell) and returns its size. */
size_t brki_mask_grow(brki_masker *m, const brk_pose2 *pose,
                      uint32_t *region);

/* Keeps of the n occupied cells `cells` (ascending cell indices) those
 * that agree under none of the n_poses poses, in place, in their order;
 * returns how many. */
size_t brki_mask_unexplained(const brki_masker *m, const brk_pose2 *poses,
                             size_t n_poses, uint32_t *cells, size_t n);

/* An estimate of how many cells brki_mask_grow() could take at most under
 * `pose`: the cells of T that agree, counted on every stride-th occupied
 * cell and scaled up. */
size_t brki_mask_estimate(const brki_masker *m, const brk_pose2 *pose,
                          size_t stride);

/* Final labelling where partitions overlap: cells that agree under the
 * transforms of several partitions (and leftover cells that agree under
 * one) go to the partition whose uncontested cells reach them first
 * through agreeing cells (breadth first, gaps bridged as in growing).
 * labels: one per occupied cell, in the order of brki_masker_occupied():
 * 0, k = partition k-1, BRKI_LABEL_REMAINING; rewritten in place.
 * near[j] is brki_mask_near() of poses[j]. */
brk_status brki_mask_resolve(brk_ctx *ctx, brki_masker *m,
                             const brk_pose2 *poses,
                             const uint64_t *const *near, size_t n_poses,
                             uint16_t *labels);

/* Which occupied cells lie on R under `pose` by the distance test alone
 * (within the distance tolerance of an occupied reference cell; wall
 * directions are not compared): brki_bit(bits, k) for the k-th cell of
 * brki_masker_occupied(). bits has brki_mask_near_words() words.
 * The merging of partitions and the final labelling ask this of every
 * cell for every partition's transform. */
size_t brki_mask_near_words(const brki_masker *m);
void brki_mask_near(const brki_masker *m, const brk_pose2 *pose,
                    uint64_t *bits);

/* Marks the reference cells that `region` explains under `pose` in
 * ref_weight (one byte per reference cell) with `weight`, never raising a
 * weight. */
void brki_mask_explain(const brki_masker *m, const uint32_t *region,
                       size_t n, const brk_pose2 *pose, uint8_t weight,
                       uint8_t *ref_weight);

/* ---- windows (analyze.c) ------------------------------------------------- */

/* The cells that earlier rounds left behind around their regions leave T
 * (brki_mask_take): those the final labelling (brki_mask_resolve) would
 * give to one of the partitions found so far (rep), by distance to R under
 * its pose, reached from its cells. Their labels stay as they are
 * (BRKI_LABEL_REMAINING), and the final labelling gives them out. Lists
 * those that were still in T (a later call lists none of an earlier one's)
 * into cells (room for every occupied cell) and sets *n; poses is
 * scratch for rep->n_parts poses. Where the last partitions overlap others
 * on the map, such cells are most of T, and every window mixes them in. */
brk_status brki_drop_left_behind(brk_ctx *ctx, brki_masker *mk,
                                 brk_report *rep, brk_pose2 *poses,
                                 uint32_t *cells, size_t *n);

/* The directions R's walls run in: sig[d] = 1 (d = 0..179 degrees) where
 * many occupied reference cells (rhist: brki_masker_ref_directions) have a
 * wall direction within 9 degrees of d. Returns how many degrees are
 * marked, or 0 with none marked when they are more than a third of the
 * circle: walls in that many directions do not tell partitions apart. */
int brki_window_turns(const size_t *rhist, uint8_t *sig);

/* Of the n cells of a window of T (row-major indices), keeps those whose
 * wall direction, under the one turn that lays the most of them onto a
 * direction of sig, lies on one, and those without a direction; returns
 * how many are kept (in order, at the front of cells). Where partitions
 * overlap on the map their walls run in different directions, so the
 * window then holds mostly one partition. All are kept when fewer than
 * min_cells would be. turns, when not NULL, gets 180 flags for the
 * registration (brki_map_part): the turns within TURN_MARGIN (6) degrees
 * of one that lays at least TURN_KEEP (0.9) times as many cells onto sig
 * as the best, for a window of TURN_MIN_CELLS (4000) cells or more that
 * was filtered; every turn else. */
size_t brki_window_one_turn(const brki_masker *mk, const uint8_t *sig,
                            uint32_t *cells, size_t n, size_t min_cells,
                            uint8_t *turns);

/* ---- partitions turned a little apart (split.c) ------------------------- */

struct brki_sim_cache;

/* Partitions i and j of r, about to be merged as one piece: when they are
 * turned less than 5 degrees apart and are two pieces side by side, they
 * take the two pieces' poses and cells (the larger piece the place found
 * first), near_i and near_j (brki_mask_near) follow, and *split is set.
 * cells and scratch: r->n_cells each. */
brk_status brki_split_pair(brk_ctx *ctx, brki_masker *mk,
                           const brk_grid *reference, const brk_grid *map,
                           brk_report *r, uint32_t *cells, uint32_t *scratch,
                           size_t min_cells, size_t i, size_t j,
                           struct brki_sim_cache *cache, uint64_t *near_i,
                           uint64_t *near_j, int *split);
/* Partition i of r after the final labelling: when it holds a second piece
 * turned a little from its own, that piece becomes a new partition, the
 * last, and *added is set; not when another partition's pose (near[o],
 * o < n_near) lays half of the piece onto R. */
brk_status brki_split_off(brk_ctx *ctx, const brk_grid *reference,
                          const brk_grid *map, brk_report *r, uint32_t *cells,
                          uint32_t *scratch, size_t min_cells, size_t i,
                          const uint64_t *const *near, size_t n_near,
                          struct brki_sim_cache *cache, int *added);

#endif
