//! Meshes and their triangle primitives: attributes read through checked accessors
//! (floats, or the integers of `KHR_mesh_quantization`), strips and fans turned into
//! lists, flat normals where glTF asks for them. A primitive tbn cannot draw (points,
//! lines, Draco-compressed data) is passed over with the reason.

use glam::{Vec2, Vec3, Vec4};
use serde_json::Value;

use super::super::{MAX_ELEMENTS, finish_primitive};
use super::Doc;
use super::accessors::{Accessor, Component, ReadError, accessor};
use super::json::{Obj, top};
use crate::error::{LoadError, MeshError};
use crate::mesh::{Mesh, MeshPrimitive, Primitive, UvConvention};

/// glTF's primitive modes by number.
fn mode_name(mode: u64) -> String {
    match mode {
        0 => "POINTS".into(),
        1 => "LINES".into(),
        2 => "LINE_LOOP".into(),
        3 => "LINE_STRIP".into(),
        4 => "TRIANGLES".into(),
        5 => "TRIANGLE_STRIP".into(),
        6 => "TRIANGLE_FAN".into(),
        other => format!("{other} (not a glTF mode)"),
    }
}

/// A triangle strip as a list, every triangle wound like the strip's first
/// (glTF: triangle i is `v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]`).
pub(super) fn strip_to_list(strip: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(strip.len().saturating_sub(2).saturating_mul(3));
    for (i, window) in strip.windows(3).enumerate() {
        if let &[a, b, c] = window {
            if i % 2 == 0 {
                out.extend_from_slice(&[a, b, c]);
            } else {
                out.extend_from_slice(&[a, c, b]);
            }
        }
    }
    out
}

/// A triangle fan as a list: `(v0, v[i], v[i + 1])`.
pub(super) fn fan_to_list(fan: &[u32]) -> Vec<u32> {
    let Some((&first, rest)) = fan.split_first() else {
        return Vec::new();
    };
    let mut out = Vec::with_capacity(rest.len().saturating_sub(1).saturating_mul(3));
    for window in rest.windows(2) {
        if let &[b, c] = window {
            out.extend_from_slice(&[first, b, c]);
        }
    }
    out
}

/// The component types an attribute may have: core glTF's, and
/// `KHR_mesh_quantization`'s integers.
fn allowed(attribute: &str, a: &Accessor) -> Result<(), &'static str> {
    use Component::*;
    let (dims, ok, expected) = match attribute {
        "POSITION" => (
            3,
            matches!(a.component, F32 | I8 | U8 | I16 | U16),
            "VEC3 FLOAT, or (quantized) BYTE / UNSIGNED_BYTE / SHORT / UNSIGNED_SHORT",
        ),
        "NORMAL" => (
            3,
            a.component == F32 || (matches!(a.component, I8 | I16) && a.normalized),
            "VEC3 FLOAT, or (quantized) normalized BYTE / SHORT",
        ),
        "TANGENT" => (
            4,
            a.component == F32 || (matches!(a.component, I8 | I16) && a.normalized),
            "VEC4 FLOAT, or (quantized) normalized BYTE / SHORT",
        ),
        _ => (
            2,
            matches!(a.component, F32 | I8 | U8 | I16 | U16),
            "VEC2 FLOAT, normalized UNSIGNED_BYTE / UNSIGNED_SHORT, or (quantized) BYTE / SHORT",
        ),
    };
    if a.dims == dims && ok && (a.component != F32 || !a.normalized) {
        Ok(())
    } else {
        Err(expected)
    }
}

/// Attribute `name` of a primitive, `N` floats per element.
fn attribute<const N: usize>(
    doc: &Doc<'_>,
    attributes: &Obj<'_>,
    name: &str,
) -> Result<Option<Vec<[f32; N]>>, ReadError> {
    let Some(index) = attributes.index(name).map_err(|m| doc.malformed(m))? else {
        return Ok(None);
    };
    let a = accessor(doc, index, name)?;
    if let Err(expected) = allowed(name, &a) {
        return Err(ReadError::Mesh(MeshError::UnsupportedAccessor {
            attribute: name.to_owned(),
            accessor: index,
            reason: format!(
                "expected {expected}, found {} × {:?}{}",
                a.dims,
                a.component,
                if a.normalized { " normalized" } else { "" }
            ),
        }));
    }
    let flat = a.read_floats(doc, name)?;
    Ok(Some(
        flat.chunks_exact(N)
            .map(|c| std::array::from_fn(|k| c[k]))
            .collect(),
    ))
}

