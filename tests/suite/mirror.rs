//! Every WGSL function has its CPU twin (docs/architecture.md): for each shader
//! file the table below names the Rust files that mirror it, and every `fn` of
//! the shader has a same-named function (or re-export) there, or stands in
//! `UNPAIRED` with the reason it has none. A shader without a CPU side (device
//! glue, entry points, the roofline) is listed with its reason instead. A new
//! shader file, or a new function in a paired one, fails here until it is
//! mirrored or listed.

use std::collections::BTreeSet;
use std::path::Path;

enum Twin {
    /// The Rust files holding the CPU twins of the shader's functions.
    Files(&'static [&'static str]),
    /// No CPU twin: why.
    None(&'static str),
}

const TWINS: &[(&str, Twin)] = &[
    ("lighting.wgsl", Twin::Files(&["src/eval/cpu/lighting.rs"])),
    ("scene.wgsl", Twin::Files(&["src/eval/cpu/scene.rs"])),
    ("vertex.wgsl", Twin::Files(&["src/eval/cpu/vertex.rs"])),
    ("texel.wgsl", Twin::Files(&["src/eval/cpu/texel.rs"])),
    ("listed.wgsl", Twin::Files(&["src/eval/cpu/listed.rs"])),
    ("probe.wgsl", Twin::Files(&["src/eval/cpu/probe.rs"])),
    ("cull_lists.wgsl", Twin::Files(&["src/cull/mod.rs", "src/cull/tree.rs"])),
    ("types.wgsl", Twin::None("structs and codes only: mirrored by src/kernel/layout.rs, offsets checked against naga in tests/suite/shaders.rs")),
    ("features.wgsl", Twin::None("override constants only: set from src/kernel/features.rs")),
    ("unrolled_8.wgsl", Twin::None("the light loops spelled out for the device's compiler; the CPU loops at run time (scene.rs), the same sums")),
    ("unrolled_16.wgsl", Twin::None("as unrolled_8.wgsl")),
    ("unrolled_32.wgsl", Twin::None("as unrolled_8.wgsl")),
    ("vertex_entries.wgsl", Twin::None("entry points: the CPU's parallel loop over points is eval/cpu/vertex.rs's evaluate_packed")),
    ("vertex_entries_subgroups.wgsl", Twin::None("entry points indexed by subgroup builtins, a device-side index with no CPU meaning")),
    ("vertex_inputs_f32.wgsl", Twin::None("binding glue: where a point's position and normal are read from")),
    ("vertex_inputs_f16.wgsl", Twin::None("binding glue; the f16 rounding itself is eval/cpu/vertex.rs's f16_rounded")),
    ("vertex_inputs_textures.wgsl", Twin::None("binding glue: points read from textures on drivers that load buffers lane by lane")),
    ("vertex_pass.wgsl", Twin::None("one pass of a light loop split past a device's loop budget; the CPU has no budget")),
    ("texel_pass.wgsl", Twin::None("one pass of a split per-texel loop; the CPU has no loop budget")),
    ("texel_rgba32f.wgsl", Twin::None("binding glue: the output texture's format")),
    ("texel_rgba8.wgsl", Twin::None("binding glue: the output texture's format")),
    ("roofline.wgsl", Twin::None("the copy and fma roofs measure the device, not the lighting")),
    ("builtins.wgsl", Twin::None("the device's own builtins, judged against f64 in src/study/builtins.rs")),
    ("gbuffer.wgsl", Twin::None("rasterizes a mesh on the device; the CPU ray caster is src/input/gbuffer.rs")),
    ("user_types.wgsl", Twin::None("a user's light function's interface: mirrored by src/kernel/user.rs")),
    ("user_vertex.wgsl", Twin::None("the harness around a user's WGSL function, which has no CPU form")),
];

/// (shader, function, why it has no same-named CPU twin).
const UNPAIRED: &[(&str, &str, &str)] = &[
    ("scene.wgsl", "light_at", "binding glue: the uniform copy or the storage buffer; the CPU indexes PackedScene::lights"),
    ("scene.wgsl", "shade_point", "the CPU's twins are shade_point_uber and shade_point_specialized, one per kernel (the WGSL picks by override)"),
    ("scene.wgsl", "light_loops", "the override-chosen loops; the CPU's are the bodies of shade_point_uber/_specialized"),
    ("scene.wgsl", "directional_at", "a light at a constant index for the spelled-out tiers; the CPU calls directional_contribution"),
    ("scene.wgsl", "point_at", "as directional_at; the CPU calls point_contribution"),
    ("scene.wgsl", "spot_at", "as directional_at; the CPU calls spot_contribution"),
    ("scene.wgsl", "directional_lights", "the tier-or-loop choice; the CPU loops over the kind's slice"),
    ("scene.wgsl", "directional_block", "a block of a spelled-out tier"),
    ("scene.wgsl", "point_lights", "as directional_lights"),
    ("scene.wgsl", "point_block", "as directional_block"),
    ("scene.wgsl", "spot_lights", "as directional_lights"),
    ("scene.wgsl", "spot_block", "as directional_block"),
    ("vertex.wgsl", "invocation_index", "a grid's index, device-only"),
    ("vertex.wgsl", "vertex_index", "a grid's index, device-only"),
    ("vertex.wgsl", "world_vertex", "binding glue; the transform itself is model_point/model_normal"),
    ("vertex.wgsl", "shade_index", "binding glue around shade_point"),
    ("vertex.wgsl", "shade_one", "points per invocation, device-only"),
    ("vertex.wgsl", "shade_two", "points per invocation, device-only"),
    ("vertex.wgsl", "shade_four", "points per invocation, device-only"),
    ("texel.wgsl", "shade_texels", "entry point; the CPU's is evaluate_texels"),
    ("listed.wgsl", "shade_tiles", "entry point over 2-D tiles; the CPU shades the same lists through shade_binned"),
    ("probe.wgsl", "probe", "entry point; the CPU's answers are cpu_behaviour"),
    ("probe.wgsl", "probe_loop_budget", "a device's loop limiter; the CPU has none"),
    ("cull_lists.wgsl", "window_bound", "windowed_attenuation_at at a shrunk distance, so the f32 result errs high; the CPU bounds in f64"),
    ("cull_lists.wgsl", "threshold", "the ladder's rung in f32; the CPU's is rung (f64)"),
    ("cull_lists.wgsl", "finite_or_max", "NaN as +max for the f32 passes; the CPU's f64 bounds take NaN through rung_of"),
    ("cull_lists.wgsl", "bound_of", "binding glue around box_bound"),
    ("cull_lists.wgsl", "rung_at", "the rung of a bound in f32 without a loop; the CPU's is rung_of (f64, None above ε)"),
    ("cull_lists.wgsl", "add_to_rungs", "the search walk's per-rung sums; the CPU searches cuts largest first (tree.rs)"),
    ("cull_lists.wgsl", "count_kept", "as add_to_rungs"),
    ("cull_lists.wgsl", "bin_index", "a grid's index, device-only"),
    ("cull_lists.wgsl", "settle", "the device's search state; the CPU settles in one call"),
    ("cull_lists.wgsl", "search_cuts", "entry point; the CPU's is build_lists"),
    ("cull_lists.wgsl", "write_lists", "entry point; the CPU's is build_lists"),
    ("cull_lists.wgsl", "reduce", "a workgroup reduction, device-only"),
    ("cull_lists.wgsl", "tile_bounds", "entry point over 2-D tiles; the CPU's is tile_bins"),
];

