//! `lightbench compare`.

use super::*;

#[test]
fn compare_reports_every_pair_and_renders_each_preset() {
    let f = Files::new();
    let json = f.path("cmp.json");
    let dir = f.path("images");
    let o = lightbench(&[
        "compare",
        "--scene",
        s(&repo("scenes/engines.json")),
        "--presets",
        "lecture,gltf,filament,opengl",
        "--json",
        s(&json),
        "--render",
        s(&dir),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let pairs = report["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 6, "4 presets, 6 pairs");
    for p in pairs {
        let (max, mean) = (
            p["displayed_max"].as_f64().unwrap(),
            p["displayed_mean"].as_f64().unwrap(),
        );
        assert!(mean <= max && max <= 1.0, "{p}");
        assert!(out.contains(&format!(
            "{:<12} {:<12}",
            p["a"].as_str().unwrap(),
            p["b"].as_str().unwrap()
        )));
    }
    // glTF (1/d² with the range window) and Filament (the same window squared,
    // 1/max(d², 1e-4)) differ in linear light only through the window's power, so
    // far less than the lecture's polynomial does from either.
    let linear = |a: &str, b: &str| {
        pairs.iter().find(|p| p["a"] == a && p["b"] == b).unwrap()["linear_max"]
            .as_f64()
            .unwrap()
    };
    assert!(linear("gltf", "filament") < linear("lecture", "gltf"));
    for name in ["lecture", "gltf", "filament", "opengl"] {
        // The engines' scene under each preset, rendered by the reference.
        let preset = lightbench::scene::Preset::parse(name).unwrap();
        let scene =
            Scene::from_file_with_preset(&repo("scenes/engines.json"), Some(preset)).unwrap();
        let picture = picture::decode(&dir.join(format!("{name}.png")));
        assert_eq!((picture.width, picture.height), (640, 360), "{name}");
        assert_eq!(
            picture::assert_view_of(name, &picture, &scene),
            1.0,
            "{name}"
        );
    }
    // A preset that does not exist, and a scene the opengl preset cannot read.
    let o = lightbench(&[
        "compare",
        "--scene",
        s(&repo("scenes/engines.json")),
        "--presets",
        "unreal",
    ]);
    assert_bad_input(&o, "unknown preset \"unreal\"");
    let wide = f.write(
        "wide.json",
        r#"{"lights":[{"kind":"spot","position":[0,0,1],"direction":[0,0,-1],"outer_deg":120}]}"#,
    );
    let o = lightbench(&[
        "compare",
        "--scene",
        s(&wide),
        "--presets",
        "lecture,opengl",
    ]);
    assert_bad_input(
        &o,
        "lights[0].outer_deg: the opengl preset allows [0, 90] or 180",
    );
}
