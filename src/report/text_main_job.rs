//! The main job's printed report (also report.md).

use std::fmt;
use std::time::Duration;

use crate::input::builtin;
use crate::study::main_job::*;

fn opt(v: Option<f64>, precision: usize) -> String {
    v.map_or_else(|| "n/a".into(), |x| format!("{x:.precision$}"))
}

/// Two cpu values and two gpu values (n/a without a gpu), 11 wide each.
fn cpu_gpu_pair(cpu: [f64; 2], gpu: Option<[f64; 2]>) -> String {
    format!(
        "{:>11.2e} {:>11.2e} {:>11} {:>11}",
        cpu[0],
        cpu[1],
        opt_e(gpu.map(|g| g[0])),
        opt_e(gpu.map(|g| g[1]))
    )
}

fn opt_e(v: Option<f64>) -> String {
    v.map_or_else(|| "n/a".into(), |x| format!("{x:.3e}"))
}

/// The light-count profile, the size scaling and the roofline.
fn profiles(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    light_count(job, f)?;
    size_scaling(job, f)?;
    roofline(job, f)?;
    writeln!(f)
}

/// ns per vertex against the light count, with the fit.
fn light_count(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    writeln!(
        f,
        "Light-count profile: ns per vertex with L point lights, {} vertices, specialized; fit t = fixed + L·per-light (relative least squares; above 512 lights the kernel reads lights from the storage buffer instead of the uniform array)",
        job.options.profile_vertices
    )?;
    writeln!(
        f,
        "  {:>6} {:>10} {:>10} {:>10}",
        "L", "cpu", "cpu-simd", "gpu"
    )?;
    for (l, p) in &job.light_count {
        let n = job.options.profile_vertices.max(1) as f64;
        let ns = |m: Option<Measured>| m.map(|m| m.median.as_secs_f64() * 1e9 / n);
        writeln!(
            f,
            "  {:>6} {:>10} {:>10} {:>10}",
            l,
            opt(ns(Some(p.cpu)), 2),
            opt(ns(p.simd), 2),
            opt(ns(p.gpu), 2)
        )?;
    }
    for (name, pick) in ALL_BACKENDS {
        if let Some((a, b)) = job.light_count_fit(pick) {
            writeln!(
                f,
                "  fit {name:<8}: fixed {a:.2} ns per vertex + {b:.3} ns per vertex-light"
            )?;
        }
    }
    writeln!(f)?;
    Ok(())
}

/// ns per vertex-light against the vertex count, with the exponent and cache fit.
fn size_scaling(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    writeln!(
        f,
        "Size scaling: ns per vertex-light with {} point lights, specialized; fitted exponent of time vs vertices from 1e5 up (1 = linear)",
        job.options.lights_per_kind
    )?;
    writeln!(
        f,
        "  {:>9} {:>10} {:>10} {:>10}",
        "vertices", "cpu", "cpu-simd", "gpu"
    )?;
    let series: Vec<Vec<(f64, f64)>> = ALL_BACKENDS
        .iter()
        .map(|(_, p)| job.size_series(*p))
        .collect();
    for (i, (n, _)) in job.sizes.iter().enumerate() {
        let at = |s: &Vec<(f64, f64)>| s.iter().find(|q| q.0 == *n as f64).map(|q| q.1);
        let _ = i;
        writeln!(
            f,
            "  {:>9} {:>10} {:>10} {:>10}",
            n,
            opt(at(&series[0]), 3),
            opt(at(&series[1]), 3),
            opt(at(&series[2]), 3)
        )?;
    }
    let exps: Vec<String> = ALL_BACKENDS
        .iter()
        .map(|(name, p)| format!("{name} {}", opt(job.size_exponent(*p), 3)))
        .collect();
    writeln!(f, "  fitted exponent: {}", exps.join(", "))?;
    let bytes = |n: usize| n as f64 * 48.0;
    match job.last_level_cache {
        Some((level, size)) => {
            let fit: Vec<String> = job
                .sizes
                .iter()
                .map(|(n, _)| {
                    let verdict = if bytes(*n) <= size as f64 {
                        "fits"
                    } else {
                        "does not fit"
                    };
                    format!("{n} ({:.1} MB) {verdict}", bytes(*n) * 1e-6)
                })
                .collect();
            writeln!(
                f,
                "  buffers are 48 bytes a vertex; the last-level cache (L{level}, {:.1} MiB per sysfs) holds: {}",
                size as f64 / 1048576.0,
                fit.join(", ")
            )?;
        }
        None => writeln!(
            f,
            "  buffers are 48 bytes a vertex (the cache size is not known here)"
        )?,
    }
    Ok(())
}

