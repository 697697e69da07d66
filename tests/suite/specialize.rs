//! Uber and specialized kernels agree (bit for bit) and both match the reference, for
//! seeded scenes covering every feature combination.

use crate::common::{gpu, near_hard_cone_edge, random_points, random_scene, rng, within_tolerance};
use lightbench::eval::cpu;
use lightbench::eval::reference;
use lightbench::kernel::features::{Features, Kernel};
use lightbench::kernel::pack::PackedScene;
use lightbench::scene::{Attenuation, Gamma, LightSource, Scene, SpotProfile};
use lightbench::Points;
use rand::Rng;

const SCENES: u64 = 64;

/// A random scene with a random subset of every feature switched off.
fn feature_scene(seed: u64) -> Scene {
    let mut r = rng(7000 + seed);
    let mut scene = random_scene(&mut r);
    let keep = [r.random_bool(0.6), r.random_bool(0.6), r.random_bool(0.6)];
    scene.lights.retain(|l| match l.source {
        LightSource::Directional { .. } => keep[0],
        LightSource::Point { .. } => keep[1],
        LightSource::Spot { .. } => keep[2],
    });
    let trivial = r.random_bool(0.4);
    // Every positioned light windowed (the specialized ATTENUATION_WINDOWED kernel).
    let windowed = !trivial && r.random_bool(0.3);
    // 0 as drawn (mixed), 1 all hard, 2 all one smooth edge profile
    let profile = r.random_range(0..3);
    let smooth = [
        SpotProfile::Smoothstep,
        SpotProfile::Linear,
        SpotProfile::Squared,
    ][r.random_range(0..3)];
    let no_exponent = r.random_bool(0.5);
    for light in &mut scene.lights {
        match &mut light.source {
            LightSource::Point { attenuation, .. } if trivial => {
                *attenuation = Attenuation::default();
            }
            LightSource::Point { attenuation, .. } if windowed => {
                *attenuation = Attenuation::Windowed { range: 5.0 };
            }
            LightSource::Spot {
                attenuation, cone, ..
            } => {
                if trivial {
                    *attenuation = Attenuation::default();
                }
                if windowed {
                    *attenuation = Attenuation::InverseSquare { range: Some(6.0) };
                }
                match profile {
                    1 => cone.profile = SpotProfile::Hard,
                    2 => {
                        cone.profile = smooth;
                        cone.inner_deg = Some(cone.outer_deg * 0.6);
                    }
                    _ => {}
                }
                if no_exponent {
                    cone.exponent = 0.0;
                }
            }
            _ => {}
        }
    }
    if r.random_bool(0.4) {
        scene.material.specular = [0.0; 3];
    }
    if r.random_bool(0.3) {
        scene.ambient = [0.0; 3];
        scene.material.emissive = [0.0; 3];
    }
    if r.random_bool(0.25) {
        scene.gamma = Gamma::Power {
            exponent: 1.0,
            scale: 1.0,
        };
    }
    scene
}

/// Distance in units in the last place between two f32 (0 for equal values,
/// including 0 and -0).
fn ulps(a: f32, b: f32) -> u64 {
    if a == b {
        return 0;
    }
    if a.is_nan() || b.is_nan() || a.is_sign_negative() != b.is_sign_negative() {
        return u64::MAX;
    }
    (i64::from(a.to_bits() as i32) - i64::from(b.to_bits() as i32)).unsigned_abs()
}

