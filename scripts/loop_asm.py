#!/usr/bin/env python3
"""What llvmpipe runs per light: the x86 instructions of each specialized
per-vertex kernel, by numerics variant and light kind.

Mesa's llvmpipe prints the machine code it JIT-compiles under GALLIVM_DEBUG=asm
(Mesa 25.0.7's bookworm-backports build does; Debian 12's 22.3.6 ignores it),
with the shader cache off so that every pipeline is compiled. For each variant
and kind this runs `lightbench eval` on one point, with the peer workload's
light (attenuation 1, 0.1, 0.01, Blinn, shininess 32, no gamma) repeated, and
takes the compute shader's body (`cs_co_variant`), one point an invocation
(`--vertex-points 1`):

- at 8 lights, the count the benchmarks run: the kernels spell such a loop out,
  so the per-light figure is (body − the body with one light) / 7, as the main
  job takes its marginal cost (the kernel with no lights computes a constant
  color and skips the loads and normalizations, which the first light brings:
  the "first light's setup" column, over its per-light figure);
- at 64 lights, where the loop is a loop: the instructions between the target
  of the body's largest backward jump and that jump (one iteration lights 8
  lanes). Its index is a per-lane value to llvmpipe, so each light's fields are
  gathered lane by lane (`vpinsrd`/`vpextrd`): the gather column counts those.

The counts are static: a branch's both sides are counted, though llvmpipe skips
a side no lane takes (a `kortest`/`je` on the lane mask). Other columns: packed
float arithmetic (v…ps) and stack moves (spills and reloads, `(%rsp)` operands).

Usage: VK_ICD_FILENAMES=… LD_LIBRARY_PATH=… scripts/loop_asm.py [--lightbench PATH]
"""
import argparse, json, os, re, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
VARIANTS = ["precise", "fast", "lecture", "compensated"]
# UNROLLED_LIGHTS (shaders/scene.wgsl), and past it: more than LLVM unrolls by itself.
UNROLLED, LOOPED = 8, 64
ATT = {"constant": 1, "linear": 0.1, "quadratic": 0.01}


def light(kind, i):
    pos = [i - 3.5, 2, 3]
    if kind == "directional":
        return {"kind": "directional", "direction": [0.1 * i - 0.35, -1, -1]}
    if kind == "point":
        return {"kind": "point", "position": pos, "attenuation": ATT}
    return {"kind": "spot", "position": pos, "direction": [0, -1, -1], "outer_deg": 40,
            "inner_deg": 30, "attenuation": ATT}


def scene(kind, lights):
    return {"camera": [0, 0, 5], "specular_model": "blinn", "gamma": "none",
            "material": {"diffuse": [0.8] * 3, "specular": [1] * 3, "shininess": 32},
            "lights": [light(kind, i % 8) for i in range(lights)]}


def body_of(asm):
    """cs_co_variant's instructions: (address, mnemonic, operands)."""
    body, inside = [], False
    for line in asm.splitlines():
        if line.strip().endswith(":") and not re.match(r"\s*[0-9a-f]+:", line):
            inside = line.strip() == "cs_co_variant:"
            continue
        m = re.match(r"\s*([0-9a-f]+):\s+(\S+)\s*(.*)", line)
        if inside and m:
            body.append((int(m.group(1), 16), m.group(2), m.group(3)))
    return body


def loop_of(body):
    """The instructions of the body's largest backward-jump span."""
    best = []
    for i, (addr, op, arg) in enumerate(body):
        if op.startswith("j") and re.fullmatch(r"-\d+", arg.strip()):
            after = body[i + 1][0] if i + 1 < len(body) else addr + 5
            target = after + int(arg)
            span = [b for b in body if target <= b[0] <= addr]
            if len(span) > len(best):
                best = span
    return best


def counts(code):
    fp = sum(1 for _, op, _ in code if re.match(r"v.*ps$", op))
    st = sum(1 for _, _, arg in code if "(%rsp)" in arg)
    gather = sum(1 for _, op, _ in code if op.startswith(("vpinsr", "vpextr")))
    return len(code), fp, st, gather


def compile_body(lightbench, tmp, s, variant, env):
    path = os.path.join(tmp, "s.json")
    json.dump(s, open(path, "w"))
    points = os.path.join(tmp, "p.csv")
    out = subprocess.run([lightbench, "eval", "--scene", path, "--points", points,
                          "--backend", "gpu", "--numerics", variant, "--vertex-points", "1"],
                         capture_output=True, text=True, env=env)
    body = body_of(out.stdout + out.stderr)
    if not body:
        sys.exit("no cs_co_variant in the output: this Mesa build does not print its code")
    return body


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lightbench", default=os.path.join(ROOT, "target", "release", "lightbench"))
    a = ap.parse_args()
    env = dict(os.environ, GALLIVM_DEBUG="asm", MESA_SHADER_CACHE_DISABLE="true")
    with tempfile.TemporaryDirectory() as tmp:
        open(os.path.join(tmp, "p.csv"), "w").write("x,y,z,nx,ny,nz\n0,0,0,0,0,1\n")
        print(f"| variant | kind | a light of {UNROLLED} | packed float | stack moves "
              f"| first light's setup | a loop iteration of {LOOPED} | of which gathers |")
        print("|---|---|---|---|---|---|---|---|")
        for variant in VARIANTS:
            dark = counts(compile_body(a.lightbench, tmp, scene("point", 0), variant, env))
            for kind in ["directional", "point", "spot"]:
                one = counts(compile_body(a.lightbench, tmp, scene(kind, 1), variant, env))
                body = compile_body(a.lightbench, tmp, scene(kind, UNROLLED), variant, env)
                # Per light: over the kernel with one light.
                n, fp, st, _ = [(x - o) / (UNROLLED - 1) for x, o in zip(counts(body), one)]
                setup = one[0] - dark[0] - n
                loop = loop_of(compile_body(a.lightbench, tmp, scene(kind, LOOPED), variant, env))
                ln, _, _, gather = counts(loop)
                print(f"| {variant} | {kind} | {n:.0f} | {fp:.0f} | {st:.0f} | {setup:.0f} "
                      f"| {ln} | {gather} |")


if __name__ == "__main__":
    main()
