//! The WGSL evaluators through wgpu.
//!
//! [`Gpu`] owns (or is given) a device and queue and builds each pipeline on first
//! use, cached per (domain, kernel, scene features). A job holds one scene and its
//! inputs resident on the device, so it can be dispatched repeatedly (for timing)
//! and read back once: [`VertexJob`] for points, [`TexelJob`] for G-buffers.
//! Inputs of any size are split to respect the device's limits: points into
//! chunks within the storage-binding and buffer limits, each dispatched as a 2-D
//! grid; images into tiles within `max_texture_dimension_2d`.

mod builtins;
mod culled;
mod faults;
mod probe;
mod ranges;
mod raster;
mod roofline;
mod texel;
mod tuning;
mod user_fn;
mod vertex;

use std::borrow::Cow;
use std::collections::HashMap;
use std::num::NonZeroU64;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub use crate::kernel::features::{Kernel, Numerics, Variant};
pub use culled::CulledJob;
pub use probe::{probe_inputs, Behaviour, LOOP_BUDGET_TRIES, PROBE_EXACT_SUM};
pub use roofline::{
    Roofline, RooflineJob, RooflineKernel, COPY_BYTES_PER_ITEM, FLOPS_PER_FMA_STEP, FMA_STEPS,
};
pub use texel::{NormalFormat, TexelImage, TexelJob, TexelOptions, TexelOutput};
pub use tuning::{DeviceTraits, DeviceTuning, DEFAULT_MAX_CHUNK_POINTS, TUNING_VAR};
pub use user_fn::UserFnJob;
pub use vertex::{VertexJob, VertexPoints};

use crate::error::{one_line, Error, GpuFault, Result};
use crate::kernel::features::Features;
use crate::kernel::layout::{LightData, SceneParams, UNIFORM_LIGHT_CAPACITY};
use crate::kernel::pack::PackedScene;
use crate::kernel::{prune, wgsl};
use crate::scene::Scene;

/// Bytes per point in each of the position, normal and color buffers (one vec4).
const POINT_BYTES: u64 = 16;
/// A vertex normal as three f16 and a pad.
const F16_NORMAL_BYTES: u64 = 8;

/// A GPU evaluator: device, queue and pipelines, created once and reused.
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    /// Indexed by `f16_vertex_normals` (0: f32 normals, 1: f16).
    vertex_layouts: [wgpu::BindGroupLayout; 2],
    /// The per-vertex kernels reading their points from textures (either format).
    vertex_texture_layout: wgpu::BindGroupLayout,
    /// The same with a split loop's pass info and carried sums (vertex_pass.wgsl).
    vertex_pass_layouts: [wgpu::BindGroupLayout; 2],
    texel_layouts: [wgpu::BindGroupLayout; 2],
    /// The same with a split loop's pass info and carried sums (texel_pass.wgsl).
    texel_pass_layouts: [wgpu::BindGroupLayout; 2],
    /// Pipelines built on first use and reused, with the time building took.
    pipelines: Mutex<HashMap<PipelineKey, Built>>,
    /// Errors that reached no error scope, and device loss; reported by the next call.
    fault: Arc<Mutex<Option<String>>>,
    /// Every per-device choice of form and size (`tuning.rs`).
    tuning: DeviceTuning,
    /// The driver's total loop-iteration limit per invocation (`probe::loop_budget`).
    loop_budget: std::sync::OnceLock<Option<u32>>,
    /// Pass timestamps, when the device has `TIMESTAMP_QUERY`.
    timestamps: Option<Timestamps>,
    /// Culled shading's pipelines, per specialization and bin size.
    culled: Mutex<HashMap<(Features, u32), Arc<culled::CulledPipelines>>>,
    /// The G-buffer pass's pipelines, per normal format.
    raster: Mutex<HashMap<NormalFormat, Arc<raster::RasterPipeline>>>,
    /// A fault to provoke, for the tests of fault handling (`faults.rs`).
    #[cfg(feature = "fault-injection")]
    inject: Option<faults::InjectedFault>,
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

/// A two-entry timestamp query set and the buffers its ticks are read through.
struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// Nanoseconds per tick.
    period_ns: f64,
}

impl Timestamps {
    /// A query set and its buffers, where the device has `TIMESTAMP_QUERY`.
    fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Timestamps> {
        device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
            .then(|| Timestamps {
                set: device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("pass timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: 2,
                }),
                resolve: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("timestamp resolve"),
                    size: 16,
                    usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }),
                readback: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("timestamp readback"),
                    size: 16,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                period_ns: f64::from(queue.get_timestamp_period()),
            })
    }
}

/// The bind group layouts every pipeline of a kind shares, created once per device:
/// f32 and f16 normals per vertex, rgba32float and rgba8unorm output per texel.
struct Layouts {
    vertex: [wgpu::BindGroupLayout; 2],
    vertex_textures: wgpu::BindGroupLayout,
    vertex_pass: [wgpu::BindGroupLayout; 2],
    texel: [wgpu::BindGroupLayout; 2],
    texel_pass: [wgpu::BindGroupLayout; 2],
}

