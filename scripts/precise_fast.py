#!/usr/bin/env python3
"""What the precise variant costs against the fast one on the gpu, in paired rounds.

The target is precise within 1.3x of fast. scripts/ff_peer.py gives that
ratio too, but its rounds run the peer and the cpu backends between the two
variants, and on this VM the rate drifts by up to 40% over minutes, so its
5-round figure spreads widely. This runs only `lightbench bench` for the two
variants at each of --vertex-points, ROUNDS times, each round starting one
configuration later (as ff_peer.py does), and takes in every round each
variant's fastest points count (both variants get the same number of tries, so
the choice favours neither). It prints the median, quartiles and range of the
per-round cost ratios (fast rate / precise rate), for bench's median run and for
its fastest of 3, and each configuration's median rate.

Usage: scripts/precise_fast.py [--scene scenes/ff_peer.json] [--vertices 1048576]
                               [--rounds 12] [--vertex-points 1,2,4]
                               [--lightbench PATH]
"""
import argparse, os, statistics, sys

# Python puts this script's folder first on the path, so ff_peer.py is found.
from ff_peer import ROOT, VARIANTS, bench_rate, per_invocation


def spread(xs):
    """Median, quartiles and range of xs."""
    q1, _, q3 = statistics.quantiles(xs, n=4) if len(xs) > 1 else (xs[0],) * 3
    return (f"median {statistics.median(xs):.3f}, quartiles {q1:.3f}-{q3:.3f}, "
            f"range {min(xs):.3f}-{max(xs):.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=os.path.join(ROOT, "scenes", "ff_peer.json"))
    ap.add_argument("--vertices", type=int, default=1 << 20)
    ap.add_argument("--rounds", type=int, default=12)
    ap.add_argument("--lightbench", default=os.path.join(ROOT, "target", "release", "lightbench"))
    ap.add_argument("--vertex-points", default="1,2,4",
                    help="comma-separated points an invocation (1, 2, 4)")
    a = ap.parse_args()
    points = a.vertex_points.split(",")
    if any(p not in ("1", "2", "4") for p in points):
        sys.exit(f"--vertex-points: {a.vertex_points!r}: give 1, 2 or 4, comma-separated")
    if a.rounds < 1:
        sys.exit(f"--rounds: {a.rounds}: give at least 1")
    runs = [(variant, p, ["--backend", "gpu", "--vertex-points", p] + args)
            for variant, args in VARIANTS for p in points]
    median_rate = {run[:2]: [] for run in runs}
    fastest_rate = {run[:2]: [] for run in runs}
    driver = "?"
    for round_ in range(a.rounds):
        k = round_ % len(runs)
        for variant, p, args in runs[k:] + runs[:k]:
            name, med, best = bench_rate(a.lightbench, a.scene, a.vertices, args)
            driver = name or driver
            median_rate[(variant, p)].append(med)
            fastest_rate[(variant, p)].append(best)
    print(f"gpu driver: {driver}; {a.vertices} vertices, {a.rounds} rounds, "
          f"points an invocation {a.vertex_points}")
    for key in median_rate:
        print(f"  {key[0]}, {per_invocation(key[1])}: median "
              f"{statistics.median(median_rate[key]):.0f} M vertex-lights/s")
    for label, rates in (("median runs", median_rate), ("fastest runs", fastest_rate)):
        cost = []
        for r in range(a.rounds):
            best = {v: max(rates[(v, p)][r] for p in points) for v, _ in VARIANTS}
            cost.append(best["fast"] / best["precise"])
        print(f"precise / fast cost, {label}, each round's fastest points count: {spread(cost)}")


if __name__ == "__main__":
    main()
