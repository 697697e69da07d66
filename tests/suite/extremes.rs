//! Stable formulations at the ends of the f32 range, on cpu and gpu and both
//! kernels: each case is a tiny scene and one point, expected to equal the f64
//! reference rounded to f32 (infinite where that overflows, never NaN).

use lightbench::eval::cpu;
use lightbench::eval::reference;
use lightbench::kernel::features::Kernel;
use lightbench::kernel::pack::PackedScene;
use lightbench::Points;
use lightbench::Scene;

struct Case {
    name: &'static str,
    scene: String,
    p: [f32; 3],
    n: [f32; 3],
}

fn point_light(position: [f32; 3], attenuation: &str) -> String {
    format!(
        r#"{{"gamma":"none","material":{{"diffuse":[0.8,0.8,0.8]}},
            "lights":[{{"kind":"point","position":[{},{},{}],"attenuation":{attenuation}}}]}}"#,
        position[0], position[1], position[2]
    )
}

fn cases() -> Vec<Case> {
    let up = [0.0, 0.0, 1.0];
    let case = |name, scene: String, p, n| Case { name, scene, p, n };
    let inverse_square = r#"{"constant":0,"quadratic":1}"#;
    let constant = r#"{"constant":1}"#;
    vec![
        // Pure inverse square 1e-20 from the light: 1e40 overflows f32: inf, not NaN.
        case(
            "d=1e-20, 1/d^2",
            point_light([0.0, 0.0, 1e-20], inverse_square),
            [0.0; 3],
            up,
        ),
        case(
            "d=1e-20, constant",
            point_light([0.0, 0.0, 1e-20], constant),
            [0.0; 3],
            up,
        ),
        // d^2 would be 1e38 and 1e60: the unscaled form overflows, l becomes 0.
        case(
            "d=1e19, constant",
            point_light([0.0, 0.0, 1e19], constant),
            [0.0; 3],
            up,
        ),
        case(
            "d=1e30, constant",
            point_light([0.0, 0.0, 1e30], constant),
            [0.0; 3],
            up,
        ),
        case(
            "d=1e30, 1/d^2",
            point_light([0.0, 0.0, 1e30], inverse_square),
            [0.0; 3],
            up,
        ),
        // 1/(1 + 1e-30 d) at d = 1e30 is 1/2: the reciprocal form in r = 1/d.
        case(
            "d=1e30, linear 1e-30",
            point_light([0.0, 0.0, 1e30], r#"{"constant":1,"linear":1e-30}"#),
            [0.0; 3],
            up,
        ),
        case(
            "quadratic 1e30 at d=1",
            point_light([0.0, 0.0, 1.0], r#"{"constant":1,"quadratic":1e30}"#),
            [0.0; 3],
            up,
        ),
        case(
            "linear only, d=1e-20",
            point_light([0.0, 0.0, 1e-20], r#"{"constant":0,"linear":1}"#),
            [0.0; 3],
            up,
        ),
        // Halving before subtracting: w = 6e38 does not fit in f32.
        case(
            "w overflows f32",
            point_light([0.0, 0.0, 3e38], constant),
            [0.0, 0.0, -3e38],
            up,
        ),
        case(
            "light at the point",
            point_light([0.0; 3], inverse_square),
            [0.0; 3],
            up,
        ),
        // Normals whose squared length under- or overflows f32.
        case(
            "normal 1e-25",
            point_light([0.0, 0.0, 2.0], constant),
            [0.0; 3],
            [0.0, 0.0, 1e-25],
        ),
        case(
            "normal 1e30",
            point_light([0.0, 0.0, 2.0], constant),
            [0.0; 3],
            [0.0, 0.0, 1e30],
        ),
        case(
            "zero normal",
            point_light([0.0, 0.0, 2.0], constant),
            [0.0; 3],
            [0.0; 3],
        ),
        // Radiance 3e38 twice: the sum overflows to inf, which must stay inf.
        case(
            "huge colors",
            r#"{"gamma":"none","lights":[
                {"kind":"directional","direction":[0,0,-1],"intensity":3e38},
                {"kind":"directional","direction":[0,0,-1],"intensity":3e38}]}"#
                .to_string(),
            [0.0; 3],
            up,
        ),
    ]
}

/// The reference rounded to f32, the best an f32 evaluator can return.
fn expected(scene: &Scene, points: &Points) -> [f64; 3] {
    reference::evaluate(scene, points)[0].map(|r| f64::from(r as f32))
}

fn check(backend: &str, case: &Case, got: [f32; 3], want: [f64; 3]) {
    for c in 0..3 {
        let g = got[c];
        assert!(!g.is_nan(), "{backend} [{}] channel {c}: NaN", case.name);
        if want[c].is_infinite() {
            assert_eq!(
                f64::from(g),
                want[c],
                "{backend} [{}] channel {c}",
                case.name
            );
        } else {
            assert!(
                crate::common::within_tolerance(g, want[c]),
                "{backend} [{}] channel {c}: {g} vs {}",
                case.name,
                want[c]
            );
        }
    }
}

fn scene_and_points(case: &Case) -> (Scene, Points) {
    let scene = Scene::from_json(&case.scene, case.name).expect("valid case scene");
    let mut points = Points::default();
    points.push(case.p, case.n);
    (scene, points)
}

#[test]
fn cpu_is_stable_at_the_extremes() {
    for case in cases() {
        let (scene, points) = scene_and_points(&case);
        let want = expected(&scene, &points);
        for kernel in [Kernel::Uber, Kernel::Specialized] {
            let got = cpu::evaluate_packed(&PackedScene::new(&scene), &points, kernel)[0];
            check(&format!("cpu {}", kernel.name()), &case, got, want);
        }
    }
}

#[test]
fn gpu_is_stable_at_the_extremes() {
    let Some(gpu) = crate::common::gpu("gpu_is_stable_at_the_extremes") else {
        return;
    };
    for case in cases() {
        let (scene, points) = scene_and_points(&case);
        let want = expected(&scene, &points);
        for kernel in [Kernel::Uber, Kernel::Specialized] {
            let got = gpu.evaluate_with(&scene, &points, kernel).unwrap()[0];
            check(&format!("gpu {}", kernel.name()), &case, got, want);
        }
    }
}

/// The precise variant's range checks compiled as branches and as selects
/// (`Gpu::set_branch_free_ranges`, which device gets which by default is in
/// `gpu/ranges.rs`) give the same bits at the extremes, and each is held to the
/// reference; random scenes on random points check the everyday case (half
/// vectors, spots, every attenuation model) too.
#[test]
fn both_forms_of_the_range_checks_give_the_same_bits() {
    if crate::common::gpu("both_forms_of_the_range_checks").is_none() {
        return;
    }
    let mut gpu = lightbench::Gpu::new().unwrap();
    let mut outputs: Vec<Vec<[f32; 3]>> = Vec::new();
    for branch_free in [false, true] {
        gpu.set_branch_free_ranges(branch_free);
        let mut got = Vec::new();
        for case in cases() {
            let (scene, points) = scene_and_points(&case);
            let want = expected(&scene, &points);
            for kernel in [Kernel::Uber, Kernel::Specialized] {
                let g = gpu.evaluate_with(&scene, &points, kernel).unwrap()[0];
                check(
                    &format!("gpu {} selects {branch_free}", kernel.name()),
                    &case,
                    g,
                    want,
                );
                got.push(g);
            }
        }
        let mut rng = crate::common::rng(18);
        for _ in 0..6 {
            let scene = crate::common::random_scene(&mut rng);
            let points = crate::common::random_points(&mut rng, &scene, 500);
            got.extend(gpu.evaluate(&scene, &points).unwrap());
        }
        outputs.push(got);
    }
    assert!(outputs[1].len() > 3000);
    for (i, (a, b)) in outputs[0].iter().zip(&outputs[1]).enumerate() {
        assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "output {i}");
    }
}

