//! Fixing a glTF file's tangents: every primitive whose material reads a tangent frame
//! (normal, clearcoat normal or anisotropy texture) gets the TANGENT attribute the
//! policy ([`crate::policy`]) decides, written into the document itself; everything else in
//! the file stays as it was.
//!
//! The edit works on the file's JSON (`serde_json::Value`, in its key order), not on a
//! reconstruction from [`Scene`]: meshes, materials, animations, skins, cameras, `extras`
//! and unknown extensions come back as they were, image bytes are never touched, and only
//! the accessors and buffer views a fix replaced — and nothing else references any more —
//! are removed (unless the file uses an extension tbn does not know, which might refer to
//! them where tbn cannot see). New data is appended to one buffer (the GLB binary chunk, or the first
//! buffer with data); the old bytes stay unless [`FixOptions::compact`] asks.
//!
//! Where a vertex's corners get different frames the vertex is split: every attribute of
//! the primitive (all UV sets, colours, joints, weights, custom attributes) and of its
//! morph targets is copied for the new vertex, element by element in its own component
//! type, and the index list is rewritten. Vertices are never merged.
//!
//! A file that does not load ([`crate::loaders::gltf::load_slice`]) is refused: its errors
//! would be written out again. A primitive without NORMAL (flat-shaded by glTF's rule) or
//! without the UV set is left as it was, with the reason.

mod edit;
mod from_obj;
mod split;
mod write;

use std::path::Path;

use serde_json::{Map, Value};

use crate::error::{LoadError, TangentError};
use crate::loaders::gltf::{self, Doc};
use crate::mesh::Scene;
use crate::policy::{self, Decision, TangentPolicy};
use crate::tangents::{TangentMethod, TangentOptions};

pub use from_obj::obj_to_gltf;

/// What `tbn fix` should do.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FixOptions {
    /// The method for the tangents it writes.
    pub method: TangentMethod,
    /// The UV set tangents are derived from, instead of the one the material's tangent
    /// texture samples.
    pub uv_set: Option<usize>,
    /// Replace valid stored tangents too.
    pub regenerate: bool,
    /// Remove TANGENT from primitives whose material reads no tangent frame.
    pub strip_unused: bool,
    /// Drop buffer bytes no view refers to any more.
    pub compact: bool,
}

impl Default for FixOptions {
    fn default() -> Self {
        FixOptions {
            method: TangentMethod::MikkTSpace,
            uv_set: None,
            regenerate: false,
            strip_unused: false,
            compact: false,
        }
    }
}

/// The kind of file written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Container {
    /// `.gltf` JSON, its new buffer data in a `.bin` beside it.
    Gltf,
    /// `.glb`, the buffer in its binary chunk.
    Glb,
}

impl Container {
    /// The container of a path, by its extension (`.glb`, else glTF JSON).
    #[must_use]
    pub fn of(path: &Path) -> Container {
        let glb = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
        if glb { Container::Glb } else { Container::Gltf }
    }
}

/// What was done to one primitive.
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(tag = "action", rename_all = "kebab-case"))]
pub enum Action {
    /// TANGENT written (added or replaced).
    WroteTangents {
        /// The method.
        method: TangentMethod,
        /// Vertices that had to be split.
        split_vertices: usize,
        /// Vertices added by the splits.
        added_vertices: usize,
    },
    /// The stored tangents are valid and were kept.
    KeptStored,
    /// TANGENT removed: nothing reads it.
    RemovedTangents,
    /// No tangents needed, none present.
    NotNeeded,
    /// Needed but not written, and why.
    Left {
        /// Why.
        reason: String,
    },
}

/// One primitive's outcome.
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Change {
    /// Mesh index.
    pub mesh: usize,
    /// Primitive index in the mesh.
    pub primitive: usize,
    /// What happened.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub action: Action,
}

/// A fixed file, ready to be written.
#[derive(Clone, Debug)]
pub struct Fixed {
    /// The `.gltf` JSON or the `.glb`.
    pub document: Vec<u8>,
    /// For a `.gltf`: the buffer data file to write beside it, as (path relative to the
    /// document, bytes), if the document refers to one.
    pub bin: Option<(String, Vec<u8>)>,
    /// Relative URIs of the other files the output refers to (buffers, images), which must
    /// sit beside it: the caller copies them when it writes elsewhere than the input.
    pub external: Vec<String>,
    /// Per primitive, what was done.
    pub changes: Vec<Change>,
    /// False when nothing needed doing: then `document` is the input's bytes.
    pub changed: bool,
}

