//! The layering of docs/architecture.md, checked on the sources: no module
//! imports one from a later layer, and no two modules import each other.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's layers in order (docs/architecture.md).
const LAYERS: [&str; 10] = [
    "error", "scene", "input", "kernel", "numerics", "cull", "gpu", "eval", "study", "report",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every library module (`kernel::pack`) and its source without unit tests or comments.
fn modules() -> BTreeMap<String, String> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut mods = BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(&src).unwrap().with_extension("");
        let mut parts: Vec<String> = rel
            .iter()
            .map(|p| p.to_string_lossy().into_owned())
            .collect();
        if parts.last().is_some_and(|p| p == "mod") {
            parts.pop();
        }
        if parts == ["lib"] || parts == ["main"] || parts[0] == "cli" {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        let code: String = code
            .lines()
            .map(|l| l.split("//").next().unwrap())
            .collect::<Vec<_>>()
            .join("\n");
        mods.insert(parts.join("::"), code);
    }
    mods
}

/// The longest known module a `crate::a::b::c` path names.
fn resolve(path: &str, mods: &BTreeMap<String, String>) -> Option<String> {
    let parts: Vec<&str> = path.split("::").collect();
    (1..=parts.len())
        .rev()
        .map(|k| parts[..k].join("::"))
        .find(|m| mods.contains_key(m))
}

/// Module → the modules it uses (a parent declaring and re-exporting its own
/// children is ownership, not use).
fn dependencies(mods: &BTreeMap<String, String>) -> BTreeMap<String, BTreeSet<String>> {
    let mut deps = BTreeMap::new();
    for (m, code) in mods {
        let mut used = BTreeSet::new();
        let bytes = code.as_bytes();
        for (i, _) in code.match_indices("crate::") {
            let rest = &code[i + 7..];
            let end = rest
                .find(|c: char| {
                    !(c.is_ascii_lowercase() || c == '_' || c == ':' || c.is_ascii_digit())
                })
                .unwrap_or(rest.len());
            let preceded = i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
            if let (false, Some(d)) = (preceded, resolve(rest[..end].trim_end_matches(':'), mods)) {
                used.insert(d);
            }
        }
        for (i, _) in code.match_indices("super::") {
            let rest = &code[i + 7..];
            let end = rest
                .find(|c: char| !(c.is_ascii_lowercase() || c == '_'))
                .unwrap_or(rest.len());
            let parent = m.rsplit_once("::").map_or("", |(p, _)| p);
            let sibling = format!("{parent}::{}", &rest[..end]);
            used.insert(if mods.contains_key(&sibling) {
                sibling
            } else {
                parent.to_string()
            });
        }
        used.retain(|d| d != m && !d.starts_with(&format!("{m}::")) && !d.is_empty());
        deps.insert(m.clone(), used);
    }
    deps
}

fn layer(module: &str) -> usize {
    let top = module.split("::").next().unwrap();
    LAYERS
        .iter()
        .position(|l| *l == top)
        .unwrap_or_else(|| panic!("{module}: top-level module not in docs/architecture.md"))
}

#[test]
fn every_module_uses_only_earlier_layers() {
    let mods = modules();
    assert!(mods.len() > 40, "found only {} modules", mods.len());
    let mut wrong = Vec::new();
    for (m, used) in dependencies(&mods) {
        for d in used {
            if layer(&d) > layer(&m) {
                wrong.push(format!("{m} -> {d}"));
            }
        }
    }
    assert!(wrong.is_empty(), "imports from a later layer: {wrong:#?}");
}

