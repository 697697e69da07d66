//! Formatting and files: the main job's report folder, SVG plots, PNG images,
//! CSV colors and atomic writes. Reports take a study's data and write it; they
//! measure nothing.

pub mod adapters;
pub mod files;
pub mod image;
pub mod kernels;
pub mod lit_mesh;
pub mod main_job;
pub mod plot;
pub mod sweep;
pub mod text_bench;
pub mod text_compare;
pub mod text_diff;
pub mod text_main_job;
pub mod text_validate;

/// Why a cost is marked as in the noise, where `study::timing::stands_out` found
/// it within the runs' spread: `more` and `fewer` name the two light counts' runs
/// ("8-light", "one-light"), `what` the figure taken from them.
pub(crate) fn within_spread(more: &str, fewer: &str, what: &str) -> String {
    format!(
        "the {more} runs' fastest was not slower than the {fewer} runs' slowest, so {what} is within the run-to-run spread; more --runs or --vertices resolve it"
    )
}
