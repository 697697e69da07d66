// The harness around a user's light function: one invocation per point, the
// contributions summed in light order with the kernels' own sum, base and
// output transfer (scene.wgsl, lighting.wgsl).

@group(0) @binding(2) var<storage, read> user_positions: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> user_normals: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> user_colors: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> user_lights: array<UserLight>;
@group(0) @binding(7) var<uniform> user_material: UserMaterial;

@compute @workgroup_size(VERTEX_WORKGROUP)
fn shade_user(@builtin(global_invocation_id) gid: vec3<u32>,
              @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * VERTEX_WORKGROUP;
    if (i >= arrayLength(&user_colors)) {
        return;
    }
    let s = params;
    var p = user_positions[i].xyz;
    var n_raw = user_normals[i].xyz;
    if (HAS_MODEL_MATRIX) {
        p = model_point(s, p);
        n_raw = model_normal(s, n_raw);
    }
    let n = unit(n_raw);
    let v = unit(s.camera.xyz - p);
    var color = base_sum(s);
    for (var k = 0u; k < s.modes.z; k += 1u) {
        sum_add(&color, user_light(user_lights[k], user_material, p, n, v), s.gamma.z);
    }
    user_colors[i] = vec4<f32>(apply_gamma(s, color.s), 1.0);
}
