// The lighting model, as pure functions. The single WGSL source of truth for every
// kernel; src/eval/cpu/lighting.rs mirrors it function for function, with the same names.

fn max_abs(x: vec3<f32>) -> f32 {
    return max(abs(x.x), max(abs(x.y), abs(x.z)));
}

// The exponent e with m = f * 2^e, f in [0.5, 1): scaling by 2^-e is exact and puts
// the largest component in [0.5, 1), so a squared length can neither overflow
// (above ~1.8e19 unscaled) nor underflow (below ~1e-19).
fn exponent_of(m: f32) -> i32 {
    return frexp(m).exp;
}

// Squared lengths in this range were computed without overflow or underflow, so
// the unscaled formula rounds exactly as the scaled one: the fast path.
const SAFE_LEN2_MIN: f32 = 7.888609e-31; // 2^-100
const SAFE_LEN2_MAX: f32 = 1.2676506e30; // 2^100

// The fast variant's floor on squared lengths (the smallest normal f32): a zero
// vector times inverseSqrt of it is 0, not 0 * inf.
const FAST_LEN2_MIN: f32 = 1.1754944e-38; // 2^-126

// (s, 1/s) for the power of two s that brings a vector x with len2 = x.x into
// range, by selects: 1 inside the safe range; 2^100 below it, where every
// component is below 2^-50 and any non-zero one at least 2^-149, so (s x).(s x)
// lies in [2^-98, 2^102]; 2^-100 above it (inf included), where the largest
// component is above 2^49 and at most 2^128, so (s x).(s x) lies in
// [2^-102, 2^58]. Scaling by s is exact, so the result is the one the frexp
// scaling gives, bit for bit (tested on the cpu mirror and on the device).
fn range_scale(len2: f32) -> vec2<f32> {
    let down = select(vec2<f32>(1.0), vec2<f32>(SAFE_LEN2_MIN, SAFE_LEN2_MAX), len2 > SAFE_LEN2_MAX);
    return select(down, vec2<f32>(SAFE_LEN2_MAX, SAFE_LEN2_MIN), len2 < SAFE_LEN2_MIN);
}

// safe_normalize without a branch (BRANCH_FREE_RANGES): a non-zero scaled x has a
// squared length of at least 2^-102, so the floor only changes the zero vector's.
fn scaled_normalize(x: vec3<f32>) -> vec3<f32> {
    let u = x * range_scale(dot(x, x)).x;
    return u * inverseSqrt(max(dot(u, u), FAST_LEN2_MIN));
}

// x / |x|, or the zero vector for a zero-length x (no NaN from normalize(0)).
fn safe_normalize(x: vec3<f32>) -> vec3<f32> {
    if (BRANCH_FREE_RANGES) {
        return scaled_normalize(x);
    }
    let len2 = dot(x, x);
    if ((len2 >= SAFE_LEN2_MIN) & (len2 <= SAFE_LEN2_MAX)) {
        return x * inverseSqrt(len2);
    }
    let m = max_abs(x);
    if (m == 0.0) {
        return vec3<f32>(0.0);
    }
    let u = ldexp(x, vec3<i32>(-exponent_of(m)));
    return u * inverseSqrt(dot(u, u));
}

// The unit vector of x by the variant's formula; the zero vector for a zero x.
fn unit(x: vec3<f32>) -> vec3<f32> {
    if (NUMERICS == NUMERICS_FAST) {
        return x * inverseSqrt(max(dot(x, x), FAST_LEN2_MIN));
    }
    if (NUMERICS == NUMERICS_LECTURE) {
        // normalize as written: length overflows above ~1.8e19 and underflows below ~1e-19.
        let len = length(x);
        if (len == 0.0) {
            return vec3<f32>(0.0);
        }
        return x / len;
    }
    return safe_normalize(x);
}

// x^e with the cases WGSL leaves undefined made explicit: x^0 = 1 (also 0^0,
// where llvmpipe's pow returns 0), and x <= 0 gives 0 for e > 0. The fast
// variant spells pow as exp2(e log2 x), which WGSL's pow bound is inherited from.
fn pow0(x: f32, e: f32) -> f32 {
    if (e == 0.0) {
        return 1.0;
    }
    if (x <= 0.0) {
        return 0.0;
    }
    if (NUMERICS == NUMERICS_FAST) {
        return exp2(e * log2(x));
    }
    return pow(x, e);
}

