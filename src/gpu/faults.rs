//! Faults the tests provoke through `LIGHTBENCH_INJECT_FAULT`, so that a
//! command's handling of them (one-line message, exit status 3, no output file)
//! is tested end to end on any device: `device-lost` destroys the device before
//! the first dispatch, `pipeline` builds each pipeline from broken WGSL,
//! `oversized-buffer` asks for a points buffer one byte over the device's limit,
//! and `loop-budget:N` makes the device report a loop limit of N iterations (as
//! llvmpipe's 65535), so the refusal is tested on drivers without one.
//!
//! The variable is read only with the `fault-injection` feature, which
//! `cargo test` turns on (the crate's dev-dependency on itself); in other builds
//! no fault is ever injected and the hooks below are the identity.

use std::borrow::Cow;

use super::Gpu;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum InjectedFault {
    DeviceLost,
    Pipeline,
    OversizedBuffer,
    // Built only from the environment, which only `fault-injection` reads.
    #[cfg_attr(not(feature = "fault-injection"), allow(dead_code))]
    LoopBudget(u32),
}

impl InjectedFault {
    #[cfg(feature = "fault-injection")]
    pub(crate) fn from_env() -> Option<InjectedFault> {
        match std::env::var("LIGHTBENCH_INJECT_FAULT").ok()?.as_str() {
            "device-lost" => Some(InjectedFault::DeviceLost),
            "pipeline" => Some(InjectedFault::Pipeline),
            "oversized-buffer" => Some(InjectedFault::OversizedBuffer),
            other => other
                .strip_prefix("loop-budget:")
                .and_then(|n| n.parse().ok())
                .map(InjectedFault::LoopBudget),
        }
    }
}

impl Gpu {
    /// `loop-budget:N` injection: the loop limit the device reports.
    pub(crate) fn injected_loop_budget(&self) -> Option<u32> {
        #[cfg(feature = "fault-injection")]
        if let Some(InjectedFault::LoopBudget(n)) = self.inject {
            return Some(n);
        }
        None
    }

    fn injected(&self, fault: InjectedFault) -> bool {
        #[cfg(feature = "fault-injection")]
        return self.inject == Some(fault);
        #[cfg(not(feature = "fault-injection"))]
        {
            let _ = fault;
            false
        }
    }

    /// `device-lost` injection: destroys the device once, before a dispatch.
    pub(crate) fn inject_before_dispatch(&self) {
        if self.injected(InjectedFault::DeviceLost) {
            self.device.destroy();
        }
    }

    /// `oversized-buffer` injection: the size a points buffer is created with.
    pub(crate) fn injected_size(&self, size: u64) -> u64 {
        if self.injected(InjectedFault::OversizedBuffer) {
            self.device.limits().max_buffer_size.saturating_add(1)
        } else {
            size
        }
    }

    /// `pipeline` injection: the WGSL a pipeline is built from.
    pub(crate) fn injected_source<'a>(&self, source: &'a str) -> Cow<'a, str> {
        if self.injected(InjectedFault::Pipeline) {
            Cow::Owned(format!("{source}\nthis line is not WGSL"))
        } else {
            Cow::Borrowed(source)
        }
    }
}