impl Layouts {
    fn new(device: &wgpu::Device) -> Result<Layouts> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let [params, lights, uniform_lights] = scene_entries();
        let vertex = [POINT_BYTES, F16_NORMAL_BYTES].map(|normal_bytes| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("lightbench vertex"),
                entries: &[
                    params,
                    lights,
                    uniform_lights,
                    storage_entry(2, true, POINT_BYTES as usize),
                    storage_entry(3, true, normal_bytes as usize),
                    storage_entry(4, false, POINT_BYTES as usize),
                ],
            })
        });
        let vertex_textures = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lightbench vertex textures"),
            entries: &[
                params,
                lights,
                uniform_lights,
                texture_entry(2),
                texture_entry(3),
                storage_entry(4, false, POINT_BYTES as usize),
            ],
        });
        let vertex_pass = [POINT_BYTES, F16_NORMAL_BYTES].map(|normal_bytes| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("lightbench vertex pass"),
                entries: &[
                    params,
                    lights,
                    uniform_lights,
                    storage_entry(2, true, POINT_BYTES as usize),
                    storage_entry(3, true, normal_bytes as usize),
                    storage_entry(4, false, POINT_BYTES as usize),
                    layout_entry(6, wgpu::BufferBindingType::Uniform, 16),
                    storage_entry(7, false, 2 * POINT_BYTES as usize),
                ],
            })
        });
        let texel = [TexelOutput::Rgba32Float, TexelOutput::Rgba8Unorm]
            .map(|output| texel::bind_group_layout(device, output));
        let texel_pass = [TexelOutput::Rgba32Float, TexelOutput::Rgba8Unorm]
            .map(|output| texel::pass_bind_group_layout(device, output));
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::gpu(
                GpuFault::Validation,
                format!(
                    "creating the bind group layouts failed: {}",
                    one_line(&e.to_string())
                ),
            ));
        }
        Ok(Layouts {
            vertex,
            vertex_textures,
            vertex_pass,
            texel,
            texel_pass,
        })
    }
}

/// The slot the first device error lands in: an uncaptured-error handler and a
/// device-lost callback on `device`, each keeping the first message.
fn fault_slot(device: &wgpu::Device) -> Arc<Mutex<Option<String>>> {
    let fault = Arc::new(Mutex::new(None::<String>));
    let sink = fault.clone();
    device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
        let mut slot = sink.lock().unwrap_or_else(|p| p.into_inner());
        slot.get_or_insert_with(|| one_line(&e.to_string()));
    }));
    let sink = fault.clone();
    device.set_device_lost_callback(move |reason, message| {
        let mut slot = sink.lock().unwrap_or_else(|p| p.into_inner());
        slot.get_or_insert_with(|| {
            let detail = if message.is_empty() {
                String::new()
            } else {
                format!(": {message}")
            };
            format!("device lost ({reason:?}){detail}; create a new Gpu to continue")
        });
    });
    fault
}

/// One pass of a light loop over a job's chunks or tiles: its scene (all the
/// lights, or a window of them), pipeline, a bind group per chunk or tile, and
/// for a split loop its pass info.
struct LightPass {
    pipeline: wgpu::ComputePipeline,
    bind_groups: Vec<wgpu::BindGroup>,
    _scene: SceneBuffers,
    _info: Option<wgpu::Buffer>,
}

impl LightPass {
    fn new(
        pipeline: wgpu::ComputePipeline,
        bind_groups: Vec<wgpu::BindGroup>,
        scene: SceneBuffers,
        info: Option<wgpu::Buffer>,
    ) -> LightPass {
        LightPass {
            pipeline,
            bind_groups,
            _scene: scene,
            _info: info,
        }
    }
}

/// A split loop's pass info (first, last) as a uniform buffer.
fn pass_info_buffer(gpu: &Gpu, info: Option<[u32; 4]>) -> Option<wgpu::Buffer> {
    info.map(|i| {
        gpu.filled_buffer(
            "pass info",
            bytemuck::cast_slice(&i),
            wgpu::BufferUsages::UNIFORM,
        )
    })
}

/// The scene's lights in packed order (by kind, stably, as `PackedScene` packs
/// them) cut into consecutive windows of at most `window`, each a scene of its
/// own with everything else unchanged.
fn windows_of(scene: &Scene, window: usize) -> Vec<Scene> {
    let mut packed = scene.lights.clone();
    packed.sort_by_key(|l| crate::kernel::pack::kind_order(&l.source));
    packed
        .chunks(window.max(1))
        .map(|lights| Scene {
            lights: lights.to_vec(),
            ..scene.clone()
        })
        .collect()
}

/// How long one timed pass took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassTime {
    /// Submit → completion on the host.
    pub wall: Duration,
    /// Between the pass's begin and end timestamps, when the device has timestamp
    /// queries (on a CPU device such as llvmpipe they read the host clock too).
    pub device: Option<Duration>,
}

impl std::fmt::Debug for Gpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gpu")
            .field("adapter", &self.info.name)
            .field("backend", &self.info.backend)
            .finish_non_exhaustive()
    }
}

/// One line describing an adapter: name, backend, device type and driver.
pub fn describe_adapter(info: &wgpu::AdapterInfo) -> String {
    let mut s = format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type);
    if !info.driver.is_empty() || !info.driver_info.is_empty() {
        s.push_str(&format!(", driver {} {}", info.driver, info.driver_info));
    }
    s.trim_end().to_string()
}

/// A pipeline: which kernel for which domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum PipelineKey {
    /// The last field: the unrolling tier (`wgsl::unroll_tier`).
    Vertex(KernelSpec, Numerics, VertexPoints, usize),
    /// One pass of a split per-vertex light loop.
    VertexPass(KernelSpec, Numerics),
    Texel(TexelOutput, u32, KernelSpec, Numerics, usize),
    /// One pass of a split per-texel light loop.
    TexelPass(TexelOutput, u32, KernelSpec, Numerics),
}

