// Float output, for numerics: the values shade_point returns, unquantized.
@group(0) @binding(4) var texel_output: texture_storage_2d<rgba32float, write>;

fn store_texel(texel: vec2<u32>, color: vec4<f32>) {
    textureStore(texel_output, texel, color);
}
