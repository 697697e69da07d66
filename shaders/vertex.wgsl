// Per-vertex (Gouraud) lighting: one invocation per point.

// Bindings 2 and 3, the positions and normals, and `vertex_position(i)` and
// `vertex_normal(i)` come from vertex_inputs_f32.wgsl, vertex_inputs_f16.wgsl
// (storage buffers) or vertex_inputs_textures.wgsl.
@group(0) @binding(4) var<storage, read_write> colors: array<vec4<f32>>;

// A 2-D grid of workgroups, so a chunk may exceed 65535 workgroups in x; the bound
// is the output binding's length (one chunk). The invocation's index in a grid of
// workgroups of `size` invocations.
fn invocation_index(gid: vec3<u32>, groups: vec3<u32>, size: u32) -> u32 {
    return gid.x + gid.y * groups.x * size;
}

// The first point of the invocation: every entry point's workgroup covers
// VERTEX_WORKGROUP points, whatever it shades an invocation.
fn vertex_index(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return invocation_index(gid, groups, VERTEX_WORKGROUP);
}

// Point i in world space: its position, and its (unnormalized) normal.
struct WorldVertex {
    p: vec3<f32>,
    n: vec3<f32>,
}

fn world_vertex(i: u32) -> WorldVertex {
    var v = WorldVertex(vertex_position(i), vertex_normal(i));
    if (HAS_MODEL_MATRIX) {
        v.p = model_point(params, v.p);
        v.n = model_normal(params, v.n);
    }
    return v;
}

fn shade_index(i: u32) -> vec3<f32> {
    let v = world_vertex(i);
    return shade_point(v.p, v.n);
}

// Every entry shades with a clamped index and guards only its stores, rather
// than returning early past the last point. Mesa 22.3's llvmpipe reads a uniform
// at a constant offset once at a kernel's top level, but lane by lane, with a
// bounds check a lane, inside any branch, an early return's included, so an
// early return would gather every light's and the scene's loads
// (docs/measurements.md, "The index clamped").
// Points past the last are clamped to it: an invocation that starts past it
// stores nothing, and one that starts before it may write it more than once,
// with the same value.

// One point an invocation: point i.
fn shade_one(i: u32) {
    let len = arrayLength(&colors);
    let j = min(i, len - 1u);
    let a = shade_index(j);
    if (i < len) {
        colors[j] = vec4<f32>(a, 1.0);
    }
}

// Two and four points an invocation, from point i, in workgroups of
// VERTEX_WORKGROUP / 2 and / 4 invocations, so every workgroup covers as many
// points: on llvmpipe the points' work is independent and interleaves, and a
// light's uniform loads serve them all (docs/measurements.md, "One point an
// invocation by default"). Entry points of their own, not an override: the
// driver inlines every call before it drops a dead branch, so one entry with all
// three would carry every count's shading into each pipeline's module where
// pruning (kernel/prune.rs) does not run. Every point is loaded and
// shaded before any is stored: a store to `colors` would otherwise keep the next
// point's loads behind it.
fn shade_two(i: u32) {
    let len = arrayLength(&colors);
    let last = len - 1u;
    let h = min(i, last);
    let j = min(i + 1u, last);
    let a = shade_index(h);
    let b = shade_index(j);
    if (i < len) {
        colors[h] = vec4<f32>(a, 1.0);
        colors[j] = vec4<f32>(b, 1.0);
    }
}

fn shade_four(i: u32) {
    let len = arrayLength(&colors);
    let last = len - 1u;
    let h = min(i, last);
    let j = min(i + 1u, last);
    let k = min(i + 2u, last);
    let m = min(i + 3u, last);
    let a = shade_index(h);
    let b = shade_index(j);
    let c = shade_index(k);
    let d = shade_index(m);
    if (i < len) {
        colors[h] = vec4<f32>(a, 1.0);
        colors[j] = vec4<f32>(b, 1.0);
        colors[k] = vec4<f32>(c, 1.0);
        colors[m] = vec4<f32>(d, 1.0);
    }
}
