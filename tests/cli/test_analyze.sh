#!/bin/sh
# test_analyze.sh - brk analyze: exit statuses and usage errors, the table,
# JSON (deterministic for a seed, on stdout or in a file), CSV rows appended
# under one header, the labels and overlay images, and errors that name the
# file.
set -u
: "${BRK:=build/brk}"
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
env_map="$root/examples/willow-2010-turtlebot/willow-2010-02-18-0.10.yaml"
t=$(mktemp -d "${TMPDIR:-/tmp}/brk-cli-analyze.XXXXXX")
trap 'rm -rf "$t"' EXIT INT TERM
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
expect() { # expect STATUS command... (sh has no locals: _names)
    _want=$1; shift
    "$@" >"$t/out" 2>"$t/err"; _got=$?
    [ "$_got" -eq "$_want" ] ||
        fail "$* -> $_got, want $_want: $(cat "$t/err")"
}
has() { # has FILE TEXT
    grep -F -q -- "$2" "$1" || fail "$1 lacks '$2': $(head -c 400 "$1")"
}
bytes() { # bytes FILE OFFSET COUNT: decimal bytes on one line
    od -An -tu1 -j "$2" -N "$3" "$1" | tr -s ' \n' '  ' | sed 's/^ //;s/ $//'
}
json_int() { # json_int FILE KEY: the first integer value of "KEY"
    sed -n "s/.*\"$2\": \([0-9-]*\).*/\1/p" "$1" | head -n 1
}

# help and usage errors (status 2, message on stderr, nothing on stdout)
expect 0 "$BRK" analyze -h
has "$t/out" "usage: brk analyze"
has "$t/out" "exit status 3"
[ -s "$t/err" ] && fail "-h wrote to stderr"
expect 0 "$BRK" analyze --help
expect 2 "$BRK" analyze
has "$t/err" "brk analyze:"
[ -s "$t/out" ] && fail "usage error wrote to stdout"
expect 2 "$BRK" analyze "$env_map"
expect 2 "$BRK" analyze "$env_map" "$env_map" "$env_map"
expect 2 "$BRK" analyze --no-such-option "$env_map" "$env_map"
expect 2 "$BRK" analyze -s minus-one "$env_map" "$env_map"
expect 2 "$BRK" analyze -P nonsense=1 "$env_map" "$env_map"
expect 2 "$BRK" analyze -P min_partition=2 "$env_map" "$env_map"
expect 2 "$BRK" analyze -l - "$env_map" "$env_map"
expect 2 "$BRK" analyze -j

# failures (status 1) name the file
expect 1 "$BRK" analyze "$t/missing.yaml" "$env_map"
has "$t/err" "brk: $t/missing.yaml"
printf 'P2\n4 3\n255\n254 254 254 254\n254 254 254 254\n254 254 254 254\n' \
    > "$t/empty.pgm"
expect 1 "$BRK" analyze "$env_map" "$t/empty.pgm"
has "$t/err" "$t/empty.pgm"
has "$t/err" "no occupied cell"
# the same image at another resolution
sed 's/^resolution:.*/resolution: 0.05/' "$env_map" |
    sed "s|^image: *|image: $(dirname "$env_map")/|" > "$t/other.yaml"
expect 1 "$BRK" analyze "$env_map" "$t/other.yaml"
has "$t/err" "0.1"
has "$t/err" "0.05"

# a reference against itself: verdict ok, n_BN 0
expect 0 "$BRK" analyze "$env_map" "$env_map"
has "$t/out" "verdict: ok"
has "$t/out" "n_BN"
has "$t/out" "T_G (%)"
[ "$(sed -n '4p' "$t/out" | awk '{print $1}')" = "0" ] ||
    fail "self: n_BN is not 0: $(cat "$t/out")"
[ -s "$t/err" ] && fail "self: stderr not empty: $(cat "$t/err")"

# two different buildings: no part matches, exit 3, and the JSON and CSV
# asked for are still written (n_bn null, an empty n_bn field)
house="$root/examples/aws-small-house/map.yaml"
tb3="$root/examples/tb3-world/map.yaml"
expect 3 "$BRK" analyze -j "$t/nm.json" -c "$t/nm.csv" "$tb3" "$house"
has "$t/err" "brk: $house: no part of it matches $tb3"
has "$t/out" "verdict: no_match"
has "$t/out" "n_BN undefined"
has "$t/nm.json" '"verdict": "no_match"'
has "$t/nm.json" '"n_bn": null'
has "$t/nm.json" '"t_global": null'
[ "$(sed -n '2p' "$t/nm.csv" | cut -d, -f4-6)" = "no_match,," ] ||
    fail "no_match CSV row: $(sed -n '2p' "$t/nm.csv")"
expect 3 "$BRK" analyze -j - "$tb3" "$house"
has "$t/out" '"verdict": "no_match"'
# the test off (both limits 1): partitions again, and exit 0
expect 0 "$BRK" analyze -P max_conflict=1 -P max_chance=1 "$tb3" "$house"
has "$t/out" "verdict: "
# a map whose partitions hold less than min_explained: partial, a warning
expect 0 "$BRK" analyze -P min_explained=1 "$env_map" "$env_map"
expect 0 "$BRK" analyze -P min_explained=1 "$root/examples/house-broken/ref.yaml" \
    "$root/examples/house-broken/map.yaml"
