//! glTF 2.0 loader (`.gltf` JSON and `.glb` binary).
//!
//! Buffers are resolved here (the GLB binary chunk, `data:` URIs, files next to the asset),
//! never through `gltf::import`, so no image is decoded. Every accessor is bounds-checked
//! before `gltf`'s reader touches it: a malformed file gives a typed [`LoadError`] naming
//! the file, mesh, primitive, attribute and accessor, never a panic.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::json::validation::Checked;
use gltf::mesh::{Mode, Semantic};
use gltf::{Accessor, Document};

use super::{MAX_ELEMENTS, finish_primitive};
use crate::error::{LoadError, MeshError};
use crate::mesh::{
    Filter, Image, ImageSource, Instance, Material, Mesh, MeshPrimitive, MinFilter, NormalTexture,
    Primitive, Sampler, Scene, Skipped, SourceFormat, TextureRef, TextureTransform, UvConvention,
    WrapMode,
};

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

    let buffers = resolve_buffers(&document, blob, base_dir, path)?;
    let images = load_images(&document, &buffers, base_dir, path)?;
    let materials = load_materials(&document).map_err(malformed)?;
    let (meshes, skipped) = load_meshes(&document, &buffers, path)?;
    let instances = load_instances(&document).map_err(malformed)?;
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

// ---------------------------------------------------------------------------------------
// URIs and buffers

/// Decodes `%XX` escapes; a `%` not followed by two hex digits is kept as it is.
fn percent_decode(input: &str) -> Vec<u8> {
    fn hex(b: u8) -> Option<u8> {
        match b {
            b'0'..=b'9' => Some(b - b'0'),
            b'a'..=b'f' => Some(b - b'a' + 10),
            b'A'..=b'F' => Some(b - b'A' + 10),
            _ => None,
        }
    }
    let bytes = input.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while let Some(&b) = bytes.get(i) {
        if b == b'%'
            && let (Some(hi), Some(lo)) = (
                bytes.get(i + 1).copied().and_then(hex),
                bytes.get(i + 2).copied().and_then(hex),
            )
        {
            out.push(hi << 4 | lo);
            i += 3;
        } else {
            out.push(b);
            i += 1;
        }
    }
    out
}

/// The bytes and MIME type of a `data:` URI.
type DataUri = (Vec<u8>, Option<String>);

/// Decodes a `data:` URI; `None` when `uri` is not one.
fn decode_data_uri(uri: &str) -> Option<Result<DataUri, String>> {
    let scheme = uri.get(..5)?;
    if !scheme.eq_ignore_ascii_case("data:") {
        return None;
    }
    let rest = uri.get(5..)?;
    let Some((header, data)) = rest.split_once(',') else {
        return Some(Err("data URI has no ',' before its data".into()));
    };
    let (media, is_base64) = match header
        .len()
        .checked_sub(7)
        .and_then(|i| header.split_at_checked(i))
    {
        Some((media, suffix)) if suffix.eq_ignore_ascii_case(";base64") => (media, true),
        _ => (header, false),
    };
    let mime = media
        .split(';')
        .next()
        .filter(|m| !m.is_empty())
        .map(str::to_owned);
    let bytes = if is_base64 {
        match base64::decode(data) {
            Ok(bytes) => bytes,
            Err(e) => return Some(Err(format!("data URI is not valid base64: {e}"))),
        }
    } else {
        percent_decode(data)
    };
    Some(Ok((bytes, mime)))
}

/// True when `uri` starts with a URI scheme (`http:`, `file:` …); a single letter followed
/// by `:` is taken for a Windows drive instead.
fn has_scheme(uri: &str) -> bool {
    let Some((scheme, _)) = uri.split_once(':') else {
        return false;
    };
    scheme.len() > 1
        && scheme.starts_with(|c: char| c.is_ascii_alphabetic())
        && scheme
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
}

/// Turns a relative URI reference into a path: percent-decoded, joined with `base_dir`.
fn uri_to_path(uri: &str, base_dir: Option<&Path>) -> Result<PathBuf, String> {
    if has_scheme(uri) {
        return Err(format!(
            "URI {uri:?}: only data: URIs and relative paths are supported"
        ));
    }
    let decoded = String::from_utf8(percent_decode(uri))
        .map_err(|_| format!("URI {uri:?} is not UTF-8 once percent-decoded"))?;
    Ok(match base_dir {
        Some(dir) => dir.join(decoded),
        None => PathBuf::from(decoded),
    })
}

