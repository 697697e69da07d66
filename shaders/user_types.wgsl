// The interface of a user's light function (lightbench validate/bench --light-fn),
// version 1 (USER_LIGHT_VERSION). lightbench puts this file, and the kernels'
// own sources, before the user's file, which defines
//
//     fn user_light(light: UserLight, material: UserMaterial,
//                   p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32>
//
// returning the linear contribution of one light at world position p, with unit
// normal n and unit view vector v (toward the camera). The harness sums the
// contributions in the kernels' light order (directional, point, then spot
// lights, each kind in scene order), adds emissive + ambient and applies the
// scene's output transfer, as the built-in kernels do. Mirrored field for field
// by src/kernel/user.rs. A helper of the user's must not reuse a name of
// shaders/lighting.wgsl or shaders/scene.wgsl (naga names the clash).

const USER_LIGHT_VERSION: u32 = 1u;

const USER_DIRECTIONAL: u32 = 0u;
const USER_POINT: u32 = 1u;
const USER_SPOT: u32 = 2u;

// UserLight.kind.y: the spot's edge, as every evaluator decides it (a hard
// cutoff when there is no inner angle or inner >= outer, except squared).
const USER_EDGE_HARD: u32 = 0u;
const USER_EDGE_SMOOTHSTEP: u32 = 1u;
const USER_EDGE_LINEAR: u32 = 2u;
const USER_EDGE_SQUARED: u32 = 3u;

// UserLight.kind.z: the attenuation model, and what UserLight.attenuation holds.
// polynomial: (constant, linear, quadratic, 0): 1/(k0 + k1 d + k2 d^2)
const USER_POLYNOMIAL: u32 = 0u;
// inverse_square (glTF): (range or 0 for none, 0, 0, 0)
const USER_INVERSE_SQUARE: u32 = 1u;
// windowed (Filament, Bevy): (range, 0, 0, 0)
const USER_WINDOWED: u32 = 2u;
// threejs: (distance or 0 for none, decay, 0, 0)
const USER_THREEJS: u32 = 3u;

// UserMaterial.model.x: the specular model.
const USER_PHONG: u32 = 0u;
const USER_BLINN: u32 = 1u;

struct UserLight {
    // xyz: position (point, spot)
    position: vec4<f32>,
    // xyz: the direction the light travels, unit length (directional: as the
    // scene gives it, so the vector toward the light is -direction; spot: the
    // cone's axis)
    direction: vec4<f32>,
    // rgb: color x intensity
    radiance: vec4<f32>,
    // by kind.z, see USER_POLYNOMIAL ... USER_THREEJS
    attenuation: vec4<f32>,
    // spot: outer angle (degrees), inner angle (degrees; the outer one when the
    // scene gives none), cos(outer), cos(inner)
    cone: vec4<f32>,
    // spot: the cone exponent (0: none), the squared edge's minimum width in cosine
    spot: vec4<f32>,
    // x: USER_DIRECTIONAL, USER_POINT or USER_SPOT; y: USER_EDGE_*; z: the
    // attenuation model; w: 0
    kind: vec4<u32>,
}

struct UserMaterial {
    ambient: vec4<f32>,
    diffuse: vec4<f32>,
    // rgb: specular color; w: shininess
    specular: vec4<f32>,
    emissive: vec4<f32>,
    // x: USER_PHONG or USER_BLINN
    model: vec4<u32>,
}
