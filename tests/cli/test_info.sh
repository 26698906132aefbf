#!/bin/sh
# test_info.sh - brk info: text and JSON output, exit statuses, warnings,
# -P thresholds, -o output.
set -u
: "${BRK:=build/brk}"
data=$(cd "$(dirname "$0")/../data" && pwd)
t=$(mktemp -d "${TMPDIR:-/tmp}/brk-cli-info.XXXXXX")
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

# help and usage errors
expect 0 "$BRK" info -h
has "$t/out" "usage: brk info"
[ -s "$t/err" ] && fail "-h wrote to stderr"
expect 0 "$BRK" info --help
expect 2 "$BRK" info
has "$t/err" "brk info:"
[ -s "$t/out" ] && fail "usage error wrote to stdout"
expect 2 "$BRK" info "$data/room.yaml" "$data/room.pgm"
expect 2 "$BRK" info --no-such-option "$data/room.yaml"
expect 2 "$BRK" info -o
expect 2 "$BRK" info -P nonsense=1 "$data/room.yaml"
expect 2 "$BRK" info -P free_thresh=2 "$data/room.yaml"

# failures: exit 1 with "brk: FILE: message"
expect 1 "$BRK" info "$t/missing.yaml"
has "$t/err" "brk: $t/missing.yaml: "
printf 'P5\n4 4\n255\nabc' > "$t/short.pgm"
expect 1 "$BRK" info "$t/short.pgm"
has "$t/err" "$t/short.pgm: truncated"
printf 'image: room.pgm\nresolution: -1\n' > "$t/bad.yaml"
expect 1 "$BRK" info "$t/bad.yaml"
has "$t/err" "$t/bad.yaml: resolution"

# the YAML map: size, metres, origin, counts and shares
expect 0 "$BRK" info "$data/room.yaml"
has "$t/out" "12 x 8 cells (0.60 x 0.40 m)"
has "$t/out" "0.05 m/cell"
has "$t/out" "x -0.3 m, y -0.2 m"
has "$t/out" "occupied    31 (32.29%)"
has "$t/out" "free        29 (30.21%)"
has "$t/out" "unknown     36 (37.50%)"
[ -s "$t/err" ] && fail "room.yaml gave warnings: $(cat "$t/err")"

# plain numbers, not exponents
printf 'image: %s\nresolution: 0.1\norigin: [-10, 250.5, 1.5707963267948966]\n' "$data/room.pgm" > "$t/ten.yaml"
expect 0 "$BRK" info "$t/ten.yaml"
has "$t/out" "x -10 m, y 250.5 m, yaw 90.00 deg"
has "$t/out" "(1.20 x 0.80 m)"

# the bare image: no resolution, same cells
expect 0 "$BRK" info "$data/room.pgm"
has "$t/out" "resolution  unknown"
has "$t/out" "occupied    31 "

# the nav2 trap warns on stderr and still succeeds
expect 0 "$BRK" info "$data/room_nav2_trap.yaml"
has "$t/err" "brk: warning: "
has "$t/err" "36 cells of grey 205"
has "$t/err" "free_thresh"
has "$t/out" "unknown     0 (0.00%)"

# -P applies to images without YAML
expect 0 "$BRK" info -P free_thresh=0.25 "$data/room.pgm"
has "$t/out" "free        65 "
has "$t/err" "warning"

# JSON, to a file through -o
expect 0 "$BRK" info --json -o "$t/info.json" "$data/room.yaml"
[ -s "$t/out" ] && fail "-o still wrote to stdout"
has "$t/info.json" '"width": 12, "height": 8'
has "$t/info.json" '"resolution": 0.05'
has "$t/info.json" '"occupied": 31, "free": 29, "unknown": 36'
if command -v python3 >/dev/null 2>&1; then
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["origin"]["x"] == -0.3' "$t/info.json" ||
        fail "info.json is not the expected JSON"
fi
expect 0 "$BRK" info -j "$data/room.pgm"
has "$t/out" '"resolution": null'

# the walls of walls=1, and the hint where the occupied cells are few
# against the edge of free space (a SLAM map saved with graded values)
willow="$data/../../examples/willow-2010-turtlebot/willow-2010-02-18-0.10.yaml"
expect 0 "$BRK" info "$willow"
has "$t/out" "walls       544 with walls=0"
has "$t/out" "15313 with walls=1"
has "$t/out" "try -P walls=1"
expect 0 "$BRK" info -j "$willow"
has "$t/out" '"walls": {"0": 544, "1": 15313}'
expect 0 "$BRK" info "$data/room.yaml"
grep -q 'try -P walls' "$t/out" && fail "room.yaml: a hint at walls=1"

# issue 29, class 8: --json is always valid JSON. A resolution of 1.7e308
# makes an extent of inf (written null); a file name that is not UTF-8 has
# its stray bytes as \u00XX; valid UTF-8 and control bytes as JSON wants.
cp "$data/room.pgm" "$t/room.pgm"
printf 'image: room.pgm\nresolution: 1.7e308\norigin: [1e300, -1e300, 0]\n' \
    > "$t/huge.yaml"
expect 0 "$BRK" info --json "$t/huge.yaml"
has "$t/out" '"extent_m": [null, null]'
has "$t/out" '"resolution": 1.7e+308'
odd=$(printf 'x\377\303\251\300\257\tq"y.yaml')
cp "$data/room.yaml" "$t/$odd"
expect 0 "$BRK" info --json "$t/$odd"
has "$t/out" 'x\u00ff'"$(printf '\303\251')"'\u00c0\u00af\u0009q\"y.yaml"'
if command -v python3 > /dev/null 2>&1; then
    for f in "$t/huge.yaml" "$t/$odd"; do
        "$BRK" info --json "$f" | python3 -c 'import json, sys
json.loads(sys.stdin.buffer.read().decode("utf-8"))' ||
            fail "info --json $f is not valid JSON (UTF-8)"
    done
fi

[ "$fails" -eq 0 ]
