//! Real inputs: OBJ and glTF import (transforms, lights, camera, malformed files),
//! the model matrix on every backend, and the lit mesh written back.

use crate::common::{gpu, within_tolerance};
use base64::Engine;
use glam::DVec3;
use lightbench::eval::cpu;
use lightbench::eval::cpu_simd;
use lightbench::eval::reference;
use lightbench::input::mesh::{self, Mesh};
use lightbench::input::points::to_world;
use lightbench::kernel::features::Numerics;
use lightbench::kernel::pack::PackedScene;
use lightbench::report::lit_mesh;
use lightbench::scene::{Attenuation, LightSource, Scene, SpotProfile};
use lightbench::study::validate;
use lightbench::Points;
use serde_json::json;

#[test]
fn the_bunny_loads_with_its_normals() {
    let Some(path) = crate::common::shared_data("the bunny", "bunny.obj") else {
        return;
    };
    let m = Mesh::from_obj(&path).unwrap();
    assert_eq!(m.points.len(), 13_934);
    assert!(!m.triangles.is_empty());
    // tobj orders vertices as the faces first use them: the first face is
    // `f 3486//3486 …`, so vertex 0 is the file's 3486th `v` with its 3486th `vn`
    // (not unit length; the evaluators normalize).
    let text = std::fs::read_to_string(&path).unwrap();
    let nth = |tag: &str, k: usize| -> Vec<f32> {
        let line = text
            .lines()
            .filter(|l| l.starts_with(tag))
            .nth(k - 1)
            .unwrap();
        line.split_whitespace()
            .skip(1)
            .map(|x| x.parse().unwrap())
            .collect()
    };
    assert_eq!(m.points.positions[0][..3].to_vec(), nth("v ", 3486));
    assert_eq!(m.points.normals[0][..3].to_vec(), nth("vn ", 3486));
    for n in &m.points.normals {
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!(len > 0.0 && len.is_finite(), "normal length {len}");
    }
}

#[test]
fn obj_without_normals_gets_area_weighted_ones() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two.obj");
    // Two triangles sharing the edge (1,0,0)-(0,1,0): one in the z = 0 plane
    // (area 1/2, normal +z), one tilted up to (1,1,1) (area √3/2, normal (1,1,1)/√3·…).
    std::fs::write(
        &path,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1 2 3\nf 2 4 3\n",
    )
    .unwrap();
    let m = Mesh::from_obj(&path).unwrap();
    assert_eq!(m.points.len(), 4);
    assert_eq!(m.triangles.len(), 2);
    // Each face adds its cross product (length 2·area): face 1 (0,0,1); face 2
    // (0,1,1)×(−1,1,1)... by hand: (b−a)×(c−a) with a=(1,0,0), b=(1,1,1), c=(0,1,0):
    // (0,1,1)×(−1,1,0) = (1·0 − 1·1, 1·(−1) − 0·0, 0·1 − 1·(−1)) = (−1, −1, 1).
    let n = |i: usize| {
        let v = m.points.normals[i];
        [v[0], v[1], v[2]]
    };
    assert_eq!(n(0), [0.0, 0.0, 1.0]);
    assert_eq!(n(1), [-1.0, -1.0, 2.0]);
    assert_eq!(n(2), [-1.0, -1.0, 2.0]);
    assert_eq!(n(3), [-1.0, -1.0, 1.0]);
}

#[test]
fn malformed_obj_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [
        ("short.obj", "v 1 2\nf 1 2 3\n"),
        ("words.obj", "v a b c\n"),
        ("face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
        ("empty.obj", "# nothing\n"),
    ] {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let e = Mesh::from_obj(&path).unwrap_err().to_string();
        assert!(e.starts_with(&path.display().to_string()), "{name}: {e}");
        assert!(!e.contains('\n'), "{name}: one line: {e}");
    }
    let missing = dir.path().join("missing.obj");
    assert!(Mesh::from_obj(&missing).is_err());
}

/// The little-endian bytes of f32 triples.
pub(crate) fn f32_bytes(v: &[[f32; 3]]) -> Vec<u8> {
    v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect()
}

