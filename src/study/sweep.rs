//! `lightbench sweep`: cost against light count, brute force against culled at
//! several ε, each with its measured error against the unculled f64 reference.

use std::time::{Duration, Instant};

use serde::Serialize;

use crate::cull::{self, CullOptions, CullScene};
use crate::error::{Error, Result};
use crate::eval::cpu::{self, listed};
use crate::eval::{reference, Backend, Domain};
use crate::gpu::TexelOptions;
use crate::input::city::{city, CityLayout, CityOptions};
use crate::input::gbuffer::GBuffer;
use crate::input::points::Points;
use crate::kernel::features::Kernel;
use crate::kernel::pack::PackedScene;
use crate::scene::{Gamma, Scene};
use crate::study::timing::{timed, timed_with};

/// Where the lights come from.
#[derive(Debug, Clone)]
pub enum SweepInput {
    /// The city generator: N lamps over a ground of `points` vertices.
    City {
        points: usize,
        seed: u64,
        layout: CityLayout,
    },
    /// A scene's first N lights over the given points.
    Scene { scene: Box<Scene>, points: Points },
}

#[derive(Debug, Clone)]
pub struct SweepOptions {
    pub domain: Domain,
    pub lights: Vec<usize>,
    pub epsilons: Vec<f64>,
    /// Timed runs per configuration (the median is kept).
    pub runs: usize,
    /// Points whose error is measured (spread evenly over the input).
    pub sample: usize,
    /// Brute force estimated to take longer than this is not run: its time is
    /// estimated from a run over a subsample of the points, and marked so.
    pub brute_budget: Duration,
    /// Points per Morton bin, per vertex ([`cull::BIN_POINTS`] by default).
    pub bin_points: usize,
}

/// `--brute-budget`'s default.
pub const DEFAULT_BRUTE_BUDGET: Duration = Duration::from_secs(60);
/// Vertex-lights of the subsample brute force is timed on when it may exceed
/// the budget (about a second on this project's 2-core machine), between
/// [`BRUTE_SUBSAMPLE_MIN`] and [`BRUTE_SUBSAMPLE_MAX`] points.
pub const BRUTE_SUBSAMPLE_WORK: usize = 1 << 26;
pub const BRUTE_SUBSAMPLE_MIN: usize = 256;
pub const BRUTE_SUBSAMPLE_MAX: usize = 16384;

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
    /// Both: the cost of a frame (medians).
    pub frame_seconds: f64,
    /// The fastest and slowest frame: the lists' and the shading's fastest (or
    /// slowest) runs added.
    pub frame_seconds_min: f64,
    pub frame_seconds_max: f64,
    /// Sorting the points into bins, once per point set (not part of a frame).
    pub binning_seconds: f64,
    /// Point and spot lights evaluated per point, on average.
    pub mean_lights_per_point: f64,
    /// Frame time per vertex-light of the brute force (points × lights), ns.
    pub ns_per_vertex_light: f64,
    /// Brute force only: not run, because it was estimated to exceed the
    /// budget; its times are the subsample's scaled to every point, and its
    /// error is not measured (NaN; null in JSON).
    pub estimated: bool,
    /// Culled: light indices in every bin's list together (0 for brute force).
    pub list_entries: usize,
    /// Culled: this light count's [`cull::epsilon_floor`] (0 for brute force).
    pub epsilon_floor: f64,
    /// What the frame's data take: points (position, normal, color: 48 B each),
    /// lights (96 B each, plus 32 B of peaks when culled), bins (64 B each),
    /// list entries (4 B each), and the light hierarchy (on the cpu 152 B a
    /// node, on the gpu 80 B; 4 B a light for the leaf order).
    pub memory_bytes: u64,
    pub max_abs_error: f64,
    pub sampled_points: usize,
}

/// Bytes of a frame's data: see [`SweepRow::memory_bytes`].
fn memory_bytes(points: usize, lights: usize, culled: Option<(usize, usize, usize)>) -> u64 {
    let light = std::mem::size_of::<crate::kernel::layout::LightData>();
    let base = points * 48 + lights * light;
    let extra = culled.map_or(0, |(bins, entries, tree)| {
        lights * std::mem::size_of::<crate::kernel::layout::LightPeaks>()
            + bins * std::mem::size_of::<crate::kernel::layout::BinBounds>()
            + entries * 4
            + tree
    });
    (base + extra) as u64
}