#[derive(Clone)]
struct Built {
    pipeline: wgpu::ComputePipeline,
    /// Wall time of create_compute_pipeline (some drivers compile later, at the
    /// first dispatch: see the main job's first-dispatch time).
    compile: Duration,
}

/// What a pipeline compiles for a scene: the uber kernel, whose one choice is
/// where its lights come from (the uniform copy where the scene's lights fit it:
/// `Features::uniform_lights`), or the kernel specialized to the scene's features.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum KernelSpec {
    Uber { uniform_lights: bool },
    Specialized(Features),
}

impl KernelSpec {
    fn of(kernel: Kernel, features: &Features) -> KernelSpec {
        match kernel {
            Kernel::Uber => KernelSpec::Uber {
                uniform_lights: features.uniform_lights,
            },
            Kernel::Specialized => KernelSpec::Specialized(*features),
        }
    }

    /// The specialized kernel's features; `None` for the uber kernel.
    fn features(&self) -> Option<&Features> {
        match self {
            KernelSpec::Uber { .. } => None,
            KernelSpec::Specialized(f) => Some(f),
        }
    }

    /// The `override` values this kernel compiles with (NUMERICS aside).
    fn overrides(&self) -> Vec<(&'static str, f64)> {
        match self {
            KernelSpec::Uber { uniform_lights } => {
                vec![("UNIFORM_LIGHTS", f64::from(u8::from(*uniform_lights)))]
            }
            KernelSpec::Specialized(f) => f.overrides(),
        }
    }

    fn describe(&self) -> String {
        match self {
            KernelSpec::Uber {
                uniform_lights: true,
            } => "uber".to_string(),
            KernelSpec::Uber {
                uniform_lights: false,
            } => "uber [storage lights]".to_string(),
            KernelSpec::Specialized(f) => format!("specialized [{}]", f.describe()),
        }
    }
}

/// The scene's uniform and light buffers, shared by every kernel's bind group.
pub(crate) struct SceneBuffers {
    params: wgpu::Buffer,
    lights: wgpu::Buffer,
    /// The first `UNIFORM_LIGHT_CAPACITY` lights (zero-padded).
    uniform_lights: wgpu::Buffer,
    features: Features,
}

/// A grid of `groups` workgroups within `per_dim` a dimension, with its rows equally
/// full: llvmpipe shares a dispatch among its threads by rows, so a second row
/// holding one workgroup (x = per_dim, y = 2) left one thread all the work and
/// halved the throughput from 65536 workgroups (4,194,304 points) up.
pub(crate) fn balanced_grid(groups: u32, per_dim: u32) -> (u32, u32) {
    let y = groups.div_ceil(per_dim.max(1)).max(1);
    (groups.div_ceil(y), y)
}

/// Which adapter to use: wgpu's default (honouring `WGPU_BACKEND`,
/// `WGPU_ADAPTER_NAME`, `WGPU_POWER_PREF`), or one of [`adapters`] by index or by
/// a case-insensitive part of its name (the first that matches).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AdapterChoice {
    Default,
    Index(usize),
    Name(String),
}

impl AdapterChoice {
    /// `INDEX` or `NAME`, as `--adapter` takes it.
    pub fn parse(s: &str) -> AdapterChoice {
        match s.trim().parse::<usize>() {
            Ok(i) => AdapterChoice::Index(i),
            Err(_) => AdapterChoice::Name(s.trim().to_string()),
        }
    }
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

/// Every adapter wgpu finds, in its order (the indices `--adapter` takes).
pub fn adapters() -> Vec<wgpu::Adapter> {
    pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()))
}

/// One line per adapter: index, name, backend, type, driver and its version,
/// key limits and timestamp support.
pub fn describe_adapters(list: &[wgpu::Adapter]) -> Vec<String> {
    list.iter()
        .enumerate()
        .map(|(i, a)| {
            let l = a.limits();
            let timestamps = a.features().contains(wgpu::Features::TIMESTAMP_QUERY);
            format!(
                "{i}: {}; storage binding {} MiB, buffer {} MiB, {} workgroups per dimension, {} invocations per workgroup, timestamp queries {}",
                describe_adapter(&a.get_info()),
                l.max_storage_buffer_binding_size >> 20,
                l.max_buffer_size >> 20,
                l.max_compute_workgroups_per_dimension,
                l.max_compute_invocations_per_workgroup,
                if timestamps { "yes" } else { "no" }
            )
        })
        .collect()
}

/// An adapter's tuning: its defaults, and what is in effect with
/// `LIGHTBENCH_TUNING`'s overrides (the device a [`Gpu`] makes on it gets the second).
pub fn adapter_tuning(adapter: &wgpu::Adapter) -> Result<(DeviceTuning, DeviceTuning)> {
    let info = adapter.get_info();
    let limits = adapter.limits();
    let traits = DeviceTraits {
        info: &info,
        features: adapter.features() & wgpu::Features::SUBGROUP,
        limits: &limits,
    };
    Ok((
        DeviceTuning::defaults(&traits),
        DeviceTuning::from_env(&traits)?,
    ))
}

/// llvmpipe's total loop iterations per invocation (gallivm's loop limiter).
const LLVMPIPE_LOOP_BUDGET: usize = 65535;