/// A subnormal normal: the CPU keeps it; WGSL lets a device flush subnormal
/// inputs to zero, so on the GPU the result must be one of the two defined ones.
#[test]
fn subnormal_normals_are_kept_or_flushed_never_garbage() {
    let case = Case {
        name: "normal 1e-40 (subnormal)",
        scene: point_light([2.0, 0.0, 0.0], r#"{"constant":1}"#),
        p: [0.0; 3],
        n: [1e-40, 0.0, 0.0],
    };
    let (scene, points) = scene_and_points(&case);
    let kept = expected(&scene, &points);
    let mut zero = Points::default();
    zero.push(case.p, [0.0; 3]);
    let flushed = expected(&scene, &zero);
    assert!(
        kept[0] > 0.5 && flushed[0] == 0.0,
        "the two outcomes differ"
    );
    let packed = PackedScene::new(&scene);
    check(
        "cpu",
        &case,
        cpu::evaluate_packed(&packed, &points, Kernel::Specialized)[0],
        kept,
    );
    let Some(gpu) = crate::common::gpu("subnormal_normals") else {
        return;
    };
    let got = gpu.evaluate(&scene, &points).unwrap()[0];
    let is = |want: [f64; 3]| (0..3).all(|c| crate::common::within_tolerance(got[c], want[c]));
    assert!(
        is(kept) || is(flushed),
        "gpu {got:?}: neither kept {kept:?} nor flushed {flushed:?}"
    );
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "subnormal normal on {}: {}",
        gpu.adapter_info().name,
        if is(kept) { "kept" } else { "flushed to zero" }
    );
}

