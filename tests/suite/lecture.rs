//! Hand-computed cases from the lecture's formulas. Each expected value is worked
//! out in the comment beside it, independently of the code under test.

use lightbench::eval::cpu;
use lightbench::eval::reference;
use lightbench::scene::cone::spot_edges;
use lightbench::scene::SpotCone;
use lightbench::Points;
use lightbench::Scene;

/// Reference f64 results are exact up to f64 rounding of a few operations.
const F64_TOL: f64 = 1e-12;

/// A decimal constant as the scene reader sees it: rounded to f32 (the model's rule).
fn f(x: f64) -> f64 {
    f64::from(x as f32)
}

fn scene(json: &str) -> Scene {
    Scene::from_json(json, "test.json").expect("valid test scene")
}

/// Checks the reference against `expected` (f64 rounding only), and cpu and gpu
/// against the same value within the agreement bound (`common::within_tolerance`).
fn check(json: &str, p: [f32; 3], n: [f32; 3], expected: [f64; 3], tol: f64) {
    let s = scene(json);
    let mut points = Points::default();
    points.push(p, n);
    let r = reference::evaluate(&s, &points)[0];
    for c in 0..3 {
        assert!(
            (r[c] - expected[c]).abs() <= tol * expected[c].abs().max(1.0),
            "reference channel {c}: got {}, expected {}\nscene: {json}",
            r[c],
            expected[c]
        );
    }
    let mut backends = vec![("cpu", cpu::evaluate(&s, &points)[0])];
    if let Some(gpu) = crate::common::gpu("lecture") {
        backends.push(("gpu", gpu.evaluate(&s, &points).unwrap()[0]));
    }
    for (name, got) in backends {
        for c in 0..3 {
            assert!(
                crate::common::within_tolerance(got[c], expected[c]),
                "{name} channel {c}: got {}, expected {}\nscene: {json}",
                got[c],
                expected[c]
            );
        }
    }
}

const UP: [f32; 3] = [0.0, 0.0, 1.0];
const ORIGIN: [f32; 3] = [0.0, 0.0, 0.0];

#[test]
fn directional_light_is_diffuse_times_cosine_plus_ambient_and_emissive() {
    // l = -normalize(0,-1,-1) = (0,1,1)/√2, n·l = 1/√2.
    // 0.02 emissive + 0.1·0.5 ambient + 0.8·(1/√2) diffuse
    let e = f(0.02) + f(0.1) * 0.5 + f(0.8) * std::f64::consts::FRAC_1_SQRT_2;
    let json = r#"{"ambient":[0.1,0.1,0.1],"gamma":"none",
        "material":{"diffuse":[0.8,0.8,0.8],"ambient":[0.5,0.5,0.5],"emissive":[0.02,0.02,0.02]},
        "lights":[{"kind":"directional","direction":[0,-1,-1]}]}"#;
    check(json, ORIGIN, UP, [e, e, e], F64_TOL);
    // The lecture's homogeneous form: a light at infinity toward (0,1,1).
    let json = json.replace(r#""direction":[0,-1,-1]"#, r#""position":[0,1,1,0]"#);
    check(&json, ORIGIN, UP, [e, e, e], F64_TOL);
    // The same light from behind the surface contributes nothing.
    let back = json.replace("[0,1,1,0]", "[0,1,-1,0]");
    let e = f(0.02) + f(0.1) * 0.5;
    check(&back, ORIGIN, UP, [e, e, e], F64_TOL);
}

#[test]
fn directional_light_ignores_distance() {
    let json = r#"{"gamma":"none","lights":[{"kind":"directional","direction":[0,0,-1],"color":[1,0.5,0.25],"intensity":2}]}"#;
    // n·l = 1, color·intensity = (2, 1, 0.5), at any distance.
    check(json, ORIGIN, UP, [2.0, 1.0, 0.5], F64_TOL);
    check(json, [1e4, -3e4, 2e4], UP, [2.0, 1.0, 0.5], F64_TOL);
}

