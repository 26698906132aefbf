#!/bin/sh
# check-manpages.sh - the manual covers the API and only the API
# (after curl's test1119):
#   - every BRK_API function of include/brk.h is named (.Nm) in the NAME
#     section of a page man/*.3;
#   - every function a page names with .Nm, .Fn or .Fo, and every BRK_*
#     identifier a page mentions, exists in include/brk.h;
#   - every .Xr NAME 3 / NAME 1 names a page of man/ or a link to one
#     (scripts/man-links.sh), or a system page outside libbrk;
#   - mandoc -Tlint reports no warning or error on man/*.1 man/*.3.
# Exits 1 on any problem, 2 if mandoc is missing.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
header=include/brk.h
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
status=0
fail() { echo "check-manpages: $*" >&2; status=1; }

pages=$(ls man/*.3 2>/dev/null || true)
[ -n "$pages" ] || { fail "no man/*.3 page"; exit 1; }

sed -n 's/^BRK_API .*[ *]\(brk_[a-z0-9_]*\)(.*/\1/p' "$header" | sort -u > "$tmp/api"
# Every identifier of the header: functions, types, macros, enum values.
grep -o '\<[Bb][Rr][Kk]_[A-Za-z0-9_]*' "$header" | sort -u > "$tmp/idents"

# .Nm names of the NAME sections.
for p in $pages; do
    awk '/^\.Sh NAME/ {n = 1; next} /^\.Sh / {n = 0}
         n && /^\.Nm / {sub(/^\.Nm +/, ""); sub(/ +,$/, ""); print $1}' "$p"
done | sort -u > "$tmp/named"
for f in $(comm -23 "$tmp/api" "$tmp/named"); do
    fail "$f has no man page (no .Nm $f in the NAME section of man/*.3)"
done

# Functions named besides a page's own name get a link page (man-links.sh).
sh scripts/man-links.sh > "$tmp/links"

# Names used by the pages must exist.
for p in man/*.1 $pages; do
    sed -n 's/^\.\(Nm\|Fn\|Fo\) \(brk_[a-z0-9_]*\).*/\2/p' "$p" | sort -u > "$tmp/used"
    for f in $(comm -23 "$tmp/used" "$tmp/idents"); do
        fail "$p names $f, which is not in $header"
    done
    grep -v '^\.Dt ' "$p" | grep -o '\<BRK_[A-Z0-9_]*' | sort -u > "$tmp/consts" || true
    for c in $(comm -23 "$tmp/consts" "$tmp/idents"); do
        fail "$p mentions $c, which is not in $header"
    done
    # Cross references inside the project must resolve.
    sed -n 's/^\.Xr \([A-Za-z0-9_.-]*\) \([0-9]\).*/\1 \2/p' "$p" |
    while read -r name sec; do
        case $name in
        brk*|libbrk*)
            [ -f "man/$name.$sec" ] || grep -q "^$name.$sec " "$tmp/links" ||
                echo "$name($sec)" ;;
        esac
    done | sort -u > "$tmp/dangling"
    if [ -s "$tmp/dangling" ]; then
        fail "$p refers to missing pages: $(tr '\n' ' ' < "$tmp/dangling")"
    fi
done

# Each page's EXAMPLES: the .Bd -literal blocks, with mdoc escapes undone,
# must compile as C99 against brk.h (-Werror). A block without main() is
# compiled as a translation unit of its own.
for p in $pages; do
    awk '/^\.Sh EXAMPLES/ {e = 1; next} /^\.Sh / {e = 0}
         e && /^\.Bd -literal/ {b = 1; n++; next} e && /^\.Ed/ {b = 0; next}
         e && b {print > (out "." n ".c")}' out="$tmp/ex" "$p"
    for c in "$tmp"/ex.*.c; do
        [ -e "$c" ] || continue
        sed -e 's/\\e/\\/g' -e 's/\\&//g' -e 's/\\(aq/\x27/g' -e 's/\\(dq/"/g' "$c" > "$tmp/example.c"
        if ! ${CC:-cc} -std=c99 -Wall -Wextra -Werror -pedantic -Iinclude \
                -c "$tmp/example.c" -o "$tmp/example.o" 2> "$tmp/cc.log"; then
            sed 's/^/    /' "$tmp/cc.log" >&2
            fail "$p: an EXAMPLES block does not compile"
        fi
        rm -f "$c"
    done
done

# The pages themselves: mandoc lint at WARNING level (STYLE notes pass).
# mandoc knows only its own list of .Lb names: "unknown library name:
# Lb libbrk" is expected and dropped.
if ! command -v mandoc >/dev/null 2>&1; then
    echo "check-manpages: mandoc is not installed" >&2
    exit 2
fi
mandoc -Tlint -Wwarning man/*.1 $pages > "$tmp/lint" 2>&1 || true
grep -v 'WARNING: unknown library name: Lb libbrk$' "$tmp/lint" > "$tmp/lint2" || true
if [ -s "$tmp/lint2" ]; then
    cat "$tmp/lint2" >&2
    fail "mandoc -Tlint -Wwarning reports problems (above)"
fi

if [ $status -eq 0 ]; then
    echo "check-manpages: $(wc -l < "$tmp/api" | tr -d ' ') functions documented in $(echo $pages | wc -w | tr -d ' ') pages; mandoc lint clean"
fi
exit $status
