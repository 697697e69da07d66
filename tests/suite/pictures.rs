//! Pictures of meshes: the rasterized G-buffer of a sphere of our own against
//! the analytic sphere's, a real glTF model lit under its preset's automatic
//! exposure, exposure in every evaluator, and the `render` command's refusals.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::DVec3;
use lightbench::eval::{reference, shade_texels, Backend};
use lightbench::gpu::{NormalFormat, TexelOptions};
use lightbench::input::gbuffer::{GBuffer, Sphere};
use lightbench::input::mesh::{self, Mesh};
use lightbench::input::view::{View, ViewSource};
use lightbench::scene::{Exposure, Scene};
use lightbench::study::picture::{light_picture, mesh_gbuffer, ExposureChoice};
use lightbench::Points;

use crate::common::{gpu, paired, random_points, rng, shared_data, within_tolerance, Worst};

/// A UV sphere of radius 1 at the origin: `segments` around, `rings` from pole
/// to pole, each vertex's normal its position (the exact sphere normal there).
fn uv_sphere(segments: u32, rings: u32) -> Mesh {
    let mut points = Points::default();
    for r in 0..=rings {
        let theta = std::f64::consts::PI * f64::from(r) / f64::from(rings);
        for s in 0..=segments {
            let phi = std::f64::consts::TAU * f64::from(s) / f64::from(segments);
            let p = DVec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            let f = [p.x as f32, p.y as f32, p.z as f32];
            points.push(f, f);
        }
    }
    let at = |r: u32, s: u32| r * (segments + 1) + s;
    let mut triangles = Vec::new();
    for r in 0..rings {
        for s in 0..segments {
            let (a, b, c, d) = (at(r, s), at(r, s + 1), at(r + 1, s), at(r + 1, s + 1));
            triangles.push([a, c, b]);
            triangles.push([b, c, d]);
        }
    }
    Mesh { points, triangles }
}

fn dvec(p: [f32; 4]) -> DVec3 {
    DVec3::new(p[0].into(), p[1].into(), p[2].into())
}

/// The largest circumradius of the mesh's (non-degenerate) triangles: each
/// triangle's plane lies sqrt(1 − R²) from the centre, so the inscribed mesh
/// lies in the shell between sqrt(1 − ρ²) and 1.
fn largest_circumradius(m: &Mesh) -> f64 {
    m.triangles
        .iter()
        .filter_map(|t| {
            let [a, b, c] = t.map(|i| dvec(m.points.positions[i as usize]));
            let area2 = (b - a).cross(c - a).length();
            (area2 > 1e-12)
                .then(|| (a - b).length() * (b - c).length() * (c - a).length() / (2.0 * area2))
        })
        .fold(0.0, f64::max)
}

/// What one sphere comparison found.
struct SphereError {
    bound_max: f64,
    position_max: f64,
    compared: usize,
}

