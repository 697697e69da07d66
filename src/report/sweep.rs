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
        Some(_) => format!("{} (floor {:.1e})", series_name(r), r.epsilon_floor),
        None => series_name(r),
    };
    let error = if r.estimated {
        "not measured".to_string()
    } else {
        format!("{:.2e}", r.max_abs_error)
    };
    format!(
        "{:>7} lights  {:<34} frame {:>10.3} ms (lists {:>8.3} ms)  {:>8.1} lights/point  {:>7.3} ns/vertex-light  {:>8.1} MiB  max error {error}",
        r.lights,
        what,
        r.frame_seconds * 1e3,
        r.list_seconds * 1e3,
        r.mean_lights_per_point,
        r.ns_per_vertex_light,
        r.memory_bytes as f64 / f64::from(1u32 << 20),
    )
}

/// A row's method: brute force (measured or estimated) or culled at its ε.
fn series_name(r: &SweepRow) -> String {
    match (r.epsilon, r.estimated) {
        (None, false) => "brute force".to_string(),
        (None, true) => "brute force (estimated)".to_string(),
        (Some(e), _) => format!("culled ε={e:e}"),
    }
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
        writeln!(w, "lights,points,epsilon,list_seconds,shade_seconds,frame_seconds,binning_seconds,mean_lights_per_point,ns_per_vertex_light,estimated,list_entries,epsilon_floor,memory_bytes,max_abs_error,sampled_points")?;
        for r in rows {
            let eps = r.epsilon.map(|e| format!("{e:e}")).unwrap_or_default();
            // An estimate's error was not measured: an empty field.
            let err = if r.estimated {
                String::new()
            } else {
                format!("{:e}", r.max_abs_error)
            };
            writeln!(
                w,
                "{},{},{eps},{:e},{:e},{:e},{:e},{},{},{},{},{:e},{},{err},{}",
                r.lights,
                r.points,
                r.list_seconds,
                r.shade_seconds,
                r.frame_seconds,
                r.binning_seconds,
                r.mean_lights_per_point,
                r.ns_per_vertex_light,
                r.estimated,
                r.list_entries,
                r.epsilon_floor,
                r.memory_bytes,
                r.sampled_points
            )?;
        }
        Ok(())
    })?;
    // One series per method; estimated brute force is a series of its own, so
    // the plot marks it.
    let mut keys: Vec<String> = Vec::new();
    for r in rows {
        if !keys.contains(&series_name(r)) {
            keys.push(series_name(r));
        }
    }
    let series = |f: &dyn Fn(&SweepRow) -> (f64, f64)| -> Vec<Series> {
        keys.iter()
            .map(|k| Series {
                name: k.clone(),
                points: rows
                    .iter()
                    .filter(|r| series_name(r) == *k)
                    .map(f)
                    .collect(),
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
        .filter(|r| r.lights == top && !r.estimated)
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
