//! One WGSL builtin over a buffer of inputs (`shaders/builtins.wgsl`).

use super::{balanced_grid, Gpu, POINT_BYTES};
use crate::error::Result;
use crate::kernel::wgsl;

impl Gpu {
    /// `builtin_of` with `BUILTIN = code` on every input (x, y, z, w).
    pub fn eval_builtin(&self, code: u32, inputs: &[[f32; 4]]) -> Result<Vec<[f32; 4]>> {
        let n = inputs.len().max(1);
        let bytes = n as u64 * POINT_BYTES;
        let (pipeline, bind_group, output, staging, grid) =
            self.scoped("building the builtin probe", || {
                let pipeline = self.auto_pipeline(
                    "builtins.wgsl",
                    wgsl::BUILTINS,
                    wgsl::BUILTINS_ENTRY,
                    &[(wgsl::BUILTINS_OVERRIDE, f64::from(code))],
                );
                let mut padded = inputs.to_vec();
                padded.resize(n, [1.0; 4]);
                let input = self.filled_buffer(
                    "builtin inputs",
                    bytemuck::cast_slice(&padded),
                    wgpu::BufferUsages::STORAGE,
                );
                let output = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("builtin outputs"),
                    size: bytes,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                });
                let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("builtin readback"),
                    size: bytes,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("builtins"),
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
                let groups = (n as u32).div_ceil(wgsl::VERTEX_WORKGROUP);
                let grid = balanced_grid(
                    groups,
                    self.device.limits().max_compute_workgroups_per_dimension,
                );
                Ok((pipeline, bind_group, output, staging, grid))
            })?;
        self.run_pass("builtins", &pipeline, std::iter::once((&bind_group, grid)))?;
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("builtin readback"),
            });
        encoder.copy_buffer_to_buffer(&output, 0, &staging, 0, bytes);
        self.submit_and_wait("reading the builtins back", encoder.finish())?;
        let mut out = Vec::with_capacity(inputs.len());
        self.read_mapped(&staging, bytes, |b| {
            let rows: &[[f32; 4]] = bytemuck::cast_slice(b);
            out.extend_from_slice(&rows[..inputs.len()]);
        })?;
        Ok(out)
    }
}
