//! The main job (no command): the report printed and written to a folder.

use super::*;
use clap::Args;
use lightbench::study::main_job::{run_main_job, MainJobOptions};
use lightbench::Error;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct MainArgs {
    /// Vertices of the procedural mesh (at most 2^26: the job holds ~100 bytes a vertex).
    #[arg(long, default_value_t = 1 << 20, value_parser = clap::value_parser!(u64).range(1..=(1u64 << 26)))]
    pub(crate) vertices: u64,
    /// Timed runs per measurement (the median is reported).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub(crate) runs: u64,
    /// The report folder: report.md, report.json, results.csv, SVG plots, render.png.
    #[arg(long, default_value = "lightbench-report")]
    pub(crate) report: PathBuf,
    /// Smaller sizes (256 Ki vertices, sizes up to 1e6, 3 runs) for a quick look.
    #[arg(long, conflicts_with = "full")]
    pub(crate) quick: bool,
    /// Larger sizes: sizes up to 1e7 vertices, up to 4096 lights in the profile.
    #[arg(long)]
    pub(crate) full: bool,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
}

pub(crate) fn run(args: &MainArgs) -> anyhow::Result<()> {
    if args.report.exists() && !args.report.is_dir() {
        return Err(Error::Input(lightbench::InputError {
            file: args.report.display().to_string(),
            location: String::new(),
            message: "is a file, not a folder (--report)".into(),
        })
        .into());
    }
    let mut options = MainJobOptions {
        vertices: args.vertices as usize,
        runs: args.runs as usize,
        progress: true,
        ..MainJobOptions::default()
    };
    if args.quick {
        options.vertices = options.vertices.min(1 << 18);
        options.runs = options.runs.min(3);
        options.sizes = vec![10_000, 100_000, 1_000_000];
        options.profile_lights = vec![1, 4, 16, 64];
    }
    if args.full {
        options.sizes = vec![1_000, 10_000, 100_000, 1_000_000, 10_000_000];
        options.profile_lights = vec![1, 4, 16, 64, 256, 1024, 4096];
    }
    // Before any work: the folder must be new or a report's own. It is
    // replaced as a whole once every file is written.
    if args.device.adapter.as_deref() == Some("all") {
        return every_adapter(args, &options);
    }
    let files = lightbench::report::main_job::REPORT_FILES;
    lightbench::report::files::check_replaceable(&args.report, &files)?;
    let gpu = gpu_or_notice(&args.device)?;
    let report = run_main_job(gpu.as_ref(), &options)?;
    lightbench::report::files::write_dir_atomically(&args.report, &files, |tmp| {
        lightbench::report::main_job::write_report(&report, tmp)
    })?;
    print!("{report}");
    println!("  wrote {}", args.report.join("render.png").display());
    println!(
        "report: {}/ ({})",
        args.report.display(),
        lightbench::report::main_job::REPORT_FILES.join(", ")
    );
    Ok(())
}

/// `--adapter all`: the main job on each adapter in turn, compared side by side
/// in `adapters.md`, every report whole in `adapters.json`.
fn every_adapter(args: &MainArgs, options: &MainJobOptions) -> anyhow::Result<()> {
    use lightbench::report::adapters::{write, ADAPTER_FILES};
    lightbench::report::files::check_replaceable(&args.report, &ADAPTER_FILES)?;
    let list = lightbench::gpu::adapters();
    if list.is_empty() {
        return Err(Error::NoAdapter {
            detail: String::new(),
        }
        .into());
    }
    let mut reports = Vec::new();
    for (i, line) in lightbench::gpu::describe_adapters(&list).iter().enumerate() {
        eprintln!("lightbench: adapter {line}");
        let mut gpu = lightbench::Gpu::from_adapter(&list[i])?;
        args.device.configure(&mut gpu);
        reports.push(run_main_job(Some(&gpu), options)?);
    }
    lightbench::report::files::write_dir_atomically(&args.report, &ADAPTER_FILES, |tmp| {
        write(tmp, &reports)
    })?;
    print!("{}", lightbench::report::adapters::markdown(&reports));
    println!(
        "report: {}/ ({})",
        args.report.display(),
        ADAPTER_FILES.join(", ")
    );
    Ok(())
}
