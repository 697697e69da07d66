//! The `lightbench` command: a thin layer over the library.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::builder::TypedValueParser;
use clap::{Args, Parser, Subcommand, ValueEnum};
use lightbench::eval::cpu;
use lightbench::eval::display::image_scene;
use lightbench::eval::reference;
use lightbench::eval::{shade_texels, shade_texels_8bit, Colors, Evaluator};
use lightbench::gpu::{describe_adapter, NormalFormat, TexelOptions};
use lightbench::input::gbuffer::{check_size, GBuffer};
use lightbench::input::mesh::{self, Mesh};
use lightbench::kernel::features::{Kernel, Numerics, Variant};
use lightbench::kernel::pack::PackedScene;
use lightbench::numerics::rebase::{load_rebased, Origin};
use lightbench::report::files::{check_writable, write_atomically, write_colors_csv, CsvFloat};
use lightbench::report::image::{write_png, ErrorMap};
use lightbench::report::lit_mesh;
use lightbench::scene::preset::Preset;
use lightbench::study::bench::{run_bench, BenchBackend, BenchOptions};
use lightbench::study::main_job::{run_main_job, MainJobOptions};
use lightbench::study::validate::ValidateOptions;
use lightbench::Error;
use lightbench::Gpu;
use lightbench::Points;
use lightbench::Scene;

/// Evaluate light sources on the CPU and the GPU, and measure cost and error.
///
/// With no command, runs the main job: the built-in scene per vertex over a
/// procedural mesh and per texel over a rendered view; cost per vertex-light and
/// per texel-light of each light kind on cpu and gpu; each backend's error
/// against the f64 reference; and the rendered image as a PNG.
#[derive(Parser)]
#[command(name = "lightbench", version, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    main: MainArgs,
}

#[derive(Args)]
struct MainArgs {
    /// Vertices of the procedural mesh (at most 2^26: the job holds ~100 bytes a vertex).
    #[arg(long, default_value_t = 1 << 20, value_parser = clap::value_parser!(u64).range(1..=(1u64 << 26)))]
    vertices: u64,
    /// Timed runs per measurement (the median is reported).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    runs: u64,
    /// The report folder: report.md, report.json, results.csv, SVG plots, render.png.
    #[arg(long, default_value = "lightbench-report")]
    report: PathBuf,
    /// Smaller sizes (256 Ki vertices, sizes up to 1e6, 3 runs) for a quick look.
    #[arg(long, conflicts_with = "full")]
    quick: bool,
    /// Larger sizes: sizes up to 1e7 vertices, up to 4096 lights in the profile.
    #[arg(long)]
    full: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate a scene at the points of a CSV file and write the colors as CSV.
    Eval(EvalArgs),
    /// Render the built-in view (a ground plane and spheres) per texel to a PNG.
    Render(RenderArgs),
    /// Check every backend and kernel variant against error bounds derived from the
    /// WGSL accuracy rules, on the built-in extreme-case suite (and a scene of yours).
    /// Exit code 0 when every result is within its bound, 1 when one is not.
    Validate(ValidateArgs),
    /// Time one configuration (scene, points, backend, kernel): kernel and wall time,
    /// upload and readback, vertex-lights per second, and the error of a checked sample.
    Bench(BenchArgs),
    /// Cost against light count: brute force against bounded-error culling at each
    /// --cull-epsilon, with the max error against the unculled f64 reference.
    Sweep(SweepArgs),
    /// Write a generated many-light scene (street lamps over a ground mesh) and its
    /// points, for eval, bench and sweep.
    City(CityArgs),
    /// How far the presets' light models differ on one scene: max and mean
    /// difference per pair (f64 reference), and with --render an image per preset.
    Compare(CompareArgs),
}

/// Real inputs: a mesh's vertices as the points, and the system whose models apply.
#[derive(Args)]
struct MeshArgs {
    /// An OBJ mesh: its vertices are the points (positions and normals; vertices
    /// without normals get area-weighted ones from the faces).
    #[arg(long, conflicts_with = "gltf")]
    mesh: Option<PathBuf>,
    /// A glTF 2.0 file (.gltf or .glb): its meshes (node transforms applied) are
    /// the points, its KHR_lights_punctual lights join the scene's, its first
    /// camera replaces the scene's, and the gltf preset applies unless the scene
    /// or --preset names another. --scene is optional with it.
    #[arg(long)]
    gltf: Option<PathBuf>,
    /// Evaluate with this system's light models in place of the scene's `preset`
    /// (lecture, opengl, learnopengl, gltf, filament, bevy, threejs).
    #[arg(long, value_parser = lightbench::input::args::preset)]
    preset: Option<Preset>,
}

impl MeshArgs {
    fn given(&self) -> bool {
        self.mesh.is_some() || self.gltf.is_some()
    }
}

/// A bad command-line value: `command line: LOCATION: MESSAGE`, exit status 2.
fn cli_error(location: &str, message: &str) -> Error {
    Error::Input(lightbench::InputError {
        file: "command line".into(),
        location: location.into(),
        message: message.into(),
    })
}

/// Writes `value` as pretty JSON through a temporary file, and says so.
fn write_json(path: &Path, value: &impl serde::Serialize) -> anyhow::Result<()> {
    write_atomically(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })?;
    println!("wrote {}", path.display());
    Ok(())
}

fn no_scene() -> Error {
    cli_error(
        "--scene",
        "a scene file is required (optional only with --gltf, whose lights it brings)",
    )
}

