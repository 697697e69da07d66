//! `validate --light-fn`: a user's WGSL light function on the device, case by
//! case, against the f64 reference of the same models, beside the built-in
//! precise kernel.
//!
//! A channel fails on a NaN, on an infinity where the reference fits f32, on a
//! finite value where the reference overflows f32 (a missed +inf), or beyond its
//! tolerance: `--tolerance REL` times |reference|, or by default
//! [`BOUND_FACTOR`] times the half-width of the built-in precise kernel's
//! derived bound about the reference (a function that rounds differently from
//! ours gets that much room; one that is wrong by a visible amount does not).

use serde::Serialize;

use crate::error::Result;
use crate::gpu::Gpu;
use crate::input::suite::Case;
use crate::kernel::features::{Kernel, Numerics, Variant};
use crate::kernel::user::LightFn;
use crate::numerics::stats::ErrorStats;
use crate::study::provenance::Provenance;
use crate::study::validate::{case_bounds, ulp_distance};

/// The default tolerance's factor over the precise kernel's bound.
pub const BOUND_FACTOR: f64 = 4.0;

/// One case's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct LightFnResult {
    pub case: String,
    pub pass: bool,
    pub channels: usize,
    pub max_abs: f64,
    pub max_rel: f64,
    pub max_ulp: u64,
    pub nan: usize,
    /// Infinite where the reference fits f32.
    pub inf: usize,
    /// Finite where the reference overflows f32 (+inf expected).
    pub missed_inf: usize,
    /// Channels beyond their tolerance.
    pub beyond: usize,
    /// Channels the precise rules cannot bound (not judged by the default).
    pub unbounded: usize,
    /// The first failing channel, to reproduce it.
    pub failure: Option<String>,
    /// The built-in specialized precise kernel on the same points.
    pub builtin_max_abs: f64,
    pub builtin_max_rel: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct LightFnReport {
    #[serde(flatten)]
    pub provenance: Provenance,
    /// The user's file.
    pub function: String,
    /// `--tolerance REL`, or `None` for the default.
    pub tolerance: Option<f64>,
    pub bound_factor: f64,
    pub results: Vec<LightFnResult>,
}

impl LightFnReport {
    pub fn failed(&self) -> usize {
        self.results.iter().filter(|r| !r.pass).count()
    }
}

/// Runs `f` on every case on `gpu`.
pub fn run(
    cases: &[Case],
    gpu: &Gpu,
    f: &LightFn,
    tolerance: Option<f64>,
) -> Result<LightFnReport> {
    let precise = Variant::new(Kernel::Specialized, Numerics::Precise);
    let mut results = Vec::new();
    for case in cases {
        let values = gpu.evaluate_light_fn(f, &case.scene, &case.points)?;
        let reference = crate::eval::reference::evaluate(&case.scene, &case.points);
        let builtin = gpu.evaluate_with(&case.scene, &case.points, precise)?;
        let bounds = case_bounds(&case.scene, &case.points, Numerics::Precise);
        let mut r = judge(case, &values, &reference, &bounds, tolerance);
        let b = ErrorStats::compare(&reference, &builtin);
        (r.builtin_max_abs, r.builtin_max_rel) = (b.max_abs, b.max_rel);
        results.push(r);
    }
    Ok(LightFnReport {
        provenance: Provenance::now("validate", Some(gpu)),
        function: f.path.clone(),
        tolerance,
        bound_factor: BOUND_FACTOR,
        results,
    })
}

