//! Writing the hand-made glTF files of `tbn_test_assets::gltf` to scratch folders and
//! loading them.

use std::fs;
use std::path::{Path, PathBuf};

use tbn_core::loaders;
use tbn_core::{LoadError, Scene};

/// A fresh, empty scratch folder for one test.
pub fn scratch(name: &str) -> tbn_test_assets::Scratch {
    tbn_test_assets::Scratch::new(&format!("core-loaders-{name}"))
}

pub fn write(dir: &Path, name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    fs::write(&path, contents).expect("write test file");
    path
}

pub fn load_json(name: &str, json: &str) -> Result<Scene, LoadError> {
    let dir = scratch(name);
    let path = write(&dir, &format!("{name}.gltf"), json);
    loaders::load(&path)
}
