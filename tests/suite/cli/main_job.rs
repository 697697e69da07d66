//! The main job (`lightbench` with no command): its report, and every adapter
//! side by side.

use super::*;

#[test]
fn main_job_reports_costs_and_errors() {
    let f = Files::new();
    let dir = f.path("report");
    let o = lightbench(&[
        "--vertices",
        "20000",
        "--runs",
        "1",
        "--quick",
        "--report",
        s(&dir),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    // The report folder holds every listed file; each SVG is well-formed XML and
    // the JSON parses with the sections the report promises.
    for name in lightbench::report::main_job::REPORT_FILES {
        assert!(dir.join(name).is_file(), "{name} missing");
    }
    for name in ["kinds.svg", "light_count.svg", "size.svg", "numerics.svg"] {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "svg", "{name}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let with_gpu = crate::common::gpu("report.json's gpu fields").is_some();
    assert_schema(
        "report.json",
        &json,
        &["Every output", "`workload`", "report.json"],
        with_gpu,
    );
    for key in [
        "light_kind",
        "profiles",
        "numerics",
        "accumulation",
        "rebase",
    ] {
        assert!(!json[key].is_null(), "report.json has no {key}");
    }
    // Costs are 8 lights over one, and what the first light adds is printed
    // beside them (a specialized kernel without lights skips the loads).
    assert!(
        out.contains("8 lights of one kind over one light of that kind")
            && out.contains("first light's setup"),
        "{out}"
    );
    assert!(
        json["light_kind"][0]["first_light_setup_ns_per_vertex"]["cpu_specialized"].is_number(),
        "{}",
        json["light_kind"][0]
    );
    // Each marginal cost says whether it stands out of the runs' spread, and a
    // ratio of one that does not is marked in the text.
    for kind in json["light_kind"].as_array().unwrap() {
        let resolved = &kind["ns_per_vertex_light_resolved"];
        assert!(resolved["cpu_specialized"].is_boolean(), "{kind}");
        assert!(resolved["cpu_simd"].is_boolean() || resolved["cpu_simd"].is_null());
    }
    let noisy = json["light_kind"].as_array().unwrap()[..2]
        .iter()
        .any(|k| k["ns_per_vertex_light_resolved"]["cpu_specialized"] == false);
    let ratios = out
        .lines()
        .find(|l| l.contains("directional/point cost, specialized:"))
        .unwrap();
    let cpu_cell = ratios.split("cpu-simd").next().unwrap();
    assert_eq!(cpu_cell.contains("(in the noise)"), noisy, "{ratios}");
    // The default scene is the lecture's: no exposure, a scale of 1, said so.
    assert_eq!(json["render"]["exposure_scale"], 1.0);
    assert!(json["render"]["exposure"]
        .as_str()
        .unwrap()
        .starts_with("scale 1 (no exposure"));
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    assert!(csv.starts_with("section,backend,variant,parameter,value,unit,max_abs_error\n"));
    assert!(
        csv.lines().any(|l| l.starts_with("light_count,cpu-simd,")),
        "{csv}"
    );
    assert!(
        out.contains("Light-count profile") && out.contains("fitted exponent"),
        "{out}"
    );
    // The report against itself: every metric the same, exit 0; against a
    // bench output: another kind of file, exit 2.
    let o = lightbench(&["diff", s(&dir), s(&dir.join("report.json"))]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}{}", stderr(&o));
    let metrics = json["metrics"].as_array().unwrap().len();
    assert!(metrics > 100, "{metrics} metrics");
    assert!(
        text.contains(&format!(
            "{metrics} metrics at a 5% threshold: {metrics} same"
        )),
        "{text}"
    );
    let bench = f.path("bench.json");
    let o = lightbench(
        &[
            "bench",
            "--vertices",
            "1000",
            "--runs",
            "1",
            "--backend",
            "cpu",
        ]
        .into_iter()
        .chain(["--json", s(&bench)])
        .collect::<Vec<_>>(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = lightbench(&["diff", s(&dir), s(&bench)]);
    assert_bad_input(&o, "a bench output against a main_job output");
    let png = dir.join("render.png");
    let svg = dir.join("numerics.svg");
    // The error-against-run-time table and plot: every variant on the cpu.
    assert!(out.contains("Error against run time"), "{out}");
    let plot = std::fs::read_to_string(&svg).unwrap();
    for variant in ["precise", "lecture", "fast", "compensated"] {
        assert!(
            out.lines()
                .any(|l| l.trim_start().starts_with(variant) && l.contains(" cpu ")),
            "no {variant} row:\n{out}"
        );
        assert!(plot.contains(variant), "{variant} missing from the plot");
    }
    assert!(out.contains("Accumulation over n lights"), "{out}");
    // Many lights: brute force and culled rows per lamp count, each culled row
    // within its budget (plus f32 rounding of sums below 1).
    assert!(out.contains("Many lights ("), "{out}");
    let rows = json["many_lights"]["rows"]
        .as_array()
        .expect("many_lights rows");
    assert_eq!(
        rows.len(),
        2 * lightbench::study::main_job::MANY_LIGHTS.len()
    );
    // Half the rows are culled (an ε), half brute force (none): both checked.
    let culled: Vec<_> = rows.iter().filter(|r| !r["epsilon"].is_null()).collect();
    assert_eq!(
        culled.len(),
        lightbench::study::main_job::MANY_LIGHTS.len(),
        "{rows:?}"
    );
    for r in culled {
        assert_eq!(r["epsilon"].as_f64(), Some(1e-3), "{r}");
        assert!(r["max_abs_error"].as_f64().unwrap() <= 1e-3 + 1e-5, "{r}");
        assert!(r["mean_lights_per_point"].as_f64().unwrap() < r["lights"].as_f64().unwrap());
    }
    // The rendered view, decoded: the default scene's pixels as the quantized
    // f64 reference gives them.
    let picture = picture::decode(&png);
    assert_eq!((picture.width, picture.height), (1280, 720));
    let exact = picture::assert_view_of(
        "render.png",
        &picture,
        &lightbench::input::builtin::default_scene(),
    );
    assert!(exact > 0.95, "only {exact} of the codes exact");
    assert!(out.contains("Rendered view 1280x720 per texel"), "{out}");
    assert!(out.contains("Per texel, specialized"), "{out}");
    assert!(out.contains("cpu uber  cpu spec"), "{out}");
    assert!(
        out.contains("directional/point cost, specialized: cpu "),
        "{out}"
    );
    for row in [
        "directional",
        "point",
        "spot (hard)",
        "spot (smooth)",
        "fixed cost",
    ] {
        assert!(
            out.contains(&format!("  {row} ")),
            "missing row {row}:\n{out}"
        );
    }
    // The default-scene error rows: max abs error within the agreement bound's scale.
    let backends: Vec<&str> = if crate::common::gpu("main_job_reports_costs_and_errors").is_some() {
        vec!["cpu", "gpu"]
    } else {
        vec!["cpu"]
    };
    for backend in backends {
        let line = out
            .lines()
            .rev()
            .find(|l| l.trim_start().starts_with(&format!("{backend} ")))
            .unwrap_or_else(|| panic!("no error row for {backend}:\n{out}"));
        let max_abs: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(max_abs < 1e-4, "{backend} max abs error {max_abs}:\n{out}");
    }
}

/// The main job on every adapter: one column per adapter in adapters.md, one
/// whole report per adapter in adapters.json, in `lightbench adapters` order.
#[test]
fn the_main_job_compares_every_adapter() {
    if crate::common::gpu("--adapter all").is_none() {
        return;
    }
    let f = Files::new();
    let dir = f.path("all");
    let o = lightbench(
        &[
            "--adapter",
            "all",
            "--quick",
            "--vertices",
            "20000",
            "--runs",
            "1",
        ]
        .into_iter()
        .chain(["--report", s(&dir)])
        .collect::<Vec<_>>(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let listed = String::from_utf8(lightbench(&["adapters"]).stdout).unwrap();
    // One line an adapter, then its device tuning, indented.
    let lines: Vec<&str> = listed.lines().filter(|l| !l.starts_with(' ')).collect();
    assert!(!lines.is_empty(), "{listed}");
    for name in lightbench::gpu::DeviceTuning::NAMES {
        let rows = listed.lines().filter(|l| l.trim_start().starts_with(name));
        assert_eq!(
            rows.count(),
            lines.len(),
            "{name} once an adapter: {listed}"
        );
    }
    let doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("adapters.json")).unwrap()).unwrap();
    assert_schema(
        "adapters.json",
        &doc,
        &["Every output", "adapters.json"],
        false,
    );
    let reports = doc["adapters"].as_array().unwrap();
    assert_eq!(reports.len(), lines.len());
    for (i, (r, line)) in reports.iter().zip(&lines).enumerate() {
        let name = r["adapter"]["name"].as_str().unwrap();
        assert!(
            line.starts_with(&format!("{i}: {name} (")),
            "{line} vs {name}"
        );
        assert_eq!(r["schema_version"], 1);
    }
    let md = std::fs::read_to_string(dir.join("adapters.md")).unwrap();
    let header = md.lines().find(|l| l.starts_with("| | ")).unwrap();
    assert_eq!(header.matches(" | ").count(), lines.len(), "{md}");
    for row in [
        "directional/point",
        "point, share of the copy roof",
        "default scene, max abs error (gpu)",
    ] {
        assert!(md.contains(&format!("| {row} |")), "{md}");
    }
}