/// A glTF written by hand: a triangle (with normals) under a child node of a
/// rotated, non-uniformly scaled, translated parent; a second triangle without
/// normals; a spot light under a rotated child of the same parent; a scaled point
/// light; a directional light turned 180°; a camera.
pub(crate) fn fixture() -> (serde_json::Value, Vec<u8>) {
    let positions = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let normals = [[s, s, 0.0]; 3];
    let mut bin = f32_bytes(&positions);
    bin.extend(f32_bytes(&normals));
    bin.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    bin.extend([0u8, 0]); // pad to 4
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let doc = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "spot", "color": [1, 0.5, 0.25], "intensity": 50, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}},
            {"type": "point", "intensity": 100, "range": 7},
            {"type": "directional", "intensity": 3}
        ]}},
        "scene": 0,
        "scenes": [{"nodes": [0, 3, 4, 5]}],
        "nodes": [
            // T(0,0,5) · Rz(90°) · S(2,1,1)
            {"translation": [0, 0, 5], "rotation": [0, 0, h, h], "scale": [2, 1, 1], "children": [1, 2, 6]},
            {"translation": [1, 0, 0], "mesh": 0},
            // Rx(90°): the light's −Z becomes +Y
            {"translation": [0, 0, 1], "rotation": [h, 0, 0, h], "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"translation": [3, 4, 5], "scale": [10, 10, 10], "extensions": {"KHR_lights_punctual": {"light": 1}}},
            {"rotation": [0, 1, 0, 0], "extensions": {"KHR_lights_punctual": {"light": 2}}},
            {"translation": [0, 0, 10], "camera": 0},
            {"mesh": 1}
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]},
            {"primitives": [{"attributes": {"POSITION": 0}, "indices": 2}]}
        ],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 36},
            {"buffer": 0, "byteOffset": 72, "byteLength": 6}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ]
    });
    (doc, bin)
}

pub(crate) fn with_data_uri(mut doc: serde_json::Value, bin: &[u8]) -> serde_json::Value {
    doc["buffers"][0]["uri"] = json!(format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(bin)
    ));
    doc
}

