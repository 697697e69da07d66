//! Fuzzing every parser a user can feed: scene JSON (mutated files and generated
//! structures), points CSV, OBJ, glTF and GLB, and the command line's number
//! parsers. Every case must end in a value or a clean one-line error, never a
//! panic, within an allocation bound (which catches a small file that makes the
//! parser allocate for a count it read).
//!
//! `cargo test` runs a fast seeded subset (LIGHTBENCH_FUZZ_CASES per target,
//! default 256); the full run is
//! `LIGHTBENCH_FUZZ_CASES=16000 cargo test --release --test fuzz` (8 targets,
//! 128,000 cases). A failure prints the shrunk input; proptest's seed is fixed by
//! `LIGHTBENCH_FUZZ_SEED` (default 1) so runs are reproducible.

use std::path::Path;

use lightbench::eval::cpu;
use lightbench::eval::reference;
use lightbench::input::args;
use lightbench::input::mesh::{self, Mesh};
use lightbench::kernel::pack::PackedScene;
use lightbench::Points;
use lightbench::Scene;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// The most a case may allocate at once on its thread. Every input here is a few
/// kilobytes, and the evaluations behind an accepted scene a few points, so
/// anything near this is a parser allocating for a count it read (a glTF
/// `count` of 10^12) instead of refusing it. Counted by the suite's allocator:
/// deterministic, unlike a wall-clock limit on a busy machine.
const CASE_BYTES: usize = 64 << 20;

