//! The built-in extreme-case suite: tiny scenes and points at the edges of the
//! model (distances, coefficients, cones, exponents, normals, magnitudes), each
//! with its f64 reference and, where the answer is known by hand, that answer.
//! `validate` runs every case on every backend and variant.

use crate::input::points::Points;
use crate::scene::Scene;

/// One case: a scene, its points, and the answers known exactly (if any).
#[derive(Debug, Clone)]
pub struct Case {
    pub name: &'static str,
    /// What the case exercises, in a few words.
    pub what: &'static str,
    pub scene: Scene,
    pub points: Points,
    /// The answer per point where it is known by hand from the inputs: the f64
    /// reference must equal it, and the derived bound must contain it. +inf means
    /// beyond the largest f32: the model's value exceeds it, and every f32
    /// evaluator must return exactly +inf, never NaN.
    pub exact: Option<Vec<[f64; 3]>>,
}

/// base = emissive + ambient · material.ambient with the suite's defaults: exactly
/// representable, so "nothing but ambient" has an exact expected value.
pub const BASE: [f64; 3] = [0.25, 0.5, 0.125];

/// A scene with the suite's defaults (camera at (0, 0, 10), base [`BASE`], diffuse
/// 0.5, no specular, no gamma) plus `extra` top-level fields and `lights`.
fn scene(name: &str, extra: &str, lights: &str) -> Scene {
    let json = format!(
        r#"{{"camera": [0, 0, 10], "ambient": [0.25, 0.5, 0.125],
            "material": {{"diffuse": [0.5, 0.5, 0.5]}}, "gamma": "none",
            {extra} "lights": [{lights}]}}"#
    );
    // The suite is built in: a case that does not parse is a bug, caught by the
    // unit test below before it can reach a user.
    Scene::from_json(&json, name).unwrap_or_else(|e| panic!("built-in case {name}: {e}"))
}

fn points(list: &[([f32; 3], [f32; 3])]) -> Points {
    let mut p = Points::with_capacity(list.len());
    for (pos, n) in list {
        p.push(*pos, *n);
    }
    p
}

/// BASE plus a diffuse 0.5 under a unit light at normal incidence.
const LIT: [f64; 3] = [0.75, 1.0, 0.625];

const UP: [f32; 3] = [0.0, 0.0, 1.0];
const ORIGIN: [f32; 3] = [0.0, 0.0, 0.0];

fn point_light(position: [f32; 3], k: [f32; 3], color: f32) -> String {
    format!(
        r#"{{"kind": "point", "position": {position:?}, "color": [{color:e}, {color:e}, {color:e}],
            "attenuation": {{"constant": {:e}, "linear": {:e}, "quadratic": {:e}}}}}"#,
        k[0], k[1], k[2]
    )
}

fn spot_light(outer: f32, inner: Option<f32>) -> String {
    let inner = inner
        .map(|i| format!(r#", "inner_deg": {i}"#))
        .unwrap_or_default();
    format!(
        r#"{{"kind": "spot", "position": [0, 0, 5], "direction": [0, 0, -1],
            "outer_deg": {outer}{inner}}}"#
    )
}

/// Points on the plane z = 0 at angles (degrees) from the axis of a spot at (0, 0, 5)
/// pointing down, plus one above the light (angle 180°).
fn cone_points(angles: &[f64]) -> Points {
    let mut list: Vec<([f32; 3], [f32; 3])> = angles
        .iter()
        .map(|a| {
            let x = 5.0 * a.to_radians().tan();
            ([x as f32, 0.0, 0.0], UP)
        })
        .collect();
    // Above the light, facing it: lit only by a 180° cone.
    list.push(([0.0, 0.0, 7.0], [0.0, 0.0, -1.0]));
    points(&list)
}

fn shininess_case(name: &'static str, what: &'static str, shininess: f32) -> Case {
    // Light along +z, camera slightly off the mirror direction: r·v just below 1,
    // where pow's bound grows with the exponent.
    Case {
        name,
        what,
        scene: scene(
            name,
            &format!(
                r#""camera": [0.05, 0, 10], "material": {{"diffuse": [0.5, 0.5, 0.5],
                   "specular": [1, 1, 1], "shininess": {shininess:e}}},"#
            ),
            r#"{"kind": "directional", "direction": [0, 0, -1]}"#,
        ),
        points: points(&[(ORIGIN, UP), ([0.01, 0.0, 0.0], UP)]),
        exact: None,
    }
}

