/*
 * mask.h - masking (mask.c): which cells of the map agree with the
 * reference under a transform, grown into the largest consistent region.
 *
 * The masker is the lowest stage of the analysis: it knows the two maps,
 * T (the occupied map cells no partition has taken yet) and poses, and
 * nothing of partitions or reports. Labels it reads and writes are one
 * uint16_t per occupied cell, as report.h describes them.
 */
#ifndef BRK_MASK_H
#define BRK_MASK_H

#include "brk_internal.h"

/* Label value of an occupied map cell that is still in T (unexplained):
 * labels are 0 (none), k (partition k-1), BRK_LABEL_UNASSIGNED, and this
 * while the analysis runs. */
#define BRKI_LABEL_REMAINING ((uint16_t)BRK_LABEL_UNASSIGNED)

/* Bit k of a bit set of 64-bit words (bit k % 64 of word k / 64). */
static inline int brki_bit(const uint64_t *bits, size_t k)
{
    return (int)((bits[k / 64] >> (k % 64)) & 1u);
}
static inline void brki_bit_set(uint64_t *bits, size_t k)
{
    bits[k / 64] |= (uint64_t)1 << (k % 64);
}

typedef struct brki_masker brki_masker;

/* Precomputes what masking needs: the reference's truncated L1 distance
 * field and the wall direction of its nearest occupied cell, the map's
 * local wall directions, both maps' cell spacing, and from them the
 * tolerances (mask_dist <= 0: automatic). */
brk_status brki_mask_new(brk_ctx *ctx, const brk_grid *reference,
                           const brk_grid *map, double mask_dist,
                           double direction_tol_deg, brki_masker **out);
void brki_mask_free(brki_masker *m);

/* The occupied map cells (row-major indices, raster order). */
size_t brki_mask_occupied(const brki_masker *m, const uint32_t **cells);
/* Their columns and rows, in the same order. */
void brki_mask_coords(const brki_masker *m, const uint32_t **x,
                        const uint32_t **y);
/* The index in brki_mask_occupied() of the map cell `cell`, or
 * (size_t)-1 when it is not an occupied cell (a search in its row). */
size_t brki_mask_index(const brki_masker *m, size_t cell);
/* The tolerances in use: L1 distance to R (cells) and the gap region
 * growing bridges (Chebyshev, cells); the measured median spacings. */
int brki_mask_dist_tol(const brki_masker *m);
int brki_mask_gap(const brki_masker *m);
double brki_mask_spacing(const brki_masker *m, int of_reference);
/* The wall direction of map cell `cell` (row-major index) in whole degrees
 * 0..179, 255 where there is none (not occupied, or no clear direction);
 * a binary search over the occupied cells. */
unsigned brki_mask_direction(const brki_masker *m, size_t cell);
/* The same for every occupied cell, in the order of
 * brki_mask_occupied(). */
const uint8_t *brki_mask_directions(const brki_masker *m);
/* How many occupied reference cells have each wall direction 0..179
 * (180 counts). */
const size_t *brki_mask_ref_directions(const brki_masker *m);

/* T, the cells not yet in a partition: every occupied cell of the map at
 * first; brki_mask_take() removes the given cells (row-major indices of
 * occupied cells; others are ignored). The masker keeps T itself, one
 * byte for each occupied cell in order, so that growing reads it in
 * sequence instead of a label per map cell. */
void brki_mask_take(brki_masker *m, const uint32_t *cells, size_t n);
/* T as the masker keeps it: n_occ bytes, in the order of the cells of
 * brki_mask_occupied(), 1 for a cell of T. */
const uint8_t *brki_mask_in_t(const brki_masker *m);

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
 * labels: one per occupied cell, in the order of brki_mask_occupied():
 * 0, k = partition k-1, BRKI_LABEL_REMAINING; rewritten in place.
 * near[j] is brki_mask_near() of poses[j]. */
brk_status brki_mask_resolve(brk_ctx *ctx, brki_masker *m,
                             const brk_pose2 *poses,
                             const uint64_t *const *near, size_t n_poses,
                             uint16_t *labels);

/* Which occupied cells lie on R under `pose` by the distance test alone
 * (within the distance tolerance of an occupied reference cell; wall
 * directions are not compared): brki_bit(bits, k) for the k-th cell of
 * brki_mask_occupied(). bits has brki_mask_near_words() words.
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

/* Reference cell (u, v) (inside R): whether an occupied R cell lies within
 * the distance tolerance of it (L1), and the wall direction (0..179, 255:
 * none) of the nearest one. */
int brki_mask_ref_near(const brki_masker *m, size_t u, size_t v);
unsigned brki_mask_ref_direction(const brki_masker *m, size_t u, size_t v);

/* brki_mask_near() of each of n poses at once: *bits gets n bit sets and
 * (*near)[j] points at the j-th. The caller frees both (brki_free), also on
 * failure. */
brk_status brki_mask_near_all(brk_ctx *ctx, const brki_masker *m,
                              const brk_pose2 *poses, size_t n,
                              uint64_t **bits, const uint64_t ***near);

#endif
