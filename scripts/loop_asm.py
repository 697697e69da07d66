#!/usr/bin/env python3
"""What llvmpipe runs per light: the x86 instructions of the light loop of each
specialized per-vertex kernel, by numerics variant and light kind.

Mesa's llvmpipe prints the machine code it JIT-compiles under GALLIVM_DEBUG=asm
(Mesa 25.0.7's bookworm-backports build does; Debian 12's 22.3.6 ignores it),
with the shader cache off so that every pipeline is compiled. For each variant
and kind this runs `lightbench eval` on one point with 64 lights of that kind
(the issue-18 workload's light, repeated: attenuation 1, 0.1, 0.01, Blinn,
shininess 32, no gamma; 64, so that the loop is a loop: up to 8 lights the
kernels spell them out), takes the compute shader's body (`cs_co_variant`), and counts the
instructions between the target of its largest backward jump and that jump:
the light loop, one iteration of which lights 8 lanes (256-bit vectors). The
counts are static: a branch's both sides are counted, though llvmpipe skips a
side no lane takes (a `kortest`/`je` on the lane mask). Columns: instructions,
packed float arithmetic (v…ps), conditional branches, and stack moves (spills
and reloads, `(%rsp)` operands).

Usage: VK_ICD_FILENAMES=… LD_LIBRARY_PATH=… scripts/loop_asm.py [--lightbench PATH]
"""
import argparse, json, os, re, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
VARIANTS = ["precise", "fast", "lecture", "compensated"]
# Past UNROLLED_LIGHTS (shaders/scene.wgsl), and more than LLVM unrolls by itself.
LIGHTS = 64
ATT = {"constant": 1, "linear": 0.1, "quadratic": 0.01}


def light(kind, i):
    pos = [i - 3.5, 2, 3]
    if kind == "directional":
        return {"kind": "directional", "direction": [0.1 * i - 0.35, -1, -1]}
    if kind == "point":
        return {"kind": "point", "position": pos, "attenuation": ATT}
    return {"kind": "spot", "position": pos, "direction": [0, -1, -1], "outer_deg": 40,
            "inner_deg": 30, "attenuation": ATT}


def scene(kind):
    return {"camera": [0, 0, 5], "specular_model": "blinn", "gamma": "none",
            "material": {"diffuse": [0.8] * 3, "specular": [1] * 3, "shininess": 32},
            "lights": [light(kind, i % 8) for i in range(LIGHTS)]}


def loop_of(asm):
    """The instructions of cs_co_variant's largest backward-jump span."""
    body, inside = [], False
    for line in asm.splitlines():
        if line.strip().endswith(":") and not re.match(r"\s*[0-9a-f]+:", line):
            inside = line.strip() == "cs_co_variant:"
            continue
        m = re.match(r"\s*([0-9a-f]+):\s+(\S+)\s*(.*)", line)
        if inside and m:
            body.append((int(m.group(1), 16), m.group(2), m.group(3)))
    best = []
    for i, (addr, op, arg) in enumerate(body):
        if op.startswith("j") and re.fullmatch(r"-\d+", arg.strip()):
            after = body[i + 1][0] if i + 1 < len(body) else addr + 5
            target = after + int(arg)
            span = [b for b in body if target <= b[0] <= addr]
            if len(span) > len(best):
                best = span
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lightbench", default=os.path.join(ROOT, "target", "release", "lightbench"))
    a = ap.parse_args()
    env = dict(os.environ, GALLIVM_DEBUG="asm", MESA_SHADER_CACHE_DISABLE="true")
    with tempfile.TemporaryDirectory() as tmp:
        points = os.path.join(tmp, "p.csv")
        open(points, "w").write("x,y,z,nx,ny,nz\n0,0,0,0,0,1\n")
        print("| variant | kind | instructions | packed float | branches | stack moves |")
        print("|---|---|---|---|---|---|")
        for variant in VARIANTS:
            for kind in ["directional", "point", "spot"]:
                path = os.path.join(tmp, "s.json")
                json.dump(scene(kind), open(path, "w"))
                out = subprocess.run([a.lightbench, "eval", "--scene", path, "--points", points,
                                      "--backend", "gpu", "--numerics", variant],
                                     capture_output=True, text=True, env=env)
                loop = loop_of(out.stdout + out.stderr)
                if not loop:
                    sys.exit("no cs_co_variant in the output: this Mesa build does not print its code")
                fp = sum(1 for _, op, _ in loop if re.match(r"v.*ps$", op))
                br = sum(1 for _, op, _ in loop if op.startswith("j") and op != "jmp")
                st = sum(1 for _, _, arg in loop if "(%rsp)" in arg)
                print(f"| {variant} | {kind} | {len(loop)} | {fp} | {br} | {st} |")


if __name__ == "__main__":
    main()
