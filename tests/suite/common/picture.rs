//! Pictures as a reader's decoder sees them: the pixels and the chunks that say
//! how they are encoded, checked against the f64 reference quantized here (not
//! by the library's own `quantize`).

use lightbench::eval::reference;
use lightbench::input::gbuffer::GBuffer;
use lightbench::scene::{Gamma, Scene};
use std::path::Path;

/// A decoded 8-bit PNG and its encoding chunks.
pub struct Picture {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<[u8; 3]>,
    /// The sRGB chunk is present.
    pub srgb: bool,
    /// The gAMA chunk's value (PNG's "file gamma": the encoding exponent).
    pub gamma: Option<f32>,
    /// The tEXt chunks, (keyword, text).
    pub text: Vec<(String, String)>,
}

impl Picture {
    pub fn text(&self, keyword: &str) -> Option<&str> {
        self.text
            .iter()
            .find(|(k, _)| k == keyword)
            .map(|(_, t)| t.as_str())
    }
}

/// Decodes `path` with the `png` crate directly.
pub fn decode(path: &Path) -> Picture {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (srgb, gamma, text) = {
        let info = reader.info();
        let text = info
            .uncompressed_latin1_text
            .iter()
            .map(|t| (t.keyword.clone(), t.text.clone()))
            .collect();
        (
            info.srgb.is_some(),
            info.gama_chunk.map(|g| g.into_value()),
            text,
        )
    };
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let frame = reader.next_frame(&mut buf).unwrap();
    assert_eq!(frame.bit_depth, png::BitDepth::Eight, "{}", path.display());
    let channels = match frame.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("{}: {other:?}", path.display()),
    };
    let rgb = buf[..frame.buffer_size()]
        .chunks_exact(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    Picture {
        width: frame.width,
        height: frame.height,
        rgb,
        srgb,
        gamma,
        text,
    }
}

/// The scene as a picture shows it: a linear scene sRGB-encoded (README,
/// `render`), every other transfer its own.
pub fn shown(scene: &Scene) -> Scene {
    let mut shown = scene.clone();
    if shown.gamma == Gamma::None {
        shown.gamma = Gamma::Srgb;
    }
    shown
}

/// round(clamp(v, 0, 1) · 255), as a UNORM store does.
pub fn code(v: f64) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Asserts that `picture` is `scene`'s built-in view at its size: each pixel
/// within 1 LSB of the f64 reference quantized (the README's claim: an f32
/// result within the 1e-4 agreement bound can round to the neighbouring code
/// only at a tie), and the chunks naming the scene's encoding. A linear scene
/// is shown sRGB-encoded (README, `render`). Pixels within 1e-4 rad of a hard
/// cone's edge are left out. Returns the share of exact codes.
pub fn assert_view_of(what: &str, picture: &Picture, scene: &Scene) -> f64 {
    let shown = shown(scene);
    match shown.gamma {
        Gamma::Srgb => assert!(picture.srgb, "{what}: no sRGB chunk"),
        Gamma::Power { exponent, .. } => {
            assert!(!picture.srgb, "{what}: an sRGB chunk on a power-law image");
            let g = picture
                .gamma
                .unwrap_or_else(|| panic!("{what}: no gAMA chunk"));
            // gAMA holds the exponent in units of 1e-5.
            assert!(
                (g - exponent).abs() <= 1e-5,
                "{what}: gAMA {g} for exponent {exponent}"
            );
        }
        Gamma::None => unreachable!(),
    }
    let g = GBuffer::procedural(&shown, picture.width, picture.height);
    let shown = exposed_as_recorded(what, picture, &shown, &g);
    let expected = reference::evaluate_texels(&shown, &g);
    let (mut exact, mut excluded) = (0usize, 0usize);
    for (i, (got, want)) in super::paired(what, &picture.rgb, &expected) {
        // Where rounding may flip a hard cone's test (tests/suite/texel.rs).
        if g.positions[i][3] != 0.0 && super::near_hard_cone_edge(&shown, g.positions[i], 1e-4) {
            excluded += 1;
            continue;
        }
        for c in 0..3 {
            let q = code(want[c]);
            assert!(
                got[c].abs_diff(q) <= 1,
                "{what}: pixel {i} channel {c}: {} vs the reference's {q} ({})",
                got[c],
                want[c]
            );
            exact += usize::from(got[c] == q);
        }
    }
    assert!(
        excluded * 100 < picture.rgb.len(),
        "{what}: {excluded} pixels excluded"
    );
    exact as f64 / (3 * (picture.rgb.len() - excluded)) as f64
}

/// `scene` with the exposure the picture records, after checking that it is the
/// one the picture should have: the scene's own; else, under a photometric
/// preset, the scale that maps the 99th percentile (nearest rank) of covered
/// texels' brightest linear channel to 1, computed here from the f64 reference
/// (within 1e-4 relative: the agreement bound of the f32 backend that chose it);
/// else 1.
pub fn exposed_as_recorded(what: &str, picture: &Picture, scene: &Scene, g: &GBuffer) -> Scene {
    let recorded: f64 = picture
        .text("lightbench:exposure-scale")
        .unwrap_or_else(|| panic!("{what}: no exposure chunk"))
        .parse()
        .unwrap_or_else(|e| panic!("{what}: exposure chunk: {e}"));
    let expected = match scene.exposure {
        Some(e) => f64::from(e.scale()),
        None if scene.preset.photometric() => {
            let linear = Scene {
                gamma: Gamma::None,
                ..scene.clone()
            };
            let mut brightest: Vec<f64> = reference::evaluate_texels(&linear, g)
                .iter()
                .zip(&g.positions)
                .filter(|(_, p)| p[3] != 0.0)
                .map(|(c, _)| c[0].max(c[1]).max(c[2]))
                .collect();
            brightest.sort_by(f64::total_cmp);
            let rank = (0.99 * brightest.len() as f64).ceil() as usize;
            1.0 / brightest[rank.max(1) - 1]
        }
        None => 1.0,
    };
    assert!(
        (recorded - expected).abs() <= 1e-4 * expected,
        "{what}: exposure {recorded:e}, expected {expected:e}"
    );
    Scene {
        exposure: Some(lightbench::scene::Exposure::Scale(recorded as f32)),
        ..scene.clone()
    }
}
