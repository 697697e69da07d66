// The specialized kernels' light loops spelled out for up to 16 lights of a
// kind (scene.wgsl's `*_lights`), in blocks of 8 at constant offsets.
const UNROLLED_LIGHTS: u32 = 16u;

fn directional_unrolled(color: ptr<function, Sum>, s: SceneParams, n: vec3<f32>, v: vec3<f32>) {
    directional_block(color, s, 0u, n, v);
    directional_block(color, s, 8u, n, v);
}

fn point_unrolled(color: ptr<function, Sum>, s: SceneParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    point_block(color, s, 0u, p, n, v);
    point_block(color, s, 8u, p, n, v);
}

fn spot_unrolled(color: ptr<function, Sum>, s: SceneParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    spot_block(color, s, 0u, p, n, v);
    spot_block(color, s, 8u, p, n, v);
}
