//! Meshes and their triangle primitives: attributes read through checked accessors, strips
//! and fans turned into lists, flat normals where glTF asks for them.

use std::path::Path;

use glam::{Vec2, Vec3, Vec4};
use gltf::Document;
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};

use super::super::{MAX_ELEMENTS, finish_primitive};
use super::accessors::{check_accessor, check_type, collect, is_float};
use crate::error::{LoadError, MeshError};
use crate::mesh::{Mesh, MeshPrimitive, Primitive, Skipped, UvConvention};

pub(super) fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles => "TRIANGLES",
        Mode::TriangleStrip => "TRIANGLE_STRIP",
        Mode::TriangleFan => "TRIANGLE_FAN",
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

/// Reads a primitive: POSITION, NORMAL, every TEXCOORD_n, TANGENT and the indices, each
/// through a checked accessor; strips and fans become lists.
pub(super) fn read_primitive(
    primitive: &gltf::Primitive<'_>,
    buffers: &[Vec<u8>],
) -> Result<Primitive, MeshError> {
    let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
    let accessor = primitive
        .get(&Semantic::Positions)
        .ok_or(MeshError::MissingAttribute("POSITION"))?;
    let float3 = |accessor: &gltf::Accessor<'_>, name: &str| {
        check_type(
            accessor,
            name,
            is_float(accessor, Dimensions::Vec3),
            "VEC3 FLOAT",
        )?;
        check_accessor(accessor, name, buffers)
    };
    float3(&accessor, "POSITION")?;
    let positions = collect(reader.read_positions(), &accessor, "POSITION", Vec3::from)?;
    let normals = match primitive.get(&Semantic::Normals) {
        None => Vec::new(),
        Some(accessor) => {
            float3(&accessor, "NORMAL")?;
            collect(reader.read_normals(), &accessor, "NORMAL", Vec3::from)?
        }
    };
    let tangents = match primitive.get(&Semantic::Tangents) {
        None => None,
        Some(accessor) => {
            let ok = is_float(&accessor, Dimensions::Vec4);
            check_type(&accessor, "TANGENT", ok, "VEC4 FLOAT")?;
            check_accessor(&accessor, "TANGENT", buffers)?;
            Some(collect(
                reader.read_tangents(),
                &accessor,
                "TANGENT",
                Vec4::from,
            )?)
        }
    };
    let listed = read_indices(primitive, buffers, positions.len())?;
    let indices = match primitive.mode() {
        Mode::TriangleStrip => strip_to_list(&listed),
        Mode::TriangleFan => fan_to_list(&listed),
        _ => listed,
    };
    Ok(Primitive {
        positions,
        normals,
        normals_reconstructed: false,
        uv_sets: read_uv_sets(primitive, buffers)?,
        uv_convention: UvConvention::TopLeft,
        tangents,
        indices,
        material: primitive.material().index(),
    })
}

/// Every TEXCOORD_n, in order until the first missing set.
fn read_uv_sets(
    primitive: &gltf::Primitive<'_>,
    buffers: &[Vec<u8>],
) -> Result<Vec<Vec<Vec2>>, MeshError> {
    let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
    let mut uv_sets = Vec::new();
    for set in 0u32.. {
        let Some(accessor) = primitive.get(&Semantic::TexCoords(set)) else {
            break;
        };
        let attribute = format!("TEXCOORD_{set}");
        let ok = accessor.dimensions() == Dimensions::Vec2
            && match accessor.data_type() {
                DataType::F32 => true,
                DataType::U8 | DataType::U16 => accessor.normalized(),
                _ => false,
            };
        check_type(
            &accessor,
            &attribute,
            ok,
            "VEC2 FLOAT, or normalized UNSIGNED_BYTE / UNSIGNED_SHORT",
        )?;
        check_accessor(&accessor, &attribute, buffers)?;
        let uvs = collect(
            reader.read_tex_coords(set).map(|t| t.into_f32()),
            &accessor,
            &attribute,
            Vec2::from,
        )?;
        uv_sets.push(uvs);
    }
    Ok(uv_sets)
}

/// The index list as the file gives it, or 0..n for a primitive without indices.
fn read_indices(
    primitive: &gltf::Primitive<'_>,
    buffers: &[Vec<u8>],
    vertex_count: usize,
) -> Result<Vec<u32>, MeshError> {
    let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
    let Some(accessor) = primitive.indices() else {
        let n = u32::try_from(vertex_count).map_err(|_| MeshError::TooLarge {
            what: "vertices",
            count: vertex_count,
            limit: MAX_ELEMENTS,
        })?;
        return Ok((0..n).collect());
    };
    let ok = accessor.dimensions() == Dimensions::Scalar
        && matches!(
            accessor.data_type(),
            DataType::U8 | DataType::U16 | DataType::U32
        );
    check_type(
        &accessor,
        "indices",
        ok,
        "SCALAR UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
    )?;
    check_accessor(&accessor, "indices", buffers)?;
    collect(
        reader.read_indices().map(|i| i.into_u32()),
        &accessor,
        "indices",
        |i| i,
    )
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

pub(super) fn load_meshes(
    document: &Document,
    buffers: &[Vec<u8>],
    path: &Path,
) -> Result<(Vec<Mesh>, Vec<Skipped>), LoadError> {
    let mut meshes = Vec::with_capacity(document.meshes().len());
    let mut skipped = Vec::new();
    for mesh in document.meshes() {
        let m = mesh.index();
        let mut primitives = Vec::with_capacity(mesh.primitives().len());
        for primitive in mesh.primitives() {
            let p = primitive.index();
            let mode = primitive.mode();
            if !matches!(
                mode,
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                skipped.push(Skipped {
                    mesh: m,
                    primitive: p,
                    reason: format!("mode {} is not a triangle mode", mode_name(mode)),
                });
                continue;
            }
            let primitive = read_primitive(&primitive, buffers)
                .and_then(|read| {
                    let (flat, ignored_tangents) = flat_without_normals(read)?;
                    if ignored_tangents {
                        skipped.push(Skipped {
                            mesh: m,
                            primitive: p,
                            reason: "TANGENT ignored: the primitive has no NORMAL, so it is \
                                     flat-shaded and its stored tangents must be ignored \
                                     (glTF 2.0, Meshes)"
                                .into(),
                        });
                    }
                    Ok(flat)
                })
                .and_then(finish_primitive)
                .map_err(|source| LoadError::Primitive {
                    path: path.to_owned(),
                    mesh: m,
                    primitive: p,
                    source,
                })?;
            primitives.push(MeshPrimitive {
                index: p,
                primitive,
            });
        }
        meshes.push(Mesh {
            name: mesh.name().map(str::to_owned),
            primitives,
        });
    }
    Ok((meshes, skipped))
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
