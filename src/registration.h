/*
 * registration.h - the registration of a map onto a reference, inside the
 * library: which map cells take part (brki_map_part), the entry that keeps
 * the reference side of Psi_1 between calls (register_arw.c) and the
 * result object behind brk_registration (registration.c). Not installed.
 *
 * The objective, Psi_1, and what it is prepared from are similarity.h's.
 */
#ifndef BRK_REGISTRATION_H
#define BRK_REGISTRATION_H

#include "similarity.h"

/* The map cells that take part in a registration: the occupied cells
 * with map_mask set (NULL: all), or, when cells is not NULL, exactly those
 * cells (indices y * width + x of occupied cells, ascending: raster
 * order; taken as occupied without looking again), which spares scanning
 * a large, mostly empty mask. Made by brki_map_part_mask() or
 * brki_map_part_cells(). */
typedef struct brki_map_part {
    const uint8_t *mask;
    const uint32_t *cells;
    size_t ncells;
    /* NULL, or 180 flags: the turns (whole degrees, modulo 180) the global
     * stage tries, where the cells' wall directions tell the turn up to
     * the symmetry of the reference's (brk_analyze's windows) */
    const uint8_t *turns;
    /* nonzero: the cells are a piece picked out of a larger map
     * (brk_analyze's windows), which takes the dense reference's finer
     * global level whatever its extent: a few cells far out (what earlier
     * rounds left behind) must not decide the level */
    int piece;
    /* > 0: the angle_range (degrees) and shift_range (cells) of the search
     * about `initial`, instead of the context's parameters (split.c places
     * a piece near its partition's pose); 0: the parameters */
    double angle_range, shift_range;
} brki_map_part;

/* The occupied cells with mask set (mask NULL: every occupied cell of the
 * map), over every turn, not a piece, in the context's ranges. */
static inline brki_map_part brki_map_part_mask(const uint8_t *mask)
{
    brki_map_part part;
    part.mask = mask;
    part.cells = NULL;
    part.ncells = 0;
    part.turns = NULL;
    part.piece = 0;
    part.angle_range = part.shift_range = 0.0;
    return part;
}

/* The n listed cells (ascending, occupied) over `turns` (NULL: every
 * turn), a piece of a larger map when piece is nonzero, in the context's
 * ranges (angle_range and shift_range may be set afterwards). */
static inline brki_map_part brki_map_part_cells(const uint32_t *cells,
                                                size_t n,
                                                const uint8_t *turns,
                                                int piece)
{
    brki_map_part part = brki_map_part_mask(NULL);
    part.cells = cells;
    part.ncells = n;
    part.turns = turns;
    part.piece = piece;
    return part;
}

/* A box of cells, columns x0..x1 by rows y0..y1. */
typedef struct brki_cell_box {
    size_t x0, y0, x1, y1;
} brki_cell_box;

/* How many cells of map take part (part NULL: every occupied cell), b
 * grown to hold each of them (similarity.c). rowbuf: room for a row of
 * the map (width + 1 bytes), for grids whose rows are not codes. */
size_t brki_map_part_box(const brk_grid *map, const brki_map_part *part,
                         uint8_t *rowbuf, brki_cell_box *b);

/* brk_register_arw_masked() with the reference side of Psi_1 kept in
 * cache between calls (register_arw.c); cache NULL: none. */
brk_status brki_register_arw_cached(brk_ctx *ctx, const brk_grid *reference,
                                    const uint8_t *ref_weight,
                                    const brk_grid *map,
                                    const brki_map_part *part,
                                    const brk_pose2 *initial,
                                    brki_sim_cache *cache,
                                    brk_registration **out);

/* The map's scale s in [1 - range, 1 + range] (scale.c): the one at which
 * map resampled by s (brki_grid_scaled) lays the most of its occupied
 * cells onto the reference's, under a whole-map registration. range <= 0:
 * 1, without work. */
brk_status brki_scale_estimate(brk_ctx *ctx, const brk_grid *reference,
                               const brk_grid *map, double range,
                               double *scale);

/* The result object (registration.c). values[] is indexed by
 * brk_reg_value. */
#define BRKI_REG_NVALUES 10
typedef struct brki_hyp {
    brk_pose2 pose;
    double score;
    int polished; /* refined to the end, not a coarser alternative */
} brki_hyp;

struct brk_registration {
    brk_allocator alloc;
    brk_pose2 pose;
    double values[BRKI_REG_NVALUES];
    int accepted;
    char reason[256];
    size_t nhyp;
    brki_hyp *hyp; /* ranked, [0] is the result */
};

/* A zeroed result with room for nhyp hypotheses (values NaN). */
brk_status brki_registration_new(brk_ctx *ctx, size_t nhyp,
                                 brk_registration **out);
/* Hypothesis h of reg's nh (its result alone when it has none): 0 when
 * it cannot be read. */
int brki_reg_hypothesis(const brk_registration *reg, size_t nh, size_t h,
                        brk_pose2 *pose, double *score);
/* Whether hypothesis h of reg was refined to the end (the full polish of
 * register_arw.c), not a coarser alternative: 0 when reg has no
 * hypothesis h. */
int brki_reg_polished(const brk_registration *reg, size_t h);

#endif