/// Reads a primitive: POSITION, NORMAL, every TEXCOORD_n, TANGENT and the indices, each
/// through a checked accessor; strips and fans become lists.
fn read_primitive(doc: &Doc<'_>, p: &Obj<'_>, mode: u64) -> Result<Primitive, ReadError> {
    let what = format!("{} attributes", p.what);
    let attributes = p
        .object("attributes", &what)
        .map_err(|m| doc.malformed(m))?
        .ok_or(MeshError::MissingAttribute("POSITION"))?;
    let positions: Vec<Vec3> = attribute::<3>(doc, &attributes, "POSITION")?
        .ok_or(MeshError::MissingAttribute("POSITION"))?
        .into_iter()
        .map(Vec3::from)
        .collect();
    let normals = attribute::<3>(doc, &attributes, "NORMAL")?
        .map(|n| n.into_iter().map(Vec3::from).collect())
        .unwrap_or_default();
    let tangents = attribute::<4>(doc, &attributes, "TANGENT")?
        .map(|t| t.into_iter().map(Vec4::from).collect());
    let mut uv_sets = Vec::new();
    for set in 0u32.. {
        let Some(uvs) = attribute::<2>(doc, &attributes, &format!("TEXCOORD_{set}"))? else {
            break;
        };
        uv_sets.push(uvs.into_iter().map(Vec2::from).collect());
    }
    let listed = match p.index("indices").map_err(|m| doc.malformed(m))? {
        Some(i) => accessor(doc, i, "indices")?.read_indices(doc, "indices")?,
        None => {
            let n = u32::try_from(positions.len()).map_err(|_| MeshError::TooLarge {
                what: "vertices",
                count: positions.len(),
                limit: MAX_ELEMENTS,
            })?;
            (0..n).collect()
        }
    };
    let indices = match mode {
        5 => strip_to_list(&listed),
        6 => fan_to_list(&listed),
        _ => listed,
    };
    Ok(Primitive {
        positions,
        normals,
        normals_reconstructed: false,
        uv_sets,
        uv_convention: UvConvention::TopLeft,
        tangents,
        indices,
        material: p.index("material").map_err(|m| doc.malformed(m))?,
    })
}

/// glTF 2.0, "Meshes": "When normals are not specified, client implementations MUST
/// calculate flat normals and the provided tangents (if present) MUST be ignored." A
/// primitive without NORMAL is split into one vertex per corner (every UV set copied) with
/// its face's normal, and loses its tangents; the flag says whether it had some.
pub(super) fn flat_without_normals(
    mut primitive: Primitive,
) -> Result<(Primitive, bool), MeshError> {
    if !primitive.normals.is_empty() || primitive.positions.is_empty() {
        return Ok((primitive, false));
    }
    // The indices must be in range before the split reads through them.
    let probe = Primitive {
        normals: vec![Vec3::Z; primitive.positions.len()],
        tangents: None,
        ..primitive.clone()
    };
    probe.validate()?;
    let (source, normals) = crate::normals::flat(&primitive.positions, &primitive.indices);
    let gather =
        |values: &[Vec2]| -> Vec<Vec2> { source.iter().map(|&v| values[v as usize]).collect() };
    let had_tangents = primitive.tangents.take().is_some();
    primitive.positions = source
        .iter()
        .map(|&v| primitive.positions[v as usize])
        .collect();
    primitive.uv_sets = primitive.uv_sets.iter().map(|set| gather(set)).collect();
    primitive.indices = (0..source.len() as u32).collect();
    primitive.normals = normals;
    primitive.normals_reconstructed = true;
    Ok((primitive, had_tangents))
}

