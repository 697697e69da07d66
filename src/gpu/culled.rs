//! Culled per-vertex lighting on the device: the light lists of Morton bins built
//! by `cull_lists.wgsl`, then `listed.wgsl` shading each point with its bin's list.
//! Binning (the sort and each bin's bounds) is geometry preprocessing, done once
//! per point set on the cpu (`cull::bin_points`); everything per light and bin
//! runs on the device.

use std::sync::Arc;
use std::time::{Duration, Instant};

use super::{
    balanced_grid, build_pipeline, layout_entry, scene_bindings, scene_entries, storage_entry,
    whole, Gpu, KernelSpec, SceneBuffers, POINT_BYTES,
};
use crate::cull::{self, Bins, CullOptions, CullScene, LightLists, ListRange};
use crate::error::{one_line, Error, GpuFault, Result};
use crate::input::gbuffer::GBuffer;
use crate::input::points::Points;
use crate::kernel::features::Features;
use crate::kernel::layout::{
    BinBounds, CullParams, LightPeaks, TreeNode, CUT_OVERFLOW, SEARCH_OPEN, TREE_STACK,
};
use crate::kernel::wgsl;
use crate::scene::Scene;

/// The three pipelines of culled shading for one specialization.
pub(crate) struct CulledPipelines {
    lists_layout: wgpu::BindGroupLayout,
    shade_layout: wgpu::BindGroupLayout,
    tile_layout: wgpu::BindGroupLayout,
    search: wgpu::ComputePipeline,
    write: wgpu::ComputePipeline,
    tile_bounds: wgpu::ComputePipeline,
    /// Per vertex (`shade_binned`) and per texel (`shade_tiles`).
    shade: wgpu::ComputePipeline,
    shade_tiles: wgpu::ComputePipeline,
}

/// f32 margin on the normal cone's cosine bound: a few ulps of the handful of
/// operations in `normal_cos_bound`.
const GPU_COS_MARGIN: f32 = 4e-6;

/// The overrides of the culled shading kernels (listed.wgsl) for a scene of
/// `features` in bins of `bin_points`: the specialized kernel's, precise.
pub(super) fn listed_constants(
    features: &Features,
    bin_points: u32,
    tuning: &super::DeviceTuning,
) -> Vec<(&'static str, f64)> {
    let mut constants = KernelSpec::Specialized(*features).overrides();
    constants.push(("NUMERICS", 0.0));
    constants.extend(tuning.branch_form_overrides());
    constants.push(("CULL_BIN_POINTS", f64::from(bin_points.max(1))));
    constants
}

