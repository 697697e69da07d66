//! `lightbench render`: the built-in view or a mesh as a PNG, or a lit mesh.

use super::*;
use clap::Args;
use lightbench::eval::display::image_scene;
use lightbench::eval::reference;
use lightbench::eval::{shade_texels, Backend};
use lightbench::gpu::{describe_adapter, TexelOptions};
use lightbench::input::gbuffer::{check_size, GBuffer};
use lightbench::input::view::{ViewSource, FRAMING_ELEVATION_DEG};
use lightbench::report::files::check_writable;
use lightbench::report::image::{write_png, write_png_with_text, ErrorMap};
use lightbench::study::picture::{light_picture, mesh_gbuffer, Picture};
use lightbench::Scene;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub(crate) struct RenderArgs {
    /// Scene file (JSON); its camera, look_at and fov_deg frame the view.
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// With --mesh or --gltf and --out X.png: a picture of the mesh, rasterized
    /// on the GPU and lit per texel; with --out .ply or .gltf: the mesh lit per
    /// vertex, with its vertex colors.
    #[command(flatten)]
    pub(crate) inputs: MeshArgs,
    #[arg(long, default_value_t = 1280, value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) width: u32,
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) height: u32,
    /// Output PNG (8-bit, encoded with the scene's gamma, or sRGB for a linear
    /// scene; the exposure in its text chunks); with a mesh, .png, .ply or .gltf
    /// [default: render.png, or lit.ply with a mesh].
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Backend [default: gpu when an adapter exists, else cpu].
    #[arg(long, value_enum)]
    pub(crate) backend: Option<BackendArg>,
    /// Also write a heatmap of |backend − reference| per texel (log scale, legend below).
    #[arg(long)]
    pub(crate) error_map: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) texel: TexelArgs,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
}

pub(crate) fn run(args: &RenderArgs) -> anyhow::Result<()> {
    check_simd_variant(args.backend, args.texel.variant())?;
    if args.inputs.given() {
        let out = args.out.clone().unwrap_or_else(|| PathBuf::from("lit.ply"));
        if is_png(&out) {
            return render_mesh_picture(args, &out);
        }
        return render_mesh(args);
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("render.png"));
    check_outputs(args, &out)?;
    let options = args.texel.options();
    let scene = Scene::from_file_with_preset(
        args.scene.as_deref().ok_or_else(no_scene)?,
        args.inputs.preset,
    )?;
    let gpu = gpu_for(args.backend, &args.device)?;
    let ev = backend(args.backend, gpu.as_ref());
    let (shown, _) = image_scene(&scene);
    let gbuffer = GBuffer::procedural(&shown, args.width, args.height);
    let picture = light_picture(ev, &scene, gbuffer, &options)?;
    write_picture(args, &out, &picture, ev, gpu.as_ref(), &options)
}

fn is_png(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
}

/// Before any work: the outputs can be written and the size is within limits.
fn check_outputs(args: &RenderArgs, out: &Path) -> anyhow::Result<()> {
    check_writable(out)?;
    if let Some(map) = &args.error_map {
        check_writable(map)?;
    }
    check_size(args.width, args.height, "command line")?;
    Ok(())
}

/// Prints what was lit and how, writes the PNG (exposure in its text chunks)
/// and the error map when asked.
fn write_picture(
    args: &RenderArgs,
    out: &Path,
    picture: &Picture,
    ev: Backend,
    gpu: Option<&lightbench::gpu::Gpu>,
    options: &TexelOptions,
) -> anyhow::Result<()> {
    let g = &picture.gbuffer;
    let device = match (gpu, ev) {
        (Some(g), Backend::Gpu(_)) => format!(" on {}", describe_adapter(g.adapter_info())),
        (Some(g), _) => format!(
            ", G-buffer rasterized on {}",
            describe_adapter(g.adapter_info())
        ),
        (None, _) => String::new(),
    };
    println!(
        "render: {}x{}, {} of {} texels covered, backend {}{device}",
        g.width,
        g.height,
        g.covered(),
        g.len(),
        ev.name()
    );
    println!("exposure: {}", picture.exposure.describe());
    write_png_with_text(
        out,
        (g.width, g.height),
        &picture.rgb,
        picture.encoding,
        &picture.text_chunks(),
    )?;
    println!(
        "wrote {} ({:?}-encoded 8-bit RGB)",
        out.display(),
        picture.encoding
    );
    if let Some(path) = &args.error_map {
        write_error_map(path, ev, &picture.scene, g, options)?;
    }
    Ok(())
}

/// `render --mesh/--gltf --out X.png`: the mesh rasterized on the GPU into a
/// G-buffer, lit per texel by the backend.
fn render_mesh_picture(args: &RenderArgs, out: &Path) -> anyhow::Result<()> {
    check_outputs(args, out)?;
    let options = args.texel.options();
    let (scene, mesh, source) = load_scene_mesh_view(args.scene.as_deref(), &args.inputs)?;
    let mesh = mesh.expect("a mesh with --mesh or --gltf");
    let what = mesh_label(args);
    let gpu = args.device.gpu().map_err(no_raster_gpu)?;
    let ev = backend(args.backend, Some(&gpu));
    let world = mesh.in_world(&scene);
    let size = (args.width, args.height);
    let (lit, gbuffer, _) = mesh_gbuffer(&gpu, &scene, &world, source, size, &options, &what)?;
    if source == ViewSource::Framed {
        println!(
            "view: the scene gives no camera; framing the model from +z, {FRAMING_ELEVATION_DEG} degrees up, at ({:.4}, {:.4}, {:.4})",
            lit.camera[0], lit.camera[1], lit.camera[2]
        );
    }
    let picture = light_picture(ev, &lit, gbuffer, &options)?;
    write_picture(args, out, &picture, ev, Some(&gpu), &options)
}

/// The inputs, as errors name them.
fn mesh_label(args: &RenderArgs) -> String {
    let mesh = args.inputs.gltf.as_ref().or(args.inputs.mesh.as_ref());
    match (&args.scene, mesh) {
        (Some(s), Some(m)) => format!("{} + {}", s.display(), m.display()),
        (None, Some(m)) => m.display().to_string(),
        (Some(s), None) => s.display().to_string(),
        (None, None) => "command line".into(),
    }
}

/// `render --mesh/--gltf`: the mesh lit per vertex, written with its colors.
pub(crate) fn render_mesh(args: &RenderArgs) -> anyhow::Result<()> {
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("lit.ply"));
    lit_mesh_format(&out)?;
    check_writable(&out)?;
    if args.error_map.is_some() {
        return Err(cli_error(
            "--error-map",
            "maps a picture's texels: give --out a .png to render the mesh's picture",
        )
        .into());
    }
    let (scene, mesh) = load_scene_mesh(args.scene.as_deref(), &args.inputs)?;
    let mesh = mesh.expect("a mesh with --mesh or --gltf");
    let gpu = gpu_for(args.backend, &args.device)?;
    let ev = backend(args.backend, gpu.as_ref());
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

pub(crate) fn write_error_map(
    path: &Path,
    ev: Backend,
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
