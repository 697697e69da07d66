//! Every per-device choice the gpu backend makes, as data: [`DeviceTuning`].
//!
//! Each choice changes only the cost, never the colors (each is tested bit for
//! bit both ways). The defaults come from the adapter: llvmpipe by Mesa version,
//! where each was measured (docs/measurements.md, "Each driver's differences"
//! and "Choices that rest on a measurement"), and one stated default for every
//! other device, which no real GPU has measured yet. `LIGHTBENCH_TUNING`
//! overrides any of them for experiments (`name=value`, comma-separated; the
//! names are [`DeviceTuning::NAMES`]), and `lightbench adapters` and every
//! report print the tuning in effect.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::kernel::wgsl;

/// The environment variable that overrides the defaults.
pub const TUNING_VAR: &str = "LIGHTBENCH_TUNING";

/// Upper bound on points per chunk by default. 4 Mi points is 64 MiB per
/// buffer: large enough that per-chunk overhead is negligible, small enough to
/// bound staging memory.
pub const DEFAULT_MAX_CHUNK_POINTS: usize = 1 << 22;

/// The per-device choices of the gpu backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct DeviceTuning {
    /// Points an invocation of the per-vertex kernel shades (1, 2 or 4).
    pub vertex_points: u32,
    /// The precise variant's range checks as selects (`BRANCH_FREE_RANGES`).
    pub branch_free_ranges: bool,
    /// The per-texel kernel's surface test as a select (`BRANCH_FREE_TEXELS`).
    pub branch_free_texels: bool,
    /// The smallest job (points or texels) whose specialized kernels spell their
    /// light loops out past 8 lights of a kind (`wgsl::unroll_tier`).
    pub spell_out_min_items: usize,
    /// The per-vertex kernels' index from subgroup builtins, not the global id.
    pub subgroup_index: bool,
    /// The one-pass per-vertex kernels read their points from textures.
    pub texture_inputs: bool,
    /// The most points one dispatch's buffers hold.
    pub max_chunk_points: usize,
}

/// What the tuning is chosen from: the adapter and what its device offers.
pub struct DeviceTraits<'a> {
    pub info: &'a wgpu::AdapterInfo,
    pub features: wgpu::Features,
    pub limits: &'a wgpu::Limits,
}

impl DeviceTuning {
    /// Every field's name, as `LIGHTBENCH_TUNING` and the printed table spell it.
    pub const NAMES: [&'static str; 7] = [
        "vertex_points",
        "branch_free_ranges",
        "branch_free_texels",
        "spell_out_min_items",
        "subgroup_index",
        "texture_inputs",
        "max_chunk_points",
    ];

    /// The defaults for a device.
    ///
    /// - llvmpipe before Mesa 25 runs both sides of a divergent branch and loads
    ///   storage buffers lane by lane: selects for the range checks and the texel
    ///   surface test, points from textures (where a texture row of
    ///   `wgsl::VERTEX_TEXTURE_WIDTH` fits), and light loops spelled out past 8
    ///   only from `wgsl::SPELL_OUT_MIN_ITEMS`, since its larger kernels cost a
    ///   few milliseconds more a dispatch.
    /// - llvmpipe of any version computes `global_invocation_id` with a division
    ///   a lane and has full subgroups of one size: the subgroup index, where the
    ///   device has `Features::SUBGROUP`.
    /// - Every other device: branches, storage buffers, the global id, loops
    ///   spelled out from `wgsl::SPELL_OUT_MIN_ITEMS_ELSEWHERE`. A real GPU's
    ///   hardware ids are free and its subgroups need not be full.
    /// - Everywhere: one point an invocation (more cost build time a short run
    ///   pays many times over) and chunks of `DEFAULT_MAX_CHUNK_POINTS`.
    pub fn defaults(device: &DeviceTraits) -> DeviceTuning {
        let info = device.info;
        let old_llvmpipe = llvmpipe_before_mesa_25(&info.name, &info.driver_info);
        let llvmpipe = info.name.starts_with("llvmpipe");
        DeviceTuning {
            vertex_points: 1,
            branch_free_ranges: old_llvmpipe,
            branch_free_texels: old_llvmpipe,
            spell_out_min_items: if old_llvmpipe {
                wgsl::SPELL_OUT_MIN_ITEMS
            } else {
                wgsl::SPELL_OUT_MIN_ITEMS_ELSEWHERE
            },
            subgroup_index: llvmpipe && device.features.contains(wgpu::Features::SUBGROUP),
            texture_inputs: old_llvmpipe && holds_texture_rows(device.limits),
            max_chunk_points: DEFAULT_MAX_CHUNK_POINTS,
        }
    }

