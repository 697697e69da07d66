// One pass of a per-texel light loop split across passes, as vertex_pass.wgsl
// is per vertex: each pass binds a window of the packed lights as its scene and
// carries each texel's running sum, compensation included, through `carry`.

// x: 1 on the first pass, y: 1 on the last (see vertex_pass.wgsl).
@group(0) @binding(6) var<uniform> pass_info: vec4<u32>;
// Per texel of the tile, row-major: the sum (2k) and its compensation (2k + 1).
@group(0) @binding(7) var<storage, read_write> carry: array<vec4<f32>>;

@compute @workgroup_size(TEXEL_WORKGROUP, TEXEL_WORKGROUP)
fn shade_texels_pass(@builtin(global_invocation_id) gid: vec3<u32>) {
    let size = textureDimensions(gbuffer_position);
    if (gid.x >= size.x || gid.y >= size.y) {
        return;
    }
    let texel = vec2<i32>(gid.xy);
    let k = gid.y * size.x + gid.x;
    let p = textureLoad(gbuffer_position, texel, 0);
    if (p.w == 0.0) {
        if (pass_info.y == 1u) {
            store_texel(gid.xy, vec4<f32>(0.0));
        }
        return;
    }
    let s = params;
    let n = unit(textureLoad(gbuffer_normal, texel, 0).xyz);
    let v = unit(s.camera.xyz - p.xyz);
    var color = base_sum(s);
    if (pass_info.x == 0u) {
        color = Sum(carry[2u * k].xyz, carry[2u * k + 1u].xyz);
    }
    light_loops(&color, s, p.xyz, n, v);
    if (pass_info.y == 1u) {
        store_texel(gid.xy, vec4<f32>(apply_gamma(s, color.s), 1.0));
    } else {
        carry[2u * k] = vec4<f32>(color.s, 0.0);
        carry[2u * k + 1u] = vec4<f32>(color.c, 0.0);
    }
}
