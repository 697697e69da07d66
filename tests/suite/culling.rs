//! Bounded-error light culling: the skipped lights' total stays within ε, the
//! lists hold every light that matters, and binning keeps the output order.

use glam::DVec3;
use lightbench::cull::{self, CullOptions, CullScene};
use lightbench::eval::cpu;
use lightbench::eval::cpu::listed;
use lightbench::eval::reference;
use lightbench::input::city::{city, CityOptions};
use lightbench::kernel::features::Numerics;
use lightbench::scene::{Attenuation, Gamma, Light, LightSource, Material, Scene};
use lightbench::study::validate;
use lightbench::Points;

use crate::common::{
    gpu, max_finite, paired, random_model_matrix, random_points, random_scene, rng, world_points,
};

fn dv(p: [f32; 4]) -> DVec3 {
    DVec3::new(p[0].into(), p[1].into(), p[2].into())
}

/// The largest amount by which `colors` fall below (minus ε) or above the interval
/// every rounding of the unculled f32 evaluation lies in. Culling only removes
/// non-negative terms, so a culled sum lies in [lo − ε, hi]: its own rounding is
/// at most the full sum's (fewer and smaller partial sums), and the skipped exact
/// terms add up to at most ε.
fn excess(scene: &Scene, points: &Points, colors: &[[f32; 3]], epsilon: f64) -> f64 {
    let bounds = validate::case_bounds(scene, points, Numerics::Precise);
    max_finite(
        "culled colors outside their interval",
        paired("culled colors", &bounds, colors).flat_map(|(_, (b, c))| {
            b.channels.iter().zip(c).map(move |(iv, &x)| {
                let x = f64::from(x);
                ((iv.lo - epsilon) - x).max(x - iv.hi)
            })
        }),
    )
}

fn many_light_cases() -> Vec<(String, Scene, Points)> {
    let mut cases = Vec::new();
    for seed in 0..3 {
        let (scene, points) = city(&CityOptions {
            lights: 256,
            points: 4096,
            seed,
            spot_fraction: 0.3,
            layout: lightbench::input::city::CityLayout::Streets,
        });
        cases.push((format!("city seed {seed}"), scene, points));
    }
    for seed in 0..4 {
        let mut r = rng(900 + seed);
        let mut scene = random_scene(&mut r);
        // ε is a linear-color budget.
        scene.gamma = Gamma::None;
        let points = random_points(&mut r, &scene, 2000);
        // Half the random scenes move their points by a model matrix (culling's
        // bins bound the world-space points).
        if seed % 2 == 1 {
            scene.model_matrix = Some(random_model_matrix(&mut r));
        }
        cases.push((format!("random seed {seed}"), scene, points));
    }
    cases
}

/// [`many_light_cases`] in world space (moved in f64 here), for the tests that
/// bin, build lists or upload to the gpu themselves: those take world-space
/// points, as `evaluate_culled` makes them.
fn world_cases() -> Vec<(String, Scene, Points)> {
    many_light_cases()
        .into_iter()
        .map(|(name, scene, points)| {
            let (scene, points) = world_points(&scene, &points);
            (name, scene, points)
        })
        .collect()
}

#[test]
fn culled_output_is_within_epsilon_of_the_unculled_reference() {
    for (name, scene, points) in many_light_cases() {
        for epsilon in [1e-2, 1e-3, 1e-5] {
            let culled = listed::evaluate_culled(&scene, &points, &CullOptions::new(epsilon));
            let e = excess(&scene, &points, &culled.colors, epsilon);
            assert!(e <= 0.0, "{name} ε {epsilon}: outside by {e:e}");
        }
    }
}

