//! `validate --wgsl-builtins`: every WGSL builtin the kernels use, evaluated on
//! the device from buffers (so nothing folds at shader creation), against f64,
//! with the WGSL specification's allowance for each (its "Floating Point
//! Accuracy" section; ../shared/reference/numerics.md has the table).
//!
//! Each sample's error and allowance are absolute values; the table gives the
//! error in ULP of the f32 result too. Where the specification's bound is
//! "inherited" from a formula, the allowance here is a first-order estimate of
//! that formula's bound, stated in [`Builtin::allowance`]. Samples whose exact
//! value is not finite, or not specified (pow of x ≤ 0), are not judged; a
//! subnormal input or result may be flushed to zero (the specification allows
//! it), so such a sample's error is the smaller of the two, and a sample whose
//! flushed input has no finite value is not judged.

use serde::Serialize;

use crate::error::Result;
use crate::gpu::Gpu;
use crate::study::provenance::Provenance;

/// f32's spacing at |x| (2^-149 below the normal range).
pub fn ulp(x: f64) -> f64 {
    let a = x.abs();
    if a < f64::from(f32::MIN_POSITIVE) {
        return 2f64.powi(-149);
    }
    2f64.powi(a.log2().floor() as i32 - 23)
}

fn flushed(v: f32) -> f32 {
    if v != 0.0 && v.abs() < f32::MIN_POSITIVE {
        0.0
    } else {
        v
    }
}

/// One builtin: its shader code, inputs, f64 value and allowance.
pub struct Builtin {
    pub name: &'static str,
    pub code: u32,
    /// The specification's bound, in its words (and this estimate's, where inherited).
    pub allowance: &'static str,
    /// How many output components are compared (normalize: 3).
    pub components: usize,
    inputs: fn(&mut Lcg) -> [f32; 4],
    exact: fn([f64; 4], usize) -> f64,
    /// The absolute allowance for a sample with exact value `e`, `None` where
    /// the specification leaves the result unspecified.
    allowed: fn([f64; 4], f64) -> Option<f64>,
}

/// A small deterministic generator (the inputs are the same on every run).
pub struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f32 {
        (lo + (hi - lo) * self.unit()) as f32
    }
    /// log-uniform in [lo, hi] (both > 0).
    fn log(&mut self, lo: f64, hi: f64) -> f32 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp() as f32
    }
}

const U: f64 = 1.0 / 16_777_216.0; // 2^-24

fn log2_error(x: f64) -> f64 {
    if (0.5..=2.0).contains(&x) {
        2f64.powi(-21)
    } else {
        3.0 * ulp(x.log2())
    }
}

