//! `cargo bench`: cost of each light kind × {cpu, gpu} × {uber, specialized} ×
//! numerics variants.
//!
//! Throughput is in vertex-lights. Before a variant is timed its output is checked
//! on a subsample against the bound the WGSL accuracy rules give its formulas
//! (`bounds`), so a fast wrong kernel cannot win.
//! `LIGHTBENCH_BENCH_QUICK=1` shrinks the sizes for a smoke run;
//! `LIGHTBENCH_KERNEL=uber|specialized` benches one kernel only;
//! `LIGHTBENCH_NUMERICS=precise,lecture,fast,compensated` (or `all`) picks the
//! numerics variants (default: precise).

use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use lightbench::builtin::{default_scene, single_kind_scene, torus, Kind};
use lightbench::features::{Kernel, Numerics, Variant};
use lightbench::model::PackedScene;
use lightbench::{cpu, reference, ErrorStats, Gpu, Points, Scene};

const LIGHTS: usize = 8;

fn vertices() -> usize {
    if std::env::var("LIGHTBENCH_BENCH_QUICK").as_deref() == Ok("1") {
        1 << 14
    } else {
        1 << 20
    }
}

/// Panics when `got` is outside its derived bound on every 64th point.
fn validate(name: &str, scene: &Scene, points: &Points, numerics: Numerics, got: &[[f32; 3]]) {
    let sample = points.every(64);
    let expected = reference::evaluate(scene, &sample);
    let bounds = lightbench::validate::case_bounds(scene, &sample, numerics);
    let values: Vec<[f32; 3]> = got.iter().step_by(64).copied().collect();
    for (b, v) in bounds.iter().zip(&values) {
        for (iv, &x) in b.channels.iter().zip(v) {
            assert!(
                iv.contains(x.into()),
                "{name}: {x} outside its bound {iv:?}"
            );
        }
    }
    let stats = ErrorStats::compare(&expected, &values);
    eprintln!("{name}: max abs error vs reference {:.3e}", stats.max_abs);
}

fn kernels() -> Vec<Kernel> {
    match std::env::var("LIGHTBENCH_KERNEL").as_deref() {
        Ok("uber") => vec![Kernel::Uber],
        Ok("specialized") => vec![Kernel::Specialized],
        _ => vec![Kernel::Uber, Kernel::Specialized],
    }
}

fn numerics() -> Vec<Numerics> {
    let Ok(list) = std::env::var("LIGHTBENCH_NUMERICS") else {
        return vec![Numerics::Precise];
    };
    if list == "all" {
        return Numerics::ALL.to_vec();
    }
    list.split(',')
        .map(|name| {
            Numerics::ALL
                .into_iter()
                .find(|n| n.name() == name.trim())
                .unwrap_or_else(|| panic!("LIGHTBENCH_NUMERICS: unknown variant {name}"))
        })
        .collect()
}

fn light_kind(c: &mut Criterion) {
    let n = vertices();
    let points = torus(n);
    let base = default_scene();
    let gpu = match Gpu::new() {
        Ok(g) => Some(g),
        Err(e) => {
            eprintln!("*** SKIP gpu benches: {e} ***");
            None
        }
    };
    let mut group = c.benchmark_group("light_kind");
    group.throughput(Throughput::Elements((n * LIGHTS) as u64));
    group.measurement_time(Duration::from_secs(3));
    group.sample_size(10);
    for kind in Kind::ALL {
        let scene = single_kind_scene(&base, kind, LIGHTS);
        let packed = PackedScene::new(&scene);
        let label = kind.name().replace([' ', '(', ')'], "");
        for (kernel, numerics) in kernels()
            .into_iter()
            .flat_map(|k| numerics().into_iter().map(move |n| (k, n)))
        {
            let v = Variant::new(kernel, numerics);
            let variant = format!("{}/{label}", v.name());
            let out = cpu::evaluate_packed(&packed, &points, v);
            validate(&format!("cpu/{variant}"), &scene, &points, numerics, &out);
            group.bench_function(BenchmarkId::new("cpu", &variant), |b| {
                b.iter(|| cpu::evaluate_packed(&packed, &points, v))
            });
            if let Some(gpu) = &gpu {
                let job = gpu.upload_with(&scene, &points, v).expect("upload");
                job.dispatch().expect("warm-up dispatch");
                let out = job.read().expect("read");
                validate(&format!("gpu/{variant}"), &scene, &points, numerics, &out);
                // Kernel wall time only (submit to completion, data resident).
                group.bench_function(BenchmarkId::new("gpu", &variant), |b| {
                    b.iter_custom(|iters| {
                        (0..iters)
                            .map(|_| job.dispatch().expect("dispatch"))
                            .sum::<Duration>()
                    })
                });
            }
        }
    }
    group.finish();
}

criterion_group!(benches, light_kind);
criterion_main!(benches);
