//! Bounded-error light culling for many lights.
//!
//! The lecture's attenuation 1/(k0 + k1·d + k2·d²) never reaches zero, so skipping
//! a light always changes the result. Culling here skips lights only while the sum
//! of upper bounds on what the skipped lights could contribute stays within the
//! user's budget ε (absolute, per channel, in the linear color before the output
//! transfer), so the total error from culling is provably at most ε:
//!
//! 1. Points are sorted along a Morton curve and grouped into bins of
//!    [`BIN_POINTS`] (the order is kept, so outputs come back in input order), each
//!    with a bounding box and a cone holding its unit normals.
//! 2. Over a bin a light adds at most c = attenuation(d_min) · max over channels
//!    of radiance · (diffuse · cos_max + specular), d_min the box's distance to the
//!    light and cos_max a bound on n·l from the angle between the normal cone and
//!    the directions from the box to the light (a power of a clamped cosine and
//!    the spot factor are at most 1; nothing is added where n·l <= 0, so c = 0 when
//!    the bin cannot face the light). A spot light whose cone misses the box's
//!    bounding sphere adds 0 ([`box_bound`]).
//! 3. Per bin, a threshold τ is chosen from a ladder τ_k = ε·2^-k
//!    ([`LADDER_RUNGS`] rungs): the largest τ_k for which the bounds of every light
//!    with c ≤ τ_k sum to at most ε ([`choose_threshold`]); lights with c > τ are
//!    kept. The issue's global rule (each light culled beyond the radius where it
//!    falls to ε/L, L the number of cullable lights, so L skipped lights sum to at
//!    most ε) is always one of the feasible choices up to a factor 2 in τ, so the
//!    per-bin ladder keeps at most the lights that rule keeps at τ = ε/(2L).
//!
//! Directional lights are never culled. [`influence_radius`] solves
//! P · attenuation(r) = τ exactly for r (the radius form of the same test).

use std::time::Duration;

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::input::gbuffer::GBuffer;
use crate::input::points::Points;
use crate::kernel::layout::{ATTENUATION_WINDOWED, LIGHT_SPOT};
use crate::kernel::pack::{ExactLight, PackedScene};
use crate::scene::Scene;

pub mod tree;
pub use tree::LightTree;

/// Points per bin (`CULL_BIN_POINTS` in listed.wgsl, checked by tests/suite/shaders.rs).
/// Measured on the city at 4096 lamps over 1M points, ε = 1e-3 (lavapipe / cpu,
/// frame time): 128: 6.3 lights a point, 1.77 s (lists 1.65 s) on the gpu; 256:
/// 9.8, 0.96 / 0.51 s; 512: 15.7, 0.62 / 0.38 s. List building costs bins ×
/// lights, shading points × list length: 512 balances them here.
pub const BIN_POINTS: usize = 512;
/// Thresholds tried per bin, ε·2^0 … ε·2^-23. With L cullable lights the rung
/// τ ≤ ε/(2L) is always feasible (L bounds of at most τ sum to ≤ ε/2, within the
/// sum margin), so 24 rungs cover up to 4,194,304 lights.
pub const LADDER_RUNGS: usize = 24;
/// The bounds' sum must stay below ε / SUM_MARGIN: covers the rounding of an f32
/// sum of up to 2^16 non-negative terms (relative error ≤ (n − 1)·2^-24 ≤ 2^-8) on
/// the gpu, and of the f32 rounding of each bound there (a few ulps); the cpu sums
/// in f64 and uses the same margin so both choose alike.
pub const SUM_MARGIN: f64 = 1.0 + 1.0 / 64.0;
/// A spot's cone test declares a box outside only when the largest cosine any of
/// its points can have to the axis is below cos(outer) by this much: about 64 f32
/// ulps of 1, more than the f32 error of the kernels' cos_t (a normalized
/// difference and a dot product, a few ulps).
pub const COS_MARGIN: f64 = 4e-6;

/// How to cull.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CullOptions {
    /// The error budget ε, absolute per channel, in linear color units.
    pub epsilon: f64,
    /// 1 in every real use. Tests set it to 1/0.9 to compute each bound as if every
    /// light were that much farther (every radius 10% smaller), and show that the
    /// error check then fails.
    #[doc(hidden)]
    pub distance_scale: f64,
}

