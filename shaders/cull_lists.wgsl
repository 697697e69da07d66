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

// Whether a spot's cone misses the box's bounding sphere (COS_MARGIN in z).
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
    return cos(max(phi - alpha, 0.0)) < cos_outer - 4e-6;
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
    return peak / (k.x + d * (k.y + d * k.z));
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
