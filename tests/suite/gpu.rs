//! GPU-path requirements: any point count (chunks and a 2-D grid), a caller's
//! device, and device errors as `Err` rather than panics.

use crate::common::{gpu, within_tolerance, Worst};
use lightbench::error::GpuFault;
use lightbench::eval::reference;
use lightbench::gpu::VertexPoints;
use lightbench::input::builtin::{default_scene, torus};
use lightbench::Gpu;
use lightbench::Points;
use lightbench::Scene;

/// Checks every `step`-th result against the reference.
fn check_sample(name: &str, scene: &Scene, points: &Points, got: &[[f32; 3]], step: usize) {
    assert_eq!(got.len(), points.len(), "{name}: one color per point");
    let sample = points.every(step);
    let expected = reference::evaluate(scene, &sample);
    assert!(!expected.is_empty(), "{name}: nothing sampled");
    let mut worst = Worst::default();
    for (k, e) in expected.iter().enumerate() {
        let g = got[k * step];
        for c in 0..3 {
            worst.see(g[c], e[c], || {
                format!("{name}: point {}, channel {c}:", k * step)
            });
            assert!(within_tolerance(g[c], e[c]), "{}", worst.what);
        }
    }
}

/// A device of the caller's with its adapter's limits and subgroups (where it
/// has them), except at most `per_dim` workgroups a grid dimension.
fn device_with_per_dimension_limit(per_dim: u32) -> Gpu {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
        &instance, None,
    ))
    .unwrap();
    let mut limits = adapter.limits();
    limits.max_compute_workgroups_per_dimension =
        limits.max_compute_workgroups_per_dimension.min(per_dim);
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: limits,
        required_features: adapter.features() & wgpu::Features::SUBGROUP,
        ..Default::default()
    }))
    .unwrap();
    Gpu::from_device(device, queue, adapter.get_info()).unwrap()
}

#[test]
fn more_workgroups_than_a_dimension_holds_use_a_2d_grid_and_match_the_reference() {
    if gpu("a_2d_grid").is_none() {
        return;
    }
    // Past 65,535 workgroups of 256 a real device needs over 16.7M points in a
    // chunk; a device allowing 1,024 a dimension takes the same 2-D path from
    // 262,145 points. 300,007 points: 1,172 workgroups, the last one partial.
    let n = 300_007;
    let scene = default_scene();
    let points = torus(n);
    // One point an invocation, so the grid is as large as the point count makes it.
    let mut own = device_with_per_dimension_limit(1024);
    own.set_vertex_points(VertexPoints::One);
    let workgroup = lightbench::kernel::wgsl::VERTEX_WORKGROUP as usize;
    let per_dim = own.device().limits().max_compute_workgroups_per_dimension as usize;
    assert!(
        n.div_ceil(workgroup) > per_dim,
        "the grid must need two rows"
    );
    for subgroups in index_forms(&mut own) {
        own.set_subgroup_index(subgroups);
        let job = own.upload(&scene, &points).unwrap();
        assert_eq!(job.chunks(), 1);
        job.dispatch().unwrap();
        let got = job.read().unwrap();
        let name = format!("2-D grid, subgroup index {subgroups}");
        check_sample(&name, &scene, &points, &got, 1);
    }
}

#[test]
fn small_chunks_cover_every_point_in_order() {
    if gpu("small_chunks").is_none() {
        return;
    }
    let mut own = Gpu::new().unwrap();
    // 10,007 points in chunks of 1,000: 11 chunks, the last one partial.
    own.set_max_chunk_points(1000);
    let scene = default_scene();
    let points = torus(10_007);
    let job = own.upload(&scene, &points).unwrap();
    assert_eq!(job.chunks(), 11);
    job.dispatch().unwrap();
    check_sample("chunks", &scene, &points, &job.read().unwrap(), 1);
}

/// However many points an invocation shades, and whether invocations are
/// indexed by global id or by subgroup, the colors are the same bit for bit
/// (each point's arithmetic is the same), through the last invocation's clamped
/// points, partial workgroups and chunks that end mid-invocation; the global id
/// at one point an invocation is checked against the reference.
#[test]
fn every_points_per_invocation_gives_the_same_colors() {
    if gpu("every_points_per_invocation").is_none() {
        return;
    }
    let mut own = Gpu::new().unwrap();
    // Chunks of 1,001 points: none a multiple of 2 or 4.
    own.set_max_chunk_points(1001);
    let scene = default_scene();
    let sizes = [1, 2, 3, 5, 255, 257, 3003];
    let clouds: Vec<Points> = sizes.iter().map(|&n| torus(n)).collect();
    // Per form (outermost: a change of index clears the pipeline cache), the
    // colors of every size.
    let mut outputs = Vec::new();
    for subgroups in index_forms(&mut own) {
        own.set_subgroup_index(subgroups);
        for per in [VertexPoints::One, VertexPoints::Two, VertexPoints::Four] {
            own.set_vertex_points(per);
            let got: Vec<_> = clouds
                .iter()
                .map(|points| own.evaluate(&scene, points).unwrap())
                .collect();
            outputs.push((format!("{per:?}, subgroup index {subgroups}"), got));
        }
    }
    let (_, first) = &outputs[0];
    for (points, got) in clouds.iter().zip(first) {
        let name = format!("{} points, one each", points.len());
        check_sample(&name, &scene, points, got, 1);
    }
    let bits = |c: &[f32; 3]| c.map(f32::to_bits);
    for (form, got) in &outputs[1..] {
        for ((n, want), got) in sizes.iter().zip(first).zip(got) {
            assert_eq!(got.len(), *n, "{form}, {n} points");
            for (i, (a, b)) in want.iter().zip(got).enumerate() {
                assert_eq!(bits(a), bits(b), "{form}, {n} points: point {i}");
            }
        }
    }
}

