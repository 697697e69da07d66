//! `compare`'s printed result.

use std::fmt;

use crate::study::compare::*;

impl fmt::Display for CompareReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        writeln!(f, "compare: {} points, f64 reference", self.points)?;
        for (name, describe) in &self.presets {
            writeln!(f, "  {name:<12} {describe}")?;
        }
        writeln!(
            f,
            "{:<12} {:<12} {:>13} {:>13} {:>9} {:>13} {:>13}",
            "preset a", "preset b", "displayed max", "mean", "at point", "linear max", "mean"
        )?;
        for p in &self.pairs {
            writeln!(
                f,
                "{:<12} {:<12} {:>13.4e} {:>13.4e} {:>9} {:>13.4e} {:>13.4e}",
                p.a,
                p.b,
                p.displayed_max,
                p.displayed_mean,
                p.displayed_at,
                p.linear_max,
                p.linear_mean
            )?;
        }
        writeln!(
            f,
            "displayed: each preset's output transfer, clamped to [0, 1] (what its system shows); linear: no transfer"
        )
    }
}
