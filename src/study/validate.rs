//! `lightbench validate`: every suite case (and optionally a user's scene) on every
//! backend and kernel variant, each value checked against the interval the WGSL
//! accuracy rules allow (`bounds`) and measured against the f64 reference.
//!
//! Verdicts per (case, backend, variant):
//! - **fail**: a NaN; a value outside its derived bound; an infinite known answer
//!   not returned as +inf; or, for the full-range variants (precise,
//!   compensated), a value the rules cannot bound at all.
//! - **range**: the lecture and fast variants make no claim where an intermediate
//!   leaves the finite, normal f32 range; such values are reported, not failed.
//! - **pass** otherwise.

use serde::Serialize;

use crate::eval::cpu;
use crate::eval::cpu::probe::cpu_behaviour;
use crate::eval::reference;
use crate::eval::Backend;
use crate::gpu::{Behaviour, Gpu};
use crate::input::points::Points;
use crate::input::suite::{self, Case};
use crate::kernel::features::{Kernel, Numerics, Variant};
use crate::kernel::pack::PackedScene;
use crate::numerics::bounds::{self, BoundScene, PointBound};
use crate::scene::{Attenuation, Light, LightSource, Scene};
use crate::{Error, Result};

/// What `validate` runs.
#[derive(Debug, Clone)]
pub struct ValidateOptions {
    pub kernels: Vec<Kernel>,
    pub numerics: Vec<Numerics>,
    /// Plants a relative error of this size in every attenuation the backends
    /// compute (their scenes' coefficients are divided by 1 + e; the bounds and the
    /// reference keep the true scene): a self-test that validate catches errors.
    pub planted_attenuation_error: Option<f32>,
}

impl Default for ValidateOptions {
    fn default() -> Self {
        ValidateOptions {
            kernels: vec![Kernel::Uber, Kernel::Specialized],
            numerics: Numerics::ALL.to_vec(),
            planted_attenuation_error: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Pass,
    /// Outside the variant's claimed range (lecture, fast): reported only.
    Range,
    Fail,
}

/// One case on one backend with one variant.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    pub case: String,
    pub backend: String,
    pub variant: String,
    pub numerics: String,
    pub channels: usize,
    pub max_abs: f64,
    pub mean_abs: f64,
    /// Over channels whose reference is at least 1e-6 in magnitude.
    pub max_rel: f64,
    /// f32 ULPs between the value and the reference rounded to f32.
    pub max_ulp: u64,
    pub nan: usize,
    pub inf: usize,
    /// Channels whose bound the WGSL rules leave open.
    pub unbounded: usize,
    /// Channels outside their bound.
    pub out_of_bound: usize,
    /// The largest |value − reference| / (bound's half-width about the reference):
    /// how much of the allowed error was used (≤ 1 unless out of bound).
    pub bound_used: f64,
    /// The widest bound as a relative half-width, over decided channels: how far
    /// the result can be trusted.
    pub bound_rel: f64,
    /// Channels whose bound spans a branch the rules cannot decide (lit or not at a
    /// hard cone's edge, n·l at 0, a subnormal kept or flushed): the error
    /// statistics leave them out.
    pub undecided: usize,
    pub verdict: Verdict,
    /// The inputs and values of the first failing channel, to reproduce it.
    pub failure: Option<String>,
}

/// Everything `validate` found.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The schema, build, machine, adapter and date (docs/schema.md).
    #[serde(flatten)]
    pub provenance: crate::study::provenance::Provenance,
    pub backends: Vec<(String, Behaviour)>,
    pub results: Vec<CaseResult>,
    pub cases: usize,
}

impl Report {
    pub fn failed(&self) -> usize {
        self.results
            .iter()
            .filter(|r| r.verdict == Verdict::Fail)
            .count()
    }
}

