% libbrk - map brokenness of 2-D occupancy grid maps (MATLAB and Octave).
%
% Maps
%   brk_read_map      - Read a ROS map_server YAML, PNG or PGM map.
%
% Algorithms
%   brk_dt_manhattan  - Manhattan distance to the nearest occupied cell.
%   brk_register_arw  - Rigid registration of a map onto a reference.
%   brk_analyze       - Partitions, verdict, degree of brokenness n_BN, T_G.
%
% Building and testing
%   make              - Build the MEX files (MATLAB or Octave).
%   tests/test_brk    - The binding's tests.
%
% Maps are given as file names, brk_read_map structs, or H x W logical,
% uint8 (cell codes 0 free, 1 occupied, 2 unknown) or double matrices; rows
% are y, columns x. Errors have the identifiers libbrk:<status>. See the
% help of each function, and the README's "MATLAB and Octave" section.
