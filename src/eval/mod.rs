//! Per-texel evaluation on any backend, and rendered images of the procedural view.

pub mod cpu;
pub mod cpu_simd;
pub mod display;
pub mod reference;

use crate::error::Result;
use crate::eval::display::quantize;
use crate::gpu::{Gpu, TexelImage, TexelOptions, TexelOutput};
use crate::input::gbuffer::GBuffer;
use crate::kernel::pack::PackedScene;
use crate::scene::Scene;

/// Which evaluator runs.
#[derive(Debug, Clone, Copy)]
pub enum Evaluator<'g> {
    Reference,
    Cpu,
    Gpu(&'g Gpu),
}

impl Evaluator<'_> {
    pub fn name(&self) -> &'static str {
        match self {
            Evaluator::Reference => "reference",
            Evaluator::Cpu => "cpu",
            Evaluator::Gpu(_) => "gpu",
        }
    }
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
    evaluator: Evaluator,
    scene: &Scene,
    gbuffer: &GBuffer,
    options: &TexelOptions,
) -> Result<Colors> {
    Ok(match evaluator {
        Evaluator::Reference => Colors::F64(reference::evaluate_texels(scene, gbuffer)),
        Evaluator::Cpu => Colors::F32(cpu::evaluate_texels(
            &PackedScene::new(scene),
            gbuffer,
            options.kernel,
        )),
        Evaluator::Gpu(gpu) => {
            let options = TexelOptions {
                output: TexelOutput::Rgba32Float,
                ..*options
            };
            let image = gpu.shade_texels(scene, gbuffer, &options)?;
            Colors::F32(image.rgb().expect("a float image"))
        }
    })
}

/// Every texel's 8-bit code: the GPU's `rgba8unorm` store, or [`quantize`] of the
/// CPU evaluators' values.
pub fn shade_texels_8bit(
    evaluator: Evaluator,
    scene: &Scene,
    gbuffer: &GBuffer,
    options: &TexelOptions,
) -> Result<Vec<[u8; 3]>> {
    if let Evaluator::Gpu(gpu) = evaluator {
        let options = TexelOptions {
            output: TexelOutput::Rgba8Unorm,
            ..*options
        };
        let TexelImage::Unorm(v) = gpu.shade_texels(scene, gbuffer, &options)? else {
            unreachable!("an rgba8unorm job returns 8-bit texels")
        };
        return Ok(v.iter().map(|c| [c[0], c[1], c[2]]).collect());
    }
    let colors = shade_texels(evaluator, scene, gbuffer, options)?.to_f64();
    Ok(colors.iter().map(|c| c.map(quantize)).collect())
}
