//! What the kernels are compiled from: variants and the features a scene uses
//! (specialization), the per-light packing shared by every f32 evaluator, the
//! `#[repr(C)]` layouts mirrored in `shaders/types.wgsl`, and WGSL assembly.

pub mod features;
pub mod layout;
pub mod pack;
pub mod user;
pub mod wgsl;