#[test]
fn culling_skips_lights_in_a_city() {
    let (scene, points) = city(&CityOptions {
        lights: 1024,
        points: 16384,
        seed: 1,
        spot_fraction: 0.0,
        layout: lightbench::input::city::CityLayout::Streets,
    });
    let culled = listed::evaluate_culled(&scene, &points, &CullOptions::new(1e-3));
    // Not a speed claim: a check that the bound is tight enough to be useful.
    assert!(
        culled.stats.mean_list < 1024.0 / 4.0,
        "mean list {} of 1024",
        culled.stats.mean_list
    );
}

/// Lights stacked at the origin, points straight below on the axis with normals
/// up, the camera above: every light adds exactly its peak · attenuation (n·l = 1,
/// no specular), so the bound is attained and the skipped total is exact.
fn tight_case() -> (Scene, Points, f64) {
    let (k2, lights) = (100.0f32, 200usize);
    let light = Light {
        color: [1.0, 1.0, 1.0],
        intensity: 1.0,
        source: LightSource::Point {
            position: [0.0, 0.0, 0.0],
            attenuation: Attenuation::Polynomial {
                constant: 1.0,
                linear: 0.0,
                quadratic: k2,
            },
        },
    };
    let scene = Scene {
        camera: [0.0, 10.0, 0.0],
        material: Material {
            ambient: [0.0; 3],
            diffuse: [1.0; 3],
            specular: [0.0; 3],
            emissive: [0.0; 3],
            shininess: 1.0,
        },
        gamma: Gamma::None,
        lights: vec![light; lights],
        ..Scene::default()
    };
    // ε with 1.1·ε = the stack's total at d = 1: kept at every bin up to there.
    let epsilon = lights as f64 / (1.0 + f64::from(k2)) / 1.1;
    let mut points = Points::default();
    let bin = cull::BIN_POINTS;
    for i in 0..bin * 16 {
        // Whole bins of points at distances 0.5 … 1.0 below the stack.
        let d = 0.5 + 0.5 * (i / bin) as f32 / 15.0;
        points.push([0.0, -d, 0.0], [0.0, 1.0, 0.0]);
    }
    (scene, points, epsilon)
}

#[test]
fn the_check_fails_when_the_radius_is_loosened_by_ten_percent() {
    let (scene, points, epsilon) = tight_case();
    let exact = listed::evaluate_culled(&scene, &points, &CullOptions::new(epsilon));
    assert!(excess(&scene, &points, &exact.colors, epsilon) <= 0.0);
    let loose = CullOptions {
        // Every distance over 0.9: the radius at which a bound falls to a given
        // value shrinks by 10%.
        distance_scale: 1.0 / 0.9,
        ..CullOptions::new(epsilon)
    };
    let culled = listed::evaluate_culled(&scene, &points, &loose);
    let e = excess(&scene, &points, &culled.colors, epsilon);
    assert!(e > 0.0, "a 10% looser radius went unnoticed (excess {e:e})");
}

/// Panics unless every light left out of a bin's list adds at most the bin's
/// threshold at each of its points (exact f64 contributions).
fn assert_lists_complete(
    name: &str,
    scene: &Scene,
    points: &Points,
    bins: &cull::Bins,
    lists: &cull::LightLists,
) {
    let all: Vec<usize> = (0..bins.len()).collect();
    assert_bins_complete(name, scene, points, bins, lists, &all);
}