impl Gpu {
    /// Creates an adapter and device, honouring `WGPU_BACKEND`, `WGPU_ADAPTER_NAME`
    /// and `WGPU_POWER_PREF`.
    pub fn new() -> Result<Gpu> {
        let instance = instance();
        let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
            &instance, None,
        ))
        .map_err(|e| Error::NoAdapter {
            detail: format!(" ({e})"),
        })?;
        Gpu::from_adapter(&adapter)
    }

    /// Creates a device on the chosen adapter. An index or a name that matches
    /// none is bad input naming `lightbench adapters`; with no adapter at all, the
    /// error is [`Error::NoAdapter`].
    pub fn with_adapter(choice: &AdapterChoice) -> Result<Gpu> {
        let list = match choice {
            AdapterChoice::Default => return Gpu::new(),
            _ => adapters(),
        };
        if list.is_empty() {
            return Err(Error::NoAdapter {
                detail: String::new(),
            });
        }
        let (found, asked) = match choice {
            AdapterChoice::Index(i) => (list.get(*i), i.to_string()),
            AdapterChoice::Name(name) => {
                let lower = name.to_lowercase();
                let found = list
                    .iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&lower));
                (found, format!("{name:?}"))
            }
            AdapterChoice::Default => (None, String::new()),
        };
        let adapter = found.ok_or_else(|| {
            Error::input(
                "command line",
                "--adapter",
                format!(
                    "{asked}: no such adapter among the {} found (`lightbench adapters` lists them)",
                    list.len()
                ),
            )
        })?;
        Gpu::from_adapter(adapter)
    }

    /// Creates a device on the caller's adapter, with the adapter's own limits
    /// (wgpu's defaults would cap storage bindings at 128 MiB on every device).
    pub fn from_adapter(adapter: &wgpu::Adapter) -> Result<Gpu> {
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("lightbench"),
            required_limits: adapter.limits(),
            // Timestamp queries where the adapter has them: device-side kernel time;
            // subgroups for the per-vertex kernels' index on llvmpipe (vertex.rs).
            required_features: adapter.features()
                & (wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::SUBGROUP),
            memory_hints: wgpu::MemoryHints::Performance,
            ..Default::default()
        }))
        .map_err(|e| Error::gpu(GpuFault::Device, format!("requesting a device failed: {e}")))?;
        Gpu::from_device(device, queue, adapter.get_info())
    }

    /// Uses the caller's device and queue. Installs an uncaptured-error handler and
    /// a device-lost callback on it, so device errors come back as [`Error::Gpu`].
    pub fn from_device(
        device: wgpu::Device,
        queue: wgpu::Queue,
        info: wgpu::AdapterInfo,
    ) -> Result<Gpu> {
        let fault = fault_slot(&device);
        let layouts = Layouts::new(&device)?;
        let timestamps = Timestamps::new(&device, &queue);
        let tuning = DeviceTuning::from_env(&DeviceTraits {
            info: &info,
            features: device.features(),
            limits: &device.limits(),
        })?;
        let gpu = Gpu {
            device,
            queue,
            info,
            vertex_layouts: layouts.vertex,
            vertex_texture_layout: layouts.vertex_textures,
            vertex_pass_layouts: layouts.vertex_pass,
            texel_layouts: layouts.texel,
            texel_pass_layouts: layouts.texel_pass,
            pipelines: Mutex::new(HashMap::new()),
            fault,
            tuning,
            loop_budget: std::sync::OnceLock::new(),
            timestamps,
            culled: Mutex::new(HashMap::new()),
            raster: Mutex::new(HashMap::new()),
            #[cfg(feature = "fault-injection")]
            inject: faults::InjectedFault::from_env(),
        };
        gpu.check_fault()?;
        Ok(gpu)
    }

    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// The per-device choices in effect: the device's defaults, `LIGHTBENCH_TUNING`
    /// and any setter called since.
    pub fn tuning(&self) -> DeviceTuning {
        self.tuning
    }

    /// Drops every cached lighting pipeline, for a device-level choice that is
    /// not part of their keys (`set_branch_free_ranges`, `set_subgroup_index`,
    /// `set_texture_inputs`).
    fn clear_pipelines(&mut self) {
        self.pipelines
            .get_mut()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
        self.culled
            .get_mut()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
    }

    /// The pipeline for `key`, built now (returning its build time) or cached.
    fn pipeline(&self, key: PipelineKey) -> Result<(wgpu::ComputePipeline, Option<Duration>)> {
        let mut cache = self.pipelines.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(b) = cache.get(&key) {
            return Ok((b.pipeline.clone(), None));
        }
        let (layout, label, source, entry, spec, side, numerics) = match key {
            PipelineKey::Vertex(f, numerics, points, tier) => (
                self.vertex_layout(numerics),
                "vertex.wgsl",
                self.vertex_source(numerics, tier),
                points.entry(),
                f,
                None,
                numerics,
            ),
            PipelineKey::VertexPass(f, numerics) => (
                &self.vertex_pass_layouts[usize::from(numerics.f16_vertex_normals())],
                "vertex_pass.wgsl",
                if numerics.f16_vertex_normals() {
                    wgsl::VERTEX_PASS_F16_NORMALS
                } else {
                    wgsl::VERTEX_PASS
                },
                wgsl::VERTEX_PASS_ENTRY,
                f,
                None,
                numerics,
            ),
            PipelineKey::Texel(output, side, f, numerics, tier) => (
                &self.texel_layouts[output.index()],
                "texel.wgsl",
                output.source(tier),
                wgsl::TEXEL_ENTRY,
                f,
                Some(side),
                numerics,
            ),
            PipelineKey::TexelPass(output, side, f, numerics) => (
                &self.texel_pass_layouts[output.index()],
                "texel_pass.wgsl",
                output.pass_source(),
                wgsl::TEXEL_PASS_ENTRY,
                f,
                Some(side),
                numerics,
            ),
        };
        let mut constants = spec.overrides();
        constants.push(("NUMERICS", f64::from(numerics.code())));
        constants.extend(self.branch_form_overrides());
        if let Some(side) = side {
            constants.push((wgsl::TEXEL_WORKGROUP_OVERRIDE, f64::from(side)));
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let start = Instant::now();
        let source = self.injected_source(source);
        let pipeline = build_pipeline(
            &self.device,
            Some(layout),
            label,
            &source,
            entry,
            &constants,
        );
        let compile = start.elapsed();
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::gpu(
                GpuFault::Validation,
                format!(
                    "building the {label} pipeline failed: {}",
                    one_line(&e.to_string())
                ),
            ));
        }
        cache.insert(
            key,
            Built {
                pipeline: pipeline.clone(),
                compile,
            },
        );
        Ok((pipeline, Some(compile)))
    }

    /// Build times of every pipeline built so far: (description, time).
    pub fn compile_times(&self) -> Vec<(String, Duration)> {
        let cache = self.pipelines.lock().unwrap_or_else(|p| p.into_inner());
        let mut v: Vec<(String, Duration)> = cache
            .iter()
            .map(|(k, b)| {
                let what = KernelSpec::describe;
                let name = match k {
                    PipelineKey::Vertex(f, n, p, t) => {
                        let spelled = wgsl::UNROLL_TIERS[*t];
                        format!(
                            "vertex {}/{} x{} spelled {spelled}",
                            what(f),
                            n.name(),
                            p.count()
                        )
                    }
                    PipelineKey::VertexPass(f, n) => {
                        format!("vertex pass {}/{}", what(f), n.name())
                    }
                    PipelineKey::Texel(o, side, f, n, t) => {
                        let spelled = wgsl::UNROLL_TIERS[*t];
                        format!(
                            "texel {o:?} {side}x{side} {}/{} spelled {spelled}",
                            what(f),
                            n.name()
                        )
                    }
                    PipelineKey::TexelPass(o, side, f, n) => {
                        format!("texel pass {o:?} {side}x{side} {}/{}", what(f), n.name())
                    }
                };
                (name, b.compile)
            })
            .collect();
        v.sort();
        v
    }

    /// Caps points per chunk (the device's limits cap it too).
    pub fn set_max_chunk_points(&mut self, max: usize) {
        self.tuning.max_chunk_points = max.max(1);
    }

    /// An error caught by an error scope, as one line; a lost device is named as such
    /// (its operations fail validation with less telling messages).
    fn scope_error(&self, context: &str, e: wgpu::Error) -> Error {
        // The device-lost callback runs during a poll.
        let _ = self.device.poll(wgpu::PollType::Poll);
        if let Err(lost) = self.check_fault() {
            return lost;
        }
        let fault = match e {
            wgpu::Error::OutOfMemory { .. } => GpuFault::OutOfMemory,
            _ => GpuFault::Validation,
        };
        Error::gpu(fault, format!("{context}: {}", one_line(&e.to_string())))
    }

    fn check_fault(&self) -> Result<()> {
        let slot = self.fault.lock().unwrap_or_else(|p| p.into_inner());
        match slot.as_ref() {
            Some(message) => Err(Error::gpu(GpuFault::Lost, message.clone())),
            None => Ok(()),
        }
    }

    fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| {
                Error::gpu(
                    GpuFault::Device,
                    format!("waiting for the device failed: {e}"),
                )
            })?;
        self.check_fault()
    }

    /// A buffer holding `contents`. Not `DeviceExt::create_buffer_init`: that panics
    /// when the device is lost, while `write_buffer` reports through error scopes.
    fn filled_buffer(
        &self,
        label: &str,
        contents: &[u8],
        usage: wgpu::BufferUsages,
    ) -> wgpu::Buffer {
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: contents.len() as u64,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.queue.write_buffer(&buffer, 0, contents);
        buffer
    }

    /// Uploads the scene's constants; call inside the caller's error scopes.
    /// Refused when a kernel's loop over every light would pass the device's
    /// loop budget ([`Gpu::check_loop`]).
    fn upload_scene(&self, scene: &Scene) -> Result<SceneBuffers> {
        self.check_binding(scene.lights.len())?;
        self.check_loop(scene.lights.len())?;
        self.upload_scene_buffers(scene)
    }

    /// The lights are one storage binding: refuse more than fit, by name.
    fn check_binding(&self, lights: usize) -> Result<()> {
        let per_light = std::mem::size_of::<LightData>() as u64;
        let bytes = lights.max(1) as u64 * per_light;
        let limit = self.device.limits().max_storage_buffer_binding_size;
        if bytes > limit {
            return Err(Error::gpu(
                GpuFault::Limit,
                format!(
                    "{lights} lights take {} MiB, more than this device's storage binding ({} MiB): use at most {} lights here, or the cpu backend",
                    bytes >> 20,
                    limit >> 20,
                    limit / per_light
                ),
            ));
        }
        Ok(())
    }

    /// Refuses a kernel whose invocations would run more than the device's loop
    /// budget (llvmpipe's loop limiter ends every loop after that, silently).
    /// Counts below the smallest known budget skip the probe.
    pub(crate) fn check_loop(&self, iterations: usize) -> Result<()> {
        if self.loop_fits(iterations)? {
            return Ok(());
        }
        match self.loop_budget()? {
            Some(budget) => Err(Error::gpu(
                GpuFault::Limit,
                format!(
                    "{iterations} lights: this device ({}) stops a shader's loops after {budget} iterations per invocation in total (llvmpipe's loop limiter), so the light loop would end early and the colors would be wrong; brute force is split into passes and culled shading takes lists built on the cpu, but this kernel loops over every light: use at most {budget} lights here, or the cpu backend",
                    self.info.name
                ),
            )),
            _ => Ok(()),
        }
    }

    /// The scene's buffers with no loop check: for kernels whose loops are
    /// shorter than the light count (culled shading over lists).
    fn upload_scene_buffers(&self, scene: &Scene) -> Result<SceneBuffers> {
        self.check_binding(scene.lights.len())?;
        let packed = PackedScene::new(scene);
        let mut head = packed.lights[..packed.lights.len().min(UNIFORM_LIGHT_CAPACITY)].to_vec();
        head.resize(UNIFORM_LIGHT_CAPACITY, LightData::default());
        // A zero-size binding is invalid: a scene without lights still binds one slot.
        let mut lights = packed.lights;
        if lights.is_empty() {
            lights.push(LightData::default());
        }
        Ok(SceneBuffers {
            uniform_lights: self.filled_buffer(
                "uniform lights",
                bytemuck::cast_slice(&head),
                wgpu::BufferUsages::UNIFORM,
            ),
            features: packed.features,
            params: self.filled_buffer(
                "scene params",
                bytemuck::bytes_of(&packed.params),
                wgpu::BufferUsages::UNIFORM,
            ),
            lights: self.filled_buffer(
                "lights",
                bytemuck::cast_slice(&lights),
                wgpu::BufferUsages::STORAGE,
            ),
        })
    }

    /// Whether an invocation may run `iterations` loop iterations here without the
    /// device's loop budget stopping it.
    pub(crate) fn loop_fits(&self, iterations: usize) -> Result<bool> {
        let smallest_budget = self
            .injected_loop_budget()
            .map_or(LLVMPIPE_LOOP_BUDGET, |b| b as usize);
        if iterations <= smallest_budget {
            return Ok(true);
        }
        Ok(self
            .loop_budget()?
            .is_none_or(|budget| iterations <= budget as usize))
    }

    /// The most lights one pass of a light loop may visit here: `None` when
    /// `lights` fit one pass, else the smaller of the device's loop budget
    /// (where it stops loops) and the lights one storage binding holds.
    fn loop_window(&self, lights: usize) -> Result<Option<usize>> {
        let per_light = std::mem::size_of::<LightData>() as u64;
        let fit = (self.device.limits().max_storage_buffer_binding_size / per_light).max(1);
        let fit = usize::try_from(fit).unwrap_or(usize::MAX);
        let smallest_budget = self
            .injected_loop_budget()
            .map_or(LLVMPIPE_LOOP_BUDGET, |b| b as usize);
        let budget = if lights > smallest_budget {
            self.loop_budget()?.map(|b| (b as usize).max(1))
        } else {
            None
        };
        let window = budget.map_or(fit, |b| b.min(fit));
        Ok((lights > window).then_some(window))
    }

    /// The scenes a brute-force light loop runs as passes: the scene itself, or
    /// windows of its packed lights that each fit [`Gpu::loop_window`].
    fn light_windows(&self, scene: &Scene) -> Result<Vec<Scene>> {
        Ok(match self.loop_window(scene.lights.len())? {
            None => vec![scene.clone()],
            Some(window) => windows_of(scene, window),
        })
    }

    /// One pass per window, in light order, each built by `build` with its pass
    /// info (`None` when there is one window: the one-pass kernel); the first
    /// pipeline build time among them.
    fn light_passes(
        &self,
        windows: &[Scene],
        mut build: impl FnMut(&Scene, Option<[u32; 4]>) -> Result<(LightPass, Option<Duration>)>,
    ) -> Result<(Vec<LightPass>, Option<Duration>)> {
        let n = windows.len();
        let mut passes = Vec::with_capacity(n);
        let mut compile = None;
        for (k, window) in windows.iter().enumerate() {
            let info = (n > 1).then_some([u32::from(k == 0), u32::from(k + 1 == n), 0, 0]);
            let (pass, built) = build(window, info)?;
            compile = compile.or(built);
            passes.push(pass);
        }
        Ok((passes, compile))
    }

    /// A pass's bind group: `entries`, plus a split loop's pass info (6) and
    /// carried sums (7) where it has them.
    fn pass_bind_group<'a>(
        &self,
        label: &str,
        layout: &wgpu::BindGroupLayout,
        mut entries: Vec<wgpu::BindGroupEntry<'a>>,
        info: &'a Option<wgpu::Buffer>,
        carry: &'a Option<wgpu::Buffer>,
    ) -> wgpu::BindGroup {
        if let (Some(info), Some(carry)) = (info, carry) {
            entries.push(whole(6, info));
            entries.push(whole(7, carry));
        }
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout,
            entries: &entries,
        })
    }

    /// A storage buffer of `size` bytes, or [`Error::Gpu`] when the device refuses it
    /// (larger than its limits, or out of memory), caught by wgpu's error scopes.
    pub fn try_create_buffer(&self, size: u64, label: &str) -> Result<wgpu::Buffer> {
        self.scoped(&format!("creating {label} ({size} bytes)"), || {
            Ok(self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            }))
        })
    }

    /// Runs `build` between out-of-memory and validation scopes; errors from either
    /// come back as [`Error::Gpu`] with `what` as context.
    fn scoped<T>(&self, what: &str, build: impl FnOnce() -> Result<T>) -> Result<T> {
        self.check_fault()?;
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let built = build();
        let invalid = pollster::block_on(validation.pop());
        let out_of_memory = pollster::block_on(oom.pop());
        let value = built?;
        if let Some(e) = invalid {
            return Err(self.scope_error(&format!("{what} failed"), e));
        }
        if let Some(e) = out_of_memory {
            return Err(self.scope_error(&format!("out of device memory: {what}"), e));
        }
        self.check_fault()?;
        Ok(value)
    }

    /// Submits one command buffer and waits; returns submit → completion wall time.
    fn submit_and_wait(
        &self,
        what: &str,
        commands: wgpu::CommandBuffer,
    ) -> Result<std::time::Duration> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let start = std::time::Instant::now();
        self.queue.submit([commands]);
        let waited = self.wait();
        let elapsed = start.elapsed();
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(self.scope_error(&format!("{what} failed"), e));
        }
        waited?;
        Ok(elapsed)
    }

    /// Encodes one compute pass running `pipeline` once per (bind group, grid),
    /// submits it and waits; returns submit → completion wall time.
    fn run_pass<'a>(
        &self,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        dispatches: impl Iterator<Item = (&'a wgpu::BindGroup, (u32, u32))>,
    ) -> Result<Duration> {
        Ok(self
            .run_pass_timed(label, pipeline, dispatches, false)?
            .wall)
    }

    /// Runs `passes` in order (a split light loop's windows, or one), each over
    /// its dispatches; their times added.
    fn run_passes<'a, D>(
        &self,
        label: &str,
        passes: impl Iterator<Item = (&'a wgpu::ComputePipeline, D)>,
        timed: bool,
    ) -> Result<PassTime>
    where
        D: Iterator<Item = (&'a wgpu::BindGroup, (u32, u32))>,
    {
        let mut total = PassTime {
            wall: Duration::ZERO,
            device: Some(Duration::ZERO),
        };
        for (pipeline, dispatches) in passes {
            let t = self.run_pass_timed(label, pipeline, dispatches, timed)?;
            total.wall += t.wall;
            total.device = total.device.zip(t.device).map(|(a, b)| a + b);
        }
        Ok(total)
    }

    /// Whether passes can be timed on the device (`TIMESTAMP_QUERY`).
    pub fn has_timestamps(&self) -> bool {
        self.timestamps.is_some()
    }

    /// As `run_pass`; with `timed` and a device that has timestamp queries, the pass
    /// also records begin and end timestamps, read back after completion (outside
    /// the wall time).
    fn run_pass_timed<'a>(
        &self,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        dispatches: impl Iterator<Item = (&'a wgpu::BindGroup, (u32, u32))>,
        timed: bool,
    ) -> Result<PassTime> {
        let ts = self.timestamps.as_ref().filter(|_| timed);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: ts.map(|t| wgpu::ComputePassTimestampWrites {
                    query_set: &t.set,
                    beginning_of_pass_write_index: Some(0),
                    end_of_pass_write_index: Some(1),
                }),
            });
            pass.set_pipeline(pipeline);
            for (bind_group, (x, y)) in dispatches {
                pass.set_bind_group(0, bind_group, &[]);
                pass.dispatch_workgroups(x, y, 1);
            }
        }
        if let Some(t) = ts {
            encoder.resolve_query_set(&t.set, 0..2, &t.resolve, 0);
            encoder.copy_buffer_to_buffer(&t.resolve, 0, &t.readback, 0, 16);
        }
        let wall = self.submit_and_wait(label, encoder.finish())?;
        let device = match ts {
            Some(t) => {
                let mut ticks = [0u64; 2];
                self.read_mapped(&t.readback, 16, |b| {
                    ticks.copy_from_slice(bytemuck::cast_slice(b))
                })?;
                let ns = ticks[1].saturating_sub(ticks[0]) as f64 * t.period_ns;
                Some(Duration::from_secs_f64(ns * 1e-9))
            }
            None => None,
        };
        Ok(PassTime { wall, device })
    }

    /// Runs a standalone module that reads binding 0 and writes binding 1 (the
    /// probes): `input` in, `output_bytes` back, one dispatch of `grid`.
    fn run_in_out(
        &self,
        program: &InOut,
        input: &[u8],
        output_bytes: u64,
        grid: (u32, u32),
    ) -> Result<Vec<u8>> {
        let (pipeline, bind_group, output, staging) =
            self.scoped(&format!("building {}", program.what), || {
                let pipeline = self.auto_pipeline(
                    program.what,
                    program.source,
                    program.entry,
                    program.constants,
                );
                let input = self.filled_buffer("probe in", input, wgpu::BufferUsages::STORAGE);
                let buffer = |label, usage| {
                    self.device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some(label),
                        size: output_bytes,
                        usage,
                        mapped_at_creation: false,
                    })
                };
                let output = buffer(
                    "probe out",
                    wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                );
                let staging = buffer(
                    "probe readback",
                    wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                );
                let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(program.what),
                    layout: &pipeline.get_bind_group_layout(0),
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: input.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: output.as_entire_binding(),
                        },
                    ],
                });
                Ok((pipeline, bind_group, output, staging))
            })?;
        self.run_pass(
            program.what,
            &pipeline,
            std::iter::once((&bind_group, grid)),
        )?;
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some(program.what),
            });
        encoder.copy_buffer_to_buffer(&output, 0, &staging, 0, output_bytes);
        self.submit_and_wait(program.what, encoder.finish())?;
        let mut out = Vec::with_capacity(output_bytes as usize);
        self.read_mapped(&staging, output_bytes, |b| out.extend_from_slice(b))?;
        Ok(out)
    }

    /// A pipeline for `entry` of a standalone module (the probes), with its bind
    /// group layout derived from the shader; call inside an error scope.
    fn auto_pipeline(
        &self,
        label: &str,
        source: &str,
        entry: &str,
        constants: &[(&str, f64)],
    ) -> wgpu::ComputePipeline {
        build_pipeline(&self.device, None, label, source, entry, constants)
    }

    /// Waits until every submitted operation (including queued buffer writes) is done.
    pub fn wait_idle(&self) -> Result<()> {
        self.queue.submit([]);
        self.wait()
    }

    /// Maps `bytes` of a MAP_READ buffer, hands them to `read`, and unmaps.
    fn read_mapped(
        &self,
        buffer: &wgpu::Buffer,
        bytes: u64,
        read: impl FnOnce(&[u8]),
    ) -> Result<()> {
        let slice = buffer.slice(0..bytes);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|_| Error::gpu(GpuFault::Readback, "readback was never completed"))?
            .map_err(|e| {
                Error::gpu(
                    GpuFault::Readback,
                    format!("mapping the readback buffer failed: {e}"),
                )
            })?;
        {
            let view = slice
                .get_mapped_range()
                .map_err(|e| Error::gpu(GpuFault::Readback, format!("reading back failed: {e}")))?;
            read(&view);
        }
        buffer.unmap();
        Ok(())
    }
}

