#!/usr/bin/env bash
# Breaks the evaluators on purpose, one small change at a time, and checks that
# `cargo test` notices each: a mutation that survives is a missing test.
#
#   scripts/mutants.sh                 # every mutation
#   scripts/mutants.sh wgsl- cpu-hard  # those whose id contains a word given
#   MUTANTS_ALL=1 scripts/mutants.sh   # a survivor also runs the rest of the suite
#
# Each mutation is applied to a copy of the committed tree (under
# target/mutants/, with ../shared linked beside it so the suite finds its data),
# the suite is built, and its tests run one by one, most likely killers first,
# stopping at the first failure. The copy's target directory starts as hard
# links of target/debug, so only lightbench itself is rebuilt. The working tree
# is never touched. Prints one line per mutation and the survivors at the end;
# exits 1 when any survived.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
work="$repo/target/mutants/work"
copy="$work/lightbench"

# id | file | text to find (exactly once) | replacement | test prefixes, in order
mutations() {
    cat <<'EOF'
wgsl-near|shaders/lighting.wgsl|return num / select(far, near, is_near);|return num / select(far, near * 1.001, is_near);|numerics::case_ numerics:: agreement::gpu presets:: lecture::
wgsl-far|shaders/lighting.wgsl|return num / select(far, near, is_near);|return num / select(far * 1.001, near, is_near);|numerics::case_ numerics:: agreement::gpu presets:: lecture::
wgsl-hard|shaders/lighting.wgsl|return select(0.0, 1.0, cos_t >= light.cone.x);|return select(0.0, 1.0, cos_t > light.cone.x);|extremes::a_point_exactly_on_a_hard_cone numerics:: presets:: extremes::
wgsl-smooth|shaders/lighting.wgsl|    return t * t * (3.0 - 2.0 * t);|    return t * t * (3.0 - 2.002 * t);|numerics:: agreement::gpu presets::
wgsl-gamma|shaders/lighting.wgsl|    let g = s.gamma.x;|    let g = s.gamma.x * 1.0002;|numerics:: agreement::gpu lecture::
wgsl-window|shaders/lighting.wgsl|    var w = clamp(1.0 - s2 * s2, 0.0, 1.0);|    var w = clamp(1.0 - 1.01 * s2 * s2, 0.0, 1.0);|numerics:: presets:: agreement::gpu
cpu-near|src/eval/cpu/lighting.rs|        power(r, orders[0]) / near|        power(r, orders[0]) / (near * 1.001)|numerics::case_ numerics:: agreement::cpu_ presets:: lecture::
cpu-far|src/eval/cpu/lighting.rs|        power(r, orders[1]) / far|        power(r, orders[1]) / (far * 1.001)|numerics::case_ numerics:: agreement::cpu_ presets:: lecture::
cpu-hard|src/eval/cpu/lighting.rs|    if cos_t >= light.cone[0] {|    if cos_t > light.cone[0] {|extremes::a_point_exactly_on_a_hard_cone numerics:: presets:: extremes::
cpu-smooth|src/eval/cpu/lighting.rs|    let t = edge_t(light, cos_t);\n    t * t * (3.0 - 2.0 * t)|    let t = edge_t(light, cos_t);\n    t * t * (3.0 - 2.002 * t)|numerics:: agreement::cpu_ presets::
cpu-gamma|src/eval/cpu/lighting.rs|    let g = s.gamma[0];|    let g = s.gamma[0] * 1.0002;|numerics:: agreement::cpu_ lecture::
cpu-window|src/eval/cpu/lighting.rs|    let mut w = (1.0 - s2 * s2).clamp(0.0, 1.0);|    let mut w = (1.0 - 1.01 * s2 * s2).clamp(0.0, 1.0);|numerics:: presets:: agreement::cpu_
simd-near|src/eval/cpu_simd.rs|/ is_near.blend(near, far)|/ is_near.blend(near * f32x8::splat(1.001), far)|numerics::case_ numerics:: agreement::cpu_simd presets:: specialize::cpu_simd
simd-far|src/eval/cpu_simd.rs|/ is_near.blend(near, far)|/ is_near.blend(near, far * f32x8::splat(1.001))|numerics::case_ numerics:: agreement::cpu_simd presets:: specialize::cpu_simd
simd-hard|src/eval/cpu_simd.rs|_ => cos_t.cmp_ge(co).blend(f32x8::ONE, f32x8::ZERO),|_ => cos_t.cmp_gt(co).blend(f32x8::ONE, f32x8::ZERO),|extremes::a_point_exactly_on_a_hard_cone numerics:: presets:: extremes::
simd-smooth|src/eval/cpu_simd.rs|t * t * (f32x8::splat(3.0) - f32x8::splat(2.0) * t)|t * t * (f32x8::splat(3.0) - f32x8::splat(2.002) * t)|numerics:: agreement::cpu_simd presets:: specialize::cpu_simd
simd-gamma|src/eval/cpu_simd.rs|            let g = s.gamma[0];|            let g = s.gamma[0] * 1.0002;|numerics:: agreement::cpu_simd specialize::cpu_simd
simd-window|src/eval/cpu_simd.rs|let mut w = (f32x8::ONE - s2 * s2)|let mut w = (f32x8::ONE - f32x8::splat(1.01) * s2 * s2)|numerics:: presets:: agreement::cpu_simd
ref-attenuation|src/eval/reference.rs|            1.0 / (kc + kl * d + kq * d * d)|            1.001 / (kc + kl * d + kq * d * d)|lecture:: numerics:: presets:: agreement::
ref-hard|src/eval/reference.rs|        _ if cos_t >= co => 1.0,|        _ if cos_t > co => 1.0,|extremes::a_point_exactly_on_a_hard_cone numerics:: presets:: extremes:: lecture::
ref-smooth|src/eval/reference.rs|    t * t * (3.0 - 2.0 * t)|    t * t * (3.0 - 2.002 * t)|lecture:: numerics:: presets:: agreement::
ref-gamma|src/eval/reference.rs|let (g, a) = (f64::from(exponent), f64::from(scale));|let (g, a) = (f64::from(exponent) * 1.0002, f64::from(scale));|lecture:: numerics:: agreement::
ref-window|src/eval/reference.rs|(1.0 - (d / r).powi(4)).clamp(0.0, 1.0)|(1.0 - 1.01 * (d / r).powi(4)).clamp(0.0, 1.0)|presets:: numerics:: agreement::
EOF
}

# A fresh copy of the committed tree, ../shared beside it, deps' builds linked.
mkdir -p "$work"
rm -rf "$copy"
mkdir -p "$copy"
git -C "$repo" archive HEAD | tar -x -C "$copy"
# The copy lies inside the repository, so cargo reads the repository's
# .cargo/config.toml too; its own would add the same flags a second time and
# make every dependency rebuild.
rm -f "$copy/.cargo/config.toml"
ln -sfn "$(cd "$repo/../shared" 2>/dev/null && pwd || echo /nonexistent)" "$work/shared"
export CARGO_TARGET_DIR="$repo/target/mutants/target"
if [ ! -d "$CARGO_TARGET_DIR/debug" ] && [ -d "$repo/target/debug" ]; then
    mkdir -p "$CARGO_TARGET_DIR"
    cp -al "$repo/target/debug" "$CARGO_TARGET_DIR/debug"
fi
export LIGHTBENCH_REQUIRE_GPU="${LIGHTBENCH_REQUIRE_GPU:-1}"
unset XDG_RUNTIME_DIR

apply() { # file old new: replace exactly one occurrence, or fail
    python3 - "$@" <<'EOF'
import sys
path, old, new = sys.argv[1], sys.argv[2].replace("\\n", "\n"), sys.argv[3].replace("\\n", "\n")
text = open(path).read()
if text.count(old) != 1:
    sys.exit(f"{path}: {text.count(old)} occurrences of {old!r}, expected 1")
open(path, "w").write(text.replace(old, new))
EOF
}

survivors=()
summary=()
while IFS='|' read -r id file old new prefixes; do
    [ -n "$id" ] || continue
    if [ $# -gt 0 ]; then
        wanted=no
        for w in "$@"; do [[ "$id" == *"$w"* ]] && wanted=yes; done
        [ "$wanted" = yes ] || continue
    fi
    cp "$copy/$file" "$copy/$file.orig"
    apply "$copy/$file" "$old" "$new"
    binary="$(cd "$copy" && cargo test --test suite --no-run 2>&1 | grep -o '([^)]*/deps/suite-[0-9a-f]*)' | tr -d '()' | tail -1)"
    [ -n "$binary" ] || { echo "mutants: $id: the suite did not build" >&2; exit 2; }
    mapfile -t all < <(cd "$copy" && "$binary" --list 2>/dev/null | sed -n 's/: test$//p')
    order=()
    for p in $prefixes; do
        for t in "${all[@]}"; do
            [[ "$t" == "$p"* && " ${order[*]} " != *" $t "* ]] && order+=("$t")
        done
    done
    if [ "${MUTANTS_ALL:-0}" = 1 ]; then
        for t in "${all[@]}"; do [[ " ${order[*]} " == *" $t "* ]] || order+=("$t"); done
    fi
    killer=""
    for t in "${order[@]}"; do
        if ! (cd "$copy" && "$binary" --exact "$t" >/dev/null 2>&1); then
            killer="$t"
            break
        fi
    done
    mv "$copy/$file.orig" "$copy/$file"
    if [ -n "$killer" ]; then
        line="killed    $id by $killer"
    else
        line="SURVIVED  $id (${#order[@]} tests ran)"
        survivors+=("$id")
    fi
    echo "$line"
    summary+=("$line")
done < <(mutations)

echo
echo "mutants: ${#summary[@]} run, ${#survivors[@]} survived${survivors:+: ${survivors[*]}}"
[ ${#survivors[@]} -eq 0 ]
