//! The built-in inputs of the main job: the default scene and a procedural mesh.

use crate::input::points::Points;
use crate::scene::cone::spot_edges;
use crate::scene::{Light, LightSource, Scene};

/// The default scene's JSON (`scenes/default.json`).
pub const DEFAULT_SCENE_JSON: &str = include_str!("../../scenes/default.json");

/// The default scene: a directional, a point, a smooth spot and a hard spot light.
pub fn default_scene() -> Scene {
    Scene::from_json(DEFAULT_SCENE_JSON, "scenes/default.json")
        .expect("the embedded default scene is valid (checked by a unit test)")
}

/// A scene written once for every preset (`scenes/engines.json`): no models of
/// its own, light ranges for the windowed ones.
pub const ENGINES_SCENE_JSON: &str = include_str!("../../scenes/engines.json");

/// The engines scene as `preset` reads it.
pub fn engines_scene(preset: crate::scene::Preset) -> Scene {
    Scene::from_json_with_preset(ENGINES_SCENE_JSON, "scenes/engines.json", Some(preset))
        .expect("the embedded engines scene is valid under every preset (checked by a unit test)")
}

/// A tilted torus (major radius 1.5, minor radius 0.6) sampled on a grid of about
/// `vertices` points, with exact analytic normals, so every normal direction and a
/// range of light distances occur.
pub fn torus(vertices: usize) -> Points {
    let minor_steps = ((vertices as f64 / 4.0).sqrt().round() as usize).max(1);
    let major_steps = vertices.div_ceil(minor_steps).max(1);
    let (big_r, small_r) = (1.5f64, 0.6f64);
    // Tilt 60° about x so the torus faces the camera at +z obliquely.
    let (sin_t, cos_t) = 60f64.to_radians().sin_cos();
    let tilt = |[x, y, z]: [f64; 3]| [x, y * cos_t - z * sin_t, y * sin_t + z * cos_t];
    let mut points = Points::with_capacity(vertices);
    'outer: for i in 0..major_steps {
        let u = std::f64::consts::TAU * i as f64 / major_steps as f64;
        for j in 0..minor_steps {
            if points.len() == vertices {
                break 'outer;
            }
            let v = std::f64::consts::TAU * j as f64 / minor_steps as f64;
            let ring = big_r + small_r * v.cos();
            let p = tilt([ring * u.cos(), ring * u.sin(), small_r * v.sin()]);
            let n = tilt([v.cos() * u.cos(), v.cos() * u.sin(), v.sin()]);
            points.push(p.map(|c| c as f32), n.map(|c| c as f32));
        }
    }
    points
}

/// The light kinds whose cost the main job compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Directional,
    Point,
    SpotHard,
    SpotSmooth,
}

impl Kind {
    pub const ALL: [Kind; 4] = [
        Kind::Directional,
        Kind::Point,
        Kind::SpotHard,
        Kind::SpotSmooth,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Kind::Directional => "directional",
            Kind::Point => "point",
            Kind::SpotHard => "spot (hard)",
            Kind::SpotSmooth => "spot (smooth)",
        }
    }

    pub fn matches(self, source: &LightSource) -> bool {
        match (self, source) {
            (Kind::Directional, LightSource::Directional { .. }) => true,
            (Kind::Point, LightSource::Point { .. }) => true,
            (Kind::SpotHard | Kind::SpotSmooth, LightSource::Spot { cone, .. }) => {
                spot_edges(cone).cos_inner.is_some() == (self == Kind::SpotSmooth)
            }
            _ => false,
        }
    }
}

/// `base` with its lights replaced by `count` copies of its light of `kind`, each
/// moved a little so no two are identical (the work per light is the same).
pub fn single_kind_scene(base: &Scene, kind: Kind, count: usize) -> Scene {
    let template: Light = *base
        .lights
        .iter()
        .find(|l| kind.matches(&l.source))
        .expect("the base scene has a light of each kind");
    let lights = (0..count)
        .map(|i| {
            let mut light = template;
            let shift = 0.25 * i as f32;
            match &mut light.source {
                LightSource::Directional { direction } => direction[0] += shift,
                LightSource::Point { position, .. } | LightSource::Spot { position, .. } => {
                    position[0] += shift
                }
            }
            light
        })
        .collect();
    Scene {
        lights,
        ..base.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_parses_with_every_light_kind() {
        let s = default_scene();
        let kinds: Vec<_> = s.lights.iter().map(|l| l.source.kind_name()).collect();
        assert_eq!(kinds, ["directional", "point", "spot", "spot"]);
    }

    #[test]
    fn the_engines_scene_reads_under_every_preset() {
        for p in crate::scene::Preset::ALL {
            let s = engines_scene(p);
            assert_eq!(s.lights.len(), 4, "{}", p.name());
            assert_eq!(s.preset, p);
        }
    }

    #[test]
    fn torus_has_the_requested_size_and_unit_normals() {
        let p = torus(10_000);
        assert_eq!(p.len(), 10_000);
        for n in &p.normals {
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((len - 1.0).abs() < 1e-5, "normal length {len}");
        }
    }
}
