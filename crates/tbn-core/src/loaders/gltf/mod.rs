//! glTF 2.0 loader (`.gltf` JSON and `.glb` binary), lenient about what tbn does not use.
//!
//! The document is parsed into a `serde_json::Value` and read for the parts a scene needs
//! — meshes, their accessors, materials, textures, samplers, images and the default
//! scene's nodes — each checked as it is read. Nothing else is validated or resolved:
//! animations, skins, cameras, unused buffers and textures and unknown extensions never
//! stop a file from loading, and what was passed over goes into [`Scene::skipped`]. (The
//! `gltf` crate's typed document refuses a file as a whole on the first field of an
//! unexpected type; a `Value` also keeps every byte of what a writer does not touch.)
//!
//! Supported on top of the core specification: `KHR_mesh_quantization` (integer
//! attributes, normalised or not), `EXT_meshopt_compression` (decoded with meshoptimizer,
//! feature `meshopt`), sparse accessors and accessors without a buffer view,
//! `KHR_texture_transform`, and `EXT_texture_webp`. Buffers are resolved lazily (the GLB
//! binary chunk, `data:` URIs, files next to the asset); no image is decoded. A file that
//! *requires* an extension tbn cannot honour for its geometry (Draco, instancing) is
//! refused with the extension's name. Every error names the file and the object and field
//! at fault, and no input makes the loader panic.

pub(crate) mod accessors;
pub(crate) mod container;
pub(crate) mod json;
mod materials;
mod meshes;
mod nodes;
pub(crate) mod uris;
pub(crate) mod views;

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use serde_json::{Map, Value};

use crate::error::LoadError;
use crate::mesh::{Scene, Skipped, SourceFormat};

/// Extensions whose meaning tbn applies (or that change nothing it draws).
const UNDERSTOOD: [&str; 5] = [
    "KHR_texture_transform",
    "KHR_mesh_quantization",
    "EXT_meshopt_compression",
    "KHR_meshopt_compression",
    "EXT_texture_webp",
];

/// Extensions that change the geometry in a way tbn does not decode: a file that requires
/// one cannot be shown as it means.
const GEOMETRY_UNSUPPORTED: [(&str, &str); 2] = [
    (
        "KHR_draco_mesh_compression",
        "Draco-compressed geometry is not decoded",
    ),
    (
        "EXT_mesh_gpu_instancing",
        "GPU instancing of nodes is not expanded",
    ),
];

/// A document being loaded: its JSON, its binary chunk, and the buffers and views read so
/// far.
pub(crate) struct Doc<'a> {
    pub(crate) path: &'a Path,
    pub(crate) base_dir: Option<&'a Path>,
    pub(crate) root: &'a Map<String, Value>,
    pub(crate) bin: Option<&'a [u8]>,
    buffers: RefCell<HashMap<usize, Arc<[u8]>>>,
    decoded_views: RefCell<HashMap<usize, Arc<[u8]>>>,
    /// What was passed over, with the reason.
    pub(crate) skipped: RefCell<Vec<Skipped>>,
}

impl<'a> Doc<'a> {
    /// A document over parsed JSON `root` and the GLB binary chunk `bin`, if any; buffers
    /// and views are read on demand. `path` names the file in errors; external files are
    /// resolved against `base_dir`.
    pub(crate) fn new(
        path: &'a Path,
        base_dir: Option<&'a Path>,
        root: &'a Map<String, Value>,
        bin: Option<&'a [u8]>,
    ) -> Self {
        Doc {
            path,
            base_dir,
            root,
            bin,
            buffers: RefCell::default(),
            decoded_views: RefCell::default(),
            skipped: RefCell::default(),
        }
    }

    /// A malformed-document error about this file.
    pub(crate) fn malformed(&self, message: String) -> LoadError {
        LoadError::MalformedGltf {
            path: self.path.to_owned(),
            message,
        }
    }

    /// Records that `part` was passed over, and why.
    pub(crate) fn skip(&self, part: impl Into<String>, reason: impl Into<String>) {
        self.skipped.borrow_mut().push(Skipped {
            part: part.into(),
            reason: reason.into(),
        });
    }

    /// The bytes of buffer `index`, read once.
    pub(crate) fn buffer(&self, index: usize) -> Result<Arc<[u8]>, LoadError> {
        if let Some(b) = self.buffers.borrow().get(&index) {
            return Ok(b.clone());
        }
        let b = uris::load_buffer(self, index)?;
        self.buffers.borrow_mut().insert(index, b.clone());
        Ok(b)
    }
}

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
    let Parsed { format, root, bin } = parse(bytes, path)?;
    let doc = Doc::new(path, base_dir, &root, bin);
    check_extensions(&doc)?;
    note_unused_parts(&doc);
    let images = materials::load_images(&doc)?;
    let materials = materials::load_materials(&doc, &images)?;
    let meshes = meshes::load_meshes(&doc)?;
    let instances = nodes::load_instances(&doc)?;
    Ok(Scene {
        format,
        meshes,
        materials,
        images,
        instances,
        skipped: doc.skipped.into_inner(),
    })
}

