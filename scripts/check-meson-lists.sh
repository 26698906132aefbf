#!/bin/sh
# check-meson-lists.sh - meson does not glob, the Makefile does: the source,
# test and man page lists of meson.build and tests/meson.build must name
# exactly the files in the tree, or the two builds differ. Exits 1 if not.
set -eu
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
status=0
check() { # check WHAT TREE-LIST MESON-LIST
    if ! cmp -s "$2" "$3"; then
        echo "check-meson-lists: $1 differ from the tree:" >&2
        comm -23 "$2" "$3" | sed 's/^/  missing in meson: /' >&2
        comm -13 "$2" "$3" | sed 's/^/  listed, not in tree: /' >&2
        status=1
    fi
}
ls src/*.c | sort > "$tmp/t"
grep -o "'src/[a-z0-9_]*\.c'" meson.build | tr -d "'" | sort > "$tmp/m"
check "library sources" "$tmp/t" "$tmp/m"
ls src/cli/*.c | sort > "$tmp/t"
grep -o "'src/cli/[a-z0-9_]*\.c'" meson.build | tr -d "'" | sort > "$tmp/m"
check "brk tool sources" "$tmp/t" "$tmp/m"
ls man/*.1 man/*.3 2>/dev/null | sort > "$tmp/t"
grep -o "'man/[A-Za-z0-9_.]*\.[13]'" meson.build | tr -d "'" | sort > "$tmp/m"
check "man pages" "$tmp/t" "$tmp/m"
ls tests/test_*.c | sed 's|tests/test_\(.*\)\.c|\1|' | sort > "$tmp/t"
{ sed -n '/^unit_tests = \[/,/^\]/p; /^slow_tests = \[/,/^\]/p; /^thread_tests = \[/,/^\]/p' tests/meson.build |
      grep -o "'[a-z0-9_]*'" | tr -d "'"
  grep -q "'test_abi.c'" tests/meson.build && echo abi
} | sort > "$tmp/m"
check "unit tests" "$tmp/t" "$tmp/m"
# meson >= 1.1 reads meson.options, Debian 12's meson 1.0 meson_options.txt.
if ! cmp -s meson.options meson_options.txt; then
    echo "check-meson-lists: meson.options and meson_options.txt differ" >&2
    status=1
fi
[ $status -ne 0 ] || echo "check-meson-lists: meson.build lists every source, test and man page"
exit $status
