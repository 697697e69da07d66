//! Images: 8-bit quantization, PNG files, and error heatmaps with a legend.

use std::path::Path;

use crate::error::{Error, Result};
use crate::eval::display::PngEncoding;
use crate::report::files::write_atomically;

/// Writes an 8-bit RGB PNG, atomically (a temporary file renamed into place).
pub fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[[u8; 3]],
    encoding: PngEncoding,
) -> Result<()> {
    write_png_with_text(path, (width, height), rgb, encoding, &[])
}

/// As [`write_png`], with `(keyword, text)` pairs in tEXt chunks (Latin-1
/// keywords of 1–79 characters, as PNG requires).
pub fn write_png_with_text(
    path: &Path,
    (width, height): (u32, u32),
    rgb: &[[u8; 3]],
    encoding: PngEncoding,
    text: &[(&str, String)],
) -> Result<()> {
    assert_eq!(rgb.len(), width as usize * height as usize, "image size");
    write_atomically(path, |w| {
        let mut encoder = png::Encoder::new(w, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        match encoding {
            PngEncoding::Srgb => encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual),
            PngEncoding::Power(g) => encoder.set_source_gamma(png::ScaledFloat::new(g)),
        }
        for (keyword, value) in text {
            encoder
                .add_text_chunk(keyword.to_string(), value.clone())
                .map_err(std::io::Error::other)?;
        }
        let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(bytemuck::cast_slice(rgb))
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
}

/// Reads an 8-bit RGB or RGBA PNG back as (width, height, RGB).
pub fn read_png(path: &Path) -> Result<(u32, u32, Vec<[u8; 3]>)> {
    let label = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| Error::io(&label, e))?;
    let bad = |e: png::DecodingError| Error::input(&label, "", format!("not a readable PNG: {e}"));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(bad)?;
    let mut buf = vec![0; reader.output_buffer_size().unwrap_or(0)];
    let info = reader.next_frame(&mut buf).map_err(bad)?;
    let channels = match (info.color_type, info.bit_depth) {
        (png::ColorType::Rgb, png::BitDepth::Eight) => 3,
        (png::ColorType::Rgba, png::BitDepth::Eight) => 4,
        other => {
            return Err(Error::input(
                &label,
                "",
                format!("unsupported PNG layout {other:?} (expected 8-bit RGB or RGBA)"),
            ))
        }
    };
    let rgb = buf[..info.buffer_size()]
        .chunks_exact(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    Ok((info.width, info.height, rgb))
}

/// Per-texel error of one evaluator against the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorMap {
    pub width: u32,
    pub height: u32,
    /// max over channels of |value − reference|; `None` for background texels.
    pub errors: Vec<Option<f64>>,
}

/// Colors of the heatmap: background, exact zero, and the log scale (inferno-like,
/// dark purple for the smallest error to pale yellow for the largest).
const BACKGROUND: [u8; 3] = [48, 48, 48];
const ZERO: [u8; 3] = [0, 0, 0];
const RAMP: [[u8; 3]; 7] = [
    [40, 11, 84],
    [101, 21, 110],
    [159, 42, 99],
    [212, 72, 66],
    [245, 125, 21],
    [250, 193, 39],
    [252, 255, 164],
];
/// The scale spans at most this many decades below the largest error.
const DECADES: f64 = 8.0;
const LEGEND_HEIGHT: u32 = 36;

impl ErrorMap {
    /// `covered[i]` says whether texel i is a surface (others are background).
    pub fn new(
        width: u32,
        height: u32,
        reference: &[[f64; 3]],
        values: &[[f64; 3]],
        covered: impl Iterator<Item = bool>,
    ) -> ErrorMap {
        let errors = reference
            .iter()
            .zip(values)
            .zip(covered)
            .map(|((r, v), hit)| {
                hit.then(|| {
                    (0..3)
                        .map(|c| {
                            let e = (v[c] - r[c]).abs();
                            if e.is_nan() {
                                f64::INFINITY
                            } else {
                                e
                            }
                        })
                        .fold(0.0, f64::max)
                })
            })
            .collect();
        ErrorMap {
            width,
            height,
            errors,
        }
    }

    /// The largest error (0 when all are zero or there is no surface).
    pub fn max(&self) -> f64 {
        self.errors.iter().flatten().copied().fold(0.0, f64::max)
    }

    /// The smallest error over surface texels (`None` without any).
    pub fn min(&self) -> Option<f64> {
        self.errors.iter().flatten().copied().reduce(f64::min)
    }

    /// The log scale's range over finite errors: [the smallest non-zero error, or
    /// max / 10^8 if that is larger, max]; `None` when every finite error is 0.
    pub fn scale(&self) -> Option<(f64, f64)> {
        let finite = || {
            self.errors
                .iter()
                .flatten()
                .copied()
                .filter(|e| e.is_finite())
        };
        let hi = finite().fold(0.0, f64::max);
        if hi == 0.0 {
            return None;
        }
        let smallest = finite().filter(|&e| e > 0.0).fold(hi, f64::min);
        Some((smallest.max(hi / 10f64.powf(DECADES)), hi))
    }

    fn color(e: f64, scale: Option<(f64, f64)>) -> [u8; 3] {
        // A NaN or infinite value is the worst error whatever the scale.
        if e.is_infinite() {
            return RAMP[RAMP.len() - 1];
        }
        match scale {
            Some((lo, hi)) if e > 0.0 => {
                let t = if hi > lo {
                    (e.log10() - lo.log10()) / (hi.log10() - lo.log10())
                } else {
                    1.0
                };
                ramp(t)
            }
            _ => ZERO,
        }
    }

    /// The heatmap with a legend strip below it: `width` × (`height` + 36) pixels.
    pub fn to_rgb(&self) -> (u32, u32, Vec<[u8; 3]>) {
        let scale = self.scale();
        let mut rgb: Vec<[u8; 3]> = self
            .errors
            .iter()
            .map(|e| match e {
                None => BACKGROUND,
                Some(e) => ErrorMap::color(*e, scale),
            })
            .collect();
        let total_height = self.height + LEGEND_HEIGHT;
        rgb.resize(self.width as usize * total_height as usize, [16, 16, 16]);
        let mut canvas = Canvas {
            width: self.width,
            height: total_height,
            rgb: &mut rgb,
        };
        let top = self.height;
        match scale {
            None => canvas.text(4, top + 14, "all errors are 0"),
            Some((lo, hi)) => {
                let (x0, x1) = (4, self.width.saturating_sub(4).max(5));
                for x in x0..x1 {
                    let t = f64::from(x - x0) / f64::from((x1 - x0 - 1).max(1));
                    for y in top + 4..top + 16 {
                        canvas.set(x, y, ramp(t));
                    }
                }
                let lo_label = format!("{lo:.1e}");
                let hi_label = format!("{hi:.1e}");
                canvas.text(x0, top + 22, &lo_label);
                let right = x1.saturating_sub(8 * hi_label.len() as u32);
                canvas.text(right, top + 22, &hi_label);
                let mid = "|err| log";
                let mid_x = (self.width / 2).saturating_sub(4 * mid.len() as u32);
                if mid_x > x0 + 8 * lo_label.len() as u32 + 8
                    && mid_x + 8 * mid.len() as u32 + 8 < right
                {
                    canvas.text(mid_x, top + 22, mid);
                }
            }
        }
        (self.width, total_height, rgb)
    }
}

fn ramp(t: f64) -> [u8; 3] {
    let x = t.clamp(0.0, 1.0) * (RAMP.len() - 1) as f64;
    let i = (x.floor() as usize).min(RAMP.len() - 2);
    let f = x - i as f64;
    let (a, b) = (RAMP[i], RAMP[i + 1]);
    [0, 1, 2].map(|c| (f64::from(a[c]) * (1.0 - f) + f64::from(b[c]) * f).round() as u8)
}

struct Canvas<'a> {
    width: u32,
    height: u32,
    rgb: &'a mut [[u8; 3]],
}

