//! The mirror of `shaders/lighting.wgsl`: the pure lighting functions, with the
//! same names and the same operation order.
//!
//! The per-light functions are `#[inline]`: `scene.rs` calls them once per light
//! per point, and without the hint a release build (several codegen units) left
//! most of them calls, which cost a directional light a quarter of its
//! instructions (docs/measurements.md).

use glam::{Vec3, Vec4};

use crate::kernel::layout::*;

pub(crate) fn xyz(v: [f32; 4]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

pub fn max_abs(x: Vec3) -> f32 {
    x.abs().max_element()
}

/// WGSL's `frexp(m).exp` for finite m > 0: m = f · 2^e with f in [0.5, 1).
pub fn exponent_of(m: f32) -> i32 {
    let biased = ((m.to_bits() >> 23) & 0xff) as i32;
    if biased == 0 {
        // Subnormal: scale into the normal range first (exact).
        return exponent_of(m * 33_554_432.0) - 25;
    }
    biased - 126
}

/// 2^e as an f32, for e in [-126, 127].
fn exp2i(e: i32) -> f32 {
    f32::from_bits(((e + 127) as u32) << 23)
}

/// WGSL's `ldexp(x, e)` = x · 2^e for e in [-252, 254], exact unless the result
/// under- or overflows; in two steps so each power of two is a normal f32.
pub fn ldexp(x: f32, e: i32) -> f32 {
    let a = e / 2;
    x * exp2i(a) * exp2i(e - a)
}

fn ldexp3(x: Vec3, e: i32) -> Vec3 {
    Vec3::new(ldexp(x.x, e), ldexp(x.y, e), ldexp(x.z, e))
}

/// Squared lengths in [2^-100, 2^100] were computed without overflow or
/// underflow: the unscaled formula rounds exactly as the scaled one there.
pub const SAFE_LEN2_MIN: f32 = 7.888609e-31;
pub const SAFE_LEN2_MAX: f32 = 1.2676506e30;

/// x / |x|, or the zero vector for a zero-length x; outside the safe range scaled
/// by a power of two first so the squared length can neither overflow nor underflow.
#[inline]
pub fn safe_normalize(x: Vec3) -> Vec3 {
    let len2 = x.dot(x);
    if (SAFE_LEN2_MIN..=SAFE_LEN2_MAX).contains(&len2) {
        return x * (1.0 / len2.sqrt());
    }
    let m = max_abs(x);
    if m == 0.0 {
        return Vec3::ZERO;
    }
    let u = ldexp3(x, -exponent_of(m));
    u * (1.0 / u.dot(u).sqrt())
}

/// The fast variant's floor on squared lengths (2^-126).
pub const FAST_LEN2_MIN: f32 = f32::MIN_POSITIVE;

/// (s, 1/s): the power of two that brings a vector with squared length `len2`
/// into range, as WGSL's selects pick it (1 inside the safe range, 2^100 below
/// it, 2^-100 above it).
pub fn range_scale(len2: f32) -> [f32; 2] {
    if len2 < SAFE_LEN2_MIN {
        [SAFE_LEN2_MAX, SAFE_LEN2_MIN]
    } else if len2 > SAFE_LEN2_MAX {
        [SAFE_LEN2_MIN, SAFE_LEN2_MAX]
    } else {
        [1.0, 1.0]
    }
}

/// `safe_normalize` without a branch, the kernels' form under
/// `BRANCH_FREE_RANGES`: the same bits (tested below).
pub fn scaled_normalize(x: Vec3) -> Vec3 {
    let u = x * range_scale(x.dot(x))[0];
    u * (1.0 / u.dot(u).max(FAST_LEN2_MIN).sqrt())
}

/// The unit vector of x by the variant's formula; zero for a zero x.
#[inline]
pub fn unit<const N: u32>(x: Vec3) -> Vec3 {
    if N == NUMERICS_FAST {
        return x * (1.0 / x.dot(x).max(FAST_LEN2_MIN).sqrt());
    }
    if N == NUMERICS_LECTURE {
        let len = x.dot(x).sqrt();
        if len == 0.0 {
            return Vec3::ZERO;
        }
        return x / len;
    }
    safe_normalize(x)
}

/// x^e with x^0 = 1 (also 0^0) and x <= 0 giving 0 for e > 0; exp2(e·log2 x) in
/// the fast variant.
pub fn pow0<const N: u32>(x: f32, e: f32) -> f32 {
    if e == 0.0 {
        return 1.0;
    }
    if x <= 0.0 {
        return 0.0;
    }
    if N == NUMERICS_FAST {
        return (e * x.log2()).exp2();
    }
    x.powf(e)
}

/// WGSL's `frexp(x)`: (fract, exp) with x = fract · 2^exp, fract in [0.5, 1); (0, 0) for 0.
fn frexp(x: f32) -> (f32, i32) {
    if x == 0.0 {
        return (0.0, 0);
    }
    let e = exponent_of(x.abs());
    (ldexp(x, -e), e)
}

/// log2 by the polynomial in lighting.wgsl (same coefficients, same order).
pub fn poly_log2(x: f32) -> f32 {
    let (fract, exp) = frexp(x);
    let low = fract < 0.707_106_77;
    let m = if low { 2.0 * fract } else { fract };
    let e = (if low { exp - 1 } else { exp }) as f32;
    let t = m - 1.0;
    let q = 1.442_640_5
        + t * (-0.720_629_2 + t * (0.485_737_84 + t * (-0.389_675_22 + t * 0.250_287_85)));
    e + t * q
}

/// 2^y by the polynomial in lighting.wgsl.
pub fn poly_exp2(y: f32) -> f32 {
    let c = y.clamp(-149.0, 128.0);
    let i = c.floor();
    let f = c - i;
    let p =
        1.000_003_5 + f * (0.692_972_9 + f * (0.241_604_36 + f * (0.051_745 + f * 0.013_670_309)));
    let k = i as i32;
    ldexp(ldexp(p, k / 2), k - k / 2)
}

/// pow0 by the polynomials, for e >= 0; 0 below the smallest normal.
pub fn poly_pow(x: f32, e: f32) -> f32 {
    if e == 0.0 {
        return 1.0;
    }
    if x < FAST_LEN2_MIN {
        return 0.0;
    }
    poly_exp2(e * poly_log2(x))
}

/// x^n for n in 0..=2.
#[inline]
pub fn power(x: f32, n: u32) -> f32 {
    match n {
        0 => 1.0,
        1 => x,
        _ => x * x,
    }
}

/// 1 / (constant + linear·d + quadratic·d²) for d and r = 1/d, with the powers of d
/// below the lowest (`orders[0]`) and above the highest (`orders[1]`) non-zero
/// coefficient factored out: Horner in d near the light, in r far away.
#[inline]
pub fn attenuation(k: Vec4, orders: [u32; 2], d: f32, r: f32) -> f32 {
    let near = match orders[0] {
        0 => k.x + d * (k.y + k.z * d),
        1 => k.y + d * k.z,
        _ => k.z,
    };
    let far = match orders[1] {
        2 => k.z + r * (k.y + r * k.x),
        1 => k.y + r * k.x,
        _ => k.x,
    };
    if d <= 1.0 {
        power(r, orders[0]) / near
    } else {
        power(r, orders[1]) / far
    }
}

/// The polynomial's orders from `kind.w`.
pub fn orders_of(light: &LightData) -> [u32; 2] {
    crate::kernel::pack::unpack_orders(light.kind[3])
}

/// clamp(1 − (d·k0)⁴, 0, 1)^k3 · min(r^k1, k2): the engines' windowed form.
#[inline]
pub fn windowed_attenuation<const N: u32>(k: Vec4, d: f32, r: f32) -> f32 {
    let s = d * k.x;
    let s2 = s * s;
    let mut w = (1.0 - s2 * s2).clamp(0.0, 1.0);
    if k.w == 2.0 {
        w *= w;
    }
    let f = if k.y == 2.0 { r * r } else { pow0::<N>(r, k.y) };
    w * f.min(k.z)
}

/// The lecture's polynomial by the variant's formula.
#[inline]
pub fn polynomial_attenuation<const N: u32>(light: &LightData, d: f32, r: f32) -> f32 {
    let k = Vec4::from_array(light.attenuation);
    if N == NUMERICS_LECTURE {
        return 1.0 / (k.x + k.y * d + k.z * d * d);
    }
    if N == NUMERICS_FAST {
        return 1.0 / (k.x + d * (k.y + k.z * d));
    }
    attenuation(k, orders_of(light), d, r)
}

/// The light's attenuation at distance d (r = 1/d), by its model (`kind.z`).
#[inline]
pub fn falloff<const N: u32>(light: &LightData, d: f32, r: f32) -> f32 {
    if light.kind[2] == ATTENUATION_WINDOWED {
        return windowed_attenuation::<N>(Vec4::from_array(light.attenuation), d, r);
    }
    polynomial_attenuation::<N>(light, d, r)
}

/// clamp((cos_t − cos_outer)·scale, 0, 1).
#[inline]
pub fn edge_t(light: &LightData, cos_t: f32) -> f32 {
    ((cos_t - light.cone[0]) * light.cone[1]).clamp(0.0, 1.0)
}

#[inline]
pub fn smooth_cone(light: &LightData, cos_t: f32) -> f32 {
    let t = edge_t(light, cos_t);
    t * t * (3.0 - 2.0 * t)
}

#[inline]
pub fn linear_cone(light: &LightData, cos_t: f32) -> f32 {
    edge_t(light, cos_t)
}

#[inline]
pub fn squared_cone(light: &LightData, cos_t: f32) -> f32 {
    let t = edge_t(light, cos_t);
    t * t
}

#[inline]
pub fn edge_cone(light: &LightData, profile: u32, cos_t: f32) -> f32 {
    match profile {
        CONE_LINEAR => linear_cone(light, cos_t),
        CONE_SQUARED => squared_cone(light, cos_t),
        _ => smooth_cone(light, cos_t),
    }
}

/// WGSL's `degrees` and `radians`: one multiplication each.
fn degrees(x: f32) -> f32 {
    x * 57.295_78
}

fn radians(x: f32) -> f32 {
    x * 0.017_453_292
}

/// `angle`: the lecture variant's angle in degrees.
#[inline]
pub fn hard_cone<const N: u32>(light: &LightData, cos_t: f32, angle: f32) -> f32 {
    if N == NUMERICS_LECTURE {
        return if angle > light.position[3] { 0.0 } else { 1.0 };
    }
    if cos_t >= light.cone[0] {
        1.0
    } else {
        0.0
    }
}

#[inline]
pub fn spot_factor<const N: u32>(light: &LightData, cos_t: f32) -> f32 {
    let mut c = cos_t;
    let mut angle = 0.0;
    if N == NUMERICS_LECTURE {
        angle = degrees(cos_t.clamp(-1.0, 1.0).acos());
        c = radians(angle).cos();
    }
    let mut f = if light.kind[1] == CONE_HARD {
        hard_cone::<N>(light, cos_t, angle)
    } else {
        edge_cone(light, light.kind[1], c)
    };
    if light.cone[2] != 0.0 {
        f *= pow0::<N>(cos_t.max(0.0), light.cone[2]);
    }
    f
}

/// `reflect(-l, n)·v` through `ndl = n·l`, the same bits as WGSL's
/// `reflect(e1, e2) = e1 - 2 dot(e2, e1) e2` (lighting.wgsl says why).
#[inline]
pub fn phong_base(n: Vec3, l: Vec3, v: Vec3, ndl: f32) -> f32 {
    ((2.0 * ndl) * n - l).dot(v)
}

#[inline]
pub fn blinn_base<const N: u32>(n: Vec3, l: Vec3, v: Vec3) -> f32 {
    n.dot(unit::<N>(l + v))
}

#[inline]
pub fn specular_term<const MODEL: u32, const N: u32, const POWER: u32>(
    s: &SceneParams,
    n: Vec3,
    l: Vec3,
    v: Vec3,
    ndl: f32,
) -> f32 {
    let blinn = if MODEL == SPECULAR_RUNTIME {
        s.modes[0] == SPECULAR_BLINN
    } else {
        MODEL == SPECULAR_BLINN
    };
    let x = if blinn {
        blinn_base::<N>(n, l, v)
    } else {
        phong_base(n, l, v, ndl)
    };
    specular_power::<N, POWER>(x.max(0.0), s.specular[3])
}

pub use crate::kernel::features::whole_exponent;

/// x^n for n in 1..=65536 by binary powering: `lighting.wgsl`'s products (for
/// each set bit k of n, acc *= x^(2^k)), started at the lowest set bit, as 1·x is
/// exact, and stopped after the highest. The kernels' fixed 17 steps, which their
/// compiler folds for a known n, would here be a serial chain of 17 squarings.
/// Generic so that cpu-simd's lanes take the same products (`T` is `f32` or a
/// vector of them).
#[inline(always)]
pub fn whole_power<T: Copy + std::ops::Mul<Output = T>>(x: T, n: u32) -> T {
    debug_assert!((1..=65536).contains(&n));
    let low = n.trailing_zeros();
    let mut base = squarings(x, low);
    let mut acc = base;
    let mut m = n >> low >> 1;
    while m != 0 {
        base = base * base;
        if m & 1 == 1 {
            acc = acc * base;
        }
        m >>= 1;
    }
    acc
}

/// x^(2^k) by k squarings, spelled out up to k = 7: shininess is usually a power
/// of two up to 128, and a loop on k would cost a count, a compare and a branch
/// for each multiplication, which in `shade_tile` took more than the
/// multiplications themselves (docs/measurements.md). One jump on k, the same
/// for every point, picks the chain.
#[inline(always)]
fn squarings<T: Copy + std::ops::Mul<Output = T>>(x: T, k: u32) -> T {
    let sq = |a: T| a * a;
    match k {
        0 => x,
        1 => sq(x),
        2 => sq(sq(x)),
        3 => sq(sq(sq(x))),
        4 => sq(sq(sq(sq(x)))),
        5 => sq(sq(sq(sq(sq(x))))),
        6 => sq(sq(sq(sq(sq(sq(x)))))),
        _ => {
            let mut b = sq(sq(sq(sq(sq(sq(sq(x)))))));
            for _ in 7..k {
                b = sq(b);
            }
            b
        }
    }
}

/// The specular power: `whole_power` for a whole-number exponent (not in the
/// lecture's variant), `pow0` otherwise. `POWER` is the kernels'
/// `SPECULAR_POWER`: the scene's whole exponent compiled in (one of
/// `COMPILED_POWERS`), where 0 means the exponent is tested here at run time,
/// which raises it with the same products.
#[inline]
pub fn specular_power<const N: u32, const POWER: u32>(x: f32, e: f32) -> f32 {
    if N != NUMERICS_LECTURE && POWER > 0 {
        return whole_power0(x, POWER);
    }
    let n = whole_exponent(e);
    if N == NUMERICS_LECTURE || n == 0 {
        return pow0::<N>(x, e);
    }
    whole_power0(x, n)
}

/// The specular exponents the cpu paths compile their shading for: the powers of
/// two from 8 to 128, where the engines' shininess usually lies (32 in
/// LearnOpenGL and in this project's scenes). With the exponent known the power
/// is a straight chain of squarings, where at run time its test and the jump on
/// the squarings, for every light at every point, took a third of a directional
/// light's instructions (callgrind, docs/measurements.md). Every other exponent
/// is raised at run time.
pub const COMPILED_POWERS: [u32; 5] = [8, 16, 32, 64, 128];

/// `$f::<ARGS, P>` for the compiled power P that `$power` is (one of
/// `COMPILED_POWERS`, spelled out here since a const parameter cannot come from
/// an array at run time), else `$f::<ARGS, 0>`, the power raised at run time:
/// the one place that picks an instantiation for each compiled power.
macro_rules! with_compiled_power {
    ($power:expr, $f:ident::<$($arg:tt),*>) => {
        match $power {
            8 => $f::<$($arg),*, 8>,
            16 => $f::<$($arg),*, 16>,
            32 => $f::<$($arg),*, 32>,
            64 => $f::<$($arg),*, 64>,
            128 => $f::<$($arg),*, 128>,
            _ => $f::<$($arg),*, 0>,
        }
    };
}
pub(crate) use with_compiled_power;

/// The power to compile for a scene's whole exponent n (`Features::specular_power`,
/// 0 where the exponent is not whole): n if it is one of `COMPILED_POWERS`, else 0.
pub fn compiled_power(n: u32) -> u32 {
    if COMPILED_POWERS.contains(&n) {
        n
    } else {
        0
    }
}

/// `pow0` for a whole exponent n >= 1.
#[inline]
pub fn whole_power0(x: f32, n: u32) -> f32 {
    if x <= 0.0 {
        return 0.0;
    }
    whole_power(x, n)
}

#[inline]
pub fn surface_response<const SPECULAR: bool, const MODEL: u32, const N: u32, const POWER: u32>(
    s: &SceneParams,
    n: Vec3,
    l: Vec3,
    v: Vec3,
) -> Vec3 {
    let ndl = n.dot(l);
    if ndl <= 0.0 {
        return Vec3::ZERO;
    }
    let mut r = xyz(s.diffuse) * ndl;
    if SPECULAR {
        r += xyz(s.specular) * specular_term::<MODEL, N, POWER>(s, n, l, v, ndl);
    }
    r
}

#[inline]
pub fn directional_contribution<
    const SPECULAR: bool,
    const MODEL: u32,
    const N: u32,
    const POWER: u32,
>(
    s: &SceneParams,
    light: &LightData,
    n: Vec3,
    v: Vec3,
) -> Vec3 {
    let l = xyz(light.direction);
    xyz(light.radiance) * surface_response::<SPECULAR, MODEL, N, POWER>(s, n, l, v)
}

/// xyz: the unit vector toward a positioned light, w: its attenuation; zero for a
/// light at the point itself. Halved before subtracting and scaled by a power of
/// two (both exact), so nothing overflows for any finite inputs.
#[inline]
pub fn incidence<const ATTENUATION: bool, const N: u32>(light: &LightData, p: Vec3) -> Vec4 {
    let w = xyz(light.position) - p;
    if N == NUMERICS_LECTURE {
        let d = w.dot(w).sqrt();
        if d == 0.0 {
            return Vec4::ZERO;
        }
        let mut att = 1.0;
        if ATTENUATION {
            att = falloff::<N>(light, d, 1.0 / d);
        }
        return (w / d).extend(att);
    }
    if N == NUMERICS_FAST {
        let d2 = w.dot(w);
        let inv_d = 1.0 / d2.max(FAST_LEN2_MIN).sqrt();
        let mut att = 1.0;
        if ATTENUATION {
            att = falloff::<N>(light, d2 * inv_d, inv_d);
        }
        return (w * inv_d).extend(att);
    }
    let d2 = w.dot(w);
    if (SAFE_LEN2_MIN..=SAFE_LEN2_MAX).contains(&d2) {
        let inv_d = 1.0 / d2.sqrt();
        let mut att = 1.0;
        if ATTENUATION {
            att = falloff::<N>(light, d2 * inv_d, inv_d);
        }
        return (w * inv_d).extend(att);
    }
    let half_w = 0.5 * xyz(light.position) - 0.5 * p;
    let m = max_abs(half_w);
    if m == 0.0 {
        return Vec4::ZERO;
    }
    let e = exponent_of(m);
    let u = ldexp3(half_w, -e);
    let len2 = u.dot(u);
    let inv = 1.0 / len2.sqrt();
    let mut att = 1.0;
    if ATTENUATION {
        let d = ldexp(len2 * inv, e + 1);
        let r = ldexp(inv, -(e + 1));
        att = falloff::<N>(light, d, r);
    }
    (u * inv).extend(att)
}

/// `incidence`'s precise form without a branch (`BRANCH_FREE_RANGES`): always
/// on w / 2, scaled by `range_scale`; the same bits as the branch's two paths.
pub fn scaled_incidence<const ATTENUATION: bool>(light: &LightData, p: Vec3) -> Vec4 {
    let half_w = 0.5 * xyz(light.position) - 0.5 * p;
    let scale = range_scale(half_w.dot(half_w));
    let u = half_w * scale[0];
    let len2 = u.dot(u);
    let inv = 1.0 / len2.max(FAST_LEN2_MIN).sqrt();
    let mut att = 1.0;
    if ATTENUATION {
        let d = len2 * inv * (2.0 * scale[1]);
        let r = inv * (0.5 * scale[0]);
        att = falloff::<NUMERICS_PRECISE>(light, d, r);
    }
    (u * inv).extend(if len2 == 0.0 { 0.0 } else { att })
}

/// f · radiance · response, 0 where radiance · response is 0 even for an infinite f.
#[inline]
pub fn attenuated(f: f32, radiance: Vec3, response: Vec3) -> Vec3 {
    let full = f * radiance * response;
    let lit = (radiance * response).cmpgt(Vec3::ZERO);
    Vec3::select(lit, full, Vec3::ZERO)
}

#[inline]
pub fn point_contribution<
    const SPECULAR: bool,
    const ATTENUATION: bool,
    const MODEL: u32,
    const N: u32,
    const POWER: u32,
>(
    s: &SceneParams,
    light: &LightData,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Vec3 {
    let i = incidence::<ATTENUATION, N>(light, p);
    let response = surface_response::<SPECULAR, MODEL, N, POWER>(s, n, i.truncate(), v);
    attenuated(i.w, xyz(light.radiance), response)
}

#[inline]
pub fn spot_contribution<
    const SPECULAR: bool,
    const ATTENUATION: bool,
    const MODEL: u32,
    const N: u32,
    const POWER: u32,
>(
    s: &SceneParams,
    light: &LightData,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Vec3 {
    let i = incidence::<ATTENUATION, N>(light, p);
    let l = i.truncate();
    let f = i.w * spot_factor::<N>(light, (-l).dot(xyz(light.direction)));
    attenuated(
        f,
        xyz(light.radiance),
        surface_response::<SPECULAR, MODEL, N, POWER>(s, n, l, v),
    )
}

/// The uber kernel's per-light branch on kind.
pub fn light_contribution<const N: u32>(
    s: &SceneParams,
    light: &LightData,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Vec3 {
    const R: u32 = SPECULAR_RUNTIME;
    match light.kind[0] {
        LIGHT_DIRECTIONAL => directional_contribution::<true, R, N, 0>(s, light, n, v),
        LIGHT_POINT => point_contribution::<true, true, R, N, 0>(s, light, p, n, v),
        _ => spot_contribution::<true, true, R, N, 0>(s, light, p, n, v),
    }
}

/// pow0, or poly_pow in the fast variant: the gamma curve's power.
pub fn gamma_pow<const N: u32>(x: f32, g: f32) -> f32 {
    if N == NUMERICS_FAST {
        return poly_pow(x, g);
    }
    pow0::<N>(x, g)
}

pub fn srgb_encode<const N: u32>(x: f32) -> f32 {
    let c = x.clamp(0.0, 1.0);
    if c <= 0.0031308 {
        return 12.92 * c;
    }
    1.055 * gamma_pow::<N>(c, 1.0 / 2.4) - 0.055
}

pub fn gamma_power<const N: u32>(s: &SceneParams, c: Vec3) -> Vec3 {
    let g = s.gamma[0];
    if g == 1.0 {
        return s.gamma[1] * c;
    }
    s.gamma[1]
        * Vec3::new(
            gamma_pow::<N>(c.x, g),
            gamma_pow::<N>(c.y, g),
            gamma_pow::<N>(c.z, g),
        )
}

pub fn gamma_srgb<const N: u32>(c: Vec3) -> Vec3 {
    Vec3::new(
        srgb_encode::<N>(c.x),
        srgb_encode::<N>(c.y),
        srgb_encode::<N>(c.z),
    )
}

/// The output transfer, chosen once per point (a predicted branch on the CPU).
pub fn apply_gamma<const N: u32>(s: &SceneParams, linear: Vec3) -> Vec3 {
    let c = linear * s.gamma[3];
    match s.modes[1] {
        GAMMA_POWER => gamma_power::<N>(s, c),
        GAMMA_SRGB => gamma_srgb::<N>(c),
        _ => c,
    }
}

/// A running sum over lights, as `Sum` in lighting.wgsl: s, and for the compensated
/// variant Kahan's correction c.
#[derive(Clone, Copy)]
pub struct Sum {
    pub s: Vec3,
    pub c: Vec3,
}

/// `one`: SceneParams.gamma.z, 1.0 (opaque to a shader compiler; see lighting.wgsl).
#[inline]
pub fn sum_add<const N: u32>(acc: &mut Sum, x: Vec3, one: f32) {
    if N == NUMERICS_COMPENSATED {
        let y = x - acc.c;
        let t = acc.s + y;
        let finite = t.abs().cmple(Vec3::splat(f32::MAX));
        let c = (t * one - acc.s) - y;
        acc.c = Vec3::select(finite, c, Vec3::ZERO);
        acc.s = t;
    } else {
        acc.s += x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The powers of two from 8 to 128 are compiled in; every other exponent,
    /// whole or not, is raised at run time.
    #[test]
    fn only_powers_of_two_from_8_to_128_get_a_compiled_power() {
        for e in [8.0, 16.0, 32.0, 64.0, 128.0] {
            assert_eq!(compiled_power(whole_exponent(e)), e as u32, "{e}");
        }
        for e in [
            0.0, 1.0, 2.0, 4.0, 20.0, 31.0, 32.5, 48.0, 256.0, 65536.0, -32.0,
        ] {
            assert_eq!(compiled_power(whole_exponent(e)), 0, "{e}");
        }
    }

    #[test]
    fn exponent_of_is_frexp_for_normal_and_subnormal_values() {
        // m = f · 2^e with f in [0.5, 1)
        for m in [
            1.0f32,
            0.5,
            0.75,
            3.0,
            1e30,
            f32::MAX,
            1e-30,
            f32::MIN_POSITIVE,
            1e-40,
            1e-45,
        ] {
            let e = exponent_of(m);
            let f = f64::from(m) / 2f64.powi(e);
            assert!((0.5..1.0).contains(&f), "m {m:e}: e {e}, f {f}");
        }
    }

    #[test]
    fn ldexp_is_exact_across_the_range() {
        assert_eq!(ldexp(1.0, 127), 2f32.powi(127));
        // The smallest subnormal, 2^-149, scaled up by 2^148, is exactly 0.5.
        assert_eq!(ldexp(f32::from_bits(1), 148), 0.5);
        assert_eq!(ldexp(3.0, -2), 0.75);
        assert_eq!(ldexp(f32::MAX, -128), f32::MAX / 2f32.powi(127) / 2.0);
        assert_eq!(ldexp(1.0, -149), f32::from_bits(1));
    }

    #[test]
    fn safe_normalize_is_unit_at_the_extremes() {
        for x in [
            Vec3::new(1e-25, 0.0, 0.0),
            Vec3::new(1e30, 1e30, 0.0),
            Vec3::new(1e-40, 0.0, 0.0),
            Vec3::new(3e38, -3e38, 3e38),
        ] {
            let n = safe_normalize(x);
            assert!((n.length() - 1.0).abs() < 1e-6, "{x:?} -> {n:?}");
        }
        assert_eq!(safe_normalize(Vec3::ZERO), Vec3::ZERO);
    }

    /// xorshift32: a fixed sequence, so a failure reproduces.
    fn sequence(mut state: u32) -> impl FnMut() -> u32 {
        move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        }
    }

    /// A vector whose components have exponents in [e - 20, e], random signs and
    /// mantissas: components further apart vanish below the result's ulp anyway.
    fn vector_near(e: i32, next: &mut impl FnMut() -> u32) -> Vec3 {
        let mut c = || {
            let bits = next();
            let exp = (e - (bits % 21) as i32).max(-126);
            let mantissa = (1.0 + (bits >> 8) as f32 / 16_777_216.0).min(1.999_999_9);
            let sign = if bits & 1 == 1 { -1.0 } else { 1.0 };
            sign * ldexp(mantissa, exp)
        };
        Vec3::new(c(), c(), c())
    }

    fn bits(v: Vec4) -> [u32; 4] {
        v.to_array().map(f32::to_bits)
    }

    #[test]
    fn the_branch_free_forms_give_the_branches_bits_at_every_exponent() {
        let mut next = sequence(0x2545_f491);
        let mut light: LightData = bytemuck::Zeroable::zeroed();
        light.attenuation = [1.0, 0.1, 0.01, 0.0];
        light.kind[3] = 2 << 2; // orders (0, 2), as kernel::pack packs them
        assert_eq!(orders_of(&light), [0, 2]);
        let mut checked = 0;
        for e in -126..=127 {
            for _ in 0..40 {
                let x = vector_near(e, &mut next);
                let (a, b) = (scaled_normalize(x), safe_normalize(x));
                assert_eq!(bits(a.extend(0.0)), bits(b.extend(0.0)), "{x:?}");
                // A light and a point at this scale, so that w spans it too (and
                // overflows f32 near the top, where halving first keeps it finite).
                let (lp, p) = (vector_near(e, &mut next), vector_near(e, &mut next));
                light.position = lp.extend(1.0).to_array();
                let a = scaled_incidence::<true>(&light, p);
                let b = incidence::<true, NUMERICS_PRECISE>(&light, p);
                assert_eq!(bits(a), bits(b), "light {lp:?}, point {p:?}");
                checked += 1;
            }
        }
        assert_eq!(checked, 254 * 40);
        let at_light = scaled_incidence::<true>(&light, xyz(light.position));
        assert_eq!(at_light, Vec4::ZERO);
        assert_eq!(scaled_normalize(Vec3::ZERO), Vec3::ZERO);
    }

    /// WGSL's reflect as written, `e1 - 2 dot(e2, e1) e2`, which phong_base
    /// replaces.
    fn reflect(e1: Vec3, e2: Vec3) -> Vec3 {
        e1 - 2.0 * e2.dot(e1) * e2
    }

    #[test]
    fn phong_base_through_n_dot_l_gives_reflects_bits() {
        let mut next = sequence(0x9e37_79b9);
        let unit = |next: &mut dyn FnMut() -> u32| {
            let mut c = || (next() >> 8) as f32 / 8_388_608.0 - 1.0;
            Vec3::new(c(), c(), c()).normalize_or_zero()
        };
        let mut checked = 0;
        for e in -60..=60 {
            for _ in 0..200 {
                // Unit vectors as the kernels pass them, and vectors of any length
                // (an unnormalized light vector), so rounding happens at every scale.
                let (n, v) = (unit(&mut next), unit(&mut next));
                let l = if checked % 2 == 0 {
                    unit(&mut next)
                } else {
                    vector_near(e, &mut next)
                };
                let ndl = n.dot(l);
                let want = reflect(-l, n).dot(v);
                let got = phong_base(n, l, v, ndl);
                assert_eq!(got.to_bits(), want.to_bits(), "n {n:?}, l {l:?}, v {v:?}");
                checked += 1;
            }
        }
        assert_eq!(checked, 121 * 200);
    }
}
