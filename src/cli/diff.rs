//! `lightbench diff`: two runs of one workload, metric by metric.

use super::*;
use clap::Args;
use lightbench::report::files::{check_writable, write_atomically};
use lightbench::report::text_diff;
use lightbench::study::diff::{diff, load};
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct DiffArgs {
    /// The earlier run: a report.json, a bench --json file, or a report folder.
    pub(crate) old: PathBuf,
    /// The later run, of the same kind and workload.
    pub(crate) new: PathBuf,
    /// The smallest change that counts, as 5% or 0.05: a time must also leave the
    /// other run's range to be slower or faster.
    #[arg(long, default_value = "5%", value_parser = lightbench::input::args::threshold)]
    pub(crate) threshold: f64,
    /// Also write the comparison as JSON.
    #[arg(long)]
    pub(crate) json: Option<PathBuf>,
    /// Also write the comparison as Markdown.
    #[arg(long)]
    pub(crate) markdown: Option<PathBuf>,
}

pub(crate) fn run(args: &DiffArgs) -> anyhow::Result<()> {
    for out in [&args.json, &args.markdown].into_iter().flatten() {
        check_writable(out)?;
    }
    let (old, new) = (load(&args.old)?, load(&args.new)?);
    let d = diff(&old, &new, args.threshold)?;
    print!("{}", text_diff::text(&d));
    if let Some(path) = &args.json {
        write_json(path, &d)?;
    }
    if let Some(path) = &args.markdown {
        let md = text_diff::markdown(&d);
        write_atomically(path, |w| w.write_all(md.as_bytes()))?;
        println!("wrote {}", path.display());
    }
    let worse = d.regressions();
    if worse > 0 {
        return Err(lightbench::Error::Check(format!(
            "diff: {worse} of {} metrics slower or less accurate beyond {}%",
            d.rows.len(),
            d.threshold * 100.0
        ))
        .into());
    }
    Ok(())
}
