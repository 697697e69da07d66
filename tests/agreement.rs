//! cpu and gpu against the f64 reference on seeded random scenes.

mod common;

use common::{gpu, near_hard_cone_edge, random_points, random_scene, rng, Worst};
use lightbench::{cpu, reference, Points, Scene};

const SCENES: u64 = 60;
const POINTS_PER_SCENE: usize = 3000;
/// Half-width of the band around a hard cone's edge where a rounding error in
/// cos_t may legitimately flip the cone test (issue 2's exclusion).
const HARD_EDGE_RAD: f64 = 1e-4;

fn scenes() -> Vec<(Scene, Points)> {
    (0..SCENES)
        .map(|seed| {
            let mut r = rng(seed);
            let scene = random_scene(&mut r);
            let points = random_points(&mut r, &scene, POINTS_PER_SCENE);
            (scene, points)
        })
        .collect()
}

/// Checks `values` against the reference for every scene; returns a report of
/// every failing channel count and the worst case, or `Ok` with the worst ratio.
fn check(name: &str, evaluate: impl Fn(&Scene, &Points) -> Vec<[f32; 3]>) {
    let mut worst = Worst::default();
    let mut failures = 0usize;
    let mut excluded = 0usize;
    let mut compared = 0usize;
    for (seed, (scene, points)) in scenes().iter().enumerate() {
        let expected = reference::evaluate(scene, points);
        let got = evaluate(scene, points);
        assert_eq!(
            got.len(),
            points.len(),
            "{name}: scene {seed}: wrong row count"
        );
        for (i, (g, r)) in got.iter().zip(&expected).enumerate() {
            if near_hard_cone_edge(scene, points.positions[i], HARD_EDGE_RAD) {
                excluded += 1;
                continue;
            }
            for c in 0..3 {
                compared += 1;
                if !common::within_tolerance(g[c], r[c]) {
                    failures += 1;
                }
                worst.see(g[c], r[c], || {
                    format!(
                        "scene seed {seed} ({} lights), point {i} {:?} n {:?}, channel {c}:",
                        scene.lights.len(),
                        points.positions[i],
                        points.normals[i]
                    )
                });
            }
        }
    }
    eprintln!(
        "{name}: {compared} channels compared, {excluded} points excluded near hard cone edges, \
         worst error/allowed = {:.3}",
        worst.ratio
    );
    assert!(
        failures == 0,
        "{name}: {failures} channels outside |a-r| <= 1e-4|r| + 1e-6; worst: {}",
        worst.what
    );
    // The exclusion must stay an exception, not the way most points pass.
    assert!(
        excluded * 100 < SCENES as usize * POINTS_PER_SCENE,
        "too many points excluded: {excluded}"
    );
}

#[test]
fn cpu_agrees_with_reference_on_random_scenes() {
    check("cpu", cpu::evaluate);
}

#[test]
fn gpu_agrees_with_reference_on_random_scenes() {
    let Some(gpu) = gpu("gpu_agrees_with_reference_on_random_scenes") else {
        return;
    };
    check("gpu", |scene, points| {
        gpu.evaluate(scene, points).expect("gpu evaluation")
    });
}
