//! The main job's `--adapter all`: every adapter's report side by side
//! (`adapters.md`), and every report whole (`adapters.json`).

use serde_json::Value;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use crate::error::Result;
use crate::input::builtin::Kind;
use crate::report::files::write_atomically;
use crate::study::main_job::MainJobReport;

/// The files `--adapter all` writes.
pub const ADAPTER_FILES: [&str; 2] = ["adapters.md", "adapters.json"];

/// Per adapter: the gpu's specialized cost per kind (ns per vertex-light),
/// directional/point, the copy-roof fractions and the errors.
struct Column {
    name: String,
    kinds: Vec<Option<f64>>,
    directional_over_point: Option<f64>,
    copy_fractions: Option<Vec<(Kind, f64)>>,
    max_abs_error: Option<f64>,
    render_max_abs_error: f64,
}

fn column(r: &MainJobReport) -> Column {
    let kinds = r.cost(&r.vertex, |p| p.gpu);
    Column {
        name: r.provenance.adapter.as_ref().map_or("no gpu".into(), |a| {
            format!("{} ({})", a.name, a.driver_info)
        }),
        directional_over_point: kinds[0].zip(kinds[1]).map(|(d, p)| d / p),
        kinds,
        copy_fractions: r.copy_fractions(),
        max_abs_error: r.default_scene.gpu.map(|m| m.error.max_abs),
        render_max_abs_error: r.render.measured.error.max_abs,
    }
}

fn cell(v: Option<f64>, digits: usize) -> String {
    v.map_or("n/a".into(), |x| format!("{x:.digits$}"))
}

/// The side-by-side table, one column per adapter.
pub fn markdown(reports: &[MainJobReport]) -> String {
    let cols: Vec<Column> = reports.iter().map(column).collect();
    let mut s = String::from("# lightbench: every adapter\n\n");
    let header: Vec<String> = cols
        .iter()
        .enumerate()
        .map(|(i, c)| format!("{i}: {}", c.name))
        .collect();
    let _ = writeln!(s, "| | {} |", header.join(" | "));
    let _ = writeln!(s, "|---|{}", "---|".repeat(cols.len()));
    let mut row = |label: &str, f: &dyn Fn(&Column) -> String| {
        let cells: Vec<String> = cols.iter().map(f).collect();
        let _ = writeln!(s, "| {label} | {} |", cells.join(" | "));
    };
    for (k, kind) in Kind::ALL.iter().enumerate() {
        row(
            &format!("{}, ns per vertex-light (gpu, specialized)", kind.name()),
            &|c| cell(c.kinds.get(k).copied().flatten(), 3),
        );
    }
    row("directional/point", &|c| cell(c.directional_over_point, 2));
    for kind in Kind::ALL {
        row(&format!("{}, share of the copy roof", kind.name()), &|c| {
            cell(
                c.copy_fractions
                    .as_ref()
                    .and_then(|v| v.iter().find(|(k, _)| *k == kind).map(|(_, x)| *x)),
                3,
            )
        });
    }
    row("default scene, max abs error (gpu)", &|c| {
        c.max_abs_error.map_or("n/a".into(), |e| format!("{e:.3e}"))
    });
    row("rendered view, max abs error", &|c| {
        format!("{:.3e}", c.render_max_abs_error)
    });
    s
}

/// Writes `adapters.md` and `adapters.json` (each adapter's report.json in turn)
/// into `dir`.
pub fn write(dir: &Path, reports: &[MainJobReport]) -> Result<()> {
    let md = markdown(reports);
    write_atomically(&dir.join(ADAPTER_FILES[0]), |w| w.write_all(md.as_bytes()))?;
    let mut doc = serde_json::to_value(crate::study::provenance::Provenance::now("adapters", None))
        .expect("provenance serializes");
    doc["adapters"] = Value::Array(
        reports
            .iter()
            .map(crate::report::main_job::report_json)
            .collect(),
    );
    write_atomically(&dir.join(ADAPTER_FILES[1]), |w| {
        serde_json::to_writer_pretty(&mut *w, &doc).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })
}
