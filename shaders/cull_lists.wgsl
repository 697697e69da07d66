// Builds every bin's light list (src/cull.rs, mirrored function for function):
// bound what each point and spot light can add over the bin, choose the bin's
// threshold from the ladder, keep the lights above it in ascending order. One
// workgroup per bin; thread t takes the t-th contiguous share of the lights, so
// both passes visit them in the same order and the lists come out sorted.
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

var<workgroup> partial: array<f32, 1536>; // CULL_THREADS * LADDER_RUNGS
var<workgroup> kept: array<vec2<u32>, 64>; // CULL_THREADS
var<workgroup> threshold: f32;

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
    // log2's error may put j one off: step to the exact bucket.
    for (var k = 0u; k < LADDER_RUNGS && j > 0u && c > rung(j); k += 1u) {
        j -= 1u;
    }
    for (var k = 0u; k < LADDER_RUNGS && j + 1u < LADDER_RUNGS && c <= rung(j + 1u); k += 1u) {
        j += 1u;
    }
    return j;
}

// Thread t's share of the point and spot lights: [x, y).
fn share(t: u32) -> vec2<u32> {
    let first = cull.ranges.x;
    let n = cull.ranges.z - first;
    let per = (n + CULL_THREADS - 1u) / CULL_THREADS;
    let start = min(first + t * per, cull.ranges.z);
    return vec2<u32>(start, min(start + per, cull.ranges.z));
}

// Thread t's kept point and spot lights at threshold tau.
fn count_kept(r: vec2<u32>, b: BinBounds, tau: f32) -> vec2<u32> {
    var n = vec2<u32>(0u);
    for (var i = r.x; i < r.y; i += 1u) {
        if (box_bound(lights[i], peaks[i], b) > tau) {
            if (i < cull.ranges.y) {
                n.x += 1u;
            } else {
                n.y += 1u;
            }
        }
    }
    return n;
}

@compute @workgroup_size(64)
fn count_lists(@builtin(workgroup_id) wg: vec3<u32>,
               @builtin(num_workgroups) groups: vec3<u32>,
               @builtin(local_invocation_index) t: u32) {
    let bin = wg.x + wg.y * groups.x;
    if (bin >= cull.ranges.w) {
        return;
    }
    let b = bins[bin];
    let r = share(t);
    var h: array<f32, LADDER_RUNGS>;
    for (var i = r.x; i < r.y; i += 1u) {
        let c = box_bound(lights[i], peaks[i], b);
        let j = rung_of(c);
        if (j < LADDER_RUNGS) {
            h[j] += c;
        }
    }
    for (var j = 0u; j < LADDER_RUNGS; j += 1u) {
        partial[t * LADDER_RUNGS + j] = h[j];
    }
    workgroupBarrier();
    if (t == 0u) {
        // Rung by rung from the last: the skipped sum while it fits the budget.
        var below = 0.0;
        var tau = 0.0;
        for (var k = 0u; k < LADDER_RUNGS; k += 1u) {
            let j = LADDER_RUNGS - 1u - k;
            var column = 0.0;
            for (var u = 0u; u < CULL_THREADS; u += 1u) {
                column += partial[u * LADDER_RUNGS + j];
            }
            below += column;
            if (below > cull.budget.x * cull.budget.y) {
                break;
            }
            tau = rung(j);
        }
        threshold = tau;
    }
    workgroupBarrier();
    let tau = threshold;
    kept[t] = count_kept(r, b, tau);
    workgroupBarrier();
    if (t == 0u) {
        var total = vec2<u32>(0u);
        for (var u = 0u; u < CULL_THREADS; u += 1u) {
            total += kept[u];
        }
        bin_lists[bin] = vec4<u32>(0u, total.x, total.y, bitcast<u32>(tau));
    }
}

@compute @workgroup_size(64)
fn write_lists(@builtin(workgroup_id) wg: vec3<u32>,
               @builtin(num_workgroups) groups: vec3<u32>,
               @builtin(local_invocation_index) t: u32) {
    let bin = wg.x + wg.y * groups.x;
    if (bin >= cull.ranges.w) {
        return;
    }
    let b = bins[bin];
    let range = bin_lists[bin];
    let tau = bitcast<f32>(range.w);
    let r = share(t);
    kept[t] = count_kept(r, b, tau);
    workgroupBarrier();
    var before = vec2<u32>(0u);
    for (var u = 0u; u < t; u += 1u) {
        before += kept[u];
    }
    var at_point = range.x + before.x;
    var at_spot = range.x + range.y + before.y;
    for (var i = r.x; i < r.y; i += 1u) {
        if (box_bound(lights[i], peaks[i], b) > tau) {
            if (i < cull.ranges.y) {
                light_list[at_point] = i;
                at_point += 1u;
            } else {
                light_list[at_spot] = i;
                at_spot += 1u;
            }
        }
    }
}
