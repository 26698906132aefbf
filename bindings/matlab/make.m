function make(varargin)
%MAKE  Build the libbrk MEX files, in MATLAB or in GNU Octave.
%   MAKE compiles brk_read_map, brk_dt_manhattan, brk_register_arw and
%   brk_analyze in this folder. Each MEX file has the whole C core
%   (../../src/*.c) compiled in, so no shared library has to be found at
%   run time. PNG support (-DBRK_HAVE_PNG, libpng) is switched on when
%   pkg-config finds libpng; without it PNG maps give libbrk:not_supported
%   and PGM and YAML maps still work.
%
%   MAKE('verbose') shows the compiler commands.
%
%   Then add this folder to the path:  addpath(fileparts(which('make')))
%
%   On MATLAB the files are built with -largeArrayDims; on Octave with
%   mkoctfile --mex (the .mex extension). From a shell, `make -C
%   bindings/matlab mex` does the same for Octave.
%
%   See also BRK_READ_MAP, BRK_DT_MANHATTAN, BRK_REGISTER_ARW, BRK_ANALYZE.

verbose = any(strcmpi(varargin, 'verbose'));
here = fileparts(mfilename('fullpath'));
root = fullfile(here, '..', '..');
core = dir(fullfile(root, 'src', '*.c'));
core = cellfun(@(f) fullfile(root, 'src', f), {core.name}, ...
               'UniformOutput', false);
flags = {['-I' fullfile(root, 'include')], ['-I' fullfile(root, 'src')]};
libs = {};
[st, ~] = system('pkg-config --exists libpng');
if st == 0
  [~, cf] = system('pkg-config --cflags libpng');
  [~, lf] = system('pkg-config --libs libpng');
  flags = [flags, {'-DBRK_HAVE_PNG'}, strsplit(strtrim(cf))];
  libs = strsplit(strtrim(lf));
else
  warning('libbrk:make', 'libpng not found: building without PNG support');
end
flags = flags(~cellfun(@isempty, flags));
libs = libs(~cellfun(@isempty, libs));
gateways = {'brk_read_map', 'brk_dt_manhattan', 'brk_register_arw', ...
            'brk_analyze'};
is_octave = exist('OCTAVE_VERSION', 'builtin') ~= 0;

if is_octave
  old = getenv('CFLAGS');
  % -fexceptions: Octave's errors are C++ exceptions unwinding through C.
  setenv('CFLAGS', '-std=c99 -O2 -fexceptions');
  cleanup = onCleanup(@() setenv('CFLAGS', old));
  for k = 1:numel(gateways)
    g = gateways{k};
    args = [{'--mex'}, flags, {'-o', fullfile(here, [g '.mex']), ...
            fullfile(here, [g '.c'])}, core, libs, {'-lm'}];
    if verbose
      args = [{'-v'}, args];
    end
    [out, status] = mkoctfile(args{:});
    if status ~= 0
      error('libbrk:make', 'building %s failed:\n%s', g, out);
    end
    fprintf('built %s\n', fullfile(here, [g '.mex']));
  end
else
  for k = 1:numel(gateways)
    g = gateways{k};
    args = [{'-largeArrayDims', 'CFLAGS=$CFLAGS -std=c99', ...
             '-outdir', here, '-output', g}, flags, ...
            {fullfile(here, [g '.c'])}, core, libs];
    if verbose
      args = [{'-v'}, args];
    end
    mex(args{:});
    fprintf('built %s\n', fullfile(here, [g '.' mexext]));
  end
end
end
