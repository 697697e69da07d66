// The lecture's light sources as a user would write them: Phong (or Blinn)
// diffuse and specular, attenuation 1/(k0 + k1 d + k2 d^2), a hard spot cutoff
// or a smoothstep edge and a cone exponent. Judged under the lecture preset:
// `lightbench validate --light-fn examples/light-fns/lecture.wgsl` passes (40 cases).
//
// It calls two helpers of the kernels' own (shaders/lighting.wgsl, which
// lightbench puts before this file): `unit`, a normalization that stays finite
// for tiny and huge vectors, and `pow0`, pow with pow(0, 0) = 1.

fn lecture_falloff(light: UserLight, d: f32) -> f32 {
    let k = light.attenuation;
    return 1.0 / (k.x + d * (k.y + k.z * d));
}

fn lecture_cone(light: UserLight, cos_t: f32) -> f32 {
    var f = 0.0;
    if (light.kind.y == USER_EDGE_HARD) {
        f = select(0.0, 1.0, cos_t >= light.cone.z);
    } else {
        f = smoothstep(light.cone.z, light.cone.w, cos_t);
    }
    if (light.spot.x != 0.0) {
        f *= pow0(max(cos_t, 0.0), light.spot.x);
    }
    return f;
}

fn user_light(light: UserLight, material: UserMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    var l = -light.direction.xyz;
    var att = 1.0;
    if (light.kind.x != USER_DIRECTIONAL) {
        let w = light.position.xyz - p;
        l = unit(w);
        att = lecture_falloff(light, length(w));
        if (light.kind.x == USER_SPOT) {
            att *= lecture_cone(light, dot(-l, light.direction.xyz));
        }
    }
    let ndl = dot(n, l);
    if (ndl <= 0.0) {
        return vec3<f32>(0.0);
    }
    var s: f32;
    if (material.model.x == USER_BLINN) {
        s = pow0(max(dot(n, unit(l + v)), 0.0), material.specular.w);
    } else {
        s = pow0(max(dot(reflect(-l, n), v), 0.0), material.specular.w);
    }
    let response = material.diffuse.rgb * ndl + material.specular.rgb * s;
    return light.radiance.rgb * att * response;
}
