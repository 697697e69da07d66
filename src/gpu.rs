//! The WGSL evaluator through wgpu.
//!
//! [`Gpu`] owns (or is given) a device and queue and builds its pipeline once; a
//! [`VertexJob`] holds one scene and point set resident on the device so it can be
//! dispatched repeatedly (for timing) and read back once. Any point count works:
//! points are split into chunks that respect the device's storage-binding and
//! buffer limits, and each chunk is dispatched as a 2-D grid of workgroups so no
//! dimension exceeds `max_compute_workgroups_per_dimension`.

use std::num::NonZeroU64;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::error::{one_line, Error, Result};
use crate::gpu_types::{LightData, SceneParams};
use crate::model::PackedScene;
use crate::points::Points;
use crate::scene::Scene;
use crate::shaders;

/// Bytes per point in each of the position, normal and color buffers (one vec4).
const POINT_BYTES: u64 = 16;
/// Upper bound on points per chunk. 4 Mi points is 64 MiB per buffer: large enough
/// that per-chunk overhead is negligible, small enough to bound staging memory.
pub const DEFAULT_MAX_CHUNK_POINTS: usize = 1 << 22;

/// A GPU evaluator: device, queue and the per-vertex pipeline, created once.
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    layout: wgpu::BindGroupLayout,
    vertex: wgpu::ComputePipeline,
    /// Errors that reached no error scope, and device loss; reported by the next call.
    fault: Arc<Mutex<Option<String>>>,
    max_chunk_points: usize,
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

impl Gpu {
    /// Creates an adapter and device, honouring `WGPU_BACKEND`, `WGPU_ADAPTER_NAME`
    /// and `WGPU_POWER_PREF`.
    pub fn new() -> Result<Gpu> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
            &instance, None,
        ))
        .map_err(|e| Error::NoAdapter {
            detail: format!(" ({e})"),
        })?;
        Gpu::from_adapter(&adapter)
    }

    /// Creates a device on the caller's adapter, with the adapter's own limits
    /// (wgpu's defaults would cap storage bindings at 128 MiB on every device).
    pub fn from_adapter(adapter: &wgpu::Adapter) -> Result<Gpu> {
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("lightbench"),
            required_limits: adapter.limits(),
            memory_hints: wgpu::MemoryHints::Performance,
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("requesting a device failed: {e}")))?;
        Gpu::from_device(device, queue, adapter.get_info())
    }

    /// Uses the caller's device and queue. Installs an uncaptured-error handler and
    /// a device-lost callback on it, so device errors come back as [`Error::Gpu`].
    pub fn from_device(
        device: wgpu::Device,
        queue: wgpu::Queue,
        info: wgpu::AdapterInfo,
    ) -> Result<Gpu> {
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

        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lightbench vertex"),
            entries: &[
                layout_entry(
                    0,
                    wgpu::BufferBindingType::Uniform,
                    std::mem::size_of::<SceneParams>(),
                ),
                storage_entry(1, true, std::mem::size_of::<LightData>()),
                storage_entry(2, true, POINT_BYTES as usize),
                storage_entry(3, true, POINT_BYTES as usize),
                storage_entry(4, false, POINT_BYTES as usize),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lightbench vertex"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("vertex.wgsl"),
            source: wgpu::ShaderSource::Wgsl(shaders::VERTEX.into()),
        });
        let vertex = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("shade_vertices"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(shaders::VERTEX_ENTRY),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!(
                "building the vertex pipeline failed: {e}"
            )));
        }
        let gpu = Gpu {
            device,
            queue,
            info,
            layout,
            vertex,
            fault,
            max_chunk_points: DEFAULT_MAX_CHUNK_POINTS,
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

    /// Points per chunk: the smaller of `max` and what the device's limits allow.
    pub fn set_max_chunk_points(&mut self, max: usize) {
        self.max_chunk_points = max.max(1);
    }

    /// The number of points each chunk holds (the last one may hold fewer).
    pub fn chunk_points(&self) -> usize {
        let limits = self.device.limits();
        let by_binding = limits.max_storage_buffer_binding_size / POINT_BYTES;
        let by_buffer = limits.max_buffer_size / POINT_BYTES;
        // Keep a chunk's 2-D grid within the per-dimension limit in both dimensions.
        let per_dim = u64::from(limits.max_compute_workgroups_per_dimension);
        let by_grid = per_dim * per_dim * u64::from(shaders::VERTEX_WORKGROUP);
        let n = by_binding.min(by_buffer).min(by_grid);
        usize::try_from(n)
            .unwrap_or(usize::MAX)
            .min(self.max_chunk_points)
            .max(1)
    }

    /// An error caught by an error scope, as one line; a lost device is named as such
    /// (its operations fail validation with less telling messages).
    fn scope_error(&self, context: &str, e: wgpu::Error) -> Error {
        // The device-lost callback runs during a poll.
        let _ = self.device.poll(wgpu::PollType::Poll);
        if let Err(lost) = self.check_fault() {
            return lost;
        }
        Error::Gpu(format!("{context}: {}", one_line(&e.to_string())))
    }

    fn check_fault(&self) -> Result<()> {
        let slot = self.fault.lock().unwrap_or_else(|p| p.into_inner());
        match slot.as_ref() {
            Some(message) => Err(Error::Gpu(message.clone())),
            None => Ok(()),
        }
    }

    fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("waiting for the device failed: {e}")))?;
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

    /// Evaluates every point: upload, one dispatch, read back.
    pub fn evaluate(&self, scene: &Scene, points: &Points) -> Result<Vec<[f32; 3]>> {
        let job = self.upload(scene, points)?;
        job.dispatch()?;
        job.read()
    }

    /// Uploads a scene and its points, ready to dispatch.
    pub fn upload<'g>(&'g self, scene: &Scene, points: &Points) -> Result<VertexJob<'g>> {
        self.check_fault()?;
        let packed = PackedScene::new(scene);
        let limits = self.device.limits();
        let light_bytes = (packed.lights.len().max(1) * std::mem::size_of::<LightData>()) as u64;
        if light_bytes > limits.max_storage_buffer_binding_size {
            return Err(Error::Gpu(format!(
                "{} lights need {light_bytes} bytes, more than this device's storage binding limit of {} bytes",
                packed.lights.len(),
                limits.max_storage_buffer_binding_size
            )));
        }
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let params = self.filled_buffer(
            "scene params",
            bytemuck::bytes_of(&packed.params),
            wgpu::BufferUsages::UNIFORM,
        );
        // A zero-size binding is invalid: a scene without lights still binds one slot.
        let mut light_data = packed.lights.clone();
        if light_data.is_empty() {
            light_data.push(LightData::default());
        }
        let lights = self.filled_buffer(
            "lights",
            bytemuck::cast_slice(&light_data),
            wgpu::BufferUsages::STORAGE,
        );
        let chunk_points = self.chunk_points();
        let per_dim = limits.max_compute_workgroups_per_dimension;
        let mut chunks = Vec::new();
        for start in (0..points.len()).step_by(chunk_points) {
            let end = (start + chunk_points).min(points.len());
            let storage = |label, data: &[[f32; 4]]| {
                self.filled_buffer(
                    label,
                    bytemuck::cast_slice(data),
                    wgpu::BufferUsages::STORAGE,
                )
            };
            let positions = storage("positions", &points.positions[start..end]);
            let normals = storage("normals", &points.normals[start..end]);
            let bytes = (end - start) as u64 * POINT_BYTES;
            let colors = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("colors"),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("lightbench vertex"),
                layout: &self.layout,
                entries: &[
                    whole(0, &params),
                    whole(1, &lights),
                    whole(2, &positions),
                    whole(3, &normals),
                    whole(4, &colors),
                ],
            });
            let groups = (end - start).div_ceil(shaders::VERTEX_WORKGROUP as usize) as u32;
            let x = groups.min(per_dim);
            chunks.push(Chunk {
                _positions: positions,
                _normals: normals,
                colors,
                bind_group,
                points: end - start,
                grid: (x, groups.div_ceil(x)),
            });
        }
        let largest = chunks.iter().map(|c| c.points).max().unwrap_or(0) as u64;
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("colors readback"),
            size: (largest * POINT_BYTES).max(POINT_BYTES),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        if let Some(e) = pollster::block_on(validation.pop()) {
            return Err(self.scope_error("uploading the scene failed", e));
        }
        if let Some(e) = pollster::block_on(oom.pop()) {
            let context = format!("out of device memory uploading {} points", points.len());
            return Err(self.scope_error(&context, e));
        }
        self.check_fault()?;
        Ok(VertexJob {
            gpu: self,
            _params: params,
            _lights: lights,
            chunks,
            staging,
            len: points.len(),
        })
    }
}