/// Divides every polynomial attenuation coefficient by 1 + e (for the windowed
/// models, multiplies the intensity): attenuation comes out (1 + e) times too large.
pub(crate) fn planted(scene: &Scene, e: f32) -> Scene {
    let mut s = scene.clone();
    for light in &mut s.lights {
        if let LightSource::Point { attenuation, .. } | LightSource::Spot { attenuation, .. } =
            &mut light.source
        {
            if let Attenuation::Polynomial {
                constant,
                linear,
                quadratic,
            } = attenuation
            {
                for k in [constant, linear, quadratic] {
                    *k = (f64::from(*k) / (1.0 + f64::from(e))) as f32;
                }
            } else {
                light.intensity = (f64::from(light.intensity) * (1.0 + f64::from(e))) as f32;
            }
        }
    }
    s
}

pub(crate) fn ulp_distance(a: f32, b: f32) -> u64 {
    if !a.is_finite() || !b.is_finite() {
        return if a == b { 0 } else { u64::MAX };
    }
    // Map to a monotone integer line (negative floats reversed).
    let key = |x: f32| {
        let i = x.to_bits() as i32;
        if i < 0 {
            i64::from(i32::MIN) - i64::from(i)
        } else {
            i64::from(i)
        }
    };
    key(a).abs_diff(key(b))
}

/// Checks one backend's values for one case and variant.
fn judge(
    case: &Case,
    backend: String,
    variant: Variant,
    bound: &[PointBound],
    reference: &[[f64; 3]],
    values: &[[f32; 3]],
) -> CaseResult {
    let mut j = Judge {
        case,
        variant,
        r: CaseResult {
            case: case.name.to_string(),
            backend,
            variant: variant.name(),
            numerics: variant.numerics.name().to_string(),
            channels: 0,
            max_abs: 0.0,
            mean_abs: 0.0,
            max_rel: 0.0,
            max_ulp: 0,
            nan: 0,
            inf: 0,
            unbounded: 0,
            out_of_bound: 0,
            bound_used: 0.0,
            bound_rel: 0.0,
            undecided: 0,
            verdict: Verdict::Pass,
            failure: None,
        },
        sum: 0.0,
        finite: 0,
    };
    for (i, (v, (b, re))) in values.iter().zip(bound.iter().zip(reference)).enumerate() {
        for c in 0..3 {
            j.r.channels += 1;
            j.channel(i, c, v[c], b.undecided, b.channels[c], re[c]);
        }
    }
    let mut r = j.r;
    r.mean_abs = if j.finite > 0 {
        j.sum / j.finite as f64
    } else {
        0.0
    };
    r
}

/// One case's result as its channels are judged.
struct Judge<'a> {
    case: &'a Case,
    variant: Variant,
    r: CaseResult,
    /// Sum and count of the finite channels' absolute errors.
    sum: f64,
    finite: usize,
}

