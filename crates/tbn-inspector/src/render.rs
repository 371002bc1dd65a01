//! `tbn render`: a headless render of a file or the built-in scene to PNG.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, bail};
use tbn_core::TangentMethod;

use crate::cli_args::{MethodArg, ViewArg};
use tbn_render::{Camera, RenderOptions, Renderer, ShadingSpace, UploadOptions, View};

/// The subcommand's arguments.
#[derive(clap::Args)]
pub struct Args {
    /// A glTF (.gltf, .glb) or OBJ file; the built-in scene when absent.
    pub file: Option<PathBuf>,
    /// The PNG to write (never overwritten unless --force).
    #[arg(long)]
    pub out: PathBuf,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "512x512")]
    pub size: String,
    /// What to draw.
    #[arg(long, value_enum, default_value_t = ViewArg(View::Lit))]
    pub view: ViewArg,
    /// Tangent method for primitives that need tangents (default: stored if valid, else
    /// mikktspace); for method-diff, the method compared with the tangents in use (default:
    /// seed).
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Camera: orbit:YAW,PITCH,DIST (degrees, degrees, bounding radii) or front-ortho.
    #[arg(long, default_value = "orbit:30,20,2.8")]
    pub camera: String,
    /// Read normal maps as DirectX (green down).
    #[arg(long)]
    pub flip_green: bool,
    /// Rebuild z from x and y (two-channel normal maps).
    #[arg(long)]
    pub two_channel: bool,
    /// Light per fragment in view space instead of the assignment's tangent space.
    #[arg(long)]
    pub world_space: bool,
    /// Draw T/B/N lines (tangent red, bitangent green, normal blue; yellow/magenta where
    /// w = -1) for every N-th vertex.
    #[arg(long, value_name = "N")]
    pub lines: Option<usize>,
    /// Draw the back faces of single-sided glTF materials too.
    #[arg(long)]
    pub both_sides: bool,
    /// Multiply every material's normal scale (0 to 16).
    #[arg(long, default_value_t = 1.0)]
    pub normal_scale: f32,
    /// Overwrite --out if it exists.
    #[arg(long)]
    pub force: bool,
}

pub fn parse_size(s: &str) -> anyhow::Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("--size {s}: expected WIDTHxHEIGHT"))?;
    let (w, h): (u32, u32) = (
        w.trim()
            .parse()
            .with_context(|| format!("--size {s}: bad width"))?,
        h.trim()
            .parse()
            .with_context(|| format!("--size {s}: bad height"))?,
    );
    if !(1..=8192).contains(&w) || !(1..=8192).contains(&h) {
        bail!("--size {s}: each side must be 1 to 8192 pixels");
    }
    Ok((w, h))
}

fn parse_camera(s: &str, bounds: tbn_render::Bounds) -> anyhow::Result<Camera> {
    if s == "front-ortho" {
        return Ok(Camera::front_ortho(bounds));
    }
    let rest = s
        .strip_prefix("orbit:")
        .with_context(|| format!("--camera {s}: expected orbit:YAW,PITCH,DIST or front-ortho"))?;
    let v: Vec<f32> = rest
        .split(',')
        .map(|x| x.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--camera {s}: expected three numbers"))?;
    let [yaw, pitch, dist] = v[..] else {
        bail!("--camera {s}: expected three numbers");
    };
    if !(yaw.is_finite() && pitch.is_finite() && dist.is_finite() && dist > 0.0) {
        bail!("--camera {s}: numbers must be finite and the distance positive");
    }
    Ok(Camera::orbit(
        bounds,
        yaw.to_radians(),
        pitch.to_radians(),
        dist,
    ))
}

/// Runs the subcommand; returns the exit code.
pub fn run(args: &Args, out: &mut impl Write) -> anyhow::Result<u8> {
    let view = args.view.0;
    let (w, h) = parse_size(&args.size)?;
    if !(args.normal_scale.is_finite() && (0.0..=16.0).contains(&args.normal_scale)) {
        bail!("--normal-scale {}: expected 0 to 16", args.normal_scale);
    }
    if args.out.exists() && !args.force {
        bail!(
            "{} exists; pass --force to overwrite it",
            args.out.display()
        );
    }
    let scene = match &args.file {
        Some(f) => tbn_core::loaders::load(f)?,
        None => tbn_render::default_scene(),
    };
    let mut renderer = Renderer::new_headless()?;
    let upload = UploadOptions {
        method: if view == View::MethodDiff {
            None
        } else {
            args.method.map(|m| m.0)
        },
        all_tangents: view.needs_tangents(),
        diff_against: if view == View::MethodDiff {
            Some(args.method.map_or(TangentMethod::Seed, |m| m.0))
        } else {
            None
        },
        two_channel: args.two_channel,
        ..Default::default()
    };
    let gpu = renderer.upload(&scene, &upload)?;
    for notice in &gpu.notices {
        eprintln!("tbn render: {notice}");
    }
    let camera = parse_camera(&args.camera, gpu.bounds)?;
    let options = RenderOptions {
        view,
        shading_space: if args.world_space {
            ShadingSpace::World
        } else {
            ShadingSpace::Tangent
        },
        flip_green: args.flip_green,
        cull_back_faces: !args.both_sides,
        normal_scale: args.normal_scale,
        lines: args.lines.map(|every| tbn_render::LineOptions {
            every: every.max(1),
            ..Default::default()
        }),
        diff_max_deg: if view == View::MethodDiff {
            gpu.max_diff_deg.clamp(0.01, 180.0)
        } else {
            5.0
        },
        ..Default::default()
    };
    let img = renderer.render_image(&gpu, &camera, &options, w, h)?;
    let errors = renderer.take_errors();
    if !errors.is_empty() {
        bail!("GPU validation errors: {}", errors.join("; "));
    }
    img.save(&args.out)
        .with_context(|| format!("writing {}", args.out.display()))?;
    let adapter = renderer
        .adapter_info()
        .map(|a| format!("{} ({:?})", a.name, a.backend))
        .unwrap_or_default();
    writeln!(
        out,
        "{}: {} {w}x{h} on {adapter}{}",
        args.out.display(),
        view.name(),
        if view == View::MethodDiff {
            format!(", heat scale 0..{:.3}°", options.diff_max_deg)
        } else {
            String::new()
        }
    )?;
    Ok(0)
}
