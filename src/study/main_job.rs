//! The main job: what `lightbench` with no arguments measures and prints.
//!
//! Cost per vertex-light (or texel-light) is marginal: (median time with K lights
//! of one kind − median time with one light of that kind) / (points · (K − 1)),
//! what one more light costs. Not over the kernel with no lights: a specialized
//! kernel without lights computes a constant color, so its compiler drops the
//! position and normal loads, the normalization and the view vector, and a
//! difference from it would spread that per-point work over the K lights (on
//! llvmpipe, a first directional light adds about 8 times the instructions of a
//! second). Both are reported beside the cost: the no-light run's cost per point
//! as the fixed cost, and what the first light adds beyond its marginal cost as
//! its setup. The per-texel domain evaluates the same points laid out as a
//! G-buffer, so both domains are compared at equal counts. Every timed result is
//! also checked against the reference.

use std::time::{Duration, Instant};

use crate::error::Result;
use crate::eval::cpu;
use crate::eval::display::image_scene;
use crate::eval::display::PngEncoding;
use crate::eval::reference;
use crate::eval::{shade_texels_8bit, Backend};
use crate::gpu::{describe_adapter, Gpu, NormalFormat, TexelOptions};
use crate::input::builtin::{self, Kind};
use crate::input::gbuffer::GBuffer;
use crate::input::points::Points;
use crate::kernel::features::{Kernel, Numerics, Variant};
use crate::kernel::pack::PackedScene;
use crate::numerics::fit::{linear_fit, weighted_linear_fit};
use crate::numerics::stats::ErrorStats;
use crate::scene::Scene;
use crate::study::picture::{choose_exposure, ExposureChoice};
use crate::study::timing::{interleaved, stands_out, Runner};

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
    /// The fastest and slowest of the timed runs.
    pub min: Duration,
    pub max: Duration,
    /// Error against the reference (on the subsample, or on every texel of a render).
    pub error: ErrorStats,
    /// gpu: the first (warm-up) dispatch, which pays the driver's shader JIT.
    pub first: Option<Duration>,
    /// gpu: pipeline creation, when this measurement built the pipeline.
    pub compile: Option<Duration>,
}

/// cpu and (when there is one) gpu measurements of one scene.
#[derive(Debug, Clone, Copy)]
pub struct PerBackend {
    pub cpu: Measured,
    /// The SIMD cpu path, for the specialized precise kernel per vertex.
    pub simd: Option<Measured>,
    pub gpu: Option<Measured>,
}

/// One domain's costs with one kernel: the no-light baseline, each kind with one
/// light (the base of the marginal cost) and each kind with K lights.
#[derive(Debug, Clone)]
pub struct DomainCosts {
    pub variant: Variant,
    pub baseline: PerBackend,
    /// One light of each kind, in the order of `kinds`.
    pub one_light: Vec<PerBackend>,
    pub kinds: Vec<(Kind, PerBackend)>,
}

/// One backend's measurement of a pair.
pub type Pick = fn(&PerBackend) -> Option<Measured>;

/// The backends that run every kernel and numerics variant, per vertex and per
/// texel (cpu-simd runs the specialized precise kernel per vertex only), by name.
pub const VARIANT_BACKENDS: [(&str, Pick); 2] = [("cpu", |p| Some(p.cpu)), ("gpu", |p| p.gpu)];

/// One numerics variant's costs and errors.
#[derive(Debug, Clone)]
pub struct NumericsRow {
    pub numerics: Numerics,
    pub costs: DomainCosts,
    pub default_scene: PerBackend,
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
    /// The view as displayed: 8-bit codes, row-major, and how they are encoded.
    pub image: Vec<[u8; 3]>,
    pub encoding: PngEncoding,
    /// The exposure the view was lit with (`study::picture::choose_exposure`).
    pub exposure: ExposureChoice,
    pub preset: crate::scene::Preset,
}

