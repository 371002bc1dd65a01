//! Accessors, read by hand: component types (floats, and the integers of
//! `KHR_mesh_quantization`, normalised or not), strides, sparse substitution, and
//! accessors without a buffer view (zeros, as glTF says, sparse values on top). Every range is checked against its view and
//! every count against [`MAX_ELEMENTS`] before anything is allocated.

use super::super::MAX_ELEMENTS;
use super::Doc;
use super::json::{Obj, element};
use super::views::{View, view};
use crate::error::{LoadError, MeshError};

/// An accessor's component type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Component {
    I8,
    U8,
    I16,
    U16,
    U32,
    F32,
}

impl Component {
    fn from_code(code: u64) -> Option<Component> {
        Some(match code {
            5120 => Component::I8,
            5121 => Component::U8,
            5122 => Component::I16,
            5123 => Component::U16,
            5125 => Component::U32,
            5126 => Component::F32,
            _ => return None,
        })
    }

    pub(crate) fn size(self) -> usize {
        match self {
            Component::I8 | Component::U8 => 1,
            Component::I16 | Component::U16 => 2,
            Component::U32 | Component::F32 => 4,
        }
    }

    /// The value at the start of `b`, as f32: normalised integers map to [−1, 1] or
    /// [0, 1] (glTF 2.0, "Animations" and `KHR_mesh_quantization`: signed values clamp at
    /// −1), others convert as they are.
    fn read(self, b: &[u8], normalized: bool) -> f32 {
        let v = match self {
            Component::I8 => f32::from(b[0] as i8),
            Component::U8 => f32::from(b[0]),
            Component::I16 => f32::from(i16::from_le_bytes([b[0], b[1]])),
            Component::U16 => f32::from(u16::from_le_bytes([b[0], b[1]])),
            Component::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
            Component::F32 => return f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        };
        if !normalized {
            return v;
        }
        match self {
            Component::I8 => (v / 127.0).max(-1.0),
            Component::U8 => v / 255.0,
            Component::I16 => (v / 32767.0).max(-1.0),
            Component::U16 => v / 65535.0,
            Component::U32 => v / 4_294_967_295.0,
            Component::F32 => v,
        }
    }

    /// An unsigned integer value at the start of `b` (indices).
    fn read_index(self, b: &[u8]) -> Option<u32> {
        match self {
            Component::U8 => Some(u32::from(b[0])),
            Component::U16 => Some(u32::from(u16::from_le_bytes([b[0], b[1]]))),
            Component::U32 => Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            _ => None,
        }
    }
}

/// What an accessor says about its data.
pub(crate) struct Accessor {
    pub(crate) index: usize,
    pub(crate) count: usize,
    pub(crate) component: Component,
    /// Components per element (1 for SCALAR … 4 for VEC4).
    pub(crate) dims: usize,
    pub(crate) normalized: bool,
    view: Option<usize>,
    offset: usize,
    sparse: Option<serde_json::Value>,
}

/// Accessor `index`, as read for `attribute` (named in errors).
pub(crate) fn accessor(
    doc: &Doc<'_>,
    index: usize,
    attribute: &str,
) -> Result<Accessor, ReadError> {
    let what = format!("accessor {index} ({attribute})");
    let a = element(doc.root, "accessors", index, &what).map_err(|m| doc.malformed(m))?;
    let bad = |m: String| doc.malformed(m);
    let count = a.uint("count").map_err(bad)?.unwrap_or(0);
    let count = usize::try_from(count).unwrap_or(usize::MAX);
    let code = a.uint("componentType").map_err(bad)?.unwrap_or(0);
    let component = Component::from_code(code).ok_or_else(|| {
        unsupported(
            index,
            attribute,
            format!("componentType {code} is not a glTF component type"),
        )
    })?;
    let dims = match a.string("type").map_err(bad)?.unwrap_or("") {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        "MAT2" => 4,
        "MAT3" => 9,
        "MAT4" => 16,
        other => {
            return Err(unsupported(
                index,
                attribute,
                format!("type {other:?} is not a glTF type"),
            ));
        }
    };
    if count == 0 {
        return Err(unsupported(index, attribute, "count is 0".into()));
    }
    Ok(Accessor {
        index,
        count,
        component,
        dims,
        normalized: a.boolean("normalized").map_err(bad)?.unwrap_or(false),
        view: a.index("bufferView").map_err(bad)?,
        offset: a.uint("byteOffset").map_err(bad)?.unwrap_or(0) as usize,
        sparse: a.map.get("sparse").cloned(),
    })
}

