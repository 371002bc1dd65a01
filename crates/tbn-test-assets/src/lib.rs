//! # tbn-test-assets
//!
//! Where the project's shared third-party test assets live: `$TBN_ASSETS`, else
//! `../shared/assets` beside the repository root. Used by the tests and the benchmark of
//! every crate; meaningful only in a checkout of the repository, so it is not published
//! and the published crates take it as a dev-dependency only.

use std::path::PathBuf;

pub mod gltf;
pub mod lenient;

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
