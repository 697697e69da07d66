#!/usr/bin/env python3
"""Executed x86 instructions per vertex-light under valgrind: a count the VM's
drift cannot move, for comparing builds of the kernels on llvmpipe. On Mesa
22.3.6 it repeats to 0.1; on Mesa 25.0.7 the precise kernel's count moved by 17
between runs of the same binary (cause unknown): run it twice.

callgrind counts every instruction the process runs, llvmpipe's JIT-compiled
kernels included (--smc-check=all-non-file). One `lightbench bench` at 1 and at 3
timed runs differs by two dispatches, so (Ir(3) − Ir(1)) / 2 / (vertices × 8) is
one dispatch's instructions per vertex-light, the per-vertex work (loads, stores)
spread over the 8 lights; compile, upload and checks cancel out.

Valgrind has no AVX-512: under it the default build (`cargo build --release`)
takes cpu-simd's AVX2 path, and llvmpipe generates AVX2 code, so the counts
describe that code, not the AVX-512 code a native run gets. Each measurement
takes about a minute.

Usage: scripts/instr_count.py BINARY[,BINARY...] [--mesa25 DIR] [-- bench args]
Mesa 25 is measured too when --mesa25 names the unpacked driver (docs/measurements.md).
"""
import argparse, os, re, subprocess, sys
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(os.path.dirname(HERE), "scenes", "ff_peer.json")
VERTICES, LIGHTS = 65536, 8


def env_of(mesa25):
    env = dict(os.environ)
    if mesa25:
        env["VK_ICD_FILENAMES"] = os.path.join(mesa25, "lvp25.json")
        env["LD_LIBRARY_PATH"] = os.path.join(mesa25, "root/usr/lib/x86_64-linux-gnu")
    return env


def count(binary, mesa25, numerics, runs, extra):
    cmd = ["valgrind", "--tool=callgrind", "--smc-check=all-non-file",
           "--callgrind-out-file=/dev/null", binary, "bench", "--scene", SCENE,
           "--vertices", str(VERTICES), "--backend", "gpu", "--runs", str(runs),
           "--numerics", numerics] + extra
    out = subprocess.run(cmd, capture_output=True, text=True, env=env_of(mesa25))
    if "within their derived bounds" not in out.stdout:
        sys.exit(f"{binary} {numerics}: the timed kernel's check did not pass:\n{out.stdout}{out.stderr[-2000:]}")
    return int(re.search(r"Collected : (\d+)", out.stderr).group(1))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binaries")
    ap.add_argument("--mesa25")
    ap.add_argument("extra", nargs="*")
    a = ap.parse_args()
    drivers = [("default", None)] + ([("Mesa 25", a.mesa25)] if a.mesa25 else [])
    jobs = [(b, d, n, r) for d in drivers for b in a.binaries.split(",")
            for n in ["precise", "fast"] for r in [1, 3]]
    with ThreadPoolExecutor(2) as ex:
        got = dict(zip(jobs, ex.map(lambda j: count(j[0], j[1][1], j[2], j[3], a.extra), jobs)))
    print("| driver | binary | precise | fast | precise / fast |\n|---|---|---|---|---|")
    for d in drivers:
        for b in a.binaries.split(","):
            per = [(got[(b, d, n, 3)] - got[(b, d, n, 1)]) / 2 / (VERTICES * LIGHTS)
                   for n in ["precise", "fast"]]
            print(f"| {d[0]} | {b} | {per[0]:.1f} | {per[1]:.1f} | {per[0] / per[1]:.2f} |")


if __name__ == "__main__":
    main()