/// [`assert_lists_complete`] on the bins `which`.
fn assert_bins_complete(
    name: &str,
    scene: &Scene,
    points: &Points,
    bins: &cull::Bins,
    lists: &cull::LightLists,
    which: &[usize],
) {
    let cs = CullScene::new(scene);
    // Packed order: kinds sorted stably, as `PackedScene` does.
    let mut packed_lights = scene.lights.clone();
    packed_lights.sort_by_key(|l| match l.source {
        LightSource::Directional { .. } => 0,
        LightSource::Point { .. } => 1,
        LightSource::Spot { .. } => 2,
    });
    let camera = DVec3::from(scene.camera.map(f64::from));
    for &b in which {
        let (list, n_point) = lists.list(b);
        // Shading takes a list's points, then its spots, each light once. (The
        // cpu's lists are ascending; the gpu's are in the hierarchy's leaf order.)
        let mut seen = list.to_vec();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(
            seen.len(),
            list.len(),
            "{name}: bin {b} lists a light twice"
        );
        let first_spot = cs.first_point + scene_points(scene);
        assert!(
            list[..n_point]
                .iter()
                .all(|&i| (cs.first_point..first_spot).contains(&(i as usize))),
            "{name}: bin {b}: a light in the points' part is not a point light"
        );
        assert!(
            list[n_point..]
                .iter()
                .all(|&i| (first_spot..packed_lights.len()).contains(&(i as usize))),
            "{name}: bin {b}: a light in the spots' part is not a spot"
        );
        let tau = lists.thresholds[b];
        for (i, light) in packed_lights.iter().enumerate().skip(cs.first_point) {
            if list.contains(&(i as u32)) {
                continue;
            }
            for &p in bins.members(b) {
                let p = p as usize;
                let pos = dv(points.positions[p]);
                let n = reference::safe_normalize(dv(points.normals[p]));
                let v = reference::safe_normalize(camera - pos);
                let c = reference::light_contribution(scene, light, pos, n, v);
                assert!(
                    c.max_element() <= tau,
                    "{name}: bin {b} skips light {i}, which adds {c} > τ {tau:e} at point {p}"
                );
            }
        }
    }
}

fn scene_points(scene: &Scene) -> usize {
    scene
        .lights
        .iter()
        .filter(|l| matches!(l.source, LightSource::Point { .. }))
        .count()
}

#[test]
fn every_light_that_matters_somewhere_in_a_bin_is_in_its_list() {
    for (name, scene, points) in world_cases() {
        let cs = CullScene::new(&scene);
        let bins = cull::bin_points(&points);
        let lists = cull::build_lists(&cs, &bins, &CullOptions::new(1e-3));
        assert_lists_complete(&name, &scene, &points, &bins, &lists);
        // The cpu's lists are ascending: culled sums add in the unculled order.
        for b in 0..bins.len() {
            let (list, _) = lists.list(b);
            assert!(
                list.windows(2).all(|w| w[0] < w[1]),
                "{name}: bin {b} list not ascending"
            );
        }
    }
}

#[test]
fn gpu_lists_are_complete_and_its_culled_output_within_epsilon() {
    let Some(gpu) = gpu("gpu culling") else {
        return;
    };
    for (name, scene, points) in world_cases() {
        let bins = cull::bin_points(&points);
        for epsilon in [1e-2, 1e-3, 1e-5] {
            let mut job = gpu
                .upload_culled(&scene, &points, &bins, &CullOptions::new(epsilon))
                .unwrap();
            job.build_lists().unwrap();
            job.dispatch().unwrap();
            let colors = job.read().unwrap();
            let e = excess(&scene, &points, &colors, epsilon);
            assert!(e <= 0.0, "gpu {name} ε {epsilon}: outside by {e:e}");
            if epsilon == 1e-3 {
                let lists = job.lists().unwrap();
                assert_lists_complete(&format!("gpu {name}"), &scene, &points, &bins, &lists);
                // Rebuilding reuses the list buffer and gives the same lists.
                job.build_lists().unwrap();
                assert_eq!(
                    job.lists().unwrap(),
                    lists,
                    "gpu {name}: rebuilt lists differ"
                );
            }
        }
    }
}

#[test]
fn a_ten_percent_looser_radius_fails_on_the_gpu_too() {
    let Some(gpu) = gpu("gpu culling, loosened") else {
        return;
    };
    let (scene, points, epsilon) = tight_case();
    let bins = cull::bin_points(&points);
    let run = |scale: f64| {
        let options = CullOptions {
            distance_scale: scale,
            ..CullOptions::new(epsilon)
        };
        let mut job = gpu.upload_culled(&scene, &points, &bins, &options).unwrap();
        job.build_lists().unwrap();
        job.dispatch().unwrap();
        excess(&scene, &points, &job.read().unwrap(), epsilon)
    };
    assert!(run(1.0) <= 0.0);
    let e = run(1.0 / 0.9);
    assert!(
        e > 0.0,
        "a 10% looser radius went unnoticed on the gpu (excess {e:e})"
    );
}