fn cases() -> u32 {
    std::env::var("LIGHTBENCH_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256)
}

fn runner() -> TestRunner {
    let seed: u64 = std::env::var("LIGHTBENCH_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    TestRunner::new_with_rng(
        Config {
            cases: cases(),
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
    )
}

/// The floors below are about half the shares accepted at 256 cases with seed 1
/// (glb: one case; a mutated binary container's lengths rarely stay right, and
/// its JSON is fuzzed as glTF).
///
/// Runs `check` on every generated input, each within [`CASE_BYTES`]; `check`
/// says whether the input was accepted (a value) or refused (a clean error). At
/// least `floor` of the cases must be accepted: a generator whose inputs are all
/// refused never reaches the checks behind the syntax.
fn fuzz<S: Strategy>(name: &str, floor: f64, strategy: S, check: impl Fn(&S::Value) -> bool) {
    let accepted = std::sync::atomic::AtomicUsize::new(0);
    let ran = std::sync::atomic::AtomicUsize::new(0);
    runner()
        .run(&strategy, |input| {
            let (ok, bytes) = crate::common::alloc::peak_bytes(|| check(&input));
            ran.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            if ok {
                accepted.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            prop_assert!(bytes < CASE_BYTES, "{name}: a case allocated {bytes} bytes");
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let (ran, accepted) = (ran.into_inner(), accepted.into_inner());
    // Straight to stderr so the counts show under `cargo test` too.
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "fuzz {name}: {ran} cases, {accepted} accepted, the rest refused with an error"
    );
    assert!(ran >= cases() as usize, "{name}: only {ran} cases ran");
    let least = (floor * ran as f64).ceil() as usize;
    assert!(
        accepted >= least,
        "{name}: {accepted} of {ran} inputs accepted, below the floor of {least}"
    );
}

/// Tokens that break parsers: numbers at and past the f32 range, signs, huge
/// counts, structure, and the scene format's own names.
const TOKENS: &[&str] = &[
    "1e39",
    "-1e39",
    "1e-45",
    "-0",
    "0",
    "-1",
    "NaN",
    "inf",
    "1e308",
    "1e400",
    "99999999999999999999",
    "4294967296",
    "18446744073709551616",
    "0.5",
    "3.4028236e38",
    "\"",
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "null",
    "true",
    "\\u0000",
    "\u{feff}",
    "\n",
    "\r\n",
    "\"kind\"",
    "\"spot\"",
    "\"point\"",
    "\"directional\"",
    "\"model\"",
    "\"windowed\"",
    "\"inverse_square\"",
    "\"threejs\"",
    "\"polynomial\"",
    "\"range\"",
    "\"decay\"",
    "\"preset\"",
    "\"opengl\"",
    "\"bevy\"",
    "\"profile\"",
    "\"squared\"",
    "\"outer_deg\"",
    "\"inner_deg\"",
    "\"min_width\"",
    "\"position\"",
    "[0,0,0,0]",
    "[1,0,0,0, 0,1,0,0, 0,0,0,0, 0,0,0,1]",
    "v ",
    "vn ",
    "f ",
    "1//1",
    "-1",
    "/",
    "#",
    "x,y,z,nx,ny,nz",
    "glTF",
    "JSON",
    "BIN\0",
    "\"count\": 1000000000000",
    "\"byteLength\": 1000000000000",
    "\"bufferView\": 99",
    "\"accessors\": []",
    "\"nodes\": [{\"children\": [0]}]",
];

#[derive(Debug, Clone)]
enum Edit {
    Flip(usize, u8),
    Delete(usize, usize),
    Insert(usize, usize),
    Duplicate(usize, usize, usize),
    /// Replaces the i-th number in the text with a number token: the syntax
    /// stays valid, so the edit reaches the checks behind it.
    Number(usize, usize),
}

/// The tokens of [`TOKENS`] that are numbers.
fn number_tokens() -> Vec<&'static str> {
    TOKENS
        .iter()
        .copied()
        .filter(|t| t.parse::<f64>().is_ok() && !t.contains(char::is_whitespace))
        .collect()
}

/// The byte ranges of the numbers in `v` (runs of digits, signs, dots and
/// exponents that start with a digit or a sign).
fn numbers(v: &[u8]) -> Vec<std::ops::Range<usize>> {
    let is_part = |b: u8| b.is_ascii_digit() || matches!(b, b'.' | b'-' | b'+' | b'e' | b'E');
    let mut out = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let starts = (v[i].is_ascii_digit() || v[i] == b'-')
            && (i == 0 || !v[i - 1].is_ascii_alphanumeric());
        if starts {
            let start = i;
            while i < v.len() && is_part(v[i]) {
                i += 1;
            }
            out.push(start..i);
        } else {
            i += 1;
        }
    }
    out
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        1 => (any::<usize>(), 1usize..32).prop_map(|(i, n)| Edit::Delete(i, n)),
        1 => (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Edit::Insert(i, t)),
        1 => (any::<usize>(), 1usize..64, any::<usize>())
            .prop_map(|(i, n, at)| Edit::Duplicate(i, n, at)),
        4 => (any::<usize>(), any::<usize>()).prop_map(|(i, t)| Edit::Number(i, t)),
    ]
}

/// A seed with 1–8 edits applied (positions taken modulo the current length).
fn mutated(seeds: Vec<Vec<u8>>) -> impl Strategy<Value = Vec<u8>> {
    // Mostly one or two edits, so a good share of mutants stays readable and
    // reaches the checks behind the syntax.
    let edits = prop_oneof![3 => prop::collection::vec(edit(), 1..3), 1 => prop::collection::vec(edit(), 3..9)];
    (0..seeds.len(), edits).prop_map(move |(s, edits)| {
        let mut v = seeds[s].clone();
        for e in edits {
            let at = |i: usize, len: usize| if len == 0 { 0 } else { i % (len + 1) };
            match e {
                Edit::Flip(i, b) if !v.is_empty() => {
                    let i = i % v.len();
                    v[i] ^= b | 1;
                }
                Edit::Flip(..) => {}
                Edit::Delete(i, n) => {
                    let i = at(i, v.len());
                    let end = (i + n).min(v.len());
                    v.drain(i..end);
                }
                Edit::Insert(i, t) => {
                    let i = at(i, v.len());
                    v.splice(i..i, TOKENS[t].bytes());
                }
                Edit::Duplicate(i, n, to) => {
                    let i = at(i, v.len());
                    let end = (i + n).min(v.len());
                    let piece: Vec<u8> = v[i..end].to_vec();
                    let to = at(to, v.len());
                    v.splice(to..to, piece);
                }
                Edit::Number(i, t) => {
                    let found = numbers(&v);
                    if !found.is_empty() {
                        let tokens = number_tokens();
                        let range = found[i % found.len()].clone();
                        v.splice(range, tokens[t % tokens.len()].bytes());
                    }
                }
            }
        }
        v
    })
}

fn repo(p: &str) -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(p)).unwrap()
}

