//! `tbn seams`: the seam chains of a file, ranked by how far the shading jumps across them,
//! each visible one with its likely cause.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;
use tbn_core::policy::TangentPolicy;
use tbn_core::seams::scene::{PrimitiveSeams, SceneSeamOptions, examine_scene};
use tbn_core::seams::{Cause, SeamChain, SeamOptions};
use tbn_core::tangent_stage::Generate;

use crate::cli_args::MethodArg;

/// The arguments of `tbn seams`.
#[derive(clap::Args)]
pub struct Args {
    /// A glTF (.gltf, .glb) or OBJ file.
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// How many chains to list (highest jump first).
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    /// Regenerate tangents with this method instead of the file's (or MikkTSpace where it
    /// has none).
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Read the normal maps as DirectX ("green down").
    #[arg(long)]
    pub flip_green: bool,
    /// Measure on this mip level of the normal maps (0: the surface up close; each level up
    /// is twice as far away), built as the renderer builds its mips.
    #[arg(long, default_value_t = 0, value_name = "LEVEL")]
    pub mip: u32,
    /// Jump (degrees, 95th percentile over a chain) from which a seam counts as visible.
    #[arg(long, default_value_t = tbn_core::seams::VISIBLE_JUMP_DEG)]
    pub visible: f32,
}

#[derive(Serialize)]
struct Output<'a> {
    file: &'a Path,
    primitives: usize,
    chains: usize,
    visible: usize,
    visible_deg: f32,
    errors: Vec<PrimitiveError<'a>>,
    ranking: Vec<Ranked<'a>>,
}

#[derive(Serialize)]
struct PrimitiveError<'a> {
    mesh: usize,
    primitive: usize,
    error: &'a str,
}

#[derive(Serialize)]
struct Ranked<'a> {
    rank: usize,
    mesh: usize,
    primitive: usize,
    name: Option<&'a str>,
    /// Object-space lengths times this are world lengths.
    world_scale: f32,
    chain: &'a SeamChain,
}

/// The options `args` ask for.
fn options(args: &Args) -> SceneSeamOptions {
    SceneSeamOptions {
        policy: args
            .method
            .map_or(TangentPolicy::Auto, |m| TangentPolicy::Regenerate(m.0)),
        flip_green: args.flip_green,
        mip_level: args.mip,
        seams: SeamOptions {
            visible_deg: args.visible,
            ..SeamOptions::default()
        },
        ..SceneSeamOptions::default()
    }
}

/// Every chain of every primitive, ranked as each primitive's are (visible chains by
/// visible world length, then the rest by p95 jump).
fn ranking(primitives: &[PrimitiveSeams], visible_deg: f32) -> Vec<Ranked<'_>> {
    let mut all: Vec<Ranked<'_>> = primitives
        .iter()
        .filter_map(|p| p.report.as_ref().ok().map(|r| (p, r)))
        .flat_map(|(p, r)| {
            r.chains.iter().map(move |chain| Ranked {
                rank: 0,
                mesh: p.mesh,
                primitive: p.primitive,
                name: p.name.as_deref(),
                world_scale: p.world_scale,
                chain,
            })
        })
        .collect();
    // The primitives' own ranking, on world lengths so that primitives compare.
    all.sort_by(|a, b| {
        tbn_core::seams::rank_scaled(
            (a.chain, a.world_scale),
            (b.chain, b.world_scale),
            visible_deg,
        )
    });
    for (k, r) in all.iter_mut().enumerate() {
        r.rank = k + 1;
    }
    all
}

/// Runs the subcommand; returns the exit code: 0 without visible seams, 1 with some, 2
/// when the file does not load or a primitive could not be measured.
pub fn run(args: &Args, out: &mut impl Write) -> anyhow::Result<u8> {
    let scene = tbn_core::loaders::load(&args.file)?;
    let options = options(args);
    let primitives = examine_scene(&scene, &options, &Generate);
    let ranked = ranking(&primitives, args.visible);
    let visible = ranked
        .iter()
        .filter(|r| r.chain.jump.p95_deg >= args.visible)
        .count();
    let errors: Vec<PrimitiveError<'_>> = primitives
        .iter()
        .filter_map(|p| {
            p.report.as_ref().err().map(|e| PrimitiveError {
                mesh: p.mesh,
                primitive: p.primitive,
                error: e,
            })
        })
        .collect();
    let code = if !errors.is_empty() {
        2
    } else {
        u8::from(visible > 0)
    };
    let output = Output {
        file: &args.file,
        primitives: primitives.len(),
        chains: ranked.len(),
        visible,
        visible_deg: args.visible,
        errors,
        ranking: ranked.into_iter().take(args.top).collect(),
    };
    if args.json {
        serde_json::to_writer_pretty(&mut *out, &output)?;
        writeln!(out)?;
    } else {
        print_text(&output, out)?;
    }
    Ok(code)
}

fn print_text(o: &Output<'_>, out: &mut impl Write) -> std::io::Result<()> {
    writeln!(
        out,
        "{}: {} seam chains on {} normal-mapped primitives, {} visible (p95 jump ≥ {}°)",
        o.file.display(),
        o.chains,
        o.primitives,
        o.visible,
        o.visible_deg
    )?;
    for e in &o.errors {
        writeln!(
            out,
            "  mesh {} primitive {}: error: {}",
            e.mesh, e.primitive, e.error
        )?;
    }
    for r in &o.ranking {
        print_chain(r, out)?;
    }
    Ok(())
}

fn print_chain(r: &Ranked<'_>, out: &mut impl Write) -> std::io::Result<()> {
    let c = r.chain;
    let name = r.name.map(|n| format!(" '{n}'")).unwrap_or_default();
    let islands: Vec<String> = c.islands.iter().map(u32::to_string).collect();
    writeln!(
        out,
        "  #{} mesh {}{name} primitive {}: {} edge{}{}, world length {:.4} ({:.4} visible), islands {}: jump max {:.1}° p95 {:.1}° mean {:.1}° (normals alone {:.1}°)",
        r.rank,
        r.mesh,
        r.primitive,
        c.edges.len(),
        if c.edges.len() == 1 { "" } else { "s" },
        if c.mirror { ", mirror" } else { "" },
        c.length * r.world_scale,
        c.visible_length * r.world_scale,
        islands.join("+"),
        c.jump.max_deg,
        c.jump.p95_deg,
        c.jump.mean_deg,
        c.normal_jump.mean_deg,
    )?;
    if let Some(cause) = c.cause {
        let tried: Vec<String> = c
            .counterfactuals
            .iter()
            .map(|(k, j)| format!("{} {:.1}°", k.name(), j.mean_deg))
            .collect();
        writeln!(
            out,
            "     cause: {}: {}{}; mean jump with each change: {}",
            cause.name(),
            cause.explanation(),
            if cause == Cause::Unexplained {
                String::new()
            } else {
                format!(" (remedy: {})", cause.remedy())
            },
            tried.join(", ")
        )?;
    }
    Ok(())
}
