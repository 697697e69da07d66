//! How far one evaluator's colors are from the reference's.

/// Error statistics of `values` against `reference`, over every channel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorStats {
    /// Channels compared (3 per point).
    pub channels: usize,
    /// max |value − reference|.
    pub max_abs: f64,
    /// max |value − reference| / |reference| over channels with |reference| >= [`REL_FLOOR`].
    pub max_rel: f64,
    /// Mean |value − reference|.
    pub mean_abs: f64,
    /// The point with the largest absolute error (`None` when every channel matches).
    pub worst_point: Option<usize>,
    /// Channels where the value is NaN or infinite and the reference is not (or vice versa).
    pub non_finite: usize,
}

/// Below this magnitude a relative error says little; such channels count in `max_abs` only.
pub const REL_FLOOR: f64 = 1e-6;

impl ErrorStats {
    pub fn compare(reference: &[[f64; 3]], values: &[[f32; 3]]) -> ErrorStats {
        assert_eq!(
            reference.len(),
            values.len(),
            "compared sets differ in length"
        );
        let mut s = ErrorStats::default();
        let mut sum = 0.0;
        for (i, (r, v)) in reference.iter().zip(values).enumerate() {
            for (&r, &v) in r.iter().zip(v) {
                let v = f64::from(v);
                s.channels += 1;
                if r.is_finite() != v.is_finite() {
                    s.non_finite += 1;
                    continue;
                }
                let abs = (v - r).abs();
                if !abs.is_finite() {
                    continue;
                }
                sum += abs;
                if abs > s.max_abs {
                    s.max_abs = abs;
                    s.worst_point = Some(i);
                }
                if r.abs() >= REL_FLOOR {
                    s.max_rel = s.max_rel.max(abs / r.abs());
                }
            }
        }
        s.mean_abs = if s.channels > 0 {
            sum / s.channels as f64
        } else {
            0.0
        };
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_worst_point_and_counts_non_finite_values() {
        let r = [[1.0, 2.0, 0.0], [4.0, 0.5, 1e-9]];
        let v = [[1.0, 2.5, 0.0], [4.0, 0.5, f32::NAN]];
        let s = ErrorStats::compare(&r, &v);
        assert_eq!(s.channels, 6);
        assert_eq!(s.max_abs, 0.5);
        assert_eq!(s.max_rel, 0.25);
        assert_eq!(s.worst_point, Some(0));
        assert_eq!(s.non_finite, 1);
    }
}