const EVERY_MODEL: &str = r#"{"preset": "filament", "model": [2,0,0,0, 0,1,0,0, 0,0,1,0, 1,2,3,1],
  "camera": [0, 2, 6], "look_at": [0, 0, 0], "gamma": {"exponent": 0.45, "scale": 1},
  "material": {"specular": [0.5, 0.5, 0.5], "shininess": 16},
  "lights": [
    {"kind": "directional", "position": [1, 1, 0, 0]},
    {"kind": "point", "position": [0, 1, 0], "attenuation": {"model": "inverse_square", "range": 3}},
    {"kind": "point", "position": [0, 1, 0, 1], "attenuation": {"model": "threejs", "range": 5, "decay": 1.5}},
    {"kind": "spot", "position": [0, 2, 0], "direction": [0, -1, 0], "outer_deg": 30, "inner_deg": 20,
     "profile": "squared", "min_width": 0.001, "attenuation": {"constant": 1, "linear": 0.1, "quadratic": 0.01, "range": 4}},
    {"kind": "spot", "position": [0, 2, 0], "direction": [0, -1, 0], "outer_deg": 30, "profile": "exponent", "exponent": 4}
  ]}"#;

fn scene_seeds() -> Vec<Vec<u8>> {
    vec![
        repo("scenes/default.json"),
        repo("scenes/engines.json"),
        EVERY_MODEL.as_bytes().to_vec(),
        b"{}".to_vec(),
    ]
}

/// What a valid scene goes on to: packing, specialization, both evaluators on a
/// few points (including a point at a light and a zero normal), culling's scene,
/// and a round trip through to_json.
fn use_scene(scene: &Scene) {
    let packed = PackedScene::new(scene);
    let _ = packed.features.overrides();
    let _ = packed.features.describe();
    let mut points = Points::with_capacity(4);
    points.push([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    points.push([0.0, 1.0, 0.0], [0.0, 0.0, 0.0]);
    points.push([1e30, -1e-30, 3.0], [1.0, 1.0, 1.0]);
    points.push(scene.camera, [0.0, 0.0, 1.0]);
    let exact = reference::evaluate(scene, &points);
    let f32_results = [
        ("cpu", cpu::evaluate(scene, &points)),
        (
            "cpu-simd",
            lightbench::eval::cpu_simd::evaluate_packed(&packed, &points),
        ),
    ];
    // A parsed scene has finite f32 fields, and precise numerics claim every
    // finite input: no NaN anywhere, and where the exact value fits f32 (below
    // half its largest value, clear of overflow in the last rounding) a finite
    // f32 result.
    for (i, e) in exact.iter().enumerate() {
        for c in 0..3 {
            assert!(
                !e[c].is_nan(),
                "reference point {i}: NaN for {}",
                scene.to_json()
            );
            for (name, got) in &f32_results {
                let x = got[i][c];
                assert!(!x.is_nan(), "{name} point {i}: NaN for {}", scene.to_json());
                if e[c].abs() < f64::from(f32::MAX) / 2.0 {
                    assert!(
                        x.is_finite(),
                        "{name} point {i}: {x} where the reference is {} for {}",
                        e[c],
                        scene.to_json()
                    );
                }
            }
        }
    }
    let _ = lightbench::cull::CullScene::new(scene);
    let back = Scene::from_json(&scene.to_json(), "back.json").expect("to_json reads back");
    assert_eq!(back.lights, scene.lights, "to_json round trip");
}

/// A parsed scene goes on through [`use_scene`] (true); an error must be one line (false).
fn scene_outcome(parsed: lightbench::Result<Scene>) -> bool {
    match parsed {
        Ok(scene) => {
            use_scene(&scene);
            true
        }
        Err(e) => {
            one_line(&e);
            false
        }
    }
}

fn one_line(e: &lightbench::Error) {
    let text = e.to_string();
    assert!(
        !text.chars().any(char::is_control),
        "an error with a control character: {text:?}"
    );
}

#[test]
fn the_allocation_bound_sees_an_allocation() {
    let (v, bytes) = crate::common::alloc::peak_bytes(|| vec![1u8; 1 << 20]);
    assert_eq!(v.len(), 1 << 20);
    assert!(bytes >= 1 << 20, "{bytes}");
    // Freed memory is not counted again.
    let ((), bytes) = crate::common::alloc::peak_bytes(|| ());
    assert!(bytes < 1 << 10, "{bytes}");
}

#[test]
fn fuzz_scene_files() {
    fuzz(
        "scene json (mutated)",
        0.1,
        mutated(scene_seeds()),
        |bytes| {
            let text = String::from_utf8_lossy(bytes);
            scene_outcome(Scene::from_json(&text, "fuzz.json"))
        },
    );
}

/// Generated scene structures: valid syntax, every field, values from the whole
/// f64 range and the edges of f32's.
fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        -4.0..4.0f64,
        Just(0.0),
        Just(-0.0),
        Just(1e39),
        Just(-1e39),
        Just(1e-45),
        Just(3.4e38),
        Just(1e-30),
        Just(1e30),
        any::<f64>().prop_filter("JSON has no NaN or inf", |x| x.is_finite()),
    ]
}

