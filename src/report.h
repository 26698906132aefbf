/*
 * report.h - the analysis' side of the brk_report object (report.c).
 *
 * The analysis fills a report as it goes: the occupied cells of the map
 * with a label each (0 for none, k for partition k-1, BRKI_LABEL_REMAINING
 * while a cell is still in T, the cells no partition has taken), the
 * partitions with their absolute poses, and a record of every round. The
 * public getters (brk.h) read it afterwards; the struct itself stays
 * inside report.c.
 */
#ifndef BRK_REPORT_H
#define BRK_REPORT_H

#include "brk_internal.h"
#include "mask.h" /* BRKI_LABEL_REMAINING */

typedef struct brki_report_part {
    brk_pose2 pose;    /* absolute: map cells -> reference cells */
    size_t cells;      /* #L_i (after the final labelling)        */
    double score;      /* Psi of the registration that found it  */
    double confidence;
    double conflict;   /* the test of significance.c: the share of */
    double chance;     /* conflicts, and the agreement at chance   */
                       /* poses; NaN until tested                  */
} brki_report_part;

typedef struct brki_report_round {
    double score, region_cells, time, confidence, accepted;
} brki_report_round;

/* An empty report for a width x height map whose n occupied cells are
 * `cells` (row-major indices, ascending; copied); every label
 * BRKI_LABEL_REMAINING. resolution: the map's metres per cell, 0 when
 * unknown. */
brk_status brki_report_new(brk_ctx *ctx, size_t width, size_t height,
                           const uint32_t *cells, size_t n,
                           double resolution, brk_report **out);

/* The map's scale (1 unless the analysis searched it). */
void brki_report_set_scale(brk_report *r, double scale);

/* The report over a width x height map M whose n occupied cells are
 * `cells` (ascending; copied), from src, the report of the analysis of M
 * resampled by `scale` (brki_grid_scaled): cell k takes the label of
 * src's cell image[k] (an index into brki_report_cells(src); one past
 * them: unassigned), the
 * partitions keep their poses (x' = scale R x + t on M's cells), and the
 * rounds, seed and time are src's. brki_report_finish() counts and orders
 * the partitions afterwards. */
brk_status brki_report_remap(brk_ctx *ctx, const brk_report *src,
                             size_t width, size_t height,
                             const uint32_t *cells, const size_t *image,
                             size_t n, double resolution, double scale,
                             brk_report **out);

/* Appends a partition / a round; BRK_E_NO_MEMORY on failure. */
brk_status brki_report_add_part(brk_ctx *ctx, brk_report *r,
                                const brki_report_part *part);
brk_status brki_report_add_round(brk_ctx *ctx, brk_report *r,
                                 const brki_report_round *round);

/* The partitions found so far, and partition i (i < n_parts). */
size_t brki_report_n_parts(const brk_report *r);
brki_report_part *brki_report_part_at(brk_report *r, size_t i);
const brki_report_part *brki_report_part_get(const brk_report *r,
                                             size_t i);

/* The occupied cells and their labels, in the same order (n of each). */
size_t brki_report_n_cells(const brk_report *r);
const uint32_t *brki_report_cells(const brk_report *r);
uint16_t *brki_report_labels_of(brk_report *r);

/* Partition `drop` joins partition `keep` (keep < drop): its cells and
 * labels go to keep, and the partitions after it move up one. keep's pose
 * stays as it is. */
void brki_report_join(brk_report *r, size_t keep, size_t drop);

/* Partition i fails its test: its cells become unassigned (the
 * partition stays, with no cells, until brki_report_finish). */
void brki_report_reject(brk_report *r, size_t i);

/* The end of an analysis: counts the cells of every partition, dissolves
 * those under min_cells into "unassigned", numbers the rest largest first
 * (the paper's #L_0 >= #L_1 >= ...; equal sizes in the order found), sets
 * the verdict (no_match without a partition, partial when they hold less
 * than min_explained of the occupied cells, else ok) and records the run's
 * time in seconds. */
brk_status brki_report_finish(brk_ctx *ctx, brk_report *r,
                              size_t min_cells, double min_explained,
                              double seconds);

#endif
