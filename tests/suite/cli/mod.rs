//! The `lightbench` command as a user runs it, one module per command, and the
//! helpers they share.

mod adapters;
mod bench;
mod compare;
mod diff;
mod eval;
mod input;
mod kernels;
mod main_job;
mod reliability;
mod render;
mod sweep;
mod validate;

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

/// An environment where wgpu finds no adapter: Linux has no Metal backend.
fn no_adapter(cmd: &mut Command) -> &mut Command {
    cmd.env("WGPU_BACKEND", "metal")
        .env_remove("WGPU_ADAPTER_NAME")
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

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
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

/// SIGPIPE's number on Linux and the BSDs.
fn libc_sigpipe() -> i32 {
    13
}