fn vec3() -> impl Strategy<Value = serde_json::Value> {
    prop_oneof![
        4 => prop::collection::vec(-4.0..4.0f64, 3..4).prop_map(|v| serde_json::json!(v)),
        1 => prop::collection::vec(number(), 0..5).prop_map(|v| serde_json::json!(v)),
    ]
}

/// Mostly plausible values, sometimes an extreme one.
fn plausible() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 0.0..90.0f64, 1 => number()]
}

fn light() -> impl Strategy<Value = serde_json::Value> {
    let kinds = prop::sample::select(vec![
        "directional",
        "point",
        "spot",
        "spot",
        "point",
        "area",
    ]);
    let models = prop::sample::select(vec![
        "polynomial",
        "inverse_square",
        "windowed",
        "threejs",
        "none",
    ]);
    let profiles = prop::sample::select(vec![
        "hard",
        "smoothstep",
        "linear",
        "squared",
        "exponent",
        "cubic",
    ]);
    (kinds, vec3(), vec3(), models, plausible(), plausible(), plausible(), (plausible(), plausible(), plausible(), plausible()), profiles, any::<u8>())
        .prop_map(|(kind, p, d, model, k0, k1, k2, (outer, inner, exponent, range), profile, mask)| {
            let mut o = serde_json::json!({"kind": kind});
            let set = |o: &mut serde_json::Value, bit: u8, key: &str, v: serde_json::Value| {
                if mask & bit != 0 {
                    o[key] = v;
                }
            };
            // Position, direction and outer angle are required: present unless
            // both of two bits say otherwise.
            let required = mask | ((mask >> 4) & 0b11) | (((mask >> 2) & 1) << 4);
            let set_req = |o: &mut serde_json::Value, bit: u8, key: &str, v: serde_json::Value| {
                if required & bit != 0 {
                    o[key] = v;
                }
            };
            set_req(&mut o, 1, "position", p);
            set_req(&mut o, 2, "direction", d);
            let mut a = serde_json::json!({"constant": k0, "linear": k1, "quadratic": k2, "range": range, "decay": exponent});
            if mask & 4 != 0 {
                a["model"] = serde_json::json!(model);
            }
            set(&mut o, 8, "attenuation", a);
            set_req(&mut o, 16, "outer_deg", serde_json::json!(outer));
            set(&mut o, 32, "inner_deg", serde_json::json!(inner));
            set(&mut o, 64, "exponent", serde_json::json!(exponent));
            set(&mut o, 128, "profile", serde_json::json!(profile));
            o
        })
}