fn resolve_buffers(
    document: &Document,
    mut blob: Option<Vec<u8>>,
    base_dir: Option<&Path>,
    path: &Path,
) -> Result<Vec<Vec<u8>>, LoadError> {
    let buffer_error = |buffer: usize, message: String| LoadError::Buffer {
        path: path.to_owned(),
        buffer,
        message,
    };
    // Where the GLB binary chunk went, for a second buffer that (against the spec) also
    // refers to it.
    let mut bin_buffer: Option<usize> = None;
    let mut buffers: Vec<Vec<u8>> = Vec::with_capacity(document.buffers().len());
    for buffer in document.buffers() {
        let index = buffer.index();
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => match blob.take() {
                Some(bin) => {
                    bin_buffer = Some(index);
                    bin
                }
                None => bin_buffer
                    .and_then(|b| buffers.get(b))
                    .cloned()
                    .ok_or_else(|| {
                        buffer_error(
                            index,
                            "has no uri, and the file has no GLB binary chunk".into(),
                        )
                    })?,
            },
            gltf::buffer::Source::Uri(uri) => match decode_data_uri(uri) {
                Some(decoded) => decoded.map_err(|m| buffer_error(index, m))?.0,
                None => {
                    if base_dir.is_none() {
                        return Err(buffer_error(
                            index,
                            format!(
                                "refers to the external file {uri:?}, but no base folder was given"
                            ),
                        ));
                    }
                    let file = uri_to_path(uri, base_dir).map_err(|m| buffer_error(index, m))?;
                    std::fs::read(&file).map_err(|source| LoadError::Io { path: file, source })?
                }
            },
        };
        if data.len() < buffer.length() {
            return Err(buffer_error(
                index,
                format!(
                    "byteLength is {}, but only {} bytes are there",
                    buffer.length(),
                    data.len()
                ),
            ));
        }
        buffers.push(data);
    }
    Ok(buffers)
}

// ---------------------------------------------------------------------------------------
// Images and materials

fn load_images(
    document: &Document,
    buffers: &[Vec<u8>],
    base_dir: Option<&Path>,
    path: &Path,
) -> Result<Vec<Image>, LoadError> {
    let malformed = |message: String| LoadError::MalformedGltf {
        path: path.to_owned(),
        message,
    };
    let mut images = Vec::with_capacity(document.as_json().images.len());
    for (i, image) in document.as_json().images.iter().enumerate() {
        let mime_type = image.mime_type.as_ref().map(|m| m.0.clone());
        let (name, source) = if let Some(view_index) = image.buffer_view {
            let view = document.views().nth(view_index.value()).ok_or_else(|| {
                malformed(format!("image {i}: no buffer view {}", view_index.value()))
            })?;
            let buffer = view.buffer().index();
            let bytes = view
                .offset()
                .checked_add(view.length())
                .and_then(|end| buffers.get(buffer)?.get(view.offset()..end))
                .ok_or_else(|| LoadError::Buffer {
                    path: path.to_owned(),
                    buffer,
                    message: format!(
                        "image {i}: buffer view {} (offset {}, length {}) is past the end of the buffer",
                        view.index(),
                        view.offset(),
                        view.length()
                    ),
                })?;
            (
                image.name.clone(),
                ImageSource::Bytes {
                    bytes: Arc::from(bytes),
                    mime_type,
                },
            )
        } else if let Some(uri) = &image.uri {
            match decode_data_uri(uri) {
                Some(decoded) => {
                    let (bytes, uri_mime) =
                        decoded.map_err(|m| malformed(format!("image {i}: {m}")))?;
                    (
                        image.name.clone(),
                        ImageSource::Bytes {
                            bytes: Arc::from(bytes),
                            mime_type: mime_type.or(uri_mime),
                        },
                    )
                }
                None => (
                    image.name.clone().or_else(|| Some(uri.clone())),
                    ImageSource::Path(
                        uri_to_path(uri, base_dir)
                            .map_err(|m| malformed(format!("image {i}: {m}")))?,
                    ),
                ),
            }
        } else {
            return Err(malformed(format!(
                "image {i} has neither a uri nor a bufferView"
            )));
        };
        images.push(Image { name, source });
    }
    Ok(images)
}

fn texture_ref(info: &gltf::texture::Info<'_>) -> TextureRef {
    TextureRef {
        image: info.texture().source().index(),
        tex_coord: info.tex_coord(),
        transform: info.texture_transform().map(|t| TextureTransform {
            offset: Vec2::from(t.offset()),
            rotation: t.rotation(),
            scale: Vec2::from(t.scale()),
            tex_coord: t.tex_coord(),
        }),
        sampler: sampler(&info.texture()),
    }
}