/// A `.gltf` or `.glb` file as the loader and `tbn fix` first read it.
pub(crate) struct Parsed<'a> {
    /// `Gltf` or `Glb`.
    pub format: SourceFormat,
    /// The JSON root object.
    pub root: Map<String, Value>,
    /// The GLB's binary chunk.
    pub bin: Option<&'a [u8]>,
}

/// Splits a GLB container (or takes the bytes as glTF JSON) and parses the JSON root.
///
/// # Errors
/// [`LoadError::MalformedGltf`] naming `path`: a broken GLB container, invalid JSON, or a
/// document that is not a JSON object.
pub(crate) fn parse<'a>(bytes: &'a [u8], path: &Path) -> Result<Parsed<'a>, LoadError> {
    let malformed = |message: String| LoadError::MalformedGltf {
        path: path.to_owned(),
        message,
    };
    let (format, json, bin) = if bytes.starts_with(b"glTF") {
        let glb = container::split(bytes).map_err(malformed)?;
        (SourceFormat::Glb, glb.json, glb.bin)
    } else {
        (SourceFormat::Gltf, bytes, None)
    };
    let value: Value =
        serde_json::from_slice(json).map_err(|e| malformed(format!("invalid JSON: {e}")))?;
    let Value::Object(root) = value else {
        return Err(malformed("the document is not a JSON object".into()));
    };
    Ok(Parsed { format, root, bin })
}

/// Refuses a file that requires an extension tbn cannot honour for its geometry; notes the
/// other extensions it does not apply.
fn check_extensions(doc: &Doc<'_>) -> Result<(), LoadError> {
    let required = json::strings(doc.root, "extensionsRequired");
    for name in &required {
        if let Some((_, reason)) = GEOMETRY_UNSUPPORTED.iter().find(|(n, _)| n == name) {
            return Err(LoadError::UnsupportedExtension {
                path: doc.path.to_owned(),
                extension: (*name).to_owned(),
                reason: (*reason).to_owned(),
            });
        }
        if (*name == "EXT_meshopt_compression" || *name == "KHR_meshopt_compression")
            && !cfg!(feature = "meshopt")
        {
            return Err(LoadError::UnsupportedExtension {
                path: doc.path.to_owned(),
                extension: (*name).to_owned(),
                reason: "meshopt decoding was not compiled in (cargo feature `meshopt`)".into(),
            });
        }
    }
    for name in json::strings(doc.root, "extensionsUsed") {
        if UNDERSTOOD.contains(&name) {
            continue;
        }
        let reason = if name.starts_with("KHR_materials_") {
            "material extension: tbn shades with the base colour and normal map only"
        } else if required.contains(&name) {
            "required by the file but not applied by tbn"
        } else {
            "not applied by tbn"
        };
        doc.skip(format!("extension {name}"), reason);
    }
    Ok(())
}

/// Notes the top-level parts a scene of tbn's leaves out.
fn note_unused_parts(doc: &Doc<'_>) {
    for (key, reason) in [
        ("animations", "not played: meshes are shown at rest"),
        (
            "skins",
            "not applied: skinned meshes are shown in their bind pose",
        ),
        ("cameras", "not used: tbn frames the scene itself"),
    ] {
        if let Some(n) = doc.root.get(key).and_then(Value::as_array).map(Vec::len)
            && n > 0
        {
            doc.skip(format!("{n} {key}"), reason);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_glb_header_is_an_error() {
        assert!(load_slice(b"glTF\x02\0\0\0\x04\0\0\0", None, Path::new("x.glb")).is_err());
        assert!(load_slice(b"glTF", None, Path::new("x.glb")).is_err());
    }

    #[test]
    fn a_required_geometry_extension_is_refused_by_name() {
        let json = br#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"],
            "extensionsRequired":["KHR_draco_mesh_compression"]}"#;
        match load_slice(json, None, Path::new("d.gltf")) {
            Err(LoadError::UnsupportedExtension { extension, .. }) => {
                assert_eq!(extension, "KHR_draco_mesh_compression");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unused_parts_and_unknown_extensions_are_noted_not_refused() {
        let json = br#"{"asset":{"version":"2.0"},"extensionsUsed":["EXT_whatever"],
            "animations":[{"channels":[{"sampler":0,"target":{"path":"pointer"}}],"samplers":[]}],
            "cameras":[{"type":"perspective"}]}"#;
        let scene = load_slice(json, None, Path::new("a.gltf")).expect("loads");
        let parts: Vec<&str> = scene.skipped.iter().map(|s| s.part.as_str()).collect();
        assert_eq!(
            parts,
            ["extension EXT_whatever", "1 animations", "1 cameras"]
        );
    }
}
