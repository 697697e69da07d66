// One pass of a per-vertex light loop split across passes, for devices that stop
// a shader's loops after a budget of iterations (llvmpipe before Mesa 25: 65,535
// per invocation). Each pass binds a window of the packed lights as its scene
// (at most the budget) and carries the running sum, compensation included,
// through `carry`, so the split sum is the one-pass sum, light for light.

// x: 1 on the first pass (start from emissive + ambient), y: 1 on the last
// (apply the transfer and write the color); else the sum goes on in `carry`.
@group(0) @binding(6) var<uniform> pass_info: vec4<u32>;
// Per point: the sum (2i) and its compensation (2i + 1).
@group(0) @binding(7) var<storage, read_write> carry: array<vec4<f32>>;

@compute @workgroup_size(VERTEX_WORKGROUP)
fn shade_vertices_pass(@builtin(global_invocation_id) gid: vec3<u32>,
                       @builtin(num_workgroups) groups: vec3<u32>) {
    // Clamped, not returned early, as in vertex.wgsl's shade_one.
    let index = vertex_index(gid, groups);
    let len = arrayLength(&colors);
    let i = min(index, len - 1u);
    let w = world_vertex(i);
    let p = w.p;
    let s = params;
    let n = unit(w.n);
    let v = unit(s.camera.xyz - p);
    var color = base_sum(s);
    if (pass_info.x == 0u) {
        color = Sum(carry[2u * i].xyz, carry[2u * i + 1u].xyz);
    }
    light_loops(&color, s, p, n, v);
    if (index >= len) {
        return;
    }
    if (pass_info.y == 1u) {
        colors[i] = vec4<f32>(apply_gamma(s, color.s), 1.0);
    } else {
        carry[2u * i] = vec4<f32>(color.s, 0.0);
        carry[2u * i + 1u] = vec4<f32>(color.c, 0.0);
    }
}
