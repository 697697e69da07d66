//! `lightbench validate`: the suite, a user's scene, a user's light function and
//! the WGSL builtins.

use super::*;

#[test]
fn validate_passes_on_a_correct_kernel_and_writes_json() {
    let f = Files::new();
    let json = f.path("v.json");
    let o = validate(&["--json", s(&json)]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}\n{}", stderr(&o));
    let cases = lightbench::input::suite::cases().len();
    assert!(
        out.contains(&format!("within their bounds ({cases} cases)")),
        "{out}"
    );
    assert!(out.contains("compensated sum"), "probes missing: {out}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_schema(
        "validate --json",
        &report,
        &["Every output", "validate --json"],
        true,
    );
    let results = report["results"].as_array().unwrap();
    // cpu, specialized precise: one result per case.
    assert_eq!(results.len(), cases);
    assert!(results.iter().all(|r| r["verdict"] == "pass"));
}

#[test]
fn validate_exits_1_and_names_the_inputs_when_a_planted_error_is_caught() {
    let o = validate(&["--plant-attenuation-error", "1e-3"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}\n{}", stderr(&o));
    assert!(out.contains("FAILED"), "{out}");
    // A failure names the point so it can be reproduced.
    assert!(
        out.contains("k=1e-30 / cpu / specialized/precise: point 0: position [0.0, 0.0, 0.0]"),
        "{out}"
    );
    assert!(
        stderr(&o).contains("results failed their bounds"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn validate_checks_a_users_scene_with_its_edge_cases() {
    let f = Files::new();
    let scene = f.write(
        "s.json",
        r#"{"camera": [0, 0, 5], "material": {"specular": [1, 1, 1], "shininess": 64},
            "lights": [{"kind": "spot", "position": [0, 3, 0], "direction": [0, -1, 0],
                        "outer_deg": 30, "inner_deg": 20},
                       {"kind": "point", "position": [1, 1, 1],
                        "attenuation": {"constant": 0, "linear": 0, "quadratic": 1}},
                       {"kind": "directional", "direction": [1, -1, 0]}]}"#,
    );
    let o = validate(&["--scene", s(&scene), "--no-suite", "--samples", "500"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}\n{}", stderr(&o));
    assert!(
        out.contains("all 1 results within their bounds (1 cases)"),
        "{out}"
    );
    // A bad scene is bad input: exit 2, and no JSON written.
    let bad = f.write("bad.json", r#"{"lights": [{"kind": "point"}]}"#);
    let json = f.path("v.json");
    let o = validate(&["--scene", s(&bad), "--json", s(&json)]);
    assert_bad_input(&o, "bad.json: lights[0]");
    assert!(!json.exists());
}

/// `validate --light-fn`: the examples get the verdicts their comments state, a
/// copy of the lecture's function 0.1% too bright fails, and a file with a
/// mistake is bad input naming the user's own line, before any device work.
#[test]
fn validate_judges_a_users_light_function() {
    let f = Files::new();
    let example = |name: &str| s(&repo(&format!("examples/light-fns/{name}"))).to_string();
    let light_fn = |file: &str, extra: &[&str]| {
        let mut args = vec!["validate", "--light-fn", file];
        args.extend_from_slice(extra);
        lightbench(&args)
    };
    // Bad files are refused before the device is asked for, so this half needs none.
    let broken = f.write(
        "broken.wgsl",
        "// line 1\nfn user_light(light: UserLight, material: UserMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {\n    return vec3<f32>(0.0) +;\n}\n",
    );
    let misnamed = f.write(
        "misnamed.wgsl",
        "fn user_lights(light: UserLight, material: UserMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {\n    return p;\n}\n",
    );
    for (file, needle) in [
        (&broken, "broken.wgsl: line 3, column "),
        (&misnamed, "misnamed.wgsl: user_light: the file defines no `user_light` (there is a `user_lights`)"),
    ] {
        let mut cmd = command();
        cmd.args(["validate", "--light-fn", s(file)]);
        no_adapter(&mut cmd);
        let o = cmd.output().unwrap();
        assert_bad_input(&o, needle);
        assert!(o.stdout.is_empty(), "work was done: {}", String::from_utf8_lossy(&o.stdout));
    }
    if crate::common::gpu("validate --light-fn").is_none() {
        return;
    }
    let verdict = |o: &Output| {
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        let last = out
            .lines()
            .find(|l| l.ends_with(" cases pass"))
            .unwrap_or("")
            .to_string();
        (o.status.code(), out, last)
    };
    let json = f.path("fn.json");
    let (code, out, last) = verdict(&light_fn(&example("lecture.wgsl"), &["--json", s(&json)]));
    assert_eq!(code, Some(0), "{out}");
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let n = report["results"].as_array().unwrap().len();
    assert!(n > 30, "{n} cases");
    assert!(last.ends_with(&format!(": {n} of {n} cases pass")), "{out}");
    assert_schema(
        "validate --light-fn --json",
        &report,
        &["Every output", "validate --light-fn"],
        true,
    );
    let (code, out, _) = verdict(&light_fn(&example("gltf.wgsl"), &["--preset", "gltf"]));
    assert_eq!(code, Some(0), "{out}");
    // The naive one: a NaN on the lights themselves, nothing else.
    let o = light_fn(&example("naive_inverse_square.wgsl"), &["--preset", "gltf"]);
    let (code, out, _) = verdict(&o);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("engines scene               FAIL"), "{out}");
    let failures: Vec<&str> = out.lines().filter(|l| l.starts_with("  ")).collect();
    assert!(!failures.is_empty(), "{out}");
    assert!(failures.iter().all(|l| l.ends_with(": NaN")), "{out}");
    assert!(stderr(&o).contains("cases of "), "{}", stderr(&o));
    // LearnOpenGL's unguarded polynomial: 0·inf at d = 1e30.
    let scene = example("inner-equals-outer.json");
    let o = light_fn(
        &example("learnopengl_cone.wgsl"),
        &["--preset", "learnopengl", "--scene", &scene],
    );
    let (code, out, _) = verdict(&o);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("  d=1e30: point 0") && out.contains("NaN"),
        "{out}"
    );
    // 0.1% too bright: beyond the tolerance, and beyond a relative 1e-4 too.
    let text = std::fs::read_to_string(repo("examples/light-fns/lecture.wgsl")).unwrap();
    let bright = text.replace(
        "return light.radiance.rgb * att * response;",
        "return light.radiance.rgb * att * response * 1.001;",
    );
    assert_ne!(bright, text);
    let bright = f.write("bright.wgsl", &bright);
    for extra in [&[][..], &["--tolerance", "1e-4"]] {
        let (code, out, _) = verdict(&light_fn(s(&bright), extra));
        assert_eq!(code, Some(1), "{extra:?}: {out}");
        assert!(out.contains(" beyond "), "{extra:?}: {out}");
    }
    // bench --light-fn: every kind of the built-in scene timed beside the
    // built-in kernel, each result checked; the bright copy fails that check.
    let json = f.path("bench-fn.json");
    let o = lightbench(
        &[
            "bench",
            "--light-fn",
            &example("lecture.wgsl"),
            "--vertices",
            "4096",
        ]
        .into_iter()
        .chain(["--runs", "2", "--json", s(&json)])
        .collect::<Vec<_>>(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_schema(
        "bench --light-fn --json",
        &r,
        &["Every output", "bench --light-fn"],
        true,
    );
    let kinds = r["kinds"].as_array().unwrap();
    assert_eq!(kinds.len(), 4, "{r}");
    // A cost within the runs' spread is marked in the text, and only then is the
    // mark explained.
    let noisy = kinds
        .iter()
        .any(|k| k["user_resolved"] == false || k["builtin_resolved"] == false);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(text.contains("~ in the noise"), noisy, "{text}");
    for k in kinds {
        assert!(k["user_resolved"].is_boolean() && k["builtin_resolved"].is_boolean());
        assert_eq!(k["user_check"]["pass"], true, "{k}");
        let ratio = k["ratio"].as_f64().unwrap();
        let (u, b) = (
            k["user_ns_per_vertex_light"].as_f64().unwrap(),
            k["builtin_ns_per_vertex_light"].as_f64().unwrap(),
        );
        assert!((ratio - u / b).abs() <= 1e-12 * ratio.abs(), "{k}");
    }
    let o = lightbench(&[
        "bench",
        "--light-fn",
        s(&bright),
        "--vertices",
        "4096",
        "--runs",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("beyond"), "{}", stderr(&o));
}

/// `validate --wgsl-builtins`: every builtin the kernels use, judged on the
/// device over dense samples and edge cases, written as JSON with its schema.
#[test]
fn validate_measures_each_wgsl_builtin_on_the_device() {
    if crate::common::gpu("--wgsl-builtins").is_none() {
        return;
    }
    let f = Files::new();
    let json = f.path("builtins.json");
    let o = lightbench(&["validate", "--wgsl-builtins", "--json", s(&json)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_schema(
        "validate --wgsl-builtins --json",
        &r,
        &["Every output", "validate --wgsl-builtins"],
        true,
    );
    let names: Vec<&str> = r["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "pow",
            "exp2",
            "log2",
            "inverseSqrt",
            "sqrt",
            "acos",
            "cos",
            "normalize",
            "length",
            "smoothstep",
            "division",
            "ldexp",
            "frexp"
        ]
    );
    let out = String::from_utf8_lossy(&o.stdout);
    for b in r["rows"].as_array().unwrap() {
        // Most samples are in the specified range (pow: its x > 0 draws).
        assert!(b["judged"].as_u64().unwrap() > 10_000, "{b}");
        let (max, share) = (
            b["max_ulp"].as_f64().unwrap(),
            b["worst_share"].as_f64().unwrap(),
        );
        assert!(max.is_finite() && share >= 0.0, "{b}");
        // A finding is printed with its worst sample.
        if b["findings"].as_u64().unwrap() > 0 {
            assert!(
                out.contains(&format!("finding: {}:", b["name"].as_str().unwrap())),
                "{out}"
            );
        }
    }
}
