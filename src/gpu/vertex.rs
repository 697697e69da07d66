//! The per-vertex kernel: a scene and point set resident on the device.

use std::time::Duration;

use super::{
    scene_bindings, whole, Gpu, KernelSpec, LightPass, PipelineKey, F16_NORMAL_BYTES, POINT_BYTES,
};
use crate::error::Result;
use crate::input::points::Points;
use crate::kernel::features::{Kernel, Numerics, Variant};
use crate::kernel::wgsl;
use crate::scene::Scene;

/// Points one invocation of the per-vertex kernel shades (its entry point in
/// vertex.wgsl). More share each light's loads and give the driver independent
/// work to interleave, at the cost of registers and compile time; the colors are
/// the same bit for bit whatever the count. The default is one: on llvmpipe (Mesa
/// 22.3 and 25.0) one or two points are the fastest for the fast variant, and one
/// to four are within the drift of each other for the precise one
/// (docs/measurements.md), and four points' pipelines take 4.5× as long to
/// build (two: 2×), which a short run or a test suite pays many times over;
/// `Gpu::set_vertex_points` (`--vertex-points`) chooses more.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VertexPoints {
    One = 1,
    Two = 2,
    Four = 4,
}

impl VertexPoints {
    pub fn count(self) -> u32 {
        self as u32
    }

    /// The count as the device tuning holds it (1, 2 or 4; anything else is one).
    pub fn from_count(count: u32) -> VertexPoints {
        match count {
            2 => VertexPoints::Two,
            4 => VertexPoints::Four,
            _ => VertexPoints::One,
        }
    }

    /// The vertex.wgsl entry point that shades this many points an invocation.
    pub fn entry(self) -> &'static str {
        match self {
            VertexPoints::One => wgsl::VERTEX_ENTRY,
            VertexPoints::Two => wgsl::VERTEX_X2_ENTRY,
            VertexPoints::Four => wgsl::VERTEX_X4_ENTRY,
        }
    }
}

impl Gpu {
    /// Whether the one-pass per-vertex kernels read their points from textures.
    pub fn texture_inputs(&self) -> bool {
        self.tuning.texture_inputs
    }

    /// Chooses textures or storage buffers for the points of jobs uploaded from
    /// now on (the pipeline cache is cleared). Textures need a row of
    /// `wgsl::VERTEX_TEXTURE_WIDTH` texels: without it buffers stay, and the
    /// result says which is in use.
    pub fn set_texture_inputs(&mut self, on: bool) -> bool {
        let on = on && super::tuning::holds_texture_rows(&self.device.limits());
        if self.tuning.texture_inputs != on {
            self.tuning.texture_inputs = on;
            self.clear_pipelines();
        }
        on
    }

    /// The one-pass per-vertex kernel's bind group layout for `numerics`.
    pub(super) fn vertex_layout(&self, numerics: Numerics) -> &wgpu::BindGroupLayout {
        if self.tuning.texture_inputs {
            &self.vertex_texture_layout
        } else {
            &self.vertex_layouts[usize::from(numerics.f16_vertex_normals())]
        }
    }

    /// Whether the per-vertex kernels are indexed by subgroup builtins.
    pub fn subgroup_index(&self) -> bool {
        self.tuning.subgroup_index
    }

    /// Chooses the per-vertex kernels' index for pipelines built from now on (the
    /// cache is cleared). Subgroups need `Features::SUBGROUP`: without it the
    /// global id stays, and the result says which is in use.
    pub fn set_subgroup_index(&mut self, on: bool) -> bool {
        let on = on && self.device.features().contains(wgpu::Features::SUBGROUP);
        if self.tuning.subgroup_index != on {
            self.tuning.subgroup_index = on;
            self.clear_pipelines();
        }
        on
    }

    /// Points one invocation of the per-vertex kernel shades.
    pub fn vertex_points(&self) -> VertexPoints {
        VertexPoints::from_count(self.tuning.vertex_points)
    }

    /// Sets the points an invocation shades for jobs uploaded from now on.
    pub fn set_vertex_points(&mut self, points: VertexPoints) {
        self.tuning.vertex_points = points.count();
    }

