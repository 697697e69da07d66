// glTF KHR_lights_punctual as the Khronos sample viewer lights it: inverse square
// with the range window clamp(1 - (d/range)^4, 0, 1), the squared cone edge
// clamp(cos * scale + offset, 0, 1)^2, Lambert diffuse and Blinn-Phong specular
// (Phong where a scene asks for it).
// Judged under the gltf preset:
// `lightbench validate --light-fn examples/light-fns/gltf.wgsl --preset gltf` passes (18 cases).

fn gltf_window(range: f32, d: f32) -> f32 {
    if (range <= 0.0) {
        return 1.0;
    }
    let s = d / range;
    return clamp(1.0 - s * s * s * s, 0.0, 1.0);
}

fn gltf_cone(light: UserLight, cos_t: f32) -> f32 {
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
        if (d == 0.0) {
            // At the light itself there is no direction to light from.
            return vec3<f32>(0.0);
        }
        l = w / d;
        att = gltf_window(light.attenuation.x, d) / (d * d);
        if (light.kind.x == USER_SPOT) {
            att *= gltf_cone(light, dot(-l, light.direction.xyz));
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
