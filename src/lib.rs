//! lightbench: evaluate light sources (attenuation, spot cones, gamma) with three
//! evaluators of one lighting model and measure how far and how fast they are.
//!
//! - [`reference`]: scalar f64, the oracle.
//! - [`cpu`]: f32, parallel over points; mirrors the WGSL function for function.
//! - [`gpu`]: the WGSL compute kernels in `shaders/`, through wgpu.
//!
//! The model's formulas are in the README ("The lighting model"). A scene is read
//! with [`Scene::from_file`], points with [`Points::from_csv_file`].
//!
//! ```no_run
//! use lightbench::{cpu, reference, Gpu, Points, Scene};
//!
//! # fn main() -> lightbench::Result<()> {
//! let scene = Scene::from_file("scene.json".as_ref())?;
//! let points = Points::from_csv_file("points.csv".as_ref())?;
//! let exact = reference::evaluate(&scene, &points); // Vec<[f64; 3]>
//! let fast = cpu::evaluate(&scene, &points); // Vec<[f32; 3]>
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
pub use gpu::Gpu;
pub use input::points::Points;
pub use numerics::stats::ErrorStats;
pub use scene::Scene;
