//! The integration tests, as one test binary: each module was a test file of
//! its own, and linking wgpu into fourteen binaries dominated a fresh
//! `cargo test` on two cores. GPU tests share one device (`common::gpu`).

mod common;

mod agreement;
mod architecture;
mod cli;
mod culling;
mod docs;
mod extremes;
mod faults;
mod fuzz;
mod gltf;
mod gpu;
mod lecture;
mod meshes;
mod numerics;
mod pictures;
mod presets;
mod shaders;
mod simd_baseline;
mod specialize;
mod texel;