// log2(x) for finite x > 0 by a polynomial: x = m 2^e with m in [sqrt(1/2), sqrt(2)),
// log2(m) = t q(t), t = m - 1, q fitted at Chebyshev nodes. Absolute error about
// 2.8e-5 (bounded by POLY_LOG2_ERROR in src/numerics/bounds.rs). The fast variant's gamma.
fn poly_log2(x: f32) -> f32 {
    let fr = frexp(x);
    let low = fr.fract < 0.70710677;
    let m = select(fr.fract, 2.0 * fr.fract, low);
    let e = f32(select(fr.exp, fr.exp - 1, low));
    let t = m - 1.0;
    let q = 1.4426405 + t * (-0.7206292 + t * (0.48573784 + t * (-0.38967522 + t * 0.25028785)));
    return e + t * q;
}

// 2^y by a polynomial on the fraction, relative error about 3.5e-6
// (POLY_EXP2_ERROR); y is clamped to where 2^y is between the smallest subnormal
// and overflow, and the power of two is applied in two steps so each is in range.
fn poly_exp2(y: f32) -> f32 {
    let c = clamp(y, -149.0, 128.0);
    let i = floor(c);
    let f = c - i;
    let p = 1.0000035 + f * (0.6929729 + f * (0.24160436 + f * (0.051745 + f * 0.013670309)));
    let k = i32(i);
    return ldexp(ldexp(p, k / 2), k - k / 2);
}

// pow0 by the two polynomials, for e >= 0 (gamma exponents). Below the smallest
// normal (frexp of a flushed subnormal is 0) it returns 0, off by at most 2^(-126 e).
fn poly_pow(x: f32, e: f32) -> f32 {
    if (e == 0.0) {
        return 1.0;
    }
    if (x < FAST_LEN2_MIN) {
        return 0.0;
    }
    return poly_exp2(e * poly_log2(x));
}

// x^n for n in 0..=2.
fn power(x: f32, n: u32) -> f32 {
    if (n == 0u) {
        return 1.0;
    }
    if (n == 1u) {
        return x;
    }
    return x * x;
}

// 1 / (constant + linear*d + quadratic*d^2) for d = |w| and r = 1/d, with the
// powers of d below the lowest (`orders.x`) and above the highest (`orders.y`)
// non-zero coefficient factored out, so every denominator is at least that
// coefficient: near the light 1/(d^s (k_s + d(..))) in Horner form, far away
// r^q / (k_q + r(..)), where nothing overflows.
fn attenuation(k: vec4<f32>, orders: vec2<u32>, d: f32, r: f32) -> f32 {
    // The orders are per light (uniform across invocations); near/far is per point,
    // so it is a select rather than a branch that SIMD lanes could disagree on.
    var near: f32;
    if (orders.x == 0u) {
        near = k.x + d * (k.y + k.z * d);
    } else if (orders.x == 1u) {
        near = k.y + d * k.z;
    } else {
        near = k.z;
    }
    var far: f32;
    if (orders.y == 2u) {
        far = k.z + r * (k.y + r * k.x);
    } else if (orders.y == 1u) {
        far = k.y + r * k.x;
    } else {
        far = k.x;
    }
    let is_near = d <= 1.0;
    let num = select(power(r, orders.y), power(r, orders.x), is_near);
    return num / select(far, near, is_near);
}

// The polynomial's orders, packed in kind.w as lowest | highest << 2; in a
// specialized kernel whose lights share them, the ATTENUATION_ORDERS override, so
// the compiler keeps one near and one far form: llvmpipe before Mesa 25 runs
// every side of a branch on a loaded value (docs/measurements.md).
fn orders_of(light: LightData) -> vec2<u32> {
    if (ATTENUATION_ORDERS != ORDERS_RUNTIME) {
        return vec2<u32>(ATTENUATION_ORDERS & 3u, ATTENUATION_ORDERS >> 2u);
    }
    return vec2<u32>(light.kind.w & 3u, light.kind.w >> 2u);
}

