//! `cargo bench`: criterion groups, throughput in vertex-lights.
//!
//! - `light_kind`: each light kind × {cpu (scalar), cpu-simd, gpu} × {uber,
//!   specialized} × numerics (cpu-simd: specialized, precise);
//! - `light_count`: 1 … 4096 point lights at a fixed vertex count;
//! - `size`: 1e3 … 1e7 vertices at 8 point lights;
//! - `domain`: per vertex vs per texel at equal counts (gpu);
//! - `roofline`: a copy kernel with the per-vertex kernel's bytes an item (throughput
//!   in bytes) and an fma-chain kernel (throughput in flops), on the gpu;
//! - `light_model`: the engines scene under each preset (attenuation, cone edge,
//!   specular and transfer of each system).
//!
//! Before a variant is timed its output is checked on a subsample against the bound
//! the WGSL accuracy rules give its formulas (`bounds`), so a fast wrong kernel
//! cannot win. GPU times are the kernel's (submit → completion, data resident).
//! `LIGHTBENCH_BENCH_QUICK=1` shrinks every size for a smoke run (CI runs it in
//! criterion's test mode, one iteration each); `LIGHTBENCH_KERNEL=uber|specialized`
//! and `LIGHTBENCH_NUMERICS=precise,lecture,fast,compensated` (or `all`) narrow
//! `light_kind` (default: both kernels, precise).

#[path = "../tests/suite/common/skip.rs"]
mod skip;

use std::time::Duration;

use criterion::measurement::WallTime;
use criterion::{
    criterion_group, criterion_main, BenchmarkGroup, BenchmarkId, Criterion, Throughput,
};
use lightbench::eval::cpu;
use lightbench::gpu::TexelOptions;
use lightbench::input::builtin::{default_scene, single_kind_scene, torus, Kind};
use lightbench::input::gbuffer::GBuffer;
use lightbench::kernel::features::{Kernel, Numerics, Variant};
use lightbench::kernel::pack::PackedScene;
use lightbench::study::bench::check_sample;
use lightbench::Gpu;
use lightbench::Points;
use lightbench::Scene;

const LIGHTS: usize = 8;

fn quick() -> bool {
    std::env::var("LIGHTBENCH_BENCH_QUICK").as_deref() == Ok("1")
}

fn vertices() -> usize {
    if quick() {
        1 << 14
    } else {
        1 << 20
    }
}

/// Panics (the bench fails) when a sampled result is outside its derived bound.
fn validate(name: &str, scene: &Scene, points: &Points, v: Variant, got: &[[f32; 3]]) {
    let (_, stats) =
        check_sample(scene, points, got, v, 64, name).unwrap_or_else(|e| panic!("{e}"));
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

/// The GPU, or `None` after the suite's loud SKIP (a panic under
/// `LIGHTBENCH_REQUIRE_GPU` or `CI`).
fn gpu() -> Option<Gpu> {
    match Gpu::new() {
        Ok(g) => Some(g),
        Err(e) => {
            skip::skip("gpu benches", &format!("no GPU: {e}"));
            None
        }
    }
}

fn group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.measurement_time(Duration::from_secs(if quick() { 1 } else { 3 }));
    g.sample_size(10);
    g
}

/// Checks, then benches `scene` over `points` with `v` on the cpu and the gpu.
fn bench_both(
    group: &mut BenchmarkGroup<WallTime>,
    gpu: Option<&Gpu>,
    id: &str,
    scene: &Scene,
    points: &Points,
    v: Variant,
) {
    let packed = PackedScene::new(scene);
    let out = cpu::evaluate_packed(&packed, points, v);
    validate(&format!("cpu/{id}"), scene, points, v, &out);
    group.bench_function(BenchmarkId::new("cpu", id), |b| {
        b.iter(|| cpu::evaluate_packed(&packed, points, v))
    });
    if v == Variant::new(Kernel::Specialized, Numerics::Precise) {
        let out = lightbench::eval::cpu_simd::evaluate_packed(&packed, points);
        validate(&format!("cpu-simd/{id}"), scene, points, v, &out);
        group.bench_function(BenchmarkId::new("cpu-simd", id), |b| {
            b.iter(|| lightbench::eval::cpu_simd::evaluate_packed(&packed, points))
        });
    }
    if let Some(gpu) = gpu {
        let job = gpu.upload_with(scene, points, v).expect("upload");
        job.dispatch().expect("warm-up dispatch");
        let out = job.read().expect("read");
        validate(&format!("gpu/{id}"), scene, points, v, &out);
        group.bench_function(BenchmarkId::new("gpu", id), |b| {
            b.iter_custom(|iters| {
                (0..iters)
                    .map(|_| job.dispatch().expect("dispatch"))
                    .sum::<Duration>()
            })
        });
    }
}

fn light_kind(c: &mut Criterion) {
    let n = vertices();
    let points = torus(n);
    let base = default_scene();
    let gpu = gpu();
    let mut group = group(c, "light_kind");
    group.throughput(Throughput::Elements((n * LIGHTS) as u64));
    for kind in Kind::ALL {
        let scene = single_kind_scene(&base, kind, LIGHTS);
        let label = kind.name().replace([' ', '(', ')'], "");
        for kernel in kernels() {
            for n in numerics() {
                let v = Variant::new(kernel, n);
                let id = format!("{}/{label}", v.name());
                bench_both(&mut group, gpu.as_ref(), &id, &scene, &points, v);
            }
        }
    }
    group.finish();
}

