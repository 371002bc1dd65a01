//! Buffer views: a byte range of a buffer, or the data an `EXT_meshopt_compression` view
//! decodes to (meshoptimizer's vertex, index-buffer and index-sequence codecs and its
//! octahedral, quaternion, exponential and colour filters).

use std::sync::Arc;

use super::Doc;
use super::json::{Obj, element};
use crate::error::LoadError;

/// The bytes of a buffer view (`data[offset..offset + length]`) and its stride.
pub(crate) struct View {
    data: Arc<[u8]>,
    offset: usize,
    pub(crate) length: usize,
    pub(crate) stride: Option<usize>,
}

impl View {
    /// The view's bytes.
    pub(crate) fn bytes(&self) -> &[u8] {
        &self.data[self.offset..self.offset + self.length]
    }
}

/// Buffer view `index`, with its compressed data decoded.
pub(crate) fn view(doc: &Doc<'_>, index: usize) -> Result<View, LoadError> {
    let what = format!("bufferView {index}");
    let v = element(doc.root, "bufferViews", index, &what).map_err(|m| doc.malformed(m))?;
    let field = |r: Result<Option<u64>, String>| r.map_err(|m| doc.malformed(m));
    let length = field(v.uint("byteLength"))?.unwrap_or(0) as usize;
    let stride = field(v.uint("byteStride"))?.map(|s| s as usize);
    if let Some(s) = stride
        && !(4..=252).contains(&s)
    {
        return Err(doc.malformed(format!("{what}: byteStride {s} is not in 4..=252")));
    }
    let compressed = v
        .extension("EXT_meshopt_compression")
        .or_else(|| v.extension("KHR_meshopt_compression"));
    if let Some(ext) = compressed {
        let data = decoded(doc, index, &what, ext, length)?;
        return Ok(View {
            data,
            offset: 0,
            length,
            stride,
        });
    }
    let buffer = v.required_index("buffer").map_err(|m| doc.malformed(m))?;
    let offset = field(v.uint("byteOffset"))?.unwrap_or(0) as usize;
    let data = doc.buffer(buffer)?;
    range(doc, buffer, &what, offset, length, data.len())?;
    Ok(View {
        data,
        offset,
        length,
        stride,
    })
}

/// Checks that `offset..offset + length` lies inside a buffer of `available` bytes.
fn range(
    doc: &Doc<'_>,
    buffer: usize,
    what: &str,
    offset: usize,
    length: usize,
    available: usize,
) -> Result<(), LoadError> {
    if offset
        .checked_add(length)
        .is_some_and(|end| end <= available)
    {
        return Ok(());
    }
    Err(LoadError::Buffer {
        path: doc.path.to_owned(),
        buffer,
        message: format!(
            "{what} (offset {offset}, length {length}) is past the end of the buffer ({available} bytes)"
        ),
    })
}