// The engines' windowed form (glTF, Filament, Bevy, three.js):
// clamp(1 - (d/range)^4, 0, 1)^power * min(r^decay, 1/floor), r = 1/d, with
// k = (1/range or 0, decay, 1/floor or +inf, power). Far away (d/range)^4
// overflows to inf and the window clamps to 0; near the light min() is the
// floor, so nothing divides.
fn windowed_attenuation(k: vec4<f32>, d: f32, r: f32) -> f32 {
    let s = d * k.x;
    let s2 = s * s;
    var w = clamp(1.0 - s2 * s2, 0.0, 1.0);
    if (k.w == 2.0) {
        w = w * w;
    }
    var f: f32;
    if (k.y == 2.0) {
        f = r * r;
    } else {
        f = pow0(r, k.y);
    }
    return w * min(f, k.z);
}

// The lecture's polynomial by the variant's formula.
fn polynomial_attenuation(light: LightData, d: f32, r: f32) -> f32 {
    let k = light.attenuation;
    if (NUMERICS == NUMERICS_LECTURE) {
        return 1.0 / (k.x + k.y * d + k.z * d * d);
    }
    if (NUMERICS == NUMERICS_FAST) {
        return 1.0 / (k.x + d * (k.y + k.z * d));
    }
    return attenuation(k, orders_of(light), d, r);
}

// The light's attenuation at distance d (r = 1/d): by the ATTENUATION_MODEL
// override, or per light (kind.z) in the uber kernel and mixed scenes.
fn falloff(light: LightData, d: f32, r: f32) -> f32 {
    if (ATTENUATION_MODEL == ATTENUATION_SKIP) {
        return 1.0;
    }
    if (ATTENUATION_MODEL == ATTENUATION_WINDOWED) {
        return windowed_attenuation(light.attenuation, d, r);
    }
    if (ATTENUATION_MODEL == ATTENUATION_RUNTIME) {
        if (light.kind.z == ATTENUATION_WINDOWED) {
            return windowed_attenuation(light.attenuation, d, r);
        }
    }
    return polynomial_attenuation(light, d, r);
}

// t = clamp((cos_t - cos(outer)) * scale, 0, 1): the edge's parameter, its scale
// (1 / (cos(inner) - cos(outer)), or 1/max(min_width, ...) for squared) precomputed in f64.
fn edge_t(light: LightData, cos_t: f32) -> f32 {
    return clamp((cos_t - light.cone.x) * light.cone.y, 0.0, 1.0);
}

// smoothstep(cos(outer), cos(inner), cos_t): the lecture, three.js.
fn smooth_cone(light: LightData, cos_t: f32) -> f32 {
    let t = edge_t(light, cos_t);
    return t * t * (3.0 - 2.0 * t);
}

// LearnOpenGL's clamp ramp.
fn linear_cone(light: LightData, cos_t: f32) -> f32 {
    return edge_t(light, cos_t);
}

// glTF, Filament, Bevy: clamp(cos_t * scale + offset, 0, 1)^2.
fn squared_cone(light: LightData, cos_t: f32) -> f32 {
    let t = edge_t(light, cos_t);
    return t * t;
}

// A smooth edge by profile (CONE_SMOOTH, CONE_LINEAR or CONE_SQUARED).
fn edge_cone(light: LightData, profile: u32, cos_t: f32) -> f32 {
    if (profile == CONE_LINEAR) {
        return linear_cone(light, cos_t);
    }
    if (profile == CONE_SQUARED) {
        return squared_cone(light, cos_t);
    }
    return smooth_cone(light, cos_t);
}

// `angle`: the lecture variant's angle in degrees.
fn hard_cone(light: LightData, cos_t: f32, angle: f32) -> f32 {
    if (NUMERICS == NUMERICS_LECTURE) {
        // The lecture's `if (light_to_surface_angle > cone_angle) attenuation = 0`.
        return select(1.0, 0.0, angle > light.position.w);
    }
    // A point exactly on the cone is lit, as in the lecture.
    return select(0.0, 1.0, cos_t >= light.cone.x);
}

