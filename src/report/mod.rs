//! Formatting and files: the main job's report folder, SVG plots, PNG images,
//! CSV colors and atomic writes. Reports take a study's data and write it; they
//! measure nothing.

pub mod adapters;
pub mod files;
pub mod image;
pub mod lit_mesh;
pub mod main_job;
pub mod plot;
pub mod sweep;
pub mod text_bench;
pub mod text_compare;
pub mod text_diff;
pub mod text_main_job;
pub mod text_validate;
