//! The per-texel kernel: a scene and G-buffer resident on the device as textures.

use std::time::Duration;

use super::{scene_bindings, scene_entries, Gpu, KernelSpec, LightPass, PipelineKey};
use crate::error::{Error, Result};
use crate::input::gbuffer::GBuffer;
use crate::kernel::features::{Kernel, Numerics};
use crate::kernel::wgsl;
use crate::scene::Scene;

/// The storage texture the texel kernel writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TexelOutput {
    /// The kernel's f32 values, unquantized: for numerics.
    Rgba32Float,
    /// Clamped to [0, 1] and quantized to 8 bits by the store: for images.
    Rgba8Unorm,
}

impl TexelOutput {
    fn format(self) -> wgpu::TextureFormat {
        match self {
            TexelOutput::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
            TexelOutput::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
        }
    }

    pub(super) fn texel_bytes(self) -> u32 {
        match self {
            TexelOutput::Rgba32Float => 16,
            TexelOutput::Rgba8Unorm => 4,
        }
    }

    /// The module writing this output, spelling out the light loops of tier
    /// `tier` ([`wgsl::unroll_tier`]).
    pub(super) fn source(self, tier: usize) -> &'static str {
        wgsl::TEXEL_UNROLLED[tier][self.index()]
    }

    /// One pass of a split light loop, writing this output.
    pub(super) fn pass_source(self) -> &'static str {
        match self {
            TexelOutput::Rgba32Float => wgsl::TEXEL_PASS_RGBA32F,
            TexelOutput::Rgba8Unorm => wgsl::TEXEL_PASS_RGBA8,
        }
    }

    pub(super) fn index(self) -> usize {
        self as usize
    }
}

/// How the G-buffer's normals are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NormalFormat {
    Rgba32Float,
    /// Half the memory; its rounding (about 5e-4 relative) adds to the output error.
    Rgba16Float,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TexelOptions {
    pub output: TexelOutput,
    pub normals: NormalFormat,
    /// Workgroup side: the kernel runs side × side invocations per workgroup.
    pub workgroup: u32,
    /// Largest tile side (the device's `max_texture_dimension_2d` caps it too).
    pub max_tile: u32,
    pub kernel: Kernel,
    pub numerics: Numerics,
}

impl Default for TexelOptions {
    fn default() -> Self {
        TexelOptions {
            output: TexelOutput::Rgba32Float,
            normals: NormalFormat::Rgba32Float,
            workgroup: 8,
            max_tile: DEFAULT_MAX_TILE,
            kernel: Kernel::Specialized,
            numerics: Numerics::Precise,
        }
    }
}

/// 4096² texels is 256 MiB per rgba32float texture: it bounds device memory per
/// tile while keeping per-tile overhead negligible.
pub const DEFAULT_MAX_TILE: u32 = 4096;

/// A texel kernel's output, row-major.
#[derive(Debug, Clone, PartialEq)]
pub enum TexelImage {
    Float(Vec<[f32; 4]>),
    Unorm(Vec<[u8; 4]>),
}

impl TexelImage {
    /// The RGB channels of a float image (alpha is 1 for a surface, 0 for background).
    pub fn rgb(&self) -> Option<Vec<[f32; 3]>> {
        match self {
            TexelImage::Float(v) => Some(v.iter().map(|c| [c[0], c[1], c[2]]).collect()),
            TexelImage::Unorm(_) => None,
        }
    }
}

pub(super) fn bind_group_layout(
    device: &wgpu::Device,
    output: TexelOutput,
) -> wgpu::BindGroupLayout {
    layout_with(device, output, &[])
}

/// The texel kernel's layout plus a split loop's pass info (6) and carried
/// sums (7).
pub(super) fn pass_bind_group_layout(
    device: &wgpu::Device,
    output: TexelOutput,
) -> wgpu::BindGroupLayout {
    layout_with(
        device,
        output,
        &[
            super::layout_entry(6, wgpu::BufferBindingType::Uniform, 16),
            super::storage_entry(7, false, 32),
        ],
    )
}