impl CullOptions {
    pub fn new(epsilon: f64) -> CullOptions {
        CullOptions {
            epsilon,
            distance_scale: 1.0,
        }
    }
}

/// 1 / (k0 + k1·d + k2·d²) in f64 (+inf where the denominator is 0).
pub fn attenuation_at(k: [f64; 3], d: f64) -> f64 {
    1.0 / (k[0] + d * (k[1] + d * k[2]))
}

/// The windowed form in f64 for the packed constants `k` (`LightData::attenuation`):
/// clamp(1 − (d·k0)⁴, 0, 1)^k3 · min(d^−k1, k2). Non-increasing in d, exactly 0 at
/// and beyond the range, +inf at d = 0 without a floor.
pub fn windowed_attenuation_at(k: [f64; 4], d: f64) -> f64 {
    let s = d * k[0];
    let w = (1.0 - (s * s) * (s * s)).clamp(0.0, 1.0).powi(k[3] as i32);
    if w == 0.0 {
        return 0.0;
    }
    w * d.powf(-k[1]).min(k[2])
}

/// A positioned light's attenuation at distance d, by its model.
pub fn light_attenuation_at(light: &ExactLight, d: f64) -> f64 {
    let k = light.attenuation;
    if light.kind[2] == ATTENUATION_WINDOWED {
        windowed_attenuation_at(k, d)
    } else {
        attenuation_at([k[0], k[1], k[2]], d)
    }
}

/// The distance beyond which a light of peak `peak` and attenuation `k` adds at
/// most `tau`: the positive root of k2·r² + k1·r + (k0 − peak/τ) = 0, computed as
/// 2c / (k1 + sqrt(k1² + 4·k2·c)) with c = peak/τ − k0 (no cancellation: every
/// term is non-negative). 0 when the light never exceeds τ; +inf when it never
/// falls to τ (constant attenuation).
pub fn influence_radius(k: [f64; 3], peak: f64, tau: f64) -> f64 {
    if tau <= 0.0 {
        return f64::INFINITY;
    }
    let c = peak / tau - k[0];
    if c <= 0.0 {
        return 0.0;
    }
    let disc = k[1] * k[1] + 4.0 * k[2] * c;
    let denom = k[1] + disc.sqrt();
    if denom <= 0.0 {
        return f64::INFINITY;
    }
    2.0 * c / denom
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub lo: DVec3,
    pub hi: DVec3,
}

impl Aabb {
    /// The distance from `p` to the nearest point of the box (0 inside).
    pub fn distance(&self, p: DVec3) -> f64 {
        (self.lo - p).max(p - self.hi).max(DVec3::ZERO).length()
    }
}

/// The directions a bin's unit normals lie within: a cone around `axis` of half
/// angle `half` (π: any direction); `empty` when every normal is zero (such
/// points receive no light from point or spot lights).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalCone {
    pub axis: DVec3,
    pub half: f64,
    /// sin and cos of `half`, once per bin.
    pub sin_cos_half: (f64, f64),
    pub empty: bool,
}

impl NormalCone {
    /// The cone of `normals` (unnormalized; zero ones are left out).
    pub fn of(normals: impl Iterator<Item = DVec3> + Clone) -> NormalCone {
        let units = normals.filter_map(|n| n.try_normalize());
        let sum: DVec3 = units.clone().sum();
        let Some(axis) = sum.try_normalize() else {
            let empty = units.clone().next().is_none();
            return NormalCone {
                axis: DVec3::Y,
                half: std::f64::consts::PI,
                sin_cos_half: (0.0, -1.0),
                empty,
            };
        };
        let min_dot = units.map(|n| n.dot(axis)).fold(1.0, f64::min);
        // The margin covers acos's rounding.
        let half = min_dot.clamp(-1.0, 1.0).acos() + 1e-9;
        NormalCone {
            axis,
            half,
            sin_cos_half: half.sin_cos(),
            empty: false,
        }
    }
}

/// A light's peaks per channel: radiance · diffuse and radiance · specular.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peaks {
    pub diffuse: [f64; 3],
    pub specular: [f64; 3],
}