/// The scene (read with `--preset` when given) and, with --mesh or --gltf, the
/// mesh whose vertices are the points.
fn load_scene_mesh(scene: Option<&Path>, m: &MeshArgs) -> anyhow::Result<(Scene, Option<Mesh>)> {
    if let Some(path) = &m.gltf {
        let import = mesh::load_gltf(path)?;
        let scene = mesh::scene_with_gltf(scene, &import, path, m.preset)?;
        if import.mesh.points.is_empty() {
            return Err(Error::Input(lightbench::InputError {
                file: path.display().to_string(),
                location: String::new(),
                message: "the file has lights but no mesh vertices to light".into(),
            })
            .into());
        }
        return Ok((scene, Some(import.mesh)));
    }
    let scene = Scene::from_file_with_preset(scene.ok_or_else(no_scene)?, m.preset)?;
    let mesh = match &m.mesh {
        Some(path) => Some(Mesh::from_obj(path)?),
        None => None,
    };
    Ok((scene, mesh))
}

/// 8-bit displayed colors of per-vertex results, for a lit mesh.
fn displayed_8bit(colors: &[[f64; 3]]) -> Vec<[u8; 3]> {
    colors
        .iter()
        .map(|c| c.map(lightbench::eval::display::quantize))
        .collect()
}

/// Writes a lit mesh as PLY or glTF by the file's extension.
fn write_lit_mesh(path: &Path, mesh: &Mesh, colors: &[[u8; 3]]) -> anyhow::Result<()> {
    match lit_mesh_format(path)? {
        LitMesh::Ply => lit_mesh::write_ply(path, mesh, colors)?,
        LitMesh::Gltf => lit_mesh::write_gltf(path, mesh, colors)?,
    }
    println!(
        "wrote {} ({} lit vertices)",
        path.display(),
        mesh.points.len()
    );
    Ok(())
}

enum LitMesh {
    Ply,
    Gltf,
}

fn lit_mesh_format(path: &Path) -> anyhow::Result<LitMesh> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("ply") => Ok(LitMesh::Ply),
        Some(e) if e.eq_ignore_ascii_case("gltf") => Ok(LitMesh::Gltf),
        _ => Err(Error::Input(lightbench::InputError {
            file: path.display().to_string(),
            location: String::new(),
            message: "a lit mesh is written as .ply or .gltf".into(),
        })
        .into()),
    }
}

#[derive(Args)]
struct CompareArgs {
    /// Scene file (JSON); re-read under each preset (optional with --gltf).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Presets to compare, comma-separated [default: all seven].
    #[arg(long, value_delimiter = ',', value_parser = lightbench::input::args::preset)]
    presets: Vec<Preset>,
    /// Points CSV [default: the texels of the built-in view, 320x180, or the mesh].
    #[arg(long, conflicts_with_all = ["mesh", "gltf"])]
    points: Option<PathBuf>,
    #[arg(long, conflicts_with = "gltf")]
    mesh: Option<PathBuf>,
    #[arg(long)]
    gltf: Option<PathBuf>,
    /// Folder for an image per preset (the built-in view, 640x360, PNG) and, with
    /// a mesh, the lit mesh per preset (PLY).
    #[arg(long)]
    render: Option<PathBuf>,
    /// Also write the comparison as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Args)]
struct CityArgs {
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u64).range(1..=(1u64 << 20)))]
    lights: u64,
    /// Ground vertices.
    #[arg(long, default_value_t = 1 << 20, value_parser = clap::value_parser!(u64).range(1..=(1u64 << 26)))]
    points: u64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The share of lamps that are spot lights pointing down, in [0, 1].
    #[arg(long, default_value_t = 0.0, value_parser = lightbench::input::args::fraction)]
    spot_fraction: f64,
    /// Scene file to write (JSON).
    #[arg(long)]
    scene_out: PathBuf,
    /// Points file to write (CSV).
    #[arg(long)]
    points_out: PathBuf,
}

#[derive(Args)]
struct SweepArgs {
    /// Scene file (JSON) whose first N lights each row uses [default: the city
    /// generator, N street lamps over a ground of --points vertices].
    #[arg(long)]
    scene: Option<PathBuf>,
    /// A vertex count (the city's ground, or the torus with --scene) or a points CSV.
    #[arg(long, default_value = "1048576")]
    points: String,
    /// Light counts, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,4,16,64,256,1024,4096",
          value_parser = clap::value_parser!(u64).range(1..=(1u64 << 20)))]
    lights: Vec<u64>,
    /// Error budgets ε (absolute, per channel, linear color), comma-separated.
    #[arg(long = "cull-epsilon", value_delimiter = ',', default_value = "1e-2,1e-3,1e-4", value_parser = lightbench::input::args::epsilon)]
    cull_epsilon: Vec<f64>,
    /// Seed of the city generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Timed runs per configuration (the median is reported).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=100))]
    runs: u64,
    /// Points whose error against the f64 reference is measured, spread evenly.
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u64).range(1..=(1u64 << 24)))]
    sample: u64,
    /// Output folder: sweep.json, sweep.csv, time_vs_lights.svg, error_vs_time.svg.
    #[arg(long, default_value = "lightbench-sweep")]
    out: PathBuf,
    /// [default: gpu when an adapter exists, else cpu]
    #[arg(long, value_enum)]
    backend: Option<SweepBackendArg>,
    /// vertex: Morton bins of points; texel: the points laid out row-major as a
    /// G-buffer ⌈√N⌉ wide (the city's ground grid), culled by 16×16 tiles.
    #[arg(long, value_enum, default_value_t = Domain::Vertex)]
    domain: Domain,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SweepBackendArg {
    Cpu,
    Gpu,
}

