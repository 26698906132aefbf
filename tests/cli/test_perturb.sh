#!/bin/sh
# test_perturb.sh - brk perturb: outputs, determinism, usage errors, atomic
# output on failure, CARMEN logs plain and gzip-compressed.
set -u
: "${BRK:=build/brk}"
data=$(cd "$(dirname "$0")/../data" && pwd)
t=$(mktemp -d "${TMPDIR:-/tmp}/brk-cli-perturb.XXXXXX")
trap 'rm -rf "$t"' EXIT
trap 'exit 1' HUP INT PIPE TERM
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

# A 100 x 80 P2 floor plan: walls 0, free 254, two rooms and a pillar.
awk 'BEGIN {
    w = 100; h = 80; print "P2"; print w, h; print 255
    for (y = 0; y < h; y++) {
        line = ""
        for (x = 0; x < w; x++) {
            v = 254
            if (x < 2 || y < 2 || x >= w - 2 || y >= h - 2) v = 0
            if (x >= 40 && x <= 41 && (y < 30 || y > 42)) v = 0
            if (y >= 50 && y <= 51 && x > 41 && x < 70) v = 0
            if (x >= 15 && x <= 19 && y >= 15 && y <= 19) v = 0
            if (x >= 75 && x <= 77 && y >= 10 && y <= 35) v = 0
            line = line (x ? " " : "") v
        }
        print line
    }
}' > "$t/env.pgm"

# help and usage errors
expect 0 "$BRK" perturb -h
grep -q "usage: brk perturb" "$t/out" || fail "-h prints no usage on stdout"
expect 2 "$BRK" perturb
expect 2 "$BRK" perturb "$t/env.pgm"
expect 2 "$BRK" perturb --no-such-option "$t/env.pgm" "$t/o"
expect 2 "$BRK" perturb --bumps x "$t/env.pgm" "$t/o"
expect 2 "$BRK" perturb --bumps 2.5 "$t/env.pgm" "$t/o"
expect 2 "$BRK" perturb --pb 2 "$t/env.pgm" "$t/o"
expect 2 "$BRK" perturb -P nosuch=1 "$t/env.pgm" "$t/o"
expect 2 "$BRK" perturb -s -1 "$t/env.pgm" "$t/o"
expect 2 "$BRK" perturb --carmen "$data/perturb_room.log" "$t/o"
expect 2 "$BRK" perturb --carmen "$data/perturb_room.log" --resolution 0 "$t/o"
# the messages of the usage errors, the shared options' (cli_opts) too
expect 2 "$BRK" perturb -s x "$t/env.pgm" "$t/o"
has "$t/err" "brk perturb: -s wants a seed, not 'x'"
has "$t/err" "Try 'brk perturb -h'."
expect 2 "$BRK" perturb "$t/env.pgm"
has "$t/err" "brk perturb: give ENV and OUTDIR"
expect 2 "$BRK" perturb --carmen "$data/perturb_room.log" "$t/o" "$t/o2"
has "$t/err" "brk perturb: with --carmen give exactly one OUTDIR"
expect 2 "$BRK" perturb --carmen "$data/perturb_room.log" "$t/o"
has "$t/err" "brk perturb: --carmen needs --resolution R"
expect 2 "$BRK" perturb --resolution x "$t/env.pgm" "$t/o"
has "$t/err" "brk perturb: --resolution wants metres per cell > 0, not 'x'"
expect 2 "$BRK" perturb --bumps x "$t/env.pgm" "$t/o"
has "$t/err" "brk perturb: --bumps wants a number, not 'x'"
expect 2 "$BRK" perturb --pb 2 "$t/env.pgm" "$t/o"
has "$t/err" "brk perturb: --pb: "
expect 2 "$BRK" perturb "$t/env.pgm" "$t/o" -P
has "$t/err" "brk perturb: option -P needs a value"
expect 2 "$BRK" perturb -x "$t/env.pgm" "$t/o"
has "$t/err" "brk perturb: unknown option -x"
expect 2 "$BRK" perturb --no-such-option "$t/env.pgm" "$t/o"
has "$t/err" "brk perturb: unknown option '--no-such-option'"
many=
i=0
while [ $i -lt 65 ]; do many="$many -P salt=0"; i=$((i + 1)); done
# shellcheck disable=SC2086
expect 2 "$BRK" perturb $many "$t/env.pgm" "$t/o"
has "$t/err" "brk perturb: too many -P options"
[ -e "$t/o" ] && fail "a usage error created OUTDIR"

# outputs, and the same seed gives the same bytes
files="ref.pgm ref.yaml map.pgm map.yaml labels.png truth.json"
expect 0 "$BRK" perturb --bumps 2 --shift-max 3 -s 5 "$t/env.pgm" "$t/a"
expect 0 "$BRK" perturb --bumps 2 --shift-max 3 -s 5 -q "$t/env.pgm" "$t/b"
[ -s "$t/out" ] && fail "-q still printed: $(cat "$t/out")"
for f in $files; do
    [ -s "$t/a/$f" ] || fail "missing $f"
    cmp -s "$t/a/$f" "$t/b/$f" || fail "$f differs between two runs"
