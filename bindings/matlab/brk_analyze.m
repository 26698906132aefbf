%BRK_ANALYZE  Structural brokenness of a map against a reference (libbrk).
%   A = BRK_ANALYZE(REFERENCE, MAP) splits MAP into the partitions
%   L_1..L_n that are each consistent with REFERENCE but rotated or shifted
%   against each other (A. Birk, "A Quantitative Assessment of Structural
%   Errors in Grid Maps": register, mask, count). Maps are given as for
%   BRK_DT_MANHATTAN: logical, uint8 cell codes, double (nonzero occupied),
%   a file name, or a struct from BRK_READ_MAP. Reference first, as in the
%   CLI (`brk analyze REFERENCE MAP`).
%
%   Every partition found is tested against chance (its conflicts with
%   REFERENCE under its pose, and how well it fits at poses chosen by
%   chance); those that fail are dissolved and their cells unassigned.
%
%   A is a struct:
%     verdict              what is left, a char row: 'ok' (the partitions
%                          explain at least min_explained of MAP's occupied
%                          cells), 'partial' (they explain less) or
%                          'no_match' (no partition passed: nothing of MAP
%                          matches REFERENCE)
%     n_bn                 degree of brokenness: partitions - 1
%                          (0 for a map that is not broken); NaN when the
%                          verdict is 'no_match' (n_BN is undefined; null
%                          in the JSON)
%     t_global             T_G, the sum of the partitions' norms, a
%                          fraction; NaN on 'no_match', as n_bn
%     unassigned_fraction  share of MAP's occupied cells in no partition
%     occupied_cells       number of occupied cells of MAP
%     unassigned_cells     how many: occupied cells labelled 65535
%     seed                 the seed used (uint64)
%     scale                MAP's scale onto REFERENCE (map cells to
%                          reference cells); 1 for the rigid analysis
%     partitions           1 x (n_bn+1) struct array, largest first (1 x 0
%                          on 'no_match'), with the fields of the JSON's
%                          partitions:
%       cells              #L_k, occupied cells in the partition
%       fraction           #L_k / occupied_cells
%       theta, theta_deg   rotation relative to partition 1 (radians,
%                          degrees)
%       tx, ty             translation relative to partition 1 (cells)
%       norm               ||T_k|| = |wrap(theta)| / pi, in [0, 1]
%       score, confidence  of the partition's registration
%       conflict           its significance test: the share of the known
%                          cells around it that contradict REFERENCE under
%                          its pose (limit: parameter max_conflict)
%       chance             the mean share of its cells that agree at poses
%                          chosen by chance (limit: max_chance); conflict
%                          and chance are NaN when the test is off
%                          (max_conflict and max_chance 1)
%       absolute           the transform onto REFERENCE: theta, theta_deg,
%                          tx, ty (the C convention, see below) and matrix
%                          (the same on 1-based indices, 3 x 3)
%     labels               H x W uint16, the size of MAP: 0 not an occupied
%                          cell, k a cell of partitions(k), 65535 occupied
%                          but unassigned (the CLI's labels image)
%     rounds               struct array, one per registration round (score,
%                          region_cells, confidence, accepted, time)
%     time                 seconds spent
%     json                 the JSON text of `brk analyze --json`, the same
%                          bytes for the same files, parameters and seed
%
%   Partition indices are 1-based: partitions(1) is the anchor (the C
%   library's and the JSON's partition 0, "index": 0) and labels == k
%   selects partitions(k). All transforms act on 0-based cell coordinates
%   x = column - 1, y = row - 1, exactly as in C, the CLI, the JSON and
%   Python; the absolute one maps a cell of MAP onto REFERENCE:
%       x' = cos(theta) x - sin(theta) y + tx
%       y' = sin(theta) x + cos(theta) y + ty
%   and .absolute.matrix is the same map on 1-based [column; row; 1]
%   (see BRK_REGISTER_ARW):
%       [c_ref; r_ref; 1] = A.partitions(k).absolute.matrix * [c; r; 1]
%
%   Options (name/value pairs, names case-insensitive):
%     'seed', S     the PRNG seed (default 0, as the CLI); the result is a
%                   deterministic function of inputs, parameters and seed
%     any library parameter: 'min_partition', 'min_partition_cells',
%     'max_partitions', 'explained_weight', 'mask_dist', 'direction_tol',
%     'max_conflict' (0.06), 'max_chance' (0.3), 'min_explained' (0.5),
%     'walls' (1: the unknown cells next to free space count as occupied,
%     for maps that draw walls only as that edge; default 0), and the
%     registration parameters of BRK_REGISTER_ARW (`brk params` lists them
%     all)
%
%   A 'no_match' is a result, not an error (`brk analyze` exits 3 for it).
%
%   Errors: libbrk:empty (no occupied cell), libbrk:resolution (the two
%   files have different resolutions), libbrk:invalid_argument,
%   libbrk:unknown_param, libbrk:out_of_range, libbrk:io, libbrk:format,
%   libbrk:too_large.
%
%   Example:
%     A = brk_analyze('reference.yaml', 'map.yaml', 'seed', 1);
%     if strcmp(A.verdict, 'no_match')
%       disp('nothing of the map matches the reference');
%     else
%       fprintf('n_BN = %d, T_G = %.1f%%\n', A.n_bn, 100 * A.t_global);
%     end
%     imagesc(A.labels); axis image;
%
%   See also BRK_REGISTER_ARW, BRK_READ_MAP, BRK_DT_MANHATTAN.

% This file holds the help text only; the function is brk_analyze.c.