/// Rasterizes `mesh` and compares its G-buffer and its lighting with the
/// analytic unit sphere's, texel by texel, within bounds derived here:
///
/// * Where the ray meets the sphere at incidence cos i ≥ 1.25 ρ, it enters the
///   inscribed mesh before it reaches radius sqrt(1 − ρ²), that is within
///   s₁ = cos i − sqrt(cos² i − ρ²) of the sphere's hit (|p + s d|² = 1 − 2 s cos i + s²).
/// * The rasterizer snaps vertices to at least 4 sub-pixel bits (Vulkan's
///   minimum `subPixelPrecisionBits`): up to √2/32 px, which moves the surface
///   point t · 2 tan(fov/2)/H · √2/32 / cos i at depth t.
/// * f32 clip transforms and interpolation: 32 roundings of the eye's distance
///   (2⁻²⁴ relative each).
/// * The normal is the interpolation of vertex normals equal to the vertices,
///   so the rasterized normal is the rasterized position (to f32), and its
///   direction differs from the sphere's by at most |Δp| / sqrt(1 − ρ²).
/// * Lambert under one unit directional light: |Δ max(n·l, 0)| ≤ |Δn|.
fn compare_sphere(
    g: &lightbench::Gpu,
    mesh: &Mesh,
    view: &View,
    (w, h): (u32, u32),
    raster_options: &TexelOptions,
) -> SphereError {
    let rho = largest_circumradius(mesh);
    let r_min = (1.0 - rho * rho).sqrt();
    let raster = g.rasterize(mesh, view, (w, h), raster_options).unwrap();
    let sphere = Sphere {
        center: DVec3::ZERO,
        radius: 1.0,
    };
    let analytic = GBuffer::ray_cast(view, &[sphere], None, w, h);
    let f32_error = 32.0 * view.eye.length() * 2f64.powi(-24);
    let pixel = 2.0 * (view.fov_deg.to_radians() / 2.0).tan() / f64::from(h);
    let snap = |t: f64| t * pixel * std::f64::consts::SQRT_2 / 32.0;
    let scene = Scene::from_json(
        r#"{"camera": [0.3, 0.8, 3.2], "gamma": "none", "material": {"ambient": [0, 0, 0]},
            "lights": [{"kind": "directional", "direction": [-0.4, -0.5, -0.77]}]}"#,
        "sphere",
    )
    .unwrap();
    let lit_raster = reference::evaluate_texels(&scene, &raster);
    let lit_analytic = reference::evaluate_texels(&scene, &analytic);
    let mut found = SphereError {
        bound_max: 0.0,
        position_max: 0.0,
        compared: 0,
    };
    for k in 0..(w * h) as usize {
        let (i, j) = ((k as u32) % w, (k as u32) / w);
        let ray = view.ray(i, j, w, h);
        let (a, r) = (analytic.positions[k], raster.positions[k]);
        // The ray's closest approach to the centre, and its incidence if it hits.
        let b = (view.eye - view.eye.dot(ray) * ray).length();
        let t = view.eye.length();
        match (a[3] != 0.0, r[3] != 0.0) {
            (false, false) => {}
            (true, false) => {
                // The ray passes through the shell the mesh leaves out.
                assert!(
                    b >= r_min - snap(t) - f32_error,
                    "texel {i},{j}: missed at closest approach {b}"
                );
            }
            (false, true) => {
                assert!(
                    b >= 1.0 - snap(t) - f32_error,
                    "texel {i},{j}: hit off the sphere at {b}"
                );
            }
            (true, true) => {
                let (pa, pr, nr) = (dvec(a), dvec(r), dvec(raster.normals[k]));
                let cos_i = -ray.dot(pa);
                assert!(
                    (pr - nr).length() <= f32_error,
                    "texel {i},{j}: normal {nr} is not the position {pr}"
                );
                let radius = pr.length();
                assert!(
                    radius >= r_min - f32_error && radius <= 1.0 + f32_error,
                    "texel {i},{j}: {pr} outside the shell [{r_min}, 1]"
                );
                if cos_i < 1.25 * rho {
                    continue;
                }
                let s1 = cos_i - (cos_i * cos_i - rho * rho).sqrt();
                let bound = s1 + snap(pa.distance(view.eye)) / cos_i + f32_error;
                let err = pa.distance(pr);
                assert!(
                    err <= bound,
                    "texel {i},{j}: position error {err:e} > {bound:e} (cos i {cos_i})"
                );
                let normal_bound = bound / r_min + f32_error;
                let n_err = pa.distance(pr / radius);
                assert!(
                    n_err <= normal_bound,
                    "texel {i},{j}: normal error {n_err:e} > {normal_bound:e}"
                );
                let c_err = (lit_raster[k][0] - lit_analytic[k][0]).abs();
                assert!(
                    c_err <= normal_bound,
                    "texel {i},{j}: lit {c_err:e} > {normal_bound:e}"
                );
                found.bound_max = found.bound_max.max(bound);
                found.position_max = found.position_max.max(err);
                found.compared += 1;
            }
        }
    }
    // Every evaluator lights the rasterized texels within the agreement bound.
    for ev in crate::common::f32_backends(Some(g)) {
        let got = shade_texels(ev, &scene, &raster, &TexelOptions::default())
            .unwrap()
            .into_f32();
        let mut worst = Worst::default();
        for (k, (v, e)) in paired(ev.name(), &got, &lit_raster) {
            for c in 0..3 {
                assert!(
                    within_tolerance(v[c], e[c]),
                    "{}: texel {k}: {} vs {}",
                    ev.name(),
                    v[c],
                    e[c]
                );
                worst.see(v[c], e[c], || format!("{} texel {k}", ev.name()));
            }
        }
        worst.assert_within(ev.name());
    }
    found
}

