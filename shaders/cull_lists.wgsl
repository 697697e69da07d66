// Builds every bin's light list through the light hierarchy (src/cull/tree.rs
// builds it; src/cull/mod.rs mirrors the bounds function for function): bound
// what each node, point and spot light can add over the bin, search the ladder
// of thresholds for the largest whose cut skips at most ε, and keep the lights
// above it (points and spots in lists of their own, each in leaf order). One
// invocation per bin, one walk of the tree per pass, so that every pass stays
// within a device's loop budget: search_cuts (until every bin has its rung
// and counts, usually once); the host turns the counts into offsets;
// write_lists.

const LADDER_RUNGS: u32 = 24u;
const CULL_THREADS: u32 = 64u;

struct CullParams {
    // x: ε, y: 1 / SUM_MARGIN, z: the cosine margin, w: the distance scale (1)
    budget: vec4<f32>,
    // x: first point light, y: first spot light, z: end of the lights, w: bins
    ranges: vec4<u32>,
    // x: nodes in the hierarchy, y: the loop iterations an invocation may run
    tree: vec4<u32>,
}

// A node of the light hierarchy (kernel::layout::TreeNode), rounded so its
// bound errs high.
struct TreeNode {
    // xyz: the box's low corner; w: the members' summed peak
    lo: vec4<f32>,
    // xyz: the box's high corner; w: the smallest window power, 0 without one
    hi: vec4<f32>,
    // the smallest k0, k1, k2 of the polynomial members; w: 1 with one
    polynomial: vec4<f32>,
    // the smallest 1/range, smallest and largest decay, largest floor
    windowed: vec4<f32>,
    // x, y: the children, or a leaf's lights [x, y) in tree_lights; z: 1 for a leaf
    links: vec4<u32>,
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
@group(0) @binding(10) var<storage, read> tree_nodes: array<TreeNode>;
// Packed light indices in leaf order.
@group(0) @binding(11) var<storage, read> tree_lights: array<u32>;
// Per bin: the search's state (search_cuts), then the write pass's counts in zw.
@group(0) @binding(12) var<storage, read_write> cut_search: array<vec4<u32>>;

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

// The ladder's rung j: ε·2^-j, and 0 at LADDER_RUNGS (skip only what adds 0).
fn threshold(j: u32) -> f32 {
    if (j >= LADDER_RUNGS) {
        return 0.0;
    }
    return ldexp(cull.budget.x, -i32(j));
}

// c with NaN (from degenerate inputs) as +max, so every pass keeps it.
fn finite_or_max(c: f32) -> f32 {
    if ((bitcast<u32>(c) & 0x7fffffffu) > 0x7f800000u) {
        return 0x1.fffffep+127f;
    }
    return c;
}

fn bound_of(i: u32, b: BinBounds) -> f32 {
    return finite_or_max(box_bound(lights[i], peaks[i], b));
}

// A node's bound at a bin (cull::tree, LightTree::node_bound): the members'
// summed peak times the envelope at the distance between the two boxes. The
// envelope is at least every member's attenuation, and n·l, a spot's factor and
// a clamped cosine's power are at most 1, so this is at least the sum of the
// members' box_bound.
fn node_bound(node: TreeNode, b: BinBounds) -> f32 {
    if (b.lo.w != 0.0) {
        return 0.0;
    }
    let gap = max(max(node.lo.xyz - b.hi.xyz, b.lo.xyz - node.hi.xyz), vec3<f32>(0.0));
    let d = length(gap) * cull.budget.w;
    var envelope = 0.0;
    if (node.polynomial.w != 0.0) {
        let k = node.polynomial;
        envelope = 1.0 / (k.x + d * (k.y + d * k.z));
    }
    if (node.hi.w != 0.0) {
        // d^-decay is largest for the largest decay below d = 1, the smallest past it.
        let w = node.windowed;
        let decay = select(w.y, w.z, d < 1.0);
        envelope = max(envelope, window_bound(vec4<f32>(w.x, decay, w.w, node.hi.w), d));
    }
    return finite_or_max(node.lo.w * envelope);
}

// The last rung whose threshold is at least c: j in [-1, LADDER_RUNGS - 1]
// with ε·2^-(j+1) < c ≤ ε·2^-j (-1 above ε; the last rung for anything at or
// below it, 0 included).
fn rung_at(c: f32) -> i32 {
    let last = i32(LADDER_RUNGS) - 1;
    if (!(c > 0.0)) {
        return last;
    }
    if (c > cull.budget.x) {
        return -1;
    }
    var j = i32(clamp(floor(log2(cull.budget.x / c)), 0.0, f32(last)));
    // log2's error (2^-21 absolute near 1, 3 ulps elsewhere) and the division's
    // put j at most one off: step to the exact rung, without a loop (the loop
    // iterations of an invocation are budgeted on llvmpipe).
    if (j > 0 && c > threshold(u32(j))) {
        j -= 1;
    } else if (j < last && c <= threshold(u32(j + 1))) {
        j += 1;
    }
    return j;
}

// Rungs a search walk sums at once.
const RUNG_BLOCK: u32 = 12u;

// What a bin's walk of the hierarchy found.
struct Cut {
    // The skipped bounds' sum at the walk's threshold.
    skipped: f32,
    // Kept point and spot lights.
    kept: vec2<u32>,
    // The walk ran out of its loop budget (or stack) before the cut was whole.
    overflow: bool,
    // Search walks, at each rung lo + k of the block (k < RUNG_BLOCK): the
    // skipped sum, and the point and spot lights kept.
    rungs: array<vec4<f32>, 3>,
    points: array<vec4<u32>, 3>,
    spots: array<vec4<u32>, 3>,
}

// An entry of bound c under a parent of bound p is what the cut skips at rung
// j when c ≤ ε·2^-j < p (the parent, and so every ancestor, is then opened):
// at rungs rung_at(p) + 1 … rung_at(c). Adds c to those of the block from lo.
fn add_to_rungs(out: ptr<function, Cut>, c: f32, p: f32, lo: u32) {
    let first = vec4<i32>(rung_at(p) + 1);
    let last = vec4<i32>(rung_at(c));
    // Written out, not looped: a loop's iterations would count against the budget.
    let j = vec4<i32>(i32(lo)) + vec4<i32>(0, 1, 2, 3);
    let v = vec4<f32>(c);
    let zero = vec4<f32>(0.0);
    (*out).rungs[0] += select(zero, v, (j >= first) & (j <= last));
    (*out).rungs[1] += select(zero, v, (j + 4 >= first) & (j + 4 <= last));
    (*out).rungs[2] += select(zero, v, (j + 8 >= first) & (j + 8 <= last));
}

// A light of bound l is kept at rung j when l > ε·2^-j (its ancestors' bounds
// are at least l): at rungs from rung_at(l) + 1. Counts it at those of the
// block from lo, as a spot or a point light.
fn count_kept(out: ptr<function, Cut>, l: f32, lo: u32, spot: bool) {
    let first = vec4<i32>(rung_at(l) + 1);
    let j = vec4<i32>(i32(lo)) + vec4<i32>(0, 1, 2, 3);
    let one = vec4<u32>(1u);
    let zero = vec4<u32>(0u);
    let k0 = select(zero, one, j >= first);
    let k1 = select(zero, one, j + 4 >= first);
    let k2 = select(zero, one, j + 8 >= first);
    if (spot) {
        (*out).spots[0] += k0;
        (*out).spots[1] += k1;
        (*out).spots[2] += k2;
    } else {
        (*out).points[0] += k0;
        (*out).points[1] += k1;
        (*out).points[2] += k2;
    }
}

// Entries of a walk's stack: a binary tree of depth D needs D + 1
// (LightTree::depth, checked on the host).
const TREE_STACK: u32 = 64u;
// cull::tree::LEAF_LIGHTS: a leaf's lights are iterations of their own.
const LEAF_LIGHTS: u32 = 8u;
// What a walk does besides cutting: count, write the kept lights, or sum the
// skipped bounds and count the kept lights at the rungs of a block.
const WALK_COUNT: u32 = 0u;
const WALK_WRITE: u32 = 1u;
const WALK_SEARCH: u32 = 2u;

// The cut of the light hierarchy at t (as in cull::tree, LightTree::walk): a
// node or light whose bound is at most t is skipped whole; a node above it is
// opened, a light above it kept. Depth first, left child first, so the kept
// lights come in leaf order. A bound is taken as at most its parent's (each is
// the f32 rounding of a bound at least its children's sum): so every walk
// agrees with a search walk's counts at each rung. WALK_WRITE stores the kept
// point lights in light_list[at.x..at.z] and the spots in
// light_list[at.y..at.w]; WALK_SEARCH adds every entry it meets to the rungs
// from `lo` (add_to_rungs, count_kept).
fn walk(b: BinBounds, t: f32, at: vec4<u32>, mode: u32, lo: u32) -> Cut {
    var out: Cut;
    if (cull.tree.x == 0u) {
        return out;
    }
    // Node indices and their parents' bounds (the root's: +inf).
    var stack: array<vec2<u32>, TREE_STACK>;
    stack[0] = vec2<u32>(0u, 0x7f800000u);
    var depth = 1u;
    // This loop's iterations and the leaves' (the device's budget counts both),
    // with room for the search's own loops.
    var steps = 0u;
    loop {
        if (depth == 0u) {
            break;
        }
        if (steps + LEAF_LIGHTS + 2u * RUNG_BLOCK > cull.tree.y) {
            out.overflow = true;
            break;
        }
        steps += 1u;
        depth -= 1u;
        let entry = stack[depth];
        let node = tree_nodes[entry.x];
        let parent = bitcast<f32>(entry.y);
        let c = min(node_bound(node, b), parent);
        if (mode == WALK_SEARCH) {
            add_to_rungs(&out, c, parent, lo);
        }
        if (c <= t) {
            out.skipped += c;
            continue;
        }
        if (node.links.z == 0u) {
            if (depth + 2u > TREE_STACK) {
                out.overflow = true;
                break;
            }
            stack[depth] = vec2<u32>(node.links.y, bitcast<u32>(c));
            stack[depth + 1u] = vec2<u32>(node.links.x, bitcast<u32>(c));
            depth += 2u;
            continue;
        }
        for (var j = node.links.x; j < node.links.y; j += 1u) {
            steps += 1u;
            let i = tree_lights[j];
            let l = min(bound_of(i, b), c);
            let spot = i >= cull.ranges.y;
            if (mode == WALK_SEARCH) {
                add_to_rungs(&out, l, c, lo);
                count_kept(&out, l, lo, spot);
            }
            if (l <= t) {
                out.skipped += l;
            } else if (!spot) {
                if (mode == WALK_WRITE && at.x + out.kept.x < at.z) {
                    light_list[at.x + out.kept.x] = i;
                }
                out.kept.x += 1u;
            } else {
                if (mode == WALK_WRITE && at.y + out.kept.y < at.w) {
                    light_list[at.y + out.kept.y] = i;
                }
                out.kept.y += 1u;
            }
        }
    }
    return out;
}

// One invocation per bin.
fn bin_index(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * CULL_THREADS;
}

// cut_search[bin].z until a bin's rung is found, and then the rung.
const SEARCH_OPEN: u32 = 0xffffffffu;
// bin_lists[bin].y of a bin whose walk cannot fit the loop budget.
const CUT_OVERFLOW: u32 = 0xffffffffu;

// Sets a bin's rung, its counts and τ = the rung's threshold.
fn settle(bin: u32, s: vec4<u32>, rung: u32, kept: vec2<u32>) {
    cut_search[bin] = vec4<u32>(s.xy, rung, 0u);
    bin_lists[bin] = vec4<u32>(0u, kept, bitcast<u32>(threshold(rung)));
}

// One step of each bin's search for the smallest rung j (the largest
// threshold) whose cut skips at most ε / SUM_MARGIN. cut_search[bin]: x, y the
// block of rungs to try (at most RUNG_BLOCK), z SEARCH_OPEN. One walk at the
// block's smallest threshold sums the skipped bounds and counts the kept
// lights at every rung of it; the smallest rung that fits settles the bin
// (its counts and τ to bin_lists), else the next block is tried, and at last
// rung LADDER_RUNGS (t = 0, which always fits). A walk that overflows is
// retried on the block's first half (larger thresholds visit less); a bin
// that overflows on one rung is settled with CUT_OVERFLOW. The host runs this
// until no bin is open (usually once: the first block is 0 … 3).
@compute @workgroup_size(64)
fn search_cuts(@builtin(global_invocation_id) gid: vec3<u32>,
               @builtin(num_workgroups) groups: vec3<u32>) {
    let bin = bin_index(gid, groups);
    if (bin >= cull.ranges.w) {
        return;
    }
    var s = cut_search[bin];
    if (s.z != SEARCH_OPEN) {
        return;
    }
    if (s.x >= LADDER_RUNGS) {
        let r = walk(bins[bin], 0.0, vec4<u32>(0u), WALK_COUNT, 0u);
        settle(bin, s, LADDER_RUNGS, select(r.kept, vec2<u32>(CUT_OVERFLOW, 0u), r.overflow));
        return;
    }
    let r = walk(bins[bin], threshold(s.y), vec4<u32>(0u), WALK_SEARCH, s.x);
    if (r.overflow) {
        if (s.y == s.x) {
            settle(bin, s, s.x, vec2<u32>(CUT_OVERFLOW, 0u));
        } else {
            s.y = s.x + (s.y - s.x) / 2u;
            cut_search[bin] = s;
        }
        return;
    }
    for (var j = s.x; j <= s.y; j += 1u) {
        let k = j - s.x;
        if (r.rungs[k / 4u][k % 4u] <= cull.budget.x * cull.budget.y) {
            settle(bin, s, j, vec2<u32>(r.points[k / 4u][k % 4u], r.spots[k / 4u][k % 4u]));
            return;
        }
    }
    s.x = s.y + 1u;
    s.y = min(s.x + RUNG_BLOCK - 1u, LADDER_RUNGS - 1u);
    cut_search[bin] = s;
}

// The same walk again, writing; its counts go to cut_search[bin].zw for the
// host to check against the count pass's.
@compute @workgroup_size(64)
fn write_lists(@builtin(global_invocation_id) gid: vec3<u32>,
               @builtin(num_workgroups) groups: vec3<u32>) {
    let bin = bin_index(gid, groups);
    if (bin >= cull.ranges.w) {
        return;
    }
    let range = bin_lists[bin];
    let spots = range.x + range.y;
    let at = vec4<u32>(range.x, spots, spots, spots + range.z);
    let r = walk(bins[bin], bitcast<f32>(range.w), at, WALK_WRITE, 0u);
    cut_search[bin] = vec4<u32>(cut_search[bin].xy, r.kept);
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
    let big = 0x1.fffffep+127f;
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
