//! `lightbench bench`: device options chosen and reported, its JSON, and a
//! timed result out of its bounds.

use super::*;

#[test]
fn vertex_inputs_are_chosen_on_the_command_line_and_reported() {
    device_option_is_chosen_and_reported(
        "--vertex-inputs",
        "images",
        &[
            ("textures", " texture_inputs=on ".into()),
            ("buffers", " texture_inputs=off ".into()),
        ],
    );
}

#[test]
fn vertex_points_are_chosen_on_the_command_line_and_reported() {
    // A count the kernel has no code for is refused.
    let shown = |n| format!("tuning vertex_points={n} branch_free_ranges=");
    device_option_is_chosen_and_reported(
        "--vertex-points",
        "3",
        &[("1", shown(1)), ("4", shown(4))],
    );
}

#[test]
fn bench_json_fields_are_consistent_on_every_backend() {
    let f = Files::new();
    let mut backends = vec!["cpu"];
    if crate::common::gpu("bench --backend gpu").is_some() {
        backends.push("gpu");
    }
    for backend in backends {
        let json = f.path(&format!("{backend}.json"));
        let o = lightbench(&[
            "bench",
            "--vertices",
            "20000",
            "--runs",
            "3",
            "--backend",
            backend,
            "--json",
            s(&json),
        ]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{out}\n{}", stderr(&o));
        assert!(out.contains("M vertex-lights/s"), "{out}");
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_schema(
            &format!("bench --json ({backend})"),
            &r,
            &["Every output", "`workload`", "bench --json"],
            true,
        );
        let num = |k: &str| {
            r[k].as_f64()
                .unwrap_or_else(|| panic!("{backend}: no {k}: {r}"))
        };
        let kernel = |k: &str| r["kernel_seconds"][k].as_f64().unwrap();
        assert_eq!(r["backend"], backend);
        assert_eq!(num("points"), 20000.0);
        assert_eq!(num("lights"), 4.0);
        assert!(kernel("min") <= kernel("median") && kernel("median") <= kernel("max"));
        // Throughput is the work over the median kernel time.
        let expected = num("points") * num("lights") / kernel("median");
        assert!(
            (num("vertex_lights_per_second") / expected - 1.0).abs() < 1e-9,
            "{r}"
        );
        assert!(num("max_abs_error") < 1e-4 && num("sampled_points") > 100.0);
        if backend == "gpu" {
            for k in [
                "upload_seconds",
                "readback_seconds",
                "first_dispatch_seconds",
            ] {
                assert!(num(k) > 0.0, "{k}: {r}");
            }
        }
    }
    // A bad vertex count is bad input.
    let o = lightbench(&["bench", "--vertices", "0", "--backend", "cpu"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// A timed result outside its bound fails the run: `bench` exits 1 naming the
/// point, and writes no JSON (the planted error makes every attenuation 1e-3
/// too large, as validate's self-test does).
#[test]
fn bench_exits_1_when_a_sampled_result_is_out_of_bounds() {
    let f = Files::new();
    let mut backends = vec!["cpu", "cpu-simd"];
    if crate::common::gpu("bench's check on the gpu").is_some() {
        backends.push("gpu");
    }
    for backend in backends {
        let json = f.path(&format!("{backend}.json"));
        let o = lightbench(&[
            "bench",
            "--vertices",
            "20000",
            "--runs",
            "1",
            "--backend",
            backend,
            "--plant-attenuation-error",
            "1e-3",
            "--json",
            s(&json),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{backend}: {err}");
        assert!(
            err.lines()
                .any(|l| l.starts_with("error: ") && l.contains("is outside its bound")),
            "{backend}: {err}"
        );
        assert!(!json.exists(), "{backend}: a JSON for a failed check");
    }
}
