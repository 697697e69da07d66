//! `lightbench eval` as a user runs it: every backend against the reference,
//! the default backend with and without an adapter, domains, rebasing, culling,
//! meshes, presets, streaming, and each numerics variant end to end.

use super::*;

#[test]
fn eval_on_every_backend_agrees_with_the_reference() {
    let f = Files::new();
    let scene_path = f.write("s.json", SCENE);
    let mut r = crate::common::rng(7);
    let scene = Scene::from_json(SCENE, "s.json").unwrap();
    let points = crate::common::random_points(&mut r, &scene, 500);
    let points_path = f.points("p.csv", &points);
    // The CSV round-trips the f32 points exactly.
    assert_eq!(Points::from_csv_file(&points_path).unwrap(), points);
    let expected = reference::evaluate(&scene, &points);

    let mut backends = vec!["reference", "cpu"];
    if crate::common::gpu("eval_on_every_backend_agrees_with_the_reference").is_some() {
        backends.push("gpu");
    }
    for backend in backends {
        let out = f.path(&format!("{backend}.csv"));
        let o = eval(
            &scene_path,
            &points_path,
            &["--backend", backend, "--out", s(&out)],
        );
        assert!(o.status.success(), "{backend}: {}", stderr(&o));
        let got = read_colors(&std::fs::read_to_string(&out).unwrap());
        for (i, (g, e)) in paired(backend, &got, &expected) {
            for c in 0..3 {
                if backend == "reference" {
                    // Shortest round-trip f64 output parses back to the same value.
                    assert_eq!(g[c], e[c], "reference row {i}");
                } else {
                    assert!(
                        crate::common::within_tolerance(g[c] as f32, e[c]),
                        "{backend} row {i} channel {c}: {} vs {}",
                        g[c],
                        e[c]
                    );
                }
            }
        }
    }
    // Without --out the CSV goes to standard output.
    let o = eval(&scene_path, &points_path, &["--backend", "reference"]);
    assert!(o.status.success());
    assert_eq!(read_colors(&String::from_utf8(o.stdout).unwrap()), expected);
}

#[test]
#[cfg(target_os = "linux")]
fn without_an_adapter_the_default_backend_is_cpu_with_a_notice() {
    let f = Files::new();
    let scene = f.write("s.json", SCENE);
    let points = f.write("p.csv", POINTS);
    let o = no_adapter(command().args(["eval", "--scene", s(&scene), "--points", s(&points)]))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    // The notice is one line, saying why and what runs instead.
    let notice = stderr(&o);
    assert_eq!(notice.lines().count(), 1, "{notice}");
    assert!(
        notice.starts_with("lightbench: no GPU adapter found")
            && notice.trim_end().ends_with("; using the cpu backend"),
        "{notice}"
    );
    // The values are the cpu backend's, byte for byte.
    let cpu = eval(&scene, &points, &["--backend", "cpu"]);
    assert!(cpu.status.success());
    assert_eq!(o.stdout, cpu.stdout);

    // Asking for the GPU explicitly fails, saying how to get one.
    let out = f.path("out.csv");
    let o = no_adapter(command().args([
        "eval",
        "--scene",
        s(&scene),
        "--points",
        s(&points),
        "--backend",
        "gpu",
        "--out",
        s(&out),
    ]))
    .output()
    .unwrap();
    assert_eq!(o.status.code(), Some(3), "no usable device");
    let err = stderr(&o);
    assert!(err.contains("no GPU adapter found"), "{err}");
    assert!(err.contains("apt-get install mesa-vulkan-drivers"), "{err}");
    assert!(!out.exists());
}