fn layout_with(
    device: &wgpu::Device,
    output: TexelOutput,
    extra: &[wgpu::BindGroupLayoutEntry],
) -> wgpu::BindGroupLayout {
    let [params, lights, uniform_lights] = scene_entries();
    let mut entries = vec![
        params,
        lights,
        uniform_lights,
        super::texture_entry(2),
        super::texture_entry(3),
        wgpu::BindGroupLayoutEntry {
            binding: 4,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format: output.format(),
                view_dimension: wgpu::TextureViewDimension::D2,
            },
            count: None,
        },
    ];
    entries.extend_from_slice(extra);
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("lightbench texel"),
        entries: &entries,
    })
}

impl Gpu {
    fn check_workgroup(&self, side: u32) -> Result<()> {
        let max = self.device.limits().max_compute_invocations_per_workgroup;
        if side == 0 || side > 16 || side * side > max {
            return Err(Error::input(
                "texel options",
                "workgroup",
                format!("{side} is not a valid workgroup side (1 to 16, side² <= {max})"),
            ));
        }
        Ok(())
    }

    /// The tile side used for `options`.
    pub fn tile_side(&self, options: &TexelOptions) -> u32 {
        self.device
            .limits()
            .max_texture_dimension_2d
            .min(options.max_tile)
            .max(1)
    }

    /// Evaluates every texel: upload, one dispatch, read back.
    pub fn shade_texels(
        &self,
        scene: &Scene,
        gbuffer: &GBuffer,
        options: &TexelOptions,
    ) -> Result<TexelImage> {
        let job = self.upload_texels(scene, gbuffer, options)?;
        job.dispatch()?;
        job.read()
    }