#[test]
fn point_light_quadratic_attenuation_of_the_lecture() {
    // a = 1 / (1 + k·d²), k = 0.25, d = 2: a = 1/2; n·l = 1; diffuse 0.8 → 0.4.
    let json = r#"{"gamma":"none","material":{"diffuse":[0.8,0.8,0.8]},
        "lights":[{"kind":"point","position":[0,0,2],"attenuation":{"quadratic":0.25}}]}"#;
    check(json, ORIGIN, UP, [f(0.8) * 0.5; 3], F64_TOL);
}

#[test]
fn point_light_linear_and_quadratic_attenuation_of_the_lecture() {
    // a = 1 / (1 + k0·d + k1·d²), d = |(0,3,4)| = 5, k0 = 0.1, k1 = 0.04:
    // a = 1 / (1 + 0.5 + 1) = 0.4; n·l = 4/5; diffuse 0.8 → 0.8·0.8·0.4 = 0.256.
    let json = r#"{"gamma":"none","material":{"diffuse":[0.8,0.8,0.8]},
        "lights":[{"kind":"point","position":[0,3,4],"attenuation":{"constant":1,"linear":0.1,"quadratic":0.04}}]}"#;
    let a = 1.0 / (1.0 + f(0.1) * 5.0 + f(0.04) * 25.0);
    assert!((a - 0.4).abs() < 1e-8);
    check(json, ORIGIN, UP, [f(0.8) * 0.8 * a; 3], F64_TOL);
}

#[test]
fn phong_and_blinn_specular() {
    // l = (0, 1/2, √3/2) (30° from n), camera straight above: v = n = (0,0,1).
    // Phong: r = reflect(-l, n) = (0, -1/2, √3/2), r·v = √3/2, s = (√3/2)² = 3/4.
    // Blinn: h = normalize(l + v) is 15° from n, s = cos²(15°) = (1 + cos 30°)/2.
    let json = r#"{"camera":[0,0,1],"gamma":"none",
        "material":{"diffuse":[0,0,0],"specular":[1,1,1],"shininess":2},
        "specular_model":"phong",
        "lights":[{"kind":"directional","direction":[0,-0.5,-0.8660254037844386]}]}"#;
    // The f32 rounding of the direction moves l by ~3e-8 rad: allow 1e-7.
    check(json, ORIGIN, UP, [0.75; 3], 1e-7);
    let blinn = (1.0 + 3f64.sqrt() / 2.0) / 2.0;
    check(
        &json.replace("\"phong\"", "\"blinn\""),
        ORIGIN,
        UP,
        [blinn; 3],
        1e-7,
    );
    // shininess 0: s = 1 wherever n·l > 0 (0^0 = 1 explicitly).
    check(
        &json.replace("\"shininess\":2", "\"shininess\":0"),
        ORIGIN,
        UP,
        [1.0; 3],
        F64_TOL,
    );
}

#[test]
fn hard_spot_cone_lights_inside_and_not_outside() {
    // Spot at (0,0,2) pointing down, outer 30°, no attenuation.
    let json = r#"{"gamma":"none","lights":[{"kind":"spot","position":[0,0,2],"direction":[0,0,-1],"outer_deg":30}]}"#;
    // On the axis: cos_t = 1, lit, n·l = 1.
    check(json, ORIGIN, UP, [1.0; 3], F64_TOL);
    // 45° off the axis (p = (2,0,0)): outside the cone.
    check(json, [2.0, 0.0, 0.0], UP, [0.0; 3], F64_TOL);
    // 20° off the axis: inside; n·l = cos 20°.
    let x = (2.0 * 20f64.to_radians().tan()) as f32;
    let cos20 = 2.0 / (f64::from(x).powi(2) + 4.0).sqrt();
    check(json, [x, 0.0, 0.0], UP, [cos20; 3], F64_TOL);
}

#[test]
fn a_point_exactly_on_a_hard_cone_is_lit() {
    let cone = SpotCone::new(30.0, None);
    let c = spot_edges(&cone).cos_outer;
    assert_eq!(reference::spot_factor(&cone, c), 1.0);
    assert_eq!(reference::spot_factor(&cone, c - 1e-15), 0.0);
}

