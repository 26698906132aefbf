#!/bin/sh
# test_register.sh - brk register: usage errors, a known transform recovered
# from a generated building and its turned copy (text and JSON), images,
# determinism by seed, rejection of noise (exit 1, JSON still written),
# empty maps and different resolutions.
set -u
: "${BRK:=build/brk}"
t=$(mktemp -d "${TMPDIR:-/tmp}/brk-cli-register.XXXXXX")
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
is_png() {
    [ "$(od -An -tu1 -N 8 "$1" | tr -s ' \n' '  ' | sed 's/^ //;s/ $//')" = \
      "137 80 78 71 13 10 26 10" ] || fail "$1 is not a PNG"
}
num() { # num FILE KEY: the first number after "KEY": in a JSON file
    grep -o "\"$2\": [-0-9.eE+]*" "$1" | head -n 1 | sed 's/.*: //'
}
near() { # near A B TOL: |A - B| <= TOL
    awk -v a="$1" -v b="$2" -v t="$3" \
        'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d <= t) }'
}

# A 170 x 130 building (walls 0, free 254, outside unknown 205) and the map
# M(x, y) = R(T(x, y)) of it turned by TH degrees: T maps map cells onto the
# reference, x' = cos x - sin y + TX, y' = sin x + cos y + TY.
TH=123.5 TX=150.25 TY=-40.5
awk -v th="$TH" -v tx="$TX" -v ty="$TY" -v dir="$t" 'BEGIN {
    W = 170; H = 130
    for (y = 0; y < H; y++) for (x = 0; x < W; x++) {
        v = 205
        if (x >= 5 && y >= 5 && x < W - 5 && y < H - 5) v = 254
        if ((x == 5 || x == 6 || x == W - 6 || x == W - 7) && y >= 5 && y < H - 5) v = 0
        if ((y == 5 || y == 6 || y == H - 6 || y == H - 7) && x >= 5 && x < W - 5) v = 0
        if ((x == 60 || x == 61) && y > 5 && y < H - 5 && !(y > 30 && y < 40)) v = 0
        if ((x == 118 || x == 119) && y > 5 && y < H - 5 && !(y > 85 && y < 95)) v = 0
        if ((y == 70 || y == 71) && x > 5 && x < 118 && !(x > 20 && x < 29) && !(x > 80 && x < 90)) v = 0
        if (x >= 30 && x <= 35 && y >= 90 && y <= 97) v = 0
        if (x >= 140 && x <= 142 && y >= 20 && y <= 40) v = 0
        if (x >= 95 && x <= 99 && y >= 20 && y <= 22) v = 0
        r[x, y] = v
    }
    f = dir "/ref.pgm"
    printf "P2\n%d %d\n255\n", W, H > f
    for (y = 0; y < H; y++) { for (x = 0; x < W; x++) printf "%d ", r[x, y] > f; printf "\n" > f }
    pi = atan2(0, -1); c = cos(th * pi / 180); s = sin(th * pi / 180)
    MW = 220; MH = 220
    f = dir "/map.pgm"
    printf "P2\n%d %d\n255\n", MW, MH > f
    for (y = 0; y < MH; y++) {
        for (x = 0; x < MW; x++) {
            rx = c * x - s * y + tx; ry = s * x + c * y + ty
            ix = int(rx + 0.5 + 1000) - 1000; iy = int(ry + 0.5 + 1000) - 1000
            v = 205
            if (ix >= 0 && iy >= 0 && ix < W && iy < H) v = r[ix, iy]
            printf "%d ", v > f
        }
        printf "\n" > f
    }
    # unrelated: random dots
    srand(7); f = dir "/noise.pgm"
    printf "P2\n120 120\n255\n" > f
    for (y = 0; y < 120; y++) { for (x = 0; x < 120; x++) printf "%d ", (rand() < 0.06 ? 0 : 254) > f; printf "\n" > f }
    f = dir "/empty.pgm"
    printf "P2\n40 30\n255\n" > f
    for (y = 0; y < 30; y++) { for (x = 0; x < 40; x++) printf "254 " > f; printf "\n" > f }
}'
printf 'image: ref.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n' > "$t/ref.yaml"
printf 'image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n' > "$t/map.yaml"
printf 'image: map.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n' > "$t/map10.yaml"

