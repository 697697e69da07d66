//! The measurements each command makes. A study measures and returns data; it
//! never formats or writes files (that is [`crate::report`]).

pub mod bench;
pub mod builtins;
pub mod compare;
pub mod diff;
pub mod kernels;
pub mod light_fn;
pub mod machine;
pub mod main_job;
pub mod metrics;
pub mod picture;
pub mod provenance;
pub mod rebase;
pub mod sweep;
pub mod timing;
pub mod validate;
