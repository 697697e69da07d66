#!/usr/bin/env python3
"""Instructions a CPU backend spends per vertex-light of each kind, counted by callgrind.

Timings on a busy 2-vCPU VM move by up to 2x between runs; instruction counts
do not. For each light kind this builds two scenes from the base scene, one and
eight lights of that kind (its first light of the kind, shifted as the main
job's per-kind scenes are), runs `lightbench bench --backend B` on each under
`valgrind --tool=callgrind`, counting only inside the shading function
(cpu-simd: its tile jobs, `tile_job_*`, which inline `shade_tile` and the batches' loads and stores; cpu: `shade_point*`, with everything they call), and
reports (eight - one) / 7 per vertex: the marginal instructions of a light, and
directional over point. An instruction is not a cycle (a square root or a
division costs many), so the ratio bounds the timed one from above where the
point light's extra work is long-latency.

For llvmpipe's kernels, `scripts/instr_count.py` counts the same way per
dispatch. Needs valgrind. Each count runs `bench` under callgrind (about 50x slower), so
the default is 65,536 vertices and one timed run.

Usage: scripts/cpu_instructions.py [--scene scenes/default.json] [--backend cpu-simd]
                                   [--vertices 65536] [--lightbench PATH]
"""
import argparse, copy, json, os, re, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
FUNCTIONS = {"cpu-simd": "*tile_job*", "cpu": "*shade_point*"}
KINDS = ("directional", "point", "spot")


def kind_scene(base, kind, count):
    """`builtin::single_kind_scene`'s scene: `count` copies of the kind's first light,
    the i-th moved by 0.25·i along x."""
    template = next((l for l in base["lights"] if l["kind"] == kind), None)
    if template is None:
        return None
    scene = copy.deepcopy(base)
    scene["lights"] = []
    for i in range(count):
        light = copy.deepcopy(template)
        key = "direction" if kind == "directional" else "position"
        light[key][0] += 0.25 * i
        scene["lights"].append(light)
    return scene


def instructions(args, scene, tmp):
    path = os.path.join(tmp, "scene.json")
    with open(path, "w") as f:
        json.dump(scene, f)
    run = subprocess.run(
        ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null",
         f"--toggle-collect={FUNCTIONS[args.backend]}", args.lightbench, "bench",
         "--scene", path, "--backend", args.backend, "--vertices", str(args.vertices),
         "--runs", "1"],
        capture_output=True, text=True)
    found = re.search(r"Collected : (\d+)", run.stderr)
    if run.returncode != 0 or not found:
        sys.exit(f"cpu_instructions: bench failed under callgrind:\n{run.stderr[-2000:]}")
    # A count of a wrong result would mean nothing: bench checks a sample of the
    # timed run's colors against the reference's bounds.
    if "within their derived bounds" not in run.stdout:
        sys.exit(f"cpu_instructions: the timed run's check did not pass:\n{run.stdout}")
    return int(found.group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=os.path.join(ROOT, "scenes", "default.json"))
    ap.add_argument("--backend", choices=sorted(FUNCTIONS), default="cpu-simd")
    ap.add_argument("--vertices", type=int, default=65536)
    ap.add_argument("--lightbench", default=os.path.join(ROOT, "target", "release", "lightbench"))
    args = ap.parse_args()
    with open(args.scene) as f:
        base = json.load(f)
    # bench evaluates once to warm up and once timed: two passes over the points.
    evaluations = 2 * args.vertices
    per_light = {}
    with tempfile.TemporaryDirectory() as tmp:
        for kind in KINDS:
            one, eight = kind_scene(base, kind, 1), kind_scene(base, kind, 8)
            if one is None:
                continue
            diff = instructions(args, eight, tmp) - instructions(args, one, tmp)
            per_light[kind] = diff / (7 * evaluations)
            print(f"{kind}: {per_light[kind]:.2f} instructions per vertex-light", flush=True)
    if "directional" in per_light and "point" in per_light:
        print(f"directional/point: {per_light['directional'] / per_light['point']:.3f}")


if __name__ == "__main__":
    main()