impl Judge<'_> {
    /// Fails the case, keeping the first failure's description.
    fn fail(&mut self, i: usize, c: usize, why: String) {
        self.r.verdict = Verdict::Fail;
        if self.r.failure.is_none() {
            self.r.failure = Some(format!(
                "point {i}: position {:?} normal {:?}, channel {c}: {why}",
                self.case.points.positions[i][..3].to_vec(),
                self.case.points.normals[i][..3].to_vec(),
            ));
        }
    }

    /// Channel `c` of point `i`: the value `x`, its bound `b`, the reference `re`.
    fn channel(&mut self, i: usize, c: usize, x: f32, undecided: bool, b: bounds::Iv, re: f64) {
        let exact = self.case.exact.as_ref().map(|e| e[i][c]);
        if x.is_nan() {
            self.r.nan += 1;
            self.fail(i, c, format!("NaN (reference {re:e})"));
            return;
        }
        if x.is_infinite() {
            self.r.inf += 1;
        }
        if let Some(e) = exact.filter(|e| e.is_infinite()) {
            // A variant that claims only part of the range (fast: its floor on
            // squared lengths) and has no bound here makes no claim, as below.
            let unclaimed = !self.variant.numerics.full_range() && !b.is_bounded();
            if unclaimed && f64::from(x) != e {
                self.r.unbounded += 1;
                if self.r.verdict == Verdict::Pass {
                    self.r.verdict = Verdict::Range;
                }
            } else if f64::from(x) != e {
                self.fail(i, c, format!("{x:e}, expected {e}"));
            }
            return;
        }
        if let Some(e) = exact {
            if !b.contains(e) {
                self.fail(i, c, format!("the bound {b:?} misses the known answer {e}"));
            }
        }
        // Where the variant's formula departs from the model (the fast variant's
        // floor on squared lengths) the bound cannot hold the reference.
        let off_model = b.is_bounded() && re.is_finite() && !b.contains(re);
        if !b.is_bounded() || off_model {
            self.r.unbounded += 1;
            if self.variant.numerics.full_range() {
                let why = if off_model {
                    format!(
                        "the bound [{:e}, {:e}] misses the reference {re:e}",
                        b.lo, b.hi
                    )
                } else {
                    format!("{x:e}: no bound (reference {re:e})")
                };
                self.fail(i, c, why);
            } else if self.r.verdict == Verdict::Pass {
                self.r.verdict = Verdict::Range;
            }
            return;
        } else if !b.contains(x.into()) {
            self.r.out_of_bound += 1;
            self.fail(
                i,
                c,
                format!(
                    "{x:e} outside [{:e}, {:e}] (reference {re:e}, error {:e})",
                    b.lo,
                    b.hi,
                    (f64::from(x) - re).abs()
                ),
            );
        } else {
            let radius = b.radius_about(re);
            if radius > 0.0 {
                self.r.bound_used = self.r.bound_used.max((f64::from(x) - re).abs() / radius);
            }
            if undecided {
                self.r.undecided += 1;
                return;
            }
            if re.abs() >= 1e-6 {
                self.r.bound_rel = self.r.bound_rel.max(radius / re.abs());
            }
        }
        if x.is_finite() && re.is_finite() {
            let abs = (f64::from(x) - re).abs();
            self.sum += abs;
            self.finite += 1;
            self.r.max_abs = self.r.max_abs.max(abs);
            if re.abs() >= 1e-6 {
                self.r.max_rel = self.r.max_rel.max(abs / re.abs());
            }
            self.r.max_ulp = self.r.max_ulp.max(ulp_distance(x, re as f32));
        }
    }
}

/// The bound of every point of a case for one numerics variant.
pub fn case_bounds(scene: &Scene, points: &Points, numerics: Numerics) -> Vec<PointBound> {
    let bs = BoundScene::new(&PackedScene::new(scene));
    (0..points.len())
        .map(|i| {
            let p = &points.positions[i];
            let n = &points.normals[i];
            bounds::shade_vertex(numerics, &bs, [p[0], p[1], p[2]], [n[0], n[1], n[2]])
        })
        .collect()
}

/// Runs `cases` on `backends` (cpu, cpu-simd, gpu: each against the reference)
/// and the chosen variants; cpu-simd runs its one variant.
pub fn run(cases: &[Case], backends: &[Backend], options: &ValidateOptions) -> Result<Report> {
    let mut behaviours = Vec::new();
    for backend in backends {
        match backend {
            Backend::Reference => {
                return Err(Error::input(
                    "command line",
                    "--backend",
                    "validate checks cpu, cpu-simd and gpu against the reference",
                ))
            }
            Backend::Cpu => behaviours.push(("cpu".to_string(), cpu_behaviour())),
            Backend::CpuSimd => {}
            Backend::Gpu(g) => behaviours.push((backend.describe(), g.probe()?)),
        }
    }
    let mut results = Vec::new();
    for case in cases {
        let reference = reference::evaluate(&case.scene, &case.points);
        let scene = match options.planted_attenuation_error {
            Some(e) => planted(&case.scene, e),
            None => case.scene.clone(),
        };
        for &numerics in &options.numerics {
            let bound = case_bounds(&case.scene, &case.points, numerics);
            for backend in backends {
                for &kernel in &options.kernels {
                    let variant = Variant::new(kernel, numerics);
                    if !backend.runs(variant) {
                        continue;
                    }
                    let values = backend.evaluate_f32(&scene, &case.points, variant)?;
                    results.push(judge(
                        case,
                        backend.describe(),
                        variant,
                        &bound,
                        &reference,
                        &values,
                    ));
                }
            }
        }
    }
    let gpu = backends.iter().find_map(|b| b.gpu());
    Ok(Report {
        provenance: crate::study::provenance::Provenance::now("validate", gpu),
        backends: behaviours,
        results,
        cases: cases.len(),
    })
}

