//! `lightbench sweep` and `lightbench city`.

use super::*;

#[test]
fn sweep_writes_consistent_rows_within_their_budgets() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = lightbench(&[
        "sweep",
        "--vertices",
        "4096",
        "--lights",
        "4,64",
        "--cull-epsilon",
        "1e-2,1e-4",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "sweep.json",
        "sweep.csv",
        "time_vs_lights.svg",
        "error_vs_time.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    for svg in ["time_vs_lights.svg", "error_vs_time.svg"] {
        let text = std::fs::read_to_string(out.join(svg)).unwrap();
        roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{svg}: {e}"));
    }
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_schema("sweep.json", &doc, &["Every output", "sweep.json"], true);
    let rows = doc["rows"].as_array().unwrap();
    // Per light count: brute force and one row per ε.
    assert_eq!(rows.len(), 2 * 3);
    let culled = rows.iter().filter(|r| !r["epsilon"].is_null()).count();
    assert_eq!(culled, 2 * 2, "two ε per light count: {rows:?}");
    for r in rows {
        let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{k} in {r}"));
        let work = f("points") * f("lights");
        let ns = f("frame_seconds") * 1e9 / work;
        assert!((ns - f("ns_per_vertex_light")).abs() <= 1e-9 * ns, "{r}");
        assert!(
            (f("frame_seconds") - f("list_seconds") - f("shade_seconds")).abs() <= 1e-9,
            "{r}"
        );
        assert!(
            f("frame_seconds_min") <= f("frame_seconds")
                && f("frame_seconds") <= f("frame_seconds_max"),
            "{r}"
        );
        assert!(f("mean_lights_per_point") <= f("lights"), "{r}");
        if let Some(eps) = r["epsilon"].as_f64() {
            // Plus f32 rounding: far below these budgets for values below 1.
            assert!(f("max_abs_error") <= eps + 1e-5, "{r}");
        } else {
            assert_eq!(f("mean_lights_per_point"), f("lights"));
        }
    }
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + rows.len());
}

#[test]
fn sweep_and_cull_epsilon_reject_bad_values() {
    let dir = tempfile::tempdir().unwrap();
    let empty_scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.json");
    let empty_points = dir.path().join("points.csv");
    std::fs::write(&empty_points, "x,y,z,nx,ny,nz\n").unwrap();
    for (args, names) in [
        (&["sweep", "--cull-epsilon=-1"][..], "cull-epsilon"),
        (&["sweep", "--cull-epsilon", "nan"], "cull-epsilon"),
        (&["sweep", "--lights", "4,0"], "lights"),
        (&["sweep", "--points", "pts.csv"], "--points"),
        // The old `--points N` form of a vertex count says what to use now.
        (
            &["sweep", "--scene", s(&empty_scene), "--points", "4096"],
            "--vertices 4096",
        ),
        (&["bench", "--points", "4096"], "--vertices 4096"),
        (
            &[
                "sweep",
                "--scene",
                s(&empty_scene),
                "--points",
                s(&empty_points),
            ],
            "--points",
        ),
    ] {
        let o = lightbench(args);
        assert_bad_input(&o, names);
    }
}

#[test]
fn city_writes_a_scene_and_points_that_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let (scene_path, points_path) = (dir.path().join("city.json"), dir.path().join("city.csv"));
    let o = lightbench(&[
        "city",
        "--lights",
        "50",
        "--vertices",
        "300",
        "--seed",
        "4",
        "--spot-fraction",
        "0.5",
        "--scene-out",
        s(&scene_path),
        "--points-out",
        s(&points_path),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let scene = Scene::from_file(&scene_path).unwrap();
    let points = Points::from_csv_file(&points_path).unwrap();
    let (expected, expected_points) =
        lightbench::input::city::city(&lightbench::input::city::CityOptions {
            lights: 50,
            points: 300,
            seed: 4,
            spot_fraction: 0.5,
            layout: lightbench::input::city::CityLayout::Streets,
        });
    assert_eq!(scene, expected);
    assert_eq!(points, expected_points);
    // A bad fraction is bad input, and nothing is written.
    let other = dir.path().join("other.json");
    let o = lightbench(&[
        "city",
        "--spot-fraction",
        "2",
        "--scene-out",
        s(&other),
        "--points-out",
        s(&points_path),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!other.exists());
}

/// The gpu's list builder walks the light hierarchy once per bin and pass; a
/// walk that would run past the device's loop budget (here an injected 30
/// iterations) is refused with the budget named, exit 3 and no output, never
/// cut short into an incomplete list.
#[test]
fn a_hierarchy_walk_past_the_loop_budget_is_refused_not_truncated() {
    if crate::common::gpu("an injected loop budget for the list builder").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = command()
        .args(["sweep", "--backend", "gpu", "--vertices", "4096"])
        .args(["--lights", "64", "--cull-epsilon", "1e-3", "--out", s(&out)])
        .env("LIGHTBENCH_INJECT_FAULT", "loop-budget:30")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.lines().any(|l| l.starts_with("error: ")
            && l.contains("cut through the light hierarchy")
            && l.contains("30 loop iterations")),
        "{err}"
    );
    assert!(!out.exists(), "a refused sweep left {}", out.display());
}
