//! cpu and gpu against the f64 reference on seeded random scenes.

use crate::common::{
    gpu, near_hard_cone_edge, paired, random_model_matrix, random_points, random_scene,
    random_scene_with_gamma, rng, Worst,
};
use lightbench::eval::reference;
use lightbench::eval::{cpu, cpu_simd};
use lightbench::kernel::pack::PackedScene;
use lightbench::scene::Gamma;
use lightbench::Points;
use lightbench::Scene;

const SCENES: u64 = 60;
const POINTS_PER_SCENE: usize = 3000;
/// Half-width of the band around a hard cone's edge where a rounding error in
/// cos_t may legitimately flip the cone test (the agreement suite's exclusion).
const HARD_EDGE_RAD: f64 = 1e-4;

fn scenes() -> Vec<(Scene, Points)> {
    (0..SCENES)
        .map(|seed| {
            let mut r = rng(seed);
            let mut scene = random_scene(&mut r);
            let points = random_points(&mut r, &scene, POINTS_PER_SCENE);
            // A third of the scenes move their points by a model matrix.
            if seed % 3 == 2 {
                scene.model_matrix = Some(random_model_matrix(&mut r));
            }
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
        for (i, (g, r)) in paired(&format!("{name}: scene {seed}"), &got, &expected) {
            if near_hard_cone_edge(scene, points.positions[i], HARD_EDGE_RAD) {
                excluded += 1;
                continue;
            }
            for c in 0..3 {
                compared += 1;
                if !crate::common::within_tolerance(g[c], r[c]) {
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
    worst.assert_within(name);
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
fn cpu_simd_agrees_with_reference_on_random_scenes() {
    check("cpu-simd", |scene, points| {
        cpu_simd::evaluate_packed(&PackedScene::new(scene), points)
    });
}

/// The SSE2 baseline, the path a CPU without AVX2 takes, is held to the same
/// agreement bound (`--simd-lanes sse2` forces it elsewhere).
#[test]
fn cpu_simd_baseline_agrees_with_reference_on_random_scenes() {
    check("cpu-simd sse2", |scene, points| {
        cpu_simd::evaluate_packed_at(&PackedScene::new(scene), points, cpu_simd::Width::Baseline)
    });
}

/// Every cpu-simd path this CPU has gives the same bits over the agreement
/// scenes, model matrices, gammas and the scalar fallback included: they take
/// the same operations in the same order (src/eval/cpu_simd.rs), none fused.
#[test]
fn every_cpu_simd_path_gives_the_same_bits() {
    use cpu_simd::Width;
    let widths = Width::available();
    for w in [Width::Lanes16, Width::Lanes8] {
        if !widths.contains(&w) {
            crate::common::skip::skip(
                "every_cpu_simd_path_gives_the_same_bits",
                &format!("this CPU lacks {}", w.name()),
            );
        }
    }
    let mut compared = 0;
    for (seed, (scene, points)) in scenes().iter().enumerate() {
        let packed = PackedScene::new(scene);
        let base = cpu_simd::evaluate_packed_at(&packed, points, Width::Baseline);
        for &w in &widths {
            let got = cpu_simd::evaluate_packed_at(&packed, points, w);
            for (i, (a, b)) in got.iter().zip(&base).enumerate() {
                assert_eq!(
                    a.map(f32::to_bits),
                    b.map(f32::to_bits),
                    "scene {seed}, point {i}: {} against {}",
                    w.name(),
                    Width::Baseline.name()
                );
            }
            compared += got.len();
        }
    }
    assert!(
        compared >= 3 * SCENES as usize * POINTS_PER_SCENE / 2,
        "{compared}"
    );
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

/// f32 unit roundoff.
const U: f64 = 1.0 / 16_777_216.0;

/// Decoding gammas (exponent g in (1, 2.5]) amplify f32 rounding beyond the 1e-4
/// relative bound at high shininess; they must still stay within the bound the
/// conditioning predicts: the specular base reflect(−l,n)·v carries about 8 ulp
/// (normalizing n, l and v, the reflection and the dot), raised to the power s it
/// becomes s·8u relative, and the gamma multiplies relative error by g:
/// |a − r| <= (1e-4 + g·max(s, 1)·8u)·|r| + 1e-6.
fn check_conditioned(name: &str, evaluate: impl Fn(&Scene, &Points) -> Vec<[f32; 3]>) {
    let mut worst = Worst::default();
    for seed in 0..20u64 {
        let mut r = rng(500 + seed);
        let mut scene = random_scene_with_gamma(&mut r, 1.0..=2.5);
        scene.gamma = Gamma::Power {
            exponent: 1.0 + (seed as f32 + 0.5) * 0.075,
            scale: 1.0,
        };
        let Gamma::Power { exponent: g, .. } = scene.gamma else {
            unreachable!()
        };
        let s = f64::from(scene.material.shininess).max(1.0);
        let rel = 1e-4 + f64::from(g) * s * 8.0 * U;
        let points = random_points(&mut r, &scene, 2000);
        let expected = reference::evaluate(&scene, &points);
        let got = evaluate(&scene, &points);
        for (i, (a, e)) in paired(&format!("{name}: seed {seed}"), &got, &expected) {
            if near_hard_cone_edge(&scene, points.positions[i], HARD_EDGE_RAD) {
                continue;
            }
            for c in 0..3 {
                let allowed = rel * e[c].abs() + 1e-6;
                worst.see_allowed(f64::from(a[c]), e[c], allowed, || {
                    format!("seed {seed} (g {g}, shininess {s}) point {i} channel {c}:")
                });
            }
        }
    }
    eprintln!(
        "{name}: decoding gammas, worst error/allowed = {:.3}",
        worst.ratio
    );
    worst.assert_within(&format!("{name}: the conditioned bound"));
}

#[test]
fn cpu_error_with_decoding_gamma_follows_f32_conditioning() {
    check_conditioned("cpu", cpu::evaluate);
}

#[test]
fn gpu_error_with_decoding_gamma_follows_f32_conditioning() {
    let Some(gpu) = gpu("gpu_error_with_decoding_gamma") else {
        return;
    };
    check_conditioned("gpu", |scene, points| {
        gpu.evaluate(scene, points).expect("gpu evaluation")
    });
}
