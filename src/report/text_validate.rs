//! validate's printed report: device behaviours, a table of cases × numerics per
//! backend, a summary per variant, and every failure.

use std::fmt;

use crate::study::validate::{CaseResult, Report, Verdict};

/// The distinct items in first-seen order.
fn unique<'a>(items: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut v: Vec<&str> = Vec::new();
    for x in items {
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (backend, b) in &self.backends {
            writeln!(f, "{backend}:")?;
            for (what, value) in b.describe() {
                writeln!(f, "  {what:<20} {value}")?;
            }
        }
        writeln!(
            f,
            "\ncell: pass with the share of its bound used (error / bound), `range` where the\n\
             variant makes no claim (an intermediate leaves f32's normal range), FAIL.\n\
             summary over passing cases and decided channels: max relative error against\n\
             f64, max f32 ULPs, the widest bound (relative half-width), and the channels\n\
             whose bound spans an undecidable branch (e.g. a point on a hard cone's edge)"
        )?;
        for backend in unique(self.results.iter().map(|r| r.backend.as_str())) {
            writeln!(f, "\n{backend}")?;
            cells(self, backend, f)?;
            summary(self, backend, f)?;
        }
        failures(self, f)
    }
}

/// The cases × numerics table of one backend (the worse kernel shape of each cell).
fn cells(report: &Report, backend: &str, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let numerics = unique(report.results.iter().map(|r| r.numerics.as_str()));
    write!(f, "  {:<24}", "case")?;
    for n in &numerics {
        write!(f, " {n:>12}")?;
    }
    writeln!(f)?;
    for case in unique(report.results.iter().map(|r| r.case.as_str())) {
        write!(f, "  {case:<24}")?;
        for n in &numerics {
            let cell: Vec<&CaseResult> = report
                .results
                .iter()
                .filter(|r| r.backend == backend && r.case == case && r.numerics == *n)
                .collect();
            let text = if cell.iter().any(|r| r.verdict == Verdict::Fail) {
                "FAIL".to_string()
            } else if cell.iter().any(|r| r.verdict == Verdict::Range) {
                "range".to_string()
            } else {
                let used = cell.iter().map(|r| r.bound_used).fold(0.0, f64::max);
                format!("ok {used:.2}")
            };
            write!(f, " {text:>12}")?;
        }
        writeln!(f)?;
    }
    Ok(())
}

/// Per variant of one backend: verdict counts and the worst passing errors.
fn summary(report: &Report, backend: &str, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    writeln!(
        f,
        "  {:<24} {:>5} {:>6} {:>5} {:>10} {:>9} {:>10} {:>9}",
        "variant", "pass", "range", "fail", "max rel", "max ulp", "bound rel", "undecided"
    )?;
    let variants = unique(
        report
            .results
            .iter()
            .filter(|r| r.backend == backend)
            .map(|r| r.variant.as_str()),
    );
    for v in variants {
        let rs: Vec<&CaseResult> = report
            .results
            .iter()
            .filter(|r| r.backend == backend && r.variant == v)
            .collect();
        let count = |x: Verdict| rs.iter().filter(|r| r.verdict == x).count();
        let passing = || rs.iter().filter(|r| r.verdict == Verdict::Pass);
        let max = |g: &dyn Fn(&CaseResult) -> f64| passing().map(|r| g(r)).fold(0.0, f64::max);
        let ulp = passing().map(|r| r.max_ulp).max().unwrap_or(0);
        writeln!(
            f,
            "  {v:<24} {:>5} {:>6} {:>5} {:>10.2e} {:>9} {:>10.2e} {:>9}",
            count(Verdict::Pass),
            count(Verdict::Range),
            count(Verdict::Fail),
            max(&|r| r.max_rel),
            ulp,
            max(&|r| r.bound_rel),
            rs.iter().map(|r| r.undecided).sum::<usize>()
        )?;
    }
    Ok(())
}

/// The closing line, or every failure.
fn failures(report: &Report, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let failures: Vec<&CaseResult> = report
        .results
        .iter()
        .filter(|r| r.verdict == Verdict::Fail)
        .collect();
    if failures.is_empty() {
        return writeln!(
            f,
            "\nall {} results within their bounds ({} cases)",
            report.results.len(),
            report.cases
        );
    }
    writeln!(
        f,
        "\n{} of {} results FAILED:",
        failures.len(),
        report.results.len()
    )?;
    for r in failures {
        writeln!(
            f,
            "  {} / {} / {}: {}",
            r.case,
            r.backend,
            r.variant,
            r.failure.as_deref().unwrap_or("")
        )?;
    }
    Ok(())
}

/// `validate --light-fn`'s table: per case the user's error beside the built-in
/// precise kernel's, the counts that fail, and the first failure.
pub fn light_fn(r: &crate::study::light_fn::LightFnReport) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let tolerance = match r.tolerance {
        Some(t) => format!("{t:e} relative"),
        None => format!("{}x the precise kernel's derived bound", r.bound_factor),
    };
    let _ = writeln!(s, "tolerance: {tolerance}");
    let _ = writeln!(
        s,
        "{:<24} {:>7} {:>11} {:>11} {:>10} {:>4} {:>4} {:>6} {:>6}   {:>11} {:>11}",
        "case",
        "verdict",
        "max abs",
        "max rel",
        "max ulp",
        "nan",
        "inf",
        "!inf",
        "beyond",
        "precise abs",
        "precise rel"
    );
    for c in &r.results {
        let _ = writeln!(
            s,
            "{:<24} {:>7} {:>11.3e} {:>11.3e} {:>10} {:>4} {:>4} {:>6} {:>6}   {:>11.3e} {:>11.3e}",
            c.case,
            if c.pass { "pass" } else { "FAIL" },
            c.max_abs,
            c.max_rel,
            c.max_ulp,
            c.nan,
            c.inf,
            c.missed_inf,
            c.beyond,
            c.builtin_max_abs,
            c.builtin_max_rel
        );
    }
    for c in r.results.iter().filter(|c| !c.pass) {
        if let Some(f) = &c.failure {
            let _ = writeln!(s, "  {}: {f}", c.case);
        }
    }
    let failed = r.failed();
    let _ = writeln!(
        s,
        "{}: {} of {} cases pass",
        r.function,
        r.results.len() - failed,
        r.results.len()
    );
    s
}

/// `validate --wgsl-builtins`' table: per builtin its error on the device in ULP
/// and absolute, the largest share of its allowance used, and the findings.
pub fn builtins(r: &crate::study::builtins::BuiltinsReport) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<12} {:>7} {:>10} {:>10} {:>10} {:>10} {:>9} {:>8}  allowance (WGSL)",
        "builtin", "judged", "max ULP", "mean ULP", "max abs", "mean abs", "used", "findings"
    );
    for b in &r.rows {
        let _ = writeln!(
            s,
            "{:<12} {:>7} {:>10.3} {:>10.3} {:>10.3e} {:>10.3e} {:>9.3} {:>8}  {}",
            b.name,
            b.judged,
            b.max_ulp,
            b.mean_ulp,
            b.max_abs,
            b.mean_abs,
            b.worst_share,
            b.findings,
            b.allowance
        );
    }
    let findings: Vec<_> = r.rows.iter().filter(|b| b.findings > 0).collect();
    if findings.is_empty() {
        let _ = writeln!(
            s,
            "every sample within its allowance (used: the largest error over its allowance)"
        );
    }
    for b in findings {
        let _ = writeln!(
            s,
            "finding: {}: {} samples beyond the allowance; worst {}",
            b.name,
            b.findings,
            b.worst.as_deref().unwrap_or("")
        );
    }
    s
}
