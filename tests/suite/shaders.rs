//! WGSL checks that need no GPU: every shipped source parses and validates with
//! naga, and the Rust mirrors of the WGSL structs and constants agree with it.

use std::mem::{offset_of, size_of};

use lightbench::kernel::layout::{
    self, BinBounds, CullParams, LightData, LightPeaks, RasterParams, SceneParams, TreeNode,
};
use lightbench::kernel::wgsl;
use naga::valid::{Capabilities, ValidationFlags, Validator};

/// What every WebGPU device offers beyond naga's strictest setting:
/// `unpack2x16float` (core WGSL; naga gates it for downlevel GL, and wgpu enables
/// it on Vulkan, Metal and DX12 as `DownlevelFlags::SHADER_F16_IN_F32`).
const CAPABILITIES: Capabilities = Capabilities::SHADER_FLOAT16_IN_FLOAT32;

fn parse(name: &str, source: &str) -> naga::Module {
    naga::front::wgsl::parse_str(source)
        .unwrap_or_else(|e| panic!("{name}: WGSL parse error:\n{}", e.emit_to_string(source)))
}

fn validate(name: &str, source: &str) -> naga::Module {
    let module = parse(name, source);
    // Only the modules the host builds where the device has subgroups use them.
    let capabilities = if wgsl::NEEDS_SUBGROUPS.contains(&name) {
        CAPABILITIES | Capabilities::SUBGROUP
    } else {
        CAPABILITIES
    };
    Validator::new(ValidationFlags::all(), capabilities)
        .validate(&module)
        .unwrap_or_else(|e| {
            panic!(
                "{name}: WGSL validation error:\n{}",
                e.emit_to_string(source)
            )
        });
    module
}

#[test]
fn every_shipped_shader_validates() {
    assert!(!wgsl::ALL.is_empty());
    for (name, source) in wgsl::ALL {
        let module = validate(name, source);
        assert!(!module.entry_points.is_empty(), "{name} has no entry point");
    }
    // The function library on its own (no bindings), as later kernels include it.
    validate(
        "types+features+lighting",
        &[wgsl::TYPES, wgsl::FEATURES, wgsl::LIGHTING].concat(),
    );
}

/// The subgroup-indexed modules do use subgroups (they fail validation without
/// the capability), so a device without them must get the others.
#[test]
fn only_the_subgroup_modules_need_subgroups() {
    for (name, source) in wgsl::ALL {
        let module = parse(name, source);
        let plain = Validator::new(ValidationFlags::all(), CAPABILITIES).validate(&module);
        assert_eq!(
            plain.is_err(),
            wgsl::NEEDS_SUBGROUPS.contains(name),
            "{name}: validation without subgroups"
        );
    }
}

#[test]
fn validation_rejects_a_broken_shader() {
    // The check above must be able to fail: a type error is caught.
    let broken = wgsl::VERTEX.replace("inverseSqrt(dot(u, u))", "inverseSqrt(dot(u, 1u))");
    assert!(
        broken != wgsl::VERTEX,
        "the text to break is gone from the shader"
    );
    let module = naga::front::wgsl::parse_str(&broken);
    let invalid = match module {
        Err(_) => true,
        Ok(m) => Validator::new(ValidationFlags::all(), CAPABILITIES)
            .validate(&m)
            .is_err(),
    };
    assert!(invalid);
}

#[test]
fn vertex_entry_point_and_workgroup_size_match_rust() {
    let module = validate("vertex", wgsl::VERTEX);
    let entry = module
        .entry_points
        .iter()
        .find(|e| e.name == wgsl::VERTEX_ENTRY)
        .expect("entry point named in wgsl::VERTEX_ENTRY");
    assert_eq!(entry.stage, naga::ShaderStage::Compute);
    assert_eq!(
        u32_constant(&module, "VERTEX_WORKGROUP"),
        wgsl::VERTEX_WORKGROUP
    );
    let textures = validate("vertex_textures", wgsl::VERTEX_TEXTURES);
    assert_eq!(
        u32_constant(&textures, "VERTEX_TEXTURE_WIDTH"),
        wgsl::VERTEX_TEXTURE_WIDTH
    );
}