/// A GLB container: header, JSON chunk (space-padded), BIN chunk (zero-padded).
pub(crate) fn glb(doc: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(doc).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(j);
    out.extend((b.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(b);
    out
}

fn near(a: [f32; 3], b: [f64; 3], what: &str) {
    for c in 0..3 {
        assert!(
            (f64::from(a[c]) - b[c]).abs() < 1e-6,
            "{what}: {a:?} vs {b:?}"
        );
    }
}

fn check_import(path: &std::path::Path) {
    let import = mesh::load_gltf(path).unwrap();
    let m = &import.mesh;
    assert_eq!(m.points.len(), 6, "two primitives of three vertices");
    assert_eq!(m.triangles.len(), 2);
    // World = T(0,0,5)·Rz(90)·S(2,1,1)·T(1,0,0), by hand: (x,y,z) → (−y, 2(x+1), z+5).
    let want = [[0.0, 2.0, 5.0], [0.0, 4.0, 5.0], [-1.0, 2.0, 5.0]];
    // The unnested primitive (no child translation): (x,y,z) → (−y, 2x, z+5).
    let want2 = [[0.0, 0.0, 5.0], [0.0, 2.0, 5.0], [-1.0, 0.0, 5.0]];
    let mut got: Vec<[f32; 3]> = m
        .points
        .positions
        .iter()
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    got.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let mut all: Vec<[f64; 3]> = want.iter().chain(&want2).copied().collect();
    all.sort_by(|a, b| a.partial_cmp(b).unwrap());
    for (_, (g, w)) in crate::common::paired("vertices", &got, &all) {
        near(*g, *w, "vertex");
    }
    // Normals by the inverse-transpose: (Rz·S)^-T n = Rz·S^-1 n; S^-1 (1,1,0)/√2 =
    // (1/2, 1, 0)/√2 → Rz → (−1, 1/2, 0)/√2, so the unit normal is (−2, 1, 0)/√5.
    // (M itself would give (−1, 2, 0)/√5.)
    let with_normals = m
        .points
        .positions
        .iter()
        .position(|p| (p[1] - 4.0).abs() < 1e-6)
        .unwrap();
    let n = m.points.normals[with_normals];
    let u = DVec3::new(n[0].into(), n[1].into(), n[2].into()).normalize();
    let five = 5f64.sqrt();
    near(
        u.as_vec3().to_array(),
        [-2.0 / five, 1.0 / five, 0.0],
        "normal",
    );
    // The primitive without normals: area-weighted from its world triangle, whose
    // edges are (0,2,0) and (−1,0,0): cross = (0,0,2) → +z.
    let no_normals = m
        .points
        .positions
        .iter()
        .position(|p| p[0] == 0.0 && p[1].abs() < 1e-6)
        .unwrap();
    let n = m.points.normals[no_normals];
    near([n[0], n[1], n[2]], [0.0, 0.0, 2.0], "area-weighted normal");

    // Lights in world space, through the gltf preset.
    let scene = mesh::scene_with_gltf(None, &import, path, None).unwrap();
    assert_eq!(scene.lights.len(), 3);
    let mut spot = None;
    let mut point = None;
    let mut directional = None;
    for l in &scene.lights {
        match l.source {
            LightSource::Spot { .. } => spot = Some(*l),
            LightSource::Point { .. } => point = Some(*l),
            LightSource::Directional { .. } => directional = Some(*l),
        }
    }
    let spot = spot.unwrap();
    let LightSource::Spot {
        position,
        direction,
        attenuation,
        cone,
    } = spot.source
    else {
        unreachable!()
    };
    // T(0,0,5)·Rz·S·T(0,0,1) origin = (0,0,6); −Z → Rx(90) → +Y → S → +Y → Rz → −X.
    near(position, [0.0, 0.0, 6.0], "spot position");
    near(direction, [-1.0, 0.0, 0.0], "spot direction");
    assert_eq!(spot.intensity, 50.0);
    assert_eq!(spot.color, [1.0, 0.5, 0.25]);
    assert!((f64::from(cone.outer_deg) - 0.5f64.to_degrees()).abs() < 1e-4);
    assert!((f64::from(cone.inner_deg.unwrap()) - 0.2f64.to_degrees()).abs() < 1e-4);
    assert_eq!(cone.profile, SpotProfile::Squared);
    assert_eq!(attenuation, Attenuation::InverseSquare { range: None });
    let point = point.unwrap();
    let LightSource::Point {
        position,
        attenuation,
    } = point.source
    else {
        unreachable!()
    };
    // Scale moves nothing at the node's origin and leaves the range alone.
    near(position, [3.0, 4.0, 5.0], "point position");
    assert_eq!(attenuation, Attenuation::InverseSquare { range: Some(7.0) });
    let LightSource::Directional { direction } = directional.unwrap().source else {
        unreachable!()
    };
    near(direction, [0.0, 0.0, 1.0], "directional");
    // The camera: at (0,0,10) looking down −Z with yfov 0.8 rad.
    near(scene.camera, [0.0, 0.0, 10.0], "camera");
    near(scene.look_at.unwrap(), [0.0, 0.0, 9.0], "look_at");
    assert!((f64::from(scene.fov_deg) - 0.8f64.to_degrees()).abs() < 1e-4);
}

#[test]
fn gltf_and_glb_import_to_world_space() {
    let dir = tempfile::tempdir().unwrap();
    let (doc, bin) = fixture();
    let gltf = dir.path().join("fixture.gltf");
    std::fs::write(
        &gltf,
        serde_json::to_vec(&with_data_uri(doc.clone(), &bin)).unwrap(),
    )
    .unwrap();
    check_import(&gltf);
    // An external .bin next to the file.
    let mut ext = doc.clone();
    ext["buffers"][0]["uri"] = json!("fixture.bin");
    std::fs::write(dir.path().join("fixture.bin"), &bin).unwrap();
    let external = dir.path().join("external.gltf");
    std::fs::write(&external, serde_json::to_vec(&ext).unwrap()).unwrap();
    check_import(&external);
    let glb_path = dir.path().join("fixture.glb");
    std::fs::write(&glb_path, glb(&doc, &bin)).unwrap();
    check_import(&glb_path);
}

#[test]
fn malformed_gltf_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (doc, bin) = fixture();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        (
            "truncated.gltf",
            serde_json::to_vec(&with_data_uri(doc.clone(), &bin)).unwrap()[..200].to_vec(),
        ),
        (
            "short-buffer.gltf",
            serde_json::to_vec(&with_data_uri(doc.clone(), &bin[..40])).unwrap(),
        ),
        ("count.gltf", {
            let mut d = with_data_uri(doc.clone(), &bin);
            d["accessors"][0]["count"] = json!(1000);
            serde_json::to_vec(&d).unwrap()
        }),
        ("type.gltf", {
            let mut d = with_data_uri(doc.clone(), &bin);
            d["accessors"][1]["componentType"] = json!(5121);
            serde_json::to_vec(&d).unwrap()
        }),
        ("index.gltf", {
            let mut d = with_data_uri(doc.clone(), &bin);
            d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(9);
            serde_json::to_vec(&d).unwrap()
        }),
        ("cycle.gltf", {
            let mut d = with_data_uri(doc.clone(), &bin);
            d["nodes"][1]["children"] = json!([0]);
            serde_json::to_vec(&d).unwrap()
        }),
        ("missing-bin.gltf", {
            let mut d = doc.clone();
            d["buffers"][0]["uri"] = json!("nowhere.bin");
            serde_json::to_vec(&d).unwrap()
        }),
        (
            "garbage.glb",
            b"glTF\x02\x00\x00\x00\xff\xff\xff\xffJSON".to_vec(),
        ),
    ];
    for (name, bytes) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let e = mesh::load_gltf(&path).unwrap_err().to_string();
        assert!(e.starts_with(&path.display().to_string()), "{name}: {e}");
        assert!(!e.contains('\n'), "{name}: one line: {e}");
    }
}

