//! The main job's report folder: `report.md` (the printed report), `report.json`
//! and `results.csv` (the numbers, for tools), SVG plots and the rendered PNG.

use std::io::Write;
use std::path::Path;

use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::report::files::write_atomically;
use crate::report::image::write_png_with_text;
use crate::report::plot::{error_time_svg, series_svg, Axes, Series, TradeOff};
use crate::study::main_job::{MainJobReport, Measured};

/// Every file the report folder holds (render.png only when a view was rendered).
pub const REPORT_FILES: [&str; 8] = [
    "report.md",
    "report.json",
    "results.csv",
    "kinds.svg",
    "light_count.svg",
    "size.svg",
    "numerics.svg",
    "render.png",
];

use crate::study::main_job::{Pick, ALL_BACKENDS, VARIANT_BACKENDS};

/// Writes the report folder `dir` (created if needed).
pub fn write_report(r: &MainJobReport, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display().to_string(), e))?;
    let md = format!(
        "# lightbench report\n\n\
         Written by `lightbench` (the main job). The numbers are also in `report.json` and \
         `results.csv`.\n\n```text\n{r}```\n\n\
         ![cost per vertex-light by light kind](kinds.svg)\n\n\
         ![light-count profile](light_count.svg)\n\n\
         ![size scaling](size.svg)\n\n\
         ![error against run time](numerics.svg)\n\n\
         ![the rendered view](render.png)\n"
    );
    write_atomically(&dir.join("report.md"), |w| w.write_all(md.as_bytes()))?;
    write_tables(r, dir)?;
    write_plots(r, dir)?;
    let v = &r.render;
    write_png_with_text(
        &dir.join("render.png"),
        (v.width, v.height),
        &v.image,
        v.encoding,
        &crate::study::picture::text_chunks(&v.exposure, v.preset),
    )
}

