/*
 * tuning.c - the defaults of the analysis' tuning constants (tuning.h).
 */
#include "tuning.h"

#include <string.h>

void brki_tuning_default(brki_tuning *t)
{
    memset(t, 0, sizeof *t);

    t->round.tentative = 0.75;
    t->round.small_share = 0.1;
    t->round.kept_rejected = 2;
    t->round.whole_t_max = 100000;
    t->round.seconded = 2;
    t->round.seconded_cells = 10000;
    t->round.estimate_stride = 8;

    t->windows.max_windows = 6;
    t->windows.window_weight = 64;
    t->windows.window_share = 8;
    t->windows.seed_block = 16;
    t->windows.seed_min = 8;
    t->windows.dir_filter = 1;
    t->windows.dir_half = 9;
    t->windows.dir_sig = 0.25;
    t->windows.dir_sig_max = 60;
    t->windows.turn_filter = 1;
    t->windows.turn_min_cells = 4000;
    t->windows.turn_keep = 0.9;
    t->windows.turn_margin = 6;
    t->windows.unexplained_min = 2;
    t->windows.unexplained_floor = 400;

    t->merge.merge_share = 0.6;
    t->merge.aliases = 1;
    t->merge.alias_small = 4;
    t->merge.alias_share = 0.75;
    t->merge.alias_turn = 3.0;
    t->merge.tent_pairs = 1;
    t->merge.tent_turn = 2.0;
    t->merge.recheck = 1;
    t->merge.recheck_small = 8;
    t->merge.recheck_max = 4000;
    t->merge.recheck_conf = 0.7;
    t->merge.recheck_deg = 10.0;

    t->split.pairs = 1;
    t->split.one = 1;
    t->split.deg = 5.0;
    t->split.min_deg = 0.5;
    t->split.shift = 4.0;
    t->split.iters = 3;
    t->split.block = 2;
    t->split.gain = 0.6;
    t->split.better = 0.75;
    t->split.early = 0.5;
    t->split.other = 0.5;
    t->split.seed_cost = 1.5;
    t->split.polish_max = 1000;

    t->mask.resolve_directions = 0;
    t->mask.rate_min = 0.5;
    t->mask.island_gaps = 1;

    t->reg.dense_rot = 2.0;

    t->sig.radius = 4;
    t->sig.window_cells = 2000;
    t->sig.min_known = 50;
    t->sig.null_cells = 300;
    t->sig.null_poses = 16;
    t->sig.null_shift = 2;
    t->sig.null_turn = 1.0;
    t->sig.unique_chance = 0.4;        /* 0.12 at the default max_chance   */
    t->sig.unique_conflict = 5.0 / 3;  /* 0.10 at the default max_conflict */
    t->sig.chance_min_cells = 100;
    t->sig.small_conflict = 5.0 / 3;   /* 0.10 at the default max_conflict */
    t->sig.stop_after = 2;
}
