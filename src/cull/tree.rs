//! A light hierarchy for list building in time sublinear in the lights.
//!
//! A bounding-volume hierarchy over the cullable lights' positions, built once per
//! scene. Each node bounds its whole subtree at a bin: the sum of its members'
//! peaks times an attenuation envelope (at least every member's attenuation)
//! at the distance between the bin's box and the node's box. n·l, a spot's
//! factor and a power of a clamped cosine are each at most 1, so the node bound
//! is at least the sum of its members' [`box_bound`]s.
//!
//! Per bin, the lights are found as Lightcuts finds a cut: a frontier of nodes
//! and lights, largest bound first, is opened until the bounds left in it sum
//! to at most ε / [`SUM_MARGIN`]. Every light popped is kept; everything still in
//! the frontier is skipped, and each skipped light adds at most the bound of the
//! frontier entry holding it, itself at most the bin's threshold τ (the largest
//! bound left). So the guarantee is the flat lists': the skipped lights' bounds
//! sum to at most ε per channel, and every light left out adds at most τ.
//! Bounds only shrink going down the tree, so lights come out in non-increasing
//! bound order and a bin visits about O(kept + log L) entries, not L.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::DVec3;

use super::{box_bound, Aabb, CullOptions, CullScene, NormalCone, SUM_MARGIN};
use crate::kernel::layout::{TreeNode, ATTENUATION_WINDOWED};

/// Lights per leaf: a popped leaf bounds each of its lights on its own.
pub const LEAF_LIGHTS: usize = 8;

/// The most any member of a node attenuates at distance d: polynomial members
/// by the smallest coefficients, windowed members by the largest window, the
/// larger of the decays' powers and the largest floor.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Envelope {
    /// Smallest k0, k1, k2 of the polynomial members; `None` without one.
    polynomial: Option<[f64; 3]>,
    /// Smallest 1/range, smallest and largest decay, largest floor factor,
    /// smallest window power; `None` without a windowed member.
    windowed: Option<[f64; 5]>,
}

impl Envelope {
    fn of(light: &crate::kernel::pack::ExactLight) -> Envelope {
        let k = light.attenuation;
        if light.kind[2] == ATTENUATION_WINDOWED {
            Envelope {
                polynomial: None,
                windowed: Some([k[0], k[1], k[1], k[2], k[3]]),
            }
        } else {
            Envelope {
                polynomial: Some([k[0], k[1], k[2]]),
                windowed: None,
            }
        }
    }

    fn join(a: Envelope, b: Envelope) -> Envelope {
        let min3 = |x: [f64; 3], y: [f64; 3]| std::array::from_fn(|i| x[i].min(y[i]));
        let window = |x: [f64; 5], y: [f64; 5]| {
            [
                x[0].min(y[0]),
                x[1].min(y[1]),
                x[2].max(y[2]),
                x[3].max(y[3]),
                x[4].min(y[4]),
            ]
        };
        Envelope {
            polynomial: match (a.polynomial, b.polynomial) {
                (Some(x), Some(y)) => Some(min3(x, y)),
                (x, y) => x.or(y),
            },
            windowed: match (a.windowed, b.windowed) {
                (Some(x), Some(y)) => Some(window(x, y)),
                (x, y) => x.or(y),
            },
        }
    }

