//! The main job: what `lightbench` with no arguments measures and prints.
//!
//! Cost per vertex-light (or texel-light) is marginal: (median time with K lights
//! of one kind − median time with no lights) / (points · K), so loads,
//! normalization, gamma and stores, which every kind pays once per point, are
//! reported separately as the fixed cost. The per-texel domain evaluates the
//! same points laid out as a G-buffer, so both domains are compared at equal
//! counts. Every timed result is also checked against the reference.

use std::fmt;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::error::Result;
use crate::eval::cpu;
use crate::eval::display::image_scene;
use crate::eval::reference;
use crate::eval::{shade_texels_8bit, Evaluator};
use crate::gpu::{describe_adapter, Gpu, NormalFormat, TexelOptions};
use crate::input::builtin::{self, Kind};
use crate::input::gbuffer::GBuffer;
use crate::input::points::Points;
use crate::kernel::features::{Kernel, Numerics, Variant};
use crate::kernel::pack::PackedScene;
use crate::numerics::stats::ErrorStats;
use crate::report::image::write_png;
use crate::scene::Scene;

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
    /// Row width of the G-buffer the points are laid out in for the texel domain.
    pub texel_width: u32,
    /// Size of the rendered view of the default scene.
    pub render_size: (u32, u32),
    /// The folder the report is written to (report.md, report.json, results.csv,
    /// SVG plots, render.png); none: nothing is written.
    pub report_dir: Option<PathBuf>,
    /// Vertices of the light-count profile.
    pub profile_vertices: usize,
    /// Point-light counts of the light-count profile.
    pub profile_lights: Vec<usize>,
    /// Vertex counts of the size-scaling run (8 point lights).
    pub sizes: Vec<usize>,
    /// Show a progress bar on stderr (drawn only when stderr is a terminal).
    pub progress: bool,
}

impl Default for MainJobOptions {
    fn default() -> Self {
        MainJobOptions {
            vertices: 1 << 20,
            lights_per_kind: 8,
            runs: 5,
            sample_step: 128,
            texel_width: 1024,
            render_size: (1280, 720),
            report_dir: None,
            profile_vertices: 1 << 16,
            profile_lights: vec![1, 4, 16, 64, 256],
            sizes: vec![10_000, 100_000, 1_000_000, 4_000_000],
            progress: false,
        }
    }
}

/// One backend's measurement of one scene.
#[derive(Debug, Clone, Copy)]
pub struct Measured {
    /// Median wall time of one evaluation of all points.
    pub median: Duration,
    /// Error against the reference (on the subsample, or on every texel of a render).
    pub error: ErrorStats,
    /// gpu: the first (warm-up) dispatch, which pays the driver's shader JIT.
    pub first: Option<Duration>,
    /// gpu: pipeline creation, when this measurement built the pipeline.
    pub compile: Option<Duration>,
}

/// cpu and (when there is one) gpu measurements of one scene.
#[derive(Debug, Clone, Copy)]
pub struct Pair {
    pub cpu: Measured,
    /// The SIMD cpu path, for the specialized precise kernel per vertex.
    pub simd: Option<Measured>,
    pub gpu: Option<Measured>,
}

/// One domain's costs with one kernel: the no-light baseline and each kind with K lights.
#[derive(Debug, Clone)]
pub struct DomainCosts {
    pub variant: Variant,
    pub baseline: Pair,
    pub kinds: Vec<(Kind, Pair)>,
}

/// One backend's measurement of a pair.
pub type Pick = fn(&Pair) -> Option<Measured>;

/// The backends of a [`Pair`], by name.
const BACKENDS: [(&str, Pick); 2] = [("cpu", |p| Some(p.cpu)), ("gpu", |p| p.gpu)];

/// One numerics variant's costs and errors.
#[derive(Debug, Clone)]
pub struct NumericsRow {
    pub numerics: Numerics,
    pub costs: DomainCosts,
    pub default_scene: Pair,
}

/// The rendered view of the default scene.
#[derive(Debug, Clone)]
pub struct RenderReport {
    pub width: u32,
    pub height: u32,
    pub covered: usize,
    pub lights: usize,
    pub backend: &'static str,
    /// Per frame (gpu: kernel only, G-buffer resident), and error on every texel.
    pub measured: Measured,
    /// gpu only: the error with rgba16float normals instead of rgba32float.
    pub f16_normals: Option<ErrorStats>,
    pub png: Option<PathBuf>,
}

#[derive(Debug, Clone)]
pub struct MainJobReport {
    pub options: MainJobOptions,
    pub device: Option<String>,
    /// The gpu's limits that shape the kernels, and whether it has timestamps.
    pub device_limits: Option<String>,
    pub cpu_threads: usize,
    pub vertex_uber: DomainCosts,
    pub vertex: DomainCosts,
    /// Specialized, with the material's specular turned off: directional and point
    /// only, to show how much of a light's cost is the specular term they share.
    pub diffuse_only: DomainCosts,
    pub texel: DomainCosts,
    /// The default scene per vertex: error of each backend on the subsample.
    pub default_scene: Pair,
    /// Per numerics variant (specialized kernel): the per-kind costs and the
    /// default scene's error; precise is `vertex` and `default_scene`.
    pub numerics: Vec<NumericsRow>,
    /// Accumulation error against f64 by light count.
    pub accumulation: Vec<crate::study::validate::AccumulationRow>,
    /// Error at large world offsets, without and with rebasing.
    pub rebase: Vec<crate::study::rebase::RebaseRow>,
    /// Point lights × `options.profile_vertices` vertices, specialized.
    pub light_count: Vec<(usize, Pair)>,
    /// Vertices × 8 point lights, specialized.
    pub sizes: Vec<(usize, Pair)>,
    /// The gpu's copy and fma roofs.
    pub roofline: Option<crate::gpu::Roofline>,
    /// Many lights: the city at `MANY_LIGHTS` lamps, brute force against culled at
    /// ε = 1e-3 (`lightbench sweep` has the full version).
    pub many_lights: Vec<crate::study::sweep::SweepRow>,
    /// The backend the many-light rows ran on.
    pub many_lights_backend: String,
    /// The engines scene under each preset: per-vertex cost on the profile's
    /// torus, and how far its displayed image differs from the lecture's.
    pub presets: Vec<PresetRow>,
    pub sample_points: usize,
    pub render: RenderReport,
}