    /// The defaults of each class of device the defaults tell apart: llvmpipe
    /// before Mesa 25, llvmpipe from Mesa 25, and every other device (with
    /// WebGPU's default limits and no subgroups). Together they select every
    /// module variant a device can get.
    pub fn classes() -> [(&'static str, DeviceTuning); 3] {
        let limits = wgpu::Limits::default();
        let of = |name: &str, driver: &str, features| {
            let info = wgpu::AdapterInfo {
                name: name.into(),
                driver_info: driver.into(),
                ..wgpu::AdapterInfo::new(wgpu::DeviceType::Cpu, wgpu::Backend::Vulkan)
            };
            DeviceTuning::defaults(&DeviceTraits {
                info: &info,
                features,
                limits: &limits,
            })
        };
        let sub = wgpu::Features::SUBGROUP;
        [
            (
                "llvmpipe before Mesa 25",
                of("llvmpipe", "Mesa 22.3.6", sub),
            ),
            ("llvmpipe from Mesa 25", of("llvmpipe", "Mesa 25.0.7", sub)),
            ("any other device", of("a GPU", "", wgpu::Features::empty())),
        ]
    }

    /// The defaults with `LIGHTBENCH_TUNING`'s overrides applied.
    pub fn from_env(device: &DeviceTraits) -> Result<DeviceTuning> {
        let tuning = DeviceTuning::defaults(device);
        match std::env::var(TUNING_VAR) {
            Ok(spec) => tuning.with_overrides(&spec, device),
            Err(_) => Ok(tuning),
        }
    }

    /// `spec`'s `name=value` pairs applied. A name or value it cannot take, or a
    /// choice the device cannot honour, is bad input naming the variable.
    pub fn with_overrides(mut self, spec: &str, device: &DeviceTraits) -> Result<DeviceTuning> {
        let bad = |msg: String| Error::input("environment", TUNING_VAR, msg);
        for pair in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (name, value) = pair
                .split_once('=')
                .ok_or_else(|| bad(format!("{pair:?}: expected name=value")))?;
            let (name, value) = (name.trim(), value.trim());
            let flag =
                || parse_flag(value).ok_or_else(|| bad(format!("{name}: {value:?} is not on/off")));
            let count = || {
                value
                    .parse::<usize>()
                    .ok()
                    .filter(|n| *n > 0)
                    .ok_or_else(|| bad(format!("{name}: {value:?} is not a positive whole number")))
            };
            match name {
                "vertex_points" => {
                    self.vertex_points = match value {
                        "1" | "2" | "4" => value.parse().unwrap(),
                        _ => return Err(bad(format!("vertex_points: {value:?} is not 1, 2 or 4"))),
                    }
                }
                "branch_free_ranges" => self.branch_free_ranges = flag()?,
                "branch_free_texels" => self.branch_free_texels = flag()?,
                "spell_out_min_items" => self.spell_out_min_items = count()?,
                "subgroup_index" => self.subgroup_index = flag()?,
                "texture_inputs" => self.texture_inputs = flag()?,
                "max_chunk_points" => self.max_chunk_points = count()?,
                _ => {
                    return Err(bad(format!(
                        "{name:?} is not a tuning (one of {})",
                        DeviceTuning::NAMES.join(", ")
                    )))
                }
            }
        }
        if self.subgroup_index && !device.features.contains(wgpu::Features::SUBGROUP) {
            return Err(bad("subgroup_index: this device has no subgroups".into()));
        }
        if self.texture_inputs && !holds_texture_rows(device.limits) {
            return Err(bad(format!(
                "texture_inputs: this device's textures are under {} texels a side",
                wgsl::VERTEX_TEXTURE_WIDTH
            )));
        }
        Ok(self)
    }

