//! lightbench: evaluate light sources (attenuation, spot cones, gamma) with three
//! evaluators of one lighting model and measure how far and how fast they are.
//!
//! - [`reference`]: scalar f64, the oracle.
//! - [`cpu`]: f32, parallel over points; mirrors the WGSL function for function.
//! - [`gpu`]: the WGSL compute kernels in `shaders/`, through wgpu.
//!
//! The model's formulas are in the README ("The lighting model"). A scene is read
//! with [`Scene::from_file`], points with [`Points::from_csv_file`].

pub mod accuracy;
pub mod builtin;
pub mod cpu;
pub mod error;
pub mod gpu;
pub mod gpu_types;
pub mod job;
pub mod model;
pub mod output;
pub mod points;
pub mod reference;
pub mod scene;
pub mod shaders;

pub use accuracy::ErrorStats;
pub use error::{Error, InputError, Result};
pub use gpu::Gpu;
pub use points::Points;
pub use scene::Scene;