// The cone factor for cos_t = cos(angle between the cone axis and the ray to p).
fn spot_factor(light: LightData, cos_t: f32) -> f32 {
    // The lecture variant goes through the angle, degrees(acos(dot)), the dot clamped
    // so acos is defined; its smooth edge is evaluated on that angle's cosine, so the
    // model is unchanged and only the round trip's error is added.
    var c = cos_t;
    var angle = 0.0;
    if (NUMERICS == NUMERICS_LECTURE) {
        angle = degrees(acos(clamp(cos_t, -1.0, 1.0)));
        c = cos(radians(angle));
    }
    var f: f32;
    if (SPOT_PROFILE == CONE_RUNTIME) {
        if (light.kind.y == CONE_HARD) {
            f = hard_cone(light, cos_t, angle);
        } else {
            f = edge_cone(light, light.kind.y, c);
        }
    } else if (SPOT_PROFILE == CONE_SMOOTH) {
        // Each profile tested on the override itself, so the others fold away
        // (a profile passed as an argument would keep all three in the IR).
        f = smooth_cone(light, c);
    } else if (SPOT_PROFILE == CONE_LINEAR) {
        f = linear_cone(light, c);
    } else if (SPOT_PROFILE == CONE_SQUARED) {
        f = squared_cone(light, c);
    } else {
        f = hard_cone(light, cos_t, angle);
    }
    if (SPOT_EXPONENT) {
        if (light.cone.z != 0.0) {
            f *= pow0(max(cos_t, 0.0), light.cone.z);
        }
    }
    return f;
}

// reflect(-l, n) . v, with reflect(-l, n) = -l - 2 dot(n, -l) n spelled through
// ndl = dot(n, l): dot(n, -l) is -ndl to the bit (negation is exact, and
// round-to-nearest is symmetric), and -l - (2 (-ndl)) n rounds as (2 ndl) n - l,
// so these are reflect's bits without its second dot product, which llvmpipe's
// compiler does not find to be the first one negated.
fn phong_base(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, ndl: f32) -> f32 {
    return dot((2.0 * ndl) * n - l, v);
}

