#!/bin/sh
# check-exports.sh - the exported API is the same in three places:
#   1. the BRK_API functions declared in include/brk.h,
#   2. the names in the version script src/libbrk.map,
#   3. the dynamic symbols each given shared library defines
#      (nm -D --defined-only), all in a LIBBRK_* version node;
# and tests/test_abi.c calls each of them.
# Usage: scripts/check-exports.sh LIBRARY.so [LIBRARY.so ...]
# With no argument, checks 1 against 2 only. Exits 1 on any difference.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
header=$top/include/brk.h
map=$top/src/libbrk.map
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
status=0

# Function names of the BRK_API declarations (the name is always on the
# BRK_API line, before the opening parenthesis).
sed -n 's/^BRK_API .*[ *]\(brk_[a-z0-9_]*\)(.*/\1/p' "$header" | sort > "$tmp/header"
[ -s "$tmp/header" ] || { echo "check-exports: no BRK_API function in $header" >&2; exit 1; }
# Names in the global: parts of every version node.
awk '/global:/ {g = 1; next} /local:/ {g = 0} /}/ {g = 0}
     g { gsub(/[ \t;]/, ""); if ($0 != "") print }' "$map" | sort > "$tmp/map"

compare() { # compare NAME-A FILE-A NAME-B FILE-B
    if ! cmp -s "$2" "$4"; then
        echo "check-exports: $1 and $3 differ:" >&2
        comm -23 "$2" "$4" | awk -v w="$1" '{print "  only in " w ": " $0}' >&2
        comm -13 "$2" "$4" | awk -v w="$3" '{print "  only in " w ": " $0}' >&2
        status=1
    fi
}
if [ "$(uniq -d "$tmp/map")" ]; then
    echo "check-exports: names listed twice in $map: $(uniq -d "$tmp/map" | tr '\n' ' ')" >&2
    status=1
fi
compare include/brk.h "$tmp/header" src/libbrk.map "$tmp/map"
# tests/test_abi.c calls every exported function through the shared library.
for f in $(cat "$tmp/header"); do
    grep -q "\<$f(" "$top/tests/test_abi.c" ||
        { echo "check-exports: tests/test_abi.c never calls $f" >&2; status=1; }
done

for lib in "$@"; do
    if [ ! -f "$lib" ]; then
        echo "check-exports: $lib: no such library" >&2
        status=1
        continue
    fi
    # Defined dynamic symbols other than the version nodes themselves.
    nm -D --defined-only "$lib" | awk '$2 != "A" {print $3}' > "$tmp/raw"
    sed 's/@.*//' "$tmp/raw" | sort -u > "$tmp/lib"
    compare include/brk.h "$tmp/header" "$lib" "$tmp/lib"
    unversioned=$(grep -v '@LIBBRK_' "$tmp/raw" || true)
    if [ -n "$unversioned" ]; then
        echo "check-exports: $lib: symbols outside a LIBBRK_ node: $unversioned" >&2
        status=1
    fi
    if nm -D --defined-only "$lib" | awk '{print $3}' | grep '^brki_' >/dev/null; then
        echo "check-exports: $lib exports internal brki_* symbols" >&2
        status=1
    fi
done
if [ $status -eq 0 ]; then
    echo "check-exports: $(wc -l < "$tmp/header" | tr -d ' ') functions agree in brk.h, libbrk.map${1:+ and $# librar$( [ $# -eq 1 ] && echo y || echo ies)}"
fi
exit $status
