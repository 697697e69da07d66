//! naga's outputs for every pipeline lightbench creates (`lightbench kernels`'
//! list, the built-in scenes on every class of device): SPIR-V for Vulkan,
//! checked by `spirv-val`; GLSL (compute, GLES 3.1), checked by
//! `glslangValidator`; MSL for Metal and HLSL for DX12, checked by translating
//! (Debian has no validator for either). Each pipeline's module is the one wgpu
//! hands naga's backend: its constants applied, its dead branches pruned.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

use lightbench::gpu::{DeviceTuning, PlannedPipeline, Stage, VertexPoints};
use naga::back::{glsl, hlsl, msl, spv};
use naga::valid::{Capabilities, ModuleInfo, ValidationFlags, Validator};
use naga::ShaderStage;
use rayon::prelude::*;

use crate::common::skip::skip;

/// (modules, backend, why): kernels a backend cannot express, so the devices of
/// that backend lose them (docs/architecture.md, "Every WebGPU").
const CANNOT: &[(&[&str], &str, &str)] = &[(
    lightbench::kernel::wgsl::NEEDS_SUBGROUPS,
    "glslangValidator",
    "naga 30's GLSL writer requests GL_KHR_shader_subgroup_basic for subgroup \
     operations only, not for the subgroup builtins these entry points read \
     (gl_SubgroupID); the device tuning selects them on llvmpipe alone (Vulkan)",
)];

/// Every pipeline of the built-in scenes on every class of device, once each.
fn pipelines() -> Vec<PlannedPipeline> {
    let mut seen = BTreeSet::new();
    let mut out = Vec::new();
    let scenes = lightbench::study::kernels::builtin_scenes();
    let points = [VertexPoints::One, VertexPoints::Two, VertexPoints::Four];
    for (_, tuning) in DeviceTuning::classes() {
        let items = lightbench::study::kernels::DEFAULT_ITEMS;
        let mut all: Vec<PlannedPipeline> = scenes
            .iter()
            .flat_map(|(_, s)| lightbench::gpu::scene_pipelines(s, items, &points, &tuning))
            .collect();
        all.extend(lightbench::gpu::device_pipelines());
        for p in all {
            if seen.insert(format!(
                "{}|{}|{:?}|{:?}",
                p.module, p.entry, p.constants, p.render
            )) {
                out.push(p);
            }
        }
    }
    out
}

/// The module naga's backends get for `p`, one per stage it has.
fn modules(p: &PlannedPipeline) -> Vec<(ShaderStage, &'static str, naga::Module)> {
    match p.stage {
        Stage::Compute => {
            let m = lightbench::kernel::prune::specialize(p.source, p.entry, &p.constants)
                .unwrap_or_else(|e| panic!("{} {}: {e}", p.module, p.entry));
            vec![(ShaderStage::Compute, p.entry, m)]
        }
        Stage::Render => {
            let m = naga::front::wgsl::parse_str(p.source).unwrap();
            vec![
                (ShaderStage::Vertex, p.entry, m.clone()),
                (ShaderStage::Fragment, p.fragment.unwrap(), m),
            ]
        }
    }
}

fn info(module: &naga::Module) -> ModuleInfo {
    Validator::new(ValidationFlags::all(), Capabilities::all())
        .validate(module)
        .unwrap()
}

fn spirv(
    m: &naga::Module,
    info: &ModuleInfo,
    stage: ShaderStage,
    entry: &str,
) -> Result<Vec<u32>, String> {
    let options = spv::Options {
        // 1.3: subgroup operations (GroupNonUniform); Vulkan 1.1.
        lang_version: (1, 3),
        ..Default::default()
    };
    let pipeline = spv::PipelineOptions {
        shader_stage: stage,
        entry_point: entry.to_string(),
    };
    spv::write_vec(m, info, &options, Some(&pipeline)).map_err(|e| e.to_string())
}

fn glsl_text(
    m: &naga::Module,
    info: &ModuleInfo,
    stage: ShaderStage,
    entry: &str,
) -> Result<String, String> {
    let options = glsl::Options {
        version: glsl::Version::new_gles(310),
        ..Default::default()
    };
    let pipeline = glsl::PipelineOptions {
        shader_stage: stage,
        entry_point: entry.to_string(),
        multiview: None,
    };
    let mut out = String::new();
    let mut w = glsl::Writer::new(&mut out, m, info, &options, &pipeline, Default::default())
        .map_err(|e| e.to_string())?;
    w.write().map_err(|e| e.to_string())?;
    Ok(out)
}

fn msl_text(
    m: &naga::Module,
    info: &ModuleInfo,
    stage: ShaderStage,
    entry: &str,
) -> Result<String, String> {
    let options = msl::Options {
        lang_version: (2, 4),
        ..Default::default()
    };
    let pipeline = msl::PipelineOptions {
        entry_point: Some((stage, entry.to_string())),
        ..Default::default()
    };
    msl::write_string(m, info, &options, &pipeline)
        .map(|(s, _)| s)
        .map_err(|e| e.to_string())
}