impl Gpu {
    fn culled_pipelines(
        &self,
        features: Features,
        bin_points: u32,
    ) -> Result<Arc<CulledPipelines>> {
        let mut cache = self.culled.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(p) = cache.get(&(features, bin_points)) {
            return Ok(p.clone());
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let [lists_layout, shade_layout, tile_layout] = self.culled_layouts();
        let list = |entry| {
            build_pipeline(
                &self.device,
                Some(&lists_layout),
                "cull_lists.wgsl",
                wgsl::CULL_LISTS,
                entry,
                &[],
            )
        };
        let (search, write) = (list(wgsl::CULL_SEARCH_ENTRY), list(wgsl::CULL_WRITE_ENTRY));
        let constants = listed_constants(&features, bin_points, &self.tuning);
        let shade_entry = |entry| {
            build_pipeline(
                &self.device,
                Some(&shade_layout),
                "listed.wgsl",
                wgsl::LISTED,
                entry,
                &constants,
            )
        };
        let (shade, shade_tiles) = (
            shade_entry(wgsl::LISTED_ENTRY),
            shade_entry(wgsl::TILED_ENTRY),
        );
        let tile_bounds = build_pipeline(
            &self.device,
            Some(&tile_layout),
            "cull_lists.wgsl",
            wgsl::CULL_LISTS,
            wgsl::CULL_TILE_BOUNDS_ENTRY,
            &[],
        );
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::gpu(
                GpuFault::Validation,
                format!(
                    "building the culling pipelines failed: {}",
                    one_line(&e.to_string())
                ),
            ));
        }
        let built = Arc::new(CulledPipelines {
            lists_layout,
            shade_layout,
            tile_layout,
            search,
            write,
            tile_bounds,
            shade,
            shade_tiles,
        });
        cache.insert((features, bin_points), built.clone());
        Ok(built)
    }

    /// The bind-group layouts of the list passes, culled shading and the
    /// tile-bounds pass (bindings as in cull_lists.wgsl and listed.wgsl).
    fn culled_layouts(&self) -> [wgpu::BindGroupLayout; 3] {
        let lists_layout = self
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("lightbench cull lists"),
                entries: &[
                    layout_entry(
                        0,
                        wgpu::BufferBindingType::Uniform,
                        std::mem::size_of::<CullParams>(),
                    ),
                    storage_entry(
                        1,
                        true,
                        std::mem::size_of::<crate::kernel::layout::LightData>(),
                    ),
                    storage_entry(2, true, std::mem::size_of::<LightPeaks>()),
                    storage_entry(3, true, std::mem::size_of::<BinBounds>()),
                    storage_entry(4, false, 16),
                    storage_entry(5, false, 4),
                    storage_entry(10, true, std::mem::size_of::<TreeNode>()),
                    storage_entry(11, true, 4),
                    storage_entry(12, false, 16),
                ],
            });
        let [params, lights, uniform_lights] = scene_entries();
        let shade_layout = self
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("lightbench culled shading"),
                entries: &[
                    params,
                    lights,
                    uniform_lights,
                    storage_entry(2, true, POINT_BYTES as usize),
                    storage_entry(3, true, POINT_BYTES as usize),
                    storage_entry(4, false, POINT_BYTES as usize),
                    storage_entry(6, true, 16),
                    storage_entry(7, true, 4),
                    layout_entry(8, wgpu::BufferBindingType::Uniform, 16),
                ],
            });
        let tile_layout = self
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("lightbench tile bounds"),
                entries: &[
                    storage_entry(6, false, std::mem::size_of::<BinBounds>()),
                    storage_entry(7, true, POINT_BYTES as usize),
                    storage_entry(8, true, POINT_BYTES as usize),
                    layout_entry(9, wgpu::BufferBindingType::Uniform, 16),
                ],
            });
        [lists_layout, shade_layout, tile_layout]
    }

    /// Uploads a scene and its binned points for culled shading at `options`;
    /// [`CulledJob::build_lists`] then builds the lists, [`CulledJob::dispatch`]
    /// shades. Points sorted into bins by [`cull::bin_points`].
    pub fn upload_culled<'g>(
        &'g self,
        scene: &Scene,
        points: &Points,
        bins: &Bins,
        options: &CullOptions,
    ) -> Result<CulledJob<'g>> {
        if !bins.uniform() || bins.order.len() != points.len() {
            return Err(Error::gpu(
                GpuFault::Usage,
                "culled gpu shading needs the points binned by cull::bin_points".to_string(),
            ));
        }
        if scene.model_matrix.is_some() {
            // Bins bound world-space points: move the vertices first.
            return Err(Error::gpu(
                GpuFault::Usage,
                "culled gpu shading needs world-space points: apply the model matrix with input::points::to_world first".to_string(),
            ));
        }
        let gather = |arr: &[[f32; 4]]| -> Vec<[f32; 4]> {
            bins.order.iter().map(|&i| arr[i as usize]).collect()
        };
        let bounds: Vec<BinBounds> = bins
            .boxes
            .iter()
            .zip(&bins.normals)
            .map(|(b, n)| BinBounds {
                lo: [
                    b.lo.x as f32,
                    b.lo.y as f32,
                    b.lo.z as f32,
                    if n.empty { 1.0 } else { 0.0 },
                ],
                hi: [b.hi.x as f32, b.hi.y as f32, b.hi.z as f32, 0.0],
                cone: [
                    n.axis.x as f32,
                    n.axis.y as f32,
                    n.axis.z as f32,
                    n.half as f32,
                ],
                trig: [n.sin_cos_half.0 as f32, n.sin_cos_half.1 as f32, 0.0, 0.0],
            })
            .collect();
        let weights = (0..bins.len())
            .map(|b| bins.members(b).len() as u32)
            .collect();
        let per_dim = self.device.limits().max_compute_workgroups_per_dimension;
        let point_grid = balanced_grid(
            points
                .len()
                .div_ceil(wgsl::VERTEX_WORKGROUP as usize)
                .max(1) as u32,
            per_dim,
        );
        self.culled_job(
            scene,
            options,
            [&gather(&points.positions), &gather(&points.normals)],
            Bounds::Uploaded(bounds),
            weights,
            Mode::Vertex {
                order: bins.order.clone(),
                bin_points: u32::try_from(bins.size).unwrap_or(u32::MAX),
            },
            point_grid,
        )
    }

    /// Uploads a scene and G-buffer for per-texel tiled culling: a first pass finds
    /// each 16×16 tile's bounds from the G-buffer, the lists are built per tile,
    /// and each texel is shaded with its tile's list. The G-buffer is read from
    /// storage buffers (one piece: at most the device's storage binding).
    pub fn upload_texels_culled<'g>(
        &'g self,
        scene: &Scene,
        gbuffer: &GBuffer,
        options: &CullOptions,
    ) -> Result<CulledJob<'g>> {
        let side = cull::TILE_SIDE;
        let (tx, ty) = (gbuffer.width.div_ceil(side), gbuffer.height.div_ceil(side));
        let per_dim = self.device.limits().max_compute_workgroups_per_dimension;
        if tx > per_dim || ty > per_dim {
            return Err(Error::gpu(
                GpuFault::Limit,
                format!(
                    "a {}x{} G-buffer has more tiles a side than this device dispatches ({per_dim})",
                    gbuffer.width, gbuffer.height
                ),
            ));
        }
        // Surface texels per tile: each tile's weight in the mean list length.
        let mut weights = vec![0u32; (tx * ty) as usize];
        for (i, p) in gbuffer.positions.iter().enumerate() {
            if p[3] != 0.0 {
                let (x, y) = (i as u32 % gbuffer.width, i as u32 / gbuffer.width);
                weights[((y / side) * tx + x / side) as usize] += 1;
            }
        }
        self.culled_job(
            scene,
            options,
            [&gbuffer.positions, &gbuffer.normals],
            Bounds::Tiles(tx * ty),
            weights,
            Mode::Texel {
                width: gbuffer.width,
                height: gbuffer.height,
            },
            (tx, ty),
        )
    }

    /// The job's positions and normals (one zero point for none, as a binding may
    /// not be empty) and its colors, `n` of them.
    fn point_buffers(&self, inputs: [&[[f32; 4]]; 2], n: usize) -> [wgpu::Buffer; 3] {
        let nonempty = |v: &[[f32; 4]]| -> Vec<[f32; 4]> {
            if v.is_empty() {
                vec![[0.0f32; 4]]
            } else {
                v.to_vec()
            }
        };
        let [positions, normals] =
            [("positions", inputs[0]), ("normals", inputs[1])].map(|(label, v)| {
                self.filled_buffer(
                    label,
                    bytemuck::cast_slice(&nonempty(v)),
                    wgpu::BufferUsages::STORAGE,
                )
            });
        let colors = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("colors"),
            size: (n.max(1) as u64) * POINT_BYTES,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        [positions, normals, colors]
    }

    #[allow(clippy::too_many_arguments)]
    fn culled_job<'g>(
        &'g self,
        scene: &Scene,
        options: &CullOptions,
        inputs: [&[[f32; 4]]; 2],
        bounds: Bounds,
        weights: Vec<u32>,
        mode: Mode,
        shade_grid: (u32, u32),
    ) -> Result<CulledJob<'g>> {
        let cs = CullScene::new(scene);
        let steps = self.walk_budget(cs.tree())?;
        let n = inputs[0].len();
        let limit = self.chunk_points();
        if n > limit {
            return Err(Error::gpu(
                GpuFault::Limit,
                format!(
                    "culled gpu shading takes at most {limit} points or texels at once on this device (one chunk); {n} given"
                ),
            ));
        }
        let bin_count = weights.len();
        let what = format!("uploading {n} points for culling");
        self.scoped(&what, || {
            // Shading loops over lists, not every light: each way of building
            // the lists checks its own loops ([`CulledJob::build_lists`],
            // [`CulledJob::upload_lists`]).
            let scene_buffers = self.upload_scene_buffers(scene)?;
            let bin_points = match &mode {
                Mode::Vertex { bin_points, .. } => *bin_points,
                // Tiles are found by their texel's position, not by a size.
                Mode::Texel { .. } => cull::BIN_POINTS as u32,
            };
            let pipelines = self.culled_pipelines(scene_buffers.features, bin_points)?;
            let light_counts = scene_buffers.features.counts;
            let [positions, normals, colors] = self.point_buffers(inputs, n);
            let (peaks, cull_params) = self.cull_constants(&cs, options, bin_count, steps);
            let tree = self.tree_buffers(cs.tree(), bin_count);
            let image_size = match mode {
                Mode::Texel { width, height } => [width, height, 0, 0],
                Mode::Vertex { .. } => [0; 4],
            };
            let image = self.filled_buffer(
                "image size",
                bytemuck::cast_slice(&image_size),
                wgpu::BufferUsages::UNIFORM,
            );
            let (bounds, prepass) = self.bounds_buffer(
                bounds,
                &pipelines,
                [&positions, &normals, &image],
                shade_grid,
            );
            let (bin_lists, meta_staging, staging) = self.list_and_readback_buffers(bin_count, n);
            let per_dim = self.device.limits().max_compute_workgroups_per_dimension;
            // One invocation per bin, 64 to a workgroup.
            let bin_grid = balanced_grid(bin_count.div_ceil(64).max(1) as u32, per_dim);
            Ok(CulledJob {
                gpu: self,
                pipelines,
                scene: scene_buffers,
                cull_params,
                peaks,
                tree,
                bounds,
                bin_lists,
                meta_staging,
                positions,
                normals,
                colors,
                staging,
                image,
                prepass,
                list: None,
                mode,
                len: n,
                weights,
                bin_grid,
                shade_grid,
                mean_list: 0.0,
                light_counts,
            })
        })
    }

    /// The loop iterations one walk of `tree` may take (one invocation of a
    /// list pass): the device's loop budget, or unlimited; refuses a tree deeper
    /// than a walk's stack.
    fn walk_budget(&self, tree: &cull::LightTree) -> Result<u32> {
        if tree.depth() >= TREE_STACK as usize {
            return Err(Error::gpu(
                GpuFault::Limit,
                format!(
                    "the light hierarchy is {} levels deep; the gpu's list builder walks at most {}",
                    tree.depth(),
                    TREE_STACK - 1
                ),
            ));
        }
        Ok(self.loop_budget()?.unwrap_or(u32::MAX))
    }

    /// The light hierarchy on the device (nodes and leaf order) and each bin's
    /// search state.
    fn tree_buffers(&self, tree: &cull::LightTree, bin_count: usize) -> TreeBuffers {
        let (nodes, order) = tree.gpu_nodes();
        use wgpu::BufferUsages as U;
        TreeBuffers {
            nodes: self.filled_buffer(
                "light hierarchy",
                bytemuck::cast_slice(&nodes.max_len1()),
                U::STORAGE,
            ),
            lights: self.filled_buffer(
                "hierarchy's light order",
                bytemuck::cast_slice(&order.to_vec().max_len1()),
                U::STORAGE,
            ),
            search: self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("cut search"),
                size: (bin_count.max(1) * 16) as u64,
                usage: U::STORAGE | U::COPY_DST | U::COPY_SRC,
                mapped_at_creation: false,
            }),
        }
    }

    /// The lights' peaks (storage) and the culling budget, ranges and tree
    /// (uniform).
    fn cull_constants(
        &self,
        cs: &CullScene,
        options: &CullOptions,
        bin_count: usize,
        steps: u32,
    ) -> (wgpu::Buffer, wgpu::Buffer) {
        let peaks: Vec<LightPeaks> = cs
            .channel_peaks
            .iter()
            .map(|p| LightPeaks {
                diffuse: [p.diffuse[0], p.diffuse[1], p.diffuse[2], 0.0].map(|x| x as f32),
                specular: [p.specular[0], p.specular[1], p.specular[2], 0.0].map(|x| x as f32),
            })
            .collect();
        let counts = cs.packed.params.counts;
        let params = CullParams {
            budget: [
                options.epsilon as f32,
                (1.0 / cull::SUM_MARGIN) as f32,
                GPU_COS_MARGIN,
                options.distance_scale as f32,
            ],
            ranges: [
                counts[0],
                counts[0] + counts[1],
                cs.packed.lights.len() as u32,
                bin_count as u32,
            ],
            tree: [cs.tree().nodes() as u32, steps, 0, 0],
        };
        (
            self.filled_buffer(
                "light peaks",
                bytemuck::cast_slice(&peaks.max_len1()),
                wgpu::BufferUsages::STORAGE,
            ),
            self.filled_buffer(
                "cull params",
                bytemuck::bytes_of(&params),
                wgpu::BufferUsages::UNIFORM,
            ),
        )
    }

    /// The bins' bounds: uploaded, or (per texel) a buffer the tile-bounds pass
    /// fills, with that pass's bind group over `inputs` (positions, normals, image size).
    fn bounds_buffer(
        &self,
        bounds: Bounds,
        pipelines: &CulledPipelines,
        inputs: [&wgpu::Buffer; 3],
        shade_grid: (u32, u32),
    ) -> (wgpu::Buffer, Option<Prepass>) {
        let [positions, normals, image] = inputs;
        match bounds {
            Bounds::Uploaded(b) => (
                self.filled_buffer(
                    "bin bounds",
                    bytemuck::cast_slice(&b.max_len1()),
                    wgpu::BufferUsages::STORAGE,
                ),
                None,
            ),
            Bounds::Tiles(tiles) => {
                let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("tile bounds"),
                    size: u64::from(tiles.max(1)) * std::mem::size_of::<BinBounds>() as u64,
                    usage: wgpu::BufferUsages::STORAGE,
                    mapped_at_creation: false,
                });
                let group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("lightbench tile bounds"),
                    layout: &pipelines.tile_layout,
                    entries: &[
                        whole(6, &buffer),
                        whole(7, positions),
                        whole(8, normals),
                        whole(9, image),
                    ],
                });
                (buffer, Some((group, shade_grid)))
            }
        }
    }

    /// The bins' list ranges (written by the list pass, read back for the list
    /// lengths), and the readback buffers of those ranges and of `n` colors.
    fn list_and_readback_buffers(
        &self,
        bin_count: usize,
        n: usize,
    ) -> (wgpu::Buffer, wgpu::Buffer, wgpu::Buffer) {
        let meta_bytes = (bin_count.max(1) * 16) as u64;
        let buffer = |label, size, usage| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        (
            buffer(
                "bin lists",
                meta_bytes,
                U::STORAGE | U::COPY_SRC | U::COPY_DST,
            ),
            buffer("bin lists readback", meta_bytes, U::MAP_READ | U::COPY_DST),
            buffer(
                "colors readback",
                (n.max(1) as u64) * POINT_BYTES,
                U::MAP_READ | U::COPY_DST,
            ),
        )
    }
}