# help and usage errors
expect 0 "$BRK" register -h
has "$t/out" "usage: brk register"
[ -s "$t/err" ] && fail "-h wrote to stderr"
expect 0 "$BRK" register --help
expect 2 "$BRK" register
has "$t/err" "brk register:"
[ -s "$t/out" ] && fail "usage error wrote to stdout"
expect 2 "$BRK" register "$t/ref.pgm"
expect 2 "$BRK" register "$t/ref.pgm" "$t/map.pgm" "$t/map.pgm"
expect 2 "$BRK" register -s x "$t/ref.pgm" "$t/map.pgm"
expect 2 "$BRK" register -P no_such_param=1 "$t/ref.pgm" "$t/map.pgm"
expect 2 "$BRK" register -P dist_max=0 "$t/ref.pgm" "$t/map.pgm"
expect 2 "$BRK" register --initial 1,2 "$t/ref.pgm" "$t/map.pgm"
expect 2 "$BRK" register --no-such-option "$t/ref.pgm" "$t/map.pgm"
expect 2 "$BRK" register -o - "$t/ref.pgm" "$t/map.pgm"
has "$t/err" "brk register: images go to files; '-' is only for --json"
expect 2 "$BRK" register --overlay - "$t/ref.pgm" "$t/map.pgm"
has "$t/err" "brk register: images go to files; '-' is only for --json"
expect 2 "$BRK" register -s x "$t/ref.pgm" "$t/map.pgm"
has "$t/err" "brk register: --seed wants a whole number from 0 to 2^64-1, not 'x'"
expect 2 "$BRK" register "$t/ref.pgm"
has "$t/err" "brk register: needs REFERENCE and MAP"
expect 2 "$BRK" register --initial a,b,c "$t/ref.pgm" "$t/map.pgm"
has "$t/err" "brk register: --initial wants THETA_DEG,TX,TY, not 'a,b,c'"
expect 2 "$BRK" register "$t/ref.pgm" "$t/map.pgm" -j
has "$t/err" "brk register: option -j needs a value"
expect 0 "$BRK" register -h
has "$t/out" "usage: brk register"
expect 1 "$BRK" register "$t/ref.pgm" "$t/missing.pgm"
has "$t/err" "brk: "
has "$t/err" "missing.pgm"

# the known transform, text output with metres
expect 0 "$BRK" register "$t/ref.yaml" "$t/map.yaml"
has "$t/out" "theta"
has "$t/out" " m)"
has "$t/out" "confidence"
has "$t/out" "accepted   yes"

# JSON to a file and to stdout
expect 0 "$BRK" register -s 3 --json "$t/r.json" -o "$t/aligned.png" \
    --overlay "$t/overlay.png" "$t/ref.yaml" "$t/map.yaml"
has "$t/r.json" '"accepted": true'
has "$t/r.json" '"reason": ""'
has "$t/r.json" '"hypotheses": ['
has "$t/r.json" '"tx_m": '
near "$(num "$t/r.json" theta_deg)" "$TH" 0.5 ||
    fail "theta_deg $(num "$t/r.json" theta_deg), want $TH"
near "$(num "$t/r.json" tx)" "$TX" 1.5 || fail "tx $(num "$t/r.json" tx), want $TX"
near "$(num "$t/r.json" ty)" "$TY" 1.5 || fail "ty $(num "$t/r.json" ty), want $TY"
is_png "$t/aligned.png"
is_png "$t/overlay.png"
expect 0 "$BRK" info "$t/aligned.png"
has "$t/out" "170 x 130"
expect 0 "$BRK" register -s 3 --json - "$t/ref.yaml" "$t/map.yaml"
cmp -s "$t/out" "$t/r.json" || fail "--json - differs from --json FILE"
head -c 1 "$t/out" | grep -q '{' || fail "--json - printed more than JSON"
expect 0 "$BRK" register --seed 3 --json "$t/r2.json" "$t/ref.yaml" "$t/map.yaml"
cmp -s "$t/r.json" "$t/r2.json" || fail "same seed, different JSON"

