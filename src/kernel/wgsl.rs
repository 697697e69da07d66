//! The only place WGSL text is assembled. Plain WGSL joined with `concat!`, so every
//! string shipped to the device is valid WGSL as is (validated by `tests/suite/shaders.rs`).

/// Shared struct definitions and constants (mirrors `gpu_types`).
pub const TYPES: &str = include_str!("../../shaders/types.wgsl");
/// The specialization overrides (set from `features::Features`).
pub const FEATURES: &str = include_str!("../../shaders/features.wgsl");
/// The lighting model's pure functions (mirrored by `cpu`).
pub const LIGHTING: &str = include_str!("../../shaders/lighting.wgsl");
/// Scene bindings and the light loop.
pub const SCENE: &str = include_str!("../../shaders/scene.wgsl");

/// The sources every lighting kernel starts with: types, overrides, the lighting
/// functions, the scene's bindings and light loops, and the loops' spelled-out
/// part for up to 8, 16 or 32 lights of a kind (`$unrolled`, [`unroll_tier`]).
macro_rules! lighting_prefix {
    ($unrolled:literal) => {
        concat!(
            include_str!("../../shaders/types.wgsl"),
            include_str!("../../shaders/features.wgsl"),
            include_str!("../../shaders/lighting.wgsl"),
            include_str!("../../shaders/scene.wgsl"),
            include_str!(concat!("../../shaders/", $unrolled)),
        )
    };
}

/// The per-vertex kernel's sources with one entry-point file (global-id or
/// subgroup index, or the split loop's pass), one input file (storage buffers
/// with f32 or f16 normals, or textures) and one unrolling tier.
macro_rules! vertex_module {
    ($entries:literal, $inputs:literal) => {
        vertex_module!($entries, $inputs, "unrolled_8.wgsl")
    };
    ($entries:literal, $inputs:literal, $unrolled:literal) => {
        concat!(
            lighting_prefix!($unrolled),
            include_str!("../../shaders/vertex.wgsl"),
            include_str!(concat!("../../shaders/", $entries)),
            include_str!(concat!("../../shaders/", $inputs)),
        )
    };
}

/// The per-texel kernel's sources with one output format and one unrolling tier.
macro_rules! texel_module {
    ($output:literal) => {
        texel_module!($output, "unrolled_8.wgsl")
    };
    ($output:literal, $unrolled:literal) => {
        concat!(
            lighting_prefix!($unrolled),
            include_str!("../../shaders/texel.wgsl"),
            include_str!(concat!("../../shaders/", $output)),
        )
    };
}

/// The light counts a specialized kernel can spell out, one module each
/// ([`VERTEX_UNROLLED`], [`TEXEL_UNROLLED`]): [`unroll_tier`] picks one.
pub const UNROLL_TIERS: [u32; 3] = [8, 16, 32];

/// The most light calls one invocation spells out: build time grows with them
/// (Mesa 22.3, cold shader cache, one point an invocation, pipeline and first
/// dispatch together: about 0.25 s at 8, 0.4 s at 16, 0.9 s at 32;
/// docs/commands.md, "Device tuning").
pub const MAX_SPELLED_LIGHTS: u32 = 32;

/// The fewest points or texels a job needs for its light loops to be spelled out
/// past 8 lights of a kind on llvmpipe before Mesa 25, whose larger kernels cost
/// a few milliseconds more a dispatch (`Gpu::spell_out_min_items`). Smaller jobs
/// keep the 8-light tier; they would not pay back the longer build either (a
/// test suite builds hundreds of them).
pub const SPELL_OUT_MIN_ITEMS: usize = 1 << 19;
/// The same on every other device.
pub const SPELL_OUT_MIN_ITEMS_ELSEWHERE: usize = 1 << 16;

/// The unrolling tier (an index into [`UNROLL_TIERS`]) of a kernel over `items`
/// points or texels: 0 for the uber kernel (`features` None, no specialized loops)
/// and for fewer than `min_items` items (`Gpu::spell_out_min_items`); else the smallest tier that
/// holds every kind of at most 32 lights, where that tier times `points` (points
/// an invocation) is at most [`MAX_SPELLED_LIGHTS`], and 0 where none is. Kinds of
/// more lights loop, whatever the tier.
pub fn unroll_tier(
    features: Option<&crate::kernel::features::Features>,
    points: u32,
    items: usize,
    min_items: usize,
) -> usize {
    let Some(f) = features.filter(|_| items >= min_items) else {
        return 0;
    };
    let last = UNROLL_TIERS[UNROLL_TIERS.len() - 1];
    let widest = f
        .counts
        .iter()
        .copied()
        .filter(|&n| n <= last)
        .max()
        .unwrap_or(0);
    UNROLL_TIERS
        .iter()
        .position(|&t| t >= widest && t * points.max(1) <= MAX_SPELLED_LIGHTS)
        .unwrap_or(0)
}

