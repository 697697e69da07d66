//! A seedable many-light scene: a city at night. Street lamps (point lights, or
//! some spot lights pointing down) along a grid of streets over a rippled ground
//! mesh, one lamp per unit of area on average, so the light density stays fixed
//! as the count grows and the ground grows with it.
//!
//! Why the lamps are so local: with the lecture's attenuation 1/(1 + k2·d²) a
//! lamp never goes dark, and at density ρ the lamps beyond a distance R add up to
//! about 2π·ρ·(I/k2)·ln(D/R) (D: the size of the city), about nine times what one
//! lamp gives at one spacing. An absolute error budget ε only lets culling skip
//! the far lamps when that sum is below ε, so each lamp's I/k2 is set to
//! `FALLOFF` (a lamp adds 1e-4 at one spacing, 1e-2 at a tenth of it, and 0.5
//! straight below, at height `LAMP_HEIGHT`). Brighter tails make every bound
//! larger and the lists longer; the sweep shows the cost of that.

use crate::input::points::Points;
use crate::scene::{
    Attenuation, Gamma, Light, LightSource, Material, Scene, SpecularModel, SpotCone,
};

/// Lamp intensity over the quadratic coefficient, in units of area (spacing 1).
pub const FALLOFF: f32 = 1e-4;
/// Lamps hang this far above the ground (where a lamp's light halves).
pub const LAMP_HEIGHT: f32 = 0.01;
/// Streets run every this many units in x and in z.
pub const BLOCK: f32 = 4.0;

/// What to generate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CityOptions {
    pub lights: usize,
    /// Ground vertices (a square grid, the last row partial).
    pub points: usize,
    pub seed: u64,
    /// The share of lamps that are spot lights pointing down (60° hard cones).
    pub spot_fraction: f64,
    pub layout: CityLayout,
}

/// How the lamps are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CityLayout {
    /// Along streets every [`BLOCK`] units, [`LAMP_HEIGHT`] above a rippled
    /// ground, polynomial tails ([`FALLOFF`]): culling needs ε above the tails' sum.
    #[default]
    Streets,
    /// One lamp per cell of a unit grid, jittered within it, [`GRID_HEIGHT`] above
    /// a flat ground, intensity [`GRID_INTENSITY`], windowed attenuation with range
    /// [`GRID_RANGE`]: every lamp is exactly dark beyond it (the million-lamp target).
    Grid,
}

/// The grid layout's lamp height, intensity and window range.
pub const GRID_HEIGHT: f32 = 0.3;
pub const GRID_INTENSITY: f32 = 0.05;
pub const GRID_RANGE: f32 = 3.0;

impl CityLayout {
    pub fn name(self) -> &'static str {
        match self {
            CityLayout::Streets => "streets",
            CityLayout::Grid => "grid",
        }
    }
}

/// SplitMix64: a small seedable generator, so scenes are reproducible everywhere.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The side of the city for `lights` lamps (one per unit of area).
pub fn side(lights: usize) -> f32 {
    (lights.max(1) as f32).sqrt()
}

/// The ground's height and normal at (x, z): gentle ripples, so normals vary.
fn ground(x: f32, z: f32) -> (f32, [f32; 3]) {
    let (a, f) = (0.02f32, 3.0f32);
    let y = a * (f * x).sin() * (f * z).sin();
    let dx = a * f * (f * x).cos() * (f * z).sin();
    let dz = a * f * (f * x).sin() * (f * z).cos();
    (y, [-dx, 1.0, -dz])
}

/// The grid layout's lamps: cell (i, j) of the ⌈√N⌉-wide grid holds lamp
/// i·side + j at a uniform place within it.
fn grid_lamps(options: &CityOptions, rng: &mut SplitMix) -> Vec<Light> {
    let cells = (options.lights as f64).sqrt().ceil().max(1.0) as usize;
    (0..options.lights)
        .map(|k| {
            let (i, j) = (k / cells, k % cells);
            let x = j as f32 + rng.unit() as f32;
            let z = i as f32 + rng.unit() as f32;
            let warm = 0.7 + 0.3 * rng.unit() as f32;
            Light {
                color: [1.0, 0.85 * warm, 0.6 * warm],
                intensity: GRID_INTENSITY,
                source: LightSource::Point {
                    position: [x, GRID_HEIGHT, z],
                    attenuation: Attenuation::Windowed { range: GRID_RANGE },
                },
            }
        })
        .collect()
}

/// The scene and its ground mesh.
pub fn city(options: &CityOptions) -> (Scene, Points) {
    let w = side(options.lights);
    let mut rng = SplitMix(options.seed);
    let grid = options.layout == CityLayout::Grid;
    let streets = ((w / BLOCK).floor() as usize).max(1);
    let k2 = 1.0 / FALLOFF;
    let lights = if grid {
        grid_lamps(options, &mut rng)
    } else {
        street_lamps(options, &mut rng, w, streets, k2)
    };
    city_scene_and_ground(options, w, lights, grid)
}