/// The cases, in a fixed order.
pub fn cases() -> Vec<Case> {
    let mut v = [
        attenuation_cases(),
        normal_cases(),
        cone_cases(),
        specular_cases(),
        output_cases(),
        magnitude_cases(),
        engine_cases(),
    ]
    .concat();
    v.shrink_to_fit();
    v
}

fn base_only(n: usize) -> Option<Vec<[f64; 3]>> {
    Some(vec![BASE; n])
}

/// Distances and attenuation coefficients at the edges of f32.
fn attenuation_cases() -> Vec<Case> {
    vec![
        Case {
            name: "d=0",
            what: "point light exactly at the surface point",
            scene: scene("d=0", "", &point_light(ORIGIN, [1.0, 0.1, 0.01], 1.0)),
            points: points(&[(ORIGIN, UP)]),
            // No direction toward the light: it contributes nothing.
            exact: base_only(1),
        },
        Case {
            name: "d=1e-20",
            what: "light 1e-20 above the point (d² is subnormal in f32)",
            scene: scene(
                "d=1e-20",
                "",
                &point_light([0.0, 0.0, 1e-20], [1.0, 0.0, 0.0], 1.0),
            ),
            points: points(&[(ORIGIN, UP)]),
            // n·l = 1, attenuation 1: base + diffuse.
            exact: Some(vec![LIT]),
        },
        Case {
            name: "d=1e19",
            what: "light 1e19 away (d² overflows f32), quadratic attenuation 1e-20",
            scene: scene(
                "d=1e19",
                "",
                &point_light([0.0, 0.0, 1e19], [1.0, 0.0, 1e-20], 1e18),
            ),
            points: points(&[(ORIGIN, UP)]),
            exact: None,
        },
        Case {
            name: "d=1e30",
            what: "light 1e30 away, pure inverse square",
            scene: scene(
                "d=1e30",
                "",
                &point_light([0.0, 0.0, 1e30], [0.0, 0.0, 1.0], 1e38),
            ),
            points: points(&[(ORIGIN, UP), ([1e29, 0.0, 0.0], UP)]),
            exact: None,
        },
        Case {
            name: "k=(1,0,0)",
            what: "zero linear and quadratic coefficients: no attenuation",
            scene: scene(
                "k=(1,0,0)",
                "",
                &point_light([0.0, 0.0, 3.0], [1.0, 0.0, 0.0], 1.0),
            ),
            points: points(&[(ORIGIN, UP)]),
            exact: Some(vec![LIT]),
        },
        Case {
            name: "k=1e-30",
            what: "coefficients of 1e-30",
            scene: scene(
                "k=1e-30",
                "",
                &point_light([0.0, 0.0, 2.0], [1e-30, 1e-30, 1e-30], 1e-30),
            ),
            points: points(&[(ORIGIN, UP), ([0.0, 0.0, 1.999_999_9], UP)]),
            exact: None,
        },
        Case {
            name: "k=1e30",
            what: "coefficients of 1e30",
            scene: scene(
                "k=1e30",
                "",
                &point_light([0.0, 0.0, 2.0], [1e30, 1e30, 1e30], 1e30),
            ),
            points: points(&[(ORIGIN, UP), ([0.0, 0.0, -1e10], UP)]),
            exact: None,
        },
        Case {
            name: "inverse-square near 0",
            what: "constant = 0 (the physical 1/d²) at d = 1e-3, 1e-10, 1e-18",
            scene: scene(
                "inverse-square near 0",
                "",
                &point_light([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 1.0),
            ),
            points: points(&[
                ([0.0, 0.0, -1e-3], UP),
                ([0.0, 0.0, -1e-10], UP),
                ([0.0, 0.0, -1e-18], UP),
            ]),
            exact: None,
        },
    ]
}

/// Degenerate, unnormalized and grazing normals.
fn normal_cases() -> Vec<Case> {
    vec![
        Case {
            name: "zero normal",
            what: "a zero normal: ambient only",
            scene: scene(
                "zero normal",
                "",
                &point_light([0.0, 0.0, 3.0], [1.0, 0.0, 0.0], 1.0),
            ),
            points: points(&[(ORIGIN, [0.0, 0.0, 0.0])]),
            exact: base_only(1),
        },
        Case {
            name: "unnormalized normals",
            what: "normals of length 1e-25, 5 and 1e25",
            scene: scene(
                "unnormalized normals",
                "",
                &point_light([0.0, 0.0, 3.0], [1.0, 0.0, 0.0], 1.0),
            ),
            points: points(&[
                (ORIGIN, [0.0, 0.0, 1e-25]),
                (ORIGIN, [0.0, 3.0, 4.0]),
                (ORIGIN, [0.0, 0.0, 1e25]),
            ]),
            exact: None,
        },
        Case {
            name: "subnormal normal",
            what: "a subnormal normal (1e-40): kept, or flushed to a zero normal",
            scene: scene(
                "subnormal normal",
                "",
                &point_light([0.0, 0.0, 3.0], [1.0, 0.0, 0.0], 1.0),
            ),
            points: points(&[(ORIGIN, [0.0, 0.0, 1e-40])]),
            exact: None,
        },
        Case {
            name: "n.l=±0",
            what: "light exactly perpendicular to the normal, from +x and from -x",
            scene: scene(
                "n.l=±0",
                "",
                r#"{"kind": "directional", "direction": [-1, 0, 0]},
                   {"kind": "directional", "direction": [1, 0, 0]}"#,
            ),
            points: points(&[(ORIGIN, UP)]),
            exact: base_only(1),
        },
        Case {
            name: "grazing",
            what: "light 0.01° above the tangent plane",
            scene: scene(
                "grazing",
                "",
                r#"{"kind": "directional", "direction": [-1, 0, -0.00017453292]}"#,
            ),
            points: points(&[(ORIGIN, UP)]),
            exact: None,
        },
    ]
}

/// Spot cones from 0° to 180°, hard and smooth edges.
fn cone_cases() -> Vec<Case> {
    vec![
        Case {
            name: "cone 0°",
            what: "a hard cone of 0°: only the axis is lit",
            scene: scene("cone 0°", "", &spot_light(0.0, None)),
            points: cone_points(&[0.0, 0.01, 1.0]),
            exact: Some(vec![LIT, BASE, BASE, BASE]),
        },
        Case {
            name: "cone 90°",
            what: "a hard cone of 90°",
            scene: scene("cone 90°", "", &spot_light(90.0, None)),
            points: cone_points(&[0.0, 45.0, 89.9]),
            exact: None,
        },
        Case {
            name: "cone 179.9°",
            what: "a hard cone of 179.9°",
            scene: scene("cone 179.9°", "", &spot_light(179.9, None)),
            points: cone_points(&[0.0, 60.0, 89.0]),
            exact: None,
        },
        Case {
            name: "cone 180°",
            what: "a cone of 180°: everything is inside, also behind the light",
            scene: scene("cone 180°", "", &spot_light(180.0, None)),
            points: cone_points(&[0.0, 60.0]),
            exact: None,
        },
        Case {
            name: "inner == outer",
            what: "inner = outer = 30°: a hard cone",
            scene: scene("inner == outer", "", &spot_light(30.0, Some(30.0))),
            points: cone_points(&[0.0, 29.0, 31.0]),
            exact: None,
        },
        Case {
            name: "smooth edge",
            what: "smooth cone 25°..30°, across the edge",
            scene: scene("smooth edge", "", &spot_light(30.0, Some(25.0))),
            points: cone_points(&[24.0, 25.5, 27.5, 29.5, 30.5]),
            exact: None,
        },
        hard_cone_ulp_case(),
    ]
}

/// Specular exponents, 0^0, and a camera at the shaded point.
fn specular_cases() -> Vec<Case> {
    vec![
        shininess_case(
            "shininess 0",
            "Phong exponent 0: the specular term is 1",
            0.0,
        ),
        shininess_case("shininess 1e-6", "Phong exponent 1e-6", 1e-6),
        shininess_case("shininess 128", "Phong exponent 128", 128.0),
        shininess_case("shininess 2048", "Phong exponent 2048", 2048.0),
        shininess_case("shininess 1e6", "Phong exponent 1e6", 1e6),
        Case {
            name: "pow(0,0)",
            what: "shininess 0 where r·v = 0: 0^0 = 1",
            scene: scene(
                "pow(0,0)",
                r#""camera": [10, 0, 0], "material": {"diffuse": [0.5, 0.5, 0.5],
                   "specular": [0.25, 0.25, 0.25], "shininess": 0},"#,
                r#"{"kind": "directional", "direction": [0, 0, -1]}"#,
            ),
            points: points(&[(ORIGIN, UP)]),
            // r = (0,0,1), v = (1,0,0): r·v = 0, 0^0 = 1; base + diffuse + specular.
            exact: Some(vec![[1.0, 1.25, 0.875]]),
        },
        Case {
            name: "camera at the point",
            what: "the camera exactly at the shaded point (v = 0)",
            scene: scene(
                "camera at the point",
                r#""camera": [0, 0, 0], "material": {"diffuse": [0.5, 0.5, 0.5],
                   "specular": [0.25, 0.25, 0.25], "shininess": 8},"#,
                r#"{"kind": "directional", "direction": [0, 0, -1]}"#,
            ),
            points: points(&[(ORIGIN, UP)]),
            // v = 0: r·v = 0, 0^8 = 0; base + diffuse.
            exact: Some(vec![LIT]),
        },
    ]
}