/// Every kernel the host dispatches in workgroups of `wgsl::VERTEX_WORKGROUP`
/// points or items (gpu/vertex.rs, culled.rs, builtins.rs, user_fn.rs) covers
/// that many a workgroup: `VERTEX_WORKGROUP / k` invocations where an invocation
/// shades k points, so no point is skipped or shaded twice.
#[test]
fn every_per_item_kernel_covers_the_hosts_workgroup() {
    let vertex = [
        (wgsl::VERTEX_ENTRY, 1),
        (wgsl::VERTEX_X2_ENTRY, 2),
        (wgsl::VERTEX_X4_ENTRY, 4),
    ];
    // (module, source, [(entry point, points an invocation)])
    type Entries<'a> = &'a [(&'a str, &'a str, &'a [(&'a str, u32)])];
    let entries: Entries = &[
        ("vertex", wgsl::VERTEX, &vertex),
        ("vertex_f16_normals", wgsl::VERTEX_F16_NORMALS, &vertex),
        ("vertex_subgroups", wgsl::VERTEX_SUBGROUPS, &vertex),
        (
            "vertex_f16_normals_subgroups",
            wgsl::VERTEX_F16_NORMALS_SUBGROUPS,
            &vertex,
        ),
        (
            "vertex_pass",
            wgsl::VERTEX_PASS,
            &[(wgsl::VERTEX_PASS_ENTRY, 1)],
        ),
        ("listed", wgsl::LISTED, &[(wgsl::LISTED_ENTRY, 1)]),
        ("builtins", wgsl::BUILTINS, &[(wgsl::BUILTINS_ENTRY, 1)]),
    ];
    for (name, source, names) in entries {
        let module = validate(name, source);
        for (entry, points) in *names {
            let ep = module
                .entry_points
                .iter()
                .find(|e| e.name == *entry)
                .unwrap_or_else(|| panic!("{name}: no entry point {entry}"));
            assert_eq!(
                ep.workgroup_size,
                [wgsl::VERTEX_WORKGROUP / points, 1, 1],
                "{name}: {entry}"
            );
        }
    }
}

/// (member name, offset) pairs and the size of a WGSL struct, from naga's layouter.
fn wgsl_layout(module: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("struct {name} not in the shader"));
    let naga::TypeInner::Struct { members, .. } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    let fields = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
        .collect();
    (fields, layouter[handle].size)
}

macro_rules! rust_layout {
    ($t:ty { $($field:ident),* $(,)? }) => {
        (
            vec![$((stringify!($field).to_string(), offset_of!($t, $field) as u32)),*],
            size_of::<$t>() as u32,
        )
    };
}

#[test]
fn struct_layouts_match_naga() {
    let module = validate("vertex", wgsl::VERTEX);
    assert_eq!(
        wgsl_layout(&module, "LightData"),
        rust_layout!(LightData {
            position,
            direction,
            radiance,
            attenuation,
            cone,
            kind
        })
    );
    assert_eq!(
        wgsl_layout(&module, "SceneParams"),
        rust_layout!(SceneParams {
            camera,
            base,
            diffuse,
            specular,
            gamma,
            modes,
            counts,
            model_x,
            model_y,
            model_z,
            model_w,
            normal_x,
            normal_y,
            normal_z
        })
    );
    let cull = validate("cull_lists", wgsl::CULL_LISTS);
    assert_eq!(
        wgsl_layout(&cull, "CullParams"),
        rust_layout!(CullParams {
            budget,
            ranges,
            tree
        })
    );
    assert_eq!(
        wgsl_layout(&cull, "BinBounds"),
        rust_layout!(BinBounds { lo, hi, cone, trig })
    );
    assert_eq!(
        wgsl_layout(&cull, "TreeNode"),
        rust_layout!(TreeNode {
            lo,
            hi,
            polynomial,
            windowed,
            links
        })
    );
    assert_eq!(
        wgsl_layout(&cull, "LightPeaks"),
        rust_layout!(LightPeaks { diffuse, specular })
    );
    let raster = validate("gbuffer", wgsl::GBUFFER);
    assert_eq!(
        wgsl_layout(&raster, "RasterParams"),
        rust_layout!(RasterParams { clip_from_world })
    );
}

fn u32_constant(module: &naga::Module, name: &str) -> u32 {
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("constant {name} not in the shader"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref other => panic!("{name} is not a u32 literal: {other:?}"),
    }
}

