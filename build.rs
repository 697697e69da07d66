//! Records the git commit a checkout is built from (`LIGHTBENCH_GIT_COMMIT`), for
//! the versioned outputs; a build outside a checkout records none.
//!
//! The script reruns only when the commit can have changed: when `HEAD` or the
//! ref it points to changes. It names only files that exist, since cargo treats
//! a missing `rerun-if-changed` path as always changed and would rebuild the
//! crate on every `cargo build`. A branch's ref is a loose file, or a line of
//! `packed-refs` once git has packed it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    Command::new("git")
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
}

/// The files whose change can change HEAD's commit, those that exist.
fn commit_inputs() -> Vec<PathBuf> {
    let path = |p: &str| git(&["rev-parse", "--git-path", p]).map(PathBuf::from);
    let mut inputs: Vec<PathBuf> = path("HEAD").into_iter().collect();
    // The branch HEAD names (none when detached): its loose ref, else packed-refs.
    if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
        match path(&branch).filter(|p| p.exists()) {
            Some(loose) => inputs.push(loose),
            None => inputs.extend(path("packed-refs")),
        }
    }
    inputs.retain(|p| p.exists());
    inputs
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    for input in commit_inputs() {
        println!("cargo:rerun-if-changed={}", Path::new(&input).display());
    }
    let commit = git(&["rev-parse", "HEAD"])
        .filter(|s| s.len() == 40 && s.bytes().all(|b| b.is_ascii_hexdigit()));
    if let Some(commit) = commit {
        println!("cargo:rustc-env=LIGHTBENCH_GIT_COMMIT={commit}");
    }
}