/// A standalone module for [`Gpu::run_in_out`]: what it is (for messages), its
/// source, entry point and override values.
pub(crate) struct InOut<'a> {
    pub what: &'a str,
    pub source: &'a str,
    pub entry: &'a str,
    pub constants: &'a [(&'a str, f64)],
}

/// A compute pipeline for `entry` of `source`; `layout: None` derives the bind
/// group layout from the shader.
fn build_pipeline(
    device: &wgpu::Device,
    layout: Option<&wgpu::BindGroupLayout>,
    label: &str,
    source: &str,
    entry: &str,
    constants: &[(&str, f64)],
) -> wgpu::ComputePipeline {
    let pipeline_layout = layout.map(|layout| {
        device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(layout)],
            immediate_size: 0,
        })
    });
    // The module with its overrides applied and its dead branches pruned: the
    // same code, its pipeline built 6-30× as fast on lavapipe (kernel/prune.rs).
    // Should that fail, wgpu gets the WGSL and says what is wrong in its own terms.
    let (source, constants) = match prune::specialize(source, entry, constants) {
        Ok(module) => (wgpu::ShaderSource::Naga(Cow::Owned(module)), &[][..]),
        Err(_) => (wgpu::ShaderSource::Wgsl(source.into()), constants),
    };
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source,
    });
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: pipeline_layout.as_ref(),
        module: &module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants,
            ..Default::default()
        },
        cache: None,
    })
}

