//! The command line: one file per subcommand (its arguments and its run), the
//! argument groups they share (`options`) and input helpers (`inputs`).

mod adapters;
mod bench;
mod city;
mod compare;
mod diff;
mod eval;
mod inputs;
mod kernels;
mod main_job;
mod options;
mod render;
mod sweep;
mod validate;

pub(crate) use self::inputs::*;
pub(crate) use self::options::*;

use clap::{Parser, Subcommand};
use lightbench::report::files::write_atomically;
use lightbench::Error;
use std::io::Write;
use std::path::Path;

/// Evaluate light sources on the CPU and the GPU, and measure cost and error.
///
/// With no command, runs the main job: the built-in scene per vertex over a
/// procedural mesh and per texel over a rendered view; cost per vertex-light and
/// per texel-light of each light kind on cpu and gpu; each backend's error
/// against the f64 reference; and the rendered image as a PNG.
#[derive(Parser)]
#[command(name = "lightbench", version, args_conflicts_with_subcommands = true)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Option<Command>,
    /// The cpu-simd path: 16 (AVX-512), 8 (AVX2+FMA), sse2 (the baseline every
    /// x86-64 CPU has), or auto, the widest this CPU has. Every path gives the
    /// same colors; a path this CPU lacks is refused.
    #[arg(long, global = true, value_name = "auto|16|8|sse2", default_value = "auto", value_parser = simd_lanes)]
    pub(crate) simd_lanes: SimdLanes,
    #[command(flatten)]
    pub(crate) main: main_job::MainArgs,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Evaluate a scene at the points of a CSV file and write the colors as CSV.
    Eval(eval::EvalArgs),
    /// Render the built-in view (a ground plane and spheres) per texel to a PNG.
    Render(render::RenderArgs),
    /// Check every backend and kernel variant against error bounds derived from the
    /// WGSL accuracy rules, on the built-in extreme-case suite (and a scene of yours).
    /// Exit code 0 when every result is within its bound, 1 when one is not.
    Validate(validate::ValidateArgs),
    /// Time one configuration (scene, points, backend, kernel): kernel and wall time,
    /// upload and readback, vertex-lights per second, and the error of a checked sample.
    Bench(bench::BenchArgs),
    /// Cost against light count: brute force against bounded-error culling at each
    /// --cull-epsilon, with the max error against the unculled f64 reference.
    Sweep(sweep::SweepArgs),
    /// Write a generated many-light scene (street lamps over a ground mesh) and its
    /// points, for eval, bench and sweep.
    City(city::CityArgs),
    /// How far the presets' light models differ on one scene: max and mean
    /// difference per pair (f64 reference), and with --render an image per preset.
    Compare(compare::CompareArgs),
    /// Compare two runs of one workload (report.json, bench --json or report
    /// folders): every metric side by side with a verdict from both runs' spreads.
    /// Exit code 1 when something got slower or less accurate beyond --threshold.
    Diff(diff::DiffArgs),
    /// List every adapter wgpu finds, with the index --adapter takes, and the
    /// device tuning each would run with.
    Adapters,
    /// Write the WGSL a WebGPU implementation compiles for lightbench, and a
    /// manifest of every pipeline: module, entry point, override constants,
    /// bindings and workgroup size.
    Kernels(kernels::KernelsArgs),
}

/// A bad command-line value: `command line: LOCATION: MESSAGE`, exit status 2.
pub(crate) fn cli_error(location: &str, message: &str) -> Error {
    Error::Input(lightbench::InputError {
        file: "command line".into(),
        location: location.into(),
        message: message.into(),
    })
}

/// Writes `value` as pretty JSON through a temporary file, and says so.
pub(crate) fn write_json(path: &Path, value: &impl serde::Serialize) -> anyhow::Result<()> {
    write_atomically(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })?;
    println!("wrote {}", path.display());
    Ok(())
}

pub(crate) fn no_scene() -> Error {
    cli_error(
        "--scene",
        "a scene file is required (optional only with --gltf, whose lights it brings)",
    )
}

/// A `--simd-lanes` value: `None` for auto.
#[derive(Clone, Copy)]
pub(crate) struct SimdLanes(Option<lightbench::eval::cpu_simd::Width>);

fn simd_lanes(s: &str) -> Result<SimdLanes, String> {
    lightbench::eval::cpu_simd::Width::parse(s).map(SimdLanes)
}

impl Cli {
    /// Runs the chosen command (the main job when none is given).
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        lightbench::eval::cpu_simd::set_width(self.simd_lanes.0)
            .map_err(|e| cli_error("--simd-lanes", &e))?;
        match &self.command {
            Some(Command::Eval(args)) => eval::run(args),
            Some(Command::Render(args)) => render::run(args),
            Some(Command::Validate(args)) => validate::run(args),
            Some(Command::Bench(args)) => bench::run(args),
            Some(Command::Sweep(args)) => sweep::run(args),
            Some(Command::City(args)) => city::run(args),
            Some(Command::Compare(args)) => compare::run(args),
            Some(Command::Diff(args)) => diff::run(args),
            Some(Command::Adapters) => adapters::run(),
            Some(Command::Kernels(args)) => kernels::run(args),
            None => main_job::run(&self.main),
        }
    }
}
