//! `#[repr(C)]` mirrors of the structs in `shaders/types.wgsl`, field for field.
//!
//! Every field is 16 bytes (a vec4) so std140/std430 and Rust agree without padding
//! rules; `tests/suite/shaders.rs` checks the offsets against naga's layouter, and the size
//! asserts below catch a field added on one side only.

use crate::scene::cone::Edge;
use crate::scene::Attenuation;

use bytemuck::{Pod, Zeroable};

/// Lights a specialized kernel reads from a uniform array instead of the storage
/// buffer, when the scene has at most this many: 512 × 96 B = 48 KiB, within the
/// 64 KiB uniform binding every WebGPU device offers (mirrors types.wgsl).
pub const UNIFORM_LIGHT_CAPACITY: usize = 512;
/// `LightData.kind.x` values (mirrors `LIGHT_*` in types.wgsl).
pub const LIGHT_DIRECTIONAL: u32 = 0;
pub const LIGHT_POINT: u32 = 1;
pub const LIGHT_SPOT: u32 = 2;
/// `LightData.kind.y` values (mirrors `CONE_*`).
pub const CONE_HARD: u32 = Edge::Hard as u32;
pub const CONE_SMOOTH: u32 = Edge::Smoothstep as u32;
pub const CONE_LINEAR: u32 = Edge::Linear as u32;
pub const CONE_SQUARED: u32 = Edge::Squared as u32;
/// The `SPOT_PROFILE` override's uber default: read each light's `kind.y`.
pub const CONE_RUNTIME: u32 = 4;
/// `LightData.kind.z` values (mirrors `ATTENUATION_*`): the polynomial, or the
/// windowed form every engine model shares (`scene::WindowForm`). `SKIP` (every
/// light's attenuation is 1) and `RUNTIME` (read `kind.z`) are values of the
/// `ATTENUATION_MODEL` override only.
pub const ATTENUATION_POLYNOMIAL: u32 = 0;
pub const ATTENUATION_WINDOWED: u32 = 1;
pub const ATTENUATION_SKIP: u32 = 2;
pub const ATTENUATION_RUNTIME: u32 = 3;
/// The `ATTENUATION_ORDERS` override's uber default: read each light's orders
/// from `kind.w` (packed `lowest | highest << 2`, at most 10).
pub const ORDERS_RUNTIME: u32 = 16;
/// `SceneParams.modes.x` values (mirrors `SPECULAR_*`); `SPECULAR_RUNTIME` is the
/// `SPECULAR_MODEL` override's uber default: read the model from `modes.x`.
pub const SPECULAR_PHONG: u32 = 0;
pub const SPECULAR_BLINN: u32 = 1;
pub const SPECULAR_RUNTIME: u32 = 2;
/// `SceneParams.modes.y` values (mirrors `GAMMA_*`); `GAMMA_SKIP` (identity) and
/// `GAMMA_RUNTIME` (read `modes.y`) are values of the `GAMMA_MODE` override only.
pub const GAMMA_POWER: u32 = 0;
pub const GAMMA_NONE: u32 = 1;
pub const GAMMA_SRGB: u32 = 2;
pub const GAMMA_SKIP: u32 = 3;
pub const GAMMA_RUNTIME: u32 = 4;
/// `NUMERICS` override values (mirrors `NUMERICS_*`; see `features::Numerics`).
pub const NUMERICS_PRECISE: u32 = 0;
pub const NUMERICS_LECTURE: u32 = 1;
pub const NUMERICS_FAST: u32 = 2;
pub const NUMERICS_COMPENSATED: u32 = 3;

/// One light, with everything that is constant per light precomputed in f64 on the CPU.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct LightData {
    /// xyz: position (point, spot). w: spot: the outer cone angle in degrees (for
    /// the lecture variant's angle test).
    pub position: [f32; 4],
    /// xyz: directional: the unit vector toward the light, `-normalize(direction)`;
    /// spot: the unit cone axis `normalize(direction)`. w: unused.
    pub direction: [f32; 4],
    /// rgb: `color * intensity`. w: unused.
    pub radiance: [f32; 4],
    /// Polynomial: constant, linear, quadratic, unused. Windowed: 1/range (0: no
    /// window), decay, 1/floor (+inf for none), window power (1 or 2).
    pub attenuation: [f32; 4],
    /// cos(outer), the edge's scale 1 / (cos(inner) - cos(outer)) (or 1/min_width),
    /// spot exponent, unused.
    pub cone: [f32; 4],
    /// x: `LIGHT_*`, y: `CONE_*`, z: `ATTENUATION_*`, w: the polynomial's lowest
    /// and highest power of d with a non-zero coefficient, `lowest | highest << 2`
    /// (`attenuation_orders`).
    pub kind: [u32; 4],
}

/// Scene-wide constants (a uniform buffer).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SceneParams {
    /// xyz: camera position. w: unused.
    pub camera: [f32; 4],
    /// rgb: `emissive + ambient_scene * material.ambient`. w: unused.
    pub base: [f32; 4],
    /// rgb: material diffuse. w: unused.
    pub diffuse: [f32; 4],
    /// rgb: material specular. w: shininess.
    pub specular: [f32; 4],
    /// x: gamma exponent, y: gamma scale (for `GAMMA_POWER`), z: 1.0, the opaque
    /// one of the compensated sum (`sum_add` in lighting.wgsl), w: the exposure's
    /// factor (1 without one), applied before the transfer.
    pub gamma: [f32; 4],
    /// x: `SPECULAR_*`, y: `GAMMA_*`, z: light count, w: unused.
    pub modes: [u32; 4],
    /// Lights are packed by kind: x directional, then y point, then z spot. w: unused.
    pub counts: [u32; 4],
    /// The model matrix's columns (xyz; w unused, the last row is 0 0 0 1):
    /// world = model_x·x + model_y·y + model_z·z + model_w. The identity without one.
    pub model_x: [f32; 4],
    pub model_y: [f32; 4],
    pub model_z: [f32; 4],
    pub model_w: [f32; 4],
    /// The columns of the inverse-transpose of the model's upper 3×3, computed once
    /// in f64 on the CPU: world normal = normal_x·nx + normal_y·ny + normal_z·nz.
    pub normal_x: [f32; 4],
    pub normal_y: [f32; 4],
    pub normal_z: [f32; 4],
}