fn check_pair(
    name: &str,
    seed: u64,
    scene: &Scene,
    points: &Points,
    uber: &[[f32; 3]],
    specialized: &[[f32; 3]],
) -> u64 {
    let expected = reference::evaluate(scene, points);
    assert!(!points.is_empty(), "{name} seed {seed}: no points");
    assert_eq!(uber.len(), points.len(), "{name} seed {seed}: uber rows");
    assert_eq!(
        specialized.len(),
        points.len(),
        "{name} seed {seed}: specialized rows"
    );
    let mut worst = 0;
    for i in 0..points.len() {
        for c in 0..3 {
            let d = ulps(uber[i][c], specialized[i][c]);
            worst = worst.max(d);
            // Bit for bit: one WGSL source, the same operations in the same order
            // (docs/model.md); a driver that contracted one kernel's a·b + c into
            // an fma and not the other's would show here.
            assert!(
                d == 0,
                "{name} seed {seed} [{}], point {i} channel {c}: uber {} vs specialized {} ({d} ulp)",
                Features::of(scene).describe(),
                uber[i][c],
                specialized[i][c]
            );
            if near_hard_cone_edge(scene, points.positions[i], 1e-4) {
                continue;
            }
            for (kernel, v) in [("uber", uber[i][c]), ("specialized", specialized[i][c])] {
                assert!(
                    within_tolerance(v, expected[i][c]),
                    "{name} {kernel} seed {seed}, point {i} channel {c}: {v} vs reference {}",
                    expected[i][c]
                );
            }
        }
    }
    worst
}

fn combinations() -> Vec<(Scene, Points)> {
    let scenes: Vec<(Scene, Points)> = (0..SCENES)
        .map(|seed| {
            let scene = feature_scene(seed);
            let points = random_points(&mut rng(seed), &scene, 800);
            (scene, points)
        })
        .collect();
    // The seeds must reach every on/off state of every feature.
    let features: Vec<Features> = scenes.iter().map(|(s, _)| Features::of(s)).collect();
    let flags = |f: &Features| {
        [
            f.directional,
            f.point,
            f.spot,
            f.spot_profiles[0],
            f.spot_profiles[1],
            f.spot_profiles[2],
            f.spot_profiles[3],
            f.spot_exponent,
            f.attenuation,
            f.windowed,
            f.attenuation_model() == lightbench::kernel::layout::ATTENUATION_WINDOWED,
            f.specular,
            f.base,
            f.gamma == lightbench::kernel::layout::GAMMA_SKIP,
        ]
    };
    for k in 0..flags(&features[0]).len() {
        assert!(features.iter().any(|f| flags(f)[k]), "feature {k} never on");
        assert!(
            features.iter().any(|f| !flags(f)[k]),
            "feature {k} never off"
        );
    }
    scenes
}

#[test]
fn cpu_uber_and_specialized_agree() {
    let mut worst = 0;
    for (seed, (scene, points)) in combinations().iter().enumerate() {
        let packed = PackedScene::new(scene);
        let uber = cpu::evaluate_packed(&packed, points, Kernel::Uber);
        let spec = cpu::evaluate_packed(&packed, points, Kernel::Specialized);
        worst = worst.max(check_pair("cpu", seed as u64, scene, points, &uber, &spec));
    }
    eprintln!("cpu: worst uber vs specialized difference {worst} ulp");
}

#[test]
fn gpu_uber_and_specialized_agree() {
    let Some(gpu) = gpu("gpu_uber_and_specialized_agree") else {
        return;
    };
    let mut worst = 0;
    for (seed, (scene, points)) in combinations().iter().enumerate() {
        let uber = gpu.evaluate_with(scene, points, Kernel::Uber).unwrap();
        let spec = gpu
            .evaluate_with(scene, points, Kernel::Specialized)
            .unwrap();
        worst = worst.max(check_pair("gpu", seed as u64, scene, points, &uber, &spec));
    }
    eprintln!("gpu: worst uber vs specialized difference {worst} ulp");
}

#[test]
fn specialized_pipelines_are_cached_by_features() {
    let Some(gpu) = gpu("specialized_pipelines_are_cached") else {
        return;
    };
    let scene = feature_scene(3);
    let points = random_points(&mut rng(3), &scene, 10);
    let _first = gpu
        .upload_with(&scene, &points, Kernel::Specialized)
        .unwrap();
    let again = gpu
        .upload_with(&scene, &points, Kernel::Specialized)
        .unwrap();
    assert_eq!(
        again.compile_time(),
        None,
        "the second upload rebuilt the pipeline"
    );
    let names = gpu.compile_times();
    let described = Features::of(&scene).describe();
    assert!(
        names.iter().any(|(n, _)| n.contains(&described)),
        "{described} not among {names:?}"
    );
}

