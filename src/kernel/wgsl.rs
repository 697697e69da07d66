//! The only place WGSL text is assembled. Plain WGSL joined with `concat!`, so every
//! string shipped to the device is valid WGSL as is (validated by `tests/shaders.rs`).

/// Shared struct definitions and constants (mirrors `gpu_types`).
pub const TYPES: &str = include_str!("../../shaders/types.wgsl");
/// The specialization overrides (set from `features::Features`).
pub const FEATURES: &str = include_str!("../../shaders/features.wgsl");
/// The lighting model's pure functions (mirrored by `cpu`).
pub const LIGHTING: &str = include_str!("../../shaders/lighting.wgsl");
/// Scene bindings and the light loop.
pub const SCENE: &str = include_str!("../../shaders/scene.wgsl");

/// The per-vertex kernel's sources with one entry-point file (global-id or
/// subgroup index, or the split loop's pass) and one normal format.
macro_rules! vertex_module {
    ($entries:literal, $normals:literal) => {
        concat!(
            include_str!("../../shaders/types.wgsl"),
            include_str!("../../shaders/features.wgsl"),
            include_str!("../../shaders/lighting.wgsl"),
            include_str!("../../shaders/scene.wgsl"),
            include_str!("../../shaders/vertex.wgsl"),
            include_str!(concat!("../../shaders/", $entries)),
            include_str!(concat!("../../shaders/", $normals)),
        )
    };
}

/// The per-vertex kernel, entry point [`VERTEX_ENTRY`] (and `_x2`, `_x4`).
pub const VERTEX: &str = vertex_module!("vertex_entries.wgsl", "vertex_normals_f32.wgsl");
/// The per-vertex kernel reading f16 normals (the fast variant's).
pub const VERTEX_F16_NORMALS: &str =
    vertex_module!("vertex_entries.wgsl", "vertex_normals_f16.wgsl");
/// [`VERTEX`] with its entry points indexed by subgroup builtins (needs
/// `wgpu::Features::SUBGROUP`; used on llvmpipe, `gpu::vertex`).
pub const VERTEX_SUBGROUPS: &str =
    vertex_module!("vertex_entries_subgroups.wgsl", "vertex_normals_f32.wgsl");
/// [`VERTEX_F16_NORMALS`] indexed by subgroup builtins.
pub const VERTEX_F16_NORMALS_SUBGROUPS: &str =
    vertex_module!("vertex_entries_subgroups.wgsl", "vertex_normals_f16.wgsl");
pub const VERTEX_ENTRY: &str = "shade_vertices";
/// The per-vertex entry points shading two and four points an invocation.
pub const VERTEX_X2_ENTRY: &str = "shade_vertices_x2";
pub const VERTEX_X4_ENTRY: &str = "shade_vertices_x4";
/// One pass of a per-vertex light loop split across passes, entry point
/// [`VERTEX_PASS_ENTRY`]; with f32 and with f16 normals.
pub const VERTEX_PASS: &str = vertex_module!("vertex_pass.wgsl", "vertex_normals_f32.wgsl");
pub const VERTEX_PASS_F16_NORMALS: &str =
    vertex_module!("vertex_pass.wgsl", "vertex_normals_f16.wgsl");
pub const VERTEX_PASS_ENTRY: &str = "shade_vertices_pass";
/// Points (items) a workgroup of every per-item kernel covers: as many
/// invocations at one point an invocation, half or a quarter at two or four. Must
/// match `VERTEX_WORKGROUP` in types.wgsl and the standalone modules' copies
/// (checked in tests/suite/shaders.rs).
pub const VERTEX_WORKGROUP: u32 = 256;

