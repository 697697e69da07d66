//! The main job: what `lightbench` with no arguments measures and prints.
//!
//! Cost per vertex-light is marginal: (median time with K lights of one kind −
//! median time with no lights) / (vertices · K), so loads, normalization, gamma
//! and stores, which every kind pays once per vertex, are reported separately.
//! Every timed result is also checked against the reference on a subsample.

use std::fmt;
use std::time::{Duration, Instant};

use crate::accuracy::ErrorStats;
use crate::builtin::{self, Kind};
use crate::error::Result;
use crate::gpu::{describe_adapter, Gpu};
use crate::model::PackedScene;
use crate::points::Points;
use crate::scene::Scene;
use crate::{cpu, reference};

#[derive(Debug, Clone)]
pub struct MainJobOptions {
    /// Vertices of the procedural torus.
    pub vertices: usize,
    /// Lights of one kind in each cost scene.
    pub lights_per_kind: usize,
    /// Timed runs per measurement (after one warm-up run); the median is reported.
    pub runs: usize,
    /// Every `sample_step`-th vertex is checked against the reference.
    pub sample_step: usize,
}

impl Default for MainJobOptions {
    fn default() -> Self {
        MainJobOptions {
            vertices: 1 << 20,
            lights_per_kind: 8,
            runs: 5,
            sample_step: 128,
        }
    }
}

/// One backend's measurement of one scene.
#[derive(Debug, Clone, Copy)]
pub struct Measured {
    /// Median wall time of one evaluation of all vertices.
    pub median: Duration,
    /// Error against the reference on the subsample.
    pub error: ErrorStats,
}

/// Marginal cost of one light kind.
#[derive(Debug, Clone)]
pub struct KindCost {
    pub kind: Kind,
    pub cpu: Measured,
    pub gpu: Option<Measured>,
}

#[derive(Debug, Clone)]
pub struct MainJobReport {
    pub options: MainJobOptions,
    pub device: Option<String>,
    pub cpu_threads: usize,
    /// The no-light scene: per-vertex fixed cost.
    pub baseline_cpu: Measured,
    pub baseline_gpu: Option<Measured>,
    pub costs: Vec<KindCost>,
    /// The default scene (one light of each kind): error of each backend.
    pub default_cpu: Measured,
    pub default_gpu: Option<Measured>,
    pub sample_points: usize,
}

fn median(mut runs: Vec<Duration>) -> Duration {
    runs.sort();
    runs[runs.len() / 2]
}

/// The subsample's reference colors, and where its points sit in the full set.
struct Sample {
    step: usize,
    points: Points,
}

impl Sample {
    fn error(&self, scene: &Scene, full: &[[f32; 3]]) -> ErrorStats {
        let reference = reference::evaluate(scene, &self.points);
        let values: Vec<[f32; 3]> = full.iter().step_by(self.step).copied().collect();
        ErrorStats::compare(&reference, &values)
    }
}

fn measure_cpu(scene: &Scene, points: &Points, runs: usize, sample: &Sample) -> Measured {
    let packed = PackedScene::new(scene);
    let mut out = cpu::evaluate_packed(&packed, points); // warm-up
    let times = (0..runs)
        .map(|_| {
            let start = Instant::now();
            out = cpu::evaluate_packed(&packed, points);
            start.elapsed()
        })
        .collect();
    Measured {
        median: median(times),
        error: sample.error(scene, &out),
    }
}

fn measure_gpu(
    gpu: &Gpu,
    scene: &Scene,
    points: &Points,
    runs: usize,
    sample: &Sample,
) -> Result<Measured> {
    let job = gpu.upload(scene, points)?;
    job.dispatch()?; // warm-up: first dispatch pays shader JIT and lazy buffer zeroing
    let times = (0..runs)
        .map(|_| job.dispatch())
        .collect::<Result<Vec<_>>>()?;
    let out = job.read()?;
    Ok(Measured {
        median: median(times),
        error: sample.error(scene, &out),
    })
}