/// The decoded data of a compressed view, decoded once.
fn decoded(
    doc: &Doc<'_>,
    index: usize,
    what: &str,
    ext: &serde_json::Value,
    length: usize,
) -> Result<Arc<[u8]>, LoadError> {
    if let Some(d) = doc.decoded_views.borrow().get(&index) {
        return Ok(d.clone());
    }
    let what_ext = format!("{what}: EXT_meshopt_compression");
    let e = Obj::new(&what_ext, ext).map_err(|m| doc.malformed(m))?;
    let field = |r: Result<Option<u64>, String>| r.map_err(|m| doc.malformed(m));
    let buffer = e.required_index("buffer").map_err(|m| doc.malformed(m))?;
    let offset = field(e.uint("byteOffset"))?.unwrap_or(0) as usize;
    let byte_length = field(e.uint("byteLength"))?.unwrap_or(0) as usize;
    let stride = field(e.uint("byteStride"))?.unwrap_or(0) as usize;
    let count = field(e.uint("count"))?.unwrap_or(0) as usize;
    let mode = e
        .string("mode")
        .map_err(|m| doc.malformed(m))?
        .unwrap_or("");
    let filter = e
        .string("filter")
        .map_err(|m| doc.malformed(m))?
        .unwrap_or("NONE");
    let size = count
        .checked_mul(stride)
        .filter(|&s| s <= super::super::MAX_ELEMENTS.saturating_mul(16))
        .ok_or_else(|| {
            doc.malformed(format!(
                "{what_ext}: count {count} × byteStride {stride} is too large"
            ))
        })?;
    if size != length {
        return Err(doc.malformed(format!(
            "{what_ext}: count {count} × byteStride {stride} = {size}, but the view's byteLength is {length}"
        )));
    }
    let data = doc.buffer(buffer)?;
    range(doc, buffer, &what_ext, offset, byte_length, data.len())?;
    let src = &data[offset..offset + byte_length];
    let out: Arc<[u8]> = Arc::from(
        meshopt_decode(src, count, stride, mode, filter)
            .map_err(|m| doc.malformed(format!("{what_ext}: {m}")))?,
    );
    doc.decoded_views.borrow_mut().insert(index, out.clone());
    Ok(out)
}

/// Decodes one compressed view with meshoptimizer.
#[cfg(feature = "meshopt")]
fn meshopt_decode(
    src: &[u8],
    count: usize,
    stride: usize,
    mode: &str,
    filter: &str,
) -> Result<Vec<u8>, String> {
    let err = |e: meshopt::Error| format!("cannot decode: {e}");
    match (mode, stride) {
        ("ATTRIBUTES", s) if s % 4 == 0 && (4..=256).contains(&s) => {
            let mut bytes = decode_vertices(src, count, s / 4).map_err(err)?;
            apply_filter(&mut bytes, stride, filter)?;
            Ok(bytes)
        }
        ("TRIANGLES", 2) => Ok(le(
            meshopt::decode_index_buffer::<u16>(src, count).map_err(err)?
        )),
        ("TRIANGLES", 4) => Ok(le(
            meshopt::decode_index_buffer::<u32>(src, count).map_err(err)?
        )),
        ("INDICES", 2) => Ok(le(
            meshopt::decode_index_sequence::<u16>(src, count).map_err(err)?
        )),
        ("INDICES", 4) => Ok(le(
            meshopt::decode_index_sequence::<u32>(src, count).map_err(err)?
        )),
        _ => Err(format!(
            "mode {mode:?} with byteStride {stride} is not a meshopt encoding"
        )),
    }
}

/// Without the `meshopt` feature, compressed views cannot be read.
#[cfg(not(feature = "meshopt"))]
fn meshopt_decode(_: &[u8], _: usize, _: usize, _: &str, _: &str) -> Result<Vec<u8>, String> {
    Err("meshopt decoding was not compiled in (cargo feature `meshopt`)".into())
}

/// Little-endian bytes of decoded indices.
#[cfg(feature = "meshopt")]
fn le<T: IndexBytes>(values: Vec<T>) -> Vec<u8> {
    values.into_iter().flat_map(IndexBytes::bytes).collect()
}

#[cfg(feature = "meshopt")]
trait IndexBytes: Copy {
    fn bytes(self) -> Vec<u8>;
}

#[cfg(feature = "meshopt")]
impl IndexBytes for u16 {
    fn bytes(self) -> Vec<u8> {
        self.to_le_bytes().to_vec()
    }
}

#[cfg(feature = "meshopt")]
impl IndexBytes for u32 {
    fn bytes(self) -> Vec<u8> {
        self.to_le_bytes().to_vec()
    }
}

/// `N` 32-bit words: one vertex of a stride meshoptimizer decodes (`Default` for any `N`).
#[cfg(feature = "meshopt")]
#[derive(Clone, Copy)]
struct Words<const N: usize>([u32; N]);

#[cfg(feature = "meshopt")]
impl<const N: usize> Default for Words<N> {
    fn default() -> Self {
        Words([0; N])
    }
}

