// 8-bit output, for images: the store clamps to [0, 1] and quantizes.
@group(0) @binding(4) var texel_output: texture_storage_2d<rgba8unorm, write>;

fn store_texel(texel: vec2<u32>, color: vec4<f32>) {
    textureStore(texel_output, texel, color);
}