    /// The overrides every lighting pipeline gets from the device: the forms of
    /// its data-dependent branches.
    pub fn branch_form_overrides(&self) -> [(&'static str, f64); 2] {
        let flag = |on: bool| if on { 1.0 } else { 0.0 };
        [
            ("BRANCH_FREE_RANGES", flag(self.branch_free_ranges)),
            ("BRANCH_FREE_TEXELS", flag(self.branch_free_texels)),
        ]
    }

    /// `(name, value)` of every field, in [`DeviceTuning::NAMES`]' order.
    pub fn rows(&self) -> [(&'static str, String); 7] {
        let on = |b: bool| if b { "on" } else { "off" }.to_string();
        let [a, b, c, d, e, f, g] = DeviceTuning::NAMES;
        [
            (a, self.vertex_points.to_string()),
            (b, on(self.branch_free_ranges)),
            (c, on(self.branch_free_texels)),
            (d, self.spell_out_min_items.to_string()),
            (e, on(self.subgroup_index)),
            (f, on(self.texture_inputs)),
            (g, self.max_chunk_points.to_string()),
        ]
    }

    /// One line: `name=value` for every field.
    pub fn describe(&self) -> String {
        let rows: Vec<String> = self
            .rows()
            .iter()
            .map(|(n, v)| format!("{n}={v}"))
            .collect();
        format!("tuning {}", rows.join(" "))
    }
}

fn parse_flag(value: &str) -> Option<bool> {
    match value {
        "on" | "1" | "true" | "yes" => Some(true),
        "off" | "0" | "false" | "no" => Some(false),
        _ => None,
    }
}

/// llvmpipe from a Mesa release before 25, by adapter name and driver string:
/// the driver whose compiler several of the kernels' forms are chosen for.
pub(super) fn llvmpipe_before_mesa_25(name: &str, driver_info: &str) -> bool {
    name.starts_with("llvmpipe") && mesa_major(driver_info).is_some_and(|m| m < 25)
}

/// The major version in a driver string such as "Mesa 22.3.6 (LLVM 15.0.6)".
fn mesa_major(driver_info: &str) -> Option<u32> {
    let rest = driver_info.split("Mesa ").nth(1)?;
    rest.split('.').next()?.trim().parse().ok()
}

/// Whether a device's 2-D textures hold a row of `wgsl::VERTEX_TEXTURE_WIDTH`.
pub(super) fn holds_texture_rows(limits: &wgpu::Limits) -> bool {
    limits.max_texture_dimension_2d >= wgsl::VERTEX_TEXTURE_WIDTH
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(name: &str, driver_info: &str) -> wgpu::AdapterInfo {
        wgpu::AdapterInfo {
            name: name.into(),
            driver_info: driver_info.into(),
            ..wgpu::AdapterInfo::new(wgpu::DeviceType::Cpu, wgpu::Backend::Vulkan)
        }
    }

    const LP: &str = "llvmpipe (LLVM 15.0.6, 256 bits)";

    fn tuning_of(
        info: &wgpu::AdapterInfo,
        features: wgpu::Features,
        limits: &wgpu::Limits,
    ) -> DeviceTuning {
        DeviceTuning::defaults(&DeviceTraits {
            info,
            features,
            limits,
        })
    }

    #[test]
    fn the_mesa_major_version_is_read_from_the_driver_string() {
        assert_eq!(mesa_major("Mesa 22.3.6 (LLVM 15.0.6)"), Some(22));
        assert_eq!(mesa_major("Mesa 25.0.7-1~bpo12+1 (LLVM 15.0.6)"), Some(25));
        assert_eq!(mesa_major("535.104.05"), None);
        assert_eq!(mesa_major(""), None);
    }

    #[test]
    fn only_llvmpipe_before_mesa_25_is_the_old_driver() {
        assert!(llvmpipe_before_mesa_25(LP, "Mesa 22.3.6 (LLVM 15.0.6)"));
        assert!(!llvmpipe_before_mesa_25(LP, "Mesa 25.0.7 (LLVM 15.0.6)"));
        assert!(!llvmpipe_before_mesa_25(LP, "an unknown driver"));
        assert!(!llvmpipe_before_mesa_25(
            "SwiftShader Device",
            "Mesa 22.3.6"
        ));
        assert!(!llvmpipe_before_mesa_25(
            "AMD Radeon RX 7600 (RADV NAVI33)",
            "Mesa 24.2.8"
        ));
        assert!(!llvmpipe_before_mesa_25("NVIDIA H100", "535.104.05"));
    }

    #[test]
    fn each_driver_gets_its_measured_defaults() {
        let limits = wgpu::Limits::default();
        let sub = wgpu::Features::SUBGROUP;
        let old = tuning_of(&info(LP, "Mesa 22.3.6 (LLVM 15.0.6)"), sub, &limits);
        assert!(old.branch_free_ranges && old.branch_free_texels && old.texture_inputs);
        assert!(old.subgroup_index);
        assert_eq!(old.spell_out_min_items, wgsl::SPELL_OUT_MIN_ITEMS);
        let new = tuning_of(&info(LP, "Mesa 25.0.7 (LLVM 15.0.6)"), sub, &limits);
        assert!(!new.branch_free_ranges && !new.branch_free_texels && !new.texture_inputs);
        assert!(new.subgroup_index);
        assert_eq!(new.spell_out_min_items, wgsl::SPELL_OUT_MIN_ITEMS_ELSEWHERE);
        let real = tuning_of(&info("NVIDIA H100", "535.104.05"), sub, &limits);
        assert!(!real.subgroup_index && !real.texture_inputs && !real.branch_free_ranges);
        for t in [old, new, real] {
            assert_eq!(
                (t.vertex_points, t.max_chunk_points),
                (1, DEFAULT_MAX_CHUNK_POINTS)
            );
        }
        // Without subgroups or a texture row, those stay off.
        let small = wgpu::Limits {
            max_texture_dimension_2d: wgsl::VERTEX_TEXTURE_WIDTH - 1,
            ..limits
        };
        let bare = tuning_of(&info(LP, "Mesa 22.3.6"), wgpu::Features::empty(), &small);
        assert!(!bare.subgroup_index && !bare.texture_inputs && bare.branch_free_ranges);
    }

    #[test]
    fn overrides_set_each_field_and_refuse_what_they_cannot() {
        let limits = wgpu::Limits::default();
        let i = info("NVIDIA H100", "535.104.05");
        let device = DeviceTraits {
            info: &i,
            features: wgpu::Features::empty(),
            limits: &limits,
        };
        let t = DeviceTuning::defaults(&device)
            .with_overrides(
                "vertex_points=4, branch_free_ranges=on,branch_free_texels=1,spell_out_min_items=7,texture_inputs=yes,max_chunk_points=1000",
                &device,
            )
            .unwrap();
        assert_eq!(t.vertex_points, 4);
        assert!(t.branch_free_ranges && t.branch_free_texels && t.texture_inputs);
        assert_eq!((t.spell_out_min_items, t.max_chunk_points), (7, 1000));
        assert!(t
            .describe()
            .contains("vertex_points=4 branch_free_ranges=on"));
        for bad in [
            "vertex_points=3",
            "branch_free_ranges=maybe",
            "spell_out_min_items=0",
            "unrolled=on",
            "texture_inputs",
            "subgroup_index=on",
        ] {
            let e = DeviceTuning::defaults(&device)
                .with_overrides(bad, &device)
                .unwrap_err();
            assert!(e.to_string().contains(TUNING_VAR), "{bad}: {e}");
            assert_eq!(e.exit_code(), 2, "{bad}");
        }
    }
}