fn hlsl_text(
    m: &naga::Module,
    info: &ModuleInfo,
    stage: ShaderStage,
    entry: &str,
) -> Result<String, String> {
    let options = hlsl::Options {
        // 6.0: wave intrinsics, for the subgroup builtins.
        shader_model: hlsl::ShaderModel::V6_0,
        ..Default::default()
    };
    let pipeline = hlsl::PipelineOptions {
        entry_point: Some((stage, entry.to_string())),
    };
    let mut out = String::new();
    hlsl::Writer::new(&mut out, &options, &pipeline)
        .write(m, info, None)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

/// Runs a validator on `bytes` written to `dir/name`; its complaint, if any.
fn validate_with(
    tool: &str,
    args: &[&str],
    dir: &Path,
    name: &str,
    bytes: &[u8],
) -> Option<String> {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let o = Command::new(tool).args(args).arg(&path).output().unwrap();
    (!o.status.success()).then(|| {
        format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        )
    })
}

fn found(tool: &str) -> bool {
    Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// `(module entry stage, backend, message)` for every translation or
/// validation that failed.
fn failures(p: &PlannedPipeline, dir: &Path, n: usize) -> Vec<(String, &'static str, String)> {
    let mut out = Vec::new();
    for (stage, entry, m) in modules(p) {
        let info = info(&m);
        let what = format!("{}.wgsl {entry} ({stage:?}, {})", p.module, p.what);
        let suffix = match stage {
            ShaderStage::Vertex => "vert",
            ShaderStage::Fragment => "frag",
            _ => "comp",
        };
        match spirv(&m, &info, stage, entry) {
            Ok(words) => {
                let name = format!("{n}-{suffix}.spv");
                let args = ["--target-env", "vulkan1.1"];
                if let Some(e) =
                    validate_with("spirv-val", &args, dir, &name, bytemuck::cast_slice(&words))
                {
                    out.push((what.clone(), "spirv-val", e));
                }
            }
            Err(e) => out.push((what.clone(), "spv", e)),
        }
        match glsl_text(&m, &info, stage, entry) {
            Ok(text) => {
                let name = format!("{n}.{suffix}");
                if let Some(e) = validate_with("glslangValidator", &[], dir, &name, text.as_bytes())
                {
                    out.push((what.clone(), "glslangValidator", e));
                }
            }
            Err(e) => out.push((what.clone(), "glsl", e)),
        }
        if let Err(e) = msl_text(&m, &info, stage, entry) {
            out.push((what.clone(), "msl", e));
        }
        if let Err(e) = hlsl_text(&m, &info, stage, entry) {
            out.push((what, "hlsl", e));
        }
    }
    out
}

#[test]
fn every_pipeline_translates_to_spirv_glsl_msl_and_hlsl_and_validates() {
    for tool in ["spirv-val", "glslangValidator"] {
        if !found(tool) {
            return skip(
                "naga's outputs validated",
                &format!("no {tool} (Debian: spirv-tools, glslang-tools)"),
            );
        }
    }
    let all = pipelines();
    assert!(all.len() > 100, "only {} pipelines", all.len());
    let dir = tempfile::tempdir().unwrap();
    let all_failed: Vec<(String, &str, String)> = all
        .par_iter()
        .enumerate()
        .flat_map_iter(|(n, p)| failures(p, dir.path(), n))
        .collect();
    let listed = |what: &str, backend: &str, (modules, b, _): &(&[&str], &str, &str)| {
        backend == *b
            && modules
                .iter()
                .any(|m| what.starts_with(&format!("{m}.wgsl ")))
    };
    // A listed limitation that no longer fails is a stale line.
    for entry in CANNOT {
        let hits = all_failed
            .iter()
            .filter(|(w, b, _)| listed(w, b, entry))
            .count();
        assert!(
            hits > 0,
            "CANNOT lists {} for {}, and every one passes",
            entry.1,
            entry.0.join(", ")
        );
    }
    let failed: Vec<_> = all_failed
        .into_iter()
        .filter(|(what, backend, _)| !CANNOT.iter().any(|e| listed(what, backend, e)))
        .collect();
    let shown: Vec<String> = failed
        .iter()
        .take(12)
        .map(|(what, backend, e)| {
            format!(
                "{what}: {backend}: {}",
                e.lines().take(3).collect::<Vec<_>>().join(" | ")
            )
        })
        .collect();
    assert!(
        failed.is_empty(),
        "{} failed of {} pipelines:\n{}",
        failed.len(),
        all.len(),
        shown.join("\n")
    );
}

#[test]
fn a_planted_invalid_glsl_and_spirv_fail_their_validators() {
    // The validators can fail: text that is not GLSL, and SPIR-V with its magic
    // number wrong.
    for tool in ["spirv-val", "glslangValidator"] {
        if !found(tool) {
            return skip("naga's outputs validated", &format!("no {tool}"));
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let bad_glsl =
        "#version 310 es\nlayout(local_size_x = 1) in;\nvoid main() { undeclared = 1; }\n";
    assert!(validate_with(
        "glslangValidator",
        &[],
        dir.path(),
        "bad.comp",
        bad_glsl.as_bytes()
    )
    .is_some());
    let p = &pipelines()[0];
    let (stage, entry, m) = modules(p).remove(0);
    let mut words = spirv(&m, &info(&m), stage, entry).unwrap();
    let args = ["--target-env", "vulkan1.1"];
    assert!(validate_with(
        "spirv-val",
        &args,
        dir.path(),
        "good.spv",
        bytemuck::cast_slice(&words)
    )
    .is_none());
    words[0] ^= 1;
    assert!(validate_with(
        "spirv-val",
        &args,
        dir.path(),
        "bad.spv",
        bytemuck::cast_slice(&words)
    )
    .is_some());
}
