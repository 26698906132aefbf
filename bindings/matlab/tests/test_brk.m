function test_brk()
%TEST_BRK  Tests of the libbrk MEX binding, for MATLAB and GNU Octave.
%   TEST_BRK runs every test below, prints PASS, FAIL or SKIP for each and
%   a summary line, and raises libbrk:test when one failed. Only assert
%   and try/catch are used, so it runs unchanged in both hosts:
%
%     octave --no-gui --no-window-system --norc --eval \
%       "addpath('bindings/matlab'); cd('bindings/matlab/tests'); test_brk"
%
%   The comparison with the CLI uses the brk tool at $BRK, or at
%   ../../../build/brk from this folder; it is skipped when neither exists.

here = fileparts(mfilename('fullpath'));
addpath(fullfile(here, '..'));
tests = {@t_read_map_yaml, @t_read_map_pgm_thresholds, ...
         @t_read_map_repo_fixtures, @t_read_map_warning, ...
         @t_dt_brute_force, @t_dt_column_major, @t_dt_classes, ...
         @t_dt_empty_and_max_dist, @t_dt_input_types, @t_dt_file_and_struct, ...
         @t_register_shift, @t_register_rot90_matrix, ...
         @t_register_input_types, @t_register_rejected, ...
         @t_register_matches_cli, ...
         @t_analyze_identical, @t_analyze_broken, @t_analyze_input_types, @t_analyze_struct_input, ...
         @t_analyze_matches_cli, @t_analyze_no_match, @t_analyze_significance, ...
         @t_analyze_walls, @t_errors, @t_errors_leave_no_state, ...
         @t_help};
npass = 0; nfail = 0; nskip = 0;
for k = 1:numel(tests)
  name = func2str(tests{k});
  if name(1) == '@'
    name = name(2:end);
  end
  try
    skip = tests{k}(here);
    if ischar(skip) && ~isempty(skip)
      fprintf('SKIP %s: %s\n', name, skip);
      nskip = nskip + 1;
    else
      fprintf('PASS %s\n', name);
      npass = npass + 1;
    end
  catch err
    fprintf('FAIL %s: %s\n', name, err.message);
    for s = 1:numel(err.stack)
      fprintf('       at %s line %d\n', err.stack(s).name, err.stack(s).line);
    end
    nfail = nfail + 1;
  end
end
fprintf('test_brk: %d passed, %d failed, %d skipped\n', npass, nfail, nskip);
if nfail > 0
  error('libbrk:test', '%d test(s) failed', nfail);
end
end

% ---- helpers --------------------------------------------------------------

function expect_error(f, id)
% Runs f and checks that it raises the error identifier id.
raised = false;
try
  f();
catch err
  raised = true;
  assert(strcmp(err.identifier, id), 'expected %s, got "%s": %s', id, ...
         err.identifier, err.message);
end
assert(raised, 'expected error %s, none raised', id);
end

function D = brute_dt(M)
% The L1 distance to the nearest nonzero element, by brute force.
[H, W] = size(M);
[r, c] = find(M);
D = inf(H, W);
if isempty(r)
  return;
end
for j = 1:W
  for i = 1:H
    D(i, j) = min(abs(r - i) + abs(c - j));
  end
end
end

function [img, maxval] = read_pgm(file)
% A PGM (P5 8 or 16 bit, or P2) as an H x W double matrix, rows top to
% bottom, read here without the library.
fid = fopen(file, 'rb');
assert(fid >= 0, 'cannot open %s', file);
b = fread(fid, Inf, 'uint8=>uint8')';
fclose(fid);
assert(numel(b) > 2 && b(1) == 'P' && any(b(2) == '25'), '%s: not P2/P5', file);
pos = 3;
nums = zeros(1, 3);
for k = 1:3
  while true  % whitespace and comments
    if any(b(pos) == [9 10 13 32])
      pos = pos + 1;
    elseif b(pos) == '#'
      while b(pos) ~= 10
        pos = pos + 1;
      end
    else
      break;
    end
  end
  e = pos;
  while b(e) >= '0' && b(e) <= '9'
    e = e + 1;
  end
  nums(k) = str2double(char(b(pos:e - 1)));
  pos = e;
end
w = nums(1); h = nums(2); maxval = nums(3);
if b(2) == '5'
  pos = pos + 1;  % one whitespace byte
  if maxval < 256
    v = double(b(pos:pos + w * h - 1));
  else
    r = double(b(pos:pos + 2 * w * h - 1));
    v = 256 * r(1:2:end) + r(2:2:end);
  end
else
  v = sscanf(char(b(pos:end)), '%d')';
  v = v(1:w * h);
end
img = reshape(v, w, h)';
end

