#!/bin/sh
# test_main.sh - brk's own options and exit statuses (brk(1) EXIT STATUS).
set -u
: "${BRK:?}"
fail=0
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
check() { # expected-status description command...
    want=$1; what=$2; shift 2
    "$@" >"$t/out" 2>"$t/err"
    got=$?
    if [ "$got" -ne "$want" ]; then
        echo "not ok - $what: exit $got, want $want"; fail=1
    fi
}
check 0 "brk -h" "$BRK" -h
grep -q '^usage: brk' "$t/out" || { echo "not ok - -h prints usage on stdout"; fail=1; }
[ -s "$t/err" ] && { echo "not ok - -h writes to stderr"; fail=1; }
check 0 "brk --help" "$BRK" --help
check 0 "brk -V" "$BRK" -V
grep -q '^brk [0-9]*\.[0-9]*\.[0-9]*' "$t/out" || { echo "not ok - -V prints the version"; fail=1; }
check 2 "no command" "$BRK"
grep -q '^usage: brk' "$t/err" || { echo "not ok - usage on stderr without a command"; fail=1; }
check 2 "unknown command" "$BRK" frobnicate
grep -q "unknown command 'frobnicate'" "$t/err" || { echo "not ok - unknown command named"; fail=1; }
check 2 "unknown option" "$BRK" -x
check 0 "brk params" "$BRK" params
for p in max_cells c_lock dist_max min_partition explained_weight bumps salt; do
    grep -q "^$p " "$t/out" || { echo "not ok - brk params lists $p"; fail=1; }
done
grep -q 'e+' "$t/out" && { echo "not ok - brk params prints exponents"; fail=1; }
check 2 "brk params with an argument" "$BRK" params extra
if [ -w /dev/full ]; then
    for a in -h -V params; do
        "$BRK" $a >/dev/full 2>"$t/err"
        got=$?
        [ "$got" -eq 1 ] || { echo "not ok - brk $a > /dev/full: exit $got, want 1"; fail=1; }
        grep -q '^brk: stdout: ' "$t/err" || { echo "not ok - brk $a names stdout"; fail=1; }
    done
fi
# issue 29, class 8: a full or closed standard output is reported once, by
# every command that prints to it
d=$(cd "$(dirname "$0")/../data" && pwd)
for a in "info $d/room.yaml" "info --json $d/room.yaml" \
    "register $d/room.yaml $d/room.yaml" \
    "register --json - $d/room.yaml $d/room.yaml" \
    "analyze $d/room.yaml $d/room.yaml" \
    "analyze --json - $d/room.yaml $d/room.yaml" \
    "perturb -s 1 $d/room.yaml $t/pp" params; do
    for how in full closed; do
        rm -rf "$t/pp"
        if [ $how = full ]; then
            [ -w /dev/full ] || continue
            "$BRK" $a >/dev/full 2>"$t/err"
        else
            "$BRK" $a >&- 2>"$t/err"
        fi
        got=$?
        [ "$got" -eq 1 ] || { echo "not ok - brk $a, stdout $how: exit $got, want 1"; fail=1; }
        n=$(grep -c '^brk: stdout: ' "$t/err")
        [ "$n" -eq 1 ] || { echo "not ok - brk $a, stdout $how: $n messages, want 1: $(cat "$t/err")"; fail=1; }
    done
done
exit $fail
