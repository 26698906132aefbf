# tests/meson.build - one executable per unit (tests/test_<unit>.c).
# Every test gets BRK_TEST_DATA; its exit status is its result (cmocka's is
# the number of failed tests). Not TAP: cmocka 1.1.5 (Debian 12) writes a
# skipped test as `not ok N # SKIP`, which meson counts as a failure, so
# the tests that skip without ../shared failed on a machine without it.
# Suites: unit (fast), slow (randomized searches on real-sized maps),
# threads (contexts used in parallel), cli.
test_env = environment()
test_env.set('BRK_TEST_DATA', meson.current_source_dir() / 'data')
# Tests may use ../shared/maps beside the source tree, and skip without it.
test_env.set('BRK_SHARED_MAPS', meson.project_source_root() / '..' / 'shared' / 'maps')

unit_tests = [
  'ctx',
  'dt_manhattan',
  'grid',
  'io',
  'jsonbuf',
  'mask',
  'params',
  'perturb',
  'report',
  'rng',
  'scale',
  'similarity',
  'split',
  'status',
  'strided',
]
slow_tests = [
  'analyze',
  'register_arw',
]

thread_tests = [
  'threads',
]

threads_dep = dependency('threads')
foreach name : unit_tests + slow_tests + thread_tests
  exe = executable('test_' + name, 'test_' + name + '.c',
    dependencies: [libbrk_internal_dep, cmocka_dep, threads_dep],
    install: false)
  suite = 'unit'
  if slow_tests.contains(name)
    suite = 'slow'
  elif thread_tests.contains(name)
    suite = 'threads'
  endif
  # Run from the source root, as `make check` does (examples/, tests/data).
  test(name, exe,
    env: test_env,
    workdir: meson.project_source_root(),
    protocol: 'exitcode',
    suite: suite,
    timeout: suite == 'unit' ? 60 : 300)
endforeach

# test_abi: only <brk.h> and the SHARED library, as a client sees it.
if get_option('default_library') != 'static'
  libbrk_shared = get_option('default_library') == 'both' ? libbrk.get_shared_lib() : libbrk
  test_abi = executable('test_abi', 'test_abi.c',
    include_directories: inc,
    link_with: libbrk_shared,
    dependencies: [cmocka_dep, m_dep],
    install: false)
  test('abi', test_abi, env: test_env, workdir: meson.project_source_root(),
    protocol: 'exitcode', suite: 'unit')
endif

if get_option('cli')
  cli_env = environment()
  cli_env.set('BRK', brk_exe.full_path())
  cli_env.set('BRK_TEST_DATA', meson.current_source_dir() / 'data')
  test('cli', find_program('sh'),
    args: [files('test_cli.sh')],
    env: cli_env,
    workdir: meson.project_source_root(),
    depends: brk_exe,
    suite: 'cli',
    timeout: 600)
endif
