//! Error bounds derived from the WGSL accuracy rules: each kernel formula is
//! evaluated on intervals, function for function as in `cpu.rs` and
//! `shaders/lighting.wgsl`, and every f32 operation widens its exact result by
//! what the WGSL specification ("Floating Point Accuracy") allows it:
//!
//! | operation | allowance |
//! |---|---|
//! | `+ - *` | correctly rounded (to the neighbouring f32 values) |
//! | `x / y` | 2.5 ULP for \|y\| in [2^-126, 2^126], no bound outside |
//! | `inverseSqrt` | 2 ULP; `sqrt` inherited from 1/inverseSqrt |
//! | `dot` (n terms) | any order, fused or not: γ_n Σ\|a_i b_i\| (Higham, *Accuracy and Stability*, 3.1) |
//! | `exp2` | 3 + 2\|x\| ULP; `log2` absolute 2^-21 on [0.5, 2], 3 ULP elsewhere |
//! | `pow(x, e)` | inherited from exp2(e·log2 x), so it grows with e |
//! | `acos` | the worse of absolute 6.77e-5 and 4096 ULP |
//! | `cos` | absolute 2^-11 on [−π, π] |
//! | sum over lights | reassociation allowed: γ_n Σ\|terms\| |
//!
//! The packed constants (cosines, 1/(cos inner − cos outer), radiance, unit
//! directions) enter as the hull of their f64 and f32 values, so the interval holds
//! the f64 reference as well as every conforming f32 evaluation. Results that pass
//! through the subnormal range may be flushed to zero (the spec allows it), so such
//! intervals include 0; an operation with no bound (overflow, division by a value
//! outside [2^-126, 2^126], pow of a non-positive base) makes the interval
//! unbounded, which `validate` reports as "no bound".

use glam::DVec3;

use crate::kernel::features::Numerics;
use crate::kernel::layout::*;
use crate::kernel::pack::{ExactLight, PackedScene};

/// Unit roundoff of f32 round-to-nearest.
pub const U: f64 = 1.0 / 16_777_216.0;
const MIN_NORMAL: f64 = 1.1754943508222875e-38;
const F32_MAX: f64 = f32::MAX as f64;
/// The fast variant's polynomial log2: the largest absolute error of the fitted
/// polynomial (f32 coefficients) over 400 001 points of [√½ − 1, √2 − 1], measured
/// in f64 as 2.82e-5, with a 10% margin for the points between samples (the error
/// curve is a smooth degree-6 oscillation, so the sampled maximum is within far less).
pub const POLY_LOG2_ERROR: f64 = 3.1e-5;
/// The fast variant's polynomial 2^f, f in [0, 1): largest relative error, measured
/// the same way as 3.46e-6, with the same margin.
pub const POLY_EXP2_ERROR: f64 = 3.8e-6;
/// f32 rounding of the polynomials' Horner steps (about ten operations on values
/// of magnitude at most 2): 16 u, relative.
const POLY_ROUNDING: f64 = 16.0 * U;

/// A closed interval of reals; unbounded as (−inf, +inf).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iv {
    pub lo: f64,
    pub hi: f64,
}

pub const UNBOUNDED: Iv = Iv {
    lo: f64::NEG_INFINITY,
    hi: f64::INFINITY,
};

/// f32 spacing at |x| (for subnormal magnitudes, the subnormal spacing).
pub fn ulp(x: f64) -> f64 {
    let a = x.abs();
    if a < MIN_NORMAL {
        return 2f64.powi(-149);
    }
    2f64.powi(a.log2().floor() as i32 - 23)
}

fn next_down(x: f64) -> f64 {
    let f = x as f32;
    if f64::from(f) <= x {
        return f.into();
    }
    let below = if f > 0.0 {
        f32::from_bits(f.to_bits() - 1)
    } else if f == 0.0 {
        -f32::from_bits(1)
    } else {
        f32::from_bits(f.to_bits() + 1)
    };
    below.into()
}

fn next_up(x: f64) -> f64 {
    -next_down(-x)
}

impl Iv {
    pub fn point(x: f64) -> Iv {
        Iv { lo: x, hi: x }
    }

    /// The hull of two values (an f32 constant and its f64 original).
    pub fn hull_of(a: f64, b: f64) -> Iv {
        Iv {
            lo: a.min(b),
            hi: a.max(b),
        }
    }