#[test]
fn culling_constants_match_rust() {
    let listed = validate("listed", wgsl::LISTED);
    // An override (each culled pipeline sets it from its bins), defaulting to
    // the Rust side's bin size.
    let (_, o) = listed
        .overrides
        .iter()
        .find(|(_, o)| o.name.as_deref() == Some("CULL_BIN_POINTS"))
        .expect("CULL_BIN_POINTS override");
    let init = o.init.expect("CULL_BIN_POINTS has a default");
    match listed.global_expressions[init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => {
            assert_eq!(v as usize, lightbench::cull::BIN_POINTS)
        }
        ref other => panic!("CULL_BIN_POINTS's default is not a u32 literal: {other:?}"),
    }
    let lists = validate("cull_lists", wgsl::CULL_LISTS);
    assert_eq!(
        u32_constant(&lists, "LADDER_RUNGS") as usize,
        lightbench::cull::LADDER_RUNGS
    );
    assert_eq!(
        u32_constant(&lists, "LEAF_LIGHTS") as usize,
        lightbench::cull::tree::LEAF_LIGHTS
    );
    for (name, value) in [
        ("TREE_STACK", layout::TREE_STACK),
        ("RUNG_BLOCK", layout::RUNG_BLOCK),
        ("SEARCH_OPEN", layout::SEARCH_OPEN),
        ("CUT_OVERFLOW", layout::CUT_OVERFLOW),
    ] {
        assert_eq!(u32_constant(&lists, name), value, "{name}");
    }
}

#[test]
fn shared_constants_match_naga() {
    let module = validate("vertex", wgsl::VERTEX);
    for (name, value) in [
        ("LIGHT_DIRECTIONAL", layout::LIGHT_DIRECTIONAL),
        ("LIGHT_POINT", layout::LIGHT_POINT),
        ("LIGHT_SPOT", layout::LIGHT_SPOT),
        ("CONE_HARD", layout::CONE_HARD),
        ("CONE_SMOOTH", layout::CONE_SMOOTH),
        ("CONE_LINEAR", layout::CONE_LINEAR),
        ("CONE_SQUARED", layout::CONE_SQUARED),
        ("CONE_RUNTIME", layout::CONE_RUNTIME),
        ("ATTENUATION_POLYNOMIAL", layout::ATTENUATION_POLYNOMIAL),
        ("ATTENUATION_WINDOWED", layout::ATTENUATION_WINDOWED),
        ("ATTENUATION_SKIP", layout::ATTENUATION_SKIP),
        ("ATTENUATION_RUNTIME", layout::ATTENUATION_RUNTIME),
        ("ORDERS_RUNTIME", layout::ORDERS_RUNTIME),
        ("SPECULAR_PHONG", layout::SPECULAR_PHONG),
        ("SPECULAR_BLINN", layout::SPECULAR_BLINN),
        ("GAMMA_POWER", layout::GAMMA_POWER),
        ("GAMMA_NONE", layout::GAMMA_NONE),
        ("GAMMA_SRGB", layout::GAMMA_SRGB),
        ("GAMMA_SKIP", layout::GAMMA_SKIP),
        (
            "UNIFORM_LIGHT_CAPACITY",
            layout::UNIFORM_LIGHT_CAPACITY as u32,
        ),
        ("GAMMA_RUNTIME", layout::GAMMA_RUNTIME),
        ("SPECULAR_RUNTIME", layout::SPECULAR_RUNTIME),
        ("NUMERICS_PRECISE", layout::NUMERICS_PRECISE),
        ("NUMERICS_LECTURE", layout::NUMERICS_LECTURE),
        ("NUMERICS_FAST", layout::NUMERICS_FAST),
        ("NUMERICS_COMPENSATED", layout::NUMERICS_COMPENSATED),
    ] {
        assert_eq!(u32_constant(&module, name), value, "{name}");
    }
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some("MAX_WHOLE_POWER"))
        .expect("MAX_WHOLE_POWER");
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::F32(v)) => {
            assert_eq!(v, layout::MAX_WHOLE_POWER)
        }
        ref other => panic!("MAX_WHOLE_POWER is not an f32 literal: {other:?}"),
    }
}

/// What the compiled module can execute: the functions reachable from `entry` and
/// whether a `pow` is evaluated, walking only the live side of branches whose
/// condition became a constant when naga processed the overrides (naga keeps such
/// branches in the IR; `kernel::prune` drops them before the driver sees the
/// module, and the last tests below hold it to this walk).
#[derive(Debug, Default, PartialEq)]
struct Reachable {
    functions: std::collections::BTreeSet<String>,
    pow: bool,
    /// Every math builtin evaluated, by naga's name (`Acos`, `Exp2`, ...).
    math: std::collections::BTreeSet<String>,
    /// The functions in which a `select` is evaluated.
    selects: std::collections::BTreeSet<String>,
    /// Branches on a constant condition met on the way.
    constant_branches: usize,
}

