// The scene's bindings, shared by every kernel, and the light loop over them.

@group(0) @binding(0) var<uniform> params: SceneParams;
@group(0) @binding(1) var<storage, read> lights: array<LightData>;

// The lit, gamma-encoded color of point p with (unnormalized) normal n_raw.
fn shade_point(p: vec3<f32>, n_raw: vec3<f32>) -> vec3<f32> {
    let s = params;
    let n = safe_normalize(n_raw);
    let v = safe_normalize(s.camera.xyz - p);
    var color = s.base.rgb;
    for (var i = 0u; i < s.modes.z; i += 1u) {
        color += light_contribution(s, lights[i], p, n, v);
    }
    return apply_gamma(s, color);
}
