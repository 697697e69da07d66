//! `lightbench diff`: two runs of one workload, metric by metric, with verdicts
//! that take both runs' spreads into account (docs/commands.md, `diff`).
//!
//! The rule, for a time with median ratio r = new/old and threshold t:
//! *slower* when r > 1 + t and the new fastest run is slower than the old
//! slowest (the ranges do not overlap); *faster* the other way round; *unclear*
//! when the threshold is passed but the ranges overlap; *same* otherwise. An
//! error is *less accurate* when it grew by more than t (relative) and by more
//! than [`ERROR_FLOOR`], *more accurate* when it shrank so, *same* otherwise.

use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::error::{Error, Result};
use crate::study::metrics::{Metric, MetricKind};
use crate::study::provenance::{Provenance, WorkloadId, SCHEMA_VERSION};

/// Errors that differ by less than this (absolute) are the same: below it, two
/// devices' roundings of values near 1 differ without either being worse.
pub const ERROR_FLOOR: f64 = 1e-9;

/// A versioned output read back: a `report.json`, a `bench --json` file, or a
/// report folder (its `report.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunFile {
    #[serde(flatten)]
    pub provenance: Provenance,
    pub workload: WorkloadId,
    pub metrics: Vec<Metric>,
}

/// Reads a run from `path` (a file, or a folder holding `report.json`).
pub fn load(path: &Path) -> Result<RunFile> {
    let file = if path.is_dir() {
        path.join("report.json")
    } else {
        path.to_path_buf()
    };
    let label = file.display().to_string();
    let text = std::fs::read_to_string(&file).map_err(|e| Error::io(&label, e))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::input(&label, "", format!("not JSON: {e}")))?;
    match value.get("schema_version").and_then(|v| v.as_u64()) {
        None => {
            return Err(Error::input(
                &label,
                "schema_version",
                "missing: not a versioned lightbench output (report.json or bench --json)",
            ))
        }
        Some(v) if v != u64::from(SCHEMA_VERSION) => {
            return Err(Error::input(
                &label,
                "schema_version",
                format!("{v}, but this lightbench reads version {SCHEMA_VERSION}"),
            ))
        }
        Some(_) => {}
    }
    serde_json::from_value(value).map_err(|e| {
        Error::input(
            &label,
            "",
            format!("not a main job report or bench output: {e}"),
        )
    })
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Faster,
    Slower,
    Same,
    Unclear,
    MoreAccurate,
    LessAccurate,
    /// Measured in one run only (a backend the other did not have).
    OnlyOld,
    OnlyNew,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Faster => "faster",
            Verdict::Slower => "SLOWER",
            Verdict::Same => "same",
            Verdict::Unclear => "unclear",
            Verdict::MoreAccurate => "more accurate",
            Verdict::LessAccurate => "LESS ACCURATE",
            Verdict::OnlyOld => "only in old",
            Verdict::OnlyNew => "only in new",
        }
    }

    /// A change that gates: slower, or less accurate.
    pub fn regressed(self) -> bool {
        matches!(self, Verdict::Slower | Verdict::LessAccurate)
    }
}

/// One metric of both runs.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub name: String,
    pub kind: MetricKind,
    pub unit: String,
    pub old: Option<Metric>,
    pub new: Option<Metric>,
    /// new median / old median.
    pub ratio: Option<f64>,
    pub verdict: Verdict,
}

#[derive(Debug, Clone, Serialize)]
pub struct Diff {
    pub threshold: f64,
    pub old: Provenance,
    pub new: Provenance,
    pub workload: WorkloadId,
    pub rows: Vec<Row>,
}

impl Diff {
    pub fn count(&self, verdict: Verdict) -> usize {
        self.rows.iter().filter(|r| r.verdict == verdict).count()
    }

    pub fn regressions(&self) -> usize {
        self.rows.iter().filter(|r| r.verdict.regressed()).count()
    }
}

/// Compares `new` with `old`. Runs of different outputs or workloads are bad
/// input, named by the first field that differs.
pub fn diff(old: &RunFile, new: &RunFile, threshold: f64) -> Result<Diff> {
    if old.provenance.output != new.provenance.output {
        return Err(Error::input(
            "command line",
            "NEW",
            format!(
                "a {} output against a {} output: diff compares two of one kind",
                new.provenance.output, old.provenance.output
            ),
        ));
    }
    if let Some(d) = old.workload.difference(&new.workload) {
        return Err(Error::input(
            "command line",
            "NEW",
            format!("another workload than OLD's ({d}): diff compares runs of the same scene, points and variant"),
        ));
    }
    let mut rows = Vec::new();
    for o in &old.metrics {
        let n = new.metrics.iter().find(|m| m.name == o.name);
        rows.push(row(Some(o), n, threshold));
    }
    for n in &new.metrics {
        if !old.metrics.iter().any(|m| m.name == n.name) {
            rows.push(row(None, Some(n), threshold));
        }
    }
    Ok(Diff {
        threshold,
        old: old.provenance.clone(),
        new: new.provenance.clone(),
        workload: new.workload.clone(),
        rows,
    })
}

