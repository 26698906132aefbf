#!/bin/sh
# check-abi.sh - compares a built libbrk.so with the committed ABI baseline
# abi/libbrk.abi (abidw output of the last release) using abidiff from
# abigail-tools. Added functions are fine (a minor release); a change that
# breaks existing callers fails unless BRK_VERSION_MAJOR in include/brk.h
# moved past the baseline's soname major. See ABI.md.
#
#   scripts/check-abi.sh build/libbrk.so.1.0.0           check
#   scripts/check-abi.sh --update build/libbrk.so.1.0.0  rewrite the baseline
#
# The library must carry debug information (-g; both builds' defaults do).
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
baseline=$top/abi/libbrk.abi
update=0
if [ "${1:-}" = "--update" ]; then update=1; shift; fi
lib=${1:?usage: check-abi.sh [--update] LIBRARY.so}
for tool in abidw abidiff; do
    command -v $tool >/dev/null 2>&1 ||
        { echo "check-abi: $tool not found (apt-get install abigail-tools)" >&2; exit 2; }
done
[ -f "$lib" ] || { echo "check-abi: $lib: no such library" >&2; exit 1; }

if [ $update -eq 1 ]; then
    mkdir -p "$(dirname "$baseline")"
    abidw --headers-dir "$top/include" --no-corpus-path --no-comp-dir-path \
          --out-file "$baseline" "$lib"
    echo "check-abi: wrote $baseline from $lib"
    exit 0
fi
[ -f "$baseline" ] || { echo "check-abi: no baseline $baseline (make one with --update)" >&2; exit 1; }

major=$("$top/scripts/version.sh" | cut -d. -f1)
base_major=$(sed -n "s/.*soname='libbrk\.so\.\([0-9]*\)'.*/\1/p" "$baseline" | head -n1)
set +e
abidiff --headers-dir2 "$top/include" --no-added-syms "$baseline" "$lib" > "${TMPDIR:-/tmp}/check-abi.$$" 2>&1
rc=$?
set -e
report=$(cat "${TMPDIR:-/tmp}/check-abi.$$"); rm -f "${TMPDIR:-/tmp}/check-abi.$$"
if [ $((rc & 3)) -ne 0 ]; then
    echo "$report" >&2
    echo "check-abi: abidiff failed to run (status $rc)" >&2
    exit 1
fi
if [ $((rc & 8)) -ne 0 ]; then
    echo "$report"
    if [ -n "$base_major" ] && [ "$major" -gt "$base_major" ]; then
        echo "check-abi: incompatible changes, allowed: major version $base_major -> $major"
        exit 0
    fi
    echo "check-abi: INCOMPATIBLE ABI change against $baseline (major still $major)" >&2
    exit 1
fi
if [ $((rc & 4)) -ne 0 ]; then
    echo "$report"
    echo "check-abi: compatible ABI changes against the baseline (fine for a minor release)"
    exit 0
fi
echo "check-abi: $lib has the ABI of the baseline (libbrk.so.$base_major)"