    /// The points an invocation shades for a one-pass light loop over `lights`:
    /// the chosen count, or fewer where the device's loop budget (per invocation,
    /// every point's loop counted) would stop the loops early.
    fn points_within_budget(&self, lights: usize) -> Result<VertexPoints> {
        let chosen = VertexPoints::from_count(self.tuning.vertex_points);
        for p in [chosen, VertexPoints::Two] {
            if p.count() <= chosen.count() && self.loop_fits(lights * p.count() as usize)? {
                return Ok(p);
            }
        }
        Ok(VertexPoints::One)
    }

    /// The number of points each chunk holds (the last one may hold fewer).
    pub fn chunk_points(&self) -> usize {
        let limits = self.device.limits();
        let by_binding = limits.max_storage_buffer_binding_size / POINT_BYTES;
        let by_buffer = limits.max_buffer_size / POINT_BYTES;
        // Keep a chunk's 2-D grid within the per-dimension limit in both dimensions.
        let per_dim = u64::from(limits.max_compute_workgroups_per_dimension);
        let by_grid = per_dim * per_dim * u64::from(wgsl::VERTEX_WORKGROUP);
        // And a chunk's input textures within the 2-D size.
        let by_texture = if self.tuning.texture_inputs {
            u64::from(wgsl::VERTEX_TEXTURE_WIDTH) * u64::from(limits.max_texture_dimension_2d)
        } else {
            u64::MAX
        };
        let n = by_binding.min(by_buffer).min(by_grid).min(by_texture);
        usize::try_from(n)
            .unwrap_or(usize::MAX)
            .min(self.tuning.max_chunk_points)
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
    /// Where the device stops loops before the scene's last light, the light loop
    /// is split into passes over windows of the packed lights ([`VertexJob::passes`]).
    pub fn upload_with<'g>(
        &'g self,
        scene: &Scene,
        points: &Points,
        variant: impl Into<Variant>,
    ) -> Result<VertexJob<'g>> {
        let variant = variant.into();
        let what = format!("uploading {} points", points.len());
        self.scoped(&what, || {
            let windows = self.light_windows(scene)?;
            // A split loop's passes shade one point an invocation.
            let per_invocation = if windows.len() > 1 {
                VertexPoints::One
            } else {
                self.points_within_budget(scene.lights.len())?
            };
            let chunks = self.upload_chunks(points, variant, windows.len() > 1);
            let (passes, compile) = self.light_passes(&windows, |window, info| {
                self.vertex_pass(window, variant, &chunks, info, per_invocation)
            })?;
            let largest = chunks.iter().map(|c| c.points).max().unwrap_or(0) as u64;
            let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("colors readback"),
                size: (largest * POINT_BYTES).max(POINT_BYTES),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            Ok(VertexJob {
                gpu: self,
                passes,
                compile,
                chunks,
                staging,
                len: points.len(),
            })
        })
    }

    /// The points in chunks of at most [`Gpu::chunk_points`], each with its
    /// output (and, for a split loop, its carried sums).
    fn upload_chunks(&self, points: &Points, variant: Variant, split: bool) -> Vec<Chunk> {
        let chunk_points = self.chunk_points();
        let per_dim = self.device.limits().max_compute_workgroups_per_dimension;
        let mut chunks = Vec::new();
        for start in (0..points.len()).step_by(chunk_points) {
            let end = (start + chunk_points).min(points.len());
            let inputs = self.upload_inputs(
                &points.positions[start..end],
                &points.normals[start..end],
                variant.numerics.f16_vertex_normals(),
                self.tuning.texture_inputs && !split,
            );
            let colors = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("colors"),
                size: self.injected_size((end - start) as u64 * POINT_BYTES),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let carry = split.then(|| {
                self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("carried sums"),
                    size: (end - start) as u64 * 2 * POINT_BYTES,
                    usage: wgpu::BufferUsages::STORAGE,
                    mapped_at_creation: false,
                })
            });
            // Every entry point's workgroup covers VERTEX_WORKGROUP points.
            let per_group = wgsl::VERTEX_WORKGROUP as usize;
            let groups = (end - start).div_ceil(per_group) as u32;
            chunks.push(Chunk {
                inputs,
                colors,
                carry,
                points: end - start,
                grid: super::balanced_grid(groups, per_dim),
            });
        }
        chunks
    }

    /// One pass: `scene` (all of the scene's lights, or a window of them)
    /// uploaded, its pipeline, and a bind group per chunk. `info`: a split
    /// loop's pass info (first, last), `None` for the one-pass kernel.
    fn vertex_pass(
        &self,
        scene: &Scene,
        variant: Variant,
        chunks: &[Chunk],
        info: Option<[u32; 4]>,
        per_invocation: VertexPoints,
    ) -> Result<(LightPass, Option<Duration>)> {
        let scene_buffers = self.upload_scene(scene)?;
        let spec = KernelSpec::of(variant.kernel, &scene_buffers.features);
        let f16 = usize::from(variant.numerics.f16_vertex_normals());
        let (key, layout) = match info {
            None => (
                PipelineKey::Vertex(
                    spec,
                    variant.numerics,
                    per_invocation,
                    wgsl::unroll_tier(
                        spec.features(),
                        per_invocation.count(),
                        chunks.iter().map(|c| c.points).sum(),
                        self.tuning.spell_out_min_items,
                    ),
                ),
                self.vertex_layout(variant.numerics),
            ),
            Some(_) => (
                PipelineKey::VertexPass(spec, variant.numerics),
                &self.vertex_pass_layouts[f16],
            ),
        };
        let (pipeline, compile) = self.pipeline(key)?;
        let info = super::pass_info_buffer(self, info);
        let bind_groups = chunks
            .iter()
            .map(|chunk| {
                let [b0, b1, b5] = scene_bindings(&scene_buffers);
                let entries = vec![
                    b0,
                    b1,
                    b5,
                    chunk.inputs.entry(2, 0),
                    chunk.inputs.entry(3, 1),
                    whole(4, &chunk.colors),
                ];
                self.pass_bind_group("lightbench vertex", layout, entries, &info, &chunk.carry)
            })
            .collect();
        Ok((
            LightPass::new(pipeline, bind_groups, scene_buffers, info),
            compile,
        ))
    }
}

