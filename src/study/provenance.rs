//! What every versioned output says about itself: the schema, the tool and its
//! build, the machine, the adapter and the date (docs/schema.md), and the
//! workload a run measured, by which `lightbench diff` matches two runs.

use serde::{Deserialize, Serialize};
use std::hash::Hasher;

use crate::gpu::{DeviceTuning, Gpu};
use crate::input::points::Points;
use crate::scene::Scene;

/// The version of every JSON output's layout: raised when a field changes
/// meaning or goes away (a new field does not change it).
pub const SCHEMA_VERSION: u32 = 1;

/// Where and with what a result was produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    pub schema_version: u32,
    /// The output's kind: `main_job`, `bench`, `sweep` or `validate`.
    pub output: String,
    /// lightbench's version (Cargo.toml).
    pub tool_version: String,
    /// The git commit of the checkout it was built from, if it was.
    pub git_commit: Option<String>,
    /// When the run finished, RFC 3339 in UTC, to the second.
    pub date: String,
    pub machine: Machine,
    /// The adapter the gpu measurements ran on (`None`: no gpu was used).
    pub adapter: Option<Adapter>,
    /// The device tuning the gpu measurements ran with (absent in files written
    /// before it was recorded).
    #[serde(default)]
    pub tuning: Option<DeviceTuning>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    /// The CPU's model name (Linux: /proc/cpuinfo).
    pub cpu_model: Option<String>,
    /// Threads available to the process.
    pub cpu_threads: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Adapter {
    pub name: String,
    /// wgpu's backend: `Vulkan`, `Metal`, `Dx12`.
    pub backend: String,
    /// `DiscreteGpu`, `IntegratedGpu`, `Cpu`, …
    pub device_type: String,
    pub driver: String,
    /// The driver's version string (for Mesa: its version and LLVM's).
    pub driver_info: String,
}

impl Adapter {
    pub fn of(info: &wgpu::AdapterInfo) -> Adapter {
        Adapter {
            name: info.name.clone(),
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            driver: info.driver.clone(),
            driver_info: info.driver_info.clone(),
        }
    }
}

impl Provenance {
    /// This run's provenance, for an output of kind `output`.
    pub fn now(output: &str, gpu: Option<&Gpu>) -> Provenance {
        Provenance {
            schema_version: SCHEMA_VERSION,
            output: output.to_string(),
            tool_version: env!("CARGO_PKG_VERSION").to_string(),
            git_commit: option_env!("LIGHTBENCH_GIT_COMMIT").map(str::to_string),
            date: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
            machine: Machine {
                cpu_model: crate::study::machine::cpu_model(),
                cpu_threads: crate::study::machine::cpu_threads(),
            },
            adapter: gpu.map(|g| Adapter::of(g.adapter_info())),
            tuning: gpu.map(Gpu::tuning),
        }
    }
}

/// A stable 64-bit digest (FNV-1a) as 16 hex digits.
fn digest(feed: impl FnOnce(&mut fnv::FnvHasher)) -> String {
    let mut h = fnv::FnvHasher::default();
    feed(&mut h);
    format!("{:016x}", h.finish())
}

/// The scene's content: its canonical JSON (what was parsed, whatever the file's
/// spelling), so two files that say the same scene match.
pub fn scene_digest(scene: &Scene) -> String {
    digest(|h| h.write(scene.to_json().as_bytes()))
}

/// The points' positions and normals, bit for bit.
pub fn points_digest(points: &Points) -> String {
    digest(|h| {
        for (p, n) in points.positions.iter().zip(&points.normals) {
            for x in p[..3].iter().chain(&n[..3]) {
                h.write(&x.to_le_bytes());
            }
        }
    })
}

/// What a run computed, by which `lightbench diff` decides whether two runs can
/// be compared: the same command, scene content, points and variant. The
/// device, driver, build and measurement settings (runs) are left out: they are
/// what a comparison compares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorkloadId {
    /// `main_job`, `bench`, `sweep` or `validate`.
    pub command: String,
    /// [`scene_digest`] of the scene (for the main job: of its built-in scene).
    pub scene: String,
    pub lights: usize,
    pub points: usize,
    /// [`points_digest`] of the points.
    pub points_digest: String,
    /// e.g. `specialized/precise`; `all` where a run measures every variant.
    pub variant: String,
    /// The command's own settings that change what is computed (sizes, counts).
    #[serde(default)]
    pub settings: serde_json::Value,
}

impl WorkloadId {
    pub fn new(command: &str, scene: &Scene, points: &Points, variant: &str) -> WorkloadId {
        WorkloadId {
            command: command.to_string(),
            scene: scene_digest(scene),
            lights: scene.lights.len(),
            points: points.len(),
            points_digest: points_digest(points),
            variant: variant.to_string(),
            settings: serde_json::Value::Null,
        }
    }

    /// The first field in which `other` differs, as `field: this vs that`.
    pub fn difference(&self, other: &WorkloadId) -> Option<String> {
        let pairs = [
            ("command", self.command.clone(), other.command.clone()),
            ("scene", self.scene.clone(), other.scene.clone()),
            ("lights", self.lights.to_string(), other.lights.to_string()),
            ("points", self.points.to_string(), other.points.to_string()),
            (
                "points_digest",
                self.points_digest.clone(),
                other.points_digest.clone(),
            ),
            ("variant", self.variant.clone(), other.variant.clone()),
            (
                "settings",
                self.settings.to_string(),
                other.settings.to_string(),
            ),
        ];
        pairs
            .into_iter()
            .find(|(_, a, b)| a != b)
            .map(|(field, a, b)| format!("{field}: {a} vs {b}"))
    }
}
