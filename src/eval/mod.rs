//! The evaluators behind one [`Backend`]: per vertex ([`Backend::evaluate`]) and
//! per texel ([`shade_texels`]), on the f64 reference, the f32 cpu mirror, the
//! SIMD cpu path or the gpu.

pub mod cpu;
pub mod cpu_simd;
pub mod display;
pub mod lanes;
pub mod reference;

use crate::error::Result;
use crate::eval::display::quantize;
use crate::gpu::{Gpu, NormalFormat, TexelImage, TexelOptions, TexelOutput};
use crate::input::gbuffer::GBuffer;
use crate::input::points::Points;
use crate::kernel::features::Variant;
use crate::kernel::pack::PackedScene;
use crate::scene::Scene;

/// The evaluators, one enum for every command and study.
#[derive(Debug, Clone, Copy)]
pub enum Backend<'g> {
    /// Scalar f64: the oracle.
    Reference,
    /// f32, rayon over points; mirrors the WGSL function for function.
    Cpu,
    /// Vector batches: 16 lanes where the CPU has AVX-512, else 8 (`wide::f32x8`);
    /// the specialized precise kernel only.
    CpuSimd,
    /// The WGSL kernels on a device.
    Gpu(&'g Gpu),
}

impl<'g> Backend<'g> {
    /// The device, for the gpu backend.
    pub fn gpu(&self) -> Option<&'g Gpu> {
        match self {
            Backend::Gpu(g) => Some(g),
            _ => None,
        }
    }

    /// The name the command line uses.
    pub fn name(&self) -> &'static str {
        match self {
            Backend::Reference => "reference",
            Backend::Cpu => "cpu",
            Backend::CpuSimd => "cpu-simd",
            Backend::Gpu(_) => "gpu",
        }
    }

    /// The name, with the adapter's for the gpu.
    pub fn describe(&self) -> String {
        match self {
            Backend::Gpu(g) => format!("gpu ({})", g.adapter_info().name),
            b => b.name().to_string(),
        }
    }

    /// Whether this backend runs `variant`: cpu-simd has the specialized precise
    /// kernel only, the reference has one form (the variant does not apply).
    pub fn runs(&self, variant: Variant) -> bool {
        !matches!(self, Backend::CpuSimd) || variant == Variant::default()
    }

    /// Per vertex: the colors of every point. cpu-simd ignores `variant` (see
    /// [`Backend::runs`]).
    pub fn evaluate(&self, scene: &Scene, points: &Points, variant: Variant) -> Result<Colors> {
        self.evaluate_packed(scene, &PackedScene::new(scene), points, variant)
    }

    /// As [`Backend::evaluate`], with `scene` already packed (`packed` must be
    /// `PackedScene::new(scene)`): for repeated calls (timed runs, streamed
    /// chunks), which then pack once.
    pub fn evaluate_packed(
        &self,
        scene: &Scene,
        packed: &PackedScene,
        points: &Points,
        variant: Variant,
    ) -> Result<Colors> {
        Ok(match self {
            Backend::Reference => Colors::F64(reference::evaluate(scene, points)),
            Backend::Cpu => Colors::F32(cpu::evaluate_packed(packed, points, variant)),
            Backend::CpuSimd => Colors::F32(cpu_simd::evaluate_packed(packed, points)),
            Backend::Gpu(gpu) => Colors::F32(gpu.evaluate_with(scene, points, variant)?),
        })
    }

    /// Per vertex as f32 (the reference's values rounded to f32).
    pub fn evaluate_f32(
        &self,
        scene: &Scene,
        points: &Points,
        variant: Variant,
    ) -> Result<Vec<[f32; 3]>> {
        Ok(self.evaluate(scene, points, variant)?.into_f32())
    }
}

/// Per vertex (one invocation per point) or per texel (a G-buffer read with
/// `textureLoad`, written to a storage texture).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Domain {
    Vertex,
    Texel,
}

/// Colors at the evaluator's own precision.
#[derive(Debug, Clone, PartialEq)]
pub enum Colors {
    F64(Vec<[f64; 3]>),
    F32(Vec<[f32; 3]>),
}