fn reachable_after_overrides(source: &str, entry: &str, overrides: &[(&str, f64)]) -> Reachable {
    let module = validate("specialized", source);
    let info = Validator::new(ValidationFlags::all(), CAPABILITIES)
        .validate(&module)
        .unwrap();
    let constants: naga::back::PipelineConstants =
        overrides.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    // The same processing wgpu applies before generating SPIR-V.
    let (module, _) = naga::back::pipeline_constants::process_overrides(
        &module,
        &info,
        Some((naga::ShaderStage::Compute, entry)),
        &constants,
    )
    .expect("override processing");
    reachable_from(&module, entry)
}

fn reachable_from(module: &naga::Module, entry: &str) -> Reachable {
    let mut r = Reachable::default();
    let ep = module
        .entry_points
        .iter()
        .find(|e| e.name == entry)
        .unwrap();
    walk(module, &ep.function, &ep.function.body, &mut r);
    r
}

fn const_bool(
    module: &naga::Module,
    f: &naga::Function,
    e: naga::Handle<naga::Expression>,
) -> Option<bool> {
    match f.expressions[e] {
        naga::Expression::Literal(naga::Literal::Bool(b)) => Some(b),
        naga::Expression::Constant(c) => {
            match module.global_expressions[module.constants[c].init] {
                naga::Expression::Literal(naga::Literal::Bool(b)) => Some(b),
                _ => None,
            }
        }
        _ => None,
    }
}

/// Walks the live statements of `block`; returns whether it certainly returns
/// (so statements after it are dead, as after `if (NUMERICS == ...) { return ...; }`).
fn walk(module: &naga::Module, f: &naga::Function, block: &naga::Block, r: &mut Reachable) -> bool {
    use naga::Statement as S;
    for statement in block.iter() {
        let returns = match statement {
            S::Emit(range) => {
                for e in range.clone() {
                    match f.expressions[e] {
                        naga::Expression::Math { fun, .. } => {
                            r.pow |= fun == naga::MathFunction::Pow;
                            r.math.insert(format!("{fun:?}"));
                        }
                        naga::Expression::Select { .. } => {
                            r.selects.insert(f.name.clone().unwrap_or_default());
                        }
                        _ => {}
                    }
                }
                false
            }
            S::Call { function, .. } => {
                let callee = &module.functions[*function];
                let name = callee.name.clone().unwrap_or_default();
                if r.functions.insert(name) {
                    walk(module, callee, &callee.body, r);
                }
                false
            }
            S::If {
                condition,
                accept,
                reject,
            } => match const_bool(module, f, *condition) {
                Some(taken) => {
                    r.constant_branches += 1;
                    walk(module, f, if taken { accept } else { reject }, r)
                }
                None => {
                    let a = walk(module, f, accept, r);
                    let b = walk(module, f, reject, r);
                    a && b
                }
            },
            S::Block(b) => walk(module, f, b, r),
            S::Loop {
                body, continuing, ..
            } => {
                walk(module, f, body, r);
                walk(module, f, continuing, r);
                false
            }
            S::Switch { cases, .. } => {
                for case in cases {
                    walk(module, f, &case.body, r);
                }
                false
            }
            S::Return { .. } | S::Kill => true,
            _ => false,
        };
        if returns {
            return true;
        }
    }
    false
}

fn specialized(json: &str) -> Reachable {
    let scene = lightbench::Scene::from_json(json, "test.json").unwrap();
    let features = lightbench::kernel::features::Features::of(&scene);
    reachable_after_overrides(wgsl::VERTEX, wgsl::VERTEX_ENTRY, &features.overrides())
}

#[test]
fn a_scene_without_spot_lights_compiles_no_cone_code() {
    let r = specialized(
        r#"{"lights":[{"kind":"point","position":[0,1,0]},{"kind":"directional","direction":[0,-1,0]}]}"#,
    );
    for cone in [
        "spot_contribution",
        "spot_factor",
        "smooth_cone",
        "hard_cone",
    ] {
        assert!(
            !r.functions.contains(cone),
            "{cone} is compiled: {:?}",
            r.functions
        );
    }
    assert!(r.functions.contains("point_contribution"));
    assert!(r.functions.contains("directional_contribution"));
    // No per-light branch on kind either.
    assert!(
        !r.functions.contains("light_contribution"),
        "{:?}",
        r.functions
    );
    // The control: with a spot light the cone code is there.
    let spot = specialized(
        r#"{"lights":[{"kind":"spot","position":[0,1,0],"direction":[0,-1,0],"outer_deg":30}]}"#,
    );
    assert!(spot.functions.contains("spot_factor") && spot.functions.contains("hard_cone"));
    assert!(
        !spot.functions.contains("smooth_cone"),
        "{:?}",
        spot.functions
    );
}

