// LearnOpenGL's spotlight edge as its tutorial writes it:
// intensity = clamp((theta - outer) / (inner - outer), 0, 1), with
// epsilon = inner - outer in cosines and no guard for epsilon = 0, and its
// polynomial k0 + k1 d + k2 d^2 as written. Judged under the learnopengl preset
// with a spot whose inner and outer angles are equal
// (examples/light-fns/inner-equals-outer.json):
// `lightbench validate --light-fn examples/light-fns/learnopengl_cone.wgsl --preset learnopengl --scene examples/light-fns/inner-equals-outer.json`
// fails (exit 1): NaN at d = 1e30, where k2 = 0 times d^2 = inf is 0 * inf. The
// edge's 1/0 at inner = outer gives +-inf, which clamp turns into the hard
// cutoff the reference computes there (docs/light-fns.md).

fn user_light(light: UserLight, material: UserMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    var l = -light.direction.xyz;
    var att = 1.0;
    if (light.kind.x != USER_DIRECTIONAL) {
        let w = light.position.xyz - p;
        let d = length(w);
        l = unit(w);
        let k = light.attenuation;
        att = 1.0 / (k.x + k.y * d + k.z * d * d);
        if (light.kind.x == USER_SPOT) {
            let theta = dot(-l, light.direction.xyz);
            let epsilon = light.cone.w - light.cone.z;
            att *= clamp((theta - light.cone.z) / epsilon, 0.0, 1.0);
        }
    }
    let ndl = dot(n, l);
    if (ndl <= 0.0) {
        return vec3<f32>(0.0);
    }
    let r = reflect(-l, n);
    let s = pow0(max(dot(r, v), 0.0), material.specular.w);
    return light.radiance.rgb * att * (material.diffuse.rgb * ndl + material.specular.rgb * s);
}
