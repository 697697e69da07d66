//! The CPU peer a user would write to skip the GPU: structure-of-arrays batches of
//! points in vector lanes ([`super::lanes`]: `wide::f32x8`, or 16 lanes of
//! AVX-512 where the build targets it), tiles of `TILE_BATCHES` batches shaded
//! light by light, rayon across tiles, the precise numerics of `cpu.rs` with the
//! same operation order lane by lane. Two places round differently from `cpu.rs`,
//! both inside the WGSL bounds that `tests/suite/numerics.rs` checks: `pow` as
//! exp(e·ln x), and whole-number exponents by repeated squaring. Where a lane
//! needs the scaled (out-of-range) path of `safe_normalize` or `incidence`, that
//! light's batch falls back to the scalar functions for every lane.
//!
//! The path is chosen at run time ([`Width`]): 16 lanes where the CPU has
//! AVX-512F and DQ, 8 with AVX2 and FMA, else the SSE2 baseline; every one is
//! compiled in every x86-64 build. All three take the same operations in the
//! same order (no `mul_add` is fused: `wide` fuses only where FMA is enabled at
//! compile time, and the default build enables none), so they give the same
//! bits, which the tests hold them to.

use std::mem::MaybeUninit;

use glam::Vec3;
use rayon::prelude::*;

use super::lanes::Lanes;
use crate::eval::cpu;
use crate::input::points::Points;
use crate::kernel::layout::*;
use crate::kernel::pack::PackedScene;
use crate::scene::SpecularModel;

/// The path `evaluate_packed` takes, for reports.
pub fn describe() -> String {
    format!(", {}", Width::widest().name())
}

#[derive(Clone, Copy)]
struct V<F> {
    x: F,
    y: F,
    z: F,
}

impl<F: Lanes> V<F> {
    #[inline(always)]
    fn splat(v: [f32; 4]) -> V<F> {
        V {
            x: F::splat(v[0]),
            y: F::splat(v[1]),
            z: F::splat(v[2]),
        }
    }