/// A model matrix with rotation, non-uniform scale and translation (column-major).
fn model_scene() -> Scene {
    // Rz(30°)·S(1, 2, 0.5), then translated by (0.5, -1, 2).
    let (c, s) = (30f32.to_radians().cos(), 30f32.to_radians().sin());
    let m = [
        c,
        s,
        0.0,
        0.0,
        -2.0 * s,
        2.0 * c,
        0.0,
        0.0,
        0.0,
        0.0,
        0.5,
        0.0,
        0.5,
        -1.0,
        2.0,
        1.0,
    ];
    let json = format!(
        r#"{{"camera": [0, 3, 8], "ambient": [0.05, 0.05, 0.05], "model": {},
            "material": {{"specular": [0.5, 0.5, 0.5], "shininess": 16}},
            "lights": [
              {{"kind": "point", "position": [1, 3, 3], "attenuation": {{"constant": 1, "quadratic": 0.05}}}},
              {{"kind": "spot", "position": [0, 4, 2], "direction": [0, -1, 0], "outer_deg": 40, "inner_deg": 25}},
              {{"kind": "directional", "direction": [-1, -1, -1], "intensity": 0.3}}
            ]}}"#,
        serde_json::to_string(&m.to_vec()).unwrap()
    );
    Scene::from_json(&json, "model.json").unwrap()
}

#[test]
fn the_model_matrix_moves_vertices_on_every_backend() {
    let scene = model_scene();
    assert!(scene.model_matrix.is_some());
    let mut r = crate::common::rng(77);
    let points = crate::common::random_points(&mut r, &Scene::default(), 2000);
    // The reference on the model scene equals the reference of the world-space
    // points without a model (both transform in f64; to_world rounds to f32, so
    // compare within the agreement bound).
    let (world_scene, world_points) = to_world(&scene, &points);
    let expected = reference::evaluate(&world_scene, &world_points);
    let direct = reference::evaluate(&scene, &points);
    let packed = PackedScene::new(&scene);
    let mut backends: Vec<(String, Vec<[f32; 3]>)> = vec![
        ("cpu".into(), cpu::evaluate(&scene, &points)),
        (
            "cpu-simd".into(),
            cpu_simd::evaluate_packed(&packed, &points),
        ),
        (
            "reference".into(),
            direct.iter().map(|c| c.map(|x| x as f32)).collect(),
        ),
    ];
    if let Some(g) = gpu("model matrix") {
        backends.push(("gpu".into(), g.evaluate(&scene, &points).unwrap()));
        backends.push((
            "gpu uber".into(),
            g.evaluate_with(&scene, &points, lightbench::kernel::features::Kernel::Uber)
                .unwrap(),
        ));
    }
    // Lit-side points only: a hard cone edge flips under rounding (none here: the
    // spot is smooth); points whose transformed input rounding matters are within
    // the bound below.
    for (name, colors) in &backends {
        for (i, (g, e)) in crate::common::paired(name, colors, &expected) {
            for c in 0..3 {
                assert!(
                    within_tolerance(g[c], e[c]),
                    "{name} point {i} channel {c}: {} vs {}",
                    g[c],
                    e[c]
                );
            }
        }
    }
    // The derived bounds of the transformed kernel hold every f32 result.
    for numerics in [Numerics::Precise, Numerics::Fast] {
        let bounds = validate::case_bounds(&scene, &points, numerics);
        let got = cpu::evaluate_packed(
            &packed,
            &points,
            lightbench::kernel::features::Variant::new(
                lightbench::kernel::features::Kernel::Specialized,
                numerics,
            ),
        );
        for (i, (b, g)) in crate::common::paired("bounds", &bounds, &got) {
            for c in 0..3 {
                assert!(
                    b.channels[c].contains(g[c].into()),
                    "{numerics:?} point {i}: {} outside {:?}",
                    g[c],
                    b.channels[c]
                );
                assert!(
                    b.channels[c].contains(direct[i][c]),
                    "reference outside the bound"
                );
            }
        }
    }
    // Without the model the colors differ: the transform is really applied.
    let no_model = Scene {
        model_matrix: None,
        ..scene.clone()
    };
    assert_ne!(cpu::evaluate(&no_model, &points), backends[0].1);
}