/// The texture's sampler as a value; a texture without one gets glTF's defaults (repeat,
/// filters left to the renderer).
fn sampler(texture: &gltf::Texture<'_>) -> Sampler {
    use gltf::texture::{MagFilter, MinFilter as M, WrappingMode};
    let s = texture.sampler();
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => WrapMode::Repeat,
        WrappingMode::ClampToEdge => WrapMode::ClampToEdge,
        WrappingMode::MirroredRepeat => WrapMode::MirroredRepeat,
    };
    Sampler {
        wrap_s: wrap(s.wrap_s()),
        wrap_t: wrap(s.wrap_t()),
        mag_filter: s.mag_filter().map(|f| match f {
            MagFilter::Nearest => Filter::Nearest,
            MagFilter::Linear => Filter::Linear,
        }),
        min_filter: s.min_filter().map(|f| match f {
            M::Nearest => MinFilter::Nearest,
            M::Linear => MinFilter::Linear,
            M::NearestMipmapNearest => MinFilter::NearestMipmapNearest,
            M::LinearMipmapNearest => MinFilter::LinearMipmapNearest,
            M::NearestMipmapLinear => MinFilter::NearestMipmapLinear,
            M::LinearMipmapLinear => MinFilter::LinearMipmapLinear,
        }),
    }
}

/// Reads a `KHR_texture_transform` object from raw JSON (where `gltf` leaves it for
/// `normalTexture`), with the extension's defaults.
fn parse_texture_transform(value: &gltf::json::Value) -> Result<TextureTransform, String> {
    let object = value
        .as_object()
        .ok_or("KHR_texture_transform is not an object")?;
    let vec2 = |key: &str, default: Vec2| -> Result<Vec2, String> {
        let Some(v) = object.get(key) else {
            return Ok(default);
        };
        match v.as_array().map(Vec::as_slice) {
            Some([x, y]) => match (x.as_f64(), y.as_f64()) {
                (Some(x), Some(y)) => Ok(Vec2::new(x as f32, y as f32)),
                _ => Err(format!("KHR_texture_transform.{key} is not two numbers")),
            },
            _ => Err(format!("KHR_texture_transform.{key} is not two numbers")),
        }
    };
    let rotation = match object.get("rotation") {
        None => 0.0,
        Some(v) => v
            .as_f64()
            .ok_or("KHR_texture_transform.rotation is not a number")? as f32,
    };
    let tex_coord = match object.get("texCoord") {
        None => None,
        Some(v) => Some(
            v.as_u64()
                .and_then(|t| u32::try_from(t).ok())
                .ok_or("KHR_texture_transform.texCoord is not a set index")?,
        ),
    };
    Ok(TextureTransform {
        offset: vec2("offset", Vec2::ZERO)?,
        rotation,
        scale: vec2("scale", Vec2::ONE)?,
        tex_coord,
    })
}

fn transform_is_finite(t: &Option<TextureTransform>) -> bool {
    t.is_none_or(|t| t.offset.is_finite() && t.rotation.is_finite() && t.scale.is_finite())
}

fn load_materials(document: &Document) -> Result<Vec<Material>, String> {
    let mut materials = Vec::with_capacity(document.materials().len());
    for material in document.materials() {
        let i = material.index().unwrap_or_default();
        let pbr = material.pbr_metallic_roughness();
        let base_color_factor = Vec4::from_array(pbr.base_color_factor());
        let base_color_texture = pbr.base_color_texture().map(|info| texture_ref(&info));
        let normal_texture = match material.normal_texture() {
            None => None,
            Some(normal) => {
                let transform = normal
                    .extension_value("KHR_texture_transform")
                    .map(parse_texture_transform)
                    .transpose()
                    .map_err(|m| format!("material {i}: normalTexture: {m}"))?;
                Some(NormalTexture {
                    texture: TextureRef {
                        image: normal.texture().source().index(),
                        tex_coord: normal.tex_coord(),
                        transform,
                        sampler: sampler(&normal.texture()),
                    },
                    scale: normal.scale(),
                })
            }
        };
        let finite = base_color_factor.is_finite()
            && transform_is_finite(&base_color_texture.and_then(|t| t.transform))
            && normal_texture
                .is_none_or(|n| n.scale.is_finite() && transform_is_finite(&n.texture.transform));
        if !finite {
            return Err(format!(
                "material {i}: a factor, scale or texture transform is not finite"
            ));
        }
        materials.push(Material {
            name: material.name().map(str::to_owned),
            base_color_factor,
            base_color_texture,
            normal_texture,
            double_sided: material.double_sided(),
        });
    }
    Ok(materials)
}