#[test]
fn fuzz_generated_scenes() {
    let presets = prop::sample::select(vec![
        "lecture",
        "opengl",
        "learnopengl",
        "gltf",
        "filament",
        "bevy",
        "threejs",
        "unreal",
    ]);
    let strategy = (
        presets,
        prop::collection::vec(light(), 0..6),
        vec3(),
        number(),
        // Mostly a matrix of the right length, so the scene reaches its checks.
        prop_oneof![
            3 => prop::collection::vec(plausible(), 16..17),
            1 => prop::collection::vec(number(), 14..18),
        ],
        any::<u8>(),
    );
    fuzz(
        "scene json (generated)",
        0.02,
        strategy,
        |(preset, lights, camera, shininess, matrix, mask)| {
            let mut root = serde_json::json!({"lights": lights, "camera": camera,
            "material": {"shininess": shininess}});
            if mask & 1 != 0 {
                root["preset"] = serde_json::json!(preset);
            }
            if mask & 2 != 0 {
                root["model"] = serde_json::json!(matrix);
            }
            if mask & 4 != 0 {
                root["gamma"] = serde_json::json!(if mask & 8 != 0 { "srgb" } else { "none" });
            }
            scene_outcome(Scene::from_json(&root.to_string(), "gen.json"))
        },
    );
}

#[test]
fn fuzz_points_csv() {
    let seeds = vec![
        b"x,y,z,nx,ny,nz\n0,0,0,0,0,1\n1,0.5,-0.25,0.2,0.1,1\n-1,-1,0.5,0,1,1\n".to_vec(),
        b"\xef\xbb\xbfx,y,z,nx,ny,nz\r\n1e30,2,3,0,0,1\r\n\r\n".to_vec(),
    ];
    fuzz(
        "points csv",
        0.09,
        mutated(seeds),
        |bytes| match Points::from_csv(std::io::Cursor::new(bytes), "fuzz.csv") {
            Ok(p) => {
                for (a, b) in p.positions.iter().zip(&p.normals) {
                    assert!(
                        a.iter().chain(b).all(|x| x.is_finite()),
                        "a non-finite value was accepted"
                    );
                }
                true
            }
            Err(e) => {
                one_line(&e);
                false
            }
        },
    );
}

#[test]
fn fuzz_obj() {
    let Some(path) = crate::common::shared_data("fuzz_obj's seed", "bunny.obj") else {
        return;
    };
    let bunny = std::fs::read(path).unwrap();
    // The bunny's header and first hundred vertices and faces (the whole file per
    // case would make each case slow, not more varied).
    let head: Vec<u8> = String::from_utf8_lossy(&bunny)
        .lines()
        .filter(|l| l.starts_with("v") || l.starts_with('#'))
        .take(200)
        .chain(["f 1//1 2//2 3//3", "f 2//2 3//3 4//4", "f 1 2 3 4"])
        .collect::<Vec<_>>()
        .join("\n")
        .into_bytes();
    let seeds = vec![
        head,
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1 2 3\nf 2 4 3\n".to_vec(),
        b"o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\no b\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf -3 -2 -1\n".to_vec(),
    ];
    fuzz(
        "obj",
        0.12,
        mutated(seeds),
        |bytes| match Mesh::from_obj_reader(&mut std::io::Cursor::new(bytes), Path::new("fuzz.obj"))
        {
            Ok(m) => {
                assert!(m
                    .triangles
                    .iter()
                    .flatten()
                    .all(|&i| (i as usize) < m.points.len()));
                true
            }
            Err(e) => {
                one_line(&e);
                false
            }
        },
    );
}