has "$t/out" "verdict: partial"
has "$t/err" "verdict partial"

# a map broken by one bump (brk perturb), with ground truth
"$BRK" perturb -s 1 --bumps 1 "$env_map" "$t/sc" >/dev/null 2>&1 ||
    fail "brk perturb failed"
if [ -s "$t/sc/truth.json" ]; then
    want=$(json_int "$t/sc/truth.json" n_bn)
    expect 0 "$BRK" analyze -s 7 -j "$t/a.json" -c "$t/rows.csv" \
        -l "$t/labels.png" -O "$t/overlay.png" "$t/sc/ref.yaml" \
        "$t/sc/map.yaml"
    has "$t/out" "||T_1|| (%)"
    has "$t/out" "||L_1|| (%)"
    has "$t/out" "unassigned:"
    got=$(json_int "$t/a.json" n_bn)
    [ "$got" = "$want" ] || fail "n_bn $got, truth $want"
    has "$t/a.json" '"t_global": '
    has "$t/a.json" '"unassigned_fraction": '
    has "$t/a.json" '"absolute": {'
    has "$t/a.json" '"theta_deg": '
    has "$t/a.json" '"tx_m": '
    has "$t/a.json" '"seed": 7'
    grep -q '"time_s"' "$t/a.json" && fail "times without --times"
    # the same seed gives the same bytes; JSON on stdout replaces the table
    expect 0 "$BRK" analyze -s 7 -j - "$t/sc/ref.yaml" "$t/sc/map.yaml"
    cmp -s "$t/out" "$t/a.json" || fail "JSON differs between runs"
    expect 0 "$BRK" analyze -s 7 -t -j - "$t/sc/ref.yaml" "$t/sc/map.yaml"
    has "$t/out" '"time_s": '
    # labels: a 16-bit grey PNG of the map's size
    [ "$(bytes "$t/labels.png" 0 8)" = "137 80 78 71 13 10 26 10" ] ||
        fail "labels is not a PNG"
    [ "$(bytes "$t/labels.png" 24 2)" = "16 0" ] ||
        fail "labels is not 16-bit grey: $(bytes "$t/labels.png" 24 2)"
    [ "$(bytes "$t/labels.png" 16 8)" = \
      "$(bytes "$t/sc/labels.png" 16 8)" ] ||
        fail "labels size differs from the map's"
    # overlay: an RGB PNG
    [ "$(bytes "$t/overlay.png" 25 1)" = "2" ] || fail "overlay is not RGB"
    # CSV: a header once, then one row per run
    expect 0 "$BRK" analyze -c "$t/rows.csv" "$t/sc/ref.yaml" \
        "$t/sc/map.yaml"
    [ "$(wc -l < "$t/rows.csv")" -eq 3 ] ||
        fail "CSV has $(wc -l < "$t/rows.csv") lines, want 3"
    [ "$(grep -c '^reference,map,seed,verdict,n_bn' "$t/rows.csv")" -eq 1 ] ||
        fail "CSV header not once"
    [ "$(sed -n '2p' "$t/rows.csv" | cut -d, -f5)" = "$want" ] ||
        fail "CSV n_bn: $(sed -n '2p' "$t/rows.csv")"
    # a failing run appends nothing
    expect 1 "$BRK" analyze -c "$t/rows.csv" "$t/missing.yaml" \
        "$t/sc/map.yaml"
    [ "$(wc -l < "$t/rows.csv")" -eq 3 ] || fail "failed run touched CSV"
    # a path with a comma is quoted
    cp "$t/sc/map.yaml" "$t/sc/m,1.yaml"
    expect 0 "$BRK" analyze -c "$t/rows.csv" "$t/sc/ref.yaml" \
        "$t/sc/m,1.yaml"
    has "$t/rows.csv" "\"$t/sc/m,1.yaml\""
fi
# scale_range: tb3-world drawn at 1.03 times its cells per metre and
# declared at 0.05 m a cell; the scale (map cells -> reference cells) is
# about 1 / 1.03, and rigid it is 1
tb3="$root/examples/tb3-world/map.yaml"
scaled="$root/tests/data/tb3_scaled_103.yaml"
if [ -f "$tb3" ]; then
    expect 0 "$BRK" analyze -s 1 -j "$t/rigid.json" "$tb3" "$scaled"
    has "$t/rigid.json" '"scale": 1,'
    expect 0 "$BRK" analyze -s 1 -P scale_range=0.05 -j "$t/scaled.json" \
        "$tb3" "$scaled"
    [ "$(json_int "$t/scaled.json" n_bn)" = 0 ] ||
        fail "scale_range=0.05: n_bn $(json_int "$t/scaled.json" n_bn)"
    s=$(sed -n 's/.*"scale": \([0-9.e+-]*\).*/\1/p' "$t/scaled.json" |
        head -n 1)
    awk -v s="$s" 'BEGIN { d = s * 1.03 - 1; exit !(d < 0.005 && d > -0.005) }' ||
        fail "scale_range=0.05: scale $s, want 1/1.03"
fi
for f in "$t"/*.tmp* "$t"/.brk*; do
    [ -e "$f" ] && fail "temporary file left: $f"
done

[ "$fails" -eq 0 ]
