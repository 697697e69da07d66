//! `lightbench validate`: every backend and variant against derived bounds.

use super::*;
use clap::Args;
use lightbench::eval::Backend;
use lightbench::gpu::describe_adapter;
use lightbench::report::files::check_writable;
use lightbench::study::validate::ValidateOptions;
use lightbench::Scene;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct ValidateArgs {
    /// Also validate this scene: random points around its camera and lights plus
    /// its own edge cases (cone edges, d near 0, grazing light).
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// Random points sampled for --scene.
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u64).range(0..=(1u64 << 22)))]
    pub(crate) samples: u64,
    /// With --mesh or --gltf, the scene is also validated at the mesh's vertices.
    #[command(flatten)]
    pub(crate) inputs: MeshArgs,
    /// Skip the built-in suite (only with --scene).
    #[arg(long, requires = "scene")]
    pub(crate) no_suite: bool,
    /// Backends to check [default: cpu and gpu; cpu only, with a notice, without an adapter].
    #[arg(long, value_enum, value_delimiter = ',')]
    pub(crate) backend: Vec<BackendArg>,
    /// Numerics variants, comma-separated [default: all].
    #[arg(long, value_enum, value_delimiter = ',')]
    pub(crate) numerics: Vec<NumericsArg>,
    /// Kernel shapes, comma-separated [default: both].
    #[arg(long, value_enum, value_delimiter = ',')]
    pub(crate) kernel: Vec<KernelArg>,
    /// Write every result (and the device probes) as JSON.
    #[arg(long)]
    pub(crate) json: Option<PathBuf>,
    /// Self-test of validate: the backends evaluate every attenuation this much too
    /// large (relative), so validate must fail.
    #[arg(long, hide = true)]
    pub(crate) plant_attenuation_error: Option<f32>,
    /// Validate your own WGSL light function instead of the built-in kernels:
    /// `fn user_light(light: UserLight, material: UserMaterial, p, n, v) -> vec3<f32>`
    /// (docs/light-fns.md), run on the gpu over the suite and --scene, against
    /// the f64 reference of the same models.
    #[arg(long, value_name = "FILE.wgsl", conflicts_with_all = ["backend", "numerics", "kernel", "plant_attenuation_error"])]
    pub(crate) light_fn: Option<PathBuf>,
    /// Measure each WGSL builtin the kernels use (pow, exp2, log2, inverseSqrt,
    /// sqrt, acos, cos, normalize, length, smoothstep, division, ldexp, frexp)
    /// on the gpu against f64, beside the WGSL specification's allowance.
    #[arg(long, conflicts_with_all = ["light_fn", "scene", "backend", "numerics", "kernel", "plant_attenuation_error"])]
    pub(crate) wgsl_builtins: bool,
    /// With --light-fn: the allowed error, relative to |reference| [default: 4×
    /// the half-width of the built-in precise kernel's derived bound].
    #[arg(long, requires = "light_fn", value_parser = lightbench::input::args::threshold)]
    pub(crate) tolerance: Option<f64>,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
}

/// `validate` found results outside their bounds (exit code 1).
#[derive(Debug, thiserror::Error)]
#[error("validate: {failed} of {total} results failed their bounds (listed above)")]
pub(crate) struct ValidationFailed {
    pub(crate) failed: usize,
    pub(crate) total: usize,
}