#[test]
fn binning_keeps_the_output_order() {
    // ε = 0 skips only lights that add exactly 0, so the culled sum adds the same
    // terms in the same order as the unculled kernel: equal bit for bit.
    for (name, scene, points) in world_cases() {
        let culled = listed::evaluate_culled(&scene, &points, &CullOptions::new(0.0));
        let full = cpu::evaluate(&scene, &points);
        assert_eq!(culled.colors, full, "{name}");
    }
}

#[test]
fn tiled_per_texel_culling_is_within_epsilon_and_its_lists_complete() {
    let mut cases: Vec<(String, Scene, lightbench::input::gbuffer::GBuffer)> = Vec::new();
    // The city's ground grid laid out row-major is a G-buffer of the ground.
    let (scene, points) = city(&CityOptions {
        lights: 256,
        points: 64 * 64,
        seed: 5,
        spot_fraction: 0.3,
        layout: lightbench::input::city::CityLayout::Streets,
    });
    cases.push((
        "city".into(),
        scene,
        lightbench::input::gbuffer::GBuffer::from_points(&points, 64),
    ));
    for seed in 0..2 {
        let mut r = rng(950 + seed);
        let mut scene = random_scene(&mut r);
        scene.gamma = Gamma::None;
        let g = lightbench::input::gbuffer::GBuffer::procedural(&scene, 80, 48);
        cases.push((format!("random seed {seed}"), scene, g));
    }
    for (name, scene, g) in cases {
        let (points, texels) = cull::gbuffer_points(&g);
        assert!(!points.is_empty(), "{name}: no surface");
        for epsilon in [1e-2, 1e-3] {
            let culled = listed::evaluate_texels_culled(&scene, &g, &CullOptions::new(epsilon));
            let surface: Vec<[f32; 3]> =
                texels.iter().map(|&t| culled.colors[t as usize]).collect();
            let e = excess(&scene, &points, &surface, epsilon);
            assert!(e <= 0.0, "texel {name} ε {epsilon}: outside by {e:e}");
            for (i, p) in g.positions.iter().enumerate() {
                if p[3] == 0.0 {
                    assert_eq!(
                        culled.colors[i], [0.0; 3],
                        "{name}: background texel {i} lit"
                    );
                }
            }
        }
        let (points, bins) = cull::tile_bins(&g);
        let tiles = (g.width.div_ceil(16) * g.height.div_ceil(16)) as usize;
        assert_eq!(bins.len(), tiles, "{name}");
        let lists = cull::build_lists(&CullScene::new(&scene), &bins, &CullOptions::new(1e-3));
        assert_lists_complete(&format!("texel {name}"), &scene, &points, &bins, &lists);
        let Some(gpu) = gpu("gpu tiled culling") else {
            continue;
        };
        for epsilon in [1e-2, 1e-3] {
            let mut job = gpu
                .upload_texels_culled(&scene, &g, &CullOptions::new(epsilon))
                .unwrap();
            job.build_lists().unwrap();
            job.dispatch().unwrap();
            let colors = job.read().unwrap();
            let surface: Vec<[f32; 3]> = texels.iter().map(|&t| colors[t as usize]).collect();
            let e = excess(&scene, &points, &surface, epsilon);
            assert!(e <= 0.0, "gpu texel {name} ε {epsilon}: outside by {e:e}");
            for (i, p) in g.positions.iter().enumerate() {
                if p[3] == 0.0 {
                    assert_eq!(colors[i], [0.0; 3], "gpu {name}: background texel {i} lit");
                }
            }
            if epsilon == 1e-3 {
                // The tile bounds found on the gpu give complete lists too.
                let lists = job.lists().unwrap();
                assert_eq!(lists.ranges.len(), tiles);
                assert_lists_complete(&format!("gpu texel {name}"), &scene, &points, &bins, &lists);
            }
        }
    }
}

