//! Every pipeline lightbench creates, listed without a device: the module each is
//! built from, its entry point and the override constants it sets, chosen by the
//! same code that builds it (`PipelineKey::plan`, `listed_constants`). What
//! `lightbench kernels` writes, so that the exact kernels can be read, diffed,
//! ported, or compiled by another WebGPU implementation.

use super::pipelines::{KernelSpec, PipelineKey};
pub use super::raster::RenderState;
use super::texel::{NormalFormat, TexelOutput};
use super::tuning::DeviceTuning;
use super::vertex::VertexPoints;
use crate::kernel::features::{Features, Kernel, Numerics};
use crate::kernel::prune::{self, PruneError};
use crate::kernel::wgsl;
use crate::scene::Scene;

/// The kind of pipeline: compute, or the G-buffer pass's render pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stage {
    Compute,
    Render,
}

/// One pipeline as lightbench creates it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPipeline {
    /// The module's name in `wgsl::ALL` (its file is `<module>.wgsl`).
    pub module: &'static str,
    pub source: &'static str,
    pub stage: Stage,
    /// The entry point; for a render pipeline, the vertex stage's (`fragment`
    /// names the other).
    pub entry: &'static str,
    pub fragment: Option<&'static str>,
    /// A render pipeline's fixed state.
    pub render: Option<RenderState>,
    /// Every override the pipeline sets; the others keep their defaults.
    pub constants: Vec<(&'static str, f64)>,
    /// What it computes, in words.
    pub what: String,
}

/// A binding an entry point uses.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Binding {
    pub group: u32,
    pub binding: u32,
    /// `uniform`, `storage`, `texture`, `storage_texture` or `sampler`.
    pub kind: &'static str,
    /// `read` or `read_write` (`read` for uniforms, textures and samplers;
    /// storage textures say `write` where they are write-only).
    pub access: &'static str,
}

/// What the device sees of a compute pipeline once its constants are applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Reflection {
    pub bindings: Vec<Binding>,
    pub workgroup_size: [u32; 3],
    /// Whether the module uses subgroup builtins (WebGPU: `enable subgroups;`
    /// and the `subgroups` feature).
    pub subgroups: bool,
}

/// The name of a module in `wgsl::ALL`. Every module a pipeline is built from is
/// there (tests/suite/shaders.rs validates each), so a miss is a bug.
fn module_name(source: &str) -> &'static str {
    wgsl::ALL
        .iter()
        .find(|(_, s)| *s == source)
        .map(|(name, _)| *name)
        .expect("every pipeline's module is in wgsl::ALL")
}

fn planned(key: PipelineKey, tuning: &DeviceTuning, what: String) -> PlannedPipeline {
    let plan = key.plan(tuning);
    PlannedPipeline {
        module: module_name(plan.source),
        source: plan.source,
        stage: Stage::Compute,
        entry: plan.entry,
        fragment: None,
        render: None,
        constants: plan.constants,
        what,
    }
}

/// The lighting pipelines for `scene`: per vertex (over a job of `items`
/// points, one pipeline per count in `points`) and per texel (both outputs, at
/// the default workgroup), uber and specialized, every numerics variant, and
/// the passes of a light loop split past a device's loop budget.
pub fn scene_pipelines(
    scene: &Scene,
    items: usize,
    points: &[VertexPoints],
    tuning: &DeviceTuning,
) -> Vec<PlannedPipeline> {
    let features = Features::of(scene);
    let side = crate::gpu::TexelOptions::default().workgroup;
    let mut out = Vec::new();
    for kernel in [Kernel::Uber, Kernel::Specialized] {
        let spec = KernelSpec::of(kernel, &features);
        let tier =
            |per: u32| wgsl::unroll_tier(spec.features(), per, items, tuning.spell_out_min_items);
        for numerics in Numerics::ALL {
            let name = |what: &str| format!("{what} {}/{}", spec.describe(), numerics.name());
            for &p in points {
                let key = PipelineKey::Vertex(spec, numerics, p, tier(p.count()));
                out.push(planned(
                    key,
                    tuning,
                    name(&format!("vertex x{}", p.count())),
                ));
            }
            out.push(planned(
                PipelineKey::VertexPass(spec, numerics),
                tuning,
                name("vertex pass"),
            ));
            for output in [TexelOutput::Rgba32Float, TexelOutput::Rgba8Unorm] {
                let key = PipelineKey::Texel(output, side, spec, numerics, tier(1));
                out.push(planned(key, tuning, name(&format!("texel {output:?}"))));
                let key = PipelineKey::TexelPass(output, side, spec, numerics);
                out.push(planned(
                    key,
                    tuning,
                    name(&format!("texel pass {output:?}")),
                ));
            }
        }
    }
    out.extend(culled_pipelines(&features, tuning));
    out
}

/// The culled shading and list building for a scene of these features, at the
/// default bin size.
fn culled_pipelines(features: &Features, tuning: &DeviceTuning) -> Vec<PlannedPipeline> {
    let bin_points = crate::cull::BIN_POINTS as u32;
    let constants = super::culled::listed_constants(features, bin_points, tuning);
    let spec = KernelSpec::Specialized(*features).describe();
    let mut out: Vec<PlannedPipeline> = [wgsl::LISTED_ENTRY, wgsl::TILED_ENTRY]
        .into_iter()
        .map(|entry| PlannedPipeline {
            module: "listed",
            source: wgsl::LISTED,
            stage: Stage::Compute,
            entry,
            fragment: None,
            render: None,
            constants: constants.clone(),
            what: format!("culled shading {spec}, {bin_points} points a bin"),
        })
        .collect();
    for entry in [
        wgsl::CULL_SEARCH_ENTRY,
        wgsl::CULL_WRITE_ENTRY,
        wgsl::CULL_TILE_BOUNDS_ENTRY,
    ] {
        out.push(fixed(
            "cull_lists",
            wgsl::CULL_LISTS,
            entry,
            vec![],
            "light lists",
        ));
    }
    out
}