impl Peaks {
    /// The most the light can add to any channel at attenuation 1 (n·l, a power
    /// of a clamped cosine and the spot factor are each at most 1): the peak that
    /// [`influence_radius`] takes.
    pub fn max(&self) -> f64 {
        (0..3)
            .map(|c| self.diffuse[c] + self.specular[c])
            .fold(0.0, f64::max)
    }

    pub fn new(scene: &Scene, specular: bool, light: &ExactLight) -> Peaks {
        let m = &scene.material;
        // ε is judged on exposed radiance, what the transfer receives.
        let exposure = f64::from(scene.exposure_scale());
        let r = |c: usize| light.radiance[c].abs() * exposure;
        Peaks {
            diffuse: std::array::from_fn(|c| r(c) * f64::from(m.diffuse[c]).abs()),
            specular: std::array::from_fn(|c| {
                if specular {
                    r(c) * f64::from(m.specular[c]).abs()
                } else {
                    0.0
                }
            }),
        }
    }
}

/// An upper bound on what `light` adds to any channel at any point of bin box `b`
/// whose normals lie in `normals`: attenuation at the box's nearest point, times
/// the largest diffuse·cos + specular, where cos bounds n·l from the angle between
/// the normal cone and the cone of directions from the box to the light; 0 where
/// n·l <= 0 throughout (the model adds nothing there) or a spot's cone misses the
/// box. `distance_scale`: see [`CullOptions`].
pub fn box_bound(
    light: &ExactLight,
    peaks: &Peaks,
    b: &Aabb,
    normals: &NormalCone,
    distance_scale: f64,
) -> f64 {
    if normals.empty || (light.kind[0] == LIGHT_SPOT && cone_misses(light, b)) {
        return 0.0;
    }
    let cos_max = normal_cos_bound(light.position, b, normals);
    if cos_max <= 0.0 {
        return 0.0;
    }
    let peak = (0..3)
        .map(|c| peaks.diffuse[c] * cos_max + peaks.specular[c])
        .fold(0.0, f64::max);
    peak * light_attenuation_at(light, b.distance(light.position) * distance_scale)
}

/// An upper bound on n·l for n in the normal cone and l any direction from a
/// point of the box to `q`: cos(max(0, A − B)), A the angle from the cone's axis
/// to q seen from the box's center, B the cone's half angle plus the box's angular
/// radius seen from q (so every n and l are at least A − B apart). Angle sums by
/// their sines and cosines (no trigonometric calls: this runs for every light and
/// bin); 1 where B reaches π/2 or q is inside the box's sphere; <= 0 where no
/// point of the box can face q.
fn normal_cos_bound(q: DVec3, b: &Aabb, normals: &NormalCone) -> f64 {
    let center = (b.lo + b.hi) * 0.5;
    let radius = (b.hi - b.lo).length() * 0.5;
    let w = q - center;
    let dist = w.length();
    if dist <= radius || normals.half >= std::f64::consts::FRAC_PI_2 || dist == 0.0 {
        return 1.0;
    }
    let (sin_h, cos_h) = normals.sin_cos_half;
    let sin_s = radius / dist;
    let cos_s = (1.0 - sin_s * sin_s).max(0.0).sqrt();
    // B = half + spread, both in [0, π/2).
    let cos_b = cos_h * cos_s - sin_h * sin_s;
    let sin_b = sin_h * cos_s + cos_h * sin_s;
    let cos_a = normals.axis.dot(w) / dist;
    let sin_a = normals.axis.cross(w).length() / dist;
    if cos_a >= cos_b {
        return 1.0;
    }
    // cos(A − B), with a margin for the rounding of these few operations.
    (cos_a * cos_b + sin_a * sin_b + 1e-12).min(1.0)
}

/// Whether a spot's cone misses the box's bounding sphere: the smallest angle from
/// the axis to any point of the sphere (seen from the apex) is beyond the outer
/// angle, with `COS_MARGIN` to spare.
fn cone_misses(light: &ExactLight, b: &Aabb) -> bool {
    let cos_outer = light.cone[0];
    if cos_outer <= -1.0 {
        return false;
    }
    let center = (b.lo + b.hi) * 0.5;
    let radius = (b.hi - b.lo).length() * 0.5;
    let v = center - light.position;
    let dist = v.length();
    if dist <= radius {
        return false;
    }
    let axis = light.direction;
    let phi = v.cross(axis).length().atan2(v.dot(axis));
    let alpha = (radius / dist).asin();
    let nearest = (phi - alpha).max(0.0);
    nearest.cos() < cos_outer - COS_MARGIN
}

