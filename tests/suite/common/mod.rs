//! Shared test helpers: the GPU (or a loud SKIP), seeded scene generators, and the
//! agreement check with its worst-case report.
#![allow(dead_code)] // each test binary uses a different subset

use std::sync::OnceLock;

use glam::DVec3;
use lightbench::scene::cone::spot_edges;
use lightbench::scene::{
    Attenuation, Gamma, Light, LightSource, Material, Scene, SpecularModel, SpotCone, SpotProfile,
};
use lightbench::Gpu;
use lightbench::Points;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub mod alloc;
pub mod compare;
pub mod picture;
pub mod skip;
pub use compare::{max_finite, paired, Worst};
pub use skip::skip;

/// The GPU shared by every test in this binary (created once), or `None` after a
/// loud SKIP ([`skip`]: a panic under `LIGHTBENCH_REQUIRE_GPU` or `CI`).
pub fn gpu(test: &str) -> Option<&'static Gpu> {
    static GPU: OnceLock<Result<Gpu, String>> = OnceLock::new();
    match GPU.get_or_init(|| Gpu::new().map_err(|e| e.to_string())) {
        Ok(gpu) => {
            expect_adapter(gpu);
            Some(gpu)
        }
        Err(e) => {
            skip(test, &format!("no GPU: {e}"));
            None
        }
    }
}

