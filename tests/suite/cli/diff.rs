//! `lightbench diff` and `--adapter`: what cannot be compared is refused.

use super::*;

/// `diff` refuses what it cannot compare, before judging anything: another
/// workload (exit 2, naming the field), a file without a schema or of another
/// version, a bad threshold; and `--adapter` refuses an adapter that does not
/// exist, pointing to `lightbench adapters`.
#[test]
fn diff_and_adapter_refuse_what_does_not_match() {
    let f = Files::new();
    let bench = |name: &str, extra: &[&str]| {
        let out = f.path(name);
        let mut args = vec!["bench", "--runs", "2", "--backend", "cpu"];
        if !extra.contains(&"--vertices") {
            args.extend(["--vertices", "1000"]);
        }
        args.extend_from_slice(extra);
        args.extend(["--json", s(&out)]);
        let o = lightbench(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        out
    };
    let scene = f.write("s.json", SCENE);
    let (a, b) = (
        bench("a.json", &[]),
        bench("b.json", &["--scene", s(&scene)]),
    );
    let o = lightbench(&["diff", s(&a), s(&b)]);
    assert_bad_input(&o, "another workload than OLD's (scene: ");
    let c = bench("c.json", &["--vertices", "2000"]);
    let o = lightbench(&["diff", s(&a), s(&c)]);
    assert_bad_input(&o, "another workload than OLD's (points: 1000 vs 2000)");
    let d = bench("d.json", &["--numerics", "fast"]);
    let o = lightbench(&["diff", s(&a), s(&d)]);
    assert_bad_input(&o, "(variant: specialized/precise vs specialized/fast)");
    // A file without a schema (compare's JSON), and one of a later version.
    let cmp = f.path("cmp.json");
    let o = lightbench(&["compare", "--scene", s(&scene), "--json", s(&cmp)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = lightbench(&["diff", s(&a), s(&cmp)]);
    assert_bad_input(&o, "cmp.json: schema_version: missing");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&a).unwrap()).unwrap();
    v["schema_version"] = serde_json::json!(2);
    let later = f.write("later.json", &v.to_string());
    let o = lightbench(&["diff", s(&a), s(&later)]);
    assert_bad_input(
        &o,
        "later.json: schema_version: 2, but this lightbench reads version 1",
    );
    let o = lightbench(&["diff", s(&a), s(&a), "--threshold", "five"]);
    assert_bad_input(&o, "--threshold");
    // The same file: the same, exit 0, and the JSON and Markdown forms written.
    let (json, md) = (f.path("diff.json"), f.path("diff.md"));
    let o = lightbench(
        &["diff", s(&a), s(&a), "--threshold", "0.1"]
            .into_iter()
            .chain(["--json", s(&json), "--markdown", s(&md)])
            .collect::<Vec<_>>(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(out["threshold"], serde_json::json!(0.1));
    let rows = out["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4, "{out}");
    assert!(rows.iter().all(|r| r["verdict"] == "same"), "{out}");
    let md = std::fs::read_to_string(&md).unwrap();
    assert!(
        md.starts_with("# lightbench diff\n") && md.contains("| `kernel_seconds` | seconds |"),
        "{md}"
    );
    // Adapters: an index or a name that matches none is bad input.
    let points = f.write("p.csv", POINTS);
    if crate::common::gpu("--adapter").is_some() {
        let o = lightbench(&["adapters"]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            String::from_utf8_lossy(&o.stdout).starts_with("0: "),
            "{o:?}"
        );
        for bad in ["99", "no-such-gpu"] {
            let o = eval(&scene, &points, &["--backend", "gpu", "--adapter", bad]);
            assert_bad_input(&o, "no such adapter among the");
            assert!(stderr(&o).contains("`lightbench adapters` lists them"));
        }
        let o = eval(&scene, &points, &["--backend", "gpu", "--adapter", "0"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = eval(&scene, &points, &["--backend", "gpu", "--adapter", "all"]);
    assert_bad_input(&o, "--adapter: all measures every adapter in turn");
}
