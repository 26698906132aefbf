%BRK_DT_MANHATTAN  Manhattan distance to the nearest occupied cell (libbrk).
%   D = BRK_DT_MANHATTAN(M) returns, for every cell of the occupancy map M,
%   the exact L1 (taxicab) distance in cells to the nearest occupied cell:
%   0 on occupied cells, |dr| + |dc| elsewhere. D is an H x W double matrix
%   of the size of M. Where M has no occupied cell at all, every element
%   is Inf.
%
%   M is one of
%     - a logical H x W matrix: true is occupied (no copy is made);
%     - a uint8 H x W matrix of cell codes 0 free, 1 occupied, 2 unknown,
%       as brk_read_map returns in .occupancy (no copy); any other value is
%       an error (use logical(M) for a 0/255 mask);
%     - a double H x W matrix: nonzero is occupied, 0 free; NaN is an error
%       (libbrk:out_of_range). It is converted once into a uint8 copy;
%     - a map file name, or the struct brk_read_map returns.
%   Rows are y and columns x; the C library's cell (x, y), 0-based, is
%   M(y+1, x+1). Column-major storage is handed to the library as strides,
%   never transposed.
%
%   D = BRK_DT_MANHATTAN(M, 'class', 'uint32') returns a uint32 matrix
%   instead; cells with no occupied cell anywhere then hold intmax('uint32')
%   (4294967295, BRK_DT_INFINITY in C).
%
%   D = BRK_DT_MANHATTAN(M, 'max_dist', K) returns min(distance, K) for an
%   integer K >= 0 (Inf, the default, means no limit). With a finite K
%   there is no Inf (nor intmax) in D.
%
%   Both outputs are filled in place by the library; the result is exact
%   integer arithmetic and bit-identical on every platform. Library
%   parameters (for example 'max_cells') are accepted as name/value pairs
%   too.
%
%   Errors: libbrk:invalid_argument (wrong type: not logical, uint8, double
%   or char; complex, sparse, N-D or empty; a uint8 value other than 0, 1,
%   2), libbrk:out_of_range (NaN cell, bad max_dist), libbrk:too_large,
%   libbrk:io and libbrk:format (file names), libbrk:unknown_param.
%
%   Example:
%     M = false(5, 7); M(2, 3) = true;
%     D = brk_dt_manhattan(M);     % D(r, c) == abs(r - 2) + abs(c - 3)
%
%   See also BRK_READ_MAP, BRK_REGISTER_ARW, BRK_ANALYZE, BWDIST.

% This file holds the help text only; the function is brk_dt_manhattan.c.
