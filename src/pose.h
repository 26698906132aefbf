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

/* a^-1 with the turn negated but not wrapped: -theta exactly (brk
 * analyze's overlay undoes the pose a report gave it). */
static inline brk_pose2 brki_pose_inverse_unwrapped(const brk_pose2 *a)
{
    brk_pose2 r;
    double c = cos(a->theta), s = sin(a->theta);
    r.theta = -a->theta;
    r.tx = -(c * a->tx + s * a->ty);
    r.ty = -(-s * a->tx + c * a->ty);
    return r;
}

/* a^-1. */
static inline brk_pose2 brki_pose_inverse(const brk_pose2 *a)
{
    brk_pose2 r = brki_pose_inverse_unwrapped(a);
    r.theta = brki_wrap(r.theta);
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

/* A pose from its turn and shift. */
static inline brk_pose2 brki_pose(double theta, double tx, double ty)
{
    brk_pose2 p;
    p.theta = theta;
    p.tx = tx;
    p.ty = ty;
    return p;
}

/* Radians to degrees and back as the outputs and options have always
 * written them: (a * 180) / pi and (d * pi) / 180, which can differ in the
 * last bit from a / BRKI_DEG and d * BRKI_DEG. */
static inline double brki_degrees(double rad) { return rad * 180.0 / BRKI_PI; }
static inline double brki_radians(double deg) { return deg * BRKI_PI / 180.0; }

/* ---- chains of bumps ----------------------------------------------------
 * The generator of broken maps (perturb.c) composes the error of every
 * segment from many bumps with these: the turns add up unwrapped (no wrap
 * rounds them on the way) and a pose that does not turn moves a point by
 * exactly its shift (so that no bumps give map == reference, bit for bit).
 * The truth it writes depends on this arithmetic. */

/* The image of (x, y) under p; exact for p->theta == 0. */
static inline void brki_chain_apply(const brk_pose2 *p, double x, double y,
                                    double *ox, double *oy)
{
    if (p->theta == 0.0) {
        *ox = x + p->tx;
        *oy = y + p->ty;
        return;
    }
    brki_pose_apply(p, x, y, ox, oy);
}

/* a o b (b first, then a), the turn unwrapped. */
static inline brk_pose2 brki_chain_compose(const brk_pose2 *a,
                                           const brk_pose2 *b)
{
    double x, y;
    brki_chain_apply(a, b->tx, b->ty, &x, &y);
    return brki_pose(a->theta + b->theta, x, y);
}

/* a^-1, the turn negated and not wrapped. */
static inline brk_pose2 brki_chain_inverse(const brk_pose2 *a)
{
    brk_pose2 r = brki_pose(-a->theta, 0, 0);
    double x, y;
    brki_chain_apply(&r, -a->tx, -a->ty, &x, &y);
    r.tx = x;
    r.ty = y;
    return r;
}

/* Turning by theta about (cx, cy). */
static inline brk_pose2 brki_chain_about(double theta, double cx, double cy)
{
    brk_pose2 r = brki_pose(theta, 0, 0);
    double x, y;
    brki_chain_apply(&r, cx, cy, &x, &y);
    r.tx = cx - x;
    r.ty = cy - y;
    return r;
}

#endif
