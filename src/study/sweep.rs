//! `lightbench sweep`: cost against light count, brute force against culled at
//! several ε, each with its measured error against the unculled f64 reference.

use std::time::{Duration, Instant};

use serde::Serialize;

use crate::cull::{self, CullOptions, CullScene};
use crate::error::{Error, Result};
use crate::eval::reference;
use crate::gpu::{Gpu, TexelOptions};
use crate::input::city::{city, CityOptions};
use crate::input::gbuffer::GBuffer;
use crate::input::points::Points;
use crate::kernel::features::Kernel;
use crate::kernel::pack::PackedScene;
use crate::scene::{Gamma, Scene};

/// Where the lights come from.
#[derive(Debug, Clone)]
pub enum SweepInput {
    /// The city generator: N lamps over a ground of `points` vertices.
    City { points: usize, seed: u64 },
    /// A scene's first N lights over the given points.
    Scene { scene: Box<Scene>, points: Points },
}

/// Which evaluator a sweep times.
#[derive(Debug, Clone, Copy)]
pub enum SweepBackend<'g> {
    /// The scalar specialized kernel (`cpu`), brute force and culled alike.
    Cpu,
    /// The specialized vertex kernel, and the device-built lists with `listed.wgsl`.
    Gpu(&'g Gpu),
}

/// Per vertex (Morton bins) or per texel (the points laid out row-major as a
/// square-ish G-buffer, 16×16 tiles).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepDomain {
    Vertex,
    Texel,
}

#[derive(Debug, Clone)]
pub struct SweepOptions {
    pub domain: SweepDomain,
    pub lights: Vec<usize>,
    pub epsilons: Vec<f64>,
    /// Timed runs per configuration (the median is kept).
    pub runs: usize,
    /// Points whose error is measured (spread evenly over the input).
    pub sample: usize,
}

/// One configuration's measurements. Times in seconds.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    pub lights: usize,
    pub points: usize,
    /// `None`: brute force.
    pub epsilon: Option<f64>,
    /// Building the bins' light lists (0 for brute force).
    pub list_seconds: f64,
    /// The lighting pass.
    pub shade_seconds: f64,
    /// Both: the cost of a frame.
    pub frame_seconds: f64,
    /// Sorting the points into bins, once per point set (not part of a frame).
    pub binning_seconds: f64,
    /// Point and spot lights evaluated per point, on average.
    pub mean_lights_per_point: f64,
    /// Frame time per vertex-light of the brute force (points × lights), ns.
    pub ns_per_vertex_light: f64,
    pub max_abs_error: f64,
    pub sampled_points: usize,
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// `timed_with` for a call timed here by the wall clock, without a warm-up.
fn timed<T>(runs: usize, mut f: impl FnMut() -> T) -> (T, Duration) {
    let clocked = || {
        let start = Instant::now();
        let v = f();
        Ok((v, start.elapsed()))
    };
    timed_with(runs, false, clocked).expect("a clocked call cannot fail")
}

/// The scene and points of one row, with the output transfer set to none: ε and
/// the measured errors are in linear color units.
fn input_for(input: &SweepInput, lights: usize) -> Result<(Scene, Points)> {
    let (mut scene, points) = match input {
        SweepInput::City { points, seed } => city(&CityOptions {
            lights,
            points: *points,
            seed: *seed,
            spot_fraction: 0.0,
        }),
        SweepInput::Scene { scene, points } => {
            if scene.lights.len() < lights {
                return Err(Error::input(
                    "command line",
                    "--lights",
                    format!(
                        "{lights} lights asked for, but the scene has only {}",
                        scene.lights.len()
                    ),
                ));
            }
            let mut s = Scene::clone(scene);
            s.lights.truncate(lights);
            (s, points.clone())
        }
    };
    if points.is_empty() {
        return Err(Error::input(
            "command line",
            "--points",
            "no points to evaluate",
        ));
    }
    scene.gamma = Gamma::None;
    Ok((scene, points))
}

/// The max error over the sampled points against the unculled f64 reference.
fn sampled_error(scene: &Scene, points: &Points, colors: &[[f32; 3]], step: usize) -> (f64, usize) {
    use rayon::prelude::*;
    let idx: Vec<usize> = (0..points.len()).step_by(step.max(1)).collect();
    let worst = idx
        .par_iter()
        .map(|&i| {
            let r = reference::shade_index(scene, points, i);
            (0..3)
                .map(|c| (f64::from(colors[i][c]) - r[c]).abs())
                .fold(0.0, f64::max)
        })
        .reduce(|| 0.0, f64::max);
    (worst, idx.len())
}

/// Times `f` `runs` times (after one untimed warm-up call when `warm`), keeping
/// the last result and the median of the times it reports.
fn timed_with<T>(
    runs: usize,
    warm: bool,
    mut f: impl FnMut() -> Result<(T, Duration)>,
) -> Result<(T, Duration)> {
    if warm {
        f()?;
    }
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..runs.max(1) {
        let (v, t) = f()?;
        last = Some(v);
        times.push(t);
    }
    Ok((last.expect("at least one run"), median(times)))
}

