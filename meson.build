# meson.build for libbrk; gives the same installed tree as the Makefile
# (.ci/run builds both and compares file lists, libbrk.pc and exports).
#
#   meson setup build-meson --libdir lib && meson compile -C build-meson
#   meson test -C build-meson            # suites: unit, slow, cli
#   meson install -C build-meson
#
# Meson does not glob: every source and test is listed here and in
# tests/meson.build, and scripts/check-meson-lists.sh (run by CI) checks
# the lists against the tree.
project('libbrk', 'c',
  version: run_command('sh', 'scripts/version.sh', check: true).stdout().strip(),
  license: 'BSD-2-Clause',
  meson_version: '>=1.0.0',
  default_options: [
    'c_std=c99',
    'warning_level=3',
    'werror=true',
    'buildtype=debugoptimized',
    'default_library=both',
  ])

cc = meson.get_compiler('c')
version = meson.project_version()
soversion = version.split('.')[0]

inc = include_directories('include')
src_inc = include_directories('include', 'src')

m_dep = cc.find_library('m', required: false)
png_dep = dependency('libpng', required: get_option('png'))

lib_c_args = []
if png_dep.found()
  lib_c_args += '-DBRK_HAVE_PNG'
endif

lib_sources = files(
  'src/analyze.c',
  'src/carmen.c',
  'src/ctx.c',
  'src/dt_manhattan.c',
  'src/grid.c',
  'src/io_pgm.c',
  'src/io_png.c',
  'src/io_read.c',
  'src/io_util.c',
  'src/io_write.c',
  'src/io_yaml.c',
  'src/jsonbuf.c',
  'src/mask.c',
  'src/merge.c',
  'src/params.c',
  'src/perturb.c',
  'src/register_arw.c',
  'src/registration.c',
  'src/report.c',
  'src/rng.c',
  'src/round.c',
  'src/scale.c',
  'src/scenario.c',
  'src/significance.c',
  'src/similarity.c',
  'src/split.c',
  'src/status.c',
  'src/tuning.c',
  'src/version.c',
  'src/windows.c',
)

mapfile = files('src/libbrk.map')
vflag = '-Wl,--version-script=@0@'.format(meson.current_source_dir() / 'src/libbrk.map')

libbrk = library('brk', lib_sources,
  version: version,
  soversion: soversion,
  c_args: lib_c_args,
  include_directories: src_inc,
  dependencies: [png_dep, m_dep],
  gnu_symbol_visibility: 'hidden',
  link_args: [vflag, '-Wl,--no-undefined'],
  link_depends: mapfile,
  install: true)

# For tests: the same objects in a static library, internal brki_* too.
libbrk_internal = static_library('brk_internal',
  objects: libbrk.extract_all_objects(recursive: false),
  dependencies: [png_dep, m_dep],
  install: false)
libbrk_internal_dep = declare_dependency(
  link_with: libbrk_internal,
  include_directories: src_inc,
  compile_args: lib_c_args,
  dependencies: [png_dep, m_dep])

libbrk_dep = declare_dependency(link_with: libbrk, include_directories: inc)
meson.override_dependency('libbrk', libbrk_dep)

install_headers('include/brk.h')

pkg = import('pkgconfig')
pkg.generate(libbrk,
  name: 'libbrk',
  filebase: 'libbrk',
  description: 'Map brokenness of 2D occupancy grid maps',
  version: version)

install_man(
  'man/brk.1',
  'man/brk_analyze.3',
  'man/brk_ctx_new.3',
  'man/brk_dt_manhattan.3',
  'man/brk_grid_new.3',
  'man/brk_grid_pair_resolution.3',
  'man/brk_grid_read.3',
  'man/brk_param_set.3',
  'man/brk_perturb.3',
  'man/brk_register_arw.3',
  'man/brk_strerror.3',
  'man/brk_version_number.3',
  'man/libbrk.3',
)

# man3 links: brk_ctx_free.3 -> brk_ctx_new.3 and so on, for every function
# a page names besides itself (the Makefile installs the same).
foreach l : run_command('sh', 'scripts/man-links.sh', check: true).stdout().strip().split('\n')
  if l != ''
    link = l.split(' ')
    install_symlink(link[0], pointing_to: link[1],
      install_dir: get_option('mandir') / 'man3')
  endif
endforeach

cli_sources = files(
  'src/cli/cli.c',
  'src/cli/cmd_analyze.c',
  'src/cli/cmd_dt.c',
  'src/cli/cmd_info.c',
  'src/cli/cmd_perturb.c',
  'src/cli/cmd_register.c',
  'src/cli/main.c',
)

if get_option('cli')
  # Linked statically, as the Makefile does, so that the tool runs from
  # the build tree and does not depend on where the library is installed.
  brk_exe = executable('brk', cli_sources,
    include_directories: inc,
    link_with: libbrk_internal,
    dependencies: [png_dep, m_dep],
    install: true)
endif

cmocka_dep = dependency('cmocka', required: get_option('tests'))
if cmocka_dep.found()
  subdir('tests')
endif

# Hardening (HARDENING.md): `meson compile -C BUILD sanitize` (ASan + UBSan,
# valgrind and TSan runs), `fuzz` (libFuzzer, clang) and `fuzz-regress`
# (corpora and allocation failures replayed), the same as the Makefile's.
run_target('sanitize', command: ['sh', files('scripts/sanitize.sh'), 'all'],
  env: {'SANITIZE_DIR': meson.current_build_dir() / 'sanitize'})
run_target('fuzz', command: ['make', '-C',
  meson.current_source_dir() / 'tests/fuzz',
  'B=' + meson.current_build_dir() / 'fuzz', 'fuzz'])
run_target('fuzz-regress', command: ['make', '-C',
  meson.current_source_dir() / 'tests/fuzz',
  'B=' + meson.current_build_dir() / 'fuzz', 'regress', 'alloc-fail'])