/// The suite runs again on a second driver (`.ci/run`: SwiftShader, by
/// `VK_ICD_FILENAMES`): `LIGHTBENCH_EXPECT_ADAPTER` names a part of the adapter
/// that run must get, so that a driver quietly falling back to another cannot
/// pass for it.
fn expect_adapter(gpu: &Gpu) {
    if let Ok(part) = std::env::var("LIGHTBENCH_EXPECT_ADAPTER") {
        let name = &gpu.adapter_info().name;
        assert!(
            name.to_lowercase().contains(&part.to_lowercase()),
            "LIGHTBENCH_EXPECT_ADAPTER={part}, but the device is {name}"
        );
    }
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn unit(rng: &mut ChaCha8Rng) -> [f32; 3] {
    [rng.random(), rng.random(), rng.random()]
}

fn in_box(rng: &mut ChaCha8Rng, half: f32) -> [f32; 3] {
    [
        rng.random_range(-half..half),
        rng.random_range(-half..half),
        rng.random_range(-half..half),
    ]
}

fn direction(rng: &mut ChaCha8Rng) -> [f32; 3] {
    loop {
        let d = in_box(rng, 1.0);
        if d.iter().map(|c| c * c).sum::<f32>() > 0.01 {
            return d;
        }
    }
}

fn attenuation(rng: &mut ChaCha8Rng) -> Attenuation {
    // A third of the lights use the engines' windowed models (glTF, Filament/Bevy,
    // three.js with whole and fractional decays), ranges inside and beyond the box.
    if rng.random_bool(0.33) {
        let range = rng.random_range(0.5..12.0f32);
        return match rng.random_range(0..4) {
            0 => Attenuation::InverseSquare {
                range: rng.random_bool(0.7).then_some(range),
            },
            1 => Attenuation::Windowed { range },
            _ => Attenuation::ThreeJs {
                distance: if rng.random_bool(0.3) { 0.0 } else { range },
                decay: [2.0, 1.0, 1.5, 0.0][rng.random_range(0..4)],
            },
        };
    }
    polynomial_attenuation(rng)
}

fn polynomial_attenuation(rng: &mut ChaCha8Rng) -> Attenuation {
    // Half the lights use the lecture's 1/(1 + k d²) or 1/(1 + k0 d + k1 d²); the rest
    // any non-negative, not-all-zero coefficients (constant >= 0.1 keeps a light
    // that sits right next to a point from dominating every scene).
    Attenuation::Polynomial {
        constant: if rng.random_bool(0.5) {
            1.0
        } else {
            rng.random_range(0.1..2.0)
        },
        linear: if rng.random_bool(0.3) {
            0.0
        } else {
            rng.random_range(0.0..0.5)
        },
        quadratic: rng.random_range(0.0..0.5),
    }
}

/// A random valid scene: every light kind, both specular models, every gamma mode,
/// 1–64 lights, shininess 0–256 (0, 256 and whole numbers included).
///
/// Power-law gammas are encoding exponents in [0.3, 1] (the lecture's is 1/2.2).
/// An exponent g > 1 multiplies the relative error of the linear color by g, and a
/// specular exponent s multiplies the f32 rounding of reflect(−l,n)·v (a few ulp)
/// by s: at s·g ≳ 300 no f32 evaluation meets 1e-4 relative. Decoding exponents
/// are tested against that conditioning in tests/suite/agreement.rs.
pub fn random_scene(rng: &mut ChaCha8Rng) -> Scene {
    random_scene_with_gamma(rng, 0.3..=1.0)
}

/// As [`random_scene`], with power-law gamma exponents drawn from `exponents`.
pub fn random_scene_with_gamma(
    rng: &mut ChaCha8Rng,
    exponents: std::ops::RangeInclusive<f32>,
) -> Scene {
    let n_lights = match rng.random_range(0..4) {
        0 => 1,
        1 => 64,
        _ => rng.random_range(1..=64),
    };
    let lights = (0..n_lights)
        .map(|_| {
            let source = match rng.random_range(0..3) {
                0 => LightSource::Directional {
                    direction: direction(rng),
                },
                1 => LightSource::Point {
                    position: in_box(rng, 4.0),
                    attenuation: attenuation(rng),
                },
                _ => {
                    let outer_deg = rng.random_range(10.0..80.0f32);
                    let profile = SpotProfile::ALL[rng.random_range(0..SpotProfile::ALL.len())];
                    let inner_deg = match rng.random_range(0..3) {
                        // A squared edge without an inner angle is as steep as
                        // its width floor (1e-3 in cosine): nearly hard, but not
                        // where near_hard_cone_edge excludes points, so such cones
                        // are tested by hand (tests/suite/presets.rs) instead.
                        0 if profile != SpotProfile::Squared => None,
                        // inner >= outer: a hard cone written with both angles
                        1 if profile != SpotProfile::Squared => {
                            Some(outer_deg + rng.random_range(0.0..10.0))
                        }
                        _ => Some(outer_deg - rng.random_range(5.0..outer_deg.min(30.0))),
                    };
                    LightSource::Spot {
                        position: in_box(rng, 4.0),
                        direction: direction(rng),
                        attenuation: attenuation(rng),
                        cone: SpotCone {
                            outer_deg,
                            inner_deg,
                            exponent: if rng.random_bool(0.5) {
                                0.0
                            } else {
                                rng.random_range(0.0..16.0)
                            },
                            profile,
                            min_width: if profile == SpotProfile::Squared {
                                0.001
                            } else {
                                0.0
                            },
                        },
                    }
                }
            };
            Light {
                color: unit(rng),
                intensity: rng.random_range(0.0..2.0),
                source,
            }
        })
        .collect();
    let shininess = match rng.random_range(0..6) {
        0 => 0.0,
        1 => 256.0,
        // Whole exponents take cpu-simd's repeated-squaring path.
        2 => rng.random_range(1..=64) as f32,
        _ => rng.random_range(0.0..256.0),
    };
    let camera = in_box(rng, 6.0);
    Scene {
        camera,
        // Toward the middle of the procedural view, so renders see its surfaces.
        look_at: Some([0.0, -0.5, 0.0]).filter(|t| *t != camera),
        fov_deg: rng.random_range(30.0..90.0),
        ambient: unit(rng).map(|c| 0.2 * c),
        material: Material {
            ambient: unit(rng),
            diffuse: unit(rng),
            specular: unit(rng),
            emissive: unit(rng).map(|c| if c < 0.5 { 0.0 } else { 0.1 * c }),
            shininess,
        },
        specular_model: if rng.random_bool(0.5) {
            SpecularModel::Phong
        } else {
            SpecularModel::Blinn
        },
        gamma: match rng.random_range(0..3) {
            0 => Gamma::Power {
                exponent: rng.random_range(exponents),
                scale: rng.random_range(0.5..2.0),
            },
            1 => Gamma::None,
            _ => Gamma::Srgb,
        },
        lights,
        ..Scene::default()
    }
}

/// Random points in a box, with normals of random length and direction; a few
/// degenerate ones: a zero normal, a point at the camera, a point at a light.
pub fn random_points(rng: &mut ChaCha8Rng, scene: &Scene, n: usize) -> Points {
    let mut points = Points::with_capacity(n);
    for _ in 0..n {
        let normal = direction(rng).map(|c| c * rng.random_range(0.5f32..4.0));
        points.push(in_box(rng, 3.0), normal);
    }
    points.push(in_box(rng, 3.0), [0.0; 3]);
    points.push(scene.camera, direction(rng));
    if let Some(LightSource::Point { position, .. } | LightSource::Spot { position, .. }) = scene
        .lights
        .iter()
        .map(|l| l.source)
        .find(|s| matches!(s, LightSource::Point { .. } | LightSource::Spot { .. }))
    {
        points.push(position, direction(rng));
    }
    points
}

/// True when the point is within `tol` radians of a hard spot cone's edge, where a
/// rounding error in cos_t legitimately flips the cone test.
/// `p` is in model space: the scene's model matrix (if any) moves it first.
pub fn near_hard_cone_edge(scene: &Scene, p: [f32; 4], tol: f64) -> bool {
    let mut p = DVec3::new(p[0].into(), p[1].into(), p[2].into());
    if let Some(m) = scene.model_matrix {
        p = glam::DMat4::from_cols_array(&m.map(f64::from)).transform_point3(p);
    }
    scene.lights.iter().any(|light| match &light.source {
        LightSource::Spot {
            position,
            direction,
            cone,
            ..
        } if spot_edges(cone).cos_inner.is_none() => {
            let pos = DVec3::new(position[0].into(), position[1].into(), position[2].into());
            let axis = DVec3::new(
                direction[0].into(),
                direction[1].into(),
                direction[2].into(),
            )
            .normalize();
            let ray = p - pos;
            if ray.length() == 0.0 {
                return false;
            }
            let angle = ray.normalize().dot(axis).clamp(-1.0, 1.0).acos();
            (angle - f64::from(cone.outer_deg).to_radians()).abs() <= tol
        }
        _ => false,
    })
}

/// The agreement bound: |a − r| <= 1e-4·|r| + 1e-6 per channel.
pub fn within_tolerance(a: f32, r: f64) -> bool {
    (f64::from(a) - r).abs() <= 1e-4 * r.abs() + 1e-6
}

/// The f32 backends validate checks: cpu, cpu-simd, and the gpu when there is one.
#[allow(dead_code)]
pub fn f32_backends(gpu: Option<&lightbench::Gpu>) -> Vec<lightbench::eval::Backend<'_>> {
    use lightbench::eval::Backend;
    let mut b = vec![Backend::Cpu, Backend::CpuSimd];
    b.extend(gpu.map(Backend::Gpu));
    b
}

