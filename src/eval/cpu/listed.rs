//! Culled shading on the cpu, the mirror of `shaders/listed.wgsl`: each bin's
//! (or tile's) points shaded with the light list `cull` built for it.

use std::time::{Duration, Instant};

use glam::Vec3;
use rayon::prelude::*;

use super::lighting::*;
use super::scene::frame;
use crate::cull::{
    bin_points, build_lists, gbuffer_points, mean_per_point, tile_bins, Bins, CullOptions,
    CullScene, CullStats, Culled, LightLists,
};
use crate::input::gbuffer::GBuffer;
use crate::input::points::{to_world, Points};
use crate::kernel::layout::*;
use crate::kernel::pack::PackedScene;
use crate::scene::Scene;
use crate::scene::SpecularModel;

/// Per-texel culled lighting on the cpu: tiles as bins, their lists, and each
/// surface texel shaded with its tile's list; one color per texel (background
/// black).
pub fn evaluate_texels_culled(scene: &Scene, g: &GBuffer, options: &CullOptions) -> Culled {
    let start = Instant::now();
    let (points, bins) = tile_bins(g);
    let (_, texels) = gbuffer_points(g);
    let binned = run_binned(scene, &points, bins, start.elapsed(), options);
    let mut out = vec![[0.0f32; 3]; g.positions.len()];
    for (&t, c) in texels.iter().zip(binned.colors) {
        out[t as usize] = c;
    }
    Culled {
        colors: out,
        stats: binned.stats,
    }
}

/// Builds the lists of `bins` and shades `points` with them, timing each step.
fn run_binned(
    scene: &Scene,
    points: &Points,
    bins: Bins,
    binning: Duration,
    options: &CullOptions,
) -> Culled {
    let cull = CullScene::new(scene);
    let start = Instant::now();
    let lists = build_lists(&cull, &bins, options);
    let list_time = start.elapsed();
    let start = Instant::now();
    let colors = shade_binned(&cull, points, &bins, &lists);
    let shading = start.elapsed();
    Culled {
        colors,
        stats: CullStats {
            bins: bins.len(),
            mean_list: mean_per_point(&bins, &lists),
            binning,
            lists: list_time,
            shading,
        },
    }
}

/// Shades every bin's points with its list on the cpu, in parallel over bins;
/// colors in input order.
pub fn shade_binned(
    scene: &CullScene,
    points: &Points,
    bins: &Bins,
    lists: &LightLists,
) -> Vec<[f32; 3]> {
    let shade = listed_fn(&scene.packed);
    let xyz = |v: [f32; 4]| Vec3::new(v[0], v[1], v[2]);
    let sorted: Vec<[f32; 3]> = (0..bins.len())
        .into_par_iter()
        .flat_map_iter(|b| {
            let (list, n_point) = lists.list(b);
            bins.members(b).iter().map(move |&i| {
                let i = i as usize;
                shade(
                    &scene.packed,
                    xyz(points.positions[i]),
                    xyz(points.normals[i]),
                    list,
                    n_point,
                )
                .to_array()
            })
        })
        .collect();
    let mut out = vec![[0.0f32; 3]; points.len()];
    for (&i, c) in bins.order.iter().zip(sorted) {
        out[i as usize] = c;
    }
    out
}

/// Bins, builds the lists and shades, on the cpu.
pub fn evaluate_culled(scene: &Scene, points: &Points, options: &CullOptions) -> Culled {
    if scene.model_matrix.is_some() {
        // Bins bound world-space points: move the vertices first (in f64).
        let (scene, points) = to_world(scene, points);
        return evaluate_culled(&scene, &points, options);
    }
    let start = Instant::now();
    let bins = bin_points(points);
    run_binned(scene, points, bins, start.elapsed(), options)
}