impl Canvas<'_> {
    fn set(&mut self, x: u32, y: u32, c: [u8; 3]) {
        if x < self.width && y < self.height {
            self.rgb[(y * self.width + x) as usize] = c;
        }
    }

    /// ASCII text in an 8×8 bitmap font, clipped to the canvas.
    fn text(&mut self, x: u32, y: u32, s: &str) {
        for (k, ch) in s.chars().enumerate() {
            let glyph = font8x8::legacy::BASIC_LEGACY[(ch as usize).min(127)];
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits >> col & 1 == 1 {
                        self.set(x + 8 * k as u32 + col, y + row as u32, [235, 235, 235]);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_map_scale_and_colors() {
        let r = [[0.5; 3], [0.5; 3], [0.5; 3], [0.0; 3]];
        let v = [[0.5; 3], [0.5001, 0.5, 0.5], [0.51, 0.5, 0.5], [9.0; 3]];
        let map = ErrorMap::new(4, 1, &r, &v, [true, true, true, false].into_iter());
        assert_eq!(map.errors[0], Some(0.0));
        assert_eq!(map.errors[3], None);
        let (lo, hi) = map.scale().unwrap();
        assert!(
            (hi - 0.01).abs() < 1e-6 && (lo - 1e-4).abs() < 1e-6,
            "{lo} {hi}"
        );
        let (w, h, rgb) = map.to_rgb();
        assert_eq!((w, h), (4, 1 + LEGEND_HEIGHT));
        assert_eq!(rgb[0], ZERO);
        assert_eq!(rgb[1], RAMP[0]);
        assert_eq!(rgb[2], RAMP[6]);
        assert_eq!(rgb[3], BACKGROUND);
    }

    #[test]
    fn all_zero_error_map_has_no_scale() {
        let r = [[0.25; 3]; 4];
        let v = [[0.25; 3]; 4];
        let map = ErrorMap::new(2, 2, &r, &v, [true; 4].into_iter());
        assert_eq!(map.scale(), None);
        assert_eq!(map.max(), 0.0);
        let (_, _, rgb) = map.to_rgb();
        assert!(rgb[..4].iter().all(|c| *c == ZERO));
    }
}
