//! How the kernels' data-dependent branches are compiled on this device: as
//! branches (the default) or as selects. The values are the same bit for bit
//! either way (tested); only the cost differs, and which form is cheaper is a
//! property of the driver's compiler. Two choices, made together by default:
//! - the precise variant's range checks (`BRANCH_FREE_RANGES` in
//!   `shaders/features.wgsl`);
//! - the per-texel kernel's test for a surface (`BRANCH_FREE_TEXELS`): shade
//!   every texel and select, or shade only surfaces.
//!
//! llvmpipe from Mesa 25 tests the lane mask around each side of a branch and
//! skips a side no lane takes, so a scaled path that no point needs costs only
//! its range test, and a batch of background texels costs nothing. Mesa 22.3.6
//! ran the selects faster: precise 192 against 170 M vertex-lights/s on the
//! issue-18 workload, paired runs, where Mesa 25.0.7 ran them slower (412
//! against 452; docs/measurements.md). Mesa 22 also reads a uniform lane by lane
//! inside any branch, so a G-buffer shaded under the surface test ran at half
//! the speed (the rendered view: 42 and 31 ms a frame against 22 and 23). Mesa
//! versions between were not measured: the cut is at 25.

use super::Gpu;
use crate::kernel::wgsl;

/// Whether a device with this adapter info compiles branch-free range checks by
/// default: llvmpipe from a Mesa release before 25.
pub fn branch_free_by_default(info: &wgpu::AdapterInfo) -> bool {
    llvmpipe_before_mesa_25(&info.name, &info.driver_info)
}

/// llvmpipe from a Mesa release before 25, by adapter name and driver string:
/// the driver whose compiler several of the kernels' forms are chosen for.
pub(super) fn llvmpipe_before_mesa_25(name: &str, driver_info: &str) -> bool {
    name.starts_with("llvmpipe") && mesa_major(driver_info).is_some_and(|m| m < 25)
}

/// The major version in a driver string such as "Mesa 22.3.6 (LLVM 15.0.6)".
/// The smallest job (points or texels) whose specialized kernels spell their
/// light loops out past 8 lights of a kind: [`wgsl::SPELL_OUT_MIN_ITEMS`] on
/// llvmpipe before Mesa 25, whose larger kernels cost a few milliseconds more a
/// dispatch (16 point lights: slower than the loop up to 131,072 vertices, 1.4×
/// as fast at 524,288), else [`wgsl::SPELL_OUT_MIN_ITEMS_ELSEWHERE`], from which
/// Mesa 25.0 runs them 2-2.5× as fast as the loop (docs/measurements.md). Real GPUs are not measured yet.
pub fn spell_out_min_items_by_default(info: &wgpu::AdapterInfo) -> usize {
    if llvmpipe_before_mesa_25(&info.name, &info.driver_info) {
        wgsl::SPELL_OUT_MIN_ITEMS
    } else {
        wgsl::SPELL_OUT_MIN_ITEMS_ELSEWHERE
    }
}

fn mesa_major(driver_info: &str) -> Option<u32> {
    let rest = driver_info.split("Mesa ").nth(1)?;
    rest.split('.').next()?.trim().parse().ok()
}

impl Gpu {
    /// The smallest job whose light loops are spelled out past 8 lights of a kind.
    pub fn spell_out_min_items(&self) -> usize {
        self.spell_out_min_items
    }

    /// Whether the precise kernels' range checks are selects on this device.
    pub fn branch_free_ranges(&self) -> bool {
        self.branch_free_ranges
    }

    /// Chooses the form for pipelines built from now on (the cache is cleared,
    /// since the form is not part of a pipeline's key).
    pub fn set_branch_free_ranges(&mut self, on: bool) {
        if self.branch_free_ranges != on {
            self.branch_free_ranges = on;
            self.clear_pipelines();
        }
    }

    /// Whether the per-texel kernel shades every texel and keeps a surface's
    /// color by a select (`BRANCH_FREE_TEXELS`) rather than branching on it.
    pub fn branch_free_texels(&self) -> bool {
        self.branch_free_texels
    }

    /// Chooses the per-texel form for pipelines built from now on.
    pub fn set_branch_free_texels(&mut self, on: bool) {
        if self.branch_free_texels != on {
            self.branch_free_texels = on;
            self.clear_pipelines();
        }
    }

    /// The device-level overrides every lighting pipeline gets.
    pub(super) fn branch_form_overrides(&self) -> [(&'static str, f64); 2] {
        let flag = |on: bool| if on { 1.0 } else { 0.0 };
        [
            ("BRANCH_FREE_RANGES", flag(self.branch_free_ranges)),
            ("BRANCH_FREE_TEXELS", flag(self.branch_free_texels)),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mesa_major_version_is_read_from_the_driver_string() {
        assert_eq!(mesa_major("Mesa 22.3.6 (LLVM 15.0.6)"), Some(22));
        assert_eq!(mesa_major("Mesa 25.0.7-1~bpo12+1 (LLVM 15.0.6)"), Some(25));
        assert_eq!(mesa_major("535.104.05"), None);
        assert_eq!(mesa_major(""), None);
    }

    #[test]
    fn only_llvmpipe_before_mesa_25_defaults_to_selects() {
        let lp = "llvmpipe (LLVM 15.0.6, 256 bits)";
        assert!(llvmpipe_before_mesa_25(lp, "Mesa 22.3.6 (LLVM 15.0.6)"));
        assert!(!llvmpipe_before_mesa_25(lp, "Mesa 25.0.7 (LLVM 15.0.6)"));
        assert!(!llvmpipe_before_mesa_25(lp, "an unknown driver"));
        assert!(!llvmpipe_before_mesa_25(
            "AMD Radeon RX 7600 (RADV NAVI33)",
            "Mesa 24.2.8"
        ));
        assert!(!llvmpipe_before_mesa_25("NVIDIA H100", "535.104.05"));
    }
}