fn blinn_base(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> f32 {
    return dot(n, unit(l + v));
}

// The specular factor s; called only where n.l > 0. The model comes from the
// SPECULAR_MODEL override, or from SceneParams in the uber kernel.
fn specular_term(s: SceneParams, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, ndl: f32) -> f32 {
    var x: f32;
    if (SPECULAR_MODEL == SPECULAR_RUNTIME) {
        if (s.modes.x == SPECULAR_BLINN) {
            x = blinn_base(n, l, v);
        } else {
            x = phong_base(n, l, v, ndl);
        }
    } else if (SPECULAR_MODEL == SPECULAR_BLINN) {
        x = blinn_base(n, l, v);
    } else {
        x = phong_base(n, l, v, ndl);
    }
    return specular_power(max(x, 0.0), s.specular.w);
}

// Whole-number exponents up to this are raised by whole_power: 2^16, 17 bits.
const MAX_WHOLE_POWER: f32 = 65536.0;

// x^n for n in 1..=65536 by binary powering: the squarings x^(2^k), and for each
// set bit k of n, acc *= x^(2^k). At most 32 multiplications, each rounding once,
// so the relative error is below (n - 1) u (u = 2^-24), where WGSL's pow allows
// at least 4 n u through exp2(n log2 x) (docs/numerics.md). For a cosine x (at
// most 1 + a few ulp) the products used lie between x^n and x: none overflows,
// and none flushes unless x^n is below 2^-126. With n a constant the compiler
// unrolls the loop and folds the bit tests, leaving only the multiplications.
fn whole_power(x: f32, n: u32) -> f32 {
    var acc = 1.0;
    var base = x;
    for (var k = 0u; k < 17u; k += 1u) {
        if ((n & (1u << k)) != 0u) {
            acc = acc * base;
        }
        base = base * base;
    }
    return acc;
}

// The whole number n in 1..=MAX_WHOLE_POWER that e is, else 0.
fn whole_exponent(e: f32) -> u32 {
    let whole = (e >= 1.0) & (e <= MAX_WHOLE_POWER) & (fract(e) == 0.0);
    return select(0u, u32(clamp(e, 0.0, MAX_WHOLE_POWER)), whole);
}

// The specular power x^e (x >= 0): whole_power for a whole-number exponent, which
// is cheaper than pow and rounds less, pow0 otherwise and in the lecture's variant
// (its pow as written). Specialized kernels know the exponent (SPECULAR_POWER,
// 0 for none); the uber kernel tests it, so both compute the same products.
fn specular_power(x: f32, e: f32) -> f32 {
    if (NUMERICS == NUMERICS_LECTURE) {
        return pow0(x, e);
    }
    if (SPECULAR_POWER > 0u) {
        return whole_power0(x, SPECULAR_POWER);
    }
    if (SPECIALIZED) {
        return pow0(x, e);
    }
    let n = whole_exponent(e);
    if (n > 0u) {
        return whole_power0(x, n);
    }
    return pow0(x, e);
}

// pow0 for a whole exponent n >= 1: 0 for x <= 0 (by a select, not a branch), and
// a NaN stays NaN, as in pow0.
fn whole_power0(x: f32, n: u32) -> f32 {
    return select(whole_power(x, n), 0.0, x <= 0.0);
}

// material.diffuse * max(n.l, 0) + material.specular * s, zero where n.l <= 0.
fn surface_response(s: SceneParams, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let ndl = dot(n, l);
    if (ndl <= 0.0) {
        return vec3<f32>(0.0);
    }
    var r = s.diffuse.rgb * ndl;
    if (SPECULAR) {
        r += s.specular.rgb * specular_term(s, n, l, v, ndl);
    }
    return r;
}

// The light vector is precomputed on the CPU: no normalization, no distance, no
// attenuation per vertex.
fn directional_contribution(s: SceneParams, light: LightData, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return light.radiance.rgb * surface_response(s, n, light.direction.xyz, v);
}

// xyz: the unit vector toward a positioned light, w: its attenuation; all zero
// for a light at the point itself, which then contributes nothing. Outside the
// safe range, halving before subtracting keeps w finite for any finite inputs and
// scaling by a power of two keeps its squared length in range; both are exact, so
// the two paths agree bit for bit wherever both are valid.
fn incidence(light: LightData, p: vec3<f32>) -> vec4<f32> {
    let w = light.position.xyz - p;
    if (NUMERICS == NUMERICS_LECTURE) {
        // As written: d = length(w), l = w / d, 1 / (k0 + k1 d + k2 d^2).
        let d = length(w);
        if (d == 0.0) {
            return vec4<f32>(0.0);
        }
        return vec4<f32>(w / d, falloff(light, d, 1.0 / d));
    }
    if (NUMERICS == NUMERICS_FAST) {
        // One inverseSqrt and one division, no range checks.
        let d2 = dot(w, w);
        let inv_d = inverseSqrt(max(d2, FAST_LEN2_MIN));
        return vec4<f32>(w * inv_d, falloff(light, d2 * inv_d, inv_d));
    }
    if (BRANCH_FREE_RANGES) {
        return scaled_incidence(light, p);
    }
    let d2 = dot(w, w);
    if ((d2 >= SAFE_LEN2_MIN) & (d2 <= SAFE_LEN2_MAX)) {
        let inv_d = inverseSqrt(d2);
        return vec4<f32>(w * inv_d, falloff(light, d2 * inv_d, inv_d));
    }
    let half_w = 0.5 * light.position.xyz - 0.5 * p;
    let m = max_abs(half_w);
    if (m == 0.0) {
        return vec4<f32>(0.0);
    }
    let e = exponent_of(m);
    let u = ldexp(half_w, vec3<i32>(-e));
    let len2 = dot(u, u);
    let inv = inverseSqrt(len2);
    var att = 1.0;
    if (ATTENUATION_MODEL != ATTENUATION_SKIP) {
        // d = |w| = len2 * inv * 2^(e+1) and r = 1/d = inv * 2^-(e+1): no division.
        let d = ldexp(len2 * inv, e + 1);
        let r = ldexp(inv, -(e + 1));
        att = falloff(light, d, r);
    }
    return vec4<f32>(u * inv, att);
}

// incidence's precise form without a branch (BRANCH_FREE_RANGES): always on
// w / 2, which halving before subtracting makes exact and finite for any finite
// inputs, scaled by range_scale; the same values as the branch's two paths.
fn scaled_incidence(light: LightData, p: vec3<f32>) -> vec4<f32> {
    let half_w = 0.5 * light.position.xyz - 0.5 * p;
    let scale = range_scale(dot(half_w, half_w));
    let u = half_w * scale.x;
    let len2 = dot(u, u);
    let inv = inverseSqrt(max(len2, FAST_LEN2_MIN));
    // d = |w| = 2 |u| / s and r = 1/d = (s / 2) / |u|: powers of two, no division.
    let d = len2 * inv * (2.0 * scale.y);
    let r = inv * (0.5 * scale.x);
    return vec4<f32>(u * inv, select(falloff(light, d, r), 0.0, len2 == 0.0));
}

// f * radiance * response, where a zero radiance or response gives 0 even when the
// attenuation f is infinite (at the light itself with no constant term).
fn attenuated(f: f32, radiance: vec3<f32>, response: vec3<f32>) -> vec3<f32> {
    return select(vec3<f32>(0.0), f * radiance * response, radiance * response > vec3<f32>(0.0));
}

fn point_contribution(s: SceneParams, light: LightData, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let i = incidence(light, p);
    return attenuated(i.w, light.radiance.rgb, surface_response(s, n, i.xyz, v));
}

fn spot_contribution(s: SceneParams, light: LightData, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let i = incidence(light, p);
    let f = i.w * spot_factor(light, dot(-i.xyz, light.direction.xyz));
    return attenuated(f, light.radiance.rgb, surface_response(s, n, i.xyz, v));
}

// A running sum over lights: s, and for the compensated variant Kahan's
// correction c (the negated low-order part lost so far).
struct Sum {
    s: vec3<f32>,
    c: vec3<f32>,
}

// The largest f32, in hex: its decimal 3.4028235e38 is above it exactly, which
// Tint refuses.
const F32_MAX: f32 = 0x1.fffffep+127f;

// `one` is 1.0 read from a buffer (SceneParams.gamma.z): WGSL lets a compiler
// reassociate, and llvmpipe does cancel (t - s) - y to 0 when it can see the
// operands (probed by `gpu::probe`); t * one it cannot see through.
fn sum_add(acc: ptr<function, Sum>, x: vec3<f32>, one: f32) {
    if (NUMERICS == NUMERICS_COMPENSATED) {
        let y = x - (*acc).c;
        let t = (*acc).s + y;
        // Once the sum is infinite the correction would be inf - inf: drop it, so
        // an overflowing sum stays inf rather than turning NaN.
        let c = (t * one - (*acc).s) - y;
        (*acc).c = select(vec3<f32>(0.0), c, abs(t) <= vec3<f32>(F32_MAX));
        (*acc).s = t;
    } else {
        (*acc).s += x;
    }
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
    return 1.055 * gamma_pow(c, 1.0 / 2.4) - 0.055;
}

// pow0, or poly_pow in the fast variant: the gamma curve's power.
fn gamma_pow(x: f32, g: f32) -> f32 {
    if (NUMERICS == NUMERICS_FAST) {
        return poly_pow(x, g);
    }
    return pow0(x, g);
}

fn gamma_power(s: SceneParams, c: vec3<f32>) -> vec3<f32> {
    let g = s.gamma.x;
    if (g == 1.0) {
        // pow(x, 1) is not exactly x on every device (exp2(log2(x))).
        return s.gamma.y * c;
    }
    return s.gamma.y * vec3<f32>(gamma_pow(c.r, g), gamma_pow(c.g, g), gamma_pow(c.b, g));
}

fn gamma_srgb(c: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(srgb_encode(c.r), srgb_encode(c.g), srgb_encode(c.b));
}

// The exposure, then the output transfer: from the GAMMA_MODE override, or from
// SceneParams in the uber kernel. Branches test the override itself so they fold.
// The factor is 1.0 without an exposure, and x * 1.0 is exact: no value changes.
fn apply_gamma(s: SceneParams, linear: vec3<f32>) -> vec3<f32> {
    let c = linear * s.gamma.w;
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