    /// At least every member's attenuation at distance `d`.
    fn at(&self, d: f64) -> f64 {
        let poly = self.polynomial.map_or(0.0, |k| super::attenuation_at(k, d));
        let windowed = self
            .windowed
            .map_or(0.0, |[inv_range, d_lo, d_hi, floor, power]| {
                let s = d * inv_range;
                let w = (1.0 - (s * s) * (s * s)).clamp(0.0, 1.0).powi(power as i32);
                if w == 0.0 {
                    return 0.0;
                }
                w * d.powf(-d_lo).max(d.powf(-d_hi)).min(floor)
            });
        poly.max(windowed)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    bounds: Aabb,
    /// Σ of the members' [`super::Peaks::max`].
    peak: f64,
    envelope: Envelope,
    /// Children `[left, right]`, or for a leaf `[start, end)` in `LightTree::lights`.
    links: [u32; 2],
    leaf: bool,
}

impl Node {
    fn gpu(&self) -> TreeNode {
        let corner =
            |v: DVec3, w: f32, round: fn(f64) -> f32| [round(v.x), round(v.y), round(v.z), w];
        let poly = self.envelope.polynomial;
        let window = self.envelope.windowed;
        let [k0, k1, k2] = poly.unwrap_or([0.0; 3]).map(down);
        let [inv_range, d_lo, d_hi, floor, power] = window.unwrap_or([0.0; 5]);
        TreeNode {
            lo: corner(self.bounds.lo, up(self.peak), down),
            hi: corner(
                self.bounds.hi,
                if window.is_some() { power as f32 } else { 0.0 },
                up,
            ),
            polynomial: [k0, k1, k2, if poly.is_some() { 1.0 } else { 0.0 }],
            // The decay is chosen by d on the device: the smallest past d = 1,
            // the largest below it, so round each toward the larger power.
            windowed: [down(inv_range), down(d_lo), up(d_hi), up(floor)],
            links: [self.links[0], self.links[1], u32::from(self.leaf), 0],
        }
    }
}

/// `x` as f32, rounded toward −∞.
fn down(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) > x {
        f.next_down()
    } else {
        f
    }
}

/// `x` as f32, rounded toward +∞.
fn up(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) < x {
        f.next_up()
    } else {
        f
    }
}

/// The hierarchy over a scene's cullable lights (packed indices).
#[derive(Debug, Clone)]
pub struct LightTree {
    nodes: Vec<Node>,
    /// Packed light indices in leaf order.
    lights: Vec<u32>,
    /// Nodes on the longest path from the root to a leaf.
    depth: usize,
}

/// The distance between two boxes (0 where they overlap).
fn box_distance(a: &Aabb, b: &Aabb) -> f64 {
    (a.lo - b.hi).max(b.lo - a.hi).max(DVec3::ZERO).length()
}

impl LightTree {
    /// Built top-down: each node's lights split at the median of its boxes'
    /// longest axis, down to [`LEAF_LIGHTS`].
    pub fn new(scene: &CullScene) -> LightTree {
        let first = scene.first_point;
        let mut lights: Vec<u32> = (first..scene.packed.lights.len())
            .map(|i| i as u32)
            .collect();
        let mut tree = LightTree {
            nodes: Vec::with_capacity(2 * lights.len() / LEAF_LIGHTS + 1),
            lights: Vec::new(),
            depth: 0,
        };
        if !lights.is_empty() {
            let len = lights.len();
            tree.build(scene, &mut lights, 0, len, 1);
        }
        tree.lights = lights;
        tree
    }

