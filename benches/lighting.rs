//! `cargo bench`: cost of each light kind × {cpu, gpu} × {uber, specialized}.
//!
//! Throughput is in vertex-lights. Before a variant is timed its output is checked
//! against the f64 reference on a subsample, so a fast wrong kernel cannot win.
//! `LIGHTBENCH_BENCH_QUICK=1` shrinks the sizes for a smoke run;
//! `LIGHTBENCH_KERNEL=uber|specialized` benches one kernel only.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use lightbench::builtin::{default_scene, single_kind_scene, torus, Kind};
use lightbench::features::Kernel;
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

/// Panics when `got` is outside the agreement bound on every 64th point.
fn validate(name: &str, scene: &Scene, points: &Points, got: &[[f32; 3]]) {
    let sample = points.every(64);
    let expected = reference::evaluate(scene, &sample);
    let values: Vec<[f32; 3]> = got.iter().step_by(64).copied().collect();
    for (e, v) in expected.iter().zip(&values) {
        for c in 0..3 {
            let allowed = 1e-4 * e[c].abs() + 1e-6;
            assert!(
                (f64::from(v[c]) - e[c]).abs() <= allowed,
                "{name}: {} vs reference {}",
                v[c],
                e[c]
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
        for kernel in kernels() {
            let variant = format!("{}/{label}", kernel.name());
            let out = cpu::evaluate_packed(&packed, &points, kernel);
            validate(&format!("cpu/{variant}"), &scene, &points, &out);
            group.bench_function(BenchmarkId::new("cpu", &variant), |b| {
                b.iter(|| cpu::evaluate_packed(&packed, &points, kernel))
            });
            if let Some(gpu) = &gpu {
                let job = gpu.upload_with(&scene, &points, kernel).expect("upload");
                job.dispatch().expect("warm-up dispatch");
                let out = job.read().expect("read");
                validate(&format!("gpu/{variant}"), &scene, &points, &out);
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
