//! `lightbench render`: pictures of the requested size, and refusals.

use super::*;

#[test]
fn render_writes_pngs_of_the_requested_size_and_a_zero_self_error_map() {
    let f = Files::new();
    let scene = f.write("s.json", SCENE);
    let out = f.path("img.png");
    let map = f.path("err.png");
    let o = lightbench(&[
        "render",
        "--scene",
        s(&scene),
        "--width",
        "64",
        "--height",
        "40",
        "--out",
        s(&out),
        "--backend",
        "reference",
        "--error-map",
        s(&map),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let parsed = Scene::from_json(SCENE, "s.json").unwrap();
    let picture = picture::decode(&out);
    assert_eq!((picture.width, picture.height), (64, 40));
    assert!(
        picture.rgb.iter().any(|c| *c != [0, 0, 0]),
        "the image is all black"
    );
    // The reference's own picture: every code exact.
    assert_eq!(picture::assert_view_of("reference", &picture, &parsed), 1.0);
    // The reference against itself: every surface texel has zero error.
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("min 0.000e0, max 0.000e0 (all zero)"),
        "{stdout}"
    );
    let (mw, mh, heat) = lightbench::report::image::read_png(&map).unwrap();
    assert_eq!(mw, 64);
    assert!(mh > 40, "the legend strip is below the map");
    let background = [48, 48, 48];
    assert!(heat[..64 * 40]
        .iter()
        .all(|c| *c == [0, 0, 0] || *c == background));
    // cpu and gpu renders decode too, at their own size.
    let mut backends = vec!["cpu"];
    if crate::common::gpu("render_writes_pngs").is_some() {
        backends.push("gpu");
    }
    for backend in backends {
        let out = f.path(&format!("{backend}.png"));
        let o = lightbench(&[
            "render",
            "--scene",
            s(&scene),
            "--width",
            "33",
            "--height",
            "17",
            "--out",
            s(&out),
            "--backend",
            backend,
            "--workgroup",
            "16",
        ]);
        assert!(o.status.success(), "{backend}: {}", stderr(&o));
        let picture = picture::decode(&out);
        assert_eq!((picture.width, picture.height), (33, 17), "{backend}");
        let exact = picture::assert_view_of(backend, &picture, &parsed);
        assert!(exact > 0.9, "{backend}: only {exact} of the codes exact");
    }
}

#[test]
fn render_rejects_bad_sizes_and_unwritable_paths_without_writing() {
    let f = Files::new();
    let scene = f.write("s.json", SCENE);
    let out = f.path("img.png");
    let run = |extra: &[&str]| {
        let mut args = vec!["render", "--scene", s(&scene), "--backend", "cpu"];
        args.extend_from_slice(extra);
        lightbench(&args)
    };
    let o = run(&["--width", "0", "--out", s(&out)]);
    assert_bad_input(&o, "--width");
    let o = run(&["--width", "65536", "--height", "65536", "--out", s(&out)]);
    assert_bad_input(&o, "image size 65536x65536 is too large");
    let missing = f.path("no/such/dir/img.png");
    let o = run(&["--out", s(&missing)]);
    assert_bad_input(&o, "does not exist");
    let o = run(&["--out", s(&out), "--error-map", s(f.dir.path())]);
    assert_bad_input(&o, "is a directory");
    let o = run(&["--out", s(&out), "--workgroup", "12"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists(), "no output for a rejected command");
    assert_eq!(
        std::fs::read_dir(f.dir.path()).unwrap().count(),
        1,
        "stray files"
    );
}
