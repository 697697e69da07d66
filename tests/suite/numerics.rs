//! The extreme-case suite, the derived bounds and `validate`: every case
//! on cpu and gpu with every variant, a planted error that must be caught, the
//! device probes, and the bounds on random scenes.

use crate::common::{gpu, random_points, random_scene, rng};
use lightbench::eval::cpu;
use lightbench::eval::reference;
use lightbench::input::suite::{self, Case};
use lightbench::kernel::features::{Kernel, Numerics, Variant};
use lightbench::kernel::pack::PackedScene;
use lightbench::numerics::bounds;
use lightbench::study::validate::{self, ValidateOptions, Verdict};

fn case(name: &str) -> Case {
    suite::cases()
        .into_iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no suite case {name}"))
}

/// Runs one case on cpu (always) and gpu (when there is one, else a loud SKIP of
/// that half) with every kernel and numerics variant, and asserts its verdicts:
/// precise and compensated pass, lecture and fast never fail (they may be out of
/// their range), nothing is NaN, and a known answer is the reference's.
fn check_case(name: &str) {
    let case = case(name);
    if let Some(exact) = &case.exact {
        let r = reference::evaluate(&case.scene, &case.points);
        for (i, (r, e)) in crate::common::paired(name, &r, exact) {
            for c in 0..3 {
                // The f64 textbook formulas on these inputs round only in the 16th digit.
                let ok = if e[c].is_infinite() {
                    // +inf in f32: the model's value exceeds the largest f32.
                    r[c] > f64::from(f32::MAX)
                } else {
                    (r[c] - e[c]).abs() <= 1e-12 * e[c].abs().max(1.0)
                };
                assert!(
                    ok,
                    "{name}: point {i} channel {c}: reference {} != known {}",
                    r[c], e[c]
                );
            }
        }
    }
    let g = gpu(&format!("suite case {name} on the gpu"));
    let report = validate::run(
        std::slice::from_ref(&case),
        &crate::common::f32_backends(g),
        &ValidateOptions::default(),
    )
    .expect("validate runs");
    let backends = if g.is_some() { 2 } else { 1 };
    // cpu-simd has the specialized precise kernel only.
    assert_eq!(report.results.len(), backends * 2 * Numerics::ALL.len() + 1);
    assert!(report.results.iter().any(|r| r.backend == "cpu-simd"));
    for r in &report.results {
        let what = format!("{name} / {} / {}", r.backend, r.variant);
        assert_eq!(r.nan, 0, "{what}: NaN: {:?}", r.failure);
        assert_ne!(r.verdict, Verdict::Fail, "{what}: {:?}", r.failure);
        if r.numerics == "precise" || r.numerics == "compensated" {
            assert_eq!(r.verdict, Verdict::Pass, "{what}: {r:?}");
            assert_eq!(r.unbounded, 0, "{what}");
        }
        assert_eq!(r.channels, 3 * case.points.len(), "{what}");
    }
}

macro_rules! suite_tests {
    ($($test:ident => $name:literal,)*) => {
        $(
            #[test]
            fn $test() {
                check_case($name);
            }
        )*

        #[test]
        fn every_suite_case_has_a_test() {
            let tested = [$($name),*];
            for c in suite::cases() {
                assert!(tested.contains(&c.name), "suite case {} has no test", c.name);
            }
            assert_eq!(tested.len(), suite::cases().len());
        }
    };
}

suite_tests! {
    case_d_0 => "d=0",
    case_d_1e_minus20 => "d=1e-20",
    case_d_1e19 => "d=1e19",
    case_d_1e30 => "d=1e30",
    case_k_unit => "k=(1,0,0)",
    case_k_1e_minus30 => "k=1e-30",
    case_k_1e30 => "k=1e30",
    case_inverse_square => "inverse-square near 0",
    case_zero_normal => "zero normal",
    case_unnormalized_normals => "unnormalized normals",
    case_subnormal_normal => "subnormal normal",
    case_ndotl_zero => "n.l=±0",
    case_grazing => "grazing",
    case_cone_0 => "cone 0°",
    case_cone_90 => "cone 90°",
    case_cone_179_9 => "cone 179.9°",
    case_cone_180 => "cone 180°",
    case_inner_equals_outer => "inner == outer",
    case_smooth_edge => "smooth edge",
    case_hard_cone_ulp => "hard cone ±1 ulp",
    case_shininess_0 => "shininess 0",
    case_shininess_1e_minus6 => "shininess 1e-6",
    case_shininess_128 => "shininess 128",
    case_shininess_2048 => "shininess 2048",
    case_shininess_1e6 => "shininess 1e6",
    case_pow_0_0 => "pow(0,0)",
    case_camera_at_point => "camera at the point",
    case_color_0 => "color 0",
    case_color_inf => "color 1e30 -> inf",
    case_gamma_of_0 => "gamma of 0",
    case_gamma_above_1 => "gamma of >1",
    case_gamma_2_2 => "gamma 2.2",
    case_position_1e6 => "position 1e6",
    case_position_1e7 => "position 1e7",
    case_bright_and_dim => "1 bright + 4095 dim",
    case_windowed_far => "windowed far",
    case_windowed_near => "windowed near",
    case_inverse_square_overflow => "inverse-square overflow",
    case_threejs_decay_0 => "three.js decay 0",
    case_exposure_quarter => "exposure 1/4",
    case_ev100_srgb => "EV100 under sRGB",
}

