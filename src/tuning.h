/*
 * tuning.h - the analysis' tuning constants, in one place.
 *
 * Every threshold that shapes how brk_analyze() searches and decides lives
 * here, with its default (brki_tuning_default, tuning.c) and its meaning.
 * A context holds one copy (ctx->tuning), set to the defaults when it is
 * made. These are not parameters: no public call changes them, so results
 * depend only on the inputs, the parameters, the seed and the library
 * version. The unit tests, which see the library's internals, switch a
 * pass off or move a threshold at run time to show what it does.
 *
 * Sizes "in minimum sizes" are multiples of the minimum partition size
 * min_cells of the analysis (the parameters min_partition and
 * min_partition_cells); T is the set of occupied map cells no partition
 * has taken yet (the paper's remaining map).
 */
#ifndef BRK_TUNING_H
#define BRK_TUNING_H

#include <stddef.h>

/* The loop of rounds and the choice of a round's region (analyze.c,
 * round.c). */
typedef struct brki_tune_round {
    double tentative;     /* share of min_cells a round's region needs; the
                             final labelling keeps a partition only at
                             min_cells (regions grow short of their
                             partition: they stop at wall-direction
                             disagreements and wide gaps)               0.75 */
    double small_share;   /* a region under this share of T is a sliver:
                             the round goes on to windows                0.1 */
    size_t kept_rejected; /* a pose kept from a rejected registration is
                             taken when its region is this many times what
                             is worth taking                               2 */
    size_t whole_t_max;   /* occupied cells: on larger maps the rounds
                             start with windows of T, not T as a whole
                                                                      100000 */
    size_t seconded;      /* registrations agreeing on the pose of a rejected
                             best region settle the round (0: never)      2 */
    size_t seconded_cells; /* ... with regions of at least this size   10000 */
    size_t estimate_stride; /* a hypothesis is first estimated on every k-th
                             occupied cell, and not grown when it cannot
                             beat the best region                         8 */
} brki_tune_round;

/* Windows of T (windows.c). */
typedef struct brki_tune_windows {
    size_t max_windows;   /* windows tried in a round after T as a whole   6 */
    int window_weight;    /* weight (of 255) of explained reference cells in
                             the last-resort window registration         64 */
    size_t window_share;  /* a window holds 1/this of T (at least two
                             minimum sizes)                               8 */
    size_t seed_block;    /* cells per side of the blocks seeds are counted
                             in                                          16 */
    size_t seed_min;      /* unexplained cells of T around a seed, at least
                                                                          8 */
    int dir_filter;       /* windows keep the cells of one turn of R's wall
                             directions (0: all their cells)              1 */
    int dir_half;         /* degrees either side of a wall direction of R 9 */
    double dir_sig;       /* R's wall directions: those summing to this
                             share of the most common one                0.25 */
    int dir_sig_max;      /* no filter when they cover more degrees      60 */
    int turn_filter;      /* a window's registration tries only the turns
                             its cells suggest (0: every turn)            1 */
    size_t turn_min_cells; /* smaller windows try every turn           4000 */
    double turn_keep;     /* turns tried: those laying this share of the
                             best turn's cells onto R's directions      0.9 */
    int turn_margin;      /* and this many degrees either side            6 */
    size_t unexplained_min; /* a window drops the cells a found partition
                             explains only when this many minimum sizes are
                             left ...                                     2 */
    size_t unexplained_floor; /* ... and this many cells               400 */
} brki_tune_windows;

/* The passes after the rounds (merge.c). */
typedef struct brki_tune_merge {
    double merge_share;   /* share of a partition that another's pose must
                             lay onto R for the two to be one piece     0.6 */
    int aliases;          /* pairs of small partitions registered together,
                             to join the pieces of one under two aliases of
                             its pose (0: off)                            1 */
    size_t alias_small;   /* pairs of partitions under this many minimum
                             sizes                                        4 */
    double alias_share;   /* share of each that one pose must lay onto R
                                                                       0.75 */
    double alias_turn;    /* degrees: how far each one's turn may be from
                             that pose's plus a multiple of 90          3.0 */
    int tent_pairs;       /* a partition whose first region was under the
                             minimum size pairs with every other one      1 */
    double tent_turn;     /* and its turn may be off this many times
                             alias_turn                                 2.0 */
    int recheck;          /* small partitions of unsure registrations are
                             placed again from their own cells (0: off)   1 */
    size_t recheck_small; /* partitions under this many minimum sizes ... 8 */
    size_t recheck_max;   /* ... and this many cells                   4000 */
    double recheck_conf;  /* ... whose registration's confidence is under
                             this                                       0.7 */
    double recheck_deg;   /* degrees: a pose this far off is another one 10 */
} brki_tune_merge;