#[derive(Args)]
struct BenchArgs {
    /// Scene file (JSON) [default: the built-in scene].
    #[arg(long)]
    scene: Option<PathBuf>,
    /// A vertex count (points of the procedural torus) or a points CSV file
    /// [default: 1048576].
    #[arg(long, conflicts_with_all = ["mesh", "gltf"])]
    points: Option<String>,
    #[command(flatten)]
    inputs: MeshArgs,
    /// [default: gpu when an adapter exists, else cpu]
    #[arg(long, value_enum)]
    backend: Option<BenchBackendArg>,
    #[arg(long, value_enum, default_value_t = KernelArg::Specialized)]
    kernel: KernelArg,
    #[arg(long, value_enum, default_value_t = NumericsArg::Precise)]
    numerics: NumericsArg,
    /// Timed runs after one warm-up (the median is reported).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=1000))]
    runs: u64,
    /// Also write the result as one JSON object (times in seconds, throughputs per second).
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Args)]
struct ValidateArgs {
    /// Also validate this scene: random points around its camera and lights plus
    /// its own edge cases (cone edges, d near 0, grazing light).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Random points sampled for --scene.
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u64).range(0..=(1u64 << 22)))]
    samples: u64,
    /// With --mesh or --gltf, the scene is also validated at the mesh's vertices.
    #[command(flatten)]
    inputs: MeshArgs,
    /// Skip the built-in suite (only with --scene).
    #[arg(long, requires = "scene")]
    no_suite: bool,
    /// Backends to check [default: cpu and gpu; cpu only, with a notice, without an adapter].
    #[arg(long, value_enum, value_delimiter = ',')]
    backend: Vec<ValidateBackend>,
    /// Numerics variants, comma-separated [default: all].
    #[arg(long, value_enum, value_delimiter = ',')]
    numerics: Vec<NumericsArg>,
    /// Kernel shapes, comma-separated [default: both].
    #[arg(long, value_enum, value_delimiter = ',')]
    kernel: Vec<KernelArg>,
    /// Write every result (and the device probes) as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Self-test of validate: the backends evaluate every attenuation this much too
    /// large (relative), so validate must fail.
    #[arg(long, hide = true)]
    plant_attenuation_error: Option<f32>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ValidateBackend {
    Cpu,
    /// The SIMD cpu path (specialized, precise only).
    CpuSimd,
    Gpu,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum BenchBackendArg {
    /// The scalar f32 path, rayon across cores.
    Cpu,
    /// 8-lane SIMD batches (wide::f32x8), rayon across cores; precise numerics.
    CpuSimd,
    Gpu,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum NumericsArg {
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
    fn numerics(self) -> Numerics {
        match self {
            NumericsArg::Precise => Numerics::Precise,
            NumericsArg::Lecture => Numerics::Lecture,
            NumericsArg::Fast => Numerics::Fast,
            NumericsArg::Compensated => Numerics::Compensated,
        }
    }
}

#[derive(Args)]
struct EvalArgs {
    /// Scene file (JSON).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Points file: CSV with header x,y,z,nx,ny,nz (or --mesh / --gltf).
    #[arg(long, conflicts_with_all = ["mesh", "gltf"])]
    points: Option<PathBuf>,
    #[command(flatten)]
    inputs: MeshArgs,
    /// With --mesh or --gltf: also write the lit mesh (.ply or .gltf, vertex colors
    /// as displayed) for a viewer.
    #[arg(long)]
    lit_mesh: Option<PathBuf>,
    /// Evaluator [default: gpu when an adapter exists, else cpu].
    #[arg(long, value_enum)]
    backend: Option<Backend>,
    /// Output CSV (header r,g,b); standard output when absent.
    #[arg(long)]
    out: Option<PathBuf>,
    /// vertex: one invocation per point; texel: the points laid out row-major as a
    /// G-buffer of --width texels a row, evaluated by the per-texel kernel.
    #[arg(long, value_enum, default_value_t = Domain::Vertex)]
    domain: Domain,
    /// Subtract a local origin in f64 from every position (scene and points) before
    /// rounding to f32: for coordinates far from 0, where f32 spacing (1/16 at 1e6)
    /// would move the inputs.
    #[arg(long, value_enum, default_value_t = RebaseArg::None)]
    rebase: RebaseArg,
    /// G-buffer width for --domain texel.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..=65536))]
    width: u32,
    #[command(flatten)]
    texel: TexelArgs,
    /// Skip point and spot lights while the skipped ones provably add at most this
    /// much per channel (linear color) to any point [default: off]. cpu, per vertex,
    /// precise numerics.
    #[arg(long = "cull-epsilon", value_parser = lightbench::input::args::epsilon)]
    cull_epsilon: Option<f64>,
    /// Points read, evaluated and written per step when streaming (per vertex from
    /// a points CSV): memory is bounded by this, not by the file's length.
    #[arg(long, hide = true, default_value_t = 1 << 22, value_parser = clap::value_parser!(u64).range(1..=(1u64 << 26)))]
    chunk_points: u64,
}

#[derive(Args)]
struct TexelArgs {
    /// uber: one loop branching on light kind, every feature compiled in (the
    /// baseline); specialized: compiled for what the scene uses.
    #[arg(long, value_enum, default_value_t = KernelArg::Specialized)]
    kernel: KernelArg,
    /// How the kernel evaluates the formulas (see `lightbench validate`).
    #[arg(long, value_enum, default_value_t = NumericsArg::Precise)]
    numerics: NumericsArg,
    /// G-buffer normal format (per-texel kernel on the gpu).
    #[arg(long, value_enum, default_value_t = Normals::F32)]
    normals: Normals,
    /// Per-texel workgroup side (8×8 or 16×16 invocations).
    #[arg(long, default_value_t = 8, value_parser = clap::builder::PossibleValuesParser::new(["8", "16"]).map(|s| s.parse::<u32>().expect("8 or 16")))]
    workgroup: u32,
}

#[derive(Args)]
struct RenderArgs {
    /// Scene file (JSON); its camera, look_at and fov_deg frame the view.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// With --mesh or --gltf the mesh is lit per vertex and written as --out
    /// (.ply or .gltf with vertex colors) instead of the built-in view's PNG.
    #[command(flatten)]
    inputs: MeshArgs,
    #[arg(long, default_value_t = 1280, value_parser = clap::value_parser!(u32).range(1..))]
    width: u32,
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(1..))]
    height: u32,
    /// Output PNG (8-bit, encoded with the scene's gamma, or sRGB for a linear
    /// scene); with a mesh, .ply or .gltf [default: render.png, or lit.ply with a mesh].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Evaluator [default: gpu when an adapter exists, else cpu].
    #[arg(long, value_enum)]
    backend: Option<Backend>,
    /// Also write a heatmap of |backend − reference| per texel (log scale, legend below).
    #[arg(long)]
    error_map: Option<PathBuf>,
    #[command(flatten)]
    texel: TexelArgs,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// f64 scalar reference.
    Reference,
    /// f32 on the CPU, parallel.
    Cpu,
    /// WGSL compute kernel through wgpu.
    Gpu,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum KernelArg {
    Uber,
    Specialized,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum RebaseArg {
    /// World coordinates as given.
    None,
    /// Relative to the camera position written in the scene.
    Camera,
    /// Relative to the mean of the points' positions.
    Centroid,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Domain {
    Vertex,
    Texel,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Normals {
    /// rgba32float
    F32,
    /// rgba16float (half the memory; its rounding error is reported)
    F16,
}

impl TexelArgs {
    fn options(&self) -> TexelOptions {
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

    fn variant(&self) -> Variant {
        Variant::new(self.kernel.kernel(), self.numerics.numerics())
    }
}

impl KernelArg {
    fn kernel(self) -> Kernel {
        match self {
            KernelArg::Uber => Kernel::Uber,
            KernelArg::Specialized => Kernel::Specialized,
        }
    }
}

/// The GPU for a default backend choice: `None`, with a notice, when there is none.
fn gpu_or_notice() -> Option<Gpu> {
    match Gpu::new() {
        Ok(gpu) => Some(gpu),
        Err(e) => {
            eprintln!("lightbench: {e}\nlightbench: using the cpu backend");
            None
        }
    }
}

/// The GPU a backend choice needs: required for `gpu`, tried for the default.
fn gpu_for(backend: Option<Backend>) -> anyhow::Result<Option<Gpu>> {
    Ok(match backend {
        Some(Backend::Gpu) => Some(Gpu::new()?),
        None => gpu_or_notice(),
        Some(_) => None,
    })
}

fn evaluator(backend: Option<Backend>, gpu: Option<&Gpu>) -> Evaluator<'_> {
    match (backend, gpu) {
        (Some(Backend::Reference), _) => Evaluator::Reference,
        (_, Some(gpu)) => Evaluator::Gpu(gpu),
        _ => Evaluator::Cpu,
    }
}

fn emit<T: CsvFloat>(out: &Option<PathBuf>, colors: &[[T; 3]]) -> anyhow::Result<()> {
    match out {
        Some(path) => Ok(write_atomically(path, |w| write_colors_csv(w, colors))?),
        None => {
            let stdout = std::io::stdout();
            let mut w = std::io::BufWriter::with_capacity(1 << 20, stdout.lock());
            let written = write_colors_csv(&mut w, colors).and_then(|_| w.flush());
            match written {
                // A closed pipe (`| head`) is the reader's choice, not a failure.
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
                r => r.context("writing to standard output"),
            }
        }
    }
}

fn eval(args: &EvalArgs) -> anyhow::Result<()> {
    if let Some(out) = &args.out {
        check_writable(out)?;
    }
    let texel_options = args.texel.options();
    let origin = match args.rebase {
        RebaseArg::None => None,
        RebaseArg::Camera => Some(Origin::Camera),
        RebaseArg::Centroid => Some(Origin::Centroid),
    };
    let missing_points = || cli_error("--points", "give --points, --mesh or --gltf");
    if args.lit_mesh.is_some() && !args.inputs.given() {
        return Err(cli_error("--lit-mesh", "needs --mesh or --gltf").into());
    }
    if let Some(path) = &args.lit_mesh {
        lit_mesh_format(path)?;
        check_writable(path)?;
    }
    let streamed = args.domain == Domain::Vertex
        && origin.is_none()
        && !args.inputs.given()
        && args.cull_epsilon.is_none();
    if streamed {
        let scene = Scene::from_file_with_preset(
            args.scene.as_deref().ok_or_else(no_scene)?,
            args.inputs.preset,
        )?;
        let points = args.points.as_deref().ok_or_else(missing_points)?;
        let gpu = gpu_for(args.backend)?;
        let ev = evaluator(args.backend, gpu.as_ref());
        return eval_streamed(args, &scene, points, ev);
    }
    let (scene, points, mesh) = match (origin, args.inputs.given()) {
        (Some(_), true) => {
            return Err(cli_error(
                "--rebase",
                "takes a points CSV (a mesh far from the origin: use the scene's model matrix)",
            )
            .into())
        }
        (None, true) => {
            let (scene, mesh) = load_scene_mesh(args.scene.as_deref(), &args.inputs)?;
            let mesh = mesh.expect("a mesh with --mesh or --gltf");
            (scene, mesh.points.clone(), Some(mesh))
        }
        (None, false) => (
            Scene::from_file_with_preset(
                args.scene.as_deref().ok_or_else(no_scene)?,
                args.inputs.preset,
            )?,
            Points::from_csv_file(args.points.as_deref().ok_or_else(missing_points)?)?,
            None,
        ),
        (Some(origin), false) => {
            let scene_path = args.scene.as_deref().ok_or_else(no_scene)?;
            let points_path = args.points.as_deref().ok_or_else(missing_points)?;
            let (scene, points, o) = load_rebased(scene_path, points_path, origin)?;
            eprintln!("lightbench: positions rebased to the origin {o:?}");
            (scene, points, None)
        }
    };
    let gpu = gpu_for(args.backend)?;
    let ev = evaluator(args.backend, gpu.as_ref());
    if let (Some(path), Some(mesh)) = (&args.lit_mesh, &mesh) {
        // What a viewer shows: the scene's transfer, or sRGB for a linear scene.
        let (shown, _) = image_scene(&scene);
        let colors = vertex_colors(ev, &shown, &points, args.texel.variant())?;
        let world = mesh.in_world(&scene);
        write_lit_mesh(path, &world, &displayed_8bit(&colors))?;
    }
    if let Some(epsilon) = args.cull_epsilon {
        let supported = args.domain == Domain::Vertex
            && matches!(args.backend, Some(Backend::Cpu))
            && args.texel.numerics.numerics() == Numerics::Precise;
        if !supported {
            return Err(cli_error(
                "--cull-epsilon",
                "culling runs with --backend cpu --domain vertex --numerics precise",
            )
            .into());
        }
        let culled = lightbench::eval::cpu::listed::evaluate_culled(
            &scene,
            &points,
            &lightbench::cull::CullOptions::new(epsilon),
        );
        eprintln!(
            "lightbench: culled at ε = {epsilon:e}: {:.1} of {} point and spot lights per point on average",
            culled.stats.mean_list,
            scene.lights.len()
        );
        return emit(&args.out, &culled.colors);
    }
    let colors = match (args.domain, ev) {
        (Domain::Vertex, Evaluator::Reference) => Colors::F64(reference::evaluate(&scene, &points)),
        (Domain::Vertex, Evaluator::Cpu) => Colors::F32(cpu::evaluate_packed(
            &PackedScene::new(&scene),
            &points,
            args.texel.variant(),
        )),
        (Domain::Vertex, Evaluator::Gpu(gpu)) => {
            Colors::F32(gpu.evaluate_with(&scene, &points, args.texel.variant())?)
        }
        (Domain::Texel, ev) => {
            let gbuffer = GBuffer::from_points(&points, args.width);
            let mut colors = shade_texels(ev, &scene, &gbuffer, &texel_options)?;
            colors.truncate(points.len());
            colors
        }
    };
    match colors {
        Colors::F64(c) => emit(&args.out, &c),
        Colors::F32(c) => emit(&args.out, &c),
    }
}

/// `render --mesh/--gltf`: the mesh lit per vertex, written with its colors.
fn render_mesh(args: &RenderArgs) -> anyhow::Result<()> {
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("lit.ply"));
    lit_mesh_format(&out)?;
    check_writable(&out)?;
    if args.error_map.is_some() {
        return Err(cli_error(
            "--error-map",
            "maps the built-in view's texels; not with a mesh",
        )
        .into());
    }
    let (scene, mesh) = load_scene_mesh(args.scene.as_deref(), &args.inputs)?;
    let mesh = mesh.expect("a mesh with --mesh or --gltf");
    let gpu = gpu_for(args.backend)?;
    let ev = evaluator(args.backend, gpu.as_ref());
    let (shown, encoding) = image_scene(&scene);
    let colors = vertex_colors(ev, &shown, &mesh.points, args.texel.variant())?;
    println!(
        "render: {} vertices per vertex, backend {}, {encoding:?}-encoded colors",
        mesh.points.len(),
        ev.name()
    );
    let world = mesh.in_world(&scene);
    write_lit_mesh(&out, &world, &displayed_8bit(&colors))
}

/// `eval` per vertex from a points CSV, a chunk at a time: read `--chunk-points`
/// points, evaluate them, append their rows to the output, repeat. Memory is
/// bounded by the chunk (about 80 bytes a point: positions and normals, colors,
/// the device's copies), not by the file. The output appears whole (written
/// beside the target and renamed) or not at all: an error at any line, or an
/// interrupted run, leaves no partial file.
fn eval_streamed(args: &EvalArgs, scene: &Scene, path: &Path, ev: Evaluator) -> anyhow::Result<()> {
    use lightbench::report::files::{write_color_rows, COLORS_HEADER};
    let label = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|source| Error::Io {
        file: label.clone(),
        source,
    })?;
    let total = file.metadata().map(|m| m.len()).unwrap_or(0);
    let mut stream = lightbench::input::points::PointsStream::new(
        std::io::BufReader::with_capacity(1 << 20, file),
        &label,
    );
    // A bar for long runs (it draws only when stderr is a terminal).
    let bar = if total > 1 << 26 {
        indicatif::ProgressBar::new(total)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed:>4} [{bar:30}] {bytes}/{total_bytes} of {msg}, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(label.clone());
    let packed = PackedScene::new(scene);
    let variant = args.texel.variant();
    let chunk = args.chunk_points as usize;
    let mut rows = |w: &mut dyn Write| -> anyhow::Result<()> {
        w.write_all(COLORS_HEADER)?;
        while let Some(points) = stream.next_chunk(chunk)? {
            match ev {
                Evaluator::Reference => write_color_rows(w, &reference::evaluate(scene, &points))?,
                Evaluator::Cpu => {
                    write_color_rows(w, &cpu::evaluate_packed(&packed, &points, variant))?
                }
                Evaluator::Gpu(gpu) => {
                    write_color_rows(w, &gpu.evaluate_with(scene, &points, variant)?)?
                }
            }
            bar.set_position(stream.bytes_read());
        }
        Ok(())
    };
    match &args.out {
        Some(out) => {
            let mut failure = None;
            let written = write_atomically(out, |w| {
                rows(w).map_err(|e| {
                    let io = std::io::Error::other(e.to_string());
                    failure = Some(e);
                    io
                })
            });
            bar.finish_and_clear();
            if let Some(e) = failure {
                return Err(e);
            }
            written?;
        }
        None => {
            let stdout = std::io::stdout();
            let mut w = std::io::BufWriter::with_capacity(1 << 20, stdout.lock());
            let written = rows(&mut w).and_then(|_| Ok(w.flush()?));
            bar.finish_and_clear();
            if let Err(e) = written {
                // A closed pipe (`| head`) is the reader's choice, not a failure.
                let pipe = e
                    .downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe);
                if !pipe {
                    return Err(e);
                }
            }
        }
    }
    Ok(())
}

/// Per-vertex colors by one evaluator, widened to f64.
fn vertex_colors(
    ev: Evaluator,
    scene: &Scene,
    points: &Points,
    variant: Variant,
) -> anyhow::Result<Vec<[f64; 3]>> {
    let widen = |c: Vec<[f32; 3]>| c.into_iter().map(|x| x.map(f64::from)).collect();
    Ok(match ev {
        Evaluator::Reference => reference::evaluate(scene, points),
        Evaluator::Cpu => widen(cpu::evaluate_packed(
            &PackedScene::new(scene),
            points,
            variant,
        )),
        Evaluator::Gpu(gpu) => widen(gpu.evaluate_with(scene, points, variant)?),
    })
}

fn render(args: &RenderArgs) -> anyhow::Result<()> {
    if args.inputs.given() {
        return render_mesh(args);
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("render.png"));
    check_writable(&out)?;
    if let Some(map) = &args.error_map {
        check_writable(map)?;
    }
    check_size(args.width, args.height, "command line")?;
    let options = args.texel.options();
    let scene = Scene::from_file_with_preset(
        args.scene.as_deref().ok_or_else(no_scene)?,
        args.inputs.preset,
    )?;
    let gpu = gpu_for(args.backend)?;
    let ev = evaluator(args.backend, gpu.as_ref());
    let (scene, encoding) = image_scene(&scene);
    let gbuffer = GBuffer::procedural(&scene, args.width, args.height);
    let device = gpu
        .as_ref()
        .map(|g| format!(" on {}", describe_adapter(g.adapter_info())))
        .unwrap_or_default();
    println!(
        "render: {}x{}, {} of {} texels covered, backend {}{device}",
        args.width,
        args.height,
        gbuffer.covered(),
        gbuffer.len(),
        ev.name()
    );
    let rgb = shade_texels_8bit(ev, &scene, &gbuffer, &options)?;
    write_png(&out, args.width, args.height, &rgb, encoding)?;
    println!("wrote {} ({encoding:?}-encoded 8-bit RGB)", out.display());
    if let Some(path) = &args.error_map {
        write_error_map(path, ev, &scene, &gbuffer, &options)?;
    }
    Ok(())
}

fn write_error_map(
    path: &Path,
    ev: Evaluator,
    scene: &Scene,
    gbuffer: &GBuffer,
    options: &TexelOptions,
) -> anyhow::Result<()> {
    let values = shade_texels(ev, scene, gbuffer, options)?.to_f64();
    let expected = reference::evaluate_texels(scene, gbuffer);
    let covered = gbuffer.positions.iter().map(|p| p[3] != 0.0);
    let map = ErrorMap::new(gbuffer.width, gbuffer.height, &expected, &values, covered);
    let (w, h, rgb) = map.to_rgb();
    write_png(
        path,
        w,
        h,
        &rgb,
        lightbench::eval::display::PngEncoding::Srgb,
    )?;
    let scale = match map.scale() {
        Some((lo, hi)) => format!("log color scale {lo:.2e} .. {hi:.2e}"),
        None => "all zero".into(),
    };
    println!(
        "error map: max over channels of |{} - reference| per texel: min {:.3e}, max {:.3e} ({scale}); wrote {}",
        ev.name(),
        map.min().unwrap_or(0.0),
        map.max(),
        path.display()
    );
    Ok(())
}

/// `validate` found results outside their bounds (exit code 1).
#[derive(Debug, thiserror::Error)]
#[error("validate: {failed} of {total} results failed their bounds (listed above)")]
struct ValidationFailed {
    failed: usize,
    total: usize,
}

fn validate(args: &ValidateArgs) -> anyhow::Result<()> {
    if let Some(json) = &args.json {
        check_writable(json)?;
    }
    let (user, user_mesh) = if args.inputs.given() {
        let (scene, mesh) = load_scene_mesh(args.scene.as_deref(), &args.inputs)?;
        (Some(scene), mesh)
    } else {
        match &args.scene {
            Some(path) => (
                Some(Scene::from_file_with_preset(path, args.inputs.preset)?),
                None,
            ),
            None => (None, None),
        }
    };
    let want = |b: ValidateBackend| args.backend.is_empty() || args.backend.contains(&b);
    let gpu = if !want(ValidateBackend::Gpu) {
        None
    } else if args.backend.contains(&ValidateBackend::Gpu) {
        Some(Gpu::new()?)
    } else {
        gpu_or_notice()
    };
    let mut options = ValidateOptions {
        cpu: want(ValidateBackend::Cpu),
        cpu_simd: want(ValidateBackend::CpuSimd),
        gpu: gpu.is_some(),
        planted_attenuation_error: args.plant_attenuation_error,
        ..ValidateOptions::default()
    };
    if !args.numerics.is_empty() {
        options.numerics = args.numerics.iter().map(|n| n.numerics()).collect();
        options.numerics.dedup();
    }
    if !args.kernel.is_empty() {
        options.kernels = args.kernel.iter().map(|k| k.kernel()).collect();
        options.kernels.dedup();
    }
    let mut cases = if args.no_suite {
        Vec::new()
    } else {
        lightbench::study::validate::suite_cases()
    };
    if let Some(scene) = &user {
        cases.push(lightbench::study::validate::scene_case(
            scene,
            args.samples as usize,
        ));
        if let Some(mesh) = user_mesh {
            cases.push(lightbench::input::suite::Case {
                name: "mesh",
                what: "the user's scene at the mesh's vertices",
                scene: scene.clone(),
                points: mesh.points,
                exact: None,
            });
        }
    }
    if let Some(g) = &gpu {
        println!("validate: gpu {}", describe_adapter(g.adapter_info()));
    }
    let report = lightbench::study::validate::run(&cases, gpu.as_ref(), &options)?;
    print!("{report}");
    if let Some(json) = &args.json {
        write_json(json, &report)?;
    }
    let failed = report.failed();
    if failed > 0 {
        return Err(ValidationFailed {
            failed,
            total: report.results.len(),
        }
        .into());
    }
    Ok(())
}

fn compare(args: &CompareArgs) -> anyhow::Result<()> {
    use lightbench::study::compare;
    if let Some(json) = &args.json {
        check_writable(json)?;
    }
    if let Some(dir) = &args.render {
        let names = compare_files();
        let ours: Vec<&str> = names.iter().map(String::as_str).collect();
        lightbench::report::files::check_replaceable(dir, &ours)?;
    }
    let presets = if args.presets.is_empty() {
        Preset::ALL.to_vec()
    } else {
        args.presets.clone()
    };
    let inputs = MeshArgs {
        mesh: args.mesh.clone(),
        gltf: args.gltf.clone(),
        preset: None,
    };
    let import = match &args.gltf {
        Some(path) => Some(mesh::load_gltf(path)?),
        None => None,
    };
    let scene_for = |preset: Preset| -> lightbench::Result<Scene> {
        match (&import, &args.gltf) {
            (Some(import), Some(path)) => {
                mesh::scene_with_gltf(args.scene.as_deref(), import, path, Some(preset))
            }
            _ => Scene::from_file_with_preset(
                args.scene.as_deref().ok_or_else(no_scene)?,
                Some(preset),
            ),
        }
    };
    // Fail on a bad scene before anything else.
    let first = scene_for(presets[0])?;
    let mesh = match (&import, &args.mesh) {
        (Some(i), _) => Some(i.mesh.clone()),
        (None, Some(_)) => load_scene_mesh(args.scene.as_deref(), &inputs)?.1,
        _ => None,
    };
    let points = match (&mesh, &args.points) {
        (Some(m), _) => m.points.clone(),
        (None, Some(p)) => Points::from_csv_file(p)?,
        (None, None) => {
            let (view, _) = image_scene(&first);
            let g = GBuffer::procedural(&view, 320, 180);
            lightbench::cull::gbuffer_points(&g).0
        }
    };
    if points.is_empty() {
        return Err(cli_error("--points", "no points to compare").into());
    }
    let colors = compare::evaluate_presets(&presets, &points, scene_for)?;
    let report = compare::compare(&colors);
    print!("{report}");
    if let Some(final_dir) = &args.render {
        let names = compare_files();
        let ours: Vec<&str> = names.iter().map(String::as_str).collect();
        lightbench::report::files::write_dir_atomically(final_dir, &ours, |dir| {
            render_presets(dir, final_dir, &colors, mesh.as_ref())
        })?;
    }
    if let Some(json) = &args.json {
        write_json(json, &report)?;
    }
    Ok(())
}

/// Every file `compare --render` may write.
fn compare_files() -> Vec<String> {
    Preset::ALL
        .iter()
        .flat_map(|p| [format!("{}.png", p.name()), format!("{}.ply", p.name())])
        .collect()
}

/// `compare --render`: an image of the built-in view per preset and, with a mesh,
/// the lit mesh per preset, into `dir` (which becomes `final_dir`).
fn render_presets(
    dir: &Path,
    final_dir: &Path,
    colors: &[lightbench::study::compare::PresetColors],
    mesh: Option<&Mesh>,
) -> anyhow::Result<()> {
    let (w, h) = (640, 360);
    for c in colors {
        let (view, encoding) = image_scene(&c.scene);
        let g = GBuffer::procedural(&view, w, h);
        let rgb = shade_texels_8bit(Evaluator::Reference, &view, &g, &TexelOptions::default())?;
        let png = format!("{}.png", c.preset.name());
        write_png(&dir.join(&png), w, h, &rgb, encoding)?;
        println!("wrote {}", final_dir.join(png).display());
        if let Some(m) = mesh {
            let shown = vertex_colors(Evaluator::Reference, &view, &m.points, Variant::default())?;
            let ply = format!("{}.ply", c.preset.name());
            lit_mesh::write_ply(
                &dir.join(&ply),
                &m.in_world(&c.scene),
                &displayed_8bit(&shown),
            )?;
            println!("wrote {}", final_dir.join(ply).display());
        }
    }
    Ok(())
}

fn city(args: &CityArgs) -> anyhow::Result<()> {
    check_writable(&args.scene_out)?;
    check_writable(&args.points_out)?;
    let (scene, points) = lightbench::input::city::city(&lightbench::input::city::CityOptions {
        lights: args.lights as usize,
        points: args.points as usize,
        seed: args.seed,
        spot_fraction: args.spot_fraction,
    });
    let json = scene.to_json();
    write_atomically(&args.points_out, |w| points.write_csv(w))?;
    write_atomically(&args.scene_out, |w| w.write_all(json.as_bytes()))?;
    Ok(())
}

fn sweep(args: &SweepArgs) -> anyhow::Result<()> {
    use lightbench::study::sweep::{self, SweepInput, SweepOptions};
    // Before any work: the folder must be new or a sweep's own.
    lightbench::report::files::check_replaceable(&args.out, &sweep::SWEEP_FILES)?;
    let counts = lightbench::input::args::is_count;
    let input =
        match &args.scene {
            None if counts(&args.points) => SweepInput::City {
                points: points_count(&args.points)?,
                seed: args.seed,
            },
            None => return Err(Error::Input(lightbench::InputError {
                file: "command line".into(),
                location: "--points".into(),
                message:
                    "the city generator takes a vertex count; give --scene to sweep your own points"
                        .into(),
            })
            .into()),
            Some(path) => SweepInput::Scene {
                scene: Box::new(Scene::from_file(path)?),
                points: points_arg(&args.points)?,
            },
        };
    let options = SweepOptions {
        domain: match args.domain {
            Domain::Vertex => sweep::SweepDomain::Vertex,
            Domain::Texel => sweep::SweepDomain::Texel,
        },
        lights: args.lights.iter().map(|&n| n as usize).collect(),
        epsilons: args.cull_epsilon.clone(),
        runs: args.runs as usize,
        sample: args.sample as usize,
    };
    let gpu = match args.backend {
        Some(SweepBackendArg::Gpu) => Some(Gpu::new()?),
        Some(SweepBackendArg::Cpu) => None,
        None => gpu_or_notice(),
    };
    let (backend, name) = match &gpu {
        Some(g) => (
            sweep::SweepBackend::Gpu(g),
            format!("gpu ({})", describe_adapter(g.adapter_info())),
        ),
        None => (sweep::SweepBackend::Cpu, "cpu".to_string()),
    };
    eprintln!("lightbench sweep: {name}, specialized/precise, output transfer none (errors in linear color)");
    let rows = sweep::run(&input, backend, &options, |r| {
        println!("{}", sweep::format_row(r))
    })?;
    lightbench::report::files::write_dir_atomically(&args.out, &sweep::SWEEP_FILES, |tmp| {
        sweep::write(tmp, &rows)
    })?;
    eprintln!("lightbench sweep: wrote {}", args.out.display());
    Ok(())
}

/// A `--points` vertex count.
fn points_count(s: &str) -> anyhow::Result<usize> {
    lightbench::input::args::vertex_count(s).map_err(|m| cli_error("--points", &m).into())
}

/// `--points`: a vertex count (the torus) or a points CSV.
fn points_arg(s: &str) -> anyhow::Result<Points> {
    if lightbench::input::args::is_count(s) {
        Ok(lightbench::input::builtin::torus(points_count(s)?))
    } else {
        Ok(Points::from_csv_file(s.as_ref())?)
    }
}

fn bench(args: &BenchArgs) -> anyhow::Result<()> {
    if let Some(json) = &args.json {
        check_writable(json)?;
    }
    let (scene, label, points) = if args.inputs.given() {
        let (scene, mesh) = load_scene_mesh(args.scene.as_deref(), &args.inputs)?;
        let source = args.inputs.mesh.as_ref().or(args.inputs.gltf.as_ref());
        let label = format!("{}", source.expect("a mesh").display());
        (scene, label, mesh.expect("a mesh").points)
    } else {
        let (scene, label) = match &args.scene {
            Some(path) => (
                Scene::from_file_with_preset(path, args.inputs.preset)?,
                path.display().to_string(),
            ),
            None => (
                lightbench::input::builtin::default_scene(),
                "built-in".to_string(),
            ),
        };
        (
            scene,
            label,
            points_arg(args.points.as_deref().unwrap_or("1048576"))?,
        )
    };
    let gpu = match args.backend {
        Some(BenchBackendArg::Gpu) => Some(Gpu::new()?),
        Some(_) => None,
        None => gpu_or_notice(),
    };
    let backend = match (args.backend, &gpu) {
        (Some(BenchBackendArg::CpuSimd), _) => BenchBackend::CpuSimd,
        (_, Some(_)) => BenchBackend::Gpu,
        _ => BenchBackend::Cpu,
    };
    let options = BenchOptions {
        variant: Variant::new(args.kernel.kernel(), args.numerics.numerics()),
        runs: args.runs as usize,
        ..BenchOptions::default()
    };
    let result = run_bench(&scene, &label, &points, backend, gpu.as_ref(), &options)?;
    print!("{result}");
    if let Some(json) = &args.json {
        write_json(json, &result)?;
    }
    Ok(())
}

fn main_job(args: &MainArgs) -> anyhow::Result<()> {
    if args.report.exists() && !args.report.is_dir() {
        return Err(Error::Input(lightbench::InputError {
            file: args.report.display().to_string(),
            location: String::new(),
            message: "is a file, not a folder (--report)".into(),
        })
        .into());
    }
    let gpu = gpu_or_notice();
    let mut options = MainJobOptions {
        vertices: args.vertices as usize,
        runs: args.runs as usize,
        report_dir: Some(args.report.clone()),
        progress: true,
        ..MainJobOptions::default()
    };
    if args.quick {
        options.vertices = options.vertices.min(1 << 18);
        options.runs = options.runs.min(3);
        options.sizes = vec![10_000, 100_000, 1_000_000];
        options.profile_lights = vec![1, 4, 16, 64];
    }
    if args.full {
        options.sizes = vec![1_000, 10_000, 100_000, 1_000_000, 10_000_000];
        options.profile_lights = vec![1, 4, 16, 64, 256, 1024, 4096];
    }
    // The folder is replaced as a whole when the job has written all of it.
    let files = lightbench::report::main_job::REPORT_FILES;
    let mut report =
        lightbench::report::files::write_dir_atomically(&args.report, &files, |tmp| {
            options.report_dir = Some(tmp.to_path_buf());
            run_main_job(gpu.as_ref(), &options)
        })?;
    report.options.report_dir = Some(args.report.clone());
    if let Some(png) = &mut report.render.png {
        *png = args.report.join(png.file_name().unwrap_or_default());
    }
    print!("{report}");
    println!(
        "report: {}/ ({})",
        args.report.display(),
        lightbench::report::main_job::REPORT_FILES.join(", ")
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Some(Command::Eval(args)) => eval(args),
        Some(Command::Render(args)) => render(args),
        Some(Command::Validate(args)) => validate(args),
        Some(Command::Bench(args)) => bench(args),
        Some(Command::Sweep(args)) => sweep(args),
        Some(Command::City(args)) => city(args),
        Some(Command::Compare(args)) => compare(args),
        None => main_job(&cli.main),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let code = e
                .downcast_ref::<Error>()
                .map_or(lightbench::error::EXIT_FAILED, Error::exit_code);
            ExitCode::from(code)
        }
    }
}