#[test]
fn a_scene_compiles_only_the_attenuation_models_and_edges_it_uses() {
    let windowed = specialized(
        r#"{"lights":[{"kind":"point","position":[0,1,0],"attenuation":{"model":"windowed","range":5}},
                      {"kind":"spot","position":[0,1,0],"direction":[0,-1,0],"outer_deg":30,"inner_deg":20,
                       "profile":"squared","attenuation":{"model":"inverse_square"}}]}"#,
    );
    assert!(
        windowed.functions.contains("windowed_attenuation"),
        "{:?}",
        windowed.functions
    );
    assert!(windowed.functions.contains("squared_cone"));
    for absent in [
        "polynomial_attenuation",
        "attenuation",
        "smooth_cone",
        "linear_cone",
        "hard_cone",
    ] {
        assert!(
            !windowed.functions.contains(absent),
            "{absent}: {:?}",
            windowed.functions
        );
    }
    let polynomial = specialized(
        r#"{"lights":[{"kind":"spot","position":[0,1,0],"direction":[0,-1,0],"outer_deg":30,"inner_deg":20,
                       "profile":"linear","attenuation":{"constant":1,"quadratic":0.1}}]}"#,
    );
    assert!(polynomial.functions.contains("polynomial_attenuation"));
    assert!(polynomial.functions.contains("linear_cone"));
    for absent in ["windowed_attenuation", "squared_cone", "smooth_cone"] {
        assert!(
            !polynomial.functions.contains(absent),
            "{absent}: {:?}",
            polynomial.functions
        );
    }
    // Both models in one scene: the per-light branch keeps both.
    let mixed = specialized(
        r#"{"lights":[{"kind":"point","position":[0,1,0],"attenuation":{"model":"windowed","range":5}},
                      {"kind":"point","position":[1,1,0],"attenuation":{"constant":1,"linear":1}}]}"#,
    );
    assert!(
        mixed.functions.contains("windowed_attenuation")
            && mixed.functions.contains("polynomial_attenuation")
    );
    // The model matrix: transformed only when the scene has one.
    let moved = specialized(
        r#"{"model":[2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1],"lights":[{"kind":"directional","direction":[0,-1,0]}]}"#,
    );
    assert!(moved.functions.contains("model_point") && moved.functions.contains("model_normal"));
    let unmoved = specialized(r#"{"lights":[{"kind":"directional","direction":[0,-1,0]}]}"#);
    assert!(
        !unmoved.functions.contains("model_point"),
        "{:?}",
        unmoved.functions
    );
}

#[test]
fn a_scene_with_zero_specular_compiles_no_specular_pow() {
    // gamma "none": the only other pow is the output transfer's.
    let r = specialized(
        r#"{"gamma":"none","material":{"specular":[0,0,0]},
            "lights":[{"kind":"point","position":[0,1,0]},{"kind":"directional","direction":[0,-1,0]}]}"#,
    );
    assert!(!r.functions.contains("specular_term"), "{:?}", r.functions);
    assert!(!r.pow, "a pow is still evaluated");
    // A shininess that is not a whole number is raised by pow.
    let with = specialized(
        r#"{"gamma":"none","material":{"specular":[1,1,1],"shininess":20.5},
            "lights":[{"kind":"point","position":[0,1,0]}]}"#,
    );
    assert!(with.functions.contains("specular_term") && with.pow);
    // The uber kernel (override defaults) keeps everything.
    let uber = reachable_after_overrides(wgsl::VERTEX, wgsl::VERTEX_ENTRY, &[]);
    for f in ["light_contribution", "spot_factor", "specular_term"] {
        assert!(uber.functions.contains(f), "{f}: {:?}", uber.functions);
    }
}

#[test]
fn every_override_the_rust_side_sets_exists_in_every_kernel() {
    let f =
        lightbench::kernel::features::Features::of(&lightbench::input::builtin::default_scene());
    for (name, source) in wgsl::LIGHTING_KERNELS {
        let module = validate(name, source);
        for (o, _) in f.overrides() {
            assert!(
                module
                    .overrides
                    .iter()
                    .any(|(_, v)| v.name.as_deref() == Some(o)),
                "{name}: no override {o}"
            );
        }
    }
}

