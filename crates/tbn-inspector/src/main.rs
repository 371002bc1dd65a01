//! `tbn`: inspect tangent frames and normal-map conventions of glTF and OBJ assets.
//!
//! Exit codes: 0 clean, 1 findings, 2 error.

mod check;
mod tangents;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

#[derive(Parser)]
#[command(
    name = "tbn",
    version,
    about = "Tangent frames and normal maps: find out why a normal map looks wrong",
    long_about = None
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Load assets and report UV seams, mirrored islands, degenerate triangles, non-manifold
    /// edges, split vertices, a lint of stored tangents and the tangent policy's decisions.
    ///
    /// Exit code 0 when no file has findings, 1 when some do, 2 when a file cannot be loaded.
    Check {
        /// glTF (.gltf, .glb) or OBJ files.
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
        #[arg(long, value_enum, default_value_t = MethodArg::Mikktspace)]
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
}

/// The tangent methods, by their CLI names.
#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    /// The assignment's method (B' = T' x N: w = -1 everywhere, no handedness).
    Seed,
    /// Lengyel's accumulation with handedness, angle-weighted.
    Lengyel,
    /// Our MikkTSpace implementation.
    Mikktspace,
    /// bevy_mikktspace, byte-exact with the C reference.
    MikktspaceReference,
    /// A frame from the normal alone (Duff et al. 2017).
    Basis,
}

impl MethodArg {
    fn method(self) -> tbn_core::TangentMethod {
        use tbn_core::TangentMethod as M;
        match self {
            MethodArg::Seed => M::Seed,
            MethodArg::Lengyel => M::Lengyel(tbn_core::FaceWeighting::Angle),
            MethodArg::Mikktspace => M::MikkTSpace,
            MethodArg::MikktspaceReference => M::MikkTSpaceReference,
            MethodArg::Basis => M::Basis,
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let mut out = std::io::stdout().lock();
    let result = match cli.command {
        Command::Check { files, json } => check::run(&files, json, &mut out),
        Command::Tangents {
            file,
            method,
            uv_set,
            f64,
            json,
        } => tangents::run(&file, method.method(), uv_set, f64, json, &mut out),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("tbn: {e:#}");
            ExitCode::from(2)
        }
    }
}