// ---------------------------------------------------------------------------------------
// Accessors

fn unsupported(accessor: &Accessor<'_>, attribute: &str, reason: String) -> MeshError {
    MeshError::UnsupportedAccessor {
        attribute: attribute.to_owned(),
        accessor: accessor.index(),
        reason,
    }
}

/// Checks an accessor's component type and dimensions.
fn check_type(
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
fn check_range(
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
fn check_accessor(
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

/// Collects what `gltf`'s reader yields, insisting on exactly `accessor.count()` elements.
fn collect<T, U>(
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

fn is_float(accessor: &Accessor<'_>, dimensions: Dimensions) -> bool {
    accessor.data_type() == DataType::F32 && accessor.dimensions() == dimensions
}

// ---------------------------------------------------------------------------------------
// Meshes

fn mode_name(mode: Mode) -> &'static str {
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
fn strip_to_list(strip: &[u32]) -> Vec<u32> {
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
fn fan_to_list(fan: &[u32]) -> Vec<u32> {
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

fn read_primitive(
    primitive: &gltf::Primitive<'_>,
    buffers: &[Vec<u8>],
) -> Result<Primitive, MeshError> {
    let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));

    let accessor = primitive
        .get(&Semantic::Positions)
        .ok_or(MeshError::MissingAttribute("POSITION"))?;
    check_type(
        &accessor,
        "POSITION",
        is_float(&accessor, Dimensions::Vec3),
        "VEC3 FLOAT",
    )?;
    check_accessor(&accessor, "POSITION", buffers)?;
    let positions = collect(reader.read_positions(), &accessor, "POSITION", Vec3::from)?;

    let normals = match primitive.get(&Semantic::Normals) {
        None => Vec::new(),
        Some(accessor) => {
            check_type(
                &accessor,
                "NORMAL",
                is_float(&accessor, Dimensions::Vec3),
                "VEC3 FLOAT",
            )?;
            check_accessor(&accessor, "NORMAL", buffers)?;
            collect(reader.read_normals(), &accessor, "NORMAL", Vec3::from)?
        }
    };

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

    let tangents = match primitive.get(&Semantic::Tangents) {
        None => None,
        Some(accessor) => {
            check_type(
                &accessor,
                "TANGENT",
                is_float(&accessor, Dimensions::Vec4),
                "VEC4 FLOAT",
            )?;
            check_accessor(&accessor, "TANGENT", buffers)?;
            Some(collect(
                reader.read_tangents(),
                &accessor,
                "TANGENT",
                Vec4::from,
            )?)
        }
    };

    let listed = match primitive.indices() {
        Some(accessor) => {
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
            )?
        }
        None => {
            let n = u32::try_from(positions.len()).map_err(|_| MeshError::TooLarge {
                what: "vertices",
                count: positions.len(),
                limit: MAX_ELEMENTS,
            })?;
            (0..n).collect()
        }
    };
    let indices = match primitive.mode() {
        Mode::TriangleStrip => strip_to_list(&listed),
        Mode::TriangleFan => fan_to_list(&listed),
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
        material: primitive.material().index(),
    })
}

/// glTF 2.0, "Meshes": "When normals are not specified, client implementations MUST
/// calculate flat normals and the provided tangents (if present) MUST be ignored." A
/// primitive without NORMAL is split into one vertex per corner (every UV set copied) with
/// its face's normal, and loses its tangents; the flag says whether it had some.
fn flat_without_normals(mut primitive: Primitive) -> Result<(Primitive, bool), MeshError> {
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

fn load_meshes(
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

// ---------------------------------------------------------------------------------------
// Node tree

/// Walks the default scene (else scene 0, else every root node) with an explicit stack,
/// visiting each node at most once, so a cyclic or shared hierarchy cannot hang or
/// recurse without bound.
fn load_instances(document: &Document) -> Result<Vec<Instance>, String> {
    let nodes: Vec<gltf::Node<'_>> = document.nodes().collect();
    let roots: Vec<usize> = match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(scene) => scene.nodes().map(|n| n.index()).collect(),
        None => {
            let mut is_child = vec![false; nodes.len()];
            for node in &nodes {
                for child in node.children() {
                    if let Some(flag) = is_child.get_mut(child.index()) {
                        *flag = true;
                    }
                }
            }
            (0..nodes.len())
                .filter(|&i| is_child.get(i) == Some(&false))
                .collect()
        }
    };
    let mut visited = vec![false; nodes.len()];
    let mut stack: Vec<(usize, Mat4)> = roots
        .into_iter()
        .rev()
        .map(|i| (i, Mat4::IDENTITY))
        .collect();
    let mut instances = Vec::new();
    while let Some((i, parent)) = stack.pop() {
        let (Some(node), Some(seen)) = (nodes.get(i), visited.get_mut(i)) else {
            continue;
        };
        if *seen {
            continue;
        }
        *seen = true;
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if !world.is_finite() {
            return Err(format!("node {i}: its transform is not finite"));
        }
        if let Some(mesh) = node.mesh() {
            instances.push(Instance {
                mesh: mesh.index(),
                transform: world,
            });
        }
        let children: Vec<usize> = node.children().map(|c| c.index()).collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world)));
    }
    Ok(instances)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("Normal%20Map.png"), b"Normal Map.png");
        assert_eq!(percent_decode("a%2fb%2Fc"), b"a/b/c");
        assert_eq!(
            percent_decode("Box With Spaces.bin"),
            b"Box With Spaces.bin"
        );
        assert_eq!(percent_decode("100%"), b"100%");
        assert_eq!(percent_decode("%zz%4"), b"%zz%4");
        assert_eq!(percent_decode("%C3%A9"), "é".as_bytes());
    }

    #[test]
    fn data_uris() {
        let (bytes, mime) = decode_data_uri("data:application/octet-stream;base64,AAECAw==")
            .expect("a data URI")
            .expect("valid");
        assert_eq!(bytes, [0, 1, 2, 3]);
        assert_eq!(mime.as_deref(), Some("application/octet-stream"));
        let (bytes, mime) = decode_data_uri("data:,a%20b")
            .expect("a data URI")
            .expect("valid");
        assert_eq!(bytes, b"a b");
        assert_eq!(mime, None);
        assert!(
            decode_data_uri("data:;base64,!!!")
                .expect("a data URI")
                .is_err()
        );
        assert!(
            decode_data_uri("data:nocomma")
                .expect("a data URI")
                .is_err()
        );
        assert!(decode_data_uri("buffer.bin").is_none());
        assert!(decode_data_uri("dat").is_none());
    }

    #[test]
    fn uri_schemes() {
        assert!(has_scheme("http://example.com/a.bin"));
        assert!(has_scheme("file:///a.bin"));
        assert!(!has_scheme("C:/a.bin"));
        assert!(!has_scheme("Box With Spaces.bin"));
        assert!(uri_to_path("https://x/y.bin", None).is_err());
        assert_eq!(
            uri_to_path("sub/Normal%20Map.png", Some(Path::new("/a"))),
            Ok(PathBuf::from("/a/sub/Normal Map.png"))
        );
    }

    #[test]
    fn strips_and_fans() {
        assert_eq!(strip_to_list(&[0, 1, 2, 3, 4]), [0, 1, 2, 1, 3, 2, 2, 3, 4]);
        assert_eq!(strip_to_list(&[0, 1]), Vec::<u32>::new());
        assert_eq!(fan_to_list(&[0, 1, 2, 3]), [0, 1, 2, 0, 2, 3]);
        assert_eq!(fan_to_list(&[0, 1]), Vec::<u32>::new());
        assert_eq!(fan_to_list(&[]), Vec::<u32>::new());
    }

    #[test]
    fn texture_transform_json() {
        let value: gltf::json::Value =
            gltf::json::deserialize::from_str(r#"{"scale":[3,3],"texCoord":1}"#).expect("json");
        let t = parse_texture_transform(&value).expect("valid");
        assert_eq!(t.offset, Vec2::ZERO);
        assert_eq!(t.rotation, 0.0);
        assert_eq!(t.scale, Vec2::splat(3.0));
        assert_eq!(t.tex_coord, Some(1));
        let bad: gltf::json::Value =
            gltf::json::deserialize::from_str(r#"{"scale":[3]}"#).expect("json");
        assert!(parse_texture_transform(&bad).is_err());
    }

    #[test]
    fn short_glb_header_is_an_error() {
        assert!(load_slice(b"glTF\x02\0\0\0\x04\0\0\0", None, Path::new("x.glb")).is_err());
        assert!(load_slice(b"glTF", None, Path::new("x.glb")).is_err());
    }
}