/// The gpu roofs and each kernel's share of them.
fn roofline(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    if let (Some(r), Some(fr)) = (&job.roofline, job.copy_fractions()) {
        writeln!(f)?;
        let kinds: Vec<String> = fr
            .iter()
            .map(|(k, x)| format!("{} {:.1}%", k.name(), 100.0 * x))
            .collect();
        writeln!(
            f,
            "Roofline (gpu): copy kernel {:.1} GB/s ({:.1} M items/s of 48 B), fma kernel {:.1} GFLOP/s; the specialized 8-light kernels run at {} of the copy kernel's item rate",
            r.copy_bytes_per_second * 1e-9,
            r.copy_items_per_second * 1e-6,
            r.fma_flops_per_second * 1e-9,
            kinds.join(", ")
        )?;
        let costs = job.cost(&job.vertex, |p: &PerBackend| p.gpu);
        let flops: Vec<String> = job
            .vertex
            .kinds
            .iter()
            .zip(costs)
            .filter_map(|((k, _), c)| {
                Some(format!(
                    "{} {:.0}",
                    k.name(),
                    c? * 1e-9 * r.fma_flops_per_second
                ))
            })
            .collect();
        writeln!(
            f,
            "  one vertex-light takes the time of this many flops of fma work: {}",
            flops.join(", ")
        )?;
    }
    Ok(())
}

impl fmt::Display for MainJobReport {
    /// The sections in order, each ending with a blank line.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sections = [
            header,
            vertex_costs,
            texel_costs,
            errors,
            numerics,
            profiles,
            light_count_and_accumulation,
            rebase,
            many_lights,
            presets,
            render,
        ];
        for section in sections {
            section(self, f)?;
        }
        Ok(())
    }
}

fn header(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let o = &job.options;
    writeln!(
        f,
        "lightbench: per-vertex lighting of a procedural torus, {} vertices, uber and specialized kernels; per-texel lighting of the same points",
        o.vertices
    )?;
    match &job.device {
        Some(d) => {
            writeln!(f, "gpu: {d}")?;
            if let Some(l) = &job.device_limits {
                writeln!(f, "gpu limits: {l}")?;
            }
            if let Some(t) = &job.provenance.tuning {
                writeln!(
                    f,
                    "gpu {} (docs/commands.md, `lightbench adapters`)",
                    t.describe()
                )?;
            }
        }
        None => writeln!(f, "gpu: none (no adapter; CPU only)")?,
    }
    let lp = std::env::var("LP_NUM_THREADS").unwrap_or_else(|_| "unset".into());
    writeln!(
        f,
        "cpu: f32, {} rayon threads, cpu-simd {}; LP_NUM_THREADS={lp} (lavapipe's thread count)",
        job.cpu_threads, job.simd_path
    )?;
    writeln!(f)?;
    Ok(())
}

/// How the marginal cost is taken (`MainJobReport::cost`), for a table's heading.
fn marginal_rule(k: usize) -> String {
    match k {
        1 => "marginal: one light of a kind over the same kernel with none".to_string(),
        _ => {
            format!("marginal: {k} lights of one kind over one light of that kind, per light added")
        }
    }
}