#[test]
fn no_modules_import_each_other() {
    let deps = dependencies(&modules());
    // Depth-first search for a back edge.
    fn visit(
        m: &str,
        deps: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        match state.get(m) {
            Some(2) => return None,
            Some(1) => {
                let start = path.iter().position(|p| p == m).unwrap();
                return Some(path[start..].to_vec());
            }
            _ => {}
        }
        state.insert(m.to_string(), 1);
        path.push(m.to_string());
        for d in deps.get(m).into_iter().flatten() {
            if let Some(cycle) = visit(d, deps, state, path) {
                return Some(cycle);
            }
        }
        path.pop();
        state.insert(m.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in deps.keys() {
        let cycle = visit(m, &deps, &mut state, &mut Vec::new());
        assert!(cycle.is_none(), "import cycle: {:?}", cycle.unwrap());
    }
}

#[test]
fn the_checker_sees_a_planted_cycle_and_an_upward_import() {
    // The checker itself: two modules that use each other, one that reaches up.
    let mut mods = BTreeMap::new();
    mods.insert("scene".to_string(), "use crate::eval::x;".to_string());
    mods.insert("eval".to_string(), "use crate::scene::Scene;".to_string());
    let deps = dependencies(&mods);
    assert!(deps["scene"].contains("eval") && deps["eval"].contains("scene"));
    assert!(layer("eval") > layer("scene"));
}

/// The non-test code of every library file under `dir` (relative to src/),
/// comments removed, by path.
fn code_under(dir: &str) -> BTreeMap<String, String> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    let start = src.join(dir);
    if start.is_file() {
        files.push(start);
    } else {
        rust_files(&start, &mut files);
    }
    files
        .into_iter()
        .map(|f| {
            let text = std::fs::read_to_string(&f).unwrap();
            let code: String = text
                .split("#[cfg(test)]")
                .next()
                .unwrap()
                .lines()
                .map(|l| l.split("//").next().unwrap())
                .collect::<Vec<_>>()
                .join("\n");
            (f.strip_prefix(&src).unwrap().display().to_string(), code)
        })
        .collect()
}

/// `file: word` for every word of `words` that the code names.
fn naming(code: &BTreeMap<String, String>, words: &[&str]) -> Vec<String> {
    let mut found = Vec::new();
    for (file, text) in code {
        for w in words {
            if text.contains(w) {
                found.push(format!("{file}: {w}"));
            }
        }
    }
    found
}

/// What writes a file, creates a folder or prints: none of it belongs in `study`.
const WRITES: [&str; 9] = [
    "fs::write",
    "File::create",
    "OpenOptions",
    "create_dir",
    "fs::rename",
    "println!",
    "eprintln!",
    "print!(",
    "stdout()",
];

#[test]
fn study_returns_data_and_writes_nothing() {
    let study = code_under("study");
    assert!(study.len() > 10, "found only {} study files", study.len());
    let writes = naming(&study, &WRITES);
    assert!(writes.is_empty(), "study writes or prints: {writes:#?}");
    // The checker sees a planted write.
    let planted = BTreeMap::from([("study/x.rs".to_string(), "std::fs::write(p, b)".to_string())]);
    assert_eq!(naming(&planted, &WRITES), ["study/x.rs: fs::write"]);
}

#[test]
fn anyhow_only_in_the_binary() {
    let library: BTreeMap<String, String> = code_under("")
        .into_iter()
        .filter(|(f, _)| !f.starts_with("cli/") && f != "main.rs")
        .collect();
    assert!(library.len() > 40);
    let anyhow = naming(&library, &["anyhow"]);
    assert!(anyhow.is_empty(), "anyhow in the library: {anyhow:#?}");
    assert!(
        !naming(&code_under("cli"), &["anyhow"]).is_empty(),
        "the binary's use of anyhow is what this test tells apart"
    );
}

#[test]
fn wgsl_lives_once_in_shaders() {
    // Only the assembly module includes shader files, and only from shaders/;
    // no Rust file spells out WGSL of its own.
    let all = code_under("");
    let mut wrong = Vec::new();
    for (file, code) in &all {
        for (i, _) in code.match_indices("include_str!(") {
            let arg = &code[i..code[i..].find(')').map_or(code.len(), |j| i + j)];
            let shader = arg.contains(".wgsl") || arg.contains("shaders/");
            if shader && (file != "kernel/wgsl.rs" || !arg.contains("../../shaders/")) {
                wrong.push(format!("{file}: {arg}"));
            }
        }
    }
    wrong.extend(naming(
        &all,
        &[
            "@compute",
            "@group(",
            "@workgroup_size",
            "var<storage",
            "var<uniform",
        ],
    ));
    assert!(wrong.is_empty(), "WGSL outside shaders/: {wrong:#?}");
}

#[test]
fn every_f32_evaluator_reads_packed_scene() {
    // The cpu mirror, cpu-simd and the gpu jobs see lights only as packed
    // (kernel::pack::PackedScene, LightData): never the scene's own light types,
    // which only the f64 reference and the packing read.
    let mut evaluators = code_under("eval/cpu");
    evaluators.extend(code_under("eval/cpu_simd.rs"));
    evaluators.extend(code_under("eval/lanes.rs"));
    evaluators.extend(code_under("gpu"));
    assert!(evaluators.len() > 15);
    let scene_lights = [
        "LightSource",
        "SpotCone",
        "scene::Light",
        "scene::Attenuation",
    ];
    let mut wrong = naming(&evaluators, &scene_lights);
    for (file, code) in &evaluators {
        for name in scene_imports(code) {
            if ["Light", "Attenuation"].contains(&name.as_str()) {
                wrong.push(format!("{file}: use crate::scene::{name}"));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "an f32 evaluator reads the scene's lights: {wrong:#?}"
    );
    let packed = naming(&evaluators, &["PackedScene"]);
    assert!(
        packed.len() >= 5,
        "the evaluators name PackedScene in {packed:?}"
    );
    // The reference is what reads them, which is what this check tells apart.
    assert!(!naming(&code_under("eval/reference.rs"), &["LightSource"]).is_empty());
}

/// The names a file imports from `crate::scene`, grouped or not.
fn scene_imports(code: &str) -> Vec<String> {
    let mut names = Vec::new();
    for (i, _) in code.match_indices("use crate::scene::") {
        let rest = &code[i + "use crate::scene::".len()..];
        let stmt = &rest[..rest.find(';').unwrap_or(rest.len())];
        for part in stmt.split([',', '{', '}']) {
            let name = part.trim().rsplit("::").next().unwrap_or("").trim();
            if !name.is_empty() {
                names.push(name.to_string());
            }
        }
    }
    names
}

#[test]
fn the_import_reader_sees_grouped_scene_imports() {
    let code = "use crate::scene::{Light, SpecularModel};\nuse crate::scene::cone::Edge;";
    assert_eq!(scene_imports(code), ["Light", "SpecularModel", "Edge"]);
}

/// `(name, lines)` of every function in a source text, from its `fn` line to its
/// closing brace (braces in strings and comments are rare enough in this code
/// base that a line-level count suffices; a declaration without a body is none).
fn function_lengths(text: &str) -> Vec<(String, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let code = line.split("//").next().unwrap();
        let Some(at) = code.find("fn ") else { continue };
        let before = code[..at].trim();
        let words_ok = before.split_whitespace().all(|w| {
            [
                "pub",
                "pub(crate)",
                "pub(super)",
                "const",
                "unsafe",
                "async",
            ]
            .contains(&w)
        });
        if !words_ok {
            continue;
        }
        let name: String = code[at + 3..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut opened) = (0i32, false);
        for (j, l) in lines.iter().enumerate().skip(i) {
            let l = l.split("//").next().unwrap();
            if !opened && l.trim_end().ends_with(';') && !l.contains('{') {
                break;
            }
            for c in l.chars() {
                match c {
                    '{' => (depth, opened) = (depth + 1, true),
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if opened && depth == 0 {
                out.push((name.clone(), j - i + 1));
                break;
            }
        }
    }
    out
}

#[test]
fn no_function_in_src_exceeds_100_lines() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut long = Vec::new();
    let mut counted = 0;
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        for (name, n) in function_lengths(&text) {
            counted += 1;
            if n > 100 {
                long.push(format!("{}: fn {name}, {n} lines", f.display()));
            }
        }
    }
    assert!(counted > 1000, "found only {counted} functions");
    assert!(long.is_empty(), "split these into steps: {long:#?}");
    // The counter itself, on a planted function.
    let planted = format!("pub fn f() {{\n{}}}\nfn g();\n", "    x();\n".repeat(101));
    assert_eq!(function_lengths(&planted), [("f".to_string(), 103)]);
}
