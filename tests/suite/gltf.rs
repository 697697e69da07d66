//! glTF files read as the spec and our docs say: document order (rows, lights,
//! the first camera), orthographic cameras refused, KHR_lights_punctual's rules,
//! errors in the file's own terms; on small files of our own that reproduce each
//! structure, and on four real files read in place from ../shared/data/gltf/.
//!
//! The expectations on the real files are computed here from their JSON and
//! buffer bytes (serde_json, glam), not through the loader under test.

use std::path::{Path, PathBuf};

use glam::{DMat4, DQuat, DVec3};
use lightbench::input::mesh;
use lightbench::scene::LightSource;
use serde_json::{json, Value};

use crate::common::shared_data;
use crate::meshes::{f32_bytes, with_data_uri};

/// One triangle's positions and indices, shared by every mesh of `doc`.
fn triangle_bin() -> Vec<u8> {
    let mut bin = f32_bytes(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    bin.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    bin.extend([0u8, 0]);
    bin
}

/// A document whose every mesh is that triangle, with `nodes` and scene roots.
fn doc(roots: &[usize], nodes: Value, extra: Value) -> Value {
    let mut d = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": roots}],
        "nodes": nodes,
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": 44}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ]
    });
    for (k, v) in extra.as_object().unwrap() {
        d[k] = v.clone();
    }
    with_data_uri(d, &triangle_bin())
}

fn write(dir: &Path, name: &str, d: &Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec(d).unwrap()).unwrap();
    path
}

#[test]
fn rows_follow_document_order() {
    // Roots 2, 0, 4 in that order; node 2 has children 3 then 1. Document order
    // is 2, 3, 1, 0, 4: each a triangle translated by 10 × its node index in x.
    let node = |i: usize, children: &[usize]| json!({"mesh": 0, "translation": [10.0 * i as f64, 0, 0], "children": children});
    let nodes = json!([
        node(0, &[]),
        node(1, &[]),
        node(2, &[3, 1]),
        node(3, &[]),
        node(4, &[])
    ]);
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "order.gltf", &doc(&[2, 0, 4], nodes, json!({})));
    let m = mesh::load_gltf(&path).unwrap().mesh;
    let firsts: Vec<f32> = m.points.positions.chunks(3).map(|t| t[0][0]).collect();
    // Children are relative to their parent: node 3 and 1 sit at 20 + 30, 20 + 10.
    assert_eq!(firsts, [20.0, 50.0, 30.0, 0.0, 40.0]);
    // Each triangle's vertices in the accessor's order.
    assert_eq!(&m.points.positions[3][..3], &[50.0, 0.0, 0.0]);
    assert_eq!(&m.points.positions[4][..3], &[51.0, 0.0, 0.0]);
}

#[test]
fn the_first_camera_is_the_first_in_document_order() {
    // The perspective camera is on a child of the first root; a later root holds
    // an orthographic one (as PlayCanvas's geometry-camera-light.glb does).
    let nodes = json!([
        {"mesh": 0, "children": [1]},
        {"translation": [0, 0, 7], "camera": 0},
        {"translation": [0, 9, 0], "camera": 1}
    ]);
    let cameras = json!({"cameras": [
        {"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}},
        {"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}}
    ]});
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "cams.gltf",
        &doc(&[0, 2], nodes.clone(), cameras.clone()),
    );
    let import = mesh::load_gltf(&path).unwrap();
    let camera = import.camera.expect("a camera");
    assert_eq!(camera.position, [0.0, 0.0, 7.0]);
    assert_eq!(camera.fov_deg, Some(0.5f64.to_degrees()));
    // The orthographic camera first: refused, naming its node.
    let path = write(dir.path(), "ortho.gltf", &doc(&[2, 0], nodes, cameras));
    let e = mesh::load_gltf(&path).unwrap_err().to_string();
    assert!(
        e.contains("nodes[2].camera") && e.contains("orthographic"),
        "{e}"
    );
}

/// A document with one spot light of these angles on its second root.
fn spot_doc(inner: f64, outer: f64) -> Value {
    doc(
        &[0, 1],
        json!([{"mesh": 0}, {"translation": [0, 0, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}}]),
        json!({
            "extensionsUsed": ["KHR_lights_punctual"],
            "extensions": {"KHR_lights_punctual": {"lights": [
                {"type": "spot", "intensity": 5, "spot": {"innerConeAngle": inner, "outerConeAngle": outer}}
            ]}}
        }),
    )
}

#[test]
fn lights_that_break_the_spec_are_errors_in_the_files_terms() {
    let dir = tempfile::tempdir().unwrap();
    let ext = "extensions.KHR_lights_punctual.lights[0]";
    let mut cases: Vec<(&str, Value, String)> = vec![
        (
            "outer-below-inner",
            spot_doc(0.5, 0.3),
            format!("{ext}.spot.innerConeAngle"),
        ),
        (
            "outer-above-right-angle",
            spot_doc(0.1, 1.7),
            format!("{ext}.spot.outerConeAngle"),
        ),
        (
            "negative-inner",
            spot_doc(-0.1, 0.5),
            format!("{ext}.spot.innerConeAngle"),
        ),
        (
            "inner-equals-outer",
            spot_doc(0.4, 0.4),
            format!("{ext}.spot.innerConeAngle"),
        ),
    ];
    let mut range = spot_doc(0.1, 0.5);
    range["extensions"]["KHR_lights_punctual"]["lights"][0]["range"] = json!(0);
    cases.push(("range-zero", range, format!("{ext}.range")));
    let mut color = spot_doc(0.1, 0.5);
    color["extensions"]["KHR_lights_punctual"]["lights"][0]["color"] = json!([1.5, 0, 0]);
    cases.push(("color-above-one", color, format!("{ext}.color")));
    let mut index = spot_doc(0.1, 0.5);
    index["nodes"][1]["extensions"]["KHR_lights_punctual"]["light"] = json!(4);
    cases.push((
        "bad-index",
        index,
        "nodes[1].extensions.KHR_lights_punctual.light".into(),
    ));
    for (name, d, field) in cases {
        let path = write(dir.path(), &format!("{name}.gltf"), &d);
        let e = mesh::load_gltf(&path).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}: {field}: ", path.display())),
            "{name}: {e}"
        );
        assert!(
            !e.contains('\n') && !e.contains("lights[1].") && !e.contains("inner_deg"),
            "{name}: {e}"
        );
    }
    // The spec's edges are fine: inner 0, outer exactly π/2 (as f32).
    let path = write(
        dir.path(),
        "edges.gltf",
        &spot_doc(0.0, f64::from(std::f32::consts::FRAC_PI_2)),
    );
    mesh::load_gltf(&path).expect("0 <= inner < outer <= π/2");
}

