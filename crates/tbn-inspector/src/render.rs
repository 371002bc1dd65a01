//! `tbn render`: a headless render of a file or the built-in scene to PNG.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, bail};
use tbn_core::TangentMethod;
use tbn_render::{Camera, RenderOptions, Renderer, ShadingSpace, UploadOptions, View};

/// The subcommand's arguments.
pub struct Args {
    pub file: Option<PathBuf>,
    pub out: PathBuf,
    pub size: String,
    pub view: String,
    pub method: Option<TangentMethod>,
    pub camera: String,
    pub flip_green: bool,
    pub two_channel: bool,
    pub world_space: bool,
    pub lines: Option<usize>,
    pub both_sides: bool,
    pub normal_scale: f32,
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
    let view = View::from_name(&args.view).with_context(|| {
        format!(
            "--view {}: expected one of {}",
            args.view,
            View::ALL.map(View::name).join(", ")
        )
    })?;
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
            args.method
        },
        all_tangents: view.needs_tangents(),
        diff_against: if view == View::MethodDiff {
            Some(args.method.unwrap_or(TangentMethod::Seed))
        } else {
            None
        },
        ..Default::default()
    };
    let gpu = renderer.upload(&scene, &upload)?;
    let camera = parse_camera(&args.camera, gpu.bounds)?;
    let options = RenderOptions {
        view,
        shading_space: if args.world_space {
            ShadingSpace::World
        } else {
            ShadingSpace::Tangent
        },
        flip_green: args.flip_green,
        two_channel: args.two_channel,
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
