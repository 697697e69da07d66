//! Each preset against values computed by hand from that system's published
//! formula (README, "Light models"), on every backend; the opengl preset against
//! an independent implementation of OpenGL 1.x fixed-function lighting.

use crate::common::{gpu, near_hard_cone_edge, rng, within_tolerance};
use glam::DVec3;
use lightbench::eval::cpu;
use lightbench::eval::cpu_simd;
use lightbench::eval::reference;
use lightbench::kernel::features::{Kernel, Numerics, Variant};
use lightbench::kernel::pack::PackedScene;
use lightbench::scene::{LightSource, Scene};
use lightbench::Points;
use rand::Rng;

/// Every evaluator's colors: (name, colors widened to f64).
fn all_backends(scene: &Scene, points: &Points) -> Vec<(String, Vec<[f64; 3]>)> {
    let widen = |c: Vec<[f32; 3]>| c.iter().map(|x| x.map(f64::from)).collect::<Vec<_>>();
    let packed = PackedScene::new(scene);
    let mut out = vec![
        ("reference".to_string(), reference::evaluate(scene, points)),
        ("cpu".into(), widen(cpu::evaluate(scene, points))),
        (
            "cpu uber".into(),
            widen(cpu::evaluate_packed(&packed, points, Kernel::Uber)),
        ),
        (
            "cpu-simd".into(),
            widen(cpu_simd::evaluate_packed(&packed, points)),
        ),
    ];
    if let Some(g) = gpu("presets") {
        for variant in [
            Variant::new(Kernel::Specialized, Numerics::Precise),
            Variant::new(Kernel::Uber, Numerics::Precise),
            // (The lecture and fast variants trade accuracy by design, acos/cos
            // and polynomial pow: they are held to their derived bounds in
            // tests/suite/numerics.rs, not to the agreement bound.)
            Variant::new(Kernel::Specialized, Numerics::Compensated),
        ] {
            let colors = g.evaluate_with(scene, points, variant).unwrap();
            out.push((format!("gpu {}", variant.name()), widen(colors)));
        }
    }
    out
}

/// One light seen from a point at the origin with normal +z: diffuse 1, no
/// specular, no ambient, linear output, so the red channel is intensity × the
/// light's attenuation × its spot factor × n·l.
fn single_light(preset: &str, light: &str) -> Scene {
    let json = format!(
        r#"{{"preset": "{preset}", "gamma": "none", "camera": [0, 0, 10],
            "material": {{"diffuse": [1, 1, 1], "specular": [0, 0, 0]}},
            "lights": [{light}]}}"#
    );
    Scene::from_json(&json, "hand.json").unwrap()
}

fn origin_up() -> Points {
    let mut p = Points::with_capacity(1);
    p.push([0.0; 3], [0.0, 0.0, 1.0]);
    p
}

/// A point light straight above at height d.
fn point_at(d: f32, attenuation: &str) -> String {
    format!(r#"{{"kind": "point", "position": [0, 0, {d}], "attenuation": {attenuation}}}"#)
}

/// A spot light 2 above the point whose axis is `angle_deg` off the ray to it (n·l = 1).
fn spot_off_axis(angle_deg: f64, cone: &str, attenuation: &str) -> String {
    let a = angle_deg.to_radians();
    format!(
        r#"{{"kind": "spot", "position": [0, 0, 2], "direction": [{}, 0, {}], {cone},
            "attenuation": {attenuation}}}"#,
        a.sin(),
        -a.cos()
    )
}

/// Checks the red channel on every backend: the reference to 1e-12 relative (the
/// formulas below take the inputs as the evaluators read them, rounded to f32, so
/// only f64 rounding separates the two), the f32 paths within the agreement bound
/// (1e-4 relative + 1e-6).
fn check(what: &str, scene: &Scene, expected: f64) {
    for (backend, colors) in all_backends(scene, &origin_up()) {
        let got = colors[0][0];
        let ok = if backend == "reference" {
            (got - expected).abs() <= 1e-12 * expected.abs()
        } else {
            within_tolerance(got as f32, expected)
        };
        assert!(
            ok,
            "{what}: {backend} gives {got:e}, the formula {expected:e}"
        );
    }
}

fn cosd(deg: f64) -> f64 {
    deg.to_radians().cos()
}

/// A scene-file number as every evaluator reads it: rounded to f32.
fn r32(x: f64) -> f64 {
    f64::from(x as f32)
}