/// The invocation indexings `gpu` can use: the global id, and subgroup builtins
/// where the device has them (lavapipe does).
fn index_forms(gpu: &mut Gpu) -> Vec<bool> {
    let had = gpu.subgroup_index();
    let mut forms = vec![false];
    if gpu.set_subgroup_index(true) {
        forms.push(true);
    } else {
        eprintln!("note: this device has no subgroups; only the global-id index is tested");
    }
    gpu.set_subgroup_index(had);
    forms
}

#[test]
fn no_points_and_no_lights_are_fine() {
    let Some(gpu) = gpu("no_points_and_no_lights") else {
        return;
    };
    let scene = default_scene();
    assert!(gpu.evaluate(&scene, &Points::default()).unwrap().is_empty());
    let dark = Scene {
        lights: Vec::new(),
        ..scene
    };
    let points = torus(100);
    check_sample(
        "no lights",
        &dark,
        &points,
        &gpu.evaluate(&dark, &points).unwrap(),
        1,
    );
}

#[test]
fn a_callers_device_is_used_as_given() {
    if gpu("a_callers_device").is_none() {
        return;
    }
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
        &instance, None,
    ))
    .unwrap();
    // Default limits, as a caller with its own renderer might have asked for.
    let (device, queue) =
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
    let gpu = Gpu::from_device(device, queue, adapter.get_info()).unwrap();
    // Default limits cap a storage binding at 128 MiB: 8 Mi points of 16 bytes.
    assert!(gpu.chunk_points() <= (128 << 20) / 16);
    let scene = default_scene();
    let points = torus(5000);
    check_sample(
        "caller device",
        &scene,
        &points,
        &gpu.evaluate(&scene, &points).unwrap(),
        1,
    );
}

#[test]
fn a_lost_device_is_an_error_not_a_panic() {
    if gpu("a_lost_device").is_none() {
        return;
    }
    let gpu = Gpu::new().unwrap();
    let scene = default_scene();
    let points = torus(1000);
    gpu.device().destroy();
    let err = gpu
        .evaluate(&scene, &points)
        .expect_err("evaluating on a destroyed device must fail");
    assert!(
        matches!(&err, lightbench::Error::Gpu(g) if g.fault == GpuFault::Lost),
        "{err}"
    );
    assert!(err.to_string().contains("device lost"), "{err}");
    // A new evaluator works again.
    let fresh = Gpu::new().unwrap();
    check_sample(
        "fresh",
        &scene,
        &points,
        &fresh.evaluate(&scene, &points).unwrap(),
        1,
    );
}

#[test]
fn roofline_roofs_are_positive_and_consistent() {
    let Some(gpu) = gpu("roofline") else { return };
    let r = gpu.roofline(1 << 16, 3).unwrap();
    assert!(r.copy_seconds > 0.0 && r.fma_seconds > 0.0, "{r:?}");
    let bytes = r.copy_items as f64 * lightbench::gpu::COPY_BYTES_PER_ITEM;
    assert!((r.copy_bytes_per_second * r.copy_seconds / bytes - 1.0).abs() < 1e-9);
    // The rates are the work over the median time (not a speed floor: speed is
    // for the benchmarks).
    let flops = r.fma_items as f64
        * f64::from(lightbench::gpu::FMA_STEPS)
        * lightbench::gpu::FLOPS_PER_FMA_STEP;
    assert!((r.fma_flops_per_second * r.fma_seconds / flops - 1.0).abs() < 1e-9);
    assert!((r.copy_items_per_second * r.copy_seconds / r.copy_items as f64 - 1.0).abs() < 1e-9);
}

