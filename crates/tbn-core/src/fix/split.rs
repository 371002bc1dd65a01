//! Writing a primitive's new frames into the document: a TANGENT accessor, and where the
//! method split vertices, every attribute and morph-target attribute copied for the new
//! vertices (in its own component type) and a new index list.

use serde_json::{Map, Value};

use super::edit::{ARRAY_BUFFER, Editor};
use crate::error::LoadError;
use crate::loaders::gltf::Doc;
use crate::loaders::gltf::accessors::{ReadError, accessor};
use crate::tangents::TangentFrames;

/// Primitive `p` of mesh `m` in the JSON, for editing.
pub(crate) fn primitive_mut(
    root: &mut Map<String, Value>,
    m: usize,
    p: usize,
) -> Option<&mut Map<String, Value>> {
    root.get_mut("meshes")?
        .get_mut(m)?
        .get_mut("primitives")?
        .get_mut(p)?
        .as_object_mut()
}

/// A problem reading an accessor of primitive (m, p), as a load error naming it.
fn named(doc: &Doc<'_>, (m, p): (usize, usize), e: ReadError) -> LoadError {
    match e {
        ReadError::Load(e) => e,
        ReadError::Mesh(source) => LoadError::Primitive {
            path: doc.path.to_owned(),
            mesh: m,
            primitive: p,
            source,
        },
    }
}

/// Writes `frames` (made for primitive `p` of mesh `m`, whose index list is `indices`)
/// into the document.
pub(crate) fn write_frames(
    doc: &Doc<'_>,
    ed: &mut Editor,
    (m, p): (usize, usize),
    frames: &TangentFrames,
    indices: &[u32],
) -> Result<(), LoadError> {
    let floats: Vec<f32> = frames.tangents.iter().flat_map(|t| t.to_array()).collect();
    let tangent = ed.add_floats(&floats, "VEC4", 4);
    let split = frames.tangents.len() != frames.vertex_count;
    let original = doc
        .root
        .get("meshes")
        .and_then(|v| v.get(m))
        .and_then(|v| v.get("primitives"))
        .and_then(|v| v.get(p))
        .and_then(Value::as_object)
        .cloned()
        .unwrap_or_default();
    let mut attributes = original
        .get("attributes")
        .and_then(Value::as_object)
        .cloned()
        .unwrap_or_default();
    let mut targets: Vec<Map<String, Value>> = original
        .get("targets")
        .and_then(Value::as_array)
        .map(|t| t.iter().filter_map(|x| x.as_object().cloned()).collect())
        .unwrap_or_default();
    let source: Vec<u32> = frames.source_vertices().collect();
    if split {
        for (name, index) in attributes.iter_mut().filter(|(n, _)| *n != "TANGENT") {
            *index = expand(doc, ed, (m, p), index, name, &source)?.into();
        }
        for (t, target) in targets.iter_mut().enumerate() {
            for (name, index) in target.iter_mut() {
                let what = format!("target {t} {name}");
                *index = expand(doc, ed, (m, p), index, &what, &source)?.into();
            }
        }
    }
    attributes.insert("TANGENT".into(), tangent.into());
    let indices = match split {
        true => {
            let list = frames
                .indices(indices)
                .map_err(|e| named(doc, (m, p), ReadError::Mesh(e)))?;
            Some(ed.add_indices(&list))
        }
        false => None,
    };
    let Some(prim) = primitive_mut(&mut ed.root, m, p) else {
        return Ok(());
    };
    prim.insert("attributes".into(), Value::Object(attributes));
    if let Some(i) = indices {
        prim.insert("indices".into(), i.into());
        // Strips and fans were read as lists; the new indices are a list.
        if prim.contains_key("mode") {
            prim.insert("mode".into(), 4.into());
        }
        if !targets.is_empty() {
            prim.insert(
                "targets".into(),
                Value::Array(targets.into_iter().map(Value::Object).collect()),
            );
        }
    }
    Ok(())
}

/// A new accessor holding accessor `index`'s elements in the order `source` gives (new
/// vertex k is old vertex `source[k]`), in its component type, with its `min`/`max`
/// (copying elements changes neither) and other fields.
fn expand(
    doc: &Doc<'_>,
    ed: &mut Editor,
    mp: (usize, usize),
    index: &Value,
    attribute: &str,
    source: &[u32],
) -> Result<usize, LoadError> {
    let Some(i) = index.as_u64().map(|i| i as usize) else {
        return Err(doc.malformed(format!(
            "mesh {} primitive {}: {attribute} is not an accessor index",
            mp.0, mp.1
        )));
    };
    let a = accessor(doc, i, attribute).map_err(|e| named(doc, mp, e))?;
    let raw = a.read_raw(doc, attribute).map_err(|e| named(doc, mp, e))?;
    let size = a.element_size();
    // Vertex attributes start at 4-byte boundaries: pad each element to a stride of 4.
    let stride = size.next_multiple_of(4);
    let mut bytes = Vec::with_capacity(source.len() * stride);
    for &v in source {
        let at = v as usize * size;
        match raw.get(at..at + size) {
            Some(e) => bytes.extend_from_slice(e),
            None => {
                return Err(doc.malformed(format!(
                    "accessor {i} ({attribute}) has {} elements, vertex {v} was asked for",
                    a.count
                )));
            }
        }
        bytes.resize(bytes.len() + stride - size, 0);
    }
    let view = ed.add_view(
        &bytes,
        (stride != size).then_some(stride),
        Some(ARRAY_BUFFER),
    );
    let mut new = doc
        .root
        .get("accessors")
        .and_then(|l| l.get(i))
        .and_then(Value::as_object)
        .cloned()
        .unwrap_or_default();
    new.remove("sparse");
    new.remove("byteOffset");
    new.insert("bufferView".into(), view.into());
    new.insert("count".into(), source.len().into());
    Ok(ed.add_accessor(Value::Object(new)))
}
