//! What every command shares: exit codes, whole-or-no output under kills and
//! faults, loop budgets, and a closed stdout.

use super::*;

/// Every subcommand's exit status by outcome: 0 success, 1 a result failed its
/// check, 2 bad input, 3 no usable device (README, "Exit status").
#[test]
#[cfg(target_os = "linux")]
fn exit_codes_are_consistent_across_subcommands() {
    let f = Files::new();
    let scene = f.write("s.json", SCENE);
    let bad = f.write("bad.json", r#"{"camera": [0, 0]}"#);
    let points = f.write("p.csv", POINTS);
    let (scene, bad, points) = (
        s(&scene).to_string(),
        s(&bad).to_string(),
        s(&points).to_string(),
    );
    let out = |name: &str| f.path(name).to_str().unwrap().to_string();
    let run = |args: &[&str], no_device: bool| {
        let mut cmd = command();
        cmd.args(args);
        if no_device {
            no_adapter(&mut cmd);
        }
        let o = cmd.output().unwrap();
        (o.status.code(), stderr(&o))
    };
    let (png, csv, dir, json) = (out("r.png"), out("c.csv"), out("sweep"), out("b.json"));
    let (city_s, city_p) = (out("city.json"), out("city.csv"));
    let no_gpu = "no GPU adapter found";
    let bad_camera = "bad.json: camera";
    // (arguments, without an adapter, exit status, what lightbench's own
    // `error: ` line must say).
    let cases: Vec<(Vec<&str>, bool, i32, &str)> = vec![
        (
            vec!["eval", "--scene", &scene, "--points", &points]
                .into_iter()
                .chain(["--backend", "cpu", "--out", &csv])
                .collect(),
            false,
            0,
            "",
        ),
        (
            vec![
                "eval",
                "--scene",
                &bad,
                "--points",
                &points,
                "--backend",
                "cpu",
            ],
            false,
            2,
            bad_camera,
        ),
        (
            vec![
                "eval",
                "--scene",
                &scene,
                "--points",
                &points,
                "--backend",
                "gpu",
            ],
            true,
            3,
            no_gpu,
        ),
        (
            vec![
                "render", "--scene", &scene, "--width", "16", "--height", "9",
            ]
            .into_iter()
            .chain(["--backend", "cpu", "--out", &png])
            .collect(),
            false,
            0,
            "",
        ),
        (
            vec!["render", "--scene", &scene, "--width", "0", "--out", &png],
            false,
            2,
            "--width",
        ),
        (
            vec![
                "render", "--scene", &scene, "--width", "16", "--height", "9",
            ]
            .into_iter()
            .chain(["--backend", "gpu", "--out", &png])
            .collect(),
            true,
            3,
            no_gpu,
        ),
        (
            vec![
                "bench",
                "--vertices",
                "1000",
                "--backend",
                "cpu",
                "--runs",
                "1",
            ]
            .into_iter()
            .chain(["--json", &json])
            .collect(),
            false,
            0,
            "",
        ),
        (
            vec!["bench", "--vertices", "0", "--backend", "cpu"],
            false,
            2,
            "--vertices",
        ),
        (
            vec![
                "bench",
                "--vertices",
                "1000",
                "--backend",
                "gpu",
                "--runs",
                "1",
            ],
            true,
            3,
            no_gpu,
        ),
        (
            vec!["validate", "--backend", "cpu", "--numerics", "precise"]
                .into_iter()
                .chain(["--kernel", "specialized"])
                .collect(),
            false,
            0,
            "",
        ),
        (vec!["validate", "--scene", &bad], false, 2, bad_camera),
        (vec!["validate", "--backend", "gpu"], true, 3, no_gpu),
        (
            vec!["validate", "--backend", "cpu", "--numerics", "precise"]
                .into_iter()
                .chain([
                    "--kernel",
                    "specialized",
                    "--plant-attenuation-error",
                    "1e-2",
                ])
                .collect(),
            false,
            1,
            "results failed their bounds",
        ),
        (
            vec![
                "sweep",
                "--vertices",
                "1024",
                "--lights",
                "4",
                "--cull-epsilon",
            ]
            .into_iter()
            .chain(["1e-3", "--backend", "cpu", "--out", &dir])
            .collect(),
            false,
            0,
            "",
        ),
        (
            vec!["sweep", "--lights", "0", "--backend", "cpu"],
            false,
            2,
            "--lights",
        ),
        (
            vec![
                "sweep",
                "--vertices",
                "1024",
                "--lights",
                "4",
                "--backend",
                "gpu",
            ]
            .into_iter()
            .chain(["--out", &dir])
            .collect(),
            true,
            3,
            no_gpu,
        ),
        (
            vec![
                "city",
                "--lights",
                "4",
                "--vertices",
                "64",
                "--scene-out",
                &city_s,
            ]
            .into_iter()
            .chain(["--points-out", &city_p])
            .collect(),
            false,
            0,
            "",
        ),
        (
            vec![
                "city",
                "--lights",
                "4",
                "--vertices",
                "64",
                "--spot-fraction",
                "2",
            ]
            .into_iter()
            .chain(["--scene-out", &city_s, "--points-out", &city_p])
            .collect(),
            false,
            2,
            "--spot-fraction",
        ),
        (
            vec!["compare", "--scene", &scene, "--points", &points],
            false,
            0,
            "",
        ),
        (
            vec!["compare", "--scene", &bad, "--points", &points],
            false,
            2,
            bad_camera,
        ),
        (vec!["--vertices", "0"], false, 2, "--vertices"),
    ];
    for (args, no_device, want, needle) in cases {
        let (code, err) = run(&args, no_device);
        assert_eq!(code, Some(want), "{args:?}: {err}");
        if want != 0 {
            // lightbench's own line, matched by content: a driver's `error:`
            // lines can neither satisfy nor break this.
            assert!(
                err.lines()
                    .any(|l| l.starts_with("error: ") && l.contains(needle)),
                "{args:?}: no `error: …{needle}…` line: {err}"
            );
        }
    }
}

/// A run killed while it writes leaves the old output file, and one that
/// finishes leaves the whole new one, never a partial file (outputs are written
/// beside the target and renamed). The kills are deterministic:
/// `LIGHTBENCH_INJECT_FAULT=kill-mid-write` aborts the process once 64 KiB reached
/// the temporary file, `kill-before-rename` once it is complete.
#[test]
fn a_killed_run_leaves_the_old_file_or_the_whole_new_one() {
    let f = Files::new();
    let (scene, points) = (f.path("s.json"), f.path("p.csv"));
    let o = lightbench(&[
        "city",
        "--lights",
        "4",
        "--vertices",
        "20000",
        "--scene-out",
        s(&scene),
        "--points-out",
        s(&points),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = f.path("out.csv");
    let run = |fault: Option<&str>| {
        std::fs::write(&out, "old\n").unwrap();
        let mut c = command();
        c.args(["eval", "--scene", s(&scene), "--points", s(&points)])
            .args(["--backend", "cpu", "--out", s(&out)]);
        if let Some(fault) = fault {
            c.env("LIGHTBENCH_INJECT_FAULT", fault);
        }
        c.output().unwrap()
    };
    let temporaries = || -> Vec<PathBuf> {
        std::fs::read_dir(f.dir.path())
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.to_string_lossy().contains(".tmp-"))
            .collect()
    };
    // Finished: the whole new file, one row per point, and no temporary left.
    let o = run(None);
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = std::fs::read(&out).unwrap();
    assert!(whole.starts_with(b"r,g,b\n"));
    assert_eq!(whole.iter().filter(|&&b| b == b'\n').count(), 1 + 20_000);
    assert!(whole.len() as u64 > 2 * lightbench::report::files::KILL_AFTER_BYTES);
    assert!(temporaries().is_empty());
    for fault in ["kill-mid-write", "kill-before-rename"] {
        let o = run(Some(fault));
        assert!(!o.status.success(), "{fault}: the run was not stopped");
        assert_eq!(
            std::fs::read(&out).unwrap(),
            b"old\n",
            "{fault}: the old file changed"
        );
        // The writer was stopped where the fault says: the temporary file a
        // kill leaves holds a proper prefix of the output, or all of it.
        let tmp = temporaries();
        assert_eq!(tmp.len(), 1, "{fault}: {tmp:?}");
        let partial = std::fs::read(&tmp[0]).unwrap();
        assert!(
            whole.starts_with(&partial),
            "{fault}: not a prefix of the output"
        );
        if fault == "kill-mid-write" {
            assert!(partial.len() as u64 >= lightbench::report::files::KILL_AFTER_BYTES);
            assert!(
                partial.len() < whole.len(),
                "{fault}: the file was complete"
            );
        } else {
            assert_eq!(partial, whole, "{fault}");
        }
        std::fs::remove_file(&tmp[0]).unwrap();
    }
}

/// Device faults provoked through `LIGHTBENCH_INJECT_FAULT` (a lost device, a
/// pipeline that does not compile, a buffer over the device's limit): exit 3, one
/// line naming the fault, and no output file.
#[test]
fn device_faults_exit_3_with_a_message_and_no_output() {
    if crate::common::gpu("device faults").is_none() {
        return;
    }
    let f = Files::new();
    let scene = f.write("s.json", SCENE);
    let points = f.write("p.csv", POINTS);
    for (fault, needle) in [
        ("device-lost", "device lost"),
        ("pipeline", "building the vertex.wgsl pipeline failed"),
        ("oversized-buffer", "greater than the maximum buffer size"),
    ] {
        let out = f.path(&format!("{fault}.csv"));
        let o = command()
            .args([
                "eval",
                "--scene",
                s(&scene),
                "--points",
                s(&points),
                "--backend",
                "gpu",
                "--out",
                s(&out),
            ])
            .env("LIGHTBENCH_INJECT_FAULT", fault)
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(3), "{fault}: {err}");
        assert!(
            err.lines()
                .any(|l| l.starts_with("error: ") && l.contains(needle)),
            "{fault}: {err}"
        );
        assert!(!out.exists(), "{fault}: a partial output file");
    }
}

/// An output folder holding anything the command did not write is refused
/// before any work, and left exactly as it was.
#[test]
fn a_folder_with_other_files_is_never_replaced() {
    let f = Files::new();
    let dir = f.path("mine");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "keep me").unwrap();
    for args in [
        vec!["--quick", "--report", s(&dir)],
        vec![
            "sweep",
            "--vertices",
            "1024",
            "--lights",
            "4",
            "--backend",
            "cpu",
            "--out",
            s(&dir),
        ],
        vec![
            "compare",
            "--scene",
            s(&repo("scenes/engines.json")),
            "--render",
            s(&dir),
        ],
    ] {
        let o = lightbench(&args);
        assert_bad_input(&o, "holds `notes.txt`, which this command did not write");
        assert_eq!(
            std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
            "keep me"
        );
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        // Refused up front, before any work: nothing measured or printed.
        assert!(
            o.stdout.is_empty(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
}

/// Past the loop budget, on every driver: `LIGHTBENCH_INJECT_FAULT=loop-budget:N`
/// makes the device report a limit of N loop iterations per invocation, as
/// Mesa 22.3's llvmpipe reports 65535. Per vertex the light loop is then split
/// into passes of at most N lights carrying the running sum (compensation
/// included), so the output is the one-pass output bit for bit, whatever the
/// kinds in each window, per vertex and per texel. A light function's harness,
/// which loops over every light and is not split, refuses more than N (exit 3,
/// the limit named, no output).
#[test]
fn past_the_loop_budget_passes_give_the_one_pass_output() {
    if crate::common::gpu("an injected loop budget").is_none() {
        return;
    }
    let f = Files::new();
    let points = f.write("p.csv", POINTS);
    let budget = 100;
    let light = |i: usize| match i % 3 {
        0 => r#"{"kind":"directional","direction":[0,-1,-1],"intensity":0.01}"#.to_string(),
        1 => format!(
            r#"{{"kind":"point","position":[{},2,1],"intensity":0.02}}"#,
            i % 7
        ),
        _ => format!(
            r#"{{"kind":"spot","position":[0,{},3],"direction":[0,-1,-1],"outer_deg":40,"inner_deg":30,"intensity":0.03}}"#,
            1 + i % 5
        ),
    };
    for n in [budget, budget + 1, 3 * budget + 7] {
        let lights: Vec<String> = (0..n).map(light).collect();
        let text = format!(r#"{{"gamma":"none","lights":[{}]}}"#, lights.join(","));
        let scene = f.write("s.json", &text);
        for (numerics, domain) in [
            ("precise", "vertex"),
            ("compensated", "vertex"),
            ("compensated", "texel"),
        ] {
            let run = |inject: bool, name: &str| {
                let out = f.path(name);
                let mut cmd = command();
                cmd.args(["eval", "--scene", s(&scene), "--points", s(&points)])
                    .args([
                        "--backend",
                        "gpu",
                        "--numerics",
                        numerics,
                        "--domain",
                        domain,
                    ])
                    .args(["--out", s(&out)]);
                if inject {
                    cmd.env("LIGHTBENCH_INJECT_FAULT", format!("loop-budget:{budget}"));
                }
                let o = cmd.output().unwrap();
                assert!(o.status.success(), "{n} lights {numerics}: {}", stderr(&o));
                std::fs::read_to_string(&out).unwrap()
            };
            let split = run(true, "split.csv");
            let whole = run(false, "whole.csv");
            assert_eq!(
                split, whole,
                "{n} lights, {numerics}: passes differ from one pass"
            );
            let got = read_colors(&split);
            let scene = Scene::from_json(&text, "s.json").unwrap();
            let expected = reference::evaluate(&scene, &Points::from_csv_file(&points).unwrap());
            for (_, (g, e)) in paired("split", &got, &expected) {
                for c in 0..3 {
                    assert!(
                        crate::common::within_tolerance(g[c] as f32, e[c]),
                        "{g:?} vs {e:?}"
                    );
                }
            }
        }
        // A light function's harness loops over every light and is not split.
        let out = f.path(&format!("light-fn-{n}.json"));
        let o = command()
            .args([
                "validate",
                "--light-fn",
                s(&repo("examples/light-fns/lecture.wgsl")),
            ])
            .args([
                "--scene",
                s(&scene),
                "--no-suite",
                "--samples",
                "16",
                "--json",
                s(&out),
            ])
            .env("LIGHTBENCH_INJECT_FAULT", format!("loop-budget:{budget}"))
            .output()
            .unwrap();
        let err = stderr(&o);
        if n > budget {
            assert_eq!(o.status.code(), Some(3), "{err}");
            let needle = format!("{n} lights: this device");
            assert!(
                err.lines().any(|l| l.starts_with("error: ")
                    && l.contains(&needle)
                    && l.contains(&format!("after {budget} iterations"))),
                "{err}"
            );
            assert!(!out.exists());
        } else {
            assert!(o.status.success(), "{err}");
        }
    }
}

/// Printing into a closed pipe (`lightbench … | head`) ends the run quietly, as
/// other Unix tools do, never with a panic.
#[test]
#[cfg(unix)]
fn a_closed_stdout_ends_the_run_without_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    let f = Files::new();
    let scene = f.write("s.json", SCENE);
    let out = f.path("r.png");
    let mut child = command()
        .args([
            "render",
            "--scene",
            s(&scene),
            "--backend",
            "cpu",
            "--out",
            s(&out),
        ])
        .args(["--width", "32", "--height", "16"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    // Killed by SIGPIPE at its first line, or done before the pipe closed.
    assert!(
        o.status.signal() == Some(libc_sigpipe()) || o.status.success(),
        "{:?} {err}",
        o.status
    );
}