/// Why an attribute could not be read: a problem of the primitive's data (named with its
/// mesh and primitive by the caller), or of the document.
pub(crate) enum ReadError {
    Mesh(MeshError),
    Load(LoadError),
}

impl From<LoadError> for ReadError {
    fn from(e: LoadError) -> Self {
        ReadError::Load(e)
    }
}

impl From<MeshError> for ReadError {
    fn from(e: MeshError) -> Self {
        ReadError::Mesh(e)
    }
}

/// An accessor problem.
fn unsupported(accessor: usize, attribute: &str, reason: String) -> ReadError {
    ReadError::Mesh(MeshError::UnsupportedAccessor {
        attribute: attribute.to_owned(),
        accessor,
        reason,
    })
}

impl Accessor {
    pub(crate) fn element_size(&self) -> usize {
        self.component.size() * self.dims
    }

    fn unsupported(&self, attribute: &str, reason: String) -> ReadError {
        unsupported(self.index, attribute, reason)
    }

    /// Checks that `count` elements of `element_size` bytes every `stride` bytes from
    /// `offset` lie inside `view`.
    fn check_range(
        &self,
        attribute: &str,
        view: &View,
        offset: usize,
        count: usize,
        stride: usize,
    ) -> Result<(), ReadError> {
        let needed = (count - 1)
            .checked_mul(stride)
            .and_then(|n| n.checked_add(offset))
            .and_then(|n| n.checked_add(self.element_size()));
        match needed {
            Some(n) if n <= view.length => Ok(()),
            _ => Err(ReadError::Mesh(MeshError::AccessorOutOfBounds {
                attribute: attribute.to_owned(),
                accessor: self.index,
                needed: needed.unwrap_or(usize::MAX),
                available: view.length,
            })),
        }
    }

    /// Every element as `dims` f32 components, in one flat list (normalised integers
    /// mapped as [`Component::read`] says).
    pub(crate) fn read_floats(
        &self,
        doc: &Doc<'_>,
        attribute: &str,
    ) -> Result<Vec<f32>, ReadError> {
        let size = self.component.size();
        let raw = self.read_raw(doc, attribute)?;
        Ok(raw
            .chunks_exact(size)
            .map(|c| self.component.read(c, self.normalized))
            .collect())
    }

    /// Every element's bytes as the file stores them, packed tightly (`element_size`
    /// bytes each, no stride), sparse substitution applied; zeros without a view.
    pub(crate) fn read_raw(&self, doc: &Doc<'_>, attribute: &str) -> Result<Vec<u8>, ReadError> {
        let element = self.element_size();
        // The range is checked (or, without a view, the count bounded) before allocating.
        let source = match self.view {
            Some(v) => {
                let view = view(doc, v)?;
                let stride = view.stride.unwrap_or(element);
                if stride < element {
                    return Err(self.unsupported(
                        attribute,
                        format!("byteStride {stride} is smaller than an element ({element} bytes)"),
                    ));
                }
                self.check_range(attribute, &view, self.offset, self.count, stride)?;
                Some((view, stride))
            }
            // Without a view the accessor reads as zeros (glTF 2.0, "Accessors"), sparse
            // values or an extension on top; its count is bounded by nothing else.
            None if self.count > MAX_ELEMENTS => {
                return Err(ReadError::Mesh(MeshError::TooLarge {
                    what: "accessor elements",
                    count: self.count,
                    limit: MAX_ELEMENTS,
                }));
            }
            None => None,
        };
        let mut out = vec![0u8; self.count * element];
        if let Some((view, stride)) = source {
            let bytes = view.bytes();
            for (k, e) in out.chunks_exact_mut(element).enumerate() {
                let at = self.offset + k * stride;
                e.copy_from_slice(&bytes[at..at + element]);
            }
        }
        if let Some(sparse) = &self.sparse {
            self.apply_sparse(doc, attribute, sparse, &mut out)?;
        }
        Ok(out)
    }

