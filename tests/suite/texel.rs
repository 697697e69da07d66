//! The per-texel kernel: agreement with the per-vertex kernel and the reference,
//! 8-bit output, workgroup sizes, f16 normals and tiling.

use crate::common::{
    gpu, max_finite, near_hard_cone_edge, paired, random_model_matrix, random_points, random_scene,
    rng, within_tolerance, world_points, Worst,
};
use lightbench::eval::display::quantize;
use lightbench::eval::reference;
use lightbench::gpu::{NormalFormat, TexelImage, TexelOptions, TexelOutput};
use lightbench::input::builtin::default_scene;
use lightbench::input::gbuffer::GBuffer;
use lightbench::Scene;
use rand::Rng;

const SCENES: u64 = 24;
const HARD_EDGE_RAD: f64 = 1e-4;

fn float_options() -> TexelOptions {
    TexelOptions::default()
}

fn rgb(image: TexelImage) -> Vec<[f32; 3]> {
    image.rgb().expect("float output")
}

/// A random scene whose camera sits above the ground and outside the spheres, so
/// the procedural view sees surfaces.
fn random_view_scene(seed: u64) -> Scene {
    let mut r = rng(1000 + seed);
    let mut scene = random_scene(&mut r);
    scene.camera = [
        r.random_range(-5.0..5.0),
        r.random_range(0.5..4.0),
        r.random_range(4.0..8.0),
    ];
    scene.look_at = Some([0.0, -0.5, 0.0]);
    scene
}

/// Checks texels against the reference, skipping background and hard-edge texels.
fn check(name: &str, scene: &Scene, g: &GBuffer, got: &[[f32; 3]], expected: &[[f64; 3]]) -> usize {
    let mut worst = Worst::default();
    let mut failures = 0;
    let mut compared = 0;
    for (i, (v, e)) in paired(name, got, expected) {
        if g.positions[i][3] == 0.0 {
            assert_eq!(*v, [0.0; 3], "{name}: background texel {i} is not black");
            continue;
        }
        if near_hard_cone_edge(scene, g.positions[i], HARD_EDGE_RAD) {
            continue;
        }
        for c in 0..3 {
            compared += 1;
            if !within_tolerance(v[c], e[c]) {
                failures += 1;
            }
            worst.see(v[c], e[c], || format!("{name}: texel {i} channel {c}:"));
        }
    }
    assert!(
        failures == 0,
        "{failures} channels outside the bound; worst: {}",
        worst.what
    );
    worst.assert_within(name);
    compared
}

#[test]
fn texel_kernel_matches_vertex_kernel_and_reference_on_identical_inputs() {
    let Some(gpu) = gpu("texel_matches_vertex") else {
        return;
    };
    for seed in 0..SCENES {
        let mut r = rng(seed);
        let mut model_scene = random_scene(&mut r);
        let model_points = random_points(&mut r, &model_scene, 1500);
        // A third of the scenes move their points by a model matrix: the
        // G-buffer holds them in world space (moved in f64 here), the vertex
        // kernel moves them itself (in f32).
        if seed % 3 == 2 {
            model_scene.model_matrix = Some(random_model_matrix(&mut r));
        }
        let vertex = gpu.evaluate(&model_scene, &model_points).unwrap();
        let (scene, points) = world_points(&model_scene, &model_points);
        // An odd width: the last row is partly background.
        let g = GBuffer::from_points(&points, 37);
        let texel = rgb(gpu.shade_texels(&scene, &g, &float_options()).unwrap());
        let n = points.len();
        for (i, (t, v)) in paired(&format!("scene {seed}"), &texel[..n], &vertex) {
            for c in 0..3 {
                assert!(
                    within_tolerance(t[c], f64::from(v[c])),
                    "scene {seed}, point {i}, channel {c}: texel {} vs vertex {}",
                    t[c],
                    v[c]
                );
            }
        }
        assert!(
            texel[n..].iter().all(|c| *c == [0.0; 3]),
            "padding is not black"
        );
        let expected = reference::evaluate_texels(&scene, &g);
        check(
            &format!("points scene {seed}"),
            &scene,
            &g,
            &texel,
            &expected,
        );
    }
}