/// Decodes vertices of `words` × 4 bytes each.
#[cfg(feature = "meshopt")]
fn decode_vertices(src: &[u8], count: usize, words: usize) -> Result<Vec<u8>, meshopt::Error> {
    fn run<const N: usize>(src: &[u8], count: usize) -> Result<Vec<u8>, meshopt::Error> {
        let v = meshopt::decode_vertex_buffer::<Words<N>>(src, count)?;
        Ok(v.iter()
            .flat_map(|w| w.0)
            .flat_map(u32::to_ne_bytes)
            .collect())
    }
    macro_rules! by_words {
        ($($n:literal)*) => {
            match words {
                $($n => run::<$n>(src, count),)*
                _ => Err(meshopt::Error::Memory("stride out of range".into())),
            }
        };
    }
    by_words!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30
        31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60
        61 62 63 64)
}

/// Undoes a meshopt filter in place.
#[cfg(feature = "meshopt")]
fn apply_filter(bytes: &mut [u8], stride: usize, filter: &str) -> Result<(), String> {
    match (filter, stride) {
        ("NONE", _) => {}
        ("OCTAHEDRAL", 4) => filter_in_place::<[i8; 4]>(bytes, meshopt::decode_filter_oct),
        ("OCTAHEDRAL", 8) => filter_in_place::<[i16; 4]>(bytes, meshopt::decode_filter_oct),
        ("QUATERNION", 8) => filter_in_place::<[i16; 4]>(bytes, meshopt::decode_filter_quat),
        ("EXPONENTIAL", s) if s % 4 == 0 => {
            // Words, one at a time: the exponential filter works per 32-bit component.
            filter_in_place::<[u32; 1]>(bytes, meshopt::decode_filter_exp::<1>);
        }
        ("COLOR", 4) => filter_in_place::<[u8; 4]>(bytes, meshopt::decode_filter_color),
        ("COLOR", 8) => filter_in_place::<[u16; 4]>(bytes, meshopt::decode_filter_color),
        _ => {
            return Err(format!(
                "filter {filter:?} with byteStride {stride} is not a meshopt filter"
            ));
        }
    }
    Ok(())
}

/// Runs `f` over `bytes` read as `T`s (plain integer arrays), and writes them back.
#[cfg(feature = "meshopt")]
fn filter_in_place<T: Copy + Default + Elements>(bytes: &mut [u8], f: impl FnOnce(&mut [T])) {
    let mut items: Vec<T> = bytes.chunks_exact(T::SIZE).map(T::read).collect();
    f(&mut items);
    for (chunk, item) in bytes.chunks_exact_mut(T::SIZE).zip(&items) {
        item.write(chunk);
    }
}

/// Fixed-size integer arrays read from and written to native-endian bytes.
#[cfg(feature = "meshopt")]
trait Elements: Sized {
    const SIZE: usize;
    fn read(b: &[u8]) -> Self;
    fn write(&self, b: &mut [u8]);
}

macro_rules! elements {
    ($t:ty, $n:literal) => {
        #[cfg(feature = "meshopt")]
        impl Elements for [$t; $n] {
            const SIZE: usize = std::mem::size_of::<$t>() * $n;
            fn read(b: &[u8]) -> Self {
                const W: usize = std::mem::size_of::<$t>();
                std::array::from_fn(|k| {
                    let mut w = [0u8; W];
                    w.copy_from_slice(&b[k * W..(k + 1) * W]);
                    <$t>::from_ne_bytes(w)
                })
            }
            fn write(&self, b: &mut [u8]) {
                const W: usize = std::mem::size_of::<$t>();
                for (k, v) in self.iter().enumerate() {
                    b[k * W..(k + 1) * W].copy_from_slice(&v.to_ne_bytes());
                }
            }
        }
    };
}
elements!(i8, 4);
elements!(i16, 4);
elements!(u8, 4);
elements!(u16, 4);
elements!(u32, 1);