done
grep -q '"n_bn": ' "$t/a/truth.json" || fail "truth.json has no n_bn"
if command -v python3 >/dev/null 2>&1; then
    python3 -c 'import json, sys
t = json.load(open(sys.argv[1]))
assert t["n_bn"] == len(t["partitions"]) - 1
assert sum(p["cells"] for p in t["partitions"]) + t["unassigned_cells"] == t["occupied_cells"]
assert len(t["bumps"]) == 2' "$t/a/truth.json" || fail "truth.json inconsistent"
fi
grep -q '"bumps": \[' "$t/a/truth.json" || fail "truth.json has no bumps"
grep -q '^image: map.pgm$' "$t/a/map.yaml" || fail "map.yaml names no map.pgm"
head -c 8 "$t/a/labels.png" | od -An -c | grep -q 'P   N   G' ||
    fail "labels.png is not a PNG"
# IHDR: bit depth 16, colour type 0 (grey)
[ "$(od -An -tu1 -j24 -N2 "$t/a/labels.png" | tr -s ' ')" = " 16 0" ] ||
    fail "labels.png is not 16-bit grey"
expect 0 "$BRK" perturb --bumps 2 --shift-max 3 -s 6 "$t/env.pgm" "$t/c"
cmp -s "$t/a/map.pgm" "$t/c/map.pgm" && fail "another seed gave the same map"

# no bumps: the map is the reference
expect 0 "$BRK" perturb --bumps 0 "$t/env.pgm" "$t/z"
cmp -s "$t/z/ref.pgm" "$t/z/map.pgm" || fail "--bumps 0: map != reference"
grep -q '"n_bn": 0,' "$t/z/truth.json" || fail "--bumps 0: n_bn not 0"
# a frame change alone is no brokenness
expect 0 "$BRK" perturb --bumps 0 --frame-theta 40 --frame-tx 5 "$t/env.pgm" "$t/f"
grep -q '"n_bn": 0,' "$t/f/truth.json" || fail "frame change: n_bn not 0"

# into an existing directory: files replaced, nothing else touched
mkdir "$t/e" && echo keep > "$t/e/other.txt"
expect 0 "$BRK" perturb --bumps 2 --shift-max 3 -s 5 "$t/env.pgm" "$t/e/"
cmp -s "$t/a/map.pgm" "$t/e/map.pgm" || fail "existing OUTDIR: map differs"
[ -f "$t/e/other.txt" ] || fail "existing OUTDIR: other file removed"

# failures leave nothing behind
expect 1 "$BRK" perturb "$t/missing.pgm" "$t/m"
[ -e "$t/m" ] && fail "failure created OUTDIR"
grep -q "^brk: .*missing.pgm" "$t/err" || fail "error names no file: $(cat "$t/err")"
: > "$t/file"
expect 1 "$BRK" perturb "$t/env.pgm" "$t/file"
printf 'FLASER 3 1 1 1 0 0 0 0 0 0 1 h 1\nFLASER 3 1 1\n' > "$t/bad.log"
expect 1 "$BRK" perturb --carmen "$t/bad.log" --resolution 0.1 "$t/m"
grep -q "bad.log:2:" "$t/err" || fail "bad log: no file:line: $(cat "$t/err")"
[ -e "$t/m" ] && fail "bad log created OUTDIR"
gzip -c "$t/bad.log" > "$t/bad.log.gz"
expect 1 "$BRK" perturb --carmen "$t/bad.log.gz" --resolution 0.1 "$t/m"
grep -q "^brk: $t/bad.log.gz:2: " "$t/err" ||
    fail "bad gzip log: not named: $(cat "$t/err")"
[ -e "$t/m" ] && fail "bad gzip log created OUTDIR"
expect 1 "$BRK" perturb --step 100000 --bumps 5 "$t/env.pgm" "$t/e"
[ -f "$t/e/other.txt" ] && [ -f "$t/e/map.pgm" ] || fail "failure touched OUTDIR"
ls -a "$t" | grep -q -e 'tmp-' -e '^\.brk' && fail "temporary directory left behind"

# CARMEN logs, plain and gzip-compressed give the same bytes
expect 0 "$BRK" perturb --carmen "$data/perturb_room.log" --resolution 0.1 --bumps 1 "$t/l1"
gzip -c "$data/perturb_room.log" > "$t/room.log.gz"
expect 0 "$BRK" perturb --carmen "$t/room.log.gz" --resolution 0.1 --bumps 1 "$t/l2"
for f in $files; do
    cmp -s "$t/l1/$f" "$t/l2/$f" || fail "carmen: $f differs plain vs gzip"
done
grep -q '"generator": "brk_perturb_carmen"' "$t/l1/truth.json" ||
    fail "carmen: truth.json names no generator"
grep -q '^resolution: 0.1$' "$t/l1/ref.yaml" || fail "carmen: resolution"
ls -a "$t" | grep -q -e 'tmp-' -e '^\.brk' && fail "temporary directory left behind"

[ "$fails" -eq 0 ]
