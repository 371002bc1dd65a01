//! Accessors, checked before `gltf`'s reader touches them: component types, dimensions,
//! ranges inside their buffers (sparse parts included), and element counts.

use gltf::Accessor;
use gltf::accessor::{DataType, Dimensions};

use super::super::MAX_ELEMENTS;
use crate::error::MeshError;

pub(super) fn unsupported(accessor: &Accessor<'_>, attribute: &str, reason: String) -> MeshError {
    MeshError::UnsupportedAccessor {
        attribute: attribute.to_owned(),
        accessor: accessor.index(),
        reason,
    }
}

/// Checks an accessor's component type and dimensions.
pub(super) fn check_type(
    accessor: &Accessor<'_>,
    attribute: &str,
    ok: bool,
    expected: &str,
) -> Result<(), MeshError> {
    if ok {
        return Ok(());
    }
    Err(unsupported(
        accessor,
        attribute,
        format!(
            "expected {expected}, found {:?} {:?}{}",
            accessor.dimensions(),
            accessor.data_type(),
            if accessor.normalized() {
                " normalized"
            } else {
                ""
            }
        ),
    ))
}

/// Checks that `count` elements of `element_size` bytes, `offset` bytes into `view`
/// (at the view's stride), lie inside the view, and the view inside its buffer.
pub(super) fn check_range(
    view: &gltf::buffer::View<'_>,
    offset: usize,
    count: usize,
    element_size: usize,
    accessor: &Accessor<'_>,
    attribute: &str,
    buffers: &[Vec<u8>],
) -> Result<(), MeshError> {
    let out_of_bounds = |needed: usize, available: usize| MeshError::AccessorOutOfBounds {
        attribute: attribute.to_owned(),
        accessor: accessor.index(),
        needed,
        available,
    };
    let buffer_len = buffers.get(view.buffer().index()).map_or(0, Vec::len);
    let view_end = view.offset().saturating_add(view.length());
    if view_end > buffer_len {
        return Err(out_of_bounds(view_end, buffer_len));
    }
    let stride = view.stride().unwrap_or(element_size);
    if stride < element_size {
        return Err(unsupported(
            accessor,
            attribute,
            format!(
                "buffer view {} has byteStride {stride}, less than the element size {element_size}",
                view.index()
            ),
        ));
    }
    let needed = count
        .checked_sub(1)
        .and_then(|last| stride.checked_mul(last))
        .and_then(|bytes| bytes.checked_add(offset))
        .and_then(|bytes| bytes.checked_add(element_size))
        .unwrap_or(usize::MAX);
    if needed > view.length() {
        return Err(out_of_bounds(needed, view.length()));
    }
    Ok(())
}

/// Everything `gltf`'s reader assumes about an accessor, checked: a non-zero count within
/// [`MAX_ELEMENTS`], in-bounds base, sparse index and sparse value ranges, strides no
/// smaller than an element, and sparse indices strictly increasing and below the count.
pub(super) fn check_accessor(
    accessor: &Accessor<'_>,
    attribute: &str,
    buffers: &[Vec<u8>],
) -> Result<(), MeshError> {
    let count = accessor.count();
    if count == 0 {
        return Err(unsupported(accessor, attribute, "count is 0".into()));
    }
    let element_size = accessor.size();
    if let Some(view) = accessor.view() {
        check_range(
            &view,
            accessor.offset(),
            count,
            element_size,
            accessor,
            attribute,
            buffers,
        )?;
    } else if accessor.sparse().is_none() {
        return Err(unsupported(
            accessor,
            attribute,
            "has neither a bufferView nor sparse storage".into(),
        ));
    }
    if let Some(sparse) = accessor.sparse() {
        check_sparse(accessor, &sparse, attribute, buffers)?;
    }
    if count > MAX_ELEMENTS {
        return Err(MeshError::TooLarge {
            what: "accessor elements",
            count,
            limit: MAX_ELEMENTS,
        });
    }
    Ok(())
}

/// The sparse part of an accessor: counts, index and value ranges inside their buffers,
/// and indices that increase strictly below the accessor's count.
fn check_sparse(
    accessor: &Accessor<'_>,
    sparse: &gltf::accessor::sparse::Sparse<'_>,
    attribute: &str,
    buffers: &[Vec<u8>],
) -> Result<(), MeshError> {
    let count = accessor.count();
    let element_size = accessor.size();
    let sparse_count = sparse.count();
    if sparse_count == 0 || sparse_count > count {
        return Err(unsupported(
            accessor,
            attribute,
            format!("sparse count {sparse_count} is not in 1..={count}"),
        ));
    }
    let indices = sparse.indices();
    let index_view = indices.view();
    let index_size = indices.index_type().size();
    check_range(
        &index_view,
        indices.offset(),
        sparse_count,
        index_size,
        accessor,
        attribute,
        buffers,
    )?;
    let values = sparse.values();
    check_range(
        &values.view(),
        values.offset(),
        sparse_count,
        element_size,
        accessor,
        attribute,
        buffers,
    )?;
    // In bounds by the check above; read them to check their order.
    let stride = index_view.stride().unwrap_or(index_size);
    let data = buffers
        .get(index_view.buffer().index())
        .and_then(|b| b.get(index_view.offset()..))
        .unwrap_or_default();
    let mut previous: Option<u64> = None;
    for k in 0..sparse_count {
        let at = k
            .checked_mul(stride)
            .and_then(|b| b.checked_add(indices.offset()));
        let bytes = at.and_then(|at| data.get(at..at.checked_add(index_size)?));
        let value = match bytes {
            Some([a]) => u64::from(*a),
            Some([a, b]) => u64::from(u16::from_le_bytes([*a, *b])),
            Some([a, b, c, d]) => u64::from(u32::from_le_bytes([*a, *b, *c, *d])),
            _ => {
                return Err(unsupported(
                    accessor,
                    attribute,
                    format!("sparse index #{k} cannot be read"),
                ));
            }
        };
        if value >= count as u64 || previous.is_some_and(|p| value <= p) {
            return Err(unsupported(
                accessor,
                attribute,
                format!(
                    "sparse index #{k} is {value}: sparse indices must increase strictly and stay below the count {count}"
                ),
            ));
        }
        previous = Some(value);
    }
    Ok(())
}

/// Collects what `gltf`'s reader yields, insisting on exactly `accessor.count()` elements.
pub(super) fn collect<T, U>(
    iter: Option<impl Iterator<Item = T>>,
    accessor: &Accessor<'_>,
    attribute: &str,
    map: impl Fn(T) -> U,
) -> Result<Vec<U>, MeshError> {
    let iter = iter.ok_or_else(|| unsupported(accessor, attribute, "cannot be read".into()))?;
    let out: Vec<U> = iter.map(map).collect();
    if out.len() != accessor.count() {
        return Err(unsupported(
            accessor,
            attribute,
            format!("yielded {} of its {} elements", out.len(), accessor.count()),
        ));
    }
    Ok(out)
}

pub(super) fn is_float(accessor: &Accessor<'_>, dimensions: Dimensions) -> bool {
    accessor.data_type() == DataType::F32 && accessor.dimensions() == dimensions
}
