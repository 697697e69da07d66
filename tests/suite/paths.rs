//! Every repository path named in the sources, shaders, tests, scripts and docs
//! exists: a token such as `src/eval/cpu/lighting.rs` or `shaders/unrolled_8`
//! (a stem naming a family of files) must name something in the checkout. The
//! Markdown link checker (`docs.rs`) covers links only; this covers prose and
//! comments. Other projects' paths (`filament/src/Exposure.cpp`) are not ours:
//! a token counts only where it starts a path, and string literals in tests are
//! fixtures, not references.

use std::path::{Path, PathBuf};

/// The folders whose names start a repository path.
const TOP: [&str; 7] = [
    "src/",
    "shaders/",
    "tests/",
    "docs/",
    "scripts/",
    "benches/",
    "examples/",
];

/// Where paths are named: these folders' text files, and the README.
const SCANNED: [&str; 8] = [
    "src",
    "shaders",
    "tests",
    "benches",
    "scripts",
    "docs",
    "examples",
    "README.md",
];

fn path_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '/' | '-')
}

/// The repository paths a line names, with `:line` suffixes and trailing
/// punctuation removed. `in_fixture` says whether a byte offset of the line lies
/// inside a string literal that should not count.
fn paths_in_line(line: &str, in_fixture: impl Fn(usize) -> bool) -> Vec<String> {
    let mut out = Vec::new();
    for top in TOP {
        for (i, _) in line.match_indices(top) {
            let starts = i == 0 || !path_char(line[..i].chars().next_back().unwrap());
            if !starts || in_fixture(i) {
                continue;
            }
            let len = line[i..].find(|c| !path_char(c)).unwrap_or(line.len() - i);
            let token = line[i..i + len].trim_end_matches(['.', ',', '-']);
            out.push(token.to_string());
        }
    }
    out
}

/// Whether byte `at` of a line of Rust lies inside a `"…"` literal: an odd
/// number of unescaped quotes before it.
fn inside_string(line: &str, at: usize) -> bool {
    let mut quotes = 0;
    let mut escaped = false;
    for c in line[..at].chars() {
        match c {
            '\\' if !escaped => escaped = true,
            '"' if !escaped => quotes += 1,
            _ => escaped = false,
        }
        if c != '\\' {
            escaped = false;
        }
    }
    quotes % 2 == 1
}

/// A token names something: a file or folder, or the stem of files in an
/// existing folder (`shaders/unrolled_` for unrolled_8/16/32.wgsl).
fn exists(root: &Path, token: &str) -> bool {
    let path = root.join(token);
    if path.exists() {
        return true;
    }
    let (Some(dir), Some(stem)) = (path.parent(), path.file_name()) else {
        return false;
    };
    let stem = stem.to_string_lossy();
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries
            .filter_map(|e| e.ok())
            .any(|e| e.file_name().to_string_lossy().starts_with(&*stem))
    })
}

fn text_files(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_file() {
        out.push(path.to_path_buf());
        return;
    }
    for entry in std::fs::read_dir(path).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            text_files(&path, out);
        } else if !path
            .extension()
            .is_some_and(|e| e == "png" || e == "svg" || e == "bin")
        {
            out.push(path);
        }
    }
}

/// `file:line: token` for every path a text names that does not exist.
fn missing_paths(root: &Path, file: &str, text: &str) -> Vec<String> {
    let fixtures_count = file.starts_with("tests/") && file.ends_with(".rs");
    let mut missing = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let fixture = |at| fixtures_count && inside_string(line, at);
        for token in paths_in_line(line, fixture) {
            if !exists(root, &token) {
                missing.push(format!("{file}:{}: {token}", n + 1));
            }
        }
    }
    missing
}

#[test]
fn every_repository_path_named_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for scanned in SCANNED {
        text_files(&root.join(scanned), &mut files);
    }
    let mut missing = Vec::new();
    let mut checked = 0;
    for file in &files {
        let Ok(text) = std::fs::read_to_string(file) else {
            continue;
        };
        let rel = file
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .into_owned();
        checked += text
            .lines()
            .map(|l| paths_in_line(l, |_| false).len())
            .sum::<usize>();
        missing.extend(missing_paths(root, &rel, &text));
    }
    // The scan must have found the many paths the docs and comments name; a
    // broken tokenizer would find none and pass.
    assert!(checked > 300, "only {checked} paths found");
    assert!(missing.is_empty(), "paths that do not exist: {missing:#?}");
}

#[test]
fn the_path_check_catches_a_planted_path_and_spares_what_is_not_ours() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let planted = "// mirrored in src/cpu.rs, checked by tests/shaders.rs:12.";
    assert_eq!(
        missing_paths(root, "shaders/x.wgsl", planted),
        [
            "shaders/x.wgsl:1: src/cpu.rs",
            "shaders/x.wgsl:1: tests/shaders.rs"
        ]
    );
    let fine = "see src/eval/cpu/lighting.rs:40, shaders/unrolled_8 and filament/src/Exposure.cpp";
    assert!(missing_paths(root, "docs/x.md", fine).is_empty());
    // A string literal in a test is a fixture; the same text in a comment is not.
    let fixture = "let link = \"docs/a.md\"; // docs/a.md";
    assert_eq!(
        missing_paths(root, "tests/suite/x.rs", fixture),
        ["tests/suite/x.rs:1: docs/a.md"]
    );
}
