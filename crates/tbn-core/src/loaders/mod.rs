//! Loaders: glTF 2.0 (feature `gltf`) and OBJ + MTL (feature `obj`).
//!
//! Loading resolves every buffer and image *path or byte range* but decodes no pixels;
//! see [`crate::Image::decode`]. Every primitive a loader returns passes
//! [`crate::Primitive::validate`], has only finite values, and has normals where the file
//! has none: flat ([`crate::normals::flat`]) for glTF, as its specification requires, and
//! smooth ([`crate::normals::angle_weighted`]) for OBJ.

#[cfg(feature = "gltf")]
pub mod gltf;
#[cfg(feature = "obj")]
pub mod obj;

use std::path::Path;

use crate::error::{LoadError, MeshError};
use crate::mesh::{Primitive, Scene};

/// Largest element count a loader accepts for any one attribute or index list
/// (2^28, about 268 million), refused before allocating.
pub const MAX_ELEMENTS: usize = 1 << 28;

/// Loads a `.gltf`, `.glb` or `.obj` file, chosen by extension (case-insensitive).
pub fn load(path: &Path) -> Result<Scene, LoadError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("gltf") | Some("glb") => {
            #[cfg(feature = "gltf")]
            return gltf::load(path);
            #[cfg(not(feature = "gltf"))]
            return Err(LoadError::FeatureDisabled {
                path: path.to_owned(),
                format: "glTF",
                feature: "gltf",
            });
        }
        Some("obj") => {
            #[cfg(feature = "obj")]
            return obj::load(path);
            #[cfg(not(feature = "obj"))]
            return Err(LoadError::FeatureDisabled {
                path: path.to_owned(),
                format: "OBJ",
                feature: "obj",
            });
        }
        _ => Err(LoadError::UnsupportedFormat {
            path: path.to_owned(),
        }),
    }
}

/// The checks every loader applies to a primitive before returning it: the invariants of
/// [`Primitive`], finite values, and normals (reconstructed when `primitive.normals` is
/// empty).
#[cfg_attr(not(any(feature = "gltf", feature = "obj")), allow(dead_code))]
pub(crate) fn finish_primitive(mut primitive: Primitive) -> Result<Primitive, MeshError> {
    if primitive.normals.is_empty() && !primitive.positions.is_empty() {
        // Validate indices before reconstructing from them.
        let probe = Primitive {
            normals: vec![glam::Vec3::Z; primitive.positions.len()],
            ..primitive.clone()
        };
        probe.validate()?;
        primitive.normals =
            crate::normals::angle_weighted(&primitive.positions, &primitive.indices);
        primitive.normals_reconstructed = true;
    }
    primitive.validate()?;
    if let Some((attribute, index)) = primitive.first_non_finite() {
        return Err(MeshError::NonFinite { attribute, index });
    }
    Ok(primitive)
}
