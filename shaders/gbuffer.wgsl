// The G-buffer pass: a mesh rasterized from a camera into world position and
// normal targets, which the per-texel kernels then light (texel.wgsl). Vertices
// arrive in world space (node and model transforms applied on the CPU, in f64).

struct RasterParams {
    // world to clip space of this tile (input::view::View::clip_from_world)
    clip_from_world: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> raster: RasterParams;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    // unnormalized: the lighting normalizes (safe_normalize), as per vertex
    @location(1) normal: vec3<f32>,
}

@vertex
fn gbuffer_vertex(@location(0) position: vec4<f32>, @location(1) normal: vec4<f32>) -> Varyings {
    var out: Varyings;
    out.clip = raster.clip_from_world * vec4<f32>(position.xyz, 1.0);
    out.world = position.xyz;
    out.normal = normal.xyz;
    return out;
}

struct Targets {
    // w = 1 marks a surface; the clear value 0 marks background
    @location(0) position: vec4<f32>,
    @location(1) normal: vec4<f32>,
}

@fragment
fn gbuffer_fragment(v: Varyings) -> Targets {
    return Targets(vec4<f32>(v.world, 1.0), vec4<f32>(v.normal, 0.0));
}
