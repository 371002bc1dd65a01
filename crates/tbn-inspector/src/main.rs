//! `tbn`: inspect tangent frames and normal-map conventions of glTF and OBJ assets.
//!
//! Exit codes: 0 clean, 1 findings, 2 error.

mod check;
mod cli_args;
mod fix;
mod walk;

mod render;
mod runtime_dir;
mod seams;
mod tangents;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cli_args::{MethodArg, ViewArg};

#[derive(Parser)]
#[command(
    name = "tbn",
    version,
    about = "Tangent frames and normal maps: find out why a normal map looks wrong",
    long_about = "Without a subcommand, opens the interactive inspector on FILE (or on the \
                  built-in scene).",
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// A glTF (.gltf, .glb) or OBJ file to open in the inspector.
    file: Option<PathBuf>,
    /// Render the inspector's window for a few frames, save it to this PNG and exit.
    #[arg(long, value_name = "PNG")]
    screenshot: Option<PathBuf>,
    /// Window size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x800")]
    size: String,
    /// The inspector's first view (as for `tbn render`); default: the view of the last
    /// session.
    #[arg(long, value_enum)]
    view: Option<ViewArg>,
    /// Start with T/B/N lines on, for every N-th vertex.
    #[arg(long, value_name = "N")]
    lines: Option<usize>,
    /// Start with the texture panel (normal map with the UV layout) open.
    #[arg(long)]
    texture_panel: bool,
    /// Start with the seam doctor on (seams coloured by their shading jump, ranked).
    #[arg(long)]
    seams: bool,
    /// With the seam doctor on, select (and frame) the chain of this rank, 1 = the first.
    #[arg(long, value_name = "RANK")]
    seam_chain: Option<usize>,
    /// Render N frames as fast as possible, print the time per frame and exit.
    #[arg(long, value_name = "N")]
    bench_frames: Option<u32>,
}

#[derive(Subcommand)]
enum Command {
    /// Load assets and report UV seams, mirrored islands, degenerate triangles, non-manifold
    /// edges, split vertices, a lint of stored tangents and the tangent policy's decisions.
    ///
    /// Exit code 0 when no file has findings, 1 when some do, 2 when a file cannot be loaded.
    Check {
        /// glTF (.gltf, .glb) or OBJ files, or folders of them (searched recursively).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Compute tangents with one method and print them, one per original vertex in glTF's
    /// convention (bitangent = cross(N, T.xyz) * w).
    ///
    /// Where a vertex's corners disagree, its first corner's frame is printed and the vertex
    /// is counted in `split_vertices`.
    Tangents {
        /// A glTF (.gltf, .glb) or OBJ file.
        file: PathBuf,
        /// The tangent method.
        #[arg(long, value_enum, default_value_t = MethodArg(tbn_core::TangentMethod::MikkTSpace))]
        method: MethodArg,
        /// The UV set to derive tangents from (default: the normal texture's texCoord, else 0).
        #[arg(long)]
        uv_set: Option<usize>,
        /// Accumulate in f64 (seed and lengyel).
        #[arg(long)]
        f64: bool,
        /// Print JSON: {"primitives":[{"mesh","primitive","vertex_count","split_vertices","tangents"}]}.
        #[arg(long)]
        json: bool,
    },
    /// Render a file (or the built-in brick scene) to a PNG, headless.
    ///
    /// `--view compare` writes the assignment's Figure 2: left without, right with normal
    /// mapping, same camera. Uses the first GPU adapter; on a machine without a GPU install
    /// Mesa's lavapipe (apt-get install mesa-vulkan-drivers libvulkan1).
    Render(render::Args),
    /// Write glTF/GLB with the tangents its materials need: MikkTSpace TANGENT where a
    /// normal (or clearcoat-normal, anisotropy) texture reads one, vertices split where
    /// their corners disagree, everything else in the file as it was.
    ///
    /// Never writes over the input without --in-place, nor over an existing file without
    /// --force; refuses (exit 2, nothing written) an input that does not load. OBJ input
    /// becomes glTF (UVs flipped to glTF's top-left origin, the MTL's maps with it).
    /// Exit code 0 when every file was fixed or needed nothing, 2 when one failed.
    Fix(fix::Args),
    /// Rank a file's UV seams by how far the shading jumps across them, and name the likely
    /// cause of each visible one.
    ///
    /// Each seam is shaded on both sides as the renderer shades it (the normal map with its
    /// transform, sampler and scale, each side's UV and tangent frame); the jump is the
    /// angle between the two shaded normals. A visible chain is measured again with one
    /// thing changed at a time (MikkTSpace tangents, the other green convention, the other
    /// V, welded normals, continuous texels) and the change that removes most of its jump
    /// is named. Exit code 0 without visible seams, 1 with some, 2 on an error.
    Seams(seams::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Before any thread starts (and after clap, which exits without running destructors on
    // --help or a bad argument): quiets Mesa's probe for a Wayland compositor.
    let _runtime_dir = runtime_dir::ensure();
    let mut out = std::io::stdout().lock();
    let Some(command) = cli.command else {
        let result = render::parse_size(&cli.size).and_then(|size| {
            tbn_inspector::gui::run(tbn_inspector::gui::Launch {
                file: cli.file,
                screenshot: cli.screenshot,
                size,
                view: cli.view.map(|v| v.0),
                lines: cli.lines,
                bench_frames: cli.bench_frames,
                texture_panel: cli.texture_panel,
                seams: cli.seams || cli.seam_chain.is_some(),
                seam_chain: cli.seam_chain,
            })
        });
        return match result {
            Ok(code) => ExitCode::from(code),
            Err(e) => {
                eprintln!("tbn: {e:#}");
                ExitCode::from(2)
            }
        };
    };
    let result = match command {
        Command::Check { files, json } => check::run(&files, json, &mut out),
        Command::Tangents {
            file,
            method,
            uv_set,
            f64,
            json,
        } => tangents::run(&file, method.0, uv_set, f64, json, &mut out),
        Command::Render(args) => render::run(&args, &mut out),
        Command::Fix(args) => fix::run(&args, &mut out),
        Command::Seams(args) => seams::run(&args, &mut out),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("tbn: {e:#}");
            ExitCode::from(2)
        }
    }
}