fn length3(a: [f64; 4]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// The builtins, in the order the table lists them.
pub fn builtins() -> Vec<Builtin> {
    [
        power_builtins(),
        angle_builtins(),
        vector_builtins(),
        exact_builtins(),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// The powers and roots: pow, exp2, log2, inverseSqrt, sqrt.
fn power_builtins() -> Vec<Builtin> {
    vec![
        Builtin {
            name: "pow",
            code: 0,
            allowance: "inherited from exp2(y·log2(x)): (3 + 2|y·log2 x|) ULP plus |y|·ln2·|pow| times log2's error",
            components: 1,
            inputs: |g| [g.log(1e-6, 1e3), g.range(0.0, 256.0), 0.0, 0.0],
            exact: |a, _| a[0].powf(a[1]),
            allowed: |a, e| {
                (a[0] > 0.0).then(|| {
                    let t = a[1] * a[0].log2();
                    (3.0 + 2.0 * t.abs()) * ulp(e) + e.abs() * std::f64::consts::LN_2 * a[1].abs() * log2_error(a[0])
                })
            },
        },
        Builtin {
            name: "exp2",
            code: 1,
            allowance: "3 + 2|x| ULP",
            components: 1,
            inputs: |g| [g.range(-126.0, 127.0), 0.0, 0.0, 0.0],
            exact: |a, _| a[0].exp2(),
            allowed: |a, e| Some((3.0 + 2.0 * a[0].abs()) * ulp(e)),
        },
        Builtin {
            name: "log2",
            code: 2,
            allowance: "absolute 2^-21 for x in [0.5, 2], 3 ULP elsewhere",
            components: 1,
            inputs: |g| [g.log(1e-37, 3e38), 0.0, 0.0, 0.0],
            exact: |a, _| a[0].log2(),
            allowed: |a, _| (a[0] > 0.0).then(|| log2_error(a[0])),
        },
        Builtin {
            name: "inverseSqrt",
            code: 3,
            allowance: "2 ULP",
            components: 1,
            inputs: |g| [g.log(1e-37, 3e38), 0.0, 0.0, 0.0],
            exact: |a, _| 1.0 / a[0].sqrt(),
            allowed: |a, e| (a[0] > 0.0).then(|| 2.0 * ulp(e)),
        },
        Builtin {
            name: "sqrt",
            code: 4,
            allowance: "inherited from 1/inverseSqrt(x): 2 + 2.5 ULP",
            components: 1,
            inputs: |g| [g.log(1e-37, 3e38), 0.0, 0.0, 0.0],
            exact: |a, _| a[0].sqrt(),
            allowed: |_, e| Some(4.5 * ulp(e)),
        },
    ]
}

/// The cone's angles: acos, cos.
fn angle_builtins() -> Vec<Builtin> {
    vec![
        Builtin {
            name: "acos",
            code: 5,
            allowance: "the worse of absolute 6.77e-5 and 4096 ULP (inherited from atan2)",
            components: 1,
            inputs: |g| [g.range(-1.0, 1.0), 0.0, 0.0, 0.0],
            exact: |a, _| a[0].acos(),
            allowed: |_, e| Some(6.77e-5f64.max(4096.0 * ulp(e))),
        },
        Builtin {
            name: "cos",
            code: 6,
            allowance: "absolute 2^-11 on [-π, π]",
            components: 1,
            inputs: |g| {
                [
                    g.range(-std::f64::consts::PI, std::f64::consts::PI),
                    0.0,
                    0.0,
                    0.0,
                ]
            },
            exact: |a, _| a[0].cos(),
            allowed: |a, _| (a[0].abs() <= std::f64::consts::PI).then_some(2f64.powi(-11)),
        },
    ]
}

/// The vector and edge functions: normalize, length, smoothstep.
fn vector_builtins() -> Vec<Builtin> {
    vec![
        Builtin {
            name: "normalize",
            code: 7,
            allowance: "inherited from x/length(x): absolute 10·2^-24 per component (first order)",
            components: 3,
            inputs: |g| {
                let s = g.log(1e-18, 1e18);
                [
                    g.range(-1.0, 1.0) * s,
                    g.range(-1.0, 1.0) * s,
                    g.range(-1.0, 1.0) * s,
                    0.0,
                ]
            },
            exact: |a, c| a[c] / length3(a),
            allowed: |_, _| Some(10.0 * U),
        },
        Builtin {
            name: "length",
            code: 8,
            allowance: "inherited from sqrt(dot(x, x)): 7 ULP (first order)",
            components: 1,
            inputs: |g| {
                let s = g.log(1e-18, 1e18);
                [
                    g.range(-1.0, 1.0) * s,
                    g.range(-1.0, 1.0) * s,
                    g.range(-1.0, 1.0) * s,
                    0.0,
                ]
            },
            exact: |a, _| length3(a),
            allowed: |_, e| Some(7.0 * ulp(e)),
        },
        Builtin {
            name: "smoothstep",
            code: 9,
            allowance: "inherited from t·t·(3 − 2t): absolute 16·2^-24 (first order)",
            components: 1,
            inputs: |g| {
                let e0 = g.range(-1.0, 1.0);
                let e1 = e0 + g.log(1e-3, 2.0);
                let x = g.range(f64::from(e0) - 0.2, f64::from(e1) + 0.2);
                [e0, e1, x, 0.0]
            },
            exact: |a, _| {
                let t = ((a[2] - a[0]) / (a[1] - a[0])).clamp(0.0, 1.0);
                t * t * (3.0 - 2.0 * t)
            },
            allowed: |_, _| Some(16.0 * U),
        },
    ]
}

/// Division and the exponent functions: division, ldexp, frexp.
fn exact_builtins() -> Vec<Builtin> {
    vec![
        Builtin {
            name: "division",
            code: 10,
            allowance: "2.5 ULP for |y| in [2^-126, 2^126]",
            components: 1,
            inputs: |g| {
                let sign = if g.unit() < 0.5 { -1.0 } else { 1.0 };
                [g.log(1e-30, 1e30) * sign, g.log(1e-30, 1e30), 0.0, 0.0]
            },
            exact: |a, _| a[0] / a[1],
            allowed: |a, e| {
                let y = a[1].abs();
                (2f64.powi(-126)..=2f64.powi(126))
                    .contains(&y)
                    .then(|| 2.5 * ulp(e))
            },
        },
        Builtin {
            name: "ldexp",
            code: 11,
            allowance: "correctly rounded",
            components: 1,
            inputs: |g| [g.range(1.0, 2.0), g.range(-125.0, 126.0).round(), 0.0, 0.0],
            exact: |a, _| a[0] * 2f64.powi(a[1] as i32),
            allowed: |_, e| Some(0.5 * ulp(e)),
        },
        Builtin {
            name: "frexp",
            code: 12,
            // The fraction of an f32 is an f32: half an ULP admits it alone.
            allowance: "exact",
            components: 1,
            inputs: |g| [g.log(1e-37, 3e38), 0.0, 0.0, 0.0],
            exact: |a, _| {
                if a[0] == 0.0 {
                    return 0.0;
                }
                let e = a[0].abs().log2().floor() + 1.0;
                a[0] / 2f64.powf(e)
            },
            allowed: |_, e| Some(0.5 * ulp(e)),
        },
    ]
}

/// Samples per builtin: dense draws, then the edge cases.
pub const SAMPLES: usize = 16384;

/// Edge inputs for a builtin's first argument.
fn edges(name: &str) -> Vec<[f32; 4]> {
    let x = |v: f32| [v, 1.0, 0.5, 0.0];
    let near = |v: f32| {
        [
            f32::from_bits(v.to_bits() - 1),
            v,
            f32::from_bits(v.to_bits() + 1),
        ]
    };
    let mut out: Vec<[f32; 4]> = Vec::new();
    match name {
        "acos" => out.extend([-1.0, 1.0, 0.0, -0.0].map(x)),
        "cos" => out.extend(
            [
                0.0,
                std::f32::consts::PI,
                -std::f32::consts::PI,
                std::f32::consts::FRAC_PI_2,
            ]
            .map(x),
        ),
        "pow" => out.extend([
            [1.0, 0.0, 0.0, 0.0],
            [0.5, 256.0, 0.0, 0.0],
            [1e-6, 0.5, 0.0, 0.0],
        ]),
        "smoothstep" | "normalize" | "length" | "division" | "ldexp" | "exp2" => {}
        _ => {
            for v in [1.0f32, 0.5, 2.0, 4.0, 1e38, 3.4e38] {
                out.extend(near(v).map(x));
            }
            // Subnormals: the result may be the flushed input's.
            out.extend([1e-40f32, 1.4e-45].map(x));
        }
    }
    out
}

/// What one builtin did on the device.
#[derive(Debug, Clone, Serialize)]
pub struct BuiltinRow {
    pub name: String,
    pub allowance: String,
    pub samples: usize,
    /// Samples the specification bounds (finite exact value, specified input).
    pub judged: usize,
    pub max_ulp: f64,
    pub mean_ulp: f64,
    pub max_abs: f64,
    pub mean_abs: f64,
    /// The largest error over its allowance: ≤ 1 is within the specification.
    pub worst_share: f64,
    /// Samples beyond their allowance.
    pub findings: usize,
    /// The worst sample: inputs, value, exact value.
    pub worst: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct BuiltinsReport {
    #[serde(flatten)]
    pub provenance: Provenance,
    pub rows: Vec<BuiltinRow>,
}

/// Judges one builtin's `outputs` for `inputs` (pure: unit-tested).
pub fn judge(b: &Builtin, inputs: &[[f32; 4]], outputs: &[[f32; 4]]) -> BuiltinRow {
    let mut r = BuiltinRow {
        name: b.name.to_string(),
        allowance: b.allowance.to_string(),
        samples: inputs.len(),
        judged: 0,
        max_ulp: 0.0,
        mean_ulp: 0.0,
        max_abs: 0.0,
        mean_abs: 0.0,
        worst_share: 0.0,
        findings: 0,
        worst: None,
    };
    let (mut sum_ulp, mut sum_abs) = (0.0, 0.0);
    for (a, got) in inputs.iter().zip(outputs) {
        for (c, &value) in got.iter().enumerate().take(b.components) {
            let exact_of = |v: [f32; 4]| (b.exact)(v.map(f64::from), c);
            let e = exact_of(*a);
            let Some(allowed) = (b.allowed)(a.map(f64::from), e) else {
                continue;
            };
            if !e.is_finite() || e.abs() > f64::from(f32::MAX) {
                continue;
            }
            let x = f64::from(value);
            let mut err = (x - e).abs();
            // A subnormal input may be flushed: the result may be the flushed
            // input's, and where that is not finite, anything.
            let f = a.map(flushed);
            if f != *a {
                let ef = exact_of(f);
                if !ef.is_finite() {
                    continue;
                }
                err = err.min((x - ef).abs());
            }
            // A subnormal result may be flushed to zero.
            if e != 0.0 && e.abs() < f64::from(f32::MIN_POSITIVE) {
                err = err.min(x.abs());
            }
            if err.is_nan() {
                err = f64::INFINITY;
            }
            r.judged += 1;
            let in_ulp = err / ulp(e);
            sum_ulp += in_ulp;
            sum_abs += err;
            r.max_ulp = r.max_ulp.max(in_ulp);
            r.max_abs = r.max_abs.max(err);
            // JSON has no infinity: a NaN result counts as the largest error.
            let share = (err / allowed).min(f64::MAX);
            let err = err.min(f64::MAX);
            if share > 1.0 {
                r.findings += 1;
            }
            if share > r.worst_share || r.worst.is_none() && err > 0.0 {
                r.worst_share = r.worst_share.max(share);
                r.worst = Some(format!(
                    "input {a:?}: {value} vs exact {e:e} ({in_ulp:.2} ULP, allowance {allowed:e})"
                ));
            }
        }
    }
    if r.judged > 0 {
        r.mean_ulp = sum_ulp / r.judged as f64;
        r.mean_abs = sum_abs / r.judged as f64;
    }
    r
}

/// The inputs of one builtin: [`SAMPLES`] draws, then its edge cases.
pub fn inputs(b: &Builtin) -> Vec<[f32; 4]> {
    let mut g = Lcg(0x853c_49e6_748f_ea9b ^ u64::from(b.code));
    let mut v: Vec<[f32; 4]> = (0..SAMPLES).map(|_| (b.inputs)(&mut g)).collect();
    v.extend(edges(b.name));
    v
}

/// Every builtin on `gpu`.
pub fn run(gpu: &Gpu) -> Result<BuiltinsReport> {
    let mut rows = Vec::new();
    for b in builtins() {
        let inputs = inputs(&b);
        let outputs = gpu.eval_builtin(b.code, &inputs)?;
        rows.push(judge(&b, &inputs, &outputs));
    }
    Ok(BuiltinsReport {
        provenance: Provenance::now("validate", Some(gpu)),
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtins_take_every_code_the_shader_has_once() {
        let mut codes: Vec<u32> = builtins().iter().map(|b| b.code).collect();
        codes.sort_unstable();
        let expected: Vec<u32> = (0..crate::kernel::wgsl::BUILTIN_CODES).collect();
        assert_eq!(codes, expected);
    }

    fn find(name: &str) -> Builtin {
        builtins().into_iter().find(|b| b.name == name).unwrap()
    }

    #[test]
    fn exact_results_have_no_error_and_three_ulp_is_a_finding_for_inverse_sqrt() {
        let b = find("inverseSqrt");
        let inputs = inputs(&b);
        let exact: Vec<[f32; 4]> = inputs
            .iter()
            .map(|a| [(1.0 / f64::from(a[0]).sqrt()) as f32; 4])
            .collect();
        let r = judge(&b, &inputs, &exact);
        assert!(r.judged > SAMPLES / 2, "{r:?}");
        // Rounding the exact value to f32 is within half an ULP.
        assert!(r.max_ulp <= 0.5 && r.findings == 0, "{r:?}");
        // Three ULP too large everywhere: every judged sample is a finding.
        let off: Vec<[f32; 4]> = exact
            .iter()
            .map(|v| [f32::from_bits(v[0].to_bits() + 3); 4])
            .collect();
        let r = judge(&b, &inputs, &off);
        assert!(r.findings * 10 > r.judged * 9, "{r:?}");
        assert!(r.worst_share > 1.0);
    }

    #[test]
    fn a_nan_is_a_finding_and_unspecified_inputs_are_not_judged() {
        let b = find("pow");
        let inputs = vec![[2.0, 3.0, 0.0, 0.0], [-2.0, 0.5, 0.0, 0.0]];
        let r = judge(&b, &inputs, &[[f32::NAN; 4], [f32::NAN; 4]]);
        assert_eq!((r.judged, r.findings), (1, 1), "{r:?}");
    }
}