/// One preset's row of the main job.
#[derive(Debug, Clone)]
pub struct PresetRow {
    pub preset: &'static str,
    /// `Features::describe` of its scene.
    pub models: String,
    pub lights: usize,
    pub pair: Pair,
    /// Against the lecture preset on the built-in view's texels (320×180), f64:
    /// max and mean |difference| of the displayed values.
    pub vs_lecture_max: f64,
    pub vs_lecture_mean: f64,
}

fn median(mut runs: Vec<Duration>) -> Duration {
    runs.sort();
    runs[runs.len() / 2]
}

/// The subsample checked against the reference: every `step`-th point.
struct Sample {
    step: usize,
    points: Points,
}

impl Sample {
    fn error(&self, scene: &Scene, full: &[[f32; 3]]) -> ErrorStats {
        let reference = reference::evaluate(scene, &self.points);
        let values: Vec<[f32; 3]> = full
            .iter()
            .step_by(self.step)
            .take(self.points.len())
            .copied()
            .collect();
        ErrorStats::compare(&reference, &values)
    }
}

struct Domain<'a> {
    points: &'a Points,
    /// `Some` for the texel domain: the points as a G-buffer.
    gbuffer: Option<GBuffer>,
    sample: &'a Sample,
    runs: usize,
}

/// A prepared evaluation: one timed run, and the output of the last run.
type Runner<'a> = Box<dyn FnMut() -> Result<Duration> + 'a>;

/// Runs every runner once to warm up, then `runs` rounds of all runners in turn,
/// so drift in the machine's speed affects every scene alike; returns per runner
/// the warm-up time and the median.
fn interleaved(runs: usize, runners: &mut [Runner]) -> Result<Vec<(Duration, Duration)>> {
    let firsts = runners
        .iter_mut()
        .map(|r| r())
        .collect::<Result<Vec<_>>>()?;
    let mut times = vec![Vec::with_capacity(runs); runners.len()];
    for _ in 0..runs {
        for (t, r) in times.iter_mut().zip(runners.iter_mut()) {
            t.push(r()?);
        }
    }
    Ok(firsts
        .into_iter()
        .zip(times.into_iter().map(median))
        .collect())
}

