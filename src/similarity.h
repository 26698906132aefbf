/*
 * similarity.h - the pieces of Psi_1 (similarity.c) shared by the
 * registration (register_arw.c, registration.h) and the analysis. Not
 * installed.
 *
 * A brki_sim holds everything one registration needs, prepared once:
 *  - level 0: the reference's truncated, weighted Manhattan cost image,
 *    agreement weights and cell flags; the participating map cells and the
 *    truncated Manhattan distance transform of those cells in the map frame;
 *    the reference's occupied cells bucketed for the symmetric term.
 *  - levels 1..n-1: blocks of 2^l x 2^l cells; the reference as a value image
 *    (one lookup per map block) and the map as weighted block centroids.
 * The exact objective is written down in brk_register_arw(3).
 */
#ifndef BRK_SIMILARITY_H
#define BRK_SIMILARITY_H

#include "brk_internal.h"

#define BRKI_SIM_MAX_LEVELS 9

/* Flags of brki_sim_rcell.fl (level 0 reference cells). */
#define BRKI_SIM_KNOWN 1u   /* free or occupied                           */
#define BRKI_SIM_FREE 2u    /* known free                                 */
#define BRKI_SIM_INLIER 4u  /* within 1 cell (L1) of a weighted R cell    */

typedef struct brki_sim_level {
    int f;          /* block side in level-0 cells (2^l)                  */
    size_t w, h;    /* reference size in blocks                           */
    float *v;       /* value of one map cell landing in a block           */
    float vout;     /* value of one map cell landing outside R            */
    float wall_share; /* share of the known blocks holding an R cell of
                         weight > 0 (0 at level 0)                        */
    size_t n;       /* map blocks with participating cells                */
    double *px, *py;/* their centroids, level-0 map coordinates           */
    double *pw;     /* their weights (cells in the block)                 */
    float *fx, *fy; /* px, py as float, for the search's evaluations      */
} brki_sim_level;

/* One reference cell at level 0, packed so that the evaluation of a map
 * cell landing on it reads one place in memory, not three images. */
typedef struct brki_sim_rcell {
    float cost;     /* min(dist_max, weighted L1 distance to R)           */
    uint8_t w;      /* weight of an occupied R cell, 0 elsewhere          */
    uint8_t fl;     /* BRKI_SIM_*                                         */
    uint8_t pad[2];
} brki_sim_rcell;

typedef struct brki_sim {
    const brk_allocator *alloc;
    double dist_max, c_lock;
    int nlevels;    /* levels 0..nlevels-1 prepared                       */
    brki_sim_level lv[BRKI_SIM_MAX_LEVELS];
    /* reference, level 0 */
    size_t rw, rh;
    brki_sim_rcell *rc; /* rw x rh                                        */
    float agr[256]; /* the agreement of a cell of weight w: w / 255       */
    double chance_inlier; /* share of known R cells that are inliers      */
    /* reference occupied cells (weight > 0), sorted by bucket            */
    size_t nref, nref_cap;
    int32_t *refx, *refy;
    float *refw;
    size_t bw, bh;  /* buckets of BRKI_SIM_BUCKET x BRKI_SIM_BUCKET cells */
    size_t *bstart; /* bw*bh+1 offsets into refx/refy/refw                */
    /* map, level 0 */
    size_t mw, mh;
    size_t n0;      /* participating occupied map cells                   */
    double *mx, *my;
    double *ex, *ey; /* the same cells in tiles of BRKI_SIM_TILE^2, for
                        brki_sim_eval: the reference is then read patch by
                        patch, not along lines across its rows           */
    uint16_t *mdt;  /* min(dist_max, L1 distance to a participating cell),
                       on the window mdx0, mdy0, mdw x mdh of the map      */
    uint8_t *mdt8;  /* the same in 8 bits when dist_max <= 255 (mdt then
                       NULL; brki_sim_mdt() reads either)                 */
    size_t mdx0, mdy0, mdw, mdh;
    double cx, cy;  /* centroid of the participating cells                */
    double radius;  /* their RMS distance from the centroid (>= 1)        */
    double bx0, by0, bx1, by1; /* their bounding box                     */
    int ref_borrowed; /* the reference side belongs to a brki_sim_cache  */
    int mdt_borrowed; /* mdt or mdt8 is the cache's scratch             */
} brki_sim;

/* The reference side of a brki_sim (cost, agreement weights, flags,
 * bucketed cells, the value images of every level), kept between
 * registrations against the same reference: brk_analyze registers T and
 * its windows against one reference whose weights change only when a
 * round explains reference cells (never with explained_weight = 1), or
 * for the one window a round may register against the explained cells
 * weighted down. The cache is rebuilt, in its own memory, when the
 * reference, its weights (compared byte by byte), dist_max or c_lock
 * differ from the last build. Zero it before first use. */
