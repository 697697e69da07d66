//! Uploading a scene and points, and running a job's passes: chunked and split
//! light loops, timed dispatches, readback.

use super::*;

/// A two-entry timestamp query set and the buffers its ticks are read through.
pub(super) struct Timestamps {
    pub(super) set: wgpu::QuerySet,
    pub(super) resolve: wgpu::Buffer,
    pub(super) readback: wgpu::Buffer,
    /// Nanoseconds per tick.
    pub(super) period_ns: f64,
}

impl Timestamps {
    /// A query set and its buffers, where the device has `TIMESTAMP_QUERY`.
    pub(super) fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Timestamps> {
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

/// One pass of a light loop over a job's chunks or tiles: its scene (all the
/// lights, or a window of them), pipeline, a bind group per chunk or tile, and
/// for a split loop its pass info.
pub(super) struct LightPass {
    pub(super) pipeline: wgpu::ComputePipeline,
    pub(super) bind_groups: Vec<wgpu::BindGroup>,
    pub(super) _scene: SceneBuffers,
    pub(super) _info: Option<wgpu::Buffer>,
}

impl LightPass {
    pub(super) fn new(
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
pub(super) fn pass_info_buffer(gpu: &Gpu, info: Option<[u32; 4]>) -> Option<wgpu::Buffer> {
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
pub(super) fn windows_of(scene: &Scene, window: usize) -> Vec<Scene> {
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

/// The scene's uniform and light buffers, shared by every kernel's bind group.
pub(crate) struct SceneBuffers {
    pub(super) params: wgpu::Buffer,
    pub(super) lights: wgpu::Buffer,
    /// The first `UNIFORM_LIGHT_CAPACITY` lights (zero-padded).
    pub(super) uniform_lights: wgpu::Buffer,
    pub(super) features: Features,
}

/// A grid of `groups` workgroups within `per_dim` a dimension, with its rows equally
/// full: llvmpipe shares a dispatch among its threads by rows, so a second row
/// holding one workgroup (x = per_dim, y = 2) left one thread all the work and
/// halved the throughput from 65536 workgroups (4,194,304 points) up.
pub(crate) fn balanced_grid(groups: u32, per_dim: u32) -> (u32, u32) {
    let y = groups.div_ceil(per_dim.max(1)).max(1);
    (groups.div_ceil(y), y)
}

/// llvmpipe's total loop iterations per invocation (gallivm's loop limiter).
pub(super) const LLVMPIPE_LOOP_BUDGET: usize = 65535;

/// A standalone module for [`Gpu::run_in_out`]: what it is (for messages), its
/// source, entry point and override values.
pub(crate) struct InOut<'a> {
    pub what: &'a str,
    pub source: &'a str,
    pub entry: &'a str,
    pub constants: &'a [(&'a str, f64)],
}

impl Gpu {
    /// Caps points per chunk (the device's limits cap it too).
    pub fn set_max_chunk_points(&mut self, max: usize) {
        self.tuning.max_chunk_points = max.max(1);
    }

    /// A buffer holding `contents`. Not `DeviceExt::create_buffer_init`: that panics
    /// when the device is lost, while `write_buffer` reports through error scopes.
    pub(super) fn filled_buffer(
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
    pub(super) fn upload_scene(&self, scene: &Scene) -> Result<SceneBuffers> {
        self.check_binding(scene.lights.len())?;
        self.check_loop(scene.lights.len())?;
        self.upload_scene_buffers(scene)
    }

    /// The lights are one storage binding: refuse more than fit, by name.
    pub(super) fn check_binding(&self, lights: usize) -> Result<()> {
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
    pub(super) fn upload_scene_buffers(&self, scene: &Scene) -> Result<SceneBuffers> {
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
    pub(super) fn loop_window(&self, lights: usize) -> Result<Option<usize>> {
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
    pub(super) fn light_windows(&self, scene: &Scene) -> Result<Vec<Scene>> {
        Ok(match self.loop_window(scene.lights.len())? {
            None => vec![scene.clone()],
            Some(window) => windows_of(scene, window),
        })
    }

    /// One pass per window, in light order, each built by `build` with its pass
    /// info (`None` when there is one window: the one-pass kernel); the first
    /// pipeline build time among them.
    pub(super) fn light_passes(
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
    pub(super) fn pass_bind_group<'a>(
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
    pub(super) fn scoped<T>(&self, what: &str, build: impl FnOnce() -> Result<T>) -> Result<T> {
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
    pub(super) fn submit_and_wait(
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
    pub(super) fn run_pass<'a>(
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
    pub(super) fn run_passes<'a, D>(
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
    pub(super) fn run_pass_timed<'a>(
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
    pub(super) fn run_in_out(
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

    /// Maps `bytes` of a MAP_READ buffer, hands them to `read`, and unmaps.
    pub(super) fn read_mapped(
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