    /// Nodes in the hierarchy.
    pub fn nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Bytes the hierarchy holds: nodes and the leaf order.
    pub fn bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>() + self.lights.len() * 4
    }

    /// Nodes on the longest path from the root to a leaf (0 without lights).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// The hierarchy as the gpu's list builder reads it (`cull_lists.wgsl`):
    /// the nodes, rounded so that each f32 bound is at least its f64 one up to
    /// the few ulps [`SUM_MARGIN`] covers, and the leaf order of the lights.
    pub fn gpu_nodes(&self) -> (Vec<TreeNode>, &[u32]) {
        let nodes = self.nodes.iter().map(Node::gpu).collect();
        (nodes, &self.lights)
    }

    fn build(
        &mut self,
        scene: &CullScene,
        lights: &mut [u32],
        start: usize,
        end: usize,
        depth: usize,
    ) -> u32 {
        self.depth = self.depth.max(depth);
        let span = &mut lights[start..end];
        let position = |i: u32| scene.packed.exact_lights[i as usize].position;
        let mut bounds = Aabb {
            lo: DVec3::splat(f64::INFINITY),
            hi: DVec3::splat(f64::NEG_INFINITY),
        };
        for &i in span.iter() {
            bounds.lo = bounds.lo.min(position(i));
            bounds.hi = bounds.hi.max(position(i));
        }
        let index = self.nodes.len() as u32;
        if span.len() <= LEAF_LIGHTS {
            let (peak, envelope) = span
                .iter()
                .map(|&i| {
                    let l = &scene.packed.exact_lights[i as usize];
                    (scene.channel_peaks[i as usize].max(), Envelope::of(l))
                })
                .reduce(|(p, a), (q, b)| (p + q, Envelope::join(a, b)))
                .expect("a leaf holds at least one light");
            self.nodes.push(Node {
                bounds,
                peak,
                envelope,
                links: [start as u32, end as u32],
                leaf: true,
            });
            return index;
        }
        let extent = bounds.hi - bounds.lo;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = span.len() / 2;
        span.select_nth_unstable_by(mid, |&a, &b| {
            position(a)[axis]
                .total_cmp(&position(b)[axis])
                .then(a.cmp(&b))
        });
        // The node's own entry first, its children's filled in after them.
        self.nodes.push(Node {
            bounds,
            peak: 0.0,
            envelope: Envelope {
                polynomial: None,
                windowed: None,
            },
            links: [0, 0],
            leaf: false,
        });
        let left = self.build(scene, lights, start, start + mid, depth + 1);
        let right = self.build(scene, lights, start + mid, end, depth + 1);
        let (l, r) = (self.nodes[left as usize], self.nodes[right as usize]);
        let node = &mut self.nodes[index as usize];
        node.peak = l.peak + r.peak;
        node.envelope = Envelope::join(l.envelope, r.envelope);
        node.links = [left, right];
        index
    }

    fn node_bound(&self, n: &Node, bin: &Aabb, cone: &NormalCone, scale: f64) -> f64 {
        if cone.empty {
            return 0.0;
        }
        n.peak * n.envelope.at(box_distance(&n.bounds, bin) * scale)
    }

    /// Bin `b`'s kept lights (ascending packed indices) and its threshold τ, and
    /// how many frontier entries it opened.
    pub fn list(
        &self,
        scene: &CullScene,
        bin: &Aabb,
        cone: &NormalCone,
        options: &CullOptions,
    ) -> (Vec<u32>, f64, usize) {
        let mut kept = Vec::new();
        if self.nodes.is_empty() {
            return (kept, 0.0, 0);
        }
        let scale = options.distance_scale;
        let budget = options.epsilon.max(0.0) / SUM_MARGIN;
        let mut frontier = Frontier::default();
        frontier.push(Entry::node(
            self.node_bound(&self.nodes[0], bin, cone, scale),
            0,
        ));
        let mut opened = 0;
        loop {
            while frontier.over(budget) {
                let Some(e) = frontier.pop() else { break };
                opened += 1;
                match e.item {
                    Item::Light(i) => kept.push(i),
                    Item::Node(k) => {
                        let n = &self.nodes[k as usize];
                        if n.leaf {
                            for &i in &self.lights[n.links[0] as usize..n.links[1] as usize] {
                                let light = &scene.packed.exact_lights[i as usize];
                                let peaks = &scene.channel_peaks[i as usize];
                                frontier.push(Entry::light(
                                    box_bound(light, peaks, bin, cone, scale),
                                    i,
                                ));
                            }
                        } else {
                            for child in n.links {
                                let c = &self.nodes[child as usize];
                                frontier
                                    .push(Entry::node(self.node_bound(c, bin, cone, scale), child));
                            }
                        }
                    }
                }
            }
            // The running sum drifts by rounding: confirm it from scratch.
            if !frontier.resum_over(budget) {
                break;
            }
        }
        kept.sort_unstable();
        (kept, frontier.largest(), opened)
    }
}

