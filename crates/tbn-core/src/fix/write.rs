//! The fixed document as bytes — a `.glb` (the JSON chunk, then the main buffer as the
//! binary chunk) or `.gltf` JSON with the main buffer in a `.bin` beside it — and the
//! other files the output refers to.

use percent_encoding::{AsciiSet, CONTROLS, percent_decode_str, utf8_percent_encode};
use serde_json::{Map, Value};

use super::Container;
use super::edit::Editor;
use crate::error::LoadError;
use crate::loaders::gltf::Doc;
use crate::loaders::gltf::uris::{has_scheme, uri_to_path};

/// What a URI path must escape: controls, space and the characters that end a path.
const URI_PATH: &AsciiSet = &CONTROLS.add(b' ').add(b'"').add(b'#').add(b'%').add(b'?');

/// What `asset.generator` gains when tbn changed the file.
pub(crate) const SIGNATURE: &str = concat!("tbn fix ", env!("CARGO_PKG_VERSION"));

/// A relative path as a URI: what a path must escape escaped.
pub(crate) fn uri_path(path: &str) -> String {
    utf8_percent_encode(path, URI_PATH).to_string()
}

/// Whether buffer `b` is only a meshopt fallback (it has no data of its own).
fn is_fallback(b: &Value) -> bool {
    ["EXT_meshopt_compression", "KHR_meshopt_compression"]
        .iter()
        .any(|e| b.get("extensions").and_then(|x| x.get(e)).is_some())
}

/// The buffer new data is appended to: the GLB binary chunk's buffer, else the first
/// buffer with data of its own (a data URI or a file), else none (one is made).
pub(crate) fn main_buffer(doc: &Doc<'_>) -> Option<usize> {
    let buffers = doc.root.get("buffers").and_then(Value::as_array)?;
    if doc.bin.is_some() && buffers.first().is_some_and(|b| b.get("uri").is_none()) {
        return Some(0);
    }
    buffers.iter().position(|b| {
        !is_fallback(b)
            && b.get("uri")
                .and_then(Value::as_str)
                .is_some_and(|u| u.starts_with("data:") || !has_scheme(u))
    })
}

/// An editor over `root` (the document's JSON) with the main buffer's bytes read.
pub(crate) fn editor(doc: &Doc<'_>, root: Map<String, Value>) -> Result<Editor, LoadError> {
    let mut ed = Editor {
        root,
        main: 0,
        main_bytes: Vec::new(),
    };
    match main_buffer(doc) {
        Some(i) => {
            ed.main = i;
            ed.main_bytes = doc.buffer(i)?.to_vec();
        }
        None => {
            let buffers = ed.array("buffers");
            buffers.push(serde_json::json!({ "byteLength": 0 }));
            ed.main = buffers.len() - 1;
        }
    }
    Ok(ed)
}

/// Embeds the images a `.gltf` refers to by relative URI into the main buffer, as a GLB
/// holds them (their bytes as they are, with their MIME type).
pub(crate) fn embed_images(doc: &Doc<'_>, ed: &mut Editor) -> Result<(), LoadError> {
    let count = ed
        .root
        .get("images")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    for i in 0..count {
        let uri = ed.root["images"][i]
            .get("uri")
            .and_then(Value::as_str)
            .map(str::to_owned);
        let Some(uri) = uri.filter(|u| !u.starts_with("data:") && !has_scheme(u)) else {
            continue;
        };
        let decoded = percent_decode_str(&uri).decode_utf8_lossy().into_owned();
        if doc.base_dir.is_none() {
            return Err(doc.malformed(format!(
                "image {i} refers to the external file {uri:?}, but no base folder was given"
            )));
        }
        let file = uri_to_path(&uri, doc.base_dir)
            .map_err(|m| doc.malformed(format!("image {i}: {m}")))?;
        let bytes = std::fs::read(&file).map_err(|source| LoadError::Io { path: file, source })?;
        let view = ed.add_view(&bytes, None, None);
        let image = &mut ed.root["images"][i];
        if image.get("mimeType").is_none() {
            let lower = decoded.to_ascii_lowercase();
            let mime = if lower.ends_with(".jpg") || lower.ends_with(".jpeg") {
                "image/jpeg"
            } else if lower.ends_with(".webp") {
                "image/webp"
            } else if lower.ends_with(".ktx2") {
                "image/ktx2"
            } else {
                "image/png"
            };
            image["mimeType"] = mime.into();
        }
        image["bufferView"] = view.into();
        if let Some(o) = image.as_object_mut() {
            o.remove("uri");
        }
    }
    Ok(())
}

