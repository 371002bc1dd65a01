//! The memory-bandwidth floor of the cheap methods: the bytes a method must touch at
//! least, divided by the machine's measured copy bandwidth.

use std::time::Instant;

use tbn_core::Primitive;

/// Copy bandwidth of one thread, bytes per second (read + write counted): the best of
/// five copies of a 128 MiB buffer, far larger than any cache.
pub fn copy_bandwidth() -> f64 {
    const BYTES: usize = 128 << 20;
    let src = vec![1u64; BYTES / 8];
    let mut dst = vec![0u64; BYTES / 8];
    // Touch the destination first so page faults are not timed.
    dst.copy_from_slice(&src);
    let mut best = f64::INFINITY;
    for round in 0..5u64 {
        let t = Instant::now();
        dst.copy_from_slice(&src);
        std::hint::black_box(&mut dst);
        best = best.min(t.elapsed().as_secs_f64());
        dst[0] = round;
    }
    (2 * BYTES) as f64 / best
}

/// The compulsory traffic of a per-vertex method on `p`: each input stream read once
/// (indices, positions, normals, UVs), the tangent buffer (one `Vec4` per vertex) and the
/// result's index list written once. Any real implementation touches more (the
/// accumulators, their scatter-adds), so `bytes / bandwidth` is a floor.
pub fn compulsory_bytes(p: &Primitive) -> usize {
    let vertices = p.vertex_count();
    let corners = p.indices.len();
    let per_vertex = 12 + 12 + 8 + 16;
    corners * 4 * 2 + vertices * per_vertex
}

/// The floor in ms for `p` at `bandwidth` bytes per second.
pub fn floor_ms(p: &Primitive, bandwidth: f64) -> f64 {
    compulsory_bytes(p) as f64 / bandwidth * 1e3
}