/// What a bin's cut at a threshold keeps and skips (`Cut` in cull_lists.wgsl).
#[derive(Debug, Clone, PartialEq)]
pub struct Cut {
    /// The skipped bounds' sum.
    pub skipped: f64,
    /// Kept lights, in leaf order.
    pub kept: Vec<u32>,
}

impl LightTree {
    /// The cut at threshold `t`, as the gpu walks it (cull_lists.wgsl `walk`):
    /// depth first, left child first; a node or light whose bound is at most
    /// `t` is skipped whole, a node above it opened, a light above it kept. A
    /// bound is taken as at most its parent's, as on the gpu (where rounding
    /// could otherwise lift a child above its parent).
    pub fn walk(
        &self,
        scene: &CullScene,
        bin: &Aabb,
        cone: &NormalCone,
        t: f64,
        scale: f64,
    ) -> Cut {
        let mut cut = Cut {
            skipped: 0.0,
            kept: Vec::new(),
        };
        let mut stack: Vec<(u32, f64)> = Vec::new();
        if !self.nodes.is_empty() {
            stack.push((0, f64::INFINITY));
        }
        while let Some((k, parent)) = stack.pop() {
            let n = &self.nodes[k as usize];
            let c = self.node_bound(n, bin, cone, scale).min(parent);
            if c <= t {
                cut.skipped += c;
            } else if !n.leaf {
                stack.extend([(n.links[1], c), (n.links[0], c)]);
            } else {
                for &i in &self.lights[n.links[0] as usize..n.links[1] as usize] {
                    let light = &scene.packed.exact_lights[i as usize];
                    let l = box_bound(light, &scene.channel_peaks[i as usize], bin, cone, scale);
                    let l = l.min(c);
                    if l <= t {
                        cut.skipped += l;
                    } else {
                        cut.kept.push(i);
                    }
                }
            }
        }
        cut
    }

