/*
 * perturb.h - internals of the generator of broken maps, shared by
 * perturb.c (simulation and map building), carmen.c (CARMEN logs) and
 * scenario.c (the brk_scenario object). Not installed.
 */
#ifndef BRK_PERTURB_H
#define BRK_PERTURB_H

#include "brk_internal.h"
#include "pose.h"
#include "rng.h"

/* A stream of scans: for every pose its true sensor pose (grid cells,
 * radians, the grid frame of brk.h) and its beams as end points, also in
 * cells, with a flag whether the beam hit something (1) or ran out of range
 * (0: the cells up to the end point are free, the end cell too). */
typedef struct brki_scans {
    size_t n_poses;
    double *px, *py, *pth;   /* n_poses each                            */
    size_t *first;           /* n_poses + 1: beams of pose i are        */
                             /* first[i] .. first[i+1]-1                */
    size_t n_beams, cap_beams;
    double *ex, *ey;         /* end points, n_beams each                */
    uint8_t *hit;            /* n_beams                                 */
} brki_scans;

void brki_scans_free(const brk_allocator *a, brki_scans *s);
/* Appends a pose (then its beams with brki_scans_beam). */
brk_status brki_scans_pose(brk_ctx *ctx, brki_scans *s, size_t *cap_poses,
                           double x, double y, double theta);
brk_status brki_scans_beam(brk_ctx *ctx, brki_scans *s, double ex, double ey,
                           int hit);

/* The direction of beam j of n of a scan taken facing `heading`: the beams
 * spread evenly over 180 degrees, the first at -90 and the last at +90
 * (a single beam looks ahead). */
static inline double brki_beam_angle(double heading, size_t j, size_t n)
{
    return n == 1 ? heading
                  : heading - 0.5 * BRKI_PI +
                        BRKI_PI * (double)j / (double)(n - 1);
}

/* A bounding box that grows to take in points. */
typedef struct brki_box {
    double minx, miny, maxx, maxy;
} brki_box;

static inline void brki_box_add(brki_box *b, double x, double y)
{
    if (x < b->minx) b->minx = x;
    if (x > b->maxx) b->maxx = x;
    if (y < b->miny) b->miny = y;
    if (y > b->maxy) b->maxy = y;
}

typedef struct brki_part {
    size_t cells;
    double fraction;
    double theta, tx, ty;             /* absolute: map -> reference      */
    double rel_theta, rel_tx, rel_ty; /* relative to partition 0         */
    double norm;
    size_t first_segment;             /* 1-based segment that made it    */
    size_t segments;                  /* segments merged into it         */
} brki_part;

typedef struct brki_bump {
    size_t pose;
    double theta;     /* radians, wrapped into (-pi, pi]                 */
    double shift;     /* cells                                           */
    double direction; /* radians, direction of the shift in the grid     */
} brki_bump;

struct brk_scenario {
    brk_allocator alloc;
    brk_grid *reference;
    brk_grid *map;
    uint16_t *labels;         /* map width * height, row-major            */
    size_t width, height;     /* of the map                               */
    long offset_x, offset_y;  /* map cell (0,0) is reference cell (ox,oy) */
    size_t n_parts;
    brki_part *parts;
    size_t n_bumps;
    brki_bump *bumps;
    size_t occupied;          /* occupied cells of the map                */
    size_t unassigned;        /* of them in no partition (salt, small)    */
    size_t salt_cells;
    size_t small_segments;    /* segments below the minimum partition     */
    size_t segments;          /* segments with at least one cell          */
    size_t n_poses;
    uint64_t seed;
    int from_carmen;
    double resolution;
    double params[BRKI_P_COUNT];
};

/* Builds the scenario from the scans (reference of ref_w x ref_h cells;
 * resolution and origin copied to the reference, the map's origin moved
 * by the canvas offset). Bumps are drawn from rng. Takes no ownership. */
brk_status brki_perturb_build(brk_ctx *ctx, brki_rng *rng,
                              const brki_scans *scans, size_t ref_w,
                              size_t ref_h, double resolution,
                              double origin_x, double origin_y,
                              double origin_yaw, int from_carmen,
                              brk_scenario **out);

#endif