/// The last rung of the search's first block: each of the 2,048 32-point bins
/// of the 65,536-lamp grid city settles at a rung from 0 to 3 (1,570 at 2), and
/// a walk at a larger threshold visits less.
const FIRST_BLOCK_END: u32 = 3;
/// Search passes at most: three blocks (0–3, then `RUNG_BLOCK` at a time: 4–15,
/// 16–23) and the last rung, each block halved at most four times where a walk
/// overflows.
const SEARCH_PASSES: usize = 4 + 3 * 4;

/// The light hierarchy on the device.
struct TreeBuffers {
    nodes: wgpu::Buffer,
    lights: wgpu::Buffer,
    /// Per bin: the search for its rung, then the write pass's counts.
    search: wgpu::Buffer,
}

/// The tile-bounds pass: its bind group and grid.
type Prepass = (wgpu::BindGroup, (u32, u32));

/// Where the bins' bounds come from.
enum Bounds {
    /// Computed on the cpu with the binning.
    Uploaded(Vec<BinBounds>),
    /// This many G-buffer tiles, found by the `tile_bounds` pass.
    Tiles(u32),
}

/// What a culled job shades.
enum Mode {
    /// Points in bin order; `order[k]` is the k-th one's input index; bins of
    /// `bin_points` each.
    Vertex { order: Vec<u32>, bin_points: u32 },
    /// A row-major G-buffer.
    Texel { width: u32, height: u32 },
}

