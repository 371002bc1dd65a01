//! glTF 2.0 loader (`.gltf` JSON and `.glb` binary).
//!
//! Buffers are resolved here (the GLB binary chunk, `data:` URIs, files next to the asset),
//! never through `gltf::import`, so no image is decoded. Every accessor is bounds-checked
//! before `gltf`'s reader touches it: a malformed file gives a typed [`LoadError`] naming
//! the file, mesh, primitive, attribute and accessor, never a panic.

mod accessors;
mod materials;
mod meshes;
mod nodes;
mod uris;

use std::path::Path;

use gltf::Document;
use gltf::json::validation::Checked;
use gltf::mesh::Semantic;

use crate::error::LoadError;
use crate::mesh::{Scene, SourceFormat};

/// Loads a `.gltf` or `.glb` file; buffers and images are resolved relative to its folder.
pub fn load(path: &Path) -> Result<Scene, LoadError> {
    let bytes = std::fs::read(path).map_err(|source| LoadError::Io {
        path: path.to_owned(),
        source,
    })?;
    load_slice(&bytes, path.parent(), path)
}

/// Loads glTF JSON or GLB bytes (told apart by the GLB magic).
///
/// External buffer and image URIs are resolved against `base_dir`; with `None`, external
/// buffers are refused and image paths are left relative. `path_for_errors` names the
/// asset in every error.
pub fn load_slice(
    bytes: &[u8],
    base_dir: Option<&Path>,
    path_for_errors: &Path,
) -> Result<Scene, LoadError> {
    let path = path_for_errors;
    let malformed = |message: String| LoadError::MalformedGltf {
        path: path.to_owned(),
        message,
    };
    let format = if bytes.starts_with(b"glTF") {
        check_glb_header(bytes).map_err(malformed)?;
        SourceFormat::Glb
    } else {
        SourceFormat::Gltf
    };
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| malformed(e.to_string()))?;
    let mut root = document.into_json();
    prepare_json(&mut root).map_err(malformed)?;
    let document = Document::from_json(root).map_err(|e| malformed(e.to_string()))?;

    let buffers = uris::resolve_buffers(&document, blob, base_dir, path)?;
    let images = materials::load_images(&document, &buffers, base_dir, path)?;
    let materials = materials::load_materials(&document).map_err(malformed)?;
    let (meshes, skipped) = meshes::load_meshes(&document, &buffers, path)?;
    let instances = nodes::load_instances(&document).map_err(malformed)?;
    Ok(Scene {
        format,
        meshes,
        materials,
        images,
        instances,
        skipped,
    })
}

/// Checks the 12-byte GLB header far enough that `gltf`'s parser cannot underflow on it.
fn check_glb_header(bytes: &[u8]) -> Result<(), String> {
    let length = bytes
        .get(8..12)
        .and_then(|b| <[u8; 4]>::try_from(b).ok())
        .map(u32::from_le_bytes)
        .ok_or_else(|| format!("GLB header truncated ({} bytes)", bytes.len()))?;
    if length < 20 {
        return Err(format!(
            "GLB header declares a total length of {length} bytes, less than a header and one chunk"
        ));
    }
    Ok(())
}

/// Fixes up the raw JSON before `gltf` validates it: drops vertex attributes whose
/// semantic `gltf` does not know (application-specific `_NAME` attributes are valid glTF
/// but would fail validation), and checks the one index that `gltf`'s validation reads
/// unchecked (POSITION's accessor).
fn prepare_json(root: &mut gltf::json::Root) -> Result<(), String> {
    let accessor_count = root.accessors.len();
    for (m, mesh) in root.meshes.iter_mut().enumerate() {
        for (p, primitive) in mesh.primitives.iter_mut().enumerate() {
            primitive
                .attributes
                .retain(|semantic, _| matches!(semantic, Checked::Valid(_)));
            if let Some(index) = primitive
                .attributes
                .get(&Checked::Valid(Semantic::Positions))
                && index.value() >= accessor_count
            {
                return Err(format!(
                    "mesh {m} primitive {p}: POSITION refers to accessor {}, but there are only {accessor_count}",
                    index.value()
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_glb_header_is_an_error() {
        assert!(load_slice(b"glTF\x02\0\0\0\x04\0\0\0", None, Path::new("x.glb")).is_err());
        assert!(load_slice(b"glTF", None, Path::new("x.glb")).is_err());
    }
}