#[test]
fn the_command_refuses_a_bad_cone_with_exit_2_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "bad.gltf", &spot_doc(0.5, 0.3));
    let out = dir.path().join("out.csv");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_lightbench"))
        .args(["eval", "--backend", "reference", "--gltf"])
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    // Matched by content, not by counting lines.
    assert!(
        err.lines()
            .any(|l| l.starts_with("error: ") && l.contains("spot.innerConeAngle")),
        "{err}"
    );
    assert!(!out.exists());
}

/// A glTF or GLB file's JSON and its first buffer's bytes, read here.
fn raw(path: &Path) -> (Value, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    if bytes.starts_with(b"glTF") {
        let u = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
        let json_len = u(12);
        let j: Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
        let bin_at = 20 + json_len;
        let bin = bytes[bin_at + 8..bin_at + 8 + u(bin_at)].to_vec();
        return (j, bin);
    }
    let j: Value = serde_json::from_slice(&bytes).unwrap();
    let uri = j["buffers"][0]["uri"].as_str().unwrap();
    (j.clone(), std::fs::read(path.with_file_name(uri)).unwrap())
}

/// A node's local matrix from its JSON (`matrix`, or T·R·S).
fn local(n: &Value) -> DMat4 {
    let v = |k: &str, d: &[f64]| -> Vec<f64> {
        n.get(k).map_or(d.to_vec(), |a| {
            a.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
    };
    if n.get("matrix").is_some() {
        return DMat4::from_cols_slice(&v("matrix", &[]));
    }
    let (t, r, s) = (
        v("translation", &[0.0; 3]),
        v("rotation", &[0., 0., 0., 1.]),
        v("scale", &[1.0; 3]),
    );
    DMat4::from_scale_rotation_translation(
        DVec3::new(s[0], s[1], s[2]),
        DQuat::from_xyzw(r[0], r[1], r[2], r[3]),
        DVec3::new(t[0], t[1], t[2]),
    )
}

/// The default scene's nodes in document order with their world matrices.
fn walk(j: &Value) -> Vec<(usize, DMat4)> {
    fn visit(j: &Value, i: usize, parent: DMat4, out: &mut Vec<(usize, DMat4)>) {
        let n = &j["nodes"][i];
        let world = parent * local(n);
        out.push((i, world));
        for c in n["children"].as_array().into_iter().flatten() {
            visit(j, c.as_u64().unwrap() as usize, world, out);
        }
    }
    let scene = j["scene"].as_u64().unwrap_or(0) as usize;
    let mut out = Vec::new();
    for r in j["scenes"][scene]["nodes"].as_array().unwrap() {
        visit(j, r.as_u64().unwrap() as usize, DMat4::IDENTITY, &mut out);
    }
    out
}

/// Vertex `k` of an f32 VEC3 accessor, read from the buffer bytes.
fn vec3_at(j: &Value, bin: &[u8], accessor: usize, k: usize) -> DVec3 {
    let a = &j["accessors"][accessor];
    let view = &j["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let offset = |v: &Value| v["byteOffset"].as_u64().unwrap_or(0) as usize;
    let stride = view["byteStride"].as_u64().unwrap_or(12) as usize;
    let at = offset(view) + offset(a) + k * stride;
    let f = |i: usize| {
        f64::from(f32::from_le_bytes(
            bin[at + 4 * i..at + 4 * i + 4].try_into().unwrap(),
        ))
    };
    DVec3::new(f(0), f(1), f(2))
}

const REAL: [&str; 4] = [
    "gltf/LightsPunctualLamp/LightsPunctualLamp.gltf",
    "gltf/IridescenceSuzanne/IridescenceSuzanne.gltf",
    "gltf/PlayCanvasLights/Lights.glb",
    "gltf/PlayCanvasGeometryCameraLight/geometry-camera-light.glb",
];

#[test]
fn real_files_rows_lights_and_camera_follow_document_order() {
    for rel in REAL {
        let Some(path) = shared_data("real glTF files", rel) else {
            return;
        };
        let (j, bin) = raw(&path);
        let import = mesh::load_gltf(&path).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let order = walk(&j);
        // Rows: every primitive of every mesh node in document order, each
        // primitive's first vertex at the row where it starts.
        let mut row = 0;
        let mut lights = Vec::new();
        for (i, world) in &order {
            let n = &j["nodes"][*i];
            if let Some(m) = n["mesh"].as_u64() {
                for prim in j["meshes"][m as usize]["primitives"].as_array().unwrap() {
                    let pos = prim["attributes"]["POSITION"].as_u64().unwrap() as usize;
                    let want = world.transform_point3(vec3_at(&j, &bin, pos, 0));
                    let got = &import.mesh.points.positions[row];
                    for c in 0..3 {
                        assert!(
                            (f64::from(got[c]) - want[c]).abs() <= 1e-5 * (1.0 + want[c].abs()),
                            "{rel}: row {row} (node {i}): {got:?} vs {want}"
                        );
                    }
                    row += j["accessors"][pos]["count"].as_u64().unwrap() as usize;
                }
            }
            if n["extensions"]["KHR_lights_punctual"]["light"].is_u64() {
                lights.push(world.transform_point3(DVec3::ZERO));
            }
        }
        assert_eq!(import.mesh.points.len(), row, "{rel}: every vertex once");
        // Lights in document order (positions of their nodes; directional ones
        // carry a direction only).
        let scene = mesh::scene_with_gltf(None, &import, &path, None).unwrap();
        assert_eq!(scene.lights.len(), lights.len(), "{rel}");
        for (l, want) in scene.lights.iter().zip(&lights) {
            if let LightSource::Point { position, .. } | LightSource::Spot { position, .. } =
                l.source
            {
                let d = DVec3::from_array(position.map(f64::from)) - *want;
                assert!(
                    d.length() < 1e-5,
                    "{rel}: light at {position:?}, its node at {want}"
                );
            }
        }
        // The camera: the first node in document order with one.
        let first = order
            .iter()
            .find(|(i, _)| j["nodes"][*i]["camera"].is_u64());
        match (first, import.camera) {
            (None, None) => {}
            (Some((i, world)), Some(c)) => {
                let want = world.transform_point3(DVec3::ZERO);
                let d = DVec3::from_array(c.position) - want;
                assert!(d.length() < 1e-9, "{rel}: camera of node {i}");
                let cam = &j["cameras"][j["nodes"][*i]["camera"].as_u64().unwrap() as usize];
                assert_eq!(cam["type"], "perspective", "{rel}");
            }
            other => panic!("{rel}: camera {other:?}"),
        }
    }
}

#[test]
fn geometry_camera_light_is_seen_from_its_perspective_camera() {
    let rel = "gltf/PlayCanvasGeometryCameraLight/geometry-camera-light.glb";
    let Some(path) = shared_data("PlayCanvas camera", rel) else {
        return;
    };
    let import = mesh::load_gltf(&path).unwrap();
    let c = import.camera.unwrap();
    // Node 2 ("CameraPersp"), a root: its translation is its world position.
    // The file's numbers are f32; the loader widens them exactly to f64.
    let json: [f64; 3] = [4.559937477111816, -7.584074020385742, 4.958309173583984];
    assert_eq!(c.position, json.map(|x| f64::from(x as f32)));
    let yfov = 0.39959648408210363f64 as f32;
    assert_eq!(c.fov_deg, Some(f64::from(yfov).to_degrees()));
}
