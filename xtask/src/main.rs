//! Project automation: `cargo xtask test | build | bench`.
//!
//! `test` is what CI runs (`.ci/run`): formatting check, clippy with `-D warnings` over
//! every target, the documentation with `-D warnings` (private items included), the
//! whole test suite, and `cargo package` of the published crates. It
//! prints where the shared third-party assets were found, since the asset tests skip (with
//! a notice) without them.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

mod docs;
mod fuzz;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = repo_root()?;
    match args.first().map(String::as_str) {
        Some("test") => test(&root, &args[1..]),
        Some("build") => cargo(&root, &["build", "--workspace", "--release"]),
        Some("assets") => generated_assets(&root, args.iter().any(|a| a == "--check")),
        Some("snapshots") => snapshots(&root, args.iter().any(|a| a == "--accept")),
        Some("fuzz") => fuzz::fuzz(&root, &args[1..]),
        Some("conformance") => {
            prepare_gpu()?;
            conformance(&root)?;
            docs::fix_picture(&root, &assets_dir(&root))
        }
        Some("bench") => {
            prepare_gpu()?;
            // The inspector rows time the release `tbn` binary under Xvfb.
            cargo(
                &root,
                &["build", "--release", "--locked", "-p", "tbn-inspector"],
            )?;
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
                 test [ARGS]   fmt check, clippy and docs -D warnings, cargo test --workspace [ARGS],\n                \
                 and a check that the README's benchmark table matches its JSON\n  \
                 build         release build of the workspace\n  \
                 assets [--check]  write (or verify) the built-in scene's textures in assets/\n  \
                 snapshots [--accept]  list changed image and insta snapshots; accept them\n  \
                 conformance   render the Khronos conformance models into docs/conformance/\n                \
                 and docs/fix-before-after.png (gltfpack -gt against tbn fix)\n  \
                 fuzz [--seconds N] [--target NAME]\n                \
                 run the cargo-fuzz targets of fuzz/ in turn (nightly; N s each, default 60)\n  \
                 bench [--quick] [--json PATH] [--readme]\n                \
                 speed and accuracy of every tangent method, the renderer's and the\n                \
                 inspector's frame time (release build);\n                \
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
    cargo_with(root, args, &[])
}

/// [`cargo`] with `env` set for this command alone.
fn cargo_with(root: &Path, args: &[&str], env: &[(&str, &str)]) -> Result<()> {
    eprintln!("xtask: cargo {}", args.join(" "));
    let mut command = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    TEST_ENV.with(|e| {
        for (k, v) in e.borrow().iter() {
            command.env(k, v);
        }
    });
    command.envs(env.iter().copied());
    let status = command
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
    let assets = assets_dir(root);
    if assets.is_dir() {
        eprintln!("xtask: shared assets at {}", assets.display());
    } else {
        eprintln!(
            "xtask: no shared assets at {} (set TBN_ASSETS): asset tests will be skipped",
            assets.display()
        );
    }
    prepare_gpu()?;
    node_tools(root);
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
    // Every doc link resolves, private items' included (a renamed item breaks them).
    cargo_with(
        root,
        &[
            "doc",
            "--workspace",
            "--no-deps",
            "--locked",
            "--document-private-items",
        ],
        &[("RUSTDOCFLAGS", "-D warnings")],
    )?;
    let mut args = vec!["test", "--workspace", "--locked", "--no-fail-fast"];
    args.extend(extra.iter().map(String::as_str));
    cargo(root, &args)?;
    // Every input the fuzzers failed on, replayed on stable (the fuzz crate is outside the
    // workspace, so it has its own lock file).
    cargo(
        root,
        &[
            "test",
            "--manifest-path",
            "fuzz/Cargo.toml",
            "--locked",
            "--no-default-features",
            "--target-dir",
            "target/fuzz-regressions",
        ],
    )?;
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
    )?;
    generated_assets(root, true)?;
    // The published crates package on their own (the shaders through their links).
    cargo(
        root,
        &[
            "package",
            "--locked",
            "--no-verify",
            "--allow-dirty",
            "-p",
            "tbn-core",
            "-p",
            "tbn-render",
            "-p",
            "tbn-inspector",
        ],
    )
}

