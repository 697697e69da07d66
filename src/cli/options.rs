//! Argument groups and value types the commands share.

use super::*;
use clap::builder::TypedValueParser;
use clap::{Args, ValueEnum};
use lightbench::eval::{Backend, Domain};
use lightbench::gpu::{AdapterChoice, NormalFormat, TexelOptions, VertexPoints};
use lightbench::kernel::features::{Kernel, Numerics, Variant};
use lightbench::scene::Preset;
use lightbench::Error;
use lightbench::Gpu;
use std::path::PathBuf;

/// Real inputs: a mesh's vertices as the points, and the system whose models apply.
#[derive(Args)]
pub(crate) struct MeshArgs {
    /// An OBJ mesh: its vertices are the points (positions and normals; vertices
    /// without normals get area-weighted ones from the faces).
    #[arg(long, conflicts_with = "gltf")]
    pub(crate) mesh: Option<PathBuf>,
    /// A glTF 2.0 file (.gltf or .glb): its meshes (node transforms applied) are
    /// the points, its KHR_lights_punctual lights join the scene's, its first
    /// camera replaces the scene's, and the gltf preset applies unless the scene
    /// or --preset names another. --scene is optional with it.
    #[arg(long)]
    pub(crate) gltf: Option<PathBuf>,
    /// Evaluate with this system's light models in place of the scene's `preset`
    /// (lecture, opengl, learnopengl, gltf, filament, bevy, threejs).
    #[arg(long, value_parser = lightbench::input::args::preset)]
    pub(crate) preset: Option<Preset>,
}

impl MeshArgs {
    pub(crate) fn given(&self) -> bool {
        self.mesh.is_some() || self.gltf.is_some()
    }
}

#[derive(Args)]
pub(crate) struct TexelArgs {
    /// uber: one loop branching on light kind, every feature compiled in (the
    /// baseline); specialized: compiled for what the scene uses.
    #[arg(long, value_enum, default_value_t = KernelArg::Specialized)]
    pub(crate) kernel: KernelArg,
    /// How the kernel evaluates the formulas (see `lightbench validate`).
    #[arg(long, value_enum, default_value_t = NumericsArg::Precise)]
    pub(crate) numerics: NumericsArg,
    /// G-buffer normal format, per texel (every backend reads the normals as
    /// stored: f16 rounds them).
    #[arg(long, value_enum, default_value_t = Normals::F32)]
    pub(crate) normals: Normals,
    /// Per-texel workgroup side (8×8 or 16×16 invocations).
    #[arg(long, default_value_t = 8, value_parser = clap::builder::PossibleValuesParser::new(["8", "16"]).map(|s| s.parse::<u32>().expect("8 or 16")))]
    pub(crate) workgroup: u32,
}

impl TexelArgs {
    pub(crate) fn options(&self) -> TexelOptions {
        TexelOptions {
            normals: match self.normals {
                Normals::F32 => NormalFormat::Rgba32Float,
                Normals::F16 => NormalFormat::Rgba16Float,
            },
            workgroup: self.workgroup,
            kernel: self.kernel.kernel(),
            numerics: self.numerics.numerics(),
            ..TexelOptions::default()
        }
    }