/// Why a file was not fixed.
#[derive(Debug, thiserror::Error)]
pub enum FixError {
    /// The input does not load: the output would inherit its errors.
    #[error("{0} (nothing written)")]
    Load(#[from] LoadError),
    /// A tangent method failed.
    #[error("{path}: mesh {mesh} primitive {primitive}: {source}")]
    Tangents {
        /// The input.
        path: std::path::PathBuf,
        /// Mesh index.
        mesh: usize,
        /// Primitive index.
        primitive: usize,
        /// The failure.
        source: TangentError,
    },
}

/// Fixes the tangents of glTF JSON or GLB `bytes` (of the file `path`, whose external
/// buffers are read from `base_dir`), for an output of kind `container` whose buffer file,
/// for a `.gltf`, is named `bin_name` (without: the file the buffer had, for a fix in
/// place).
///
/// # Errors
/// The file does not load, or a method fails.
pub fn fix_gltf(
    bytes: &[u8],
    base_dir: Option<&Path>,
    path: &Path,
    options: &FixOptions,
    container: Container,
    bin_name: Option<&str>,
) -> Result<Fixed, FixError> {
    let scene = gltf::load_slice(bytes, base_dir, path)?;
    let gltf::Parsed {
        format,
        root: original,
        bin,
    } = gltf::parse(bytes, path)?;
    let input_container = if format == crate::mesh::SourceFormat::Glb {
        Container::Glb
    } else {
        Container::Gltf
    };
    let doc = Doc::new(path, base_dir, &original, bin);
    let mut ed = write::editor(&doc, original.clone())?;
    let before_accessors = edit::counts(&mut ed.root, "accessors", edit::accessor_refs);
    let before_views = edit::counts(&mut ed.root, "bufferViews", edit::view_refs);

    let mut changes = Vec::new();
    let mut changed = false;
    for (m, _, mp) in scene.slots() {
        let action = fix_primitive(&doc, &mut ed, &scene, (m, mp), options)?;
        changed |= matches!(
            action,
            Action::WroteTangents { .. } | Action::RemovedTangents
        );
        changes.push(Change {
            mesh: m,
            primitive: mp.index,
            action,
        });
    }
    // An extension tbn does not know may refer to accessors or views where it cannot see:
    // then nothing is removed (the validator may list the replaced ones as unused).
    if edit::every_extension_known(&original) {
        edit::remove_orphans(
            &mut ed.root,
            "accessors",
            &before_accessors,
            edit::accessor_refs,
        );
        edit::remove_orphans(&mut ed.root, "bufferViews", &before_views, edit::view_refs);
    }
    let dropped = if options.compact {
        edit::compact(&mut ed)
    } else {
        0
    };
    if !changed && dropped == 0 && container == input_container {
        // Nothing to do: the input's bytes, so that fixing a fixed file is a no-op.
        return Ok(Fixed {
            document: bytes.to_vec(),
            bin: None,
            external: write::external_uris(&original, None, true),
            changes,
            changed: false,
        });
    }
    // A GLB made from a .gltf holds its images, as GLBs do.
    let embed = container == Container::Glb && input_container == Container::Gltf;
    if embed {
        write::embed_images(&doc, &mut ed)?;
    }
    if changed {
        write::sign(&mut ed.root);
    }
    let (document, bin) = write::serialize(ed, container, bin_name);
    let external = write::external_uris(&original, write::main_buffer(&doc), !embed);
    Ok(Fixed {
        document,
        bin,
        external,
        changes,
        changed: true,
    })
}

/// The policy `options` stand for.
fn policy(options: &FixOptions) -> TangentPolicy {
    if options.regenerate {
        TangentPolicy::Regenerate(options.method)
    } else {
        TangentPolicy::Auto
    }
}

/// The frames the policy's `Generate { method, uv_set }` asks for, with `options`'
/// method and UV set where they choose otherwise.
fn generate(
    p: &crate::mesh::Primitive,
    method: TangentMethod,
    uv_set: usize,
    options: &FixOptions,
) -> Result<(crate::tangents::TangentFrames, Action), TangentError> {
    // The policy's default method gives way to the one asked for.
    let method = if method == TangentMethod::MikkTSpace {
        options.method
    } else {
        method
    };
    let uv_set = options.uv_set.unwrap_or(uv_set);
    let frames = crate::generate(
        p,
        &TangentOptions {
            uv_set,
            ..TangentOptions::new(method)
        },
    )?;
    let action = Action::WroteTangents {
        method,
        split_vertices: frames.split_vertices,
        added_vertices: frames.tangents.len() - frames.vertex_count,
    };
    Ok((frames, action))
}

/// Decides and carries out the fix of one primitive.
fn fix_primitive(
    doc: &Doc<'_>,
    ed: &mut Editor,
    scene: &Scene,
    (m, mp): (usize, &crate::mesh::MeshPrimitive),
    options: &FixOptions,
) -> Result<Action, FixError> {
    let p = &mp.primitive;
    let attributes = |root: &Map<String, Value>| -> Map<String, Value> {
        root.get("meshes")
            .and_then(|v| v.get(m))
            .and_then(|v| v.get("primitives"))
            .and_then(|v| v.get(mp.index))
            .and_then(|v| v.get("attributes"))
            .and_then(Value::as_object)
            .cloned()
            .unwrap_or_default()
    };
    let stored = attributes(doc.root);
    let needed = scene.material_of(p).is_some_and(|mat| mat.needs_tangents());
    if !needed && options.strip_unused && stored.contains_key("TANGENT") {
        split::primitive_mut(&mut ed.root, m, mp.index)
            .and_then(|prim| prim.get_mut("attributes"))
            .and_then(Value::as_object_mut)
            .map(|a| a.remove("TANGENT"));
        return Ok(Action::RemovedTangents);
    }
    match policy::decide(scene, p, policy(options)) {
        Decision::KeepStored { .. } => Ok(Action::KeptStored),
        Decision::NotNeeded { .. } => Ok(Action::NotNeeded),
        Decision::Impossible { reason } => Ok(Action::Left { reason }),
        Decision::Generate { method, uv_set, .. } => {
            if !stored.contains_key("NORMAL") {
                return Ok(Action::Left {
                    reason: "the primitive has no NORMAL, so glTF shades it flat and ignores \
                             tangents; add normals first"
                        .into(),
                });
            }
            let (frames, action) =
                generate(p, method, uv_set, options).map_err(|source| FixError::Tangents {
                    path: doc.path.to_owned(),
                    mesh: m,
                    primitive: mp.index,
                    source,
                })?;
            split::write_frames(doc, ed, (m, mp.index), &frames, &p.indices)?;
            Ok(action)
        }
    }
}

use edit::Editor;
