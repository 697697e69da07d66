//! Culled shading on the cpu, the mirror of `shaders/listed.wgsl`: each bin's
//! (or tile's) points shaded with the light list `cull` built for it.

use std::time::{Duration, Instant};

use glam::Vec3;
use rayon::prelude::*;

use crate::cull::{
    bin_points, build_lists, gbuffer_points, mean_per_point, tile_bins, Bins, CullOptions,
    CullScene, CullStats, Culled, LightLists,
};
use crate::input::gbuffer::GBuffer;
use crate::input::points::{to_world, Points};
use crate::scene::Scene;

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
    let shade = super::listed_fn(&scene.packed);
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
    if scene.model.is_some() {
        // Bins bound world-space points: move the vertices first (in f64).
        let (scene, points) = to_world(scene, points);
        return evaluate_culled(&scene, &points, options);
    }
    let start = Instant::now();
    let bins = bin_points(points);
    run_binned(scene, points, bins, start.elapsed(), options)
}