/// The light-function harness spells up to 8 lights out with constant indices
/// and loops past that: the lecture example, on the default scene's four kinds
/// repeated to 0, 1, 7, 8, 9 and 20 lights (on a point count that ends inside a
/// workgroup, whose last invocations store nothing), passes `validate
/// --light-fn`'s check at every count, and is not the output with one light fewer.
#[test]
fn the_light_function_harness_sums_every_light_unrolled_or_looped() {
    let Some(gpu) = gpu("light function harness") else {
        return;
    };
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/light-fns/lecture.wgsl");
    let f = lightbench::kernel::user::LightFn::load(&path).unwrap();
    let base = default_scene();
    let points = torus(1000);
    assert_ne!(
        points.len() % lightbench::kernel::wgsl::VERTEX_WORKGROUP as usize,
        0
    );
    let case = |count: usize| {
        let mut scene = base.clone();
        scene.lights = (0..count)
            .map(|i| base.lights[i % base.lights.len()])
            .collect();
        lightbench::input::suite::Case {
            name: "harness light count",
            what: "the default scene's lights repeated",
            scene,
            points: points.clone(),
            exact: None,
        }
    };
    for count in [0, 1, 7, 8, 9, 20] {
        let r = lightbench::study::light_fn::run(&[case(count)], gpu, &f, None).unwrap();
        assert_eq!(r.failed(), 0, "{count} lights: {:?}", r.results[0].failure);
        // The scene with one light fewer is not what the harness computed.
        if count > 0 {
            let values = gpu
                .evaluate_light_fn(&f, &case(count).scene, &points)
                .unwrap();
            let fewer = reference::evaluate(&case(count - 1).scene, &points);
            let differs = values.iter().zip(&fewer).any(|(v, e)| {
                (0..3).any(|c| (f64::from(v[c]) - e[c]).abs() > 1e-4 * e[c].abs().max(1e-3))
            });
            assert!(
                differs,
                "{count} lights: the output is that of {}",
                count - 1
            );
        }
    }
}

/// Points read from textures give the colors storage buffers give, bit for bit,
/// for every numerics variant, both kernels and f16 or f32 normals: the
/// extreme-case suite's points (infinities, subnormals, huge and tiny
/// magnitudes) through the uber kernel, and through both kernels random scenes
/// with and without a model matrix and point counts around the textures' row
/// width, in chunks that end mid-row. Only the loads differ, so the suite's
/// cases are not run again through a specialized pipeline each (they take as
/// long as the rest together). The texture path is also held to the reference
/// on a sample.
#[test]
fn texture_inputs_give_the_storage_buffers_colors_bit_for_bit() {
    use crate::common::{random_model_matrix, random_points, random_scene, rng};
    use lightbench::kernel::features::{Kernel, Numerics, Variant};
    use lightbench::kernel::wgsl::VERTEX_TEXTURE_WIDTH;
    if gpu("texture_inputs").is_none() {
        return;
    }
    let mut own = Gpu::new().unwrap();
    // Chunks of 10,000 points: two rows of 4,096 and a partial third.
    own.set_max_chunk_points(10_000);
    let width = VERTEX_TEXTURE_WIDTH as usize;
    // (name, scene, points, run through the specialized kernel too)
    let mut jobs: Vec<(String, Scene, Points, bool)> = lightbench::input::suite::cases()
        .into_iter()
        .map(|c| (c.name.to_string(), c.scene, c.points, false))
        .collect();
    for n in [1, 5, width - 1, width, width + 1, 23_001] {
        jobs.push((format!("torus of {n}"), default_scene(), torus(n), true));
    }
    for seed in 0..4 {
        let mut r = rng(900 + seed);
        let mut scene = random_scene(&mut r);
        if seed % 2 == 1 {
            scene.model_matrix = Some(random_model_matrix(&mut r));
        }
        let points = random_points(&mut r, &scene, 2 * width + 37);
        jobs.push((format!("random scene {seed}"), scene, points, true));
    }
    let bits = |c: &[f32; 3]| c.map(f32::to_bits);
    for kernel in [Kernel::Uber, Kernel::Specialized] {
        let jobs: Vec<_> = jobs
            .iter()
            .filter(|j| kernel == Kernel::Uber || j.3)
            .collect();
        for numerics in Numerics::ALL {
            let v = Variant::new(kernel, numerics);
            let mut colors = |textures: bool| -> Vec<Vec<[f32; 3]>> {
                assert_eq!(own.set_texture_inputs(textures), textures);
                assert_eq!(own.texture_inputs(), textures);
                jobs.iter()
                    .map(|(_, scene, points, _)| own.evaluate_with(scene, points, v).unwrap())
                    .collect()
            };
            let buffers = colors(false);
            let textures = colors(true);
            for ((name, scene, points, _), (want, got)) in
                jobs.iter().zip(buffers.iter().zip(&textures))
            {
                assert_eq!(got.len(), points.len(), "{name} {v:?}");
                for (i, (a, b)) in want.iter().zip(got).enumerate() {
                    assert_eq!(bits(a), bits(b), "{name} {v:?}: point {i}");
                }
                if v == Variant::new(Kernel::Specialized, Numerics::Precise)
                    && name.starts_with("torus")
                {
                    check_sample(name, scene, points, got, 7);
                }
            }
        }
    }
}
