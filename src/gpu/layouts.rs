//! The bind group layouts every pipeline of a kind shares, and the bindings of
//! a scene and its buffers.

use super::*;

/// The bind group layouts every pipeline of a kind shares, created once per device:
/// f32 and f16 normals per vertex, rgba32float and rgba8unorm output per texel.
pub(super) struct Layouts {
    pub(super) vertex: [wgpu::BindGroupLayout; 2],
    pub(super) vertex_textures: wgpu::BindGroupLayout,
    pub(super) vertex_pass: [wgpu::BindGroupLayout; 2],
    pub(super) texel: [wgpu::BindGroupLayout; 2],
    pub(super) texel_pass: [wgpu::BindGroupLayout; 2],
}

impl Layouts {
    pub(super) fn new(device: &wgpu::Device) -> Result<Layouts> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let [params, lights, uniform_lights] = scene_entries();
        let vertex = [POINT_BYTES, F16_NORMAL_BYTES].map(|normal_bytes| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("lightbench vertex"),
                entries: &[
                    params,
                    lights,
                    uniform_lights,
                    storage_entry(2, true, POINT_BYTES as usize),
                    storage_entry(3, true, normal_bytes as usize),
                    storage_entry(4, false, POINT_BYTES as usize),
                ],
            })
        });
        let vertex_textures = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lightbench vertex textures"),
            entries: &[
                params,
                lights,
                uniform_lights,
                texture_entry(2),
                texture_entry(3),
                storage_entry(4, false, POINT_BYTES as usize),
            ],
        });
        let vertex_pass = [POINT_BYTES, F16_NORMAL_BYTES].map(|normal_bytes| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("lightbench vertex pass"),
                entries: &[
                    params,
                    lights,
                    uniform_lights,
                    storage_entry(2, true, POINT_BYTES as usize),
                    storage_entry(3, true, normal_bytes as usize),
                    storage_entry(4, false, POINT_BYTES as usize),
                    layout_entry(6, wgpu::BufferBindingType::Uniform, 16),
                    storage_entry(7, false, 2 * POINT_BYTES as usize),
                ],
            })
        });
        let texel = [TexelOutput::Rgba32Float, TexelOutput::Rgba8Unorm]
            .map(|output| texel::bind_group_layout(device, output));
        let texel_pass = [TexelOutput::Rgba32Float, TexelOutput::Rgba8Unorm]
            .map(|output| texel::pass_bind_group_layout(device, output));
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::gpu(
                GpuFault::Validation,
                format!(
                    "creating the bind group layouts failed: {}",
                    one_line(&e.to_string())
                ),
            ));
        }
        Ok(Layouts {
            vertex,
            vertex_textures,
            vertex_pass,
            texel,
            texel_pass,
        })
    }
}

pub(super) const UNIFORM_LIGHT_BYTES: usize =
    UNIFORM_LIGHT_CAPACITY * std::mem::size_of::<LightData>();

/// Bindings 0 (params), 1 (lights) and 5 (the uniform copy of the first lights),
/// the same in every kernel (scene.wgsl).
pub(super) fn scene_entries() -> [wgpu::BindGroupLayoutEntry; 3] {
    [
        layout_entry(
            0,
            wgpu::BufferBindingType::Uniform,
            std::mem::size_of::<SceneParams>(),
        ),
        storage_entry(1, true, std::mem::size_of::<LightData>()),
        layout_entry(5, wgpu::BufferBindingType::Uniform, UNIFORM_LIGHT_BYTES),
    ]
}

/// Bind group entries 0, 1 and 5 for a scene.
pub(super) fn scene_bindings(scene: &SceneBuffers) -> [wgpu::BindGroupEntry<'_>; 3] {
    [
        whole(0, &scene.params),
        whole(1, &scene.lights),
        whole(5, &scene.uniform_lights),
    ]
}

pub(super) fn layout_entry(
    binding: u32,
    ty: wgpu::BufferBindingType,
    min_size: usize,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: NonZeroU64::new(min_size as u64),
        },
        count: None,
    }
}

pub(super) fn storage_entry(
    binding: u32,
    read_only: bool,
    element: usize,
) -> wgpu::BindGroupLayoutEntry {
    layout_entry(
        binding,
        wgpu::BufferBindingType::Storage { read_only },
        element,
    )
}

/// A 2-D float texture read by `textureLoad` (no sampler, so any float format).
pub(super) fn texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

pub(super) fn whole(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}
