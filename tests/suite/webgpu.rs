//! lightbench's kernels under the other WebGPU: Dawn, Chrome's implementation,
//! whose Tint compiler is stricter than naga in places (docs/architecture.md,
//! "Every WebGPU"). Every pipeline `lightbench kernels` lists is created under
//! Dawn from Node (the npm package `webgpu`, `tests/webgpu/create_pipelines.mjs`)
//! on Mesa 25's lavapipe, which `scripts/mesa25.sh` unpacks beside the system's
//! Mesa 22 (Dawn refuses Mesa 22's lavapipe: it lacks
//! `shaderUniform*ArrayDynamicIndexing`). Only this test selects that driver.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::skip::skip;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Node, Dawn's package and Mesa 25's lavapipe, or why they are not here.
fn dawn_environment() -> Result<(PathBuf, PathBuf), String> {
    let node = Command::new("node").arg("--version").output();
    if !node.is_ok_and(|o| o.status.success()) {
        return Err("no `node` on PATH (CI installs Node.js)".into());
    }
    if !root().join("node_modules/webgpu/package.json").exists() {
        return Err("no node_modules/webgpu: run `npm ci` in the checkout".into());
    }
    let dir = std::env::var_os("LIGHTBENCH_MESA25")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target/mesa25"));
    let icd = dir.join("lvp25.json");
    let lib = dir.join("root/usr/lib/x86_64-linux-gnu");
    if !icd.exists() || !lib.join("libvulkan_lvp.so").exists() {
        return Err(format!(
            "no Mesa 25 lavapipe in {}: run scripts/mesa25.sh",
            dir.display()
        ));
    }
    Ok((icd, lib))
}

/// `lightbench kernels EXTRA --out DIR/kernels`, run in the checkout.
fn kernels(dir: &Path, extra: &[&str]) -> PathBuf {
    let out = dir.join("kernels");
    let written = Command::new(env!("CARGO_BIN_EXE_lightbench"))
        .arg("kernels")
        .args(extra)
        .arg("--out")
        .arg(&out)
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&written.stderr);
    assert!(written.status.success(), "{err}");
    out
}

/// The Dawn script on a kernels folder, on Mesa 25's lavapipe.
fn dawn(out: &Path, (icd, lib): &(PathBuf, PathBuf)) -> std::process::Output {
    Command::new("node")
        .arg(root().join("tests/webgpu/create_pipelines.mjs"))
        .arg(out)
        .env("VK_ICD_FILENAMES", icd)
        .env("LD_LIBRARY_PATH", lib)
        .output()
        .unwrap()
}

#[test]
fn every_pipeline_of_lightbench_kernels_creates_under_dawn() {
    let driver = match dawn_environment() {
        Ok(found) => found,
        Err(why) => return skip("Dawn (WebGPU in Node) on Mesa 25", &why),
    };
    let dir = tempfile::tempdir().unwrap();
    let out = kernels(dir.path(), &[]);
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    let ran = dawn(&out, &driver);
    let stdout = String::from_utf8_lossy(&ran.stdout);
    let line = stdout.lines().rev().find(|l| l.starts_with('{'));
    let summary: serde_json::Value = line
        .and_then(|l| serde_json::from_str(l).ok())
        .unwrap_or_else(|| {
            panic!(
                "no summary: {stdout}{}",
                String::from_utf8_lossy(&ran.stderr)
            )
        });
    let failures = summary["failures"].as_array().unwrap();
    assert!(
        failures.is_empty() && ran.status.success(),
        "Dawn refused {} of {}: {failures:#?}",
        failures.len(),
        summary["pipelines"]
    );
    // Every module and every pipeline was tried: a script that skipped some
    // would pass the line above.
    let modules = manifest["modules"].as_array().unwrap().len();
    let pipelines = manifest["pipelines"].as_array().unwrap().len();
    assert_eq!(summary["modules_compiled"], modules, "{summary}");
    assert_eq!(summary["pipelines_created"], pipelines, "{summary}");
    assert!(pipelines > 100, "only {pipelines} pipelines listed");
    let description = summary["adapter"]["description"].as_str().unwrap_or("");
    assert!(
        description.contains("Mesa 25"),
        "not Mesa 25's lavapipe: {summary}"
    );
}

#[test]
fn dawn_refuses_a_planted_literal_that_naga_accepts() {
    // The test above can fail: Tint refuses the decimal f32 maximum that naga
    // reads, the literal lighting.wgsl once had.
    let driver = match dawn_environment() {
        Ok(found) => found,
        Err(why) => return skip("Dawn (WebGPU in Node) on Mesa 25", &why),
    };
    let dir = tempfile::tempdir().unwrap();
    let out = kernels(dir.path(), &["--scene", "scenes/ff_peer.json"]);
    let path = out.join("manifest.json");
    let mut manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    // One pipeline of one module, that module's maximum written in decimal.
    let first = manifest["pipelines"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["module"] == "vertex.wgsl")
        .unwrap()
        .clone();
    manifest["pipelines"] = serde_json::json!([first]);
    manifest["modules"] = serde_json::json!([{"file": "vertex.wgsl", "subgroups": false}]);
    std::fs::write(&path, manifest.to_string()).unwrap();
    let module = out.join("vertex.wgsl");
    let text = std::fs::read_to_string(&module).unwrap();
    assert!(text.contains("0x1.fffffep+127f"));
    std::fs::write(&module, text.replace("0x1.fffffep+127f", "3.4028235e38")).unwrap();
    let ran = dawn(&out, &driver);
    let stdout = String::from_utf8_lossy(&ran.stdout);
    assert_eq!(ran.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("vertex.wgsl:"),
        "the failure names the module and line: {stdout}"
    );
}
