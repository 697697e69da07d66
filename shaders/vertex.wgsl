// Per-vertex (Gouraud) lighting: one invocation per point.

const VERTEX_WORKGROUP: u32 = 64u;

@group(0) @binding(2) var<storage, read> positions: array<vec4<f32>>;
// Binding 3, the normals, and `vertex_normal(i)` come from vertex_normals_f32.wgsl
// or vertex_normals_f16.wgsl.
@group(0) @binding(4) var<storage, read_write> colors: array<vec4<f32>>;

// A 2-D grid of workgroups, so a chunk may exceed 65535 workgroups in x; the bound
// is the output binding's length (one chunk).
@compute @workgroup_size(64)
fn shade_vertices(@builtin(global_invocation_id) gid: vec3<u32>,
                  @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * VERTEX_WORKGROUP;
    if (i >= arrayLength(&colors)) {
        return;
    }
    var p = positions[i].xyz;
    var n = vertex_normal(i);
    if (HAS_MODEL_MATRIX) {
        p = model_point(params, p);
        n = model_normal(params, n);
    }
    colors[i] = vec4<f32>(shade_point(p, n), 1.0);
}
