#!/usr/bin/env python3
"""Where llvmpipe's time goes in a running kernel, on builds that print no code.

Debian 12's Mesa 22.3.6 ignores GALLIVM_DEBUG=asm (scripts/loop_asm.py needs
it), so this reads the code from the process instead. It starts `lightbench
bench` with the given arguments and many runs, lets it warm up, samples it with
`perf record`, copies the JIT-compiled code out of /proc/PID/mem (the anonymous
executable mappings), disassembles it with objdump, and stops the bench.

It then reports the share of samples in JIT code, and three kinds of per-lane
memory access in it:
- storage loops: Mesa 22 turns a storage load or store at a per-lane offset
  into a loop over the lanes, with a mask test per lane and a bounds check and
  a masked broadcast per component. Such a loop is found by its counter test:
  `cmp $0x8` (or `$0x10`), then `jae` to the loop's exit;
- gathers: a value read lane by lane, by `vpextrd` (the lane's offset out of a
  vector), `vmovd`/`vpinsrd` from memory (the load into the lane), and the
  bounds check before them (`vpcmpltud`). Mesa 22 reads a uniform-buffer field
  this way, even at a constant offset, wherever the load sits inside a branch
  (an early return's included); at a kernel's top level it loads it once;
- bounds-checked lane accesses: Mesa 25 reads and writes a storage buffer at a
  per-lane offset one lane and one component at a time, each behind a test of
  the offset against the buffer's size, a `cmp` of two registers and a `jae`
  past the access. The count is of those tests; the share is of the samples
  within 8 instructions of one (a window, so an estimate).

Needs perf (Debian: linux-perf) and objdump (binutils). The bench is this
script's child, so reading its memory needs no privileges beyond the default
ptrace scope.

Usage: scripts/jit_profile.py [--lightbench PATH] [--warmup 8] [--seconds 4] -- BENCH ARGS
  e.g. scripts/jit_profile.py -- --scene scenes/ff_peer.json --backend gpu --numerics fast --vertex-points 4
"""
import argparse, collections, os, re, subprocess, sys, tempfile, time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def jit_regions(pid):
    """(start, end) of the process's anonymous executable mappings."""
    regions = []
    for line in open(f"/proc/{pid}/maps"):
        f = line.split()
        if "x" in f[1] and len(f) == 5:
            lo, hi = (int(x, 16) for x in f[0].split("-"))
            regions.append((lo, hi))
    return regions


def disassemble(pid, regions, tmp):
    """(address, mnemonic, operands) of every instruction in the regions."""
    code = []
    with open(f"/proc/{pid}/mem", "rb") as mem:
        for i, (lo, hi) in enumerate(regions):
            mem.seek(lo)
            path = os.path.join(tmp, f"jit{i}.bin")
            open(path, "wb").write(mem.read(hi - lo))
            out = subprocess.run(["objdump", "-D", "-b", "binary", "-m", "i386:x86-64",
                                  f"--adjust-vma={lo:#x}", path],
                                 capture_output=True, text=True, check=True).stdout
            for l in out.splitlines():
                m = re.match(r"\s*([0-9a-f]+):\s+(?:[0-9a-f]{2} )+\s*(\S+)\s*(.*)", l)
                if m:
                    code.append((int(m.group(1), 16), m.group(2), m.group(3)))
    return code


def lane_loops(code):
    """[start, exit) of each per-lane loop: its counter test jumps to the exit."""
    loops = []
    for i, (addr, op, arg) in enumerate(code[:-1]):
        nxt = code[i + 1]
        if op == "cmp" and re.match(r"\$0x(8|10),%e", arg) and nxt[1] == "jae":
            # The loop's head (the counter's increment) sits just above the test.
            loops.append((addr - 0x20, int(nxt[2].split()[0], 16)))
    return loops


def lane_checks(code):
    """Indices of the bounds tests of lane-by-lane accesses: `cmp %eX,%eY; jae`."""
    return [i for i in range(1, len(code))
            if code[i][1] == "jae" and code[i - 1][1] == "cmp"
            and re.fullmatch(r"%e\w+,%e\w+", code[i - 1][2])]