#[test]
fn a_whole_shininess_is_raised_by_binary_powering_not_pow() {
    use lightbench::kernel::features::{Features, Numerics};
    let kernel = |shininess: &str, n: Numerics| {
        let scene = lightbench::Scene::from_json(
            &format!(
                r#"{{"gamma":"none","material":{{"specular":[1,1,1],"shininess":{shininess}}},
                    "lights":[{{"kind":"point","position":[0,1,0]}}]}}"#
            ),
            "test.json",
        )
        .unwrap();
        let mut o = Features::of(&scene).overrides();
        o.push(("NUMERICS", f64::from(n.code())));
        reachable_after_overrides(wgsl::VERTEX, wgsl::VERTEX_ENTRY, &o)
    };
    for n in [Numerics::Precise, Numerics::Fast, Numerics::Compensated] {
        let whole = kernel("32", n);
        assert!(whole.functions.contains("whole_power"), "{n:?}");
        // gamma "none": no other power in the kernel.
        assert!(
            !whole.pow && !whole.math.contains("Exp2"),
            "{n:?}: {:?}",
            whole.math
        );
        assert!(
            !whole.functions.contains("whole_exponent"),
            "{n:?}: tested at run time"
        );
        let fractional = kernel("32.5", n);
        assert!(!fractional.functions.contains("whole_power"), "{n:?}");
        assert!(fractional.pow || fractional.math.contains("Exp2"), "{n:?}");
    }
    // The lecture's variant spells pow as written.
    let lecture = kernel("32", Numerics::Lecture);
    assert!(lecture.pow && !lecture.functions.contains("whole_power"));
    // The uber kernel tests the exponent at run time: both paths are there.
    let uber = reachable_after_overrides(wgsl::VERTEX, wgsl::VERTEX_ENTRY, &[]);
    for f in ["whole_exponent", "whole_power", "pow0"] {
        assert!(uber.functions.contains(f), "{f}: {:?}", uber.functions);
    }
}

#[test]
fn each_numerics_variant_compiles_only_its_own_formulas() {
    // Shininess 20.5, not a whole number: the specular term goes through each
    // variant's pow.
    let scene = lightbench::Scene::from_json(
        r#"{"material":{"specular":[1,1,1],"shininess":20.5},
            "lights":[{"kind":"spot","position":[0,1,0],"direction":[0,-1,0],"outer_deg":30,"inner_deg":20}]}"#,
        "test.json",
    )
    .unwrap();
    let features = lightbench::kernel::features::Features::of(&scene);
    let variant = |n: lightbench::kernel::features::Numerics| {
        let mut o = features.overrides();
        o.push(("NUMERICS", f64::from(n.code())));
        let source = if n.f16_vertex_normals() {
            wgsl::VERTEX_F16_NORMALS
        } else {
            wgsl::VERTEX
        };
        reachable_after_overrides(source, wgsl::VERTEX_ENTRY, &o)
    };
    use lightbench::kernel::features::Numerics;
    // Precise: cosines precomputed on the cpu, no acos; pow for specular and gamma.
    let precise = variant(Numerics::Precise);
    assert!(!precise.math.contains("Acos"), "{:?}", precise.math);
    assert!(precise.pow && precise.math.contains("Frexp"));
    assert!(!precise.functions.contains("range_scale"));
    // Its range checks as selects (BRANCH_FREE_RANGES): no frexp, and no branchy form.
    let mut o = features.overrides();
    o.push(("NUMERICS", f64::from(Numerics::Precise.code())));
    o.push(("BRANCH_FREE_RANGES", 1.0));
    let selects = reachable_after_overrides(wgsl::VERTEX, wgsl::VERTEX_ENTRY, &o);
    assert!(
        selects.functions.contains("scaled_normalize")
            && selects.functions.contains("scaled_incidence")
    );
    assert!(!selects.math.contains("Frexp"), "{:?}", selects.math);
    // Lecture: the angle through acos and degrees.
    let lecture = variant(Numerics::Lecture);
    assert!(
        lecture.math.contains("Acos") && lecture.math.contains("Degrees"),
        "{:?}",
        lecture.math
    );
    assert!(
        !lecture.math.contains("Frexp"),
        "no scaling in the lecture's length: {:?}",
        lecture.math
    );
    // Fast: exp2/log2 and the gamma polynomial, no pow builtin, no scaling.
    let fast = variant(Numerics::Fast);
    assert!(!fast.pow, "{:?}", fast.math);
    assert!(fast.math.contains("Exp2") && fast.math.contains("Log2"));
    assert!(fast.functions.contains("poly_pow") && !fast.functions.contains("safe_normalize"));
    // Compensated: precise plus the correction's select; the others do not have it.
    // Every variant calls sum_add; only compensated evaluates its correction
    // (the select that drops it once the sum is infinite).
    let compensated = variant(Numerics::Compensated);
    assert!(compensated.functions.contains("sum_add"));
    assert!(
        compensated.selects.contains("sum_add"),
        "{:?}",
        compensated.selects
    );
    for (name, other) in [
        ("precise", &precise),
        ("lecture", &lecture),
        ("fast", &fast),
    ] {
        assert!(
            !other.selects.contains("sum_add"),
            "{name} evaluates the compensated sum's correction: {:?}",
            other.selects
        );
    }
}

