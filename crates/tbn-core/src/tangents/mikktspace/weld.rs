//! Step 1: welding corners whose position, normal and UV are bit-identical.

use glam::Vec3;

use super::{NONE, running_sum};
use crate::tangents::UvReader;
use crate::tangents::cpu::{Cpu, for_cpu};

/// Canonical bits of a float for welding: −0 and +0 weld, as `==` does in the reference.
/// Adding +0 turns −0 into +0 and leaves every other number's bits as they are (one
/// addition, not a compare and a select); a NaN comes out quiet, and vertices with a NaN
/// take part in no healthy triangle, so how they weld changes nothing.
#[inline]
pub(super) fn key_bits(x: f32) -> u32 {
    (x + 0.0).to_bits()
}

/// The vertices' attributes, keyed by their bits (see [`key_bits`]).
struct Keys<'a> {
    positions: &'a [Vec3],
    normals: &'a [Vec3],
    uvs: UvReader<'a>,
}

impl Keys<'_> {
    #[inline(always)]
    fn key(&self, v: usize) -> [u32; 8] {
        let (p, q, t) = (self.positions[v], self.normals[v], self.uvs.get(v));
        [p.x, p.y, p.z, q.x, q.y, q.z, t.x, t.y].map(key_bits)
    }

    /// A 64-bit hash of vertex `v`'s key: eight independent multiplies by odd constants,
    /// summed, then a finaliser (the words mix without a serial chain of multiplies).
    #[inline(always)]
    fn hash(&self, v: usize) -> u64 {
        const M: [u64; 8] = [
            0x9E37_79B9_7F4A_7C15,
            0xC2B2_AE3D_27D4_EB4F,
            0x1656_67B1_9E37_79F9,
            0x85EB_CA77_C2B2_AE63,
            0x27D4_EB2F_1656_67C5,
            0xFF51_AFD7_ED55_8CCD,
            0xC4CE_B9FE_1A85_EC53,
            0xD6E8_FEB8_6659_FD93,
        ];
        let mut h = 0u64;
        for (w, m) in self.key(v).iter().zip(M) {
            h = h.wrapping_add((u64::from(*w) ^ (m >> 32)).wrapping_mul(m));
        }
        h ^= h >> 31;
        h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
        h ^ (h >> 29)
    }
}

/// `out[i]` = the hash of vertex `first + i`.
#[inline(always)]
fn hashes_from(keys: &Keys<'_>, first: usize, out: &mut [u64]) {
    for (i, h) in out.iter_mut().enumerate() {
        *h = keys.hash(first + i);
    }
}

for_cpu! {
    /// [`hashes_from`] as `cpu`'s copy.
    fn hash_chunk(keys: &Keys<'_>, first: usize, out: &mut [u64]) -> () = hashes_from;
}

/// The vertices split into partitions by the top bits of their hash (a stable counting
/// sort, so each partition lists its vertices in ascending order), small enough that each
/// partition's hash table stays in cache: partition `p` is
/// `entries[start[p]..start[p + 1]]`, each entry a vertex with its hash's low half
/// (`(hash, vertex)`), so that the table is filled from the entries alone, without a
/// lookup per vertex into a table of all the hashes.
struct Partitions {
    start: Vec<u32>,
    entries: Vec<(u32, u32)>,
}

/// Vertices per partition, about (a power of two).
const PARTITION: usize = 4096;

/// Hashes and partitions the vertices, hashing as `cpu`'s copy.
fn partition(keys: &Keys<'_>, cpu: Cpu) -> Partitions {
    let n = keys.positions.len();
    let bits = (n / PARTITION).max(1).next_power_of_two().trailing_zeros();
    let parts = 1usize << bits;
    // In chunks with a plain loop each, which inlines the hash (a parallel map called it
    // once per vertex through a closure: 120 instructions a vertex).
    const CHUNK: usize = 16 * 1024;
    let hash_chunk = |(c, out): (usize, &mut [u64])| hash_chunk(cpu, keys, c * CHUNK, out);
    let mut full = vec![0u64; n];
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        full.par_chunks_mut(CHUNK).enumerate().for_each(hash_chunk);
    }
    #[cfg(not(feature = "parallel"))]
    full.chunks_mut(CHUNK).enumerate().for_each(hash_chunk);
    let part_of = |h: u64| {
        if bits == 0 {
            0
        } else {
            (h >> (64 - bits)) as usize
        }
    };
    let mut start = vec![0u32; parts + 2];
    for &h in &full {
        start[part_of(h) + 2] += 1;
    }
    running_sum(&mut start[2..]);
    let mut entries = vec![(0u32, 0u32); n];
    for (v, &h) in full.iter().enumerate() {
        let at = &mut start[part_of(h) + 1];
        entries[*at as usize] = (h as u32, v as u32);
        *at += 1;
    }
    start.pop();
    Partitions { start, entries }
}

