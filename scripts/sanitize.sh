#!/bin/sh
# sanitize.sh - the library, every unit test and the tool under the
# sanitizers and valgrind. Usage:
#
#   scripts/sanitize.sh [asan|valgrind|tsan|fuzz-regress|all]...   (default: all)
#
#   asan          library + unit tests + brk built with
#                 -fsanitize=address,undefined,float-cast-overflow
#                 -fno-sanitize-recover=all (gcc leaves float-cast-overflow
#                 out of "undefined")
#                 (gcc, or CC=clang); runs every tests/test_* (leaks are
#                 reported by LeakSanitizer) and tests/test_cli.sh with that
#                 brk. A sanitizer report exits 99, so the CLI tests tell it
#                 from the tool's own exit 1.
#   valgrind      plain -O1 -g build; every unit test under
#                 valgrind --error-exitcode=1 --leak-check=full, but
#                 test_analyze's large map (BRK_TEST_NO_LARGE=1: its
#                 generation alone takes many minutes there; ASan runs it)
#   tsan          -fsanitize=thread build of tests/test_threads (two
#                 threads on two contexts == a serial run), run clean
#   fuzz-regress  tests/fuzz: replays every seed and kept finding
#                 (make -C tests/fuzz regress), and fails every allocation
#                 of the readers, DT, registration and analysis in turn
#                 (alloc-fail); built with ASan + UBSan
#   all           the four above, in that order
#
# Build trees go to $SANITIZE_DIR (default: a new directory under
# ${TMPDIR:-/tmp}, removed at the end unless SANITIZE_KEEP=1). Prints the
# time of every part; exits non-zero when any part failed, after running
# the others.
set -u
cd "$(dirname "$0")/.." || exit 1
top=$PWD
CC=${CC:-gcc}
JOBS=${JOBS:-2}
if [ -n "${SANITIZE_DIR:-}" ]; then
    W=$SANITIZE_DIR
    mkdir -p "$W" || exit 1
else
    W=$(mktemp -d "${TMPDIR:-/tmp}/brk-sanitize.XXXXXX") || exit 1
    [ "${SANITIZE_KEEP:-0}" = 1 ] || trap 'rm -rf "$W"' EXIT
fi
SHARED=${BRK_SHARED_MAPS:-$(cd "$top/.." && pwd)/shared/maps}
export BRK_TEST_DATA="$top/tests/data" BRK_SHARED_MAPS="$SHARED"
export CMOCKA_MESSAGE_OUTPUT=${CMOCKA_MESSAGE_OUTPUT:-STDOUT}

failed=
now() { date +%s; }
report() { # part start status
    printf '=== sanitize %s: %s in %d s\n' "$1" "$3" $(($(now) - $2))
    [ "$3" = passed ] || failed="$failed $1"
}

# Runs every unit test binary of build tree $1 (with the prefix command in
# the remaining arguments), JOBS at a time, and prints their logs
# afterwards in order; non-zero if any failed.
run_units() {
    dir=$1
    shift
    rc=0
    for t in "$dir"/tests/test_*; do
        [ -x "$t" ] && printf '%s\n' "$t"
    done | xargs -n 1 -P "$JOBS" sh -c '
        for t; do :; done
        if "$@" > "$t.log" 2>&1; then
            : > "$t.ok"
        fi' sh "$@"
    for t in "$dir"/tests/test_*; do
        [ -x "$t" ] || continue
        echo "== $(basename "$t")"
        cat "$t.log"
        if [ ! -e "$t.ok" ]; then
            echo "FAILED: $(basename "$t")"
            rc=1
        fi
        rm -f "$t.log" "$t.ok"
    done
    return $rc
}

part_asan() {
    start=$(now)
    B=$W/asan
    flags="-O1 -g -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer"
    if ! make -s -j"$JOBS" B="$B" CC="$CC" CFLAGS="$flags" \
        LDFLAGS="-fsanitize=address,undefined,float-cast-overflow" tests cli; then
        report asan "$start" "failed (build)"
        return
    fi
    st=passed
    (
        export ASAN_OPTIONS="detect_leaks=1:exitcode=99:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1"
        export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=99"
        rc=0
        run_units "$B" || rc=1
        echo "== tests/test_cli.sh (brk built with ASan + UBSan)"
        BRK="$B/brk" sh tests/test_cli.sh || rc=1
        exit $rc
    ) || st=failed
    report asan "$start" "$st"
}

part_valgrind() {
    start=$(now)
    B=$W/plain
    if ! command -v valgrind > /dev/null 2>&1; then
        report valgrind "$start" "failed (valgrind is not installed)"
        return
    fi
    if ! make -s -j"$JOBS" B="$B" CC="$CC" CFLAGS="-O1 -g" tests; then
        report valgrind "$start" "failed (build)"
        return
    fi
    st=passed
    BRK_TEST_NO_LARGE=1
    export BRK_TEST_NO_LARGE
    run_units "$B" valgrind -q --error-exitcode=1 --leak-check=full \
        --track-origins=yes || st=failed
    unset BRK_TEST_NO_LARGE
    report valgrind "$start" "$st"
}

part_tsan() {
    start=$(now)
    B=$W/tsan
    # -DBRK_DT_NO_CLONES: the ifunc resolver of target_clones runs before
    # the TSan runtime is up and crashes at load (FINDINGS.md).
    if ! make -s -j"$JOBS" B="$B" CC="$CC" \
        CFLAGS="-O1 -g -fsanitize=thread -DBRK_DT_NO_CLONES" \
        LDFLAGS="-fsanitize=thread" "$B/tests/test_threads"; then
        report tsan "$start" "failed (build)"
        return
    fi
    st=passed
    TSAN_OPTIONS="halt_on_error=1:exitcode=66:second_deadlock_stack=1" \
        "$B/tests/test_threads" || st=failed
    report tsan "$start" "$st"
}

part_fuzz_regress() {
    start=$(now)
    st=passed
    # The replay drivers are built with ASan + UBSan too, so that a kept
    # input that corrupts memory without crashing still fails.
    ASAN_OPTIONS="detect_leaks=1:exitcode=99" \
    UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=99" \
        make -s -C tests/fuzz B="$W/fuzz" CC="$CC" \
        REPLAY_FLAGS="-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer" \
        regress alloc-fail || st=failed
    report fuzz-regress "$start" "$st"
}

[ $# -gt 0 ] || set -- all
for p in "$@"; do
    case $p in
    asan) part_asan ;;
    valgrind) part_valgrind ;;
    tsan) part_tsan ;;
    fuzz-regress) part_fuzz_regress ;;
    all) part_asan; part_valgrind; part_tsan; part_fuzz_regress ;;
    *) echo "usage: scripts/sanitize.sh [asan|valgrind|tsan|fuzz-regress|all]..." >&2; exit 2 ;;
    esac
done
if [ -n "$failed" ]; then
    echo "sanitize: FAILED:$failed"
    exit 1
fi
echo "sanitize: all passed"
