//! The CPU peer a user would write to skip the GPU: structure-of-arrays batches of
//! 8 points in `wide::f32x8` lanes, tiles of `TILE_BATCHES` batches shaded light by
//! light, rayon across tiles, the precise numerics of `cpu.rs` with the same
//! operation order lane by lane. Two places round differently from `cpu.rs`, both
//! inside the WGSL bounds that `tests/numerics.rs` checks: `pow` as exp(e·ln x), and
//! whole-number exponents by repeated squaring. Where a lane needs the scaled
//! (out-of-range) path of `safe_normalize` or `incidence`, that light's batch falls
//! back to the scalar functions for every lane.
//!
//! The vector width is whatever the build targets: `wide` picks AVX/AVX2/FMA only
//! when they are enabled at compile time (`RUSTFLAGS="-C target-cpu=native"`,
//! see the README); without them an f32x8 is two SSE2 halves.

use glam::Vec3;
use rayon::prelude::*;
use wide::{f32x8, CmpGe, CmpGt, CmpLe};

use crate::eval::cpu;
use crate::input::points::Points;
use crate::kernel::layout::*;
use crate::kernel::pack::PackedScene;
use crate::scene::SpecularModel;

const LANES: usize = 8;

/// The instruction set the f32x8 lanes compiled to, for reports.
pub fn describe() -> String {
    let avx2 = cfg!(target_feature = "avx2");
    let fma = cfg!(target_feature = "fma");
    let avx = cfg!(target_feature = "avx");
    format!(
        ", f32x8 as {}",
        match (avx2 && fma, avx) {
            (true, _) => "AVX2+FMA",
            (false, true) => "AVX",
            _ => "2 x SSE2 (build with RUSTFLAGS=\"-C target-cpu=native\" for AVX2)",
        }
    )
}

#[derive(Clone, Copy)]
struct V {
    x: f32x8,
    y: f32x8,
    z: f32x8,
}

impl V {
    fn splat(v: [f32; 4]) -> V {
        V {
            x: f32x8::splat(v[0]),
            y: f32x8::splat(v[1]),
            z: f32x8::splat(v[2]),
        }
    }

