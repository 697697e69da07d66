//! What a WebGPU implementation compiles for lightbench: every module a set of
//! scenes' pipelines is built from, as WGSL, and every pipeline with its entry
//! point, override constants, bindings and workgroup size (`lightbench kernels`).
//!
//! Each module is written as assembled (`kernel::wgsl`), before naga applies any
//! override, in its WebGPU form: a module that uses subgroup builtins starts with
//! `enable subgroups;`, which WGSL requires and Tint enforces. lightbench hands
//! naga the same text without the directive, since naga 30 does not implement
//! it yet (it refuses the directive) and takes subgroup builtins without it.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::error::{Error, GpuFault, Result};
use crate::gpu::{self, DeviceTuning, PlannedPipeline, Stage, VertexPoints};
use crate::input::builtin::{self, Kind};
use crate::scene::Scene;
use crate::study::provenance::Provenance;

/// The per-vertex job size the tiers are chosen for: the main job's.
pub const DEFAULT_ITEMS: usize = 1 << 20;

/// A module as a WebGPU implementation receives it.
#[derive(Debug, Clone, Serialize)]
pub struct KernelModule {
    /// `<name>.wgsl`, the name from `kernel::wgsl::ALL`.
    pub file: String,
    #[serde(skip)]
    pub source: String,
    /// It uses subgroup builtins: the device needs the `subgroups` feature.
    pub subgroups: bool,
}

/// A binding as the manifest lists it.
#[derive(Debug, Clone, Serialize)]
pub struct ManifestBinding {
    pub group: u32,
    pub binding: u32,
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub access: &'static str,
}

/// A render pipeline's fixed state, in WebGPU's names.
#[derive(Debug, Clone, Serialize)]
pub struct ManifestRender {
    /// Each buffer: its stride in bytes and its one `float32x4` attribute's location.
    pub vertex_buffers: Vec<ManifestVertexBuffer>,
    pub targets: Vec<&'static str>,
    pub depth: &'static str,
}

#[derive(Debug, Clone, Serialize)]
pub struct ManifestVertexBuffer {
    pub stride: u32,
    pub location: u32,
    pub format: &'static str,
}

/// One pipeline lightbench would create.
#[derive(Debug, Clone, Serialize)]
pub struct KernelPipeline {
    /// The module's file.
    pub module: String,
    /// `compute` or `render`.
    pub stage: &'static str,
    pub entry: &'static str,
    /// A render pipeline's fragment entry point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fragment: Option<&'static str>,
    /// A render pipeline's vertex buffers, colour targets and depth format.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub render: Option<ManifestRender>,
    /// Every override the pipeline sets, by name; the rest keep their defaults.
    pub constants: BTreeMap<&'static str, f64>,
    /// The bindings the entry point uses (compute pipelines).
    pub bindings: Vec<ManifestBinding>,
    /// The workgroup size with the constants applied (compute pipelines).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub workgroup_size: Option<[u32; 3]>,
    /// What it computes.
    pub what: String,
    /// The scenes whose runs create it.
    pub scenes: Vec<String>,
    /// The classes of device whose tuning selects it (`DeviceTuning::classes`).
    pub devices: Vec<String>,
}

/// Everything `lightbench kernels` writes.
#[derive(Debug, Clone, Serialize)]
pub struct KernelSet {
    #[serde(flatten)]
    pub provenance: Provenance,
    /// The per-vertex job size the light-loop tiers were chosen for.
    pub items: usize,
    pub modules: Vec<KernelModule>,
    pub pipelines: Vec<KernelPipeline>,
}

/// The built-in scenes: the main job's default scene and its single-kind scenes
/// at 8 lights, 16 and 32 point lights (the larger spelled-out tiers), and the
/// presets' scene.
pub fn builtin_scenes() -> Vec<(String, Scene)> {
    let base = builtin::default_scene();
    let mut scenes = vec![("default".to_string(), base.clone())];
    for kind in Kind::ALL {
        let name = format!("{} x8", kind.name());
        scenes.push((name, builtin::single_kind_scene(&base, kind, 8)));
    }
    for n in [16, 32] {
        let name = format!("point x{n}");
        scenes.push((name, builtin::single_kind_scene(&base, Kind::Point, n)));
    }
    scenes.push((
        "engines".to_string(),
        builtin::engines_scene(crate::scene::Preset::Lecture),
    ));
    scenes
}

