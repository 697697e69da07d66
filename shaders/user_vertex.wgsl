// The harness around a user's light function: one invocation per point, the
// contributions summed in light order with the kernels' own sum, base and
// output transfer (scene.wgsl, lighting.wgsl).

@group(0) @binding(2) var<storage, read> user_positions: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> user_normals: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> user_colors: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> user_lights: array<UserLight>;
@group(0) @binding(7) var<uniform> user_material: UserMaterial;

// The scene's light count, set at pipeline creation. Up to UNROLLED_LIGHTS the
// harness spells the loop out with constant indices, as the built-in kernels do
// (scene.wgsl): llvmpipe reads a light at a constant index once a batch, where a
// loop's index is a per-lane value to it and each light's fields are gathered.
override USER_LIGHTS: u32;

fn user_at(color: ptr<function, Sum>, k: u32, s: SceneParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    if (k < USER_LIGHTS) {
        sum_add(color, user_light(user_lights[k], user_material, p, n, v), s.gamma.z);
    }
}

fn user_lights_sum(color: ptr<function, Sum>, s: SceneParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    if (USER_LIGHTS <= UNROLLED_LIGHTS) {
        user_at(color, 0u, s, p, n, v);
        user_at(color, 1u, s, p, n, v);
        user_at(color, 2u, s, p, n, v);
        user_at(color, 3u, s, p, n, v);
        user_at(color, 4u, s, p, n, v);
        user_at(color, 5u, s, p, n, v);
        user_at(color, 6u, s, p, n, v);
        user_at(color, 7u, s, p, n, v);
        return;
    }
    for (var k = 0u; k < USER_LIGHTS; k += 1u) {
        user_at(color, k, s, p, n, v);
    }
}

// The index clamped and only the store guarded, not an early return: inside any
// branch Mesa 22.3's llvmpipe reads a uniform lane by lane (vertex.wgsl's
// shade_one says more), and the harness should not slow your function down.
@compute @workgroup_size(VERTEX_WORKGROUP)
fn shade_user(@builtin(global_invocation_id) gid: vec3<u32>,
              @builtin(num_workgroups) groups: vec3<u32>) {
    let index = gid.x + gid.y * groups.x * VERTEX_WORKGROUP;
    let len = arrayLength(&user_colors);
    let i = min(index, len - 1u);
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
    user_lights_sum(&color, s, p, n, v);
    if (index < len) {
        user_colors[i] = vec4<f32>(apply_gamma(s, color.s), 1.0);
    }
}