/// The scene and points of one row, with the output transfer set to none: ε and
/// the measured errors are in linear color units.
fn input_for(input: &SweepInput, lights: usize) -> Result<(Scene, Points)> {
    let (mut scene, points) = match input {
        SweepInput::City {
            points,
            seed,
            layout,
        } => city(&CityOptions {
            lights,
            points: *points,
            seed: *seed,
            spot_fraction: 0.0,
            layout: *layout,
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

/// Runs the sweep on `backend` (cpu or gpu); brute force and culled use the same
/// kernel family, so the two differ only in the lights they visit. `progress` is
/// called after each row. On the gpu each pass is warmed up once first (driver
/// compilation), and times are submit → completion.
pub fn run(
    input: &SweepInput,
    backend: Backend,
    options: &SweepOptions,
    mut progress: impl FnMut(&SweepRow),
) -> Result<Vec<SweepRow>> {
    if !matches!(backend, Backend::Cpu | Backend::Gpu(_)) {
        return Err(Error::input(
            "command line",
            "--backend",
            "sweep times cpu or gpu",
        ));
    }
    let mut rows = Vec::new();
    let mut push = |row: SweepRow| {
        progress(&row);
        rows.push(row);
    };
    for &n in &options.lights {
        let frame = Frame::new(input, n, options)?;
        push(frame.brute_force(backend, options)?);
        let start = Instant::now();
        let bins = match options.domain {
            Domain::Texel => cull::tile_bins(&frame.gbuffer).1,
            Domain::Vertex => cull::bin_points_sized(&frame.points, options.bin_points),
        };
        let binning = start.elapsed();
        let floor = cull::epsilon_floor(&CullScene::new(&frame.scene), &bins);
        for &epsilon in &options.epsilons {
            let mut row = frame.culled(backend, &bins, binning, epsilon, options)?;
            row.epsilon_floor = floor;
            push(row);
        }
    }
    Ok(rows)
}

/// One light count's inputs: the scene, the points (per texel: the G-buffer's
/// surface texels), and what the rows are measured over.
struct Frame {
    scene: Scene,
    points: Points,
    /// The points as a G-buffer (the city's ground grid is row-major with this width).
    gbuffer: GBuffer,
    /// Per texel: the G-buffer index of each surface texel in `points`.
    texels: Option<Vec<u32>>,
    /// Every `step`-th point is checked against the f64 reference.
    step: usize,
    lights: usize,
}

impl Frame {
    fn new(input: &SweepInput, lights: usize, options: &SweepOptions) -> Result<Frame> {
        let (scene, points) = input_for(input, lights)?;
        let width = (points.len() as f64).sqrt().ceil().max(1.0) as u32;
        let gbuffer = GBuffer::from_points(&points, width);
        let (points, texels) = match options.domain {
            Domain::Texel => {
                let (p, t) = cull::gbuffer_points(&gbuffer);
                (p, Some(t))
            }
            Domain::Vertex => (points, None),
        };
        let step = points.len().div_ceil(options.sample.max(1));
        Ok(Frame {
            scene,
            points,
            gbuffer,
            texels,
            step,
            lights,
        })
    }

    /// Per texel, the surface texels' colors of a whole G-buffer's.
    fn at_surface(&self, colors: Vec<[f32; 3]>) -> Vec<[f32; 3]> {
        match &self.texels {
            Some(t) => t.iter().map(|&t| colors[t as usize]).collect(),
            None => colors,
        }
    }

    /// Points × lights: what ns per vertex-light divides by.
    fn work(&self) -> f64 {
        (self.points.len() * self.lights.max(1)) as f64
    }

    /// Brute force's row when it would exceed the budget: timed over an even
    /// subsample of the points ([`BRUTE_SUBSAMPLE_WORK`] vertex-lights; per
    /// vertex, in both domains) and scaled to every point. `None` when it fits
    /// the budget (or is small enough, under 10⁹ vertex-lights, not to need the
    /// check).
    fn brute_estimate(&self, backend: Backend, options: &SweepOptions) -> Result<Option<SweepRow>> {
        let points = &self.points;
        let size = (BRUTE_SUBSAMPLE_WORK / self.lights.max(1))
            .clamp(BRUTE_SUBSAMPLE_MIN, BRUTE_SUBSAMPLE_MAX);
        if self.work() < 1e9 || points.len() <= size {
            return Ok(None);
        }
        let step = points.len().div_ceil(size);
        let mut sub = Points::with_capacity(size);
        for i in (0..points.len()).step_by(step) {
            let (p, n) = (points.positions[i], points.normals[i]);
            sub.push([p[0], p[1], p[2]], [n[0], n[1], n[2]]);
        }
        let packed = PackedScene::new(&self.scene);
        let t = match backend {
            Backend::Gpu(gpu) => {
                let job = gpu.upload(&self.scene, &sub)?;
                timed_with(options.runs, true, || Ok(((), job.dispatch()?)))?.1
            }
            _ => {
                timed(options.runs, || {
                    cpu::evaluate_packed(&packed, &sub, Kernel::Specialized)
                })
                .1
            }
        };
        let scale = points.len() as f64 / sub.len() as f64;
        let seconds = |d: Duration| d.as_secs_f64() * scale;
        if seconds(t.median) <= options.brute_budget.as_secs_f64() {
            return Ok(None);
        }
        let cullable = self.lights - packed.params.counts[0] as usize;
        Ok(Some(SweepRow {
            lights: self.lights,
            points: points.len(),
            epsilon: None,
            list_seconds: 0.0,
            shade_seconds: seconds(t.median),
            frame_seconds: seconds(t.median),
            frame_seconds_min: seconds(t.min),
            frame_seconds_max: seconds(t.max),
            binning_seconds: 0.0,
            mean_lights_per_point: cullable as f64,
            ns_per_vertex_light: seconds(t.median) * 1e9 / self.work(),
            estimated: true,
            list_entries: 0,
            epsilon_floor: 0.0,
            memory_bytes: memory_bytes(points.len(), self.lights, None),
            max_abs_error: f64::NAN,
            sampled_points: 0,
        }))
    }

    fn brute_force(&self, backend: Backend, options: &SweepOptions) -> Result<SweepRow> {
        if let Some(row) = self.brute_estimate(backend, options)? {
            return Ok(row);
        }
        let (scene, points, g) = (&self.scene, &self.points, &self.gbuffer);
        let packed = PackedScene::new(scene);
        let texel = self.texels.is_some();
        let (colors, shade) = match (backend, texel) {
            (Backend::Gpu(gpu), false) => {
                let job = gpu.upload(scene, points)?;
                let ((), t) = timed_with(options.runs, true, || Ok(((), job.dispatch()?)))?;
                (job.read()?, t)
            }
            (Backend::Gpu(gpu), true) => {
                let job = gpu.upload_texels(scene, g, &TexelOptions::default())?;
                let ((), t) = timed_with(options.runs, true, || Ok(((), job.dispatch()?)))?;
                (job.read()?.rgb().expect("float output"), t)
            }
            (_, false) => timed(options.runs, || {
                cpu::evaluate_packed(&packed, points, Kernel::Specialized)
            }),
            (_, true) => timed(options.runs, || {
                cpu::evaluate_texels(&packed, g, Kernel::Specialized)
            }),
        };
        let colors = self.at_surface(colors);
        let (err, sampled) = sampled_error(scene, points, &colors, self.step);
        let cullable = self.lights - packed.params.counts[0] as usize;
        Ok(SweepRow {
            lights: self.lights,
            points: points.len(),
            epsilon: None,
            list_seconds: 0.0,
            shade_seconds: shade.median.as_secs_f64(),
            frame_seconds: shade.median.as_secs_f64(),
            frame_seconds_min: shade.min.as_secs_f64(),
            frame_seconds_max: shade.max.as_secs_f64(),
            binning_seconds: 0.0,
            mean_lights_per_point: cullable as f64,
            ns_per_vertex_light: shade.median.as_secs_f64() * 1e9 / self.work(),
            estimated: false,
            list_entries: 0,
            epsilon_floor: 0.0,
            memory_bytes: memory_bytes(points.len(), self.lights, None),
            max_abs_error: err,
            sampled_points: sampled,
        })
    }

    fn culled(
        &self,
        backend: Backend,
        bins: &cull::Bins,
        binning: Duration,
        epsilon: f64,
        options: &SweepOptions,
    ) -> Result<SweepRow> {
        let (scene, points) = (&self.scene, &self.points);
        let opts = CullOptions::new(epsilon);
        let (colors, list_time, shade, mean, entries, tree) = match backend {
            Backend::Gpu(gpu) => {
                let mut job = match self.texels {
                    Some(_) => gpu.upload_texels_culled(scene, &self.gbuffer, &opts)?,
                    None => gpu.upload_culled(scene, points, bins, &opts)?,
                };
                // The gpu builds its lists through the hierarchy (uploaded
                // with the scene, once per scene, not timed).
                let ((), list_time) =
                    timed_with(options.runs, true, || Ok(((), job.build_lists()?)))?;
                let ((), shade) = timed_with(options.runs, true, || Ok(((), job.dispatch()?)))?;
                let entries = job.lists()?.lights.len();
                let colors = self.at_surface(job.read()?);
                let tree = job.tree_bytes();
                (colors, list_time, shade, job.mean_list(), entries, tree)
            }
            _ => {
                let cs = CullScene::new(scene);
                // Built once per scene, as the binning is per point set: not timed.
                let tree = cs.tree().bytes();
                let (lists, list_time) =
                    timed(options.runs, || cull::build_lists(&cs, bins, &opts));
                let (colors, shade) = timed(options.runs, || {
                    listed::shade_binned(&cs, points, bins, &lists)
                });
                let mean = cull::mean_per_point(bins, &lists);
                (colors, list_time, shade, mean, lists.lights.len(), tree)
            }
        };
        let (err, sampled) = sampled_error(scene, points, &colors, self.step);
        let frame = list_time.median + shade.median;
        Ok(SweepRow {
            lights: self.lights,
            points: points.len(),
            epsilon: Some(epsilon),
            list_seconds: list_time.median.as_secs_f64(),
            shade_seconds: shade.median.as_secs_f64(),
            frame_seconds: frame.as_secs_f64(),
            frame_seconds_min: (list_time.min + shade.min).as_secs_f64(),
            frame_seconds_max: (list_time.max + shade.max).as_secs_f64(),
            binning_seconds: binning.as_secs_f64(),
            mean_lights_per_point: mean,
            ns_per_vertex_light: frame.as_secs_f64() * 1e9 / self.work(),
            estimated: false,
            list_entries: entries,
            epsilon_floor: 0.0,
            memory_bytes: memory_bytes(
                points.len(),
                self.lights,
                Some((bins.len(), entries, tree)),
            ),
            max_abs_error: err,
            sampled_points: sampled,
        })
    }
}
