// Builds every bin's light list (src/cull.rs, mirrored function for function):
// bound what each point and spot light can add over the bin, choose the bin's
// threshold from the ladder, keep the lights above it in ascending order (points
// come first: the lights are packed by kind). One invocation per bin.
// count_lists chooses the thresholds and counts; the host turns the counts into
// offsets; write_lists writes the lists.

const LADDER_RUNGS: u32 = 24u;
const CULL_THREADS: u32 = 64u;

struct CullParams {
    // x: ε, y: 1 / SUM_MARGIN, z: the cosine margin, w: the distance scale (1)
    budget: vec4<f32>,
    // x: first point light, y: first spot light, z: end of the lights, w: bins
    ranges: vec4<u32>,
}

struct BinBounds {
    // w: 1 when no point of the bin has a non-zero normal
    lo: vec4<f32>,
    hi: vec4<f32>,
    // xyz: the normal cone's axis, w: its half angle
    cone: vec4<f32>,
    // x: sin, y: cos of the half angle
    trig: vec4<f32>,
}

struct LightPeaks {
    // rgb: radiance · diffuse
    diffuse: vec4<f32>,
    // rgb: radiance · specular
    specular: vec4<f32>,
}

@group(0) @binding(0) var<uniform> cull: CullParams;
@group(0) @binding(1) var<storage, read> lights: array<LightData>;
@group(0) @binding(2) var<storage, read> peaks: array<LightPeaks>;
@group(0) @binding(3) var<storage, read> bins: array<BinBounds>;
@group(0) @binding(4) var<storage, read_write> bin_lists: array<vec4<u32>>;
@group(0) @binding(5) var<storage, read_write> light_list: array<u32>;

const HALF_PI: f32 = 1.5707963;

// cull::COS_MARGIN: a box is outside a spot's cone only by this much in cosine.
const CONE_COS_MARGIN: f32 = 4e-6;

// Whether a spot's cone misses the box's bounding sphere (cull::cone_misses).
fn cone_misses(light: LightData, b: BinBounds) -> bool {
    let cos_outer = light.cone.x;
    if (cos_outer <= -1.0) {
        return false;
    }
    let center = (b.lo.xyz + b.hi.xyz) * 0.5;
    let radius = length(b.hi.xyz - b.lo.xyz) * 0.5;
    let v = center - light.position.xyz;
    let dist = length(v);
    if (dist <= radius) {
        return false;
    }
    let axis = light.direction.xyz;
    let phi = atan2(length(cross(v, axis)), dot(v, axis));
    let alpha = asin(min(radius / dist, 1.0));
    return cos(max(phi - alpha, 0.0)) < cos_outer - CONE_COS_MARGIN;
}

// A bound on n·l over the bin (cull::normal_cos_bound); the margin covers f32.
fn normal_cos_bound(q: vec3<f32>, b: BinBounds) -> f32 {
    let center = (b.lo.xyz + b.hi.xyz) * 0.5;
    let radius = length(b.hi.xyz - b.lo.xyz) * 0.5;
    let w = q - center;
    let dist = length(w);
    if (dist <= radius || b.cone.w >= HALF_PI || dist == 0.0) {
        return 1.0;
    }
    let sin_s = radius / dist;
    let cos_s = sqrt(max(1.0 - sin_s * sin_s, 0.0));
    let cos_b = b.trig.y * cos_s - b.trig.x * sin_s;
    let sin_b = b.trig.x * cos_s + b.trig.y * sin_s;
    let cos_a = dot(b.cone.xyz, w) / dist;
    let sin_a = length(cross(b.cone.xyz, w)) / dist;
    if (cos_a >= cos_b) {
        return 1.0;
    }
    return min(cos_a * cos_b + sin_a * sin_b + cull.budget.z, 1.0);
}

fn box_bound(light: LightData, pk: LightPeaks, b: BinBounds) -> f32 {
    if (b.lo.w != 0.0) {
        return 0.0;
    }
    if (light.kind.x == LIGHT_SPOT && cone_misses(light, b)) {
        return 0.0;
    }
    let cos_max = normal_cos_bound(light.position.xyz, b);
    if (cos_max <= 0.0) {
        return 0.0;
    }
    let per = pk.diffuse.rgb * cos_max + pk.specular.rgb;
    let peak = max(per.r, max(per.g, per.b));
    let q = light.position.xyz;
    let d = length(max(max(b.lo.xyz - q, q - b.hi.xyz), vec3<f32>(0.0))) * cull.budget.w;
    let k = light.attenuation;
    if (light.kind.z == ATTENUATION_WINDOWED) {
        return peak * window_bound(k, d);
    }
    return peak / (k.x + d * (k.y + d * k.z));
}

