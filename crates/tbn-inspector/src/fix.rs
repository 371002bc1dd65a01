//! `tbn fix`: writes glTF/GLB with the tangents a scene needs ([`tbn_core::fix`]), safely:
//! never over the input unless `--in-place`, never over an existing output unless
//! `--force`, every file through a temporary file in its folder renamed into place, and
//! nothing at all for an input that does not load. A folder is fixed file by file, in
//! parallel, one bad file never stopping the others.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use rayon::prelude::*;
use serde::Serialize;
use tbn_core::fix::{Action, Change, Container, FixOptions, Fixed};

use crate::cli_args::MethodArg;

/// `tbn fix`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// A glTF (.gltf, .glb) or OBJ file, or a folder of them (searched recursively).
    input: PathBuf,
    /// The file to write (.gltf or .glb, by its extension), or for a folder the folder to
    /// write into (OBJ files become .glb there).
    #[arg(long, value_name = "PATH", required_unless_present = "in_place")]
    out: Option<PathBuf>,
    /// Write over the input.
    #[arg(long, conflicts_with = "out")]
    in_place: bool,
    /// Write over an existing output.
    #[arg(long)]
    force: bool,
    /// The method for the tangents written.
    #[arg(long, value_enum, default_value_t = MethodArg(tbn_core::TangentMethod::MikkTSpace))]
    method: MethodArg,
    /// The UV set to derive tangents from (default: the one the normal texture samples).
    #[arg(long)]
    uv_set: Option<usize>,
    /// Replace valid stored tangents too.
    #[arg(long)]
    regenerate: bool,
    /// Remove TANGENT where no material reads it.
    #[arg(long)]
    strip_unused: bool,
    /// Drop buffer bytes nothing refers to any more.
    #[arg(long)]
    compact: bool,
    /// One JSON object per file (JSON Lines) instead of text.
    #[arg(long)]
    json: bool,
}

/// What happened to one file.
#[derive(Serialize)]
struct Report {
    input: PathBuf,
    #[serde(skip_serializing_if = "Option::is_none")]
    output: Option<PathBuf>,
    /// `fixed`, `unchanged` or `failed`.
    status: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
    primitives: Vec<Change>,
}

/// Runs the subcommand; returns the exit code: 0 when every file was fixed or needed
/// nothing, 2 when one failed.
pub fn run(args: &Args, out: &mut impl Write) -> Result<u8> {
    let options = FixOptions {
        method: args.method.0,
        uv_set: args.uv_set,
        regenerate: args.regenerate,
        strip_unused: args.strip_unused,
        compact: args.compact,
    };
    let jobs: Vec<(PathBuf, PathBuf)> = if args.input.is_dir() {
        let files = crate::walk::asset_files(&args.input)
            .with_context(|| format!("reading the folder {}", args.input.display()))?;
        let target = args.out.clone().unwrap_or_else(|| args.input.clone());
        files
            .into_iter()
            .map(|f| {
                let relative = f.strip_prefix(&args.input).unwrap_or(&f).to_owned();
                let mut o = target.join(relative);
                if is_obj(&f) {
                    o.set_extension("glb");
                }
                (f, o)
            })
            .collect()
    } else {
        let o = args.out.clone().unwrap_or_else(|| args.input.clone());
        vec![(args.input.clone(), o)]
    };
    let progress = progress_bar(jobs.len());
    let reports: Vec<Report> = jobs
        .par_iter()
        .map(|(i, o)| {
            let r = fix_one(i, o, &options, args);
            if let Some(p) = &progress {
                p.inc(1);
            }
            r
        })
        .collect();
    if let Some(p) = progress {
        p.finish_and_clear();
    }
    print(
        &reports,
        args.json,
        jobs.len() > 1 || args.input.is_dir(),
        out,
    )?;
    Ok(if reports.iter().any(|r| r.error.is_some()) {
        2
    } else {
        0
    })
}

fn is_obj(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"))
}

/// A progress bar on stderr when it is a terminal and there is more than one file.
fn progress_bar(n: usize) -> Option<indicatif::ProgressBar> {
    if n < 2 || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(n as u64);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} files, {elapsed}")
    {
        bar.set_style(style);
    }
    Some(bar)
}

/// Fixes one file; every failure becomes the report's error.
fn fix_one(input: &Path, output: &Path, options: &FixOptions, args: &Args) -> Report {
    match fix_file(input, output, options, args) {
        Ok((fixed, written)) => Report {
            input: input.to_owned(),
            output: written.then(|| output.to_owned()),
            status: if fixed.changed { "fixed" } else { "unchanged" },
            error: None,
            primitives: fixed.changes,
        },
        Err(e) => Report {
            input: input.to_owned(),
            output: None,
            status: "failed",
            error: Some(chain(&e)),
            primitives: Vec::new(),
        },
    }
}

/// An error with its causes, each cause only where the message before does not already
/// say it (tbn's errors name their source in their own message).
fn chain(e: &anyhow::Error) -> String {
    let mut out = e.to_string();
    for cause in e.chain().skip(1) {
        let m = cause.to_string();
        if !out.contains(&m) {
            out.push_str(": ");
            out.push_str(&m);
        }
    }
    out
}