#[test]
fn a_rasterized_sphere_matches_the_analytic_sphere_within_the_tessellation_bound() {
    let Some(g) = gpu("rasterized sphere") else {
        return;
    };
    let eye = DVec3::new(0.3, 0.8, 3.2);
    let view = View::looking(eye, -eye, 40.0, 1.0, 10.0);
    let size = (160, 120);
    let mut coarse_error = 0.0;
    let mut fine_bound = f64::INFINITY;
    for (segments, rings) in [(16, 8), (64, 32), (256, 128)] {
        let found = compare_sphere(
            g,
            &uv_sphere(segments, rings),
            &view,
            size,
            &TexelOptions::default(),
        );
        // Most of the disc (about 7,000 texels) is away from the silhouette.
        assert!(
            found.compared > 5000,
            "{segments}x{rings}: compared {}",
            found.compared
        );
        if segments == 16 {
            coarse_error = found.position_max;
        } else {
            fine_bound = found.bound_max;
        }
    }
    // The comparison sees tessellation: the coarse sphere is measurably off by
    // more than the finest sphere's whole bound.
    assert!(
        coarse_error > fine_bound,
        "coarse {coarse_error:e}, fine bound {fine_bound:e}"
    );
    // In tiles of 37 texels (odd, so tiles end mid-sphere), each rasterized with
    // its own projection, the same bounds hold; f16 normals are stored as the
    // f32 ones rounded.
    let tiled = TexelOptions {
        max_tile: 37,
        ..TexelOptions::default()
    };
    let found = compare_sphere(g, &uv_sphere(64, 32), &view, size, &tiled);
    assert!(found.compared > 5000, "tiled: compared {}", found.compared);
    let mesh = uv_sphere(64, 32);
    let f32_normals = g
        .rasterize(&mesh, &view, size, &TexelOptions::default())
        .unwrap();
    let f16 = TexelOptions {
        normals: NormalFormat::Rgba16Float,
        ..TexelOptions::default()
    };
    let f16_normals = g.rasterize(&mesh, &view, size, &f16).unwrap();
    assert_eq!(f16_normals.positions, f32_normals.positions);
    // Vulkan leaves the rounding of a float written to a 16-bit float attachment
    // to the implementation, to nearest even or toward zero ("Floating-Point
    // Format Conversions"); lavapipe truncates. Either is the stored value.
    for (k, (a, b)) in paired("f16 normals", &f16_normals.normals, &f32_normals.normals) {
        for c in 0..3 {
            let nearest = half::f16::from_f32(b[c]);
            let toward_zero = if nearest.to_f32().abs() > b[c].abs() {
                half::f16::from_bits(nearest.to_bits() - 1)
            } else {
                nearest
            };
            assert!(
                a[c] == nearest.to_f32() || a[c] == toward_zero.to_f32(),
                "texel {k} channel {c}: {} from {}",
                a[c],
                b[c]
            );
        }
    }
}

#[test]
fn the_real_lamp_is_not_white_under_its_automatic_exposure_and_agrees_with_f64() {
    let (Some(g), Some(path)) = (
        gpu("LightsPunctualLamp picture"),
        shared_data(
            "LightsPunctualLamp picture",
            "gltf/LightsPunctualLamp/LightsPunctualLamp.gltf",
        ),
    ) else {
        return;
    };
    let import = mesh::load_gltf(&path).unwrap();
    let scene = mesh::scene_with_gltf(None, &import, &path, None).unwrap();
    let source = if import.camera.is_some() {
        ViewSource::Scene
    } else {
        ViewSource::Framed
    };
    let world = import.mesh.in_world(&scene);
    let options = TexelOptions::default();
    let (lit, gbuffer, _) =
        mesh_gbuffer(g, &scene, &world, source, (400, 300), &options, "lamp").unwrap();
    let covered: Vec<usize> = (0..gbuffer.len())
        .filter(|&k| gbuffer.positions[k][3] != 0.0)
        .collect();
    assert!(
        covered.len() > 5000,
        "the lamp covers {} texels",
        covered.len()
    );
    let saturated = |rgb: &[[u8; 3]]| {
        covered.iter().filter(|&&k| rgb[k].contains(&255)).count() as f64 / covered.len() as f64
    };
    let picture = light_picture(Backend::Gpu(g), &lit, gbuffer.clone(), &options).unwrap();
    assert!(
        matches!(picture.exposure, ExposureChoice::Auto { .. }),
        "{:?}",
        picture.exposure
    );
    let share = saturated(&picture.rgb);
    assert!(
        share < 0.05,
        "{:.1}% of covered pixels saturated",
        share * 100.0
    );
    // Without an exposure the same picture is the white one users met.
    let unexposed = Scene {
        exposure: Some(Exposure::Scale(1.0)),
        ..lit.clone()
    };
    let white = light_picture(Backend::Gpu(g), &unexposed, gbuffer.clone(), &options).unwrap();
    assert!(
        saturated(&white.rgb) > 0.5,
        "unexposed: {:.1}%",
        saturated(&white.rgb) * 100.0
    );
    // Every covered texel, as lit for the picture, within the agreement bound.
    let got = shade_texels(Backend::Gpu(g), &picture.scene, &gbuffer, &options)
        .unwrap()
        .into_f32();
    let expected = reference::evaluate_texels(&picture.scene, &gbuffer);
    let mut worst = Worst::default();
    for &k in &covered {
        for c in 0..3 {
            assert!(
                within_tolerance(got[k][c], expected[k][c]),
                "texel {k}: {} vs {}",
                got[k][c],
                expected[k][c]
            );
            worst.see(got[k][c], expected[k][c], || {
                format!("texel {k} channel {c}")
            });
        }
    }
    worst.assert_within("lamp");
}

