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
mod device;
mod faults;
mod layouts;
mod passes;
mod pipelines;
mod plan;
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

pub use device::{
    adapter_tuning, adapters, describe_adapter, describe_adapters, describe_limits, AdapterChoice,
};
use layouts::*;
pub use passes::PassTime;
use passes::*;
pub(crate) use passes::{balanced_grid, InOut, SceneBuffers};
use pipelines::*;
pub use plan::{
    device_pipelines, reflect, scene_pipelines, Binding, PlannedPipeline, Reflection, RenderState,
    Stage,
};