fn judge(
    case: &Case,
    values: &[[f32; 3]],
    reference: &[[f64; 3]],
    bounds: &[crate::numerics::bounds::PointBound],
    tolerance: Option<f64>,
) -> LightFnResult {
    let mut r = LightFnResult {
        case: case.name.to_string(),
        pass: true,
        channels: 0,
        max_abs: 0.0,
        max_rel: 0.0,
        max_ulp: 0,
        nan: 0,
        inf: 0,
        missed_inf: 0,
        beyond: 0,
        unbounded: 0,
        failure: None,
        builtin_max_abs: 0.0,
        builtin_max_rel: 0.0,
    };
    for (i, ((v, e), b)) in values.iter().zip(reference).zip(bounds).enumerate() {
        for c in 0..3 {
            r.channels += 1;
            let (x, want) = (v[c], e[c]);
            let overflows = want.abs() > f64::from(f32::MAX);
            let problem = if x.is_nan() {
                r.nan += 1;
                Some("NaN".to_string())
            } else if overflows {
                let ok = x.is_infinite() && x.signum() as f64 == want.signum();
                (!ok).then(|| {
                    r.missed_inf += 1;
                    format!("{x:e} where the value overflows f32 (+inf expected)")
                })
            } else if x.is_infinite() {
                r.inf += 1;
                Some(format!("{x} where the reference is {want:e}"))
            } else {
                let err = (f64::from(x) - want).abs();
                r.max_abs = r.max_abs.max(err);
                if want.abs() >= 1e-6 {
                    r.max_rel = r.max_rel.max(err / want.abs());
                }
                r.max_ulp = r.max_ulp.max(ulp_distance(x, want as f32));
                let iv = b.channels[c];
                let allowed = match tolerance {
                    Some(t) => Some(t * want.abs()),
                    None if iv.is_bounded() => Some(BOUND_FACTOR * iv.radius_about(want)),
                    None => {
                        r.unbounded += 1;
                        None
                    }
                };
                allowed.filter(|a| err > *a).map(|a| {
                    r.beyond += 1;
                    format!("{x:e} vs reference {want:e}: error {err:e} beyond {a:e}")
                })
            };
            if let Some(p) = problem {
                r.pass = false;
                if r.failure.is_none() {
                    let pos = case.points.positions[i];
                    let n = case.points.normals[i];
                    r.failure = Some(format!(
                        "point {i} (position {:?}, normal {:?}) channel {c}: {p}",
                        &pos[..3],
                        &n[..3]
                    ));
                }
            }
        }
    }
    r
}

/// The cases a light function of `preset`'s models is judged on: the suite's
/// cases whose every light uses the preset's attenuation model and a hard cutoff
/// or the preset's spot edge, then the engines scene (`scenes/engines.json`)
/// under the preset, at random points and its lights' edge points, and four
/// random variations of it.
pub fn cases_for(preset: crate::scene::Preset, suite: Vec<Case>) -> Vec<Case> {
    use crate::scene::{LightSource, SpotProfile};
    use std::mem::discriminant;
    let engines = crate::input::builtin::engines_scene(preset);
    let mut attenuations = Vec::new();
    let mut profiles = vec![discriminant(&SpotProfile::Hard)];
    for l in &engines.lights {
        match &l.source {
            LightSource::Point { attenuation, .. } => attenuations.push(discriminant(attenuation)),
            LightSource::Spot {
                attenuation, cone, ..
            } => {
                attenuations.push(discriminant(attenuation));
                profiles.push(discriminant(&cone.profile));
            }
            LightSource::Directional { .. } => {}
        }
    }
    let fits = |case: &Case| {
        case.scene.lights.iter().all(|l| match &l.source {
            LightSource::Directional { .. } => true,
            LightSource::Point { attenuation, .. } => {
                attenuations.contains(&discriminant(attenuation))
            }
            LightSource::Spot {
                attenuation, cone, ..
            } => {
                attenuations.contains(&discriminant(attenuation))
                    && profiles.contains(&discriminant(&cone.profile))
            }
        })
    };
    let mut cases: Vec<Case> = suite.into_iter().filter(fits).collect();
    let mut engines_case = crate::study::validate::scene_case(&engines, 1024);
    engines_case.name = "engines scene";
    engines_case.what = "scenes/engines.json under the preset: random and edge points";
    cases.push(engines_case);
    cases.extend(crate::study::validate::random_cases(&engines, 4, 512));
    cases
}

/// One light kind's cost: the user's function and the built-in specialized
/// precise kernel, ns per vertex-light: `BENCH_LIGHTS` lights over one, per light
/// added.
#[derive(Debug, Clone, Serialize)]
pub struct KindCost {
    pub kind: &'static str,
    pub user_ns_per_vertex_light: f64,
    pub builtin_ns_per_vertex_light: f64,
    /// user / built-in.
    pub ratio: f64,
    /// Whether each cost stands out of the runs' spread
    /// (`study::timing::stands_out`): where not, it is within the noise.
    pub user_resolved: bool,
    pub builtin_resolved: bool,
    /// The user's sampled result against the reference: every case passed.
    pub user_check: LightFnResult,
}

#[derive(Debug, Clone, Serialize)]
pub struct LightFnBench {
    #[serde(flatten)]
    pub provenance: Provenance,
    pub function: String,
    pub points: usize,
    pub lights_per_kind: usize,
    pub runs: usize,
    pub kinds: Vec<KindCost>,
}

/// Lights of each kind in `bench --light-fn`'s scenes.
pub const BENCH_LIGHTS: usize = 8;

