%BRK_READ_MAP  Read an occupancy grid map file (libbrk).
%   MAP = BRK_READ_MAP(FILE) reads a ROS map_server YAML file (with the
%   image it names, its thresholds, negate and mode), a PNG or a PGM (P2
%   or P5) image, chosen by content, and returns a struct:
%
%     occupancy   H x W uint8 cell codes: 0 free, 1 occupied, 2 unknown
%     occupied    H x W logical, occupancy == 1
%     free        H x W logical, occupancy == 0
%     unknown     H x W logical, occupancy == 2
%     resolution  metres per cell (0 when the file gives none)
%     origin      [x y yaw]: the ROS pose (metres, radians) of the
%                 bottom-left cell, [0 0 0] when the file gives none
%     width       W, the number of columns (cells along x)
%     height      H, the number of rows (cells along y)
%     file        FILE as given
%
%   Rows are y and columns x, as in the image: row 1 is the top row of the
%   image. The C library's cell (x, y), 0-based, is MAP.occupancy(y+1, x+1).
%
%   MAP (the struct itself), MAP.occupancy, MAP.occupied or FILE can be
%   passed wherever the other libbrk functions want a map. The struct also
%   carries the resolution and origin along.
%
%   Images without YAML are thresholded as map_server does: a pixel of
%   value v out of max is occupied when (max - v) / max > occupied_thresh
%   (0.65) and free when below free_thresh (0.196). Both, and max_cells,
%   can be given as name/value pairs:
%
%     MAP = BRK_READ_MAP(FILE, 'occupied_thresh', 0.5, 'max_cells', 1e8)
%
%   Option names are the library's parameter names (those of `brk params`
%   and of the CLI's -P name=value), case-insensitive.
%
%   Warnings of the library (for example a nav2 map whose unknown cells
%   are read as free) are issued as warnings with the id libbrk:warning.
%
%   Errors have the identifier libbrk:<status>: libbrk:io (the file cannot
%   be opened or read), libbrk:format (malformed file),
%   libbrk:not_supported (PNG in a build without libpng),
%   libbrk:too_large (over max_cells), libbrk:unknown_param,
%   libbrk:out_of_range, libbrk:invalid_argument.
%
%   Example:
%     map = brk_read_map('map.yaml');
%     imagesc(map.occupancy); axis image; colormap(gray);
%
%   See also BRK_DT_MANHATTAN, BRK_REGISTER_ARW, BRK_ANALYZE, MAKE.

% This file holds the help text only; the function is brk_read_map.c
% (compiled by make.m or `make -C bindings/matlab mex`).