def is_gather(op, arg):
    """An instruction of a lane-by-lane read (see the module's doc)."""
    return (op.startswith(("vpextrd", "vpinsrd", "vpcmpltud"))
            or (op == "vmovd" and "(" in arg))


def samples(data):
    """Percent of all samples at each sampled address, and the JIT total."""
    out = subprocess.run(["perf", "report", "-i", data, "--sort", "dso,sym", "--stdio"],
                         capture_output=True, text=True, check=True).stdout
    at, jit = collections.Counter(), 0.0
    for l in out.splitlines():
        m = re.match(r"\s*([0-9.]+)%\s+\[JIT\].*\[\.\]\s+0x([0-9a-f]+)", l)
        if m:
            at[int(m.group(2), 16)] += float(m.group(1))
            jit += float(m.group(1))
    return at, jit


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lightbench", default=os.path.join(ROOT, "target", "release", "lightbench"))
    ap.add_argument("--warmup", type=float, default=8, help="seconds before sampling")
    ap.add_argument("--seconds", type=float, default=4, help="seconds sampled")
    ap.add_argument("bench", nargs=argparse.REMAINDER, help="lightbench bench's arguments")
    a = ap.parse_args()
    args = [x for x in a.bench if x != "--"]
    bench = subprocess.Popen([a.lightbench, "bench", "--runs", "1000"] + args,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    with tempfile.TemporaryDirectory() as tmp:
        try:
            time.sleep(a.warmup)
            if bench.poll() is not None:
                sys.exit(f"the bench ended before sampling: {bench.stderr.read().strip()}")
            data = os.path.join(tmp, "perf.data")
            subprocess.run(["perf", "record", "-q", "-F", "1000", "-o", data, "-p",
                            str(bench.pid), "--", "sleep", str(a.seconds)],
                           check=True, capture_output=True)
            at, jit = samples(data)
            # Only the mappings that were sampled: llvmpipe's allocator may hold
            # others (earlier kernels, free space).
            sampled = [(lo, hi) for lo, hi in jit_regions(bench.pid)
                       if any(lo <= addr < hi for addr in at)]
            code = disassemble(bench.pid, sampled, tmp)
        finally:
            bench.kill()
            bench.wait()
    # A mapping may hold other kernels (llvmpipe packs its JIT code): keep the
    # 4 KiB pages that were sampled.
    pages = {addr >> 12 for addr in at}
    code = [c for c in code if c[0] >> 12 in pages]
    loops = lane_loops(code)
    in_loops = sum(p for addr, p in at.items() if any(lo <= addr < hi for lo, hi in loops))
    print(f"samples in JIT code: {jit:.1f}%; in {len(loops)} per-lane storage loops: "
          f"{in_loops:.1f}% ({100 * in_loops / max(jit, 1e-9):.0f}% of the JIT code's)")
    gathers = [addr for addr, op, arg in code if is_gather(op, arg)]
    in_gathers = sum(at.get(addr, 0.0) for addr in gathers)
    print(f"in gathers: {len(gathers)} instructions, {in_gathers:.1f}% of the samples "
          f"({100 * in_gathers / max(jit, 1e-9):.0f}% of the JIT code's)")
    checks = lane_checks(code)
    near = {j for i in checks for j in range(max(0, i - 8), min(len(code), i + 9))}
    in_checked = sum(at.get(code[j][0], 0.0) for j in near)
    print(f"bounds-checked lane accesses: {len(checks)} tests, {in_checked:.1f}% of the "
          f"samples within 8 instructions of one ({100 * in_checked / max(jit, 1e-9):.0f}% "
          f"of the JIT code's)")
    print(f"JIT code: {len(code)} instructions; loop sizes in bytes: "
          f"{', '.join(str(hi - lo) for lo, hi in loops)}")


if __name__ == "__main__":
    main()