/// The built-in suite.
pub fn suite_cases() -> Vec<Case> {
    suite::cases()
}

/// A small deterministic generator (xorshift64*), so `validate --scene` samples the
/// same points on every run without a random-number dependency.
struct Sampler(u64);

impl Sampler {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }

    fn direction(&mut self) -> [f64; 3] {
        loop {
            let v = [0, 1, 2].map(|_| self.range(-1.0, 1.0));
            let n2: f64 = v.iter().map(|c| c * c).sum();
            if (0.01..=1.0).contains(&n2) {
                return v.map(|c| c / n2.sqrt());
            }
        }
    }
}

fn f32x3(v: [f64; 3]) -> [f32; 3] {
    v.map(|c| c as f32)
}

fn offset(p: [f64; 3], d: [f64; 3], t: f64) -> [f64; 3] {
    [p[0] + d[0] * t, p[1] + d[1] * t, p[2] + d[2] * t]
}

/// The names of [`random_cases`]' scenes.
const RANDOM_CASES: [&str; 4] = [
    "random scene 1",
    "random scene 2",
    "random scene 3",
    "random scene 4",
];

/// Up to four seeded random variations of `base`, with its light models: each
/// light moved within 1, its intensity scaled by 0.25–2, its direction turned,
/// a spot's outer angle moved by up to ±5° (its inner angle with it), the camera
/// moved within 2; each as a [`scene_case`] of `samples` random points and its
/// edge points.
pub fn random_cases(base: &Scene, count: usize, samples: usize) -> Vec<Case> {
    let mut rng = Sampler(0x2545_f491_4f6c_dd1d);
    RANDOM_CASES
        .iter()
        .take(count)
        .map(|name| {
            let mut scene = base.clone();
            fn jitter(rng: &mut Sampler, p: &mut [f32; 3], by: f64) {
                for c in p.iter_mut() {
                    *c = (f64::from(*c) + rng.range(-by, by)) as f32;
                }
            }
            jitter(&mut rng, &mut scene.camera, 2.0);
            for light in &mut scene.lights {
                light.intensity = (f64::from(light.intensity) * rng.range(0.25, 2.0)) as f32;
                let turn = f32x3(rng.direction()).map(|c| 0.3 * c);
                match &mut light.source {
                    LightSource::Directional { direction } => {
                        for (d, t) in direction.iter_mut().zip(turn) {
                            *d += t;
                        }
                    }
                    LightSource::Point { position, .. } => jitter(&mut rng, position, 1.0),
                    LightSource::Spot {
                        position,
                        direction,
                        cone,
                        ..
                    } => {
                        jitter(&mut rng, position, 1.0);
                        for (d, t) in direction.iter_mut().zip(turn) {
                            *d += t;
                        }
                        let shift = rng.range(-5.0, 5.0) as f32;
                        cone.outer_deg = (cone.outer_deg + shift).clamp(1.0, 89.0);
                        if let Some(inner) = &mut cone.inner_deg {
                            *inner = (*inner + shift).clamp(0.0, cone.outer_deg);
                        }
                    }
                }
            }
            let mut case = scene_case(&scene, samples);
            case.name = name;
            case.what = "a random variation of the preset's scene";
            case
        })
        .collect()
}