    /// A bin's list as the gpu builds it (`search_cuts`, `count_lists`): the
    /// cut at the largest rung ε·2^-k (or 0) that skips at most
    /// ε / [`SUM_MARGIN`]; its kept lights and τ.
    pub fn threshold_list(
        &self,
        scene: &CullScene,
        bin: &Aabb,
        cone: &NormalCone,
        options: &CullOptions,
    ) -> (Vec<u32>, f64) {
        let walk = |t| self.walk(scene, bin, cone, t, options.distance_scale);
        for j in 0..super::LADDER_RUNGS {
            let t = super::rung(options.epsilon.max(0.0), j);
            let cut = walk(t);
            if cut.skipped * SUM_MARGIN <= options.epsilon {
                return (cut.kept, t);
            }
        }
        (walk(0.0).kept, 0.0)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Item {
    Node(u32),
    Light(u32),
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    bound: f64,
    item: Item,
}

impl Entry {
    fn node(bound: f64, k: u32) -> Entry {
        Entry {
            bound,
            item: Item::Node(k),
        }
    }

    fn light(bound: f64, i: u32) -> Entry {
        Entry {
            bound,
            item: Item::Light(i),
        }
    }
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Entry {
    /// By bound, a NaN as +inf (so it is opened, and its lights kept, first).
    fn cmp(&self, other: &Self) -> Ordering {
        let key = |b: f64| if b.is_nan() { f64::INFINITY } else { b };
        key(self.bound).total_cmp(&key(other.bound))
    }
}

/// The entries not yet opened, the finite bounds' running sum, and how many are
/// not finite (those are always opened).
#[derive(Default)]
struct Frontier {
    heap: BinaryHeap<Entry>,
    sum: f64,
    unbounded: usize,
}

impl Frontier {
    fn push(&mut self, e: Entry) {
        // What cannot contribute is skipped outright.
        if e.bound <= 0.0 {
            return;
        }
        if e.bound.is_finite() {
            self.sum += e.bound;
        } else {
            self.unbounded += 1;
        }
        self.heap.push(e);
    }

    fn pop(&mut self) -> Option<Entry> {
        let e = self.heap.pop()?;
        if e.bound.is_finite() {
            self.sum -= e.bound;
        } else {
            self.unbounded -= 1;
        }
        Some(e)
    }

    fn over(&self, budget: f64) -> bool {
        !self.heap.is_empty() && (self.unbounded > 0 || self.sum > budget)
    }

    fn resum_over(&mut self, budget: f64) -> bool {
        self.sum = self
            .heap
            .iter()
            .map(|e| e.bound)
            .filter(|b| b.is_finite())
            .sum();
        self.over(budget)
    }

    fn largest(&self) -> f64 {
        self.heap.peek().map_or(0.0, |e| e.bound)
    }
}

const _: () = assert!(
    std::mem::size_of::<Node>() == 152,
    "docs/culling.md states 152 bytes a node"
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cull::{bin_points, build_lists_flat, CullScene};
    use crate::input::city::{city, CityLayout, CityOptions};

    /// Polynomial and windowed lamps mixed, so envelopes join both models.
    fn mixed_city(
        lights: usize,
        points: usize,
    ) -> (crate::scene::Scene, crate::input::points::Points) {
        let options = |layout| CityOptions {
            lights,
            points,
            seed: 11,
            spot_fraction: 0.3,
            layout,
        };
        let (mut scene, points) = city(&options(CityLayout::Streets));
        let (grid, _) = city(&options(CityLayout::Grid));
        scene.lights.extend(grid.lights);
        (scene, points)
    }

    #[test]
    fn every_node_bounds_the_sum_of_its_members_bounds_at_every_bin() {
        let (scene, points) = mixed_city(300, 3000);
        let cs = CullScene::new(&scene);
        let tree = cs.tree();
        let bins = bin_points(&points);
        let mut checked = 0;
        for b in 0..bins.len() {
            let (bx, cone) = (&bins.boxes[b], &bins.normals[b]);
            for n in &tree.nodes {
                let members = member_lights(tree, n);
                let sum: f64 = members
                    .iter()
                    .map(|&i| {
                        let i = i as usize;
                        box_bound(
                            &cs.packed.exact_lights[i],
                            &cs.channel_peaks[i],
                            bx,
                            cone,
                            1.0,
                        )
                    })
                    .sum();
                let bound = tree.node_bound(n, bx, cone, 1.0);
                assert!(
                    bound >= sum * (1.0 - 1e-12),
                    "bin {b}: node bound {bound:e} < members' {sum:e}"
                );
                checked += usize::from(sum > 0.0);
            }
        }
        assert!(
            checked > 100,
            "only {checked} node-bin pairs with any light"
        );
    }

    fn member_lights(tree: &LightTree, n: &Node) -> Vec<u32> {
        if n.leaf {
            return tree.lights[n.links[0] as usize..n.links[1] as usize].to_vec();
        }
        n.links
            .iter()
            .flat_map(|&c| member_lights(tree, &tree.nodes[c as usize]))
            .collect()
    }

    #[test]
    fn a_cut_skips_at_most_epsilon_and_nothing_above_its_threshold() {
        let (scene, points) = mixed_city(400, 4000);
        let cs = CullScene::new(&scene);
        let bins = bin_points(&points);
        let options = CullOptions::new(1e-3);
        let flat = build_lists_flat(&cs, &bins, &options);
        let (mut tree_total, mut flat_total) = (0, 0);
        for b in 0..bins.len() {
            let (kept, tau, _) = cs
                .tree()
                .list(&cs, &bins.boxes[b], &bins.normals[b], &options);
            let bounds = cs.bounds(&bins, b, &options);
            let mut skipped = 0.0;
            for (k, &c) in bounds.iter().enumerate() {
                let i = (cs.first_point + k) as u32;
                if !kept.contains(&i) {
                    assert!(
                        c <= tau,
                        "bin {b}: light {i} skipped with bound {c:e} > τ {tau:e}"
                    );
                    skipped += c;
                }
            }
            assert!(
                skipped * SUM_MARGIN <= 1e-3 * (1.0 + 1e-12),
                "bin {b}: skipped {skipped:e}"
            );
            tree_total += kept.len();
            flat_total += flat.list(b).0.len();
        }
        // Both keep what matters; neither is a superset of the other, but their
        // sizes stay within a factor of two here.
        assert!(
            tree_total > 0 && tree_total <= 2 * flat_total && flat_total <= 2 * tree_total,
            "tree {tree_total}, flat {flat_total}"
        );
    }

    #[test]
    fn the_gpus_threshold_cut_skips_at_most_epsilon_and_grows_with_its_threshold() {
        let (scene, points) = mixed_city(400, 4000);
        let cs = CullScene::new(&scene);
        let bins = bin_points(&points);
        let options = CullOptions::new(1e-3);
        let tree = cs.tree();
        let (mut threshold_total, mut cut_total) = (0, 0);
        for b in 0..bins.len() {
            let (bx, cone) = (&bins.boxes[b], &bins.normals[b]);
            let (kept, tau) = tree.threshold_list(&cs, bx, cone, &options);
            let bounds = cs.bounds(&bins, b, &options);
            let mut skipped = 0.0;
            for (k, &c) in bounds.iter().enumerate() {
                if !kept.contains(&((cs.first_point + k) as u32)) {
                    assert!(c <= tau, "bin {b}: skipped a bound {c:e} > τ {tau:e}");
                    skipped += c;
                }
            }
            assert!(skipped * SUM_MARGIN <= 1e-3 * (1.0 + 1e-12), "bin {b}");
            // The search's premise: the skipped sum never falls as t rises.
            let sums: Vec<f64> = (0..=crate::cull::LADDER_RUNGS)
                .map(|j| {
                    let t = if j == crate::cull::LADDER_RUNGS {
                        0.0
                    } else {
                        1e-3 * (-(j as f64)).exp2()
                    };
                    tree.walk(&cs, bx, cone, t, 1.0).skipped
                })
                .collect();
            assert!(
                sums.windows(2).all(|w| w[0] >= w[1] * (1.0 - 1e-12)),
                "bin {b}: {sums:?}"
            );
            threshold_total += kept.len();
            cut_total += tree.list(&cs, bx, cone, &options).0.len();
        }
        // A cut at one threshold keeps more than Lightcuts' largest-first one,
        // but not many more.
        assert!(
            cut_total <= threshold_total && threshold_total <= 2 * cut_total,
            "threshold {threshold_total}, largest first {cut_total}"
        );
    }

    #[test]
    fn a_bin_opens_far_fewer_entries_than_there_are_lights() {
        // The grid's lamps are dark beyond 3: a bin opens what lies near it. The
        // same bins at both counts: the 4096-lamp city's ground (64 × 64 units),
        // which is a corner of the 65,536-lamp city.
        let grid = |lights| {
            city(&CityOptions {
                lights,
                points: 16384,
                seed: 2,
                spot_fraction: 0.0,
                layout: CityLayout::Grid,
            })
        };
        let (_, points) = grid(4096);
        let bins = bin_points(&points);
        let options = CullOptions::new(1e-3);
        let opened: Vec<f64> = [4096usize, 65536]
            .iter()
            .map(|&lights| {
                let cs = CullScene::new(&grid(lights).0);
                let total: usize = (0..bins.len())
                    .map(|b| {
                        cs.tree()
                            .list(&cs, &bins.boxes[b], &bins.normals[b], &options)
                            .2
                    })
                    .sum();
                total as f64 / bins.len() as f64
            })
            .collect();
        // 16× the lamps, the same bins: about a log factor more, not 16×. (Each
        // bin keeps the lamps within 3 of it, about a hundred.)
        assert!(opened[0] > 50.0, "opened per bin: {opened:?}");
        assert!(opened[1] < 2.0 * opened[0], "opened per bin: {opened:?}");
        assert!(opened[1] < 0.01 * 65536.0, "opened per bin: {opened:?}");
    }
}
