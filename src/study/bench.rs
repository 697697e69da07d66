//! `lightbench bench`: one measured configuration (scene, points, backend, kernel),
//! timed after a warm-up, and checked: every sampled result must lie within the
//! bound the WGSL accuracy rules give its formulas, or the run fails.

use std::time::{Duration, Instant};

use serde::Serialize;

use crate::study::metrics::Metric;

use crate::error::{Error, Result};
use crate::eval::{reference, Backend};
use crate::gpu::{describe_adapter, Gpu, Roofline};
use crate::input::points::Points;
use crate::kernel::features::{Features, Kernel, Variant};
use crate::kernel::pack::PackedScene;
use crate::numerics::stats::ErrorStats;
use crate::scene::Scene;
use crate::study::validate;

#[derive(Debug, Clone)]
pub struct BenchOptions {
    pub variant: Variant,
    /// Timed runs after one warm-up run (at least 1).
    pub runs: usize,
    /// Every `sample_step`-th point is checked against its bound and the reference.
    pub sample_step: usize,
    /// gpu: also measure the device's copy and fma roofs.
    pub roofline: bool,
    /// Self-test of the check: every attenuation evaluated this much too large
    /// (relative; `validate::planted`), checked against the true scene.
    pub planted_attenuation_error: Option<f32>,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            variant: Variant::default(),
            runs: 10,
            sample_step: 128,
            roofline: true,
            planted_attenuation_error: None,
        }
    }
}

/// Median, minimum and maximum of a set of runs, in seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    fn of(mut runs: Vec<Duration>) -> Spread {
        runs.sort();
        let s = |d: Duration| d.as_secs_f64();
        Spread {
            median: s(runs[runs.len() / 2]),
            min: s(runs[0]),
            max: s(runs[runs.len() - 1]),
        }
    }
}

/// One bench run's results. Times are in seconds, throughputs per second.
#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    /// The schema, build, machine, adapter and date (docs/schema.md).
    #[serde(flatten)]
    pub provenance: crate::study::provenance::Provenance,
    /// What was computed, for `lightbench diff`.
    pub workload: crate::study::provenance::WorkloadId,
    /// Where the scene came from.
    pub scene: String,
    /// What the scene uses (the specialized kernel's features).
    pub features: String,
    pub points: usize,
    pub lights: usize,
    /// `cpu` or `gpu`.
    pub backend: String,
    /// The adapter, or the CPU's thread count.
    pub device: String,
    /// e.g. `specialized/precise`.
    pub variant: String,
    pub runs: usize,
    /// The kernel's time per run: from timestamp queries where the device has them
    /// (see `kernel_timer`), else the wall time.
    pub kernel_seconds: Spread,
    /// `timestamp-query`, `timestamp-query (host clock)` on a CPU device such as
    /// llvmpipe, or `wall`.
    pub kernel_timer: String,
    /// Submit → completion (gpu) or the whole call (cpu), per run.
    pub wall_seconds: Spread,
    /// gpu: writing the scene and points to the device, and the first dispatch
    /// (which pays the driver's shader compilation), and reading the colors back.
    pub upload_seconds: Option<f64>,
    pub first_dispatch_seconds: Option<f64>,
    pub readback_seconds: Option<f64>,
    /// gpu: pipeline creation, when this run built the pipeline.
    pub pipeline_seconds: Option<f64>,
    /// points × lights / median kernel time.
    pub vertex_lights_per_second: f64,
    /// points / median kernel time.
    pub points_per_second: f64,
    /// Points checked against their bounds and the reference.
    pub sampled_points: usize,
    pub max_abs_error: f64,
    pub max_rel_error: f64,
    /// gpu: the device's roofs (`Gpu::roofline`, as many items as points).
    pub roofline: Option<Roofline>,
    /// points/s as a fraction of the copy kernel's items/s (same bytes an item): 1
    /// would be bandwidth-bound.
    pub copy_fraction: Option<f64>,
    /// The fma kernel's flops/s over this kernel's vertex-lights/s: how many flops of
    /// fma time one vertex-light takes.
    pub flops_per_vertex_light: Option<f64>,
    /// The comparable numbers above, flat, for `lightbench diff`.
    pub metrics: Vec<Metric>,
}

/// Times `scene` over `points` on one backend and checks the results.
pub fn run_bench(
    scene: &Scene,
    scene_label: &str,
    points: &Points,
    backend: Backend,
    options: &BenchOptions,
) -> Result<BenchResult> {
    let v = options.variant;
    match backend {
        Backend::Reference => {
            return Err(Error::input(
                "command line",
                "--backend",
                "bench times cpu, cpu-simd or gpu (the reference is what they are checked against)",
            ))
        }
        Backend::CpuSimd if !backend.runs(v) => {
            return Err(Error::input(
                "command line",
                "--numerics",
                "the cpu-simd backend has the precise numerics only",
            ))
        }
        _ => {}
    }
    let mut result = empty_result(scene, scene_label, points, backend, options);
    let timed = match options.planted_attenuation_error {
        Some(e) => std::borrow::Cow::Owned(crate::study::validate::planted(scene, e)),
        None => std::borrow::Cow::Borrowed(scene),
    };
    let colors = match backend {
        Backend::Gpu(g) => time_gpu(g, &timed, points, options, &mut result)?,
        _ => time_cpu(backend, &timed, points, options, &mut result)?,
    };
    rates(&mut result, scene, points);
    let what = format!("{} {}", result.backend, result.variant);
    let (sampled, stats) = check_sample(scene, points, &colors, v, options.sample_step, &what)?;
    result.sampled_points = sampled;
    result.max_abs_error = stats.max_abs;
    result.max_rel_error = stats.max_rel;
    result.metrics = result.comparable();
    Ok(result)
}