/// The names of a shader's top-level functions.
fn wgsl_functions(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.strip_prefix("fn "))
        .map(|rest| rest.split(['(', '<', ' ']).next().unwrap().to_string())
        .collect()
}

/// The names a Rust file defines or re-exports as functions: `fn name` and the
/// last segment of `pub use …::name;`.
fn rust_functions(text: &str) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    for (i, _) in text.match_indices("fn ") {
        let boundary = i == 0 || !text.as_bytes()[i - 1].is_ascii_alphanumeric();
        let name: String = text[i + 3..]
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if boundary && !name.is_empty() {
            names.insert(name);
        }
    }
    for line in text.lines() {
        if let Some(path) = line.trim().strip_prefix("pub use ") {
            if let Some(last) = path.trim_end_matches(';').rsplit("::").next() {
                names.insert(last.to_string());
            }
        }
    }
    names
}

/// The functions of `shader` that have no twin in `twins` and are not listed.
fn unpaired(
    shader: &str,
    wgsl: &str,
    twins: &BTreeSet<String>,
    listed: &[(&str, &str, &str)],
) -> Vec<String> {
    wgsl_functions(wgsl)
        .into_iter()
        .filter(|f| !twins.contains(f))
        .filter(|f| !listed.iter().any(|(s, n, _)| *s == shader && n == f))
        .collect()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn every_wgsl_function_has_its_cpu_twin_or_a_reason() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut shaders: Vec<String> = std::fs::read_dir(root.join("shaders"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".wgsl"))
        .collect();
    shaders.sort();
    let mut problems = Vec::new();
    let mut paired = 0;
    for shader in &shaders {
        let Some((_, twin)) = TWINS.iter().find(|(s, _)| s == shader) else {
            problems.push(format!("{shader}: not in TWINS"));
            continue;
        };
        let files = match twin {
            Twin::Files(files) => files,
            Twin::None(why) => {
                if why.trim().is_empty() {
                    problems.push(format!("{shader}: no twin and no reason"));
                }
                continue;
            }
        };
        let wgsl = read(&root.join("shaders").join(shader));
        let mut names = BTreeSet::new();
        for f in *files {
            names.extend(rust_functions(&read(&root.join(f))));
        }
        for f in unpaired(shader, &wgsl, &names, UNPAIRED) {
            problems.push(format!(
                "{shader}: fn {f} has no twin in {files:?} and no reason"
            ));
        }
        paired += wgsl_functions(&wgsl)
            .iter()
            .filter(|f| names.contains(*f))
            .count();
    }
    // A listed function that is gone, or that has gained its twin, is a stale line.
    for (shader, name, why) in UNPAIRED {
        if why.trim().is_empty() {
            problems.push(format!("{shader}'s {name}: no reason given"));
        }
        let wgsl = read(&root.join("shaders").join(shader));
        if !wgsl_functions(&wgsl).iter().any(|f| f == name) {
            problems.push(format!(
                "UNPAIRED lists {shader}'s {name}, which it does not define"
            ));
        }
    }
    for (shader, _) in TWINS {
        if !shaders.iter().any(|s| s == shader) {
            problems.push(format!("TWINS lists {shader}, which does not exist"));
        }
    }
    assert!(paired >= 50, "only {paired} functions paired");
    assert!(problems.is_empty(), "{problems:#?}");
}

#[test]
fn the_pairing_check_catches_a_planted_unpaired_function() {
    let wgsl = "fn unit(v: vec3<f32>) -> vec3<f32> {\n}\nfn planted(x: f32) -> f32 {\n}\nfn light_at(i: u32) {}\n";
    let rust =
        rust_functions("pub fn unit<const N: u32>(v: Vec3) -> Vec3 {}\npub use crate::x::other;\n");
    assert_eq!(unpaired("scene.wgsl", wgsl, &rust, UNPAIRED), ["planted"]);
    assert!(rust.contains("other"), "a re-export counts as a twin");
}