#[test]
fn gpu_matches_reference_per_texel_on_random_rendered_views() {
    let Some(gpu) = gpu("gpu_matches_reference_per_texel") else {
        return;
    };
    let mut compared = 0;
    for seed in 0..SCENES {
        let scene = random_view_scene(seed);
        let g = GBuffer::procedural(&scene, 96, 64);
        let got = rgb(gpu.shade_texels(&scene, &g, &float_options()).unwrap());
        compared += check(
            &format!("view scene {seed}"),
            &scene,
            &g,
            &got,
            &reference::evaluate_texels(&scene, &g),
        );
    }
    assert!(compared > 100_000, "too few texels compared: {compared}");
}

#[test]
fn eight_bit_output_is_the_quantized_reference_within_one_lsb() {
    let Some(gpu) = gpu("eight_bit_output") else {
        return;
    };
    let options = TexelOptions {
        output: TexelOutput::Rgba8Unorm,
        ..TexelOptions::default()
    };
    let mut scenes = vec![default_scene()];
    scenes.extend((0..8).map(random_view_scene));
    for (k, scene) in scenes.iter().enumerate() {
        let g = GBuffer::procedural(scene, 160, 90);
        let TexelImage::Unorm(got) = gpu.shade_texels(scene, &g, &options).unwrap() else {
            panic!("rgba8unorm output expected");
        };
        let expected = reference::evaluate_texels(scene, &g);
        let mut exact = 0;
        for (i, (v, e)) in paired(&format!("scene {k}"), &got, &expected) {
            let hit = g.positions[i][3] != 0.0;
            assert_eq!(
                v[3],
                if hit { 255 } else { 0 },
                "scene {k} texel {i}: alpha"
            );
            if hit && near_hard_cone_edge(scene, g.positions[i], HARD_EDGE_RAD) {
                continue;
            }
            for c in 0..3 {
                let q = quantize(e[c]);
                assert!(
                    v[c].abs_diff(q) <= 1,
                    "scene {k} texel {i} channel {c}: gpu {} vs quantized reference {q} ({})",
                    v[c],
                    e[c]
                );
                exact += usize::from(v[c] == q);
            }
        }
        // 1 LSB is the allowance for ties, not the norm.
        assert!(
            exact * 100 > got.len() * 3 * 95,
            "scene {k}: only {exact} exact codes"
        );
    }
}

#[test]
fn workgroup_16_gives_the_same_image_as_8() {
    let Some(gpu) = gpu("workgroup_16") else {
        return;
    };
    let scene = default_scene();
    let g = GBuffer::procedural(&scene, 203, 117);
    let eight = gpu.shade_texels(&scene, &g, &float_options()).unwrap();
    let sixteen = gpu
        .shade_texels(
            &scene,
            &g,
            &TexelOptions {
                workgroup: 16,
                ..float_options()
            },
        )
        .unwrap();
    // Each invocation computes its texel alone: the grouping cannot change a bit.
    assert_eq!(eight, sixteen);
    assert!(gpu
        .shade_texels(
            &scene,
            &g,
            &TexelOptions {
                workgroup: 17,
                ..float_options()
            }
        )
        .is_err());
}

#[test]
fn f16_normals_err_only_by_their_rounding() {
    let Some(gpu) = gpu("f16_normals") else {
        return;
    };
    let scene = default_scene();
    let g = GBuffer::procedural(&scene, 160, 90);
    let options = TexelOptions {
        normals: NormalFormat::Rgba16Float,
        ..float_options()
    };
    let got = rgb(gpu.shade_texels(&scene, &g, &options).unwrap());
    // Against the reference on the f16-rounded normals, the usual bound holds...
    let mut rounded = g.clone();
    for n in &mut rounded.normals {
        *n = n.map(|c| half::f16::from_f32(c).to_f32());
    }
    check(
        "f16",
        &scene,
        &g,
        &got,
        &reference::evaluate_texels(&scene, &rounded),
    );
    // ...while against the f32 normals the rounding shows.
    let exact = reference::evaluate_texels(&scene, &g);
    let max = max_finite(
        "f16 against f32 normals",
        paired("f16", &got, &exact)
            .flat_map(|(_, (v, e))| (0..3).map(move |c| (f64::from(v[c]) - e[c]).abs())),
    );
    assert!(
        max > 1e-4,
        "f16 normals should be visibly less exact ({max})"
    );
}

