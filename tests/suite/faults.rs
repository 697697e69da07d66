//! Faults and concurrency: one device context used from several threads at once,
//! a lost device, an allocation the device refuses.

use crate::common::{gpu, paired, random_points, random_scene, rng, within_tolerance};
use lightbench::error::GpuFault;
use lightbench::eval::reference;
use lightbench::Gpu;
use lightbench::{Points, Scene};

/// Every color of `got` within the agreement bound of the f64 reference (points
/// near a hard cone's edge excepted, where rounding may flip the test).
fn assert_reference(what: &str, scene: &Scene, points: &Points, got: &[[f32; 3]]) {
    let want = reference::evaluate(scene, points);
    for (i, (a, b)) in paired(what, got, &want) {
        if crate::common::near_hard_cone_edge(scene, points.positions[i], 1e-4) {
            continue;
        }
        for c in 0..3 {
            assert!(
                within_tolerance(a[c], b[c]),
                "{what}: point {i} channel {c}: {} vs {}",
                a[c],
                b[c]
            );
        }
    }
}

/// Four threads evaluate different scenes on one `Gpu` (its device, queue and
/// pipeline cache) at the same time; every result is checked against the f64
/// reference.
#[test]
fn four_threads_share_one_device_context() {
    let Some(g) = gpu("four threads") else {
        return;
    };
    let work: Vec<_> = (0..4u64)
        .map(|t| {
            let mut r = rng(5000 + t);
            let mut scene = random_scene(&mut r);
            scene.gamma = lightbench::scene::Gamma::None;
            let points = random_points(&mut r, &scene, 3000);
            (scene, points)
        })
        .collect();
    std::thread::scope(|s| {
        let handles: Vec<_> = work
            .iter()
            .enumerate()
            .map(|(t, (scene, points))| {
                s.spawn(move || {
                    // Several rounds each, so the threads' uploads, dispatches
                    // and pipeline builds interleave.
                    for round in 0..3 {
                        let got = g.evaluate(scene, points).expect("evaluate");
                        assert_reference(&format!("thread {t} round {round}"), scene, points, &got);
                    }
                })
            })
            .collect();
        for h in handles {
            h.join().expect("a thread panicked");
        }
    });
}

/// A destroyed device makes every call return an error (never a panic), and a
/// new context works afterwards.
#[test]
fn a_lost_device_is_an_error_and_a_new_context_works() {
    if gpu("lost device").is_none() {
        return;
    }
    let own = Gpu::new().expect("a second context");
    let mut r = rng(77);
    let scene = random_scene(&mut r);
    let points = random_points(&mut r, &scene, 500);
    own.evaluate(&scene, &points).expect("works before");
    own.device().destroy();
    let e = own
        .evaluate(&scene, &points)
        .expect_err("a destroyed device fails");
    assert!(
        matches!(&e, lightbench::Error::Gpu(g) if g.fault == GpuFault::Lost),
        "{e}"
    );
    assert_eq!(e.exit_code(), lightbench::error::EXIT_DEVICE);
    assert!(!e.to_string().contains('\n'), "{e}");
    let again = Gpu::new().expect("a new context after the loss");
    let got = again.evaluate(&scene, &points).expect("works again");
    assert_reference("after the loss", &scene, &points, &got);
}

/// A buffer larger than the device allows is refused with an error the caller
/// can handle (wgpu's error scope), not an abort.
#[test]
fn an_oversized_buffer_is_an_error() {
    let Some(g) = gpu("oversized buffer") else {
        return;
    };
    let limit = g.device().limits().max_buffer_size;
    let e = g
        .try_create_buffer(limit.saturating_add(1), "too large")
        .expect_err("more than max_buffer_size");
    assert!(
        matches!(&e, lightbench::Error::Gpu(g) if g.fault == GpuFault::Validation),
        "{e}"
    );
    // The context still works.
    let mut r = rng(78);
    let scene = random_scene(&mut r);
    let points = random_points(&mut r, &scene, 100);
    let got = g
        .evaluate(&scene, &points)
        .expect("works after the refusal");
    assert_reference("after the refusal", &scene, &points, &got);
}

/// More lights than the device's storage binding holds: per vertex and per
/// texel, passes that each fit; culled, a clear error naming the limit, before
/// anything is allocated.
#[test]
fn more_lights_than_fit_are_split_into_passes_or_refused_by_name() {
    let Some(g) = gpu("too many lights") else {
        return;
    };
    let per_light = std::mem::size_of::<lightbench::kernel::layout::LightData>() as u64;
    let fit = g.device().limits().max_storage_buffer_binding_size / per_light;
    let light = lightbench::scene::Light {
        color: [1.0; 3],
        intensity: 1e-7,
        source: lightbench::scene::LightSource::Directional {
            direction: [0.0, -1.0, 0.0],
        },
    };
    let scene = lightbench::Scene {
        lights: vec![light; fit as usize + 1],
        ..lightbench::Scene::default()
    };
    let mut r = rng(79);
    let points = random_points(&mut r, &scene, 10);
    // Per vertex the light loop is split into passes that each fit. A naive f32
    // sum of 1.4M similar terms may drift by up to n·u (about 8%), so the check
    // runs the compensated variant, whose sum (carried across the passes) stays
    // within the agreement bound.
    let compensated = lightbench::kernel::features::Variant::new(
        lightbench::kernel::features::Kernel::Specialized,
        lightbench::kernel::features::Numerics::Compensated,
    );
    let got = g
        .evaluate_with(&scene, &points, compensated)
        .expect("split into passes");
    assert_reference("more lights than one binding", &scene, &points, &got);
    // Per texel too.
    let gbuffer = lightbench::input::gbuffer::GBuffer::from_points(&points, 4);
    let texel_options = lightbench::gpu::TexelOptions {
        numerics: lightbench::kernel::features::Numerics::Compensated,
        ..Default::default()
    };
    let texels = g
        .shade_texels(&scene, &gbuffer, &texel_options)
        .expect("split into passes");
    let texels = texels.rgb().expect("float output");
    assert_reference(
        "more lights than one binding, per texel",
        &scene,
        &points,
        &texels[..points.len()],
    );
    // Culled shading binds every light at once: refused by name.
    let bins = lightbench::cull::bin_points(&points);
    let e = g
        .upload_culled(
            &scene,
            &points,
            &bins,
            &lightbench::cull::CullOptions::new(1e-3),
        )
        .map(|_| ())
        .expect_err("more lights than fit");
    assert!(
        e.to_string()
            .contains("more than this device's storage binding")
            && e.to_string().contains(&format!("at most {fit} lights")),
        "{e}"
    );
    assert_eq!(e.exit_code(), lightbench::error::EXIT_DEVICE);
}
