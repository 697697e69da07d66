//! One WGSL builtin over a buffer of inputs (`shaders/builtins.wgsl`).

use super::{balanced_grid, Gpu, InOut, POINT_BYTES};
use crate::error::Result;
use crate::kernel::wgsl;

impl Gpu {
    /// `builtin_of` with `BUILTIN = code` on every input (x, y, z, w).
    pub fn eval_builtin(&self, code: u32, inputs: &[[f32; 4]]) -> Result<Vec<[f32; 4]>> {
        let n = inputs.len().max(1);
        let mut padded = inputs.to_vec();
        padded.resize(n, [1.0; 4]);
        let constants = [(wgsl::BUILTINS_OVERRIDE, f64::from(code))];
        let program = InOut {
            what: "the builtin probe",
            source: wgsl::BUILTINS,
            entry: wgsl::BUILTINS_ENTRY,
            constants: &constants,
        };
        let grid = balanced_grid(
            (n as u32).div_ceil(wgsl::VERTEX_WORKGROUP),
            self.device.limits().max_compute_workgroups_per_dimension,
        );
        let bytes = self.run_in_out(
            &program,
            bytemuck::cast_slice(&padded),
            n as u64 * POINT_BYTES,
            grid,
        )?;
        let rows: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
        Ok(rows[..inputs.len()].to_vec())
    }
}