#[test]
fn exposure_scales_linear_radiance_in_every_evaluator_before_the_transfer() {
    let g = gpu("exposure in every evaluator");
    let mut r = rng(77);
    let mut scene = crate::common::random_scene(&mut r);
    scene.gamma = lightbench::scene::Gamma::None;
    let points = random_points(&mut r, &scene, 512);
    let quarter = Scene {
        exposure: Some(Exposure::Scale(0.25)),
        ..scene.clone()
    };
    let mut backends = crate::common::f32_backends(g);
    backends.push(Backend::Reference);
    for ev in backends {
        let variant = lightbench::kernel::features::Variant::default();
        let plain = ev.evaluate(&scene, &points, variant).unwrap().to_f64();
        let exposed = ev.evaluate(&quarter, &points, variant).unwrap().to_f64();
        // A quarter is exact in binary (above the subnormals): bit for bit.
        for (k, (e, p)) in paired(ev.name(), &exposed, &plain) {
            for c in 0..3 {
                assert_eq!(e[c], p[c] * 0.25, "{}: point {k} channel {c}", ev.name());
            }
        }
    }
    // sRGB encodes the exposed value: srgb(s · linear), on the reference.
    let ev100 = Scene {
        exposure: Some(Exposure::Ev100(-1.5)),
        gamma: lightbench::scene::Gamma::Srgb,
        ..scene.clone()
    };
    let s = f64::from(((1.5f64).exp2() / 1.2) as f32);
    let linear = reference::evaluate(&scene, &points);
    let encoded = reference::evaluate(&ev100, &points);
    let srgb = |x: f64| {
        let x = x.clamp(0.0, 1.0);
        if x <= 0.0031308 {
            12.92 * x
        } else {
            1.055 * x.powf(1.0 / 2.4) - 0.055
        }
    };
    for (k, (e, l)) in paired("ev100", &encoded, &linear) {
        for c in 0..3 {
            assert!(
                (e[c] - srgb(s * l[c])).abs() <= 1e-12,
                "point {k} channel {c}"
            );
        }
    }
}

fn command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_lightbench"));
    c.env_remove("NODEVICE_SELECT");
    c
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A unit sphere as OBJ text (positions and normals).
fn sphere_obj(mesh: &Mesh) -> String {
    let mut out = String::new();
    for (p, n) in mesh.points.positions.iter().zip(&mesh.points.normals) {
        out += &format!(
            "v {} {} {}\nvn {} {} {}\n",
            p[0], p[1], p[2], n[0], n[1], n[2]
        );
    }
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| i + 1);
        out += &format!("f {a}//{a} {b}//{b} {c}//{c}\n");
    }
    out
}

fn refused(o: &Output, code: i32, says: &str, out: &Path) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{err}");
    assert!(
        err.lines()
            .any(|l| l.starts_with("error: ") && l.contains(says)),
        "{err}"
    );
    assert!(!out.exists(), "{} was written", out.display());
}

