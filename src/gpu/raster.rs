//! The G-buffer pass: a world-space mesh rasterized from a [`View`] into world
//! position and normal targets, tile by tile, and read back as a [`GBuffer`] that
//! every evaluator then lights (the GPU's texel kernels, and the CPU backends from
//! the very same texels).

use super::{whole, Gpu};
use crate::error::{Error, GpuFault, Result};
use crate::input::gbuffer::GBuffer;
use crate::input::mesh::Mesh;
use crate::input::view::View;
use crate::kernel::layout::RasterParams;
use crate::kernel::wgsl;

use super::texel::{NormalFormat, TexelOptions};

const POSITION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

fn normal_format(normals: NormalFormat) -> wgpu::TextureFormat {
    match normals {
        NormalFormat::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
        NormalFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
    }
}

/// A render pipeline's fixed state: vertex buffers as (stride, location), each
/// attribute a `float32x4`; colour target formats; the depth format.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RenderState {
    pub vertex_buffers: Vec<(u32, u32)>,
    pub targets: Vec<&'static str>,
    pub depth: &'static str,
}

/// The G-buffer pass's vertex buffers (stride, location; each a `float32x4`),
/// colour targets and depth format, in WebGPU's names, for a listing of the
/// pipeline (`gpu::plan`); `raster_pipeline` builds them.
pub(super) fn planned_state(normals: NormalFormat) -> RenderState {
    let name = |f: wgpu::TextureFormat| match f {
        wgpu::TextureFormat::Rgba32Float => "rgba32float",
        wgpu::TextureFormat::Rgba16Float => "rgba16float",
        wgpu::TextureFormat::Depth32Float => "depth32float",
        _ => "unlisted",
    };
    RenderState {
        vertex_buffers: vec![(16, 0), (16, 1)],
        targets: vec![name(POSITION_FORMAT), name(normal_format(normals))],
        depth: name(DEPTH_FORMAT),
    }
}

fn normal_bytes(normals: NormalFormat) -> u32 {
    match normals {
        NormalFormat::Rgba32Float => 16,
        NormalFormat::Rgba16Float => 8,
    }
}

/// The render pipeline for one normal format, built on first use and kept.
pub(super) struct RasterPipeline {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

fn vertex_layout(location: u32) -> [wgpu::VertexAttribute; 1] {
    [wgpu::VertexAttribute {
        format: wgpu::VertexFormat::Float32x4,
        offset: 0,
        shader_location: location,
    }]
}

fn build(device: &wgpu::Device, normals: NormalFormat) -> RasterPipeline {
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("lightbench gbuffer"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: std::num::NonZeroU64::new(
                    std::mem::size_of::<RasterParams>() as u64
                ),
            },
            count: None,
        }],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("lightbench gbuffer"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("gbuffer.wgsl"),
        source: wgpu::ShaderSource::Wgsl(wgsl::GBUFFER.into()),
    });
    let (position_attr, normal_attr) = (vertex_layout(0), vertex_layout(1));
    let buffer = |attributes| wgpu::VertexBufferLayout {
        array_stride: 16,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes,
    };
    let target = |format| {
        Some(wgpu::ColorTargetState {
            format,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        })
    };
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("gbuffer.wgsl"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some(wgsl::GBUFFER_VERTEX_ENTRY),
            compilation_options: Default::default(),
            buffers: &[Some(buffer(&position_attr)), Some(buffer(&normal_attr))],
        },
        // Both faces: a mesh's winding is not trusted, and an open mesh shows its
        // inside; the normal is the interpolated vertex normal either way.
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some(wgsl::GBUFFER_FRAGMENT_ENTRY),
            compilation_options: Default::default(),
            targets: &[target(POSITION_FORMAT), target(normal_format(normals))],
        }),
        multiview_mask: None,
        cache: None,
    });
    RasterPipeline { pipeline, layout }
}

/// One tile's targets and the buffer they are read back through.
struct TileTargets {
    position: wgpu::Texture,
    normal: wgpu::Texture,
    depth: wgpu::Texture,
    w: u32,
    h: u32,
}

impl Gpu {
    /// Rasterizes `mesh` (world space) from `view` into a `width` × `height`
    /// G-buffer: nearest surface per texel centre, background w = 0. Normals are
    /// stored as `options.normals` says, and read back as stored (f16-rounded
    /// for `Rgba16Float`). Tiles are at most `options.max_tile` and the device's
    /// largest 2D texture a side, as the texel kernels' are.
    pub fn rasterize(
        &self,
        mesh: &Mesh,
        view: &View,
        (width, height): (u32, u32),
        options: &TexelOptions,
    ) -> Result<GBuffer> {
        let normals = options.normals;
        if mesh.triangles.is_empty() {
            return Err(Error::gpu(
                GpuFault::Validation,
                "the mesh has no triangles to rasterize",
            ));
        }
        let what = format!("rasterizing a {width}x{height} G-buffer");
        self.scoped(&what, || {
            let pipeline = self.raster_pipeline(normals);
            let (positions, normals_buf, indices) = self.upload_mesh(mesh);
            let side = self.tile_side(options);
            let mut g = GBuffer::background(width, height);
            for y0 in (0..height).step_by(side as usize) {
                for x0 in (0..width).step_by(side as usize) {
                    let tile = [x0, y0, side.min(width - x0), side.min(height - y0)];
                    let params = RasterParams {
                        clip_from_world: view
                            .clip_from_world(width, height, tile)
                            .as_mat4()
                            .to_cols_array_2d(),
                    };
                    let targets = self.tile_targets(tile[2], tile[3], normals);
                    self.draw_tile(
                        &pipeline,
                        &params,
                        &targets,
                        [&positions, &normals_buf, &indices],
                        mesh,
                    )?;
                    self.read_tile(&targets, [x0, y0], normals, &mut g)?;
                }
            }
            Ok(g)
        })
    }