/// A file of `../shared/data/` (outside data, read in place, never copied into
/// the repository), or `None` after a loud SKIP when the folder is absent
/// ([`skip`]: a panic under `CI`, which always has it).
pub fn shared_data(test: &str, rel: &str) -> Option<std::path::PathBuf> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data")
        .join(rel);
    if path.exists() {
        return Some(path);
    }
    skip(test, &format!("{} is missing", path.display()));
    None
}

/// A random affine model matrix (column-major): a rotation about a random axis,
/// a non-uniform scale in [0.5, 2] per axis, a shear and a translation within 1,
/// so that normals need the inverse-transpose.
pub fn random_model_matrix(rng: &mut ChaCha8Rng) -> [f32; 16] {
    let axis = glam::Vec3::from(direction(rng)).normalize();
    let rotation = glam::Mat4::from_axis_angle(axis, rng.random_range(0.0..std::f32::consts::TAU));
    let scale = glam::Mat4::from_scale(glam::Vec3::from(
        [0; 3].map(|_| rng.random_range(0.5..2.0f32)),
    ));
    let mut shear = glam::Mat4::IDENTITY;
    shear.y_axis.x = rng.random_range(-0.5..0.5);
    let translation = glam::Mat4::from_translation(glam::Vec3::from(in_box(rng, 1.0)));
    (translation * rotation * shear * scale).to_cols_array()
}

/// The scene without its model matrix and its points moved to world space by it,
/// in f64 here (not by the library's `to_world`), rounded to f32: normals by the
/// inverse-transpose of the upper 3×3.
pub fn world_points(scene: &Scene, points: &Points) -> (Scene, Points) {
    let Some(m) = scene.model_matrix else {
        return (scene.clone(), points.clone());
    };
    let m = glam::DMat4::from_cols_array(&m.map(f64::from));
    let normal = glam::DMat3::from_mat4(m).inverse().transpose();
    let mut out = Points::with_capacity(points.len());
    let d = |v: &[f32; 4]| DVec3::new(v[0].into(), v[1].into(), v[2].into());
    let f = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
    for (p, n) in points.positions.iter().zip(&points.normals) {
        out.push(f(m.transform_point3(d(p))), f(normal * d(n)));
    }
    let world = Scene {
        model_matrix: None,
        ..scene.clone()
    };
    (world, out)
}
