// Normals as three f16 and a pad (8 bytes a vertex): the fast variant's.
@group(0) @binding(3) var<storage, read> normals: array<vec2<u32>>;

fn vertex_normal(i: u32) -> vec3<f32> {
    let h = normals[i];
    return vec3<f32>(unpack2x16float(h.x), unpack2x16float(h.y).x);
}
