// The lighting model, as pure functions. The single WGSL source of truth for every
// kernel; src/cpu.rs mirrors it function for function, with the same names.

// x / |x|, or the zero vector for a zero-length x (no NaN from normalize(0)).
fn safe_normalize(x: vec3<f32>) -> vec3<f32> {
    let len2 = dot(x, x);
    if (len2 > 0.0) {
        return x * inverseSqrt(len2);
    }
    return vec3<f32>(0.0);
}

// x^e with the cases WGSL leaves undefined made explicit: x^0 = 1 (also 0^0,
// where llvmpipe's pow returns 0), and x <= 0 gives 0 for e > 0.
fn pow0(x: f32, e: f32) -> f32 {
    if (e == 0.0) {
        return 1.0;
    }
    if (x <= 0.0) {
        return 0.0;
    }
    return pow(x, e);
}

// 1 / (constant + linear*d + quadratic*d^2), in Horner form.
fn attenuation(k: vec4<f32>, d: f32) -> f32 {
    return 1.0 / (k.x + d * (k.y + k.z * d));
}

fn smooth_cone(light: LightData, cos_t: f32) -> f32 {
    // smoothstep(cos(outer), cos(inner), cos_t) with the edge width's reciprocal
    // precomputed in f64.
    let t = clamp((cos_t - light.cone.x) * light.cone.y, 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

fn hard_cone(light: LightData, cos_t: f32) -> f32 {
    // A point exactly on the cone is lit (the lecture's `angle > cutoff -> 0`).
    return select(0.0, 1.0, cos_t >= light.cone.x);
}

// The cone factor for cos_t = cos(angle between the cone axis and the ray to p).
fn spot_factor(light: LightData, cos_t: f32) -> f32 {
    var f: f32;
    if (SPOT_MIXED) {
        if (light.kind.y == CONE_SMOOTH) {
            f = smooth_cone(light, cos_t);
        } else {
            f = hard_cone(light, cos_t);
        }
    } else if (SPOT_SMOOTH) {
        f = smooth_cone(light, cos_t);
    } else {
        f = hard_cone(light, cos_t);
    }
    if (SPOT_EXPONENT) {
        if (light.cone.z != 0.0) {
            f *= pow0(max(cos_t, 0.0), light.cone.z);
        }
    }
    return f;
}

fn phong_base(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> f32 {
    return dot(reflect(-l, n), v);
}

fn blinn_base(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> f32 {
    return dot(n, safe_normalize(l + v));
}

// The specular factor s; called only where n.l > 0. The model comes from the
// SPECULAR_MODEL override, or from SceneParams in the uber kernel.
fn specular_term(s: SceneParams, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> f32 {
    var x: f32;
    if (SPECULAR_MODEL == SPECULAR_RUNTIME) {
        if (s.modes.x == SPECULAR_BLINN) {
            x = blinn_base(n, l, v);
        } else {
            x = phong_base(n, l, v);
        }
    } else if (SPECULAR_MODEL == SPECULAR_BLINN) {
        x = blinn_base(n, l, v);
    } else {
        x = phong_base(n, l, v);
    }
    return pow0(max(x, 0.0), s.specular.w);
}

// material.diffuse * max(n.l, 0) + material.specular * s, zero where n.l <= 0.
fn surface_response(s: SceneParams, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let ndl = dot(n, l);
    if (ndl <= 0.0) {
        return vec3<f32>(0.0);
    }
    var r = s.diffuse.rgb * ndl;
    if (SPECULAR) {
        r += s.specular.rgb * specular_term(s, n, l, v);
    }
    return r;
}

// The light vector is precomputed on the CPU: no normalization, no distance, no
// attenuation per vertex.
fn directional_contribution(s: SceneParams, light: LightData, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return light.radiance.rgb * surface_response(s, n, light.direction.xyz, v);
}

// xyz: the unit vector toward a positioned light, w: its attenuation; all zero
// for a light at the point itself, which then contributes nothing.
fn incidence(light: LightData, p: vec3<f32>) -> vec4<f32> {
    let w = light.position.xyz - p;
    let d2 = dot(w, w);
    if (d2 <= 0.0) {
        return vec4<f32>(0.0);
    }
    let inv_d = inverseSqrt(d2);
    var att = 1.0;
    if (ATTENUATION) {
        att = attenuation(light.attenuation, d2 * inv_d);
    }
    return vec4<f32>(w * inv_d, att);
}

fn point_contribution(s: SceneParams, light: LightData, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let i = incidence(light, p);
    return i.w * light.radiance.rgb * surface_response(s, n, i.xyz, v);
}

fn spot_contribution(s: SceneParams, light: LightData, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let i = incidence(light, p);
    let f = i.w * spot_factor(light, dot(-i.xyz, light.direction.xyz));
    return f * light.radiance.rgb * surface_response(s, n, i.xyz, v);
}

// The uber kernel's per-light branch on kind.
fn light_contribution(s: SceneParams, light: LightData, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    if (light.kind.x == LIGHT_DIRECTIONAL) {
        return directional_contribution(s, light, n, v);
    }
    if (light.kind.x == LIGHT_POINT) {
        return point_contribution(s, light, p, n, v);
    }
    return spot_contribution(s, light, p, n, v);
}

fn srgb_encode(x: f32) -> f32 {
    let c = clamp(x, 0.0, 1.0);
    if (c <= 0.0031308) {
        return 12.92 * c;
    }
    return 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

fn gamma_power(s: SceneParams, c: vec3<f32>) -> vec3<f32> {
    let g = s.gamma.x;
    if (g == 1.0) {
        // pow(x, 1) is not exactly x on every device (exp2(log2(x))).
        return s.gamma.y * c;
    }
    return s.gamma.y * vec3<f32>(pow0(c.r, g), pow0(c.g, g), pow0(c.b, g));
}

fn gamma_srgb(c: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(srgb_encode(c.r), srgb_encode(c.g), srgb_encode(c.b));
}

// The output transfer: from the GAMMA_MODE override, or from SceneParams in the
// uber kernel. Branches test the override itself so they fold.
fn apply_gamma(s: SceneParams, c: vec3<f32>) -> vec3<f32> {
    if (GAMMA_MODE == GAMMA_RUNTIME) {
        if (s.modes.y == GAMMA_POWER) {
            return gamma_power(s, c);
        }
        if (s.modes.y == GAMMA_SRGB) {
            return gamma_srgb(c);
        }
        return c;
    }
    if (GAMMA_MODE == GAMMA_POWER) {
        return gamma_power(s, c);
    }
    if (GAMMA_MODE == GAMMA_SRGB) {
        return gamma_srgb(c);
    }
    return c;
}
