//! Project automation: `cargo xtask test | build | bench`.
//!
//! `test` is what CI runs (`.ci/run`): formatting check, clippy with `-D warnings` over
//! every target, then the whole test suite. It prints where the shared third-party assets
//! were found, since the asset tests skip (with a notice) without them.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = repo_root()?;
    match args.first().map(String::as_str) {
        Some("test") => test(&root, &args[1..]),
        Some("build") => cargo(&root, &["build", "--workspace", "--release"]),
        Some("bench") => {
            let mut a = vec![
                "run",
                "--release",
                "--locked",
                "-p",
                "tbn-bench",
                "--",
                "run",
            ];
            a.extend(args[1..].iter().map(String::as_str));
            cargo(&root, &a)
        }
        _ => {
            eprintln!(
                "usage: cargo xtask <command>\n\n\
                 commands:\n  \
                 test [ARGS]   fmt check, clippy -D warnings, cargo test --workspace [ARGS],\n                \
                 and a check that the README's benchmark table matches its JSON\n  \
                 build         release build of the workspace\n  \
                 bench [--quick] [--json PATH] [--readme]\n                \
                 speed and accuracy of every tangent method (release build);\n                \
                 --readme rewrites the README table, the plot and the committed JSON"
            );
            bail!("unknown or missing command")
        }
    }
}

fn repo_root() -> Result<PathBuf> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .map(Path::to_path_buf)
        .context("xtask has no parent directory")
}

fn cargo(root: &Path, args: &[&str]) -> Result<()> {
    eprintln!("xtask: cargo {}", args.join(" "));
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(args)
        .current_dir(root)
        .status()
        .with_context(|| format!("running cargo {}", args.join(" ")))?;
    if !status.success() {
        bail!("cargo {} failed ({status})", args.join(" "));
    }
    Ok(())
}

fn test(root: &Path, extra: &[String]) -> Result<()> {
    let assets = std::env::var_os("TBN_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("../shared/assets"));
    if assets.is_dir() {
        eprintln!("xtask: shared assets at {}", assets.display());
    } else {
        eprintln!(
            "xtask: no shared assets at {} (set TBN_ASSETS): asset tests will be skipped",
            assets.display()
        );
    }
    cargo(root, &["fmt", "--all", "--", "--check"])?;
    cargo(
        root,
        &[
            "clippy",
            "--workspace",
            "--all-targets",
            "--locked",
            "--",
            "-D",
            "warnings",
        ],
    )?;
    let mut args = vec!["test", "--workspace", "--locked", "--no-fail-fast"];
    args.extend(extra.iter().map(String::as_str));
    cargo(root, &args)?;
    cargo(
        root,
        &[
            "run",
            "--locked",
            "-q",
            "-p",
            "tbn-bench",
            "--",
            "readme",
            "--check",
        ],
    )
}