function write_pgm(file, M)
% Writes a logical map as P5: occupied 0, free 254 (map_saver values).
img = uint8(254 * ones(size(M)));
img(M) = 0;
fid = fopen(file, 'wb');
assert(fid >= 0, 'cannot create %s', file);
fprintf(fid, 'P5\n%d %d\n255\n', size(M, 2), size(M, 1));
fwrite(fid, img', 'uint8');
fclose(fid);
end

function M = room(H, W)
% An asymmetric floor plan: outer walls, interior walls, a pillar, a desk.
M = false(H, W);
M([1 H], :) = true;
M(:, [1 W]) = true;
M(1:round(0.55 * H), round(0.35 * W)) = true;
M(round(0.7 * H), round(0.55 * W):W) = true;
M(round(0.3 * H):round(0.45 * H), round(0.75 * W)) = true;
M(round(0.8 * H):H, round(0.2 * W)) = true;
M(round(0.2 * H):round(0.2 * H) + 3, round(0.55 * W):round(0.55 * W) + 3) = true;
M(round(0.45 * H), round(0.05 * W):round(0.22 * W)) = true;
end

function M = shift_map(R, dx, dy)
% M(r, c) = R(r + dy, c + dx): map cell (x, y) lies on reference cell
% (x + dx, y + dy), so the transform is theta 0, tx dx, ty dy.
[H, W] = size(R);
M = false(H, W);
rs = max(1, 1 - dy):min(H, H - dy);
cs = max(1, 1 - dx):min(W, W - dx);
M(rs, cs) = R(rs + dy, cs + dx);
end

function M = break_map(R, deg, col0)
% The reference with everything right of column col0 rotated by deg
% degrees about its top-left corner and put back: a map with one bump.
[H, W] = size(R);
M = R;
M(:, col0:end) = false;
[r, c] = find(R(:, col0:end));
c = c + col0 - 1;
t = deg * pi / 180;
x = c - col0; y = r - 1;
xr = round(cos(t) * x - sin(t) * y) + col0;
yr = round(sin(t) * x + cos(t) * y) + 1;
ok = xr >= 1 & xr <= W & yr >= 1 & yr <= H;
M(sub2ind([H W], yr(ok), xr(ok))) = true;
end

function brk = brk_tool(here)
brk = getenv('BRK');
if isempty(brk)
  brk = fullfile(here, '..', '..', '..', 'build', 'brk');
end
if ~exist(brk, 'file')
  brk = '';
end
end

function d = scratch_dir()
d = tempname();
mkdir(d);
end

function txt = read_text(file)
fid = fopen(file, 'rb');
assert(fid >= 0, 'cannot open %s', file);
txt = fread(fid, Inf, 'char=>char')';
fclose(fid);
end

% ---- brk_read_map ---------------------------------------------------------

function skip = t_read_map_yaml(here)
skip = '';
file = fullfile(here, 'data', 'room.yaml');
map = brk_read_map(file);
img = read_pgm(fullfile(here, 'data', 'room.pgm'));
p = (255 - img) / 255;
assert(isequal(size(map.occupancy), [30 40]), 'size is H x W');
assert(map.width == 40 && map.height == 30, 'width and height');
assert(isa(map.occupancy, 'uint8') && islogical(map.occupied));
assert(isequal(map.occupied, p > 0.65), 'occupied cells');
assert(isequal(map.free, p < 0.196), 'free cells');
assert(isequal(map.unknown, ~(p > 0.65) & ~(p < 0.196)), 'unknown cells');
assert(isequal(map.occupancy, uint8(map.occupied) + 2 * uint8(map.unknown)));
% The lone dot of the fixture is at row 5, column 30: C cell (29, 4).
assert(map.occupied(5, 30) && ~map.occupied(4, 30) && ~map.occupied(5, 29));
assert(abs(map.resolution - 0.05) < 1e-12, 'resolution from the YAML');
assert(isequal(map.origin, [-1 -0.5 0]), 'origin from the YAML');
assert(strcmp(map.file, file));
end

function skip = t_read_map_pgm_thresholds(here)
skip = '';
file = fullfile(here, 'data', 'room.pgm');
map = brk_read_map(file);
img = read_pgm(file);
p = (255 - img) / 255;
assert(isequal(map.occupied, p > 0.65), 'default thresholds');
assert(map.resolution == 0, 'no resolution without YAML');
% The grey pixel (value 100, p = 0.61) is unknown by default and occupied
% with a lower occupied_thresh, given by its library parameter name.
assert(map.unknown(11, 34));
map2 = brk_read_map(file, 'occupied_thresh', 0.5);
assert(map2.occupied(11, 34));
assert(isequal(map2.occupied, p > 0.5));
map3 = brk_read_map(file, 'OCCUPIED_THRESH', 0.5);
assert(isequal(map3.occupied, map2.occupied), 'names are case-insensitive');
end

function skip = t_read_map_repo_fixtures(here)
% The maps the repository ships (tests/data, examples/*/) read as a plain
% MATLAB reading of their YAML and P5 image says: size, resolution, origin
% and the map_server trinary thresholds.
skip = '';
root = fullfile(here, '..', '..', '..');
dirs = {fullfile(root, 'tests', 'data'), fullfile(root, 'examples')};
sub = dir(fullfile(root, 'examples'));
for k = 1:numel(sub)
  if sub(k).isdir && sub(k).name(1) ~= '.'
    dirs{end + 1} = fullfile(root, 'examples', sub(k).name); %#ok<AGROW>
  end
end
n = 0;
for k = 1:numel(dirs)
  files = dir(fullfile(dirs{k}, '*.yaml'));
  for f = 1:numel(files)
    file = fullfile(dirs{k}, files(f).name);
    y = read_text(file);
    image = strtrim(regexp(y, 'image:\s*([^\r\n]+)', 'tokens', 'once'));
    res = str2double(regexp(y, 'resolution:\s*([-+0-9.eE]+)', 'tokens', 'once'));
    org = regexp(y, 'origin:\s*\[([^\]]*)\]', 'tokens', 'once');
    org = str2double(strsplit(org{1}, ','));
    occ = str2double(regexp(y, 'occupied_thresh:\s*([-+0-9.eE]+)', 'tokens', 'once'));
    fre = str2double(regexp(y, 'free_thresh:\s*([-+0-9.eE]+)', 'tokens', 'once'));
    neg = str2double(regexp(y, 'negate:\s*([0-9]+)', 'tokens', 'once'));
    mode = regexp(y, 'mode:\s*(\w+)', 'tokens', 'once');
    evalc('map = brk_read_map(file);');  % the nav2-trap fixture warns
    assert(abs(map.resolution - res) < 1e-12, '%s: resolution', file);
    assert(max(abs(map.origin - org)) < 1e-12, '%s: origin', file);
    [img, maxval] = read_pgm(fullfile(dirs{k}, image{1}));
    assert(isequal(size(map.occupancy), size(img)), '%s: size', file);
    if neg == 0 && (isempty(mode) || strcmp(mode{1}, 'trinary'))
      p = (maxval - img) / maxval;
      assert(isequal(map.occupied, p > occ), '%s: occupied cells', file);
      assert(isequal(map.free, p < fre), '%s: free cells', file);
    end
    n = n + 1;
  end
end
if n == 0
  skip = 'no YAML maps in tests/data or examples';
end
end

function skip = t_read_map_warning(here)
% The nav2 trap (grey 205 read as free through free_thresh 0.25) comes as
% a host warning with the id libbrk:warning.
skip = '';
d = scratch_dir();
cleanup = onCleanup(@() rmdir(d, 's'));
copyfile(fullfile(here, 'data', 'room.pgm'), fullfile(d, 'room.pgm'));
fid = fopen(fullfile(d, 'trap.yaml'), 'w');
fprintf(fid, ['image: room.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n' ...
              'negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n']);
fclose(fid);
lastwarn('');
txt = evalc('map = brk_read_map(fullfile(d, ''trap.yaml''));');
[msg, id] = lastwarn();
assert(strcmp(id, 'libbrk:warning'), 'warning id "%s"', id);
assert(~isempty(strfind(msg, '205')), 'warning text: %s', msg);
assert(map.free(25, 5) && nnz(map.unknown) == 1, '205 read as free');
% Turned into an error, the warning unwinds from the gateway only, after
% the library has closed the file: no descriptor is left open.
warning('error', 'libbrk:warning');
restore = onCleanup(@() warning('on', 'libbrk:warning'));
fd0 = open_fds();
for k = 1:50
  expect_error(@() brk_read_map(fullfile(d, 'trap.yaml')), 'libbrk:warning');
end
fd1 = open_fds();
assert(isnan(fd0) || fd1 - fd0 < 10, '%d descriptors leaked', fd1 - fd0);
clear restore;
% With the YAML of the fixture there is no warning.
lastwarn('');
txt = evalc('map = brk_read_map(fullfile(here, ''data'', ''room.yaml''));'); %#ok<NASGU>
[msg, id] = lastwarn(); %#ok<ASGLU>
assert(isempty(id), 'unexpected warning %s', id);
assert(map.unknown(25, 5));
end

% ---- brk_dt_manhattan -----------------------------------------------------

function skip = t_dt_brute_force(~)
skip = '';
rand('seed', 1); %#ok<RAND>
sizes = [1 1; 1 9; 9 1; 7 11; 13 5; 16 16; 3 40];
for k = 1:size(sizes, 1)
  for density = [0.02 0.1 0.5]
    M = rand(sizes(k, 1), sizes(k, 2)) < density;
    M(randi(numel(M))) = true;
    D = brk_dt_manhattan(M);
    assert(isa(D, 'double') && isequal(size(D), size(M)));
    assert(isequal(D, brute_dt(M)), 'DT of a %dx%d map', size(M, 1), ...
           size(M, 2));
  end
end
end

function skip = t_dt_column_major(~)
% Non-square maps: the DT of the transpose is the transpose of the DT,
% and a single occupied cell gives |r - r0| + |c - c0|.
skip = '';
rand('seed', 2); %#ok<RAND>
M = rand(6, 17) < 0.08;
M(2, 15) = true;
assert(isequal(brk_dt_manhattan(M'), brk_dt_manhattan(M)'));
E = false(5, 9);
E(2, 7) = true;
[c, r] = meshgrid(1:9, 1:5);
assert(isequal(brk_dt_manhattan(E), abs(r - 2) + abs(c - 7)));
end

function skip = t_dt_classes(~)
skip = '';
rand('seed', 3); %#ok<RAND>
M = rand(12, 7) < 0.1;
M(1) = true;
D = brk_dt_manhattan(M);
U = brk_dt_manhattan(M, 'class', 'uint32');
assert(isa(U, 'uint32') && isequal(double(U), D));
end

function skip = t_dt_empty_and_max_dist(~)
skip = '';
Z = false(4, 6);
D = brk_dt_manhattan(Z);
assert(all(isinf(D(:))) && all(D(:) > 0), 'Inf with no occupied cell');
U = brk_dt_manhattan(Z, 'class', 'uint32');
assert(all(U(:) == intmax('uint32')), 'intmax with no occupied cell');
assert(all(brk_dt_manhattan(Z, 'max_dist', 3) == 3));
M = false(20, 3);
M(1, 1) = true;
D3 = brk_dt_manhattan(M, 'max_dist', 5);
assert(isequal(D3, min(brute_dt(M), 5)));
assert(isequal(brk_dt_manhattan(M, 'max_dist', Inf), brute_dt(M)));
end

function skip = t_dt_input_types(~)
skip = '';
rand('seed', 4); %#ok<RAND>
L = rand(9, 14) < 0.15;
L(3) = true;
D = brk_dt_manhattan(L);
assert(isequal(brk_dt_manhattan(uint8(L)), D), 'uint8 codes');
assert(isequal(brk_dt_manhattan(double(L)), D), 'double 0/1');
X = double(L) .* (1 + 9 * rand(size(L)));
X(L) = -X(L);
assert(isequal(brk_dt_manhattan(X), D), 'double nonzero is occupied');
% Unknown cells (code 2) are not occupied.
C = uint8(L);
C(~L & rand(size(L)) < 0.3) = 2;
assert(isequal(brk_dt_manhattan(C), D), 'unknown is not occupied');
end

function skip = t_dt_file_and_struct(here)
skip = '';
file = fullfile(here, 'data', 'room.yaml');
map = brk_read_map(file);
D = brk_dt_manhattan(map.occupied);
assert(isequal(brk_dt_manhattan(file), D), 'file name input');
assert(isequal(brk_dt_manhattan(map), D), 'struct input');
assert(isequal(brk_dt_manhattan(map.occupancy), D), 'uint8 codes input');
assert(isequal(D, brute_dt(map.occupied)));
end

% ---- brk_register_arw -----------------------------------------------------

function skip = t_register_shift(~)
skip = '';
R = room(60, 80);
M = shift_map(R, 3, -2);
r = brk_register_arw(R, M, 'seed', 1);
assert(r.accepted && isempty(r.reason));
assert(abs(r.theta_deg) < 1, 'theta_deg %g', r.theta_deg);
assert(abs(r.theta - r.theta_deg * pi / 180) < 1e-12);
assert(abs(r.tx - 3) < 0.75 && abs(r.ty + 2) < 0.75, 'shift (%g, %g)', ...
       r.tx, r.ty);
assert(numel(r.hypotheses) >= 1);
h = r.hypotheses(1);
assert(h.theta == r.theta && h.tx == r.tx && h.ty == r.ty && ...
       h.score == r.score, 'hypotheses(1) is the result');
assert(ischar(r.json) && ~isempty(strfind(r.json, '"theta_deg"')));
% Deterministic for a seed.
r2 = brk_register_arw(R, M, 'seed', 1);
assert(isequal(r2.json, r.json) && r2.tx == r.tx && r2.theta == r.theta);
end

function skip = t_register_rot90_matrix(~)
% rot90 turns the map counter-clockwise on screen: map (row i, column j)
% is reference (row j, column W - i + 1), i.e. on 1-based [c; r; 1]
%   [0 -1 W+1; 1 0 0; 0 0 1],
% and in the C convention theta = 90 degrees, tx = W - 1, ty = 0.
skip = '';
R = room(50, 70);
W = size(R, 2);
M = rot90(R);
r = brk_register_arw(R, M, 'seed', 3);
assert(abs(mod(r.theta_deg + 180, 360) - 180 - 90) < 1, 'theta_deg %g', ...
       r.theta_deg);
assert(abs(r.tx - (W - 1)) < 0.75 && abs(r.ty) < 0.75, 'tx %g ty %g', ...
       r.tx, r.ty);
assert(max(max(abs(r.matrix - [0 -1 W+1; 1 0 0; 0 0 1]))) < 0.75);
% The matrix lays the map's occupied cells onto the reference's.
[i, j] = find(M);
p = round(r.matrix * [j'; i'; ones(1, numel(i))]);
ok = p(1, :) >= 1 & p(1, :) <= W & p(2, :) >= 1 & p(2, :) <= size(R, 1);
hit = R(sub2ind(size(R), p(2, ok), p(1, ok)));
assert(mean(hit) > 0.95, 'only %.2f of the cells land on walls', mean(hit));
end

function skip = t_register_input_types(~)
skip = '';
R = room(40, 56);
M = shift_map(R, -2, 1);
a = brk_register_arw(R, M, 'seed', 5);
b = brk_register_arw(uint8(R), uint8(M), 'seed', 5);
c = brk_register_arw(double(R), 7 * double(M), 'seed', 5);
assert(isequal(a, b) && isequal(a, c), 'logical, uint8, double agree');
% The initial guess is in the same convention as the result.
d = brk_register_arw(R, M, 'seed', 5, 'initial', [a.theta a.tx a.ty], ...
                     'angle_range', 2, 'shift_range', 2);
assert(abs(d.tx - a.tx) < 0.75 && abs(d.ty - a.ty) < 0.75);
end

function skip = t_register_rejected(~)
% A map of scattered dots has no good registration onto a room: either
% the library rejects it (libbrk:rejected, unless 'accept_rejected') or,
% with min_confidence 1, it must.
skip = '';
R = room(40, 56);
rand('seed', 6); %#ok<RAND>
M = rand(40, 56) < 0.03;
args = {'seed', 2, 'min_confidence', 1};
expect_error(@() brk_register_arw(R, M, args{:}), 'libbrk:rejected');
r = brk_register_arw(R, M, args{:}, 'accept_rejected', true);
assert(~r.accepted && ischar(r.reason) && ~isempty(r.reason));
end

function skip = t_register_matches_cli(here)
% The same files and seed give the JSON of `brk register --json`, byte for
% byte; and the CLI's --initial (degrees) is the MEX's 'initial' (radians).
skip = '';
brk = brk_tool(here);
if isempty(brk)
  skip = 'no brk tool (build it with make, or set BRK)';
  return;
end
d = scratch_dir();
cleanup = onCleanup(@() rmdir(d, 's'));
R = room(50, 64);
M = break_map(R, 0, 1);
M = shift_map(rot90(M, 2), 2, -1);
ref = fullfile(d, 'ref.pgm');
map = fullfile(d, 'map.pgm');
out = fullfile(d, 'out.json');
write_pgm(ref, R);
write_pgm(map, M);
for seed = [0 11]
  cmd = sprintf('"%s" register -s %d --json "%s" "%s" "%s" 2>&1', brk, seed, ...
                out, ref, map);
  [st, msg] = system(cmd);
  assert(st == 0, '%s failed: %s', cmd, msg);
  r = brk_register_arw(ref, map, 'seed', seed);
  assert(strcmp(strtrim(read_text(out)), strtrim(r.json)), ...
         'seed %d: MEX json differs from the CLI:\n%s\n%s', seed, r.json, ...
         read_text(out));
  assert(abs(abs(r.theta_deg) - 180) < 1, 'theta_deg %g', r.theta_deg);
end
cmd = sprintf(['"%s" register -s 1 --json "%s" --initial 170,60,50 ' ...
               '-P angle_range=20 -P shift_range=8 "%s" "%s" 2>&1'], brk, out, ...
              ref, map);
[st, msg] = system(cmd);
assert(st == 0, '%s failed: %s', cmd, msg);
r = brk_register_arw(ref, map, 'seed', 1, 'initial', [170 * pi / 180 60 50], ...
                     'angle_range', 20, 'shift_range', 8);
assert(strcmp(strtrim(read_text(out)), strtrim(r.json)), 'initial: json differs');
end

% ---- brk_analyze ----------------------------------------------------------

function skip = t_analyze_identical(~)
% A map against itself is not broken (docs/design.md, decision 3).
skip = '';
R = room(60, 80);
a = brk_analyze(R, R, 'seed', 1);
assert(ischar(a.verdict) && strcmp(a.verdict, 'ok'), 'verdict %s', a.verdict);
assert(a.n_bn == 0, 'n_bn %d', a.n_bn);
assert(numel(a.partitions) == 1 && a.t_global == 0);
assert(a.scale == 1, 'scale %g', a.scale);
assert(a.occupied_cells == nnz(R));
assert(isa(a.labels, 'uint16') && isequal(size(a.labels), size(R)));
assert(isequal(a.labels ~= 0, R), 'labels exactly on occupied cells');
p = a.partitions(1);
q = p.absolute;
assert(abs(q.theta) < 0.02 && abs(q.tx) < 0.75 && abs(q.ty) < 0.75);
assert(p.theta == 0 && p.theta_deg == 0 && p.tx == 0 && p.ty == 0);
assert(p.norm == 0 && a.unassigned_cells == nnz(a.labels == 65535));
% It passes its significance test well inside the default limits.
assert(p.conflict >= 0 && p.conflict <= 0.06, 'conflict %g', p.conflict);
assert(p.chance >= 0 && p.chance <= 0.3, 'chance %g', p.chance);
check_report(a, R);
end

function check_report(a, M)
% What must hold for any report of map M.
n = numel(a.partitions);
assert(any(strcmp(a.verdict, {'ok', 'partial', 'no_match'})), ...
       'verdict "%s"', a.verdict);
assert(~isempty(strfind(a.json, sprintf('"verdict": "%s"', a.verdict))));
if n == 0
  assert(strcmp(a.verdict, 'no_match'), 'no partitions but verdict %s', ...
         a.verdict);
  assert(isnan(a.n_bn) && isnan(a.t_global), 'n_bn and T_G undefined');
  assert(~isempty(strfind(a.json, '"n_bn": null')));
  assert(~isempty(strfind(a.json, '"t_global": null')));
else
  assert(~strcmp(a.verdict, 'no_match'), 'partitions but no_match');
  assert(a.n_bn == n - 1, 'n_bn is partitions - 1');
end
assert(a.scale == 1, 'rigid: scale %g', a.scale);
cells = [a.partitions.cells];
assert(all(diff(cells) <= 0), 'partitions largest first: %s', mat2str(cells));
assert(isequal(size(a.labels), size(M)));
assert(isequal(a.labels ~= 0, logical(M)), 'labels on occupied cells only');
assert(a.occupied_cells == nnz(M));
v = unique(a.labels(a.labels ~= 0));
assert(all(v <= n | v == 65535), 'labels are 1..n or 65535');
tg = 0;
for k = 1:n
  p = a.partitions(k);
  assert(nnz(a.labels == k) == p.cells, 'partition %d: cells', k);
  assert(abs(p.fraction - p.cells / a.occupied_cells) < 1e-12);
  assert(abs(p.theta_deg - p.theta * 180 / pi) < 1e-9);
  assert(abs(p.absolute.theta_deg - p.absolute.theta * 180 / pi) < 1e-9);
  assert(abs(p.norm - abs(atan2(sin(p.theta), cos(p.theta))) / pi) < 1e-9);
  if k > 1
    tg = tg + p.norm;
  end
  assert(isscalar(p.conflict) && isscalar(p.chance));
  assert(isnan(p.conflict) || (p.conflict >= 0 && p.conflict <= 1));
  assert(isnan(p.chance) || (p.chance >= 0 && p.chance <= 1));
end
assert(n == 0 || abs(a.t_global - tg) < 1e-12, 't_global is the sum of norms');
assert(a.unassigned_cells == nnz(a.labels == 65535));
assert(abs(a.unassigned_fraction - a.unassigned_cells / nnz(M)) < 1e-12);
end

function skip = t_analyze_broken(~)
skip = '';
R = room(60, 80);
M = break_map(R, 12, 45);
a = brk_analyze(R, M, 'seed', 1);
check_report(a, M);
assert(a.n_bn == 1, 'one bump gives n_bn 1, got %d', a.n_bn);
assert(abs(abs(a.partitions(2).theta_deg) - 12) < 1.5, 'relative %g deg', ...
       a.partitions(2).theta_deg);
end

function skip = t_analyze_input_types(~)
skip = '';
R = room(48, 64);
M = break_map(R, -9, 30);
a = brk_analyze(R, M, 'seed', 4);
b = brk_analyze(uint8(R), uint8(M), 'seed', 4);
c = brk_analyze(double(R), double(M), 'seed', 4);
assert(strcmp(a.json, b.json) && strcmp(a.json, c.json), 'json agrees');
assert(isequal(a.labels, b.labels) && isequal(a.labels, c.labels));
% Column-major handled: the transposed problem has the transposed labels.
t = brk_analyze(R', M', 'seed', 4);
check_report(t, M');
end

function skip = t_analyze_struct_input(here)
% A struct from brk_read_map carries the resolution along: the same JSON
% (metres included) as the file itself; the bare matrix gives the same
% partitions and labels, without metres.
skip = '';
files = {fullfile(here, 'data', 'room.yaml'), ...
         fullfile(here, '..', '..', '..', 'examples', 'tb3-world', 'map.yaml')};
for f = 1:numel(files)
  file = files{f};
  if ~exist(file, 'file')
    continue;
  end
  R = brk_read_map(file);
  M = R;
  M.occupancy = uint8(shift_map(R.occupied, 1, 2));
  M.occupancy(R.unknown & ~logical(M.occupancy)) = 2;
  a = brk_analyze(file, M, 'seed', 3);
  b = brk_analyze(R, M, 'seed', 3);
  assert(strcmp(a.json, b.json), '%s: file and struct inputs differ', file);
  assert(~isempty(strfind(a.json, '"resolution": 0.05')), 'metres in the JSON');
  c = brk_analyze(R.occupancy, M.occupancy, 'seed', 3);
  assert(isequal(c.labels, a.labels) && c.n_bn == a.n_bn);
  assert(isempty(strfind(c.json, '"resolution"')), 'no metres without one');
  check_report(a, M.occupancy == 1);
end
end

function skip = t_analyze_matches_cli(here)
skip = '';
brk = brk_tool(here);
if isempty(brk)
  skip = 'no brk tool (build it with make, or set BRK)';
  return;
end
[st, msg] = system(sprintf('"%s" analyze -h 2>&1', brk));
if st ~= 0
  skip = sprintf('%s analyze -h fails: %s', brk, strtrim(msg));
  return;
end
d = scratch_dir();
cleanup = onCleanup(@() rmdir(d, 's'));
R = room(60, 80);
M = break_map(R, 15, 40);
ref = fullfile(d, 'ref.pgm');
map = fullfile(d, 'map.pgm');
out = fullfile(d, 'out.json');
lab = fullfile(d, 'labels.png');
write_pgm(ref, R);
write_pgm(map, M);
for seed = [0 7]
  cmd = sprintf('"%s" analyze -s %d --json "%s" -l "%s" "%s" "%s" 2>&1', ...
                brk, seed, out, lab, ref, map);
  [st, msg] = system(cmd);
  assert(st == 0, '%s failed: %s', cmd, msg);
  a = brk_analyze(ref, map, 'seed', seed);
  cli = read_text(out);
  assert(strcmp(strtrim(cli), strtrim(a.json)), ...
         'seed %d: MEX json differs from the CLI:\n%s\n%s', seed, a.json, cli);
  % The CLI's labels image holds the same labels (when this host reads
  % 16-bit PNG).
  L = [];
  try
    L = imread(lab);
  catch err %#ok<NASGU>
  end
  if ~isempty(L)
    assert(isequal(uint16(L), a.labels), 'seed %d: labels differ', seed);
  end
  % The same maps given as matrices give the same bytes.
  b = brk_analyze(R, M, 'seed', seed);
  assert(strcmp(a.json, b.json), 'file and matrix inputs differ');
end
% The broken example the README opens with, when it is there, with a
% parameter given both ways.
ex = fullfile(here, '..', '..', '..', 'examples', 'tb3-world-broken');
ref = fullfile(ex, 'ref.yaml');
map = fullfile(ex, 'map.yaml');
if exist(ref, 'file') && exist(map, 'file')
  cmd = sprintf('"%s" analyze -s 3 -P min_partition=0.03 --json "%s" "%s" "%s" 2>&1', ...
                brk, out, ref, map);
  [st, msg] = system(cmd);
  assert(st == 0, '%s failed: %s', cmd, msg);
  a = brk_analyze(ref, map, 'seed', 3, 'min_partition', 0.03);
  assert(strcmp(strtrim(read_text(out)), strtrim(a.json)), ...
         'tb3-world-broken: MEX json differs from the CLI');
end
end

function skip = t_analyze_no_match(here)
% Two different buildings: no partition passes its significance test. The
% verdict is no_match, n_bn and t_global are NaN (null in the JSON), every
% occupied cell is unassigned, and `brk analyze` writes the same JSON and
% exits 3.
skip = '';
ex = fullfile(here, '..', '..', '..', 'examples');
ref = fullfile(ex, 'tb3-world', 'map.yaml');
map = fullfile(ex, 'aws-small-house', 'map.yaml');
if ~exist(ref, 'file') || ~exist(map, 'file')
  skip = 'examples/tb3-world or examples/aws-small-house is absent';
  return;
end
for seed = [0 1]
  a = brk_analyze(ref, map, 'seed', seed);
  assert(strcmp(a.verdict, 'no_match'), 'seed %d: verdict %s', seed, a.verdict);
  assert(isnan(a.n_bn) && isnan(a.t_global));
  assert(isempty(a.partitions) && isstruct(a.partitions));
  assert(isfield(a.partitions, 'conflict') && isfield(a.partitions, 'chance'));
  assert(a.unassigned_fraction == 1 && a.unassigned_cells == a.occupied_cells);
  assert(all(a.labels(:) == 0 | a.labels(:) == 65535));
  assert(numel(a.rounds) >= 1);
  check_report(a, brk_read_map(map).occupied);
end
brk = brk_tool(here);
if isempty(brk)
  return;  % the CLI comparison needs the brk tool
end
d = scratch_dir();
cleanup = onCleanup(@() rmdir(d, 's'));
out = fullfile(d, 'out.json');
cmd = sprintf('"%s" analyze -s 1 --json "%s" "%s" "%s" 2>&1', brk, out, ref, map);
[st, msg] = system(cmd);
assert(st == 3, '%s: exit status %d, not 3: %s', cmd, st, msg);
assert(strcmp(strtrim(read_text(out)), strtrim(a.json)), ...
       'no_match: MEX json differs from the CLI');
end

function skip = t_analyze_significance(~)
% The limits of the significance test and min_explained are library
% parameters given by name: no conflict or no chance agreement allowed
% leaves nothing, a partition dissolved with more of the map to explain
% leaves a partial result, and limits of 1 turn the test off.
skip = '';
R = room(60, 80);
M = break_map(R, 12, 45);
a = brk_analyze(R, M, 'seed', 1);
assert(strcmp(a.verdict, 'ok') && a.n_bn == 1);
assert(all([a.partitions.conflict] > 0 & [a.partitions.conflict] <= 0.06));
assert(all([a.partitions.chance] > 0 & [a.partitions.chance] <= 0.3));
for name = {'max_conflict', 'MAX_CHANCE'}
  b = brk_analyze(R, M, 'seed', 1, name{1}, 0);
  assert(strcmp(b.verdict, 'no_match'), '%s 0: verdict %s', name{1}, b.verdict);
  check_report(b, M);
end
b = brk_analyze(R, M, 'seed', 1, 'min_partition', 0.4, 'min_explained', 0.9);
assert(strcmp(b.verdict, 'partial'), 'verdict %s', b.verdict);
assert(b.n_bn == 0 && b.unassigned_fraction > 0.1);
check_report(b, M);
b = brk_analyze(R, M, 'seed', 1, 'min_partition', 0.4);
assert(strcmp(b.verdict, 'ok'), 'min_explained 0.5: verdict %s', b.verdict);
b = brk_analyze(R, M, 'seed', 1, 'max_conflict', 1, 'max_chance', 1);
assert(b.n_bn == 1 && all(isnan([b.partitions.conflict])) && ...
       all(isnan([b.partitions.chance])), 'test off: NaN');
c = brk_analyze(R, M, 'seed', 1, 'max_conflict', 0.06, 'max_chance', 0.3, ...
                'min_explained', 0.5, 'walls', 0);
assert(strcmp(c.json, a.json), 'the defaults given by name');
expect_error(@() brk_analyze(R, M, 'max_conflict', 2), 'libbrk:out_of_range');
expect_error(@() brk_analyze(R, M, 'min_explained', NaN), 'libbrk:out_of_range');
expect_error(@() brk_analyze(R, M, 'walls', 0.5), 'libbrk:out_of_range');
end

function skip = t_analyze_walls(here)
% 'walls', 1 also counts the unknown cells next to free space as occupied,
% in both maps; logical maps have no unknown cells, so nothing changes.
skip = '';
R = room(48, 64);
M = break_map(R, 10, 40);
a = brk_analyze(R, M, 'seed', 2);
b = brk_analyze(R, M, 'seed', 2, 'walls', 1);
assert(strcmp(a.json, b.json), 'walls on maps without unknown cells');
% A room drawn as free space in unknown: its outline becomes the walls.
C = 2 * ones(30, 40, 'uint8');
C(3:28, 3:38) = 0;
C(10, 10:20) = 1;
w = brk_analyze(C, C, 'seed', 1, 'walls', 1);
outline = 2 * (26 + 36);
assert(w.occupied_cells == 11 + outline, 'occupied %d', w.occupied_cells);
assert(nnz(w.labels(C == 2)) == outline && nnz(w.labels(C == 0)) == 0);
check_report(w, w.labels ~= 0);
ex = fullfile(here, '..', '..', '..', 'examples', 'tb3-world-broken');
if exist(fullfile(ex, 'map.yaml'), 'file')
  ref = fullfile(ex, 'ref.yaml');
  map = fullfile(ex, 'map.yaml');
  w = brk_analyze(ref, map, 'seed', 3, 'walls', 1);
  n = brk_analyze(ref, map, 'seed', 3);
  assert(w.occupied_cells > n.occupied_cells);
  assert(n.occupied_cells == nnz(brk_read_map(map).occupied));
  check_report(w, w.labels ~= 0);
end
end

% ---- errors ---------------------------------------------------------------

function skip = t_errors(here)
skip = '';
M = room(20, 30);
missing = fullfile(here, 'data', 'no-such-map.pgm');
expect_error(@() brk_read_map(missing), 'libbrk:io');
expect_error(@() brk_dt_manhattan(missing), 'libbrk:io');
expect_error(@() brk_analyze(missing, M), 'libbrk:io');
expect_error(@() brk_dt_manhattan(M, 'no_such_param', 1), ...
             'libbrk:unknown_param');
expect_error(@() brk_analyze(M, M, 'no_such_param', 1), ...
             'libbrk:unknown_param');
expect_error(@() brk_register_arw(M, M, 'dist_max', -1), ...
             'libbrk:out_of_range');
expect_error(@() brk_register_arw(M, M, 'arw_iterations', 2.5), ...
             'libbrk:out_of_range');
expect_error(@() brk_analyze(M, M, 'seed', -1), 'libbrk:out_of_range');
expect_error(@() brk_analyze(M, M, 'seed', 0.5), 'libbrk:out_of_range');
X = double(M);
X(3, 4) = NaN;
expect_error(@() brk_dt_manhattan(X), 'libbrk:out_of_range');
expect_error(@() brk_analyze(X, M), 'libbrk:out_of_range');
expect_error(@() brk_dt_manhattan(M, 'max_dist', -1), 'libbrk:out_of_range');
expect_error(@() brk_dt_manhattan(M, 'max_dist', NaN), 'libbrk:out_of_range');
% Wrong types.
expect_error(@() brk_dt_manhattan(int32(M)), 'libbrk:invalid_argument');
expect_error(@() brk_dt_manhattan(single(M)), 'libbrk:invalid_argument');
expect_error(@() brk_dt_manhattan({M}), 'libbrk:invalid_argument');
expect_error(@() brk_dt_manhattan(complex(X, 1)), 'libbrk:invalid_argument');
expect_error(@() brk_dt_manhattan(sparse(double(M))), ...
             'libbrk:invalid_argument');
expect_error(@() brk_dt_manhattan(true(3, 3, 2)), 'libbrk:invalid_argument');
expect_error(@() brk_dt_manhattan(false(0, 3)), 'libbrk:invalid_argument');
expect_error(@() brk_dt_manhattan(uint8(255 * M)), 'libbrk:invalid_argument');
expect_error(@() brk_dt_manhattan(), 'libbrk:invalid_argument');
expect_error(@() brk_dt_manhattan(M, 'class'), 'libbrk:invalid_argument');
expect_error(@() brk_dt_manhattan(M, 'class', 'single'), ...
             'libbrk:invalid_argument');
expect_error(@() brk_dt_manhattan(M, 3, 4), 'libbrk:invalid_argument');
expect_error(@() brk_analyze(M, M, 'min_partition', [1 2]), ...
             'libbrk:invalid_argument');
expect_error(@() brk_analyze(M), 'libbrk:invalid_argument');
expect_error(@() brk_register_arw(M, M, 'initial', [1 2]), ...
             'libbrk:invalid_argument');
expect_error(@() brk_read_map(42), 'libbrk:invalid_argument');
% No occupied cell to register.
expect_error(@() brk_analyze(M, false(size(M))), 'libbrk:empty');
% Over the max_cells limit.
expect_error(@() brk_dt_manhattan(M, 'max_cells', 100), 'libbrk:too_large');
% Structs of different resolutions.
a = struct('occupancy', uint8(M), 'resolution', 0.05, 'origin', [0 0 0]);
b = a;
b.resolution = 0.1;
expect_error(@() brk_analyze(a, b), 'libbrk:resolution');
end

function skip = t_errors_leave_no_state(~)
% Errors unwind through mexErrMsgIdAndTxt; nothing is cached, so a call
% after many failed ones behaves as the first (and the MX allocator gives
% everything back: the resident size does not grow with the failures).
skip = '';
M = room(40, 50);
D0 = brk_dt_manhattan(M);
X = double(M);
X(end) = NaN;
for k = 1:300
  try
    brk_register_arw(M, M, 'arw_iterations', 10, 'dist_max', -1);
  catch err %#ok<NASGU>
  end
  try
    brk_dt_manhattan(X);
  catch err %#ok<NASGU>
  end
end
assert(isequal(brk_dt_manhattan(M), D0));
% Raised while the context, both grids and the registration result are
% alive (libbrk:rejected), and in the option parser.
rand('seed', 8); %#ok<RAND>
N = rand(size(M)) < 0.03;
rss0 = rss_kb();
for k = 1:300
  try
    brk_register_arw(M, N, 'min_confidence', 1, 'arw_iterations', 20);
  catch err
    assert(strcmp(err.identifier, 'libbrk:rejected'), err.identifier);
  end
  try
    brk_analyze(M, false(size(M)));
  catch err %#ok<NASGU>
  end
  try
    brk_dt_manhattan(uint8(5 * M));
  catch err %#ok<NASGU>
  end
end
rss1 = rss_kb();
if ~isnan(rss0)
  assert(rss1 - rss0 < 4096, 'resident size grew by %d kB', rss1 - rss0);
end
end

function kb = rss_kb()
kb = NaN;
fid = fopen('/proc/self/status', 'r');
if fid < 0
  return;
end
while true
  line = fgetl(fid);
  if ~ischar(line)
    break;
  end
  if strncmp(line, 'VmRSS:', 6)
    kb = sscanf(line(7:end), '%d');
  end
end
fclose(fid);
end

function n = open_fds()
% Open descriptors of this process (Linux), NaN elsewhere.
n = NaN;
if exist('OCTAVE_VERSION', 'builtin')
  pid = getpid();
else
  pid = feature('getpid');
end
d = sprintf('/proc/%d/fd', pid);
if exist(d, 'dir')
  [st, out] = system(sprintf('ls %s | wc -l', d));
  if st == 0
    n = str2double(out);
  end
end
end

function skip = t_help(~)
skip = '';
names = {'brk_read_map', 'brk_dt_manhattan', 'brk_register_arw', ...
         'brk_analyze'};
for k = 1:numel(names)
  txt = evalc(['help ' names{k}]);
  assert(~isempty(strfind(upper(txt), upper(names{k}))) && ...
         ~isempty(strfind(txt, 'libbrk')), 'help %s: %s', names{k}, txt);
end
end
