//! Whether a mesh's triangles come in an order whose vertices the caches can follow, and
//! whether its vertex data outgrows the caches: the test that turns on prefetching in a
//! per-corner pass ([`prefetch_pays`], see [`super::cpu::prefetch_at`]), which pays where
//! each corner's vertex data misses the caches and costs instructions where it does not.

/// Triangles sampled: enough for a fraction to within a few percent, few enough to cost
/// nothing beside a pass over the mesh.
const SAMPLES: usize = 1024;

/// A triangle *jumps* when one of its vertex indices is more than this from every vertex
/// index of the triangle before it. In a mesh whose triangles follow one another over the
/// surface (a grid row by row, strips, a vertex-cache order) each triangle shares
/// vertices with the one before, or takes the next ones in the vertex order, which the
/// hardware prefetcher follows; a jump lands on vertex data that was not just read (256
/// vertices of a pass's per-vertex data are about 12 KiB).
pub(crate) const JUMP: u32 = 256;

/// Whether more than a quarter of `indices`' triangles (up to [`SAMPLES`] of them, spread
/// evenly, each against the triangle before it) jump ([`JUMP`]). ToyCar's do (76 % of
/// them: its index list is not in the order of its surface); the analytic meshes'
/// (grids, row by row) never do.
pub(crate) fn scattered(indices: &[u32]) -> bool {
    let (tris, _) = indices.as_chunks::<3>();
    if tris.len() < 2 {
        return false;
    }
    let step = (tris.len() - 1).div_ceil(SAMPLES);
    let (mut jumps, mut sampled) = (0usize, 0usize);
    for t in (1..tris.len()).step_by(step) {
        let (before, w) = (tris[t - 1], tris[t]);
        let away = |v: u32| before.iter().all(|&b| v.abs_diff(b) > JUMP);
        jumps += usize::from(w.iter().any(|&v| away(v)));
        sampled += 1;
    }
    4 * jumps > sampled
}

/// Bytes of per-vertex data a per-corner pass reads and adds to (Lengyel's: the sums of T
/// and B, a position, a UV and a tag byte, about 49 bytes; rounded down).
const VERTEX_BYTES: usize = 48;

/// The last-level cache a scattered mesh's vertex data must outgrow before prefetching
/// pays: 8 MiB, the L3 of a Zen 1 core complex (this project's bench machine), and less
/// than most desktop CPUs have. Within it, the out-of-order core hides the L3's latency:
/// on ToyCar (77 429 vertices, 3.7 MB) prefetching made Lengyel 2–6 % slower on a quiet
/// host; on a 1M-triangle torus with its triangles scrambled (500K vertices, 24 MB), 11 %
/// faster (the median of paired runs; 19 % for the best runs).
pub(crate) const CACHE_BYTES: usize = 8 << 20;

/// Whether prefetching pays in a per-corner pass over `indices` and `vertex_count`
/// vertices: the triangles are [`scattered`] and their vertices' data outgrows
/// [`CACHE_BYTES`].
pub(crate) fn prefetch_pays(indices: &[u32], vertex_count: usize) -> bool {
    vertex_count.saturating_mul(VERTEX_BYTES) > CACHE_BYTES && scattered(indices)
}

/// How many faces ahead of the one it computes a pass over a [`scattered`] mesh brings
/// the vertex data in: two chunks of lanes (the lanes' loops compute eight faces at once),
/// far enough for a miss to the memory to return before the data is read.
pub(crate) const AHEAD: usize = 2 * super::lanes::LANES;

/// Calls `prefetch(v)` for every vertex `v` of faces `first..first + count` of `indices`
/// (those that exist): a pass over a [`scattered`] mesh brings in what those faces will
/// read or add to, [`AHEAD`] faces before it computes them.
#[inline(always)]
pub(crate) fn each_vertex(
    indices: &[u32],
    first: usize,
    count: usize,
    prefetch: impl FnMut(usize),
) {
    let faces = indices.len() / 3;
    let (from, to) = (first.min(faces), first.saturating_add(count).min(faces));
    indices[3 * from..3 * to]
        .iter()
        .map(|&v| v as usize)
        .for_each(prefetch);
}

#[cfg(test)]
mod tests {
    use super::{JUMP, scattered};

    /// The vertices of the faces asked for, in order, and none past the last face.
    #[test]
    fn each_vertex_names_the_faces_that_exist() {
        let idx = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9];
        let seen = |first, count| {
            let mut v = Vec::new();
            super::each_vertex(&idx, first, count, |x| v.push(x));
            v
        };
        assert_eq!(seen(1, 1), [3, 4, 5]);
        assert_eq!(seen(1, 5), [3, 4, 5, 6, 7, 8]);
        assert_eq!(seen(3, 2), Vec::<usize>::new());
        assert_eq!(seen(usize::MAX, usize::MAX), Vec::<usize>::new());
    }

    /// Two triangles a quad, row by row, over a `w` × `h` grid of vertices.
    fn grid(w: u32, h: u32) -> Vec<u32> {
        let mut idx = Vec::new();
        for y in 0..h - 1 {
            for x in 0..w - 1 {
                let v = y * w + x;
                idx.extend([v, v + 1, v + w, v + 1, v + w + 1, v + w]);
            }
        }
        idx
    }

    /// A grid's triangles, row by row at any width, are in order; the same triangles
    /// scrambled jump; one or no triangles do not. Past the threshold (a quarter of the
    /// triangles) a mesh is scattered: 3 jumps in 12 sampled triangles are not, 4 are.
    #[test]
    fn jumping_triangles_make_a_mesh_scattered() {
        assert!(!scattered(&[]));
        assert!(!scattered(&[0, 1, 2]));
        assert!(!scattered(&grid(100, 100)));
        assert!(!scattered(&grid(20_000, 3)));
        // The large grid's triangles in a scrambled order.
        let g = grid(1025, 1025);
        let shuffled = crate::analytic::scrambled_triangles(&g);
        let mut sorted: Vec<[u32; 3]> = shuffled.as_chunks::<3>().0.to_vec();
        let mut original: Vec<[u32; 3]> = g.as_chunks::<3>().0.to_vec();
        sorted.sort_unstable();
        original.sort_unstable();
        assert_eq!(sorted, original, "the same triangles");
        assert_eq!(shuffled.len(), g.len());
        assert!(scattered(&shuffled));
        // Only past the cache: ToyCar's 77 429 vertices are within it, the scrambled
        // grid's 1 050 625 beyond it; a grid in order never pays.
        assert!(!super::prefetch_pays(&shuffled, 77_429));
        assert!(super::prefetch_pays(&shuffled, 1025 * 1025));
        assert!(!super::prefetch_pays(&g, 1025 * 1025));
        // 13 triangles, each `step` further on than the one before for the first `jumps`
        // of them, then staying put: a step of JUMP + 1 puts the last corner JUMP + 1
        // from every corner before (a jump), one of JUMP puts every corner within JUMP
        // of one (none).
        let moving = |jumps: u32, step: u32| -> Vec<u32> {
            (0..13u32)
                .flat_map(|t| [0, 1, 2].map(|k| step * t.min(jumps) + k))
                .collect()
        };
        assert!(!scattered(&moving(3, JUMP + 1)));
        assert!(scattered(&moving(4, JUMP + 1)));
        assert!(!scattered(&moving(12, JUMP)));
    }
}