/// cos of the angle between `spot_off_axis`'s axis and the ray to the point, from
/// the axis as read (each component rounded to f32).
fn cd(angle_deg: f64) -> f64 {
    let a = angle_deg.to_radians();
    let (x, z) = (r32(a.sin()), r32(-a.cos()));
    -z / (x * x + z * z).sqrt()
}

#[test]
fn lecture_and_opengl_polynomial_attenuation() {
    let k = r#"{"constant": 1, "linear": 0.1, "quadratic": 0.01}"#;
    for preset in ["lecture", "opengl", "learnopengl"] {
        let (k1, k2) = (r32(0.1), r32(0.01));
        // 1/(1 + 0.1·2 + 0.01·4) ≈ 1/1.24
        check(
            preset,
            &single_light(preset, &point_at(2.0, k)),
            1.0 / (1.0 + 2.0 * k1 + 4.0 * k2),
        );
        // 1/(1 + 0.1·10 + 0.01·100) ≈ 1/3
        check(
            preset,
            &single_light(preset, &point_at(10.0, k)),
            1.0 / (1.0 + 10.0 * k1 + 100.0 * k2),
        );
    }
    // LearnOpenGL's table, distance 50: (1, 0.09, 0.032) at d = 5: 1/(1 + 0.45 + 0.8).
    let ogre = r#"{"constant": 1, "linear": 0.09, "quadratic": 0.032}"#;
    check(
        "learnopengl",
        &single_light("learnopengl", &point_at(5.0, ogre)),
        1.0 / (1.0 + 5.0 * r32(0.09) + 25.0 * r32(0.032)),
    );
}

#[test]
fn gltf_inverse_square_with_the_range_window() {
    let ranged = r#"{"range": 4}"#;
    // clamp(1 − (d/range)⁴, 0, 1) / d²
    let s = |d: f32, a: &str| single_light("gltf", &point_at(d, a));
    check("gltf d=2", &s(2.0, ranged), (1.0 - 0.5f64.powi(4)) / 4.0);
    check("gltf d=1", &s(1.0, ranged), (1.0 - 0.25f64.powi(4)) / 1.0);
    let d = r32(0.1);
    check(
        "gltf d=0.1",
        &s(0.1, ranged),
        (1.0 - (d / 4.0).powi(4)) / (d * d),
    );
    check("gltf at the range", &s(4.0, ranged), 0.0);
    check("gltf beyond the range", &s(5.0, ranged), 0.0);
    // Without a range: 1/d².
    check("gltf no range", &s(3.0, "{}"), 1.0 / 9.0);
}

#[test]
fn filament_and_bevy_windowed_with_the_near_clamp() {
    let ranged = r#"{"range": 4}"#;
    // clamp(1 − (d²/r²)², 0, 1)² / max(d², 1e-4)
    let w = |d: f64| (1.0 - (d * d / 16.0).powi(2)).clamp(0.0, 1.0).powi(2);
    for (preset, scale) in [
        ("filament", 1.0),
        // Bevy premultiplies point and spot colors by intensity/(4π).
        // (The factor is applied to the f32 intensity, so it is rounded like it.)
        ("bevy", f64::from(1.0 / (4.0 * std::f32::consts::PI))),
    ] {
        let s = |d: f32| single_light(preset, &point_at(d, ranged));
        check(preset, &s(2.0), scale * w(2.0) / 4.0);
        check(preset, &s(3.5), scale * w(3.5) / 12.25);
        check(preset, &s(4.5), 0.0);
        // Inside 1 cm the denominator is clamped at 1e-4.
        check(preset, &s(0.005), scale * w(r32(0.005)) / 1e-4);
    }
    // Without a range the default (20) applies.
    let d = 3.0f64;
    check(
        "filament default range",
        &single_light("filament", &point_at(3.0, "{}")),
        (1.0 - (d * d / 400.0).powi(2)).powi(2) / 9.0,
    );
}