/// Colors at 0 and beyond f32, and the gamma curve.
fn output_cases() -> Vec<Case> {
    vec![
        Case {
            name: "color 0",
            what: "lights of color 0 and of intensity 0",
            scene: scene(
                "color 0",
                "",
                r#"{"kind": "directional", "direction": [0, 0, -1], "color": [0, 0, 0]},
                   {"kind": "point", "position": [0, 0, 1], "intensity": 0}"#,
            ),
            points: points(&[(ORIGIN, UP)]),
            exact: base_only(1),
        },
        Case {
            name: "color 1e30 -> inf",
            what: "color 1e30 at d = 1e-5 with 1/d²: the sum overflows to +inf, not NaN",
            scene: scene(
                "color 1e30 -> inf",
                "",
                &point_light([0.0, 0.0, 1e-5], [0.0, 0.0, 1.0], 1e30),
            ),
            points: points(&[(ORIGIN, UP)]),
            exact: Some(vec![[f64::INFINITY; 3]]),
        },
        Case {
            name: "gamma of 0",
            what: "gamma 1/2.2 of a zero color",
            scene: scene(
                "gamma of 0",
                r#""ambient": [0, 0, 0], "gamma": {"exponent": 0.45454545, "scale": 1},"#,
                "",
            ),
            points: points(&[(ORIGIN, UP)]),
            exact: Some(vec![[0.0; 3]]),
        },
        Case {
            name: "gamma of >1",
            what: "gamma 1/2.2 of colors above 1 (not clamped)",
            scene: scene(
                "gamma of >1",
                r#""ambient": [4, 16, 1000], "gamma": {"exponent": 0.45454545, "scale": 1},"#,
                "",
            ),
            points: points(&[(ORIGIN, UP)]),
            exact: None,
        },
        Case {
            name: "gamma 2.2",
            what: "a decoding exponent (2.2) on a lit color",
            scene: scene(
                "gamma 2.2",
                r#""gamma": {"exponent": 2.2, "scale": 1},"#,
                &point_light([0.0, 0.0, 2.0], [1.0, 0.1, 0.01], 1.0),
            ),
            points: points(&[(ORIGIN, UP), ([0.5, 0.5, 0.0], [0.0, 0.6, 0.8])]),
            exact: None,
        },
    ]
}