/// The user's colors on `sample` of `scene`, judged as `validate --light-fn`
/// judges them; a failure is an error naming the function and the kind.
fn judge_sample(
    f: &LightFn,
    kind: &'static str,
    scene: &crate::scene::Scene,
    sample: &crate::input::points::Points,
    mine: &[[f32; 3]],
    tolerance: Option<f64>,
) -> Result<LightFnResult> {
    let case = Case {
        name: kind,
        what: "bench --light-fn's sample",
        scene: scene.clone(),
        points: sample.clone(),
        exact: None,
    };
    let reference = crate::eval::reference::evaluate(scene, sample);
    let bounds = case_bounds(scene, sample, Numerics::Precise);
    let check = judge(&case, mine, &reference, &bounds, tolerance);
    if !check.pass {
        return Err(crate::error::Error::Check(format!(
            "{} on the {kind} scene: {}",
            f.path,
            check.failure.as_deref().unwrap_or("failed")
        )));
    }
    Ok(check)
}

/// Times `f` beside the built-in specialized precise kernel on each light kind
/// of `base` (`BENCH_LIGHTS` copies of its light of that kind over one copy: the
/// marginal cost, as the main job takes it), in one interleaved set of `runs`, and
/// checks every result on every `step`-th point: the built-in one against its
/// derived bound (`bench`'s check), the user's against the tolerance of
/// `validate --light-fn`. A wrong result fails the run.
pub fn bench(
    gpu: &Gpu,
    f: &LightFn,
    base: &crate::scene::Scene,
    points: &crate::input::points::Points,
    runs: usize,
    tolerance: Option<f64>,
) -> Result<LightFnBench> {
    use crate::input::builtin::{single_kind_scene, Kind};
    use crate::study::timing::{interleaved, stands_out, Runner};
    let precise = Variant::new(Kernel::Specialized, Numerics::Precise);
    // The kinds the scene has (a scene of point lights times point lights only).
    let present: Vec<Kind> = Kind::ALL
        .into_iter()
        .filter(|k| base.lights.iter().any(|l| k.matches(&l.source)))
        .collect();
    if present.is_empty() {
        return Err(crate::error::Error::input(
            "command line",
            "--scene",
            "the scene has no lights to time",
        ));
    }
    // One light of each kind, then BENCH_LIGHTS of each. Not over the scene
    // without lights: the built-in kernel without lights drops the loads and the
    // normalization, which would count into its per-light cost.
    let scenes: Vec<_> = [1, BENCH_LIGHTS]
        .iter()
        .flat_map(|&n| present.iter().map(move |k| single_kind_scene(base, *k, n)))
        .collect();
    let user: Vec<_> = scenes
        .iter()
        .map(|s| gpu.upload_light_fn(f, s, points))
        .collect::<Result<_>>()?;
    let builtin: Vec<_> = scenes
        .iter()
        .map(|s| gpu.upload_with(s, points, precise))
        .collect::<Result<_>>()?;
    let mut runners: Vec<Runner> = Vec::new();
    for (u, b) in user.iter().zip(&builtin) {
        runners.push(Box::new(move || u.dispatch()));
        runners.push(Box::new(move || b.dispatch()));
    }
    let times = interleaved(runs.max(1), &mut runners)?;
    drop(runners);
    let step = 64;
    let sample = points.every(step);
    let per = |t: std::time::Duration, base: std::time::Duration| {
        let added = (points.len() * (BENCH_LIGHTS - 1)) as f64;
        (t.as_secs_f64() - base.as_secs_f64()) * 1e9 / added
    };
    let mut kinds = Vec::new();
    for (k, kind) in present.iter().enumerate() {
        let i = present.len() + k;
        let scene = &scenes[i];
        let colors = builtin[i].read()?;
        crate::study::bench::check_sample(scene, points, &colors, precise, step, "built-in")?;
        let mine: Vec<[f32; 3]> = user[i].read()?.into_iter().step_by(step).collect();
        let check = judge_sample(f, kind.name(), scene, &sample, &mine, tolerance)?;
        let (u, b) = (
            per(times[2 * i].median, times[2 * k].median),
            per(times[2 * i + 1].median, times[2 * k + 1].median),
        );
        let resolved = |j: usize| stands_out(times[2 * i + j].min, times[2 * k + j].max);
        kinds.push(KindCost {
            kind: kind.name(),
            user_ns_per_vertex_light: u,
            builtin_ns_per_vertex_light: b,
            ratio: u / b,
            user_resolved: resolved(0),
            builtin_resolved: resolved(1),
            user_check: check,
        });
    }
    Ok(LightFnBench {
        provenance: Provenance::now("bench", Some(gpu)),
        function: f.path.clone(),
        points: points.len(),
        lights_per_kind: BENCH_LIGHTS,
        runs: runs.max(1),
        kinds,
    })
}