    /// Sparse substitution on packed elements: `count` (index, value) pairs, indices
    /// strictly increasing and below the accessor's count, values packed tightly.
    fn apply_sparse(
        &self,
        doc: &Doc<'_>,
        attribute: &str,
        sparse: &serde_json::Value,
        out: &mut [u8],
    ) -> Result<(), ReadError> {
        let what = format!("accessor {} ({attribute}) sparse", self.index);
        let s = Obj::new(&what, sparse).map_err(|m| doc.malformed(m))?;
        let bad = |m: String| doc.malformed(m);
        let count = s.uint("count").map_err(bad)?.unwrap_or(0) as usize;
        if count == 0 || count > self.count {
            return Err(self.unsupported(
                attribute,
                format!("sparse count {count} is not in 1..={}", self.count),
            ));
        }
        let indices_what = format!("{what} indices");
        let indices = s
            .object("indices", &indices_what)
            .map_err(bad)?
            .ok_or_else(|| doc.malformed(format!("{what}: indices is missing")))?;
        let values_what = format!("{what} values");
        let values = s
            .object("values", &values_what)
            .map_err(bad)?
            .ok_or_else(|| doc.malformed(format!("{what}: values is missing")))?;
        let code = indices.uint("componentType").map_err(bad)?.unwrap_or(0);
        let index_type = Component::from_code(code)
            .filter(|c| matches!(c, Component::U8 | Component::U16 | Component::U32))
            .ok_or_else(|| {
                self.unsupported(
                    attribute,
                    format!("sparse componentType {code} is not an index type"),
                )
            })?;
        let index_view = view(doc, indices.required_index("bufferView").map_err(bad)?)?;
        let index_offset = indices.uint("byteOffset").map_err(bad)?.unwrap_or(0) as usize;
        let value_view = view(doc, values.required_index("bufferView").map_err(bad)?)?;
        let value_offset = values.uint("byteOffset").map_err(bad)?.unwrap_or(0) as usize;
        let isize_ = index_type.size();
        let index_end = count
            .checked_mul(isize_)
            .and_then(|n| n.checked_add(index_offset));
        if index_end.is_none_or(|e| e > index_view.length) {
            return Err(self.unsupported(
                attribute,
                "sparse indices are past the end of their bufferView".into(),
            ));
        }
        let element = self.element_size();
        self.check_range(attribute, &value_view, value_offset, count, element)?;
        let (ib, vb) = (index_view.bytes(), value_view.bytes());
        let mut previous: Option<u32> = None;
        for k in 0..count {
            let i = index_type
                .read_index(&ib[index_offset + k * isize_..])
                .unwrap_or(u32::MAX);
            if i as usize >= self.count || previous.is_some_and(|p| i <= p) {
                return Err(self.unsupported(
                    attribute,
                    format!(
                        "sparse index #{k} is {i}: sparse indices must increase strictly and stay below the count {}",
                        self.count
                    ),
                ));
            }
            previous = Some(i);
            let at = value_offset + k * element;
            let to = i as usize * element;
            out[to..to + element].copy_from_slice(&vb[at..at + element]);
        }
        Ok(())
    }

    /// Every element of a SCALAR unsigned accessor, as indices.
    pub(crate) fn read_indices(
        &self,
        doc: &Doc<'_>,
        attribute: &str,
    ) -> Result<Vec<u32>, ReadError> {
        if self.dims != 1
            || !matches!(
                self.component,
                Component::U8 | Component::U16 | Component::U32
            )
        {
            return Err(self.unsupported(
                attribute,
                format!(
                    "expected SCALAR UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT, found {} {:?}",
                    self.dims, self.component
                ),
            ));
        }
        if self.sparse.is_some() || self.view.is_none() {
            // Rare for indices: read through the general path, exactly (every index
            // type is exact in f32 below 2^24; above, refuse).
            let floats = self.read_floats(doc, attribute)?;
            return floats
                .into_iter()
                .map(|f| {
                    (f < 16_777_216.0).then_some(f as u32).ok_or_else(|| {
                        self.unsupported(attribute, "sparse index values above 2^24".into())
                    })
                })
                .collect();
        }
        let view = view(doc, self.view.unwrap_or_default())?;
        let stride = view.stride.unwrap_or(self.element_size());
        self.check_range(attribute, &view, self.offset, self.count, stride)?;
        let bytes = view.bytes();
        Ok((0..self.count)
            .map(|k| {
                self.component
                    .read_index(&bytes[self.offset + k * stride..])
                    .unwrap_or_default()
            })
            .collect())
    }
}