/// `shade_point_listed` in listed.wgsl: the specialized kernel over every
/// directional light and only the listed point and spot lights (`list`: ascending
/// indices into `scene.lights`, the first `n_point` of them point lights), so a
/// culled sum adds the same terms in the same order as the full one, less the
/// skipped ones. The specular power is compiled in as in `shade_point_specialized`,
/// so a culled sum pays for its lights what the full one does.
pub fn shade_point_listed<
    const SPECULAR: bool,
    const ATTENUATION: bool,
    const MODEL: u32,
    const POWER: u32,
>(
    scene: &PackedScene,
    p: Vec3,
    n_raw: Vec3,
    list: &[u32],
    n_point: usize,
) -> Vec3 {
    const N: u32 = NUMERICS_PRECISE;
    let s = &scene.params;
    let (n, v, mut color) = frame::<N>(scene, p, n_raw);
    for light in &scene.lights[..s.counts[0] as usize] {
        let x = directional_contribution::<SPECULAR, MODEL, N, POWER>(s, light, n, v);
        sum_add::<N>(&mut color, x, s.gamma[2]);
    }
    for &i in &list[..n_point] {
        let light = &scene.lights[i as usize];
        let x = point_contribution::<SPECULAR, ATTENUATION, MODEL, N, POWER>(s, light, p, n, v);
        sum_add::<N>(&mut color, x, s.gamma[2]);
    }
    for &i in &list[n_point..] {
        let light = &scene.lights[i as usize];
        let x = spot_contribution::<SPECULAR, ATTENUATION, MODEL, N, POWER>(s, light, p, n, v);
        sum_add::<N>(&mut color, x, s.gamma[2]);
    }
    apply_gamma::<N>(s, color.s)
}

/// A listed shading function (see [`shade_point_listed`]).
pub type ListedFn = fn(&PackedScene, Vec3, Vec3, &[u32], usize) -> Vec3;

/// The instantiation of [`shade_point_listed`] for `scene`'s features.
pub fn listed_fn(scene: &PackedScene) -> ListedFn {
    const P: u32 = SPECULAR_PHONG;
    const B: u32 = SPECULAR_BLINN;
    let f = &scene.features;
    let power = compiled_power(f.specular_power);
    match (
        f.specular,
        f.attenuation_model() != ATTENUATION_SKIP,
        f.specular_model,
    ) {
        (true, true, SpecularModel::Phong) => specular_listed_fn::<true, P>(power),
        (true, true, SpecularModel::Blinn) => specular_listed_fn::<true, B>(power),
        (true, false, SpecularModel::Phong) => specular_listed_fn::<false, P>(power),
        (true, false, SpecularModel::Blinn) => specular_listed_fn::<false, B>(power),
        (false, true, _) => shade_point_listed::<false, true, P, 0>,
        (false, false, _) => shade_point_listed::<false, false, P, 0>,
    }
}

/// [`shade_point_listed`] with a specular term, its power compiled for `power`
/// (one of `COMPILED_POWERS`) or raised at run time (0).
fn specular_listed_fn<const ATTENUATION: bool, const MODEL: u32>(power: u32) -> ListedFn {
    with_compiled_power!(power, shade_point_listed::<true, ATTENUATION, MODEL>)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin::default_scene;

    /// `listed_fn` picks a function of its own for each compiled power: a
    /// power missing from `with_compiled_power` would fall back to the run-time
    /// power, with the same bits (tests/suite/culling.rs holds the culled sum to
    /// the full one's bits), only slower, which a sweep would charge to culling.
    #[test]
    fn each_compiled_power_has_its_own_listed_function() {
        let run_time = specular_listed_fn::<true, SPECULAR_PHONG>(0) as usize;
        for power in COMPILED_POWERS {
            let mut scene = default_scene();
            scene.material.shininess = power as f32;
            let picked = listed_fn(&PackedScene::new(&scene)) as usize;
            assert_eq!(
                picked,
                specular_listed_fn::<true, SPECULAR_PHONG>(power) as usize
            );
            assert_ne!(picked, run_time, "{power}");
        }
    }
}
