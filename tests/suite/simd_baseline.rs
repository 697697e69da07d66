//! cpu-simd's portable path: the library's cpu-simd source compiled for the
//! baseline x86-64 target (`tests/simd-baseline/harness.rs`, SSE2 halves), run
//! against the f64 reference. A generated crate under `target/`, built with
//! `-C target-cpu=x86-64` and the repository's Cargo.lock, offline: it needs
//! no wgpu, so the build takes seconds once its few dependencies are cached.

use std::path::Path;
use std::process::Command;

#[test]
#[cfg(target_arch = "x86_64")]
fn cpu_simd_on_the_baseline_target_agrees_with_the_reference() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("target/simd-baseline");
    std::fs::create_dir_all(dir.join("src")).unwrap();
    let src = root.join("src");
    let main = std::fs::read_to_string(root.join("tests/simd-baseline/harness.rs"))
        .unwrap()
        .replace("SRC/", &format!("{}/", src.display()));
    write_if_changed(&dir.join("src/main.rs"), &main);
    write_if_changed(
        &dir.join("Cargo.toml"),
        r#"[package]
name = "lightbench-simd-baseline"
version = "0.0.0"
edition = "2021"
publish = false

# The library's dependencies that these modules use; versions come from the
# repository's Cargo.lock, copied beside this file.
[dependencies]
bytemuck = { version = "1", features = ["derive"] }
glam = "0.34"
half = "2"
rayon = "1"
ryu = "1"
serde = { version = "1", features = ["derive"] }
serde_json = "1"
thiserror = "2"
wide = "0.7"

[profile.dev]
opt-level = 1

[workspace]
"#,
    );
    let lock = std::fs::read_to_string(root.join("Cargo.lock")).unwrap();
    write_if_changed(&dir.join("Cargo.lock"), &lock);
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let o = Command::new(cargo)
        .args(["run", "--quiet", "--offline", "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(dir.join("target"))
        .env("RUSTFLAGS", "-C target-cpu=x86-64")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_BUILD_RUSTFLAGS")
        .output()
        .expect("run cargo");
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{out}\n{err}");
    // The build really was the portable one.
    assert!(out.contains("lanes, f32x8 as 2 x SSE2"), "{out}");
    let checked: usize = out
        .lines()
        .find_map(|l| l.strip_prefix("checked "))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no count: {out}"));
    assert!(checked > 100_000, "{out}");
}

/// Rewrites `path` only when its text changes, so cargo's fingerprints hold.
fn write_if_changed(path: &Path, text: &str) {
    if std::fs::read_to_string(path).ok().as_deref() != Some(text) {
        std::fs::write(path, text).unwrap();
    }
}