#[test]
fn the_cases_exercise_what_they_claim() {
    // The expectations are not trivially zero: lit where light reaches, inf where
    // the true value overflows f32.
    let lit = |name: &str| {
        let case = cases().into_iter().find(|c| c.name == name).unwrap();
        let (scene, points) = scene_and_points(&case);
        expected(&scene, &points)
    };
    assert_eq!(lit("d=1e-20, 1/d^2")[0], f64::INFINITY);
    assert!((lit("d=1e30, constant")[0] - 0.8).abs() < 1e-6);
    assert!((lit("d=1e30, linear 1e-30")[0] - 0.4).abs() < 1e-6);
    assert!((lit("w overflows f32")[0] - 0.8).abs() < 1e-6);
    assert!((lit("normal 1e-25")[0] - 0.8).abs() < 1e-6);
    assert_eq!(lit("huge colors")[0], f64::INFINITY);
    assert_eq!(lit("light at the point")[0], 0.0);
}

/// A point exactly on a hard cone is lit (the lecture's `>` test of the angle:
/// only a larger angle is dark), in every evaluator. Worked by hand: a spot at
/// the origin with outer 60° (cos 0.5 in f64, exactly 0.5 in f32) and axis
/// normalize(√3, −1, 0), whose f32 y is exactly −1/2; the point (0, −2, 0) lies
/// straight below, so the ray's f32 direction is exactly (0, −1, 0) (2·(1/√4)
/// is exact) and cos_t = 0.5 = cos(outer) exactly. With a white light, a white
/// diffuse material facing it (normal +y) and nothing else, the point's value is
/// n·l = 1; the point one f32 step to the side, (2⁻²², −2, 0), is outside: 0.
#[test]
fn a_point_exactly_on_a_hard_cone_is_lit_everywhere() {
    let scene = Scene::from_json(
        r#"{"gamma": "none", "ambient": [0, 0, 0],
            "material": {"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [0, 0, 0]},
            "lights": [{"kind": "spot", "position": [0, 0, 0],
                        "direction": [1.7320508075688772, -1, 0], "outer_deg": 60,
                        "attenuation": {"constant": 1}}]}"#,
        "edge.json",
    )
    .unwrap();
    let mut points = Points::with_capacity(2);
    points.push([0.0, -2.0, 0.0], [0.0, 1.0, 0.0]);
    // Away from the axis's side: the angle grows past 60°.
    points.push([-(2.0f32.powi(-22)), -2.0, 0.0], [0.0, 1.0, 0.0]);
    let want = [1.0, 0.0];
    let packed = PackedScene::new(&scene);
    let mut results: Vec<(String, Vec<[f64; 3]>)> =
        vec![("reference".into(), reference::evaluate(&scene, &points))];
    let widen = |v: Vec<[f32; 3]>| v.iter().map(|c| c.map(f64::from)).collect::<Vec<_>>();
    for kernel in [Kernel::Uber, Kernel::Specialized] {
        results.push((
            format!("cpu {kernel:?}"),
            widen(cpu::evaluate_packed(&packed, &points, kernel)),
        ));
    }
    results.push((
        "cpu-simd".into(),
        widen(lightbench::eval::cpu_simd::evaluate_packed(
            &packed, &points,
        )),
    ));
    if let Some(g) = crate::common::gpu("a point on a hard cone, gpu") {
        for kernel in [Kernel::Uber, Kernel::Specialized] {
            let v = g.evaluate_with(&scene, &points, kernel).unwrap();
            results.push((format!("gpu {kernel:?}"), widen(v)));
        }
    }
    for (name, colors) in results {
        for (i, (got, want)) in crate::common::paired(&name, &colors, &want) {
            for (c, x) in got.iter().enumerate() {
                // Lit: n·l = 1 within an f32 rounding of the normalizations.
                assert!(
                    (x - want).abs() <= 1e-6,
                    "{name} point {i} channel {c}: {x} (want {want})"
                );
            }
        }
    }
}