pub(crate) fn run(args: &ValidateArgs) -> anyhow::Result<()> {
    for &b in &args.backend {
        check_backend(
            Some(b),
            &[BackendArg::Cpu, BackendArg::CpuSimd, BackendArg::Gpu],
        )?;
    }
    if let Some(json) = &args.json {
        check_writable(json)?;
    }
    let (user, user_mesh) = if args.inputs.given() {
        let (scene, mesh) = load_scene_mesh(args.scene.as_deref(), &args.inputs)?;
        (Some(scene), mesh)
    } else {
        match &args.scene {
            Some(path) => (
                Some(Scene::from_file_with_preset(path, args.inputs.preset)?),
                None,
            ),
            None => (None, None),
        }
    };
    if args.wgsl_builtins {
        return builtins(args);
    }
    let (suite, own) = cases(args, user.as_ref(), user_mesh);
    if let Some(path) = &args.light_fn {
        // The suite's cases in the preset's models, the engines scene under it,
        // and the user's own scene.
        let preset = args
            .inputs
            .preset
            .or(user.as_ref().map(|s| s.preset))
            .unwrap_or(lightbench::scene::Preset::Lecture);
        let mut cases = lightbench::study::light_fn::cases_for(preset, suite);
        cases.extend(own);
        return light_fn(args, path, &cases);
    }
    let want = |b: BackendArg| args.backend.is_empty() || args.backend.contains(&b);
    let gpu = if !want(BackendArg::Gpu) {
        None
    } else if args.backend.contains(&BackendArg::Gpu) {
        gpu_for(Some(BackendArg::Gpu), &args.device)?
    } else {
        gpu_or_notice(&args.device)?
    };
    let mut backends = Vec::new();
    for (arg, b) in [
        (BackendArg::Cpu, Backend::Cpu),
        (BackendArg::CpuSimd, Backend::CpuSimd),
    ] {
        if want(arg) {
            backends.push(b);
        }
    }
    if let Some(g) = &gpu {
        backends.push(Backend::Gpu(g));
    }
    let mut options = ValidateOptions {
        planted_attenuation_error: args.plant_attenuation_error,
        ..ValidateOptions::default()
    };
    if !args.numerics.is_empty() {
        options.numerics = args.numerics.iter().map(|n| n.numerics()).collect();
        options.numerics.dedup();
    }
    if !args.kernel.is_empty() {
        options.kernels = args.kernel.iter().map(|k| k.kernel()).collect();
        options.kernels.dedup();
    }
    if let Some(g) = &gpu {
        println!(
            "validate: gpu {}; {}",
            describe_adapter(g.adapter_info()),
            g.tuning().describe()
        );
    }
    let cases: Vec<_> = suite.into_iter().chain(own).collect();
    let report = lightbench::study::validate::run(&cases, &backends, &options)?;
    print!("{report}");
    if let Some(json) = &args.json {
        write_json(json, &report)?;
    }
    let failed = report.failed();
    if failed > 0 {
        return Err(ValidationFailed {
            failed,
            total: report.results.len(),
        }
        .into());
    }
    Ok(())
}

/// The built-in suite (unless --no-suite), and apart from it the user's scene
/// with its edge points and, with a mesh, at the mesh's vertices.
fn cases(
    args: &ValidateArgs,
    user: Option<&lightbench::Scene>,
    mesh: Option<lightbench::input::mesh::Mesh>,
) -> (
    Vec<lightbench::input::suite::Case>,
    Vec<lightbench::input::suite::Case>,
) {
    let suite = if args.no_suite {
        Vec::new()
    } else {
        lightbench::study::validate::suite_cases()
    };
    let mut cases = Vec::new();
    if let Some(scene) = user {
        cases.push(lightbench::study::validate::scene_case(
            scene,
            args.samples as usize,
        ));
        if let Some(mesh) = mesh {
            cases.push(lightbench::input::suite::Case {
                name: "mesh",
                what: "the user's scene at the mesh's vertices",
                scene: scene.clone(),
                points: mesh.points,
                exact: None,
            });
        }
    }
    (suite, cases)
}

/// `--wgsl-builtins`: every builtin on the gpu against its allowance.
fn builtins(args: &ValidateArgs) -> anyhow::Result<()> {
    let gpu = gpu_for(Some(BackendArg::Gpu), &args.device)?.expect("the gpu");
    println!(
        "validate --wgsl-builtins: gpu {}",
        describe_adapter(gpu.adapter_info())
    );
    let report = lightbench::study::builtins::run(&gpu)?;
    print!("{}", lightbench::report::text_validate::builtins(&report));
    if let Some(json) = &args.json {
        write_json(json, &report)?;
    }
    Ok(())
}

/// `--light-fn`: the user's function on the gpu over `cases`; exit 1 when a
/// case fails.
fn light_fn(
    args: &ValidateArgs,
    path: &std::path::Path,
    cases: &[lightbench::input::suite::Case],
) -> anyhow::Result<()> {
    // The file is checked before any device work: a mistake is bad input.
    let f = lightbench::kernel::user::LightFn::load(path)?;
    let gpu = gpu_for(Some(BackendArg::Gpu), &args.device)?.expect("the gpu");
    println!(
        "validate {}: gpu {}",
        f.path,
        describe_adapter(gpu.adapter_info())
    );
    let report = lightbench::study::light_fn::run(cases, &gpu, &f, args.tolerance)?;
    print!("{}", lightbench::report::text_validate::light_fn(&report));
    if let Some(json) = &args.json {
        write_json(json, &report)?;
    }
    let failed = report.failed();
    if failed > 0 {
        return Err(lightbench::Error::Check(format!(
            "validate: {failed} of {} cases of {} failed (listed above)",
            report.results.len(),
            f.path
        ))
        .into());
    }
    Ok(())
}