/// Every mesh of the document, with the triangle primitives it can draw.
pub(super) fn load_meshes(doc: &Doc<'_>) -> Result<Vec<Mesh>, LoadError> {
    let list = top(doc.root, "meshes").map_err(|m| doc.malformed(m))?;
    let mut meshes = Vec::with_capacity(list.len());
    for (m, value) in list.iter().enumerate() {
        let what = format!("mesh {m}");
        let mesh = Obj::new(&what, value).map_err(|e| doc.malformed(e))?;
        let list = mesh.list("primitives").map_err(|e| doc.malformed(e))?;
        let mut primitives = Vec::with_capacity(list.len());
        for (p, value) in list.iter().enumerate() {
            if let Some(primitive) = load_primitive(doc, m, p, value)? {
                primitives.push(MeshPrimitive {
                    index: p,
                    primitive,
                });
            }
        }
        meshes.push(Mesh {
            name: mesh.string("name").ok().flatten().map(str::to_owned),
            primitives,
        });
    }
    Ok(meshes)
}

/// Primitive `p` of mesh `m`, or `None` (noted) when it is not one tbn can draw.
fn load_primitive(
    doc: &Doc<'_>,
    m: usize,
    p: usize,
    value: &Value,
) -> Result<Option<Primitive>, LoadError> {
    let what = format!("mesh {m} primitive {p}");
    let prim = Obj::new(&what, value).map_err(|e| doc.malformed(e))?;
    let mode = prim
        .uint("mode")
        .map_err(|e| doc.malformed(e))?
        .unwrap_or(4);
    if !matches!(mode, 4..=6) {
        let reason = format!("mode {} is not a triangle mode", mode_name(mode));
        doc.skip(what, reason);
        return Ok(None);
    }
    if prim.extension("KHR_draco_mesh_compression").is_some() && !has_plain_position(doc, &prim) {
        doc.skip(
            what,
            "Draco-compressed (KHR_draco_mesh_compression): not decoded",
        );
        return Ok(None);
    }
    if prim.list("targets").is_ok_and(|t| !t.is_empty()) {
        doc.skip(
            format!("{what} morph targets"),
            "ignored: the base shape is shown",
        );
    }
    let named = |source: MeshError| LoadError::Primitive {
        path: doc.path.to_owned(),
        mesh: m,
        primitive: p,
        source,
    };
    let read = match read_primitive(doc, &prim, mode) {
        Ok(read) => read,
        Err(ReadError::Mesh(e)) => return Err(named(e)),
        Err(ReadError::Load(e)) => return Err(e),
    };
    let (flat, ignored_tangents) = flat_without_normals(read).map_err(named)?;
    if ignored_tangents {
        doc.skip(
            format!("{what} TANGENT"),
            "ignored: the primitive has no NORMAL, so it is flat-shaded and its stored \
             tangents must be ignored (glTF 2.0, Meshes)",
        );
    }
    finish_primitive(flat).map(Some).map_err(named)
}

/// Whether the primitive's POSITION accessor has data of its own (a Draco primitive may
/// carry uncompressed fallback accessors).
fn has_plain_position(doc: &Doc<'_>, prim: &Obj<'_>) -> bool {
    let index = prim
        .map
        .get("attributes")
        .and_then(|a| a.get("POSITION"))
        .and_then(Value::as_u64);
    index
        .and_then(|i| doc.root.get("accessors")?.get(i as usize))
        .is_some_and(|a| a.get("bufferView").is_some() || a.get("sparse").is_some())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans() {
        assert_eq!(strip_to_list(&[0, 1, 2, 3, 4]), [0, 1, 2, 1, 3, 2, 2, 3, 4]);
        assert_eq!(strip_to_list(&[0, 1]), Vec::<u32>::new());
        assert_eq!(fan_to_list(&[0, 1, 2, 3]), [0, 1, 2, 0, 2, 3]);
        assert_eq!(fan_to_list(&[0, 1]), Vec::<u32>::new());
        assert_eq!(fan_to_list(&[]), Vec::<u32>::new());
    }
}
