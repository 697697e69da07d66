//! How far results may be from the truth: error statistics, bounds derived from
//! the WGSL accuracy rules (interval evaluation of each variant), and rebasing
//! large world coordinates before rounding.

pub mod bounds;
pub mod fit;
pub mod rebase;
pub mod stats;
