//! Bad scene and points files: each refused with one line naming the file and
//! the field or line, exit 2, and no output.

use super::*;

#[test]
fn unknown_fields_are_rejected_by_name() {
    assert_scene_rejected(
        &format!(r#"{{"lights":[{POINT_LIGHT},"attenuation":{{"quadradic":0.1}}}}]}}"#),
        "lights[0].attenuation.quadradic: unknown field (expected one of: model, constant, linear, quadratic, range, decay)",
    );
    assert_scene_rejected(
        r#"{"camra":[0,0,0]}"#,
        "camra: unknown field (expected one of: preset, model, camera, look_at, fov_deg, ambient, material, specular_model, gamma, exposure, near, lights)",
    );
    assert_scene_rejected(
        r#"{"lights":[{"kind":"directional","direction":[0,0,-1],"attenuation":{}}]}"#,
        "lights[0].attenuation: unknown field (expected one of: kind, color, intensity, direction, position)",
    );
    assert_scene_rejected(
        r#"{"lights":[{"kind":"sun","direction":[0,0,-1]}]}"#,
        r#"lights[0].kind: unknown light kind "sun" (expected "directional", "point" or "spot")"#,
    );
}

#[test]
fn non_finite_numbers_are_rejected() {
    // JSON has no NaN or infinity: a literal is a syntax error at its position.
    assert_scene_rejected(
        r#"{"camera":[0,NaN,0]}"#,
        "line 1 column 14: invalid JSON: expected value",
    );
    // Finite in f64 but infinite once rounded to f32.
    assert_scene_rejected(
        r#"{"lights":[{"kind":"directional","direction":[0,0,-1],"intensity":1e39}]}"#,
        "lights[0].intensity: 1e39 is out of f32 range (magnitude must be <= 3.4028235e38)",
    );
    assert_scene_rejected(
        r#"{"ambient":[0,0,1e400]}"#,
        "line 1 column 21: invalid JSON: number out of range",
    );
}

#[test]
fn negative_colors_intensities_and_coefficients_are_rejected() {
    assert_scene_rejected(
        r#"{"material":{"diffuse":[1,-0.5,1]}}"#,
        "material.diffuse[1]: must be >= 0",
    );
    assert_scene_rejected(r#"{"ambient":[-1,0,0]}"#, "ambient[0]: must be >= 0");
    assert_scene_rejected(
        &format!(r#"{{"lights":[{POINT_LIGHT},"color":[1,1,-1]}}]}}"#),
        "lights[0].color[2]: must be >= 0",
    );
    assert_scene_rejected(
        &format!(r#"{{"lights":[{POINT_LIGHT},"intensity":-2}}]}}"#),
        "lights[0].intensity: must be >= 0",
    );
    assert_scene_rejected(
        &format!(
            r#"{{"lights":[{{"kind":"directional","direction":[0,0,-1]}},{POINT_LIGHT},"attenuation":{{"linear":-0.1}}}}]}}"#
        ),
        "lights[1].attenuation.linear: must be >= 0",
    );
}

#[test]
fn all_zero_attenuation_is_rejected() {
    assert_scene_rejected(
        &format!(
            r#"{{"lights":[{POINT_LIGHT},"attenuation":{{"constant":0,"linear":0,"quadratic":0}}}}]}}"#
        ),
        "lights[0].attenuation: constant, linear and quadratic are all 0 (the light would be infinitely bright)",
    );
}

#[test]
fn zero_length_directions_are_rejected() {
    assert_scene_rejected(
        r#"{"lights":[{"kind":"directional","direction":[0,0,0]}]}"#,
        "lights[0].direction: must not be zero-length",
    );
    assert_scene_rejected(
        r#"{"lights":[{"kind":"directional","position":[0,0,0,0]}]}"#,
        "lights[0].position: must not be zero-length",
    );
    assert_scene_rejected(
        r#"{"lights":[{"kind":"spot","position":[0,0,0],"direction":[0,0,0],"outer_deg":30}]}"#,
        "lights[0].direction: must not be zero-length",
    );
}

#[test]
fn cone_angles_outside_0_to_180_are_rejected() {
    let spot = |extra: &str| {
        format!(
            r#"{{"lights":[{{"kind":"spot","position":[0,0,0],"direction":[0,0,-1],{extra}}}]}}"#
        )
    };
    assert_scene_rejected(
        &spot(r#""outer_deg":181"#),
        "lights[0].outer_deg: must be in [0, 180]",
    );
    assert_scene_rejected(
        &spot(r#""outer_deg":-1"#),
        "lights[0].outer_deg: must be in [0, 180]",
    );
    assert_scene_rejected(
        &spot(r#""outer_deg":30,"inner_deg":200"#),
        "lights[0].inner_deg: must be in [0, 180]",
    );
    assert_scene_rejected(
        &spot(r#""outer_deg":30,"exponent":-1"#),
        "lights[0].exponent: must be >= 0",
    );
}

#[test]
fn gamma_exponent_and_scale_must_be_positive() {
    assert_scene_rejected(r#"{"gamma":{"exponent":0}}"#, "gamma.exponent: must be > 0");
    assert_scene_rejected(
        r#"{"gamma":{"exponent":2.2,"scale":-1}}"#,
        "gamma.scale: must be > 0",
    );
    assert_scene_rejected(
        r#"{"gamma":"linear"}"#,
        r#"gamma: expected {"exponent": g, "scale": A}, "none" or "srgb", found "linear""#,
    );
}

#[test]
fn view_fields_are_checked() {
    assert_scene_rejected(
        r#"{"camera":[1,2,3],"look_at":[1,2,3]}"#,
        "look_at: must differ from camera (the view direction would be undefined)",
    );
    assert_scene_rejected(
        r#"{"fov_deg":0}"#,
        "fov_deg: must be in (0, 180), exclusive",
    );
    assert_scene_rejected(
        r#"{"fov_deg":200}"#,
        "fov_deg: must be in (0, 180), exclusive",
    );
}

#[test]
fn negative_shininess_is_rejected() {
    assert_scene_rejected(
        r#"{"material":{"shininess":-1}}"#,
        "material.shininess: must be >= 0",
    );
}

#[test]
fn a_malformed_points_row_names_its_line() {
    let f = Files::new();
    let scene = f.write("s.json", "{}");
    let points = f.write("p.csv", "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n1,2,three,0,0,1\n");
    let out = f.path("out.csv");
    let o = eval(&scene, &points, &["--backend", "cpu", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o).trim_end(),
        format!(
            "error: {}: line 3: z: `three` is not a number",
            points.display()
        )
    );
    assert!(!out.exists());
}

#[test]
fn a_scene_that_is_not_utf8_is_bad_input_and_a_bom_is_accepted() {
    let f = Files::new();
    let points = f.write("p.csv", POINTS);
    let scene = f.path("latin1.json");
    std::fs::write(&scene, b"{\"camera\": [0, 0, 0], \"x\xe9\": 1}").unwrap();
    let o = eval(&scene, &points, &["--backend", "cpu"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with(&format!("error: {}: not valid UTF-8", scene.display())),
        "{}",
        stderr(&o)
    );
    let bom = f.write("bom.json", "\u{feff}{\"camera\": [0, 0, 1]}");
    let o = eval(&bom, &points, &["--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_missing_file_is_a_clear_error() {
    let f = Files::new();
    let points = f.write("p.csv", POINTS);
    let missing = f.path("nope.json");
    let o = eval(&missing, &points, &[]);
    // A file the user named that cannot be read is bad input.
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.starts_with(&format!("error: {}: ", missing.display())),
        "{err}"
    );
    // The system's reason, once (not again from the error's chain).
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}
