//! How the kernels' data-dependent branches are compiled on this device: as
//! branches (the default) or as selects. The values are the same bit for bit
//! either way (tested); only the cost differs, and which form is cheaper is a
//! property of the driver's compiler (the defaults: `tuning.rs`). Two choices:
//! - the precise variant's range checks (`BRANCH_FREE_RANGES` in
//!   `shaders/features.wgsl`);
//! - the per-texel kernel's test for a surface (`BRANCH_FREE_TEXELS`): shade
//!   every texel and select, or shade only surfaces.
//!
//! llvmpipe from Mesa 25 tests the lane mask around each side of a branch and
//! skips a side no lane takes, so a scaled path that no point needs costs only
//! its range test, and a batch of background texels costs nothing. Mesa 22.3.6
//! ran the selects faster, Mesa 25.0.7 slower (docs/measurements.md, "Precise
//! range checks as selects on Mesa 22"). Mesa 22 also reads a uniform lane by lane
//! inside any branch, so a G-buffer shaded under the surface test ran at half
//! the speed (the rendered view: 42 and 31 ms a frame against 22 and 23). Mesa
//! versions between were not measured: the cut is at 25.

use super::Gpu;

impl Gpu {
    /// The smallest job whose light loops are spelled out past 8 lights of a kind.
    pub fn spell_out_min_items(&self) -> usize {
        self.tuning.spell_out_min_items
    }

    /// Whether the precise kernels' range checks are selects on this device.
    pub fn branch_free_ranges(&self) -> bool {
        self.tuning.branch_free_ranges
    }

    /// Chooses the form for pipelines built from now on (the cache is cleared,
    /// since the form is not part of a pipeline's key).
    pub fn set_branch_free_ranges(&mut self, on: bool) {
        if self.tuning.branch_free_ranges != on {
            self.tuning.branch_free_ranges = on;
            self.clear_pipelines();
        }
    }

    /// Whether the per-texel kernel shades every texel and keeps a surface's
    /// color by a select (`BRANCH_FREE_TEXELS`) rather than branching on it.
    pub fn branch_free_texels(&self) -> bool {
        self.tuning.branch_free_texels
    }

    /// Chooses the per-texel form for pipelines built from now on.
    pub fn set_branch_free_texels(&mut self, on: bool) {
        if self.tuning.branch_free_texels != on {
            self.tuning.branch_free_texels = on;
            self.clear_pipelines();
        }
    }
}
