//! `lightbench diff` on real timings: two runs of one configuration are not
//! called slower, and the same configuration on a slowed lavapipe (one thread,
//! LLVM's optimization passes off) is. A test binary of its own: cargo runs
//! test binaries one at a time, so it has the machine to itself, where inside
//! the suite, whose tests run in parallel, its timings would be far noisier.

#[path = "suite/common/skip.rs"]
mod skip;

use std::path::Path;
use std::process::{Command, Output};

fn lightbench(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_lightbench"));
    c.args(args).env_remove("NODEVICE_SELECT");
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run lightbench")
}

/// A gpu bench of a million vertices on lavapipe, written to `json`.
fn bench(json: &Path, env: &[(&str, &str)]) {
    let o = lightbench(
        &[
            "bench",
            "--backend",
            "gpu",
            "--adapter",
            "llvmpipe",
            "--vertices",
            "1048576",
            "--runs",
            "10",
            "--json",
            json.to_str().unwrap(),
        ],
        env,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The slowed driver: `LP_NUM_THREADS=1` halves lavapipe's threads and
/// `GALLIVM_PERF=nopt` skips LLVM's optimization passes (about 2× each, 4× both,
/// docs/measurements.md). Both, because one thread alone was no slower in a CI
/// run: its kernel medians 41–52 ms against two threads' 34–47 ms, every range
/// overlapping, as when only one core is free. `nopt` costs the same whatever
/// the cores.
const SLOWED: &[(&str, &str)] = &[("LP_NUM_THREADS", "1"), ("GALLIVM_PERF", "nopt")];

/// This VM's speed drifts between identical runs by up to 40%
/// (docs/measurements.md), so a rerun is judged at a 50% threshold: not slower,
/// in every attempt. The slowed driver (about 4×, at least 2×) is judged at the
/// default 5%: slower, in one of up to three attempts of the three runs, the
/// best of several as every timing here. A `diff` whose verdicts were wrong
/// would fail every attempt.
#[test]
fn diff_calls_a_slowed_driver_slower_and_a_rerun_not() {
    let adapters = lightbench(&["adapters"], &[]);
    if !String::from_utf8_lossy(&adapters.stdout).contains("llvmpipe") {
        skip::skip("diff on lavapipe timings", "no llvmpipe adapter");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (a, b, slow) = (
        dir.path().join("a.json"),
        dir.path().join("b.json"),
        dir.path().join("slow.json"),
    );
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let mut seen = Vec::new();
    for _ in 0..3 {
        bench(&a, &[]);
        bench(&slow, SLOWED);
        bench(&b, &[]);
        let same = lightbench(&["diff", &s(&a), &s(&b), "--threshold", "50%"], &[]);
        let text = String::from_utf8_lossy(&same.stdout);
        assert_eq!(same.status.code(), Some(0), "a rerun: {text}");
        assert!(!text.contains("SLOWER"), "a rerun: {text}");
        let slower = lightbench(&["diff", &s(&a), &s(&slow)], &[]);
        let text = String::from_utf8_lossy(&slower.stdout).into_owned();
        let called = text
            .lines()
            .any(|l| l.starts_with("kernel_seconds") && l.ends_with("SLOWER"));
        if called {
            assert_eq!(slower.status.code(), Some(1), "{text}");
            let err = String::from_utf8_lossy(&slower.stderr);
            assert!(err.contains("slower or less accurate beyond 5%"), "{err}");
            return;
        }
        seen.push(text);
    }
    panic!(
        "the slowed driver was never called slower:\n{}",
        seen.join("\n")
    );
}