// cull::windowed_attenuation_at, evaluated at d shrunk by 2^-16 so that the f32
// result is at least the exact one: near the range 1 - s^4 loses up to a few ulps
// to cancellation, while the shrink raises it by about 4·2^-16·s^4, far more; the
// falloff min(d^-decay, 1/floor) only grows as d shrinks.
fn window_bound(k: vec4<f32>, d_box: f32) -> f32 {
    let d = d_box * (1.0 - 1.0 / 65536.0);
    let s = d * k.x;
    let s2 = s * s;
    var w = clamp(1.0 - s2 * s2, 0.0, 1.0);
    if (k.w == 2.0) {
        w = w * w;
    }
    if (w == 0.0) {
        return 0.0;
    }
    var f: f32;
    if (k.y == 2.0) {
        // Two roundings and a division (2.5 ulp): covered by the shrink, which
        // raises d^-2 by about 2^-15 relatively.
        f = 1.0 / (d * d);
    } else {
        // WGSL's pow is exp2(e·log2 d) within 3 + 2|e·log2 d| ulp; with decay <= 16
        // (the scene's limit) and |log2 d| <= 128 that is below 4200 ulp = 2^-12
        // relatively, inside the 2^-8 raise.
        // pow is undefined at 0: floor d at 1e-30, where d^-decay is >= 1 for
        // every decay in [0, 16] and the min() below takes over.
        f = pow(max(d, 1e-30), -k.y) * (1.0 + 1.0 / 256.0);
    }
    return w * min(f, k.z);
}

fn rung(j: u32) -> f32 {
    return ldexp(cull.budget.x, -i32(j));
}

// The ladder bucket of a bound, or LADDER_RUNGS for none (c <= 0 or c > ε).
fn rung_of(c: f32) -> u32 {
    if (!(c > 0.0) || c > cull.budget.x) {
        return LADDER_RUNGS;
    }
    var j = u32(clamp(floor(log2(cull.budget.x / c)), 0.0, f32(LADDER_RUNGS - 1u)));
    // log2's error (2^-21 absolute near 1, 3 ulps elsewhere) and the division's
    // put j at most one off: step to the exact bucket, without a loop (the loop
    // iterations of an invocation are budgeted on llvmpipe).
    if (j > 0u && c > rung(j)) {
        j -= 1u;
    } else if (j + 1u < LADDER_RUNGS && c <= rung(j + 1u)) {
        j += 1u;
    }
    return j;
}

// box_bound with NaN (from degenerate inputs) as +max, so every pass keeps it.
fn bound_of(i: u32, b: BinBounds) -> f32 {
    let c = box_bound(lights[i], peaks[i], b);
    if ((bitcast<u32>(c) & 0x7fffffffu) > 0x7f800000u) {
        return 3.4028235e38;
    }
    return c;
}

// One invocation per bin, every invocation visiting the lights in the same order:
// the light loads are uniform across the workgroup (a broadcast on llvmpipe,
// where a per-lane index makes each load a loop over the lanes).
fn bin_index(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * CULL_THREADS;
}

@compute @workgroup_size(64)
fn count_lists(@builtin(global_invocation_id) gid: vec3<u32>,
               @builtin(num_workgroups) groups: vec3<u32>) {
    let bin = bin_index(gid, groups);
    if (bin >= cull.ranges.w) {
        return;
    }
    let b = bins[bin];
    // Per rung: the sum of the bounds in it, and how many point and spot lights.
    var sums: array<f32, LADDER_RUNGS>;
    var points: array<u32, LADDER_RUNGS>;
    var spots: array<u32, LADDER_RUNGS>;
    // Lights whose bound is <= 0 (always skipped), and every light, per kind.
    var zero = vec2<u32>(0u);
    let all = vec2<u32>(cull.ranges.y - cull.ranges.x, cull.ranges.z - cull.ranges.y);
    for (var i = cull.ranges.x; i < cull.ranges.z; i += 1u) {
        let c = bound_of(i, b);
        let j = rung_of(c);
        let is_point = i < cull.ranges.y;
        if (j < LADDER_RUNGS) {
            sums[j] += c;
            if (is_point) {
                points[j] += 1u;
            } else {
                spots[j] += 1u;
            }
        } else if (!(c > 0.0)) {
            if (is_point) {
                zero.x += 1u;
            } else {
                zero.y += 1u;
            }
        }
    }
    // From the last rung up, while the skipped bounds fit the budget.
    var below = 0.0;
    var tau = 0.0;
    var skipped = zero;
    for (var k = 0u; k < LADDER_RUNGS; k += 1u) {
        let j = LADDER_RUNGS - 1u - k;
        below += sums[j];
        if (below > cull.budget.x * cull.budget.y) {
            break;
        }
        tau = rung(j);
        skipped += vec2<u32>(points[j], spots[j]);
    }
    let kept = all - skipped;
    bin_lists[bin] = vec4<u32>(0u, kept.x, kept.y, bitcast<u32>(tau));
}

