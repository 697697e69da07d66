//! Roofline probes: how fast the device moves the per-vertex kernel's bytes (a copy
//! kernel reading 32 and writing 16 bytes an item) and how fast it does fma
//! arithmetic (dependent chains), so a kernel's time can be read as a fraction of
//! either roof. The copy kernel reads its inputs as the per-vertex kernels do:
//! from textures where they read textures (`Gpu::texture_inputs`), else from
//! storage buffers.

use serde::Serialize;

use super::Gpu;
use crate::error::Result;
use crate::kernel::wgsl;

/// Bytes an item the copy kernel moves: position and normal in, color out.
pub const COPY_BYTES_PER_ITEM: f64 = 48.0;
/// fma steps an item of the fma kernel, and the flops of one step (4 chains of
/// vec4 fma, 2 flops a lane).
pub const FMA_STEPS: u32 = 256;
pub const FLOPS_PER_FMA_STEP: f64 = 32.0;

/// The two roofs of one device.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Roofline {
    pub copy_items: usize,
    /// Median time of one copy dispatch (submit → completion).
    pub copy_seconds: f64,
    pub copy_bytes_per_second: f64,
    pub copy_items_per_second: f64,
    pub fma_items: usize,
    pub fma_seconds: f64,
    pub fma_flops_per_second: f64,
}

impl Gpu {
    /// Measures both roofs: `runs` timed dispatches of each kernel after a warm-up,
    /// the median kept; `items` for the copy kernel, a quarter of it for the fma one.
    pub fn roofline(&self, items: usize, runs: usize) -> Result<Roofline> {
        let items = items.clamp(64, self.chunk_points());
        let fma_items = (items / 4).max(64);
        let copy = self
            .roofline_job(RooflineKernel::Copy, items)?
            .median(runs)?;
        let fma = self
            .roofline_job(RooflineKernel::Fma, fma_items)?
            .median(runs)?;
        let flops = fma_items as f64 * f64::from(FMA_STEPS) * FLOPS_PER_FMA_STEP;
        Ok(Roofline {
            copy_items: items,
            copy_seconds: copy,
            copy_bytes_per_second: items as f64 * COPY_BYTES_PER_ITEM / copy,
            copy_items_per_second: items as f64 / copy,
            fma_items,
            fma_seconds: fma,
            fma_flops_per_second: flops / fma,
        })
    }

    /// One roofline kernel over `items`, ready to dispatch.
    pub fn roofline_job(&self, kernel: RooflineKernel, items: usize) -> Result<RooflineJob<'_>> {
        let textures = kernel == RooflineKernel::Copy && self.tuning.texture_inputs;
        let entry = match kernel {
            RooflineKernel::Copy if textures => wgsl::ROOFLINE_COPY_TEXELS_ENTRY,
            RooflineKernel::Copy => wgsl::ROOFLINE_COPY_ENTRY,
            RooflineKernel::Fma => wgsl::ROOFLINE_FMA_ENTRY,
        };
        let items = items.clamp(1, self.chunk_points());
        let (pipeline, bind_group, grid) = self.scoped("building the roofline kernels", || {
            let input: Vec<[f32; 4]> = (0..items)
                .map(|i| {
                    let x = (i % 1024) as f32 / 1024.0;
                    [x, 1.0 - x, 0.5, 0.0]
                })
                .collect();
            let out = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("roofline out"),
                size: (items * 16) as u64,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            });
            let (pipeline, bind_group) = if textures {
                self.texture_copy(&input, &out)
            } else {
                self.buffer_roofline(kernel, entry, &input, &out)
            };
            let groups = items.div_ceil(wgsl::VERTEX_WORKGROUP as usize) as u32;
            let per_dim = self.device.limits().max_compute_workgroups_per_dimension;
            Ok((pipeline, bind_group, super::balanced_grid(groups, per_dim)))
        })?;
        Ok(RooflineJob {
            gpu: self,
            entry,
            pipeline,
            bind_group,
            grid,
        })
    }

    /// The copy kernel from textures, with an explicit layout: its textures are
    /// unfilterable float, as the per-vertex kernels' are (`texture_entry`).
    fn texture_copy(
        &self,
        input: &[[f32; 4]],
        out: &wgpu::Buffer,
    ) -> (wgpu::ComputePipeline, wgpu::BindGroup) {
        let layout = self
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("roofline textures"),
                entries: &[
                    super::storage_entry(2, false, 16),
                    super::texture_entry(3),
                    super::texture_entry(4),
                ],
            });
        let pipeline = super::build_pipeline(
            &self.device,
            Some(&layout),
            "roofline.wgsl",
            wgsl::ROOFLINE,
            wgsl::ROOFLINE_COPY_TEXELS_ENTRY,
            &[],
        );
        let inputs = self.upload_inputs(input, input, false, true);
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(wgsl::ROOFLINE_COPY_TEXELS_ENTRY),
            layout: &layout,
            entries: &[super::whole(2, out), inputs.entry(3, 0), inputs.entry(4, 1)],
        });
        (pipeline, bind_group)
    }

    /// The copy or fma kernel from storage buffers.
    fn buffer_roofline(
        &self,
        kernel: RooflineKernel,
        entry: &str,
        input: &[[f32; 4]],
        out: &wgpu::Buffer,
    ) -> (wgpu::ComputePipeline, wgpu::BindGroup) {
        let constants = [(wgsl::ROOFLINE_FMA_STEPS, f64::from(FMA_STEPS))];
        let pipeline = self.auto_pipeline("roofline.wgsl", wgsl::ROOFLINE, entry, &constants);
        let storage = |label| {
            self.filled_buffer(
                label,
                bytemuck::cast_slice(input),
                wgpu::BufferUsages::STORAGE,
            )
        };
        let buffers = [
            &storage("roofline positions"),
            &storage("roofline normals"),
            out,
        ];
        // The fma kernel does not use the normals: its automatic layout has no
        // binding 1.
        let used: &[u32] = match kernel {
            RooflineKernel::Fma => &[0, 2],
            RooflineKernel::Copy => &[0, 1, 2],
        };
        let entries: Vec<wgpu::BindGroupEntry> = used
            .iter()
            .map(|&b| wgpu::BindGroupEntry {
                binding: b,
                resource: buffers[b as usize].as_entire_binding(),
            })
            .collect();
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(entry),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        (pipeline, bind_group)
    }
}

/// Which roof.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RooflineKernel {
    /// 32 bytes in, 16 out an item.
    Copy,
    /// [`FMA_STEPS`] steps of [`FLOPS_PER_FMA_STEP`] flops an item.
    Fma,
}

/// A roofline kernel resident on the device.
pub struct RooflineJob<'g> {
    gpu: &'g Gpu,
    entry: &'static str,
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    grid: (u32, u32),
}

impl RooflineJob<'_> {
    /// One dispatch: submit → completion.
    pub fn dispatch(&self) -> Result<std::time::Duration> {
        self.gpu.run_pass(
            self.entry,
            &self.pipeline,
            std::iter::once((&self.bind_group, self.grid)),
        )
    }

    /// The median of `runs` dispatches after a warm-up, in seconds.
    pub fn median(&self, runs: usize) -> Result<f64> {
        self.dispatch()?;
        let mut times = (0..runs.max(1))
            .map(|_| self.dispatch())
            .collect::<Result<Vec<_>>>()?;
        times.sort();
        Ok(times[times.len() / 2].as_secs_f64())
    }
}