/// The gpu shading lists the cpu built through the hierarchy (what it does past
/// its loop budget), on bins of 32 points as well as 512 (the bin size is a
/// pipeline override): within ε of the unculled evaluation, and the cpu's own
/// culled shading of the same lists within the agreement bound of it.
#[test]
fn the_gpu_shades_lists_built_on_the_cpu_within_epsilon() {
    let Some(gpu) = gpu("gpu shading cpu lists") else {
        return;
    };
    let (scene, points) = city(&CityOptions {
        lights: 400,
        points: 2048,
        seed: 12,
        spot_fraction: 0.3,
        layout: lightbench::input::city::CityLayout::Grid,
    });
    let epsilon = 1e-3;
    let options = CullOptions::new(epsilon);
    let cs = CullScene::new(&scene);
    for size in [32, cull::BIN_POINTS] {
        let bins = cull::bin_points_sized(&points, size);
        let lists = cull::build_lists(&cs, &bins, &options);
        let mut job = gpu.upload_culled(&scene, &points, &bins, &options).unwrap();
        job.upload_lists(&lists).unwrap();
        job.dispatch().unwrap();
        let colors = job.read().unwrap();
        let e = excess(&scene, &points, &colors, epsilon);
        assert!(e <= 0.0, "bins of {size}: outside by {e:e}");
        assert_eq!(
            job.lists().unwrap(),
            lists_as_f32(&lists),
            "bins of {size}: lists as uploaded"
        );
        let on_cpu = listed::shade_binned(&cs, &points, &bins, &lists);
        for (i, (g, c)) in paired("gpu against cpu", &colors, &on_cpu) {
            for k in 0..3 {
                assert!(
                    crate::common::within_tolerance(g[k], f64::from(c[k])),
                    "bins of {size}: point {i}: gpu {} cpu {}",
                    g[k],
                    c[k]
                );
            }
        }
    }
}

/// Per texel the same, over the tiles of a G-buffer of the city's ground.
#[test]
fn the_gpu_shades_tile_lists_built_on_the_cpu_within_epsilon() {
    let Some(gpu) = gpu("gpu shading cpu tile lists") else {
        return;
    };
    let (scene, points) = city(&CityOptions {
        lights: 400,
        points: 48 * 48,
        seed: 13,
        spot_fraction: 0.0,
        layout: lightbench::input::city::CityLayout::Grid,
    });
    let g = lightbench::input::gbuffer::GBuffer::from_points(&points, 48);
    let (surface, bins) = cull::tile_bins(&g);
    let (_, texels) = cull::gbuffer_points(&g);
    let epsilon = 1e-3;
    let options = CullOptions::new(epsilon);
    let lists = cull::build_lists(&CullScene::new(&scene), &bins, &options);
    let mut job = gpu.upload_texels_culled(&scene, &g, &options).unwrap();
    job.upload_lists(&lists).unwrap();
    job.dispatch().unwrap();
    let image = job.read().unwrap();
    let colors: Vec<[f32; 3]> = texels.iter().map(|&t| image[t as usize]).collect();
    let e = excess(&scene, &surface, &colors, epsilon);
    assert!(e <= 0.0, "tiles: outside by {e:e}");
    // A list per tile, or it is refused.
    let short = cull::LightLists {
        ranges: lists.ranges[1..].to_vec(),
        thresholds: lists.thresholds[1..].to_vec(),
        lights: lists.lights.clone(),
    };
    assert!(job.upload_lists(&short).is_err());
}

/// The lists with their thresholds rounded to f32, as the device stores them.
fn lists_as_f32(l: &cull::LightLists) -> cull::LightLists {
    cull::LightLists {
        thresholds: l.thresholds.iter().map(|&t| f64::from(t as f32)).collect(),
        ..l.clone()
    }
}

