//! lightbench: evaluate light sources (attenuation, spot cones, gamma) with four
//! evaluators of one lighting model, and measure how far from the truth and how
//! fast each is.
//!
//! The pipeline, layer by layer (each uses only the layers before it; see
//! `docs/architecture.md`):
//!
//! 1. **Scene** ([`scene`]): a [`Scene`] read from JSON with field-path errors,
//!    its presets (other engines' light models), cone edges and model matrix.
//! 2. **Input** ([`input`]): [`Points`] from CSV (or streamed), meshes (OBJ,
//!    glTF), G-buffers, and the generators (built-in scene, city, suite).
//! 3. **Pack** ([`kernel`]): the per-light constants every f32 evaluator reads
//!    ([`kernel::pack::PackedScene`]), the features a specialized kernel is
//!    compiled for, the `#[repr(C)]` layouts shared with WGSL, WGSL assembly.
//! 4. **Evaluate** ([`eval`]): one [`Backend`] — `Reference` (f64, the oracle),
//!    `Cpu` (f32, mirrors `shaders/` function for function), `CpuSimd`, `Gpu`
//!    ([`gpu`], through wgpu) — per vertex or per texel; [`cull`] skips lights
//!    with a proven error budget.
//! 5. **Check** ([`numerics`]): [`ErrorStats`] against the reference, bounds
//!    derived from the WGSL accuracy rules.
//! 6. **Study and report** ([`study`], [`report`]): the main job, bench, sweep,
//!    validate and compare measure and return data; reports format and write it.
//!
//! ```no_run
//! use lightbench::{reference, Backend, Gpu, Points, Scene, Variant};
//!
//! # fn main() -> lightbench::Result<()> {
//! let scene = Scene::from_file("scene.json".as_ref())?;
//! let points = Points::from_csv_file("points.csv".as_ref())?;
//! let exact = reference::evaluate(&scene, &points); // Vec<[f64; 3]>
//! let fast = Backend::Cpu.evaluate_f32(&scene, &points, Variant::default())?;
//! let gpu = Gpu::new()?; // or Gpu::from_device(device, queue, info)
//! let job = gpu.upload(&scene, &points)?; // resident on the device
//! let kernel_time = job.dispatch()?; // submit → completion
//! let colors = job.read()?;
//! let stats = lightbench::ErrorStats::compare(&exact, &colors);
//! println!("{kernel_time:?}, max error {:e}, cpu[0] = {:?}", stats.max_abs, fast[0]);
//! # Ok(())
//! # }
//! ```

pub mod cull;
pub mod error;
pub mod eval;
pub mod gpu;
pub mod input;
pub mod kernel;
pub mod numerics;
pub mod report;
pub mod scene;
pub mod study;

pub use error::{Error, InputError, Result};
pub use eval::{reference, Backend, Colors, Domain};
pub use gpu::Gpu;
pub use input::points::Points;
pub use kernel::features::{Kernel, Numerics, Variant};
pub use numerics::stats::ErrorStats;
pub use scene::Scene;
