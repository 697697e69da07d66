#!/usr/bin/env bash
# The release binary on CPUs without AVX-512, emulated by Debian's qemu-user:
# Haswell (AVX2 and FMA: cpu-simd's 8-lane path) and Nehalem (SSE4.2, no AVX:
# the SSE2 baseline). Each runs `--version`, names the path cpu-simd takes, and
# evaluates a small scene on cpu-simd; the colors must be the native run's bit
# for bit on Haswell (against --simd-lanes 8) and on Nehalem (against
# --simd-lanes sse2), and within the agreement bound of the f64 reference
# (|a - r| <= 1e-4 |r| + 1e-6) on both. Run by .ci/run after the release build.
#
#   scripts/emulated_cpus.sh [BINARY]      (default: target/release/lightbench)
set -euo pipefail
bin="$(realpath "${1:-target/release/lightbench}")"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
cd "$(dirname "$0")/.."
# qemu says on stderr which of a CPU model's features TCG lacks; only a failure's
# stderr is shown.
emulated() {
    local cpu="$1"
    shift
    if ! qemu-x86_64 -cpu "$cpu" "$bin" "$@" 2>"$dir/stderr"; then
        grep -v "TCG doesn't support requested feature" "$dir/stderr" >&2 || true
        echo "emulated_cpus: FAILED on $cpu: lightbench $*" >&2
        exit 1
    fi
}
"$bin" city --lights 16 --vertices 4096 --scene-out "$dir/scene.json" --points-out "$dir/points.csv" >/dev/null
eval_on() { echo eval --scene "$dir/scene.json" --points "$dir/points.csv" --backend "$1" --out "$dir/$2"; }
"$bin" $(eval_on reference reference.csv) >/dev/null
"$bin" $(eval_on cpu-simd native8.csv) --simd-lanes 8 >/dev/null
"$bin" $(eval_on cpu-simd native_sse2.csv) --simd-lanes sse2 >/dev/null
for case in "Haswell native8.csv 8 lanes (AVX2+FMA)" "Nehalem native_sse2.csv 8 lanes (SSE2 baseline)"; do
    read -r cpu native path <<<"$case"
    emulated "$cpu" --version >/dev/null
    emulated "$cpu" bench --backend cpu-simd --vertices 4096 --runs 1 >"$dir/bench.txt"
    if ! grep -q "$path" "$dir/bench.txt"; then
        echo "emulated_cpus: FAILED: on $cpu cpu-simd did not take $path:" >&2
        grep -m1 "cpu-simd" "$dir/bench.txt" >&2
        exit 1
    fi
    emulated "$cpu" $(eval_on cpu-simd "$cpu.csv") >/dev/null
    if ! cmp -s "$dir/$cpu.csv" "$dir/$native"; then
        echo "emulated_cpus: FAILED: $cpu's colors differ from the native run's ($native)" >&2
        exit 1
    fi
    python3 - "$dir/$cpu.csv" "$dir/reference.csv" <<'PY'
import csv, sys
rows = lambda f: [list(map(float, r)) for r in list(csv.reader(open(f)))[1:]]
got, ref = rows(sys.argv[1]), rows(sys.argv[2])
assert len(got) == len(ref) > 0, (len(got), len(ref))
bad = [(i, g, r) for i, (a, b) in enumerate(zip(got, ref)) for g, r in zip(a, b)
       if not abs(g - r) <= 1e-4 * abs(r) + 1e-6]
if bad:
    sys.exit(f"emulated_cpus: FAILED: {len(bad)} channels beyond the agreement bound, first {bad[0]}")
PY
    echo "emulated_cpus: $cpu: $path, $(($(wc -l <"$dir/$cpu.csv") - 1)) colors the native run's bit for bit, within the agreement bound"
done
