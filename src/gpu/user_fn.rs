//! A user's light function on the device: the harness kernel
//! (`shaders/user_vertex.wgsl`) over points, each run checked like every other
//! job (error scopes, device loss).

use std::time::Duration;

use super::{balanced_grid, Gpu, POINT_BYTES};
use crate::error::{Error, GpuFault, Result};
use crate::input::points::Points;
use crate::kernel::pack::PackedScene;
use crate::kernel::user::{user_lights, user_material, LightFn};
use crate::kernel::wgsl;
use crate::scene::Scene;

/// A user's function with one scene and one set of points resident.
pub struct UserFnJob<'g> {
    gpu: &'g Gpu,
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    output: wgpu::Buffer,
    staging: wgpu::Buffer,
    points: usize,
    grid: (u32, u32),
}

impl Gpu {
    /// Uploads `scene` and `points` for `f` (at most [`Gpu::chunk_points`] points).
    pub fn upload_light_fn(
        &self,
        f: &LightFn,
        scene: &Scene,
        points: &Points,
    ) -> Result<UserFnJob<'_>> {
        let n = points.len();
        if n > self.chunk_points() {
            return Err(Error::gpu(
                GpuFault::Limit,
                format!(
                    "{n} points: a light function runs on at most {} at once",
                    self.chunk_points()
                ),
            ));
        }
        // The harness loops over every light: past a loop budget it would end
        // early, silently (it is not split into passes).
        self.check_loop(scene.lights.len())?;
        self.scoped(&format!("building {}", f.path), || {
            let model = (scene.model_matrix.is_some()) as u32 as f64;
            let lights = scene.lights.len() as f64;
            let pipeline = self.auto_pipeline(
                &f.path,
                &f.source,
                wgsl::USER_ENTRY,
                &[("HAS_MODEL_MATRIX", model), ("USER_LIGHTS", lights)],
            );
            let storage = wgpu::BufferUsages::STORAGE;
            let inputs = self.user_inputs(scene, points);
            let rows = n.max(1);
            let bytes = rows as u64 * POINT_BYTES;
            let output = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("user colors"),
                size: bytes,
                usage: storage | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("user readback"),
                size: bytes,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
                wgpu::BindGroupEntry {
                    binding,
                    resource: buffer.as_entire_binding(),
                }
            }
            let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("user light function"),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &[
                    entry(0, &inputs.params),
                    entry(2, &inputs.positions),
                    entry(3, &inputs.normals),
                    entry(4, &output),
                    entry(6, &inputs.lights),
                    entry(7, &inputs.material),
                ],
            });
            let groups = (rows as u32).div_ceil(wgsl::VERTEX_WORKGROUP);
            let grid = balanced_grid(
                groups,
                self.device.limits().max_compute_workgroups_per_dimension,
            );
            Ok(UserFnJob {
                gpu: self,
                pipeline,
                bind_group,
                output,
                staging,
                points: n,
                grid,
            })
        })
    }

    /// The colors of `f` at `points` (the scene's transfer applied).
    pub fn evaluate_light_fn(
        &self,
        f: &LightFn,
        scene: &Scene,
        points: &Points,
    ) -> Result<Vec<[f32; 3]>> {
        let job = self.upload_light_fn(f, scene, points)?;
        job.dispatch()?;
        job.read()
    }
}

/// The harness's inputs on the device.
struct UserInputs {
    params: wgpu::Buffer,
    lights: wgpu::Buffer,
    material: wgpu::Buffer,
    positions: wgpu::Buffer,
    normals: wgpu::Buffer,
}

impl Gpu {
    /// The scene's constants, the user's lights and material, and the points
    /// (one row at least: a zero-size binding is invalid); inside an error scope.
    fn user_inputs(&self, scene: &Scene, points: &Points) -> UserInputs {
        let packed = PackedScene::new(scene);
        let mut lights = user_lights(scene);
        // A scene without lights binds one slot the harness never reads (it
        // reads the scene's light count, USER_LIGHTS, of them).
        if lights.is_empty() {
            lights.push(bytemuck::Zeroable::zeroed());
        }
        let storage = wgpu::BufferUsages::STORAGE;
        let rows = points.len().max(1);
        let pad = |v: &[[f32; 4]]| {
            let mut v = v.to_vec();
            v.resize(rows, [0.0; 4]);
            v
        };
        UserInputs {
            params: self.filled_buffer(
                "user params",
                bytemuck::bytes_of(&packed.params),
                wgpu::BufferUsages::UNIFORM,
            ),
            lights: self.filled_buffer("user lights", bytemuck::cast_slice(&lights), storage),
            material: self.filled_buffer(
                "user material",
                bytemuck::bytes_of(&user_material(scene)),
                wgpu::BufferUsages::UNIFORM,
            ),
            positions: self.filled_buffer(
                "user positions",
                bytemuck::cast_slice(&pad(&points.positions)),
                storage,
            ),
            normals: self.filled_buffer(
                "user normals",
                bytemuck::cast_slice(&pad(&points.normals)),
                storage,
            ),
        }
    }
}

impl UserFnJob<'_> {
    /// One dispatch over every point: submit → completion.
    pub fn dispatch(&self) -> Result<Duration> {
        self.gpu.run_pass(
            "user light function",
            &self.pipeline,
            std::iter::once((&self.bind_group, self.grid)),
        )
    }

    /// The colors of the last dispatch.
    pub fn read(&self) -> Result<Vec<[f32; 3]>> {
        let bytes = self.points.max(1) as u64 * POINT_BYTES;
        let mut encoder = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("user readback"),
            });
        encoder.copy_buffer_to_buffer(&self.output, 0, &self.staging, 0, bytes);
        self.gpu
            .submit_and_wait("reading the user's colors", encoder.finish())?;
        let mut out = Vec::with_capacity(self.points);
        self.gpu.read_mapped(&self.staging, bytes, |b| {
            let rows: &[[f32; 4]] = bytemuck::cast_slice(b);
            out.extend(rows[..self.points].iter().map(|c| [c[0], c[1], c[2]]));
        })?;
        Ok(out)
    }
}
