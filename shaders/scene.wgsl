// The scene's bindings, shared by every kernel, and the light loops over them.

@group(0) @binding(0) var<uniform> params: SceneParams;
// Packed by kind: counts.x directional, then counts.y point, then counts.z spot.
@group(0) @binding(1) var<storage, read> lights: array<LightData>;
// The first UNIFORM_LIGHT_CAPACITY of the same lights: on lavapipe a uniform load
// with a loop index is a cheap broadcast, a storage load is not.
@group(0) @binding(5) var<uniform> uniform_lights: array<LightData, UNIFORM_LIGHT_CAPACITY>;

fn light_at(i: u32) -> LightData {
    if (UNIFORM_LIGHTS) {
        return uniform_lights[i];
    }
    return lights[i];
}

// The model matrix (HAS_MODEL_MATRIX): an object-space vertex to world space. Per-vertex
// kernels only; G-buffer texels are already in world space.
fn model_point(s: SceneParams, p: vec3<f32>) -> vec3<f32> {
    return s.model_x.xyz * p.x + s.model_y.xyz * p.y + s.model_z.xyz * p.z + s.model_w.xyz;
}

// The normal by the inverse-transpose of the model's upper 3x3 (precomputed).
fn model_normal(s: SceneParams, n: vec3<f32>) -> vec3<f32> {
    return s.normal_x.xyz * n.x + s.normal_y.xyz * n.y + s.normal_z.xyz * n.z;
}

// The running sum's start: emissive + ambient where the scene has them.
fn base_sum(s: SceneParams) -> Sum {
    var color = Sum(vec3<f32>(0.0), vec3<f32>(0.0));
    if (BASE) {
        color.s = s.base.rgb;
    }
    return color;
}

// The lit, gamma-encoded color of point p with (unnormalized) normal n_raw.
fn shade_point(p: vec3<f32>, n_raw: vec3<f32>) -> vec3<f32> {
    let s = params;
    let n = unit(n_raw);
    let v = unit(s.camera.xyz - p);
    var color = base_sum(s);
    light_loops(&color, s, p, n, v);
    return apply_gamma(s, color.s);
}

// Every light of the bound scene into `color`, in packed order. A pass of a
// split loop (vertex_pass.wgsl) binds a window of the lights as its scene and
// carries `color` from the pass before.
fn light_loops(color: ptr<function, Sum>, s: SceneParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    if (SPECIALIZED) {
        // A loop per kind (no per-light branch on kind), bounds fixed at compile time.
        if (HAS_DIRECTIONAL) {
            directional_lights(color, s, n, v);
        }
        if (HAS_POINT) {
            point_lights(color, s, p, n, v);
        }
        if (HAS_SPOT) {
            spot_lights(color, s, p, n, v);
        }
    } else {
        // light_at here too (UNIFORM_LIGHTS is set for the uber kernel as well):
        // from the storage buffer, Mesa 22.3's llvmpipe loads each light lane by
        // lane (docs/measurements.md, "Per-kind costs").
        for (var i = 0u; i < s.modes.z; i += 1u) {
            sum_add(color, light_contribution(s, light_at(i), p, n, v), s.gamma.z);
        }
    }
}

// Up to UNROLLED_LIGHTS lights of a kind, the specialized kernels spell their
// loop out, one call per light with a constant index (`*_unrolled`, from
// unrolled_8.wgsl, unrolled_16.wgsl or unrolled_32.wgsl: `kernel::wgsl::unroll_tier`
// picks the smallest that holds the scene, in jobs large enough for the device).
// The driver's compiler then folds each light's uniform loads and interleaves the
// lights' work; llvmpipe's LLVM does that to a short loop of the fast variant by
// itself, but not to the precise variant's longer body (docs/measurements.md,
// "Light loops spelled out to 8 lights"). The sums are the loop's, in the same order.
// (One function per kind, not one taking the kind: naga keeps a branch on an
// argument in the IR even where every call passes a constant, and
// tests/suite/shaders.rs checks that a scene's unused kinds compile no code.)

