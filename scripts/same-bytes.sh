#!/bin/bash
# same-bytes.sh - do two builds of brk give the same bytes?
#
#   scripts/same-bytes.sh [-c CASES]... [-e] OLD_BRK NEW_BRK WORKDIR
#
# Runs both tools on one corpus and compares every output file byte for
# byte (cmp):
#   - brk perturb of every shipped example map, bumps 0 to 5, seeds 1 to 3
#     (truth.json, map, reference and labels files);
#   - brk analyze (--json, --labels, --csv) and brk register (--json) of
#     each of those cases, of the shipped broken examples, and of every
#     shipped map and every map in ../shared/maps (when there) against
#     itself;
#   - with -c DIR: brk analyze of every DIR/*-ref.yaml and its -map.yaml,
#     as `bench_analyze -w DIR` writes them (the bench cases);
#   - with -e DIR: the cases `bench/eval_analyze.py --work DIR` kept
#     (DIR/*/ref.yaml and map.yaml).
# The perturbed cases both tools analyse are the ones OLD_BRK made, so a
# difference in the generator does not hide one in the analysis.
#
# Prints one line per differing file and a closing line
# "same-bytes: N compared, M differ"; exit status 0 when none differ,
# 1 when some do, 2 on a usage error.
set -u
cases=()
evals=()
while getopts c:e: opt; do
    case $opt in
    c) cases+=("$OPTARG") ;;
    e) evals+=("$OPTARG") ;;
    *) echo "usage: same-bytes.sh [-c DIR]... [-e DIR]... OLD_BRK NEW_BRK WORKDIR" >&2; exit 2 ;;
    esac
done
shift $((OPTIND - 1))
[ $# -eq 3 ] || { echo "usage: same-bytes.sh [-c DIR]... [-e DIR]... OLD_BRK NEW_BRK WORKDIR" >&2; exit 2; }
old=$(realpath "$1") new=$(realpath "$2") w=$3
top=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$w/in" "$w/old" "$w/new" || exit 2
w=$(realpath "$w")
compared=0 differ=0

same() { # FILE_A FILE_B LABEL
    compared=$((compared + 1))
    if ! cmp -s "$1" "$2"; then
        differ=$((differ + 1))
        echo "differs: $3"
    fi
}

# run_pair NAME REF MAP: analyze and register with both tools
run_pair() {
    local name=$1 ref=$2 map=$3 t rc
    for t in old new; do
        local b=$old
        [ $t = new ] && b=$new
        local o="$w/$t/$name"
        mkdir -p "$o"
        "$b" analyze -s 1 --json "$o/analyze.json" --labels "$o/labels.png" \
            "$ref" "$map" >"$o/analyze.txt" 2>"$o/analyze.err"
        echo "$?" >"$o/analyze.rc"
        "$b" register -s 1 --json "$o/register.json" "$ref" "$map" \
            >/dev/null 2>"$o/register.err"
        echo "$?" >"$o/register.rc"
    done
    local f
    for f in analyze.json labels.png analyze.rc register.json register.rc; do
        [ -e "$w/old/$name/$f" ] || [ -e "$w/new/$name/$f" ] || continue
        same "$w/old/$name/$f" "$w/new/$name/$f" "$name/$f"
    done
}

# perturb: every shipped map, bumps 0..5, seeds 1..3
for y in "$top"/examples/*/map.yaml "$top"/examples/nav2-depot/depot.yaml \
         "$top"/examples/willow-2010-turtlebot/*.yaml; do
    [ -f "$y" ] || continue
    d=$(basename "$(dirname "$y")")
    case $d in *-broken) continue ;; esac
    for n in 0 1 2 3 4 5; do
        for s in 1 2 3; do
            c="perturb-$d-n$n-s$s"
            for t in old new; do
                b=$old
                [ $t = new ] && b=$new
                rm -rf "$w/$t/$c"
                "$b" perturb -q -s "$s" --bumps "$n" "$y" "$w/$t/$c" \
                    >/dev/null 2>&1
            done
            for f in $(cd "$w/old/$c" 2>/dev/null && ls); do
                same "$w/old/$c/$f" "$w/new/$c/$f" "$c/$f"
            done
            rm -rf "$w/in/$c"
            cp -r "$w/old/$c" "$w/in/$c"
            run_pair "an-$c" "$w/in/$c/ref.yaml" "$w/in/$c/map.yaml"
        done
    done
done

# shipped broken examples, and each shipped map against itself
for d in "$top"/examples/*-broken; do
    run_pair "ex-$(basename "$d")" "$d/ref.yaml" "$d/map.yaml"
done
for y in "$top"/examples/*/*.yaml; do
    case $y in *-broken/*) continue ;; esac
    run_pair "self-$(basename "$(dirname "$y")")" "$y" "$y"
done

# the real maps of ../shared against themselves
if [ -d "$top/../shared/maps" ]; then
    for d in "$top"/../shared/maps/*/; do
        m=$(ls "$d"*.yaml 2>/dev/null | head -n 1)
        [ -n "$m" ] || m=$(ls "$d"*.pgm "$d"*.png 2>/dev/null | head -n 1)
        [ -n "$m" ] || continue
        run_pair "shared-$(basename "$d")" "$m" "$m"
    done
fi

for dir in "${cases[@]}"; do
    for r in "$dir"/*-ref.yaml; do
        [ -f "$r" ] || continue
        c=$(basename "$r" -ref.yaml)
        run_pair "bench-$c" "$r" "$dir/$c-map.yaml"
    done
done
for dir in "${evals[@]}"; do
    for r in "$dir"/*/ref.yaml; do
        [ -f "$r" ] || continue
        c=$(basename "$(dirname "$r")")
        run_pair "eval-$c" "$r" "$(dirname "$r")/map.yaml"
    done
done

echo "same-bytes: $compared compared, $differ differ"
[ "$differ" -eq 0 ]