#[derive(Debug, Clone)]
pub struct MainJobReport {
    /// The schema, build, machine, adapter and date (docs/schema.md).
    pub provenance: crate::study::provenance::Provenance,
    /// What was computed, for `lightbench diff`.
    pub workload: crate::study::provenance::WorkloadId,
    pub options: MainJobOptions,
    pub device: Option<String>,
    /// The gpu's limits that shape the kernels, and whether it has timestamps.
    pub device_limits: Option<String>,
    pub cpu_threads: usize,
    /// The path cpu-simd took (`cpu_simd::Width::name`).
    pub simd_path: &'static str,
    /// The largest CPU cache (level, bytes), as sysfs reports it.
    pub last_level_cache: Option<(u32, u64)>,
    pub vertex_uber: DomainCosts,
    pub vertex: DomainCosts,
    /// Specialized, with the material's specular turned off: directional and point
    /// only, to show how much of a light's cost is the specular term they share.
    pub diffuse_only: DomainCosts,
    pub texel: DomainCosts,
    /// The default scene per vertex: error of each backend on the subsample.
    pub default_scene: PerBackend,
    /// Per numerics variant (specialized kernel): the per-kind costs and the
    /// default scene's error; precise is `vertex` and `default_scene`.
    pub numerics: Vec<NumericsRow>,
    /// Accumulation error against f64 by light count.
    pub accumulation: Vec<crate::study::validate::AccumulationRow>,
    /// Error at large world offsets, without and with rebasing.
    pub rebase: Vec<crate::study::rebase::RebaseRow>,
    /// Point lights × `options.profile_vertices` vertices, specialized.
    pub light_count: Vec<(usize, PerBackend)>,
    /// Vertices × 8 point lights, specialized.
    pub sizes: Vec<(usize, PerBackend)>,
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
    pub pair: PerBackend,
    /// Against the lecture preset on the built-in view's texels (320×180), f64:
    /// max and mean |difference| of the displayed values.
    pub vs_lecture_max: f64,
    pub vs_lecture_mean: f64,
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

struct Workload<'a> {
    points: &'a Points,
    /// `Some` for the texel domain: the points as a G-buffer.
    gbuffer: Option<GBuffer>,
    sample: &'a Sample,
    runs: usize,
}

impl Workload<'_> {
    /// Measures each (scene, kernel) on the cpu and (when there is one) the gpu,
    /// interleaved.
    fn measure_all(
        &self,
        gpu: Option<&Gpu>,
        items: &[(Scene, Variant)],
    ) -> Result<Vec<PerBackend>> {
        let mut pairs = self.measure_cpu(items)?;
        if let Some(gpu) = gpu {
            self.measure_gpu(gpu, items, &mut pairs)?;
        }
        Ok(pairs)
    }

    /// The cpu (and, where it applies, cpu-simd) measurements of every item, in
    /// one interleaved set.
    fn measure_cpu(&self, items: &[(Scene, Variant)]) -> Result<Vec<PerBackend>> {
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
        let mut pairs: Vec<PerBackend> = cpu_times
            .iter()
            .zip(scenes.iter().zip(&outputs))
            .map(|(t, (scene, out))| PerBackend {
                cpu: Measured {
                    median: t.median,
                    min: t.min,
                    max: t.max,
                    error: self.sample.error(scene, &out.borrow()),
                    first: None,
                    compile: None,
                },
                simd: None,
                gpu: None,
            })
            .collect();
        for (k, &i) in simd_index.iter().enumerate() {
            let t = cpu_times[items.len() + k];
            pairs[i].simd = Some(Measured {
                median: t.median,
                min: t.min,
                max: t.max,
                error: self.sample.error(scenes[i], &simd_outputs[i].borrow()),
                first: None,
                compile: None,
            });
        }
        Ok(pairs)
    }

    /// The gpu measurement of every item, in one interleaved set, into `pairs`.
    fn measure_gpu(
        &self,
        gpu: &Gpu,
        items: &[(Scene, Variant)],
        pairs: &mut [PerBackend],
    ) -> Result<()> {
        let n = self.points.len();
        let scenes: Vec<&Scene> = items.iter().map(|(s, _)| s).collect();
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
        for ((pair, job), (t, scene)) in pairs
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
                median: t.median,
                min: t.min,
                max: t.max,
                error: self.sample.error(scene, &out),
                first: Some(t.first),
                compile,
            });
        }
        Ok(())
    }

    /// Several domain-cost tables measured in one interleaved set: for each
    /// (base scene, kernel, kinds), its no-light baseline, and one and K lights of
    /// each kind.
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
            // With K = 1 the one-light runs are the K-light runs.
            let counts: &[usize] = if lights > 1 { &[1, lights] } else { &[1] };
            for &count in counts {
                for &kind in kinds {
                    items.push((builtin::single_kind_scene(base, kind, count), kernel));
                }
            }
        }
        let mut pairs = self.measure_all(gpu, &items)?.into_iter();
        let mut next = || pairs.next().expect("one result per item");
        Ok(tables
            .iter()
            .map(|&(_, variant, kinds)| {
                let baseline = next();
                let one_light: Vec<PerBackend> = kinds.iter().map(|_| next()).collect();
                let kinds = match lights {
                    1 => kinds.iter().copied().zip(one_light.clone()).collect(),
                    _ => kinds.iter().map(|&k| (k, next())).collect(),
                };
                DomainCosts {
                    variant,
                    baseline,
                    one_light,
                    kinds,
                }
            })
            .collect())
    }
}