struct Chunk {
    _positions: wgpu::Buffer,
    _normals: wgpu::Buffer,
    colors: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    points: usize,
    grid: (u32, u32),
}

/// A scene and point set resident on the device.
pub struct VertexJob<'g> {
    gpu: &'g Gpu,
    _params: wgpu::Buffer,
    _lights: wgpu::Buffer,
    chunks: Vec<Chunk>,
    staging: wgpu::Buffer,
    len: usize,
}

impl VertexJob<'_> {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Number of chunks the points were split into.
    pub fn chunks(&self) -> usize {
        self.chunks.len()
    }

    /// Runs the kernel over every chunk and waits for it; returns the wall time from
    /// submit to completion (data already resident, no readback).
    pub fn dispatch(&self) -> Result<Duration> {
        let gpu = self.gpu;
        let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("shade_vertices"),
            });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("shade_vertices"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&gpu.vertex);
            for chunk in &self.chunks {
                pass.set_bind_group(0, &chunk.bind_group, &[]);
                pass.dispatch_workgroups(chunk.grid.0, chunk.grid.1, 1);
            }
        }
        let commands = encoder.finish();
        let start = Instant::now();
        gpu.queue.submit([commands]);
        gpu.wait()?;
        let elapsed = start.elapsed();
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(gpu.scope_error("dispatch failed", e));
        }
        Ok(elapsed)
    }

    /// Reads the colors of the last dispatch back, in input order.
    pub fn read(&self) -> Result<Vec<[f32; 3]>> {
        let gpu = self.gpu;
        let mut out = Vec::with_capacity(self.len);
        for chunk in &self.chunks {
            let bytes = chunk.points as u64 * POINT_BYTES;
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            encoder.copy_buffer_to_buffer(&chunk.colors, 0, &self.staging, 0, bytes);
            gpu.queue.submit([encoder.finish()]);
            let slice = self.staging.slice(0..bytes);
            let (tx, rx) = std::sync::mpsc::channel();
            slice.map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
            gpu.wait()?;
            rx.recv()
                .map_err(|_| Error::Gpu("readback was never completed".into()))?
                .map_err(|e| Error::Gpu(format!("mapping the readback buffer failed: {e}")))?;
            {
                let view = slice
                    .get_mapped_range()
                    .map_err(|e| Error::Gpu(format!("reading back failed: {e}")))?;
                let colors: &[[f32; 4]] = bytemuck::cast_slice(&view);
                out.extend(colors.iter().map(|c| [c[0], c[1], c[2]]));
            }
            self.staging.unmap();
        }
        gpu.check_fault()?;
        Ok(out)
    }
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

fn whole(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}