trait AtLeastOne<T> {
    /// The slice, or one zeroed element when empty (a binding cannot be empty).
    fn max_len1(&self) -> Vec<T>;
}

impl<T: Copy + bytemuck::Zeroable> AtLeastOne<T> for Vec<T> {
    fn max_len1(&self) -> Vec<T> {
        if self.is_empty() {
            vec![T::zeroed()]
        } else {
            self.clone()
        }
    }
}

/// The light list buffer and the bind groups that read it.
struct Lists {
    buffer: wgpu::Buffer,
    lists_group: wgpu::BindGroup,
    shade_group: wgpu::BindGroup,
    ranges: Vec<[u32; 4]>,
}

/// A scene and binned point set resident on the device for culled shading.
pub struct CulledJob<'g> {
    gpu: &'g Gpu,
    pipelines: Arc<CulledPipelines>,
    scene: SceneBuffers,
    cull_params: wgpu::Buffer,
    peaks: wgpu::Buffer,
    tree: TreeBuffers,
    bounds: wgpu::Buffer,
    bin_lists: wgpu::Buffer,
    meta_staging: wgpu::Buffer,
    positions: wgpu::Buffer,
    normals: wgpu::Buffer,
    colors: wgpu::Buffer,
    staging: wgpu::Buffer,
    image: wgpu::Buffer,
    /// The tile-bounds pass (per texel), run first by `build_lists`.
    prepass: Option<Prepass>,
    list: Option<Lists>,
    mode: Mode,
    /// Points or texels.
    len: usize,
    /// Points per bin.
    weights: Vec<u32>,
    bin_grid: (u32, u32),
    shade_grid: (u32, u32),
    mean_list: f64,
    /// Directional, point and spot lights (packed).
    light_counts: [u32; 3],
}