@compute @workgroup_size(64)
fn write_lists(@builtin(global_invocation_id) gid: vec3<u32>,
               @builtin(num_workgroups) groups: vec3<u32>) {
    let bin = bin_index(gid, groups);
    if (bin >= cull.ranges.w) {
        return;
    }
    let b = bins[bin];
    let range = bin_lists[bin];
    let tau = bitcast<f32>(range.w);
    var at = range.x;
    for (var i = cull.ranges.x; i < cull.ranges.z; i += 1u) {
        if (bound_of(i, b) > tau) {
            light_list[at] = i;
            at += 1u;
        }
    }
}

// Per-texel culling's first pass: each 16×16 tile's bounds from the G-buffer, in
// workgroup memory (cull::tile_bins, cull::NormalCone on the cpu). Bindings of
// this entry only.
@group(0) @binding(6) var<storage, read_write> tile_bounds_out: array<BinBounds>;
@group(0) @binding(7) var<storage, read> tile_positions: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> tile_normals: array<vec4<f32>>;
// x: width, y: height of the G-buffer
@group(0) @binding(9) var<uniform> tile_image: vec4<u32>;

var<workgroup> reduce_a: array<vec4<f32>, 256>;
var<workgroup> reduce_b: array<vec4<f32>, 256>;

// Tree reductions over the 256 threads: min of a and max of b, or sums (mode 1).
fn reduce(t: u32, mode: u32) {
    for (var s = 128u; s > 0u; s >>= 1u) {
        if (t < s) {
            if (mode == 0u) {
                reduce_a[t] = min(reduce_a[t], reduce_a[t + s]);
                reduce_b[t] = max(reduce_b[t], reduce_b[t + s]);
            } else {
                reduce_a[t] = reduce_a[t] + reduce_a[t + s];
                reduce_b[t] = max(reduce_b[t], reduce_b[t + s]);
            }
        }
        workgroupBarrier();
    }
}

@compute @workgroup_size(16, 16)
fn tile_bounds(@builtin(global_invocation_id) gid: vec3<u32>,
               @builtin(local_invocation_index) t: u32,
               @builtin(workgroup_id) wg: vec3<u32>,
               @builtin(num_workgroups) groups: vec3<u32>) {
    var p = vec4<f32>(0.0);
    var n = vec3<f32>(0.0);
    if (gid.x < tile_image.x && gid.y < tile_image.y) {
        let i = gid.y * tile_image.x + gid.x;
        p = tile_positions[i];
        n = tile_normals[i].xyz;
    }
    let surface = p.w != 0.0;
    let big = 3.4028235e38;
    reduce_a[t] = select(vec4<f32>(big), vec4<f32>(p.xyz, 0.0), surface);
    reduce_b[t] = select(vec4<f32>(-big), vec4<f32>(p.xyz, 0.0), surface);
    workgroupBarrier();
    reduce(t, 0u);
    let lo = reduce_a[0].xyz;
    let hi = reduce_b[0].xyz;
    workgroupBarrier();
    // A normal whose length squared underflows has a direction the kernel still
    // finds (unit() rescales it) but this pass cannot: it makes the cone whole.
    let len = length(n);
    let has_dir = surface && len > 1e-18;
    let wild = surface && !has_dir && any(n != vec3<f32>(0.0));
    let u = select(vec3<f32>(0.0), n / len, has_dir);
    reduce_a[t] = vec4<f32>(u, select(0.0, 1.0, has_dir));
    reduce_b[t] = vec4<f32>(select(0.0, 1.0, wild), 0.0, 0.0, 0.0);
    workgroupBarrier();
    reduce(t, 1u);
    let sum = reduce_a[0];
    let any_wild = reduce_b[0].x != 0.0;
    workgroupBarrier();
    let sum_len = length(sum.xyz);
    let has_axis = sum_len > 1e-6;
    let axis = select(vec3<f32>(0.0, 1.0, 0.0), sum.xyz / sum_len, has_axis);
    reduce_a[t] = vec4<f32>(select(1.0, dot(u, axis), has_dir));
    reduce_b[t] = vec4<f32>(0.0);
    workgroupBarrier();
    reduce(t, 0u);
    let min_dot = reduce_a[0].x;
    if (t == 0u) {
        // 1e-3 rad: acos near 1 turns the f32 rounding of a dot product (~1e-7)
        // into up to ~5e-4 rad.
        var half = acos(clamp(min_dot, -1.0, 1.0)) + 1e-3;
        if (!has_axis || any_wild) {
            half = 3.1415927;
        }
        let empty = sum.w == 0.0 && !any_wild;
        var b: BinBounds;
        b.lo = vec4<f32>(lo, select(0.0, 1.0, empty));
        b.hi = vec4<f32>(hi, 0.0);
        b.cone = vec4<f32>(axis, half);
        b.trig = vec4<f32>(sin(half), cos(half), 0.0, 0.0);
        tile_bounds_out[wg.x + wg.y * groups.x] = b;
    }
}
