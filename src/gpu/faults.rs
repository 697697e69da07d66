//! Faults the tests provoke through `LIGHTBENCH_INJECT_FAULT`, so that a
//! command's handling of them (one-line message, exit status 3, no output file)
//! is tested end to end on any device: `device-lost` destroys the device before
//! the first dispatch, `pipeline` builds each pipeline from broken WGSL,
//! `oversized-buffer` asks for a points buffer one byte over the device's limit.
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
}

impl InjectedFault {
    #[cfg(feature = "fault-injection")]
    pub(crate) fn from_env() -> Option<InjectedFault> {
        match std::env::var("LIGHTBENCH_INJECT_FAULT").ok()?.as_str() {
            "device-lost" => Some(InjectedFault::DeviceLost),
            "pipeline" => Some(InjectedFault::Pipeline),
            "oversized-buffer" => Some(InjectedFault::OversizedBuffer),
            _ => None,
        }
    }
}

impl Gpu {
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
