//! `diff`'s printed table and its Markdown form.

use std::fmt::Write as _;

use crate::study::diff::{Diff, Row, Verdict};
use crate::study::metrics::Metric;
use crate::study::provenance::Provenance;

const VERDICTS: [Verdict; 8] = [
    Verdict::Slower,
    Verdict::LessAccurate,
    Verdict::Unclear,
    Verdict::Faster,
    Verdict::MoreAccurate,
    Verdict::Same,
    Verdict::OnlyOld,
    Verdict::OnlyNew,
];

fn run(p: &Provenance) -> String {
    let adapter = p.adapter.as_ref().map_or("no gpu".to_string(), |a| {
        format!("{}, {}", a.name, a.driver_info)
    });
    let commit = p.git_commit.as_deref().map_or(String::new(), |c| {
        format!(", commit {}", &c[..c.len().min(12)])
    });
    format!(
        "{} (lightbench {}{commit}; {}; {} threads)",
        p.date, p.tool_version, adapter, p.machine.cpu_threads
    )
}

/// What differs between the two runs' device tunings, as `name old → new`
/// (`None` where they agree or either run has none recorded).
pub fn tuning_change(d: &Diff) -> Option<String> {
    let (old, new) = (d.old.tuning?, d.new.tuning?);
    let changed: Vec<String> = old
        .rows()
        .iter()
        .zip(new.rows())
        .filter(|((_, a), (_, b))| a != b)
        .map(|((name, a), (_, b))| format!("{name} {a} → {b}"))
        .collect();
    (!changed.is_empty()).then(|| format!("device tuning changed: {}", changed.join(", ")))
}

/// `median [min, max]` for a time, the value for an error.
fn value(m: &Option<Metric>) -> String {
    match m {
        None => "-".to_string(),
        Some(m) if m.min == m.max => format!("{:.4e}", m.median),
        Some(m) => format!("{:.4e} [{:.3e}, {:.3e}]", m.median, m.min, m.max),
    }
}

fn ratio(r: &Row) -> String {
    r.ratio.map_or("-".to_string(), |x| format!("{x:.3}"))
}

/// The summary line: how many of each verdict.
pub fn summary(d: &Diff) -> String {
    let counts: Vec<String> = VERDICTS
        .iter()
        .filter(|v| d.count(**v) > 0)
        .map(|v| format!("{} {}", d.count(*v), v.name().to_lowercase()))
        .collect();
    format!(
        "{} metrics at a {}% threshold: {}",
        d.rows.len(),
        d.threshold * 100.0,
        counts.join(", ")
    )
}

/// The plain-text table: the changes first (worst first), then the rest.
pub fn text(d: &Diff) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "old: {}", run(&d.old));
    let _ = writeln!(s, "new: {}", run(&d.new));
    if let Some(change) = tuning_change(d) {
        let _ = writeln!(s, "{change}");
    }
    let _ = writeln!(
        s,
        "{:<48} {:>36} {:>36} {:>7}  verdict",
        "metric", "old", "new", "ratio"
    );
    for v in VERDICTS {
        for r in d.rows.iter().filter(|r| r.verdict == v) {
            let _ = writeln!(
                s,
                "{:<48} {:>36} {:>36} {:>7}  {}",
                format!("{} ({})", r.name, r.unit),
                value(&r.old),
                value(&r.new),
                ratio(r),
                v.name()
            );
        }
    }
    let _ = writeln!(s, "{}", summary(d));
    s
}

/// The same as a Markdown document.
pub fn markdown(d: &Diff) -> String {
    let mut s = String::from("# lightbench diff\n\n");
    let _ = writeln!(s, "- old: {}", run(&d.old));
    let _ = writeln!(s, "- new: {}", run(&d.new));
    if let Some(change) = tuning_change(d) {
        let _ = writeln!(s, "- {change}");
    }
    let _ = writeln!(s, "- {}\n", summary(d));
    s.push_str("| metric | unit | old | new | ratio | verdict |\n|---|---|---|---|---|---|\n");
    for v in VERDICTS {
        for r in d.rows.iter().filter(|r| r.verdict == v) {
            let _ = writeln!(
                s,
                "| `{}` | {} | {} | {} | {} | {} |",
                r.name,
                r.unit,
                value(&r.old),
                value(&r.new),
                ratio(r),
                v.name()
            );
        }
    }
    s
}