/// Welds partition `entries` (ascending by vertex, all with the same top hash bits, each
/// with its hash's low half): `rep(i, r)` gets, for its `i`-th vertex, the lowest vertex
/// with the same key (itself when it is the first); stops, returning false, when `rep`
/// does. The table keeps each vertex with its hash, so a probe compares hashes without
/// looking one up, and keys only where the hashes are equal.
#[inline(always)]
fn weld_partition(
    keys: &Keys<'_>,
    entries: &[(u32, u32)],
    table: &mut Vec<(u32, u32)>,
    mut rep: impl FnMut(usize, u32) -> bool,
) -> bool {
    let capacity = (2 * entries.len()).next_power_of_two().max(16);
    let mask = capacity - 1;
    table.clear();
    table.resize(capacity, (0, NONE));
    for (i, &(h, v)) in entries.iter().enumerate() {
        let mut slot = h as usize & mask;
        let found = loop {
            let (eh, e) = table[slot];
            if e == NONE {
                table[slot] = (h, v);
                break v;
            }
            if eh == h && keys.key(e as usize) == keys.key(v as usize) {
                break e;
            }
            slot = (slot + 1) & mask;
        };
        if !rep(i, found) {
            return false;
        }
    }
    true
}

/// Whether `run(table, vertices)` holds for every partition (run in parallel, each thread
/// with its own table).
fn all_partitions(
    parts: &Partitions,
    run: impl Fn(&mut Vec<(u32, u32)>, &[(u32, u32)]) -> bool + Sync + Send,
) -> bool {
    let range = |p: usize| &parts.entries[parts.start[p] as usize..parts.start[p + 1] as usize];
    let count = parts.start.len() - 1;
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        (0..count)
            .into_par_iter()
            .map_init(Vec::new, |table, p| run(table, range(p)))
            .all(|ok| ok)
    }
    #[cfg(not(feature = "parallel"))]
    {
        let mut table = Vec::new();
        (0..count).all(|p| run(&mut table, range(p)))
    }
}

/// Welds vertices with bit-identical (position, normal, uv); returns for every vertex the
/// lowest vertex index with the same data.
pub(super) fn weld(positions: &[Vec3], normals: &[Vec3], uvs: UvReader<'_>) -> Vec<u32> {
    let keys = Keys {
        positions,
        normals,
        uvs,
    };
    let parts = partition(&keys, Cpu::detected());
    // Equal keys have equal hashes, so each class lies in one partition.
    let mut welded = vec![NONE; positions.len()];
    let mut table = Vec::new();
    for p in 0..parts.start.len() - 1 {
        let entries = &parts.entries[parts.start[p] as usize..parts.start[p + 1] as usize];
        weld_partition(&keys, entries, &mut table, |i, r| {
            welded[entries[i].1 as usize] = r;
            true
        });
    }
    welded
}

/// Whether no two vertices weld, i.e. [`weld`] would return every vertex itself (each
/// partition stops at its first vertex that welds with an earlier one), computed as
/// `cpu`'s copy.
pub(super) fn all_distinct(
    positions: &[Vec3],
    normals: &[Vec3],
    uvs: UvReader<'_>,
    cpu: Cpu,
) -> bool {
    let keys = Keys {
        positions,
        normals,
        uvs,
    };
    let parts = partition(&keys, cpu);
    all_partitions(&parts, |table, entries| {
        partition_distinct(cpu, &keys, entries, table)
    })
}