/// Runs the sweep on `backend`; brute force and culled use the same kernel
/// family, so the two differ only in the lights they visit. `progress` is called
/// after each row. On the gpu each pass is warmed up once first (driver
/// compilation), and times are submit → completion.
pub fn run(
    input: &SweepInput,
    backend: SweepBackend,
    options: &SweepOptions,
    mut progress: impl FnMut(&SweepRow),
) -> Result<Vec<SweepRow>> {
    let mut rows = Vec::new();
    for &n in &options.lights {
        let (scene, points) = input_for(input, n)?;
        let texel = options.domain == SweepDomain::Texel;
        // Per texel: the points as a G-buffer (the city's ground grid is row-major
        // with this width), evaluated and checked at its surface texels.
        let width = (points.len() as f64).sqrt().ceil().max(1.0) as u32;
        let g = GBuffer::from_points(&points, width);
        let (points, texels) = if texel {
            cull::gbuffer_points(&g)
        } else {
            let all = (0..points.len() as u32).collect();
            (points, all)
        };
        let at_surface = |colors: Vec<[f32; 3]>| -> Vec<[f32; 3]> {
            if texel {
                texels.iter().map(|&t| colors[t as usize]).collect()
            } else {
                colors
            }
        };
        let step = points.len().div_ceil(options.sample.max(1));
        let work = (points.len() * n.max(1)) as f64;
        let packed = PackedScene::new(&scene);
        let (colors, shade) = match (backend, texel) {
            (SweepBackend::Cpu, false) => timed(options.runs, || {
                crate::eval::cpu::evaluate_packed(&packed, &points, Kernel::Specialized)
            }),
            (SweepBackend::Cpu, true) => timed(options.runs, || {
                crate::eval::cpu::evaluate_texels(&packed, &g, Kernel::Specialized)
            }),
            (SweepBackend::Gpu(gpu), false) => {
                let job = gpu.upload(&scene, &points)?;
                let ((), t) = timed_with(options.runs, true, || Ok(((), job.dispatch()?)))?;
                (job.read()?, t)
            }
            (SweepBackend::Gpu(gpu), true) => {
                let job = gpu.upload_texels(&scene, &g, &TexelOptions::default())?;
                let ((), t) = timed_with(options.runs, true, || Ok(((), job.dispatch()?)))?;
                let rgb = job.read()?.rgb().expect("float output");
                (rgb, t)
            }
        };
        let colors = at_surface(colors);
        let (err, sampled) = sampled_error(&scene, &points, &colors, step);
        let cullable = n - packed.params.counts[0] as usize;
        let row = SweepRow {
            lights: n,
            points: points.len(),
            epsilon: None,
            list_seconds: 0.0,
            shade_seconds: shade.as_secs_f64(),
            frame_seconds: shade.as_secs_f64(),
            binning_seconds: 0.0,
            mean_lights_per_point: cullable as f64,
            ns_per_vertex_light: shade.as_secs_f64() * 1e9 / work,
            max_abs_error: err,
            sampled_points: sampled,
        };
        progress(&row);
        rows.push(row);
        let cs = CullScene::new(&scene);
        let start = Instant::now();
        let bins = if texel {
            cull::tile_bins(&g).1
        } else {
            cull::bin_points(&points)
        };
        let binning = start.elapsed();
        for &epsilon in &options.epsilons {
            let opts = CullOptions::new(epsilon);
            let (colors, list_time, shade, mean) = match backend {
                SweepBackend::Cpu => {
                    let (lists, list_time) =
                        timed(options.runs, || cull::build_lists(&cs, &bins, &opts));
                    let (colors, shade) = timed(options.runs, || {
                        crate::eval::cpu::listed::shade_binned(&cs, &points, &bins, &lists)
                    });
                    let mean = cull::mean_per_point(&bins, &lists);
                    (colors, list_time, shade, mean)
                }
                SweepBackend::Gpu(gpu) => {
                    let mut job = if texel {
                        gpu.upload_texels_culled(&scene, &g, &opts)?
                    } else {
                        gpu.upload_culled(&scene, &points, &bins, &opts)?
                    };
                    let ((), list_time) =
                        timed_with(options.runs, true, || Ok(((), job.build_lists()?)))?;
                    let ((), shade) = timed_with(options.runs, true, || Ok(((), job.dispatch()?)))?;
                    (at_surface(job.read()?), list_time, shade, job.mean_list())
                }
            };
            let (err, sampled) = sampled_error(&scene, &points, &colors, step);
            let frame = list_time + shade;
            let row = SweepRow {
                lights: n,
                points: points.len(),
                epsilon: Some(epsilon),
                list_seconds: list_time.as_secs_f64(),
                shade_seconds: shade.as_secs_f64(),
                frame_seconds: frame.as_secs_f64(),
                binning_seconds: binning.as_secs_f64(),
                mean_lights_per_point: mean,
                ns_per_vertex_light: frame.as_secs_f64() * 1e9 / work,
                max_abs_error: err,
                sampled_points: sampled,
            };
            progress(&row);
            rows.push(row);
        }
    }
    Ok(rows)
}
