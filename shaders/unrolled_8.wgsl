// The specialized kernels' light loops spelled out for up to 8 lights of a
// kind (scene.wgsl's `*_lights`), in blocks of 8 at constant offsets.
const UNROLLED_LIGHTS: u32 = 8u;

fn directional_unrolled(color: ptr<function, Sum>, s: SceneParams, n: vec3<f32>, v: vec3<f32>) {
    directional_block(color, s, 0u, n, v);
}

fn point_unrolled(color: ptr<function, Sum>, s: SceneParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    point_block(color, s, 0u, p, n, v);
}

fn spot_unrolled(color: ptr<function, Sum>, s: SceneParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    spot_block(color, s, 0u, p, n, v);
}