/// Large coordinates, and lights bright and dim.
fn magnitude_cases() -> Vec<Case> {
    vec![
        Case {
            name: "position 1e6",
            what: "points at 1e6 with a light 0.5 away (exact in f32: spacing 1/16)",
            scene: scene(
                "position 1e6",
                r#""camera": [1000000, 1000000, 10],"#,
                &point_light([1e6 + 0.3, 1e6, 0.4], [1.0, 0.1, 0.01], 1.0),
            ),
            points: points(&[([1e6, 1e6, 0.0], UP), ([1e6 + 0.25, 1e6, 0.0], UP)]),
            exact: None,
        },
        Case {
            name: "position 1e7",
            what: "points at 1e7 with a light 0.5 away: its x = 1e7 + 0.3 rounds to 1e7",
            scene: scene(
                "position 1e7",
                r#""camera": [10000000, 10000000, 10],"#,
                &point_light([1e7 + 0.3, 1e7, 0.4], [1.0, 0.1, 0.01], 1.0),
            ),
            points: points(&[([1e7, 1e7, 0.0], UP), ([1e7 + 1.0, 1e7, 0.0], UP)]),
            exact: None,
        },
        bright_and_dim_case(),
    ]
}

/// The engines' attenuation forms (windowed, inverse square, three.js decay) and
/// exposure.
fn engine_cases() -> Vec<Case> {
    vec![
        Case {
            name: "windowed far",
            what: "Filament's window (range 10) with the light 1e30 away: (d/r)⁴ overflows, the window is exactly 0",
            scene: scene(
                "windowed far",
                "",
                r#"{"kind": "point", "position": [0, 0, 1e30], "attenuation": {"model": "windowed", "range": 10}}"#,
            ),
            points: points(&[(ORIGIN, UP)]),
            exact: base_only(1),
        },
        Case {
            name: "windowed near",
            what: "Filament's near clamp: the light 1e-20 above, 1/max(d², 1e-4) = 1e4 while d² is subnormal",
            scene: scene(
                "windowed near",
                "",
                r#"{"kind": "point", "position": [0, 0, 1e-20], "attenuation": {"model": "windowed", "range": 10}}"#,
            ),
            points: points(&[(ORIGIN, UP)]),
            // window (1 − (1e-21)⁴)² = 1 in f64 too; 1e4 · 0.5 diffuse.
            exact: Some(vec![[BASE[0] + 5000.0, BASE[1] + 5000.0, BASE[2] + 5000.0]]),
        },
        Case {
            name: "inverse-square overflow",
            what: "glTF's 1/d² with the light 1e-20 above: 1e40 exceeds f32, so the result is +inf, not NaN",
            scene: scene(
                "inverse-square overflow",
                "",
                r#"{"kind": "point", "position": [0, 0, 1e-20], "attenuation": {"model": "inverse_square"}}"#,
            ),
            points: points(&[(ORIGIN, UP)]),
            exact: Some(vec![[f64::INFINITY; 3]]),
        },
        Case {
            name: "three.js decay 0",
            what: "three.js with decay 0 and no distance: attenuation 1/max(d⁰, 0.01) = 1 at d = 1e19",
            scene: scene(
                "three.js decay 0",
                "",
                r#"{"kind": "point", "position": [0, 0, 1e19], "attenuation": {"model": "threejs", "decay": 0}}"#,
            ),
            points: points(&[(ORIGIN, UP)]),
            exact: Some(vec![LIT]),
        },
        Case {
            name: "exposure 1/4",
            what: "an exposure scale of 0.25 on base + diffuse: a quarter of each channel",
            scene: scene(
                "exposure 1/4",
                r#""exposure": {"scale": 0.25},"#,
                r#"{"kind": "directional", "direction": [0, 0, -1]}"#,
            ),
            points: points(&[(ORIGIN, UP)]),
            // LIT / 4, exact in binary.
            exact: Some(vec![[0.1875, 0.25, 0.15625]]),
        },
        Case {
            name: "EV100 under sRGB",
            what: "a 5000 cd glTF light at 2 m, EV100 9.7 (Bevy's default), then sRGB",
            scene: scene(
                "EV100 under sRGB",
                r#""preset": "gltf", "gamma": "srgb", "exposure": {"ev100": 9.7}, "ambient": [0, 0, 0],"#,
                r#"{"kind": "point", "position": [0.5, 0, 2], "intensity": 5000}"#,
            ),
            points: points(&[(ORIGIN, UP), ([1.0, 0.0, 0.0], UP), ([3.0, 1.0, 0.0], UP)]),
            exact: None,
        },
    ]
}