/// The largest rung ε·2^-k of the ladder at which the bounds at or below it sum
/// to at most ε / SUM_MARGIN; 0 (only lights that cannot contribute are skipped)
/// when no rung qualifies.
pub fn choose_threshold(bounds: impl Iterator<Item = f64>, epsilon: f64) -> f64 {
    if epsilon <= 0.0 {
        return 0.0;
    }
    // sums[j]: the bounds in (ε·2^-(j+1), ε·2^-j]; the last rung takes every
    // bound in (0, ε·2^-(RUNGS-1)].
    let mut sums = [0.0f64; LADDER_RUNGS];
    for c in bounds {
        if let Some(j) = rung_of(c, epsilon) {
            sums[j] += c;
        }
    }
    let mut below = 0.0;
    let mut best = 0.0;
    for j in (0..LADDER_RUNGS).rev() {
        below += sums[j];
        if below * SUM_MARGIN <= epsilon {
            best = rung(epsilon, j);
        } else {
            break;
        }
    }
    best
}

fn rung(epsilon: f64, k: usize) -> f64 {
    epsilon * (-(k as f64)).exp2()
}

/// The ladder bucket of a bound c: j with ε·2^-(j+1) < c ≤ ε·2^-j (clamped to the
/// last rung); `None` for c ≤ 0 or c > ε.
fn rung_of(c: f64, epsilon: f64) -> Option<usize> {
    if c.is_nan() || c <= 0.0 || c > epsilon {
        return None;
    }
    // floor(log2(ε / c)) from the quotient's exponent bits (no log2 per bound),
    // then corrected where the division rounded across a rung.
    let q = epsilon / c;
    let e = ((q.to_bits() >> 52) & 0x7ff) as i64 - 1023;
    let mut j = e.clamp(0, LADDER_RUNGS as i64 - 1) as usize;
    while j > 0 && c > rung(epsilon, j) {
        j -= 1;
    }
    while j + 1 < LADDER_RUNGS && c <= rung(epsilon, j + 1) {
        j += 1;
    }
    Some(j)
}

/// Points grouped into spatially coherent bins: runs of `BIN_POINTS` along a
/// Morton curve ([`bin_points`], per vertex), or the surface texels of 16×16
/// G-buffer tiles ([`tile_bins`], per texel).
#[derive(Debug, Clone, PartialEq)]
pub struct Bins {
    /// `order[k]`: the input index of the k-th point in bin order.
    pub order: Vec<u32>,
    /// Bin b holds `order[starts[b]..starts[b + 1]]`.
    pub starts: Vec<u32>,
    /// One box per bin, over its points' positions.
    pub boxes: Vec<Aabb>,
    /// One normal cone per bin.
    pub normals: Vec<NormalCone>,
    /// Points per bin of a Morton binning ([`bin_points_sized`]); 0 for tiles.
    pub size: usize,
}

impl Bins {
    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }

    /// The input indices of bin `b`'s points.
    pub fn members(&self, b: usize) -> &[u32] {
        &self.order[self.starts[b] as usize..self.starts[b + 1] as usize]
    }

    /// Whether every bin but the last holds exactly [`Bins::size`] points (what
    /// the gpu's per-vertex kernel assumes).
    pub fn uniform(&self) -> bool {
        self.size > 0
            && self
                .starts
                .iter()
                .enumerate()
                .all(|(b, &s)| s as usize == (b * self.size).min(self.order.len()))
    }

    /// Bins over the points of `order` split at `starts`, with their bounds.
    fn new(points: &Points, order: Vec<u32>, starts: Vec<u32>) -> Bins {
        let ranges: Vec<(usize, usize)> = starts
            .windows(2)
            .map(|w| (w[0] as usize, w[1] as usize))
            .collect();
        let dv = |p: [f32; 4]| DVec3::new(p[0].into(), p[1].into(), p[2].into());
        let (boxes, normals) = ranges
            .par_iter()
            .map(|&(a, b)| {
                let bin = &order[a..b];
                let mut bx = Aabb {
                    lo: DVec3::splat(f64::INFINITY),
                    hi: DVec3::splat(f64::NEG_INFINITY),
                };
                for &i in bin {
                    let p = dv(points.positions[i as usize]);
                    bx.lo = bx.lo.min(p);
                    bx.hi = bx.hi.max(p);
                }
                let cone = NormalCone::of(bin.iter().map(|&i| dv(points.normals[i as usize])));
                (bx, cone)
            })
            .unzip();
        Bins {
            order,
            starts,
            boxes,
            normals,
            size: 0,
        }
    }
}

