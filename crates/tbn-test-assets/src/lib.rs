//! # tbn-test-assets
//!
//! Where the project's shared third-party test assets live: `$TBN_ASSETS`, else
//! `../shared/assets` beside the repository root. Used by the tests and the benchmark of
//! every crate; meaningful only in a checkout of the repository, so it is not published
//! and the published crates take it as a dev-dependency only.

use std::path::PathBuf;

pub mod gltf;
pub mod lenient;
pub mod node;
mod scratch;

pub use scratch::Scratch;

/// The assets folder, or `Err(path looked at)` when it is absent (callers skip with a
/// notice naming it).
pub fn dir() -> Result<PathBuf, PathBuf> {
    let dir = std::env::var_os("TBN_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../../shared/assets"
            ))
        });
    if dir.is_dir() { Ok(dir) } else { Err(dir) }
}

/// The assets folder for a test that skips without it: `None` after printing a notice
/// (to stderr, where the test harness shows it) that names the folder looked at.
#[allow(clippy::print_stderr)]
pub fn dir_or_skip() -> Option<PathBuf> {
    dir()
        .map_err(|d| {
            eprintln!(
                "skipping: shared assets not found at {} (set TBN_ASSETS)",
                d.display()
            )
        })
        .ok()
}

/// Every asset file of the shared folder the tests open, relative to [`dir`]: the glTF,
/// GLB and OBJ files of all eleven sample assets.
pub const FILES: [&str; 11] = [
    "NormalTangentTest/glTF/NormalTangentTest.gltf",
    "NormalTangentTest/glTF-Binary/NormalTangentTest.glb",
    "NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf",
    "NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
    "AnisotropyStrengthTest/glTF/AnisotropyStrengthTest.gltf",
    "Avocado/glTF/Avocado.gltf",
    "WaterBottle/glTF/WaterBottle.gltf",
    "ToyCar/glTF/ToyCar.gltf",
    "BoxWithSpaces/glTF/Box With Spaces.gltf",
    "AvocadoOBJ/avocado.obj",
    "LearnWgpuCube/cube.obj",
];

/// The npm packages `cargo xtask test` installs from `xtask/node-tools` (gltfpack, the
/// Khronos glTF validator, glTF Transform): `$TBN_NODE_TOOLS`, else that folder's
/// `node_modules`; `None` after a notice when absent (run `npm ci` there, or `cargo xtask
/// test`).
#[allow(clippy::print_stderr)]
pub fn node_modules_or_skip() -> Option<PathBuf> {
    let dir = std::env::var_os("TBN_NODE_TOOLS")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../xtask/node-tools/node_modules"
            ))
        });
    if dir.join(".bin").is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "skipping: node tools not found at {} (npm ci in xtask/node-tools, or set TBN_NODE_TOOLS)",
            dir.display()
        );
        None
    }
}

/// A node tool's command (`gltfpack`, `gltf-transform`) from [`node_modules_or_skip`].
pub fn node_tool_or_skip(name: &str) -> Option<PathBuf> {
    node_modules_or_skip().map(|d| d.join(".bin").join(name))
}

/// ToyCar (from [`dir`]) after `gltfpack -cc` (quantized attributes, meshopt-compressed
/// buffers: what gltfpack users ship), written to `out_dir/ToyCar-cc.glb`; `None` after a
/// notice without the assets or the node tools. Panics when gltfpack fails.
pub fn toycar_packed_or_skip(out_dir: &std::path::Path) -> Option<PathBuf> {
    let original = dir_or_skip()?.join("ToyCar/glTF/ToyCar.gltf");
    let gltfpack = node_tool_or_skip("gltfpack")?;
    let packed = out_dir.join("ToyCar-cc.glb");
    let _ = std::fs::remove_file(&packed);
    let o = std::process::Command::new(&gltfpack)
        .arg("-i")
        .arg(&original)
        .arg("-o")
        .arg(&packed)
        .arg("-cc")
        .output()
        .unwrap_or_else(|e| panic!("running {}: {e}", gltfpack.display()));
    assert!(
        o.status.success(),
        "gltfpack: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    Some(packed)
}