/// Every pipeline `scenes` create over jobs of `items` points, on every class of
/// device, with the modules they are built from; duplicates merged.
pub fn run(scenes: &[(String, Scene)], items: usize) -> Result<KernelSet> {
    let mut planned: Vec<(PlannedPipeline, String, &'static str)> = Vec::new();
    for (class, tuning) in DeviceTuning::classes() {
        for (i, (name, scene)) in scenes.iter().enumerate() {
            // More points an invocation for the first scene alone: the entry
            // points are the same for every scene.
            let points: &[VertexPoints] = if i == 0 {
                &[VertexPoints::One, VertexPoints::Two, VertexPoints::Four]
            } else {
                &[VertexPoints::One]
            };
            for p in gpu::scene_pipelines(scene, items, points, &tuning) {
                planned.push((p, name.clone(), class));
            }
        }
        for p in gpu::device_pipelines() {
            planned.push((p, "every run".to_string(), class));
        }
    }
    let mut pipelines: Vec<KernelPipeline> = Vec::new();
    let mut index: BTreeMap<String, usize> = BTreeMap::new();
    for (p, scene, class) in planned {
        let key = format!("{}|{}|{:?}|{:?}", p.module, p.entry, p.constants, p.render);
        if let Some(&i) = index.get(&key) {
            add_once(&mut pipelines[i].scenes, scene);
            add_once(&mut pipelines[i].devices, class.to_string());
            continue;
        }
        index.insert(key, pipelines.len());
        let mut k = describe(&p)?;
        k.scenes.push(scene);
        k.devices.push(class.to_string());
        pipelines.push(k);
    }
    let mut modules: Vec<KernelModule> = Vec::new();
    for p in &pipelines {
        if modules.iter().all(|m| m.file != p.module) {
            modules.push(module_of(&p.module));
        }
    }
    modules.sort_by(|a, b| a.file.cmp(&b.file));
    Ok(KernelSet {
        provenance: Provenance::now("kernels", None),
        items,
        modules,
        pipelines,
    })
}

fn add_once(list: &mut Vec<String>, item: String) {
    if !list.contains(&item) {
        list.push(item);
    }
}

/// A planned pipeline with its reflection, for the manifest.
fn describe(p: &PlannedPipeline) -> Result<KernelPipeline> {
    let (bindings, workgroup_size) = match p.stage {
        Stage::Compute => {
            let r = gpu::reflect(p).map_err(|e| {
                Error::gpu(
                    GpuFault::Validation,
                    format!("{}.wgsl, {}: {e}", p.module, p.entry),
                )
            })?;
            let bindings = r
                .bindings
                .iter()
                .map(|b| ManifestBinding {
                    group: b.group,
                    binding: b.binding,
                    kind: b.kind,
                    access: b.access,
                })
                .collect();
            (bindings, Some(r.workgroup_size))
        }
        Stage::Render => (Vec::new(), None),
    };
    Ok(KernelPipeline {
        module: format!("{}.wgsl", p.module),
        stage: match p.stage {
            Stage::Compute => "compute",
            Stage::Render => "render",
        },
        entry: p.entry,
        fragment: p.fragment,
        render: p.render.as_ref().map(|r| ManifestRender {
            vertex_buffers: r
                .vertex_buffers
                .iter()
                .map(|&(stride, location)| ManifestVertexBuffer {
                    stride,
                    location,
                    format: "float32x4",
                })
                .collect(),
            targets: r.targets.clone(),
            depth: r.depth,
        }),
        constants: p.constants.iter().copied().collect(),
        bindings,
        workgroup_size,
        what: p.what.clone(),
        scenes: Vec::new(),
        devices: Vec::new(),
    })
}

/// Whether WGSL text uses a subgroup builtin.
pub fn uses_subgroups(source: &str) -> bool {
    source.contains("@builtin(subgroup_")
}

/// A module's WebGPU form: `enable subgroups;` first where it uses them.
pub fn webgpu_source(source: &str) -> String {
    if uses_subgroups(source) {
        format!("enable subgroups;\n\n{source}")
    } else {
        source.to_string()
    }
}

fn module_of(file: &str) -> KernelModule {
    let name = file.trim_end_matches(".wgsl");
    let source = crate::kernel::wgsl::ALL
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
        .expect("a planned module is in wgsl::ALL");
    KernelModule {
        file: file.to_string(),
        source: webgpu_source(source),
        subgroups: uses_subgroups(source),
    }
}
