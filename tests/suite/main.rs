//! The integration tests, as one test binary, one module per topic: linking
//! wgpu into a binary per topic would dominate a fresh `cargo test` on two
//! cores. GPU tests share one device (`common::gpu`).

mod common;

mod agreement;
mod architecture;
mod backends;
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
mod mirror;
mod numerics;
mod paths;
mod pictures;
mod presets;
mod shaders;
mod specialize;
mod texel;
mod webgpu;