    /// Uploads a scene and G-buffer (split into tiles), ready to dispatch.
    /// Where the device stops loops before the scene's last light, the light
    /// loop is split into passes over windows of the packed lights, as per
    /// vertex ([`TexelJob::passes`]).
    pub fn upload_texels<'g>(
        &'g self,
        scene: &Scene,
        gbuffer: &GBuffer,
        options: &TexelOptions,
    ) -> Result<TexelJob<'g>> {
        self.check_workgroup(options.workgroup)?;
        let what = format!("uploading a {}x{} G-buffer", gbuffer.width, gbuffer.height);
        self.scoped(&what, || {
            let windows = self.light_windows(scene)?;
            let split = windows.len() > 1;
            let side = self.tile_side(options);
            let mut tiles = Vec::new();
            for y0 in (0..gbuffer.height).step_by(side as usize) {
                for x0 in (0..gbuffer.width).step_by(side as usize) {
                    let w = side.min(gbuffer.width - x0);
                    let h = side.min(gbuffer.height - y0);
                    tiles.push(self.upload_tile(
                        &gbuffer.tile(x0, y0, w, h),
                        (x0, y0),
                        options,
                        split,
                    ));
                }
            }
            let (passes, compile) = self.light_passes(&windows, |window, info| {
                self.texel_pass(window, options, &tiles, info)
            })?;
            let staging_bytes = tiles
                .iter()
                .map(|t| u64::from(padded_row(t.w, options.output)) * u64::from(t.h))
                .max()
                .unwrap_or(0)
                .max(256);
            let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("texel readback"),
                size: staging_bytes,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            Ok(TexelJob {
                gpu: self,
                passes,
                compile,
                tiles,
                staging,
                width: gbuffer.width,
                height: gbuffer.height,
                output: options.output,
            })
        })
    }

    /// One pass: `scene` (all the lights, or a window of them) uploaded, its
    /// pipeline, and a bind group per tile. `info`: a split loop's pass info,
    /// `None` for the one-pass kernel.
    fn texel_pass(
        &self,
        scene: &Scene,
        options: &TexelOptions,
        tiles: &[Tile],
        info: Option<[u32; 4]>,
    ) -> Result<(LightPass, Option<Duration>)> {
        let scene_buffers = self.upload_scene(scene)?;
        let spec = KernelSpec::of(options.kernel, &scene_buffers.features);
        let (output, side, numerics) = (options.output, options.workgroup, options.numerics);
        let (key, layout) = match info {
            None => (
                PipelineKey::Texel(
                    output,
                    side,
                    spec,
                    numerics,
                    wgsl::unroll_tier(
                        spec.features(),
                        1,
                        texels(tiles),
                        self.spell_out_min_items(),
                    ),
                ),
                &self.texel_layouts[output.index()],
            ),
            Some(_) => (
                PipelineKey::TexelPass(output, side, spec, numerics),
                &self.texel_pass_layouts[output.index()],
            ),
        };
        let (pipeline, compile) = self.pipeline(key)?;
        let info = super::pass_info_buffer(self, info);
        let bind_groups = tiles
            .iter()
            .map(|tile| {
                let view =
                    |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
                let (pv, nv, ov) = (
                    view(&tile.inputs[0]),
                    view(&tile.inputs[1]),
                    view(&tile.output),
                );
                let [b0, b1, b5] = scene_bindings(&scene_buffers);
                let entries = vec![
                    b0,
                    b1,
                    b5,
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(&pv),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::TextureView(&nv),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: wgpu::BindingResource::TextureView(&ov),
                    },
                ];
                self.pass_bind_group("lightbench texel", layout, entries, &info, &tile.carry)
            })
            .collect();
        Ok((
            LightPass::new(pipeline, bind_groups, scene_buffers, info),
            compile,
        ))
    }

    /// A tile's G-buffer textures, its output and, for a split loop, its
    /// carried sums.
    fn upload_tile(
        &self,
        tile: &GBuffer,
        origin: (u32, u32),
        options: &TexelOptions,
        split: bool,
    ) -> Tile {
        let size = wgpu::Extent3d {
            width: tile.width,
            height: tile.height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, usage| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let input = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST;
        let write = |texture: &wgpu::Texture, bytes: &[u8], texel_bytes: u32| {
            self.queue.write_texture(
                texture.as_image_copy(),
                bytes,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(tile.width * texel_bytes),
                    rows_per_image: Some(tile.height),
                },
                size,
            );
        };
        let positions = texture("gbuffer position", wgpu::TextureFormat::Rgba32Float, input);
        write(&positions, bytemuck::cast_slice(&tile.positions), 16);
        let normals = match options.normals {
            NormalFormat::Rgba32Float => {
                let t = texture("gbuffer normal", wgpu::TextureFormat::Rgba32Float, input);
                write(&t, bytemuck::cast_slice(&tile.normals), 16);
                t
            }
            NormalFormat::Rgba16Float => {
                let t = texture("gbuffer normal", wgpu::TextureFormat::Rgba16Float, input);
                let halves: Vec<u16> = tile
                    .normals
                    .iter()
                    .flatten()
                    .map(|&c| half::f16::from_f32(c).to_bits())
                    .collect();
                write(&t, bytemuck::cast_slice(&halves), 8);
                t
            }
        };
        let output = texture(
            "texel output",
            options.output.format(),
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
        );
        let carry = split.then(|| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("carried sums"),
                size: u64::from(tile.width) * u64::from(tile.height) * 32,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        });
        let wg = options.workgroup;
        Tile {
            x0: origin.0,
            y0: origin.1,
            w: tile.width,
            h: tile.height,
            inputs: [positions, normals],
            output,
            carry,
            groups: (tile.width.div_ceil(wg), tile.height.div_ceil(wg)),
        }
    }
}

/// Bytes per row of a readback copy: a multiple of 256, as wgpu requires.
fn padded_row(width: u32, output: TexelOutput) -> u32 {
    (width * output.texel_bytes()).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
}

/// The texels of every tile.
fn texels(tiles: &[Tile]) -> usize {
    tiles.iter().map(|t| t.w as usize * t.h as usize).sum()
}