impl Gpu {
    /// One chunk's positions and normals on the device: in storage buffers, or
    /// in textures of `wgsl::VERTEX_TEXTURE_WIDTH` texels a row.
    pub(super) fn upload_inputs(
        &self,
        positions: &[[f32; 4]],
        normals: &[[f32; 4]],
        f16: bool,
        textures: bool,
    ) -> Inputs {
        let packed = f16.then(|| f16_normals(normals));
        let normal_bytes: &[u8] = match &packed {
            Some(p) => bytemuck::cast_slice(p),
            None => bytemuck::cast_slice(normals),
        };
        if !textures {
            let storage =
                |label, bytes: &[u8]| self.filled_buffer(label, bytes, wgpu::BufferUsages::STORAGE);
            let label = if f16 { "normals (f16)" } else { "normals" };
            return Inputs::Buffers([
                storage("positions", bytemuck::cast_slice(positions)),
                storage(label, normal_bytes),
            ]);
        }
        // f16_normals' pairs are the halves x, y, z, 0 in memory: rgba16float texels.
        let normal_format = if f16 {
            wgpu::TextureFormat::Rgba16Float
        } else {
            wgpu::TextureFormat::Rgba32Float
        };
        let texture = |label, format, bytes: &[u8], texel_bytes: usize| {
            let t = self.rows_texture(label, format, positions.len());
            self.write_rows(&t, bytes, texel_bytes);
            t.create_view(&Default::default())
        };
        let normal_texel = if f16 { F16_NORMAL_BYTES } else { POINT_BYTES };
        Inputs::Textures([
            texture(
                "positions",
                wgpu::TextureFormat::Rgba32Float,
                bytemuck::cast_slice(positions),
                POINT_BYTES as usize,
            ),
            texture(
                "normals",
                normal_format,
                normal_bytes,
                normal_texel as usize,
            ),
        ])
    }

