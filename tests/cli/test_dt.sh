#!/bin/sh
# test_dt.sh - brk dt: exit statuses, usage errors, the 16-bit image and its
# values, --max, and that failing runs leave no output behind.
set -u
: "${BRK:=build/brk}"
data=$(cd "$(dirname "$0")/../data" && pwd)
t=$(mktemp -d "${TMPDIR:-/tmp}/brk-cli-dt.XXXXXX")
trap 'rm -rf "$t"' EXIT INT TERM
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
expect() { # expect STATUS command...
    want=$1; shift
    "$@" >"$t/out" 2>"$t/err"; got=$?
    [ "$got" -eq "$want" ] || fail "$* -> $got, want $want: $(cat "$t/err")"
}
has() { # has FILE TEXT
    grep -F -q -- "$2" "$1" || fail "$1 lacks '$2': $(cat "$1")"
}
bytes() { # bytes FILE OFFSET COUNT: decimal bytes on one line
    od -An -tu1 -j "$2" -N "$3" "$1" | tr -s ' \n' '  ' | sed 's/^ //;s/ $//'
}
samples() { # samples FILE COUNT: the last COUNT bytes (the PGM samples)
    tail -c "$2" "$1" | od -An -tu1 | tr -s ' \n' '  ' | sed 's/^ //;s/ $//'
}
is_png() { # the eight-byte PNG signature
    [ "$(bytes "$1" 0 8)" = "137 80 78 71 13 10 26 10" ] ||
        fail "$1 is not a PNG"
}
no_litter() { # no temporary files left in the directory
    for f in "$t"/*.tmp* "$t"/.brk*; do
        [ -e "$f" ] && fail "temporary file left: $f"
    done
}

# a 6 x 2 map: one occupied cell at (1, 0), one unknown cell at (4, 1)
printf 'P5\n6 2\n255\n\376\000\376\376\376\376\376\376\376\376\315\376' \
    > "$t/map.pgm"

# help and usage errors (status 2, message on stderr, nothing on stdout)
expect 0 "$BRK" dt -h
has "$t/out" "usage: brk dt"
[ -s "$t/err" ] && fail "-h wrote to stderr"
expect 0 "$BRK" dt --help
expect 2 "$BRK" dt "$t/map.pgm"
has "$t/err" "brk dt:"
has "$t/err" "-o"
[ -s "$t/out" ] && fail "usage error wrote to stdout"
expect 2 "$BRK" dt -o "$t/a.png"
expect 2 "$BRK" dt -o "$t/a.png" "$t/map.pgm" "$t/map.pgm"
expect 2 "$BRK" dt --no-such-option -o "$t/a.png" "$t/map.pgm"
expect 2 "$BRK" dt -o
expect 2 "$BRK" dt -m -3 -o "$t/a.png" "$t/map.pgm"
expect 2 "$BRK" dt --max 1.5 -o "$t/a.png" "$t/map.pgm"
expect 2 "$BRK" dt -P nonsense=1 -o "$t/a.png" "$t/map.pgm"
[ -e "$t/a.png" ] && fail "usage error wrote $t/a.png"

# the PNG: exists, is a PNG, 16-bit grey of the map's size
expect 0 "$BRK" dt -o "$t/d.png" "$t/map.pgm"
[ -s "$t/err" ] && fail "unexpected stderr: $(cat "$t/err")"
is_png "$t/d.png"
# IHDR: width 6, height 2, bit depth 16, colour type 0 (grey)
[ "$(bytes "$t/d.png" 16 10)" = "0 0 0 6 0 0 0 2 16 0" ] ||
    fail "IHDR is $(bytes "$t/d.png" 16 10)"
no_litter

# the values, through a 16-bit PGM (big-endian samples after the header)
expect 0 "$BRK" dt -o "$t/d.pgm" "$t/map.pgm"
[ "$(head -n 1 "$t/d.pgm")" = "P5" ] || fail "d.pgm is not a binary PGM"
grep -q '^65535$' "$t/d.pgm" || fail "d.pgm is not 16-bit"
[ "$(wc -c < "$t/d.pgm")" -gt 24 ] || fail "d.pgm is too short"
# row 0: 1 0 1 2 3 4; row 1: 2 1 2 3 4 5 (the unknown cell is no target)
[ "$(samples "$t/d.pgm" 24)" = \
  "0 1 0 0 0 1 0 2 0 3 0 4 0 2 0 1 0 2 0 3 0 4 0 5" ] ||
    fail "distances are $(samples "$t/d.pgm" 24)"
# --max truncates
expect 0 "$BRK" dt --max 2 -o "$t/m.pgm" "$t/map.pgm"
[ "$(samples "$t/m.pgm" 24)" = \
  "0 1 0 0 0 1 0 2 0 2 0 2 0 2 0 1 0 2 0 2 0 2 0 2" ] ||
    fail "truncated distances are $(samples "$t/m.pgm" 24)"
expect 0 "$BRK" dt -m 0 -o "$t/z.pgm" "$t/map.pgm"
[ "$(samples "$t/z.pgm" 24)" = \
  "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0" ] ||
    fail "--max 0 gives $(samples "$t/z.pgm" 24)"

# no occupied cell: 65535 everywhere, with a warning
printf 'P5\n3 1\n255\n\376\376\315' > "$t/empty.pgm"
expect 0 "$BRK" dt -o "$t/e.pgm" "$t/empty.pgm"
has "$t/err" "no occupied cell"
[ "$(samples "$t/e.pgm" 6)" = "255 255 255 255 255 255" ] ||
    fail "empty map gives $(samples "$t/e.pgm" 6)"

# a real map file (YAML)
if [ -e "$data/room.yaml" ]; then
    expect 0 "$BRK" dt -o "$t/room.png" "$data/room.yaml"
    is_png "$t/room.png"
fi

# failures: status 1, "brk: FILE: ...", and no output file at all
expect 1 "$BRK" dt -o "$t/f.png" "$t/missing.pgm"
has "$t/err" "brk: $t/missing.pgm: "
[ -e "$t/f.png" ] && fail "failed run left $t/f.png"
printf 'P5\n4 4\n255\nabc' > "$t/short.pgm"
expect 1 "$BRK" dt -o "$t/f.png" "$t/short.pgm"
has "$t/err" "$t/short.pgm"
[ -e "$t/f.png" ] && fail "failed run left $t/f.png"
expect 1 "$BRK" dt -o "$t/f.xyz" "$t/map.pgm"
has "$t/err" "$t/f.xyz"
[ -e "$t/f.xyz" ] && fail "failed run left $t/f.xyz"
expect 1 "$BRK" dt -o "$t/no/such/dir/f.png" "$t/map.pgm"
has "$t/err" "$t/no/such/dir/f.png"
# a failing run leaves an existing output as it was
cp "$t/d.png" "$t/keep.png"
expect 1 "$BRK" dt -o "$t/keep.png" "$t/missing.pgm"
cmp -s "$t/d.png" "$t/keep.png" || fail "failed run changed keep.png"
no_litter

[ "$fails" -eq 0 ]