    fn raster_pipeline(&self, normals: NormalFormat) -> std::sync::Arc<RasterPipeline> {
        let mut cache = self.raster.lock().unwrap_or_else(|p| p.into_inner());
        cache
            .entry(normals)
            .or_insert_with(|| std::sync::Arc::new(build(&self.device, normals)))
            .clone()
    }

    fn upload_mesh(&self, mesh: &Mesh) -> (wgpu::Buffer, wgpu::Buffer, wgpu::Buffer) {
        let vertex = wgpu::BufferUsages::VERTEX;
        (
            self.filled_buffer(
                "mesh positions",
                bytemuck::cast_slice(&mesh.points.positions),
                vertex,
            ),
            self.filled_buffer(
                "mesh normals",
                bytemuck::cast_slice(&mesh.points.normals),
                vertex,
            ),
            self.filled_buffer(
                "mesh indices",
                bytemuck::cast_slice(&mesh.triangles),
                wgpu::BufferUsages::INDEX,
            ),
        )
    }

    fn tile_targets(&self, w: u32, h: u32, normals: NormalFormat) -> TileTargets {
        let texture = |label, format| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        };
        TileTargets {
            position: texture("gbuffer position target", POSITION_FORMAT),
            normal: texture("gbuffer normal target", normal_format(normals)),
            depth: texture("gbuffer depth", DEPTH_FORMAT),
            w,
            h,
        }
    }

    fn draw_tile(
        &self,
        pipeline: &RasterPipeline,
        params: &RasterParams,
        targets: &TileTargets,
        [positions, normals, indices]: [&wgpu::Buffer; 3],
        mesh: &Mesh,
    ) -> Result<()> {
        let uniform = self.filled_buffer(
            "raster params",
            bytemuck::bytes_of(params),
            wgpu::BufferUsages::UNIFORM,
        );
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lightbench gbuffer"),
            layout: &pipeline.layout,
            entries: &[whole(0, &uniform)],
        });
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let (pv, nv, dv) = (
            view(&targets.position),
            view(&targets.normal),
            view(&targets.depth),
        );
        let clear = |view| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })
        };
        let mut encoder = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("gbuffer"),
                color_attachments: &[clear(&pv), clear(&nv)],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &dv,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&pipeline.pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.set_vertex_buffer(0, positions.slice(..));
            pass.set_vertex_buffer(1, normals.slice(..));
            pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..(mesh.triangles.len() * 3) as u32, 0, 0..1);
        }
        self.submit_and_wait("the G-buffer pass", encoder.finish())?;
        Ok(())
    }

    /// Copies a tile's two targets into `g` at `origin`.
    fn read_tile(
        &self,
        t: &TileTargets,
        origin: [u32; 2],
        normals: NormalFormat,
        g: &mut GBuffer,
    ) -> Result<()> {
        let position = self.read_texture(&t.position, 16, t.w, t.h)?;
        let normal = self.read_texture(&t.normal, normal_bytes(normals), t.w, t.h)?;
        let positions: &[[f32; 4]] = bytemuck::cast_slice(&position);
        let row = t.w as usize;
        for y in 0..t.h as usize {
            let dst = (origin[1] as usize + y) * g.width as usize + origin[0] as usize;
            g.positions[dst..dst + row].copy_from_slice(&positions[y * row..(y + 1) * row]);
            let out = &mut g.normals[dst..dst + row];
            match normals {
                NormalFormat::Rgba32Float => {
                    let n: &[[f32; 4]] = bytemuck::cast_slice(&normal);
                    out.copy_from_slice(&n[y * row..(y + 1) * row]);
                }
                NormalFormat::Rgba16Float => {
                    let halves: &[[u16; 4]] = bytemuck::cast_slice(&normal);
                    for (o, h) in out.iter_mut().zip(&halves[y * row..(y + 1) * row]) {
                        *o = h.map(|c| half::f16::from_bits(c).to_f32());
                    }
                }
            }
        }
        Ok(())
    }

    /// A texture's texels, rows packed (the copy's 256-byte row padding removed),
    /// as f32 words so the caller can cast them to its texel type.
    fn read_texture(
        &self,
        texture: &wgpu::Texture,
        texel: u32,
        w: u32,
        h: u32,
    ) -> Result<Vec<f32>> {
        let row = (w * texel).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let bytes = u64::from(row) * u64::from(h);
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("gbuffer readback"),
            size: bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &staging,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(h),
                },
            },
            texture.size(),
        );
        self.submit_and_wait("G-buffer readback copy", encoder.finish())?;
        let packed = (w * texel) as usize;
        let mut out = vec![0f32; packed * h as usize / 4];
        self.read_mapped(&staging, bytes, |data| {
            let dst: &mut [u8] = bytemuck::cast_slice_mut(&mut out);
            for y in 0..h as usize {
                dst[y * packed..(y + 1) * packed]
                    .copy_from_slice(&data[y * row as usize..][..packed]);
            }
        })?;
        Ok(out)
    }
}