/// Points whose f32 cos_t is one ULP above, at, and one ULP below cos(outer) of a
/// 30° hard cone: the WGSL rules cannot decide these, so the bound allows both.
fn hard_cone_ulp_case() -> Case {
    let scene = scene("hard cone ±1 ulp", "", &spot_light(30.0, None));
    let c = 30f64.to_radians().cos() as f32;
    let mut list = Vec::new();
    for cos_t in [
        f32::from_bits(c.to_bits() + 1),
        c,
        f32::from_bits(c.to_bits() - 1),
    ] {
        // The point on z = 0 whose ray from (0, 0, 5) makes this cosine with -z.
        let c = f64::from(cos_t);
        let x = 5.0 * (1.0 - c * c).sqrt() / c;
        list.push(([x as f32, 0.0, 0.0], UP));
    }
    Case {
        name: "hard cone ±1 ulp",
        what: "points placed one f32 ULP inside, on and outside a 30° hard cone",
        scene,
        points: points(&list),
        exact: None,
    }
}

fn bright_and_dim_case() -> Case {
    let mut lights = vec![r#"{"kind": "directional", "direction": [0, 0, -1]}"#.to_string()];
    lights.extend(std::iter::repeat_n(
        r#"{"kind": "directional", "direction": [0, 0, -1], "intensity": 1e-4}"#.to_string(),
        4095,
    ));
    Case {
        name: "1 bright + 4095 dim",
        what: "one light of intensity 1 and 4095 of 1e-4: the sum's rounding",
        scene: scene("1 bright + 4095 dim", "", &lights.join(",")),
        points: points(&[(ORIGIN, UP), (ORIGIN, [0.0, 0.6, 0.8])]),
        exact: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_builds_with_a_unique_name() {
        let cases = cases();
        assert!(cases.len() >= 24, "{} cases", cases.len());
        let mut names: Vec<_> = cases.iter().map(|c| c.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), cases.len());
        for c in &cases {
            assert!(!c.points.is_empty(), "{}", c.name);
            if let Some(e) = &c.exact {
                assert_eq!(e.len(), c.points.len(), "{}", c.name);
            }
        }
    }
}