/// Whether no two of partition `entries` weld (see [`weld_partition`]).
#[inline(always)]
fn distinct_in(keys: &Keys<'_>, entries: &[(u32, u32)], table: &mut Vec<(u32, u32)>) -> bool {
    weld_partition(keys, entries, table, |i, r| r == entries[i].1)
}

for_cpu! {
    /// [`distinct_in`] as `cpu`'s copy.
    fn partition_distinct(
        keys: &Keys<'_>,
        entries: &[(u32, u32)],
        table: &mut Vec<(u32, u32)>,
    ) -> bool = distinct_in;
}

#[cfg(test)]
mod tests {
    use glam::Vec2;

    use super::*;

    /// Vertices weld exactly when all eight components are equal, −0 with +0; the lowest
    /// index names each class.
    #[test]
    fn welds_bit_identical_vertices_to_the_lowest_index() {
        let p = [
            Vec3::new(0.0, 1.0, 2.0),
            Vec3::new(-0.0, 1.0, 2.0),
            Vec3::new(0.0, 1.0, 2.0),
            Vec3::new(0.0, 1.0, 2.0),
            Vec3::new(0.0, 1.0, 2.0),
        ];
        let n = [Vec3::Z, Vec3::Z, Vec3::Z, Vec3::Y, Vec3::Z];
        let uv = [
            Vec2::ZERO,
            Vec2::ZERO,
            Vec2::new(0.0, 1e-45),
            Vec2::ZERO,
            Vec2::new(-0.0, 0.0),
        ];
        assert_eq!(weld(&p, &n, UvReader::v_up(&uv)), [0, 0, 2, 3, 0]);
        assert!(!all_distinct(&p, &n, UvReader::v_up(&uv), Cpu::detected()));
        assert!(all_distinct(
            &p[2..4],
            &n[2..4],
            UvReader::v_up(&uv[2..4]),
            Cpu::detected()
        ));
    }

    /// Across many partitions, [`weld`] names each vertex's first equal vertex, as a plain
    /// map of keys does, and [`all_distinct`] says whether any welds.
    #[test]
    fn weld_equals_a_map_of_keys() {
        let mut next = crate::tangents::lanes::testing::xorshift(0x2545_f491_4f6c_dd1d);
        for (n, dup_every) in [(20_000usize, 7u64), (9_000, 0), (50, 3)] {
            let (mut p, mut q, mut t): (Vec<Vec3>, Vec<Vec3>, Vec<Vec2>) = Default::default();
            for v in 0..n {
                let r = next();
                if dup_every > 0 && v > 0 && r.is_multiple_of(dup_every) {
                    let e = (next() % v as u64) as usize;
                    // A −0 in place of +0 still welds.
                    let flip = |x: f32| if x == 0.0 { -x } else { x };
                    p.push(p[e].map(flip));
                    q.push(q[e]);
                    t.push(t[e]);
                    continue;
                }
                let f = |r: u64| ((r >> 40) % 5) as f32 * 0.5;
                p.push(Vec3::new(f(r), f(next()), f(next())));
                q.push(Vec3::new(f(next()), 0.0, 1.0));
                t.push(Vec2::new(f(next()), f(next())));
            }
            let mut first = std::collections::HashMap::new();
            let expected: Vec<u32> = (0..n)
                .map(|v| {
                    let key = [
                        p[v].x, p[v].y, p[v].z, q[v].x, q[v].y, q[v].z, t[v].x, t[v].y,
                    ]
                    .map(key_bits);
                    *first.entry(key).or_insert(v as u32)
                })
                .collect();
            assert_eq!(weld(&p, &q, UvReader::v_up(&t)), expected, "{n} vertices");
            let distinct = expected.iter().enumerate().all(|(v, &e)| e == v as u32);
            // Both copies of the test (the AVX2 one where the CPU has it).
            for cpu in [Cpu::detected(), Cpu::baseline()] {
                assert_eq!(
                    all_distinct(&p, &q, UvReader::v_up(&t), cpu),
                    distinct,
                    "{n} vertices, {cpu:?}"
                );
            }
        }
    }
}