/// A user scene's case: `samples` random points in the box around its camera and
/// lights, plus its own edge cases: points on and beside every spot cone's edges,
/// at d = 0, 1e-6 and 1e-3 from every positioned light, and lit at grazing
/// incidence by every directional light.
pub fn scene_case(scene: &Scene, samples: usize) -> Case {
    let mut rng = Sampler(0x9e37_79b9_7f4a_7c15);
    let mut lo = scene.camera.map(f64::from);
    let mut hi = lo;
    for light in &scene.lights {
        if let LightSource::Point { position, .. } | LightSource::Spot { position, .. } =
            light.source
        {
            for c in 0..3 {
                lo[c] = lo[c].min(position[c].into());
                hi[c] = hi[c].max(position[c].into());
            }
        }
    }
    let pad = (0..3).map(|c| hi[c] - lo[c]).fold(1.0, f64::max) * 0.5;
    let mut points = Points::with_capacity(samples + 16 * scene.lights.len());
    for _ in 0..samples {
        let p = [0, 1, 2].map(|c| rng.range(lo[c] - pad, hi[c] + pad));
        points.push(f32x3(p), f32x3(rng.direction()));
    }
    for light in &scene.lights {
        edge_points(light, &mut rng, &mut points);
    }
    Case {
        name: "scene",
        what: "the user's scene: random points and its edge cases",
        scene: scene.clone(),
        points,
        exact: None,
    }
}

fn edge_points(light: &Light, rng: &mut Sampler, points: &mut Points) {
    let p64 = |p: [f32; 3]| p.map(f64::from);
    match light.source {
        LightSource::Directional { direction } => {
            // A normal 0.01° from perpendicular to the light, on either side.
            let d = p64(direction);
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let l = d.map(|c| -c / len);
            let t = if l[0].abs() < 0.9 {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            };
            // t minus its component along l: perpendicular to l.
            let k = t[0] * l[0] + t[1] * l[1] + t[2] * l[2];
            let perp = [0, 1, 2].map(|c| t[c] - k * l[c]);
            for s in [1.745e-4, -1.745e-4, 0.0] {
                points.push([0.0; 3], f32x3(offset(perp, l, s)));
            }
        }
        LightSource::Point { position, .. } => {
            let p = p64(position);
            for d in [0.0, 1e-6, 1e-3] {
                let u = rng.direction();
                points.push(f32x3(offset(p, u, d)), f32x3(u.map(|c| -c)));
            }
        }
        LightSource::Spot {
            position,
            direction,
            cone,
            ..
        } => {
            let p = p64(position);
            let d = p64(direction);
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let axis = d.map(|c| c / len);
            for dist in [0.0, 1e-6, 1e-3] {
                let u = rng.direction();
                points.push(f32x3(offset(p, u, dist)), f32x3(u.map(|c| -c)));
            }
            let t = if axis[0].abs() < 0.9 {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            };
            let k = t[0] * axis[0] + t[1] * axis[1] + t[2] * axis[2];
            let perp = [0, 1, 2].map(|c| t[c] - k * axis[c]);
            let pl = (perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2]).sqrt();
            let perp = perp.map(|c| c / pl);
            let mut angles = vec![f64::from(cone.outer_deg)];
            if let Some(inner) = cone.inner_deg {
                angles.push(inner.into());
            }
            for a in angles {
                for delta in [-0.01, -1e-4, 0.0, 1e-4, 0.01] {
                    let th = (a + delta).clamp(0.0, 180.0).to_radians();
                    // Distance 2 from the light along the ray at angle th to the axis.
                    let ray = [0, 1, 2].map(|c| axis[c] * th.cos() + perp[c] * th.sin());
                    points.push(f32x3(offset(p, ray, 2.0)), f32x3(ray.map(|c| -c)));
                }
            }
        }
    }
}