    pub fn hull(self, o: Iv) -> Iv {
        Iv {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    pub fn is_bounded(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Largest distance from `x` to the interval's ends.
    pub fn radius_about(self, x: f64) -> f64 {
        (x - self.lo).abs().max((self.hi - x).abs())
    }

    fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    fn map_monotone(self, f: impl Fn(f64) -> f64) -> Iv {
        let (a, b) = (f(self.lo), f(self.hi));
        Iv {
            lo: a.min(b),
            hi: a.max(b),
        }
    }
}

/// An operation's result interval `x` as returned in f32: correctly rounded when
/// `ulps` is 0, else widened by `ulps` ULP; overflow is unbounded and a result
/// touching the subnormal range may be flushed to 0.
fn f32_result(x: Iv, ulps: f64) -> Iv {
    if !x.is_bounded() || x.mag() > F32_MAX {
        return UNBOUNDED;
    }
    let mut r = if ulps == 0.0 {
        Iv {
            lo: next_down(x.lo),
            hi: next_up(x.hi),
        }
    } else {
        Iv {
            lo: next_down(x.lo - ulps * ulp(x.lo)),
            hi: next_up(x.hi + ulps * ulp(x.hi)),
        }
    };
    if r.lo < MIN_NORMAL && r.hi > -MIN_NORMAL && !(r.lo == 0.0 && r.hi == 0.0) {
        r = r.hull(Iv::point(0.0));
    }
    if r.mag() > F32_MAX {
        return UNBOUNDED;
    }
    r
}

fn abs_widen(x: Iv, e: f64) -> Iv {
    Iv {
        lo: x.lo - e,
        hi: x.hi + e,
    }
}

pub fn add(a: Iv, b: Iv) -> Iv {
    f32_result(
        Iv {
            lo: a.lo + b.lo,
            hi: a.hi + b.hi,
        },
        0.0,
    )
}

pub fn sub(a: Iv, b: Iv) -> Iv {
    f32_result(
        Iv {
            lo: a.lo - b.hi,
            hi: a.hi - b.lo,
        },
        0.0,
    )
}

fn exact_mul(a: Iv, b: Iv) -> Iv {
    if !a.is_bounded() || !b.is_bounded() {
        return UNBOUNDED;
    }
    let p = [a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi];
    Iv {
        lo: p.iter().copied().fold(f64::INFINITY, f64::min),
        hi: p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

pub fn mul(a: Iv, b: Iv) -> Iv {
    f32_result(exact_mul(a, b), 0.0)
}

pub fn div(a: Iv, b: Iv) -> Iv {
    let m = b.lo.abs().min(b.hi.abs());
    if (b.lo <= 0.0 && b.hi >= 0.0) || m < MIN_NORMAL || b.mag() > 2f64.powi(126) {
        return UNBOUNDED;
    }
    let inv = Iv {
        lo: 1.0 / b.hi,
        hi: 1.0 / b.lo,
    };
    f32_result(exact_mul(a, inv), 2.5)
}

pub fn inverse_sqrt(a: Iv) -> Iv {
    if a.lo < MIN_NORMAL || !a.is_bounded() {
        return UNBOUNDED;
    }
    f32_result(
        Iv {
            lo: 1.0 / a.hi.sqrt(),
            hi: 1.0 / a.lo.sqrt(),
        },
        2.0,
    )
}

/// sqrt, inherited from 1/inverseSqrt(x); 0 stays 0.
pub fn sqrt(a: Iv) -> Iv {
    if a.hi < 0.0 || !a.is_bounded() {
        return UNBOUNDED;
    }
    if a.hi == 0.0 {
        return Iv::point(0.0);
    }
    let lo = a.lo.max(0.0);
    let hi_part = div(
        Iv::point(1.0),
        inverse_sqrt(Iv {
            lo: lo.max(MIN_NORMAL),
            hi: a.hi,
        }),
    );
    if lo < MIN_NORMAL {
        return hi_part.hull(Iv::point(0.0));
    }
    hi_part
}

pub fn log2(a: Iv) -> Iv {
    if a.lo < MIN_NORMAL || !a.is_bounded() {
        return UNBOUNDED;
    }
    let exact = a.map_monotone(f64::log2);
    let mut r = f32_result(exact, 3.0);
    if a.lo < 2.0 && a.hi > 0.5 {
        r = r.hull(abs_widen(exact, 2f64.powi(-21)));
    }
    r
}

pub fn exp2(a: Iv) -> Iv {
    if !a.is_bounded() {
        return UNBOUNDED;
    }
    f32_result(a.map_monotone(f64::exp2), 3.0 + 2.0 * a.mag())
}

/// WGSL pow(x, e) for x > 0: exp2(e · log2 x) with each step's allowance.
pub fn pow(x: Iv, e: Iv) -> Iv {
    exp2(mul(e, log2(x)))
}

pub fn acos(a: Iv) -> Iv {
    let c = Iv {
        lo: a.lo.max(-1.0),
        hi: a.hi.min(1.0),
    };
    let exact = Iv {
        lo: c.hi.acos(),
        hi: c.lo.acos(),
    };
    f32_result(exact, 4096.0).hull(abs_widen(exact, 6.77e-5))
}

pub fn cos(a: Iv) -> Iv {
    // Only on [0, π] here (the cosine of an acos): monotone decreasing.
    let exact = Iv {
        lo: a.hi.cos(),
        hi: a.lo.cos(),
    };
    abs_widen(exact, 2f64.powi(-11))
}

pub fn clamp(a: Iv, lo: f64, hi: f64) -> Iv {
    Iv {
        lo: a.lo.clamp(lo, hi),
        hi: a.hi.clamp(lo, hi),
    }
}

pub fn max(a: Iv, b: f64) -> Iv {
    Iv {
        lo: a.lo.max(b),
        hi: a.hi.max(b),
    }
}

/// A comparison on intervals: certainly true, certainly false, or either.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tri {
    True,
    False,
    Either,
}

/// a <= b.
pub fn le(a: Iv, b: Iv) -> Tri {
    if a.hi <= b.lo {
        Tri::True
    } else if a.lo > b.hi {
        Tri::False
    } else {
        Tri::Either
    }
}

std::thread_local! {
    /// Set when a branch the rules cannot decide led to materially different values.
    static UNDECIDED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// The value of a branch: one side, or the hull of both when the condition is
/// unsure. Two sides that differ (neither holds the other's midpoint: lit or not,
/// rather than two forms of one formula) mark the point undecided.
fn branch<T: Hull>(c: Tri, yes: impl FnOnce() -> T, no: impl FnOnce() -> T) -> T {
    match c {
        Tri::True => yes(),
        Tri::False => no(),
        Tri::Either => {
            let (a, b) = (yes(), no());
            if a.differs(&b) {
                UNDECIDED.with(|u| u.set(true));
            }
            a.hull_with(b)
        }
    }
}

pub trait Hull {
    fn hull_with(self, o: Self) -> Self;
    fn differs(&self, o: &Self) -> bool;
}

impl Hull for Iv {
    fn hull_with(self, o: Iv) -> Iv {
        self.hull(o)
    }

    fn differs(&self, o: &Iv) -> bool {
        let mid = |x: &Iv| 0.5 * (x.lo + x.hi);
        self.is_bounded() && o.is_bounded() && !self.contains(mid(o)) && !o.contains(mid(self))
    }
}

impl Hull for V3 {
    fn hull_with(self, o: V3) -> V3 {
        V3([0, 1, 2].map(|i| self.0[i].hull(o.0[i])))
    }

    fn differs(&self, o: &V3) -> bool {
        (0..3).any(|i| self.0[i].differs(&o.0[i]))
    }
}

impl Hull for (V3, Iv) {
    fn hull_with(self, o: (V3, Iv)) -> (V3, Iv) {
        (self.0.hull_with(o.0), self.1.hull(o.1))
    }

    fn differs(&self, o: &(V3, Iv)) -> bool {
        self.0.differs(&o.0) || self.1.differs(&o.1)
    }
}

/// A vector of intervals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V3(pub [Iv; 3]);

impl V3 {
    pub fn exact(v: [f32; 3]) -> V3 {
        V3(v.map(|c| Iv::point(c.into())))
    }

    /// The hull of an f32 vector and its f64 original.
    pub fn hull_of(f: [f32; 4], x: DVec3) -> V3 {
        V3([
            Iv::hull_of(f[0].into(), x.x),
            Iv::hull_of(f[1].into(), x.y),
            Iv::hull_of(f[2].into(), x.z),
        ])
    }

    pub const ZERO: V3 = V3([Iv { lo: 0.0, hi: 0.0 }; 3]);

    fn zip(self, o: V3, f: impl Fn(Iv, Iv) -> Iv) -> V3 {
        V3([0, 1, 2].map(|i| f(self.0[i], o.0[i])))
    }

    fn map(self, f: impl Fn(Iv) -> Iv) -> V3 {
        V3(self.0.map(f))
    }

    fn is_zero(self) -> bool {
        self.0.iter().all(|c| c.lo == 0.0 && c.hi == 0.0)
    }
}

/// A dot product in any order, fused or not: the exact interval widened by
/// γ_3 Σ|a_i b_i|.
pub fn dot(a: V3, b: V3) -> Iv {
    lincomb(&[0, 1, 2].map(|i| (a.0[i], b.0[i])), None)
}

/// Σ a_i·b_i (+ c) in f32, any order, fused or not: the exact sum widened by
/// γ_n Σ|terms| (the `dot` rule, for the model matrix's column sums).
fn lincomb(pairs: &[(Iv, Iv)], c: Option<Iv>) -> Iv {
    let mut p: Vec<Iv> = pairs.iter().map(|&(a, b)| exact_mul(a, b)).collect();
    p.extend(c);
    if p.iter().any(|x| !x.is_bounded()) {
        return UNBOUNDED;
    }
    let exact = Iv {
        lo: p.iter().map(|x| x.lo).sum(),
        hi: p.iter().map(|x| x.hi).sum(),
    };
    let magnitude: f64 = p.iter().map(|x| x.mag()).sum();
    if magnitude > F32_MAX {
        return UNBOUNDED;
    }
    f32_result(abs_widen(exact, higham_gamma(p.len()) * magnitude), 0.0)
}

/// The model matrix as intervals: its f32 columns, and the normal matrix as the
/// hull of its f32 and f64 values.
#[derive(Debug, Clone, Copy)]
pub struct ModelIv {
    pub columns: [V3; 4],
    pub normal: [V3; 3],
}

impl ModelIv {
    fn apply(cols: &[V3], v: V3, translation: Option<V3>) -> V3 {
        V3([0, 1, 2].map(|c| {
            let pairs: Vec<(Iv, Iv)> = (0..3).map(|j| (cols[j].0[c], v.0[j])).collect();
            lincomb(&pairs, translation.map(|t| t.0[c]))
        }))
    }

    /// `model_point`.
    pub fn point(&self, p: V3) -> V3 {
        ModelIv::apply(&self.columns[..3], p, Some(self.columns[3]))
    }

    /// `model_normal`.
    pub fn normal(&self, n: V3) -> V3 {
        ModelIv::apply(&self.normal, n, None)
    }
}

/// γ_n = n u / (1 − n u).
pub fn higham_gamma(n: usize) -> f64 {
    let nu = n as f64 * U;
    nu / (1.0 - nu)
}

fn scale(a: Iv, v: V3) -> V3 {
    v.map(|c| mul(a, c))
}

/// Largest component magnitude's power-of-two exponent (frexp), for exact scaling.
fn scale_exponent(x: V3) -> i32 {
    let m = x.0.iter().map(|c| c.mag()).fold(0.0, f64::max);
    if m == 0.0 {
        0
    } else {
        m.log2().floor() as i32 + 1
    }
}

// ---- the formulas, as in cpu.rs ----

/// `safe_normalize`: scaled by a power of two (exact), then x · inverseSqrt(x·x).
pub fn safe_normalize(x: V3) -> V3 {
    if x.is_zero() {
        return V3::ZERO;
    }
    let s = 2f64.powi(-scale_exponent(x));
    let u = x.map(|c| Iv {
        lo: c.lo * s,
        hi: c.hi * s,
    });
    let may_be_zero = x.0.iter().all(|c| c.lo <= 0.0 && c.hi >= 0.0);
    let n = scale(inverse_sqrt(dot(u, u)), u);
    if may_be_zero {
        return n.hull_with(V3::ZERO);
    }
    n
}

pub fn unit(numerics: Numerics, x: V3) -> V3 {
    match numerics {
        Numerics::Fast => {
            if x.is_zero() {
                return V3::ZERO;
            }
            fast_inverse_length(dot(x, x)).map_or(V3([UNBOUNDED; 3]), |inv| scale(inv, x))
        }
        Numerics::Lecture => {
            if x.is_zero() {
                return V3::ZERO;
            }
            let len = sqrt(dot(x, x));
            branch(
                le(len, Iv::point(0.0)),
                || V3::ZERO,
                || x.map(|c| div(c, len)),
            )
        }
        _ => safe_normalize(x),
    }
}

/// The fast variant's inverseSqrt(max(len², 2^-126)), or `None` where the floor
/// may apply: below it the formula is no longer the model's (it claims nothing there).
fn fast_inverse_length(len2: Iv) -> Option<Iv> {
    (len2.lo >= MIN_NORMAL).then(|| inverse_sqrt(max(len2, MIN_NORMAL)))
}

/// `pow0` (and, for the fast variant's gamma, `poly_pow` via `poly`).
pub fn pow0(numerics: Numerics, x: Iv, e: f64, poly: bool) -> Iv {
    if e == 0.0 {
        return Iv::point(1.0);
    }
    if poly {
        return poly_pow(x, e);
    }
    // Every exponent here is > 0 (shininess, spot exponent, gamma): for subnormal x
    // (kept, or flushed and then caught by the x <= 0 test) x^e is in [0, 2^(-126 e)].
    let tiny = Iv {
        lo: 0.0,
        hi: next_up(MIN_NORMAL.powf(e.max(0.0))),
    };
    let e = Iv::point(e);
    let positive = |x: Iv| {
        if x.hi < MIN_NORMAL {
            return tiny;
        }
        let normal = Iv {
            lo: x.lo.max(MIN_NORMAL),
            hi: x.hi,
        };
        let r = if numerics == Numerics::Fast {
            exp2(mul(e, log2(normal)))
        } else {
            pow(normal, e)
        };
        if x.lo < MIN_NORMAL {
            r.hull(tiny)
        } else {
            r
        }
    };
    branch(le(x, Iv::point(0.0)), || Iv::point(0.0), || positive(x))
}

/// The fast variant's polynomial pow (e > 0, as every gamma exponent is): 0 below
/// the smallest normal, else exp2 and log2 within their fitted errors.
fn poly_pow(x: Iv, e: f64) -> Iv {
    if e < 0.0 {
        return UNBOUNDED;
    }
    // Below 2^-126: 0, where the model's x^e is at most 2^(-126 e).
    let tiny = (x.lo < MIN_NORMAL).then(|| Iv {
        lo: 0.0,
        hi: MIN_NORMAL.powf(e),
    });
    if x.hi < MIN_NORMAL {
        return tiny.unwrap_or(Iv::point(0.0));
    }
    let x = Iv {
        lo: x.lo.max(MIN_NORMAL),
        hi: x.hi,
    };
    let e = Iv::point(e);
    let l = x.map_monotone(f64::log2);
    let l = abs_widen(l, POLY_LOG2_ERROR + POLY_ROUNDING * l.mag().max(1.0));
    let y = mul(e, l);
    let y = clamp(y, -149.0, 128.0);
    if y.hi >= 128.0 {
        return UNBOUNDED;
    }
    let r = y.map_monotone(f64::exp2);
    let rel = POLY_EXP2_ERROR + POLY_ROUNDING;
    let r = Iv {
        lo: r.lo * (1.0 - rel),
        hi: r.hi * (1.0 + rel),
    };
    let r = f32_result(r, 0.0);
    match tiny {
        Some(t) => r.hull(t),
        None => r,
    }
}

/// `attenuation` (precise: factored by the lowest and highest powers).
fn attenuation_precise(k: [Iv; 3], orders: [u32; 2], d: Iv, r: Iv) -> Iv {
    let near = || {
        let den = match orders[0] {
            0 => add(k[0], mul(d, add(k[1], mul(k[2], d)))),
            1 => add(k[1], mul(d, k[2])),
            _ => k[2],
        };
        div(power(r, orders[0]), den)
    };
    let far = || {
        let den = match orders[1] {
            2 => add(k[2], mul(r, add(k[1], mul(r, k[0])))),
            1 => add(k[1], mul(r, k[0])),
            _ => k[0],
        };
        div(power(r, orders[1]), den)
    };
    branch(le(d, Iv::point(1.0)), near, far)
}

fn power(x: Iv, n: u32) -> Iv {
    match n {
        0 => Iv::point(1.0),
        1 => x,
        _ => mul(x, x),
    }
}

/// `polynomial_attenuation`: the variant's formula.
fn polynomial_attenuation(numerics: Numerics, light: &BoundLight, d: Iv, r: Iv) -> Iv {
    let k = [
        light.attenuation[0],
        light.attenuation[1],
        light.attenuation[2],
    ];
    let one = Iv::point(1.0);
    match numerics {
        Numerics::Lecture => div(one, add(add(k[0], mul(k[1], d)), mul(mul(k[2], d), d))),
        Numerics::Fast => div(one, add(k[0], mul(d, add(k[1], mul(k[2], d))))),
        _ => attenuation_precise(k, light.orders, d, r),
    }
}

/// `windowed_attenuation`: clamp(1 − (d·k0)⁴, 0, 1)^k3 · min(r^k1, k2).
fn windowed_attenuation(numerics: Numerics, light: &BoundLight, d: Iv, r: Iv) -> Iv {
    let k = light.attenuation;
    let window = |s: Iv| {
        let s2 = mul(s, s);
        let w = clamp(sub(Iv::point(1.0), mul(s2, s2)), 0.0, 1.0);
        if light.window_power == 2 {
            mul(w, w)
        } else {
            w
        }
    };
    let s = mul(d, k[0]);
    // From s >= 2 on, s⁴ >= 16 in any rounding: the window is 0 (in f32 the
    // product may overflow to inf first, which clamps to 0 as well).
    let w = if s.lo >= 2.0 {
        Iv::point(0.0)
    } else if s.hi > 2.0 {
        window(Iv { lo: s.lo, hi: 2.0 }).hull(Iv::point(0.0))
    } else {
        window(s)
    };
    let f = if light.decay == 2.0 {
        let exact = exact_mul(r, r);
        if exact.hi > F32_MAX {
            // r·r may overflow to inf, which min() then caps at k2.
            let lo = if exact.lo > F32_MAX {
                f64::INFINITY
            } else {
                next_down(exact.lo)
            };
            Iv {
                lo,
                hi: f64::INFINITY,
            }
        } else {
            mul(r, r)
        }
    } else {
        pow0(numerics, r, light.decay, false)
    };
    // min() is exact.
    let capped = Iv {
        lo: f.lo.min(k[2].lo),
        hi: f.hi.min(k[2].hi),
    };
    mul(w, capped)
}

/// `falloff`: the light's model.
fn falloff(numerics: Numerics, light: &BoundLight, d: Iv, r: Iv) -> Iv {
    if light.model == ATTENUATION_WINDOWED {
        windowed_attenuation(numerics, light, d, r)
    } else {
        polynomial_attenuation(numerics, light, d, r)
    }
}

/// `incidence`: (unit vector toward the light, attenuation).
pub fn incidence(numerics: Numerics, light: &BoundLight, p: V3, attenuate: bool) -> (V3, Iv) {
    let w = light.position.zip(p, sub);
    if w.is_zero() {
        return (V3::ZERO, Iv::point(0.0));
    }
    let one = Iv::point(1.0);
    match numerics {
        Numerics::Lecture => {
            let d = sqrt(dot(w, w));
            let lit = || {
                let att = if attenuate {
                    falloff(numerics, light, d, div(one, d))
                } else {
                    one
                };
                (w.map(|c| div(c, d)), att)
            };
            branch(le(d, Iv::point(0.0)), || (V3::ZERO, Iv::point(0.0)), lit)
        }
        Numerics::Fast => {
            let d2 = dot(w, w);
            let Some(inv) = fast_inverse_length(d2) else {
                return (V3([UNBOUNDED; 3]), UNBOUNDED);
            };
            let att = if attenuate {
                falloff(numerics, light, mul(d2, inv), inv)
            } else {
                one
            };
            (scale(inv, w), att)
        }
        _ => {
            // Scaled by a power of two (exact): the same rounding as either path.
            let e = scale_exponent(w);
            let s = 2f64.powi(-e);
            let u = w.map(|c| Iv {
                lo: c.lo * s,
                hi: c.hi * s,
            });
            let len2 = dot(u, u);
            let inv = inverse_sqrt(len2);
            let att = if attenuate {
                let d = mul(len2, inv);
                let d = Iv {
                    lo: d.lo / s,
                    hi: d.hi / s,
                };
                let r = Iv {
                    lo: inv.lo * s,
                    hi: inv.hi * s,
                };
                if d.hi > F32_MAX || r.lo < MIN_NORMAL && r.hi > 0.0 && d.lo > 1.0 {
                    // r underflowing only happens beyond 2^126, where the far form
                    // still gives 0 within the flush allowance.
                    falloff(numerics, light, d, Iv { lo: 0.0, ..r })
                } else {
                    falloff(numerics, light, d, r)
                }
            } else {
                one
            };
            (scale(inv, u), att)
        }
    }
}

/// A light's constants as intervals: the hull of the packed f32 values and their
/// f64 originals.
#[derive(Debug, Clone, Copy)]
pub struct BoundLight {
    pub kind: u32,
    /// `CONE_*`.
    pub profile: u32,
    /// `ATTENUATION_*`.
    pub model: u32,
    pub orders: [u32; 2],
    /// Windowed: the window's power and the decay (exact f32 values).
    pub window_power: u32,
    pub decay: f64,
    pub position: V3,
    pub outer_deg: f64,
    pub direction: V3,
    pub radiance: V3,
    pub attenuation: [Iv; 4],
    pub cos_outer: Iv,
    pub inv_width: Iv,
    pub exponent: f64,
}

impl BoundLight {
    fn new(packed: &LightData, exact: &ExactLight) -> BoundLight {
        BoundLight {
            kind: packed.kind[0],
            profile: packed.kind[1],
            model: packed.kind[2],
            orders: crate::kernel::pack::unpack_orders(packed.kind[3]),
            window_power: packed.attenuation[3] as u32,
            decay: packed.attenuation[1].into(),
            position: V3::hull_of(packed.position, exact.position),
            outer_deg: packed.position[3].into(),
            direction: V3::hull_of(packed.direction, exact.direction),
            radiance: V3::hull_of(packed.radiance, exact.radiance),
            // Polynomial coefficients are the file's f32 values; the windowed
            // constants (1/range, 1/floor) were computed in f64 and rounded.
            attenuation: [0, 1, 2, 3]
                .map(|i| Iv::hull_of(packed.attenuation[i].into(), exact.attenuation[i])),
            cos_outer: Iv::hull_of(packed.cone[0].into(), exact.cone[0]),
            inv_width: Iv::hull_of(packed.cone[1].into(), exact.cone[1]),
            exponent: packed.cone[2].into(),
        }
    }
}

fn edge_t(light: &BoundLight, cos_t: Iv) -> Iv {
    clamp(mul(sub(cos_t, light.cos_outer), light.inv_width), 0.0, 1.0)
}

fn smooth_cone(light: &BoundLight, cos_t: Iv) -> Iv {
    let t = edge_t(light, cos_t);
    mul(mul(t, t), sub(Iv::point(3.0), mul(Iv::point(2.0), t)))
}

/// `edge_cone`: smoothstep, linear or squared.
fn edge_cone(light: &BoundLight, cos_t: Iv) -> Iv {
    match light.profile {
        CONE_LINEAR => edge_t(light, cos_t),
        CONE_SQUARED => {
            let t = edge_t(light, cos_t);
            mul(t, t)
        }
        _ => smooth_cone(light, cos_t),
    }
}

fn spot_factor(numerics: Numerics, light: &BoundLight, cos_t: Iv) -> Iv {
    let mut f = if numerics == Numerics::Lecture {
        let angle = mul(acos(clamp(cos_t, -1.0, 1.0)), Iv::point(57.295_78));
        // degrees: the f32 constant differs from 180/π by 0.5 ULP at most.
        let angle = f32_result(angle, 0.5);
        if light.profile != CONE_HARD {
            let radians = f32_result(mul(angle, Iv::point(0.017_453_292)), 0.5);
            edge_cone(light, cos(radians))
        } else {
            branch(
                le(angle, Iv::point(light.outer_deg)),
                || Iv::point(1.0),
                || Iv::point(0.0),
            )
        }
    } else if light.profile != CONE_HARD {
        edge_cone(light, cos_t)
    } else {
        branch(
            le(light.cos_outer, cos_t),
            || Iv::point(1.0),
            || Iv::point(0.0),
        )
    };
    if light.exponent != 0.0 {
        f = mul(f, pow0(numerics, max(cos_t, 0.0), light.exponent, false));
    }
    f
}

/// The scene as intervals.
#[derive(Debug, Clone)]
pub struct BoundScene {
    pub camera: V3,
    pub base: V3,
    pub diffuse: V3,
    pub specular: V3,
    pub shininess: f64,
    pub blinn: bool,
    pub gamma_mode: u32,
    pub gamma: [f64; 2],
    /// The exposure's factor, applied (one f32 rounding) before the transfer.
    pub exposure: f64,
    pub lights: Vec<BoundLight>,
    /// Any light has a non-trivial attenuation (else the kernels skip it).
    pub attenuation: bool,
    pub specular_on: bool,
    /// The per-vertex transform, with a model matrix.
    pub model: Option<ModelIv>,
}

impl BoundScene {
    pub fn new(packed: &PackedScene) -> BoundScene {
        let s = &packed.params;
        let xyz = |v: [f32; 4]| V3::exact([v[0], v[1], v[2]]);
        BoundScene {
            camera: xyz(s.camera),
            base: V3::hull_of(s.base, packed.exact_base),
            diffuse: xyz(s.diffuse),
            specular: xyz(s.specular),
            shininess: s.specular[3].into(),
            blinn: s.modes[0] == SPECULAR_BLINN,
            gamma_mode: s.modes[1],
            gamma: [s.gamma[0].into(), s.gamma[1].into()],
            exposure: s.gamma[3].into(),
            lights: packed
                .lights
                .iter()
                .zip(&packed.exact_lights)
                .map(|(l, e)| BoundLight::new(l, e))
                .collect(),
            attenuation: packed.features.attenuation_model() != ATTENUATION_SKIP,
            specular_on: packed.features.specular,
            model: packed.exact_normal_matrix.map(|n| ModelIv {
                columns: [s.model_x, s.model_y, s.model_z, s.model_w].map(xyz),
                normal: [
                    V3::hull_of(s.normal_x, n.x_axis),
                    V3::hull_of(s.normal_y, n.y_axis),
                    V3::hull_of(s.normal_z, n.z_axis),
                ],
            }),
        }
    }
}

fn surface_response(numerics: Numerics, s: &BoundScene, n: V3, l: V3, v: V3) -> V3 {
    let ndl = dot(n, l);
    let lit = || {
        let mut r = scale(ndl, s.diffuse);
        if s.specular_on {
            let x = if s.blinn {
                dot(n, unit(numerics, l.zip(v, add)))
            } else {
                // reflect(-l, n) = -l - 2 dot(n, -l) n
                let neg_l = l.map(|c| Iv {
                    lo: -c.hi,
                    hi: -c.lo,
                });
                let k = mul(Iv::point(2.0), dot(n, neg_l));
                let refl = neg_l.zip(scale(k, n), sub);
                dot(refl, v)
            };
            let spec = pow0(numerics, max(x, 0.0), s.shininess, false);
            r = r.zip(scale(spec, s.specular), add);
        }
        r
    };
    branch(le(ndl, Iv::point(0.0)), || V3::ZERO, lit)
}

/// f · radiance · response, 0 where radiance · response may be 0 is kept as 0.
fn attenuated(f: Iv, radiance: V3, response: V3) -> V3 {
    V3([0, 1, 2].map(|i| {
        let rr = exact_mul(radiance.0[i], response.0[i]);
        let zero = rr.lo <= 0.0;
        let full = mul(mul(f, radiance.0[i]), response.0[i]);
        if rr.hi <= 0.0 {
            Iv::point(0.0)
        } else if zero {
            full.hull(Iv::point(0.0))
        } else {
            full
        }
    }))
}

fn contribution(numerics: Numerics, s: &BoundScene, light: &BoundLight, p: V3, n: V3, v: V3) -> V3 {
    match light.kind {
        LIGHT_DIRECTIONAL => {
            let r = surface_response(numerics, s, n, light.direction, v);
            light.radiance.zip(r, mul)
        }
        LIGHT_POINT => {
            let (l, att) = incidence(numerics, light, p, s.attenuation);
            attenuated(att, light.radiance, surface_response(numerics, s, n, l, v))
        }
        _ => {
            let (l, att) = incidence(numerics, light, p, s.attenuation);
            let neg_l = l.map(|c| Iv {
                lo: -c.hi,
                hi: -c.lo,
            });
            let f = mul(
                att,
                spot_factor(numerics, light, dot(neg_l, light.direction)),
            );
            attenuated(f, light.radiance, surface_response(numerics, s, n, l, v))
        }
    }
}

fn gamma_pow(numerics: Numerics, x: Iv, g: f64) -> Iv {
    pow0(numerics, x, g, numerics == Numerics::Fast)
}

fn apply_gamma(numerics: Numerics, s: &BoundScene, linear: V3) -> V3 {
    // x * 1 is exact: without an exposure the bound is the linear one.
    let c = if s.exposure == 1.0 {
        linear
    } else {
        scale(Iv::point(s.exposure), linear)
    };
    match s.gamma_mode {
        GAMMA_POWER => {
            let [g, a] = s.gamma;
            if g == 1.0 {
                return scale(Iv::point(a), c);
            }
            scale(Iv::point(a), c.map(|x| gamma_pow(numerics, x, g)))
        }
        GAMMA_SRGB => c.map(|x| {
            let x = clamp(x, 0.0, 1.0);
            branch(
                le(x, Iv::point(0.0031308)),
                || mul(Iv::point(12.92), x),
                || {
                    let p = gamma_pow(numerics, x, f64::from(1.0f32 / 2.4));
                    sub(mul(Iv::point(1.055), p), Iv::point(0.055))
                },
            )
        }),
        _ => c,
    }
}

/// One point's bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointBound {
    pub channels: [Iv; 3],
    /// A branch the rules cannot decide (a hard cone's edge, n·l at 0, a flushed
    /// subnormal) gives values far apart: the bound is the hull of both outcomes.
    pub undecided: bool,
}

/// The interval every conforming evaluation of the variant's formulas (and the f64
/// model) lies in, for one point.
pub fn shade_point(numerics: Numerics, s: &BoundScene, p: [f32; 3], n_raw: [f32; 3]) -> PointBound {
    UNDECIDED.with(|u| u.set(false));
    let channels = shade_point_channels(numerics, s, p, n_raw);
    PointBound {
        channels,
        undecided: UNDECIDED.with(|u| u.get()),
    }
}

fn shade_point_channels(
    numerics: Numerics,
    s: &BoundScene,
    p: [f32; 3],
    n_raw: [f32; 3],
) -> [Iv; 3] {
    with_flushed_inputs(p, n_raw, |p, n_raw| {
        shade_exact_inputs(numerics, s, p, n_raw)
    })
}

/// `once` on the inputs, hulled with `once` on them flushed where a subnormal
/// input may be flushed to zero (marking the point undecided when the two differ).
fn with_flushed_inputs(
    p: [f32; 3],
    n_raw: [f32; 3],
    once: impl Fn([f32; 3], [f32; 3]) -> V3,
) -> [Iv; 3] {
    let flushed = |v: [f32; 3]| v.map(|c| if c.abs() < f32::MIN_POSITIVE { 0.0 } else { c });
    let r = once(p, n_raw);
    if flushed(p) != p || flushed(n_raw) != n_raw {
        let f = once(flushed(p), flushed(n_raw));
        if r.differs(&f) {
            UNDECIDED.with(|u| u.set(true));
        }
        return r.hull_with(f).0;
    }
    r.0
}

/// The bound of a vertex: as [`shade_point`], after the model matrix (when the
/// scene has one) moved it and its normal to world space.
pub fn shade_vertex(
    numerics: Numerics,
    s: &BoundScene,
    p: [f32; 3],
    n_raw: [f32; 3],
) -> PointBound {
    let Some(model) = &s.model else {
        return shade_point(numerics, s, p, n_raw);
    };
    UNDECIDED.with(|u| u.set(false));
    let channels = with_flushed_inputs(p, n_raw, |p, n| {
        let n_in = normal_input(numerics, n);
        shade_inputs(numerics, s, model.point(V3::exact(p)), model.normal(n_in))
    });
    PointBound {
        channels,
        undecided: UNDECIDED.with(|u| u.get()),
    }
}

fn normal_input(numerics: Numerics, n_raw: [f32; 3]) -> V3 {
    if numerics.f16_vertex_normals() {
        // Stored as f16: the hull of the f32 normal the model uses and its rounding.
        V3(n_raw.map(|c| Iv::hull_of(c.into(), half::f16::from_f32(c).to_f64())))
    } else {
        V3::exact(n_raw)
    }
}

fn shade_exact_inputs(numerics: Numerics, s: &BoundScene, p: [f32; 3], n_raw: [f32; 3]) -> V3 {
    shade_inputs(numerics, s, V3::exact(p), normal_input(numerics, n_raw))
}

fn shade_inputs(numerics: Numerics, s: &BoundScene, p: V3, n_in: V3) -> V3 {
    let n = unit(numerics, n_in);
    let v = unit(numerics, s.camera.zip(p, sub));
    let terms: Vec<V3> = s
        .lights
        .iter()
        .map(|light| contribution(numerics, s, light, p, n, v))
        .collect();

    // Any order (reassociation is allowed): the exact sum widened by γ_n Σ|terms|.
    let n_terms = terms.len() + 1;
    let color = V3([0, 1, 2].map(|c| {
        let mut exact = s.base.0[c];
        let mut magnitude = s.base.0[c].mag();
        for t in &terms {
            let x = t.0[c];
            if !x.is_bounded() {
                return UNBOUNDED;
            }
            exact = Iv {
                lo: exact.lo + x.lo,
                hi: exact.hi + x.hi,
            };
            magnitude += x.mag();
        }
        if terms.is_empty() {
            return exact;
        }
        f32_result(abs_widen(exact, higham_gamma(n_terms) * magnitude), 0.0)
    }));
    apply_gamma(numerics, s, color)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_keeps_exact_values_exact_and_widens_others() {
        assert_eq!(add(Iv::point(1.0), Iv::point(2.0)), Iv::point(3.0));
        let third = div(Iv::point(1.0), Iv::point(3.0));
        // 2.5 ULP each side plus the rounding to f32 of each end: 7 ULP of 2^-25.
        assert!(third.contains(1.0 / 3.0) && third.hi - third.lo <= 7.0 * 2f64.powi(-25));
        assert!(third.hi - third.lo >= 5.0 * 2f64.powi(-25));
        assert!(!div(Iv::point(1.0), Iv { lo: -1.0, hi: 1.0 }).is_bounded());
        // Overflow has no bound.
        assert!(!mul(Iv::point(1e30), Iv::point(1e30)).is_bounded());
        // A subnormal result may be flushed.
        assert!(mul(Iv::point(1e-20), Iv::point(1e-20)).contains(0.0));
    }

    #[test]
    fn pow_bound_grows_with_the_exponent() {
        let w = |e: f64| {
            let r = pow(Iv::point(0.99), Iv::point(e));
            (r.hi - r.lo) / 0.99f64.powf(e)
        };
        assert!(w(256.0) > 10.0 * w(2.0), "{} vs {}", w(256.0), w(2.0));
        // numerics.md: pow(0.99, 256) allows about 8.6e-5 relative.
        assert!((5e-5..2e-4).contains(&(w(256.0) / 2.0)), "{}", w(256.0));
    }
}
