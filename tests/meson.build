# tests/meson.build - one executable per unit (tests/test_<unit>.c).
# Every test gets BRK_TEST_DATA and CMOCKA_MESSAGE_OUTPUT=TAP and speaks TAP.
# Suites: unit (fast), slow (randomized searches on real-sized maps), cli.
test_env = environment()
test_env.set('BRK_TEST_DATA', meson.current_source_dir() / 'data')
test_env.set('CMOCKA_MESSAGE_OUTPUT', 'TAP')

unit_tests = [
  'grid',
]
slow_tests = [
]

foreach name : unit_tests + slow_tests
  exe = executable('test_' + name, 'test_' + name + '.c',
    dependencies: [libbrk_internal_dep, cmocka_dep],
    install: false)
  test(name, exe,
    env: test_env,
    protocol: 'tap',
    suite: slow_tests.contains(name) ? 'slow' : 'unit',
    timeout: slow_tests.contains(name) ? 300 : 60)
endforeach

if get_option('cli')
  cli_env = environment()
  cli_env.set('BRK', brk_exe.full_path())
  cli_env.set('BRK_TEST_DATA', meson.current_source_dir() / 'data')
  test('cli', find_program('sh'),
    args: [files('test_cli.sh')],
    env: cli_env,
    depends: brk_exe,
    suite: 'cli',
    timeout: 600)
endif