    pub(crate) fn variant(&self) -> Variant {
        Variant::new(self.kernel.kernel(), self.numerics.numerics())
    }
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum NumericsArg {
    /// Stable formulations, right for every finite input.
    Precise,
    /// The lecture's formulas as written (length, acos/degrees cone test).
    Lecture,
    /// inverseSqrt, one division, exp2/log2 powers, polynomial gamma, f16 vertex normals.
    Fast,
    /// Precise with a compensated (Kahan) sum over lights.
    Compensated,
}

impl NumericsArg {
    pub(crate) fn numerics(self) -> Numerics {
        match self {
            NumericsArg::Precise => Numerics::Precise,
            NumericsArg::Lecture => Numerics::Lecture,
            NumericsArg::Fast => Numerics::Fast,
            NumericsArg::Compensated => Numerics::Compensated,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum KernelArg {
    Uber,
    Specialized,
}

impl KernelArg {
    pub(crate) fn kernel(self) -> Kernel {
        match self {
            KernelArg::Uber => Kernel::Uber,
            KernelArg::Specialized => Kernel::Specialized,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum RebaseArg {
    /// World coordinates as given.
    None,
    /// Relative to the camera position written in the scene.
    Camera,
    /// Relative to the mean of the points' positions.
    Centroid,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum DomainArg {
    Vertex,
    Texel,
}

impl DomainArg {
    pub(crate) fn domain(self) -> Domain {
        match self {
            DomainArg::Vertex => Domain::Vertex,
            DomainArg::Texel => Domain::Texel,
        }
    }
}

/// The city generator's layouts (`input::city::CityLayout`).
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum LayoutArg {
    Streets,
    Grid,
}

impl LayoutArg {
    pub(crate) fn layout(self) -> lightbench::input::city::CityLayout {
        match self {
            LayoutArg::Streets => lightbench::input::city::CityLayout::Streets,
            LayoutArg::Grid => lightbench::input::city::CityLayout::Grid,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Normals {
    /// rgba32float
    F32,
    /// rgba16float (half the memory; its rounding error is reported)
    F16,
}

/// `--backend`: one choice for every command (each says which it runs).
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum BackendArg {
    /// f64 scalar reference.
    Reference,
    /// The scalar f32 path, rayon across cores.
    Cpu,
    /// 8-lane SIMD batches (wide::f32x8), rayon across cores; specialized precise only.
    CpuSimd,
    /// WGSL compute kernels through wgpu.
    Gpu,
}

impl BackendArg {
    /// The name on the command line (clap's, from the variant).
    pub(crate) fn name(self) -> String {
        self.to_possible_value()
            .map_or_else(String::new, |v| v.get_name().to_string())
    }
}

/// A command's backends: which it runs, checked before any device work.
pub(crate) fn check_backend(choice: Option<BackendArg>, runs: &[BackendArg]) -> anyhow::Result<()> {
    match choice {
        Some(b) if !runs.contains(&b) => {
            let names: Vec<String> = runs.iter().map(|b| b.name()).collect();
            Err(cli_error(
                "--backend",
                &format!(
                    "{} is not run by this command (it runs {})",
                    b.name(),
                    names.join(", ")
                ),
            )
            .into())
        }
        _ => Ok(()),
    }
}

/// cpu-simd runs the specialized kernel with precise numerics only: any other
/// choice with it is refused rather than silently replaced.
pub(crate) fn check_simd_variant(
    choice: Option<BackendArg>,
    variant: Variant,
) -> anyhow::Result<()> {
    if choice == Some(BackendArg::CpuSimd) && variant != Variant::default() {
        return Err(cli_error(
            "--backend",
            "cpu-simd has the specialized kernel with precise numerics only",
        )
        .into());
    }
    Ok(())
}

/// The adapter option every GPU command takes.
#[derive(Args, Clone, Default)]
pub(crate) struct DeviceArgs {
    /// The adapter, by index or by part of its name (`lightbench adapters` lists
    /// them) [default: wgpu's choice, honouring WGPU_ADAPTER_NAME and WGPU_BACKEND].
    #[arg(long, value_name = "INDEX|NAME")]
    pub(crate) adapter: Option<String>,
    /// Points one invocation of the per-vertex kernel shades; the colors are the
    /// same whatever the count; more build slower and, on llvmpipe, run faster [default: 1].
    #[arg(long, value_name = "N")]
    pub(crate) vertex_points: Option<VertexPointsArg>,
    /// Where the per-vertex kernels read their points: storage buffers or
    /// textures; the colors are the same either way [default: textures on
    /// llvmpipe before Mesa 25, whose buffer loads go lane by lane; else buffers].
    #[arg(long, value_name = "FROM")]
    pub(crate) vertex_inputs: Option<VertexInputsArg>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum VertexInputsArg {
    Buffers,
    Textures,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum VertexPointsArg {
    #[value(name = "1")]
    One,
    #[value(name = "2")]
    Two,
    #[value(name = "4")]
    Four,
}

impl VertexPointsArg {
    pub(crate) fn points(self) -> VertexPoints {
        match self {
            VertexPointsArg::One => VertexPoints::One,
            VertexPointsArg::Two => VertexPoints::Two,
            VertexPointsArg::Four => VertexPoints::Four,
        }
    }
}

impl DeviceArgs {
    /// The choice, refusing `all` (the main job's alone).
    pub(crate) fn choice(&self) -> Result<AdapterChoice, Error> {
        match self.adapter.as_deref() {
            None => Ok(AdapterChoice::Default),
            Some("all") => Err(cli_error(
                "--adapter",
                "all measures every adapter in turn, in the main job only: choose one here",
            )),
            Some(s) => Ok(AdapterChoice::parse(s)),
        }
    }

    pub(crate) fn gpu(&self) -> Result<Gpu, Error> {
        let mut gpu = Gpu::with_adapter(&self.choice()?)?;
        self.configure(&mut gpu);
        Ok(gpu)
    }

    /// The device settings given on the command line, on a gpu made elsewhere.
    pub(crate) fn configure(&self, gpu: &mut Gpu) {
        if let Some(p) = self.vertex_points {
            gpu.set_vertex_points(p.points());
        }
        if let Some(inputs) = self.vertex_inputs {
            let textures = inputs == VertexInputsArg::Textures;
            if gpu.set_texture_inputs(textures) != textures {
                eprintln!(
                    "note: --vertex-inputs textures: this device's textures are under {} texels a side; reading storage buffers",
                    lightbench::kernel::wgsl::VERTEX_TEXTURE_WIDTH
                );
            }
        }
    }
}

/// The GPU for a default backend choice: `None`, with a notice, when there is none.
pub(crate) fn gpu_or_notice(device: &DeviceArgs) -> anyhow::Result<Option<Gpu>> {
    // A named adapter that does not exist is bad input, not a reason to fall back.
    device.choice()?;
    Ok(match device.gpu() {
        Ok(gpu) => Some(gpu),
        Err(e @ Error::Input(_)) => return Err(e.into()),
        Err(e) => {
            // One line: the reason (how to get a GPU) and what happens instead.
            eprintln!("lightbench: {e}; using the cpu backend");
            None
        }
    })
}

/// The GPU a backend choice needs: required for `gpu`, tried for the default
/// (`None`), not made for the others.
pub(crate) fn gpu_for(
    choice: Option<BackendArg>,
    device: &DeviceArgs,
) -> anyhow::Result<Option<Gpu>> {
    Ok(match choice {
        Some(BackendArg::Gpu) => Some(device.gpu()?),
        None => gpu_or_notice(device)?,
        Some(_) => {
            device.choice()?;
            None
        }
    })
}

/// The backend a choice names; the default is the gpu when there is one, else cpu.
pub(crate) fn backend(choice: Option<BackendArg>, gpu: Option<&Gpu>) -> Backend<'_> {
    match (choice, gpu) {
        (Some(BackendArg::Reference), _) => Backend::Reference,
        (Some(BackendArg::CpuSimd), _) => Backend::CpuSimd,
        (Some(BackendArg::Cpu), _) => Backend::Cpu,
        (_, Some(gpu)) => Backend::Gpu(gpu),
        _ => Backend::Cpu,
    }
}