/// Fixes `input` into `output`; returns the result and whether anything was written.
fn fix_file(
    input: &Path,
    output: &Path,
    options: &FixOptions,
    args: &Args,
) -> Result<(Fixed, bool)> {
    let ext = output.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !["gltf", "glb"].iter().any(|e| ext.eq_ignore_ascii_case(e)) {
        bail!("{}: the output must be a .gltf or a .glb", output.display());
    }
    let container = Container::of(output);
    let stem = output
        .file_stem()
        .and_then(|s| s.to_str())
        .context("the output has no file name")?;
    let same = same_file(input, output);
    if same && !args.in_place {
        bail!(
            "{} is the input: pass --in-place to write over it",
            output.display()
        );
    }
    // In place, a .gltf keeps its buffer file's name; elsewhere it is named after the output.
    let bin_name = format!("{stem}.bin");
    let bin_name = (!same).then_some(bin_name.as_str());
    let fixed = if is_obj(input) {
        let scene = tbn_core::loaders::obj::load(input)?;
        let name = bin_name.unwrap_or("buffer.bin");
        tbn_core::fix::obj_to_gltf(&scene, input, options, container, name)?
    } else {
        let bytes = std::fs::read(input).with_context(|| format!("reading {}", input.display()))?;
        tbn_core::fix::fix_gltf(&bytes, input.parent(), input, options, container, bin_name)?
    };
    if same && !fixed.changed {
        return Ok((fixed, false));
    }
    let out_dir = output.parent().unwrap_or(Path::new("."));
    let in_dir = input.parent().unwrap_or(Path::new("."));
    // (path, bytes, whether an in-place fix may replace it: the input and its buffer file)
    let mut writes: Vec<(PathBuf, Vec<u8>, bool)> = Vec::new();
    if let Some((name, bin)) = &fixed.bin {
        writes.push((out_dir.join(name), bin.clone(), true));
    }
    // Files the output refers to, beside it when it is written elsewhere than the input.
    if !same_file(in_dir, out_dir) {
        for rel in &fixed.external {
            let from = in_dir.join(rel);
            let bytes = std::fs::read(&from)
                .with_context(|| format!("reading {}, which the file refers to", from.display()))?;
            writes.push((out_dir.join(rel), bytes, false));
        }
    }
    writes.push((output.to_owned(), fixed.document.clone(), true));
    for (path, bytes, own) in &writes {
        let differs = std::fs::read(path).is_ok_and(|old| old != *bytes);
        if differs && !args.force && !(args.in_place && *own) {
            bail!(
                "{} exists: pass --force to write over it (nothing was written)",
                path.display()
            );
        }
    }
    // Every folder first: an output that cannot be placed leaves nothing behind.
    for (path, _, _) in &writes {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("creating the folder {}", dir.display()))?;
        }
    }
    for (path, bytes, _) in &writes {
        write_atomic(path, bytes)?;
    }
    Ok((fixed, true))
}

/// Whether two paths name the same file (or folder).
fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder, renamed into
/// place: an interrupted run leaves the old file (or none), never half a file.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating the folder {}", dir.display()))?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    // Unique per write: files fixed in parallel may share an image they copy.
    static WRITES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let temp = dir.join(format!(".{name}.tbn-{}-{n}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&temp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&temp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&temp);
        return Err(e).with_context(|| format!("writing {}", path.display()));
    }
    Ok(())
}

/// One primitive's outcome in words.
fn describe(a: &Action) -> String {
    match a {
        Action::WroteTangents {
            method,
            split_vertices,
            added_vertices,
        } => format!(
            "wrote {method} tangents ({split_vertices} vertices split, {added_vertices} added)"
        ),
        Action::KeptStored => "kept the stored tangents (valid)".into(),
        Action::RemovedTangents => "removed TANGENT (nothing reads it)".into(),
        Action::NotNeeded => "no tangents needed".into(),
        Action::Left { reason } => format!("left as it was: {reason}"),
    }
}

/// Prints the reports: JSON Lines, or text with a summary table for several files.
fn print(reports: &[Report], json: bool, summary: bool, out: &mut impl Write) -> Result<()> {
    if json {
        for r in reports {
            serde_json::to_writer(&mut *out, r)?;
            writeln!(out)?;
        }
        return Ok(());
    }
    for r in reports {
        match (&r.error, &r.output) {
            (Some(e), _) => writeln!(out, "{}: failed: {e}", r.input.display())?,
            (None, Some(o)) => writeln!(
                out,
                "{} -> {}: {}",
                r.input.display(),
                o.display(),
                r.status
            )?,
            (None, None) => writeln!(
                out,
                "{}: {} (nothing to write)",
                r.input.display(),
                r.status
            )?,
        }
        for c in &r.primitives {
            writeln!(
                out,
                "  mesh {} primitive {}: {}",
                c.mesh,
                c.primitive,
                describe(&c.action)
            )?;
        }
    }
    if summary {
        let count = |s: &str| reports.iter().filter(|r| r.status == s).count();
        writeln!(out, "\n{:>8} {:>10} {:>7}", "fixed", "unchanged", "failed")?;
        writeln!(
            out,
            "{:>8} {:>10} {:>7}",
            count("fixed"),
            count("unchanged"),
            count("failed")
        )?;
        for r in reports.iter().filter(|r| r.error.is_some()) {
            let e = r.error.as_deref().unwrap_or("");
            let input = r.input.display().to_string();
            // Most errors name the file already.
            if e.starts_with(&input) {
                writeln!(out, "failed: {e}")?;
            } else {
                writeln!(out, "failed: {input}: {e}")?;
            }
        }
    }
    Ok(())
}