fn street_lamps(
    options: &CityOptions,
    rng: &mut SplitMix,
    w: f32,
    streets: usize,
    k2: f32,
) -> Vec<Light> {
    (0..options.lights)
        .map(|_| {
            // A random street (x- or z-running), a random place along it.
            let street = (rng.next() % streets as u64) as f32 * BLOCK + BLOCK / 2.0;
            let along = rng.unit() as f32 * w;
            let (x, z) = if rng.next() & 1 == 0 {
                (street.min(w), along)
            } else {
                (along, street.min(w))
            };
            let position = [x, ground(x, z).0 + LAMP_HEIGHT, z];
            let warm = 0.7 + 0.3 * rng.unit() as f32;
            let attenuation = Attenuation::Polynomial {
                constant: 1.0,
                linear: 0.0,
                quadratic: k2,
            };
            let source = if rng.unit() < options.spot_fraction {
                LightSource::Spot {
                    position,
                    direction: [0.0, -1.0, 0.0],
                    attenuation,
                    cone: SpotCone::new(60.0, None),
                }
            } else {
                LightSource::Point {
                    position,
                    attenuation,
                }
            };
            Light {
                color: [1.0, 0.85 * warm, 0.6 * warm],
                intensity: 1.0,
                source,
            }
        })
        .collect()
}

fn city_scene_and_ground(
    options: &CityOptions,
    w: f32,
    lights: Vec<Light>,
    flat: bool,
) -> (Scene, Points) {
    let w = if flat {
        (options.lights as f64).sqrt().ceil().max(1.0) as f32
    } else {
        w
    };
    let scene = Scene {
        camera: [w / 2.0, w, w * 1.5],
        look_at: Some([w / 2.0, 0.0, w / 2.0]),
        ambient: [0.0; 3],
        material: Material {
            ambient: [0.0; 3],
            diffuse: [0.8, 0.8, 0.8],
            specular: [0.2, 0.2, 0.2],
            emissive: [0.0; 3],
            shininess: 16.0,
        },
        specular_model: SpecularModel::Phong,
        // Linear output: ε is stated in these units.
        gamma: Gamma::None,
        lights,
        ..Scene::default()
    };
    let m = (options.points as f64).sqrt().ceil().max(1.0) as usize;
    let step = w / m as f32;
    let mut points = Points::with_capacity(options.points);
    'rows: for i in 0..m {
        for j in 0..m {
            if points.len() == options.points {
                break 'rows;
            }
            let (x, z) = ((j as f32 + 0.5) * step, (i as f32 + 0.5) * step);
            let (y, n) = if flat {
                (0.0, [0.0, 1.0, 0.0])
            } else {
                ground(x, z)
            };
            points.push([x, y, z], n);
        }
    }
    (scene, points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_city() {
        let o = CityOptions {
            lights: 64,
            points: 1000,
            seed: 7,
            spot_fraction: 0.25,
            layout: CityLayout::Streets,
        };
        let (a, pa) = city(&o);
        let (b, pb) = city(&o);
        assert_eq!(a, b);
        assert_eq!(pa, pb);
        assert_eq!(pa.len(), 1000);
        assert_eq!(a.lights.len(), 64);
        let (c, _) = city(&CityOptions { seed: 8, ..o });
        assert_ne!(a, c);
        let spots = a
            .lights
            .iter()
            .filter(|l| matches!(l.source, LightSource::Spot { .. }))
            .count();
        assert!((4..=28).contains(&spots), "{spots} spots of 64");
        // The scene file it writes reads back to the same scene.
        assert_eq!(Scene::from_json(&a.to_json(), "city.json").unwrap(), a);
    }

    #[test]
    fn the_grid_puts_one_jittered_windowed_lamp_in_each_cell_above_flat_ground() {
        let o = CityOptions {
            lights: 100,
            points: 400,
            seed: 3,
            spot_fraction: 0.0,
            layout: CityLayout::Grid,
        };
        let (scene, points) = city(&o);
        for (k, l) in scene.lights.iter().enumerate() {
            let LightSource::Point {
                position: [x, y, z],
                attenuation,
            } = l.source
            else {
                panic!("lamp {k} is not a point light");
            };
            assert_eq!((x.floor() as usize, z.floor() as usize), (k % 10, k / 10));
            assert_eq!(y, GRID_HEIGHT);
            assert_eq!(attenuation, Attenuation::Windowed { range: GRID_RANGE });
            assert_eq!(l.intensity, GRID_INTENSITY);
        }
        assert!(points
            .positions
            .iter()
            .all(|p| p[1] == 0.0 && p[0] < 10.0 && p[2] < 10.0));
        assert!(points.normals.iter().all(|n| n[..3] == [0.0, 1.0, 0.0]));
    }
}
