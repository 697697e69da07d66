// The scene's bindings, shared by every kernel, and the light loops over them.

@group(0) @binding(0) var<uniform> params: SceneParams;
// Packed by kind: counts.x directional, then counts.y point, then counts.z spot.
@group(0) @binding(1) var<storage, read> lights: array<LightData>;
// The first UNIFORM_LIGHT_CAPACITY of the same lights: on lavapipe a uniform load
// with a loop index is a cheap broadcast, a storage load is not.
@group(0) @binding(5) var<uniform> uniform_lights: array<LightData, UNIFORM_LIGHT_CAPACITY>;

fn light_at(i: u32) -> LightData {
    if (UNIFORM_LIGHTS) {
        return uniform_lights[i];
    }
    return lights[i];
}

// The model matrix (HAS_MODEL_MATRIX): an object-space vertex to world space. Per-vertex
// kernels only; G-buffer texels are already in world space.
fn model_point(s: SceneParams, p: vec3<f32>) -> vec3<f32> {
    return s.model_x.xyz * p.x + s.model_y.xyz * p.y + s.model_z.xyz * p.z + s.model_w.xyz;
}

// The normal by the inverse-transpose of the model's upper 3x3 (precomputed).
fn model_normal(s: SceneParams, n: vec3<f32>) -> vec3<f32> {
    return s.normal_x.xyz * n.x + s.normal_y.xyz * n.y + s.normal_z.xyz * n.z;
}

// The running sum's start: emissive + ambient where the scene has them.
fn base_sum(s: SceneParams) -> Sum {
    var color = Sum(vec3<f32>(0.0), vec3<f32>(0.0));
    if (BASE) {
        color.s = s.base.rgb;
    }
    return color;
}

// The lit, gamma-encoded color of point p with (unnormalized) normal n_raw.
fn shade_point(p: vec3<f32>, n_raw: vec3<f32>) -> vec3<f32> {
    let s = params;
    let n = unit(n_raw);
    let v = unit(s.camera.xyz - p);
    var color = base_sum(s);
    light_loops(&color, s, p, n, v);
    return apply_gamma(s, color.s);
}

// Every light of the bound scene into `color`, in packed order. A pass of a
// split loop (vertex_pass.wgsl) binds a window of the lights as its scene and
// carries `color` from the pass before.
fn light_loops(color: ptr<function, Sum>, s: SceneParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    if (SPECIALIZED) {
        // A loop per kind (no per-light branch on kind), bounds fixed at compile time.
        let first_point = N_DIRECTIONAL;
        let first_spot = first_point + N_POINT;
        let end = first_spot + N_SPOT;
        if (HAS_DIRECTIONAL) {
            for (var i = 0u; i < first_point; i += 1u) {
                sum_add(color, directional_contribution(s, light_at(i), n, v), s.gamma.z);
            }
        }
        if (HAS_POINT) {
            for (var i = first_point; i < first_spot; i += 1u) {
                sum_add(color, point_contribution(s, light_at(i), p, n, v), s.gamma.z);
            }
        }
        if (HAS_SPOT) {
            for (var i = first_spot; i < end; i += 1u) {
                sum_add(color, spot_contribution(s, light_at(i), p, n, v), s.gamma.z);
            }
        }
    } else {
        for (var i = 0u; i < s.modes.z; i += 1u) {
            sum_add(color, light_contribution(s, lights[i], p, n, v), s.gamma.z);
        }
    }
}
