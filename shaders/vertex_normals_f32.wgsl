// Normals as vec4<f32> (16 bytes a vertex).
@group(0) @binding(3) var<storage, read> normals: array<vec4<f32>>;

fn vertex_normal(i: u32) -> vec3<f32> {
    return normals[i].xyz;
}
