%BRK_REGISTER_ARW  Rigid registration of a map onto a reference (libbrk).
%   R = BRK_REGISTER_ARW(REFERENCE, MAP) finds the rotation and shift that
%   best lay MAP onto REFERENCE (Birk and Carpin's map merging with an
%   Adaptive Random Walk over the full circle and every shift, scored by
%   Manhattan distance transforms). Both maps are given as for
%   BRK_DT_MANHATTAN: logical, uint8 cell codes, double (nonzero occupied),
%   a file name, or a struct from BRK_READ_MAP. They may differ in size.
%
%   R is a struct:
%     theta, theta_deg  rotation in radians and in degrees
%     tx, ty            translation in cells (see COORDINATES)
%     score             Psi_1 = -D_psi + c_lock * (agree - disagree)
%     confidence        in [0, 1]
%     accepted          true, or false when judged unreliable (see below)
%     reason            why it was rejected, '' when accepted
%     d_psi, agree, disagree, overlap, inlier_fraction, map_cells,
%     evaluations       the parts of the score and the search effort
%     matrix            3 x 3 homogeneous transform on 1-based indices
%     hypotheses        1 x K struct array of the ranked distinct
%                       hypotheses (theta, theta_deg, tx, ty, score,
%                       matrix); hypotheses(1) is the result itself
%     json              the JSON text of `brk register`
%
%   COORDINATES. theta, tx and ty are exactly the numbers of the C library,
%   the CLI and Python: they act on 0-based cell coordinates x = column - 1,
%   y = row - 1 and map a map cell onto a reference cell:
%       x' = cos(theta) x - sin(theta) y + tx
%       y' = sin(theta) x + cos(theta) y + ty
%   R.matrix is the same transform on MATLAB's 1-based [column; row; 1]:
%       [c_ref; r_ref; 1] = R.matrix * [c_map; r_map; 1]
%   for example  [r, c] = find(map);  p = R.matrix * [c'; r'; ones(1, numel(r))];
%   Since the y axis points down the rows, a positive theta turns the map
%   clockwise on screen.
%
%   Options (name/value pairs, names case-insensitive):
%     'seed', S          the PRNG seed (default 0, as the CLI). The same
%                        inputs, parameters and seed give the same result
%     'initial', [theta tx ty]
%                        start from this transform (radians, cells, in the
%                        convention above) instead of searching everything
%     'accept_rejected', TF
%                        false (default): a result the library judges
%                        unreliable raises libbrk:rejected, with the reason;
%                        true: it is returned with R.accepted false
%     any library parameter: 'c_lock', 'dist_max', 'arw_iterations',
%     'arw_restarts', 'arw_history', 'angle_step', 'levels', 'hypotheses',
%     'min_confidence', 'min_overlap', 'max_evaluations', 'angle_range',
%     'shift_range', 'max_cells', ... (`brk params` lists them all, with
%     bounds; they are the CLI's -P names and Python's keywords)
%
%   Errors: libbrk:rejected, libbrk:empty (a map without occupied cells),
%   libbrk:invalid_argument, libbrk:unknown_param, libbrk:out_of_range,
%   libbrk:io, libbrk:format, libbrk:too_large.
%
%   Example:
%     ref = brk_read_map('reference.yaml');
%     R = brk_register_arw(ref, 'map.yaml', 'seed', 1);
%     fprintf('%.2f deg, (%.1f, %.1f) cells\n', R.theta_deg, R.tx, R.ty);
%
%   See also BRK_ANALYZE, BRK_DT_MANHATTAN, BRK_READ_MAP.

% This file holds the help text only; the function is brk_register_arw.c.