#[test]
fn render_writes_a_mesh_picture_with_its_exposure_and_refuses_bad_views() {
    if gpu("render --mesh picture").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let file = |name: &str, text: &str| -> PathBuf {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let obj = file("sphere.obj", &sphere_obj(&uv_sphere(32, 16)));
    let lights = r#""lights": [{"kind": "point", "position": [2, 2, 3], "intensity": 40}]"#;
    let plain = file("plain.json", &format!("{{{lights}}}"));
    let photometric = file(
        "photometric.json",
        &format!(r#"{{"preset": "filament", {lights}}}"#),
    );
    let out = dir.path().join("picture.png");
    let render = |scene: &Path, mesh: &Path, width: &str| {
        command()
            .args([
                "render",
                "--scene",
                s(scene),
                "--mesh",
                s(mesh),
                "--out",
                s(&out),
            ])
            .args(["--width", width, "--height", "64"])
            .output()
            .unwrap()
    };

    // Framed (the scene gives no camera), lecture: scale 1, said so.
    let o = render(&plain, &obj, "96");
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        text.contains("framing the model") && text.contains("exposure: scale 1 (no exposure"),
        "{text}"
    );
    let p = crate::common::picture::decode(&out);
    assert_eq!((p.width, p.height), (96, 64));
    // Framing fits the box's bounding sphere (radius √3) to the height: the unit
    // sphere's disc is about π (64 / 2√3)² ≈ 1,070 texels, its lit side most of it.
    let lit = p.rgb.iter().filter(|c| **c != [0, 0, 0]).count();
    assert!(lit > 400 && lit <= 1200, "{lit} lit pixels");
    // A photometric preset: automatic, in the PNG's text chunk too.
    std::fs::remove_file(&out).unwrap();
    let o = render(&photometric, &obj, "96");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout)
        .contains("automatic: the 99th percentile of covered texels' brightest channel"));
    let chunk = png_text(&out, "lightbench:exposure-scale");
    let scale: f64 = chunk.parse().unwrap();
    assert!(scale > 0.0 && scale < 1.0, "{chunk}");
    std::fs::remove_file(&out).unwrap();

    let points_only = file("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    refused(
        &render(&plain, &points_only, "96"),
        2,
        "no vertices that a face uses",
        &out,
    );
    let inside = file(
        "inside.json",
        &format!(r#"{{"camera": [0, 0, 0.2], {lights}}}"#),
    );
    refused(
        &render(&inside, &obj, "96"),
        2,
        "inside the model's bounding box",
        &out,
    );
    let negative = file("negative.json", &format!(r#"{{"near": -1, {lights}}}"#));
    refused(&render(&negative, &obj, "96"), 2, "near: must be > 0", &out);
    let tiny = file(
        "tiny.json",
        &format!(r#"{{"camera": [0, 0, 5], "near": 1e-9, {lights}}}"#),
    );
    refused(&render(&tiny, &obj, "96"), 2, "raise `near`", &out);
    let behind = file(
        "behind.json",
        &format!(r#"{{"camera": [0, 0, 5], "look_at": [0, 0, 9], {lights}}}"#),
    );
    refused(
        &render(&behind, &obj, "96"),
        2,
        "nothing would be drawn",
        &out,
    );
    refused(&render(&plain, &obj, "70000"), 2, "too large", &out);
    #[cfg(target_os = "linux")]
    {
        // Linux has no Metal backend: no adapter, and the picture needs one.
        let o = command()
            .args([
                "render",
                "--scene",
                s(&plain),
                "--mesh",
                s(&obj),
                "--out",
                s(&out),
                "--backend",
                "cpu",
            ])
            .env("WGPU_BACKEND", "metal")
            .env_remove("WGPU_ADAPTER_NAME")
            .output()
            .unwrap();
        refused(&o, 3, "rasterized on the GPU", &out);
    }
}

/// A tEXt chunk's value.
fn png_text(path: &Path, keyword: &str) -> String {
    let file = std::fs::File::open(path).unwrap();
    let reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == keyword)
        .unwrap_or_else(|| panic!("{}: no {keyword} chunk", path.display()))
        .text
        .clone()
}

#[test]
fn compare_renders_the_mesh_under_each_preset_with_its_exposure() {
    let (Some(_), Some(path)) = (
        gpu("compare --render with a mesh"),
        shared_data(
            "compare --render with a mesh",
            "gltf/PlayCanvasLights/Lights.glb",
        ),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("presets");
    let o = command()
        .args([
            "compare",
            "--gltf",
            s(&path),
            "--presets",
            "lecture,gltf",
            "--render",
            s(&out),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(png_text(&out.join("lecture.png"), "lightbench:exposure")
        .starts_with("scale 1 (no exposure"));
    assert!(png_text(&out.join("gltf.png"), "lightbench:exposure").contains("automatic"));
    // The file's camera sees the cube: a picture of the mesh, not the built-in view.
    let p = crate::common::picture::decode(&out.join("gltf.png"));
    let lit = p.rgb.iter().filter(|c| **c != [0, 0, 0]).count();
    assert!(
        lit > p.rgb.len() / 10 && lit < p.rgb.len(),
        "{lit} of {}",
        p.rgb.len()
    );
    assert!(out.join("gltf.ply").exists());
}
