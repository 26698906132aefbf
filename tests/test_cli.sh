#!/bin/sh
# test_cli.sh - runs every tests/cli/test_*.sh against $BRK (the brk binary).
# Each script exits non-zero on failure; TAP-like output.
set -u
: "${BRK:=build/brk}"
export BRK
here=$(dirname "$0")
pass=0
fail=0
for t in "$here"/cli/test_*.sh; do
    [ -e "$t" ] || continue
    if sh "$t"; then
        pass=$((pass + 1)); echo "ok - $(basename "$t")"
    else
        fail=$((fail + 1)); echo "not ok - $(basename "$t")"
    fi
done
echo "cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
