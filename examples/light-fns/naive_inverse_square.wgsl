// glTF's light model (examples/light-fns/gltf.wgsl) written naively: the
// direction w / d and the falloff 1/d^2 with no guard at d = 0. At a light's
// own position both divide by zero and the result is NaN. Judged under the gltf
// preset it is flagged there, and only there:
// `lightbench validate --light-fn examples/light-fns/naive_inverse_square.wgsl --preset gltf`
// fails (exit 1), naming the NaN at the point on the light.

fn naive_window(range: f32, d: f32) -> f32 {
    if (range <= 0.0) {
        return 1.0;
    }
    let s = d / range;
    return clamp(1.0 - s * s * s * s, 0.0, 1.0);
}

fn naive_cone(light: UserLight, cos_t: f32) -> f32 {
    // scale = 1 / max(min_width, cos(inner) - cos(outer)), offset = -cos(outer) * scale
    let width = max(light.spot.y, light.cone.w - light.cone.z);
    let scale = 1.0 / width;
    let t = clamp(cos_t * scale - light.cone.z * scale, 0.0, 1.0);
    return t * t;
}

fn user_light(light: UserLight, material: UserMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    var l = -light.direction.xyz;
    var att = 1.0;
    if (light.kind.x != USER_DIRECTIONAL) {
        let w = light.position.xyz - p;
        let d = length(w);
        l = w / d;
        att = naive_window(light.attenuation.x, d) / (d * d);
        if (light.kind.x == USER_SPOT) {
            att *= naive_cone(light, dot(-l, light.direction.xyz));
        }
    }
    let ndl = dot(n, l);
    if (ndl <= 0.0) {
        return vec3<f32>(0.0);
    }
    // Blinn-Phong (the gltf preset's), or Phong where the scene asks for it.
    var s: f32;
    if (material.model.x == USER_BLINN) {
        s = pow0(max(dot(n, unit(l + v)), 0.0), material.specular.w);
    } else {
        s = pow0(max(dot(reflect(-l, n), v), 0.0), material.specular.w);
    }
    return light.radiance.rgb * att * (material.diffuse.rgb * ndl + material.specular.rgb * s);
}