const _: () = assert!(std::mem::size_of::<LightData>() == 96);
const _: () = assert!(std::mem::size_of::<SceneParams>() == 224);
const _: () = assert!(std::mem::align_of::<LightData>() == 4);

/// Culling's constants (`cull_lists.wgsl` `CullParams`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct CullParams {
    /// x: ε, y: 1 / SUM_MARGIN, z: the cosine margin, w: the distance scale.
    pub budget: [f32; 4],
    /// x: first point light, y: first spot light, z: end of the lights, w: bins.
    pub ranges: [u32; 4],
    /// x: nodes in the light hierarchy, y: the loop iterations one invocation
    /// may run (the device's loop budget, or `u32::MAX`).
    pub tree: [u32; 4],
}

/// Whole-number exponents up to this are raised by binary powering
/// (`lighting.wgsl` `MAX_WHOLE_POWER`, `whole_power`): 2^16, 17 bits.
pub const MAX_WHOLE_POWER: f32 = 65536.0;

/// Entries of a walk's stack in `cull_lists.wgsl` (`TREE_STACK`): a tree of
/// depth D needs D + 1.
pub const TREE_STACK: u32 = 64;
/// Rungs one search walk sums at once (`RUNG_BLOCK`).
pub const RUNG_BLOCK: u32 = 12;
/// A bin's search state before its rung is found (`SEARCH_OPEN`).
pub const SEARCH_OPEN: u32 = u32::MAX;
/// The kept points of a bin whose walk cannot fit the loop budget
/// (`CUT_OVERFLOW`).
pub const CUT_OVERFLOW: u32 = u32::MAX;

/// One node of the light hierarchy (`cull_lists.wgsl` `TreeNode`), rounded so
/// that its f32 bound is at least the f64 one up to a few ulps: the box
/// outward, the peak up, coefficients and the reciprocal range down, the floor up.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TreeNode {
    /// xyz: the box's low corner; w: the sum of the members' peaks.
    pub lo: [f32; 4],
    /// xyz: the box's high corner; w: the smallest window power of a windowed
    /// member, 0 without one.
    pub hi: [f32; 4],
    /// The smallest k0, k1, k2 of the polynomial members; w: 1 with one, else 0.
    pub polynomial: [f32; 4],
    /// The smallest 1/range, smallest and largest decay, largest floor of the
    /// windowed members.
    pub windowed: [f32; 4],
    /// x, y: the children, or for a leaf its lights `[x, y)` in the leaf order;
    /// z: 1 for a leaf.
    pub links: [u32; 4],
}

/// One bin's bounds (`cull_lists.wgsl` `BinBounds`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct BinBounds {
    /// xyz: the box's low corner; w: 1 when no point of the bin has a non-zero normal.
    pub lo: [f32; 4],
    pub hi: [f32; 4],
    /// xyz: the normal cone's axis, w: its half angle.
    pub cone: [f32; 4],
    /// x: sin, y: cos of the half angle.
    pub trig: [f32; 4],
}

/// A light's per-channel peaks (`cull_lists.wgsl` `LightPeaks`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct LightPeaks {
    /// rgb: radiance · diffuse.
    pub diffuse: [f32; 4],
    /// rgb: radiance · specular.
    pub specular: [f32; 4],
}

/// The G-buffer pass's constants (`gbuffer.wgsl` `RasterParams`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RasterParams {
    /// World to clip space, column-major (glam's `to_cols_array_2d`).
    pub clip_from_world: [[f32; 4]; 4],
}

const _: () = assert!(std::mem::size_of::<RasterParams>() == 64);
const _: () = assert!(std::mem::size_of::<CullParams>() == 48);
const _: () = assert!(std::mem::size_of::<TreeNode>() == 80);
const _: () = assert!(std::mem::size_of::<BinBounds>() == 64);
const _: () = assert!(std::mem::size_of::<LightPeaks>() == 32);

/// The lowest and the highest power of d with a non-zero coefficient (0, 1 or 2).
/// The kernels divide by the polynomial only after factoring these out, so no
/// denominator can vanish or overflow: 1/(k_s d^s + …) near 0 and
/// r^q/(k_q + …) with r = 1/d far away.
pub fn attenuation_orders(a: &Attenuation) -> (u32, u32) {
    let Attenuation::Polynomial {
        constant,
        linear,
        quadratic,
    } = *a
    else {
        return (0, 0);
    };
    let k = [constant, linear, quadratic];
    let lowest = k.iter().position(|&c| c != 0.0).unwrap_or(0) as u32;
    let highest = k.iter().rposition(|&c| c != 0.0).unwrap_or(0) as u32;
    (lowest, highest)
}

/// `LightData.kind.w`: the polynomial's orders, `lowest | highest << 2`.
pub fn packed_orders(a: &Attenuation) -> u32 {
    let (lo, hi) = attenuation_orders(a);
    lo | hi << 2
}