fn fixed(
    module: &'static str,
    source: &'static str,
    entry: &'static str,
    constants: Vec<(&'static str, f64)>,
    what: &str,
) -> PlannedPipeline {
    PlannedPipeline {
        module,
        source,
        stage: Stage::Compute,
        entry,
        fragment: None,
        render: None,
        constants,
        what: what.to_string(),
    }
}

/// The pipelines every device gets whatever the scene: the behaviour probes,
/// the roofline kernels, one per WGSL builtin, and the G-buffer pass.
pub fn device_pipelines() -> Vec<PlannedPipeline> {
    let compensated = crate::kernel::layout::NUMERICS_COMPENSATED;
    let probe = vec![("NUMERICS", f64::from(compensated))];
    let fma = vec![(
        wgsl::ROOFLINE_FMA_STEPS,
        f64::from(super::roofline::FMA_STEPS),
    )];
    let mut out = vec![
        fixed(
            "probe",
            wgsl::PROBE,
            wgsl::PROBE_ENTRY,
            probe.clone(),
            "device probe",
        ),
        fixed(
            "probe",
            wgsl::PROBE,
            "probe_loop_budget",
            probe,
            "loop budget probe",
        ),
        fixed(
            "roofline",
            wgsl::ROOFLINE,
            wgsl::ROOFLINE_COPY_ENTRY,
            fma.clone(),
            "copy roof",
        ),
        fixed(
            "roofline",
            wgsl::ROOFLINE,
            wgsl::ROOFLINE_FMA_ENTRY,
            fma,
            "fma roof",
        ),
        fixed(
            "roofline",
            wgsl::ROOFLINE,
            wgsl::ROOFLINE_COPY_TEXELS_ENTRY,
            vec![],
            "copy roof from textures",
        ),
    ];
    for code in 0..wgsl::BUILTIN_CODES {
        out.push(fixed(
            "builtins",
            wgsl::BUILTINS,
            wgsl::BUILTINS_ENTRY,
            vec![(wgsl::BUILTINS_OVERRIDE, f64::from(code))],
            &format!("builtin {code}"),
        ));
    }
    for normals in [NormalFormat::Rgba32Float, NormalFormat::Rgba16Float] {
        out.push(PlannedPipeline {
            module: "gbuffer",
            source: wgsl::GBUFFER,
            stage: Stage::Render,
            entry: wgsl::GBUFFER_VERTEX_ENTRY,
            fragment: Some(wgsl::GBUFFER_FRAGMENT_ENTRY),
            render: Some(super::raster::planned_state(normals)),
            constants: vec![],
            what: format!("G-buffer rasterization, {normals:?} normals"),
        });
    }
    out
}

/// The bindings, workgroup size and subgroup use of a compute pipeline (naga).
/// The bindings are those its entry point uses statically, whatever its
/// constants decide, as WebGPU counts them for a layout; the workgroup size is
/// the one its constants give.
pub fn reflect(p: &PlannedPipeline) -> Result<Reflection, PruneError> {
    let full = naga::front::wgsl::parse_str(p.source)
        .map_err(|e| PruneError::Parse(e.emit_to_string(p.source)))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&full)
    .map_err(|e| PruneError::Validation(e.to_string()))?;
    let index = full
        .entry_points
        .iter()
        .position(|e| e.name == p.entry)
        .ok_or_else(|| PruneError::Overrides(format!("no entry point {}", p.entry)))?;
    let uses = info.get_entry_point(index);
    let module = prune::specialize(p.source, p.entry, &p.constants)?;
    let ep = module
        .entry_points
        .iter()
        .find(|e| e.name == p.entry)
        .ok_or_else(|| PruneError::Overrides(format!("no entry point {}", p.entry)))?;
    let mut bindings: Vec<Binding> = full
        .global_variables
        .iter()
        .filter_map(|(handle, g)| {
            let rb = g.binding.as_ref()?;
            if uses[handle].is_empty() {
                return None;
            }
            let (kind, access) = binding_kind(&full, g);
            Some(Binding {
                group: rb.group,
                binding: rb.binding,
                kind,
                access,
            })
        })
        .collect();
    bindings.sort();
    let subgroups = ep.function.arguments.iter().any(|a| {
        matches!(
            a.binding,
            Some(naga::Binding::BuiltIn(
                naga::BuiltIn::SubgroupId
                    | naga::BuiltIn::SubgroupSize
                    | naga::BuiltIn::SubgroupInvocationId
                    | naga::BuiltIn::NumSubgroups
            ))
        )
    });
    Ok(Reflection {
        bindings,
        workgroup_size: ep.workgroup_size,
        subgroups,
    })
}

fn binding_kind(module: &naga::Module, g: &naga::GlobalVariable) -> (&'static str, &'static str) {
    use naga::{AddressSpace, ImageClass, StorageAccess, TypeInner};
    match g.space {
        AddressSpace::Uniform => ("uniform", "read"),
        AddressSpace::Storage { access } if access.contains(StorageAccess::STORE) => {
            ("storage", "read_write")
        }
        AddressSpace::Storage { .. } => ("storage", "read"),
        _ => match &module.types[g.ty].inner {
            TypeInner::Image {
                class: ImageClass::Storage { access, .. },
                ..
            } => {
                let read = access.contains(StorageAccess::LOAD);
                ("storage_texture", if read { "read_write" } else { "write" })
            }
            TypeInner::Sampler { .. } => ("sampler", "read"),
            _ => ("texture", "read"),
        },
    }
}
