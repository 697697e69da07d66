// Points from storage buffers: positions and normals as vec4<f32> (16 bytes
// each a vertex).
@group(0) @binding(2) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> normals: array<vec4<f32>>;

fn vertex_position(i: u32) -> vec3<f32> {
    return positions[i].xyz;
}

fn vertex_normal(i: u32) -> vec3<f32> {
    return normals[i].xyz;
}