const UNIFORM_LIGHT_BYTES: usize = UNIFORM_LIGHT_CAPACITY * std::mem::size_of::<LightData>();

/// Bindings 0 (params), 1 (lights) and 5 (the uniform copy of the first lights),
/// the same in every kernel (scene.wgsl).
fn scene_entries() -> [wgpu::BindGroupLayoutEntry; 3] {
    [
        layout_entry(
            0,
            wgpu::BufferBindingType::Uniform,
            std::mem::size_of::<SceneParams>(),
        ),
        storage_entry(1, true, std::mem::size_of::<LightData>()),
        layout_entry(5, wgpu::BufferBindingType::Uniform, UNIFORM_LIGHT_BYTES),
    ]
}

/// Bind group entries 0, 1 and 5 for a scene.
fn scene_bindings(scene: &SceneBuffers) -> [wgpu::BindGroupEntry<'_>; 3] {
    [
        whole(0, &scene.params),
        whole(1, &scene.lights),
        whole(5, &scene.uniform_lights),
    ]
}

fn layout_entry(
    binding: u32,
    ty: wgpu::BufferBindingType,
    min_size: usize,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: NonZeroU64::new(min_size as u64),
        },
        count: None,
    }
}

fn storage_entry(binding: u32, read_only: bool, element: usize) -> wgpu::BindGroupLayoutEntry {
    layout_entry(
        binding,
        wgpu::BufferBindingType::Storage { read_only },
        element,
    )
}

/// A 2-D float texture read by `textureLoad` (no sampler, so any float format).
fn texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

fn whole(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

#[cfg(test)]
mod tests {
    use super::balanced_grid;

    #[test]
    fn balanced_grids_cover_every_group_with_equal_rows() {
        for (groups, per_dim) in [
            (1, 65535),
            (65535, 65535),
            (65536, 65535),
            (131071, 65535),
            (10, 3),
        ] {
            let (x, y) = balanced_grid(groups, per_dim);
            assert!(x <= per_dim && x * y >= groups, "{groups}: {x} x {y}");
            // Rows are equally full: the last one lacks less than one row's share.
            assert!(x * y - groups < y, "{groups}: {x} x {y}");
        }
        assert_eq!(balanced_grid(65536, 65535), (32768, 2));
    }
}
