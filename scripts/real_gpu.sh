#!/usr/bin/env bash
# The real-GPU figures in one prepared run, for a machine lent for minutes
# (docs/commands.md, "A real GPU"): the device and driver, the adapters wgpu
# sees, the main job (per-kind costs, directional/point, the copy and fma roofs,
# each numerics variant's cost and error), and `bench` of one and eight
# directional and point lights and of the fixed-function peer's scene, precise
# and fast, at a size where a dispatch is not all overhead.
#
# Usage: scripts/real_gpu.sh [LIGHTBENCH]   (default target/release/lightbench)
# Writes into $OUT (default ./real_gpu_out): device.txt, adapters.txt,
# main_job.txt and report/, bench_*.txt and bench_*.json, times.txt (each
# step's exit code and seconds).
# VERTICES (main job, default 4194304) and BENCH_VERTICES (default 16777216)
# set the sizes; a dry run on lavapipe takes smaller ones.
set -u
lb=${1:-target/release/lightbench}
out=${OUT:-real_gpu_out}
vertices=${VERTICES:-4194304}
bench_vertices=${BENCH_VERTICES:-16777216}
here=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
[ -x "$lb" ] || { echo "real_gpu.sh: no lightbench binary at $lb (build it with cargo build --release)" >&2; exit 2; }

# Each step is timed and may fail without stopping the rest: a lent machine's
# minutes are better spent on every figure that works than on none.
step() {
    local name=$1
    shift
    local start=$SECONDS
    "$@" > "$out/$name.txt" 2>&1
    echo "$name rc=$? seconds=$((SECONDS - start))" >> "$out/times.txt"
}

{ nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv 2>&1 || true
  uname -a; nproc; } > "$out/device.txt"
step adapters "$lb" adapters
step main_job "$lb" --vertices "$vertices" --report "$out/report"

# The per-kind scenes `scripts/cpu_instructions.py` counts: the default scene's
# first light of a kind, one and eight of it, the i-th moved by 0.25 i along x.
python3 - "$here/scenes/default.json" "$out" <<'EOF'
import copy, json, sys
base = json.load(open(sys.argv[1]))
for kind, key in (("directional", "direction"), ("point", "position")):
    template = next(l for l in base["lights"] if l["kind"] == kind)
    for count in (1, 8):
        scene = copy.deepcopy(base)
        scene["lights"] = []
        for i in range(count):
            light = copy.deepcopy(template)
            light[key][0] += 0.25 * i
            scene["lights"].append(light)
        json.dump(scene, open(f"{sys.argv[2]}/{kind}{count}.json", "w"))
EOF
for numerics in precise fast; do
    for scene in directional1 directional8 point1 point8; do
        step "bench_${scene}_$numerics" "$lb" bench --scene "$out/$scene.json" --backend gpu \
            --numerics "$numerics" --vertices "$bench_vertices" --runs 9 \
            --json "$out/bench_${scene}_$numerics.json"
    done
    for points in 1 4; do
        step "bench_ff_peer_${numerics}_$points" "$lb" bench --scene "$here/scenes/ff_peer.json" \
            --backend gpu --numerics "$numerics" --vertex-points "$points" \
            --vertices "$bench_vertices" --runs 9 --json "$out/bench_ff_peer_${numerics}_$points.json"
    done
done
cat "$out/times.txt"