#[test]
fn roofline_kernels_share_the_vertex_workgroup_size() {
    let module = validate("roofline", wgsl::ROOFLINE);
    assert_eq!(
        u32_constant(&module, "ROOFLINE_TEXTURE_WIDTH"),
        wgsl::VERTEX_TEXTURE_WIDTH
    );
    for entry in [
        wgsl::ROOFLINE_COPY_ENTRY,
        wgsl::ROOFLINE_COPY_TEXELS_ENTRY,
        wgsl::ROOFLINE_FMA_ENTRY,
    ] {
        let ep = module
            .entry_points
            .iter()
            .find(|e| e.name == entry)
            .unwrap();
        assert_eq!(ep.workgroup_size, [wgsl::VERTEX_WORKGROUP, 1, 1], "{entry}");
    }
    assert!(module
        .overrides
        .iter()
        .any(|(_, o)| o.name.as_deref() == Some(wgsl::ROOFLINE_FMA_STEPS)));
}

/// The light-function harness around the lecture example validates, its entry
/// point has the vertex kernel's workgroup, and `UserLight`/`UserMaterial`
/// agree with their Rust mirrors.
#[test]
fn the_light_function_harness_validates_and_its_structs_match_rust() {
    use lightbench::kernel::user::{UserLight, UserMaterial};
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/light-fns/lecture.wgsl");
    let f = lightbench::kernel::user::LightFn::load(&path).unwrap();
    let module = validate("user harness", &f.source);
    let entry = module
        .entry_points
        .iter()
        .find(|e| e.name == wgsl::USER_ENTRY)
        .expect("the harness's entry point");
    assert_eq!(entry.workgroup_size, [wgsl::VERTEX_WORKGROUP, 1, 1]);
    assert_eq!(u32_constant(&module, "USER_LIGHT_VERSION"), 1);
    assert_eq!(
        wgsl_layout(&module, "UserLight"),
        rust_layout!(UserLight {
            position,
            direction,
            radiance,
            attenuation,
            cone,
            spot,
            kind
        })
    );
    assert_eq!(
        wgsl_layout(&module, "UserMaterial"),
        rust_layout!(UserMaterial {
            ambient,
            diffuse,
            specular,
            emissive,
            model
        })
    );
    // The interface's codes are the ones the Rust side packs.
    for (name, value) in [
        ("USER_DIRECTIONAL", 0),
        ("USER_POINT", 1),
        ("USER_SPOT", 2),
        ("USER_EDGE_HARD", lightbench::scene::cone::Edge::Hard as u32),
        (
            "USER_EDGE_SMOOTHSTEP",
            lightbench::scene::cone::Edge::Smoothstep as u32,
        ),
        (
            "USER_EDGE_LINEAR",
            lightbench::scene::cone::Edge::Linear as u32,
        ),
        (
            "USER_EDGE_SQUARED",
            lightbench::scene::cone::Edge::Squared as u32,
        ),
    ] {
        assert_eq!(u32_constant(&module, name), value, "{name}");
    }
}