impl Colors {
    pub fn len(&self) -> usize {
        match self {
            Colors::F64(v) => v.len(),
            Colors::F32(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// As f32: the f32 backends' values as they are, the reference's rounded.
    pub fn into_f32(self) -> Vec<[f32; 3]> {
        match self {
            Colors::F32(v) => v,
            Colors::F64(v) => v.iter().map(|c| c.map(|x| x as f32)).collect(),
        }
    }

    /// Widened to f64 (exact).
    pub fn to_f64(&self) -> Vec<[f64; 3]> {
        match self {
            Colors::F64(v) => v.clone(),
            Colors::F32(v) => v.iter().map(|c| c.map(f64::from)).collect(),
        }
    }

    /// Keeps the first `n` colors.
    pub fn truncate(&mut self, n: usize) {
        match self {
            Colors::F64(v) => v.truncate(n),
            Colors::F32(v) => v.truncate(n),
        }
    }
}

/// Every texel's color (background black), unquantized.
pub fn shade_texels(
    backend: Backend,
    scene: &Scene,
    gbuffer: &GBuffer,
    options: &TexelOptions,
) -> Result<Colors> {
    // The CPU backends read the G-buffer as the GPU stores it: with
    // `rgba16float` normals, each normal rounded to f16.
    let stored;
    let gbuffer = match (backend, options.normals) {
        (Backend::Gpu(_), _) | (_, NormalFormat::Rgba32Float) => gbuffer,
        (_, NormalFormat::Rgba16Float) => {
            stored = GBuffer {
                normals: gbuffer
                    .normals
                    .iter()
                    .map(|n| n.map(|c| half::f16::from_f32(c).to_f32()))
                    .collect(),
                ..gbuffer.clone()
            };
            &stored
        }
    };
    Ok(match backend {
        Backend::Reference => Colors::F64(reference::evaluate_texels(scene, gbuffer)),
        Backend::Cpu => Colors::F32(cpu::evaluate_texels(
            &PackedScene::new(scene),
            gbuffer,
            Variant::new(options.kernel, options.numerics),
        )),
        Backend::CpuSimd => Colors::F32(simd_texels(scene, gbuffer)),
        Backend::Gpu(gpu) => {
            let options = TexelOptions {
                output: TexelOutput::Rgba32Float,
                ..*options
            };
            let image = gpu.shade_texels(scene, gbuffer, &options)?;
            Colors::F32(image.rgb().expect("a float image"))
        }
    })
}

/// cpu-simd per texel: the covered texels as points (G-buffers are in world
/// space, so without the model matrix), background black.
fn simd_texels(scene: &Scene, gbuffer: &GBuffer) -> Vec<[f32; 3]> {
    let world = Scene {
        model_matrix: None,
        ..scene.clone()
    };
    let (points, texels) = crate::cull::gbuffer_points(gbuffer);
    let lit = cpu_simd::evaluate_packed(&PackedScene::new(&world), &points);
    let mut out = vec![[0.0f32; 3]; gbuffer.positions.len()];
    for (&t, c) in texels.iter().zip(lit) {
        out[t as usize] = c;
    }
    out
}

/// Every texel's 8-bit code: the GPU's `rgba8unorm` store, or [`quantize`] of the
/// CPU evaluators' values.
pub fn shade_texels_8bit(
    backend: Backend,
    scene: &Scene,
    gbuffer: &GBuffer,
    options: &TexelOptions,
) -> Result<Vec<[u8; 3]>> {
    if let Backend::Gpu(gpu) = backend {
        let options = TexelOptions {
            output: TexelOutput::Rgba8Unorm,
            ..*options
        };
        let TexelImage::Unorm(v) = gpu.shade_texels(scene, gbuffer, &options)? else {
            unreachable!("an rgba8unorm job returns 8-bit texels")
        };
        return Ok(v.iter().map(|c| [c[0], c[1], c[2]]).collect());
    }
    let colors = shade_texels(backend, scene, gbuffer, options)?.to_f64();
    Ok(colors.iter().map(|c| c.map(quantize)).collect())
}
