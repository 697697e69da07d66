//! `lightbench kernels`: every module and a manifest that says how to build
//! every pipeline, documented field for field, and bad input refused.

use super::*;

#[test]
fn kernels_writes_each_module_and_a_documented_manifest() {
    let f = Files::new();
    let dir = f.path("kernels");
    let o = lightbench(&[
        "kernels",
        "--scene",
        &repo("scenes/ff_peer.json").display().to_string(),
        "--out",
        s(&dir),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("pipelines for 1 scenes"), "{text}");
    let doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).unwrap()).unwrap();
    assert_schema(
        "kernels/manifest.json",
        &doc,
        &["Every output", "kernels/manifest.json"],
        true,
    );
    assert_eq!(doc["output"], "kernels");
    // Every module the pipelines name is written, its subgroup modules in their
    // WebGPU form, and the text is the assembled WGSL naga parses.
    for m in doc["modules"].as_array().unwrap() {
        let file = m["file"].as_str().unwrap();
        let wgsl = std::fs::read_to_string(dir.join(file)).unwrap();
        let subgroups = m["subgroups"].as_bool().unwrap();
        assert_eq!(wgsl.starts_with("enable subgroups;"), subgroups, "{file}");
        let naga_text = wgsl.trim_start_matches("enable subgroups;");
        naga::front::wgsl::parse_str(naga_text).unwrap_or_else(|e| panic!("{file}: {e}"));
    }
    let pipelines = doc["pipelines"].as_array().unwrap();
    for p in pipelines {
        let module = p["module"].as_str().unwrap();
        assert!(dir.join(module).exists(), "{module}");
        if p["stage"] == "compute" {
            assert!(
                p["constants"].as_object().unwrap().contains_key("NUMERICS")
                    || !module.starts_with("vertex"),
                "{p}"
            );
            assert!(p["workgroup_size"][0].as_u64().unwrap() >= 1, "{p}");
            assert!(!p["bindings"].as_array().unwrap().is_empty(), "{p}");
        }
    }
    // The light kernels every run of the scene builds, uber and specialized.
    let what = |needle: &str| {
        pipelines
            .iter()
            .any(|p| p["what"].as_str().unwrap().contains(needle))
    };
    assert!(what("vertex x1 uber/precise") && what("vertex x1 specialized") && what("texel"));
    // An unreadable scene is bad input, and nothing is written.
    let missing = f.path("missing.json");
    let other = f.path("other");
    let o = lightbench(&["kernels", "--scene", s(&missing), "--out", s(&other)]);
    assert_bad_input(&o, "missing.json");
    assert!(!other.exists());
}
