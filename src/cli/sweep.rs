//! `lightbench sweep`: cost and error against light count, brute force and culled.

use super::*;
use clap::Args;
use lightbench::gpu::describe_adapter;
use lightbench::Scene;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct SweepArgs {
    /// Scene file (JSON) whose first N lights each row uses [default: the city
    /// generator, N street lamps over a ground of --vertices vertices].
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// Points CSV file, with --scene.
    #[arg(long)]
    pub(crate) points: Option<PathBuf>,
    /// Vertices: the city's ground, or the procedural torus with --scene.
    #[arg(long, default_value = "1048576", value_parser = lightbench::input::args::vertex_count,
          conflicts_with = "points")]
    pub(crate) vertices: usize,
    /// Light counts, comma-separated (up to 1048576).
    #[arg(long, value_delimiter = ',', default_value = "1,4,16,64,256,1024,4096",
          value_parser = clap::value_parser!(u64).range(1..=(1u64 << 20)))]
    pub(crate) lights: Vec<u64>,
    /// Error budgets ε (absolute, per channel, linear color), comma-separated.
    #[arg(long = "cull-epsilon", value_delimiter = ',', default_value = "1e-2,1e-3,1e-4", value_parser = lightbench::input::args::epsilon)]
    pub(crate) cull_epsilon: Vec<f64>,
    /// Seed of the city generator.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// The city's lamps: streets (polynomial tails) or grid (one windowed lamp,
    /// range 3, per unit cell, 0.3 above flat ground).
    #[arg(long, value_enum, default_value_t = LayoutArg::Streets)]
    pub(crate) layout: LayoutArg,
    /// Brute force estimated above this (seconds, or 90s, 2m) is estimated from a
    /// subsample of the points, not run, and marked as an estimate.
    #[arg(long, default_value = "60", value_parser = lightbench::input::args::seconds)]
    pub(crate) brute_budget: std::time::Duration,
    /// Points per Morton bin (per vertex): smaller bins keep shorter lists and
    /// cost more of them to build.
    #[arg(long, default_value_t = lightbench::cull::BIN_POINTS as u64, value_parser = clap::value_parser!(u64).range(1..=65536))]
    pub(crate) bin_points: u64,
    /// Timed runs per configuration (the median is reported).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub(crate) runs: u64,
    /// Points whose error against the f64 reference is measured, spread evenly.
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u64).range(1..=(1u64 << 24)))]
    pub(crate) sample: u64,
    /// Output folder: sweep.json, sweep.csv, time_vs_lights.svg, error_vs_time.svg.
    #[arg(long, default_value = "lightbench-sweep")]
    pub(crate) out: PathBuf,
    /// [default: gpu when an adapter exists, else cpu]
    #[arg(long, value_enum)]
    pub(crate) backend: Option<BackendArg>,
    /// vertex: Morton bins of points; texel: the points laid out row-major as a
    /// G-buffer ⌈√N⌉ wide (the city's ground grid), culled by 16×16 tiles.
    #[arg(long, value_enum, default_value_t = DomainArg::Vertex)]
    pub(crate) domain: DomainArg,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
}

pub(crate) fn run(args: &SweepArgs) -> anyhow::Result<()> {
    use lightbench::report::sweep::{format_row, write, SWEEP_FILES};
    use lightbench::study::sweep::{self, SweepInput, SweepOptions};
    check_backend(args.backend, &[BackendArg::Cpu, BackendArg::Gpu])?;
    // Before any work: the folder must be new or a sweep's own.
    lightbench::report::files::check_replaceable(&args.out, &SWEEP_FILES)?;
    let input = match &args.scene {
        None if args.points.is_some() => {
            return Err(cli_error(
                "--points",
                "the city generator makes its own ground (--vertices N); give --scene to sweep your own points",
            )
            .into())
        }
        None => SweepInput::City {
            points: args.vertices,
            seed: args.seed,
            layout: args.layout.layout(),
        },
        Some(path) => SweepInput::Scene {
            scene: Box::new(Scene::from_file(path)?),
            points: match &args.points {
                Some(p) => read_points(p)?,
                None => lightbench::input::builtin::torus(args.vertices),
            },
        },
    };
    let options = SweepOptions {
        domain: args.domain.domain(),
        lights: args.lights.iter().map(|&n| n as usize).collect(),
        epsilons: args.cull_epsilon.clone(),
        runs: args.runs as usize,
        sample: args.sample as usize,
        brute_budget: args.brute_budget,
        bin_points: args.bin_points as usize,
    };
    let gpu = gpu_for(args.backend, &args.device)?;
    let backend = backend(args.backend, gpu.as_ref());
    let name = match &gpu {
        Some(g) => format!(
            "gpu ({}; {})",
            describe_adapter(g.adapter_info()),
            g.tuning().describe()
        ),
        None => "cpu".to_string(),
    };
    eprintln!("lightbench sweep: {name}, specialized/precise, output transfer none (errors in linear color)");
    let rows = sweep::run(&input, backend, &options, |r| println!("{}", format_row(r)))?;
    let provenance = lightbench::study::provenance::Provenance::now("sweep", backend.gpu());
    lightbench::report::files::write_dir_atomically(&args.out, &SWEEP_FILES, |tmp| {
        write(tmp, &provenance, &rows)
    })?;
    eprintln!("lightbench sweep: wrote {}", args.out.display());
    Ok(())
}