/// report.json and results.csv.
fn write_tables(r: &MainJobReport, dir: &Path) -> Result<()> {
    let json = report_json(r);
    write_atomically(&dir.join("report.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &json).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })?;
    write_atomically(&dir.join("results.csv"), |w| {
        w.write_all(b"section,backend,variant,parameter,value,unit,max_abs_error\n")?;
        for row in csv_rows(r) {
            w.write_all(row.as_bytes())?;
            w.write_all(b"\n")?;
        }
        Ok(())
    })
}

/// The SVG plots.
fn write_plots(r: &MainJobReport, dir: &Path) -> Result<()> {
    let kinds: Vec<&str> = r.vertex.kinds.iter().map(|(k, _)| k.name()).collect();
    let mut kind_series = Vec::new();
    for (name, costs, pick) in [
        ("cpu uber", &r.vertex_uber, (|p| Some(p.cpu)) as Pick),
        ("cpu specialized", &r.vertex, |p| Some(p.cpu)),
        ("cpu-simd", &r.vertex, |p| p.simd),
        ("gpu uber", &r.vertex_uber, |p| p.gpu),
        ("gpu specialized", &r.vertex, |p| p.gpu),
    ] {
        let points: Vec<(f64, f64)> = r
            .cost(costs, pick)
            .into_iter()
            .enumerate()
            .filter_map(|(i, c)| Some(((i + 1) as f64, c?)))
            .collect();
        if !points.is_empty() {
            kind_series.push(Series {
                name: name.into(),
                points,
            });
        }
    }
    let kind_axis = match r.options.lights_per_kind {
        1 => "light kind (one light over none)".to_string(),
        k => format!("light kind ({k} lights of one kind over one, per light added)"),
    };
    series_svg(
        &dir.join("kinds.svg"),
        "cost per vertex-light by light kind",
        Axes {
            x: &kind_axis,
            y: "ns per vertex-light",
            log_x: false,
            log_y: false,
            x_names: Some(&kinds),
        },
        &kind_series,
    )?;
    let per_backend = |f: &dyn Fn(Pick) -> Vec<(f64, f64)>| -> Vec<Series> {
        ALL_BACKENDS
            .iter()
            .map(|(name, pick)| Series {
                name: name.to_string(),
                points: f(*pick),
            })
            .filter(|s| !s.points.is_empty())
            .collect()
    };
    series_svg(
        &dir.join("light_count.svg"),
        &format!(
            "light-count profile, {} vertices, point lights",
            r.options.profile_vertices
        ),
        Axes {
            x: "point lights (count, log scale)",
            y: "ns per vertex (log scale)",
            log_x: true,
            log_y: true,
            x_names: None,
        },
        &per_backend(&|p| r.light_count_series(p)),
    )?;
    series_svg(
        &dir.join("size.svg"),
        &format!("size scaling, {} point lights", r.options.lights_per_kind),
        Axes {
            x: "vertices (count, log scale)",
            y: "ns per vertex-light",
            log_x: true,
            log_y: false,
            x_names: None,
        },
        &per_backend(&|p| r.size_series(p)),
    )?;
    error_time_svg(
        &dir.join("numerics.svg"),
        "error against run time per numerics variant",
        &["cpu", "gpu"],
        &trade_offs(r),
    )
}

/// The points of the error-against-run-time plot.
fn trade_offs(r: &MainJobReport) -> Vec<TradeOff> {
    let mut v = Vec::new();
    for (n, costs, default) in r.variants() {
        for (series, (_, pick)) in VARIANT_BACKENDS.into_iter().enumerate() {
            if let Some((ns, e)) = r.trade_off(costs, default, pick) {
                v.push(TradeOff {
                    label: n.name().to_string(),
                    series,
                    ns,
                    error: e.max_abs,
                });
            }
        }
    }
    v
}

fn secs(m: Option<Measured>) -> Value {
    m.map_or(Value::Null, |m| json!(m.median.as_secs_f64()))
}

/// Per light kind: costs per backend and kernel, and the gpu kernel's error.
fn kinds_json(r: &MainJobReport) -> Vec<Value> {
    r.vertex
        .kinds
        .iter()
        .zip(&r.vertex_uber.kinds)
        .enumerate()
        .map(|(i, ((kind, spec), (_, uber)))| {
            let c = |d, pick: Pick| r.cost(d, pick)[i];
            let setup = |d, pick: Pick| r.first_light_setup(d, pick)[i];
            let resolved = |pick: Pick| r.resolved(&r.vertex, pick)[i];
            json!({
                "kind": kind.name(),
                "ns_per_vertex_light": {
                    "cpu_uber": c(&r.vertex_uber, |p| Some(p.cpu)),
                    "cpu_specialized": c(&r.vertex, |p| Some(p.cpu)),
                    "cpu_simd": c(&r.vertex, |p| p.simd),
                    "gpu_uber": c(&r.vertex_uber, |p| p.gpu),
                    "gpu_specialized": c(&r.vertex, |p| p.gpu),
                },
                "ns_per_vertex_light_resolved": {
                    "cpu_specialized": resolved(|p| Some(p.cpu)),
                    "cpu_simd": resolved(|p| p.simd),
                    "gpu_specialized": resolved(|p| p.gpu),
                },
                "first_light_setup_ns_per_vertex": {
                    "cpu_specialized": setup(&r.vertex, |p| Some(p.cpu)),
                    "cpu_simd": setup(&r.vertex, |p| p.simd),
                    "gpu_specialized": setup(&r.vertex, |p| p.gpu),
                },
                "seconds": {
                    "cpu_specialized": secs(Some(spec.cpu)),
                    "gpu_specialized": secs(spec.gpu),
                    "gpu_uber": secs(uber.gpu),
                },
                "gpu_max_abs_error": spec.gpu.map(|g| g.error.max_abs),
            })
        })
        .collect()
}

/// Per backend: the light-count and size profiles and their fits.
fn profiles_json(r: &MainJobReport) -> Value {
    ALL_BACKENDS
        .iter()
        .map(|(name, pick)| {
            let fit = r
                .light_count_fit(*pick)
                .map(|(a, b)| json!({"fixed_ns_per_vertex": a, "ns_per_vertex_light": b}));
            (
                name.to_string(),
                json!({
                    "light_count_fit": fit,
                    "size_exponent": r.size_exponent(*pick),
                    "light_count": r.light_count_series(*pick),
                    "size_ns_per_vertex_light": r.size_series(*pick),
                }),
            )
        })
        .collect::<serde_json::Map<_, _>>()
        .into()
}

/// Per preset: its models, costs per backend, and its difference from the lecture.
fn presets_json(r: &MainJobReport) -> Vec<Value> {
    r.presets
        .iter()
        .map(|p| {
            let n = r.options.profile_vertices.max(1) as f64 * p.lights.max(1) as f64;
            let ns = |m: Option<Measured>| m.map(|m| m.median.as_secs_f64() * 1e9 / n);
            let error = |m: Option<Measured>| m.map(|m| m.error.max_abs);
            json!({
                "preset": p.preset,
                "models": p.models,
                "ns_per_vertex_light": {
                    "cpu": ns(Some(p.pair.cpu)),
                    "cpu_simd": ns(p.pair.simd),
                    "gpu": ns(p.pair.gpu),
                },
                "max_abs_error": {
                    "cpu": p.pair.cpu.error.max_abs,
                    "cpu_simd": error(p.pair.simd),
                    "gpu": error(p.pair.gpu),
                },
                "displayed_difference_from_lecture": {
                    "max": p.vs_lecture_max,
                    "mean": p.vs_lecture_mean,
                },
            })
        })
        .collect()
}

/// The report's numbers as one JSON object (times in seconds or ns as named).
pub fn report_json(r: &MainJobReport) -> Value {
    let mut doc = serde_json::to_value(&r.provenance).expect("provenance serializes");
    let body = json!({
        "workload": r.workload,
        "metrics": r.metrics(),
        "device": r.device,
        "device_limits": r.device_limits,
        "cpu_threads": r.cpu_threads,
        "simd_path": r.simd_path,
        "vertices": r.options.vertices,
        "lights_per_kind": r.options.lights_per_kind,
        "runs": r.options.runs,
        "light_kind": kinds_json(r),
        "profiles": profiles_json(r),
        "profile_vertices": r.options.profile_vertices,
        "numerics": trade_offs(r).iter().map(|t| json!({
            "variant": t.label,
            "backend": if t.series == 0 { "cpu" } else { "gpu" },
            "ns_per_vertex_light": t.ns,
            "max_abs_error": t.error,
        })).collect::<Vec<_>>(),
        "accumulation": r.accumulation,
        "rebase": r.rebase,
        "many_lights": {"backend": r.many_lights_backend, "rows": r.many_lights},
        "presets": presets_json(r),
        "roofline": r.roofline,
        "last_level_cache": r.last_level_cache.map(|(level, bytes)| json!({"level": level, "bytes": bytes})),
        "render": {
            "width": r.render.width,
            "height": r.render.height,
            "covered": r.render.covered,
            "backend": r.render.backend,
            "exposure": r.render.exposure.describe(),
            "exposure_scale": r.render.exposure.scale(),
        },
        "copy_fraction": r.copy_fractions().map(|v| v.iter().map(|(k, x)| json!({"kind": k.name(), "fraction": x})).collect::<Vec<_>>()),
    });
    // The provenance's fields first, then the report's.
    if let (Value::Object(head), Value::Object(body)) = (&mut doc, body) {
        head.extend(body);
    }
    doc
}

fn csv_rows(r: &MainJobReport) -> Vec<String> {
    let mut rows = Vec::new();
    let e = |x: f64| format!("{x:e}");
    for (variant, costs) in [("uber", &r.vertex_uber), ("specialized", &r.vertex)] {
        for (backend, pick) in ALL_BACKENDS {
            let c = r.cost(costs, pick);
            for (i, (kind, p)) in costs.kinds.iter().enumerate() {
                if let (Some(ns), Some(m)) = (c[i], pick(p)) {
                    rows.push(format!(
                        "light_kind,{backend},{variant},{},{},ns/vertex-light,{}",
                        kind.name(),
                        e(ns),
                        e(m.error.max_abs)
                    ));
                }
            }
        }
    }
    for t in trade_offs(r) {
        let backend = if t.series == 0 { "cpu" } else { "gpu" };
        rows.push(format!(
            "numerics,{backend},{},mean over kinds,{},ns/vertex-light,{}",
            t.label,
            e(t.ns),
            e(t.error)
        ));
    }
    for (backend, pick) in ALL_BACKENDS {
        for (l, ns) in r.light_count_series(pick) {
            rows.push(format!(
                "light_count,{backend},specialized,{l},{},ns/vertex,",
                e(ns)
            ));
        }
        for (n, ns) in r.size_series(pick) {
            rows.push(format!(
                "size,{backend},specialized,{n},{},ns/vertex-light,",
                e(ns)
            ));
        }
    }
    for a in &r.accumulation {
        let mut add = |backend: &str, v: [f64; 2]| {
            for (variant, x) in [("naive", v[0]), ("compensated", v[1])] {
                rows.push(format!(
                    "accumulation,{backend},{variant},{},{},relative error,",
                    a.lights,
                    e(x)
                ));
            }
        };
        add("cpu", a.cpu);
        if let Some(g) = a.gpu {
            add("gpu", g);
        }
    }
    for b in &r.rebase {
        let mut add = |backend: &str, v: [f64; 2]| {
            for (variant, x) in [("world", v[0]), ("rebased", v[1])] {
                rows.push(format!(
                    "rebase,{backend},{variant},{},{},relative error,",
                    e(b.offset),
                    e(x)
                ));
            }
        };
        add("cpu", b.cpu);
        if let Some(g) = b.gpu {
            add("gpu", g);
        }
    }
    rows
}
