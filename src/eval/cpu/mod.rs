//! The f32 CPU evaluator: one mirror file per WGSL file (`lighting`, `scene`,
//! `vertex`, `texel`, `listed`, `probe`), function for function with the same
//! names and the same operation order, reading the same packed constants the GPU
//! gets, so each pair can be read side by side.
//!
//! Specialization mirrors `shaders/features.wgsl`: the gates that matter per light
//! (specular, attenuation, specular model) are const generics, so each specialized
//! instantiation contains only its code; light kinds get a loop each. The uber
//! instantiation is `<true, true, SPECULAR_RUNTIME>` with one loop branching on
//! kind. Spot profiles and gamma are runtime branches here (the first is decided
//! per light and predicted, the second once per point). The numerics variant
//! (`NUMERICS`) is a const generic `N` everywhere it changes a formula.

pub mod lighting;
pub mod listed;
pub mod probe;
pub mod scene;
pub mod texel;
pub mod vertex;

pub use lighting::*;
pub use listed::{listed_fn, shade_point_listed, ListedFn};
pub use scene::*;
pub use texel::evaluate_texels;
pub use vertex::{evaluate, evaluate_packed, f16_rounded};
