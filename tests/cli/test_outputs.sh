#!/bin/sh
# test_outputs.sh - how every command writes its files (issue 29):
#  1. staging: no file is written through a link planted at a temporary
#     name; an existing output keeps its mode, a new one gets 0666 less the
#     umask; devices, FIFOs and /dev/stdout are written in place, never
#     replaced; a link to a file stays a link;
#  2. all outputs of a run or none, and a failure leaves every existing
#     file as it was;
#  3. an output that is an input (or the image of an input YAML) is
#     refused, naming both;
#  8. messages name the user's path, never a temporary one; a 250-byte
#     output name works; concurrent CSV writers write one header; a full
#     disk leaves no new empty CSV.
set -u
: "${BRK:=build/brk}"
t=$(mktemp -d "${TMPDIR:-/tmp}/brk-cli-outputs.XXXXXX")
mounted=
cleanup() {
    [ -n "$mounted" ] && umount "$mounted" 2>/dev/null
    rm -rf "$t"
}
trap cleanup EXIT INT TERM
data=$(dirname "$0")/../data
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
lacks() { # lacks FILE TEXT
    grep -F -q -- "$2" "$1" && fail "$1 has '$2': $(cat "$1")"
}
mode() { stat -c %a "$1"; }
kind() { stat -c %F "$1"; }
no_litter() { # no_litter DIR: no staging file left
    for f in "$1"/.brk* "$1"/*.tmp*; do
        [ -e "$f" ] && fail "temporary file left: $f"
    done
}

cp "$data/room.pgm" "$data/room.yaml" "$t/"
expect 0 "$BRK" perturb -s 1 "$t/room.yaml" "$t/p"
ref=$t/p/ref.yaml map=$t/p/map.yaml
umask 022

# ---- 1. staging ----------------------------------------------------------

# A link planted at the old predictable name "<out>.tmp<pid>" (sh -c 'exec'
# keeps the pid) is never followed.
echo victim > "$t/victim"
sh -c 'ln -s "$2/victim" "$2/o.txt.tmp$$"; exec "$1" info -o "$2/o.txt" "$2/room.pgm"' \
    sh "$BRK" "$t" 2>"$t/err" || fail "info -o beside a planted link: $(cat "$t/err")"
[ "$(cat "$t/victim")" = victim ] || fail "planted link followed: victim overwritten"
[ -f "$t/o.txt" ] && [ ! -L "$t/o.txt" ] || fail "o.txt is not a plain file"
has "$t/o.txt" "size"
rm -f "$t"/o.txt.tmp*

# Modes: an existing 0600 output stays 0600, a new one is 0666 & ~umask.
for f in i.txt a.json l.png ov.ppm r.json al.pgm d.pgm; do
    echo old > "$t/$f"; chmod 600 "$t/$f"
done
expect 0 "$BRK" info -o "$t/i.txt" "$t/room.pgm"
expect 3 "$BRK" analyze --json "$t/a.json" --labels "$t/l.png" \
    --overlay "$t/ov.ppm" "$ref" "$map"
"$BRK" register --json "$t/r.json" -o "$t/al.pgm" "$ref" "$map" >/dev/null 2>&1
expect 0 "$BRK" dt -o "$t/d.pgm" "$t/room.pgm"
for f in i.txt a.json l.png ov.ppm r.json al.pgm d.pgm; do
    [ "$(cat "$t/$f")" != old ] || fail "$f not written"
    [ "$(mode "$t/$f")" = 600 ] || fail "$f: mode $(mode "$t/$f"), want 600"
done
(umask 027 && "$BRK" info -o "$t/new.txt" "$t/room.pgm") ||
    fail "info -o new.txt"
[ "$(mode "$t/new.txt")" = 640 ] || fail "new.txt: mode $(mode "$t/new.txt"), want 640"
(umask 027 && "$BRK" dt -o "$t/new.pgm" "$t/room.pgm") || fail "dt -o new.pgm"
[ "$(mode "$t/new.pgm")" = 640 ] || fail "new.pgm: mode $(mode "$t/new.pgm"), want 640"

# A link to a file: the file it names gets the output, the link stays.
echo old > "$t/real.txt"
ln -s real.txt "$t/link.txt"
expect 0 "$BRK" info -o "$t/link.txt" "$t/room.pgm"
[ -L "$t/link.txt" ] || fail "link.txt replaced by a file"
has "$t/real.txt" "size"

# Devices (a null device made here: tests run as root; skipped otherwise)
# and FIFOs are written in place.
if mknod "$t/null" c 1 3 2>/dev/null; then
    ln -s null "$t/null.pgm"
    expect 0 "$BRK" info -o "$t/null" "$t/room.pgm"
    expect 0 "$BRK" dt -o "$t/null.pgm" "$t/room.pgm"
    expect 3 "$BRK" analyze --json "$t/null" --labels "$t/null.pgm" "$ref" "$map"
    [ "$(kind "$t/null")" = "character special file" ] ||
        fail "the null device became a $(kind "$t/null")"
    [ -L "$t/null.pgm" ] || fail "null.pgm, a link to the device, replaced"
else
    echo "skip: mknod (not root)"
fi
mkfifo "$t/fifo.txt"
cat "$t/fifo.txt" > "$t/fifo.out" &
reader=$!
expect 0 "$BRK" info -o "$t/fifo.txt" "$t/room.pgm"
n=0 # the reader ends when brk closes the FIFO; never wait forever
while kill -0 "$reader" 2>/dev/null && [ "$n" -lt 50 ]; do
    sleep 0.1; n=$((n + 1))
done
kill "$reader" 2>/dev/null
wait "$reader" 2>/dev/null
[ -p "$t/fifo.txt" ] || fail "the FIFO became a $(kind "$t/fifo.txt")"
has "$t/fifo.out" "size"
# /dev/stdout, through a link in $t so that a brk that replaced its output
# would replace the link, not the system's /dev/stdout.
ln -s /dev/stdout "$t/so.txt"
[ "$("$BRK" info -o "$t/so.txt" "$t/room.pgm" | grep -c size)" = 1 ] ||
    fail "info -o /dev/stdout into a pipe"
[ -L "$t/so.txt" ] || fail "the link to /dev/stdout was replaced"
no_litter "$t"

# ---- 2. all outputs or none ----------------------------------------------

mkdir "$t/c2" "$t/c2/csvdir"
expect 1 "$BRK" analyze --json "$t/c2/o.json" --labels "$t/c2/x.png" \
    --csv "$t/c2/csvdir" "$ref" "$map"
has "$t/err" "$t/c2/csvdir"
[ -e "$t/c2/o.json" ] || [ -e "$t/c2/x.png" ] &&
    fail "analyze --csv DIR left o.json or x.png"
echo keep > "$t/c2/a.png"; echo keep > "$t/c2/ov.ppm"
expect 1 "$BRK" register --json "$t/c2/nodir/o.json" -o "$t/c2/a.png" \
    --overlay "$t/c2/ov.ppm" "$ref" "$map"
has "$t/err" "$t/c2/nodir/o.json"
[ "$(cat "$t/c2/a.png")" = keep ] && [ "$(cat "$t/c2/ov.ppm")" = keep ] ||
    fail "register with a bad --json replaced or deleted a.png / ov.ppm"
expect 0 "$BRK" perturb -s 2 "$t/room.yaml" "$t/c2/q"
cp -r "$t/c2/q" "$t/c2/qold"
rm "$t/c2/q/map.pgm"; mkdir "$t/c2/q/map.pgm"
expect 1 "$BRK" perturb -s 3 "$t/room.yaml" "$t/c2/q"
has "$t/err" "$t/c2/q/map.pgm"
for f in ref.yaml ref.pgm map.yaml labels.png truth.json; do
    cmp -s "$t/c2/q/$f" "$t/c2/qold/$f" || fail "failed perturb changed $f"
done
no_litter "$t/c2"
no_litter "$t/c2/q"

# ---- 3. an input is never an output --------------------------------------

mkdir "$t/c3"
expect 0 "$BRK" perturb -s 4 "$t/room.yaml" "$t/c3/d"
cp -r "$t/c3/d" "$t/c3/old"
expect 1 "$BRK" perturb -s 5 "$t/c3/d/map.yaml" "$t/c3/d"
has "$t/err" "$t/c3/d/map"
has "$t/err" "is the"
expect 1 "$BRK" perturb -s 5 "$t/c3/d/ref.yaml" "$t/c3/d"
has "$t/err" "$t/c3/d/ref.yaml"
for f in ref.yaml ref.pgm map.yaml map.pgm truth.json; do
    cmp -s "$t/c3/d/$f" "$t/c3/old/$f" || fail "perturb replaced its input's $f"
done
cp "$t/room.pgm" "$t/c3/r.pgm"; cp "$t/c3/r.pgm" "$t/c3/r.orig"
expect 1 "$BRK" dt -o "$t/c3/r.pgm" "$t/c3/r.pgm"
has "$t/err" "is the input $t/c3/r.pgm"
expect 1 "$BRK" info -o "$t/room.pgm" "$t/room.yaml"
has "$t/err" "$t/room.pgm: is the image of the input $t/room.yaml"
ln "$t/c3/r.pgm" "$t/c3/hard.pgm"
expect 1 "$BRK" info -o "$t/c3/hard.pgm" "$t/c3/r.pgm"
has "$t/err" "$t/c3/hard.pgm: is the input $t/c3/r.pgm"
cmp -s "$t/c3/r.pgm" "$t/c3/r.orig" || fail "an input was overwritten"
cp "$t/c3/old/map.pgm" "$t/c3/m.orig"
expect 1 "$BRK" register -o "$t/c3/d/map.pgm" "$t/c3/d/ref.yaml" "$t/c3/d/map.yaml"
has "$t/err" "$t/c3/d/map.pgm: is the image of the input $t/c3/d/map.yaml"
expect 1 "$BRK" analyze --labels "$t/c3/d/ref.pgm" "$t/c3/d/ref.yaml" "$t/c3/d/map.yaml"
has "$t/err" "$t/c3/d/ref.pgm"
expect 1 "$BRK" analyze -c "$t/c3/d/ref.yaml" "$t/c3/d/ref.yaml" "$t/c3/d/map.yaml"
has "$t/err" "is the input"
for f in ref.yaml ref.pgm map.yaml map.pgm; do
    cmp -s "$t/c3/d/$f" "$t/c3/old/$f" || fail "$f, an input, was overwritten"
done

# ---- 8. messages and names -----------------------------------------------

mkdir "$t/c8"
expect 1 "$BRK" analyze --labels "$t/c8/x.bmp" "$ref" "$map"
has "$t/err" "$t/c8/x.bmp: unknown image extension"
lacks "$t/err" ".brk"
lacks "$t/err" ".tmp"
expect 1 "$BRK" register --overlay "$t/c8/ov.bmp" "$ref" "$map"
has "$t/err" "$t/c8/ov.bmp: unknown image extension"
lacks "$t/err" ".brk"
expect 1 "$BRK" analyze --labels '' "$ref" "$map"
has "$t/err" "'': not a file name"
lacks "$t/err" ".tmp"
long=$(printf '%0250d' 0 | tr 0 a)
expect 0 "$BRK" info -o "$t/c8/$long" "$t/room.pgm"
[ -s "$t/c8/$long" ] || fail "250-byte output name not written"
long=$(printf '%0245d' 0 | tr 0 b)
expect 3 "$BRK" analyze --json "$t/c8/$long.json" --labels "$t/c8/$long.png" "$ref" "$map"
[ -s "$t/c8/$long.json" ] && [ -s "$t/c8/$long.png" ] ||
    fail "analyze: 250-byte output names not written"
expect 0 "$BRK" perturb -s 6 "$t/room.yaml" "$t/c8/$long.d"
[ -s "$t/c8/$long.d/map.yaml" ] || fail "perturb: 250-byte OUTDIR not written"
no_litter "$t/c8"

# Six writers of one new CSV, five times: one header each time.
round=0
while [ "$round" -lt 5 ]; do
    rm -f "$t/c8/c.csv"
    for i in 1 2 3 4 5 6; do
        "$BRK" analyze -c "$t/c8/c.csv" "$ref" "$map" >/dev/null 2>&1 &
    done
    wait
    [ "$(grep -c '^reference,' "$t/c8/c.csv")" = 1 ] ||
        fail "round $round: $(grep -c '^reference,' "$t/c8/c.csv") CSV headers"
    [ "$(wc -l < "$t/c8/c.csv")" = 7 ] ||
        fail "round $round: $(wc -l < "$t/c8/c.csv") CSV lines, want 7"
    round=$((round + 1))
done

# A full disk: no new empty CSV (a 64 kB tmpfs; skipped when it cannot be
# mounted).
mkdir "$t/full"
if mount -t tmpfs -o size=64k tmpfs "$t/full" 2>/dev/null; then
    mounted=$t/full
    dd if=/dev/zero of="$t/full/fill" bs=4096 2>/dev/null
    expect 1 "$BRK" analyze -c "$t/full/new.csv" "$ref" "$map"
    has "$t/err" "$t/full/new.csv"
    [ -e "$t/full/new.csv" ] && fail "full disk: an empty new CSV was left"
    expect 1 "$BRK" info -o "$t/full/i.txt" "$t/room.pgm"
    [ -e "$t/full/i.txt" ] && fail "full disk: info -o left i.txt"
    no_litter "$t/full"
    umount "$t/full" && mounted=
else
    echo "skip: cannot mount a tmpfs"
fi

[ "$fails" -eq 0 ]
