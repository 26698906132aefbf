#!/usr/bin/env python3
"""real_pairs.py - brk analyze on real map pairs: verdicts and times.

Runs `brk analyze --json` on
  - every ordered pair of DIFFERENT buildings among the maps of
    ../shared/maps (pairs whose known resolutions differ are refused by
    brk analyze and listed as such),
  - the same-building pair (the two Willow Garage maps, both ways),
  - every map against itself,
and prints one row per run (verdict, n_BN, the share of the map its
partitions explain, the largest partition, L_0's turn, seconds) and a
summary: how many unrelated pairs got each verdict (the target is that none
gets "ok"), and the time.

    python3 bench/real_pairs.py --brk build/brk
    python3 bench/real_pairs.py --only aws-bookstore,nav2-depot,tb3-world
    python3 bench/real_pairs.py --seeds 0-4 --only willow    # stability
    python3 bench/real_pairs.py -P walls=1 --json rows.json

Standard library only. Exit status 0, 1 when a run failed unexpectedly
(another status than 0 or 3), 2 on a usage error.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

SAME_BUILDING = [("willow-full-stage", "willow-2010-turtlebot")]


def find_maps(root):
    """{name: path} for every map directory (its YAML, else its image)."""
    maps = {}
    for name in sorted(os.listdir(root)):
        d = os.path.join(root, name)
        if not os.path.isdir(d):
            continue
        files = sorted(os.listdir(d))
        yaml = [f for f in files if f.endswith(".yaml")]
        img = [f for f in files if f.endswith((".pgm", ".png"))]
        if yaml:
            maps[name] = os.path.join(d, yaml[0])
        elif img:
            maps[name] = os.path.join(d, img[0])
    return maps


def seeds_of(text):
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        elif part:
            out.append(int(part))
    return out


def run(brk, ref, mp, seed, params, tmp):
    out = os.path.join(tmp, "r.json")
    if os.path.exists(out):
        os.remove(out)
    cmd = [brk, "analyze", "-s", str(seed), "--json", out]
    for p in params:
        cmd += ["-P", p]
    cmd += [ref, mp]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                       text=True)
    dt = time.perf_counter() - t0
    row = {"status": p.returncode, "seconds": round(dt, 3)}
    if p.returncode in (0, 3) and os.path.exists(out):
        d = json.load(open(out))
        parts = d["partitions"]
        row.update(verdict=d["verdict"], n_bn=d["n_bn"],
                   explained=round(1.0 - d["unassigned_fraction"], 4),
                   largest=round(parts[0]["fraction"], 4) if parts else 0.0,
                   l0_deg=round(parts[0]["absolute"]["theta_deg"], 2)
                   if parts else None,
                   partitions=len(parts))
    else:
        row["error"] = p.stderr.strip().splitlines()[-1] if p.stderr else ""
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--brk", default=os.environ.get("BRK", "build/brk"))
    ap.add_argument("--maps", default=os.environ.get(
        "BRK_SHARED_MAPS", os.path.join(os.path.dirname(__file__), "..", "..",
                                        "shared", "maps")))
    ap.add_argument("--only", default="",
                    help="comma-separated map names (substrings)")
    ap.add_argument("--seeds", default="0")
    ap.add_argument("-P", action="append", default=[], dest="params")
    ap.add_argument("--json", default="", help="also write the rows here")
    a = ap.parse_args()
    if not os.path.isdir(a.maps):
        print("real_pairs: no maps at %s" % a.maps, file=sys.stderr)
        return 2
    maps = find_maps(a.maps)
    if a.only:
        keys = a.only.split(",")
        maps = {n: p for n, p in maps.items() if any(k in n for k in keys)}
    names = sorted(maps)
    same = {frozenset(p) for p in SAME_BUILDING}
    cases = []
    for r in names:
        for m in names:
            kind = ("self" if r == m else
                    "same building" if frozenset((r, m)) in same else
                    "unrelated")
            cases.append((kind, r, m))
    rows, bad = [], 0
    print("%-14s %-22s %-22s %4s %-9s %5s %6s %6s %8s %7s" % (
        "kind", "reference", "map", "seed", "verdict", "n_BN", "expl", "L0",
        "L0 deg", "s"))
    with tempfile.TemporaryDirectory() as tmp:
        for kind, r, m in cases:
            for seed in seeds_of(a.seeds):
                row = run(a.brk, maps[r], maps[m], seed, a.params, tmp)
                row.update(kind=kind, reference=r, map=m, seed=seed)
                rows.append(row)
                if "verdict" in row:
                    print("%-14s %-22s %-22s %4d %-9s %5s %6.3f %6.3f %8s "
                          "%7.2f" % (kind, r, m, seed, row["verdict"],
                                     "-" if row["n_bn"] is None
                                     else row["n_bn"], row["explained"],
                                     row["largest"], row["l0_deg"],
                                     row["seconds"]))
                else:
                    refused = "m per cell" in row.get("error", "")
                    bad += not refused
                    print("%-14s %-22s %-22s %4d %s" % (
                        kind, r, m, seed,
                        "refused: resolutions differ" if refused
                        else "FAILED (%d): %s" % (row["status"],
                                                  row.get("error", ""))))
                sys.stdout.flush()
    print()
    for kind in ("unrelated", "same building", "self"):
        rs = [x for x in rows if x["kind"] == kind and "verdict" in x]
        if not rs:
            continue
        counts = {v: sum(1 for x in rs if x["verdict"] == v)
                  for v in ("ok", "partial", "no_match")}
        ts = sorted(x["seconds"] for x in rs)
        print("%-14s %3d runs: ok %d, partial %d, no_match %d; "
              "time median %.2f s, max %.2f s" % (
                  kind, len(rs), counts["ok"], counts["partial"],
                  counts["no_match"], ts[len(ts) // 2], ts[-1]))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
