// Device behaviours that change results (src/gpu/probe.rs): every input comes
// from a buffer, so nothing is folded at shader-creation time.

@group(0) @binding(0) var<storage, read> probe_in: array<f32>;
@group(0) @binding(1) var<storage, read_write> probe_out: array<f32>;

// Inputs: 0 a subnormal, 1 one, 2 1e-20, 3 a = 1 + 2^-12, 4 fl(a * a), 5 zero,
// 6 the f32 after 1, 7 the number n of summed terms, 8.. the terms.
@compute @workgroup_size(1)
fn probe() {
    // A subnormal input kept (1e-40) or flushed (0).
    probe_out[0] = probe_in[0] * probe_in[1];
    // A subnormal result of normal inputs (1e-40) kept or flushed.
    probe_out[1] = probe_in[2] * probe_in[2];
    // a * a - fl(a * a): 0 when rounded before the subtraction, 2^-24 when fused.
    probe_out[2] = probe_in[3] * probe_in[3] - probe_in[4];
    probe_out[3] = pow(probe_in[5], probe_in[5]);
    probe_out[4] = acos(probe_in[6]);
    let n = u32(probe_in[7]);
    var naive = 0.0;
    // The kernels' own sum_add (NUMERICS is set to compensated for this module),
    // and the same steps with the operands visible to the compiler.
    var s_plain = 0.0;
    var c_plain = 0.0;
    var acc = Sum(vec3<f32>(0.0), vec3<f32>(0.0));
    for (var i = 0u; i < n; i += 1u) {
        let t = probe_in[8u + i];
        naive += t;
        sum_add(&acc, vec3<f32>(t), probe_in[1]);
        let y = t - c_plain;
        let u = s_plain + y;
        c_plain = (u - s_plain) - y;
        s_plain = u;
    }
    probe_out[5] = naive;
    probe_out[6] = acc.s.x;
    probe_out[7] = s_plain;
}

// How many loop iterations one invocation may run in total: llvmpipe's loop
// limiter ends every loop after 65535 iterations summed over the invocation.
// Input 0: the iterations to try; output 0: the iterations that ran.
@compute @workgroup_size(1)
fn probe_loop_budget() {
    let n = u32(probe_in[0]);
    var count = 0u;
    for (var i = 0u; i < n; i += 1u) {
        count += 1u;
    }
    probe_out[0] = f32(count);
}
