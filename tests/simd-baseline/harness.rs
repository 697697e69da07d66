//! cpu-simd compiled for the baseline x86-64 target (SSE2 only), as a portable
//! build gets it: `wide::f32x8` is then two SSE2 halves, and its `ln`/`exp`
//! polynomials round each `a·b + c` twice instead of fusing them. Built and run
//! by tests/suite/simd_baseline.rs from the library's own source files (the
//! paths below), without wgpu, so it costs seconds, not a second wgpu build.
//!
//! The check: wherever the scalar f32 evaluator (whose results no target
//! feature changes) is within the agreement bound of the f64 reference, so is
//! cpu-simd. Prints the lanes and the count of values checked; exits 1 on a
//! failure, naming it.
#![allow(dead_code, unused_imports)]

#[path = "SRC/error.rs"]
pub mod error;
#[path = "SRC/scene/mod.rs"]
pub mod scene;
pub mod input {
    #[path = "SRC/input/builtin.rs"]
    pub mod builtin;
    #[path = "SRC/input/city.rs"]
    pub mod city;
    #[path = "SRC/input/gbuffer.rs"]
    pub mod gbuffer;
    #[path = "SRC/input/points.rs"]
    pub mod points;
    #[path = "SRC/input/suite.rs"]
    pub mod suite;
    #[path = "SRC/input/view.rs"]
    pub mod view;
}
pub mod kernel {
    #[path = "SRC/kernel/features.rs"]
    pub mod features;
    #[path = "SRC/kernel/layout.rs"]
    pub mod layout;
    #[path = "SRC/kernel/pack.rs"]
    pub mod pack;
}
pub mod eval {
    pub mod cpu {
        #[path = "SRC/eval/cpu/lighting.rs"]
        pub mod lighting;
        #[path = "SRC/eval/cpu/scene.rs"]
        pub mod scene;
        #[path = "SRC/eval/cpu/vertex.rs"]
        pub mod vertex;
        pub use lighting::*;
        pub use scene::*;
        pub use vertex::{evaluate, evaluate_packed, f16_rounded};
    }
    #[path = "SRC/eval/cpu_simd.rs"]
    pub mod cpu_simd;
    #[path = "SRC/eval/lanes.rs"]
    pub mod lanes;
    #[path = "SRC/eval/reference.rs"]
    pub mod reference;
}

use eval::{cpu, cpu_simd, reference};
use input::points::Points;
use kernel::pack::PackedScene;
use scene::Scene;

fn within(a: f32, r: f64) -> bool {
    (f64::from(a) - r).abs() <= 1e-4 * r.abs() + 1e-6
}

fn main() {
    let mut cases: Vec<(String, Scene, Points)> = Vec::new();
    let torus = input::builtin::torus(4096);
    cases.push(("default".into(), input::builtin::default_scene(), torus.clone()));
    for preset in scene::Preset::ALL {
        let s = input::builtin::engines_scene(preset);
        cases.push((format!("engines/{}", preset.name()), s, torus.clone()));
    }
    for seed in 0..4 {
        let (s, p) = input::city::city(&input::city::CityOptions {
            lights: 64,
            points: 4096,
            seed,
            spot_fraction: 0.3,
            layout: input::city::CityLayout::Streets,
        });
        cases.push((format!("city {seed}"), s, p));
    }
    for c in input::suite::cases() {
        cases.push((format!("suite {}", c.name), c.scene, c.points));
    }
    let (mut checked, mut failures) = (0usize, Vec::new());
    for (name, scene, points) in &cases {
        let packed = PackedScene::new(scene);
        let simd = cpu_simd::evaluate_packed(&packed, points);
        let scalar = cpu::evaluate(scene, points);
        let exact = reference::evaluate(scene, points);
        assert_eq!(simd.len(), points.len(), "{name}");
        for (i, ((v, s), e)) in simd.iter().zip(&scalar).zip(&exact).enumerate() {
            for c in 0..3 {
                if !within(s[c], e[c]) {
                    continue;
                }
                checked += 1;
                if !within(v[c], e[c]) {
                    failures.push(format!(
                        "{name} point {i} channel {c}: cpu-simd {} vs reference {} (scalar {})",
                        v[c], e[c], s[c]
                    ));
                }
            }
        }
    }
    println!("lanes{}", cpu_simd::describe());
    println!("checked {checked} values in {} cases", cases.len());
    if !failures.is_empty() {
        for f in failures.iter().take(10) {
            println!("FAILED {f}");
        }
        println!("{} values outside the agreement bound", failures.len());
        std::process::exit(1);
    }
}