fn row(old: Option<&Metric>, new: Option<&Metric>, t: f64) -> Row {
    let any = old.or(new).expect("one side");
    let (verdict, ratio) = match (old, new) {
        (Some(o), Some(n)) => {
            let ratio = n.median / o.median;
            let verdict = match o.kind {
                MetricKind::Time => time_verdict(o, n, t),
                MetricKind::Error => error_verdict(o.median, n.median, t),
            };
            (verdict, ratio.is_finite().then_some(ratio))
        }
        (Some(_), None) => (Verdict::OnlyOld, None),
        _ => (Verdict::OnlyNew, None),
    };
    Row {
        name: any.name.clone(),
        kind: any.kind,
        unit: any.unit.clone(),
        old: old.cloned(),
        new: new.cloned(),
        ratio,
        verdict,
    }
}

/// The rule in the module's documentation, for times.
pub fn time_verdict(old: &Metric, new: &Metric, t: f64) -> Verdict {
    let ratio = new.median / old.median;
    if !ratio.is_finite() {
        return Verdict::Unclear;
    }
    if ratio > 1.0 + t {
        if new.min > old.max {
            Verdict::Slower
        } else {
            Verdict::Unclear
        }
    } else if ratio < 1.0 / (1.0 + t) {
        if new.max < old.min {
            Verdict::Faster
        } else {
            Verdict::Unclear
        }
    } else {
        Verdict::Same
    }
}

/// The rule in the module's documentation, for errors (a NaN is worse than any
/// number).
pub fn error_verdict(old: f64, new: f64, t: f64) -> Verdict {
    match (old.is_nan(), new.is_nan()) {
        (false, true) => return Verdict::LessAccurate,
        (true, false) => return Verdict::MoreAccurate,
        (true, true) => return Verdict::Same,
        _ => {}
    }
    let change = new - old;
    if change.abs() <= ERROR_FLOOR || change.abs() <= t * old.abs().max(new.abs()) {
        Verdict::Same
    } else if change > 0.0 {
        Verdict::LessAccurate
    } else {
        Verdict::MoreAccurate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn time(min: f64, median: f64, max: f64) -> Metric {
        Metric::time("t", "seconds", min, median, max)
    }

    #[test]
    fn a_time_is_slower_only_beyond_the_threshold_and_the_noise() {
        let old = time(0.9, 1.0, 1.1);
        for ((min, median, max), want, why) in [
            (
                (1.15, 1.2, 1.3),
                Verdict::Slower,
                "20% slower, ranges apart",
            ),
            (
                (1.05, 1.2, 1.3),
                Verdict::Unclear,
                "20% slower, new fastest in the old range",
            ),
            (
                (1.02, 1.03, 1.04),
                Verdict::Same,
                "3%: within the threshold",
            ),
            ((0.5, 0.6, 0.7), Verdict::Faster, "40% faster, ranges apart"),
            (
                (0.5, 0.6, 0.95),
                Verdict::Unclear,
                "40% faster, new slowest in the old range",
            ),
            (
                (1.2, 1.04, 1.3),
                Verdict::Same,
                "a median within 1 + t, whatever the range",
            ),
        ] {
            let got = time_verdict(&old, &time(min, median, max), 0.05);
            assert_eq!(got, want, "{why}");
        }
    }

    #[test]
    fn errors_change_beyond_the_threshold_and_the_floor() {
        assert_eq!(error_verdict(1e-6, 2e-6, 0.05), Verdict::LessAccurate);
        assert_eq!(error_verdict(2e-6, 1e-6, 0.05), Verdict::MoreAccurate);
        assert_eq!(error_verdict(1e-6, 1.04e-6, 0.05), Verdict::Same);
        // Below the floor every change is the same.
        assert_eq!(error_verdict(1e-12, 5e-10, 0.05), Verdict::Same);
        assert_eq!(error_verdict(1e-6, f64::NAN, 0.05), Verdict::LessAccurate);
    }
}