/// One tier's row of [`VERTEX_UNROLLED`]: every index form and input form.
macro_rules! vertex_tier {
    ($unrolled:literal) => {
        [
            vertex_module!("vertex_entries.wgsl", "vertex_inputs_f32.wgsl", $unrolled),
            vertex_module!("vertex_entries.wgsl", "vertex_inputs_f16.wgsl", $unrolled),
            vertex_module!(
                "vertex_entries_subgroups.wgsl",
                "vertex_inputs_f32.wgsl",
                $unrolled
            ),
            vertex_module!(
                "vertex_entries_subgroups.wgsl",
                "vertex_inputs_f16.wgsl",
                $unrolled
            ),
            vertex_module!(
                "vertex_entries.wgsl",
                "vertex_inputs_textures.wgsl",
                $unrolled
            ),
            vertex_module!(
                "vertex_entries_subgroups.wgsl",
                "vertex_inputs_textures.wgsl",
                $unrolled
            ),
        ]
    };
}

/// The per-vertex kernels for each tier of [`UNROLL_TIERS`], by column
/// ([`vertex_column`]): points from storage buffers with f32 normals and with
/// f16 normals (the fast variant's), the same two indexed by subgroup builtins
/// (they need `wgpu::Features::SUBGROUP`; used on llvmpipe, `gpu::vertex`), and
/// points from textures (either normal format), indexed by global id and by
/// subgroup. Entry points [`VERTEX_ENTRY`], `_x2` and `_x4`.
pub const VERTEX_UNROLLED: [[&str; 6]; 3] = [
    vertex_tier!("unrolled_8.wgsl"),
    vertex_tier!("unrolled_16.wgsl"),
    vertex_tier!("unrolled_32.wgsl"),
];

/// The column of [`VERTEX_UNROLLED`] for f16 normals or not, a subgroup index
/// or not, and points from textures or from storage buffers.
pub fn vertex_column(f16_normals: bool, subgroups: bool, textures: bool) -> usize {
    if textures {
        4 + usize::from(subgroups)
    } else {
        usize::from(f16_normals) + 2 * usize::from(subgroups)
    }
}

/// The per-vertex kernel at 8 lights, points from buffers with f32 normals.
pub const VERTEX: &str = VERTEX_UNROLLED[0][0];
/// The same reading f16 normals (the fast variant's).
pub const VERTEX_F16_NORMALS: &str = VERTEX_UNROLLED[0][1];
/// [`VERTEX`] with its entry points indexed by subgroup builtins.
pub const VERTEX_SUBGROUPS: &str = VERTEX_UNROLLED[0][2];
/// [`VERTEX_F16_NORMALS`] indexed by subgroup builtins.
pub const VERTEX_F16_NORMALS_SUBGROUPS: &str = VERTEX_UNROLLED[0][3];
/// [`VERTEX`] reading its points from textures.
pub const VERTEX_TEXTURES: &str = VERTEX_UNROLLED[0][4];
/// Texels a row of the per-vertex input textures (`VERTEX_TEXTURE_WIDTH` in
/// types.wgsl; checked in tests/suite/shaders.rs).
pub const VERTEX_TEXTURE_WIDTH: u32 = 4096;
pub const VERTEX_ENTRY: &str = "shade_vertices";
/// The per-vertex entry points shading two and four points an invocation.
pub const VERTEX_X2_ENTRY: &str = "shade_vertices_x2";
pub const VERTEX_X4_ENTRY: &str = "shade_vertices_x4";
/// One pass of a per-vertex light loop split across passes, entry point
/// [`VERTEX_PASS_ENTRY`]; with f32 and with f16 normals.
pub const VERTEX_PASS: &str = vertex_module!("vertex_pass.wgsl", "vertex_inputs_f32.wgsl");
pub const VERTEX_PASS_F16_NORMALS: &str =
    vertex_module!("vertex_pass.wgsl", "vertex_inputs_f16.wgsl");
pub const VERTEX_PASS_ENTRY: &str = "shade_vertices_pass";
/// Points (items) a workgroup of every per-item kernel covers: as many
/// invocations at one point an invocation, half or a quarter at two or four. Must
/// match `VERTEX_WORKGROUP` in types.wgsl and the standalone modules' copies
/// (checked in tests/suite/shaders.rs).
pub const VERTEX_WORKGROUP: u32 = 256;

