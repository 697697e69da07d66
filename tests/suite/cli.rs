//! The `lightbench` command as a user runs it: bad input, `eval` on each backend,
//! the no-adapter fallback and the main job.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::{max_finite, paired, picture};
use lightbench::eval::reference;

use lightbench::Points;

use lightbench::Scene;

const POINTS: &str = "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n1,0.5,-0.25,0.2,0.1,1\n-1,-1,0.5,0,1,1\n";

/// The binary, as a user runs it: without the NODEVICE_SELECT that
/// .cargo/config.toml gives test processes (the binary sets it itself when needed).
fn command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_lightbench"));
    c.env_remove("NODEVICE_SELECT");
    c
}

fn lightbench(args: &[&str]) -> Output {
    command().args(args).output().expect("run lightbench")
}

/// `lightbench eval --scene SCENE --points POINTS EXTRA...`.
fn eval(scene: &Path, points: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["eval", "--scene", s(scene), "--points", s(points)];
    args.extend_from_slice(extra);
    lightbench(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Bad input, as every command reports it: exit status 2 and lightbench's own
/// one-line `error: ` message containing `needle` (matched by content, never by
/// counting lines, so a driver's own stderr lines cannot satisfy or break it).
/// Returns stderr.
fn assert_bad_input(o: &Output, needle: &str) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit status; stderr: {err}");
    assert!(
        err.lines()
            .any(|l| l.starts_with("error: ") && l.contains(needle)),
        "no `error: …{needle}…` line in: {err}"
    );
    err
}

struct Files {
    dir: tempfile::TempDir,
}

impl Files {
    fn new() -> Files {
        Files {
            dir: tempfile::tempdir().unwrap(),
        }
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let path = self.dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// [`SCENE`] as `s.json` and `n` seeded random points of it as `p.csv`:
    /// (scene file, scene, points, points file).
    fn scene_and_points(&self, seed: u64, n: usize) -> (PathBuf, Scene, Points, PathBuf) {
        let scene_path = self.write("s.json", SCENE);
        let scene = Scene::from_json(SCENE, "s.json").unwrap();
        let points = crate::common::random_points(&mut crate::common::rng(seed), &scene, n);
        let points_path = self.points("p.csv", &points);
        (scene_path, scene, points, points_path)
    }

    /// `points` as a points CSV (which round-trips f32 exactly).
    fn points(&self, name: &str, points: &Points) -> PathBuf {
        let path = self.path(name);
        let mut csv = Vec::new();
        points.write_csv(&mut csv).unwrap();
        std::fs::write(&path, csv).unwrap();
        path
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs `eval` on a scene text; asserts exit code 2, the exact one-line message
/// after the file name, and that no output file appeared.
fn assert_scene_rejected(scene: &str, message: &str) {
    let f = Files::new();
    let scene_path = f.write("scene.json", scene);
    let points = f.write("p.csv", POINTS);
    let out = f.path("out.csv");
    let o = eval(
        &scene_path,
        &points,
        &["--backend", "cpu", "--out", s(&out)],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "scene {scene}\nstderr: {err}");
    assert_eq!(
        err.trim_end(),
        format!("error: {}: {message}", scene_path.display()),
        "scene {scene}"
    );
    assert!(!out.exists(), "an output file was written for a bad scene");
    assert_eq!(
        std::fs::read_dir(f.dir.path()).unwrap().count(),
        2,
        "stray files"
    );
}

const POINT_LIGHT: &str = r#"{"kind":"point","position":[0,0,1]"#;

#[test]
fn unknown_fields_are_rejected_by_name() {
    assert_scene_rejected(
        &format!(r#"{{"lights":[{POINT_LIGHT},"attenuation":{{"quadradic":0.1}}}}]}}"#),
        "lights[0].attenuation.quadradic: unknown field (expected one of: model, constant, linear, quadratic, range, decay)",
    );
    assert_scene_rejected(
        r#"{"camra":[0,0,0]}"#,
        "camra: unknown field (expected one of: preset, model, camera, look_at, fov_deg, ambient, material, specular_model, gamma, exposure, near, lights)",
    );
    assert_scene_rejected(
        r#"{"lights":[{"kind":"directional","direction":[0,0,-1],"attenuation":{}}]}"#,
        "lights[0].attenuation: unknown field (expected one of: kind, color, intensity, direction, position)",
    );
    assert_scene_rejected(
        r#"{"lights":[{"kind":"sun","direction":[0,0,-1]}]}"#,
        r#"lights[0].kind: unknown light kind "sun" (expected "directional", "point" or "spot")"#,
    );
}

#[test]
fn non_finite_numbers_are_rejected() {
    // JSON has no NaN or infinity: a literal is a syntax error at its position.
    assert_scene_rejected(
        r#"{"camera":[0,NaN,0]}"#,
        "line 1 column 14: invalid JSON: expected value",
    );
    // Finite in f64 but infinite once rounded to f32.
    assert_scene_rejected(
        r#"{"lights":[{"kind":"directional","direction":[0,0,-1],"intensity":1e39}]}"#,
        "lights[0].intensity: 1e39 is out of f32 range (magnitude must be <= 3.4028235e38)",
    );
    assert_scene_rejected(
        r#"{"ambient":[0,0,1e400]}"#,
        "line 1 column 21: invalid JSON: number out of range",
    );
}

#[test]
fn negative_colors_intensities_and_coefficients_are_rejected() {
    assert_scene_rejected(
        r#"{"material":{"diffuse":[1,-0.5,1]}}"#,
        "material.diffuse[1]: must be >= 0",
    );
    assert_scene_rejected(r#"{"ambient":[-1,0,0]}"#, "ambient[0]: must be >= 0");
    assert_scene_rejected(
        &format!(r#"{{"lights":[{POINT_LIGHT},"color":[1,1,-1]}}]}}"#),
        "lights[0].color[2]: must be >= 0",
    );
    assert_scene_rejected(
        &format!(r#"{{"lights":[{POINT_LIGHT},"intensity":-2}}]}}"#),
        "lights[0].intensity: must be >= 0",
    );
    assert_scene_rejected(
        &format!(
            r#"{{"lights":[{{"kind":"directional","direction":[0,0,-1]}},{POINT_LIGHT},"attenuation":{{"linear":-0.1}}}}]}}"#
        ),
        "lights[1].attenuation.linear: must be >= 0",
    );
}

#[test]
fn all_zero_attenuation_is_rejected() {
    assert_scene_rejected(
        &format!(
            r#"{{"lights":[{POINT_LIGHT},"attenuation":{{"constant":0,"linear":0,"quadratic":0}}}}]}}"#
        ),
        "lights[0].attenuation: constant, linear and quadratic are all 0 (the light would be infinitely bright)",
    );
}

#[test]
fn zero_length_directions_are_rejected() {
    assert_scene_rejected(
        r#"{"lights":[{"kind":"directional","direction":[0,0,0]}]}"#,
        "lights[0].direction: must not be zero-length",
    );
    assert_scene_rejected(
        r#"{"lights":[{"kind":"directional","position":[0,0,0,0]}]}"#,
        "lights[0].position: must not be zero-length",
    );
    assert_scene_rejected(
        r#"{"lights":[{"kind":"spot","position":[0,0,0],"direction":[0,0,0],"outer_deg":30}]}"#,
        "lights[0].direction: must not be zero-length",
    );
}

#[test]
fn cone_angles_outside_0_to_180_are_rejected() {
    let spot = |extra: &str| {
        format!(
            r#"{{"lights":[{{"kind":"spot","position":[0,0,0],"direction":[0,0,-1],{extra}}}]}}"#
        )
    };
    assert_scene_rejected(
        &spot(r#""outer_deg":181"#),
        "lights[0].outer_deg: must be in [0, 180]",
    );
    assert_scene_rejected(
        &spot(r#""outer_deg":-1"#),
        "lights[0].outer_deg: must be in [0, 180]",
    );
    assert_scene_rejected(
        &spot(r#""outer_deg":30,"inner_deg":200"#),
        "lights[0].inner_deg: must be in [0, 180]",
    );
    assert_scene_rejected(
        &spot(r#""outer_deg":30,"exponent":-1"#),
        "lights[0].exponent: must be >= 0",
    );
}

#[test]
fn gamma_exponent_and_scale_must_be_positive() {
    assert_scene_rejected(r#"{"gamma":{"exponent":0}}"#, "gamma.exponent: must be > 0");
    assert_scene_rejected(
        r#"{"gamma":{"exponent":2.2,"scale":-1}}"#,
        "gamma.scale: must be > 0",
    );
    assert_scene_rejected(
        r#"{"gamma":"linear"}"#,
        r#"gamma: expected {"exponent": g, "scale": A}, "none" or "srgb", found "linear""#,
    );
}

#[test]
fn view_fields_are_checked() {
    assert_scene_rejected(
        r#"{"camera":[1,2,3],"look_at":[1,2,3]}"#,
        "look_at: must differ from camera (the view direction would be undefined)",
    );
    assert_scene_rejected(
        r#"{"fov_deg":0}"#,
        "fov_deg: must be in (0, 180), exclusive",
    );
    assert_scene_rejected(
        r#"{"fov_deg":200}"#,
        "fov_deg: must be in (0, 180), exclusive",
    );
}

#[test]
fn negative_shininess_is_rejected() {
    assert_scene_rejected(
        r#"{"material":{"shininess":-1}}"#,
        "material.shininess: must be >= 0",
    );
}

#[test]
fn a_malformed_points_row_names_its_line() {
    let f = Files::new();
    let scene = f.write("s.json", "{}");
    let points = f.write("p.csv", "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n1,2,three,0,0,1\n");
    let out = f.path("out.csv");
    let o = eval(&scene, &points, &["--backend", "cpu", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o).trim_end(),
        format!(
            "error: {}: line 3: z: `three` is not a number",
            points.display()
        )
    );
    assert!(!out.exists());
}

#[test]
fn a_scene_that_is_not_utf8_is_bad_input_and_a_bom_is_accepted() {
    let f = Files::new();
    let points = f.write("p.csv", POINTS);
    let scene = f.path("latin1.json");
    std::fs::write(&scene, b"{\"camera\": [0, 0, 0], \"x\xe9\": 1}").unwrap();
    let o = eval(&scene, &points, &["--backend", "cpu"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with(&format!("error: {}: not valid UTF-8", scene.display())),
        "{}",
        stderr(&o)
    );
    let bom = f.write("bom.json", "\u{feff}{\"camera\": [0, 0, 1]}");
    let o = eval(&bom, &points, &["--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_missing_file_is_a_clear_error() {
    let f = Files::new();
    let points = f.write("p.csv", POINTS);
    let missing = f.path("nope.json");
    let o = eval(&missing, &points, &[]);
    // A file the user named that cannot be read is bad input.
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.starts_with(&format!("error: {}: ", missing.display())),
        "{err}"
    );
    // The system's reason, once (not again from the error's chain).
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

/// Parses an `r,g,b` CSV.
fn read_colors(text: &str) -> Vec<[f64; 3]> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("r,g,b"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

const SCENE: &str = r#"{"camera":[0,0,5],"ambient":[0.05,0.05,0.05],
  "material":{"diffuse":[0.8,0.8,0.8],"specular":[1,1,1],"shininess":32},
  "lights":[{"kind":"directional","direction":[0,-1,-1]},
            {"kind":"point","position":[1,2,3],"attenuation":{"constant":1,"linear":0.1,"quadratic":0.01}},
            {"kind":"spot","position":[0,4,0],"direction":[0,-1,0],"outer_deg":30,"inner_deg":25}]}"#;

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

/// An environment where wgpu finds no adapter: Linux has no Metal backend.
fn no_adapter(cmd: &mut Command) -> &mut Command {
    cmd.env("WGPU_BACKEND", "metal")
        .env_remove("WGPU_ADAPTER_NAME")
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

#[test]
fn render_writes_pngs_of_the_requested_size_and_a_zero_self_error_map() {
    let f = Files::new();
    let scene = f.write("s.json", SCENE);
    let out = f.path("img.png");
    let map = f.path("err.png");
    let o = lightbench(&[
        "render",
        "--scene",
        s(&scene),
        "--width",
        "64",
        "--height",
        "40",
        "--out",
        s(&out),
        "--backend",
        "reference",
        "--error-map",
        s(&map),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let parsed = Scene::from_json(SCENE, "s.json").unwrap();
    let picture = picture::decode(&out);
    assert_eq!((picture.width, picture.height), (64, 40));
    assert!(
        picture.rgb.iter().any(|c| *c != [0, 0, 0]),
        "the image is all black"
    );
    // The reference's own picture: every code exact.
    assert_eq!(picture::assert_view_of("reference", &picture, &parsed), 1.0);
    // The reference against itself: every surface texel has zero error.
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("min 0.000e0, max 0.000e0 (all zero)"),
        "{stdout}"
    );
    let (mw, mh, heat) = lightbench::report::image::read_png(&map).unwrap();
    assert_eq!(mw, 64);
    assert!(mh > 40, "the legend strip is below the map");
    let background = [48, 48, 48];
    assert!(heat[..64 * 40]
        .iter()
        .all(|c| *c == [0, 0, 0] || *c == background));
    // cpu and gpu renders decode too, at their own size.
    let mut backends = vec!["cpu"];
    if crate::common::gpu("render_writes_pngs").is_some() {
        backends.push("gpu");
    }
    for backend in backends {
        let out = f.path(&format!("{backend}.png"));
        let o = lightbench(&[
            "render",
            "--scene",
            s(&scene),
            "--width",
            "33",
            "--height",
            "17",
            "--out",
            s(&out),
            "--backend",
            backend,
            "--workgroup",
            "16",
        ]);
        assert!(o.status.success(), "{backend}: {}", stderr(&o));
        let picture = picture::decode(&out);
        assert_eq!((picture.width, picture.height), (33, 17), "{backend}");
        let exact = picture::assert_view_of(backend, &picture, &parsed);
        assert!(exact > 0.9, "{backend}: only {exact} of the codes exact");
    }
}

#[test]
fn render_rejects_bad_sizes_and_unwritable_paths_without_writing() {
    let f = Files::new();
    let scene = f.write("s.json", SCENE);
    let out = f.path("img.png");
    let run = |extra: &[&str]| {
        let mut args = vec!["render", "--scene", s(&scene), "--backend", "cpu"];
        args.extend_from_slice(extra);
        lightbench(&args)
    };
    let o = run(&["--width", "0", "--out", s(&out)]);
    assert_bad_input(&o, "--width");
    let o = run(&["--width", "65536", "--height", "65536", "--out", s(&out)]);
    assert_bad_input(&o, "image size 65536x65536 is too large");
    let missing = f.path("no/such/dir/img.png");
    let o = run(&["--out", s(&missing)]);
    assert_bad_input(&o, "does not exist");
    let o = run(&["--out", s(&out), "--error-map", s(f.dir.path())]);
    assert_bad_input(&o, "is a directory");
    let o = run(&["--out", s(&out), "--workgroup", "12"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists(), "no output for a rejected command");
    assert_eq!(
        std::fs::read_dir(f.dir.path()).unwrap().count(),
        1,
        "stray files"
    );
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

/// `lightbench validate` on the cpu backend with the precise specialized kernel (the
/// full matrix runs in tests/suite/numerics.rs).
fn validate(extra: &[&str]) -> Output {
    let mut args = vec![
        "validate",
        "--backend",
        "cpu",
        "--numerics",
        "precise",
        "--kernel",
        "specialized",
    ];
    args.extend_from_slice(extra);
    lightbench(&args)
}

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

/// A device option of `bench`: clap refuses `refused` (exit 2, naming the
/// option), and each (value, shown) runs a small gpu bench whose device line
/// contains `shown` and whose timed kernel's colors pass bench's own check
/// against their bounds.
fn device_option_is_chosen_and_reported(option: &str, refused: &str, cases: &[(&str, String)]) {
    let o = lightbench(&["bench", option, refused, "--backend", "cpu"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains(option), "{}", stderr(&o));
    if crate::common::gpu(&format!("bench {option}")).is_none() {
        return;
    }
    for (value, shown) in cases {
        let o = lightbench(&[
            "bench",
            "--vertices",
            "4099",
            "--runs",
            "1",
            "--backend",
            "gpu",
            option,
            value,
        ]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{out}\n{}", stderr(&o));
        assert!(out.contains(shown.as_str()), "{option} {value}: {out}");
        assert!(out.contains("within their derived bounds"), "{out}");
    }
}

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

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

#[test]
fn compare_reports_every_pair_and_renders_each_preset() {
    let f = Files::new();
    let json = f.path("cmp.json");
    let dir = f.path("images");
    let o = lightbench(&[
        "compare",
        "--scene",
        s(&repo("scenes/engines.json")),
        "--presets",
        "lecture,gltf,filament,opengl",
        "--json",
        s(&json),
        "--render",
        s(&dir),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let pairs = report["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 6, "4 presets, 6 pairs");
    for p in pairs {
        let (max, mean) = (
            p["displayed_max"].as_f64().unwrap(),
            p["displayed_mean"].as_f64().unwrap(),
        );
        assert!(mean <= max && max <= 1.0, "{p}");
        assert!(out.contains(&format!(
            "{:<12} {:<12}",
            p["a"].as_str().unwrap(),
            p["b"].as_str().unwrap()
        )));
    }
    // glTF (1/d² with the range window) and Filament (the same window squared,
    // 1/max(d², 1e-4)) differ in linear light only through the window's power, so
    // far less than the lecture's polynomial does from either.
    let linear = |a: &str, b: &str| {
        pairs.iter().find(|p| p["a"] == a && p["b"] == b).unwrap()["linear_max"]
            .as_f64()
            .unwrap()
    };
    assert!(linear("gltf", "filament") < linear("lecture", "gltf"));
    for name in ["lecture", "gltf", "filament", "opengl"] {
        // The engines' scene under each preset, rendered by the reference.
        let preset = lightbench::scene::Preset::parse(name).unwrap();
        let scene =
            Scene::from_file_with_preset(&repo("scenes/engines.json"), Some(preset)).unwrap();
        let picture = picture::decode(&dir.join(format!("{name}.png")));
        assert_eq!((picture.width, picture.height), (640, 360), "{name}");
        assert_eq!(
            picture::assert_view_of(name, &picture, &scene),
            1.0,
            "{name}"
        );
    }
    // A preset that does not exist, and a scene the opengl preset cannot read.
    let o = lightbench(&[
        "compare",
        "--scene",
        s(&repo("scenes/engines.json")),
        "--presets",
        "unreal",
    ]);
    assert_bad_input(&o, "unknown preset \"unreal\"");
    let wide = f.write(
        "wide.json",
        r#"{"lights":[{"kind":"spot","position":[0,0,1],"direction":[0,0,-1],"outer_deg":120}]}"#,
    );
    let o = lightbench(&[
        "compare",
        "--scene",
        s(&wide),
        "--presets",
        "lecture,opengl",
    ]);
    assert_bad_input(
        &o,
        "lights[0].outer_deg: the opengl preset allows [0, 90] or 180",
    );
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

/// The covered texels of `g` as points, and their indices.
fn covered(g: &lightbench::input::gbuffer::GBuffer) -> (Points, Vec<usize>) {
    let mut points = Points::with_capacity(g.positions.len());
    let mut index = Vec::new();
    for (t, (p, n)) in g.positions.iter().zip(&g.normals).enumerate() {
        if p[3] != 0.0 {
            points.push([p[0], p[1], p[2]], [n[0], n[1], n[2]]);
            index.push(t);
        }
    }
    (points, index)
}

/// The `## ` sections of docs/schema.md whose heading starts with one of
/// `sections`: their fields (the first column's path), `<backend>` as written.
fn documented(sections: &[&str]) -> std::collections::BTreeSet<String> {
    let doc = std::fs::read_to_string(repo("docs/schema.md")).unwrap();
    let mut out = std::collections::BTreeSet::new();
    let mut on = false;
    for line in doc.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            on = sections.iter().any(|s| h.starts_with(s));
            continue;
        }
        if !on {
            continue;
        }
        if let Some(rest) = line.strip_prefix("| `") {
            let field = rest.split('`').next().unwrap();
            out.insert(field.to_string());
        }
    }
    assert!(!out.is_empty(), "no fields documented for {sections:?}");
    out
}

/// Every leaf path of `v`: `.` between fields, `[]` into arrays that hold
/// objects or arrays (an array of numbers is one leaf), a null as its own leaf,
/// and the backends' keys of `profiles` as `<backend>`.
fn written(v: &serde_json::Value, path: &str, out: &mut std::collections::BTreeSet<String>) {
    use serde_json::Value;
    match v {
        Value::Object(m) if !m.is_empty() => {
            for (k, x) in m {
                let key = if path == "profiles" {
                    "<backend>"
                } else {
                    k.as_str()
                };
                let p = if path.is_empty() {
                    key.to_string()
                } else {
                    format!("{path}.{key}")
                };
                written(x, &p, out);
            }
        }
        Value::Array(a) if a.iter().any(|x| x.is_object() || x.is_array()) => {
            for x in a {
                written(x, &format!("{path}[]"), out);
            }
        }
        _ => {
            out.insert(path.to_string());
        }
    }
}

/// A written path is documented when a documented path equals it or leads to
/// it (a documented leaf covers what is under it), and a documented path is
/// written when a written path equals it, lies under it, or is a null above it.
fn assert_schema(what: &str, v: &serde_json::Value, sections: &[&str], complete: bool) {
    let docs = documented(sections);
    let mut paths = std::collections::BTreeSet::new();
    written(v, "", &mut paths);
    let under = |a: &str, b: &str| {
        a == b || a.starts_with(&format!("{b}.")) || a.starts_with(&format!("{b}["))
    };
    let undocumented: Vec<&String> = paths
        .iter()
        .filter(|p| !docs.iter().any(|d| under(p, d) || under(d, p)))
        .collect();
    assert!(
        undocumented.is_empty(),
        "{what}: fields missing from docs/schema.md: {undocumented:?}"
    );
    if complete {
        let unwritten: Vec<&String> = docs
            .iter()
            .filter(|d| !paths.iter().any(|p| under(p, d) || under(d, p)))
            .collect();
        assert!(
            unwritten.is_empty(),
            "{what}: documented in docs/schema.md but not written: {unwritten:?}"
        );
    }
    assert_eq!(v["schema_version"], 1, "{what}");
    assert_eq!(v["tool_version"], env!("CARGO_PKG_VERSION"), "{what}");
    let date = v["date"]
        .as_str()
        .unwrap_or_else(|| panic!("{what}: no date"));
    assert!(
        date.len() == 20 && date.ends_with('Z') && date.as_bytes()[10] == b'T',
        "{what}: date {date}"
    );
}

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
    let lines: Vec<&str> = listed.lines().collect();
    assert!(!lines.is_empty(), "{listed}");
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

/// SIGPIPE's number on Linux and the BSDs.
fn libc_sigpipe() -> i32 {
    13
}
