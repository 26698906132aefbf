#!/bin/sh
# check-params-docs.sh - the parameters written down in man/brk_param_set.3
# (name, default, bounds) and in README.md's table (name, default) are those
# of the library, as `brk params` prints them from src/params.c.
# Usage: scripts/check-params-docs.sh path/to/brk
set -eu
brk=${1:?usage: check-params-docs.sh BRK}
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
status=0
# name default lower upper, from the library (%g formatting).
"$brk" params | awk 'NR > 1 {
    b = $0; sub(/^[^[]*\[/, "", b); sub(/\].*$/, "", b); split(b, lu, /, */)
    printf "%s %s %s %s\n", $1, $2, lu[1], lu[2] }' | sort > "$tmp/lib"
[ -s "$tmp/lib" ] || { echo "check-params-docs: $brk params printed nothing" >&2; exit 1; }
# The same from the man page: ".It Cm name ..." then "Default D; bounds [L, U]".
awk '/^\.It Cm / {name = $3; next}
     name && /^Default / {
        d = $2; sub(/;$/, "", d)
        b = $0; sub(/^[^[]*\[/, "", b); sub(/\].*$/, "", b); split(b, lu, /, */)
        printf "%s %.6g %.6g %.6g\n", name, d, lu[1], lu[2]; name = "" }' \
    man/brk_param_set.3 | sort > "$tmp/man"
awk '{printf "%s %.6g %.6g %.6g\n", $1, $2, $3, $4}' "$tmp/lib" > "$tmp/lib6"
if ! cmp -s "$tmp/lib6" "$tmp/man"; then
    echo "check-params-docs: man/brk_param_set.3 differs from 'brk params' (scripts/update-param-docs.sh rewrites it):" >&2
    diff "$tmp/lib6" "$tmp/man" | sed 's/^/  /' >&2
    status=1
fi
# README rows "| `name` | default | ..." must give the library's default.
sed -n 's/^| `\([a-z_]*\)` | \([0-9.e+-]*\) |.*/\1 \2/p' README.md |
while read -r name def; do
    libdef=$(awk -v n="$name" '$1 == n {print $2}' "$tmp/lib")
    if [ -z "$libdef" ]; then
        echo "check-params-docs: README.md lists $name, which is no parameter" >&2
        echo fail > "$tmp/readme-failed"
    elif [ "$(awk -v a="$def" -v b="$libdef" 'BEGIN {d = a - b; if (d < 0) d = -d; m = b < 0 ? -b : b; print (d <= 1e-5 * m) ? 1 : 0}')" != 1 ]; then
        echo "check-params-docs: README.md says $name = $def, the library $libdef" >&2
        echo fail > "$tmp/readme-failed"
    fi
done
[ ! -e "$tmp/readme-failed" ] || status=1
[ $status -ne 0 ] || echo "check-params-docs: $(wc -l < "$tmp/lib" | tr -d ' ') parameters agree in brk params, brk_param_set(3) and README.md"
exit $status
