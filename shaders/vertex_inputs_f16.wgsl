// Points from storage buffers: positions as vec4<f32>, normals as three f16 and
// a pad (8 bytes a vertex): the fast variant's.
@group(0) @binding(2) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> normals: array<vec2<u32>>;

fn vertex_position(i: u32) -> vec3<f32> {
    return positions[i].xyz;
}

fn vertex_normal(i: u32) -> vec3<f32> {
    let h = normals[i];
    return vec3<f32>(unpack2x16float(h.x), unpack2x16float(h.y).x);
}
