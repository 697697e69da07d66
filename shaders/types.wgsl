// Structs shared with Rust: mirrored field for field in src/kernel/layout.rs, every
// field a vec4 so both sides agree without padding rules (checked by tests/suite/shaders.rs).

// Points (items) a workgroup of the per-item kernels covers (per vertex, culled,
// a user's light function; src/kernel/wgsl.rs mirrors it), one an invocation
// unless an entry point says otherwise: WebGPU's default limit on invocations.
// llvmpipe pays a setup per workgroup (docs/measurements.md, "Workgroups of 256
// points").
const VERTEX_WORKGROUP: u32 = 256u;
// Texels a row of the per-vertex kernels' input textures
// (vertex_inputs_textures.wgsl; src/kernel/wgsl.rs mirrors it): a power of two,
// within WebGPU's least 2-D texture size (8192).
const VERTEX_TEXTURE_WIDTH: u32 = 4096u;

// Lights a specialized kernel reads from a uniform buffer (when they fit).
const UNIFORM_LIGHT_CAPACITY: u32 = 512u;
const LIGHT_DIRECTIONAL: u32 = 0u;
const LIGHT_POINT: u32 = 1u;
const LIGHT_SPOT: u32 = 2u;
const CONE_HARD: u32 = 0u;
const CONE_SMOOTH: u32 = 1u;
const CONE_LINEAR: u32 = 2u;
const CONE_SQUARED: u32 = 3u;
const CONE_RUNTIME: u32 = 4u;
const ATTENUATION_POLYNOMIAL: u32 = 0u;
const ATTENUATION_WINDOWED: u32 = 1u;
const ATTENUATION_SKIP: u32 = 2u;
const ATTENUATION_RUNTIME: u32 = 3u;
const ORDERS_RUNTIME: u32 = 16u;
const SPECULAR_PHONG: u32 = 0u;
const SPECULAR_BLINN: u32 = 1u;
const SPECULAR_RUNTIME: u32 = 2u;
const GAMMA_POWER: u32 = 0u;
const GAMMA_NONE: u32 = 1u;
const GAMMA_SRGB: u32 = 2u;
const GAMMA_SKIP: u32 = 3u;
const GAMMA_RUNTIME: u32 = 4u;
// Values of the NUMERICS override (src/kernel/features.rs `Numerics`).
const NUMERICS_PRECISE: u32 = 0u;
const NUMERICS_LECTURE: u32 = 1u;
const NUMERICS_FAST: u32 = 2u;
const NUMERICS_COMPENSATED: u32 = 3u;

struct LightData {
    // xyz: position (point, spot); w: spot: the outer cone angle in degrees (the
    // lecture-literal cone test compares angles)
    position: vec4<f32>,
    // xyz: directional: unit vector toward the light; spot: unit cone axis
    direction: vec4<f32>,
    // rgb: color * intensity
    radiance: vec4<f32>,
    // polynomial: constant, linear, quadratic; windowed: 1/range (0: none), decay,
    // 1/floor (+inf: none), window power
    attenuation: vec4<f32>,
    // cos(outer), edge scale 1 / (cos(inner) - cos(outer)), spot exponent
    cone: vec4<f32>,
    // x: LIGHT_*, y: CONE_*, z: ATTENUATION_*, w: the polynomial's lowest | highest
    // power of d with a non-zero coefficient << 2
    kind: vec4<u32>,
}

struct SceneParams {
    camera: vec4<f32>,
    // rgb: emissive + ambient_scene * material.ambient
    base: vec4<f32>,
    diffuse: vec4<f32>,
    // rgb: specular color, w: shininess
    specular: vec4<f32>,
    // x: exponent, y: scale (GAMMA_POWER), z: 1.0 (the compensated sum's opaque one),
    // w: the exposure's factor (1.0 without one)
    gamma: vec4<f32>,
    // x: SPECULAR_*, y: GAMMA_*, z: light count
    modes: vec4<u32>,
    // lights packed by kind: x directional, then y point, then z spot
    counts: vec4<u32>,
    // the model matrix's columns (the identity without one)
    model_x: vec4<f32>,
    model_y: vec4<f32>,
    model_z: vec4<f32>,
    model_w: vec4<f32>,
    // the columns of the inverse-transpose of its upper 3x3 (f64 on the CPU)
    normal_x: vec4<f32>,
    normal_y: vec4<f32>,
    normal_z: vec4<f32>,
}