/// Writes the built-in scene's textures into `assets/`, or with `check` verifies them.
fn generated_assets(root: &Path, check: bool) -> Result<()> {
    let dir = root.join("assets");
    let dir = dir.to_string_lossy();
    let mut a = vec![
        "run",
        "--locked",
        "-q",
        "-p",
        "tbn-render",
        "--example",
        "assets",
        "--",
    ];
    if check {
        a.push("--check");
    }
    a.push(&dir);
    cargo(root, &a)
}

/// The Khronos conformance models `tests/conformance.rs` judges, rendered by `tbn render`
/// head-on into `docs/conformance/` (next to each model's own screenshot in the shared
/// assets, for the README).
const CONFORMANCE: [&str; 4] = [
    "TextureTransformTest",
    "TextureSettingsTest",
    "TextureCoordinateTest",
    "NegativeScaleTest",
];

/// The shared assets: `$TBN_ASSETS`, else `../shared/assets` beside the repository.
fn assets_dir(root: &Path) -> PathBuf {
    std::env::var_os("TBN_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("../shared/assets"))
}

fn conformance(root: &Path) -> Result<()> {
    let assets = assets_dir(root);
    let out = root.join("docs/conformance");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    for model in CONFORMANCE {
        let file = assets
            .join(model)
            .join("glTF")
            .join(format!("{model}.gltf"));
        let png = out.join(format!("{model}.png"));
        let (file, png) = (file.to_string_lossy(), png.to_string_lossy());
        cargo(
            root,
            &[
                "run",
                "--locked",
                "-q",
                "-p",
                "tbn-inspector",
                "--",
                "render",
                &file,
                "--out",
                &png,
                "--camera",
                "front-ortho",
                "--size",
                "480x480",
                "--force",
            ],
        )?;
    }
    Ok(())
}

/// Pending snapshots: image goldens that a test rewrote as `NAME.new.png` (with
/// `NAME.diff.png` beside), and insta's `NAME.snap.new`.
fn pending(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = p
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_owned();
        if p.is_dir() {
            if name != "target" && !name.starts_with('.') {
                pending(&p, out);
            }
        } else if name.ends_with(".new.png") || name.ends_with(".snap.new") {
            out.push(p);
        }
    }
}

/// Lists changed snapshots and, with `accept`, replaces the accepted ones by them.
fn snapshots(root: &Path, accept: bool) -> Result<()> {
    let mut found = Vec::new();
    pending(&root.join("crates"), &mut found);
    found.sort();
    if found.is_empty() {
        eprintln!("xtask: no changed snapshots");
        return Ok(());
    }
    for p in &found {
        let name = p.to_string_lossy();
        let (accepted, diff) = if let Some(stem) = name.strip_suffix(".new.png") {
            (
                PathBuf::from(format!("{stem}.png")),
                Some(PathBuf::from(format!("{stem}.diff.png"))),
            )
        } else {
            (
                PathBuf::from(name.trim_end_matches(".new").to_owned()),
                None,
            )
        };
        match &diff {
            Some(d) if d.exists() => eprintln!(
                "changed: {} (difference x4: {})",
                accepted.display(),
                d.display()
            ),
            _ => eprintln!("changed: {}", accepted.display()),
        }
        if accept {
            std::fs::rename(p, &accepted).with_context(|| format!("accepting {}", p.display()))?;
            if let Some(d) = diff {
                let _ = std::fs::remove_file(d);
            }
        }
    }
    if accept {
        eprintln!("xtask: accepted {} snapshot(s)", found.len());
    } else {
        eprintln!(
            "xtask: {} changed; `cargo xtask snapshots --accept` takes them",
            found.len()
        );
    }
    Ok(())
}

/// The npm packages of `xtask/node-tools` (gltfpack, the Khronos validator, glTF
/// Transform): the peers and checkers some tests run.
const NODE_TOOLS: &str = "xtask/node-tools";

