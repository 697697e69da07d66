//! What a display shows of linear results: the 8-bit code, and how an image's
//! values are encoded.

use crate::scene::{Gamma, Scene};

/// The 8-bit code of an encoded value: round(clamp(v, 0, 1) · 255), as a UNORM
/// store does (NaN maps to 0).
pub fn quantize(v: f64) -> u8 {
    if v.is_nan() {
        return 0;
    }
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// How a PNG's 8-bit values are encoded, recorded in its sRGB or gAMA chunk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PngEncoding {
    Srgb,
    /// value = light^exponent (the lecture's gamma); PNG's gAMA is that exponent.
    Power(f32),
}

impl PngEncoding {
    /// The encoding of an image rendered with `gamma`. A linear (`none`) scene is
    /// rendered sRGB-encoded so the file displays correctly.
    pub fn for_gamma(gamma: &Gamma) -> PngEncoding {
        match gamma {
            Gamma::Power { exponent, .. } => PngEncoding::Power(*exponent),
            Gamma::Srgb | Gamma::None => PngEncoding::Srgb,
        }
    }
}

/// The scene as an image is rendered: a linear (`none`) scene is sRGB-encoded so
/// the file displays correctly; power and sRGB scenes keep their own encoding.
pub fn image_scene(scene: &Scene) -> (Scene, PngEncoding) {
    let mut s = scene.clone();
    if s.gamma == Gamma::None {
        s.gamma = Gamma::Srgb;
    }
    let encoding = PngEncoding::for_gamma(&s.gamma);
    (s, encoding)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantization_rounds_and_clamps() {
        assert_eq!(quantize(0.0), 0);
        assert_eq!(quantize(1.0), 255);
        assert_eq!(quantize(2.0), 255);
        assert_eq!(quantize(-1.0), 0);
        assert_eq!(quantize(0.5), 128); // 127.5 rounds away from zero
        assert_eq!(quantize(f64::NAN), 0);
    }
}
