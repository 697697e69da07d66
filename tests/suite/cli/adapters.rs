//! `lightbench adapters` and the device tuning: printed per adapter, overridden
//! by `LIGHTBENCH_TUNING`, recorded in every JSON output and shown by `diff`.

use super::*;

#[test]
fn adapters_print_each_tuning_and_mark_an_override() {
    if crate::common::gpu("lightbench adapters").is_none() {
        return;
    }
    let plain = lightbench(&["adapters"]);
    assert!(plain.status.success(), "{}", stderr(&plain));
    let text = String::from_utf8(plain.stdout).unwrap();
    assert!(
        text.contains("device tuning (override with LIGHTBENCH_TUNING"),
        "{text}"
    );
    assert!(!text.contains("(default "), "nothing overridden: {text}");
    let tuned = command()
        .arg("adapters")
        .env("LIGHTBENCH_TUNING", "vertex_points=4,max_chunk_points=1000")
        .output()
        .unwrap();
    assert!(tuned.status.success(), "{}", stderr(&tuned));
    let text = String::from_utf8(tuned.stdout).unwrap();
    let row = |name: &str| {
        text.lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap_or_else(|| panic!("no {name} row: {text}"))
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
    };
    assert_eq!(row("vertex_points"), "vertex_points 4 (default 1)");
    assert_eq!(
        row("max_chunk_points"),
        "max_chunk_points 1000 (default 4194304)"
    );
    // A name or value the tuning cannot take is bad input naming the variable.
    for bad in ["vertex_points=3", "unrolling=on", "texture_inputs"] {
        let o = command()
            .arg("adapters")
            .env("LIGHTBENCH_TUNING", bad)
            .output()
            .unwrap();
        assert_bad_input(&o, "LIGHTBENCH_TUNING");
        assert!(o.stdout.is_empty() || !String::from_utf8_lossy(&o.stdout).contains("tuning"));
    }
}

#[test]
fn the_tuning_reaches_bench_json_and_diff() {
    if crate::common::gpu("bench with a tuning").is_none() {
        return;
    }
    let f = Files::new();
    let scene = f.write("s.json", SCENE);
    let bench = |name: &str, tuning: Option<&str>| {
        let out = f.path(name);
        let mut c = command();
        c.args([
            "bench",
            "--backend",
            "gpu",
            "--runs",
            "2",
            "--vertices",
            "4096",
        ])
        .args(["--scene", s(&scene), "--json", s(&out)]);
        if let Some(t) = tuning {
            c.env("LIGHTBENCH_TUNING", t);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
        (out, doc)
    };
    let (a, doc_a) = bench("a.json", None);
    let (b, doc_b) = bench("b.json", Some("vertex_points=2"));
    assert_eq!(doc_a["tuning"]["vertex_points"], 1);
    assert_eq!(doc_b["tuning"]["vertex_points"], 2);
    let device = doc_b["device"].as_str().unwrap_or_default().to_string();
    assert!(device.contains("tuning vertex_points=2 "), "{doc_b}");
    let o = lightbench(&["diff", s(&a), s(&b), "--threshold", "1000%"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("device tuning changed: vertex_points 1 → 2"),
        "{text}{}",
        stderr(&o)
    );
    let same = lightbench(&["diff", s(&a), s(&a)]);
    assert!(!String::from_utf8_lossy(&same.stdout).contains("device tuning changed"));
}
