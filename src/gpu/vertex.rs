//! The per-vertex kernel: a scene and point set resident on the device.

use std::time::Duration;

use super::{scene_bindings, specialization, whole, Gpu, PipelineKey, SceneBuffers, POINT_BYTES};
use crate::error::Result;
use crate::input::points::Points;
use crate::kernel::features::{Kernel, Variant};
use crate::kernel::wgsl;
use crate::scene::Scene;

impl Gpu {
    /// The number of points each chunk holds (the last one may hold fewer).
    pub fn chunk_points(&self) -> usize {
        let limits = self.device.limits();
        let by_binding = limits.max_storage_buffer_binding_size / POINT_BYTES;
        let by_buffer = limits.max_buffer_size / POINT_BYTES;
        // Keep a chunk's 2-D grid within the per-dimension limit in both dimensions.
        let per_dim = u64::from(limits.max_compute_workgroups_per_dimension);
        let by_grid = per_dim * per_dim * u64::from(wgsl::VERTEX_WORKGROUP);
        let n = by_binding.min(by_buffer).min(by_grid);
        usize::try_from(n)
            .unwrap_or(usize::MAX)
            .min(self.max_chunk_points)
            .max(1)
    }

    /// Evaluates every point with the specialized kernel: upload, dispatch, read back.
    pub fn evaluate(&self, scene: &Scene, points: &Points) -> Result<Vec<[f32; 3]>> {
        self.evaluate_with(scene, points, Kernel::Specialized)
    }

    /// As [`Gpu::evaluate`], with the chosen kernel (a [`Kernel`] means its precise
    /// numerics).
    pub fn evaluate_with(
        &self,
        scene: &Scene,
        points: &Points,
        variant: impl Into<Variant>,
    ) -> Result<Vec<[f32; 3]>> {
        let job = self.upload_with(scene, points, variant)?;
        job.dispatch()?;
        job.read()
    }

    /// Uploads a scene and its points for the specialized kernel, ready to dispatch.
    pub fn upload<'g>(&'g self, scene: &Scene, points: &Points) -> Result<VertexJob<'g>> {
        self.upload_with(scene, points, Kernel::Specialized)
    }

    /// As [`Gpu::upload`], with the chosen kernel (its pipeline built on first use).
    pub fn upload_with<'g>(
        &'g self,
        scene: &Scene,
        points: &Points,
        variant: impl Into<Variant>,
    ) -> Result<VertexJob<'g>> {
        let variant = variant.into();
        let what = format!("uploading {} points", points.len());
        self.scoped(&what, || {
            let scene_buffers = self.upload_scene(scene)?;
            let key = PipelineKey::Vertex(
                specialization(variant.kernel, &scene_buffers.features),
                variant.numerics,
            );
            let (pipeline, compile) = self.pipeline(key)?;
            let chunk_points = self.chunk_points();
            let per_dim = self.device.limits().max_compute_workgroups_per_dimension;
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
                let normals = if variant.numerics.f16_vertex_normals() {
                    let packed = f16_normals(&points.normals[start..end]);
                    self.filled_buffer(
                        "normals (f16)",
                        bytemuck::cast_slice(&packed),
                        wgpu::BufferUsages::STORAGE,
                    )
                } else {
                    storage("normals", &points.normals[start..end])
                };
                let colors = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("colors"),
                    size: self.injected_size((end - start) as u64 * POINT_BYTES),
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                });
                let [b0, b1, b5] = scene_bindings(&scene_buffers);
                let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("lightbench vertex"),
                    layout: &self.vertex_layouts
                        [usize::from(variant.numerics.f16_vertex_normals())],
                    entries: &[
                        b0,
                        b1,
                        b5,
                        whole(2, &positions),
                        whole(3, &normals),
                        whole(4, &colors),
                    ],
                });
                let groups = (end - start).div_ceil(wgsl::VERTEX_WORKGROUP as usize) as u32;
                let grid = super::balanced_grid(groups, per_dim);
                chunks.push(Chunk {
                    _inputs: [positions, normals],
                    colors,
                    bind_group,
                    points: end - start,
                    grid,
                });
            }
            let largest = chunks.iter().map(|c| c.points).max().unwrap_or(0) as u64;
            let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("colors readback"),
                size: (largest * POINT_BYTES).max(POINT_BYTES),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            Ok(VertexJob {
                gpu: self,
                pipeline,
                compile,
                _scene: scene_buffers,
                chunks,
                staging,
                len: points.len(),
            })
        })
    }
}

/// Normals as pack2x16float pairs: (x, y) and (z, 0), as vertex_normals_f16.wgsl reads them.
fn f16_normals(normals: &[[f32; 4]]) -> Vec<[u32; 2]> {
    let h = |x: f32| u32::from(half::f16::from_f32(x).to_bits());
    normals
        .iter()
        .map(|n| [h(n[0]) | h(n[1]) << 16, h(n[2])])
        .collect()
}

struct Chunk {
    _inputs: [wgpu::Buffer; 2],
    colors: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    points: usize,
    grid: (u32, u32),
}

/// A scene and point set resident on the device.
pub struct VertexJob<'g> {
    gpu: &'g Gpu,
    pipeline: wgpu::ComputePipeline,
    compile: Option<std::time::Duration>,
    _scene: SceneBuffers,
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

    /// The time building this job's pipeline took, if this upload built it.
    pub fn compile_time(&self) -> Option<Duration> {
        self.compile
    }

    /// Number of chunks the points were split into.
    pub fn chunks(&self) -> usize {
        self.chunks.len()
    }

    /// Every chunk's bind group and grid.
    fn dispatches(&self) -> impl Iterator<Item = (&wgpu::BindGroup, (u32, u32))> {
        self.chunks
            .iter()
            .map(|chunk| (&chunk.bind_group, chunk.grid))
    }

    /// Runs the kernel over every chunk and waits for it; returns the wall time from
    /// submit to completion (data already resident, no readback).
    pub fn dispatch(&self) -> Result<Duration> {
        self.gpu.inject_before_dispatch();
        self.gpu
            .run_pass("shade_vertices", &self.pipeline, self.dispatches())
    }

    /// As [`VertexJob::dispatch`], also with the device's own pass time where it has
    /// timestamp queries.
    pub fn dispatch_timed(&self) -> Result<super::PassTime> {
        self.gpu
            .run_pass_timed("shade_vertices", &self.pipeline, self.dispatches(), true)
    }

    /// Reads the colors of the last dispatch back, in input order.
    pub fn read(&self) -> Result<Vec<[f32; 3]>> {
        let gpu = self.gpu;
        let mut out = Vec::with_capacity(self.len);
        for chunk in &self.chunks {
            let bytes = chunk.points as u64 * POINT_BYTES;
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            encoder.copy_buffer_to_buffer(&chunk.colors, 0, &self.staging, 0, bytes);
            gpu.submit_and_wait("readback copy", encoder.finish())?;
            gpu.read_mapped(&self.staging, bytes, |data| {
                let colors: &[[f32; 4]] = bytemuck::cast_slice(data);
                out.extend(colors.iter().map(|c| [c[0], c[1], c[2]]));
            })?;
        }
        gpu.check_fault()?;
        Ok(out)
    }
}
