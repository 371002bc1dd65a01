//! The asset files under a folder, for `tbn check DIR` and `tbn fix DIR`.

use std::path::{Path, PathBuf};

/// The extensions tbn opens.
pub const ASSET_EXTENSIONS: [&str; 3] = ["gltf", "glb", "obj"];

/// Whether `path` names a file tbn opens, by its extension.
pub fn is_asset(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| ASSET_EXTENSIONS.iter().any(|a| e.eq_ignore_ascii_case(a)))
}

/// Every asset file under `dir`, recursively, sorted; folders and files whose names
/// start with `.` are left out (temporary files of interrupted writes among them).
pub fn asset_files(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d)? {
            let path = entry?.path();
            let hidden = path
                .file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with('.'));
            if hidden {
                continue;
            }
            if path.is_dir() {
                stack.push(path);
            } else if is_asset(&path) {
                out.push(path);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// The files named on a command line, folders expanded into the assets under them.
pub fn expand(paths: &[PathBuf]) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            out.extend(asset_files(p)?);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}