    fn sub(self, o: V) -> V {
        V {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }

    fn add(self, o: V) -> V {
        V {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }

    fn scale(self, s: f32x8) -> V {
        V {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }

    fn mul(self, o: V) -> V {
        V {
            x: self.x * o.x,
            y: self.y * o.y,
            z: self.z * o.z,
        }
    }

    /// x·x + y·y + z·z in that order, as glam's `dot`.
    fn dot(self, o: V) -> f32x8 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    fn select(mask: f32x8, t: V, f: V) -> V {
        V {
            x: mask.blend(t.x, f.x),
            y: mask.blend(t.y, f.y),
            z: mask.blend(t.z, f.z),
        }
    }

    fn lane(self, i: usize) -> Vec3 {
        Vec3::new(
            self.x.to_array()[i],
            self.y.to_array()[i],
            self.z.to_array()[i],
        )
    }

    fn from_lanes(v: [Vec3; LANES]) -> V {
        V {
            x: f32x8::from(v.map(|c| c.x)),
            y: f32x8::from(v.map(|c| c.y)),
            z: f32x8::from(v.map(|c| c.z)),
        }
    }
}

fn in_safe_range(len2: f32x8) -> bool {
    (len2.cmp_ge(f32x8::splat(cpu::SAFE_LEN2_MIN)) & len2.cmp_le(f32x8::splat(cpu::SAFE_LEN2_MAX)))
        .all()
}

/// `cpu::safe_normalize` lane by lane: the plain formula when every lane is in
/// range, else the scalar function per lane.
fn safe_normalize(x: V) -> V {
    let len2 = x.dot(x);
    if in_safe_range(len2) {
        return x.scale(f32x8::ONE / len2.sqrt());
    }
    V::from_lanes(std::array::from_fn(|i| cpu::safe_normalize(x.lane(i))))
}

/// Exponents up to this that are whole numbers are raised by repeated squaring.
const MAX_INTEGER_POWER: f32 = 65536.0;

/// `cpu::pow0` (precise) per lane: x^0 = 1, x <= 0 gives 0.
#[inline(always)]
fn pow0(x: f32x8, e: f32) -> f32x8 {
    if e == 0.0 {
        return f32x8::ONE;
    }
    let positive = x.cmp_gt(f32x8::ZERO);
    if e.fract() == 0.0 && e <= MAX_INTEGER_POWER {
        // Shininess is usually a whole number. Squaring and multiplying rounds at
        // most 2·log2(e) times, each step at most doubling the relative error, so
        // the error is below (e − 1)·u for u = 2^-24; WGSL's pow allowance through
        // exp2(e·log2 x) is at least e·ln 2·2^-21 (log2's absolute allowance on
        // [0.5, 2], and 3 ULP of |log2 x| >= 1 elsewhere gives more), about 5.5·e·u.
        // Every partial product lies between 1 and x^e, so none overflows or
        // underflows unless x^e does.
        return positive.blend(integer_power(x, e as u32), f32x8::ZERO);
    }
    // exp(e·ln x): within WGSL's pow bound (inherited from exp2(e·log2 x)) and
    // cheaper than `powf`'s full special-case handling; the argument is kept
    // positive in the masked-off lanes, so ln sees no NaN.
    let p = (positive.blend(x, f32x8::ONE).ln() * f32x8::splat(e)).exp();
    positive.blend(p, f32x8::ZERO)
}

/// x^n for n >= 1 by binary powering.
#[inline(always)]
fn integer_power(x: f32x8, mut n: u32) -> f32x8 {
    let mut base = x;
    while n & 1 == 0 {
        base = base * base;
        n >>= 1;
    }
    let mut acc = base;
    n >>= 1;
    while n != 0 {
        base = base * base;
        if n & 1 == 1 {
            acc *= base;
        }
        n >>= 1;
    }
    acc
}

#[inline(always)]
fn power(x: f32x8, n: u32) -> f32x8 {
    match n {
        0 => f32x8::ONE,
        1 => x,
        _ => x * x,
    }
}

/// `cpu::attenuation`, the near/far choice per lane.
#[inline(always)]
fn attenuation(k: [f32; 4], orders: [u32; 2], d: f32x8, r: f32x8) -> f32x8 {
    let [k0, k1, k2] = [k[0], k[1], k[2]].map(f32x8::splat);
    let near = match orders[0] {
        0 => k0 + d * (k1 + k2 * d),
        1 => k1 + d * k2,
        _ => k2,
    };
    let far = match orders[1] {
        2 => k2 + r * (k1 + r * k0),
        1 => k1 + r * k0,
        _ => k0,
    };
    // Select, then divide once: the same rounding as dividing in each branch.
    let is_near = d.cmp_le(f32x8::ONE);
    is_near.blend(power(r, orders[0]), power(r, orders[1])) / is_near.blend(near, far)
}

/// `cpu::windowed_attenuation` per lane.
#[inline(always)]
fn windowed_attenuation(k: [f32; 4], d: f32x8, r: f32x8) -> f32x8 {
    let s = d * f32x8::splat(k[0]);
    let s2 = s * s;
    let mut w = (f32x8::ONE - s2 * s2).max(f32x8::ZERO).min(f32x8::ONE);
    if k[3] == 2.0 {
        w *= w;
    }
    let f = if k[1] == 2.0 { r * r } else { pow0(r, k[1]) };
    w * f.min(f32x8::splat(k[2]))
}

struct Frame {
    n: V,
    v: V,
}

#[inline(always)]
fn surface_response<const SPECULAR: bool, const BLINN: bool>(
    s: &SceneParams,
    f: &Frame,
    l: V,
) -> V {
    let ndl = f.n.dot(l);
    let diffuse = V::splat(s.diffuse).scale(ndl);
    let mut r = diffuse;
    if SPECULAR {
        let x = if BLINN {
            f.n.dot(safe_normalize(l.add(f.v)))
        } else {
            // reflect(-l, n) = -l - 2 dot(n, -l) n, as cpu::reflect.
            let neg = V {
                x: -l.x,
                y: -l.y,
                z: -l.z,
            };
            let d = f.n.dot(neg);
            let two_d = f32x8::splat(2.0) * d;
            neg.sub(f.n.scale(two_d)).dot(f.v)
        };
        let spec = pow0(x.max(f32x8::ZERO), s.specular[3]);
        r = r.add(V::splat(s.specular).scale(spec));
    }
    let lit = ndl.cmp_gt(f32x8::ZERO);
    V::select(lit, r, V::splat([0.0; 4]))
}

/// `cpu::attenuated`: f · radiance · response, 0 where radiance · response is 0.
#[inline(always)]
fn attenuated(f: f32x8, radiance: V, response: V) -> V {
    let rr = radiance.mul(response);
    let full = radiance.scale(f).mul(response);
    V {
        x: rr.x.cmp_gt(f32x8::ZERO).blend(full.x, f32x8::ZERO),
        y: rr.y.cmp_gt(f32x8::ZERO).blend(full.y, f32x8::ZERO),
        z: rr.z.cmp_gt(f32x8::ZERO).blend(full.z, f32x8::ZERO),
    }
}

/// `cpu::incidence` on 8 lanes, or `None` when a lane needs the scaled path.
#[inline(always)]
fn incidence<const ATTENUATION: bool>(light: &LightData, p: V) -> Option<(V, f32x8)> {
    let w = V::splat(light.position).sub(p);
    let d2 = w.dot(w);
    if !in_safe_range(d2) {
        return None;
    }
    let inv_d = f32x8::ONE / d2.sqrt();
    let att = if !ATTENUATION {
        f32x8::ONE
    } else if light.kind[2] == ATTENUATION_WINDOWED {
        windowed_attenuation(light.attenuation, d2 * inv_d, inv_d)
    } else {
        attenuation(
            light.attenuation,
            crate::kernel::pack::unpack_orders(light.kind[3]),
            d2 * inv_d,
            inv_d,
        )
    };
    Some((w.scale(inv_d), att))
}

#[inline(always)]
fn spot_factor(light: &LightData, cos_t: f32x8) -> f32x8 {
    let co = f32x8::splat(light.cone[0]);
    let edge = || {
        ((cos_t - co) * f32x8::splat(light.cone[1]))
            .max(f32x8::ZERO)
            .min(f32x8::ONE)
    };
    let mut f = match light.kind[1] {
        CONE_SMOOTH => {
            let t = edge();
            t * t * (f32x8::splat(3.0) - f32x8::splat(2.0) * t)
        }
        CONE_LINEAR => edge(),
        CONE_SQUARED => {
            let t = edge();
            t * t
        }
        _ => cos_t.cmp_ge(co).blend(f32x8::ONE, f32x8::ZERO),
    };
    if light.cone[2] != 0.0 {
        f *= pow0(cos_t.max(f32x8::ZERO), light.cone[2]);
    }
    f
}

#[inline(always)]
fn gamma(s: &SceneParams, linear: f32x8) -> f32x8 {
    let c = linear * f32x8::splat(s.gamma[3]);
    match s.modes[1] {
        GAMMA_POWER => {
            let g = s.gamma[0];
            if g == 1.0 {
                return f32x8::splat(s.gamma[1]) * c;
            }
            f32x8::splat(s.gamma[1]) * pow0(c, g)
        }
        GAMMA_SRGB => {
            let c = c.max(f32x8::ZERO).min(f32x8::ONE);
            let low = c.cmp_le(f32x8::splat(0.0031308));
            let high = f32x8::splat(1.055) * pow0(c, 1.0 / 2.4) - f32x8::splat(0.055);
            low.blend(f32x8::splat(12.92) * c, high)
        }
        _ => c,
    }
}

/// Batches shaded together: each light is applied to every batch of a tile before
/// the next light, so consecutive iterations are independent (the out-of-order core
/// overlaps their long sqrt/division/power chains) and the light's constants are
/// splatted once per tile. A tile's state is about 12 KB, inside L1.
const TILE_BATCHES: usize = 32;

/// Shades up to `TILE_BATCHES` batches of 8 points (`p`, `n_raw`), writing their
/// colors to `out`; lights packed by kind as in `PackedScene`.
#[inline(always)]
fn shade_tile<const SPECULAR: bool, const ATTENUATION: bool, const BLINN: bool>(
    scene: &PackedScene,
    p: &[V],
    n_raw: &[V],
    out: &mut [V],
) {
    let s = &scene.params;
    let frames: [Frame; TILE_BATCHES] = std::array::from_fn(|b| {
        let (p, n) = (p[b.min(p.len() - 1)], n_raw[b.min(p.len() - 1)]);
        Frame {
            n: safe_normalize(n),
            v: safe_normalize(V::splat(s.camera).sub(p)),
        }
    });
    let frames = &frames[..p.len()];
    let color = &mut out[..p.len()];
    color.fill(V::splat(s.base));
    let first_point = s.counts[0] as usize;
    let first_spot = first_point + s.counts[1] as usize;
    for light in &scene.lights[..first_point] {
        let (l, radiance) = (V::splat(light.direction), V::splat(light.radiance));
        for (c, f) in color.iter_mut().zip(frames) {
            *c = c.add(radiance.mul(surface_response::<SPECULAR, BLINN>(s, f, l)));
        }
    }
    // A light whose batch needs the scaled path: the scalar functions, lane by lane.
    let scalar = |light: &LightData, spot: bool, p: V, f: &Frame| {
        if SPECULAR && BLINN {
            scalar_lanes::<SPECULAR, ATTENUATION, SPECULAR_BLINN>(s, light, spot, p, f)
        } else {
            // Without specular the model is unused: one instantiation serves both.
            scalar_lanes::<SPECULAR, ATTENUATION, SPECULAR_PHONG>(s, light, spot, p, f)
        }
    };
    for light in &scene.lights[first_point..first_spot] {
        let radiance = V::splat(light.radiance);
        for ((c, f), &p) in color.iter_mut().zip(frames).zip(p) {
            let d = match incidence::<ATTENUATION>(light, p) {
                Some((l, att)) => {
                    attenuated(att, radiance, surface_response::<SPECULAR, BLINN>(s, f, l))
                }
                None => scalar(light, false, p, f),
            };
            *c = c.add(d);
        }
    }
    for light in &scene.lights[first_spot..] {
        let (axis, radiance) = (V::splat(light.direction), V::splat(light.radiance));
        for ((c, f), &p) in color.iter_mut().zip(frames).zip(p) {
            let d = match incidence::<ATTENUATION>(light, p) {
                Some((l, att)) => {
                    let neg = V {
                        x: -l.x,
                        y: -l.y,
                        z: -l.z,
                    };
                    let fs = att * spot_factor(light, neg.dot(axis));
                    attenuated(fs, radiance, surface_response::<SPECULAR, BLINN>(s, f, l))
                }
                None => scalar(light, true, p, f),
            };
            *c = c.add(d);
        }
    }
    for c in color.iter_mut() {
        *c = V {
            x: gamma(s, c.x),
            y: gamma(s, c.y),
            z: gamma(s, c.z),
        };
    }
}

/// One light at a batch's points through the scalar cpu functions, lane by lane
/// (for batches whose distances need the scaled path).
fn scalar_lanes<const SPECULAR: bool, const ATTENUATION: bool, const MODEL: u32>(
    s: &SceneParams,
    light: &LightData,
    spot: bool,
    p: V,
    f: &Frame,
) -> V {
    V::from_lanes(std::array::from_fn(|i| {
        let (pi, ni, vi) = (p.lane(i), f.n.lane(i), f.v.lane(i));
        if spot {
            cpu::spot_contribution::<SPECULAR, ATTENUATION, MODEL, NUMERICS_PRECISE>(
                s, light, pi, ni, vi,
            )
        } else {
            cpu::point_contribution::<SPECULAR, ATTENUATION, MODEL, NUMERICS_PRECISE>(
                s, light, pi, ni, vi,
            )
        }
    }))
}

type TileFn = fn(&PackedScene, &[V], &[V], &mut [V]);

fn tile_fn(scene: &PackedScene) -> TileFn {
    let f = &scene.features;
    let blinn = f.specular_model == SpecularModel::Blinn;
    match (f.specular, f.attenuation_model() != ATTENUATION_SKIP, blinn) {
        (true, true, true) => shade_tile::<true, true, true>,
        (true, true, false) => shade_tile::<true, true, false>,
        (true, false, true) => shade_tile::<true, false, true>,
        (true, false, false) => shade_tile::<true, false, false>,
        (false, true, _) => shade_tile::<false, true, false>,
        (false, false, _) => shade_tile::<false, false, false>,
    }
}

/// `cpu::model_point` / `cpu::model_normal` per lane: c0·x + c1·y + c2·z (+ c3).
#[inline(always)]
fn columns(v: &V, c: [[f32; 4]; 3], translation: Option<[f32; 4]>) -> V {
    let mut r = V::splat(c[0])
        .scale(v.x)
        .add(V::splat(c[1]).scale(v.y))
        .add(V::splat(c[2]).scale(v.z));
    if let Some(t) = translation {
        r = r.add(V::splat(t));
    }
    r
}

/// Evaluates every point with the SIMD path (the specialized kernel's features,
/// precise numerics), in parallel over batches of points.
pub fn evaluate_packed(scene: &PackedScene, points: &Points) -> Vec<[f32; 3]> {
    let shade = tile_fn(scene);
    let tile = TILE_BATCHES * LANES;
    let mut out = vec![[0.0f32; 3]; points.len()];
    out.par_chunks_mut(tile).enumerate().for_each(|(t, dst)| {
        let start = t * tile;
        let batches = dst.len().div_ceil(LANES);
        // The last batch repeats its last point in the unused lanes.
        let at = |b: usize, i: usize| (start + b * LANES + i).min(points.len() - 1);
        let load = |arr: &[[f32; 4]], b: usize| {
            let first = start + b * LANES;
            let lanes: [[f32; 4]; LANES] = match arr.get(first..first + LANES) {
                Some(full) => full.try_into().expect("LANES elements"),
                None => std::array::from_fn(|i| arr[at(b, i)]),
            };
            V {
                x: f32x8::from(lanes.map(|v| v[0])),
                y: f32x8::from(lanes.map(|v| v[1])),
                z: f32x8::from(lanes.map(|v| v[2])),
            }
        };
        let mut p: [V; TILE_BATCHES] = std::array::from_fn(|b| load(&points.positions, b));
        let mut n: [V; TILE_BATCHES] = std::array::from_fn(|b| load(&points.normals, b));
        if scene.features.model_matrix {
            let s = &scene.params;
            for (p, n) in p.iter_mut().zip(n.iter_mut()) {
                *p = columns(p, [s.model_x, s.model_y, s.model_z], Some(s.model_w));
                *n = columns(n, [s.normal_x, s.normal_y, s.normal_z], None);
            }
        }
        let mut colors = [V::splat([0.0; 4]); TILE_BATCHES];
        shade(scene, &p[..batches], &n[..batches], &mut colors);
        for (c, dst) in colors.iter().zip(dst.chunks_mut(LANES)) {
            let (x, y, z) = (c.x.to_array(), c.y.to_array(), c.z.to_array());
            for (i, d) in dst.iter_mut().enumerate() {
                *d = [x[i], y[i], z[i]];
            }
        }
    });
    out
}