/// A small glTF: a triangle with normals and indices, a light, a camera.
fn gltf_parts() -> (serde_json::Value, Vec<u8>) {
    let mut bin: Vec<u8> = [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]]
        .iter()
        .flatten()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    bin.extend(
        [[0f32, 0., 1.]; 3]
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes()),
    );
    bin.extend([0u16, 1, 2, 0].iter().flat_map(|x| x.to_le_bytes()));
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "spot", "intensity": 5, "range": 3, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}}]}},
        "scene": 0, "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0, "scale": [1, 2, 3], "children": [2]},
                  {"translation": [0, 0, 4], "extensions": {"KHR_lights_punctual": {"light": 0}}},
                  {"camera": 0, "rotation": [0, 0.6, 0, 0.8]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                        {"buffer": 0, "byteOffset": 36, "byteLength": 36, "byteStride": 12},
                        {"buffer": 0, "byteOffset": 72, "byteLength": 6}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                      {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
                      {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}]
    });
    (doc, bin)
}

/// Whether the file imported and its scene read.
fn check_gltf(bytes: &[u8], dir: &Path) -> bool {
    match mesh::load_gltf_bytes(bytes, &dir.join("fuzz.gltf")) {
        Ok(import) => {
            let m = &import.mesh;
            assert!(m
                .triangles
                .iter()
                .flatten()
                .all(|&i| (i as usize) < m.points.len()));
            scene_outcome(mesh::scene_with_gltf(
                None,
                &import,
                &dir.join("fuzz.gltf"),
                None,
            ))
        }
        Err(e) => {
            one_line(&e);
            false
        }
    }
}

/// [`gltf_parts`] as one self-contained file: its buffer in a base64 data URI.
fn gltf_with_data_uri() -> serde_json::Value {
    use base64::Engine;
    let (mut doc, bin) = gltf_parts();
    doc["buffers"][0]["uri"] = serde_json::json!(format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bin)
    ));
    doc
}

#[test]
fn the_gltf_seeds_import() {
    let doc = gltf_with_data_uri();
    let dir = tempfile::tempdir().unwrap();
    assert!(
        check_gltf(&serde_json::to_vec(&doc).unwrap(), dir.path()),
        "the seed must import, or mutants start from an error"
    );
    assert!(
        check_gltf(&glb_seed(), dir.path()),
        "the GLB seed must import"
    );
}

#[test]
fn fuzz_gltf() {
    let doc = gltf_with_data_uri();
    let dir = tempfile::tempdir().unwrap();
    let seeds = vec![serde_json::to_vec_pretty(&doc).unwrap()];
    fuzz("gltf", 0.04, mutated(seeds), |bytes| {
        check_gltf(bytes, dir.path())
    });
}