/// The per-texel kernel writing `rgba32float`, entry point [`TEXEL_ENTRY`].
pub const TEXEL_RGBA32F: &str = concat!(
    include_str!("../../shaders/types.wgsl"),
    include_str!("../../shaders/features.wgsl"),
    include_str!("../../shaders/lighting.wgsl"),
    include_str!("../../shaders/scene.wgsl"),
    include_str!("../../shaders/texel.wgsl"),
    include_str!("../../shaders/texel_rgba32f.wgsl"),
);
/// The per-texel kernel writing `rgba8unorm`.
pub const TEXEL_RGBA8: &str = concat!(
    include_str!("../../shaders/types.wgsl"),
    include_str!("../../shaders/features.wgsl"),
    include_str!("../../shaders/lighting.wgsl"),
    include_str!("../../shaders/scene.wgsl"),
    include_str!("../../shaders/texel.wgsl"),
    include_str!("../../shaders/texel_rgba8.wgsl"),
);
pub const TEXEL_ENTRY: &str = "shade_texels";
/// One pass of a per-texel light loop split across passes, entry point
/// [`TEXEL_PASS_ENTRY`]; writing `rgba32float` and `rgba8unorm`.
pub const TEXEL_PASS_RGBA32F: &str = concat!(
    include_str!("../../shaders/types.wgsl"),
    include_str!("../../shaders/features.wgsl"),
    include_str!("../../shaders/lighting.wgsl"),
    include_str!("../../shaders/scene.wgsl"),
    include_str!("../../shaders/texel.wgsl"),
    include_str!("../../shaders/texel_pass.wgsl"),
    include_str!("../../shaders/texel_rgba32f.wgsl"),
);
pub const TEXEL_PASS_RGBA8: &str = concat!(
    include_str!("../../shaders/types.wgsl"),
    include_str!("../../shaders/features.wgsl"),
    include_str!("../../shaders/lighting.wgsl"),
    include_str!("../../shaders/scene.wgsl"),
    include_str!("../../shaders/texel.wgsl"),
    include_str!("../../shaders/texel_pass.wgsl"),
    include_str!("../../shaders/texel_rgba8.wgsl"),
);
pub const TEXEL_PASS_ENTRY: &str = "shade_texels_pass";
/// The `override` that sets the texel workgroup's side.
pub const TEXEL_WORKGROUP_OVERRIDE: &str = "TEXEL_WORKGROUP";

/// The device-behaviour probe (`gpu::probe`), entry point [`PROBE_ENTRY`].
pub const PROBE: &str = concat!(
    include_str!("../../shaders/types.wgsl"),
    include_str!("../../shaders/features.wgsl"),
    include_str!("../../shaders/lighting.wgsl"),
    include_str!("../../shaders/probe.wgsl"),
);
pub const PROBE_ENTRY: &str = "probe";

/// The roofline probes (`gpu::roofline`): entry points [`ROOFLINE_COPY_ENTRY`] and
/// [`ROOFLINE_FMA_ENTRY`].
pub const ROOFLINE: &str = include_str!("../../shaders/roofline.wgsl");
pub const ROOFLINE_COPY_ENTRY: &str = "copy_items";
pub const ROOFLINE_FMA_ENTRY: &str = "fma_chain";
/// The `override` with the fma kernel's steps per item (32 flops each).
pub const ROOFLINE_FMA_STEPS: &str = "FMA_STEPS";

/// The culled per-vertex kernel (lights from each bin's list), entry point
/// [`LISTED_ENTRY`].
pub const LISTED: &str = concat!(
    include_str!("../../shaders/types.wgsl"),
    include_str!("../../shaders/features.wgsl"),
    include_str!("../../shaders/lighting.wgsl"),
    include_str!("../../shaders/scene.wgsl"),
    include_str!("../../shaders/listed.wgsl"),
);
pub const LISTED_ENTRY: &str = "shade_binned";
/// The per-texel culled kernel in the same module.
pub const TILED_ENTRY: &str = "shade_tiles";

/// The light-list builder (`cull`, through the light hierarchy): entry points
/// [`CULL_SEARCH_ENTRY`] and [`CULL_WRITE_ENTRY`].
pub const CULL_LISTS: &str = concat!(
    include_str!("../../shaders/types.wgsl"),
    include_str!("../../shaders/cull_lists.wgsl"),
);
pub const CULL_SEARCH_ENTRY: &str = "search_cuts";
pub const CULL_WRITE_ENTRY: &str = "write_lists";
/// Per-texel culling's tile bounds, in the same module.
pub const CULL_TILE_BOUNDS_ENTRY: &str = "tile_bounds";