impl CulledJob<'_> {
    fn lists_group(&self, list: &wgpu::Buffer) -> wgpu::BindGroup {
        self.gpu
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("lightbench cull lists"),
                layout: &self.pipelines.lists_layout,
                entries: &[
                    whole(0, &self.cull_params),
                    whole(1, &self.scene.lights),
                    whole(2, &self.peaks),
                    whole(3, &self.bounds),
                    whole(4, &self.bin_lists),
                    whole(5, list),
                    whole(10, &self.tree.nodes),
                    whole(11, &self.tree.lights),
                    whole(12, &self.tree.search),
                ],
            })
    }

    /// Builds every bin's list on the device through the light hierarchy: each
    /// bin's threshold (the search) and its counts, the counts read back and
    /// turned into offsets (the list buffer is sized from their total), then the
    /// lists. Each pass walks the tree once per bin, so any number of lights
    /// builds within a device's loop budget; a bin whose walk would not fit is
    /// refused, naming the budget. Returns the wall time of all of it.
    pub fn build_lists(&mut self) -> Result<Duration> {
        let gpu = self.gpu;
        let start = Instant::now();
        let mut ranges = self.search_rungs()?;
        let longest = ranges.iter().map(|r| (r[1] + r[2]) as usize).max();
        // Shading loops over the directional lights and one list.
        gpu.check_loop(self.light_counts[0] as usize + longest.unwrap_or(0))?;
        let mut total = 0u64;
        for r in &mut ranges {
            r[0] = u32::try_from(total).map_err(|_| {
                Error::gpu(
                    GpuFault::Limit,
                    "the light lists hold more than 2^32 entries".to_string(),
                )
            })?;
            total += u64::from(r[1]) + u64::from(r[2]);
        }
        self.install_ranges(&ranges, total)?;
        let lists = self.list.as_ref().expect("just installed");
        gpu.run_pass(
            "write_lists",
            &self.pipelines.write,
            std::iter::once((&lists.lists_group, self.bin_grid)),
        )?;
        self.check_written(&ranges)?;
        self.set_ranges(ranges);
        Ok(start.elapsed())
    }

    /// The write pass's own counts against the search's: the two walk the same
    /// cut, so a difference would be a device bug, not a slow list.
    fn check_written(&self, ranges: &[[u32; 4]]) -> Result<()> {
        let written = self.read_per_bin(&self.tree.search, "cut search readback")?;
        match ranges
            .iter()
            .zip(&written)
            .position(|(r, w)| [r[1], r[2]] != [w[2], w[3]])
        {
            None => Ok(()),
            Some(b) => Err(Error::gpu(
                GpuFault::Usage,
                format!(
                    "culled job: bin {b}'s list pass kept {:?} lights where its search counted {:?}",
                    &written[b][2..],
                    &ranges[b][1..3]
                ),
            )),
        }
    }

    /// Writes the bins' ranges and makes a list buffer for `entries` light
    /// indices, refusing more than one storage binding holds.
    fn install_ranges(&mut self, ranges: &Vec<[u32; 4]>, entries: u64) -> Result<()> {
        let gpu = self.gpu;
        let list_bytes = entries.max(1) * 4;
        let limit = gpu.device.limits().max_storage_buffer_binding_size;
        if list_bytes > limit {
            return Err(Error::gpu(
                GpuFault::Limit,
                format!(
                    "the light lists need {list_bytes} bytes, more than this device's storage binding limit of {limit}; use a larger --cull-epsilon or fewer points"
                ),
            ));
        }
        gpu.queue
            .write_buffer(&self.bin_lists, 0, bytemuck::cast_slice(&ranges.max_len1()));
        self.ensure_lists(list_bytes)
    }

    /// Keeps the ranges of the lists now on the device, and their mean length
    /// per point.
    fn set_ranges(&mut self, ranges: Vec<[u32; 4]>) {
        let points: f64 = self.weights.iter().map(|&w| f64::from(w)).sum();
        let kept: f64 = self
            .weights
            .iter()
            .zip(&ranges)
            .map(|(&w, r)| f64::from(w) * f64::from(r[1] + r[2]))
            .sum();
        self.mean_list = if points == 0.0 { 0.0 } else { kept / points };
        self.list.as_mut().expect("lists installed").ranges = ranges;
    }

    /// Takes lists built on the cpu ([`cull::build_lists`], through the light
    /// hierarchy) instead of building them here, one per bin: per vertex over
    /// the job's own bins, per texel over [`cull::tile_bins`] of its G-buffer
    /// (tiles in the same row-major order). Shading then loops over the
    /// directional lights and each bin's list, which must fit the device's loop
    /// budget; any number of lights may be in the scene. Returns the upload's
    /// wall time.
    pub fn upload_lists(&mut self, built: &LightLists) -> Result<Duration> {
        let gpu = self.gpu;
        if built.ranges.len() != self.weights.len() {
            return Err(Error::gpu(
                GpuFault::Usage,
                format!(
                    "culled job: {} lists for {} bins (one list per bin or tile)",
                    built.ranges.len(),
                    self.weights.len()
                ),
            ));
        }
        let longest = built
            .ranges
            .iter()
            .map(|r| (r.points + r.spots) as usize)
            .max()
            .unwrap_or(0);
        gpu.check_loop(self.light_counts[0] as usize + longest)?;
        let start = Instant::now();
        let ranges: Vec<[u32; 4]> = built
            .ranges
            .iter()
            .zip(&built.thresholds)
            .map(|(r, &tau)| [r.offset, r.points, r.spots, (tau as f32).to_bits()])
            .collect();
        self.install_ranges(&ranges, built.lights.len() as u64)?;
        let lists = self.list.as_ref().expect("just installed");
        if !built.lights.is_empty() {
            gpu.queue
                .write_buffer(&lists.buffer, 0, bytemuck::cast_slice(&built.lights));
        }
        gpu.wait()?;
        self.set_ranges(ranges);
        Ok(start.elapsed())
    }

    /// The tile-bounds pass (per texel) and the search: each bin's kept point
    /// and spot lights and τ, read back (offsets not yet set).
    fn search_rungs(&self) -> Result<Vec<[u32; 4]>> {
        let gpu = self.gpu;
        // The list passes bind a list buffer; an existing (or a one-entry) one.
        let placeholder;
        let list_buffer = match &self.list {
            Some(l) => &l.buffer,
            None => {
                placeholder = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("light list (empty)"),
                    size: 4,
                    usage: wgpu::BufferUsages::STORAGE,
                    mapped_at_creation: false,
                });
                &placeholder
            }
        };
        if let Some((group, grid)) = &self.prepass {
            gpu.run_pass(
                "tile_bounds",
                &self.pipelines.tile_bounds,
                std::iter::once((group, *grid)),
            )?;
        }
        let bins = self.weights.len();
        // Every bin starts at the first block of rungs (search_cuts), and reads
        // as overflowed until the search settles it.
        let start = vec![[0, FIRST_BLOCK_END, SEARCH_OPEN, 0]; bins.max(1)];
        gpu.queue
            .write_buffer(&self.tree.search, 0, bytemuck::cast_slice(&start));
        let unsettled = vec![[0, CUT_OVERFLOW, 0, 0]; bins.max(1)];
        gpu.queue
            .write_buffer(&self.bin_lists, 0, bytemuck::cast_slice(&unsettled));
        let group = self.lists_group(list_buffer);
        // Usually one pass settles every bin; each further one moves the open
        // bins to the next block or halves a block whose walk overflowed.
        for _ in 0..SEARCH_PASSES {
            gpu.run_pass(
                "search_cuts",
                &self.pipelines.search,
                std::iter::once((&group, self.bin_grid)),
            )?;
            let state = self.read_per_bin(&self.tree.search, "cut search readback")?;
            if state.iter().all(|s| s[2] != SEARCH_OPEN) {
                break;
            }
        }
        let ranges = self.read_per_bin(&self.bin_lists, "bin lists readback")?;
        if let Some(b) = ranges.iter().position(|r| r[1] == CUT_OVERFLOW) {
            let budget = gpu.loop_budget()?.unwrap_or(u32::MAX);
            return Err(Error::gpu(
                GpuFault::Limit,
                format!(
                    "bin {b}'s cut through the light hierarchy needs more than this device's {budget} loop iterations per invocation (llvmpipe's loop limiter); use a larger --cull-epsilon, smaller bins, or the cpu backend"
                ),
            ));
        }
        Ok(ranges)
    }

    /// One 16-byte entry per bin of `buffer`, read back.
    fn read_per_bin(&self, buffer: &wgpu::Buffer, what: &str) -> Result<Vec<[u32; 4]>> {
        let gpu = self.gpu;
        let bins = self.weights.len();
        let bytes = (bins.max(1) * 16) as u64;
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &self.meta_staging, 0, bytes);
        gpu.submit_and_wait(what, encoder.finish())?;
        let mut out: Vec<[u32; 4]> = Vec::with_capacity(bins);
        gpu.read_mapped(&self.meta_staging, bytes, |data| {
            out.extend_from_slice(&bytemuck::cast_slice::<u8, [u32; 4]>(data)[..bins]);
        })?;
        Ok(out)
    }

    /// A list buffer of at least `list_bytes` and the bind groups over it (the
    /// last one is kept while it is large enough).
    fn ensure_lists(&mut self, list_bytes: u64) -> Result<()> {
        let gpu = self.gpu;
        let reuse = self
            .list
            .as_ref()
            .is_some_and(|l| l.buffer.size() >= list_bytes);
        if reuse {
            return Ok(());
        }
        let buffer = gpu.scoped("allocating the light lists", || {
            Ok(gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("light list"),
                size: list_bytes,
                // COPY_DST: lists built on the cpu are written into it.
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }))
        })?;
        let lists_group = self.lists_group(&buffer);
        let [b0, b1, b5] = scene_bindings(&self.scene);
        let shade_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lightbench culled shading"),
            layout: &self.pipelines.shade_layout,
            entries: &[
                b0,
                b1,
                b5,
                whole(2, &self.positions),
                whole(3, &self.normals),
                whole(4, &self.colors),
                whole(6, &self.bin_lists),
                whole(7, &buffer),
                whole(8, &self.image),
            ],
        });
        self.list = Some(Lists {
            buffer,
            lists_group,
            shade_group,
            ranges: Vec::new(),
        });
        Ok(())
    }

    /// Bytes of the light hierarchy on the device: its nodes and leaf order.
    pub fn tree_bytes(&self) -> usize {
        (self.tree.nodes.size() + self.tree.lights.size()) as usize
    }

    /// Mean point and spot lights a point is shaded with (after `build_lists`).
    pub fn mean_list(&self) -> f64 {
        self.mean_list
    }

    fn built(&self) -> Result<&Lists> {
        self.list
            .as_ref()
            .filter(|l| !l.ranges.is_empty() || self.weights.is_empty())
            .ok_or_else(|| {
                Error::gpu(
                    GpuFault::Usage,
                    "culled job: build_lists has not run".to_string(),
                )
            })
    }

    /// Shades every point with its bin's list and waits; the wall time.
    pub fn dispatch(&self) -> Result<Duration> {
        let lists = self.built()?;
        let pipeline = match self.mode {
            Mode::Vertex { .. } => &self.pipelines.shade,
            Mode::Texel { .. } => &self.pipelines.shade_tiles,
        };
        self.gpu.run_pass(
            "shade_binned",
            pipeline,
            std::iter::once((&lists.shade_group, self.shade_grid)),
        )
    }

    /// The lists as built on the device (thresholds as f64).
    pub fn lists(&self) -> Result<LightLists> {
        let lists = self.built()?;
        let gpu = self.gpu;
        let bytes = lists.buffer.size();
        let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("light list readback"),
            size: bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&lists.buffer, 0, &staging, 0, bytes);
        gpu.submit_and_wait("light list readback", encoder.finish())?;
        let total: usize = lists.ranges.iter().map(|r| (r[1] + r[2]) as usize).sum();
        let mut entries = Vec::with_capacity(total);
        gpu.read_mapped(&staging, bytes, |data| {
            entries.extend_from_slice(&bytemuck::cast_slice::<u8, u32>(data)[..total]);
        })?;
        Ok(LightLists {
            thresholds: lists
                .ranges
                .iter()
                .map(|r| f64::from(f32::from_bits(r[3])))
                .collect(),
            ranges: lists
                .ranges
                .iter()
                .map(|r| ListRange {
                    offset: r[0],
                    points: r[1],
                    spots: r[2],
                })
                .collect(),
            lights: entries,
        })
    }

    /// Reads the colors of the last dispatch back: per point in input order, or
    /// per texel row-major (background black).
    pub fn read(&self) -> Result<Vec<[f32; 3]>> {
        let gpu = self.gpu;
        let n = self.len;
        let mut out = vec![[0.0f32; 3]; n];
        if n == 0 {
            return Ok(out);
        }
        let bytes = n as u64 * POINT_BYTES;
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&self.colors, 0, &self.staging, 0, bytes);
        gpu.submit_and_wait("readback copy", encoder.finish())?;
        gpu.read_mapped(&self.staging, bytes, |data| {
            let colors: &[[f32; 4]] = bytemuck::cast_slice(data);
            match &self.mode {
                Mode::Vertex { order, .. } => {
                    for (&i, c) in order.iter().zip(colors) {
                        out[i as usize] = [c[0], c[1], c[2]];
                    }
                }
                Mode::Texel { .. } => {
                    for (o, c) in out.iter_mut().zip(colors) {
                        *o = [c[0], c[1], c[2]];
                    }
                }
            }
        })?;
        gpu.check_fault()?;
        Ok(out)
    }
}