/// The per-texel kernel writing `rgba32float`, entry point [`TEXEL_ENTRY`].
pub const TEXEL_RGBA32F: &str = texel_module!("texel_rgba32f.wgsl");
/// The per-texel kernel writing `rgba8unorm`.
pub const TEXEL_RGBA8: &str = texel_module!("texel_rgba8.wgsl");
/// [`TEXEL_RGBA32F`] and [`TEXEL_RGBA8`] for each tier of [`UNROLL_TIERS`].
pub const TEXEL_UNROLLED: [[&str; 2]; 3] = [
    [TEXEL_RGBA32F, TEXEL_RGBA8],
    [
        texel_module!("texel_rgba32f.wgsl", "unrolled_16.wgsl"),
        texel_module!("texel_rgba8.wgsl", "unrolled_16.wgsl"),
    ],
    [
        texel_module!("texel_rgba32f.wgsl", "unrolled_32.wgsl"),
        texel_module!("texel_rgba8.wgsl", "unrolled_32.wgsl"),
    ],
];
pub const TEXEL_ENTRY: &str = "shade_texels";
/// One pass of a per-texel light loop split across passes, entry point
/// [`TEXEL_PASS_ENTRY`]; writing `rgba32float` and `rgba8unorm`.
pub const TEXEL_PASS_RGBA32F: &str = concat!(
    lighting_prefix!("unrolled_8.wgsl"),
    include_str!("../../shaders/texel.wgsl"),
    include_str!("../../shaders/texel_pass.wgsl"),
    include_str!("../../shaders/texel_rgba32f.wgsl"),
);
pub const TEXEL_PASS_RGBA8: &str = concat!(
    lighting_prefix!("unrolled_8.wgsl"),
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

/// The roofline probes (`gpu::roofline`): entry points [`ROOFLINE_COPY_ENTRY`]
/// (or, from textures, [`ROOFLINE_COPY_TEXELS_ENTRY`]) and [`ROOFLINE_FMA_ENTRY`].
pub const ROOFLINE: &str = include_str!("../../shaders/roofline.wgsl");
pub const ROOFLINE_COPY_ENTRY: &str = "copy_items";
pub const ROOFLINE_COPY_TEXELS_ENTRY: &str = "copy_texels";
pub const ROOFLINE_FMA_ENTRY: &str = "fma_chain";
/// The `override` with the fma kernel's steps per item (32 flops each).
pub const ROOFLINE_FMA_STEPS: &str = "FMA_STEPS";

/// The culled per-vertex kernel (lights from each bin's list), entry point
/// [`LISTED_ENTRY`].
pub const LISTED: &str = concat!(
    lighting_prefix!("unrolled_8.wgsl"),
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
/// `BUILTIN` takes the codes below this, one a builtin (`study::builtins`).
pub const BUILTIN_CODES: u32 = 13;

/// The modules of [`ALL`] that need `wgpu::Features::SUBGROUP` (naga's
/// `Capabilities::SUBGROUP`).
pub const NEEDS_SUBGROUPS: &[&str] = &[
    "vertex_subgroups",
    "vertex_f16_normals_subgroups",
    "vertex_subgroups_unrolled_16",
    "vertex_f16_normals_subgroups_unrolled_16",
    "vertex_subgroups_unrolled_32",
    "vertex_f16_normals_subgroups_unrolled_32",
    "vertex_textures_subgroups",
    "vertex_textures_subgroups_unrolled_16",
    "vertex_textures_subgroups_unrolled_32",
];

/// Every complete shader module the crate ships: (name, source).
pub const ALL: &[(&str, &str)] = &[
    ("builtins", BUILTINS),
    ("vertex", VERTEX),
    ("vertex_f16_normals", VERTEX_F16_NORMALS),
    ("vertex_subgroups", VERTEX_SUBGROUPS),
    ("vertex_f16_normals_subgroups", VERTEX_F16_NORMALS_SUBGROUPS),
    ("vertex_textures", VERTEX_TEXTURES),
    ("vertex_textures_subgroups", VERTEX_UNROLLED[0][5]),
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
    ("vertex_unrolled_16", VERTEX_UNROLLED[1][0]),
    ("vertex_f16_normals_unrolled_16", VERTEX_UNROLLED[1][1]),
    ("vertex_subgroups_unrolled_16", VERTEX_UNROLLED[1][2]),
    (
        "vertex_f16_normals_subgroups_unrolled_16",
        VERTEX_UNROLLED[1][3],
    ),
    ("vertex_textures_unrolled_16", VERTEX_UNROLLED[1][4]),
    (
        "vertex_textures_subgroups_unrolled_16",
        VERTEX_UNROLLED[1][5],
    ),
    ("vertex_unrolled_32", VERTEX_UNROLLED[2][0]),
    ("vertex_f16_normals_unrolled_32", VERTEX_UNROLLED[2][1]),
    ("vertex_subgroups_unrolled_32", VERTEX_UNROLLED[2][2]),
    (
        "vertex_f16_normals_subgroups_unrolled_32",
        VERTEX_UNROLLED[2][3],
    ),
    ("vertex_textures_unrolled_32", VERTEX_UNROLLED[2][4]),
    (
        "vertex_textures_subgroups_unrolled_32",
        VERTEX_UNROLLED[2][5],
    ),
    ("texel_rgba32f_unrolled_16", TEXEL_UNROLLED[1][0]),
    ("texel_rgba8_unrolled_16", TEXEL_UNROLLED[1][1]),
    ("texel_rgba32f_unrolled_32", TEXEL_UNROLLED[2][0]),
    ("texel_rgba8_unrolled_32", TEXEL_UNROLLED[2][1]),
];

/// The modules built from the lighting sources (they set every feature override).
pub const LIGHTING_KERNELS: &[(&str, &str)] = &[
    ("vertex", VERTEX),
    ("vertex_f16_normals", VERTEX_F16_NORMALS),
    ("vertex_subgroups", VERTEX_SUBGROUPS),
    ("vertex_textures", VERTEX_TEXTURES),
    ("vertex_pass", VERTEX_PASS),
    ("texel_rgba32f", TEXEL_RGBA32F),
    ("texel_rgba8", TEXEL_RGBA8),
    ("texel_pass_rgba32f", TEXEL_PASS_RGBA32F),
    ("probe", PROBE),
    ("listed", LISTED),
    ("vertex_unrolled_32", VERTEX_UNROLLED[2][0]),
    ("texel_rgba32f_unrolled_16", TEXEL_UNROLLED[1][0]),
];

/// What lightbench puts before a user's light function: the kernels' types,
/// overrides, lighting functions and scene bindings, then the interface
/// (`shaders/user_types.wgsl`).
pub const USER_PREFIX: &str = concat!(
    lighting_prefix!("unrolled_8.wgsl"),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::features::Features;

    fn tier(counts: [u32; 3], points: u32) -> u32 {
        let mut f = Features::of(&crate::input::builtin::default_scene());
        f.counts = counts;
        UNROLL_TIERS[unroll_tier(Some(&f), points, SPELL_OUT_MIN_ITEMS, SPELL_OUT_MIN_ITEMS)]
    }

    #[test]
    fn the_smallest_tier_that_holds_the_largest_spelled_out_kind() {
        assert_eq!(
            UNROLL_TIERS[unroll_tier(None, 1, 1 << 20, 1 << 16)],
            8,
            "the uber kernel"
        );
        let mut f = Features::of(&crate::input::builtin::default_scene());
        f.counts = [16, 0, 0];
        let small = unroll_tier(Some(&f), 1, (1 << 16) - 1, 1 << 16);
        assert_eq!(UNROLL_TIERS[small], 8, "a small job");
        assert_eq!(tier([0, 0, 0], 1), 8);
        assert_eq!(tier([8, 8, 8], 1), 8);
        assert_eq!(tier([9, 0, 0], 1), 16);
        assert_eq!(tier([1, 16, 2], 1), 16);
        assert_eq!(tier([0, 0, 17], 1), 32);
        assert_eq!(tier([32, 1, 0], 1), 32);
        // A kind past the largest tier loops; the others still get theirs.
        assert_eq!(tier([33, 0, 0], 1), 8);
        assert_eq!(tier([40, 12, 0], 1), 16);
        // Tier times points an invocation within MAX_SPELLED_LIGHTS, else the loop.
        assert_eq!(tier([12, 0, 0], 2), 16);
        assert_eq!(tier([17, 0, 0], 2), 8);
        assert_eq!(tier([9, 0, 0], 4), 8);
        assert_eq!(tier([8, 0, 0], 4), 8);
    }

    #[test]
    fn every_tier_spells_out_as_many_lights_as_it_says() {
        for (i, t) in UNROLL_TIERS.iter().enumerate() {
            let module = VERTEX_UNROLLED[i][0];
            assert!(
                module.contains(&format!("const UNROLLED_LIGHTS: u32 = {t}u;")),
                "tier {t}"
            );
            let blocks = module.matches("    point_block(color, s, ").count() as u32;
            assert_eq!(blocks * 8, *t, "tier {t}: point blocks");
        }
    }
}