/// Adds tbn to `asset.generator` (once).
pub(crate) fn sign(root: &mut Map<String, Value>) {
    let asset = root
        .entry("asset")
        .or_insert_with(|| serde_json::json!({ "version": "2.0" }));
    let generator = asset.get("generator").and_then(Value::as_str).unwrap_or("");
    if generator.contains("tbn fix") {
        return;
    }
    let signed = if generator.is_empty() {
        SIGNATURE.to_owned()
    } else {
        format!("{generator}; {SIGNATURE}")
    };
    asset["generator"] = signed.into();
}

/// The document as bytes of kind `container`; for a `.gltf` whose main buffer is a file,
/// also that file, as (relative path, bytes): `bin_name`, or without one the buffer's own
/// file (a GLB's chunk, or a new buffer, becomes `buffer.bin`).
pub(crate) fn serialize(
    ed: Editor,
    container: Container,
    bin_name: Option<&str>,
) -> (Vec<u8>, Option<(String, Vec<u8>)>) {
    let Editor {
        mut root,
        main,
        main_bytes,
    } = ed;
    let mut chunk = None;
    let mut file = None;
    if let Some(Value::Array(buffers)) = root.get_mut("buffers") {
        if main_bytes.is_empty() && main + 1 == buffers.len() && buffers[main].get("uri").is_none()
        {
            // A buffer made for new data that got none.
            buffers.pop();
        } else if let Some(b) = buffers.get_mut(main) {
            b["byteLength"] = main_bytes.len().into();
            let data_uri = b
                .get("uri")
                .and_then(Value::as_str)
                .is_some_and(|u| u.starts_with("data:"));
            match container {
                Container::Glb if main == 0 => {
                    if let Some(o) = b.as_object_mut() {
                        o.remove("uri");
                    }
                    chunk = Some(main_bytes);
                }
                Container::Gltf if !data_uri => {
                    let own = b
                        .get("uri")
                        .and_then(Value::as_str)
                        .map(|u| percent_decode_str(u).decode_utf8_lossy().into_owned());
                    let name = bin_name
                        .map(str::to_owned)
                        .or(own)
                        .unwrap_or_else(|| "buffer.bin".into());
                    b["uri"] = uri_path(&name).into();
                    file = Some((name, main_bytes));
                }
                // A data URI stays one; a GLB's data in a buffer other than the first
                // cannot be the binary chunk.
                _ => {
                    b["uri"] = format!(
                        "data:application/octet-stream;base64,{}",
                        base64::encode(&main_bytes)
                    )
                    .into();
                }
            }
        }
    }
    let root = Value::Object(root);
    match container {
        Container::Glb => (glb(&root, chunk.as_deref()), None),
        Container::Gltf => {
            let mut json = serde_json::to_vec_pretty(&root).unwrap_or_default();
            json.push(b'\n');
            (json, file)
        }
    }
}

/// A GLB of `json` and the binary chunk `bin` (glTF 2.0, "Binary glTF Layout": chunks
/// padded to 4 bytes, JSON with spaces, binary with zeros).
fn glb(json: &Value, bin: Option<&[u8]>) -> Vec<u8> {
    let mut json = serde_json::to_vec(json).unwrap_or_default();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.map(<[u8]>::to_vec);
    if let Some(b) = &mut bin {
        while !b.len().is_multiple_of(4) {
            b.push(0);
        }
    }
    let total = 12 + 8 + json.len() + bin.as_ref().map_or(0, |b| 8 + b.len());
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if let Some(b) = bin {
        out.extend_from_slice(&(b.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&b);
    }
    out
}

/// The relative paths (percent-decoded) of the files `root` refers to by URI — buffers
/// but `main`, and images unless they were embedded — which must sit beside the output.
pub(crate) fn external_uris(
    root: &Map<String, Value>,
    main: Option<usize>,
    images: bool,
) -> Vec<String> {
    let mut out = Vec::new();
    let keys: &[&str] = if images {
        &["buffers", "images"]
    } else {
        &["buffers"]
    };
    for &key in keys {
        let items = root
            .get(key)
            .and_then(Value::as_array)
            .into_iter()
            .flatten();
        for (i, item) in items.enumerate() {
            if key == "buffers" && Some(i) == main {
                continue;
            }
            if let Some(uri) = item.get("uri").and_then(Value::as_str)
                && !uri.starts_with("data:")
                && !has_scheme(uri)
            {
                let path = percent_decode_str(uri).decode_utf8_lossy().into_owned();
                if !out.contains(&path) {
                    out.push(path);
                }
            }
        }
    }
    out
}
