//! Small glTF files written by hand in tests: binary data in one buffer (a data URI, an
//! external `.bin`, or a GLB's binary chunk) and the JSON around it.
#![allow(missing_docs)] // test support: each helper says what it builds in its name

/// Standard base64 with padding, for data URIs.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Builds small glTF files: binary data goes into one buffer, embedded as a data URI
/// unless [`Builder::json_with_buffer_uri`] is used.
#[derive(Default)]
pub struct Builder {
    pub bin: Vec<u8>,
    pub views: Vec<String>,
    pub accessors: Vec<String>,
    /// More top-level members, each `"key": value`.
    pub extra: Vec<String>,
    /// More entries of `buffers`, after the builder's own buffer 0.
    pub more_buffers: Vec<String>,
}

impl Builder {
    /// Appends `bytes` (4-byte aligned) as a new buffer view; returns its index.
    pub fn view(&mut self, bytes: &[u8], stride: Option<usize>) -> usize {
        let offset = self.append(bytes);
        let stride = stride.map_or(String::new(), |s| format!(r#","byteStride":{s}"#));
        self.views.push(format!(
            r#"{{"buffer":0,"byteOffset":{offset},"byteLength":{}{stride}}}"#,
            bytes.len()
        ));
        self.views.len() - 1
    }

    /// Appends `bytes` to the buffer at the next 4-byte boundary, without a view; returns
    /// their byte offset.
    pub fn append(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        offset
    }

    /// Adds an accessor from raw JSON; returns its index.
    pub fn accessor(&mut self, json: String) -> usize {
        self.accessors.push(json);
        self.accessors.len() - 1
    }

    pub fn floats(values: &[f32]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    /// A VEC3 float accessor (with the min/max that glTF requires of POSITION).
    pub fn vec3(&mut self, values: &[[f32; 3]]) -> usize {
        let flat: Vec<f32> = values.iter().flatten().copied().collect();
        let view = self.view(&Self::floats(&flat), None);
        self.accessor(format!(
            r#"{{"bufferView":{view},"componentType":5126,"count":{},"type":"VEC3","min":[0,0,0],"max":[1,1,1]}}"#,
            values.len()
        ))
    }

    pub fn vec2(&mut self, values: &[[f32; 2]]) -> usize {
        let flat: Vec<f32> = values.iter().flatten().copied().collect();
        let view = self.view(&Self::floats(&flat), None);
        self.accessor(format!(
            r#"{{"bufferView":{view},"componentType":5126,"count":{},"type":"VEC2"}}"#,
            values.len()
        ))
    }

    pub fn indices(&mut self, values: &[u16]) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, None);
        self.accessor(format!(
            r#"{{"bufferView":{view},"componentType":5123,"count":{},"type":"SCALAR"}}"#,
            values.len()
        ))
    }

    /// The whole document, with `primitives` (a JSON array body) as mesh 0 and
    /// `buffer_uri` as the buffer's URI.
    pub fn json_with_buffer_uri(&self, primitives: &str, buffer_uri: &str) -> String {
        self.document(primitives, &format!(r#", "uri": "{buffer_uri}""#))
    }

    /// The document as a GLB, the buffer in its binary chunk.
    pub fn glb(&self, primitives: &str) -> Vec<u8> {
        let mut json = self.document(primitives, "").into_bytes();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let mut bin = self.bin.clone();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
        out
    }

    pub fn document(&self, primitives: &str, buffer_uri: &str) -> String {
        format!(
            r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"name": "test", "primitives": [{primitives}]}}],
  "buffers": [{{"byteLength": {}{buffer_uri}}}{}],
  "bufferViews": [{}],
  "accessors": [{}]{}
}}"#,
            self.bin.len(),
            self.more_buffers
                .iter()
                .map(|b| format!(", {b}"))
                .collect::<String>(),
            self.views.join(","),
            self.accessors.join(","),
            self.extra
                .iter()
                .map(|e| format!(",\n  {e}"))
                .collect::<String>()
        )
    }

    pub fn json(&self, primitives: &str) -> String {
        let uri = format!("data:application/octet-stream;base64,{}", base64(&self.bin));
        self.json_with_buffer_uri(primitives, &uri)
    }
}