// Light k of its kind into `color`; nothing past the kind's count.
fn directional_at(color: ptr<function, Sum>, s: SceneParams, k: u32, n: vec3<f32>, v: vec3<f32>) {
    if (k < N_DIRECTIONAL) {
        sum_add(color, directional_contribution(s, light_at(k), n, v), s.gamma.z);
    }
}

fn point_at(color: ptr<function, Sum>, s: SceneParams, k: u32, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    if (k < N_POINT) {
        sum_add(color, point_contribution(s, light_at(N_DIRECTIONAL + k), p, n, v), s.gamma.z);
    }
}

fn spot_at(color: ptr<function, Sum>, s: SceneParams, k: u32, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    if (k < N_SPOT) {
        let first = N_DIRECTIONAL + N_POINT;
        sum_add(color, spot_contribution(s, light_at(first + k), p, n, v), s.gamma.z);
    }
}

fn directional_lights(color: ptr<function, Sum>, s: SceneParams, n: vec3<f32>, v: vec3<f32>) {
    if (N_DIRECTIONAL <= UNROLLED_LIGHTS) {
        directional_unrolled(color, s, n, v);
        return;
    }
    for (var k = 0u; k < N_DIRECTIONAL; k += 1u) {
        sum_add(color, directional_contribution(s, light_at(k), n, v), s.gamma.z);
    }
}

// Lights `first` to `first` + 7 of the kind; a constant `first` gives each a
// constant index.
fn directional_block(color: ptr<function, Sum>, s: SceneParams, first: u32, n: vec3<f32>, v: vec3<f32>) {
    directional_at(color, s, first, n, v);
    directional_at(color, s, first + 1u, n, v);
    directional_at(color, s, first + 2u, n, v);
    directional_at(color, s, first + 3u, n, v);
    directional_at(color, s, first + 4u, n, v);
    directional_at(color, s, first + 5u, n, v);
    directional_at(color, s, first + 6u, n, v);
    directional_at(color, s, first + 7u, n, v);
}

fn point_lights(color: ptr<function, Sum>, s: SceneParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    if (N_POINT <= UNROLLED_LIGHTS) {
        point_unrolled(color, s, p, n, v);
        return;
    }
    for (var k = 0u; k < N_POINT; k += 1u) {
        sum_add(color, point_contribution(s, light_at(N_DIRECTIONAL + k), p, n, v), s.gamma.z);
    }
}

// Lights `first` to `first` + 7 of the kind; a constant `first` gives each a
// constant index.
fn point_block(color: ptr<function, Sum>, s: SceneParams, first: u32, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    point_at(color, s, first, p, n, v);
    point_at(color, s, first + 1u, p, n, v);
    point_at(color, s, first + 2u, p, n, v);
    point_at(color, s, first + 3u, p, n, v);
    point_at(color, s, first + 4u, p, n, v);
    point_at(color, s, first + 5u, p, n, v);
    point_at(color, s, first + 6u, p, n, v);
    point_at(color, s, first + 7u, p, n, v);
}

fn spot_lights(color: ptr<function, Sum>, s: SceneParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    if (N_SPOT <= UNROLLED_LIGHTS) {
        spot_unrolled(color, s, p, n, v);
        return;
    }
    for (var k = 0u; k < N_SPOT; k += 1u) {
        sum_add(color, spot_contribution(s, light_at(N_DIRECTIONAL + N_POINT + k), p, n, v), s.gamma.z);
    }
}

// Lights `first` to `first` + 7 of the kind; a constant `first` gives each a
// constant index.
fn spot_block(color: ptr<function, Sum>, s: SceneParams, first: u32, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) {
    spot_at(color, s, first, p, n, v);
    spot_at(color, s, first + 1u, p, n, v);
    spot_at(color, s, first + 2u, p, n, v);
    spot_at(color, s, first + 3u, p, n, v);
    spot_at(color, s, first + 4u, p, n, v);
    spot_at(color, s, first + 5u, p, n, v);
    spot_at(color, s, first + 6u, p, n, v);
    spot_at(color, s, first + 7u, p, n, v);
}