#[test]
fn more_lights_than_the_uniform_array_holds_use_the_storage_buffer() {
    let Some(gpu) = gpu("more_lights_than_the_uniform_array") else {
        return;
    };
    let capacity = lightbench::kernel::layout::UNIFORM_LIGHT_CAPACITY;
    let mut r = rng(99);
    let mut scene = random_scene(&mut r);
    let template = scene.lights.clone();
    while scene.lights.len() <= capacity {
        scene.lights.extend(template.iter().copied());
    }
    let features = Features::of(&scene);
    assert!(!features.uniform_lights);
    let small = Features::of(&feature_scene(1));
    assert!(small.uniform_lights);
    let points = random_points(&mut r, &scene, 300);
    let uber = gpu.evaluate_with(&scene, &points, Kernel::Uber).unwrap();
    let spec = gpu
        .evaluate_with(&scene, &points, Kernel::Specialized)
        .unwrap();
    check_pair("gpu storage lights", 99, &scene, &points, &uber, &spec);
}

/// cpu-simd has one instantiation per feature combination too (specular,
/// attenuation, specular model as const generics; whole exponents by repeated
/// squaring): each within the agreement bound of the reference.
#[test]
fn cpu_simd_matches_the_reference_on_every_feature_combination() {
    for (seed, (scene, points)) in combinations().iter().enumerate() {
        let got = lightbench::eval::cpu_simd::evaluate_packed(&PackedScene::new(scene), points);
        let expected = reference::evaluate(scene, points);
        let name = format!("cpu-simd seed {seed} [{}]", Features::of(scene).describe());
        let mut worst = crate::common::Worst::default();
        for (i, (g, e)) in crate::common::paired(&name, &got, &expected) {
            if near_hard_cone_edge(scene, points.positions[i], 1e-4) {
                continue;
            }
            for c in 0..3 {
                worst.see(g[c], e[c], || format!("point {i} channel {c}:"));
            }
        }
        worst.assert_within(&name);
    }
}

/// `specialized` equals `uber` bit for bit, and every 128th point of it lies in its
/// derived bound (`validate::case_bounds`; the agreement tolerance of `check_pair`
/// does not hold for these scenes' dark points, where the default gamma's slope
/// near 0 magnifies the sum's rounding).
fn same_bits_within_bounds(
    name: &str,
    scene: &Scene,
    points: &Points,
    uber: &[[f32; 3]],
    specialized: &[[f32; 3]],
) {
    use lightbench::kernel::features::Numerics;
    use lightbench::study::validate::case_bounds;
    assert_eq!(uber.len(), points.len(), "{name}: uber rows");
    assert_eq!(specialized.len(), points.len(), "{name}: specialized rows");
    for (i, (u, s)) in uber.iter().zip(specialized).enumerate() {
        assert_eq!(
            u.map(f32::to_bits),
            s.map(f32::to_bits),
            "{name}: point {i}: uber {u:?} vs specialized {s:?}"
        );
    }
    const STEP: usize = 128;
    let bounds = case_bounds(scene, &points.every(STEP), Numerics::Precise);
    for (j, b) in bounds.iter().enumerate() {
        let i = j * STEP;
        for (c, (iv, &x)) in b.channels.iter().zip(&specialized[i]).enumerate() {
            assert!(
                iv.contains(x.into()),
                "{name}: point {i} channel {c}: {x} outside its bound {iv:?}"
            );
        }
    }
}