#[test]
fn tiled_images_equal_untiled_ones() {
    let Some(gpu) = gpu("tiled_images") else {
        return;
    };
    let scene = default_scene();
    let g = GBuffer::procedural(&scene, 200, 150);
    let whole = gpu.shade_texels(&scene, &g, &float_options()).unwrap();
    let small = TexelOptions {
        max_tile: 64,
        ..float_options()
    };
    let job = gpu.upload_texels(&scene, &g, &small).unwrap();
    assert_eq!(job.tiles(), 4 * 3);
    job.dispatch().unwrap();
    assert_eq!(job.read().unwrap(), whole);
}

#[test]
fn wider_than_the_device_limit_is_tiled() {
    let Some(gpu) = gpu("wider_than_the_limit") else {
        return;
    };
    let max = gpu.device().limits().max_texture_dimension_2d;
    let scene = default_scene();
    let g = GBuffer::procedural(&scene, max + 100, 2);
    let unlimited = TexelOptions {
        max_tile: u32::MAX,
        ..float_options()
    };
    let job = gpu.upload_texels(&scene, &g, &unlimited).unwrap();
    assert_eq!(job.tiles(), 2);
    job.dispatch().unwrap();
    let got = rgb(job.read().unwrap());
    check(
        "wide",
        &scene,
        &g,
        &got,
        &reference::evaluate_texels(&scene, &g),
    );
}

#[test]
fn an_8192_square_image_renders() {
    let Some(gpu) = gpu("an_8192_square_image") else {
        return;
    };
    let scene = default_scene();
    let side = 8192;
    let g = GBuffer::procedural(&scene, side, side);
    let options = TexelOptions {
        output: TexelOutput::Rgba8Unorm,
        ..TexelOptions::default()
    };
    let job = gpu.upload_texels(&scene, &g, &options).unwrap();
    assert!(job.tiles() >= 4);
    job.dispatch().unwrap();
    let TexelImage::Unorm(got) = job.read().unwrap() else {
        panic!("rgba8unorm output expected");
    };
    assert_eq!(got.len(), (side * side) as usize);
    // Every 4099th texel (co-prime with the tile side), against the reference.
    let step = 4099;
    let mut sample = GBuffer {
        width: 1,
        height: 0,
        ..GBuffer::default()
    };
    for i in (0..got.len()).step_by(step) {
        sample.positions.push(g.positions[i]);
        sample.normals.push(g.normals[i]);
        sample.height += 1;
    }
    let expected = reference::evaluate_texels(&scene, &sample);
    for (k, e) in expected.iter().enumerate() {
        let i = k * step;
        if near_hard_cone_edge(&scene, g.positions[i], HARD_EDGE_RAD) {
            continue;
        }
        for c in 0..3 {
            assert!(
                got[i][c].abs_diff(quantize(e[c])) <= 1,
                "texel {i} channel {c}"
            );
        }
    }
}

/// The surface test as a branch and as a select (`Gpu::set_branch_free_texels`;
/// which device gets which by default is in `gpu/ranges.rs`) give the same bits,
/// background texels and a partial last workgroup included (widths 37 and 61 are
/// no multiple of the workgroup's side).
#[test]
fn both_forms_of_the_texel_surface_test_give_the_same_bits() {
    if gpu("both_forms_of_the_texel_surface_test").is_none() {
        return;
    }
    let mut gpu = lightbench::Gpu::new().unwrap();
    let mut outputs: Vec<Vec<[f32; 3]>> = Vec::new();
    for branch_free in [false, true] {
        gpu.set_branch_free_texels(branch_free);
        assert_eq!(gpu.branch_free_texels(), branch_free);
        let mut got = Vec::new();
        for seed in 0..6 {
            let scene = random_view_scene(seed);
            let g = GBuffer::procedural(&scene, 61, 29);
            got.extend(rgb(gpu.shade_texels(&scene, &g, &float_options()).unwrap()));
            let mut r = rng(300 + seed);
            let scene = random_scene(&mut r);
            let points = random_points(&mut r, &scene, 400);
            let (scene, points) = world_points(&scene, &points);
            let g = GBuffer::from_points(&points, 37);
            got.extend(rgb(gpu.shade_texels(&scene, &g, &float_options()).unwrap()));
        }
        outputs.push(got);
    }
    let background = outputs[0].iter().filter(|c| **c == [0.0; 3]).count();
    assert!(background > 100, "too few background texels: {background}");
    assert_eq!(outputs[0].len(), outputs[1].len());
    for (i, (a, b)) in outputs[0].iter().zip(&outputs[1]).enumerate() {
        assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "texel {i}");
    }
}