#[test]
fn smooth_spot_edge_is_smoothstep_of_the_cosines() {
    // Spot at the origin pointing +x, outer 30°, inner 20°; the point 25° off the
    // axis at distance 1, its normal facing the light (n·l = 1), no attenuation.
    // t = (cos 25° − cos 30°) / (cos 20° − cos 30°), spot = t²(3 − 2t).
    let (c20, c25, c30) = [20f64, 25.0, 30.0].map(|d| d.to_radians().cos()).into();
    let t = (c25 - c30) / (c20 - c30);
    let e = t * t * (3.0 - 2.0 * t);
    assert!((0.56..0.58).contains(&e), "hand value {e}");
    let a = 25f64.to_radians();
    let p = [a.cos() as f32, a.sin() as f32, 0.0];
    let n = [-p[0], -p[1], 0.0];
    let json = r#"{"gamma":"none","lights":[{"kind":"spot","position":[0,0,0],"direction":[1,0,0],"outer_deg":30,"inner_deg":20}]}"#;
    // f32 rounding of p moves the angle by <= 6e-8 rad; d(spot)/d(angle) <= 1.5·sin(25°)/(c20 − c30)
    // ≈ 8.6, so the hand value holds to ~5e-7.
    check(json, p, n, [e; 3], 1e-6);
    // With GL_SPOT_EXPONENT 2 the factor is multiplied by cos²(25°).
    let json = json.replace("\"inner_deg\":20", "\"inner_deg\":20,\"exponent\":2");
    check(&json, p, n, [e * c25 * c25; 3], 1e-6);
    // Beyond the outer cone it is 0; inside the inner cone it is 1.
    let out = [
        32f64.to_radians().cos() as f32,
        32f64.to_radians().sin() as f32,
        0.0,
    ];
    check(
        &json.replace(",\"exponent\":2", ""),
        out,
        [-out[0], -out[1], 0.0],
        [0.0; 3],
        F64_TOL,
    );
}

#[test]
fn gamma_modes() {
    // Linear value 0.25 from a directional light with diffuse 0.25.
    let base = r#"{"material":{"diffuse":[0.25,0.25,0.25]},"lights":[{"kind":"directional","direction":[0,0,-1]}],"gamma":GAMMA}"#;
    let with = |g: &str| base.replace("GAMMA", g);
    // A·x^γ = 2·0.25^0.5 = 1.
    check(
        &with(r#"{"exponent":0.5,"scale":2}"#),
        ORIGIN,
        UP,
        [1.0; 3],
        F64_TOL,
    );
    // Default exponent 1/2.2 (as f32), scale 1.
    let g = f64::from((1.0 / 2.2) as f32);
    check(&with("{}"), ORIGIN, UP, [0.25f64.powf(g); 3], F64_TOL);
    check(&with("\"none\""), ORIGIN, UP, [0.25; 3], F64_TOL);
    // sRGB: 1.055·0.25^(1/2.4) − 0.055.
    let srgb = 1.055 * 0.25f64.powf(1.0 / 2.4) - 0.055;
    check(&with("\"srgb\""), ORIGIN, UP, [srgb; 3], F64_TOL);
    // sRGB's linear segment: 12.92·0.002, and clamping above 1.
    let dim = base
        .replace("0.25,0.25,0.25", "0.002,0.002,3")
        .replace("GAMMA", "\"srgb\"");
    check(
        &dim,
        ORIGIN,
        UP,
        [12.92 * f(0.002), 12.92 * f(0.002), 1.0],
        F64_TOL,
    );
}

#[test]
fn degenerate_inputs_give_defined_values() {
    let json = r#"{"camera":[0,0,0],"ambient":[0.1,0.1,0.1],"gamma":"none",
        "material":{"specular":[1,1,1],"shininess":8},
        "lights":[{"kind":"point","position":[0,0,0]},{"kind":"directional","direction":[0,0,-1]}]}"#;
    // A zero normal: ambient only.
    check(json, [0.0, 0.0, -1.0], [0.0; 3], [f(0.1); 3], F64_TOL);
    // At the camera (v = 0) and at the point light (d = 0): the point light adds
    // nothing, the directional light its diffuse 1 and a specular 0^8 = 0.
    check(json, ORIGIN, UP, [f(0.1) + 1.0; 3], F64_TOL);
}