fn render_view(gpu: Option<&Gpu>, base: &Scene, options: &MainJobOptions) -> Result<RenderReport> {
    let (width, height) = options.render_size;
    let (mut scene, encoding) = image_scene(base);
    let gbuffer = GBuffer::procedural(&scene, width, height);
    let chooser = gpu.map_or(Backend::Cpu, Backend::Gpu);
    let exposure = choose_exposure(chooser, base, &gbuffer, &TexelOptions::default())?;
    if let ExposureChoice::Auto { scale, .. } = exposure {
        scene.exposure = Some(crate::scene::Exposure::Scale(scale));
    }
    let expected = reference::evaluate_texels(&scene, &gbuffer);
    let error = |rgb: &[[f32; 3]]| ErrorStats::compare(&expected, rgb);
    let (measured, f16_normals, evaluator) = match gpu {
        Some(gpu) => {
            let job = gpu.upload_texels(&scene, &gbuffer, &TexelOptions::default())?;
            let [t] = interleaved(options.runs, &mut [Box::new(|| job.dispatch())])?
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
                median: t.median,
                min: t.min,
                max: t.max,
                error: error(&out),
                first: Some(t.first),
                compile: job.compile_time(),
            };
            (m, Some(f16_error), Backend::Gpu(gpu))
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
            let [t] = interleaved(options.runs, &mut [Box::new(run)])?
                .try_into()
                .expect("one runner");
            let out = out.into_inner();
            let m = Measured {
                median: t.median,
                min: t.min,
                max: t.max,
                error: error(&out),
                first: None,
                compile: None,
            };
            (m, None, Backend::Cpu)
        }
    };
    let image = shade_texels_8bit(evaluator, &scene, &gbuffer, &TexelOptions::default())?;
    Ok(RenderReport {
        width,
        height,
        covered: gbuffer.covered(),
        lights: scene.lights.len(),
        backend: evaluator.name(),
        measured,
        f16_normals,
        image,
        encoding,
        exposure,
        preset: base.preset,
    })
}

