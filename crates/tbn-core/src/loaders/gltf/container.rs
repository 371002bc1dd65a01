//! The GLB container (glTF 2.0, "GLB File Format Specification"): a 12-byte header, a
//! JSON chunk, and an optional binary chunk, every length checked against the bytes there.

/// The JSON text and the binary chunk of a GLB file.
#[derive(Debug)]
pub(crate) struct Glb<'a> {
    pub(crate) json: &'a [u8],
    pub(crate) bin: Option<&'a [u8]>,
}

const JSON: u32 = 0x4E4F_534A;
const BIN: u32 = 0x004E_4942;

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a GLB file into its chunks. Chunks of unknown types are skipped, as the
/// specification asks; a total length beyond the bytes there, a truncated chunk or a
/// missing JSON chunk is an error.
pub(crate) fn split(bytes: &[u8]) -> Result<Glb<'_>, String> {
    let (Some(version), Some(length)) = (u32_at(bytes, 4), u32_at(bytes, 8)) else {
        return Err(format!("GLB header truncated ({} bytes)", bytes.len()));
    };
    if version != 2 {
        return Err(format!("GLB version {version}: only version 2 is glTF 2.0"));
    }
    let length = length as usize;
    if length < 20 || length > bytes.len() {
        return Err(format!(
            "GLB header declares {length} bytes, but the file has {} (and a header and one chunk need 20)",
            bytes.len()
        ));
    }
    let bytes = &bytes[..length];
    let mut at = 12;
    let (mut json, mut bin) = (None, None);
    while at < bytes.len() {
        let (Some(chunk_length), Some(kind)) = (u32_at(bytes, at), u32_at(bytes, at + 4)) else {
            return Err(format!("GLB chunk header at byte {at} is truncated"));
        };
        let start = at + 8;
        let end = start
            .checked_add(chunk_length as usize)
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| {
                format!(
                    "GLB chunk at byte {at} declares {chunk_length} bytes, past the end of the file ({} bytes)",
                    bytes.len()
                )
            })?;
        let data = &bytes[start..end];
        match kind {
            JSON if json.is_none() => json = Some(data),
            BIN if bin.is_none() && json.is_some() => bin = Some(data),
            _ => {}
        }
        // Chunks are padded to 4 bytes.
        at = end.div_ceil(4) * 4;
    }
    let json = json.ok_or("GLB file has no JSON chunk")?;
    Ok(Glb { json, bin })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glb(json: &[u8], bin: Option<&[u8]>, extra: usize) -> Vec<u8> {
        let mut out = b"glTF".to_vec();
        out.extend(2u32.to_le_bytes());
        out.extend([0; 4]);
        out.extend((json.len() as u32).to_le_bytes());
        out.extend(JSON.to_le_bytes());
        out.extend(json);
        if let Some(b) = bin {
            out.extend((b.len() as u32).to_le_bytes());
            out.extend(BIN.to_le_bytes());
            out.extend(b);
        }
        out.extend(vec![0; extra]);
        let n = (out.len() as u32).to_le_bytes();
        out[8..12].copy_from_slice(&n);
        out
    }

    #[test]
    fn chunks_are_found_and_checked() {
        let g = glb(b"{}  ", Some(b"abcd"), 0);
        let s = split(&g).expect("valid");
        assert_eq!(s.json, b"{}  ");
        assert_eq!(s.bin, Some(&b"abcd"[..]));
        // Without a binary chunk.
        assert!(split(&glb(b"{}  ", None, 0)).expect("valid").bin.is_none());
        // Truncated: the header claims more than is there.
        let mut short = g.clone();
        short.truncate(g.len() - 2);
        assert!(split(&short).is_err());
        // A chunk longer than the file.
        let mut long = g.clone();
        long[12..16].copy_from_slice(&1000u32.to_le_bytes());
        assert!(split(&long).unwrap_err().contains("past the end"));
        // Version 1.
        let mut v1 = g;
        v1[4] = 1;
        assert!(split(&v1).unwrap_err().contains("version 1"));
        assert!(split(b"glTF").is_err());
    }
}