#[test]
fn threejs_decay_and_distance() {
    // 1/max(d^decay, 0.01) · clamp(1 − (d/distance)⁴, 0, 1)²
    let w = |d: f64, dist: f64| (1.0 - (d / dist).powi(4)).clamp(0.0, 1.0).powi(2);
    let s = |d: f32, a: &str| single_light("threejs", &point_at(d, a));
    check(
        "threejs decay 2",
        &s(2.0, r#"{"range": 4}"#),
        w(2.0, 4.0) / 4.0,
    );
    check(
        "threejs decay 1",
        &s(2.0, r#"{"range": 4, "decay": 1}"#),
        w(2.0, 4.0) / 2.0,
    );
    check(
        "threejs decay 1.5",
        &s(3.0, r#"{"range": 5, "decay": 1.5}"#),
        w(3.0, 5.0) / 3f64.powf(1.5),
    );
    // No distance: no window; near the light the 0.01 floor.
    check("threejs no distance", &s(6.0, "{}"), 1.0 / 36.0);
    check("threejs near floor", &s(0.05, "{}"), 100.0);
}

#[test]
fn spot_edge_profiles_by_system() {
    // Unit attenuation where the system allows it, so the spot factor stands alone.
    let unit = r#"{"constant": 1, "linear": 0, "quadratic": 0}"#;
    let cone = r#""outer_deg": 30, "inner_deg": 20"#;
    let t = |a: f64| ((cd(a) - cosd(30.0)) / (cosd(20.0) - cosd(30.0))).clamp(0.0, 1.0);
    for angle in [10.0, 22.0, 25.0, 29.0, 31.0] {
        let tt = t(angle);
        // The lecture: smoothstep; LearnOpenGL: the linear ramp.
        check(
            "lecture smoothstep",
            &single_light("lecture", &spot_off_axis(angle, cone, unit)),
            tt * tt * (3.0 - 2.0 * tt),
        );
        check(
            "learnopengl linear",
            &single_light("learnopengl", &spot_off_axis(angle, cone, unit)),
            tt,
        );
        // glTF: clamp(cd·scale + offset, 0, 1)² at d = 2 with 1/d² = 1/4.
        check(
            "gltf squared",
            &single_light("gltf", &spot_off_axis(angle, cone, "{}")),
            tt * tt / 4.0,
        );
        // three.js: smoothstep(cos outer, cos inner, cd) (decay 2, no distance: 1/4).
        check(
            "threejs smoothstep",
            &single_light("threejs", &spot_off_axis(angle, cone, "{}")),
            tt * tt * (3.0 - 2.0 * tt) / 4.0,
        );
        // OpenGL: hard cutoff at 30°, times max(cd, 0)^exponent.
        let gl = r#""outer_deg": 30, "exponent": 8"#;
        check(
            "opengl exponent",
            &single_light("opengl", &spot_off_axis(angle, gl, unit)),
            if angle <= 30.0 {
                cd(angle).powi(8)
            } else {
                0.0
            },
        );
    }
}

#[test]
fn degenerate_and_wide_cones_are_clamped_as_each_system_does() {
    // glTF with inner == outer: the width is floored at 0.001 in cosine, so just
    // inside the cone the factor rises over 0.001.
    let equal = r#""outer_deg": 30, "inner_deg": 30"#;
    let a = 29.99f64;
    // The width floor 0.001 is the preset's f32.
    let t = ((cd(a) - cosd(30.0)) / r32(0.001)).clamp(0.0, 1.0);
    check(
        "gltf equal cones",
        &single_light("gltf", &spot_off_axis(a, equal, "{}")),
        t * t / 4.0,
    );
    // Filament floors at 1/1024, Bevy at 1e-4.
    let tf = ((cd(a) - cosd(30.0)) * 1024.0).clamp(0.0, 1.0);
    check(
        "filament equal cones",
        &single_light("filament", &spot_off_axis(a, equal, r#"{"range": 100}"#)),
        tf * tf * (1.0 - (4.0f64 / 10000.0).powi(2)).powi(2) / 4.0,
    );
    // A cone wider than 90° is clamped to 90°: a point 100° off the axis is dark
    // for glTF, lit by the lecture's hard cone of 120°.
    let wide = r#""outer_deg": 120"#;
    let unit = r#"{"constant": 1, "linear": 0, "quadratic": 0}"#;
    let s = single_light("gltf", &spot_off_axis(100.0, wide, "{}"));
    let LightSource::Spot { cone, .. } = s.lights[0].source else {
        unreachable!()
    };
    assert_eq!(cone.outer_deg, 90.0);
    check("gltf clamps to 90", &s, 0.0);
    // n·l = 1 and the lecture's hard cone: lit.
    check(
        "lecture keeps 120",
        &single_light(
            "lecture",
            &spot_off_axis(100.0, r#""outer_deg": 120, "profile": "hard""#, unit),
        ),
        1.0,
    );
    // OpenGL rejects a cutoff outside [0, 90] ∪ {180}; 180 means no spot at all.
    let e = Scene::from_json(
        &format!(
            r#"{{"preset": "opengl", "lights": [{}]}}"#,
            spot_off_axis(0.0, wide, unit)
        ),
        "gl.json",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("gl.json: lights[0].outer_deg: the opengl preset allows [0, 90] or 180"),
        "{e}"
    );
    let all_around = r#""outer_deg": 180, "exponent": 50"#;
    check(
        "opengl cutoff 180",
        &single_light("opengl", &spot_off_axis(170.0, all_around, unit)),
        1.0,
    );
}

#[test]
fn presets_choose_transfer_and_specular() {
    let json = |preset: &str| format!(r#"{{"preset": "{preset}"}}"#);
    let scene = |p: &str| Scene::from_json(&json(p), "p.json").unwrap();
    use lightbench::scene::{Gamma, SpecularModel};
    assert_eq!(scene("lecture").gamma, Gamma::default());
    assert_eq!(scene("lecture").specular_model, SpecularModel::Phong);
    assert_eq!(scene("opengl").gamma, Gamma::None);
    assert_eq!(scene("opengl").specular_model, SpecularModel::Blinn);
    assert_eq!(scene("gltf").gamma, Gamma::None);
    for p in ["filament", "bevy", "threejs"] {
        assert_eq!(scene(p).gamma, Gamma::Srgb, "{p}");
    }
    // What the file writes wins over the preset.
    let s = Scene::from_json(
        r#"{"preset": "threejs", "gamma": "none", "specular_model": "phong"}"#,
        "p.json",
    )
    .unwrap();
    assert_eq!(
        (s.gamma, s.specular_model),
        (Gamma::None, SpecularModel::Phong)
    );
    // sRGB of a linear 0.2: 1.055·0.2^(1/2.4) − 0.055 (IEC 61966-2-1).
    let lit = Scene::from_json(
        r#"{"preset": "filament", "material": {"diffuse": [0.2, 0.2, 0.2]},
            "lights": [{"kind": "directional", "direction": [0, 0, -1]}]}"#,
        "p.json",
    )
    .unwrap();
    let expected = 1.055 * r32(0.2).powf(1.0 / 2.4) - 0.055;
    check("filament srgb", &lit, expected);
    let e = Scene::from_json(r#"{"preset": "unreal"}"#, "p.json")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("p.json: preset: unknown preset \"unreal\" (expected \"lecture\""),
        "{e}"
    );
}

/// OpenGL 2.1 §2.14.1 for one vertex, written from the specification (not from
/// lightbench's code): c = e + a_cm·a_cs + Σ att·spot·(d_cm·d_cl·max(n·l, 0) +
/// s_cm·s_cl·max(n·h, 0)^s), h = normalize(l + v) with a local viewer, the
/// specular term only where n·l > 0 (the LIT instruction Mesa's fixed-function
/// program uses; the specification's f_i is 1 for n·l ≠ 0), att = 1/(kc + kl·d +
/// kq·d²) for positioned lights and 1 for directional ones, spot = (−l·s)^e inside
/// the cutoff (1 for a cutoff of 180), 0 outside. Per-light ambient colors are 0
/// (lightbench's scene ambient is global); each light's diffuse and specular colors
/// are its color × intensity. The pipeline then clamps to [0, 1]; that is left out
/// here so that an error above 1 shows (clamping is 1-Lipschitz: agreement before
/// it implies agreement after).
fn opengl_fixed_function(scene: &Scene, p: DVec3, n: DVec3) -> [f64; 3] {
    let v3 = |a: [f32; 3]| DVec3::new(a[0].into(), a[1].into(), a[2].into());
    let m = &scene.material;
    let n = n.normalize();
    let eye = (v3(scene.camera) - p).normalize();
    let mut c = v3(m.emissive) + v3(m.ambient) * v3(scene.ambient);
    for light in &scene.lights {
        let col = v3(light.color) * f64::from(light.intensity);
        let (vp, att, spot) = match light.source {
            LightSource::Directional { direction } => (-v3(direction).normalize(), 1.0, 1.0),
            LightSource::Point {
                position,
                attenuation,
            }
            | LightSource::Spot {
                position,
                attenuation,
                ..
            } => {
                let lightbench::scene::Attenuation::Polynomial {
                    constant,
                    linear,
                    quadratic,
                } = attenuation
                else {
                    panic!("opengl lights are polynomial")
                };
                let w = v3(position) - p;
                let d = w.length();
                let att = 1.0
                    / (f64::from(constant) + f64::from(linear) * d + f64::from(quadratic) * d * d);
                let vp = w / d;
                let spot = match light.source {
                    LightSource::Spot {
                        direction, cone, ..
                    } if cone.outer_deg != 180.0 => {
                        let cd = (-vp).dot(v3(direction).normalize());
                        if cd >= f64::from(cone.outer_deg).to_radians().cos() {
                            cd.max(0.0).powf(cone.exponent.into())
                        } else {
                            0.0
                        }
                    }
                    _ => 1.0,
                };
                (vp, att, spot)
            }
        };
        let ndl = n.dot(vp);
        if ndl <= 0.0 {
            continue;
        }
        let h = (vp + eye).normalize();
        let spec = n.dot(h).max(0.0).powf(m.shininess.into());
        c += att * spot * col * (v3(m.diffuse) * ndl + v3(m.specular) * spec);
    }
    [c.x, c.y, c.z]
}

/// A random OpenGL 1.x scene of 1–8 lights (the minimum every implementation has).
fn opengl_scene(seed: u64) -> Scene {
    let mut r = rng(4400 + seed);
    let mut f = || r.random_range(0.0..1.0f64);
    let mut lights = Vec::new();
    let count = 1 + (seed as usize % 8);
    for i in 0..count {
        let pos = format!(
            "[{:.3}, {:.3}, {:.3}]",
            4.0 * f() - 2.0,
            2.0 + 2.0 * f(),
            4.0 * f() - 2.0
        );
        let color = format!("[{:.3}, {:.3}, {:.3}]", f(), f(), f());
        let att = format!(
            r#"{{"constant": {:.3}, "linear": {:.3}, "quadratic": {:.3}}}"#,
            0.5 + f(),
            0.3 * f(),
            0.1 * f()
        );
        lights.push(match i % 3 {
            0 => format!(r#"{{"kind": "directional", "position": [{:.3}, 1, {:.3}, 0], "color": {color}}}"#, f() - 0.5, f() - 0.5),
            1 => format!(r#"{{"kind": "point", "position": {pos}, "color": {color}, "attenuation": {att}}}"#),
            _ => format!(
                r#"{{"kind": "spot", "position": {pos}, "direction": [{:.3}, -1, {:.3}], "outer_deg": {}, "exponent": {:.2},
                    "color": {color}, "attenuation": {att}}}"#,
                f() - 0.5,
                f() - 0.5,
                [20.0, 45.0, 90.0, 180.0][(4.0 * f()) as usize % 4],
                [0.0, 1.0, 8.0, 60.0 * f()][(4.0 * f()) as usize % 4]
            ),
        });
    }
    let json = format!(
        r#"{{"preset": "opengl", "camera": [0.5, 3, 6], "ambient": [0.1, 0.1, 0.1],
            "material": {{"ambient": [0.2, 0.3, 0.4], "diffuse": [0.8, 0.7, 0.6], "specular": [0.5, 0.5, 0.5],
                          "emissive": [0.02, 0, 0], "shininess": {:.1}}},
            "lights": [{}]}}"#,
        128.0 * f(),
        lights.join(", ")
    );
    Scene::from_json(&json, "gl.json").unwrap()
}

#[test]
fn the_opengl_preset_reproduces_fixed_function_lighting() {
    let mut above_one = 0;
    for seed in 0..8 {
        let scene = opengl_scene(seed);
        assert!(scene.lights.len() <= 8 && !scene.lights.is_empty());
        let mut r = rng(seed);
        let mut points = Points::with_capacity(400);
        for _ in 0..400 {
            let p = [
                r.random_range(-2.0..2.0f32),
                r.random_range(-1.0..0.5),
                r.random_range(-2.0..2.0),
            ];
            let n = [r.random_range(-0.5..0.5f32), 1.0, r.random_range(-0.5..0.5)];
            points.push(p, n);
        }
        for (backend, colors) in all_backends(&scene, &points) {
            assert_eq!(colors.len(), points.len(), "{backend}");
            for (i, got) in colors.iter().enumerate() {
                above_one += got.iter().filter(|&&c| c > 1.0).count();
                let pos = points.positions[i];
                // A rounding in cos_t may flip a hard cutoff (1e-5 rad of the edge).
                if near_hard_cone_edge(&scene, pos, 1e-5) {
                    continue;
                }
                let p = DVec3::new(pos[0].into(), pos[1].into(), pos[2].into());
                let nn = points.normals[i];
                let want = opengl_fixed_function(
                    &scene,
                    p,
                    DVec3::new(nn[0].into(), nn[1].into(), nn[2].into()),
                );
                for c in 0..3 {
                    let g = got[c];
                    assert!(
                        within_tolerance(g as f32, want[c]),
                        "seed {seed} {backend} point {i} channel {c}: {g} vs OpenGL {}",
                        want[c]
                    );
                }
            }
        }
    }
    // Some values are above 1, where a clamp on both sides would hide an error.
    assert!(
        above_one > 0,
        "no value above 1: the comparison never left [0, 1]"
    );
}