impl BenchResult {
    /// The kernel's and the call's times with their spreads, and the sample's
    /// errors, for `lightbench diff`.
    fn comparable(&self) -> Vec<Metric> {
        let t = |name: &str, s: &Spread| Metric::time(name, "seconds", s.min, s.median, s.max);
        vec![
            t("kernel_seconds", &self.kernel_seconds),
            t("wall_seconds", &self.wall_seconds),
            Metric::error("max_abs_error", "abs", self.max_abs_error),
            Metric::error("max_rel_error", "rel", self.max_rel_error),
        ]
    }
}

/// How many lights of a kind the specialized kernel's loops spell out
/// (`wgsl::unroll_tier`), for the device line; nothing for the uber kernel.
fn spelled_out(scene: &Scene, items: usize, kernel: Kernel, gpu: &Gpu) -> String {
    if kernel != Kernel::Specialized {
        return String::new();
    }
    let tier = crate::kernel::wgsl::unroll_tier(
        Some(&Features::of(scene)),
        gpu.vertex_points().count(),
        items,
        gpu.spell_out_min_items(),
    );
    format!(
        ", light loops spelled out up to {} lights of a kind",
        crate::kernel::wgsl::UNROLL_TIERS[tier]
    )
}

/// The result before timing: what was run, nothing measured.
fn empty_result(
    scene: &Scene,
    scene_label: &str,
    points: &Points,
    backend: Backend,
    options: &BenchOptions,
) -> BenchResult {
    let zero = Spread {
        median: 0.0,
        min: 0.0,
        max: 0.0,
    };
    let device = match backend {
        Backend::Gpu(g) => {
            // The tuning's points per invocation is the chosen count; a scene
            // past the loop budget runs fewer.
            format!(
                "{}, {}{}",
                describe_adapter(g.adapter_info()),
                g.tuning().describe(),
                spelled_out(scene, points.len(), options.variant.kernel, g),
            )
        }
        Backend::CpuSimd => format!(
            "{} rayon threads{}",
            rayon::current_num_threads(),
            crate::eval::cpu_simd::describe()
        ),
        _ => format!("{} rayon threads", rayon::current_num_threads()),
    };
    BenchResult {
        provenance: crate::study::provenance::Provenance::now("bench", backend.gpu()),
        workload: crate::study::provenance::WorkloadId::new(
            "bench",
            scene,
            points,
            &options.variant.name(),
        ),
        metrics: Vec::new(),
        scene: scene_label.to_string(),
        features: Features::of(scene).describe(),
        points: points.len(),
        lights: scene.lights.len(),
        backend: backend.name().to_string(),
        device,
        variant: options.variant.name(),
        runs: options.runs.max(1),
        kernel_seconds: zero,
        kernel_timer: "wall".into(),
        wall_seconds: zero,
        upload_seconds: None,
        first_dispatch_seconds: None,
        readback_seconds: None,
        pipeline_seconds: None,
        vertex_lights_per_second: 0.0,
        points_per_second: 0.0,
        sampled_points: 0,
        max_abs_error: 0.0,
        max_rel_error: 0.0,
        roofline: None,
        copy_fraction: None,
        flops_per_vertex_light: None,
    }
}

/// cpu and cpu-simd: the whole call, timed after a warm-up.
fn time_cpu(
    backend: Backend,
    scene: &Scene,
    points: &Points,
    options: &BenchOptions,
    result: &mut BenchResult,
) -> Result<Vec<[f32; 3]>> {
    // Packed once, outside the timed calls, as the gpu's upload is.
    let packed = PackedScene::new(scene);
    let run = || {
        let colors = backend.evaluate_packed(scene, &packed, points, options.variant)?;
        Ok::<_, Error>(colors.into_f32())
    };
    let _warm = run()?;
    let mut times = Vec::with_capacity(result.runs);
    let mut out = Vec::new();
    for _ in 0..result.runs {
        let start = Instant::now();
        out = run()?;
        times.push(start.elapsed());
    }
    result.wall_seconds = Spread::of(times);
    result.kernel_seconds = result.wall_seconds;
    Ok(out)
}