/// The glTF document with 1–5 of its fields set to values that test the
/// importer's checks (counts, strides, offsets, types, references, transforms)
/// rather than the JSON parser's.
#[test]
fn fuzz_gltf_fields() {
    const FIELDS: &[&str] = &[
        "/accessors/0/count",
        "/accessors/1/count",
        "/accessors/2/count",
        "/accessors/0/componentType",
        "/accessors/1/type",
        "/accessors/2/componentType",
        "/accessors/0/byteOffset",
        "/accessors/1/bufferView",
        "/accessors/0/sparse",
        "/bufferViews/0/byteOffset",
        "/bufferViews/1/byteLength",
        "/bufferViews/1/byteStride",
        "/bufferViews/2/buffer",
        "/buffers/0/byteLength",
        "/meshes/0/primitives/0/indices",
        "/meshes/0/primitives/0/mode",
        "/meshes/0/primitives/0/attributes/NORMAL",
        "/nodes/0/children",
        "/nodes/0/scale",
        "/nodes/0/matrix",
        "/nodes/1/translation",
        "/nodes/2/rotation",
        "/nodes/0/mesh",
        "/scene",
        "/scenes/0/nodes",
        "/extensions/KHR_lights_punctual/lights/0/spot",
        "/extensions/KHR_lights_punctual/lights/0/range",
        "/extensions/KHR_lights_punctual/lights/0/intensity",
        "/cameras/0/perspective/yfov",
    ];
    let values = || {
        prop::sample::select(vec![
            serde_json::json!(0),
            serde_json::json!(-1),
            serde_json::json!(1),
            serde_json::json!(3),
            serde_json::json!(4),
            serde_json::json!(1_000_000_000_000u64),
            serde_json::json!(4294967296u64),
            serde_json::json!(18446744073709551615u64),
            serde_json::json!(5120),
            serde_json::json!(5126),
            serde_json::json!(5125),
            serde_json::json!("VEC4"),
            serde_json::json!("SCALAR"),
            serde_json::json!(null),
            serde_json::json!([]),
            serde_json::json!([0]),
            serde_json::json!([0, 0]),
            serde_json::json!([1e39, 0, 0]),
            serde_json::json!([0, 0, 0, 0]),
            serde_json::json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1]),
            serde_json::json!({"innerConeAngle": 2, "outerConeAngle": 1}),
            serde_json::json!(1e-45),
            serde_json::json!(-3.5),
            serde_json::json!("x"),
        ])
    };
    let doc = gltf_with_data_uri();
    let dir = tempfile::tempdir().unwrap();
    let strategy = prop::collection::vec((0..FIELDS.len(), values()), 1..6);
    fuzz("gltf fields", 0.015, strategy, |edits| {
        let mut d = doc.clone();
        for (field, value) in edits {
            let (parent, key) = FIELDS[*field].rsplit_once('/').unwrap();
            if let Some(p) = d.pointer_mut(parent) {
                match p {
                    serde_json::Value::Object(m) => {
                        m.insert(key.to_string(), value.clone());
                    }
                    serde_json::Value::Array(a) => {
                        if let Some(slot) = key.parse::<usize>().ok().and_then(|i| a.get_mut(i)) {
                            *slot = value.clone();
                        }
                    }
                    _ => {}
                }
            }
        }
        check_gltf(&serde_json::to_vec(&d).unwrap(), dir.path())
    });
}

fn glb_seed() -> Vec<u8> {
    let (doc, bin) = gltf_parts();
    let mut json = serde_json::to_vec(&doc).unwrap();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut glb = Vec::new();
    glb.extend(b"glTF");
    glb.extend(2u32.to_le_bytes());
    glb.extend(((12 + 8 + json.len() + 8 + bin.len()) as u32).to_le_bytes());
    glb.extend((json.len() as u32).to_le_bytes());
    glb.extend(b"JSON");
    glb.extend(&json);
    glb.extend((bin.len() as u32).to_le_bytes());
    glb.extend(b"BIN\0");
    glb.extend(&bin);
    glb
}

#[test]
fn fuzz_glb() {
    let dir = tempfile::tempdir().unwrap();
    fuzz("glb", 0.002, mutated(vec![glb_seed()]), |bytes| {
        check_gltf(bytes, dir.path())
    });
}

#[test]
fn fuzz_command_line_numbers() {
    let strategy = prop_oneof![
        any::<String>(),
        "[-+]?[0-9]{0,25}(\\.[0-9]{0,10})?([eE][-+]?[0-9]{1,4})?",
        prop::sample::select(TOKENS.to_vec()).prop_map(String::from),
    ];
    fuzz("command-line numbers", 0.15, strategy, |s| {
        if let Ok(f) = args::fraction(s) {
            assert!((0.0..=1.0).contains(&f));
        }
        if let Ok(e) = args::epsilon(s) {
            assert!(e.is_finite() && e >= 0.0);
        }
        if let Ok(n) = args::vertex_count(s) {
            assert!((1..=args::MAX_VERTICES).contains(&n));
        }
        let _ = args::is_count(s);
        args::preset(s).is_ok() || args::vertex_count(s).is_ok() || args::epsilon(s).is_ok()
    });
}
