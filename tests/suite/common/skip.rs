//! The one place a test or a bench may skip, shared by `tests/suite` and
//! `benches/` (included by path: benches cannot use the suite's modules).
//!
//! A skip is loud: one `*** SKIP … ***` line on the process's stderr, which
//! libtest does not capture and `.ci/run` fails on. Where a skip is not allowed
//! it panics instead: with `LIGHTBENCH_REQUIRE_GPU` set to anything but empty or
//! `0`, and under `CI` (set non-empty), since CI always has lavapipe and the
//! shared data beside the checkout.
#![allow(dead_code)] // the benches use a subset

/// Why a skip must fail here, or `None` where skipping is allowed.
pub fn skipping_forbidden() -> Option<&'static str> {
    let set = |name: &str| std::env::var(name).is_ok_and(|v| !v.is_empty() && v != "0");
    if set("LIGHTBENCH_REQUIRE_GPU") {
        Some("LIGHTBENCH_REQUIRE_GPU is set")
    } else if set("CI") {
        Some("CI is set")
    } else {
        None
    }
}

/// Skips `what` for `why`: a loud SKIP line, or a panic where skipping is
/// forbidden ([`skipping_forbidden`]).
pub fn skip(what: &str, why: &str) {
    if let Some(rule) = skipping_forbidden() {
        panic!("{what}: {rule}, so it may not be skipped: {why}");
    }
    // Straight to the process's stderr: libtest captures `eprintln!` of passing
    // tests, and a skip must be seen.
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "\n*** SKIP {what}: {why} ***\n");
}
