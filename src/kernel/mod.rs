//! What the kernels are compiled from: variants and the features a scene uses
//! (specialization), the per-light packing shared by every f32 evaluator, the
//! `#[repr(C)]` layouts mirrored in `shaders/types.wgsl`, WGSL assembly, and the
//! modules handed to the driver: overrides applied, dead branches pruned.

pub mod features;
pub mod layout;
pub mod pack;
pub mod prune;
pub mod user;
pub mod wgsl;
