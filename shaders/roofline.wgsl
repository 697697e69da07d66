// Roofline probes beside the per-vertex kernel (src/gpu/roofline.rs): the same
// bytes per item with no arithmetic (the bandwidth roof), and dependent fma chains
// with no memory traffic to speak of (the arithmetic roof).

const ROOFLINE_WORKGROUP: u32 = 256u;
// fma steps per item: each step is 4 chains of vec4, 32 flops.
override FMA_STEPS: u32 = 256u;

@group(0) @binding(0) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read> normals: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> colors: array<vec4<f32>>;

fn item(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * ROOFLINE_WORKGROUP;
}

// Reads 32 bytes and writes 16 an item, as shade_vertices does.
@compute @workgroup_size(ROOFLINE_WORKGROUP)
fn copy_items(@builtin(global_invocation_id) gid: vec3<u32>,
              @builtin(num_workgroups) groups: vec3<u32>) {
    let i = item(gid, groups);
    if (i >= arrayLength(&colors)) {
        return;
    }
    colors[i] = positions[i] + normals[i];
}

// Texels a row of the textures below: VERTEX_TEXTURE_WIDTH in types.wgsl
// (checked in tests/suite/shaders.rs).
const ROOFLINE_TEXTURE_WIDTH: u32 = 4096u;
@group(0) @binding(3) var roofline_positions: texture_2d<f32>;
@group(0) @binding(4) var roofline_normals: texture_2d<f32>;

// copy_items with the inputs read from textures, as the per-vertex kernels read
// them where they read textures (src/gpu/vertex.rs).
@compute @workgroup_size(ROOFLINE_WORKGROUP)
fn copy_texels(@builtin(global_invocation_id) gid: vec3<u32>,
               @builtin(num_workgroups) groups: vec3<u32>) {
    let i = item(gid, groups);
    if (i >= arrayLength(&colors)) {
        return;
    }
    let t = vec2<u32>(i % ROOFLINE_TEXTURE_WIDTH, i / ROOFLINE_TEXTURE_WIDTH);
    colors[i] = textureLoad(roofline_positions, t, 0) + textureLoad(roofline_normals, t, 0);
}

// 4 independent chains (enough to hide fma latency), seeded from the input so
// nothing folds; one 16-byte store an item.
@compute @workgroup_size(ROOFLINE_WORKGROUP)
fn fma_chain(@builtin(global_invocation_id) gid: vec3<u32>,
             @builtin(num_workgroups) groups: vec3<u32>) {
    let i = item(gid, groups);
    if (i >= arrayLength(&colors)) {
        return;
    }
    let m = vec4<f32>(0.9999999);
    let k = positions[0] * 1e-7;
    var a = positions[i % arrayLength(&positions)] * 1e-3;
    var b = a + 0.25;
    var c = a + 0.5;
    var d = a + 0.75;
    for (var s = 0u; s < FMA_STEPS; s += 1u) {
        a = fma(a, m, k);
        b = fma(b, m, k);
        c = fma(c, m, k);
        d = fma(d, m, k);
    }
    colors[i] = a + b + c + d;
}
