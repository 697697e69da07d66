// Points from two textures of VERTEX_TEXTURE_WIDTH texels a row, point i at
// texel (i % width, i / width): positions rgba32float, normals rgba32float or
// (the fast variant's) rgba16float, whose texels a fetch converts to f32
// exactly, as unpack2x16float does. Mesa 22.3's llvmpipe reads a storage buffer
// at a per-lane offset one lane at a time, in a loop with a bounds check a
// component, where it gathers a texel fetch (src/gpu/tuning.rs).
@group(0) @binding(2) var vertex_positions: texture_2d<f32>;
@group(0) @binding(3) var vertex_normals: texture_2d<f32>;

fn vertex_texel(i: u32) -> vec2<u32> {
    return vec2<u32>(i % VERTEX_TEXTURE_WIDTH, i / VERTEX_TEXTURE_WIDTH);
}

fn vertex_position(i: u32) -> vec3<f32> {
    return textureLoad(vertex_positions, vertex_texel(i), 0).xyz;
}

fn vertex_normal(i: u32) -> vec3<f32> {
    return textureLoad(vertex_normals, vertex_texel(i), 0).xyz;
}
