#!/usr/bin/env python3
"""lightbench beside Mesa's fixed-function GL lighting (issue 18's peer), in one go.

Runs the peer (../shared/tools/mesa_ff_peer.py, itself the best of 3 draws) and
`lightbench bench` for each backend and numerics variant on the same scene and
vertex count, ROUNDS times in turn, and prints the best throughput of each as a
markdown table with its ratio to the peer. The driver is whatever the Vulkan
loader and OSMesa find: point VK_ICD_FILENAMES and LD_LIBRARY_PATH at another
Mesa to measure it.

Usage: scripts/ff_peer.py [--scene scenes/ff_peer.json] [--vertices 1048576]
                          [--rounds 3] [--vertex-points 4] [--peer PATH]
                          [--lightbench PATH]
"""
import argparse, os, re, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
GPU = ["--backend", "gpu"]
CONFIGS = [
    ("gpu, precise", list(GPU)),
    ("gpu, fast", GPU + ["--numerics", "fast"]),
    ("cpu-simd", ["--backend", "cpu-simd"]),
    ("cpu", ["--backend", "cpu"]),
]


def peer_rate(peer, scene, vertices):
    out = subprocess.run([sys.executable, peer, scene, "--vertices", str(vertices)],
                         capture_output=True, text=True, check=True).stdout
    m = re.search(r"^(.*): ([0-9.]+) M vertex-lights/s", out, re.M)
    return m.group(1), float(m.group(2))


def bench_rate(lightbench, scene, vertices, args):
    out = subprocess.run([lightbench, "bench", "--scene", scene, "--vertices", str(vertices),
                          "--runs", "5"] + args, capture_output=True, text=True, check=True)
    text = out.stdout + out.stderr
    rate = float(re.search(r"throughput\s+([0-9.]+) M vertex-lights/s", text).group(1))
    driver = re.search(r"driver ([^)]*\))", text)
    return (driver.group(1) if driver else ""), rate


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=os.path.join(ROOT, "scenes", "ff_peer.json"))
    ap.add_argument("--vertices", type=int, default=1 << 20)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--peer", default=os.path.join(ROOT, "..", "shared", "tools", "mesa_ff_peer.py"))
    ap.add_argument("--lightbench", default=os.path.join(ROOT, "target", "release", "lightbench"))
    # Points per invocation on the gpu: 4 was the fastest on llvmpipe
    # (docs/measurements.md); the library's default, 1, builds faster.
    ap.add_argument("--vertex-points", default="4", choices=["1", "2", "4"])
    a = ap.parse_args()
    for _, args in CONFIGS:
        if args[:2] == GPU:
            args.extend(["--vertex-points", a.vertex_points])
    best = {}
    names = {}
    for _ in range(a.rounds):
        names["peer"], r = peer_rate(a.peer, a.scene, a.vertices)
        best["peer"] = max(best.get("peer", 0.0), r)
        for label, args in CONFIGS:
            driver, r = bench_rate(a.lightbench, a.scene, a.vertices, args)
            if driver:
                names["gpu"] = driver
            best[label] = max(best.get(label, 0.0), r)
    print(f"peer: {names['peer']}; gpu driver: {names.get('gpu', '?')}, "
          f"{a.vertex_points} points an invocation; {a.vertices} vertices, "
          f"best of {a.rounds} rounds")
    print("| | M vertex-lights/s | ratio to the peer |")
    print("|---|---|---|")
    print(f"| Mesa fixed-function GL, 1 thread | {best['peer']:.0f} | 1.00 |")
    for label, _ in CONFIGS:
        print(f"| {label} | {best[label]:.0f} | {best[label] / best['peer']:.2f} |")
    print(f"precise / fast cost on the gpu: {best['gpu, fast'] / best['gpu, precise']:.2f}")


if __name__ == "__main__":
    main()