#[test]
fn singular_and_projective_model_matrices_are_rejected() {
    let e = |m: &str| {
        Scene::from_json(&format!(r#"{{"model": {m}}}"#), "m.json")
            .unwrap_err()
            .to_string()
    };
    let singular = e("[1,0,0,0, 2,0,0,0, 0,0,1,0, 0,0,0,1]");
    assert!(
        singular.starts_with("m.json: model: singular matrix"),
        "{singular}"
    );
    let projective = e("[1,0,0,0.5, 0,1,0,0, 0,0,1,0, 0,0,0,1]");
    assert!(
        projective.starts_with("m.json: model[3]: must be 0"),
        "{projective}"
    );
    let short = e("[1,0,0]");
    assert!(
        short.starts_with("m.json: model: expected an array of 16 numbers"),
        "{short}"
    );
    // The identity is left out of the kernels.
    let s = Scene::from_json(
        r#"{"model": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}"#,
        "m.json",
    )
    .unwrap();
    assert_eq!(s.model_matrix, None);
}

#[test]
fn the_lit_mesh_round_trips_through_gltf_and_ply() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("quad.obj");
    std::fs::write(
        &obj,
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n",
    )
    .unwrap();
    let m = Mesh::from_obj(&obj).unwrap();
    let colors: Vec<[u8; 3]> = (0..m.points.len())
        .map(|i| [10 * i as u8, 128, 255])
        .collect();
    let out = dir.path().join("lit.gltf");
    lit_mesh::write_gltf(&out, &m, &colors).unwrap();
    let back = mesh::load_gltf(&out).unwrap();
    assert_eq!(back.mesh.points.positions, m.points.positions);
    assert_eq!(back.mesh.triangles, m.triangles);
    // COLOR_0 holds the sRGB-decoded 8-bit values: 255 decodes to 1 exactly.
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let accessor = &doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"]
        .as_u64()
        .unwrap() as usize];
    assert_eq!(accessor["componentType"], json!(5126), "FLOAT");
    assert_eq!(accessor["type"], json!("VEC3"));
    assert_eq!(accessor["count"], json!(colors.len()));
    let view = &doc["bufferViews"][accessor["bufferView"].as_u64().unwrap() as usize];
    let uri = doc["buffers"][0]["uri"].as_str().unwrap();
    let data = base64::engine::general_purpose::STANDARD
        .decode(uri.split_once(";base64,").unwrap().1)
        .unwrap();
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
        + accessor["byteOffset"].as_u64().unwrap_or(0) as usize;
    let floats: Vec<f32> = data[start..start + 12 * colors.len()]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    // IEC 61966-2-1's decoding, written here: c/12.92 up to 0.04045, else
    // ((c + 0.055)/1.055)^2.4.
    let decode = |code: u8| {
        let c = f64::from(code) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    for (i, color) in colors.iter().enumerate() {
        for c in 0..3 {
            let got = floats[3 * i + c];
            let want = decode(color[c]);
            // f32 storage: half an ulp of the value.
            assert!(
                (f64::from(got) - want).abs() <= want * f64::from(f32::EPSILON),
                "vertex {i} channel {c}: COLOR_0 {got} for code {} (want {want})",
                color[c]
            );
        }
        assert_eq!(floats[3 * i + 2], 1.0, "255 decodes to 1 exactly");
    }
    let ply = dir.path().join("lit.ply");
    lit_mesh::write_ply(&ply, &m, &colors).unwrap();
    let bytes = std::fs::read(&ply).unwrap();
    let header_end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let header = std::str::from_utf8(&bytes[..header_end]).unwrap();
    assert!(header.contains("element vertex 4\n") && header.contains("element face 2\n"));
    // 4 vertices × (6 floats + 3 bytes) + 2 faces × (1 + 3·4) bytes.
    assert_eq!(bytes.len() - header_end, 4 * 27 + 2 * 13);
    // The first vertex's color bytes follow its six floats.
    assert_eq!(&bytes[header_end + 24..header_end + 27], &colors[0]);
}

#[test]
fn points_keep_their_order_through_to_world() {
    let scene = model_scene();
    let mut p = Points::with_capacity(2);
    p.push([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    p.push([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]);
    let (s, w) = to_world(&scene, &p);
    assert!(s.model_matrix.is_none());
    // Rz(30)·S(1,2,0.5)·(1,0,0) + t = (cos 30 + 0.5, sin 30 − 1, 2).
    let c = f64::from(30f32.to_radians().cos());
    let sn = f64::from(30f32.to_radians().sin());
    near(
        [w.positions[0][0], w.positions[0][1], w.positions[0][2]],
        [c + 0.5, sn - 1.0, 2.0],
        "p0",
    );
    // (0,1,0) → (−2 sin 30 + 0.5, 2 cos 30 − 1, 2).
    near(
        [w.positions[1][0], w.positions[1][1], w.positions[1][2]],
        [-2.0 * sn + 0.5, 2.0 * c - 1.0, 2.0],
        "p1",
    );
}

/// Normals under a non-uniform scale and a shear, computed by hand: with the
/// upper 3×3 A = [[1, 1, 0], [0, 2, 0], [0, 0, 4]] (rows; x' = x + y), A⁻¹ =
/// [[1, −1/2, 0], [0, 1/2, 0], [0, 0, 1/4]], so the normal matrix A⁻ᵀ takes
/// (1, 0, 0) to (1, −1/2, 0) ∥ (2, −1, 0)/√5 and (1, 1, 1) to (1, 0, 1/4) ∥
/// (4, 0, 1)/√17. A directional light from L = (1, 1, 1)/√3 with a white diffuse
/// material and nothing else lights them n·L = 1/√15 and 5/√51; transforming
/// normals by A itself would give 1/√3 and 2/√6.
#[test]
fn normals_follow_the_inverse_transpose_under_scale_and_shear() {
    let scene = Scene::from_json(
        r#"{"model": [1,0,0,0, 1,2,0,0, 0,0,4,0, 0.5,-1,2,1], "gamma": "none",
            "ambient": [0, 0, 0],
            "material": {"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [0, 0, 0]},
            "lights": [{"kind": "directional", "direction": [-1, -1, -1]}]}"#,
        "sheared.json",
    )
    .unwrap();
    let mut points = Points::with_capacity(2);
    points.push([0.3, -0.2, 0.1], [1.0, 0.0, 0.0]);
    points.push([-0.4, 0.6, 0.2], [1.0, 1.0, 1.0]);
    let want = [1.0 / 15f64.sqrt(), 5.0 / 51f64.sqrt()];
    let packed = PackedScene::new(&scene);
    let mut backends: Vec<(&str, Vec<[f64; 3]>)> = vec![
        ("reference", reference::evaluate(&scene, &points)),
        (
            "cpu",
            cpu::evaluate(&scene, &points)
                .iter()
                .map(|c| c.map(f64::from))
                .collect(),
        ),
        (
            "cpu-simd",
            cpu_simd::evaluate_packed(&packed, &points)
                .iter()
                .map(|c| c.map(f64::from))
                .collect(),
        ),
    ];
    if let Some(g) = gpu("normals under a shear") {
        let colors = g.evaluate(&scene, &points).unwrap();
        backends.push(("gpu", colors.iter().map(|c| c.map(f64::from)).collect()));
    }
    for (name, colors) in backends {
        for (i, (got, want)) in crate::common::paired(name, &colors, &want) {
            for (c, x) in got.iter().enumerate() {
                // f32 evaluators: the agreement bound; the f64 reference: 1e-12.
                let allowed = if name == "reference" {
                    1e-12
                } else {
                    1e-4 * want + 1e-6
                };
                assert!(
                    (x - want).abs() <= allowed,
                    "{name} point {i} channel {c}: {x} vs {want} by hand"
                );
            }
        }
    }
}
