#!/bin/bash
# time_analyze.sh - whole `brk analyze` runs on the cases that
# `bench_analyze -w DIR` writes, timed as a user of the tool sees them
# (reading the maps included): user + system CPU seconds, best of RUNS
# runs, the cases taken in turn so that a slow spell of a shared machine
# falls on all of them alike.
#
#   bench/time_analyze.sh [-n RUNS] [-w SECONDS] [-t PREFIX=SECONDS]... BRK DIR
#     -n 2            runs a case (default 2), the best counts
#     -w 2            idle this long before each run (default 0): a cold
#                     start, as a single run after a pause sees it. On a
#                     virtual machine whose balloon takes back free memory
#                     (free page reporting), memory first touched after a
#                     pause is slower to fault in (bench/README.md)
#     -t 2700-n3=1.0  a time target for the cases DIR/PREFIX-s*-ref.yaml
#                     (default: the two of brk_analyze's targets,
#                     1000-n5=0.5 and 2700-n3=1.0)
#
#   build/bench/bench_analyze -T -s 16 -w /tmp/cases
#   bench/time_analyze.sh build/brk /tmp/cases
#
# Prints a row per case (its best time, n_BN found and true) and a line per
# prefix: mean, smallest and largest time, and how many cases meet the
# target. Exit status 1 when a case fails to run, 2 on a usage error.
set -u
runs=2
wait=0
targets=""
usage() {
    echo "usage: time_analyze.sh [-n RUNS] [-w SECONDS] [-t PREFIX=SECONDS]... BRK DIR" >&2
    exit 2
}
while getopts n:t:w: opt; do
    case $opt in
    n) runs=$OPTARG ;;
    w) wait=$OPTARG ;;
    t) targets="$targets $OPTARG" ;;
    *) usage ;;
    esac
done
shift $((OPTIND - 1))
[ $# -eq 2 ] || usage
brk=$1
dir=$2
case $runs in '' | *[!0-9]* | 0) usage ;; esac
case $wait in '' | *[!0-9.]* | *.*.*) usage ;; esac
[ -n "$targets" ] || targets="1000-n5=0.5 2700-n3=1.0"
[ -x "$brk" ] || { echo "time_analyze.sh: $brk: not an executable" >&2; exit 2; }
[ -d "$dir" ] || { echo "time_analyze.sh: $dir: not a directory" >&2; exit 2; }

cases=$(cd "$dir" && ls -- *-ref.yaml 2>/dev/null | sed 's/-ref\.yaml$//' |
        sort -V)
[ -n "$cases" ] || { echo "time_analyze.sh: no <case>-ref.yaml in $dir" >&2; exit 1; }

out=$(mktemp)
trap 'rm -f "$out" "$out.json"' EXIT
TIMEFORMAT='%U %S'
for r in $(seq 1 "$runs"); do
    for c in $cases; do
        seed=${c##*-s}
        [ "$wait" = 0 ] || sleep "$wait"
        t=$( { time "$brk" analyze -s "$seed" -j "$out.json" \
                 "$dir/$c-ref.yaml" "$dir/$c-map.yaml" >/dev/null; } 2>&1) ||
            { echo "time_analyze.sh: brk analyze failed on $c" >&2; exit 1; }
        found=$(sed -n 's/^ *"n_bn": *\([0-9]*\).*/\1/p' "$out.json" | head -n 1)
        truth=$(sed -n 's/^ *"n_bn": *\([0-9]*\).*/\1/p' "$dir/$c-truth.json" \
                2>/dev/null | head -n 1)
        echo "$c $t ${found:--} ${truth:--}" >> "$out"
    done
done
awk -v targets="$targets" '
    { t = $2 + $3; if (!($1 in best) || t < best[$1]) best[$1] = t
      found[$1] = $4; truth[$1] = $5; if (!($1 in seen)) { seen[$1] = 1; order[++n] = $1 } }
    END {
        printf "%-16s %8s %6s %6s\n", "case", "cpu_s", "found", "true"
        for (i = 1; i <= n; i++) {
            c = order[i]
            printf "%-16s %8.3f %6s %6s%s\n", c, best[c], found[c], truth[c],
                   found[c] == truth[c] ? "" : "  <- n_BN wrong"
        }
        nt = split(targets, tl, " ")
        for (k = 1; k <= nt; k++) {
            split(tl[k], kv, "=")
            lim[kv[1]] = kv[2]
        }
        for (i = 1; i <= n; i++) {
            c = order[i]; p = c; sub(/-s[0-9]+$/, "", p)
            if (!(p in cnt)) { pre[++np] = p; mn[p] = 1e9; mx[p] = 0 }
            cnt[p]++; sum[p] += best[c]
            if (best[c] < mn[p]) mn[p] = best[c]
            if (best[c] > mx[p]) mx[p] = best[c]
            if ((p in lim) && best[c] <= lim[p] + 0) ok[p]++
        }
        for (j = 1; j <= np; j++) {
            p = pre[j]
            printf "%s: %d case%s, mean %.3f s (%.3f to %.3f)", p, cnt[p],
                   cnt[p] == 1 ? "" : "s", sum[p] / cnt[p], mn[p], mx[p]
            if (p in lim)
                printf ", %d of %d at %s s or less", ok[p] + 0, cnt[p], lim[p]
            printf "\n"
        }
    }' "$out"
