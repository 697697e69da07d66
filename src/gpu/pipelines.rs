//! The pipeline cache: each kernel built once per key, with its build time, from
//! a pruned module (`kernel::prune`) where pruning succeeds.

use super::*;

/// A pipeline: which kernel for which domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum PipelineKey {
    /// The last field: the unrolling tier (`wgsl::unroll_tier`).
    Vertex(KernelSpec, Numerics, VertexPoints, usize),
    /// One pass of a split per-vertex light loop.
    VertexPass(KernelSpec, Numerics),
    Texel(TexelOutput, u32, KernelSpec, Numerics, usize),
    /// One pass of a split per-texel light loop.
    TexelPass(TexelOutput, u32, KernelSpec, Numerics),
}

#[derive(Clone)]
pub(super) struct Built {
    pub(super) pipeline: wgpu::ComputePipeline,
    /// Wall time of create_compute_pipeline (some drivers compile later, at the
    /// first dispatch: see the main job's first-dispatch time).
    pub(super) compile: Duration,
}

/// What a pipeline compiles for a scene: the uber kernel, whose one choice is
/// where its lights come from (the uniform copy where the scene's lights fit it:
/// `Features::uniform_lights`), or the kernel specialized to the scene's features.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum KernelSpec {
    Uber { uniform_lights: bool },
    Specialized(Features),
}

impl KernelSpec {
    pub(super) fn of(kernel: Kernel, features: &Features) -> KernelSpec {
        match kernel {
            Kernel::Uber => KernelSpec::Uber {
                uniform_lights: features.uniform_lights,
            },
            Kernel::Specialized => KernelSpec::Specialized(*features),
        }
    }

    /// The specialized kernel's features; `None` for the uber kernel.
    pub(super) fn features(&self) -> Option<&Features> {
        match self {
            KernelSpec::Uber { .. } => None,
            KernelSpec::Specialized(f) => Some(f),
        }
    }

    /// The `override` values this kernel compiles with (NUMERICS aside).
    pub(super) fn overrides(&self) -> Vec<(&'static str, f64)> {
        match self {
            KernelSpec::Uber { uniform_lights } => {
                vec![("UNIFORM_LIGHTS", f64::from(u8::from(*uniform_lights)))]
            }
            KernelSpec::Specialized(f) => f.overrides(),
        }
    }

    pub(super) fn describe(&self) -> String {
        match self {
            KernelSpec::Uber {
                uniform_lights: true,
            } => "uber".to_string(),
            KernelSpec::Uber {
                uniform_lights: false,
            } => "uber [storage lights]".to_string(),
            KernelSpec::Specialized(f) => format!("specialized [{}]", f.describe()),
        }
    }
}

/// What a lighting pipeline is built from, device-free: the file it is named by,
/// the assembled module, the entry point and every override it sets.
pub(super) struct SourcePlan {
    pub(super) label: &'static str,
    pub(super) source: &'static str,
    pub(super) entry: &'static str,
    pub(super) constants: Vec<(&'static str, f64)>,
}

impl PipelineKey {
    /// The module, entry point and overrides of this key's pipeline with
    /// `tuning`: the one place they are chosen, for building it on a device and
    /// for listing it (`lightbench kernels`).
    pub(super) fn plan(&self, tuning: &DeviceTuning) -> SourcePlan {
        let (label, source, entry, spec, side, numerics) = match *self {
            PipelineKey::Vertex(f, numerics, points, tier) => (
                "vertex.wgsl",
                vertex_source(tuning, numerics, tier),
                points.entry(),
                f,
                None,
                numerics,
            ),
            PipelineKey::VertexPass(f, numerics) => (
                "vertex_pass.wgsl",
                if numerics.f16_vertex_normals() {
                    wgsl::VERTEX_PASS_F16_NORMALS
                } else {
                    wgsl::VERTEX_PASS
                },
                wgsl::VERTEX_PASS_ENTRY,
                f,
                None,
                numerics,
            ),
            PipelineKey::Texel(output, side, f, numerics, tier) => (
                "texel.wgsl",
                output.source(tier),
                wgsl::TEXEL_ENTRY,
                f,
                Some(side),
                numerics,
            ),
            PipelineKey::TexelPass(output, side, f, numerics) => (
                "texel_pass.wgsl",
                output.pass_source(),
                wgsl::TEXEL_PASS_ENTRY,
                f,
                Some(side),
                numerics,
            ),
        };
        let mut constants = spec.overrides();
        constants.push(("NUMERICS", f64::from(numerics.code())));
        constants.extend(tuning.branch_form_overrides());
        if let Some(side) = side {
            constants.push((wgsl::TEXEL_WORKGROUP_OVERRIDE, f64::from(side)));
        }
        SourcePlan {
            label,
            source,
            entry,
            constants,
        }
    }
}

/// The per-vertex module for `numerics` with `tuning`'s index and inputs,
/// spelling out the light loops of tier `tier` ([`wgsl::unroll_tier`]).
pub(super) fn vertex_source(
    tuning: &DeviceTuning,
    numerics: Numerics,
    tier: usize,
) -> &'static str {
    let column = wgsl::vertex_column(
        numerics.f16_vertex_normals(),
        tuning.subgroup_index,
        tuning.texture_inputs,
    );
    wgsl::VERTEX_UNROLLED[tier][column]
}

