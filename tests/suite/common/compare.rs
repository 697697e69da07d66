//! Comparison helpers that cannot pass by accident: `zip` stops at the shorter
//! input and pairs nothing for an empty one, and an `f64::max` fold drops a NaN
//! and returns its seed when given nothing, so every check here asserts equal,
//! non-zero lengths and finite values.

/// `got` and `want` index by index, as `got.iter().zip(want).enumerate()`, after
/// asserting that both have the same non-zero length.
pub fn paired<'a, A, B>(
    what: &str,
    got: &'a [A],
    want: &'a [B],
) -> impl Iterator<Item = (usize, (&'a A, &'a B))> {
    assert_eq!(
        got.len(),
        want.len(),
        "{what}: {} values against {} expected",
        got.len(),
        want.len()
    );
    assert!(!got.is_empty(), "{what}: nothing to compare");
    got.iter().zip(want).enumerate()
}

/// The largest of `values`, failing on a NaN or an infinity and on no values.
pub fn max_finite(what: &str, values: impl IntoIterator<Item = f64>) -> f64 {
    let mut max = f64::NEG_INFINITY;
    let mut count = 0usize;
    for (i, v) in values.into_iter().enumerate() {
        assert!(v.is_finite(), "{what}: value {i} is {v}");
        max = max.max(v);
        count += 1;
    }
    assert!(count > 0, "{what}: no values");
    max
}

/// The worst channel of a comparison against an allowance, for the failure
/// message: a NaN or an infinite value counts as infinitely bad, and
/// [`Worst::assert_within`] fails when nothing was seen.
#[derive(Debug, Clone, Default)]
pub struct Worst {
    pub ratio: f64,
    pub what: String,
    pub seen: usize,
}

impl Worst {
    /// Records `got` against `want` with `allowed` error, if it is the worst seen.
    pub fn see_allowed(
        &mut self,
        got: f64,
        want: f64,
        allowed: f64,
        what: impl FnOnce() -> String,
    ) {
        self.seen += 1;
        let diff = (got - want).abs();
        let ratio = if diff.is_finite() {
            diff / allowed
        } else {
            f64::INFINITY
        };
        if ratio > self.ratio || self.what.is_empty() {
            self.ratio = ratio;
            self.what = format!(
                "{} got {got:e}, expected {want:e}, |diff| {diff:e}, allowed {allowed:e}",
                what()
            );
        }
    }

    /// Records an f32 channel against the agreement bound:
    /// |a − r| <= 1e-4·|r| + 1e-6.
    pub fn see(&mut self, a: f32, r: f64, what: impl FnOnce() -> String) {
        self.see_allowed(f64::from(a), r, 1e-4 * r.abs() + 1e-6, what);
    }

    /// Fails unless something was compared and the worst is within its allowance.
    pub fn assert_within(&self, name: &str) {
        assert!(self.seen > 0, "{name}: nothing compared");
        assert!(
            self.ratio <= 1.0,
            "{name}: worst error/allowed {:.3}: {}",
            self.ratio,
            self.what
        );
    }
}
