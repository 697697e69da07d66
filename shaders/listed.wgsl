// Per-vertex lighting over each bin's light list (culling, src/cull/): the
// points sorted into bins of CULL_BIN_POINTS, the lists built by cull_lists.wgsl.
// Mirrored by `cpu::shade_point_listed`.

// Points per bin (cull::Bins::size), set at pipeline creation.
override CULL_BIN_POINTS: u32 = 512u;

@group(0) @binding(2) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> normals: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> colors: array<vec4<f32>>;
// Per bin: x where its list starts in light_list, y point lights, z spot lights
// (points first), w the threshold's bits.
@group(0) @binding(6) var<storage, read> bin_lists: array<vec4<u32>>;
@group(0) @binding(7) var<storage, read> light_list: array<u32>;

// Every directional light, then only the listed point and spot lights: the same
// terms in the same order as shade_point, less the skipped ones.
fn shade_point_listed(p: vec3<f32>, n_raw: vec3<f32>, range: vec4<u32>) -> vec3<f32> {
    let s = params;
    let n = unit(n_raw);
    let v = unit(s.camera.xyz - p);
    var color = base_sum(s);
    if (HAS_DIRECTIONAL) {
        for (var i = 0u; i < N_DIRECTIONAL; i += 1u) {
            sum_add(&color, directional_contribution(s, light_at(i), n, v), s.gamma.z);
        }
    }
    let first_spot = range.x + range.y;
    let end = first_spot + range.z;
    if (HAS_POINT) {
        for (var j = range.x; j < first_spot; j += 1u) {
            sum_add(&color, point_contribution(s, light_at(light_list[j]), p, n, v), s.gamma.z);
        }
    }
    if (HAS_SPOT) {
        for (var j = first_spot; j < end; j += 1u) {
            sum_add(&color, spot_contribution(s, light_at(light_list[j]), p, n, v), s.gamma.z);
        }
    }
    return apply_gamma(s, color.s);
}

@compute @workgroup_size(VERTEX_WORKGROUP)
fn shade_binned(@builtin(global_invocation_id) gid: vec3<u32>,
                @builtin(num_workgroups) groups: vec3<u32>) {
    // Clamped, with only the store guarded (vertex.wgsl's shade_one says why).
    let index = gid.x + gid.y * groups.x * VERTEX_WORKGROUP;
    let len = arrayLength(&colors);
    let i = min(index, len - 1u);
    let range = bin_lists[i / CULL_BIN_POINTS];
    let color = shade_point_listed(positions[i].xyz, normals[i].xyz, range);
    if (index < len) {
        colors[i] = vec4<f32>(color, 1.0);
    }
}

// Per-texel culling: the G-buffer row-major in `positions` and `normals` (w = 0:
// background, left black), one workgroup per TILE_SIDE² tile, each texel shaded
// with its tile's list (`bin_lists` indexed by tile).
const TILE_SIDE: u32 = 16u;

// x: width, y: height of the G-buffer (per-texel only).
@group(0) @binding(8) var<uniform> image: vec4<u32>;

@compute @workgroup_size(16, 16)
fn shade_tiles(@builtin(global_invocation_id) gid: vec3<u32>,
               @builtin(workgroup_id) wg: vec3<u32>,
               @builtin(num_workgroups) groups: vec3<u32>) {
    // Clamped and the store guarded, and the surface test a select where
    // BRANCH_FREE_TEXELS asks for one, as in texel.wgsl.
    let t = min(gid.xy, image.xy - 1u);
    let i = t.y * image.x + t.x;
    let p = positions[i];
    let range = bin_lists[wg.x + wg.y * groups.x];
    var color = vec4<f32>(0.0);
    if (BRANCH_FREE_TEXELS) {
        let shaded = vec4<f32>(shade_point_listed(p.xyz, normals[i].xyz, range), 1.0);
        color = select(color, shaded, p.w != 0.0);
    } else if (p.w != 0.0) {
        color = vec4<f32>(shade_point_listed(p.xyz, normals[i].xyz, range), 1.0);
    }
    if (all(gid.xy < image.xy)) {
        colors[i] = color;
    }
}
