//! `lightbench bench`: one timed, checked configuration.

use super::*;
use clap::Args;
use lightbench::kernel::features::Variant;
use lightbench::report::files::check_writable;
use lightbench::study::bench::{run_bench, BenchOptions};
use lightbench::Scene;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct BenchArgs {
    /// Scene file (JSON) [default: the built-in scene].
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// Points CSV file (header x,y,z,nx,ny,nz).
    #[arg(long, conflicts_with_all = ["mesh", "gltf"])]
    pub(crate) points: Option<PathBuf>,
    /// Vertices of the procedural torus, when no points, mesh or glTF are given.
    #[arg(long, default_value = "1048576", value_parser = lightbench::input::args::vertex_count,
          conflicts_with_all = ["points", "mesh", "gltf"])]
    pub(crate) vertices: usize,
    #[command(flatten)]
    pub(crate) inputs: MeshArgs,
    /// [default: gpu when an adapter exists, else cpu]
    #[arg(long, value_enum)]
    pub(crate) backend: Option<BackendArg>,
    #[arg(long, value_enum, default_value_t = KernelArg::Specialized)]
    pub(crate) kernel: KernelArg,
    #[arg(long, value_enum, default_value_t = NumericsArg::Precise)]
    pub(crate) numerics: NumericsArg,
    /// Timed runs after one warm-up (the median is reported).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub(crate) runs: u64,
    /// Also write the result as one JSON object (times in seconds, throughputs per second).
    #[arg(long)]
    pub(crate) json: Option<PathBuf>,
    /// Self-test of the check: the backend evaluates every attenuation this much
    /// too large (relative), so the sampled check must fail (exit 1).
    #[arg(long, hide = true)]
    pub(crate) plant_attenuation_error: Option<f32>,
    /// Time your own WGSL light function (docs/light-fns.md) beside the built-in
    /// specialized precise kernel, per light kind of the scene, on the gpu; every
    /// result is checked as `validate --light-fn` checks it.
    #[arg(long, value_name = "FILE.wgsl", conflicts_with_all = ["kernel", "numerics", "plant_attenuation_error"])]
    pub(crate) light_fn: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
}

pub(crate) fn run(args: &BenchArgs) -> anyhow::Result<()> {
    check_backend(
        args.backend,
        &[BackendArg::Cpu, BackendArg::CpuSimd, BackendArg::Gpu],
    )?;
    if let Some(json) = &args.json {
        check_writable(json)?;
    }
    // A light function is checked before anything is read or made.
    let light_fn = match &args.light_fn {
        Some(path) => {
            if args.backend.is_some_and(|b| b != BackendArg::Gpu) {
                return Err(
                    cli_error("--light-fn", "a light function runs on the gpu backend").into(),
                );
            }
            Some(lightbench::kernel::user::LightFn::load(path)?)
        }
        None => None,
    };
    let (scene, label, points) = if args.inputs.given() {
        let (scene, mesh) = load_scene_mesh(args.scene.as_deref(), &args.inputs)?;
        let source = args.inputs.mesh.as_ref().or(args.inputs.gltf.as_ref());
        let label = format!("{}", source.expect("a mesh").display());
        (scene, label, mesh.expect("a mesh").points)
    } else {
        let (scene, label) = match &args.scene {
            Some(path) => (
                Scene::from_file_with_preset(path, args.inputs.preset)?,
                path.display().to_string(),
            ),
            None => (
                lightbench::input::builtin::default_scene(),
                "built-in".to_string(),
            ),
        };
        (
            scene,
            label,
            match &args.points {
                Some(path) => read_points(path)?,
                None => lightbench::input::builtin::torus(args.vertices),
            },
        )
    };
    if let Some(f) = &light_fn {
        let gpu = gpu_for(Some(BackendArg::Gpu), &args.device)?.expect("the gpu");
        let r =
            lightbench::study::light_fn::bench(&gpu, f, &scene, &points, args.runs as usize, None)?;
        print!("{}", lightbench::report::text_bench::light_fn(&r));
        if let Some(json) = &args.json {
            write_json(json, &r)?;
        }
        return Ok(());
    }
    let gpu = gpu_for(args.backend, &args.device)?;
    let backend = backend(args.backend, gpu.as_ref());
    let options = BenchOptions {
        variant: Variant::new(args.kernel.kernel(), args.numerics.numerics()),
        runs: args.runs as usize,
        planted_attenuation_error: args.plant_attenuation_error,
        ..BenchOptions::default()
    };
    let result = run_bench(&scene, &label, &points, backend, &options)?;
    print!("{result}");
    if let Some(json) = &args.json {
        write_json(json, &result)?;
    }
    Ok(())
}
