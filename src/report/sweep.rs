//! `sweep`'s rows as text, and its folder: sweep.json, sweep.csv and two plots.

use std::path::Path;

use crate::error::{Error, Result};
use crate::report::files::write_atomically;
use crate::report::plot::{self, Axes, Series};
use crate::study::provenance::Provenance;
use crate::study::sweep::SweepRow;

/// One line per row, for the terminal and the report.
pub fn format_row(r: &SweepRow) -> String {
    let what = match r.epsilon {
        None => "brute force".to_string(),
        Some(e) => format!("culled ε={e:e}"),
    };
    format!(
        "{:>6} lights  {:<18} frame {:>10.3} ms (lists {:>8.3} ms)  {:>8.1} lights/point  {:>7.3} ns/vertex-light  max error {:.2e}",
        r.lights,
        what,
        r.frame_seconds * 1e3,
        r.list_seconds * 1e3,
        r.mean_lights_per_point,
        r.ns_per_vertex_light,
        r.max_abs_error
    )
}

/// The files of a sweep folder.
pub const SWEEP_FILES: [&str; 4] = [
    "sweep.json",
    "sweep.csv",
    "time_vs_lights.svg",
    "error_vs_time.svg",
];

/// Writes `sweep.json`, `sweep.csv`, `time_vs_lights.svg` and `error_vs_time.svg`
/// into `dir` (each atomically).
pub fn write(dir: &Path, provenance: &Provenance, rows: &[SweepRow]) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display().to_string(), e))?;
    let mut doc = serde_json::to_value(provenance).expect("provenance serializes");
    doc["rows"] = serde_json::to_value(rows).expect("rows serialize");
    let json = serde_json::to_string_pretty(&doc).expect("rows serialize");
    write_atomically(&dir.join(SWEEP_FILES[0]), |w| {
        std::io::Write::write_all(w, json.as_bytes())
    })?;
    write_atomically(&dir.join(SWEEP_FILES[1]), |w| {
        use std::io::Write;
        writeln!(w, "lights,points,epsilon,list_seconds,shade_seconds,frame_seconds,binning_seconds,mean_lights_per_point,ns_per_vertex_light,max_abs_error,sampled_points")?;
        for r in rows {
            let eps = r.epsilon.map(|e| format!("{e:e}")).unwrap_or_default();
            writeln!(
                w,
                "{},{},{eps},{:e},{:e},{:e},{:e},{},{},{:e},{}",
                r.lights,
                r.points,
                r.list_seconds,
                r.shade_seconds,
                r.frame_seconds,
                r.binning_seconds,
                r.mean_lights_per_point,
                r.ns_per_vertex_light,
                r.max_abs_error,
                r.sampled_points
            )?;
        }
        Ok(())
    })?;
    let mut keys: Vec<Option<f64>> = Vec::new();
    for r in rows {
        if !keys.contains(&r.epsilon) {
            keys.push(r.epsilon);
        }
    }
    let name = |k: &Option<f64>| match k {
        None => "brute force".to_string(),
        Some(e) => format!("culled ε={e:e}"),
    };
    let series = |f: &dyn Fn(&SweepRow) -> (f64, f64)| -> Vec<Series> {
        keys.iter()
            .map(|k| Series {
                name: name(k),
                points: rows.iter().filter(|r| r.epsilon == *k).map(f).collect(),
            })
            .collect()
    };
    plot::series_svg(
        &dir.join(SWEEP_FILES[2]),
        "frame time against light count",
        Axes {
            x: "lights (count, log scale)",
            y: "frame time (s, log scale)",
            log_x: true,
            log_y: true,
            x_names: None,
        },
        &series(&|r| (r.lights as f64, r.frame_seconds)),
    )?;
    // Error against time at the largest light count, one point per ε.
    let top = rows.iter().map(|r| r.lights).max().unwrap_or(0);
    let points: Vec<plot::TradeOff> = rows
        .iter()
        .filter(|r| r.lights == top)
        .map(|r| plot::TradeOff {
            // The series names the method; the label only ε.
            label: r.epsilon.map_or(String::new(), |e| format!("ε={e:e}")),
            series: usize::from(r.epsilon.is_some()),
            ns: r.ns_per_vertex_light,
            // Brute force has only rounding error; a log axis needs it positive.
            error: r.max_abs_error.max(1e-12),
        })
        .collect();
    plot::error_time_svg(
        &dir.join(SWEEP_FILES[3]),
        &format!("max error against cost, {top} lights"),
        &["brute force", "culled"],
        &points,
    )
}
