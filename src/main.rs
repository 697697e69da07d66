//! The `lightbench` command: a thin layer over the library.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, Parser, Subcommand, ValueEnum};
use lightbench::job::{run_main_job, MainJobOptions};
use lightbench::output::{write_atomically, write_colors_csv, CsvFloat};
use lightbench::{cpu, reference, Error, Gpu, Points, Scene};

/// Evaluate light sources on the CPU and the GPU, and measure cost and error.
///
/// With no command, runs the main job: the built-in scene over a procedural mesh,
/// cost per vertex-light of each light kind on cpu and gpu, and each backend's
/// error against the f64 reference.
#[derive(Parser)]
#[command(name = "lightbench", version, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    main: MainArgs,
}

#[derive(Args)]
struct MainArgs {
    /// Vertices of the procedural mesh (at most 2^26: the job holds ~100 bytes a vertex).
    #[arg(long, default_value_t = 1 << 20, value_parser = clap::value_parser!(u64).range(1..=(1u64 << 26)))]
    vertices: u64,
    /// Timed runs per measurement (the median is reported).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    runs: u64,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate a scene at the points of a CSV file and write the colors as CSV.
    Eval(EvalArgs),
}

#[derive(Args)]
struct EvalArgs {
    /// Scene file (JSON).
    #[arg(long)]
    scene: PathBuf,
    /// Points file: CSV with header x,y,z,nx,ny,nz.
    #[arg(long)]
    points: PathBuf,
    /// Evaluator [default: gpu when an adapter exists, else cpu].
    #[arg(long, value_enum)]
    backend: Option<Backend>,
    /// Output CSV (header r,g,b); standard output when absent.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// f64 scalar reference.
    Reference,
    /// f32 on the CPU, parallel.
    Cpu,
    /// WGSL compute kernel through wgpu.
    Gpu,
}

/// The GPU for a default backend choice: `None`, with a notice, when there is none.
fn gpu_or_notice() -> Option<Gpu> {
    match Gpu::new() {
        Ok(gpu) => Some(gpu),
        Err(e) => {
            eprintln!("lightbench: {e}\nlightbench: using the cpu backend");
            None
        }
    }
}

fn emit<T: CsvFloat>(out: &Option<PathBuf>, colors: &[[T; 3]]) -> anyhow::Result<()> {
    match out {
        Some(path) => Ok(write_atomically(path, |w| write_colors_csv(w, colors))?),
        None => {
            let stdout = std::io::stdout();
            let mut w = std::io::BufWriter::with_capacity(1 << 20, stdout.lock());
            let written = write_colors_csv(&mut w, colors).and_then(|_| w.flush());
            match written {
                // A closed pipe (`| head`) is the reader's choice, not a failure.
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
                r => r.context("writing to standard output"),
            }
        }
    }
}

fn eval(args: &EvalArgs) -> anyhow::Result<()> {
    let scene = Scene::from_file(&args.scene)?;
    let points = Points::from_csv_file(&args.points)?;
    let gpu = match args.backend {
        Some(Backend::Gpu) => Some(Gpu::new()?),
        None => gpu_or_notice(),
        Some(_) => None,
    };
    match (args.backend, gpu) {
        (Some(Backend::Reference), _) => emit(&args.out, &reference::evaluate(&scene, &points)),
        (_, Some(gpu)) => emit(&args.out, &gpu.evaluate(&scene, &points)?),
        (_, None) => emit(&args.out, &cpu::evaluate(&scene, &points)),
    }
}

fn main_job(args: &MainArgs) -> anyhow::Result<()> {
    let gpu = gpu_or_notice();
    let options = MainJobOptions {
        vertices: args.vertices as usize,
        runs: args.runs as usize,
        ..MainJobOptions::default()
    };
    let report = run_main_job(gpu.as_ref(), &options)?;
    print!("{report}");
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Some(Command::Eval(args)) => eval(args),
        None => main_job(&cli.main),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let input = e.downcast_ref::<Error>().is_some_and(Error::is_input);
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}