# an initial guess with a narrow search
expect 0 "$BRK" register -P angle_range=5 -P shift_range=6 \
    --initial 121,148,-38 --json "$t/i.json" "$t/ref.yaml" "$t/map.yaml"
near "$(num "$t/i.json" theta_deg)" "$TH" 0.5 ||
    fail "with --initial: theta_deg $(num "$t/i.json" theta_deg)"

# rejection: exit 1, the reason on stderr, the JSON still written
expect 1 "$BRK" register --json "$t/n.json" "$t/ref.pgm" "$t/noise.pgm"
has "$t/err" "rejected"
has "$t/n.json" '"accepted": false'
grep -q '"reason": ""' "$t/n.json" && fail "rejected without a reason"

# nothing to register, different resolutions
expect 1 "$BRK" register "$t/ref.pgm" "$t/empty.pgm"
has "$t/err" "no occupied cell"
expect 1 "$BRK" register "$t/ref.yaml" "$t/map10.yaml"
has "$t/err" "0.05"
has "$t/err" "0.1"

# a full standard output is a failure, not a silent loss of the result
if [ -w /dev/full ]; then
    "$BRK" register "$t/ref.yaml" "$t/map.yaml" > /dev/full 2> "$t/err"
    [ $? -eq 1 ] || fail "register > /dev/full did not fail"
    has "$t/err" "brk: stdout: "
    "$BRK" register --json - "$t/ref.yaml" "$t/map.yaml" > /dev/full 2> "$t/err"
    [ $? -eq 1 ] || fail "register --json - > /dev/full did not fail"
fi

# issue 29, class 6: parameters and guesses that overflowed a float-to-integer
# conversion (seen by -fsanitize=float-cast-overflow, exit 99 under
# scripts/sanitize.sh): a rotation step finer than the map resolves is
# taken at the finest one that moves a cell (no 2^63 rotations, no 2.6 GB
# for 0.0001), and a guess far off the reference is refused.
expect 0 "$BRK" register -P angle_step=1e-300 "$t/ref.yaml" "$t/ref.yaml"
if [ -z "${ASAN_OPTIONS:-}" ]; then
    # 0.0001 degrees took 2.6 GB and 27 s on a 400 x 400 map: 300 MB now
    # hold it (ASan's shadow memory does not live under ulimit -v)
    ( ulimit -v 300000 && exec "$BRK" register -P angle_step=0.0001 \
        "$t/ref.yaml" "$t/ref.yaml" ) > "$t/out" 2> "$t/err" ||
        fail "register -P angle_step=0.0001 under 300 MB: $(cat "$t/err")"
fi
for i in 0,1e308,-1e308 0,1e12,0 0,0,-1e9; do
    expect 1 "$BRK" register -i "$i" -P shift_range=1000000 \
        -P angle_range=0 "$t/ref.yaml" "$t/map.yaml"
    has "$t/err" "initial shift"
    expect 1 "$BRK" register -i "$i" -P shift_range=5 "$t/ref.yaml" \
        "$t/map.yaml"
    has "$t/err" "where no cell of the map can meet the reference"
done
# a guess off the reference, but not absurdly, is tried (and rejected by
# the overlap); the true one registers
expect 1 "$BRK" register -i 0,300,-200 -P shift_range=5 "$t/ref.yaml" \
    "$t/map.yaml"
has "$t/err" "overlap 0.000 is below min_overlap"
expect 0 "$BRK" register -i "$TH,$TX,$TY" -P shift_range=5 "$t/ref.yaml" \
    "$t/map.yaml"

[ "$fails" -eq 0 ]
