//! Pictures: a G-buffer (the analytic view, or a mesh rasterized on the GPU) lit
//! per texel by one backend, with the exposure chosen as the engines would, as
//! 8-bit codes. The caller writes them (`report::image`).

use glam::DVec3;

use crate::error::{Error, Result};
use crate::eval::display::{image_scene, PngEncoding};
use crate::eval::{shade_texels, shade_texels_8bit, Backend};
use crate::gpu::TexelOptions;
use crate::input::gbuffer::GBuffer;
use crate::input::mesh::Mesh;
use crate::input::view::{mesh_view, View, ViewSource};
use crate::scene::{Exposure, Gamma, Preset, Scene};

/// The share of covered texels whose brightest channel auto exposure maps to at
/// most 1.
pub const AUTO_EXPOSURE_PERCENTILE: f64 = 0.99;

/// The exposure a picture was lit with, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExposureChoice {
    /// The scene's `exposure` field.
    Scene(Exposure),
    /// No `exposure` under a non-photometric preset: a scale of 1.
    Unit,
    /// No `exposure` under a photometric preset: the scale that maps the
    /// [`AUTO_EXPOSURE_PERCENTILE`] of covered texels' brightest linear channel
    /// to 1. Engines meter luminance and then tone-map; lightbench clamps each
    /// channel at 1 with no tone curve, so it meters the channel that clips first:
    /// at most 1% of covered texels then saturate.
    Auto { scale: f32, brightest: f64 },
    /// Auto exposure found no lit texel (all black, or nothing covered): scale 1.
    AutoUnlit,
}

impl ExposureChoice {
    pub fn scale(&self) -> f32 {
        match *self {
            ExposureChoice::Scene(e) => e.scale(),
            ExposureChoice::Auto { scale, .. } => scale,
            ExposureChoice::Unit | ExposureChoice::AutoUnlit => 1.0,
        }
    }

    /// One line for the terminal, the PNG's text chunk and the reports.
    pub fn describe(&self) -> String {
        match *self {
            ExposureChoice::Scene(Exposure::Ev100(ev)) => {
                format!("EV100 {ev} (scale {:e}), from the scene", self.scale())
            }
            ExposureChoice::Scene(Exposure::Scale(s)) => format!("scale {s:e}, from the scene"),
            ExposureChoice::Unit => "scale 1 (no exposure in the scene)".into(),
            ExposureChoice::Auto { scale, brightest } => format!(
                "scale {scale:e}, automatic: the {}th percentile of covered texels' brightest channel, {brightest:.4e}, maps to 1",
                AUTO_EXPOSURE_PERCENTILE * 100.0
            ),
            ExposureChoice::AutoUnlit => {
                "scale 1 (automatic, but no covered texel is lit)".into()
            }
        }
    }
}

/// The nearest-rank `p` quantile (0 < p ≤ 1) of the finite values, or `None`
/// without one.
pub fn quantile(mut values: Vec<f64>, p: f64) -> Option<f64> {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let rank = ((p * values.len() as f64).ceil() as usize).clamp(1, values.len());
    Some(values[rank - 1])
}

/// The exposure `scene` is lit with on `gbuffer`: the scene's own; else, under
/// a photometric preset, the automatic one from `backend`'s linear, unexposed
/// values; else 1.
pub fn choose_exposure(
    backend: Backend,
    scene: &Scene,
    gbuffer: &GBuffer,
    options: &TexelOptions,
) -> Result<ExposureChoice> {
    if let Some(e) = scene.exposure {
        return Ok(ExposureChoice::Scene(e));
    }
    if !scene.preset.photometric() {
        return Ok(ExposureChoice::Unit);
    }
    let linear = Scene {
        gamma: Gamma::None,
        exposure: None,
        ..scene.clone()
    };
    let values = shade_texels(backend, &linear, gbuffer, options)?.to_f64();
    let brightest: Vec<f64> = values
        .iter()
        .zip(&gbuffer.positions)
        .filter(|(_, p)| p[3] != 0.0)
        .map(|(c, _)| c[0].max(c[1]).max(c[2]))
        .collect();
    Ok(match quantile(brightest, AUTO_EXPOSURE_PERCENTILE) {
        Some(l) if l > 0.0 && ((1.0 / l) as f32).is_normal() => ExposureChoice::Auto {
            scale: (1.0 / l) as f32,
            brightest: l,
        },
        _ => ExposureChoice::AutoUnlit,
    })
}