/// Each kind's `first_light_setup` in `d` on each backend, as one line's items.
fn setups(job: &MainJobReport, d: &DomainCosts, backends: &[(&str, Pick)]) -> String {
    let columns: Vec<Vec<Option<f64>>> = backends
        .iter()
        .map(|(_, pick)| job.first_light_setup(d, pick))
        .collect();
    d.kinds
        .iter()
        .enumerate()
        .map(|(i, (kind, _))| {
            let cells: Vec<String> = backends
                .iter()
                .zip(&columns)
                .map(|((name, _), c)| format!("{name} {}", opt(c[i], 2)))
                .collect();
            format!("{} {}", kind.name(), cells.join(" "))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn vertex_costs(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let o = &job.options;
    writeln!(
        f,
        "Cost per vertex-light, ns ({}; median of {} runs; gpu: submit→done wall time, data resident; speedup: uber/specialized time of the whole scene)",
        marginal_rule(o.lights_per_kind),
        o.runs
    )?;
    writeln!(
        f,
        "  {:<16} {:>9} {:>9} {:>8} {:>9}   {:>9} {:>9} {:>8}   {:>10}",
        "kind",
        "cpu uber",
        "cpu spec",
        "speedup",
        "cpu simd",
        "gpu uber",
        "gpu spec",
        "speedup",
        "gpu err"
    )?;
    let cpu = |p: &PerBackend| Some(p.cpu);
    let gpu = |p: &PerBackend| p.gpu;
    let simd = job.cost(&job.vertex, |p: &PerBackend| p.simd);
    let columns = [
        job.cost(&job.vertex_uber, cpu),
        job.cost(&job.vertex, cpu),
        job.cost(&job.vertex_uber, gpu),
        job.cost(&job.vertex, gpu),
    ];
    let ratio = |a: Option<f64>, b: Option<f64>| a.zip(b).map(|(a, b)| a / b);
    // Speedup on the whole single-kind scene (uber time / specialized time),
    // not on the marginal costs, which subtract each kernel's own baseline.
    let total = |m: Option<Measured>| m.map(|m| m.median.as_secs_f64());
    for (i, (kind, spec)) in job.vertex.kinds.iter().enumerate() {
        let uber = &job.vertex_uber.kinds[i].1;
        let uber_err = job.vertex_uber.kinds[i].1.gpu.map(|g| g.error.max_abs);
        let err = spec
            .gpu
            .map(|g| g.error.max_abs)
            .zip(uber_err)
            .map(|(a, b)| a.max(b));
        writeln!(
            f,
            "  {:<16} {:>9} {:>9} {:>8} {:>9}   {:>9} {:>9} {:>8}   {:>10}",
            kind.name(),
            opt(columns[0][i], 3),
            opt(columns[1][i], 3),
            opt(ratio(total(Some(uber.cpu)), total(Some(spec.cpu))), 2),
            opt(simd[i], 3),
            opt(columns[2][i], 3),
            opt(columns[3][i], 3),
            opt(ratio(total(uber.gpu), total(spec.gpu)), 2),
            opt_e(err),
        )?;
    }
    vertex_ratios(job, f)?;
    writeln!(f)?;
    Ok(())
}

/// Below the per-kind table: fixed costs, directional/point ratios, the
/// diffuse-only costs and the pipeline compile times.
fn vertex_ratios(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let cpu = |p: &PerBackend| Some(p.cpu);
    let gpu = |p: &PerBackend| p.gpu;
    let ratio = |a: Option<f64>, b: Option<f64>| a.zip(b).map(|(a, b)| a / b);
    let fixed = |m: Option<Measured>| m.map(|m| job.ns_per_point(&m));
    writeln!(
        f,
        "  {:<16} {:>9} {:>9} {:>8} {:>9}   {:>9} {:>9}   (ns per vertex with no lights)",
        "fixed cost",
        opt(fixed(Some(job.vertex_uber.baseline.cpu)), 3),
        opt(fixed(Some(job.vertex.baseline.cpu)), 3),
        "",
        opt(fixed(job.vertex.baseline.simd), 3),
        opt(fixed(job.vertex_uber.baseline.gpu), 3),
        opt(fixed(job.vertex.baseline.gpu), 3),
    )?;
    if job.options.lights_per_kind > 1 {
        writeln!(
            f,
            "  first light's setup, specialized (ns per vertex beyond its marginal cost: the loads and normalizations a kernel without lights skips): {}",
            setups(job, &job.vertex, &ALL_BACKENDS)
        )?;
    }
    let noisy = std::cell::Cell::new(false);
    // A cell resting on a cost within the runs' spread says so.
    let marked = |cell: String, in_noise: bool| match in_noise {
        true => format!("{cell} (in the noise)"),
        false => cell,
    };
    let dir_point = |d: &DomainCosts, pick: &dyn Fn(&PerBackend) -> Option<Measured>| {
        let c = job.cost(d, pick);
        let in_noise = job.resolved(d, pick)[..2].contains(&Some(false));
        noisy.set(noisy.get() || in_noise);
        marked(opt(ratio(c[0], c[1]), 2), in_noise)
    };
    let simd = |p: &PerBackend| p.simd;
    writeln!(
        f,
        "  directional/point cost, specialized: cpu {}, cpu-simd {}, gpu {}; diffuse only (no specular pow): cpu {}, gpu {}",
        dir_point(&job.vertex, &cpu),
        dir_point(&job.vertex, &simd),
        dir_point(&job.vertex, &gpu),
        dir_point(&job.diffuse_only, &cpu),
        dir_point(&job.diffuse_only, &gpu),
    )?;
    if noisy.get() {
        let (more, fewer) = match job.options.lights_per_kind {
            1 => ("one-light".to_string(), "no-light"),
            k => (format!("{k}-light"), "one-light"),
        };
        let why = super::within_spread(&more, fewer, "its marginal cost");
        writeln!(f, "    (in the noise: for a kind of that ratio, {why})")?;
    }
    let diffuse = |pick: &dyn Fn(&PerBackend) -> Option<Measured>, kind: usize| {
        let in_noise = job.resolved(&job.diffuse_only, pick)[kind] == Some(false);
        marked(opt(job.cost(&job.diffuse_only, pick)[kind], 3), in_noise)
    };
    writeln!(
        f,
        "  diffuse only, specialized, ns per vertex-light: directional cpu {} gpu {}, point cpu {} gpu {}",
        diffuse(&cpu, 0),
        diffuse(&gpu, 0),
        diffuse(&cpu, 1),
        diffuse(&gpu, 1),
    )?;
    let ms = |d: Option<Duration>| d.map(|d| d.as_secs_f64() * 1e3);
    let compiles: Vec<String> = job
        .vertex
        .kinds
        .iter()
        .filter_map(|(kind, p)| {
            let g = p.gpu?;
            Some(format!(
                "{} {} + {}",
                kind.name(),
                opt(ms(g.compile), 1),
                opt(ms(g.first.map(|t| t.saturating_sub(g.median))), 1)
            ))
        })
        .collect();
    if !compiles.is_empty() {
        writeln!(
            f,
            "  gpu specialized pipeline creation + first-dispatch overhead (JIT), ms: {}",
            compiles.join(", ")
        )?;
    }
    Ok(())
}

fn texel_costs(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let cpu = |p: &PerBackend| Some(p.cpu);
    let gpu = |p: &PerBackend| p.gpu;
    let fixed = |m: Option<Measured>| m.map(|m| job.ns_per_point(&m));
    let o = &job.options;
    writeln!(
        f,
        "Per texel, specialized (the same points as a {}-wide G-buffer, textureLoad in, storage texture out), ns per texel-light ({})",
        o.texel_width,
        marginal_rule(o.lights_per_kind)
    )?;
    let texel = [job.cost(&job.texel, cpu), job.cost(&job.texel, gpu)];
    for (i, (kind, p)) in job.texel.kinds.iter().enumerate() {
        writeln!(
            f,
            "  {:<16} cpu {:>9} gpu {:>9}   gpu err {:>10}",
            kind.name(),
            opt(texel[0][i], 3),
            opt(texel[1][i], 3),
            opt_e(p.gpu.map(|g| g.error.max_abs)),
        )?;
    }
    writeln!(
        f,
        "  {:<16} cpu {:>9} gpu {:>9}   (ns per texel with no lights)",
        "fixed cost",
        opt(fixed(Some(job.texel.baseline.cpu)), 3),
        opt(fixed(job.texel.baseline.gpu), 3),
    )?;
    if o.lights_per_kind > 1 {
        writeln!(
            f,
            "  first light's setup, ns per texel beyond its marginal cost: {}",
            setups(job, &job.texel, &VARIANT_BACKENDS)
        )?;
    }
    writeln!(f)?;
    Ok(())
}

fn errors(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    writeln!(
        f,
        "Error against the f64 reference, default scene per vertex ({} lights), {} sampled vertices",
        builtin::default_scene().lights.len(),
        job.sample_points
    )?;
    writeln!(
        f,
        "  {:<8} {:>12} {:>12} {:>12} {:>10}",
        "backend", "max abs", "max rel", "mean abs", "non-finite"
    )?;
    let mut row = |name: &str, m: &Measured| {
        writeln!(
            f,
            "  {:<8} {:>12.3e} {:>12.3e} {:>12.3e} {:>10}",
            name, m.error.max_abs, m.error.max_rel, m.error.mean_abs, m.error.non_finite
        )
    };
    row("cpu", &job.default_scene.cpu)?;
    if let Some(g) = &job.default_scene.gpu {
        row("gpu", g)?;
    }
    writeln!(f)?;
    Ok(())
}

fn numerics(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    writeln!(
        f,
        "Error against run time, per vertex, specialized kernel, each numerics variant: ns per vertex-light (mean over the 4 kinds; per kind dir/point/hard/smooth), error vs f64 over the default and per-kind scenes"
    )?;
    writeln!(
        f,
        "  {:<12} {:<4} {:>8}   {:<27} {:>10} {:>10} {:>10}",
        "variant", "", "ns", "per kind", "max abs", "max rel", "mean abs"
    )?;
    for (n, costs, default) in job.variants() {
        for (backend, pick) in VARIANT_BACKENDS {
            let Some((ns, e)) = job.trade_off(costs, default, pick) else {
                continue;
            };
            let kinds: Vec<String> = job
                .cost(costs, pick)
                .into_iter()
                .map(|c| opt(c, 2))
                .collect();
            writeln!(
                f,
                "  {:<12} {:<4} {:>8.3}   {:<27} {:>10.3e} {:>10.3e} {:>10.3e}",
                n.name(),
                backend,
                ns,
                kinds.join("/"),
                e.max_abs,
                e.max_rel,
                e.mean_abs
            )?;
        }
    }
    writeln!(f)?;
    Ok(())
}

fn light_count_and_accumulation(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    writeln!(
        f,
        "Accumulation over n lights (directional, intensities 1e-3..1, 8 points), max relative error vs f64: naive (precise) and compensated; bound γ(n)·Σ|x|/|Σx| for any order; gpu n/a beyond the device's loop budget"
    )?;
    writeln!(
        f,
        "  {:>6} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "n", "cpu naive", "cpu comp.", "gpu naive", "gpu comp.", "naive bound"
    )?;
    for r in &job.accumulation {
        writeln!(
            f,
            "  {:>6} {} {:>11.2e}",
            r.lights,
            cpu_gpu_pair(r.cpu, r.gpu),
            r.naive_bound
        )?;
    }
    writeln!(f)?;
    Ok(())
}

fn rebase(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    writeln!(
        f,
        "Large world coordinates (a point light 0.5 from 256 points, the scene moved by the offset in x and y), max relative error vs f64: rounded to f32 in world coordinates, and rebased to the camera in f64 first (`eval --rebase camera`)"
    )?;
    writeln!(
        f,
        "  {:>8} {:>11} {:>11} {:>11} {:>11}",
        "offset", "cpu world", "cpu rebased", "gpu world", "gpu rebased"
    )?;
    for r in &job.rebase {
        writeln!(f, "  {:>8.0e} {}", r.offset, cpu_gpu_pair(r.cpu, r.gpu))?;
    }
    writeln!(f)?;
    Ok(())
}

fn many_lights(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    writeln!(
        f,
        "Many lights ({}; the city: street lamps over {} ground vertices, `lightbench sweep` for more), brute force against culling at ε = 1e-3 (error vs the unculled f64 reference on a sample):",
        job.many_lights_backend,
        job.many_lights.first().map_or(0, |r| r.points)
    )?;
    for r in &job.many_lights {
        writeln!(f, "  {}", crate::report::sweep::format_row(r))?;
    }
    writeln!(f)?;
    Ok(())
}

fn presets(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    writeln!(
        f,
        "Light models of other systems (scenes/engines.json under each preset, {} torus vertices, specialized precise; `lightbench compare` for every pair): ns per vertex-light, max error vs f64, and the displayed difference from the lecture preset on the built-in view",
        job.options.profile_vertices
    )?;
    writeln!(
        f,
        "  {:<12} {:>8} {:>8} {:>8} {:>10} {:>10} {:>10}  models",
        "preset", "cpu", "cpu-simd", "gpu", "max error", "vs lecture", "mean"
    )?;
    for r in &job.presets {
        let n = job.options.profile_vertices.max(1) as f64 * r.lights.max(1) as f64;
        let ns = |m: Option<Measured>| opt(m.map(|m| m.median.as_secs_f64() * 1e9 / n), 2);
        let worst = [Some(r.pair.cpu), r.pair.simd, r.pair.gpu]
            .iter()
            .flatten()
            .map(|m| m.error.max_abs)
            .fold(0.0, f64::max);
        writeln!(
            f,
            "  {:<12} {:>8} {:>8} {:>8} {:>10.2e} {:>10.3} {:>10.4}  {}",
            r.preset,
            ns(Some(r.pair.cpu)),
            ns(r.pair.simd),
            ns(r.pair.gpu),
            worst,
            r.vs_lecture_max,
            r.vs_lecture_mean,
            r.models
        )?;
    }
    writeln!(f)?;
    Ok(())
}

fn render(job: &MainJobReport, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let r = &job.render;
    let per_texel_light =
        r.measured.median.as_secs_f64() * 1e9 / (r.covered.max(1) as f64 * r.lights.max(1) as f64);
    writeln!(
        f,
        "Rendered view {}x{} per texel ({} texels covered, {} lights), {}: {:.2} ms per frame, {:.3} ns per covered texel-light (fixed costs included)",
        r.width,
        r.height,
        r.covered,
        r.lights,
        r.backend,
        r.measured.median.as_secs_f64() * 1e3,
        per_texel_light
    )?;
    write!(
        f,
        "  max error vs reference on every texel: {:.3e}",
        r.measured.error.max_abs
    )?;
    if let Some(h) = &r.f16_normals {
        write!(f, "; with rgba16float normals: {:.3e}", h.max_abs)?;
    }
    writeln!(f)?;
    writeln!(f, "  exposure: {}", r.exposure.describe())?;
    Ok(())
}