/// The specular term's binary powering (`whole_power`, every variant but the
/// lecture's) stays inside the interval the bounds keep for pow, which is WGSL's
/// allowance for exp2(n·log2 x) (docs/numerics.md): so validate's bounds hold for it
/// unchanged. Bases from 2^-20 to just above 1 (a cosine's rounding), exponents from
/// 1 to 65536, results down into the subnormals.
#[test]
fn binary_powering_stays_within_the_pow_bound() {
    let mut bases: Vec<f32> = (0..=400)
        .map(|i| 2f32.powf(-20.0 * i as f32 / 400.0))
        .collect();
    bases.extend((1..=8).flat_map(|k| {
        [
            f32::from_bits(1.0f32.to_bits() - k),
            f32::from_bits(1.0f32.to_bits() + k),
        ]
    }));
    bases.extend([0.7, 0.9, 0.99, 0.999, 0.5, 0.25]);
    let exponents = [
        1u32, 2, 3, 5, 7, 8, 16, 31, 32, 33, 64, 100, 127, 128, 129, 255, 256, 1000, 4096, 65535,
        65536,
    ];
    let mut checked = 0;
    for &n in &exponents {
        for &x in &bases {
            let got = f64::from(cpu::whole_power(x, n));
            for numerics in [Numerics::Precise, Numerics::Fast] {
                let bound = bounds::pow0(
                    numerics,
                    bounds::Iv::point(f64::from(x)),
                    f64::from(n),
                    false,
                );
                assert!(
                    bound.contains(got),
                    "{numerics:?}: {x:e}^{n} = {got:e} outside [{:e}, {:e}]",
                    bound.lo,
                    bound.hi
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 15_000);
    // The check can fail: pow(0.99, 256) allows about 8.6e-5 relative (5.6·n·u),
    // so a powering that erred by 20·n·u would be outside it.
    let x = 0.99f32;
    let exact = f64::from(x).powi(256);
    let off = exact * (1.0 + 20.0 * 256.0 * bounds::U);
    let bound = bounds::pow0(
        Numerics::Precise,
        bounds::Iv::point(f64::from(x)),
        256.0,
        false,
    );
    assert!(
        !bound.contains(off),
        "[{:e}, {:e}] holds {off:e}",
        bound.lo,
        bound.hi
    );
}

#[test]
fn a_planted_attenuation_error_of_1e_minus3_fails_validate_on_every_backend() {
    let g = gpu("planted error on the gpu");
    let options = ValidateOptions {
        kernels: vec![Kernel::Specialized],
        numerics: vec![Numerics::Precise],
        planted_attenuation_error: Some(1e-3),
    };
    let backends = crate::common::f32_backends(g);
    let report = validate::run(&suite::cases(), &backends, &options).unwrap();
    // The backends asked for, not those found in the results: one that did not
    // run must fail here rather than drop out of the check.
    for b in backends.iter().map(|b| b.describe()) {
        let b = b.as_str();
        assert!(
            report.results.iter().any(|r| r.backend == b),
            "{b} did not run"
        );
        let failed: Vec<&str> = report
            .results
            .iter()
            .filter(|r| r.backend == b && r.verdict == Verdict::Fail)
            .map(|r| r.case.as_str())
            .collect();
        // Every case with a lit, attenuated point at a moderate distance must catch it.
        for must in [
            "k=1e-30",
            "k=1e30",
            "inverse-square near 0",
            "gamma 2.2",
            "position 1e6",
        ] {
            assert!(
                failed.contains(&must),
                "{b}: {must} not caught; failed: {failed:?}"
            );
        }
    }
}

#[test]
fn the_device_probe_sees_a_surviving_compensated_sum() {
    let cpu = lightbench::eval::cpu::probe::cpu_behaviour();
    assert!(cpu.compensated_sum_survives(), "{cpu:?}");
    assert_eq!(cpu.plain_kahan_sum, lightbench::gpu::PROBE_EXACT_SUM);
    assert_eq!(cpu.naive_sum, 1.0);
    assert_eq!(cpu.pow_0_0, 1.0);
    assert!(cpu.acos_above_1.is_nan());
    let Some(g) = gpu("device probe") else { return };
    let b = g.probe().unwrap();
    // WGSL addition is correctly rounded: 1 + 2^-25 is 1, 1024 times.
    assert_eq!(b.naive_sum, 1.0, "{b:?}");
    // The kernels' compensated sum must survive this device's compiler, or the
    // compensated variant is naive here.
    assert!(b.compensated_sum_survives(), "{b:?}");
}

#[test]
fn compensated_accumulation_removes_the_sum_error_on_every_backend() {
    // 1 + 4095 × 5e-5 summed in f32: every naive addition rounds down by about
    // 0.4 ULP, 1.7e-4 relative in all; the compensated sum is within a few u.
    let case = case("1 bright + 4095 dim");
    let exact = reference::evaluate(&case.scene, &case.points)[0][0];
    let packed = PackedScene::new(&case.scene);
    let rel = |x: f32| (f64::from(x) - exact).abs() / exact;
    let mut values = vec![];
    for n in [Numerics::Precise, Numerics::Compensated] {
        let v = Variant::new(Kernel::Specialized, n);
        values.push((
            "cpu",
            n,
            cpu::evaluate_packed(&packed, &case.points, v)[0][0],
        ));
        if let Some(g) = gpu("compensated sum on the gpu") {
            values.push((
                "gpu",
                n,
                g.evaluate_with(&case.scene, &case.points, v).unwrap()[0][0],
            ));
        }
    }
    for (backend, n, x) in values {
        match n {
            Numerics::Precise => assert!(rel(x) > 1e-5, "{backend}: naive {x} ~ {exact}"),
            _ => assert!(
                rel(x) < 4.0 * bounds::U,
                "{backend}: compensated {x} vs {exact}"
            ),
        }
    }
}

#[test]
fn every_variant_stays_within_its_bounds_on_random_scenes_without_nan() {
    let g = gpu("bounds on random scenes");
    let mut checked = 0usize;
    for seed in 0..16 {
        let mut r = rng(500 + seed);
        let scene = random_scene(&mut r);
        let points = random_points(&mut r, &scene, 1500);
        let packed = PackedScene::new(&scene);
        let reference = reference::evaluate(&scene, &points);
        for n in Numerics::ALL {
            let bound = validate::case_bounds(&scene, &points, n);
            let v = Variant::new(Kernel::Specialized, n);
            let mut backends = vec![("cpu", cpu::evaluate_packed(&packed, &points, v))];
            if n == Numerics::Precise {
                // Every cpu-simd path this CPU has (16 lanes, 8, the SSE2 baseline).
                use lightbench::eval::cpu_simd::{evaluate_packed_at, Width};
                for w in Width::available() {
                    backends.push((w.name(), evaluate_packed_at(&packed, &points, w)));
                }
            }
            if let Some(g) = g {
                backends.push(("gpu", g.evaluate_with(&scene, &points, v).unwrap()));
            }
            for (name, values) in &backends {
                assert_eq!(values.len(), bound.len(), "{name} seed {seed}: row count");
            }
            for (i, b) in bound.iter().enumerate() {
                for c in 0..3 {
                    let iv = b.channels[c];
                    // Every finite input here is in every variant's range.
                    assert!(iv.is_bounded(), "seed {seed} {n:?} point {i}: no bound");
                    assert!(
                        iv.contains(reference[i][c]),
                        "seed {seed} {n:?} point {i} ch {c}: reference {} outside {iv:?}",
                        reference[i][c]
                    );
                    for (name, values) in &backends {
                        let x = values[i][c];
                        assert!(!x.is_nan(), "{name} seed {seed} {n:?} point {i}: NaN");
                        assert!(
                            iv.contains(x.into()),
                            "{name} seed {seed} {n:?} point {i} ch {c}: {x} outside {iv:?} (reference {})",
                            reference[i][c]
                        );
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 100_000, "{checked}");
}

#[test]
fn the_precise_bound_is_tight_where_nothing_is_ill_conditioned() {
    // One point light at d = 2 with attenuation, gamma none: the bound must be a
    // few dozen u wide, far below the 1e-3 a planted error adds.
    let case = case("k=1e-30");
    let b = validate::case_bounds(&case.scene, &case.points, Numerics::Precise);
    let r = reference::evaluate(&case.scene, &case.points);
    for (_, (b, r)) in crate::common::paired("k=1e-30", &b, &r) {
        for (iv, &r) in b.channels.iter().zip(r) {
            let rel = iv.radius_about(r) / r;
            assert!(rel < 1e-5, "relative half-width {rel:e}");
        }
    }
}

#[test]
fn a_scene_beyond_the_devices_loop_budget_is_split_or_refused_never_truncated() {
    let Some(g) = gpu("loop budget") else { return };
    let Some(budget) = g.loop_budget().unwrap() else {
        // No limit on this device: a 65536-light scene must then evaluate like the cpu.
        let (scene, points) = validate::accumulation_case(65536);
        let c = cpu::evaluate_packed(&PackedScene::new(&scene), &points, Kernel::Specialized);
        let v = g
            .evaluate_with(&scene, &points, Kernel::Specialized)
            .unwrap();
        assert_eq!(c, v);
        return;
    };
    // llvmpipe ends every loop once an invocation has run 65535 iterations.
    assert_eq!(budget, 65535, "an unexpected budget");
    // Per vertex, one light past it splits the loop into two passes: still the
    // cpu's sum, in its order, bit for bit (no truncation).
    let (scene, points) = validate::accumulation_case(budget as usize + 1);
    let c = cpu::evaluate_packed(&PackedScene::new(&scene), &points, Kernel::Specialized);
    let job = g.upload_with(&scene, &points, Kernel::Specialized).unwrap();
    assert_eq!(job.passes(), 2);
    job.dispatch().unwrap();
    assert_eq!(c, job.read().unwrap());
    // Per texel the same: two passes, the cpu's sum bit for bit.
    let gbuffer = lightbench::input::gbuffer::GBuffer::from_points(&points, 8);
    let options = lightbench::gpu::TexelOptions::default();
    let job = g.upload_texels(&scene, &gbuffer, &options).unwrap();
    assert_eq!(job.passes(), 2);
    job.dispatch().unwrap();
    let texels = job.read().unwrap().rgb().unwrap();
    let on_cpu = cpu::evaluate_texels(&PackedScene::new(&scene), &gbuffer, Kernel::Specialized);
    assert_eq!(texels, on_cpu);
    // Culled shading loops over every directional light (they are never
    // culled): refused, naming the loop limit, rather than truncated.
    let bins = lightbench::cull::bin_points(&points);
    let mut culled = g
        .upload_culled(
            &scene,
            &points,
            &bins,
            &lightbench::cull::CullOptions::new(1e-3),
        )
        .unwrap();
    let e = culled.build_lists().expect_err("must refuse");
    assert!(e.to_string().contains("loop"), "{e}");
    // At the budget the naive sum is computed in the cpu's order, bit for bit.
    let (scene, points) = validate::accumulation_case(budget as usize);
    let c = cpu::evaluate_packed(&PackedScene::new(&scene), &points, Kernel::Specialized);
    let v = g
        .evaluate_with(&scene, &points, Kernel::Specialized)
        .unwrap();
    assert_eq!(c, v);
}

#[test]
fn the_accumulation_study_shows_the_compensated_sum_ahead_from_256_lights() {
    let g = gpu("accumulation study");
    let counts = [16, 256, 4096, 65535];
    let rows = validate::accumulation_study(g, &counts).unwrap();
    assert_eq!(rows.len(), counts.len());
    // Every count is within every known device's loop budget (llvmpipe's 65535),
    // so with a gpu each row has its gpu result.
    for (r, &n) in rows.iter().zip(&counts) {
        assert_eq!(r.lights, n);
        // Higham's γ(n) = n·u/(1 − n·u), u = 2^-24, computed here: the naive sum
        // of n positive terms is within γ(n − 1)·Σx ≤ γ(n)·Σx in any order.
        let nu = n as f64 / 16_777_216.0;
        let gamma = nu / (1.0 - nu);
        assert!(
            (r.naive_bound - gamma).abs() <= 1e-12 * gamma,
            "n {n}: the study's bound {:e} is not γ(n) = {gamma:e}",
            r.naive_bound
        );
        let mut pairs = vec![("cpu", r.cpu)];
        match (g, r.gpu) {
            (Some(_), Some(gpu)) => pairs.push(("gpu", gpu)),
            (Some(_), None) => panic!("n {}: the gpu did not run", r.lights),
            (None, _) => {}
        }
        for (backend, [naive, compensated]) in pairs {
            // Both within the naive bound; the compensated one within a few u.
            assert!(
                naive <= gamma,
                "{backend} n {n}: {naive:e} above γ(n) {gamma:e}"
            );
            assert!(
                compensated <= 4.0 * bounds::U,
                "{backend} n {}: {compensated:e}",
                r.lights
            );
            if r.lights >= 256 {
                assert!(
                    compensated < naive,
                    "{backend} n {}: {compensated:e} vs {naive:e}",
                    r.lights
                );
            }
        }
    }
}