/// With an adapter, the default backend is the gpu, silently: the same bytes as
/// `--backend gpu`, which differ from the cpu's somewhere (the two round
/// differently), and nothing on stderr.
#[test]
fn with_an_adapter_the_default_backend_is_the_gpu() {
    if crate::common::gpu("the default backend").is_none() {
        return;
    }
    let f = Files::new();
    let (scene, _, _, points) = f.scene_and_points(5, 2000);
    let default = eval(&scene, &points, &[]);
    assert!(default.status.success(), "{}", stderr(&default));
    assert_eq!(stderr(&default), "", "no notice when the gpu runs");
    let gpu = eval(&scene, &points, &["--backend", "gpu"]);
    let cpu = eval(&scene, &points, &["--backend", "cpu"]);
    assert_eq!(default.stdout, gpu.stdout, "the default is not the gpu");
    assert_ne!(
        gpu.stdout, cpu.stdout,
        "gpu and cpu gave the same bytes: no evidence"
    );
}

#[test]
fn bad_arguments_exit_with_2() {
    let o = lightbench(&[
        "eval",
        "--scene",
        "s.json",
        "--points",
        "p.csv",
        "--backend",
        "tpu",
    ]);
    assert_bad_input(&o, "invalid value 'tpu'");
    let o = lightbench(&["--vertices", "0"]);
    assert_eq!(o.status.code(), Some(2));
    let o = lightbench(&["--vertices", "many"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn eval_texel_domain_matches_vertex_domain_number_for_number() {
    let f = Files::new();
    let (scene_path, _, points, points_path) = f.scene_and_points(9, 300);
    let mut backends = vec!["reference", "cpu"];
    if crate::common::gpu("eval_texel_domain").is_some() {
        backends.push("gpu");
    }
    for backend in backends {
        let run = |domain: &str| {
            let out = f.path(&format!("{backend}-{domain}.csv"));
            let o = eval(
                &scene_path,
                &points_path,
                &[
                    "--backend",
                    backend,
                    "--domain",
                    domain,
                    "--width",
                    "17",
                    "--out",
                    s(&out),
                ],
            );
            assert!(o.status.success(), "{backend} {domain}: {}", stderr(&o));
            read_colors(&std::fs::read_to_string(&out).unwrap())
        };
        let (vertex, texel) = (run("vertex"), run("texel"));
        // The uber kernel gives the same numbers (bit for bit: same source and order).
        let uber_out = f.path(&format!("{backend}-uber.csv"));
        let o = eval(
            &scene_path,
            &points_path,
            &[
                "--backend",
                backend,
                "--kernel",
                "uber",
                "--out",
                s(&uber_out),
            ],
        );
        assert!(o.status.success(), "{backend} uber: {}", stderr(&o));
        assert_eq!(
            read_colors(&std::fs::read_to_string(&uber_out).unwrap()),
            vertex
        );
        assert_eq!(texel.len(), points.len());
        if backend == "reference" {
            assert_eq!(vertex, texel);
        } else {
            for (i, (v, t)) in paired(backend, &vertex, &texel) {
                for c in 0..3 {
                    assert!(
                        crate::common::within_tolerance(t[c] as f32, v[c]),
                        "{backend} point {i}: texel {} vs vertex {}",
                        t[c],
                        v[c]
                    );
                }
            }
        }
    }
}

#[test]
fn eval_rebase_keeps_local_precision_at_1e6() {
    let f = Files::new();
    let world = |o: f64| {
        format!(
            r#"{{"camera": [{}, 0, 2], "material": {{"specular": [0.5, 0.5, 0.5]}}, "gamma": "none",
                "lights": [{{"kind": "point", "position": [{}, 0, 0.4],
                             "attenuation": {{"constant": 1, "linear": 0.1}}}}]}}"#,
            o + 0.05,
            o + 0.3
        )
    };
    let points = |o: f64| {
        let mut t = String::from("x,y,z,nx,ny,nz\n");
        for i in 0..8 {
            t.push_str(&format!("{},0.013,0,0.1,0,1\n", o + 0.0123 * f64::from(i)));
        }
        t
    };
    let scene = f.write("world.json", &world(1e6));
    let pts = f.write("world.csv", &points(1e6));
    let out = f.path("out.csv");
    // The truth: the same scene at the origin, where f32 holds every input closely.
    let local = Scene::from_json(&world(0.0), "local").unwrap();
    let local_points = Points::from_csv(points(0.0).as_bytes(), "local").unwrap();
    let truth = reference::evaluate(&local, &local_points);
    let err = |c: &[[f64; 3]]| {
        max_finite(
            "relative error",
            paired("rebased colors", c, &truth)
                .flat_map(|(_, (a, b))| (0..3).map(move |i| (a[i] - b[i]).abs() / b[i])),
        )
    };
    let mut backends = vec!["cpu"];
    if crate::common::gpu("--rebase on the gpu").is_some() {
        backends.push("gpu");
    }
    for backend in backends {
        let o = eval(
            &scene,
            &pts,
            &["--backend", backend, "--rebase", "camera", "--out", s(&out)],
        );
        assert!(o.status.success(), "{backend}: {}", stderr(&o));
        let got = read_colors(&std::fs::read_to_string(&out).unwrap());
        assert!(err(&got) < 1e-5, "{backend}: rebased error {}", err(&got));
    }
    // Without rebasing, rounding the inputs at 1e6 to f32 moves the light.
    let o = eval(&scene, &pts, &["--backend", "cpu", "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let world_err = err(&read_colors(&std::fs::read_to_string(&out).unwrap()));
    assert!(world_err > 1e-3, "world error {world_err}");
    // Centroid-relative works too, and bad points are still bad input.
    let o = eval(
        &scene,
        &pts,
        &["--backend", "cpu", "--rebase", "centroid", "--out", s(&out)],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(err(&read_colors(&std::fs::read_to_string(&out).unwrap())) < 1e-5);
    let bad = f.write("bad.csv", "x,y,z,nx,ny,nz\n1,2,x,0,0,1\n");
    let o = eval(&scene, &bad, &["--backend", "cpu", "--rebase", "camera"]);
    assert_bad_input(&o, "bad.csv: line 2: z: `x` is not a number");
}

#[test]
fn eval_with_cull_epsilon_stays_within_it() {
    let files = Files::new();
    let (scene, points) = lightbench::input::city::city(&lightbench::input::city::CityOptions {
        lights: 64,
        points: 500,
        seed: 3,
        spot_fraction: 0.3,
        layout: lightbench::input::city::CityLayout::Streets,
    });
    let scene_path = files.dir.path().join("city.json");
    std::fs::write(&scene_path, scene.to_json()).unwrap();
    let points_path = files.dir.path().join("city.csv");
    let mut csv = Vec::new();
    points.write_csv(&mut csv).unwrap();
    std::fs::write(&points_path, csv).unwrap();
    let out = files.dir.path().join("colors.csv");
    let o = eval(
        &scene_path,
        &points_path,
        &[
            "--backend",
            "cpu",
            "--cull-epsilon",
            "1e-3",
            "--out",
            s(&out),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let colors = read_colors(&std::fs::read_to_string(&out).unwrap());
    let scene = Scene::from_file(&scene_path).unwrap();
    let points = Points::from_csv_file(&points_path).unwrap();
    let exact = reference::evaluate(&scene, &points);
    for (_, (c, e)) in paired("culled eval", &colors, &exact) {
        for k in 0..3 {
            // ε plus the f32 rounding of a sum of 64 terms below 1.
            assert!((c[k] - e[k]).abs() <= 1e-3 + 1e-5, "{c:?} vs {e:?}");
        }
    }
    // Culling runs on the cpu: asking for it on the gpu is bad input, found
    // before any device work, so the answer is the same with or without an adapter.
    for no_device in [false, true] {
        let mut cmd = command();
        cmd.args([
            "eval",
            "--scene",
            s(&scene_path),
            "--points",
            s(&points_path),
        ])
        .args(["--backend", "gpu", "--cull-epsilon", "1e-3"]);
        if no_device {
            no_adapter(&mut cmd);
        }
        assert_bad_input(&cmd.output().unwrap(), "--cull-epsilon");
    }
}

#[test]
fn a_mesh_is_evaluated_and_written_back_lit() {
    let Some(bunny) = crate::common::shared_data("a lit mesh", "bunny.obj") else {
        return;
    };
    let f = Files::new();
    let csv = f.path("bunny.csv");
    let ply = f.path("bunny.ply");
    let o = lightbench(&[
        "eval",
        "--scene",
        s(&repo("scenes/default.json")),
        "--mesh",
        s(&bunny),
        "--backend",
        "cpu",
        "--out",
        s(&csv),
        "--lit-mesh",
        s(&ply),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 1 + 13_934);
    let head = std::fs::read(&ply).unwrap();
    assert!(head.starts_with(b"ply\nformat binary_little_endian 1.0\n"));
    // The same mesh as glTF through render, then read back as a glTF input whose
    // scene (no preset of its own) is evaluated with the gltf preset.
    let gltf = f.path("lit.gltf");
    let o = lightbench(&[
        "render",
        "--scene",
        s(&repo("scenes/default.json")),
        "--mesh",
        s(&bunny),
        "--backend",
        "cpu",
        "--out",
        s(&gltf),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let from_gltf = f.path("from_gltf.csv");
    let o = lightbench(&[
        "eval",
        "--scene",
        s(&repo("scenes/engines.json")),
        "--gltf",
        s(&gltf),
        "--backend",
        "cpu",
        "--out",
        s(&from_gltf),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(&from_gltf).unwrap().lines().count(),
        1 + 13_934
    );
    // Bad combinations: exit 2, one line, nothing written.
    let nothing = f.path("nothing.ply");
    for (args, needle) in [
        (
            vec![
                "eval",
                "--scene",
                s(&repo("scenes/default.json")),
                "--points",
                "p.csv",
                "--lit-mesh",
                s(&nothing),
            ],
            "--lit-mesh: needs --mesh or --gltf",
        ),
        (
            vec![
                "eval",
                "--scene",
                s(&repo("scenes/default.json")),
                "--mesh",
                s(&bunny),
                "--lit-mesh",
                "x.obj",
            ],
            "a lit mesh is written as .ply or .gltf",
        ),
        (
            vec!["eval", "--mesh", s(&bunny)],
            "--scene: a scene file is required",
        ),
        (
            vec![
                "eval",
                "--scene",
                s(&repo("scenes/default.json")),
                "--mesh",
                s(&repo("scenes/default.json")),
            ],
            // tobj reads unknown lines as nothing: a JSON file is an OBJ without faces.
            "the file has no vertices that a face uses",
        ),
    ] {
        let o = lightbench(&args);
        assert_bad_input(&o, needle);
        assert!(!nothing.exists());
    }
}

#[test]
fn the_preset_flag_overrides_the_scene_file() {
    let f = Files::new();
    let points = f.write("p.csv", POINTS);
    let scene = f.write(
        "s.json",
        r#"{"gamma": "none", "lights":[{"kind":"point","position":[0,0,2],"attenuation":{"range":4}}]}"#,
    );
    let read = |extra: &[&str]| {
        let out = f.path("c.csv");
        let o = eval(
            &scene,
            &points,
            &[&["--backend", "reference", "--out", s(&out)][..], extra].concat(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let text = std::fs::read_to_string(&out).unwrap();
        text.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse::<f64>()
            .unwrap()
    };
    // The first point is at the origin with normal +z, the light 2 above it.
    // lecture: attenuation (1, 0, 0) → 1; gltf: (1 − (2/4)⁴)/2² = 0.234375.
    assert_eq!(read(&[]), 1.0);
    assert_eq!(read(&["--preset", "gltf"]), (1.0 - 0.5f64.powi(4)) / 4.0);
}

/// `eval` streams a points CSV in chunks: any chunk size gives the same bytes,
/// and a bad row far into the file fails naming its line with no output file.
#[test]
fn streamed_eval_matches_one_chunk_and_fails_cleanly_midway() {
    let f = Files::new();
    let scene = f.write("s.json", SCENE);
    let mut text = String::from("x,y,z,nx,ny,nz\n");
    for i in 0..5000 {
        let t = i as f32 * 0.001;
        text.push_str(&format!(
            "{},{},{},0,1,{}\n",
            t.sin(),
            t.cos() - 0.5,
            t,
            0.5 - t
        ));
    }
    let points = f.write("p.csv", &text);
    let mut backends = vec!["cpu", "reference"];
    if crate::common::gpu("streamed gpu eval").is_some() {
        backends.push("gpu");
    }
    for backend in backends {
        let whole = f.path(&format!("whole-{backend}.csv"));
        let chunked = f.path(&format!("chunked-{backend}.csv"));
        let o = eval(&scene, &points, &["--backend", backend, "--out", s(&whole)]);
        assert!(o.status.success(), "{}", stderr(&o));
        let o = eval(
            &scene,
            &points,
            &[
                "--backend",
                backend,
                "--out",
                s(&chunked),
                "--chunk-points",
                "777",
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let (a, b) = (
            std::fs::read(&whole).unwrap(),
            std::fs::read(&chunked).unwrap(),
        );
        assert_eq!(a, b, "{backend}: chunks of 777 differ from one chunk");
        assert_eq!(String::from_utf8(a).unwrap().lines().count(), 5001);
    }
    // A bad value on line 4001, after several chunks were written to the
    // temporary file: exit 2, the line named, no output and no temporary left.
    let mut bad = text.clone();
    let at = bad.match_indices('\n').nth(4000).unwrap().0 + 1;
    bad.insert_str(at, "1,2,oops,0,0,1\n");
    let bad_points = f.write("bad.csv", &bad);
    let out = f.path("out.csv");
    let o = eval(
        &scene,
        &bad_points,
        &[
            "--backend",
            "cpu",
            "--out",
            s(&out),
            "--chunk-points",
            "500",
        ],
    );
    assert_bad_input(&o, "bad.csv: line 4002: z: `oops` is not a number");
    assert!(!out.exists());
    let leftovers: Vec<_> = std::fs::read_dir(f.dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// A successful gpu run prints nothing on stderr, also where no
/// XDG_RUNTIME_DIR is set (containers, CI runners): Mesa 22.3's device-select
/// layer would make libwayland print two `error:` lines there.
#[test]
fn a_successful_gpu_eval_prints_nothing_on_stderr() {
    if crate::common::gpu("a quiet gpu eval").is_none() {
        return;
    }
    let f = Files::new();
    let scene = f.write("s.json", SCENE);
    let points = f.write("p.csv", POINTS);
    let out = f.path("c.csv");
    for xdg in [false, true] {
        let mut c = command();
        c.args(["eval", "--scene", s(&scene), "--points", s(&points)])
            .args(["--backend", "gpu", "--out", s(&out)]);
        if xdg {
            c.env("XDG_RUNTIME_DIR", f.path(""));
        } else {
            c.env_remove("XDG_RUNTIME_DIR");
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(stderr(&o), "", "XDG_RUNTIME_DIR set: {xdg}");
        assert!(out.is_file());
    }
}

/// `eval` and `render` with each numerics variant, end to end on every backend:
/// each value inside the variant's derived bound (validate's rules), each pixel's
/// code inside the codes of its bound's ends (quantizing is monotone). The f16
/// G-buffer normals (`--normals f16`) are held to the agreement bound of the
/// reference on f16-rounded normals.
#[test]
fn eval_and_render_keep_each_variant_within_its_bound() {
    use lightbench::kernel::features::Numerics;
    use lightbench::study::validate::case_bounds;
    let f = Files::new();
    let (scene_path, scene, points, points_path) = f.scene_and_points(21, 400);
    // The rendered view's covered texels, as points, for their bounds.
    let (w, h) = (48, 27);
    let shown = picture::shown(&scene);
    let g = lightbench::input::gbuffer::GBuffer::procedural(&shown, w, h);
    let mut backends = vec!["cpu"];
    if crate::common::gpu("variants end to end").is_some() {
        backends.push("gpu");
    }
    for backend in &backends {
        // Each variant's texel-domain values, to see that the flag was honoured.
        let mut per_texel = Vec::new();
        for n in Numerics::ALL {
            let what = format!("{backend} {}", n.name());
            let texel_out = f.path(&format!("{backend}-{}-texel.csv", n.name()));
            let o = eval(
                &scene_path,
                &points_path,
                &[
                    "--backend",
                    backend,
                    "--numerics",
                    n.name(),
                    "--domain",
                    "texel",
                ]
                .into_iter()
                .chain(["--out", s(&texel_out)])
                .collect::<Vec<_>>(),
            );
            assert!(o.status.success(), "{what} texel: {}", stderr(&o));
            per_texel.push(read_colors(&std::fs::read_to_string(&texel_out).unwrap()));
            let out = f.path(&format!("{backend}-{}.csv", n.name()));
            let o = eval(
                &scene_path,
                &points_path,
                &[
                    "--backend",
                    backend,
                    "--numerics",
                    n.name(),
                    "--out",
                    s(&out),
                ],
            );
            assert!(o.status.success(), "{what}: {}", stderr(&o));
            let got = read_colors(&std::fs::read_to_string(&out).unwrap());
            let bounds = case_bounds(&scene, &points, n);
            let mut bounded = 0;
            for (i, (v, b)) in paired(&what, &got, &bounds) {
                for (c, (iv, x)) in b.channels.iter().zip(v).enumerate() {
                    if iv.is_bounded() {
                        bounded += 1;
                        assert!(
                            iv.contains(*x),
                            "{what}: point {i} channel {c}: {x} outside {iv:?}"
                        );
                    }
                }
            }
            // Out-of-range inputs (a zero normal, a point at the camera) are the
            // exception.
            assert!(
                bounded * 10 > 9 * 3 * got.len(),
                "{what}: {bounded} bounded"
            );
            let png = f.path(&format!("{backend}-{}.png", n.name()));
            let o = lightbench(&[
                "render",
                "--scene",
                s(&scene_path),
                "--width",
                &w.to_string(),
                "--height",
                &h.to_string(),
                "--backend",
                backend,
                "--numerics",
                n.name(),
                "--out",
                s(&png),
            ]);
            assert!(o.status.success(), "{what} render: {}", stderr(&o));
            let picture = picture::decode(&png);
            let (texel_points, texels) = covered(&g);
            let bounds = case_bounds(&shown, &texel_points, n);
            for (k, (&t, b)) in paired(&what, &texels, &bounds) {
                for c in 0..3 {
                    let iv = b.channels[c];
                    let code = picture.rgb[t][c];
                    assert!(
                        !iv.is_bounded()
                            || (picture::code(iv.lo)..=picture::code(iv.hi)).contains(&code),
                        "{what} render: texel {t} (covered {k}) channel {c}: code {code} outside {iv:?}"
                    );
                }
            }
        }
        // Precise, lecture and fast round differently: a backend that ran one
        // variant for all would give equal values.
        assert_ne!(
            per_texel[0], per_texel[1],
            "{backend}: lecture per texel is precise"
        );
        assert_ne!(
            per_texel[0], per_texel[2],
            "{backend}: fast per texel is precise"
        );
    }
    // f16 G-buffer normals, per texel: the reference on the rounded normals.
    let mut rounded = points.clone();
    for n in &mut rounded.normals {
        *n = n.map(|c| half::f16::from_f32(c).to_f32());
    }
    let expected = reference::evaluate(&scene, &rounded);
    for backend in &backends {
        let out = f.path(&format!("{backend}-f16.csv"));
        let o = eval(
            &scene_path,
            &points_path,
            &[
                "--backend",
                backend,
                "--domain",
                "texel",
                "--normals",
                "f16",
                "--out",
                s(&out),
            ],
        );
        assert!(o.status.success(), "{backend} f16: {}", stderr(&o));
        let got = read_colors(&std::fs::read_to_string(&out).unwrap());
        let mut worst = crate::common::Worst::default();
        for (i, (v, e)) in paired(backend, &got, &expected) {
            for c in 0..3 {
                worst.see(v[c] as f32, e[c], || {
                    format!("{backend} f16 point {i} channel {c}:")
                });
            }
        }
        worst.assert_within(&format!("{backend} --normals f16"));
    }
}