/// The module lightbench hands the driver (`kernel::prune::specialize`) is the
/// live code of the full one: the same functions, builtins and selects as the
/// walk of the live sides above finds, no branch left on a constant, and no
/// function besides those. Every variant, per vertex (tiers 8 and 16) and per texel.
#[test]
fn the_pruned_kernel_is_exactly_the_live_code_of_the_full_one() {
    use lightbench::kernel::features::{Features, Numerics};
    use lightbench::kernel::prune;
    let scenes = [
        // The main job's default scene: every kind, gamma.
        lightbench::input::builtin::default_scene(),
        lightbench::Scene::from_json(
            r#"{"gamma":"none","material":{"specular":[1,1,1],"shininess":20.5},
                "lights":[{"kind":"point","position":[0,1,0]},{"kind":"point","position":[1,1,0]},
                          {"kind":"spot","position":[0,1,0],"direction":[0,-1,0],"outer_deg":30,"inner_deg":20,
                           "profile":"squared","attenuation":{"model":"windowed","range":5}}]}"#,
            "test.json",
        )
        .unwrap(),
    ];
    let kernels = [
        (wgsl::VERTEX, wgsl::VERTEX_F16_NORMALS, wgsl::VERTEX_ENTRY),
        (
            wgsl::VERTEX_UNROLLED[1][0],
            wgsl::VERTEX_UNROLLED[1][1],
            wgsl::VERTEX_X4_ENTRY,
        ),
        (wgsl::TEXEL_RGBA32F, wgsl::TEXEL_RGBA32F, wgsl::TEXEL_ENTRY),
    ];
    let mut checked = 0;
    for scene in &scenes {
        // The uber kernel (no feature overrides) and the scene's specialized one.
        for features in [None, Some(Features::of(scene).overrides())] {
            for n in [
                Numerics::Precise,
                Numerics::Lecture,
                Numerics::Fast,
                Numerics::Compensated,
            ] {
                let mut o = features.clone().unwrap_or_default();
                o.push(("NUMERICS", f64::from(n.code())));
                for &(f32_normals, f16_normals, entry) in &kernels {
                    let source = if n.f16_vertex_normals() {
                        f16_normals
                    } else {
                        f32_normals
                    };
                    let live = reachable_after_overrides(source, entry, &o);
                    assert!(live.constant_branches > 0, "{entry}: nothing to prune");
                    let module = prune::specialize(source, entry, &o)
                        .unwrap_or_else(|e| panic!("{entry} {n:?}: {e}"));
                    let pruned = reachable_from(&module, entry);
                    let what = format!("{entry} {n:?}, specialized: {}", features.is_some());
                    assert_eq!(pruned.constant_branches, 0, "{what}");
                    assert_eq!(
                        Reachable {
                            constant_branches: live.constant_branches,
                            ..pruned
                        },
                        live,
                        "{what}"
                    );
                    let kept: std::collections::BTreeSet<String> = module
                        .functions
                        .iter()
                        .map(|(_, f)| f.name.clone().unwrap_or_default())
                        .collect();
                    assert_eq!(kept, live.functions, "{what}");
                    assert_eq!(module.entry_points.len(), 1, "{what}");
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 2 * 2 * 4 * kernels.len());
}

/// Every compute entry point of every shipped module prunes with its overrides'
/// defaults (the probes and the roofline are built so), and so does every
/// example light function in its harness; a broken source is an error, not a
/// module.
#[test]
fn every_shipped_kernel_prunes() {
    use lightbench::kernel::prune;
    for (name, source) in wgsl::ALL {
        let module = parse(name, source);
        for ep in &module.entry_points {
            if ep.stage != naga::ShaderStage::Compute {
                continue;
            }
            let pruned = prune::specialize(source, &ep.name, &[])
                .unwrap_or_else(|e| panic!("{name} {}: {e}", ep.name));
            assert_eq!(pruned.entry_points.len(), 1, "{name}");
            assert!(pruned.overrides.is_empty(), "{name}: overrides left");
        }
    }
    // The example light functions in their harness, with the overrides the
    // harness is built with.
    let examples = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/light-fns");
    let mut light_fns = 0;
    for entry in std::fs::read_dir(&examples).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "wgsl") {
            let f = lightbench::kernel::user::LightFn::load(&path).unwrap();
            let overrides = [("HAS_MODEL_MATRIX", 0.0), ("USER_LIGHTS", 4.0)];
            prune::specialize(&f.source, wgsl::USER_ENTRY, &overrides)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            light_fns += 1;
        }
    }
    assert!(light_fns >= 4, "{light_fns} example light functions");
    let broken = wgsl::VERTEX.replace("inverseSqrt(dot(u, u))", "inverseSqrt(dot(u, 1u))");
    assert!(matches!(
        prune::specialize(&broken, wgsl::VERTEX_ENTRY, &[]),
        // naga's WGSL front end checks types as it lowers.
        Err(prune::PruneError::Parse(_))
    ));
    assert!(matches!(
        prune::specialize(wgsl::VERTEX, wgsl::VERTEX_ENTRY, &[("NO_SUCH", 1.0)]),
        Err(prune::PruneError::Overrides(_))
    ));
}
