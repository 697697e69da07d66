#!/usr/bin/env python3
"""lightbench beside Mesa's fixed-function GL lighting (the peer), in one go.

Runs the peer (../shared/tools/mesa_ff_peer.py, itself the best of 3 draws) and
`lightbench bench` for each backend and numerics variant on the same scene and
vertex count, ROUNDS times in turn, each round starting one configuration later
(a run's place in a round shifts it on this VM). The gpu runs at each of
--vertex-points (points an invocation; which count is fastest depends on the
driver).

The VM these figures come from drifts by up to 40% over minutes, the peer as
much as lightbench, so each configuration's rate is divided by the peer's rate
of the same round, measured a minute apart at most: the table gives the median
of those per-round ratios with their range, beside the best and median rates.
The peer reports the best of its 3 draws, and `bench` runs 3 times too after
its warm-up: the ratio column divides bench's median run, the last column its
fastest, best of 3 against best of 3, as the peer's own instructions ask
("take the best of several runs").
For each gpu variant the points count with the higher median ratio is chosen,
and precise/fast is the median over rounds of the chosen configurations' cost
ratio (fast rate / precise rate) in the same round, for the median runs and for
the fastest. The driver is whatever the Vulkan loader and OSMesa find: point
VK_ICD_FILENAMES and LD_LIBRARY_PATH at another Mesa to measure it.

Usage: scripts/ff_peer.py [--scene scenes/ff_peer.json] [--vertices 1048576]
                          [--rounds 5] [--vertex-points 1,4] [--peer PATH]
                          [--lightbench PATH]
"""
import argparse, os, re, statistics, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
VARIANTS = [("precise", []), ("fast", ["--numerics", "fast"])]
CPU = [("cpu-simd", ["--backend", "cpu-simd"]), ("cpu", ["--backend", "cpu"])]


def peer_rate(peer, scene, vertices):
    out = subprocess.run([sys.executable, peer, scene, "--vertices", str(vertices)],
                         capture_output=True, text=True, check=True).stdout
    m = re.search(r"^(.*): ([0-9.]+) M vertex-lights/s", out, re.M)
    return m.group(1), float(m.group(2))


def bench_rate(lightbench, scene, vertices, args):
    """The driver's name, and the rates (M vertex-lights/s) of the median and of
    the fastest of 3 timed runs, as many as the peer's draws."""
    out = subprocess.run([lightbench, "bench", "--scene", scene, "--vertices", str(vertices),
                          "--runs", "3"] + args, capture_output=True, text=True, check=True)
    text = out.stdout + out.stderr
    rate = float(re.search(r"throughput\s+([0-9.]+) M vertex-lights/s", text).group(1))
    # The throughput is of the median run; the fastest run's is in the same ratio.
    median, fastest = map(float, re.search(r"kernel\s+median ([0-9.]+) ms \(min ([0-9.]+)", text).groups())
    driver = re.search(r"driver ([^)]*\))", text)
    return (driver.group(1) if driver else ""), rate, rate * median / fastest


def per_invocation(p):
    """'1 point an invocation', '4 points an invocation'."""
    return f"{p} point an invocation" if p == "1" else f"{p} points an invocation"


def configs(points):
    """(label, variant or None, bench arguments) for every configuration."""
    out = []
    for variant, args in VARIANTS:
        for p in points:
            out.append((f"gpu, {variant}, {per_invocation(p)}", variant,
                        ["--backend", "gpu", "--vertex-points", p] + args))
    return out + [(label, None, args) for label, args in CPU]


def median_range(xs):
    return f"{statistics.median(xs):.2f} ({min(xs):.2f}-{max(xs):.2f})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=os.path.join(ROOT, "scenes", "ff_peer.json"))
    ap.add_argument("--vertices", type=int, default=1 << 20)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--peer", default=os.path.join(ROOT, "..", "shared", "tools", "mesa_ff_peer.py"))
    ap.add_argument("--lightbench", default=os.path.join(ROOT, "target", "release", "lightbench"))
    # Mesa 22.3 ran fastest at 4 points an invocation, Mesa 25.0 at 1 or 2
    # (docs/measurements.md); the library's default is 1.
    ap.add_argument("--vertex-points", default="1,4",
                    help="comma-separated points an invocation on the gpu (1, 2, 4)")
    a = ap.parse_args()
    points = a.vertex_points.split(",")
    if not points or any(p not in ("1", "2", "4") for p in points):
        sys.exit(f"--vertex-points: {a.vertex_points!r}: give 1, 2 or 4, comma-separated")
    runs = configs(points)
    rates = {label: [] for label, _, _ in runs}
    bests = {label: [] for label, _, _ in runs}
    peer, names = [], {}
    # Each round starts one configuration later (the peer is one of them): on
    # this VM a run's place in the round shifts it by up to 10% (an A/A pair,
    # docs/measurements.md), so no configuration keeps the same place.
    order = [None] + list(range(len(runs)))
    for round_ in range(a.rounds):
        k = round_ % len(order)
        for i in order[k:] + order[:k]:
            if i is None:
                names["peer"], r = peer_rate(a.peer, a.scene, a.vertices)
                peer.append(r)
                continue
            label, _, args = runs[i]
            driver, r, b = bench_rate(a.lightbench, a.scene, a.vertices, args)
            if driver:
                names["gpu"] = driver
            rates[label].append(r)
            bests[label].append(b)
    ratio = {label: [x / p for x, p in zip(xs, peer)] for label, xs in rates.items()}
    best_ratio = {label: [x / p for x, p in zip(xs, peer)] for label, xs in bests.items()}
    print(f"peer: {names['peer']}; gpu driver: {names.get('gpu', '?')}; "
          f"{a.vertices} vertices, {a.rounds} rounds")
    print("| | best M vertex-lights/s | median | ratio to the same round's peer: median (range) "
          "| the same, lightbench's fastest run |")
    print("|---|---|---|---|---|")
    print(f"| Mesa fixed-function GL, 1 thread | {max(peer):.0f} | {statistics.median(peer):.0f} | 1 | 1 |")
    for label, _, _ in runs:
        xs = rates[label]
        print(f"| {label} | {max(xs):.0f} | {statistics.median(xs):.0f} | {median_range(ratio[label])} "
              f"| {median_range(best_ratio[label])} |")
    for name, r, per in (("median", ratio, rates), ("fastest", best_ratio, bests)):
        chosen = {}
        for variant, _ in VARIANTS:
            labels = [label for label, v, _ in runs if v == variant]
            chosen[variant] = max(labels, key=lambda l: statistics.median(r[l]))
        cost = [f / p for f, p in zip(per[chosen["fast"]], per[chosen["precise"]])]
        print(f"precise / fast cost on the gpu, {name} runs ({chosen['precise']} against "
              f"{chosen['fast']}), per round: {median_range(cost)}")


if __name__ == "__main__":
    main()
