/*
 * pose.h - rigid 2D transforms (brk_pose2) and angles, written once.
 *
 * A pose (theta, tx, ty) maps a point (x, y) to
 *   x' = cos(theta) x - sin(theta) y + tx,  y' = sin(theta) x + cos(theta) y + ty
 * (map cells onto reference cells: docs/design.md, "Coordinates").
 * Everything here is static inline: the analysis, the report and the
 * generator of broken maps all use the same arithmetic, so a transform
 * written by one reads the same in the others, bit for bit.
 */
#ifndef BRK_POSE_H
#define BRK_POSE_H

#include "brk.h"

#include <math.h>

#define BRKI_PI 3.14159265358979323846
#define BRKI_DEG (BRKI_PI / 180.0) /* radians per degree */

/* An angle into (-pi, pi]. */
static inline double brki_wrap(double a)
{
    a = fmod(a, 2.0 * BRKI_PI);
    if (a <= -BRKI_PI)
        a += 2.0 * BRKI_PI;
    else if (a > BRKI_PI)
        a -= 2.0 * BRKI_PI;
    return a;
}

/* How far apart two turns are, in [0, pi]. */
static inline double brki_turn_between(double a, double b)
{
    return fabs(brki_wrap(a - b));
}

/* a o b: b first, then a. */
static inline brk_pose2 brki_pose_compose(const brk_pose2 *a,
                                          const brk_pose2 *b)
{
    brk_pose2 r;
    double c = cos(a->theta), s = sin(a->theta);
    r.theta = brki_wrap(a->theta + b->theta);
    r.tx = c * b->tx - s * b->ty + a->tx;
    r.ty = s * b->tx + c * b->ty + a->ty;
    return r;
}

/* a^-1. */
static inline brk_pose2 brki_pose_inverse(const brk_pose2 *a)
{
    brk_pose2 r;
    double c = cos(a->theta), s = sin(a->theta);
    r.theta = brki_wrap(-a->theta);
    r.tx = -(c * a->tx + s * a->ty);
    r.ty = -(-s * a->tx + c * a->ty);
    return r;
}

/* The image of (x, y) under p. */
static inline void brki_pose_apply(const brk_pose2 *p, double x, double y,
                                   double *ox, double *oy)
{
    double c = cos(p->theta), s = sin(p->theta);
    *ox = c * x - s * y + p->tx;
    *oy = s * x + c * y + p->ty;
}

#endif
