//! `lightbench kernels`: the exact WGSL a WebGPU implementation compiles for
//! lightbench, and a manifest of every pipeline (docs/commands.md).

use clap::Args;
use lightbench::Scene;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct KernelsArgs {
    /// Scene files (JSON), repeatable or comma-separated [default: the built-in
    /// scenes: the main job's default and single-kind scenes and the presets'].
    #[arg(long, value_delimiter = ',')]
    pub(crate) scene: Vec<PathBuf>,
    /// Folder for the modules (`<module>.wgsl`) and `manifest.json`.
    #[arg(long, default_value = "lightbench-kernels")]
    pub(crate) out: PathBuf,
    /// The per-vertex job size, which decides how many lights of a kind the
    /// specialized kernels spell out (8, 16 or 32).
    #[arg(long, default_value_t = lightbench::study::kernels::DEFAULT_ITEMS, value_parser = lightbench::input::args::vertex_count)]
    pub(crate) vertices: usize,
}

pub(crate) fn run(args: &KernelsArgs) -> anyhow::Result<()> {
    use lightbench::study::kernels;
    let scenes: Vec<(String, Scene)> = if args.scene.is_empty() {
        kernels::builtin_scenes()
    } else {
        let mut v = Vec::new();
        for path in &args.scene {
            v.push((path.display().to_string(), Scene::from_file(path)?));
        }
        v
    };
    let set = kernels::run(&scenes, args.vertices)?;
    let bytes = lightbench::report::kernels::write(&args.out, &set)?;
    let subgroup = set.modules.iter().filter(|m| m.subgroups).count();
    println!(
        "wrote {}: {} modules ({subgroup} using subgroups), {} pipelines for {} scenes on {} classes of device, {:.1} MB",
        args.out.display(),
        set.modules.len(),
        set.pipelines.len(),
        scenes.len(),
        lightbench::gpu::DeviceTuning::classes().len(),
        bytes as f64 / 1e6
    );
    Ok(())
}