/// Light counts of the accumulation study.
pub const ACCUMULATION_LIGHTS: [usize; 7] = [1, 16, 256, 4096, 16384, 65535, 65536];

/// The accumulation error at one light count.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct AccumulationRow {
    pub lights: usize,
    /// Max relative error against f64: [precise (naive sum), compensated].
    pub cpu: [f64; 2],
    /// `None` without a gpu, or beyond the device's loop budget (`Behaviour::loop_budget`).
    pub gpu: Option<[f64; 2]>,
    /// γ(n): the naive sum's bound relative to Σ|x| in any order (all terms are
    /// positive here, so relative to the sum).
    pub naive_bound: f64,
}

/// `n` directional lights with intensities log-uniform in [1e-3, 1] from directions
/// within 70° of the normal, over 8 points: only the sum over lights rounds
/// noticeably (diffuse 1, no specular, ambient 0, no gamma).
pub fn accumulation_case(n: usize) -> (Scene, Points) {
    let mut rng = Sampler(0x2545_f491_4f6c_dd1d ^ n as u64);
    let lights = (0..n)
        .map(|_| {
            let theta = rng.range(0.0, 70f64.to_radians());
            let phi = rng.range(0.0, std::f64::consts::TAU);
            let d = [
                -(theta.sin() * phi.cos()),
                -(theta.sin() * phi.sin()),
                -theta.cos(),
            ];
            Light {
                color: [1.0; 3],
                intensity: 10f64.powf(rng.range(-3.0, 0.0)) as f32,
                source: LightSource::Directional {
                    direction: f32x3(d),
                },
            }
        })
        .collect();
    let scene = Scene {
        lights,
        gamma: crate::scene::Gamma::None,
        ..Scene::default()
    };
    let mut points = Points::with_capacity(8);
    for i in 0..8 {
        let t = f64::from(i) * 0.05;
        points.push([0.0; 3], f32x3([t, -t, 1.0]));
    }
    (scene, points)
}

/// Measures the accumulation error of the naive and compensated sums on the cpu
/// and (when given) the gpu, for each light count.
pub fn accumulation_study(gpu: Option<&Gpu>, counts: &[usize]) -> Result<Vec<AccumulationRow>> {
    let variants =
        [Numerics::Precise, Numerics::Compensated].map(|n| Variant::new(Kernel::Specialized, n));
    counts
        .iter()
        .map(|&n| {
            let (scene, points) = accumulation_case(n);
            let exact = reference::evaluate(&scene, &points);
            let rel = |v: &[[f32; 3]]| {
                v.iter()
                    .zip(&exact)
                    .flat_map(|(v, e)| (0..3).map(move |c| (f64::from(v[c]) - e[c]).abs() / e[c]))
                    .fold(0.0, f64::max)
            };
            let packed = PackedScene::new(&scene);
            let cpu = variants.map(|v| rel(&cpu::evaluate_packed(&packed, &points, v)));
            let gpu = match gpu {
                Some(g) if g.loop_budget()?.is_none_or(|b| n <= b as usize) => {
                    let a = rel(&g.evaluate_with(&scene, &points, variants[0])?);
                    let b = rel(&g.evaluate_with(&scene, &points, variants[1])?);
                    Some([a, b])
                }
                _ => None,
            };
            Ok(AccumulationRow {
                lights: n,
                cpu,
                gpu,
                naive_bound: bounds::higham_gamma(n),
            })
        })
        .collect()
}

/// The distinct items, in first-seen order.
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ulp_distance_counts_across_zero() {
        assert_eq!(ulp_distance(1.0, 1.0), 0);
        assert_eq!(ulp_distance(1.0, f32::from_bits(1.0f32.to_bits() + 3)), 3);
        assert_eq!(ulp_distance(f32::from_bits(1), -f32::from_bits(1)), 2);
        assert_eq!(ulp_distance(0.0, -0.0), 0);
    }
}
