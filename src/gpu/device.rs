//! Adapters and devices: choosing an adapter, making or adopting a device, the
//! slot device errors land in, and waiting on the queue.

use super::*;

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

/// The slot the first device error lands in: an uncaptured-error handler and a
/// device-lost callback on `device`, each keeping the first message.
pub(super) fn fault_slot(device: &wgpu::Device) -> Arc<Mutex<Option<String>>> {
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

pub(super) fn instance() -> wgpu::Instance {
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

    /// An error caught by an error scope, as one line; a lost device is named as such
    /// (its operations fail validation with less telling messages).
    pub(super) fn scope_error(&self, context: &str, e: wgpu::Error) -> Error {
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

    pub(super) fn check_fault(&self) -> Result<()> {
        let slot = self.fault.lock().unwrap_or_else(|p| p.into_inner());
        match slot.as_ref() {
            Some(message) => Err(Error::gpu(GpuFault::Lost, message.clone())),
            None => Ok(()),
        }
    }

    pub(super) fn wait(&self) -> Result<()> {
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

    /// Waits until every submitted operation (including queued buffer writes) is done.
    pub fn wait_idle(&self) -> Result<()> {
        self.queue.submit([]);
        self.wait()
    }
}