struct Tile {
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
    inputs: [wgpu::Texture; 2],
    output: wgpu::Texture,
    /// A split loop's running sums, two vec4 per texel.
    carry: Option<wgpu::Buffer>,
    groups: (u32, u32),
}

/// A scene and G-buffer resident on the device.
pub struct TexelJob<'g> {
    gpu: &'g Gpu,
    passes: Vec<LightPass>,
    compile: Option<Duration>,
    tiles: Vec<Tile>,
    staging: wgpu::Buffer,
    width: u32,
    height: u32,
    output: TexelOutput,
}

impl TexelJob<'_> {
    /// The time building this job's pipeline took, if this upload built it.
    pub fn compile_time(&self) -> Option<Duration> {
        self.compile
    }

    /// Number of tiles the image was split into.
    pub fn tiles(&self) -> usize {
        self.tiles.len()
    }

    /// Passes the light loop is split into: 1 unless the device stops loops
    /// before the scene's last light.
    pub fn passes(&self) -> usize {
        self.passes.len()
    }

    /// A pass's bind group and grid per tile.
    fn dispatches<'a>(
        &'a self,
        pass: &'a LightPass,
    ) -> impl Iterator<Item = (&'a wgpu::BindGroup, (u32, u32))> {
        pass.bind_groups
            .iter()
            .zip(&self.tiles)
            .map(|(b, tile)| (b, tile.groups))
    }

    /// Runs the kernel over every tile (every pass, in light order) and waits;
    /// returns submit → completion time.
    pub fn dispatch(&self) -> Result<Duration> {
        Ok(self.dispatch_passes(false)?.wall)
    }

    /// As [`TexelJob::dispatch`], also with the device's own pass time where it has
    /// timestamp queries.
    pub fn dispatch_timed(&self) -> Result<super::PassTime> {
        self.dispatch_passes(true)
    }

    fn dispatch_passes(&self, timed: bool) -> Result<super::PassTime> {
        let passes = self
            .passes
            .iter()
            .map(|p| (&p.pipeline, self.dispatches(p)));
        self.gpu.run_passes("shade_texels", passes, timed)
    }

    /// Reads the image of the last dispatch back, row-major over the whole image.
    pub fn read(&self) -> Result<TexelImage> {
        let gpu = self.gpu;
        let n = self.width as usize * self.height as usize;
        let mut image = match self.output {
            TexelOutput::Rgba32Float => TexelImage::Float(vec![[0.0; 4]; n]),
            TexelOutput::Rgba8Unorm => TexelImage::Unorm(vec![[0; 4]; n]),
        };
        let texel_bytes = self.output.texel_bytes() as usize;
        for tile in &self.tiles {
            let row = padded_row(tile.w, self.output);
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            encoder.copy_texture_to_buffer(
                tile.output.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: &self.staging,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(row),
                        rows_per_image: Some(tile.h),
                    },
                },
                tile.output.size(),
            );
            gpu.submit_and_wait("texel readback copy", encoder.finish())?;
            let bytes = u64::from(row) * u64::from(tile.h);
            gpu.read_mapped(&self.staging, bytes, |data| {
                for y in 0..tile.h as usize {
                    let src = &data[y * row as usize..][..tile.w as usize * texel_bytes];
                    let dst = (tile.y0 as usize + y) * self.width as usize + tile.x0 as usize;
                    // Cast the (aligned) destination, not the mapped source.
                    let w = tile.w as usize;
                    match &mut image {
                        TexelImage::Float(v) => {
                            bytemuck::cast_slice_mut(&mut v[dst..dst + w]).copy_from_slice(src)
                        }
                        TexelImage::Unorm(v) => {
                            bytemuck::cast_slice_mut(&mut v[dst..dst + w]).copy_from_slice(src)
                        }
                    }
                }
            })?;
        }
        gpu.check_fault()?;
        Ok(image)
    }
}