typedef struct brki_sim_cache {
    const brk_allocator *alloc;
    brki_sim ref;        /* reference fields only                        */
    const brk_grid *grid;/* the reference it was built for               */
    uint8_t *weight;     /* copy of the ref_weight it was built with     */
    int valid;
    /* Scratch of the map side, kept between registrations so that the
     * large windows of T as a whole are not allocated (and faulted in)
     * anew each time: mdt, and the participation image (a bit a cell),
     * zero between uses. Capacities in elements, but mdt's in bytes. */
    void *mdt;           /* a brki_sim's mdt or mdt8                      */
    size_t mdt_cap;      /* bytes                                         */
    uint64_t *part;
    size_t part_cap;
    /* Scratch of a build of the reference side (rw x rh each), and the
     * size it was made for; a rebuild for a reference of the same size
     * also keeps the reference side's own images. */
    uint8_t *wv, *bf;
    uint32_t *dt;
    size_t scratch_n;
} brki_sim_cache;
void brki_sim_cache_free(brki_sim_cache *c);
/* The cache's reference side for ref and ref_weight (built when it holds
 * another), for reading the level-0 cost of a map cell landing on R
 * (brki_sim_cost_cell, brki_sim_cost_at) without a map side: *out is
 * valid until the cache is built again for other inputs. */
brk_status brki_sim_cache_ref(brk_ctx *ctx, brki_sim_cache *c,
                              const brk_grid *ref, const uint8_t *ref_weight,
                              const brki_sim **out);

/* mdt at element j (of row y, column x: j = y * mdw + x). */
static inline uint32_t brki_sim_mdt(const brki_sim *s, size_t j)
{
    return s->mdt8 ? s->mdt8[j] : s->mdt[j];
}

#define BRKI_SIM_BUCKET 32
/* Largest number of points a level keeps for the search. */
#define BRKI_SIM_SEARCH_CAP 6000
#define BRKI_SIM_TILE 32

/* Every k-th point of lv into px, py and pw, weighted k times, so that at
 * most `most` remain; returns how many. The arrays may be lv's own (in
 * place). pw NULL: no weights written (a level without weights stays
 * so). */
size_t brki_sim_thin(const brki_sim_level *lv, size_t most, double *px,
                     double *py, double *pw);

/* The parts of Psi_1 at one pose (level 0). */
typedef struct brki_sim_terms {
    double score;   /* -d_psi + c_lock (agr - dis)                        */
    double d_psi;   /* d_map + d_ref                                      */
    double d_map;   /* sum over map cells of min(dist_max, cost)          */
    double d_ref;   /* sum over R cells near the map of their distance    */
    double agr, dis;
    double overlap; /* share of map cells on a known R cell               */
    double inlier;  /* share of map cells within 1 cell of R              */
} brki_sim_terms;

/* The map cells that take part (registration.h: brki_map_part). */
struct brki_map_part;

/* Prepares everything; levels is the number of levels wanted (>= 1), the
 * call may prepare fewer when the grids get tiny. BRK_E_EMPTY when the map
 * has no participating occupied cell or the reference none of weight > 0. */
brk_status brki_sim_init(brk_ctx *ctx, brki_sim *s, const brk_grid *ref,
                         const uint8_t *ref_weight, const brk_grid *map,
                         const uint8_t *map_mask, int levels);
/* The same with the reference side taken from (and, when it does not fit,
 * first built into) cache; cache NULL prepares it here. The results are
 * the same either way; s must be freed before the cache. */
brk_status brki_sim_init_cached(brk_ctx *ctx, brki_sim *s,
                                brki_sim_cache *cache, const brk_grid *ref,
                                const uint8_t *ref_weight,
                                const brk_grid *map,
                                const struct brki_map_part *part,
                                int levels);
void brki_sim_free(brki_sim *s);

/* Map-side part of the objective at level l (sum over map blocks of the
 * value image at the transformed centroid); level 0 is sum over cells of
 * -min(dist_max, cost) + c_lock (agr - dis). Pose maps map cells onto R. */
double brki_sim_eval_level(const brki_sim *s, int l, const brk_pose2 *pose);

/* Psi_1 with its parts at level 0. */
void brki_sim_eval(const brki_sim *s, const brk_pose2 *pose,
                   brki_sim_terms *t);
/* The same over every mstride-th map cell and every rstride-th reference
 * cell (a cheaper, proportionally smaller Psi_1 for the polish). */
void brki_sim_eval_thin(const brki_sim *s, const brk_pose2 *pose,
                        size_t mstride, size_t rstride, brki_sim_terms *t);
/* The level-0 cost of a map cell landing at (u, v) in R - min(dist_max,
 * weighted L1 distance to R), the map's half of D_psi - with cell centres
 * at integer coordinates and dist_max off R:
 *  - brki_sim_cost_cell: of the cell (u, v) lies in (u and v rounded half
 *    up);
 *  - brki_sim_cost_at: interpolated bilinearly between the four cells
 *    around (u, v), each off R counting dist_max: continuous in the pose,
 *    for placing cells to a fraction of a cell. */
double brki_sim_cost_cell(const brki_sim *s, double u, double v);
double brki_sim_cost_at(const brki_sim *s, double u, double v);

/* Psi_1 with the distance images interpolated bilinearly (cell centres at
 * integer coordinates): continuous in the pose, for placing a map to a
 * fraction of a cell. The map side's agr - dis is interpolated with it. */
double brki_sim_eval_smooth(const brki_sim *s, const brk_pose2 *pose,
                            size_t mstride, size_t rstride);

#endif