/// The gpu builds its lists through the light hierarchy, one walk of the tree
/// per bin and pass, so past llvmpipe's budget of 65,535 loop iterations per
/// invocation too (a builder that bounds every lamp per bin could not): 70,000
/// windowed lamps, a fifth of them spots, over the ground in bins of 32. The
/// culled colors of a sample lie within ε of the unculled evaluation's interval,
/// and sampled bins' lists are complete; per texel, over the ground's tiles, too.
#[test]
fn the_gpu_builds_lists_through_the_hierarchy_past_the_loop_budget() {
    let Some(gpu) = gpu("gpu hierarchy past the loop budget") else {
        return;
    };
    let lights = 70_000;
    let (mut scene, points) = city(&CityOptions {
        lights,
        points: 8192,
        seed: 21,
        spot_fraction: 0.0,
        layout: lightbench::input::city::CityLayout::Grid,
    });
    for light in scene.lights.iter_mut().step_by(5) {
        let LightSource::Point {
            position,
            attenuation,
        } = light.source
        else {
            unreachable!("the grid's lamps are point lights")
        };
        light.source = LightSource::Spot {
            position,
            direction: [0.3, -1.0, 0.0],
            attenuation,
            cone: lightbench::scene::SpotCone::new(40.0, Some(30.0)),
        };
    }
    let epsilon = 1e-3;
    let options = CullOptions::new(epsilon);
    let bins = cull::bin_points_sized(&points, 32);
    let mut job = gpu.upload_culled(&scene, &points, &bins, &options).unwrap();
    job.build_lists().unwrap();
    job.dispatch().unwrap();
    let colors = job.read().unwrap();
    let lists = job.lists().unwrap();
    // Each bin keeps the lamps within reach of it, a few hundred of 70,000.
    let mean = job.mean_list();
    assert!(mean > 10.0 && mean < 2000.0, "mean list {mean}");
    assert!(
        lists.ranges.iter().any(|r| r.spots > 0) && lists.ranges.iter().any(|r| r.points > 0),
        "both kinds kept somewhere"
    );
    let sample: Vec<usize> = (0..points.len()).step_by(37).collect();
    let mut sampled = Points::default();
    for &i in &sample {
        sampled.push(
            points.positions[i][..3].try_into().unwrap(),
            points.normals[i][..3].try_into().unwrap(),
        );
    }
    let sampled_colors: Vec<[f32; 3]> = sample.iter().map(|&i| colors[i]).collect();
    let e = excess(&scene, &sampled, &sampled_colors, epsilon);
    assert!(e <= 0.0, "outside by {e:e}");
    let which: Vec<usize> = (0..bins.len()).step_by(bins.len() / 5).collect();
    assert_bins_complete("gpu 70,000 lamps", &scene, &points, &bins, &lists, &which);
    // Per texel the same lists, over the 16×16 tiles of a G-buffer of the ground.
    let g = lightbench::input::gbuffer::GBuffer::from_points(&points, 128);
    let mut job = gpu.upload_texels_culled(&scene, &g, &options).unwrap();
    job.build_lists().unwrap();
    job.dispatch().unwrap();
    let image = job.read().unwrap();
    let (surface, texels) = cull::gbuffer_points(&g);
    let sample: Vec<usize> = (0..surface.len()).step_by(37).collect();
    let mut sampled = Points::default();
    for &i in &sample {
        sampled.push(
            surface.positions[i][..3].try_into().unwrap(),
            surface.normals[i][..3].try_into().unwrap(),
        );
    }
    let colors: Vec<[f32; 3]> = sample.iter().map(|&i| image[texels[i] as usize]).collect();
    let e = excess(&scene, &sampled, &colors, epsilon);
    assert!(e <= 0.0, "tiles: outside by {e:e}");
}