/// Installs [`NODE_TOOLS`] with `npm ci` unless the installed ones match the lock file
/// (Node and npm come from apt when missing and this runs as root), and points the tests
/// at them with `TBN_NODE_TOOLS`. Without npm the tests that need them skip with a notice.
fn node_tools(root: &Path) {
    let dir = root.join(NODE_TOOLS);
    let lock = std::fs::read(dir.join("package-lock.json")).unwrap_or_default();
    let stamp = dir.join("node_modules/.tbn-installed-lock");
    let installed = std::fs::read(&stamp).is_ok_and(|s| s == lock);
    if !installed {
        let have_npm = || {
            Command::new("npm")
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        };
        let npm = have_npm() || (can_apt() && apt_install(&["nodejs", "npm"]) && have_npm());
        if !npm {
            eprintln!(
                "xtask: no npm: the tests that run gltfpack and the glTF validator will skip"
            );
            return;
        }
        eprintln!("xtask: npm ci in {}", dir.display());
        let ok = Command::new("npm")
            .args(["ci", "--no-audit", "--no-fund", "--loglevel=error"])
            .current_dir(&dir)
            .status()
            .is_ok_and(|s| s.success());
        if !ok || std::fs::write(&stamp, &lock).is_err() {
            eprintln!("xtask: npm ci failed: the tests that run node tools will skip");
            return;
        }
    }
    let modules = dir.join("node_modules").to_string_lossy().into_owned();
    eprintln!("xtask: node tools at {modules}");
    TEST_ENV.with(|e| e.borrow_mut().push(("TBN_NODE_TOOLS", modules)));
}

/// Mesa's lavapipe: Vulkan on the CPU, deterministic run to run.
const LAVAPIPE_ICD: &str = "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json";

/// Makes sure the image tests have an adapter. Unless `TBN_GPU=native` asks for the
/// machine's own GPU, they are pinned to lavapipe (the golden images were made on it);
/// lavapipe is installed with apt when missing and this runs as root on Debian/Ubuntu.
fn prepare_gpu() -> Result<()> {
    if std::env::var("TBN_GPU").as_deref() == Ok("native") {
        eprintln!("xtask: TBN_GPU=native: image tests use the first adapter wgpu finds");
        return Ok(());
    }
    if !Path::new(LAVAPIPE_ICD).exists() {
        if !can_apt() {
            bail!(
                "the image tests need a Vulkan driver; install Mesa's lavapipe with\n  \
                 sudo apt-get install -y mesa-vulkan-drivers libvulkan1\n\
                 (or set TBN_GPU=native to use this machine's GPU)"
            );
        }
        if !apt_install(&["mesa-vulkan-drivers", "libvulkan1"]) || !Path::new(LAVAPIPE_ICD).exists()
        {
            bail!("installing mesa-vulkan-drivers failed; see the apt output above");
        }
    }
    ensure_xvfb();
    eprintln!("xtask: image tests pinned to lavapipe ({LAVAPIPE_ICD}, WGPU_BACKEND=vulkan)");
    // `std::env::set_var` is unsafe in edition 2024, so the variables go on each command.
    TEST_ENV.with(|e| {
        e.borrow_mut().extend(
            [
                ("VK_ICD_FILENAMES", LAVAPIPE_ICD),
                ("WGPU_BACKEND", "vulkan"),
                ("NODEVICE_SELECT", "1"),
                // Debian's validation layers report a false SPIR-V error on every shader.
                ("WGPU_DEBUG", "0"),
            ]
            .map(|(k, v)| (k, v.to_owned())),
        )
    });
    Ok(())
}

thread_local! {
    /// Environment for every cargo command: the GPU pins and where the node tools are.
    static TEST_ENV: std::cell::RefCell<Vec<(&'static str, String)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// The inspector's screenshot test runs the window under Xvfb; installs it when missing
/// and possible. Without it that one test skips with a notice.
fn ensure_xvfb() {
    if Path::new("/usr/bin/xvfb-run").exists() {
        return;
    }
    if !can_apt() || !apt_install(&["xvfb", "xauth"]) {
        eprintln!(
            "xtask: no xvfb-run: the inspector screenshot test will skip (apt-get install xvfb xauth)"
        );
    }
}

/// Running as root on a system with apt-get.
fn can_apt() -> bool {
    let root = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false);
    root && Path::new("/usr/bin/apt-get").exists()
}

/// `apt-get install -y PACKAGES`, retried once after `apt-get update`.
fn apt_install(packages: &[&str]) -> bool {
    eprintln!("xtask: installing {}", packages.join(" "));
    let install = || {
        Command::new("apt-get")
            .args(["install", "-y", "-q"])
            .args(packages)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .map(|s| s.success())
            .unwrap_or(false)
    };
    install() || {
        let _ = Command::new("apt-get").args(["update", "-q"]).status();
        install()
    }
}