    #[inline(always)]
    fn sub(self, o: V<F>) -> V<F> {
        V {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }

    #[inline(always)]
    fn add(self, o: V<F>) -> V<F> {
        V {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }

    #[inline(always)]
    fn scale(self, s: F) -> V<F> {
        V {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }

    #[inline(always)]
    fn mul(self, o: V<F>) -> V<F> {
        V {
            x: self.x * o.x,
            y: self.y * o.y,
            z: self.z * o.z,
        }
    }

    /// x·x + y·y + z·z in that order, as glam's `dot`.
    #[inline(always)]
    fn dot(self, o: V<F>) -> F {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    #[inline(always)]
    fn lane(self, i: usize) -> Vec3 {
        Vec3::new(self.x.lane(i), self.y.lane(i), self.z.lane(i))
    }

    /// Lane i is `f(i)` (the scalar fallback: rare).
    fn from_lanes(f: impl Fn(usize) -> Vec3) -> V<F> {
        let v: Vec<Vec3> = (0..F::N).map(f).collect();
        V {
            x: F::from_fn(|i| v[i].x),
            y: F::from_fn(|i| v[i].y),
            z: F::from_fn(|i| v[i].z),
        }
    }
}

/// `x` where `mask` is set, else +0: a comparison's lanes are all ones or all
/// zeros, so an and is that blend in one instruction (a blend against 0 became a
/// sign test and an and).
#[inline(always)]
fn or_zero<F: Lanes>(mask: F, x: F) -> F {
    mask.and(x)
}

fn in_safe_range<F: Lanes>(len2: F) -> bool {
    safe_range_mask(len2).all()
}

/// The lanes whose squared length is in the plain formulas' safe range.
#[inline(always)]
fn safe_range_mask<F: Lanes>(len2: F) -> F {
    len2.cmp_ge(F::splat(cpu::SAFE_LEN2_MIN))
        .and(len2.cmp_le(F::splat(cpu::SAFE_LEN2_MAX)))
}

/// `cpu::safe_normalize` lane by lane: the plain formula when every lane is in
/// range, else the scalar function per lane. Inlined, with the rare scalar path
/// out of line: as a call (its three vectors passed through memory) the
/// frames' two normalizations a batch took about 5 instructions a vertex more
/// (callgrind).
#[inline(always)]
fn safe_normalize<F: Lanes>(x: V<F>) -> V<F> {
    let len2 = x.dot(x);
    if in_safe_range(len2) {
        return x.scale(F::splat(1.0) / len2.sqrt());
    }
    safe_normalize_lanes(x)
}

#[cold]
#[inline(never)]
fn safe_normalize_lanes<F: Lanes>(x: V<F>) -> V<F> {
    V::from_lanes(|i| cpu::safe_normalize(x.lane(i)))
}

/// `cpu::pow0` (precise) per lane: x^0 = 1, x <= 0 gives 0.
#[inline(always)]
fn pow0<F: Lanes>(x: F, e: f32) -> F {
    if e == 0.0 {
        return F::splat(1.0);
    }
    let positive = x.cmp_gt(F::splat(0.0));
    let n = cpu::whole_exponent(e);
    if n > 0 {
        // A whole number, as shininess usually is: binary powering, as the
        // kernels' `whole_power` does for the specular term (docs/numerics.md: it
        // rounds well within WGSL's pow allowance).
        return whole_power0(x, n);
    }
    // exp(e·ln x): within WGSL's pow bound (inherited from exp2(e·log2 x)) and
    // cheaper than `powf`'s full special-case handling; the argument is kept
    // positive in the masked-off lanes, so ln sees no NaN.
    let p = (positive.blend(x, F::splat(1.0)).ln() * F::splat(e)).exp();
    or_zero(positive, p)
}

/// `cpu::whole_power0` per lane: x^n for a whole n >= 1, 0 where x <= 0.
#[inline(always)]
fn whole_power0<F: Lanes>(x: F, n: u32) -> F {
    or_zero(x.cmp_gt(F::splat(0.0)), cpu::whole_power(x, n))
}

/// The specular power x^e of an x >= +0 (`at_least(0.0)`): x^POWER where the
/// scene's exponent is compiled in (`cpu::compiled_power`),
/// else `pow0` on the exponent at run time; the same products either way, and
/// without `whole_power0`'s mask, since +0 squares to the +0 it would give.
#[inline(always)]
fn specular_power<F: Lanes, const POWER: u32>(x: F, e: f32) -> F {
    if POWER > 0 {
        return cpu::whole_power(x, POWER);
    }
    pow0(x, e)
}

#[inline(always)]
fn power<F: Lanes>(x: F, n: u32) -> F {
    match n {
        0 => F::splat(1.0),
        1 => x,
        _ => x * x,
    }
}

/// `cpu::attenuation`, the near/far choice per lane.
#[inline(always)]
fn attenuation<F: Lanes>(k: [f32; 4], orders: [u32; 2], d: F, r: F) -> F {
    let (k0, k1, k2) = (F::splat(k[0]), F::splat(k[1]), F::splat(k[2]));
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
    let is_near = d.cmp_le(F::splat(1.0));
    is_near.blend(power(r, orders[0]), power(r, orders[1])) / is_near.blend(near, far)
}

/// `cpu::windowed_attenuation` per lane.
#[inline(always)]
fn windowed_attenuation<F: Lanes>(k: [f32; 4], d: F, r: F) -> F {
    let s = d * F::splat(k[0]);
    let s2 = s * s;
    let mut w = (F::splat(1.0) - s2 * s2).at_least(0.0).at_most(1.0);
    if k[3] == 2.0 {
        w *= w;
    }
    let f = if k[1] == 2.0 { r * r } else { pow0(r, k[1]) };
    w * f.min(F::splat(k[2]))
}

#[derive(Clone, Copy)]
struct Frame<F> {
    n: V<F>,
    v: V<F>,
}

/// `cpu::surface_response` in two halves, which `shade_tile` runs in separate
/// passes (`in_two_passes`). The first: n·l, and the specular base (0 without
/// specular).
#[inline(always)]
fn response_bases<F: Lanes, const SPECULAR: bool, const BLINN: bool>(
    f: &Frame<F>,
    l: V<F>,
) -> (F, F) {
    let ndl = f.n.dot(l);
    if !SPECULAR {
        return (ndl, F::splat(0.0));
    }
    let x = if BLINN {
        f.n.dot(safe_normalize(l.add(f.v)))
    } else {
        // cpu::phong_base: reflect(-l, n)·v through n·l, the same bits.
        f.n.scale(F::splat(2.0) * ndl).sub(l).dot(f.v)
    };
    (ndl, x)
}

/// The second: diffuse·n·l + specular·x^e, zero where n·l <= 0.
#[inline(always)]
fn response_from<F: Lanes, const SPECULAR: bool, const POWER: u32>(
    s: &SceneParams,
    ndl: F,
    x: F,
) -> V<F> {
    let mut r = V::splat(s.diffuse).scale(ndl);
    if SPECULAR {
        let spec = specular_power::<F, POWER>(x.at_least(0.0), s.specular[3]);
        r = r.add(V::splat(s.specular).scale(spec));
    }
    let lit = ndl.cmp_gt(F::splat(0.0));
    V {
        x: or_zero(lit, r.x),
        y: or_zero(lit, r.y),
        z: or_zero(lit, r.z),
    }
}

/// `cpu::attenuated`: f · radiance · response, 0 where radiance · response is 0.
#[inline(always)]
fn attenuated<F: Lanes>(f: F, radiance: V<F>, response: V<F>) -> V<F> {
    let rr = radiance.mul(response);
    let full = radiance.scale(f).mul(response);
    V {
        x: or_zero(rr.x.cmp_gt(F::splat(0.0)), full.x),
        y: or_zero(rr.y.cmp_gt(F::splat(0.0)), full.y),
        z: or_zero(rr.z.cmp_gt(F::splat(0.0)), full.z),
    }
}

/// `cpu::incidence` on every lane, or `None` when a lane needs the scaled path.
#[inline(always)]
fn incidence<F: Lanes, const ATTENUATION: bool>(light: &LightData, p: V<F>) -> Option<(V<F>, F)> {
    let w = V::splat(light.position).sub(p);
    if !in_safe_range(w.dot(w)) {
        return None;
    }
    Some(plain_incidence::<F, ATTENUATION>(light, w))
}

/// `cpu::incidence`'s plain formulas for the light vector `w` on every lane, in
/// range or not (a lane out of range gets a meaningless value).
#[inline(always)]
fn plain_incidence<F: Lanes, const ATTENUATION: bool>(light: &LightData, w: V<F>) -> (V<F>, F) {
    let d2 = w.dot(w);
    let inv_d = F::splat(1.0) / d2.sqrt();
    let att = if !ATTENUATION {
        F::splat(1.0)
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
    (w.scale(inv_d), att)
}

/// The cone's edge ramp, clamped to [0, 1].
#[inline(always)]
fn cone_edge<F: Lanes>(light: &LightData, cos_t: F) -> F {
    ((cos_t - F::splat(light.cone[0])) * F::splat(light.cone[1]))
        .at_least(0.0)
        .at_most(1.0)
}

#[inline(always)]
fn spot_factor<F: Lanes>(light: &LightData, cos_t: F) -> F {
    let co = F::splat(light.cone[0]);
    let mut f = match light.kind[1] {
        CONE_SMOOTH => {
            let t = cone_edge(light, cos_t);
            t * t * (F::splat(3.0) - F::splat(2.0) * t)
        }
        CONE_LINEAR => cone_edge(light, cos_t),
        CONE_SQUARED => {
            let t = cone_edge(light, cos_t);
            t * t
        }
        _ => cos_t.cmp_ge(co).blend(F::splat(1.0), F::splat(0.0)),
    };
    if light.cone[2] != 0.0 {
        f *= pow0(cos_t.at_least(0.0), light.cone[2]);
    }
    f
}

#[inline(always)]
fn gamma<F: Lanes>(s: &SceneParams, linear: F) -> F {
    let c = linear * F::splat(s.gamma[3]);
    match s.modes[1] {
        GAMMA_POWER => {
            let g = s.gamma[0];
            if g == 1.0 {
                return F::splat(s.gamma[1]) * c;
            }
            F::splat(s.gamma[1]) * pow0(c, g)
        }
        GAMMA_SRGB => {
            let c = c.at_least(0.0).at_most(1.0);
            let low = c.cmp_le(F::splat(0.0031308));
            let high = F::splat(1.055) * pow0(c, 1.0 / 2.4) - F::splat(0.055);
            low.blend(F::splat(12.92) * c, high)
        }
        _ => c,
    }
}

/// One light (or a pair) over a tile's batches in two passes: `first` on every
/// batch (its frame and point), then `second` on each batch with its first
/// result and its color, giving the color with the contribution added. A
/// light's work is one long dependency chain a batch (its squarings, square
/// roots and divisions), of which the out-of-order window held about one
/// batch's whole: in two passes it holds several batches' halves
/// (docs/measurements.md). Each batch gets the same operations in the same
/// order, so the same bits.
///
/// The passes are a trait's methods, not closures: a closure is a function of
/// its own, compiled without the `#[target_feature]` of the tile job it runs
/// in, so its lane operations would be calls (12× slower, measured); trait
/// methods marked `#[inline(always)]` are compiled into the job.
#[inline(always)]
fn in_two_passes<F: Lanes, L: TwoPass<F>>(
    color: &mut [V<F>],
    frames: &[Frame<F>],
    p: &[V<F>],
    light: &L,
) {
    // Left unset, since setting it cost a memset a light (about an instruction
    // a vertex-light, callgrind).
    let mut firsts = [const { MaybeUninit::<L::First>::uninit() }; TILE_BATCHES];
    for ((r, f), &p) in firsts.iter_mut().zip(frames).zip(p) {
        r.write(light.first(f, p));
    }
    for (((c, f), &p), r) in color.iter_mut().zip(frames).zip(p).zip(&firsts) {
        // SAFETY: this zip is no longer than the last loop's (it adds `color`),
        // which wrote `r`.
        let r = unsafe { r.assume_init() };
        *c = light.second(f, p, r, *c);
    }
}

/// A light's two passes over a batch (`in_two_passes`).
trait TwoPass<F: Lanes> {
    type First: Copy;
    fn first(&self, f: &Frame<F>, p: V<F>) -> Self::First;
    /// The batch's color `c` with the light's contribution added.
    fn second(&self, f: &Frame<F>, p: V<F>, first: Self::First, c: V<F>) -> V<F>;
}

/// Batches shaded together: each light is applied to every batch of a tile before
/// the next light, so consecutive iterations are independent (the out-of-order core
/// overlaps their long sqrt/division/power chains) and the light's constants are
/// splatted once per tile. A tile's state is about 12 KB, inside L1.
const TILE_BATCHES: usize = 32;

/// Shades up to `TILE_BATCHES` batches of `F::N` points (`p`, `n_raw`): their
/// colors, in the first `p.len()` batches; lights packed by kind as in
/// `PackedScene`. The colors start as the scene's base, filled once here (a
/// caller's array, zeroed first, cost a 3 KB memset a tile: about 12
/// instructions a vertex under callgrind).
#[inline(always)]
fn shade_tile<
    F: Lanes,
    const SPECULAR: bool,
    const ATTENUATION: bool,
    const BLINN: bool,
    const POWER: u32,
>(
    scene: &PackedScene,
    p: &[V<F>],
    n_raw: &[V<F>],
) -> [V<F>; TILE_BATCHES] {
    let s = &scene.params;
    let frames = tile_frames(s, p, n_raw);
    let frames = &frames[..p.len()];
    let mut out = [V::splat(s.base); TILE_BATCHES];
    let color = &mut out[..p.len()];
    let first_point = s.counts[0] as usize;
    let first_spot = first_point + s.counts[1] as usize;
    let lights = &scene.lights;
    directional_tile::<F, SPECULAR, BLINN, POWER>(s, &lights[..first_point], frames, p, color);
    let positioned = (&lights[first_point..first_spot], &lights[first_spot..]);
    positioned_tile::<F, SPECULAR, ATTENUATION, BLINN, POWER>(s, positioned, frames, p, color);
    for c in color.iter_mut() {
        *c = V {
            x: gamma(s, c.x),
            y: gamma(s, c.y),
            z: gamma(s, c.z),
        };
    }
    out
}

/// Each batch's unit normal and view vector; a partial tile repeats its last batch.
#[inline(always)]
fn tile_frames<F: Lanes>(s: &SceneParams, p: &[V<F>], n_raw: &[V<F>]) -> [Frame<F>; TILE_BATCHES] {
    let zero = V::splat([0.0; 4]);
    let mut frames = [Frame { n: zero, v: zero }; TILE_BATCHES];
    for (b, frame) in frames.iter_mut().enumerate() {
        let (p, n) = (p[b.min(p.len() - 1)], n_raw[b.min(p.len() - 1)]);
        *frame = Frame {
            n: safe_normalize(n),
            v: safe_normalize(V::splat(s.camera).sub(p)),
        };
    }
    frames
}

/// The directional lights into `color`, two at a time: a pair's passes load the
/// frames and the colors once (docs/measurements.md), and add the two in order,
/// so the sum is the one light by light.
#[inline(always)]
fn directional_tile<F: Lanes, const SPECULAR: bool, const BLINN: bool, const POWER: u32>(
    s: &SceneParams,
    lights: &[LightData],
    frames: &[Frame<F>],
    p: &[V<F>],
    color: &mut [V<F>],
) {
    let splat_light = |light: &LightData| Directional::<F, SPECULAR, BLINN, POWER> {
        s,
        l: V::splat(light.direction),
        radiance: V::splat(light.radiance),
    };
    let mut pairs = lights.chunks_exact(2);
    for pair in &mut pairs {
        let two = (splat_light(&pair[0]), splat_light(&pair[1]));
        in_two_passes(color, frames, p, &two);
    }
    for light in pairs.remainder() {
        in_two_passes(color, frames, p, &splat_light(light));
    }
}

/// A directional light, its direction and radiance splatted.
struct Directional<'a, F, const SPECULAR: bool, const BLINN: bool, const POWER: u32> {
    s: &'a SceneParams,
    l: V<F>,
    radiance: V<F>,
}

impl<F: Lanes, const S: bool, const B: bool, const P: u32> Directional<'_, F, S, B, P> {
    #[inline(always)]
    fn contribution(&self, (ndl, x): (F, F)) -> V<F> {
        self.radiance.mul(response_from::<F, S, P>(self.s, ndl, x))
    }
}

impl<F: Lanes, const S: bool, const B: bool, const P: u32> TwoPass<F>
    for Directional<'_, F, S, B, P>
{
    type First = (F, F);

    #[inline(always)]
    fn first(&self, f: &Frame<F>, _: V<F>) -> (F, F) {
        response_bases::<F, S, B>(f, self.l)
    }

    #[inline(always)]
    fn second(&self, _: &Frame<F>, _: V<F>, r: (F, F), c: V<F>) -> V<F> {
        c.add(self.contribution(r))
    }
}

/// Two directional lights in one pair of passes, added in order.
impl<F: Lanes, const S: bool, const B: bool, const P: u32> TwoPass<F>
    for (Directional<'_, F, S, B, P>, Directional<'_, F, S, B, P>)
{
    type First = ((F, F), (F, F));

    #[inline(always)]
    fn first(&self, f: &Frame<F>, p: V<F>) -> Self::First {
        (self.0.first(f, p), self.1.first(f, p))
    }

    #[inline(always)]
    fn second(&self, _: &Frame<F>, _: V<F>, (a, b): Self::First, c: V<F>) -> V<F> {
        c.add(self.0.contribution(a)).add(self.1.contribution(b))
    }
}

/// The point lights, then the spot lights, into `color`; a batch with a lane out
/// of the safe range takes that light through the scalar functions.
#[inline(always)]
fn positioned_tile<
    F: Lanes,
    const SPECULAR: bool,
    const ATTENUATION: bool,
    const BLINN: bool,
    const POWER: u32,
>(
    s: &SceneParams,
    (points, spots): (&[LightData], &[LightData]),
    frames: &[Frame<F>],
    p: &[V<F>],
    color: &mut [V<F>],
) {
    for light in points {
        let light = Positioned::<F, SPECULAR, ATTENUATION, BLINN, POWER, false>::new(s, light);
        in_two_passes(color, frames, p, &light);
    }
    for light in spots {
        let light = Positioned::<F, SPECULAR, ATTENUATION, BLINN, POWER, true>::new(s, light);
        in_two_passes(color, frames, p, &light);
    }
}

/// A point (`SPOT` false) or spot light over a tile's batches.
struct Positioned<
    'a,
    F,
    const S: bool,
    const A: bool,
    const B: bool,
    const P: u32,
    const SPOT: bool,
> {
    s: &'a SceneParams,
    light: &'a LightData,
    radiance: V<F>,
}

impl<'a, F: Lanes, const S: bool, const A: bool, const B: bool, const P: u32, const SPOT: bool>
    Positioned<'a, F, S, A, B, P, SPOT>
{
    #[inline(always)]
    fn new(s: &'a SceneParams, light: &'a LightData) -> Self {
        Positioned {
            s,
            light,
            radiance: V::splat(light.radiance),
        }
    }

    /// f: the attenuation, times a spot's cone factor, of the light vector `l`.
    #[inline(always)]
    fn cone(&self, l: V<F>, att: F) -> F {
        if !SPOT {
            return att;
        }
        let neg = V {
            x: -l.x,
            y: -l.y,
            z: -l.z,
        };
        att * spot_factor(self.light, neg.dot(V::splat(self.light.direction)))
    }

    /// The light at a batch through the scalar functions, lane by lane.
    #[inline(always)]
    fn scalar(&self, p: V<F>, f: &Frame<F>) -> V<F> {
        if S && B {
            scalar_lanes::<F, S, A, SPECULAR_BLINN>(self.s, self.light, SPOT, p, f)
        } else {
            // Without specular the model is unused: one instantiation serves both.
            scalar_lanes::<F, S, A, SPECULAR_PHONG>(self.s, self.light, SPOT, p, f)
        }
    }

    /// A batch with a lane out of the safe range: that lane through the scalar
    /// functions, every other lane the vector formulas, so that no lane's color
    /// depends on which points share its batch (every path, of whatever width,
    /// then gives the same bits).
    #[cold]
    #[inline(never)]
    fn mixed(&self, f: &Frame<F>, p: V<F>) -> V<F> {
        let w = V::splat(self.light.position).sub(p);
        let (l, att) = plain_incidence::<F, A>(self.light, w);
        let (ndl, x) = response_bases::<F, S, B>(f, l);
        let response = response_from::<F, S, P>(self.s, ndl, x);
        let vector = attenuated(self.cone(l, att), self.radiance, response);
        let lanes = self.scalar(p, f);
        let in_range = safe_range_mask(w.dot(w));
        V {
            x: in_range.blend(vector.x, lanes.x),
            y: in_range.blend(vector.y, lanes.y),
            z: in_range.blend(vector.z, lanes.z),
        }
    }
}

impl<F: Lanes, const S: bool, const A: bool, const B: bool, const P: u32, const SPOT: bool>
    TwoPass<F> for Positioned<'_, F, S, A, B, P, SPOT>
{
    /// f and the response bases, or `None` where a lane is out of the safe range.
    type First = Option<(F, (F, F))>;

    #[inline(always)]
    fn first(&self, f: &Frame<F>, p: V<F>) -> Self::First {
        let (l, att) = incidence::<F, A>(self.light, p)?;
        Some((self.cone(l, att), response_bases::<F, S, B>(f, l)))
    }

    #[inline(always)]
    fn second(&self, f: &Frame<F>, p: V<F>, first: Self::First, c: V<F>) -> V<F> {
        let Some((fs, (ndl, x))) = first else {
            return c.add(self.mixed(f, p));
        };
        c.add(attenuated(
            fs,
            self.radiance,
            response_from::<F, S, P>(self.s, ndl, x),
        ))
    }
}

/// One light at a batch's points through the scalar cpu functions, lane by lane
/// (for batches whose distances need the scaled path).
fn scalar_lanes<F: Lanes, const SPECULAR: bool, const ATTENUATION: bool, const MODEL: u32>(
    s: &SceneParams,
    light: &LightData,
    spot: bool,
    p: V<F>,
    f: &Frame<F>,
) -> V<F> {
    V::from_lanes(|i| {
        let (pi, ni, vi) = (p.lane(i), f.n.lane(i), f.v.lane(i));
        if spot {
            cpu::spot_contribution::<SPECULAR, ATTENUATION, MODEL, NUMERICS_PRECISE, 0>(
                s, light, pi, ni, vi,
            )
        } else {
            cpu::point_contribution::<SPECULAR, ATTENUATION, MODEL, NUMERICS_PRECISE, 0>(
                s, light, pi, ni, vi,
            )
        }
    })
}

/// One tile's whole job, compiled for one lane type: load the points from
/// `start` into batches (the model matrix applied), shade them, store `dst`.
/// `unsafe`: the lane type's instructions must be on this CPU (`Width::supported`).
type TileJob = unsafe fn(&PackedScene, &Points, usize, &mut [MaybeUninit<[f32; 3]>]);

/// A lane type's tile jobs, each compiled with that type's instructions
/// enabled (`#[target_feature]`), so that everything `shade_tile` inlines runs
/// in them: `wide` chooses its instructions at compile time, and these
/// functions are where the choice is made.
trait Path: Lanes {
    fn job<const SPECULAR: bool, const ATTENUATION: bool, const BLINN: bool, const POWER: u32>(
    ) -> TileJob;
}

impl Path for wide::f32x8 {
    fn job<const S: bool, const A: bool, const B: bool, const P: u32>() -> TileJob {
        tile_job_baseline::<S, A, B, P>
    }
}

/// The SSE2 baseline: what every x86-64 CPU runs.
unsafe fn tile_job_baseline<const S: bool, const A: bool, const B: bool, const P: u32>(
    scene: &PackedScene,
    points: &Points,
    start: usize,
    dst: &mut [MaybeUninit<[f32; 3]>],
) {
    tile_job::<wide::f32x8, S, A, B, P>(scene, points, start, dst)
}

#[cfg(target_arch = "x86_64")]
impl Path for super::lanes::F32x8Avx2 {
    fn job<const S: bool, const A: bool, const B: bool, const P: u32>() -> TileJob {
        tile_job_avx2::<S, A, B, P>
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,avx2,fma")]
unsafe fn tile_job_avx2<const S: bool, const A: bool, const B: bool, const P: u32>(
    scene: &PackedScene,
    points: &Points,
    start: usize,
    dst: &mut [MaybeUninit<[f32; 3]>],
) {
    tile_job::<super::lanes::F32x8Avx2, S, A, B, P>(scene, points, start, dst)
}

#[cfg(target_arch = "x86_64")]
impl Path for super::lanes::F32x16 {
    fn job<const S: bool, const A: bool, const B: bool, const P: u32>() -> TileJob {
        tile_job_avx512::<S, A, B, P>
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,avx2,fma,avx512f,avx512dq")]
unsafe fn tile_job_avx512<const S: bool, const A: bool, const B: bool, const P: u32>(
    scene: &PackedScene,
    points: &Points,
    start: usize,
    dst: &mut [MaybeUninit<[f32; 3]>],
) {
    tile_job::<super::lanes::F32x16, S, A, B, P>(scene, points, start, dst)
}

/// The body every tile job inlines.
#[inline(always)]
fn tile_job<F: Lanes, const S: bool, const A: bool, const B: bool, const P: u32>(
    scene: &PackedScene,
    points: &Points,
    start: usize,
    dst: &mut [MaybeUninit<[f32; 3]>],
) {
    let lanes = F::N;
    let batches = dst.len().div_ceil(lanes);
    let zero = V::splat([0.0; 4]);
    let (mut p, mut n) = ([zero; TILE_BATCHES], [zero; TILE_BATCHES]);
    for b in 0..TILE_BATCHES {
        p[b] = load_batch(&points.positions, start + b * lanes);
        n[b] = load_batch(&points.normals, start + b * lanes);
    }
    if scene.features.model_matrix {
        let s = &scene.params;
        for (p, n) in p.iter_mut().zip(n.iter_mut()) {
            *p = columns(p, [s.model_x, s.model_y, s.model_z], Some(s.model_w));
            *n = columns(n, [s.normal_x, s.normal_y, s.normal_z], None);
        }
    }
    let colors = shade_tile::<F, S, A, B, P>(scene, &p[..batches], &n[..batches]);
    for (c, dst) in colors.iter().zip(dst.chunks_mut(lanes)) {
        for (i, d) in dst.iter_mut().enumerate() {
            d.write([c.x.lane(i), c.y.lane(i), c.z.lane(i)]);
        }
    }
}

fn tile_fn<F: Path>(scene: &PackedScene) -> TileJob {
    tile_fn_at::<F>(scene, cpu::compiled_power(scene.features.specular_power))
}

/// `tile_fn` with the specular power compiled for `power` (from
/// `cpu::compiled_power`), or raised at run time where it is 0.
fn tile_fn_at<F: Path>(scene: &PackedScene, power: u32) -> TileJob {
    let f = &scene.features;
    let blinn = f.specular_model == SpecularModel::Blinn;
    match (f.specular, f.attenuation_model() != ATTENUATION_SKIP, blinn) {
        (true, true, true) => specular_tile_fn::<F, true, true>(power),
        (true, true, false) => specular_tile_fn::<F, true, false>(power),
        (true, false, true) => specular_tile_fn::<F, false, true>(power),
        (true, false, false) => specular_tile_fn::<F, false, false>(power),
        (false, true, _) => F::job::<false, true, false, 0>(),
        (false, false, _) => F::job::<false, false, false, 0>(),
    }
}

/// The tile job with a specular term, for each of `cpu::COMPILED_POWERS` and
/// for the power at run time (0).
fn specular_tile_fn<F: Path, const ATTENUATION: bool, const BLINN: bool>(power: u32) -> TileJob {
    match power {
        8 => F::job::<true, ATTENUATION, BLINN, 8>(),
        16 => F::job::<true, ATTENUATION, BLINN, 16>(),
        32 => F::job::<true, ATTENUATION, BLINN, 32>(),
        64 => F::job::<true, ATTENUATION, BLINN, 64>(),
        128 => F::job::<true, ATTENUATION, BLINN, 128>(),
        _ => F::job::<true, ATTENUATION, BLINN, 0>(),
    }
}

/// `cpu::model_point` / `cpu::model_normal` per lane: c0·x + c1·y + c2·z (+ c3).
#[inline(always)]
fn columns<F: Lanes>(v: &V<F>, c: [[f32; 4]; 3], translation: Option<[f32; 4]>) -> V<F> {
    let mut r = V::splat(c[0])
        .scale(v.x)
        .add(V::splat(c[1]).scale(v.y))
        .add(V::splat(c[2]).scale(v.z));
    if let Some(t) = translation {
        r = r.add(V::splat(t));
    }
    r
}

/// The paths cpu-simd can take, widest first. Each is compiled in every x86-64
/// build (inside `#[target_feature]` functions) and chosen at run time: the
/// widest this CPU has, or the one `set_width` (`--simd-lanes`) names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Width {
    /// 16 lanes in AVX-512 registers (AVX-512F and DQ).
    Lanes16,
    /// 8 lanes in AVX registers (AVX2 and FMA).
    Lanes8,
    /// 8 lanes as two SSE2 halves: the x86-64 baseline, and the portable path
    /// elsewhere.
    Baseline,
}

/// The width `set_width` chose (0: the widest this CPU has).
static CHOSEN: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

impl Width {
    /// Widest first.
    pub const ALL: [Width; 3] = [Width::Lanes16, Width::Lanes8, Width::Baseline];

    /// Whether this CPU has the path's instructions.
    pub fn supported(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Width::Lanes16 => {
                is_x86_feature_detected!("avx512f")
                    && is_x86_feature_detected!("avx512dq")
                    && Width::Lanes8.supported()
            }
            #[cfg(target_arch = "x86_64")]
            Width::Lanes8 => is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
            #[cfg(not(target_arch = "x86_64"))]
            Width::Lanes16 | Width::Lanes8 => false,
            Width::Baseline => true,
        }
    }

    /// Every path this CPU can take, widest first.
    pub fn available() -> Vec<Width> {
        Width::ALL.into_iter().filter(|w| w.supported()).collect()
    }

    /// What `evaluate_packed` uses: the one `set_width` chose, else the widest
    /// this CPU has (16 lanes beat 8 where both run: docs/measurements.md).
    pub fn widest() -> Width {
        match CHOSEN.load(std::sync::atomic::Ordering::Relaxed) {
            1 => Width::Lanes16,
            2 => Width::Lanes8,
            3 => Width::Baseline,
            _ => Width::available()[0],
        }
    }

    /// The path's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Width::Lanes16 => "16 lanes (AVX-512F+DQ)",
            Width::Lanes8 => "8 lanes (AVX2+FMA)",
            Width::Baseline => "8 lanes (SSE2 baseline)",
        }
    }

    /// The path a `--simd-lanes` value names: `auto` (`None`: the widest),
    /// `16`, `8` or `sse2`; refused where this CPU lacks it.
    pub fn parse(s: &str) -> Result<Option<Width>, String> {
        let w = match s {
            "auto" => return Ok(None),
            "16" => Width::Lanes16,
            "8" => Width::Lanes8,
            "sse2" => Width::Baseline,
            _ => return Err(format!("{s:?}: expected auto, 16, 8 or sse2")),
        };
        if !w.supported() {
            return Err(format!(
                "{s}: this CPU lacks the instructions of {}",
                w.name()
            ));
        }
        Ok(Some(w))
    }
}

/// Makes `evaluate_packed` use `width` (`None`: the widest this CPU has), for
/// the whole process. A width this CPU lacks is refused.
pub fn set_width(width: Option<Width>) -> Result<(), String> {
    let code = match width {
        None => 0,
        Some(w) if !w.supported() => {
            return Err(format!("this CPU lacks the instructions of {}", w.name()))
        }
        Some(Width::Lanes16) => 1,
        Some(Width::Lanes8) => 2,
        Some(Width::Baseline) => 3,
    };
    CHOSEN.store(code, std::sync::atomic::Ordering::Relaxed);
    Ok(())
}

/// Evaluates every point with the SIMD path (the specialized kernel's features,
/// precise numerics), in parallel over tiles of points, on `Width::widest`.
pub fn evaluate_packed(scene: &PackedScene, points: &Points) -> Vec<[f32; 3]> {
    evaluate_packed_at(scene, points, Width::widest())
}

/// [`evaluate_packed`] on a given path; one this CPU lacks runs the widest it has.
pub fn evaluate_packed_at(scene: &PackedScene, points: &Points, width: Width) -> Vec<[f32; 3]> {
    let width = if width.supported() {
        width
    } else {
        Width::available()[0]
    };
    match width {
        #[cfg(target_arch = "x86_64")]
        Width::Lanes16 => evaluate_tiles(scene, points, 16, tile_fn::<super::lanes::F32x16>(scene)),
        #[cfg(target_arch = "x86_64")]
        Width::Lanes8 => {
            evaluate_tiles(scene, points, 8, tile_fn::<super::lanes::F32x8Avx2>(scene))
        }
        _ => evaluate_tiles(scene, points, 8, tile_fn::<wide::f32x8>(scene)),
    }
}

/// Every point through `job`, one tile of `TILE_BATCHES` batches of `lanes`
/// points at a time. `job` must be of a path this CPU has.
fn evaluate_tiles(
    scene: &PackedScene,
    points: &Points,
    lanes: usize,
    job: TileJob,
) -> Vec<[f32; 3]> {
    let tile = TILE_BATCHES * lanes;
    let len = points.len();
    // Written in place, not zeroed first: zeroing the output cost about 5% of a
    // one-light run (glibc reuses the last run's freed block, so calloc clears it).
    let mut out: Vec<[f32; 3]> = Vec::with_capacity(len);
    out.spare_capacity_mut()[..len]
        .par_chunks_mut(tile)
        .enumerate()
        // SAFETY: `job` is of a path `evaluate_packed_at` found on this CPU.
        .for_each(|(t, dst)| unsafe { job(scene, points, t * tile, dst) });
    // SAFETY: the chunks above cover out's first `len` elements and every one of
    // them was written (each chunk's batches cover it whole).
    unsafe { out.set_len(len) };
    out
}

/// The batch of `F::N` points from `first` as lanes; past the end of `arr`, the
/// last point repeats (the last batch's unused lanes, and a tile's unused batches).
#[inline(always)]
fn load_batch<F: Lanes>(arr: &[[f32; 4]], first: usize) -> V<F> {
    let [x, y, z] = match arr.get(first..first + F::N) {
        Some(batch) => F::from_points(batch),
        None => [0, 1, 2].map(|c| F::from_fn(|i| arr[(first + i).min(arr.len() - 1)][c])),
    };
    V { x, y, z }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin::{default_scene, torus};

    /// A batch's lanes are the points from `first`, and past the end the last
    /// point repeats, whichever load path builds them.
    #[test]
    fn batches_hold_their_points_lane_by_lane() {
        let arr: Vec<[f32; 4]> = (0..21)
            .map(|i| [i as f32, 100.0 + i as f32, 200.0 + i as f32, -1.0])
            .collect();
        for first in [0, 5, 13, 16, 20] {
            let v = load_batch::<wide::f32x8>(&arr, first);
            for i in 0..8 {
                let k = (first + i).min(20) as f32;
                assert_eq!(
                    v.lane(i).to_array(),
                    [k, 100.0 + k, 200.0 + k],
                    "first {first}, lane {i}"
                );
            }
        }
    }

    /// Tiles, batches and the output's order: each point, shaded among two whole
    /// tiles and a part tile whose last batch is partial, gets the bits it gets
    /// shaded alone (in a batch of copies of itself). The default scene keeps
    /// every lane on the vector path, which is per lane.
    #[test]
    fn each_point_gets_the_color_it_gets_alone() {
        let scene = PackedScene::new(&default_scene());
        let all = torus(2 * TILE_BATCHES * 8 + 3 * 8 + 5);
        let colors = evaluate_packed_at(&scene, &all, Width::Lanes8);
        assert_eq!(colors.len(), all.len());
        for (i, c) in colors.iter().enumerate() {
            let mut one = Points::with_capacity(1);
            let (p, n) = (all.positions[i], all.normals[i]);
            one.push([p[0], p[1], p[2]], [n[0], n[1], n[2]]);
            let alone = evaluate_packed_at(&scene, &one, Width::Lanes8)[0];
            assert_eq!(c.map(f32::to_bits), alone.map(f32::to_bits), "point {i}");
        }
    }

    /// Every compiled power has a tile of its own: a power missing from
    /// `with_compiled_power` would fall back to the run-time tile and give
    /// the same bits, only slower, so the bit test below would not see it.
    #[test]
    fn each_compiled_power_has_its_own_tile() {
        type T = wide::f32x8;
        let run_time = specular_tile_fn::<T, true, false>(0) as usize;
        for power in cpu::COMPILED_POWERS {
            let compiled = specular_tile_fn::<T, true, false>(power) as usize;
            assert_ne!(compiled, run_time, "{power}");
        }
    }

    /// A compiled power gives the bits the run-time one does, for every light
    /// kind (the default scene has one of each, attenuated) under both models.
    #[test]
    fn a_compiled_power_gives_the_run_time_bits() {
        let points = torus(TILE_BATCHES * 8 + 13);
        for model in [SpecularModel::Phong, SpecularModel::Blinn] {
            for e in [8.0, 16.0, 32.0, 64.0, 128.0] {
                let mut scene = default_scene();
                scene.material.shininess = e;
                scene.specular_model = model;
                let packed = PackedScene::new(&scene);
                let power = cpu::compiled_power(packed.features.specular_power);
                assert_eq!(power, e as u32);
                let compiled = evaluate_tiles(
                    &packed,
                    &points,
                    8,
                    tile_fn_at::<wide::f32x8>(&packed, power),
                );
                let run_time =
                    evaluate_tiles(&packed, &points, 8, tile_fn_at::<wide::f32x8>(&packed, 0));
                let lit = compiled
                    .iter()
                    .filter(|c| c.iter().any(|&x| x > 0.0))
                    .count();
                assert!(
                    lit > points.len() / 4,
                    "{model:?} {e}: only {lit} points lit"
                );
                for (i, (a, b)) in compiled.iter().zip(&run_time).enumerate() {
                    assert_eq!(
                        a.map(f32::to_bits),
                        b.map(f32::to_bits),
                        "{model:?} {e}, point {i}"
                    );
                }
            }
        }
    }

    /// Directional lights, shaded two at a time, sum as the scalar cpu path sums
    /// them one by one: with no gamma and a compiled power both take the same
    /// operations in the same order, so the bits agree for one to five lights
    /// (pairs and a remainder), each different, under both models.
    #[test]
    fn directional_lights_in_pairs_give_the_scalar_sum() {
        let points = torus(TILE_BATCHES * 8 + 13);
        for model in [SpecularModel::Phong, SpecularModel::Blinn] {
            for count in 1..=5 {
                let mut scene = default_scene();
                scene.gamma = crate::scene::Gamma::None;
                scene.specular_model = model;
                scene.lights = (0..count)
                    .map(|i| crate::scene::Light {
                        color: [1.0, 0.9 - 0.1 * i as f32, 0.8],
                        intensity: 0.3 + 0.2 * i as f32,
                        source: crate::scene::LightSource::Directional {
                            direction: [-0.3 + 0.3 * i as f32, -1.0, -0.6],
                        },
                    })
                    .collect();
                let packed = PackedScene::new(&scene);
                let simd = evaluate_packed_at(&packed, &points, Width::Lanes8);
                let shade = cpu::shade_fn(&packed, crate::kernel::features::Kernel::Specialized);
                let mut lit = 0;
                for (i, c) in simd.iter().enumerate() {
                    let (p, n) = (points.positions[i], points.normals[i]);
                    let want = shade(
                        &packed,
                        Vec3::new(p[0], p[1], p[2]),
                        Vec3::new(n[0], n[1], n[2]),
                    );
                    lit += usize::from(want.x > scene.ambient[0] * scene.material.ambient[0]);
                    assert_eq!(
                        c.map(f32::to_bits),
                        want.to_array().map(f32::to_bits),
                        "{model:?}, {count} lights, point {i}"
                    );
                }
                assert!(lit > points.len() / 4, "{model:?}, {count}: {lit} lit");
            }
        }
    }

    /// A batch with a point past the safe range takes the scalar path with its
    /// light's own kind: one batch of points outside a narrow spot cone but
    /// facing the light, one of them 1e18 away (d² past the safe range), stays
    /// dark under the spot light, and a point light in its place lights them all.
    #[test]
    fn a_batch_past_the_safe_range_keeps_its_light_kind() {
        let scene = |light: &str| {
            let json = format!(
                r#"{{"camera": [0, 0, 5], "gamma": "none",
                    "material": {{"diffuse": [1, 1, 1], "specular": [1, 1, 1], "shininess": 32}},
                    "lights": [{{{light}, "position": [0, 0, 0],
                                "attenuation": {{"constant": 1, "linear": 0, "quadratic": 0}}}}]}}"#
            );
            PackedScene::new(&crate::scene::Scene::from_json(&json, "test.json").unwrap())
        };
        let spot = scene(r#""kind": "spot", "direction": [1, 0, 0], "outer_deg": 10"#);
        let point = scene(r#""kind": "point""#);
        let mut points = Points::with_capacity(8);
        for i in 0..8 {
            let y = if i == 3 { 1e18 } else { 1.0 + i as f32 };
            points.push([0.0, y, 0.0], [0.0, -1.0, 0.0]);
        }
        let dark = evaluate_packed_at(&spot, &points, Width::Lanes8);
        let lit = evaluate_packed_at(&point, &points, Width::Lanes8);
        for i in 0..8 {
            assert_eq!(dark[i], [0.0; 3], "spot light, point {i}");
            assert!(
                lit[i].iter().all(|&c| c > 0.0),
                "point light, point {i}: {:?}",
                lit[i]
            );
        }
    }
}