/// A lit picture and what it was lit with.
#[derive(Debug, Clone)]
pub struct Picture {
    /// The scene as lit: displayable transfer (see [`image_scene`]), the chosen
    /// exposure, and for a framed mesh the default camera.
    pub scene: Scene,
    pub gbuffer: GBuffer,
    pub encoding: PngEncoding,
    pub exposure: ExposureChoice,
    /// 8-bit codes, row-major.
    pub rgb: Vec<[u8; 3]>,
}

impl Picture {
    /// The PNG tEXt chunks that say how the picture was made.
    pub fn text_chunks(&self) -> Vec<(&'static str, String)> {
        text_chunks(&self.exposure, self.scene.preset)
    }
}

/// The PNG tEXt chunks of a picture lit with `exposure` under `preset`.
pub fn text_chunks(exposure: &ExposureChoice, preset: Preset) -> Vec<(&'static str, String)> {
    vec![
        (
            "Software",
            format!("lightbench {}", env!("CARGO_PKG_VERSION")),
        ),
        ("lightbench:exposure", exposure.describe()),
        (
            "lightbench:exposure-scale",
            format!("{:e}", exposure.scale()),
        ),
        ("lightbench:preset", preset.name().into()),
    ]
}

/// Lights `gbuffer` with `scene` on `backend`, exposure chosen by
/// [`choose_exposure`].
pub fn light_picture(
    backend: Backend,
    scene: &Scene,
    gbuffer: GBuffer,
    options: &TexelOptions,
) -> Result<Picture> {
    let exposure = choose_exposure(backend, scene, &gbuffer, options)?;
    let (mut shown, encoding) = image_scene(scene);
    if let ExposureChoice::Auto { scale, .. } = exposure {
        shown.exposure = Some(Exposure::Scale(scale));
    }
    let rgb = shade_texels_8bit(backend, &shown, &gbuffer, options)?;
    Ok(Picture {
        scene: shown,
        gbuffer,
        encoding,
        exposure,
        rgb,
    })
}

/// A mesh's G-buffer, rasterized on `backend`'s GPU (or `gpu` for the CPU
/// backends: every evaluator lights the same texels), and the scene to light it
/// with: a framed view moves the scene's camera (the viewer of specular terms)
/// to the default eye. `world` is the mesh in world space; `what` names the
/// inputs in errors.
pub fn mesh_gbuffer(
    gpu: &crate::gpu::Gpu,
    scene: &Scene,
    world: &Mesh,
    source: ViewSource,
    size: (u32, u32),
    options: &TexelOptions,
    what: &str,
) -> Result<(Scene, GBuffer, View)> {
    let bounds = world
        .triangle_bounds()
        .ok_or_else(|| Error::input(what, "", "the mesh has no triangles to draw a picture of"))?;
    let view = mesh_view(scene, source, bounds, size, what)?;
    let mut lit = scene.clone();
    if source == ViewSource::Framed {
        let f = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
        lit.camera = f(view.eye);
        lit.look_at = Some(f(view.eye + view.forward));
    }
    let gbuffer = gpu.rasterize(world, &view, size, options)?;
    Ok((lit, gbuffer, view))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quantile_is_nearest_rank_over_finite_values() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(v.clone(), 0.99), Some(99.0));
        assert_eq!(quantile(v, 1.0), Some(100.0));
        assert_eq!(quantile(vec![f64::NAN, 2.0], 0.5), Some(2.0));
        assert_eq!(quantile(vec![f64::NAN], 0.5), None);
    }
}