/// A compute pipeline for `entry` of `source`; `layout: None` derives the bind
/// group layout from the shader.
pub(super) fn build_pipeline(
    device: &wgpu::Device,
    layout: Option<&wgpu::BindGroupLayout>,
    label: &str,
    source: &str,
    entry: &str,
    constants: &[(&str, f64)],
) -> wgpu::ComputePipeline {
    let pipeline_layout = layout.map(|layout| {
        device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(layout)],
            immediate_size: 0,
        })
    });
    // The module with its overrides applied and its dead branches pruned: the
    // same code, its pipeline built 6-30× as fast on lavapipe (kernel/prune.rs).
    // Should that fail, wgpu gets the WGSL and says what is wrong in its own terms.
    let (source, constants) = match prune::specialize(source, entry, constants) {
        Ok(module) => (wgpu::ShaderSource::Naga(Cow::Owned(module)), &[][..]),
        Err(_) => (wgpu::ShaderSource::Wgsl(source.into()), constants),
    };
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source,
    });
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: pipeline_layout.as_ref(),
        module: &module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants,
            ..Default::default()
        },
        cache: None,
    })
}

impl Gpu {
    /// Drops every cached lighting pipeline, for a device-level choice that is
    /// not part of their keys (`set_branch_free_ranges`, `set_subgroup_index`,
    /// `set_texture_inputs`).
    pub(super) fn clear_pipelines(&mut self) {
        self.pipelines
            .get_mut()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
        self.culled
            .get_mut()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
    }

    /// The pipeline for `key`, built now (returning its build time) or cached.
    pub(super) fn pipeline(
        &self,
        key: PipelineKey,
    ) -> Result<(wgpu::ComputePipeline, Option<Duration>)> {
        let mut cache = self.pipelines.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(b) = cache.get(&key) {
            return Ok((b.pipeline.clone(), None));
        }
        let layout = match key {
            PipelineKey::Vertex(_, numerics, _, _) => self.vertex_layout(numerics),
            PipelineKey::VertexPass(_, numerics) => {
                &self.vertex_pass_layouts[usize::from(numerics.f16_vertex_normals())]
            }
            PipelineKey::Texel(output, ..) => &self.texel_layouts[output.index()],
            PipelineKey::TexelPass(output, ..) => &self.texel_pass_layouts[output.index()],
        };
        let SourcePlan {
            label,
            source,
            entry,
            constants,
        } = key.plan(&self.tuning);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let start = Instant::now();
        let source = self.injected_source(source);
        let pipeline = build_pipeline(
            &self.device,
            Some(layout),
            label,
            &source,
            entry,
            &constants,
        );
        let compile = start.elapsed();
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::gpu(
                GpuFault::Validation,
                format!(
                    "building the {label} pipeline failed: {}",
                    one_line(&e.to_string())
                ),
            ));
        }
        cache.insert(
            key,
            Built {
                pipeline: pipeline.clone(),
                compile,
            },
        );
        Ok((pipeline, Some(compile)))
    }

    /// Build times of every pipeline built so far: (description, time).
    pub fn compile_times(&self) -> Vec<(String, Duration)> {
        let cache = self.pipelines.lock().unwrap_or_else(|p| p.into_inner());
        let mut v: Vec<(String, Duration)> = cache
            .iter()
            .map(|(k, b)| {
                let what = KernelSpec::describe;
                let name = match k {
                    PipelineKey::Vertex(f, n, p, t) => {
                        let spelled = wgsl::UNROLL_TIERS[*t];
                        format!(
                            "vertex {}/{} x{} spelled {spelled}",
                            what(f),
                            n.name(),
                            p.count()
                        )
                    }
                    PipelineKey::VertexPass(f, n) => {
                        format!("vertex pass {}/{}", what(f), n.name())
                    }
                    PipelineKey::Texel(o, side, f, n, t) => {
                        let spelled = wgsl::UNROLL_TIERS[*t];
                        format!(
                            "texel {o:?} {side}x{side} {}/{} spelled {spelled}",
                            what(f),
                            n.name()
                        )
                    }
                    PipelineKey::TexelPass(o, side, f, n) => {
                        format!("texel pass {o:?} {side}x{side} {}/{}", what(f), n.name())
                    }
                };
                (name, b.compile)
            })
            .collect();
        v.sort();
        v
    }

    /// A pipeline for `entry` of a standalone module (the probes), with its bind
    /// group layout derived from the shader; call inside an error scope.
    pub(super) fn auto_pipeline(
        &self,
        label: &str,
        source: &str,
        entry: &str,
        constants: &[(&str, f64)],
    ) -> wgpu::ComputePipeline {
        build_pipeline(&self.device, None, label, source, entry, constants)
    }
}
