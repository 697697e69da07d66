// Per-texel (deferred) lighting: one invocation per G-buffer texel. The output
// texture and `store_texel` come from texel_rgba32f.wgsl or texel_rgba8.wgsl.

// Workgroup side (8 or 16), set at pipeline creation.
override TEXEL_WORKGROUP: u32 = 8u;

// xyz: world position; w: 1 for a surface, 0 for background.
@group(0) @binding(2) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(3) var gbuffer_normal: texture_2d<f32>;

// Invocations past the G-buffer's edge shade its last texel and store nothing:
// clamped rather than returned early, as per vertex (vertex.wgsl's shade_one).
@compute @workgroup_size(TEXEL_WORKGROUP, TEXEL_WORKGROUP)
fn shade_texels(@builtin(global_invocation_id) gid: vec3<u32>) {
    let size = textureDimensions(gbuffer_position);
    let texel = vec2<i32>(min(gid.xy, size - 1u));
    let p = textureLoad(gbuffer_position, texel, 0);
    var color = vec4<f32>(0.0);
    if (BRANCH_FREE_TEXELS) {
        let n = textureLoad(gbuffer_normal, texel, 0).xyz;
        color = select(color, vec4<f32>(shade_point(p.xyz, n), 1.0), p.w != 0.0);
    } else if (p.w != 0.0) {
        let n = textureLoad(gbuffer_normal, texel, 0).xyz;
        color = vec4<f32>(shade_point(p.xyz, n), 1.0);
    }
    if (all(gid.xy < size)) {
        store_texel(gid.xy, color);
    }
}