/* Partitions turned a little apart (split.c). */
typedef struct brki_tune_split {
    int pairs;            /* pairs about to be merged are tested as two
                             pieces (0: off)                              1 */
    int one;              /* each partition is tested for a second piece
                             after the final labelling (0: off)           1 */
    double deg;           /* degrees: pairs turned less apart are tested 5.0 */
    double min_deg;       /* degrees: two pieces are turned at least this
                             far apart                                  0.5 */
    double shift;         /* cells: how far a piece's pose may move     4.0 */
    int iters;            /* rounds of assigning the cells and placing each
                             piece                                        3 */
    int block;            /* cells: side of the blocks assigned together  2 */
    double gain;          /* cells: how much nearer to R each piece's cells
                             lie under its own pose than the other's    0.6 */
    double better;        /* cells: how much nearer to R the piece one pose
                             fits less lies under its own pose         0.75 */
    double early;         /* cells: the first assignment's `better` that is
                             worth placing the poses again for          0.5 */
    double other;         /* share of a piece another partition's pose may
                             lay onto R for it to be a piece            0.5 */
    double seed_cost;     /* cells: a cell this far from R under its pose
                             may be of a piece turned a little from it  1.5 */
    size_t polish_max;    /* cells: a larger piece is placed on every k-th
                             cell                                      1000 */
} brki_tune_split;

/* Masking by region growing (mask.c). */
typedef struct brki_tune_mask {
    int resolve_directions; /* the final labelling also compares wall
                             directions                                   0 */
    double rate_min;      /* local agreement rate of a consistent region 0.5 */
    int island_gaps;      /* smallest component of a region, in gaps      1 */
} brki_tune_mask;

/* Registration (register_arw.c). */
typedef struct brki_tune_register {
    double dense_rot;     /* on a dense map's finer level the automatic
                             rotation step moves the farthest block by this
                             many blocks                                2.0 */
} brki_tune_register;

/* The significance test of every partition (significance.c). */
typedef struct brki_tune_significance {
    int radius;           /* cells: the neighbourhood of a partition, the
                             windows of (2r+1)^2 cells around its cells   4 */
    size_t window_cells;  /* windows around every k-th cell, at most this
                             many                                      2000 */
    size_t min_known;     /* a partition with fewer cells of evidence is
                             rejected                                    50 */
    size_t null_cells;    /* cells of the partition placed at chance poses,
                             at most                                    300 */
    size_t null_poses;    /* chance poses (each searched locally)        16 */
    int null_shift;       /* cells: the local search, +- this             2 */
    double null_turn;     /* degrees: and +- this, about the centroid  1.0 */
    double unique_chance; /* a partition that agrees at chance poses in at
                             most this times max_chance ...             0.4 */
    double unique_conflict; /* ... may have up to this times max_conflict
                             of conflicts (maps of one building made at
                             different times differ in doors and
                             furniture)                                5/3 */
    size_t chance_min_cells; /* smaller partitions are not held to the
                             chance test (a few dozen cells fit many poses,
                             real or not) ...                          100 */
    double small_conflict; /* ... and may have up to this times
                             max_conflict of conflicts (their
                             neighbourhood is mostly other partitions') 5/3 */
    size_t stop_after;    /* the rounds end when this many new partitions
                             in a row fail the test (0: never)           2 */
} brki_tune_significance;

typedef struct brki_tuning {
    brki_tune_round round;
    brki_tune_windows windows;
    brki_tune_merge merge;
    brki_tune_split split;
    brki_tune_mask mask;
    brki_tune_register reg;
    brki_tune_significance sig;
} brki_tuning;

/* Every field to its default (the numbers at the right above). */
void brki_tuning_default(brki_tuning *t);

#endif