/// The engines scene under every preset: costs on `profile` (interleaved, each
/// checked against the reference on its sample) and the displayed difference from
/// the lecture's on the built-in view.
fn preset_rows(gpu: Option<&Gpu>, profile: &Workload) -> Result<Vec<PresetRow>> {
    use crate::scene::Preset;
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

/// Lamp counts of the main job's many-light rows.
pub const MANY_LIGHTS: [usize; 2] = [64, 1024];

impl MainJobOptions {
    /// The options with every count at least 1.
    fn clamped(&self) -> MainJobOptions {
        MainJobOptions {
            vertices: self.vertices.max(1),
            lights_per_kind: self.lights_per_kind.max(1),
            runs: self.runs.max(1),
            sample_step: self.sample_step.max(1),
            texel_width: self.texel_width.max(1),
            ..self.clone()
        }
    }
}

/// What the main job measured on: the scene, the points, and the settings that
/// shape its tables.
fn workload_id(
    base: &Scene,
    points: &Points,
    options: &MainJobOptions,
) -> crate::study::provenance::WorkloadId {
    crate::study::provenance::WorkloadId {
        settings: serde_json::json!({
            "lights_per_kind": options.lights_per_kind,
            "sample_step": options.sample_step,
            "texel_width": options.texel_width,
            "render_size": [options.render_size.0, options.render_size.1],
            "profile_vertices": options.profile_vertices,
            "profile_lights": options.profile_lights,
            "sizes": options.sizes,
        }),
        ..crate::study::provenance::WorkloadId::new("main_job", base, points, "all")
    }
}

/// Runs the main job; `gpu: None` measures the CPU only.
pub fn run_main_job(gpu: Option<&Gpu>, options: &MainJobOptions) -> Result<MainJobReport> {
    let options = options.clamped();
    let points = builtin::torus(options.vertices);
    let sample = Sample {
        step: options.sample_step,
        points: points.every(options.sample_step),
    };
    let base = builtin::default_scene();
    let vertex = Workload {
        points: &points,
        gbuffer: None,
        sample: &sample,
        runs: options.runs,
    };
    let bar = progress_bar(options.progress, 10 + options.sizes.len() as u64);
    let step = |msg: &str| {
        bar.set_message(msg.to_string());
        bar.inc(1);
    };
    let tables = vertex_tables(gpu, &vertex, &base, options.lights_per_kind, &step)?;
    step("accumulation over 1..65536 lights");
    let accumulation = crate::study::validate::accumulation_study(
        gpu,
        &crate::study::validate::ACCUMULATION_LIGHTS,
    )?;
    step("large world coordinates");
    let rebase = crate::study::rebase::rebase_study(gpu, &crate::study::rebase::REBASE_OFFSETS)?;
    step("per texel");
    let texel = Workload {
        gbuffer: Some(GBuffer::from_points(&points, options.texel_width)),
        ..vertex
    };
    let texel_costs = texel
        .costs(
            gpu,
            options.lights_per_kind,
            &[(&base, Kernel::Specialized.into(), &Kind::ALL)],
        )?
        .remove(0);
    step("rendered view");
    let render = render_view(gpu, &base, &options)?;
    step("light-count profile");
    let profile_points = builtin::torus(options.profile_vertices.max(1));
    let profile_sample = Sample {
        step: 16,
        points: profile_points.every(16),
    };
    let profile = Workload {
        points: &profile_points,
        gbuffer: None,
        sample: &profile_sample,
        runs: options.runs,
    };
    let light_count = light_count_profile(gpu, &profile, &base, &options.profile_lights)?;
    let sizes = size_scaling(gpu, &base, &options, &step)?;
    step("roofline");
    let roofline = match gpu {
        Some(g) => Some(g.roofline(options.vertices, options.runs)?),
        None => None,
    };
    step("many lights: brute force against culled");
    let many_lights = many_lights(gpu, &options)?;
    step("light models of other systems");
    let presets = preset_rows(gpu, &profile)?;
    let workload = workload_id(&base, &points, &options);
    let report = MainJobReport {
        provenance: crate::study::provenance::Provenance::now("main_job", gpu),
        workload,
        device: gpu.map(|g| describe_adapter(g.adapter_info())),
        device_limits: gpu.map(crate::gpu::describe_limits),
        cpu_threads: rayon::current_num_threads(),
        simd_path: crate::eval::cpu_simd::Width::widest().name(),
        last_level_cache: crate::study::machine::last_level_cache(),
        vertex_uber: tables.uber,
        vertex: tables.specialized,
        diffuse_only: tables.diffuse_only,
        texel: texel_costs,
        default_scene: tables.default_scene,
        numerics: tables.numerics,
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
    bar.finish_and_clear();
    Ok(report)
}

/// A bar on stderr (drawn only when it is a terminal), or a hidden one.
fn progress_bar(shown: bool, steps: u64) -> indicatif::ProgressBar {
    let bar = if shown {
        indicatif::ProgressBar::new(steps)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed:>4} [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// The per-vertex tables over the main torus.
struct VertexTables {
    uber: DomainCosts,
    specialized: DomainCosts,
    diffuse_only: DomainCosts,
    default_scene: PerBackend,
    numerics: Vec<NumericsRow>,
}

/// The default scene under every numerics variant, and the per-kind costs of the
/// uber, specialized, diffuse-only and other-numerics kernels, each set interleaved.
fn vertex_tables(
    gpu: Option<&Gpu>,
    vertex: &Workload,
    base: &Scene,
    k: usize,
    step: &dyn Fn(&str),
) -> Result<VertexTables> {
    let spec = |n| Variant::new(Kernel::Specialized, n);
    let others = [Numerics::Lecture, Numerics::Fast, Numerics::Compensated];
    let defaults: Vec<(Scene, Variant)> = Numerics::ALL
        .iter()
        .map(|&n| (base.clone(), spec(n)))
        .collect();
    step("default scene, every numerics variant");
    let mut default_pairs = vertex.measure_all(gpu, &defaults)?.into_iter();
    step("light kinds: uber, specialized, diffuse only, numerics variants");
    let default_scene = default_pairs.next().expect("precise first");
    let mut diffuse = base.clone();
    diffuse.material.specular = [0.0; 3];
    // One interleaved set, so drift in the machine's speed affects every variant alike.
    let mut tables: Vec<(&Scene, Variant, &[Kind])> = vec![
        (base, Kernel::Uber.into(), &Kind::ALL),
        (base, Kernel::Specialized.into(), &Kind::ALL),
        (
            &diffuse,
            Kernel::Specialized.into(),
            &[Kind::Directional, Kind::Point],
        ),
    ];
    tables.extend(others.iter().map(|&n| (base, spec(n), &Kind::ALL[..])));
    let mut measured = vertex.costs(gpu, k, &tables)?.into_iter();
    let mut next = || measured.next().expect("one result per table");
    let (uber, specialized, diffuse_only) = (next(), next(), next());
    let numerics = others
        .iter()
        .map(|&n| NumericsRow {
            numerics: n,
            costs: next(),
            default_scene: default_pairs.next().expect("one per variant"),
        })
        .collect();
    Ok(VertexTables {
        uber,
        specialized,
        diffuse_only,
        default_scene,
        numerics,
    })
}

/// ns per vertex with L point lights, specialized, for each L.
fn light_count_profile(
    gpu: Option<&Gpu>,
    profile: &Workload,
    base: &Scene,
    lights: &[usize],
) -> Result<Vec<(usize, PerBackend)>> {
    let counted: Vec<(Scene, Variant)> = lights
        .iter()
        .map(|&l| {
            let scene = builtin::single_kind_scene(base, Kind::Point, l.max(1));
            (scene, Kernel::Specialized.into())
        })
        .collect();
    Ok(lights
        .iter()
        .copied()
        .zip(profile.measure_all(gpu, &counted)?)
        .collect())
}

/// The specialized kernel with K point lights at each size.
fn size_scaling(
    gpu: Option<&Gpu>,
    base: &Scene,
    options: &MainJobOptions,
    step: &dyn Fn(&str),
) -> Result<Vec<(usize, PerBackend)>> {
    let size_scene = builtin::single_kind_scene(base, Kind::Point, options.lights_per_kind);
    let mut sizes = Vec::new();
    for &n in &options.sizes {
        step(&format!("size scaling: {n} vertices"));
        let points = builtin::torus(n.max(1));
        let every = (n / 4096).max(1);
        let sample = Sample {
            step: every,
            points: points.every(every),
        };
        let d = Workload {
            points: &points,
            gbuffer: None,
            sample: &sample,
            runs: options.runs,
        };
        let pair = d.measure_all(gpu, &[(size_scene.clone(), Kernel::Specialized.into())])?;
        sizes.push((n, pair[0]));
    }
    Ok(sizes)
}

/// The city at `MANY_LIGHTS` lamps, brute force against culled at ε = 1e-3.
fn many_lights(
    gpu: Option<&Gpu>,
    options: &MainJobOptions,
) -> Result<Vec<crate::study::sweep::SweepRow>> {
    let backend = match gpu {
        Some(g) => Backend::Gpu(g),
        None => Backend::Cpu,
    };
    crate::study::sweep::run(
        &crate::study::sweep::SweepInput::City {
            points: options.profile_vertices.max(1),
            seed: 1,
            layout: crate::input::city::CityLayout::Streets,
        },
        backend,
        &crate::study::sweep::SweepOptions {
            domain: crate::eval::Domain::Vertex,
            lights: MANY_LIGHTS.to_vec(),
            epsilons: vec![1e-3],
            runs: options.runs.min(3),
            sample: 1024,
            brute_budget: crate::study::sweep::DEFAULT_BRUTE_BUDGET,
            bin_points: crate::cull::BIN_POINTS,
        },
        |_| {},
    )
}

/// Nanoseconds per point-light of the `lights - from` lights `m` has beyond `base`
/// (which has `from`), over `points` points.
fn ns_per_point_light(
    m: &Measured,
    base: &Measured,
    points: usize,
    lights: usize,
    from: usize,
) -> f64 {
    let extra = m.median.as_secs_f64() - base.median.as_secs_f64();
    let added = lights.saturating_sub(from).max(1) as f64;
    extra * 1e9 / (points.max(1) as f64 * added)
}

impl DomainCosts {
    /// Per kind, its K-light measurement and what its marginal cost is taken
    /// over: the one-light measurement, or the no-light one where K is 1, with
    /// that measurement's light count.
    fn against(&self, k: usize) -> impl Iterator<Item = (&PerBackend, &PerBackend, usize)> {
        self.kinds
            .iter()
            .zip(&self.one_light)
            .map(move |((_, p), one)| match k {
                1 => (p, &self.baseline, 0),
                _ => (p, one, 1),
            })
    }

    /// Marginal ns per point-light of each kind over `points` points with `k`
    /// lights a kind: K lights over one, or one light over none where K is 1.
    pub fn marginal(
        &self,
        points: usize,
        k: usize,
        pick: impl Fn(&PerBackend) -> Option<Measured>,
    ) -> Vec<Option<f64>> {
        self.against(k)
            .map(|(p, base, from)| {
                Some(ns_per_point_light(&pick(p)?, &pick(base)?, points, k, from))
            })
            .collect()
    }

    /// Whether each kind's marginal cost stands out of the run-to-run spread: the
    /// K-light runs' fastest slower than the one-light runs' slowest (the no-light
    /// runs' where K is 1). Where it does not, the difference of medians is within
    /// the noise (on a busy 2-vCPU VM a few ns a vertex), and a ratio of it means
    /// little: more runs or vertices resolve it.
    pub fn resolved(
        &self,
        k: usize,
        pick: impl Fn(&PerBackend) -> Option<Measured>,
    ) -> Vec<Option<bool>> {
        self.against(k)
            .map(|(p, base, _)| Some(stands_out(pick(p)?.min, pick(base)?.max)))
            .collect()
    }

    /// What the first light of each kind adds per point beyond its marginal cost
    /// (ns): the per-point work a kernel with no lights skips, such as loading and
    /// normalizing the normal and the view vector.
    pub fn first_light_setup(
        &self,
        points: usize,
        k: usize,
        pick: impl Fn(&PerBackend) -> Option<Measured>,
    ) -> Vec<Option<f64>> {
        let none = pick(&self.baseline);
        self.one_light
            .iter()
            .zip(self.marginal(points, k, &pick))
            .map(|(one, marginal)| {
                let first = ns_per_point_light(&pick(one)?, &none?, points, 1, 0);
                Some(first - marginal?)
            })
            .collect()
    }
}

impl MainJobReport {
    pub fn ns_per_point(&self, m: &Measured) -> f64 {
        m.median.as_secs_f64() * 1e9 / self.options.vertices as f64
    }

    /// Every numerics variant (specialized): its costs and the default scene's error.
    pub fn variants(&self) -> Vec<(Numerics, &DomainCosts, &PerBackend)> {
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
    pub fn trade_off(
        &self,
        costs: &DomainCosts,
        default: &PerBackend,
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

    /// Marginal ns per vertex-light of each kind in `d` (`DomainCosts::marginal`).
    pub fn cost(
        &self,
        d: &DomainCosts,
        pick: impl Fn(&PerBackend) -> Option<Measured>,
    ) -> Vec<Option<f64>> {
        d.marginal(self.options.vertices, self.options.lights_per_kind, pick)
    }

    /// `DomainCosts::resolved` of `d`: which kinds' marginal costs stand out of
    /// the runs' spread.
    pub fn resolved(
        &self,
        d: &DomainCosts,
        pick: impl Fn(&PerBackend) -> Option<Measured>,
    ) -> Vec<Option<bool>> {
        d.resolved(self.options.lights_per_kind, pick)
    }

    /// `DomainCosts::first_light_setup` of `d`, ns per vertex.
    pub fn first_light_setup(
        &self,
        d: &DomainCosts,
        pick: impl Fn(&PerBackend) -> Option<Measured>,
    ) -> Vec<Option<f64>> {
        d.first_light_setup(self.options.vertices, self.options.lights_per_kind, pick)
    }
}

/// Every backend of a [`PerBackend`], by name: the three that time the same
/// scene per vertex.
pub const ALL_BACKENDS: [(&str, Pick); 3] = [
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
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timed(ms: f64) -> PerBackend {
        let m = Measured {
            median: Duration::from_secs_f64(ms * 1e-3),
            min: Duration::ZERO,
            max: Duration::ZERO,
            error: ErrorStats::default(),
            first: None,
            compile: None,
        };
        PerBackend {
            cpu: m,
            simd: None,
            gpu: Some(m),
        }
    }

    /// 1,000,000 points: no lights 4 ms; one directional 7 ms, eight 10.5 ms; one
    /// point 8 ms, eight 22 ms.
    fn costs() -> DomainCosts {
        DomainCosts {
            variant: Kernel::Specialized.into(),
            baseline: timed(4.0),
            one_light: vec![timed(7.0), timed(8.0)],
            kinds: vec![(Kind::Directional, timed(10.5)), (Kind::Point, timed(22.0))],
        }
    }

    fn close(got: Vec<Option<f64>>, want: &[f64]) {
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(want) {
            // Durations hold whole nanoseconds: 1 ns over 1e6 points is 1e-6 ns.
            assert!(
                (g.expect("measured") - w).abs() < 1e-5,
                "{got:?} against {want:?}"
            );
        }
    }

    #[test]
    fn the_marginal_cost_is_k_lights_over_one_per_light_added() {
        // (10.5 - 7) ms / (1e6 points * 7 lights) = 0.5 ns; (22 - 8) / 7e6 = 2 ns.
        let gpu = |p: &PerBackend| p.gpu;
        close(costs().marginal(1_000_000, 8, gpu), &[0.5, 2.0]);
        // The first light: (7 - 4) ms / 1e6 = 3 ns a point, 2.5 beyond its 0.5.
        close(costs().first_light_setup(1_000_000, 8, gpu), &[2.5, 2.0]);
    }

    #[test]
    fn with_one_light_a_kind_the_marginal_cost_is_over_no_lights_and_there_is_no_setup() {
        // As `Workload::costs` measures them: the K-light runs are the one-light runs.
        let mut one = costs();
        for ((_, k), o) in one.kinds.iter_mut().zip(&one.one_light) {
            *k = *o;
        }
        let cpu = |p: &PerBackend| Some(p.cpu);
        close(one.marginal(1_000_000, 1, cpu), &[3.0, 4.0]);
        close(one.first_light_setup(1_000_000, 1, cpu), &[0.0, 0.0]);
    }

    #[test]
    fn a_backend_that_did_not_run_has_no_cost() {
        let simd = |p: &PerBackend| p.simd;
        assert_eq!(costs().marginal(1_000_000, 8, simd), vec![None, None]);
        assert_eq!(
            costs().first_light_setup(1_000_000, 8, simd),
            vec![None, None]
        );
    }

    /// `timed(ms)` whose runs spread over [lo, hi] ms.
    fn spread(ms: f64, lo: f64, hi: f64) -> PerBackend {
        let mut p = timed(ms);
        p.cpu.min = Duration::from_secs_f64(lo * 1e-3);
        p.cpu.max = Duration::from_secs_f64(hi * 1e-3);
        p
    }

    #[test]
    fn a_marginal_cost_is_resolved_only_when_the_runs_do_not_overlap() {
        let cpu = |p: &PerBackend| Some(p.cpu);
        let mut c = costs();
        // Directional: eight lights 10.5 (9.0-12) against one 7 (6.5-9.5): the
        // fastest eight-light run is faster than the slowest one-light run.
        c.one_light = vec![spread(7.0, 6.5, 9.5), spread(8.0, 7.5, 8.5)];
        c.kinds = vec![
            (Kind::Directional, spread(10.5, 9.0, 12.0)),
            (Kind::Point, spread(22.0, 20.0, 25.0)),
        ];
        assert_eq!(c.resolved(8, cpu), vec![Some(false), Some(true)]);
        // A run exactly as slow as the other's slowest does not stand out either.
        c.kinds[1].1 = spread(22.0, 8.5, 25.0);
        assert_eq!(c.resolved(8, cpu), vec![Some(false), Some(false)]);
        // With one light a kind, against the no-light runs.
        c.baseline = spread(4.0, 3.0, 5.0);
        assert_eq!(c.resolved(1, cpu), vec![Some(true), Some(true)]);
        c.baseline = spread(4.0, 3.0, 9.0);
        assert_eq!(c.resolved(1, cpu), vec![Some(false), Some(false)]);
        let simd = |p: &PerBackend| p.simd;
        assert_eq!(c.resolved(8, simd), vec![None, None]);
    }
}