impl Domain<'_> {
    /// Measures each (scene, kernel) on the cpu and (when there is one) the gpu,
    /// interleaved.
    fn measure_all(&self, gpu: Option<&Gpu>, items: &[(Scene, Variant)]) -> Result<Vec<Pair>> {
        let n = self.points.len();
        let scenes: Vec<&Scene> = items.iter().map(|(s, _)| s).collect();
        let packed: Vec<(PackedScene, Variant)> = items
            .iter()
            .map(|(s, k)| (PackedScene::new(s), *k))
            .collect();
        let outputs: Vec<std::cell::RefCell<Vec<[f32; 3]>>> =
            scenes.iter().map(|_| Default::default()).collect();
        let simd_outputs: Vec<std::cell::RefCell<Vec<[f32; 3]>>> =
            scenes.iter().map(|_| Default::default()).collect();
        let mut runners: Vec<Runner> = packed
            .iter()
            .zip(&outputs)
            .map(|((p, variant), out)| -> Runner {
                let kernel = *variant;
                Box::new(move || {
                    let start = Instant::now();
                    let v = match &self.gbuffer {
                        None => cpu::evaluate_packed(p, self.points, kernel),
                        Some(g) => cpu::evaluate_texels(p, g, kernel),
                    };
                    let t = start.elapsed();
                    *out.borrow_mut() = v;
                    Ok(t)
                })
            })
            .collect();
        // The SIMD path runs in the same interleaved set, where it applies.
        let simd_eligible = |v: &Variant| {
            self.gbuffer.is_none() && *v == Variant::new(Kernel::Specialized, Numerics::Precise)
        };
        let simd_index: Vec<usize> = (0..items.len())
            .filter(|&i| simd_eligible(&items[i].1))
            .collect();
        runners.extend(simd_index.iter().map(|&i| -> Runner {
            let (p, out) = (&packed[i].0, &simd_outputs[i]);
            Box::new(move || {
                let start = Instant::now();
                let v = crate::eval::cpu_simd::evaluate_packed(p, self.points);
                let t = start.elapsed();
                *out.borrow_mut() = v;
                Ok(t)
            })
        }));
        let cpu_times = interleaved(self.runs, &mut runners)?;
        drop(runners);
        let mut pairs: Vec<Pair> = cpu_times
            .iter()
            .zip(scenes.iter().zip(&outputs))
            .map(|(&(_, median), (scene, out))| Pair {
                cpu: Measured {
                    median,
                    error: self.sample.error(scene, &out.borrow()),
                    first: None,
                    compile: None,
                },
                simd: None,
                gpu: None,
            })
            .collect();
        for (k, &i) in simd_index.iter().enumerate() {
            let (_, median) = cpu_times[items.len() + k];
            pairs[i].simd = Some(Measured {
                median,
                error: self.sample.error(scenes[i], &simd_outputs[i].borrow()),
                first: None,
                compile: None,
            });
        }
        let Some(gpu) = gpu else {
            return Ok(pairs);
        };
        enum Job<'g> {
            Vertex(crate::gpu::VertexJob<'g>),
            Texel(crate::gpu::TexelJob<'g>),
        }
        let jobs = items
            .iter()
            .map(|(scene, kernel)| {
                let options = TexelOptions {
                    kernel: kernel.kernel,
                    numerics: kernel.numerics,
                    ..TexelOptions::default()
                };
                Ok(match &self.gbuffer {
                    None => Job::Vertex(gpu.upload_with(scene, self.points, *kernel)?),
                    Some(g) => Job::Texel(gpu.upload_texels(scene, g, &options)?),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut runners: Vec<Runner> = jobs
            .iter()
            .map(|job| -> Runner {
                Box::new(move || match job {
                    Job::Vertex(j) => j.dispatch(),
                    Job::Texel(j) => j.dispatch(),
                })
            })
            .collect();
        let gpu_times = interleaved(self.runs, &mut runners)?;
        drop(runners);
        for ((pair, job), (&(first, median), scene)) in pairs
            .iter_mut()
            .zip(&jobs)
            .zip(gpu_times.iter().zip(&scenes))
        {
            let (out, compile) = match job {
                Job::Vertex(j) => (j.read()?, j.compile_time()),
                Job::Texel(j) => {
                    let mut rgb = j.read()?.rgb().expect("float output");
                    rgb.truncate(n);
                    (rgb, j.compile_time())
                }
            };
            pair.gpu = Some(Measured {
                median,
                error: self.sample.error(scene, &out),
                first: Some(first),
                compile,
            });
        }
        Ok(pairs)
    }

    /// Several domain-cost tables measured in one interleaved set: for each
    /// (base scene, kernel, kinds), its no-light baseline and K lights of each kind.
    fn costs(
        &self,
        gpu: Option<&Gpu>,
        lights: usize,
        tables: &[(&Scene, Variant, &[Kind])],
    ) -> Result<Vec<DomainCosts>> {
        let mut items = Vec::new();
        for &(base, kernel, kinds) in tables {
            let none = Scene {
                lights: Vec::new(),
                ..base.clone()
            };
            items.push((none, kernel));
            for &kind in kinds {
                items.push((builtin::single_kind_scene(base, kind, lights), kernel));
            }
        }
        let mut pairs = self.measure_all(gpu, &items)?.into_iter();
        Ok(tables
            .iter()
            .map(|&(_, variant, kinds)| {
                let baseline = pairs.next().expect("one result per item");
                DomainCosts {
                    variant,
                    baseline,
                    kinds: kinds
                        .iter()
                        .map(|&k| (k, pairs.next().expect("one result per item")))
                        .collect(),
                }
            })
            .collect())
    }
}

fn render_view(gpu: Option<&Gpu>, base: &Scene, options: &MainJobOptions) -> Result<RenderReport> {
    let (width, height) = options.render_size;
    let (scene, encoding) = image_scene(base);
    let gbuffer = GBuffer::procedural(&scene, width, height);
    let expected = reference::evaluate_texels(&scene, &gbuffer);
    let error = |rgb: &[[f32; 3]]| ErrorStats::compare(&expected, rgb);
    let (measured, f16_normals, evaluator) = match gpu {
        Some(gpu) => {
            let job = gpu.upload_texels(&scene, &gbuffer, &TexelOptions::default())?;
            let [(first, median)] = interleaved(options.runs, &mut [Box::new(|| job.dispatch())])?
                .try_into()
                .expect("one runner");
            let out = job.read()?.rgb().expect("float output");
            let f16 = TexelOptions {
                normals: NormalFormat::Rgba16Float,
                ..TexelOptions::default()
            };
            let half = gpu.shade_texels(&scene, &gbuffer, &f16)?;
            let f16_error = error(&half.rgb().expect("float output"));
            let m = Measured {
                median,
                error: error(&out),
                first: Some(first),
                compile: job.compile_time(),
            };
            (m, Some(f16_error), Evaluator::Gpu(gpu))
        }
        None => {
            let packed = PackedScene::new(&scene);
            let out = std::cell::RefCell::new(Vec::new());
            let run = || {
                let start = Instant::now();
                let v = cpu::evaluate_texels(&packed, &gbuffer, Kernel::Specialized);
                let t = start.elapsed();
                *out.borrow_mut() = v;
                Ok(t)
            };
            let [(_, median)] = interleaved(options.runs, &mut [Box::new(run)])?
                .try_into()
                .expect("one runner");
            let out = out.into_inner();
            let m = Measured {
                median,
                error: error(&out),
                first: None,
                compile: None,
            };
            (m, None, Evaluator::Cpu)
        }
    };
    let mut png = None;
    if let Some(dir) = &options.report_dir {
        std::fs::create_dir_all(dir).map_err(|e| crate::Error::io(dir.display().to_string(), e))?;
        let path = dir.join("render.png");
        let rgb = shade_texels_8bit(evaluator, &scene, &gbuffer, &TexelOptions::default())?;
        write_png(&path, width, height, &rgb, encoding)?;
        png = Some(path);
    }
    Ok(RenderReport {
        width,
        height,
        covered: gbuffer.covered(),
        lights: scene.lights.len(),
        backend: evaluator.name(),
        measured,
        f16_normals,
        png,
    })
}

/// The engines scene under every preset: costs on `profile` (interleaved, each
/// checked against the reference on its sample) and the displayed difference from
/// the lecture's on the built-in view.
fn preset_rows(gpu: Option<&Gpu>, profile: &Domain) -> Result<Vec<PresetRow>> {
    use crate::scene::preset::Preset;
    let scenes: Vec<(Scene, Variant)> = Preset::ALL
        .iter()
        .map(|&p| (builtin::engines_scene(p), Kernel::Specialized.into()))
        .collect();
    let pairs = profile.measure_all(gpu, &scenes)?;
    let (view, _) = image_scene(&scenes[0].0);
    let texels = crate::cull::gbuffer_points(&GBuffer::procedural(&view, 320, 180)).0;
    let colors = crate::study::compare::evaluate_presets(&Preset::ALL, &texels, |p| {
        Ok(builtin::engines_scene(p))
    })?;
    let report = crate::study::compare::compare(&colors);
    Ok(Preset::ALL
        .iter()
        .zip(scenes.iter().zip(pairs))
        .map(|(p, ((scene, _), pair))| {
            let vs = report
                .pairs
                .iter()
                .find(|d| d.a == Preset::Lecture.name() && d.b == p.name());
            PresetRow {
                preset: p.name(),
                models: crate::kernel::features::Features::of(scene).describe(),
                lights: scene.lights.len(),
                pair,
                vs_lecture_max: vs.map_or(0.0, |d| d.displayed_max),
                vs_lecture_mean: vs.map_or(0.0, |d| d.displayed_mean),
            }
        })
        .collect())
}

/// Runs the main job; `gpu: None` measures the CPU only.
/// Lamp counts of the main job's many-light rows.
pub const MANY_LIGHTS: [usize; 2] = [64, 1024];

pub fn run_main_job(gpu: Option<&Gpu>, options: &MainJobOptions) -> Result<MainJobReport> {
    let options = MainJobOptions {
        vertices: options.vertices.max(1),
        lights_per_kind: options.lights_per_kind.max(1),
        runs: options.runs.max(1),
        sample_step: options.sample_step.max(1),
        texel_width: options.texel_width.max(1),
        ..options.clone()
    };
    let points = builtin::torus(options.vertices);
    let sample = Sample {
        step: options.sample_step,
        points: points.every(options.sample_step),
    };
    let base = builtin::default_scene();
    let vertex = Domain {
        points: &points,
        gbuffer: None,
        sample: &sample,
        runs: options.runs,
    };
    let k = options.lights_per_kind;
    let spec = |n| Variant::new(Kernel::Specialized, n);
    let others = [Numerics::Lecture, Numerics::Fast, Numerics::Compensated];
    let defaults: Vec<(Scene, Variant)> = Numerics::ALL
        .iter()
        .map(|&n| (base.clone(), spec(n)))
        .collect();
    let steps = 10 + options.sizes.len() as u64;
    let bar = if options.progress {
        indicatif::ProgressBar::new(steps)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed:>4} [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let step = |msg: &str| {
        bar.set_message(msg.to_string());
        bar.inc(1);
    };
    step("default scene, every numerics variant");
    let mut default_pairs = vertex.measure_all(gpu, &defaults)?.into_iter();
    step("light kinds: uber, specialized, diffuse only, numerics variants");
    let default_scene = default_pairs.next().expect("precise first");
    let mut diffuse = base.clone();
    diffuse.material.specular = [0.0; 3];
    // One interleaved set, so drift in the machine's speed affects every variant alike.
    let mut tables: Vec<(&Scene, Variant, &[Kind])> = vec![
        (&base, Kernel::Uber.into(), &Kind::ALL),
        (&base, Kernel::Specialized.into(), &Kind::ALL),
        (
            &diffuse,
            Kernel::Specialized.into(),
            &[Kind::Directional, Kind::Point],
        ),
    ];
    tables.extend(others.iter().map(|&n| (&base, spec(n), &Kind::ALL[..])));
    let mut measured = vertex.costs(gpu, k, &tables)?.into_iter();
    let mut next = || measured.next().expect("one result per table");
    let (vertex_uber, vertex_costs, diffuse_only) = (next(), next(), next());
    let numerics: Vec<NumericsRow> = others
        .iter()
        .map(|&n| NumericsRow {
            numerics: n,
            costs: next(),
            default_scene: default_pairs.next().expect("one per variant"),
        })
        .collect();
    step("accumulation over 1..65536 lights");
    let accumulation = crate::study::validate::accumulation_study(
        gpu,
        &crate::study::validate::ACCUMULATION_LIGHTS,
    )?;
    step("large world coordinates");
    let rebase = crate::study::rebase::rebase_study(gpu, &crate::study::rebase::REBASE_OFFSETS)?;
    step("per texel");
    let texel = Domain {
        gbuffer: Some(GBuffer::from_points(&points, options.texel_width)),
        ..vertex
    };
    let texel_costs = texel
        .costs(gpu, k, &[(&base, Kernel::Specialized.into(), &Kind::ALL)])?
        .remove(0);
    step("rendered view");
    let render = render_view(gpu, &base, &options)?;
    step("light-count profile");
    // The light-count profile and the size scaling, specialized, point lights.
    let profile_points = builtin::torus(options.profile_vertices.max(1));
    let profile_sample = Sample {
        step: 16,
        points: profile_points.every(16),
    };
    let profile = Domain {
        points: &profile_points,
        gbuffer: None,
        sample: &profile_sample,
        runs: options.runs,
    };
    let counted: Vec<(Scene, Variant)> = options
        .profile_lights
        .iter()
        .map(|&l| {
            let scene = builtin::single_kind_scene(&base, Kind::Point, l.max(1));
            (scene, Kernel::Specialized.into())
        })
        .collect();
    let light_count: Vec<(usize, Pair)> = options
        .profile_lights
        .iter()
        .copied()
        .zip(profile.measure_all(gpu, &counted)?)
        .collect();
    let size_scene = builtin::single_kind_scene(&base, Kind::Point, k);
    let mut sizes = Vec::new();
    for &n in &options.sizes {
        step(&format!("size scaling: {n} vertices"));
        let points = builtin::torus(n.max(1));
        let step = (n / 4096).max(1);
        let sample = Sample {
            step,
            points: points.every(step),
        };
        let d = Domain {
            points: &points,
            gbuffer: None,
            sample: &sample,
            runs: options.runs,
        };
        let pair = d.measure_all(gpu, &[(size_scene.clone(), Kernel::Specialized.into())])?;
        sizes.push((n, pair[0]));
    }
    step("roofline");
    let roofline = match gpu {
        Some(g) => Some(g.roofline(options.vertices, options.runs)?),
        None => None,
    };
    step("many lights: brute force against culled");
    let sweep_backend = match gpu {
        Some(g) => crate::study::sweep::SweepBackend::Gpu(g),
        None => crate::study::sweep::SweepBackend::Cpu,
    };
    let many_lights = crate::study::sweep::run(
        &crate::study::sweep::SweepInput::City {
            points: options.profile_vertices.max(1),
            seed: 1,
        },
        sweep_backend,
        &crate::study::sweep::SweepOptions {
            domain: crate::study::sweep::SweepDomain::Vertex,
            lights: MANY_LIGHTS.to_vec(),
            epsilons: vec![1e-3],
            runs: options.runs.min(3),
            sample: 1024,
        },
        |_| {},
    )?;
    step("light models of other systems");
    let presets = preset_rows(gpu, &profile)?;
    let report = MainJobReport {
        device: gpu.map(|g| describe_adapter(g.adapter_info())),
        device_limits: gpu.map(describe_limits),
        cpu_threads: rayon::current_num_threads(),
        vertex_uber,
        vertex: vertex_costs,
        diffuse_only,
        texel: texel_costs,
        default_scene,
        numerics,
        accumulation,
        rebase,
        light_count,
        sizes,
        roofline,
        many_lights,
        many_lights_backend: if gpu.is_some() { "gpu" } else { "cpu" }.to_string(),
        presets,
        sample_points: sample.points.len(),
        render,
        options,
    };
    if let Some(dir) = &report.options.report_dir {
        step("writing the report");
        crate::report::main_job::write_report(&report, dir)?;
    }
    bar.finish_and_clear();
    Ok(report)
}

/// The limits that shape the kernels (chunking, tiling, the uniform light array).
pub fn describe_limits(g: &Gpu) -> String {
    let l = g.device().limits();
    let mib = |b: u64| b as f64 / 1048576.0;
    format!(
        "storage binding {:.0} MiB, buffer {:.0} MiB, uniform binding {} KiB, {} workgroups per dimension, 2-D textures up to {}, timestamp queries {}",
        mib(l.max_storage_buffer_binding_size),
        mib(l.max_buffer_size),
        l.max_uniform_buffer_binding_size / 1024,
        l.max_compute_workgroups_per_dimension,
        l.max_texture_dimension_2d,
        if g.has_timestamps() { "yes" } else { "no" }
    )
}

/// The largest CPU cache (level, bytes), from Linux's sysfs.
pub fn last_level_cache() -> Option<(u32, u64)> {
    let mut best: Option<(u32, u64)> = None;
    for i in 0..8 {
        let dir = format!("/sys/devices/system/cpu/cpu0/cache/index{i}");
        let read = |f: &str| std::fs::read_to_string(format!("{dir}/{f}")).ok();
        let (Some(level), Some(size)) = (read("level"), read("size")) else {
            continue;
        };
        let level: u32 = level.trim().parse().ok()?;
        let size = size.trim();
        let bytes = match size.strip_suffix('K') {
            Some(k) => k.parse::<u64>().ok()? * 1024,
            None => match size.strip_suffix('M') {
                Some(m) => m.parse::<u64>().ok()? * 1024 * 1024,
                None => size.parse().ok()?,
            },
        };
        if best.is_none_or(|(l, _)| level > l) {
            best = Some((level, bytes));
        }
    }
    best
}

/// Least squares y = a + b·x; returns (a, b).
pub fn linear_fit(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    weighted_linear_fit(points, |_| 1.0)
}

/// Least squares y = a + b·x with a weight per point.
pub fn weighted_linear_fit(
    points: &[(f64, f64)],
    weight: impl Fn((f64, f64)) -> f64,
) -> Option<(f64, f64)> {
    if points.len() < 2 {
        return None;
    }
    let w: Vec<f64> = points.iter().map(|&p| weight(p)).collect();
    let sw: f64 = w.iter().sum();
    let mx = points.iter().zip(&w).map(|(p, w)| w * p.0).sum::<f64>() / sw;
    let my = points.iter().zip(&w).map(|(p, w)| w * p.1).sum::<f64>() / sw;
    let sxx: f64 = points
        .iter()
        .zip(&w)
        .map(|(p, w)| w * (p.0 - mx) * (p.0 - mx))
        .sum();
    let sxy: f64 = points
        .iter()
        .zip(&w)
        .map(|(p, w)| w * (p.0 - mx) * (p.1 - my))
        .sum();
    if sxx == 0.0 || !sxx.is_finite() {
        return None;
    }
    let b = sxy / sxx;
    Some((my - b * mx, b))
}

impl MainJobReport {
    /// Marginal nanoseconds per point-light of `m` over `baseline`.
    pub fn ns_per_point_light(&self, m: &Measured, baseline: &Measured) -> f64 {
        let extra = m.median.as_secs_f64() - baseline.median.as_secs_f64();
        extra * 1e9 / (self.options.vertices as f64 * self.options.lights_per_kind as f64)
    }

    fn ns_per_point(&self, m: &Measured) -> f64 {
        m.median.as_secs_f64() * 1e9 / self.options.vertices as f64
    }

    /// Every numerics variant (specialized): its costs and the default scene's error.
    pub fn variants(&self) -> Vec<(Numerics, &DomainCosts, &Pair)> {
        let mut v = vec![(Numerics::Precise, &self.vertex, &self.default_scene)];
        v.extend(
            self.numerics
                .iter()
                .map(|r| (r.numerics, &r.costs, &r.default_scene)),
        );
        v
    }

    /// One variant on one backend: the mean cost per vertex-light over the light
    /// kinds, and the errors (max abs, max rel, mean abs) over the default scene and
    /// every per-kind scene.
    fn trade_off(
        &self,
        costs: &DomainCosts,
        default: &Pair,
        pick: Pick,
    ) -> Option<(f64, ErrorStats)> {
        let c: Vec<f64> = self.cost(costs, pick).into_iter().collect::<Option<_>>()?;
        let ns = c.iter().sum::<f64>() / c.len().max(1) as f64;
        let mut e = pick(default)?.error;
        for (_, p) in &costs.kinds {
            let k = pick(p)?.error;
            e.max_abs = e.max_abs.max(k.max_abs);
            e.max_rel = e.max_rel.max(k.max_rel);
            e.non_finite += k.non_finite;
        }
        Some((ns, e))
    }

    /// The points of the error-against-run-time plot.
    pub fn trade_offs(&self) -> Vec<crate::report::plot::TradeOff> {
        let mut v = Vec::new();
        for (n, costs, default) in self.variants() {
            for (series, (_, pick)) in BACKENDS.into_iter().enumerate() {
                if let Some((ns, e)) = self.trade_off(costs, default, pick) {
                    v.push(crate::report::plot::TradeOff {
                        label: n.name().to_string(),
                        series,
                        ns,
                        error: e.max_abs,
                    });
                }
            }
        }
        v
    }

    /// Marginal ns per vertex-light of each kind in `d`, for one backend.
    pub fn cost_of(&self, d: &DomainCosts, pick: Pick) -> Vec<Option<f64>> {
        self.cost(d, pick)
    }

    fn cost(&self, d: &DomainCosts, pick: impl Fn(&Pair) -> Option<Measured>) -> Vec<Option<f64>> {
        let base = pick(&d.baseline);
        d.kinds
            .iter()
            .map(|(_, p)| Some(self.ns_per_point_light(&pick(p)?, &base?)))
            .collect()
    }
}

fn opt(v: Option<f64>, precision: usize) -> String {
    v.map_or_else(|| "n/a".into(), |x| format!("{x:.precision$}"))
}

/// Two cpu values and two gpu values (n/a without a gpu), 11 wide each.
fn cpu_gpu_pair(cpu: [f64; 2], gpu: Option<[f64; 2]>) -> String {
    format!(
        "{:>11.2e} {:>11.2e} {:>11} {:>11}",
        cpu[0],
        cpu[1],
        opt_e(gpu.map(|g| g[0])),
        opt_e(gpu.map(|g| g[1]))
    )
}

fn opt_e(v: Option<f64>) -> String {
    v.map_or_else(|| "n/a".into(), |x| format!("{x:.3e}"))
}

/// The three backends of a [`Pair`] that time the same scene per vertex.
pub const PROFILE_BACKENDS: [(&str, Pick); 3] = [
    ("cpu", |p| Some(p.cpu)),
    ("cpu-simd", |p| p.simd),
    ("gpu", |p| p.gpu),
];

impl MainJobReport {
    /// (lights, ns per vertex) per backend of the light-count profile.
    pub fn light_count_series(&self, pick: Pick) -> Vec<(f64, f64)> {
        let n = self.options.profile_vertices.max(1) as f64;
        self.light_count
            .iter()
            .filter_map(|(l, p)| Some((*l as f64, pick(p)?.median.as_secs_f64() * 1e9 / n)))
            .collect()
    }

    /// (vertices, ns per vertex-light) per backend of the size scaling.
    pub fn size_series(&self, pick: Pick) -> Vec<(f64, f64)> {
        let k = self.options.lights_per_kind as f64;
        self.sizes
            .iter()
            .filter_map(|(n, p)| {
                let t = pick(p)?.median.as_secs_f64();
                Some((*n as f64, t * 1e9 / (*n as f64 * k)))
            })
            .collect()
    }

    /// The fitted fixed cost (ns per vertex) and per-light cost (ns per vertex-light),
    /// weighted by 1/t² (relative residuals): the times span orders of magnitude,
    /// and an unweighted fit would be the largest light count's alone.
    pub fn light_count_fit(&self, pick: Pick) -> Option<(f64, f64)> {
        weighted_linear_fit(&self.light_count_series(pick), |(_, t)| 1.0 / (t * t))
    }

    /// The exponent k of time ∝ vertices^k, fitted from 1e5 vertices up.
    pub fn size_exponent(&self, pick: Pick) -> Option<f64> {
        let k = self.options.lights_per_kind as f64;
        let pts: Vec<(f64, f64)> = self
            .size_series(pick)
            .into_iter()
            .filter(|(n, _)| *n >= 1e5)
            .map(|(n, ns)| (n.ln(), (ns * n * k).ln()))
            .collect();
        linear_fit(&pts).map(|(_, b)| b)
    }

    /// The specialized per-kind kernels' item rate as a fraction of the copy
    /// kernel's (same 48 bytes an item).
    pub fn copy_fractions(&self) -> Option<Vec<(Kind, f64)>> {
        let r = self.roofline?;
        Some(
            self.vertex
                .kinds
                .iter()
                .filter_map(|(kind, p)| {
                    let t = p.gpu?.median.as_secs_f64();
                    Some((
                        *kind,
                        self.options.vertices as f64 / t / r.copy_items_per_second,
                    ))
                })
                .collect(),
        )
    }

    fn fmt_profiles(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "Light-count profile: ns per vertex with L point lights, {} vertices, specialized; fit t = fixed + L·per-light (relative least squares; above 512 lights the kernel reads lights from the storage buffer instead of the uniform array)",
            self.options.profile_vertices
        )?;
        writeln!(
            f,
            "  {:>6} {:>10} {:>10} {:>10}",
            "L", "cpu", "cpu-simd", "gpu"
        )?;
        for (l, p) in &self.light_count {
            let n = self.options.profile_vertices.max(1) as f64;
            let ns = |m: Option<Measured>| m.map(|m| m.median.as_secs_f64() * 1e9 / n);
            writeln!(
                f,
                "  {:>6} {:>10} {:>10} {:>10}",
                l,
                opt(ns(Some(p.cpu)), 2),
                opt(ns(p.simd), 2),
                opt(ns(p.gpu), 2)
            )?;
        }
        for (name, pick) in PROFILE_BACKENDS {
            if let Some((a, b)) = self.light_count_fit(pick) {
                writeln!(
                    f,
                    "  fit {name:<8}: fixed {a:.2} ns per vertex + {b:.3} ns per vertex-light"
                )?;
            }
        }
        writeln!(f)?;
        writeln!(
            f,
            "Size scaling: ns per vertex-light with {} point lights, specialized; fitted exponent of time vs vertices from 1e5 up (1 = linear)",
            self.options.lights_per_kind
        )?;
        writeln!(
            f,
            "  {:>9} {:>10} {:>10} {:>10}",
            "vertices", "cpu", "cpu-simd", "gpu"
        )?;
        let series: Vec<Vec<(f64, f64)>> = PROFILE_BACKENDS
            .iter()
            .map(|(_, p)| self.size_series(*p))
            .collect();
        for (i, (n, _)) in self.sizes.iter().enumerate() {
            let at = |s: &Vec<(f64, f64)>| s.iter().find(|q| q.0 == *n as f64).map(|q| q.1);
            let _ = i;
            writeln!(
                f,
                "  {:>9} {:>10} {:>10} {:>10}",
                n,
                opt(at(&series[0]), 3),
                opt(at(&series[1]), 3),
                opt(at(&series[2]), 3)
            )?;
        }
        let exps: Vec<String> = PROFILE_BACKENDS
            .iter()
            .map(|(name, p)| format!("{name} {}", opt(self.size_exponent(*p), 3)))
            .collect();
        writeln!(f, "  fitted exponent: {}", exps.join(", "))?;
        let bytes = |n: usize| n as f64 * 48.0;
        match last_level_cache() {
            Some((level, size)) => {
                let fit: Vec<String> = self
                    .sizes
                    .iter()
                    .map(|(n, _)| {
                        let verdict = if bytes(*n) <= size as f64 {
                            "fits"
                        } else {
                            "does not fit"
                        };
                        format!("{n} ({:.1} MB) {verdict}", bytes(*n) * 1e-6)
                    })
                    .collect();
                writeln!(
                    f,
                    "  buffers are 48 bytes a vertex; the last-level cache (L{level}, {:.1} MiB per sysfs) holds: {}",
                    size as f64 / 1048576.0,
                    fit.join(", ")
                )?;
            }
            None => writeln!(
                f,
                "  buffers are 48 bytes a vertex (the cache size is not known here)"
            )?,
        }
        if let (Some(r), Some(fr)) = (&self.roofline, self.copy_fractions()) {
            writeln!(f)?;
            let kinds: Vec<String> = fr
                .iter()
                .map(|(k, x)| format!("{} {:.1}%", k.name(), 100.0 * x))
                .collect();
            writeln!(
                f,
                "Roofline (gpu): copy kernel {:.1} GB/s ({:.1} M items/s of 48 B), fma kernel {:.1} GFLOP/s; the specialized 8-light kernels run at {} of the copy kernel's item rate",
                r.copy_bytes_per_second * 1e-9,
                r.copy_items_per_second * 1e-6,
                r.fma_flops_per_second * 1e-9,
                kinds.join(", ")
            )?;
            let costs = self.cost(&self.vertex, |p: &Pair| p.gpu);
            let flops: Vec<String> = self
                .vertex
                .kinds
                .iter()
                .zip(costs)
                .filter_map(|((k, _), c)| {
                    Some(format!(
                        "{} {:.0}",
                        k.name(),
                        c? * 1e-9 * r.fma_flops_per_second
                    ))
                })
                .collect();
            writeln!(
                f,
                "  one vertex-light takes the time of this many flops of fma work: {}",
                flops.join(", ")
            )?;
        }
        writeln!(f)?;
        Ok(())
    }
}

impl fmt::Display for MainJobReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let o = &self.options;
        writeln!(
            f,
            "lightbench: per-vertex lighting of a procedural torus, {} vertices, uber and specialized kernels; per-texel lighting of the same points",
            o.vertices
        )?;
        match &self.device {
            Some(d) => {
                writeln!(f, "gpu: {d}")?;
                if let Some(l) = &self.device_limits {
                    writeln!(f, "gpu limits: {l}")?;
                }
            }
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
            "Cost per vertex-light, ns (marginal over each kernel's no-light run; {} lights of one kind; median of {} runs; gpu: submit→done wall time, data resident; speedup: uber/specialized time of the whole scene)",
            o.lights_per_kind, o.runs
        )?;
        writeln!(
            f,
            "  {:<16} {:>9} {:>9} {:>8} {:>9}   {:>9} {:>9} {:>8}   {:>10}",
            "kind",
            "cpu uber",
            "cpu spec",
            "speedup",
            "cpu simd",
            "gpu uber",
            "gpu spec",
            "speedup",
            "gpu err"
        )?;
        let cpu = |p: &Pair| Some(p.cpu);
        let gpu = |p: &Pair| p.gpu;
        let simd = self.cost(&self.vertex, |p: &Pair| p.simd);
        let columns = [
            self.cost(&self.vertex_uber, cpu),
            self.cost(&self.vertex, cpu),
            self.cost(&self.vertex_uber, gpu),
            self.cost(&self.vertex, gpu),
        ];
        let ratio = |a: Option<f64>, b: Option<f64>| a.zip(b).map(|(a, b)| a / b);
        // Speedup on the whole single-kind scene (uber time / specialized time),
        // not on the marginal costs, which subtract each kernel's own baseline.
        let total = |m: Option<Measured>| m.map(|m| m.median.as_secs_f64());
        for (i, (kind, spec)) in self.vertex.kinds.iter().enumerate() {
            let uber = &self.vertex_uber.kinds[i].1;
            let uber_err = self.vertex_uber.kinds[i].1.gpu.map(|g| g.error.max_abs);
            let err = spec
                .gpu
                .map(|g| g.error.max_abs)
                .zip(uber_err)
                .map(|(a, b)| a.max(b));
            writeln!(
                f,
                "  {:<16} {:>9} {:>9} {:>8} {:>9}   {:>9} {:>9} {:>8}   {:>10}",
                kind.name(),
                opt(columns[0][i], 3),
                opt(columns[1][i], 3),
                opt(ratio(total(Some(uber.cpu)), total(Some(spec.cpu))), 2),
                opt(simd[i], 3),
                opt(columns[2][i], 3),
                opt(columns[3][i], 3),
                opt(ratio(total(uber.gpu), total(spec.gpu)), 2),
                opt_e(err),
            )?;
        }
        let fixed = |m: Option<Measured>| m.map(|m| self.ns_per_point(&m));
        writeln!(
            f,
            "  {:<16} {:>9} {:>9} {:>8} {:>9}   {:>9} {:>9}   (ns per vertex with no lights)",
            "fixed cost",
            opt(fixed(Some(self.vertex_uber.baseline.cpu)), 3),
            opt(fixed(Some(self.vertex.baseline.cpu)), 3),
            "",
            opt(fixed(self.vertex.baseline.simd), 3),
            opt(fixed(self.vertex_uber.baseline.gpu), 3),
            opt(fixed(self.vertex.baseline.gpu), 3),
        )?;
        let dir_point = |d: &DomainCosts, pick: &dyn Fn(&Pair) -> Option<Measured>| {
            let c = self.cost(d, pick);
            ratio(c[0], c[1])
        };
        writeln!(
            f,
            "  directional/point cost, specialized: cpu {}, gpu {}; diffuse only (no specular pow): cpu {}, gpu {}",
            opt(dir_point(&self.vertex, &cpu), 2),
            opt(dir_point(&self.vertex, &gpu), 2),
            opt(dir_point(&self.diffuse_only, &cpu), 2),
            opt(dir_point(&self.diffuse_only, &gpu), 2),
        )?;
        let diffuse = [
            self.cost(&self.diffuse_only, cpu),
            self.cost(&self.diffuse_only, gpu),
        ];
        writeln!(
            f,
            "  diffuse only, specialized, ns per vertex-light: directional cpu {} gpu {}, point cpu {} gpu {}",
            opt(diffuse[0][0], 3),
            opt(diffuse[1][0], 3),
            opt(diffuse[0][1], 3),
            opt(diffuse[1][1], 3),
        )?;
        let ms = |d: Option<Duration>| d.map(|d| d.as_secs_f64() * 1e3);
        let compiles: Vec<String> = self
            .vertex
            .kinds
            .iter()
            .filter_map(|(kind, p)| {
                let g = p.gpu?;
                Some(format!(
                    "{} {} + {}",
                    kind.name(),
                    opt(ms(g.compile), 1),
                    opt(ms(g.first.map(|t| t.saturating_sub(g.median))), 1)
                ))
            })
            .collect();
        if !compiles.is_empty() {
            writeln!(
                f,
                "  gpu specialized pipeline creation + first-dispatch overhead (JIT), ms: {}",
                compiles.join(", ")
            )?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "Per texel, specialized (the same points as a {}-wide G-buffer, textureLoad in, storage texture out), ns per texel-light",
            o.texel_width
        )?;
        let texel = [self.cost(&self.texel, cpu), self.cost(&self.texel, gpu)];
        for (i, (kind, p)) in self.texel.kinds.iter().enumerate() {
            writeln!(
                f,
                "  {:<16} cpu {:>9} gpu {:>9}   gpu err {:>10}",
                kind.name(),
                opt(texel[0][i], 3),
                opt(texel[1][i], 3),
                opt_e(p.gpu.map(|g| g.error.max_abs)),
            )?;
        }
        writeln!(
            f,
            "  {:<16} cpu {:>9} gpu {:>9}   (ns per texel with no lights)",
            "fixed cost",
            opt(fixed(Some(self.texel.baseline.cpu)), 3),
            opt(fixed(self.texel.baseline.gpu), 3),
        )?;
        writeln!(f)?;
        writeln!(
            f,
            "Error against the f64 reference, default scene per vertex ({} lights), {} sampled vertices",
            builtin::default_scene().lights.len(),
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
        row("cpu", &self.default_scene.cpu)?;
        if let Some(g) = &self.default_scene.gpu {
            row("gpu", g)?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "Error against run time, per vertex, specialized kernel, each numerics variant: ns per vertex-light (mean over the 4 kinds; per kind dir/point/hard/smooth), error vs f64 over the default and per-kind scenes"
        )?;
        writeln!(
            f,
            "  {:<12} {:<4} {:>8}   {:<27} {:>10} {:>10} {:>10}",
            "variant", "", "ns", "per kind", "max abs", "max rel", "mean abs"
        )?;
        for (n, costs, default) in self.variants() {
            for (backend, pick) in BACKENDS {
                let Some((ns, e)) = self.trade_off(costs, default, pick) else {
                    continue;
                };
                let kinds: Vec<String> = self
                    .cost(costs, pick)
                    .into_iter()
                    .map(|c| opt(c, 2))
                    .collect();
                writeln!(
                    f,
                    "  {:<12} {:<4} {:>8.3}   {:<27} {:>10.3e} {:>10.3e} {:>10.3e}",
                    n.name(),
                    backend,
                    ns,
                    kinds.join("/"),
                    e.max_abs,
                    e.max_rel,
                    e.mean_abs
                )?;
            }
        }
        writeln!(f)?;
        self.fmt_profiles(f)?;
        writeln!(
            f,
            "Accumulation over n lights (directional, intensities 1e-3..1, 8 points), max relative error vs f64: naive (precise) and compensated; bound γ(n)·Σ|x|/|Σx| for any order; gpu n/a beyond the device's loop budget"
        )?;
        writeln!(
            f,
            "  {:>6} {:>11} {:>11} {:>11} {:>11} {:>11}",
            "n", "cpu naive", "cpu comp.", "gpu naive", "gpu comp.", "naive bound"
        )?;
        for r in &self.accumulation {
            writeln!(
                f,
                "  {:>6} {} {:>11.2e}",
                r.lights,
                cpu_gpu_pair(r.cpu, r.gpu),
                r.naive_bound
            )?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "Large world coordinates (a point light 0.5 from 256 points, the scene moved by the offset in x and y), max relative error vs f64: rounded to f32 in world coordinates, and rebased to the camera in f64 first (`eval --rebase camera`)"
        )?;
        writeln!(
            f,
            "  {:>8} {:>11} {:>11} {:>11} {:>11}",
            "offset", "cpu world", "cpu rebased", "gpu world", "gpu rebased"
        )?;
        for r in &self.rebase {
            writeln!(f, "  {:>8.0e} {}", r.offset, cpu_gpu_pair(r.cpu, r.gpu))?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "Many lights ({}; the city: street lamps over {} ground vertices, `lightbench sweep` for more), brute force against culling at ε = 1e-3 (error vs the unculled f64 reference on a sample):",
            self.many_lights_backend,
            self.many_lights.first().map_or(0, |r| r.points)
        )?;
        for r in &self.many_lights {
            writeln!(f, "  {}", crate::study::sweep::format_row(r))?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "Light models of other systems (scenes/engines.json under each preset, {} torus vertices, specialized precise; `lightbench compare` for every pair): ns per vertex-light, max error vs f64, and the displayed difference from the lecture preset on the built-in view",
            self.options.profile_vertices
        )?;
        writeln!(
            f,
            "  {:<12} {:>8} {:>8} {:>8} {:>10} {:>10} {:>10}  models",
            "preset", "cpu", "cpu-simd", "gpu", "max error", "vs lecture", "mean"
        )?;
        for r in &self.presets {
            let n = self.options.profile_vertices.max(1) as f64 * r.lights.max(1) as f64;
            let ns = |m: Option<Measured>| opt(m.map(|m| m.median.as_secs_f64() * 1e9 / n), 2);
            let worst = [Some(r.pair.cpu), r.pair.simd, r.pair.gpu]
                .iter()
                .flatten()
                .map(|m| m.error.max_abs)
                .fold(0.0, f64::max);
            writeln!(
                f,
                "  {:<12} {:>8} {:>8} {:>8} {:>10.2e} {:>10.3} {:>10.4}  {}",
                r.preset,
                ns(Some(r.pair.cpu)),
                ns(r.pair.simd),
                ns(r.pair.gpu),
                worst,
                r.vs_lecture_max,
                r.vs_lecture_mean,
                r.models
            )?;
        }
        let r = &self.render;
        writeln!(f)?;
        let per_texel_light = r.measured.median.as_secs_f64() * 1e9
            / (r.covered.max(1) as f64 * r.lights.max(1) as f64);
        writeln!(
            f,
            "Rendered view {}x{} per texel ({} texels covered, {} lights), {}: {:.2} ms per frame, {:.3} ns per covered texel-light (fixed costs included)",
            r.width,
            r.height,
            r.covered,
            r.lights,
            r.backend,
            r.measured.median.as_secs_f64() * 1e3,
            per_texel_light
        )?;
        write!(
            f,
            "  max error vs reference on every texel: {:.3e}",
            r.measured.error.max_abs
        )?;
        if let Some(h) = &r.f16_normals {
            write!(f, "; with rgba16float normals: {:.3e}", h.max_abs)?;
        }
        writeln!(f)?;
        if let Some(p) = &r.png {
            writeln!(f, "  wrote {}", p.display())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_fit_recovers_a_line_and_refuses_degenerate_input() {
        let pts: Vec<(f64, f64)> = (0..5)
            .map(|i| (f64::from(i), 3.0 + 2.0 * f64::from(i)))
            .collect();
        let (a, b) = linear_fit(&pts).unwrap();
        assert!((a - 3.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
        assert!(linear_fit(&pts[..1]).is_none());
        assert!(linear_fit(&[(1.0, 1.0), (1.0, 2.0)]).is_none());
    }
}
