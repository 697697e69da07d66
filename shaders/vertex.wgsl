// Per-vertex (Gouraud) lighting: one invocation per point.

const VERTEX_WORKGROUP: u32 = 64u;

@group(0) @binding(2) var<storage, read> positions: array<vec4<f32>>;
// Binding 3, the normals, and `vertex_normal(i)` come from vertex_normals_f32.wgsl
// or vertex_normals_f16.wgsl.
@group(0) @binding(4) var<storage, read_write> colors: array<vec4<f32>>;

// A 2-D grid of workgroups, so a chunk may exceed 65535 workgroups in x; the bound
// is the output binding's length (one chunk).
fn vertex_index(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * VERTEX_WORKGROUP;
}

// Point i in world space: its position, and its (unnormalized) normal.
struct WorldVertex {
    p: vec3<f32>,
    n: vec3<f32>,
}

fn world_vertex(i: u32) -> WorldVertex {
    var v = WorldVertex(positions[i].xyz, vertex_normal(i));
    if (HAS_MODEL_MATRIX) {
        v.p = model_point(params, v.p);
        v.n = model_normal(params, v.n);
    }
    return v;
}

@compute @workgroup_size(64)
fn shade_vertices(@builtin(global_invocation_id) gid: vec3<u32>,
                  @builtin(num_workgroups) groups: vec3<u32>) {
    let i = vertex_index(gid, groups);
    if (i >= arrayLength(&colors)) {
        return;
    }
    let v = world_vertex(i);
    colors[i] = vec4<f32>(shade_point(v.p, v.n), 1.0);
}