    /// A texture of `n` texels in rows of `wgsl::VERTEX_TEXTURE_WIDTH` (one
    /// shorter row when `n` is smaller), the last row padded.
    fn rows_texture(&self, label: &str, format: wgpu::TextureFormat, n: usize) -> wgpu::Texture {
        let width = wgsl::VERTEX_TEXTURE_WIDTH as usize;
        self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: n.clamp(1, width) as u32,
                height: n.div_ceil(width).max(1) as u32,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        })
    }

    /// Writes `bytes` (texels of `texel_bytes`) into `texture` row by row: the
    /// full rows in one copy, then the partial last row.
    fn write_rows(&self, texture: &wgpu::Texture, bytes: &[u8], texel_bytes: usize) {
        let width = texture.width() as usize;
        let n = bytes.len() / texel_bytes;
        let (full, rest) = (n / width, n % width);
        let write = |y: usize, texels: usize, rows: usize, data: &[u8]| {
            self.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    origin: wgpu::Origin3d {
                        x: 0,
                        y: y as u32,
                        z: 0,
                    },
                    ..texture.as_image_copy()
                },
                data,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some((texels * texel_bytes) as u32),
                    rows_per_image: Some(rows as u32),
                },
                wgpu::Extent3d {
                    width: texels as u32,
                    height: rows as u32,
                    depth_or_array_layers: 1,
                },
            );
        };
        let split = full * width * texel_bytes;
        if full > 0 {
            write(0, width, full, &bytes[..split]);
        }
        if rest > 0 {
            write(full, rest, 1, &bytes[split..]);
        }
    }
}

/// Normals as pack2x16float pairs: (x, y) and (z, 0), as vertex_inputs_f16.wgsl reads them.
fn f16_normals(normals: &[[f32; 4]]) -> Vec<[u32; 2]> {
    let h = |x: f32| u32::from(half::f16::from_f32(x).to_bits());
    normals
        .iter()
        .map(|n| [h(n[0]) | h(n[1]) << 16, h(n[2])])
        .collect()
}

/// A chunk's positions and normals, in storage buffers or in textures
/// (vertex_inputs_*.wgsl).
pub(super) enum Inputs {
    Buffers([wgpu::Buffer; 2]),
    /// The textures' views (a view keeps its texture alive).
    Textures([wgpu::TextureView; 2]),
}

impl Inputs {
    /// Input `k` (0: positions, 1: normals) bound at `binding`.
    pub(super) fn entry(&self, binding: u32, k: usize) -> wgpu::BindGroupEntry<'_> {
        match self {
            Inputs::Buffers(b) => whole(binding, &b[k]),
            Inputs::Textures(t) => wgpu::BindGroupEntry {
                binding,
                resource: wgpu::BindingResource::TextureView(&t[k]),
            },
        }
    }
}

struct Chunk {
    inputs: Inputs,
    colors: wgpu::Buffer,
    /// A split loop's running sums, two vec4 per point.
    carry: Option<wgpu::Buffer>,
    points: usize,
    grid: (u32, u32),
}

/// A scene and point set resident on the device.
pub struct VertexJob<'g> {
    gpu: &'g Gpu,
    passes: Vec<LightPass>,
    compile: Option<std::time::Duration>,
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

    /// Passes the light loop is split into: 1 unless the device stops loops
    /// before the scene's last light.
    pub fn passes(&self) -> usize {
        self.passes.len()
    }

    /// A pass's bind group and grid per chunk.
    fn dispatches<'a>(
        &'a self,
        pass: &'a LightPass,
    ) -> impl Iterator<Item = (&'a wgpu::BindGroup, (u32, u32))> {
        pass.bind_groups
            .iter()
            .zip(&self.chunks)
            .map(|(b, chunk)| (b, chunk.grid))
    }

    /// Runs the kernel over every chunk (every pass, in light order) and waits
    /// for it; returns the wall time from submit to completion (data already
    /// resident, no readback).
    pub fn dispatch(&self) -> Result<Duration> {
        Ok(self.dispatch_passes(false)?.wall)
    }

    /// As [`VertexJob::dispatch`], also with the device's own pass time where it has
    /// timestamp queries.
    pub fn dispatch_timed(&self) -> Result<super::PassTime> {
        self.dispatch_passes(true)
    }

    /// Every pass in order, their times added.
    fn dispatch_passes(&self, timed: bool) -> Result<super::PassTime> {
        self.gpu.inject_before_dispatch();
        let passes = self
            .passes
            .iter()
            .map(|p| (&p.pipeline, self.dispatches(p)));
        self.gpu.run_passes("shade_vertices", passes, timed)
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
