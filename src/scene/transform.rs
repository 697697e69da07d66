//! The scene's model matrix: column-major, affine, applied in f64.

use glam::{DMat3, DVec3};

/// The upper 3×3 of a column-major 4×4 in f64.
pub fn upper3(m: &[f32; 16]) -> DMat3 {
    let c = |i: usize| DVec3::new(m[i].into(), m[i + 1].into(), m[i + 2].into());
    DMat3::from_cols(c(0), c(4), c(8))
}

/// The inverse-transpose of the model's upper 3×3, in f64 from its f32 entries
/// (the scene rejects a singular one).
pub fn normal_matrix(m: &[f32; 16]) -> DMat3 {
    upper3(m).inverse().transpose()
}

/// A point by the model matrix, in f64.
pub fn model_point(m: &[f32; 16], p: DVec3) -> DVec3 {
    upper3(m) * p + DVec3::new(m[12].into(), m[13].into(), m[14].into())
}