/// Runs the main job; `gpu: None` measures the CPU only.
pub fn run_main_job(gpu: Option<&Gpu>, options: &MainJobOptions) -> Result<MainJobReport> {
    let options = MainJobOptions {
        vertices: options.vertices.max(1),
        lights_per_kind: options.lights_per_kind.max(1),
        runs: options.runs.max(1),
        sample_step: options.sample_step.max(1),
    };
    let points = builtin::torus(options.vertices);
    let sample = Sample {
        step: options.sample_step,
        points: points.every(options.sample_step),
    };
    let base = builtin::default_scene();
    let runs = options.runs;
    let both = |scene: &Scene| -> Result<(Measured, Option<Measured>)> {
        let c = measure_cpu(scene, &points, runs, &sample);
        let g = gpu
            .map(|g| measure_gpu(g, scene, &points, runs, &sample))
            .transpose()?;
        Ok((c, g))
    };
    let (default_cpu, default_gpu) = both(&base)?;
    let (baseline_cpu, baseline_gpu) = both(&Scene {
        lights: Vec::new(),
        ..base.clone()
    })?;
    let mut costs = Vec::new();
    for kind in Kind::ALL {
        let scene = builtin::single_kind_scene(&base, kind, options.lights_per_kind);
        let (cpu, gpu) = both(&scene)?;
        costs.push(KindCost { kind, cpu, gpu });
    }
    Ok(MainJobReport {
        device: gpu.map(|g| describe_adapter(g.adapter_info())),
        cpu_threads: rayon::current_num_threads(),
        baseline_cpu,
        baseline_gpu,
        costs,
        default_cpu,
        default_gpu,
        sample_points: sample.points.len(),
        options,
    })
}

impl MainJobReport {
    /// Marginal nanoseconds per vertex-light of `m` over `baseline`.
    pub fn ns_per_vertex_light(&self, m: &Measured, baseline: &Measured) -> f64 {
        let extra = m.median.as_secs_f64() - baseline.median.as_secs_f64();
        extra * 1e9 / (self.options.vertices as f64 * self.options.lights_per_kind as f64)
    }

    fn ns_per_vertex(&self, m: &Measured) -> f64 {
        m.median.as_secs_f64() * 1e9 / self.options.vertices as f64
    }
}

fn opt(v: Option<String>) -> String {
    v.unwrap_or_else(|| "n/a".into())
}

impl fmt::Display for MainJobReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let o = &self.options;
        writeln!(
            f,
            "lightbench: per-vertex lighting of a procedural torus, {} vertices",
            o.vertices
        )?;
        match &self.device {
            Some(d) => writeln!(f, "gpu: {d}")?,
            None => writeln!(f, "gpu: none (no adapter; CPU only)")?,
        }
        let lp = std::env::var("LP_NUM_THREADS").unwrap_or_else(|_| "unset".into());
        writeln!(
            f,
            "cpu: f32, {} rayon threads; LP_NUM_THREADS={lp} (lavapipe's thread count)",
            self.cpu_threads
        )?;
        writeln!(f)?;
        writeln!(
            f,
            "Cost per vertex-light, ns (marginal over a no-light run; {} lights of one kind; median of {} runs; gpu: submit→done wall time, data resident)",
            o.lights_per_kind, o.runs
        )?;
        writeln!(
            f,
            "  {:<16} {:>10} {:>10}   {:>12} {:>12}",
            "kind", "cpu", "gpu", "cpu max err", "gpu max err"
        )?;
        for c in &self.costs {
            writeln!(
                f,
                "  {:<16} {:>10.3} {:>10}   {:>12.3e} {:>12}",
                c.kind.name(),
                self.ns_per_vertex_light(&c.cpu, &self.baseline_cpu),
                opt(c
                    .gpu
                    .as_ref()
                    .zip(self.baseline_gpu.as_ref())
                    .map(|(g, b)| { format!("{:.3}", self.ns_per_vertex_light(g, b)) })),
                c.cpu.error.max_abs,
                opt(c.gpu.map(|g| format!("{:.3e}", g.error.max_abs))),
            )?;
        }
        writeln!(
            f,
            "  {:<16} {:>10.3} {:>10}   (ns per vertex, no lights: loads, normalize, gamma, store)",
            "fixed cost",
            self.ns_per_vertex(&self.baseline_cpu),
            opt(self
                .baseline_gpu
                .map(|g| format!("{:.3}", self.ns_per_vertex(&g)))),
        )?;
        writeln!(f)?;
        writeln!(
            f,
            "Error against the f64 reference, default scene (one light of each kind), {} sampled vertices",
            self.sample_points
        )?;
        writeln!(
            f,
            "  {:<8} {:>12} {:>12} {:>12} {:>10}",
            "backend", "max abs", "max rel", "mean abs", "non-finite"
        )?;
        let mut row = |name: &str, m: &Measured| {
            writeln!(
                f,
                "  {:<8} {:>12.3e} {:>12.3e} {:>12.3e} {:>10}",
                name, m.error.max_abs, m.error.max_rel, m.error.mean_abs, m.error.non_finite
            )
        };
        row("cpu", &self.default_cpu)?;
        if let Some(g) = &self.default_gpu {
            row("gpu", g)?;
        }
        Ok(())
    }
}
