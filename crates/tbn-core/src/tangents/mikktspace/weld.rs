//! Step 1: welding corners whose position, normal and UV are bit-identical.

use glam::{Vec2, Vec3};

use super::NONE;

/// Canonical bits of a float for welding: −0 and +0 weld, as `==` does in the reference.
#[inline]
pub(super) fn key_bits(x: f32) -> u32 {
    if x == 0.0 { 0 } else { x.to_bits() }
}

/// Welds vertices with bit-identical (position, normal, uv); returns for every vertex the
/// lowest vertex index with the same data.
pub(super) fn weld(positions: &[Vec3], normals: &[Vec3], uvs: &[Vec2]) -> Vec<u32> {
    let n = positions.len();
    let key = |v: usize| -> [u32; 8] {
        let p = positions[v];
        let q = normals[v];
        let t = uvs[v];
        [p.x, p.y, p.z, q.x, q.y, q.z, t.x, t.y].map(key_bits)
    };
    let capacity = (2 * n).next_power_of_two().max(16);
    let mask = capacity - 1;
    let mut table = vec![NONE; capacity];
    let mut welded = Vec::with_capacity(n);
    for v in 0..n {
        let k = key(v);
        let mut h: u64 = 0x9E37_79B9_7F4A_7C15;
        for w in k {
            h = (h ^ u64::from(w)).wrapping_mul(0xFF51_AFD7_ED55_8CCD);
            h ^= h >> 29;
        }
        let mut slot = (h as usize) & mask;
        loop {
            let e = table[slot];
            if e == NONE {
                table[slot] = v as u32;
                welded.push(v as u32);
                break;
            }
            if key(e as usize) == k {
                welded.push(e);
                break;
            }
            slot = (slot + 1) & mask;
        }
    }
    welded
}
