/*
 * params.h - every parameter, written once: BRKI_PARAMS(X) calls
 *
 *     X(ID, name, lower, upper, default, integer, help)
 *
 * for each, in the order of the dense index. ID is the suffix of both the
 * public BRK_PARAM_ID of brk.h (whose values are ABI and never change)
 * and the dense BRKI_P_ID below, which indexes brk_ctx.params; name is
 * what -P, Python and MATLAB accept; [lower, upper] are the bounds
 * brk_param_set() enforces; integer is 1 where the value must be
 * integral; help is the line `brk params` and brk_param_set(3) print.
 * params.c makes its table from the same list. Not installed.
 *
 * A new parameter: its BRK_PARAM_ value in brk.h (append-only), a line
 * here, then scripts/update-param-docs.sh for the man page.
 */
#ifndef BRK_PARAMS_H
#define BRK_PARAMS_H

#define BRKI_PARAMS(X)                                                      \
    /* grids and files */                                                   \
    X(MAX_CELLS, "max_cells", 1, 1099511627776.0, 268435456.0, 1,           \
      "refuse grids of more cells than this, before allocating")            \
    X(OCCUPIED_THRESH, "occupied_thresh", 0, 1, 0.65, 0,                    \
      "images without YAML: occupied if (255 - v) / 255 > this")            \
    X(FREE_THRESH, "free_thresh", 0, 1, 0.196, 0,                           \
      "images without YAML: free if (255 - v) / 255 < this")                \
    X(WALLS, "walls", 0, 1, 0, 1,                                           \
      "walls: 0 the occupied cells, 1 also the non-free cells that touch "  \
      "free space")                                                         \
    /* registration (brk_register_arw) */                                   \
    X(C_LOCK, "c_lock", 0, 1000, 1.0, 0,                                    \
      "weight of agr - dis against D_psi in Psi_1")                         \
    X(DIST_MAX, "dist_max", 1, 65535, 10, 1,                                \
      "Manhattan distances are truncated at this many cells in D_psi")      \
    X(ARW_ITERATIONS, "arw_iterations", 1, 1e7, 300, 1,                     \
      "steps of each adaptive random walk on its first level")              \
    X(ARW_RESTARTS, "arw_restarts", 1, 1000, 8, 1,                          \
      "random walks started from the best coarse hypotheses")               \
    X(ARW_HISTORY, "arw_history", 2, 1000, 20, 1,                           \
      "accepted steps the proposal distribution adapts to")                 \
    X(ANGLE_STEP, "angle_step", 0, 45, 0, 0,                                \
      "rotation step of the coarse global stage, degrees (0 = automatic)")  \
    X(LEVELS, "levels", 0, 8, 0, 1,                                         \
      "coarse-to-fine levels (0 = automatic)")                              \
    X(HYPOTHESES, "hypotheses", 1, 64, 5, 1,                                \
      "distinct hypotheses kept and reported")                              \
    X(MIN_CONFIDENCE, "min_confidence", 0, 1, 0.3, 0,                       \
      "registrations of lower confidence are rejected")                     \
    X(MIN_OVERLAP, "min_overlap", 0, 1, 0.1, 0,                             \
      "registrations where fewer map cells overlap R are rejected")         \
    X(MAX_EVALUATIONS, "max_evaluations", 1, 1e9, 1e6, 1,                   \
      "upper bound on objective evaluations of one registration")           \
    X(ANGLE_RANGE, "angle_range", 0, 180, 180, 0,                           \
      "search rotations within this many degrees of the initial guess")     \
    X(SHIFT_RANGE, "shift_range", 0, 1e6, 0, 0,                             \
      "search shifts within this many cells of the guess (0 = all)")        \
    X(SCALE_RANGE, "scale_range", 0, 0.5, 0, 0,                             \
      "also search the map's scale in [1 - S, 1 + S] (0 = rigid)")          \
    /* analysis (brk_analyze) */                                            \
    X(MIN_PARTITION, "min_partition", 0, 1, 0.02, 0,                        \
      "smallest partition, as a share of the map's occupied cells")         \
    X(MIN_PARTITION_CELLS, "min_partition_cells", 1, 1e9, 30, 1,            \
      "smallest partition, in cells")                                       \
    X(MAX_PARTITIONS, "max_partitions", 1, 1000, 16, 1,                     \
      "stop after this many partitions")                                    \
    X(EXPLAINED_WEIGHT, "explained_weight", 0, 1, 1.0, 0,                   \
      "weight of already explained reference cells in later searches "      \
      "(1 = kept whole: later partitions often see the same walls)")        \
    X(MASK_DIST, "mask_dist", 0, 1000, 0, 0,                                \
      "cells within this distance of R agree (0 = from the map's spacing)") \
    X(DIRECTION_TOL, "direction_tol", 0, 90, 12, 0,                         \
      "local wall directions must agree within this many degrees")          \
    X(MAX_CONFLICT, "max_conflict", 0, 1, 0.06, 0,                          \
      "a partition is kept only when at most this share of the known cells "\
      "around it contradict R under its pose (1 = no test)")                \
    X(MAX_CHANCE, "max_chance", 0, 1, 0.3, 0,                               \
      "a partition is kept only when its cells agree with R at poses "      \
      "chosen by chance in at most this share, on the mean (1 = no test)")  \
    X(MIN_EXPLAINED, "min_explained", 0, 1, 0.5, 0,                         \
      "verdict partial when the partitions hold less than this share of "   \
      "the map's occupied cells")                                           \
    /* generator (brk_perturb) */                                           \
    X(PERTURB_BUMPS, "bumps", 0, 1000, 2, 1,                                \
      "bumps at random poses of the path (used when pb is 0)")              \
    X(PERTURB_PB, "pb", 0, 1, 0, 0,                                         \
      "probability of a bump at each pose (0 = use bumps)")                 \
    X(PERTURB_THETA_MAX, "theta_max", 0, 360, 360, 0,                       \
      "bump rotations are drawn from U[-theta_max/2, theta_max/2], degrees")\
    X(PERTURB_SHIFT_MAX, "shift_max", 0, 1e6, 2, 0,                         \
      "bump shifts are drawn from U[0, shift_max], cells")                  \
    X(PERTURB_RANGE, "range", 1, 1e6, 160, 0,                               \
      "range of the (simulated or logged) sensor, cells")                   \
    X(PERTURB_BEAMS, "beams", 1, 100000, 181, 1,                            \
      "beams of each simulated scan, -90 to +90 degrees inclusive")         \
    X(PERTURB_STEP, "step", 0.1, 1e6, 4, 0,                                 \
      "distance between simulated poses, cells")                            \
    X(PERTURB_FRAME_THETA, "frame_theta", -360, 360, 0, 0,                  \
      "turn the whole broken map by this many degrees")                     \
    X(PERTURB_FRAME_TX, "frame_tx", -1e6, 1e6, 0, 0,                        \
      "shift the whole broken map by this many cells in x")                 \
    X(PERTURB_FRAME_TY, "frame_ty", -1e6, 1e6, 0, 0,                        \
      "shift the whole broken map by this many cells in y")                 \
    X(PERTURB_SALT, "salt", 0, 1, 0, 0,                                     \
      "share of the map's free cells turned occupied (salt noise)")

/* Dense index of every parameter, in list order. */
enum {
#define BRKI_P_ENUM(id, name, lower, upper, def, integer, help) BRKI_P_##id,
    BRKI_PARAMS(BRKI_P_ENUM)
#undef BRKI_P_ENUM
    BRKI_P_COUNT
};

#endif /* BRK_PARAMS_H */