/// Spreads the low 10 bits of x to every third bit.
fn spread3(x: u32) -> u32 {
    let mut x = x & 0x3ff;
    x = (x | (x << 16)) & 0x0300_00ff;
    x = (x | (x << 8)) & 0x0300_f00f;
    x = (x | (x << 4)) & 0x030c_30c3;
    (x | (x << 2)) & 0x0924_9249
}

/// Sorts `points` along a 30-bit Morton curve over their bounding cube (ties by
/// index, so the order is deterministic) and bins them `BIN_POINTS` at a time.
pub fn bin_points(points: &Points) -> Bins {
    bin_points_sized(points, BIN_POINTS)
}

/// As [`bin_points`], `size` points a bin (at least 1). Smaller bins keep
/// shorter lists, and cost more bins to list: with the light hierarchy a bin's
/// list costs about its kept lights, so small bins pay where lamps are local.
pub fn bin_points_sized(points: &Points, size: usize) -> Bins {
    let size = size.max(1);
    let n = points.len();
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for p in &points.positions {
        let p = Vec3::new(p[0], p[1], p[2]);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    // One scale for every axis (a cube around the points): scaling each axis to
    // its own extent would stretch a thin one (a nearly flat ground) to 10 bits,
    // and the curve would group points by height before position — bins 20× too
    // large on the city's rippled ground (measured: 112 against 5.6 lights a point).
    let extent = (hi - lo).max_element().max(f32::MIN_POSITIVE);
    let scale = Vec3::splat(1023.0 / extent);
    let mut keyed: Vec<(u32, u32)> = points
        .positions
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let q = ((Vec3::new(p[0], p[1], p[2]) - lo) * scale)
                .clamp(Vec3::ZERO, Vec3::splat(1023.0))
                .as_uvec3();
            let code = spread3(q.x) | spread3(q.y) << 1 | spread3(q.z) << 2;
            (code, i as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    let order: Vec<u32> = keyed.into_iter().map(|(_, i)| i).collect();
    let starts: Vec<u32> = (0..n.div_ceil(size))
        .map(|b| (b * size) as u32)
        .chain(std::iter::once(n as u32))
        .collect();
    Bins {
        size,
        ..Bins::new(points, order, starts)
    }
}

/// Side of a per-texel culling tile, in texels.
pub const TILE_SIDE: u32 = 16;

/// One bin per `TILE_SIDE`² tile of a G-buffer (row-major), holding its surface
/// texels. Indices are into `gbuffer_points(g)`.
pub fn tile_bins(g: &GBuffer) -> (Points, Bins) {
    let (points, texels) = gbuffer_points(g);
    // The k-th surface texel's index in `points`, by texel.
    let mut slot = vec![u32::MAX; g.positions.len()];
    for (k, &t) in texels.iter().enumerate() {
        slot[t as usize] = k as u32;
    }
    let mut order = Vec::with_capacity(points.len());
    let mut starts = vec![0u32];
    for ty in (0..g.height).step_by(TILE_SIDE as usize) {
        for tx in (0..g.width).step_by(TILE_SIDE as usize) {
            for y in ty..(ty + TILE_SIDE).min(g.height) {
                for x in tx..(tx + TILE_SIDE).min(g.width) {
                    let s = slot[(y * g.width + x) as usize];
                    if s != u32::MAX {
                        order.push(s);
                    }
                }
            }
            // Every tile is a bin (an empty one for background only), so bin b is
            // tile b in row-major order, as on the gpu.
            starts.push(order.len() as u32);
        }
    }
    let bins = Bins::new(&points, order, starts);
    (points, bins)
}

/// The G-buffer's surface texels as points, and each one's texel index.
pub fn gbuffer_points(g: &GBuffer) -> (Points, Vec<u32>) {
    let mut points = Points::default();
    let mut texels = Vec::new();
    for (i, (p, n)) in g.positions.iter().zip(&g.normals).enumerate() {
        if p[3] != 0.0 {
            points.push([p[0], p[1], p[2]], [n[0], n[1], n[2]]);
            texels.push(i as u32);
        }
    }
    (points, texels)
}

/// Every bin's kept lights.
#[derive(Debug, Clone, PartialEq)]
pub struct LightLists {
    /// Per bin: the threshold τ its list was cut at.
    pub thresholds: Vec<f64>,
    /// Per bin: where its list starts in `lights`, and how many point and spot
    /// lights it holds (points first).
    pub ranges: Vec<ListRange>,
    /// Ascending light indices (into `PackedScene::lights`) per bin, concatenated.
    pub lights: Vec<u32>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ListRange {
    pub offset: u32,
    pub points: u32,
    pub spots: u32,
}

impl LightLists {
    /// Bin `b`'s list and how many of its entries are point lights.
    pub fn list(&self, b: usize) -> (&[u32], usize) {
        let r = self.ranges[b];
        let start = r.offset as usize;
        let end = start + (r.points + r.spots) as usize;
        (&self.lights[start..end], r.points as usize)
    }
}

/// The per-light constants culling needs, once per scene.
#[derive(Debug, Clone)]
pub struct CullScene {
    pub packed: PackedScene,
    /// Per packed light: its per-channel peaks.
    pub channel_peaks: Vec<Peaks>,
    /// Index of the first point light in `packed.lights`.
    pub first_point: usize,
    /// The light hierarchy, built on first use (the cpu's list building).
    tree: std::sync::OnceLock<LightTree>,
}

impl CullScene {
    pub fn new(scene: &Scene) -> CullScene {
        let packed = PackedScene::new(scene);
        let specular = packed.features.specular;
        let channel_peaks = packed
            .exact_lights
            .iter()
            .map(|l| Peaks::new(scene, specular, l))
            .collect();
        let first_point = packed.params.counts[0] as usize;
        CullScene {
            packed,
            channel_peaks,
            first_point,
            tree: std::sync::OnceLock::new(),
        }
    }

    /// The hierarchy over the cullable lights, built once.
    pub fn tree(&self) -> &LightTree {
        self.tree.get_or_init(|| LightTree::new(self))
    }

    /// Point and spot lights: the ones culling may skip.
    pub fn cullable(&self) -> usize {
        self.packed.lights.len() - self.first_point
    }

    /// Every cullable light's bound over bin `b` of `bins`.
    pub fn bounds(&self, bins: &Bins, b: usize, options: &CullOptions) -> Vec<f64> {
        (self.first_point..self.packed.lights.len())
            .map(|i| {
                box_bound(
                    &self.packed.exact_lights[i],
                    &self.channel_peaks[i],
                    &bins.boxes[b],
                    &bins.normals[b],
                    options.distance_scale,
                )
            })
            .collect()
    }
}

/// Builds every bin's list on the cpu (bounds in f64) through the light
/// hierarchy ([`tree`]): time about O(kept + log L) per bin.
pub fn build_lists(scene: &CullScene, bins: &Bins, options: &CullOptions) -> LightLists {
    let tree = scene.tree();
    let per_bin: Vec<(f64, Vec<u32>)> = (0..bins.len())
        .into_par_iter()
        .map(|b| {
            let (kept, tau, _) = tree.list(scene, &bins.boxes[b], &bins.normals[b], options);
            (tau, kept)
        })
        .collect();
    assemble(scene, per_bin)
}

/// Builds every bin's list by bounding every light at every bin and choosing
/// the threshold from the ladder ([`choose_threshold`]): time O(L) per bin.
/// The hierarchy's yardstick.
pub fn build_lists_flat(scene: &CullScene, bins: &Bins, options: &CullOptions) -> LightLists {
    let per_bin: Vec<(f64, Vec<u32>)> = (0..bins.len())
        .into_par_iter()
        .map(|b| {
            let bounds = scene.bounds(bins, b, options);
            let tau = choose_threshold(bounds.iter().copied(), options.epsilon);
            let kept: Vec<u32> = bounds
                .iter()
                .enumerate()
                .filter(|&(_, &c)| c > tau || c.is_nan())
                .map(|(k, _)| (scene.first_point + k) as u32)
                .collect();
            (tau, kept)
        })
        .collect();
    assemble(scene, per_bin)
}

/// Per-bin thresholds and ascending kept lists into one [`LightLists`].
fn assemble(scene: &CullScene, per_bin: Vec<(f64, Vec<u32>)>) -> LightLists {
    let first_spot = scene.first_point + scene.packed.params.counts[1] as usize;
    let per_bin = per_bin.into_iter().map(|(tau, kept)| {
        let points = kept.iter().filter(|&&i| (i as usize) < first_spot).count() as u32;
        (tau, kept, points)
    });
    let mut lists = LightLists {
        thresholds: Vec::new(),
        ranges: Vec::new(),
        lights: Vec::new(),
    };
    for (tau, kept, points) in per_bin {
        lists.thresholds.push(tau);
        lists.ranges.push(ListRange {
            offset: lists.lights.len() as u32,
            points,
            spots: kept.len() as u32 - points,
        });
        lists.lights.extend(kept);
    }
    lists
}

/// Bins [`epsilon_floor`] looks at, spread evenly over the bins.
pub const FLOOR_BINS: usize = 64;

/// The smallest ε at which every one of up to [`FLOOR_BINS`] bins (spread evenly)
/// could leave out at least half of its cullable lights: the largest, over those
/// bins, of the sum of the smaller half of its lights' bounds, times
/// [`SUM_MARGIN`]. Lights whose bound is 0 (beyond a window, facing away) count
/// as left out for free. With never-zero tails (the lecture's polynomial) the far
/// lights' sum is this floor: below it culling keeps most lights wherever it
/// looks. Bounds are computed flat, so this costs FLOOR_BINS × lights.
pub fn epsilon_floor(scene: &CullScene, bins: &Bins) -> f64 {
    let cullable = scene.cullable();
    if cullable == 0 || bins.is_empty() {
        return 0.0;
    }
    let step = bins.len().div_ceil(FLOOR_BINS).max(1);
    let options = CullOptions::new(0.0);
    (0..bins.len())
        .step_by(step)
        .collect::<Vec<_>>()
        .par_iter()
        .map(|&b| {
            let mut bounds = scene.bounds(bins, b, &options);
            bounds.sort_by(f64::total_cmp);
            bounds[..cullable / 2].iter().sum::<f64>() * SUM_MARGIN
        })
        .reduce(|| 0.0, f64::max)
}

/// What a culled evaluation did and how long each step took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CullStats {
    pub bins: usize,
    /// Mean point and spot lights evaluated per point (the brute force: all).
    pub mean_list: f64,
    pub binning: Duration,
    pub lists: Duration,
    pub shading: Duration,
}

/// The colors of a culled cpu evaluation (input order) and its statistics.
#[derive(Debug, Clone)]
pub struct Culled {
    pub colors: Vec<[f32; 3]>,
    pub stats: CullStats,
}

/// The mean list length a point sees (bins weighted by their points).
pub fn mean_per_point(bins: &Bins, lists: &LightLists) -> f64 {
    if bins.order.is_empty() {
        return 0.0;
    }
    let total: f64 = (0..bins.len())
        .map(|b| bins.members(b).len() as f64 * lists.list(b).0.len() as f64)
        .sum();
    total / bins.order.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_epsilon_floor_is_the_smaller_half_of_the_bounds() {
        // Eight equal lamps straight above one point: their bounds are equal, so
        // the smaller half sums to four of them, times the margin.
        let lamps: Vec<String> = (0..8)
            .map(|_| r#"{"kind": "point", "position": [0, 1, 0], "attenuation": {"constant": 1, "linear": 0, "quadratic": 0}}"#.to_string())
            .collect();
        let scene =
            Scene::from_json(&format!(r#"{{"lights": [{}]}}"#, lamps.join(",")), "s").unwrap();
        let mut points = Points::default();
        points.push([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let cs = CullScene::new(&scene);
        let bins = bin_points(&points);
        let one = cs.bounds(&bins, 0, &CullOptions::new(0.0))[0];
        assert!(one > 0.0);
        assert_eq!(epsilon_floor(&cs, &bins), 4.0 * one * SUM_MARGIN);
    }

    #[test]
    fn windowed_attenuation_ends_at_the_range() {
        // Filament's form with range 4: k = (1/4, 2, 1e4, 2).
        let k = [0.25, 2.0, 1e4, 2.0];
        assert_eq!(windowed_attenuation_at(k, 4.0), 0.0);
        assert_eq!(windowed_attenuation_at(k, 5.0), 0.0);
        // d = 2: (1 − (1/2)⁴)² / 4 = (15/16)² / 4.
        assert!((windowed_attenuation_at(k, 2.0) - (15.0f64 / 16.0).powi(2) / 4.0).abs() < 1e-15);
        // The near-field floor: 1e4 below 1 cm.
        assert_eq!(
            windowed_attenuation_at(k, 1e-3),
            (1.0 - (2.5e-4f64).powi(4)).powi(2) * 1e4
        );
        let mut last = f64::INFINITY;
        for i in 0..1000 {
            let a = windowed_attenuation_at(k, f64::from(i) * 0.005);
            assert!(a <= last, "not monotone at {i}");
            last = a;
        }
    }

    #[test]
    fn influence_radius_solves_the_polynomial() {
        for k in [
            [1.0, 0.1, 0.01],
            [1.0, 0.0, 1e4],
            [0.0, 1.0, 0.0],
            [2.0, 3.0, 0.5],
        ] {
            let r = influence_radius(k, 1.0, 1e-6);
            let f = attenuation_at(k, r);
            assert!(
                (f - 1e-6).abs() <= 1e-12 * 1e-6 * 1e3,
                "{k:?}: f({r}) = {f}"
            );
        }
        assert_eq!(influence_radius([1.0, 0.0, 1.0], 0.5, 1.0), 0.0);
        assert_eq!(influence_radius([1.0, 0.0, 0.0], 2.0, 1.0), f64::INFINITY);
    }

    #[test]
    fn the_ladder_keeps_the_skipped_sum_within_epsilon() {
        let eps = 1e-3;
        // 1000 bounds of 2e-6 sum to 2e-3 > ε: the rung below 2e-6 is chosen.
        let tau = choose_threshold(std::iter::repeat_n(2e-6, 1000), eps);
        assert!(tau < 2e-6 && tau > 0.0, "{tau}");
        // 100 bounds of 2e-6 sum to 2e-4 <= ε: all are skipped, at the top rung.
        assert_eq!(choose_threshold(std::iter::repeat_n(2e-6, 100), eps), eps);
        // A bound above ε is never skipped, and nothing else fits under it here.
        let tau = choose_threshold([2e-3, 9e-4, 9e-4].into_iter(), eps);
        assert!(tau < 9e-4, "{tau}");
    }

    #[test]
    fn rungs_are_exact_at_their_boundaries() {
        let eps = 1e-3;
        for k in 0..LADDER_RUNGS {
            let t = rung(eps, k);
            assert_eq!(rung_of(t, eps), Some(k));
            if k > 0 {
                assert_eq!(rung_of(t * (1.0 + 1e-12), eps), Some(k - 1));
            }
        }
        assert_eq!(rung_of(0.0, eps), None);
        assert_eq!(rung_of(2e-3, eps), None);
    }

    #[test]
    fn morton_bins_keep_every_point_once() {
        let points = crate::input::builtin::torus(1000);
        let bins = bin_points(&points);
        let mut seen = bins.order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..1000u32).collect::<Vec<_>>());
        assert_eq!(bins.len(), 1000usize.div_ceil(BIN_POINTS));
        assert!(bins.uniform());
        for b in 0..bins.len() {
            for &i in bins.members(b) {
                let p = points.positions[i as usize];
                let p = DVec3::new(p[0].into(), p[1].into(), p[2].into());
                assert_eq!(bins.boxes[b].distance(p), 0.0);
            }
        }
    }
}
