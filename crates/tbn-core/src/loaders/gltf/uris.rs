//! URIs and buffers: `data:` URIs, percent-encoded relative paths, the GLB binary chunk and
//! external `.bin` files.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::Doc;
use super::json::element;
use crate::error::LoadError;

/// Decodes `%XX` escapes (RFC 3986); a `%` not followed by two hex digits is kept as it is.
pub(crate) fn percent_decode(input: &str) -> Vec<u8> {
    percent_encoding::percent_decode_str(input).collect()
}

/// The bytes and MIME type of a `data:` URI.
pub(crate) type DataUri = (Vec<u8>, Option<String>);

/// Decodes a `data:` URI; `None` when `uri` is not one.
pub(crate) fn decode_data_uri(uri: &str) -> Option<Result<DataUri, String>> {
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
pub(crate) fn has_scheme(uri: &str) -> bool {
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
pub(crate) fn uri_to_path(uri: &str, base_dir: Option<&Path>) -> Result<PathBuf, String> {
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

/// The bytes of buffer `index`: the GLB binary chunk (a buffer without `uri`), a `data:`
/// URI, or a file beside the asset. Read only when an accessor, view or image needs it, so
/// a buffer nothing reads (a remote one, a meshopt fallback without data) never stops a
/// file from loading.
pub(crate) fn load_buffer(doc: &Doc<'_>, index: usize) -> Result<Arc<[u8]>, LoadError> {
    let error = |message: String| LoadError::Buffer {
        path: doc.path.to_owned(),
        buffer: index,
        message,
    };
    let what = format!("buffer {index}");
    let buffer = element(doc.root, "buffers", index, &what).map_err(&error)?;
    let length = buffer.uint("byteLength").map_err(&error)?.unwrap_or(0);
    let data: Arc<[u8]> = match buffer.string("uri").map_err(&error)? {
        None => {
            if buffer.extension("EXT_meshopt_compression").is_some()
                || buffer.extension("KHR_meshopt_compression").is_some()
            {
                return Err(error(
                    "has no data: it is the fallback of EXT_meshopt_compression, read only \
                     through compressed views"
                        .into(),
                ));
            }
            match doc.bin {
                Some(bin) => Arc::from(bin),
                None => {
                    return Err(error(
                        "has no uri, and the file has no GLB binary chunk".into(),
                    ));
                }
            }
        }
        Some(uri) => match decode_data_uri(uri) {
            Some(decoded) => Arc::from(decoded.map_err(&error)?.0),
            None => {
                if doc.base_dir.is_none() {
                    return Err(error(format!(
                        "refers to the external file {uri:?}, but no base folder was given"
                    )));
                }
                let file = uri_to_path(uri, doc.base_dir).map_err(&error)?;
                let bytes =
                    std::fs::read(&file).map_err(|source| LoadError::Io { path: file, source })?;
                Arc::from(bytes)
            }
        },
    };
    // Data longer than byteLength is allowed (a GLB chunk is padded to 4 bytes).
    if (data.len() as u64) < length {
        return Err(error(format!(
            "byteLength is {length}, but only {} bytes are there",
            data.len()
        )));
    }
    Ok(data)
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
}
