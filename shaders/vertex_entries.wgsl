// The per-vertex entry points, indexed by global_invocation_id (every device).
// vertex_entries_subgroups.wgsl has the same entry points indexed by subgroup.

@compute @workgroup_size(VERTEX_WORKGROUP)
fn shade_vertices(@builtin(global_invocation_id) gid: vec3<u32>,
                  @builtin(num_workgroups) groups: vec3<u32>) {
    shade_one(vertex_index(gid, groups));
}

@compute @workgroup_size(VERTEX_WORKGROUP / 2u)
fn shade_vertices_x2(@builtin(global_invocation_id) gid: vec3<u32>,
                     @builtin(num_workgroups) groups: vec3<u32>) {
    shade_two(2u * invocation_index(gid, groups, VERTEX_WORKGROUP / 2u));
}

@compute @workgroup_size(VERTEX_WORKGROUP / 4u)
fn shade_vertices_x4(@builtin(global_invocation_id) gid: vec3<u32>,
                     @builtin(num_workgroups) groups: vec3<u32>) {
    shade_four(4u * invocation_index(gid, groups, VERTEX_WORKGROUP / 4u));
}
