// The per-vertex entry points of vertex_entries.wgsl, indexed by subgroup: the
// workgroup's first invocation plus subgroup_id * subgroup_size +
// subgroup_invocation_id. llvmpipe derives global_invocation_id from a linear
// index with one integer division per lane (its workgroup size is a run-time
// value), which these builtins skip (docs/measurements.md). The index is a bijection only where every
// subgroup is full and the same size, as on llvmpipe (8 or 16 lanes, a divisor of
// every workgroup here); the device tuning (gpu/tuning.rs) uses them there only.

// The invocation's index from subgroup builtins, in a grid of workgroups of
// `size` invocations.
fn subgroup_invocation(wg: vec3<u32>, groups: vec3<u32>, size: u32, sg: u32, lanes: u32, lane: u32) -> u32 {
    return (wg.x + wg.y * groups.x) * size + sg * lanes + lane;
}

@compute @workgroup_size(VERTEX_WORKGROUP)
fn shade_vertices(@builtin(workgroup_id) wg: vec3<u32>,
                  @builtin(num_workgroups) groups: vec3<u32>,
                  @builtin(subgroup_id) sg: u32,
                  @builtin(subgroup_size) lanes: u32,
                  @builtin(subgroup_invocation_id) lane: u32) {
    shade_one(subgroup_invocation(wg, groups, VERTEX_WORKGROUP, sg, lanes, lane));
}

@compute @workgroup_size(VERTEX_WORKGROUP / 2u)
fn shade_vertices_x2(@builtin(workgroup_id) wg: vec3<u32>,
                     @builtin(num_workgroups) groups: vec3<u32>,
                     @builtin(subgroup_id) sg: u32,
                     @builtin(subgroup_size) lanes: u32,
                     @builtin(subgroup_invocation_id) lane: u32) {
    shade_two(2u * subgroup_invocation(wg, groups, VERTEX_WORKGROUP / 2u, sg, lanes, lane));
}

@compute @workgroup_size(VERTEX_WORKGROUP / 4u)
fn shade_vertices_x4(@builtin(workgroup_id) wg: vec3<u32>,
                     @builtin(num_workgroups) groups: vec3<u32>,
                     @builtin(subgroup_id) sg: u32,
                     @builtin(subgroup_size) lanes: u32,
                     @builtin(subgroup_invocation_id) lane: u32) {
    shade_four(4u * subgroup_invocation(wg, groups, VERTEX_WORKGROUP / 4u, sg, lanes, lane));
}