/// A scene with `counts` directional, point and spot lights, each a little apart.
fn kinds_scene(counts: [usize; 3]) -> Scene {
    let mut lights = Vec::new();
    for i in 0..counts[0] {
        let x = 0.1 * i as f32 - 1.0;
        lights.push(format!(
            r#"{{"kind": "directional", "direction": [{x}, -1, -0.5], "intensity": 0.05}}"#
        ));
    }
    for i in 0..counts[1] {
        let x = 0.3 * i as f32 - 4.0;
        lights.push(format!(
            r#"{{"kind": "point", "position": [{x}, 2, 3], "intensity": 0.1,
                 "attenuation": {{"constant": 1, "linear": 0.1, "quadratic": 0.05}}}}"#
        ));
    }
    for i in 0..counts[2] {
        let x = 0.25 * i as f32 - 3.0;
        lights.push(format!(
            r#"{{"kind": "spot", "position": [{x}, 3, 2], "direction": [0, -1, -0.2],
                 "outer_deg": 40, "inner_deg": 30, "intensity": 0.1}}"#
        ));
    }
    let json = format!(
        r#"{{"camera": [0, 0, 6], "material": {{"diffuse": [0.7, 0.7, 0.7],
             "specular": [0.5, 0.5, 0.5], "shininess": 32}}, "lights": [{}]}}"#,
        lights.join(", ")
    );
    Scene::from_json(&json, "kinds.json").unwrap()
}

/// Kinds of 9 to 32 lights get their loops spelled out in blocks of 8
/// (unrolled_16.wgsl, unrolled_32.wgsl) in jobs of the device's threshold of points or
/// texels, a kind of more loops beside them, and two points an invocation halve
/// the lights spelled out: every combination sums as the uber kernel does, bit
/// for bit, per vertex and per texel.
#[test]
fn gpu_spelled_out_light_loops_agree_with_the_uber_kernel() {
    use lightbench::gpu::{TexelOptions, VertexPoints};
    use lightbench::input::gbuffer::GBuffer;
    use lightbench::kernel::wgsl::{unroll_tier, UNROLL_TIERS};
    let Some(shared) = gpu("gpu_spelled_out_light_loops_agree") else {
        return;
    };
    let mut two = lightbench::Gpu::new().unwrap();
    two.set_vertex_points(VertexPoints::Two);
    // The device's threshold (Mesa 22.3: 524,288; Mesa 25: 65,536).
    let n = shared.spell_out_min_items();
    assert_eq!(two.spell_out_min_items(), n);
    let cases: [([usize; 3], &lightbench::Gpu, u32); 4] = [
        ([9, 16, 3], shared, 16),
        ([17, 40, 32], shared, 32),
        ([12, 0, 9], &two, 16),
        ([17, 0, 0], &two, 8),
    ];
    for (k, (counts, gpu, tier)) in cases.into_iter().enumerate() {
        let scene = kinds_scene(counts);
        let per = gpu.vertex_points().count();
        let features = Features::of(&scene);
        let used = UNROLL_TIERS[unroll_tier(Some(&features), per, n, n)];
        assert_eq!(used, tier, "{counts:?} at {per} points an invocation");
        let points = random_points(&mut rng(500 + k as u64), &scene, n);
        let uber = gpu.evaluate_with(&scene, &points, Kernel::Uber).unwrap();
        let spec = gpu
            .evaluate_with(&scene, &points, Kernel::Specialized)
            .unwrap();
        let name = format!("gpu {counts:?} lights, tier {tier}, {per} points");
        same_bits_within_bounds(&name, &scene, &points, &uber, &spec);
        if k == 1 {
            // Per texel, one an invocation, tier 32: the G-buffer's rows hold the
            // points in order, the rest of its last row is background.
            let g = GBuffer::from_points(&points, 1024);
            let shade = |kernel| {
                let options = TexelOptions {
                    kernel,
                    ..TexelOptions::default()
                };
                let mut rgb = gpu
                    .shade_texels(&scene, &g, &options)
                    .unwrap()
                    .rgb()
                    .unwrap();
                rgb.truncate(points.len());
                rgb
            };
            let (uber, spec) = (shade(Kernel::Uber), shade(Kernel::Specialized));
            same_bits_within_bounds("texels", &scene, &points, &uber, &spec);
        }
    }
}
