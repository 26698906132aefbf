#!/bin/sh
# test_badinput.sh - bad input to brk info, dt, register and analyze:
# missing, unreadable, empty, truncated, forged and huge files; YAML with
# missing or absurd fields; maps with no occupied cell or only occupied
# cells; reference and map of different resolutions; unknown -P names and
# bad values. Each must end with exit 1 (2 for usage errors), never a crash
# or a sanitizer report, with "brk: FILE: problem" on stderr; and a failed
# run leaves NOTHING behind: an output named by -o/--json/--labels/--overlay
# does not exist afterwards, an existing one is left unchanged, and no
# temporary file stays in its directory.
#
# HARDENING.md lists every case. Run with BRK=path/to/brk (and
# BRK_TEST_DATA=tests/data); under scripts/sanitize.sh the tool is built
# with ASan and UBSan (ASAN_OPTIONS exitcode=99 tells a report from exit 1).
set -u
: "${BRK:=build/brk}"
: "${BRK_TEST_DATA:=$(dirname "$0")/../data}"
case $BRK in /*) ;; *) BRK=$PWD/$BRK ;; esac
case $BRK_TEST_DATA in /*) ;; *) BRK_TEST_DATA=$PWD/$BRK_TEST_DATA ;; esac
T=$(mktemp -d "${TMPDIR:-/tmp}/brk-badinput.XXXXXX") || exit 1
trap 'chmod -R u+rwx "$T" 2>/dev/null; rm -rf "$T"' EXIT
cd "$T" || exit 1

pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "not ok - $*" >&2; }

# expect CODE 'text' command ...: the exit status is CODE, stderr holds
# the text (a fixed string; '' = anything), and no sanitizer spoke.
# expect_why CODE 'text' 'more' command ...: both texts.
expect_why() {
    code=$1 want=$2 why=$3
    shift 3
    "$@" > out.txt 2> err.txt
    rc=$?
    if grep -q -e 'Sanitizer' -e 'runtime error' err.txt; then
        bad "$* : sanitizer report: $(grep -m1 -e SUMMARY -e 'runtime error' err.txt)"
    elif [ "$rc" -ne "$code" ]; then
        bad "$* : exit $rc, want $code: $(head -c 300 err.txt)"
    elif [ -n "$want" ] && ! grep -q -F -e "$want" err.txt; then
        bad "$* : stderr lacks '$want': $(head -c 300 err.txt)"
    elif [ -n "$why" ] && ! grep -q -F -e "$why" err.txt; then
        bad "$* : stderr lacks '$why': $(head -c 300 err.txt)"
    else
        ok
    fi
}
expect() {
    code=$1 want=$2
    shift 2
    expect_why "$code" "$want" '' "$@"
}

# expect_either 'codes' command ...: exit in the list, no sanitizer, and a
# "brk: " message when it is not 0.
expect_either() {
    codes=$1
    shift
    "$@" > out.txt 2> err.txt
    rc=$?
    if grep -q -e 'Sanitizer' -e 'runtime error' err.txt; then
        bad "$* : sanitizer report: $(grep -m1 -e SUMMARY -e 'runtime error' err.txt)"
        return
    fi
    for c in $codes; do
        if [ "$rc" -eq "$c" ]; then
            if [ "$rc" -ne 0 ] && ! grep -q '^brk' err.txt; then
                bad "$* : exit $rc without a message"
            else
                ok
            fi
            return
        fi
    done
    bad "$* : exit $rc, want one of $codes: $(head -c 300 err.txt)"
}

# Both files named somewhere on stderr.
names_both() {
    a=$1 b=$2
    shift 2
    "$@" > out.txt 2> err.txt
    rc=$?
    if [ "$rc" -ne 1 ]; then
        bad "$* : exit $rc, want 1: $(head -c 300 err.txt)"
    elif ! grep -q -F "$a" err.txt || ! grep -q -F "$b" err.txt; then
        bad "$* : the message names not both $a and $b: $(head -c 300 err.txt)"
    else
        ok
    fi
}

# absent FILE...: none exists (a failed run made no output), and no
# temporary file of brk is left in the directory.
absent() {
    what=$1
    shift
    for f in "$@"; do
        if [ -e "$f" ]; then
            bad "$what: $f exists after a failed run"
            rm -f "$f"
        else
            ok
        fi
    done
    leftover=$(ls -a | grep -e '\.tmp[0-9]' -e '^\.brk' || true)
    if [ -n "$leftover" ]; then
        bad "$what: temporary files left: $leftover"
        rm -f $leftover
    fi
}

# unchanged FILE...: still holds "keep <name>" (seeded by seed_outputs).
seed_outputs() { for f in "$@"; do echo "keep $f" > "$f"; done; }
unchanged() {
    what=$1
    shift
    for f in "$@"; do
        if [ "$(cat "$f" 2>/dev/null)" != "keep $f" ]; then
            bad "$what: existing $f was changed by a failed run"
        else
            ok
        fi
    done
}

# ---- inputs ----------------------------------------------------------------
cp "$BRK_TEST_DATA/room.pgm" "$BRK_TEST_DATA/room.yaml" .
: > empty.pgm
: > empty.png
: > empty.yaml
head -c 40 room.pgm > trunc_header.pgm
printf 'P5\n12 8\n255\nabc' > trunc_pixels.pgm
printf 'P5\n4294967297 2\n255\n' > forged_width.pgm
printf 'P5\n4 4\n0\n' > forged_maxval.pgm
printf 'P5\n4 4\n70000\n' > forged_maxval16.pgm
printf 'P7\n4 4\n255\n' > forged_magic.pgm
printf 'P5\n100000 100000\n255\n' > huge.pgm
printf 'P5\n10000 10000\n255\nabc' > huge_trunc.pgm
printf 'P2\n10000 10000\n255\n1 2 3\n' > huge_trunc_ascii.pgm
# a valid 4x4 PNG whose IHDR CRC is wrong
printf '\211\120\116\107\015\012\032\012\000\000\000\015\111\110\104\122\000\000\000\004\000\000\000\004\010\000\000\000\000\163\232\301\242\000\000\000\013\111\104\101\124\170\234\143\140\300\004\000\000\024\000\001\175\376\036\356\000\000\000\000\111\105\116\104\256\102\140\202' > forged_crc.png
# a PNG of 70000 x 70000 pixels in 57 bytes
printf '\211\120\116\107\015\012\032\012\000\000\000\015\111\110\104\122\000\001\021\160\000\001\021\160\010\000\000\000\000\032\125\153\027\000\000\000\010\111\104\101\124\170\234\003\000\000\000\000\001\110\006\211\322\000\000\000\000\111\105\116\104\256\102\140\202' > huge.png
# a PNG header and the first 5 bytes of its IHDR
printf '\211\120\116\107\015\012\032\012\000\000\000\015\111\110\104\122\000\000\000' > trunc.png
# an 8x6 PNG with an sPLT chunk claiming 2 GB (fuzz_png finding)
printf '\211\120\116\107\015\012\032\012\000\000\000\015\111\110\104\122\000\000\000\010\000\000\000\006\010\003\000\000\000\311\333\057\311\172\000\000\011\163\120\114\124\107\012\032' > forged_chunk.png
printf 'not a map at all\n' > text.txt
printf '\037\213\010\000' > gzip.pgm
mkdir adir

# YAML with missing or absurd fields
y() { name=$1; shift; printf '%s\n' "$@" > "$name"; }
y noimage.yaml 'resolution: 0.05' 'origin: [0, 0, 0]'
y nores.yaml 'image: room.pgm' 'origin: [0, 0, 0]'
y negres.yaml 'image: room.pgm' 'resolution: -0.05'
y zerores.yaml 'image: room.pgm' 'resolution: 0'
y infres.yaml 'image: room.pgm' 'resolution: 1e999'
y nanres.yaml 'image: room.pgm' 'resolution: .nan'
y textres.yaml 'image: room.pgm' 'resolution: fine'
y occ.yaml 'image: room.pgm' 'resolution: 0.05' 'occupied_thresh: 7'
y free.yaml 'image: room.pgm' 'resolution: 0.05' 'free_thresh: -1'
y swapped.yaml 'image: room.pgm' 'resolution: 0.05' 'occupied_thresh: 0.1' 'free_thresh: 0.9'
y mode.yaml 'image: room.pgm' 'resolution: 0.05' 'mode: bogus'
y negate.yaml 'image: room.pgm' 'resolution: 0.05' 'negate: 2'
y origin2.yaml 'image: room.pgm' 'resolution: 0.05' 'origin: [1, 2]'
y origin4.yaml 'image: room.pgm' 'resolution: 0.05' 'origin: [1, 2, 3, 4]'
y twice.yaml 'image: room.pgm' 'resolution: 0.05' 'resolution: 0.1'
y noimgfile.yaml 'image: nosuch.pgm' 'resolution: 0.05'
y imgdir.yaml 'image: adir' 'resolution: 0.05'
y imgtext.yaml 'image: text.txt' 'resolution: 0.05'
y imgempty.yaml 'image: empty.pgm' 'resolution: 0.05'
y imgself.yaml 'image: imgself.yaml' 'resolution: 0.05'
y imgtrunc.yaml 'image: trunc_pixels.pgm' 'resolution: 0.05'
y quote.yaml 'image: "room.pgm' 'resolution: 0.05'
# issue 29, class 8: a flow-style YAML is refused as such, not as "missing 'image'"
y flow.yaml '{image: room.pgm, resolution: 0.05, origin: [0, 0, 0], negate: 0}'
y flow2.yaml '# map' '{image: room.pgm,' ' resolution: 0.05}'
y garbage.yaml 'image room.pgm' 'resolution: 0.05'
y tiny.yaml 'image: room.pgm' 'resolution: 1e-300'
y vast.yaml 'image: room.pgm' 'resolution: 1e300' 'origin: [1e300, -1e300, 1e300]'
y room01.yaml 'image: room.pgm' 'resolution: 0.1' 'origin: [0, 0, 0]'

# maps of the room's size: no occupied cell (free, unknown), all occupied
pgm() { { printf 'P5\n%d %d\n255\n' "$2" "$3"; head -c $(($2 * $3)) /dev/zero | tr '\0' "$4"; } > "$1"; }
pgm free.pgm 40 30 '\376'
pgm unknown.pgm 40 30 '\315'
pgm occupied.pgm 40 30 '\000'

# ---- unreadable or unusable files, for every command -------------------------
unreadable=
if [ "$(id -u)" -ne 0 ]; then
    cp room.pgm noperm.pgm && chmod 000 noperm.pgm && unreadable=noperm.pgm
else
    echo "# running as root: chmod 000 does not keep root out; unreadable case skipped"
fi

for f in nosuch.pgm:'cannot open' $unreadable${unreadable:+:'cannot open'} \
         adir:'cannot read' empty.pgm:'empty' empty.png:'empty' \
         empty.yaml:'empty' text.txt:'' gzip.pgm:'' \
         trunc_header.pgm:'truncated' trunc_pixels.pgm:'truncated' \
         trunc.png:'' forged_width.pgm:'' forged_maxval.pgm:'maxval' \
         forged_maxval16.pgm:'maxval' forged_magic.pgm:'' \
         forged_crc.png:'' forged_chunk.png:'sPLT' huge.pgm:'max_cells' \
         huge.png:'max_cells' huge_trunc.pgm:'truncated' \
         huge_trunc_ascii.pgm:'truncated'; do
    file=${f%%:*} why=${f#*:}
    expect_why 1 "brk: $file: " "$why" "$BRK" info "$file"
    expect_why 1 "brk: $file: " "$why" "$BRK" dt -o dt.png "$file"
    expect_why 1 "brk: $file: " "$why" "$BRK" register room.yaml "$file"
    expect_why 1 "brk: $file: " "$why" "$BRK" register "$file" room.yaml
    expect_why 1 "brk: $file: " "$why" "$BRK" analyze room.yaml "$file"
    expect_why 1 "brk: $file: " "$why" "$BRK" analyze "$file" room.yaml
    absent "$file" dt.png
done

# a device that never ends, as a map and as the image of a YAML: refused
# by size, without reading it all into memory
if [ -r /dev/zero ]; then
    expect 1 "brk: /dev/zero: larger than" "$BRK" info /dev/zero
    y zeroimg.yaml 'image: /dev/zero' 'resolution: 0.1'
    expect 1 "brk: zeroimg.yaml: its image: /dev/zero: not a PNG or PGM image" \
        "$BRK" info -P max_cells=1000 zeroimg.yaml
fi
# issue 29, class 5: an image that is no regular file and does not start
# like an image is refused after its first block (/dev/urandom as a YAML's
# image read 2 GB, 23 s and 4.2 GB of memory); a PGM through a pipe is
# still read
if [ -r /dev/urandom ]; then
    y urandomimg.yaml 'image: /dev/urandom' 'resolution: 0.1'
    expect 1 "brk: urandomimg.yaml: its image: /dev/urandom: not a PNG or PGM image" \
        "$BRK" info urandomimg.yaml
    expect 1 "brk: /dev/urandom: " "$BRK" info /dev/urandom
fi
if [ -e /dev/stdin ]; then
    y pipeimg.yaml 'image: /dev/stdin' 'resolution: 0.1'
    if cat room.pgm | "$BRK" info pipeimg.yaml > out.txt 2> err.txt; then
        ok
    else
        bad "a YAML whose image is a pipe of a PGM: $(head -c 300 err.txt)"
    fi
fi

# max_cells smaller than the map: refused by size, naming the file
expect 1 "brk: room.yaml: " "$BRK" info -P max_cells=50 room.yaml
expect 1 "brk: room.pgm: " "$BRK" dt -P max_cells=50 -o dt.png room.pgm
expect 1 "brk: room.yaml: " "$BRK" analyze -P max_cells=50 room.yaml room.yaml
expect 1 "brk: room.yaml: " "$BRK" register -P max_cells=50 room.yaml room.yaml
absent "max_cells" dt.png

# ---- YAML fields ---------------------------------------------------------------
for f in noimage.yaml:image nores.yaml:resolution negres.yaml:resolution \
         zerores.yaml:resolution infres.yaml:resolution nanres.yaml:resolution \
         textres.yaml:resolution occ.yaml:occupied_thresh free.yaml:free_thresh \
         swapped.yaml:free_thresh mode.yaml:mode negate.yaml:negate \
         origin2.yaml:origin origin4.yaml:origin twice.yaml:twice \
         noimgfile.yaml:nosuch.pgm imgdir.yaml:adir imgtext.yaml:text.txt \
         imgempty.yaml:empty.pgm imgself.yaml:imgself.yaml \
         imgtrunc.yaml:truncated quote.yaml:quote garbage.yaml:'key: value' \
         flow.yaml:'flow style' flow2.yaml:'flow style'; do
    file=${f%%:*} why=${f#*:}
    expect_why 1 "brk: $file: " "$why" "$BRK" info "$file"
    expect 1 "brk: $file: " "$BRK" analyze room.yaml "$file"
    expect 1 "brk: $file: " "$BRK" register "$file" room.yaml
done
# absurd but legal numbers: read, or refused cleanly; never a crash
for f in tiny.yaml vast.yaml; do
    expect_either '0 1' "$BRK" info "$f"
    expect_either '0 1' "$BRK" info --json "$f"
done

# ---- no occupied cell, only occupied cells ----------------------------------------
for f in free.pgm unknown.pgm; do
    expect 1 "brk: $f: " "$BRK" analyze room.pgm "$f"
    expect 1 "brk: $f: " "$BRK" analyze "$f" room.pgm
    expect 1 "brk: $f: " "$BRK" register room.pgm "$f"
    # the reference is the file without occupied cells: it must be named
    expect 1 "brk: $f: " "$BRK" register "$f" room.pgm
    expect 0 "no occupied cell" "$BRK" dt -o dt.png "$f"
    rm -f dt.png
    expect 0 "" "$BRK" info "$f"
done
for pair in "room.pgm occupied.pgm" "occupied.pgm room.pgm" "occupied.pgm occupied.pgm"; do
    # shellcheck disable=SC2086
    expect_either '0 1 3' "$BRK" analyze $pair
    # shellcheck disable=SC2086
    expect_either '0 1' "$BRK" register $pair
done
expect 0 "" "$BRK" dt -o dt.png occupied.pgm
rm -f dt.png

# ---- different resolutions: refused, both files named ------------------------------
names_both room.yaml room01.yaml "$BRK" analyze room.yaml room01.yaml
names_both room.yaml room01.yaml "$BRK" register room.yaml room01.yaml

# ---- parameters: unknown names and bad values are usage errors -----------------------
for p in bogus=1 max_cells=nan max_cells=NaN max_cells=-5 max_cells=1e300 \
         c_lock=inf occupied_thresh=2 free_thresh=-0.1 arw_iterations=1.5 \
         min_partition=7 max_cells= =3 max_cells 'max_cells=12 cells'; do
    name=${p%%=*}
    [ -n "$name" ] || name='name=value'
    [ "$p" = max_cells ] && name='name=value'
    expect 2 "$name" "$BRK" info -P "$p" room.yaml
    expect 2 "$name" "$BRK" dt -P "$p" -o dt.png room.yaml
    expect 2 "$name" "$BRK" register -P "$p" room.yaml room.yaml
    expect 2 "$name" "$BRK" analyze -P "$p" room.yaml room.yaml
    absent "-P $p" dt.png
done
expect 2 "" "$BRK" dt -m -3 -o dt.png room.yaml
expect 2 "" "$BRK" dt -m nan -o dt.png room.yaml
expect 2 "" "$BRK" register -s -1 room.yaml room.yaml
# issue 29, class 8: numbers parse the same way everywhere: no blanks,
# no sign for a whole number (' -1' was seed 2^64 - 1)
for s in ' -1' ' 1' '+1' '1 ' '' 18446744073709551616; do
    expect 2 "--seed wants a whole number" "$BRK" register -s "$s" \
        room.yaml room.yaml
done
expect 2 "" "$BRK" dt -m ' 5' -o d.pgm room.yaml
expect 2 "--initial wants" "$BRK" register --initial ' 0,1,2' room.yaml room.yaml
expect 2 "--initial wants" "$BRK" register --initial '0, 1,2' room.yaml room.yaml
expect 2 "" "$BRK" register --initial 1,2 room.yaml room.yaml
expect 2 "" "$BRK" register --initial nan,0,0 room.yaml room.yaml
expect 2 "" "$BRK" analyze -s 1x room.yaml room.yaml
expect 2 "" "$BRK" analyze room.yaml
expect 2 "" "$BRK" register room.yaml room.yaml room.yaml
absent "usage errors" dt.png

# ---- nothing half-written ---------------------------------------------------------------
# A failed read: no output appears, existing outputs are unchanged.
expect 1 "brk: nosuch.pgm: " "$BRK" info -o o.txt nosuch.pgm
expect 1 "brk: huge.pgm: " "$BRK" info --json -o o.txt huge.pgm
expect 1 "brk: empty.pgm: " "$BRK" dt -o o.png empty.pgm
expect 1 "brk: nosuch.pgm: " "$BRK" register --json o.json -o o.png \
    --overlay o.ppm room.yaml nosuch.pgm
expect 1 "brk: free.pgm: " "$BRK" register --json o.json -o o.png \
    --overlay o.ppm room.pgm free.pgm
expect 1 "brk: nosuch.pgm: " "$BRK" analyze --json o.json --labels o.png \
    --overlay o2.png room.yaml nosuch.pgm
expect 1 "brk: free.pgm: " "$BRK" analyze --json o.json --labels o.png \
    --overlay o2.png room.pgm free.pgm
absent "failed read" o.txt o.png o.json o.ppm o2.png

seed_outputs o.txt o.png o.json o.ppm o2.png o.csv
expect 1 "brk: trunc_pixels.pgm: " "$BRK" info -o o.txt trunc_pixels.pgm
expect 1 "brk: forged_chunk.png: " "$BRK" dt -o o.png forged_chunk.png
expect 1 "brk: nosuch.pgm: " "$BRK" register --json o.json -o o.png \
    --overlay o.ppm nosuch.pgm room.yaml
expect 1 "room01.yaml" "$BRK" register --json o.json -o o.png \
    --overlay o.ppm room.yaml room01.yaml
expect 1 "brk: empty.yaml: " "$BRK" analyze --json o.json --labels o.png \
    --overlay o2.png --csv o.csv room.yaml empty.yaml
expect 1 "room01.yaml" "$BRK" analyze --json o.json --labels o.png \
    --overlay o2.png --csv o.csv room.yaml room01.yaml
unchanged "failed run" o.txt o.png o.json o.ppm o2.png o.csv
rm -f o.txt o.png o.json o.ppm o2.png o.csv

# A later output that cannot be written fails the run; the outputs written
# before it must not stay behind.
expect 1 "brk: nodir/x.png: " "$BRK" analyze --json o.json --labels o.png \
    --overlay nodir/x.png room.yaml room.yaml
absent "analyze, overlay unwritable" o.json o.png
expect 1 "brk: nodir/l.png: " "$BRK" analyze --json o.json \
    --labels nodir/l.png room.yaml room.yaml
absent "analyze, labels unwritable" o.json
expect 1 "brk: nodir/o.csv: " "$BRK" analyze --json o.json --labels o.png \
    --csv nodir/o.csv room.yaml room.yaml
absent "analyze, csv unwritable" o.json o.png
expect 1 "brk: nodir/x.ppm: " "$BRK" register --json o.json -o o.png \
    --overlay nodir/x.ppm room.yaml room.yaml
absent "register, overlay unwritable" o.json o.png
expect 1 "brk: nodir/a.png: " "$BRK" register --json o.json \
    -o nodir/a.png room.yaml room.yaml
absent "register, aligned map unwritable" o.json
expect 1 "brk: nodir/d.png: " "$BRK" dt -o nodir/d.png room.yaml
expect 1 "brk: adir: " "$BRK" dt -o adir room.yaml
expect 1 "brk: nodir/i.txt: " "$BRK" info -o nodir/i.txt room.yaml
[ -d adir ] && ok || bad "dt -o adir removed the directory"

# A full standard output is a failure, not a silent loss of the result.
if [ -w /dev/full ]; then
    for cmd in "info room.yaml" "info --json room.yaml" \
               "analyze room.yaml room.yaml" "analyze --json - room.yaml room.yaml"; do
        # shellcheck disable=SC2086
        "$BRK" $cmd > /dev/full 2> err.txt
        rc=$?
        if [ "$rc" -ne 1 ]; then
            bad "$cmd > /dev/full: exit $rc, want 1 (the output was lost)"
        elif ! grep -q 'brk: stdout: ' err.txt; then
            bad "$cmd > /dev/full: no 'brk: stdout: ' message: $(head -c 200 err.txt)"
        else
            ok
        fi
    done
fi

echo "# test_badinput: $pass checks passed, $fail failed"
[ "$fail" -eq 0 ]