fn light_count(c: &mut Criterion) {
    // 4096 lights × 64 Ki vertices is 2.7e8 vertex-lights an iteration.
    let n = if quick() { 1 << 10 } else { 1 << 16 };
    let points = torus(n);
    let base = default_scene();
    let gpu = gpu();
    let mut group = group(c, "light_count");
    for lights in [1, 4, 16, 64, 256, 1024, 4096] {
        let scene = single_kind_scene(&base, Kind::Point, lights);
        group.throughput(Throughput::Elements((n * lights) as u64));
        let v = Variant::from(Kernel::Specialized);
        bench_both(
            &mut group,
            gpu.as_ref(),
            &lights.to_string(),
            &scene,
            &points,
            v,
        );
    }
    group.finish();
}

fn size(c: &mut Criterion) {
    let sizes: &[usize] = if quick() {
        &[1_000, 10_000, 100_000]
    } else {
        &[1_000, 10_000, 100_000, 1_000_000, 10_000_000]
    };
    let scene = single_kind_scene(&default_scene(), Kind::Point, LIGHTS);
    let gpu = gpu();
    let mut group = group(c, "size");
    for &n in sizes {
        let points = torus(n);
        group.throughput(Throughput::Elements((n * LIGHTS) as u64));
        let v = Variant::from(Kernel::Specialized);
        bench_both(&mut group, gpu.as_ref(), &n.to_string(), &scene, &points, v);
    }
    group.finish();
}

fn domain(c: &mut Criterion) {
    let Some(gpu) = gpu() else { return };
    let n = vertices();
    let points = torus(n);
    let scene = single_kind_scene(&default_scene(), Kind::Point, LIGHTS);
    let mut group = group(c, "domain");
    group.throughput(Throughput::Elements((n * LIGHTS) as u64));
    let v = Variant::from(Kernel::Specialized);
    let job = gpu.upload_with(&scene, &points, v).expect("upload");
    job.dispatch().expect("warm-up");
    validate("gpu/vertex", &scene, &points, v, &job.read().expect("read"));
    group.bench_function("vertex", |b| {
        b.iter_custom(|iters| (0..iters).map(|_| job.dispatch().expect("dispatch")).sum())
    });
    let gbuffer = GBuffer::from_points(&points, 1024);
    let texels = gpu
        .upload_texels(&scene, &gbuffer, &TexelOptions::default())
        .expect("upload texels");
    texels.dispatch().expect("warm-up");
    let mut rgb = texels.read().expect("read").rgb().expect("float output");
    rgb.truncate(n);
    validate("gpu/texel", &scene, &points, v, &rgb);
    group.bench_function("texel", |b| {
        b.iter_custom(|iters| {
            (0..iters)
                .map(|_| texels.dispatch().expect("dispatch"))
                .sum()
        })
    });
    group.finish();
}

fn roofline(c: &mut Criterion) {
    use lightbench::gpu::{RooflineKernel, COPY_BYTES_PER_ITEM, FLOPS_PER_FMA_STEP, FMA_STEPS};
    let Some(gpu) = gpu() else { return };
    let n = vertices();
    let mut group = group(c, "roofline");
    let copy = gpu
        .roofline_job(RooflineKernel::Copy, n)
        .expect("copy kernel");
    group.throughput(Throughput::Bytes((n as f64 * COPY_BYTES_PER_ITEM) as u64));
    group.bench_function("copy", |b| {
        b.iter_custom(|iters| (0..iters).map(|_| copy.dispatch().expect("dispatch")).sum())
    });
    let fma_items = n / 4;
    let fma = gpu
        .roofline_job(RooflineKernel::Fma, fma_items)
        .expect("fma kernel");
    let flops = fma_items as f64 * f64::from(FMA_STEPS) * FLOPS_PER_FMA_STEP;
    group.throughput(Throughput::Elements(flops as u64));
    group.bench_function("fma", |b| {
        b.iter_custom(|iters| (0..iters).map(|_| fma.dispatch().expect("dispatch")).sum())
    });
    group.finish();
}

/// The engines scene (`scenes/engines.json`) under each preset: what a system's
/// attenuation, cone edge, specular and transfer cost per vertex-light.
fn light_model(c: &mut Criterion) {
    use lightbench::input::builtin::engines_scene;
    use lightbench::scene::Preset;
    let n = vertices();
    let points = torus(n);
    let gpu = gpu();
    let mut group = group(c, "light_model");
    for preset in Preset::ALL {
        let scene = engines_scene(preset);
        group.throughput(Throughput::Elements((n * scene.lights.len()) as u64));
        let v = Variant::from(Kernel::Specialized);
        bench_both(&mut group, gpu.as_ref(), preset.name(), &scene, &points, v);
    }
    group.finish();
}

criterion_group!(
    benches,
    light_kind,
    light_count,
    size,
    domain,
    roofline,
    light_model
);
criterion_main!(benches);