/// Each WGSL builtin the kernels use, from a buffer (`validate --wgsl-builtins`),
/// entry point [`BUILTINS_ENTRY`], the builtin chosen by [`BUILTINS_OVERRIDE`].
pub const BUILTINS: &str = include_str!("../../shaders/builtins.wgsl");
pub const BUILTINS_ENTRY: &str = "eval_builtin";
pub const BUILTINS_OVERRIDE: &str = "BUILTIN";

/// The modules of [`ALL`] that need `wgpu::Features::SUBGROUP` (naga's
/// `Capabilities::SUBGROUP`).
pub const NEEDS_SUBGROUPS: &[&str] = &["vertex_subgroups", "vertex_f16_normals_subgroups"];

/// Every complete shader module the crate ships: (name, source).
pub const ALL: &[(&str, &str)] = &[
    ("builtins", BUILTINS),
    ("vertex", VERTEX),
    ("vertex_f16_normals", VERTEX_F16_NORMALS),
    ("vertex_subgroups", VERTEX_SUBGROUPS),
    ("vertex_f16_normals_subgroups", VERTEX_F16_NORMALS_SUBGROUPS),
    ("vertex_pass", VERTEX_PASS),
    ("vertex_pass_f16_normals", VERTEX_PASS_F16_NORMALS),
    ("texel_rgba32f", TEXEL_RGBA32F),
    ("texel_rgba8", TEXEL_RGBA8),
    ("texel_pass_rgba32f", TEXEL_PASS_RGBA32F),
    ("texel_pass_rgba8", TEXEL_PASS_RGBA8),
    ("probe", PROBE),
    ("roofline", ROOFLINE),
    ("listed", LISTED),
    ("cull_lists", CULL_LISTS),
    ("gbuffer", GBUFFER),
];

/// The modules built from the lighting sources (they set every feature override).
pub const LIGHTING_KERNELS: &[(&str, &str)] = &[
    ("vertex", VERTEX),
    ("vertex_f16_normals", VERTEX_F16_NORMALS),
    ("vertex_subgroups", VERTEX_SUBGROUPS),
    ("vertex_pass", VERTEX_PASS),
    ("texel_rgba32f", TEXEL_RGBA32F),
    ("texel_rgba8", TEXEL_RGBA8),
    ("texel_pass_rgba32f", TEXEL_PASS_RGBA32F),
    ("probe", PROBE),
    ("listed", LISTED),
];

/// What lightbench puts before a user's light function: the kernels' types,
/// overrides, lighting functions and scene bindings, then the interface
/// (`shaders/user_types.wgsl`).
pub const USER_PREFIX: &str = concat!(
    include_str!("../../shaders/types.wgsl"),
    include_str!("../../shaders/features.wgsl"),
    include_str!("../../shaders/lighting.wgsl"),
    include_str!("../../shaders/scene.wgsl"),
    include_str!("../../shaders/user_types.wgsl"),
);
/// The interface alone, as users read it.
pub const USER_TYPES: &str = include_str!("../../shaders/user_types.wgsl");
/// What follows a user's light function: the harness kernel, entry point
/// [`USER_ENTRY`].
pub const USER_HARNESS: &str = include_str!("../../shaders/user_vertex.wgsl");
pub const USER_ENTRY: &str = "shade_user";
/// The function a user's file defines.
pub const USER_FUNCTION: &str = "user_light";

/// The G-buffer rasterization pass (`gpu::raster`): entry points
/// [`GBUFFER_VERTEX_ENTRY`] and [`GBUFFER_FRAGMENT_ENTRY`].
pub const GBUFFER: &str = include_str!("../../shaders/gbuffer.wgsl");
pub const GBUFFER_VERTEX_ENTRY: &str = "gbuffer_vertex";
pub const GBUFFER_FRAGMENT_ENTRY: &str = "gbuffer_fragment";