/// gpu: data resident, each dispatch timed by timestamp queries where the device
/// has them (else submit → completion), plus upload, first dispatch and readback.
fn time_gpu(
    g: &Gpu,
    scene: &Scene,
    points: &Points,
    options: &BenchOptions,
    result: &mut BenchResult,
) -> Result<Vec<[f32; 3]>> {
    let runs = result.runs;
    let start = Instant::now();
    let job = g.upload_with(scene, points, options.variant)?;
    g.wait_idle()?;
    let compile = job.compile_time();
    result.pipeline_seconds = compile.map(|c| c.as_secs_f64());
    result.upload_seconds =
        Some((start.elapsed().saturating_sub(compile.unwrap_or_default())).as_secs_f64());
    result.first_dispatch_seconds = Some(job.dispatch()?.as_secs_f64());
    let mut wall = Vec::with_capacity(runs);
    let mut device = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = job.dispatch_timed()?;
        wall.push(t.wall);
        device.extend(t.device);
    }
    result.wall_seconds = Spread::of(wall);
    if device.len() == runs {
        result.kernel_seconds = Spread::of(device);
        result.kernel_timer = if g.adapter_info().device_type == wgpu::DeviceType::Cpu {
            "timestamp-query (host clock)".into()
        } else {
            "timestamp-query".into()
        };
    } else {
        result.kernel_seconds = result.wall_seconds;
    }
    let start = Instant::now();
    let out = job.read()?;
    result.readback_seconds = Some(start.elapsed().as_secs_f64());
    if options.roofline {
        result.roofline = Some(g.roofline(points.len(), runs)?);
    }
    Ok(out)
}

/// Throughputs from the median kernel time, and the roofline fractions.
fn rates(result: &mut BenchResult, scene: &Scene, points: &Points) {
    let t = result.kernel_seconds.median.max(1e-12);
    result.points_per_second = points.len() as f64 / t;
    result.vertex_lights_per_second = (points.len() * scene.lights.len()) as f64 / t;
    if let Some(r) = &result.roofline {
        result.copy_fraction = Some(result.points_per_second / r.copy_items_per_second);
        if result.vertex_lights_per_second > 0.0 {
            result.flops_per_vertex_light =
                Some(r.fma_flops_per_second / result.vertex_lights_per_second);
        }
    }
}

/// Checks every `step`-th of `colors` (computed by `variant` for `points`) against
/// its derived bound, failing with the first point outside it (or NaN), and
/// measures the sample's error against the reference; `what` names the run.
pub fn check_sample(
    scene: &Scene,
    points: &Points,
    colors: &[[f32; 3]],
    variant: Variant,
    step: usize,
    what: &str,
) -> Result<(usize, ErrorStats)> {
    if colors.len() != points.len() {
        return Err(Error::Check(format!(
            "{what}: {} colors for {} points",
            colors.len(),
            points.len()
        )));
    }
    let step = step.max(1);
    let sample = points.every(step);
    let values: Vec<[f32; 3]> = colors.iter().step_by(step).copied().collect();
    let bounds = validate::case_bounds(scene, &sample, variant.numerics);
    for (i, (b, v)) in bounds.iter().zip(&values).enumerate() {
        for (c, (iv, &x)) in b.channels.iter().zip(v).enumerate() {
            if x.is_nan() || (iv.is_bounded() && !iv.contains(x.into())) {
                let p = &sample.positions[i];
                return Err(Error::Check(format!(
                    "{what}: point {} (position {:?}) channel {c}: {x:e} is outside its bound [{:e}, {:e}]",
                    i * step,
                    &p[..3],
                    iv.lo,
                    iv.hi
                )));
            }
        }
    }
    let stats = ErrorStats::compare(&reference::evaluate(scene, &sample), &values);
    Ok((sample.len(), stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::cpu;
    use crate::input::builtin::{default_scene, torus};
    use crate::kernel::features::Kernel;

    #[test]
    fn a_wrong_result_fails_the_check_loudly() {
        let scene = default_scene();
        let points = torus(4096);
        let v = Variant::from(Kernel::Specialized);
        let mut colors = cpu::evaluate_packed(&PackedScene::new(&scene), &points, v);
        assert!(check_sample(&scene, &points, &colors, v, 16, "cpu").is_ok());
        // 1e-3 relative on one sampled point's red channel.
        colors[32][0] *= 1.001;
        let e = check_sample(&scene, &points, &colors, v, 16, "cpu").unwrap_err();
        assert!(matches!(e, Error::Check(_)), "{e}");
        assert!(e.to_string().contains("point 32"), "{e}");
    }

    #[test]
    fn cpu_bench_throughput_is_work_over_the_median_kernel_time() {
        let scene = default_scene();
        let points = torus(2048);
        let options = BenchOptions {
            runs: 3,
            ..BenchOptions::default()
        };
        let r = run_bench(&scene, "built-in", &points, Backend::Cpu, &options).unwrap();
        let k = r.kernel_seconds;
        assert!(
            k.min <= k.median && k.median <= k.max && k.min > 0.0,
            "{k:?}"
        );
        let expected = (2048 * 4) as f64 / k.median;
        assert!((r.vertex_lights_per_second / expected - 1.0).abs() < 1e-12);
        assert_eq!(r.sampled_points, 16);
        assert!(r.max_abs_error < 1e-4);
    }
}
