//! The direct path: steps 2–6 for a *clean* mesh, with no per-triangle table and no
//! per-corner table but the vertex buckets, writing each vertex's frame straight into the
//! result.
//!
//! A mesh is clean when every attribute is finite and no two vertices weld (so a welded
//! vertex is its own vertex). Then the groups of a fan without group-with-any triangles
//! do not depend on any other fan, so each such fan is solved alone ([`groups::fan`]),
//! with its triangles' step-2 data computed once per block where they lie close together,
//! and where they are read otherwise ([`Tris::Window`]). A fan whose corners all get the
//! same frame (almost every fan) writes it to its vertex. The fans that hold a
//! group-with-any triangle, which the reference's triangle order ties together, are left
//! for after the parallel pass and solved in that order ([`group_with_any`]). The corners
//! of the fans whose frames differ are placed afterwards, in corner order, by the same
//! [`Splitter`] the general path uses, with the corners of degenerate triangles (step 6:
//! see [`borrow`]). The result is the general path's bit for bit (its tests check it); a
//! mesh that is not clean returns `None`, and the general path runs.
//!
//! Memory, beyond the result: the vertex buckets (4 bytes a corner and a vertex), each
//! thread's window of triangle data (a block's triangles, 28 bytes each), before them
//! the weld's hashes, partition order and per-partition tables (about 16 bytes a vertex),
//! and after them what [`group_with_any`] needs for its fans (about 29 bytes a corner of
//! theirs while it floods, 20 for their frames after).

use glam::{Vec3, Vec4};

use super::super::assemble::{Fallback, Splitter, cleaned_or_fallback, finish};
use super::super::cpu::{Cpu, for_cpu};
use super::super::index_hash::IndexMap;
use super::super::radix_sort;
use super::super::{Prepared, TangentFrames, TangentMethod, TangentReport, UvReader, basis};
use super::evaluate::{
    Geometry, LANES, Sink, TriangleLanes, Tris, acos_l, corner_cos, edge_units_l, st_terms,
    within_60_l,
};
use super::group_with_any;
use super::groups::{self, FanScratch, GroupWithAny};
use super::weld;
use super::{NONE, Triangle, edge_ends, normalize_or_keep, project, running_sum};

/// Vertices per block of the fan pass, at most: on one thread, every block (see
/// [`block_len`]).
const BLOCK: usize = 4096;

/// Vertices per block of the fan pass, at least, where [`block_len`] makes them smaller:
/// on the 200K-triangle torus, blocks of 1024 vertices ran 4 % more instructions than
/// blocks of 4096 (triangles on a block's edge are computed by both blocks' windows).
const MIN_BLOCK: usize = 1024;

/// Blocks per thread that [`block_len`] aims at.
const BLOCKS_PER_THREAD: usize = 32;

/// The vertices per block of the fan pass over `vertex_count` vertices on `threads`
/// threads: [`BLOCK`] on one; on more, smaller where the mesh would make fewer than
/// [`BLOCKS_PER_THREAD`] blocks a thread (down to [`MIN_BLOCK`]), so that the threads
/// finish nearly together. The threads take the blocks one at a time, and the last
/// blocks decide when the pass ends: on ToyCar (19 blocks of 4096 vertices on 2
/// threads), the thread that finished first waited 0.46 to 0.94 ms of a 7.5 to 10 ms
/// pass, against 0.18 to 0.22 ms with blocks of 1024. No bit depends on it.
fn block_len(vertex_count: usize, threads: usize) -> usize {
    if threads <= 1 {
        return BLOCK;
    }
    (vertex_count / (BLOCKS_PER_THREAD * threads)).clamp(MIN_BLOCK, BLOCK)
}

/// What a block of fans leaves for the serial end: the corners of its vertices whose
/// corners disagree, with their cleaned frames and whether each fell back, its fallback
/// count, and the vertices whose fans hold a group-with-any triangle (left unsolved).
#[derive(Default)]
struct BlockOut {
    disagreeing: Vec<(u32, Vec4, bool)>,
    fallback_corners: usize,
    /// The vertices whose one frame fell back (ascending within a block).
    fallen_back: Vec<u32>,
    /// The vertices whose fans hold a group-with-any triangle (ascending).
    dirty: Vec<u32>,
}

impl BlockOut {
    /// Vertex `v`'s one frame (normal `n`) for its `k` corners, `None` for no frame:
    /// cleaned once, counted per corner.
    #[inline(always)]
    fn own(&mut self, v: usize, k: usize, frame: Option<Vec4>, n: Vec3) -> Vec4 {
        let (f, fell_back) = cleaned_or_fallback(frame, n, Fallback::MikkTSpace);
        if fell_back {
            self.fallback_corners += k;
            self.fallen_back.push(v as u32);
        }
        f
    }

    /// Places the frames of vertex `v`'s fan (normal `n`): `frames` (`None`: no frame) are
    /// those of its corners `slots`. Where all are the same bits, that one frame is
    /// returned (cleaned once, counted per corner) for the vertex; otherwise each corner's
    /// cleaned frame is kept for the serial end, and `None` returned.
    fn fan(
        &mut self,
        v: usize,
        n: Vec3,
        slots: &[u32],
        frames: impl Iterator<Item = Option<Vec4>> + Clone,
    ) -> Option<Vec4> {
        let bits = |f: Option<Vec4>| f.map(|f| f.to_array().map(f32::to_bits));
        let mut all = frames.clone();
        let first = all.next().flatten();
        if all.all(|f| bits(f) == bits(first)) {
            return Some(self.own(v, slots.len(), first, n));
        }
        for (&slot, frame) in slots.iter().zip(frames) {
            let (frame, fell_back) = cleaned_or_fallback(frame, n, Fallback::MikkTSpace);
            self.fallback_corners += usize::from(fell_back);
            self.disagreeing.push((slot, frame, fell_back));
        }
        None
    }

    /// Readies the disagreeing corners for the serial end's merge: in corner order (a
    /// comparison sort of these 24-byte entries took a fifth of the degenerate torus's
    /// time), and at their length (they are kept until the end; pushing left up to twice
    /// that).
    fn finish(&mut self) {
        radix_sort::sort_by_key(&mut self.disagreeing, |&(c, ..)| c);
        self.disagreeing.shrink_to_fit();
    }
}

/// Runs the method on a clean mesh (see the module documentation); `None` otherwise. The
/// weld's test, the buckets and the fan pass run as `cpu`'s copy (the same bits on every
/// copy).
pub(super) fn generate(input: &Prepared<'_>, small_fan: usize, cpu: Cpu) -> Option<TangentFrames> {
    let positions = &*input.positions;
    let normals = input.normals;
    let uvs = input.uv_reader();
    let indices = input.indices;
    if !input.all_finite {
        return None;
    }
    let (tri_w, rest) = indices.as_chunks::<3>();
    debug_assert!(rest.is_empty());
    let vertex_count = positions.len();
    // The weld's test and the buckets read the mesh alone: with two threads or more, the
    // serial buckets run beside the weld's parallel test instead of after it (and are
    // dropped where the mesh is not clean); on one thread the test runs first, so that an
    // unclean mesh costs no buckets.
    let distinct = || weld::all_distinct(positions, normals, uvs, cpu);
    let bucketed = || buckets_for_cpu(cpu, tri_w, positions, vertex_count);
    #[cfg(feature = "parallel")]
    let (start, mut corner_of, degenerate) = if rayon::current_num_threads() > 1 {
        match rayon::join(distinct, bucketed) {
            (true, b) => b,
            (false, _) => return None,
        }
    } else if distinct() {
        bucketed()
    } else {
        return None;
    };
    #[cfg(not(feature = "parallel"))]
    let (start, mut corner_of, degenerate) = if distinct() {
        bucketed()
    } else {
        return None;
    };
    let geometry = Geometry {
        tris: Tris::Window {
            first: 0,
            tris: &[],
            uvs,
        },
        tri_w,
        positions,
        normals,
    };
    // A NaN marks a vertex whose frame the fan pass did not write: no corner names it, or
    // its corners disagree (they are placed below).
    let mut tangents = vec![Vec4::NAN; vertex_count];
    #[cfg(feature = "parallel")]
    let block = block_len(vertex_count, rayon::current_num_threads());
    #[cfg(not(feature = "parallel"))]
    let block = block_len(vertex_count, 1);
    let mut blocks: Vec<(usize, &mut [Vec4], &mut [u32])> = Vec::new();
    let mut slots_rest = corner_of.as_mut_slice();
    for (b, out) in tangents.chunks_mut(block).enumerate() {
        let v0 = b * block;
        let len = (start[v0 + out.len()] - start[v0]) as usize;
        let (slots, rest) = std::mem::take(&mut slots_rest).split_at_mut(len);
        blocks.push((v0, out, slots));
        slots_rest = rest;
    }
    let run = |scratch: &mut Scratch, (v0, out, slots): &mut (usize, &mut [Vec4], &mut [u32])| {
        block_for_cpu(
            cpu, *v0, out, slots, &start, &geometry, uvs, scratch, small_fan,
        )
    };
    #[cfg(feature = "parallel")]
    let mut outs: Vec<BlockOut> = {
        use rayon::prelude::*;
        use std::sync::{Mutex, PoisonError};
        // One job per block, so that a thread that runs out of blocks takes the next one
        // left, whichever thread's share it was in. Left to split as it likes, rayon cut
        // ToyCar's 19 blocks into shares of about five that were never split again: in
        // the bench's rounds, where one core of the VM often ran slower than the other,
        // one thread then sat idle for up to 3.7 ms of a 10 ms fan pass (and the blocks
        // are smaller where they would be few: `block_len`). One scratch per
        // thread (`map_init` would make one per job, that is per block), each locked only
        // by its own thread.
        let threads = rayon::current_num_threads().max(1);
        let scratch: Vec<Mutex<Scratch>> = (0..threads).map(|_| Mutex::default()).collect();
        blocks
            .par_iter_mut()
            .with_max_len(1)
            .map(|b| {
                let own = rayon::current_thread_index().unwrap_or(0) % threads;
                let mut s = scratch[own].lock().unwrap_or_else(PoisonError::into_inner);
                run(&mut s, b)
            })
            .collect()
    };
    #[cfg(not(feature = "parallel"))]
    let mut outs: Vec<BlockOut> = {
        let mut scratch = Scratch::default();
        blocks.iter_mut().map(|b| run(&mut scratch, b)).collect()
    };
    drop(blocks);
    // The fans that hold a group-with-any triangle (in vertex order), solved in the
    // reference's order.
    let dirty: Vec<u32> = outs.iter().flat_map(|o| o.dirty.iter().copied()).collect();
    let mut report = TangentReport::default();
    if !dirty.is_empty() {
        let any = group_with_any::solve(&dirty, &start, &corner_of, &geometry);
        let mut out = BlockOut::default();
        for i in 0..dirty.len() {
            let (v, slots, frames) = any.fan(i);
            let v = v as usize;
            if let Some(frame) = out.fan(v, normals[v], slots, frames) {
                tangents[v] = frame;
            }
        }
        report.zero_uv_area_triangles = any.triangles;
        out.finish();
        outs.push(out);
    }
    drop(corner_of);
    drop(start);
    report.fallback_corners = outs.iter().map(|o| o.fallback_corners).sum();
    let mut fallen_back: Vec<u32> = outs
        .iter()
        .flat_map(|o| o.fallen_back.iter().copied())
        .collect();
    if !dirty.is_empty() {
        fallen_back.sort_unstable();
    }
    // Each list is sorted by corner (`BlockOut::finish`), and the lists are merged as
    // they are read, not concatenated.
    let mut lists: Vec<Vec<(u32, Vec4, bool)>> = outs.into_iter().map(|o| o.disagreeing).collect();
    if !degenerate.is_empty() {
        let (borrowed, fallbacks) =
            borrow(input, &degenerate, &tangents, merged(&lists), &fallen_back);
        report.fallback_corners += fallbacks;
        // Ascending too, and no corner is in two lists (the degenerate triangles' corners
        // have no bucket).
        lists.push(borrowed);
    }
    report.degenerate_triangles = degenerate;
    let mut split = Splitter::default();
    for (c, frame, _) in merged(&lists) {
        split.place(&mut tangents, c as usize, indices[c as usize], frame);
    }
    for (v, t) in tangents.iter_mut().enumerate() {
        if t.x.is_nan() {
            report.unreferenced_vertices += 1;
            *t = basis::frame_from_normal(normals[v]);
        }
    }
    Some(finish(
        TangentMethod::MikkTSpace,
        input,
        tangents,
        split,
        report,
    ))
}

/// The entries of `lists`, each ascending by corner (and no corner in two), in corner
/// order: a k-way merge through a heap of the lists' next corners.
fn merged(lists: &[Vec<(u32, Vec4, bool)>]) -> impl Iterator<Item = (u32, Vec4, bool)> + '_ {
    use std::cmp::Reverse;
    use std::collections::binary_heap::{BinaryHeap, PeekMut};
    let mut at = vec![0usize; lists.len()];
    let mut heap: BinaryHeap<Reverse<(u32, usize)>> = (lists.iter().enumerate())
        .filter_map(|(i, list)| list.first().map(|e| Reverse((e.0, i))))
        .collect();
    std::iter::from_fn(move || {
        let mut top = heap.peek_mut()?;
        let Reverse((_, i)) = *top;
        let entry = lists[i][at[i]];
        at[i] += 1;
        match lists[i].get(at[i]) {
            // Replaced in place: one sift down instead of a pop and a push.
            Some(next) => *top = Reverse((next.0, i)),
            None => {
                PeekMut::pop(top);
            }
        }
        Some(entry)
    })
}

/// Step 6 for the corners of the degenerate triangles (ascending): each takes the frame
/// of the first healthy corner at its vertex (the lowest corner of its vertex's fan),
/// counted as a fallback where that one fell back, or the fallback where its vertex has
/// no healthy corner. `disagreeing` are the healthy corners whose vertex has no single
/// frame in `tangents`, ascending. Returns the degenerate corners whose vertex has no
/// single frame in `tangents` (to be placed, ascending), and the fallback count.
fn borrow(
    input: &Prepared<'_>,
    degenerate: &[u32],
    tangents: &[Vec4],
    disagreeing: impl Iterator<Item = (u32, Vec4, bool)>,
    fallen_back: &[u32],
) -> (Vec<(u32, Vec4, bool)>, usize) {
    // Per vertex whose corners disagree, its first corner's (cleaned) frame and whether
    // it fell back; `disagreeing` ascends, so the first entry of a vertex is its lowest.
    let mut first: IndexMap<(Vec4, bool)> = IndexMap::default();
    for (c, frame, fell_back) in disagreeing {
        first
            .entry(input.indices[c as usize])
            .or_insert((frame, fell_back));
    }
    let mut placed = Vec::new();
    let mut fallbacks = 0;
    for &t in degenerate {
        for c in 3 * t..3 * t + 3 {
            let v = input.indices[c as usize];
            if let Some(&(frame, fell_back)) = first.get(&v) {
                fallbacks += usize::from(fell_back);
                placed.push((c, frame, fell_back));
            } else if !tangents[v as usize].x.is_nan() {
                fallbacks += usize::from(fallen_back.binary_search(&v).is_ok());
            } else {
                fallbacks += 1;
                let n = input.normals[v as usize];
                placed.push((c, Fallback::MikkTSpace.frame(n, None), true));
            }
        }
    }
    (placed, fallbacks)
}

/// The healthy triangles' corners bucketed by vertex, in ascending order within each
/// bucket (a counting sort): bucket `v` is `corner_of[start[v]..start[v + 1]]`; and the
/// degenerate triangles (two equal positions), ascending.
#[inline(always)]
fn buckets(
    tri_w: &[[u32; 3]],
    positions: &[glam::Vec3],
    vertex_count: usize,
) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    // Counted two places up, so that filling moves each bucket's start one place down
    // onto its own entry: no second array of fill positions.
    let mut start = vec![0u32; vertex_count + 2];
    let mut degenerate = Vec::new();
    for (t, w) in tri_w.iter().enumerate() {
        let [a, b, c] = w.map(|v| positions[v as usize]);
        if a == b || b == c || c == a {
            degenerate.push(t as u32);
            continue;
        }
        for &v in w {
            start[v as usize + 2] += 1;
        }
    }
    running_sum(&mut start[2..]);
    let mut corner_of = vec![0u32; 3 * (tri_w.len() - degenerate.len())];
    // The healthy triangles between one degenerate triangle and the next, each stretch
    // in one loop with no test per triangle.
    let mut from = 0;
    for end in degenerate.iter().map(|&t| t as usize).chain([tri_w.len()]) {
        for (t, w) in tri_w[from..end].iter().enumerate() {
            let c = 3 * (from + t) as u32;
            for (k, &v) in w.iter().enumerate() {
                let at = &mut start[v as usize + 1];
                corner_of[*at as usize] = c + k as u32;
                *at += 1;
            }
        }
        from = end + 1;
    }
    start.pop();
    (start, corner_of, degenerate)
}

for_cpu! {
    /// [`buckets`] as `cpu`'s copy.
    fn buckets_for_cpu(
        tri_w: &[[u32; 3]],
        positions: &[glam::Vec3],
        vertex_count: usize,
    ) -> (Vec<u32>, Vec<u32>, Vec<u32>) = buckets;
}

/// Reusable buffers of [`block`].
#[derive(Default)]
struct Scratch {
    fan: FanScratch,
    frames: Vec<Vec4>,
    window: Vec<Triangle>,
}

for_cpu! {
    /// [`block`] as `cpu`'s copy.
    fn block_for_cpu(
        v0: usize,
        out: &mut [Vec4],
        slots: &mut [u32],
        start: &[u32],
        geometry: &Geometry<'_>,
        uvs: UvReader<'_>,
        s: &mut Scratch,
        small_fan: usize,
    ) -> BlockOut = block;
}

/// The fans of vertices `v0..v0 + out.len()`: `slots` are their buckets (from `start`,
/// offset by the block's first), `out` their frames; `geometry`'s triangles are computed
/// from `uvs` (the same reader as `geometry`'s). A fan that holds a group-with-any
/// triangle is left unsolved, and listed. Inlined, so that [`block_for_cpu`] compiles it
/// (with [`fans`] and [`simple_fan`]) for the CPU.
// The block's parts, each read where it is needed.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn block(
    v0: usize,
    out: &mut [Vec4],
    slots: &mut [u32],
    start: &[u32],
    geometry: &Geometry<'_>,
    uvs: UvReader<'_>,
    s: &mut Scratch,
    small_fan: usize,
) -> BlockOut {
    let mut result = BlockOut::default();
    // The triangles the block reads, computed once each where they lie close together
    // (they do in meshes with any locality: a triangle's three corners are mostly in one
    // block), not once per corner.
    let (lo, hi) = slots
        .iter()
        .fold((u32::MAX, 0), |(lo, hi), &c| (lo.min(c / 3), hi.max(c / 3)));
    s.window.clear();
    if lo <= hi && ((hi - lo) as usize) < slots.len() {
        // Reserved at once: growing chunk by chunk would leave up to twice the room.
        s.window.reserve_exact((hi - lo + 1) as usize);
        let mut gs = [0u32; LANES];
        for first in (lo..=hi).step_by(LANES) {
            let len = (hi - first + 1).min(LANES as u32) as usize;
            for (l, g) in gs[..len].iter_mut().enumerate() {
                *g = first + l as u32;
            }
            let tris = geometry.computed_lanes(&gs[..len]);
            s.window.extend((0..len).map(|l| tris.get(l)));
        }
    }
    let geometry = &Geometry {
        tris: Tris::Window {
            first: lo as usize,
            tris: &s.window,
            uvs,
        },
        ..*geometry
    };
    // A fan that holds a group-with-any triangle stops the loop, which goes on after it.
    let mut from = 0;
    let (fan, frames) = (&mut s.fan, &mut s.frames);
    while let Err(i) = fans(
        from,
        v0,
        out,
        slots,
        start,
        geometry,
        fan,
        frames,
        small_fan,
        &mut result,
    ) {
        result.dirty.push((v0 + i) as u32);
        from = i + 1;
    }
    result.finish();
    result
}

/// The fans of [`block`] from its `from`th vertex on, until one holds a group-with-any
/// triangle: `Err` with its index in the block. (Leaving the loop there, rather than
/// going on inside it, keeps the common case's code as fast as it was: 4 % fewer
/// instructions on the torus than a loop that carries on.)
// The block's parts, each read where it is needed.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn fans(
    from: usize,
    v0: usize,
    out: &mut [Vec4],
    slots: &mut [u32],
    start: &[u32],
    geometry: &Geometry<'_>,
    fan: &mut FanScratch,
    frames: &mut Vec<Vec4>,
    small_fan: usize,
    result: &mut BlockOut,
) -> Result<(), usize> {
    let base = start[v0] as usize;
    for (i, own) in out.iter_mut().enumerate().skip(from) {
        let v = v0 + i;
        let range = start[v] as usize - base..start[v + 1] as usize - base;
        let members = &mut slots[range];
        let k = members.len();
        if k == 0 {
            continue;
        }
        let n = geometry.normals[v];
        match simple_fan(v, members, geometry, frames).map_err(|_| i)? {
            Some(Simple::One(frame)) => {
                *own = result.own(v, k, Some(frame), n);
                continue;
            }
            // Each corner's frame is in `frames`, as `groups::fan` leaves them.
            Some(Simple::PerMember) => {}
            None => {
                frames.clear();
                frames.resize(k, Vec4::ZERO);
                let sink = Sink::PerMember(frames);
                groups::fan(v as u32, members, sink, geometry, fan, small_fan).map_err(|_| i)?;
            }
        }
        if let Some(frame) = result.fan(v, n, members, frames.iter().map(|&f| Some(f))) {
            *own = frame;
        }
    }
    Ok(())
}

/// [`simple_fan`] takes fans of at most this many corners (one chunk of lanes).
const SIMPLE: usize = LANES;

/// The common fan in one pass: at most [`SIMPLE`] corners (`slots`, ascending) around
/// vertex `v`, all of one orientation, whose edges at `v` are manifold (each other end
/// point at most once as an outgoing and once as an incoming edge, so the reference's
/// greedy pairing is the only one) and connect them all, and whose projected derivatives
/// all lie within 60° of the first's. Then the fan is one group of one subgroup, and its
/// frame is [`groups::fan`]'s for every corner, by the same operations in the same order:
/// its triangles' step-2 data (all at once in lanes where the block does not keep them,
/// [`Geometry::computed_lanes`]), each edge's unit vector (as `edge_units` computes it),
/// each corner's angle ([`super::evaluate::corner_angle`]'s operations, the arc cosines in lanes), the
/// projected derivatives ([`st_terms`]) and their angle-weighted sum in ascending corner
/// order. A fan whose edges connect its members in several open chains instead of one,
/// but that meets the other conditions (each chain's derivatives within 60° of its lowest
/// member's), is solved chain by chain ([`Chains`]): each corner's frame in `frames`,
/// [`Simple::PerMember`]. `Ok(None)` for any other fan; an error where a triangle is
/// group-with-any.
///
/// One copy per fan size ([`simple_fan_of`]), so that none of its loops runs a number of
/// times known only at run time: in meshes whose fans vary in size from one vertex to the
/// next, each such loop's exit was a mispredicted branch.
#[inline(always)]
fn simple_fan(
    v: usize,
    slots: &[u32],
    geo: &Geometry<'_>,
    frames: &mut Vec<Vec4>,
) -> Result<Option<Simple>, GroupWithAny> {
    const _: () = assert!(SIMPLE == 8, "one arm per fan size up to SIMPLE");
    match slots.len() {
        1 => simple_fan_of::<1>(v, slots, geo, frames),
        2 => simple_fan_of::<2>(v, slots, geo, frames),
        3 => simple_fan_of::<3>(v, slots, geo, frames),
        4 => simple_fan_of::<4>(v, slots, geo, frames),
        5 => simple_fan_of::<5>(v, slots, geo, frames),
        6 => simple_fan_of::<6>(v, slots, geo, frames),
        7 => simple_fan_of::<7>(v, slots, geo, frames),
        8 => simple_fan_of::<8>(v, slots, geo, frames),
        _ => Ok(None),
    }
}

/// What [`simple_fan`] solved: one frame for every corner, or each corner's frame in
/// `frames` (in the order of the fan's slots) where the fan is several groups.
enum Simple {
    One(Vec4),
    PerMember,
}

/// [`simple_fan`] for a fan of exactly `K` corners (`K` ≤ [`SIMPLE`]): the same steps, each
/// loop over the members run `K` times, and the tests that depend on the fan's shape
/// (which member pairs with which, whether the fan is closed) computed as selects and
/// bit masks instead of branches.
#[inline(always)]
fn simple_fan_of<const K: usize>(
    v: usize,
    slots: &[u32],
    geo: &Geometry<'_>,
    frames: &mut Vec<Vec4>,
) -> Result<Option<Simple>, GroupWithAny> {
    let Ok(slots) = <&[u32; K]>::try_from(slots) else {
        return Ok(None);
    };
    let mut out_x = [0u32; K];
    let mut in_x = [0u32; K];
    let mut gs = [0u32; K];
    for (m, &slot) in slots.iter().enumerate() {
        let g = slot / 3;
        (out_x[m], in_x[m]) = edge_ends(geo.tri_w[g as usize], (slot - 3 * g) as usize);
        gs[m] = g;
    }
    // A block that keeps a window keeps every triangle its fans name (`block`), so they
    // are all looked up (`triangle` would compute one it lacked, with the same bits);
    // where it keeps none (meshes without locality), they are computed, all members at
    // once in lanes (the bits of each one's `triangle`). Then the first member that is
    // group-with-any or of another orientation than the first decides.
    let tris = if geo.keeps_any() {
        let mut tris = TriangleLanes::default();
        for (m, &g) in gs.iter().enumerate() {
            tris.set(m, geo.triangle(g as usize));
        }
        tris
    } else {
        geo.computed_lanes(&gs)
    };
    let orientation = tris.orientation_preserving[0];
    let (mut any, mut other) = (0u32, 0u32);
    for m in 0..K {
        any |= (tris.group_with_any[m] as u32) << m;
        other |= ((tris.orientation_preserving[m] != orientation) as u32) << m;
    }
    let decides = any | other;
    if decides != 0 {
        return if any & (1 << decides.trailing_zeros()) != 0 {
            Err(GroupWithAny)
        } else {
            Ok(None)
        };
    }
    let st = &tris.st;
    // pred[m]: the member whose outgoing edge is m's incoming edge (NONE: a boundary).
    // Every pair is tested (its results kept by selects), and a repeated end point
    // declines the fan after the loop: the same pred as stopping at the first.
    let mut pred = [NONE; K];
    let mut repeated = false;
    for a in 0..K {
        for b in a + 1..K {
            repeated |= (out_x[a] == out_x[b]) | (in_x[a] == in_x[b]);
            pred[a] = if out_x[b] == in_x[a] {
                b as u32
            } else {
                pred[a]
            };
            pred[b] = if out_x[a] == in_x[b] {
                a as u32
            } else {
                pred[b]
            };
        }
    }
    if repeated {
        return Ok(None);
    }
    let live = (1u32 << K) - 1;
    let (mut has_pred, mut is_pred) = (0u32, 0u32);
    for (m, &p) in pred.iter().enumerate() {
        let some = p != NONE;
        has_pred |= (some as u32) << m;
        is_pred |= (some as u32) << (p & 31);
    }
    // pred is one-to-one, so the members form chains and cycles. Connected: one cycle
    // through every member (closed), or one chain, whose first member has no pred and
    // whose last is nobody's pred (open); walking pred back from the last member (or
    // around from member 0) reaches all K, in K − 1 steps at most (the walk stays put
    // at a chain's first member, and where it would come round again).
    // (A second chain leaves the walk short: no separate test for a second start.)
    let starts = live & !has_pred;
    let closed = starts == 0;
    let first = if closed {
        0
    } else {
        starts.trailing_zeros() as usize
    };
    let from = if closed {
        0
    } else {
        (live & !is_pred).trailing_zeros() as usize
    };
    let (mut at, mut reached) = (from, 1u32 << from);
    for _ in 1..K {
        let p = pred[at];
        at = if p == NONE || p as usize == from {
            at
        } else {
            p as usize
        };
        reached |= 1 << at;
    }
    if reached != live {
        // Not one chain or cycle: several open chains (a fan that boundaries or left-out
        // degenerate triangles cut in pieces) are solved as groups, anything else (two
        // cycles, a cycle beside a chain) declined.
        if closed {
            return Ok(None);
        }
        let chains = Chains::<K> {
            pred: &pred,
            out_x: &out_x,
            in_x: &in_x,
        };
        return Ok(chains
            .solve(v, &tris.st, orientation, geo, frames)
            .map(|()| Simple::PerMember));
    }
    // Each edge once: every member's outgoing edge, and the first member's incoming edge
    // (used only when the fan is open; computed either way, rather than branched on).
    let mut xs = [0u32; SIMPLE + 1];
    xs[..K].copy_from_slice(&out_x);
    xs[K] = in_x[first];
    let (n, p1) = (geo.normals[v], geo.positions[v]);
    // The unit edges in lanes, as `edge_units` computes them (the same bits): up to
    // LANES of them at once, and the ninth of a fan of eight alone.
    let lanes = edge_units_l(n, p1, &xs[..(K + 1).min(LANES)], geo.positions);
    let ninth = if K < LANES {
        Vec3::ZERO
    } else {
        normalize_or_keep(project(geo.positions[xs[LANES] as usize] - p1, n))
    };
    let unit = |j: usize| {
        if j < LANES {
            Vec3::new(lanes[0][j], lanes[1][j], lanes[2][j])
        } else {
            ninth
        }
    };
    let st = st_terms(n, &st.v[0], &st.v[1]);
    let (fs, ft) = (st.get(0, 0), st.get(1, 0));
    // Each member's cosine; then, where every member passes the test, all the corner
    // angles at once in lanes (`corner_angle`'s operations).
    let mut cos = [0.0f32; LANES];
    for m in 0..K {
        let incoming = if pred[m] == NONE { K } else { pred[m] as usize };
        cos[m] = corner_cos(unit(m), unit(incoming));
    }
    // Every member but the first against the first, all at once.
    let others = live & !1;
    if within_60_l(&st.v[0], &st.v[1], fs, ft) & others != others {
        return Ok(None);
    }
    let angles = acos_l(&cos);
    let mut acc = Vec3::ZERO;
    // An index loop: the iterator form compiles to 3 % more instructions here.
    #[allow(clippy::needless_range_loop)]
    for m in 0..K {
        acc += st.get(0, m) * angles[m];
    }
    let w = if orientation { 1.0 } else { -1.0 };
    Ok(Some(Simple::One(Vec4::from((normalize_or_keep(acc), w)))))
}

/// [`simple_fan_of`]'s fans whose `K` members (all of one orientation, their edges at the
/// vertex manifold) form two or more open chains and no cycle: `pred[m]` is the member
/// whose outgoing edge is `m`'s incoming edge (`NONE` at a chain's first member).
struct Chains<'a, const K: usize> {
    pred: &'a [u32; K],
    out_x: &'a [u32; K],
    in_x: &'a [u32; K],
}

/// [`Chains`] solves fans of at most this many chains (more are left to [`groups::fan`]).
const MAX_CHAINS: usize = 4;

impl<const K: usize> Chains<'_, K> {
    /// Each chain is one group of the reference (the flood through paired edges stops at
    /// the chain's ends), numbered here by its lowest member as [`groups::fan`] numbers
    /// them. Where every member of each group lies within 60° of the group's lowest
    /// member, each group is one subgroup, and its frame is [`groups::fan`]'s for each of
    /// its corners, by the same operations in the same order: each edge's unit vector (a
    /// chain's first member's incoming edge its own, every other incoming edge the
    /// outgoing edge it pairs with, the same end point and so the same bits), each
    /// corner's angle, the projected derivatives of `st` (the members' triangles) and
    /// each group's angle-weighted sum in ascending member order. Writes every member's
    /// frame to `frames` (in member order); `None`, writing nothing, where a member lies
    /// in no chain (a cycle beside the chains), a group fails the 60° test, or there are
    /// more than [`MAX_CHAINS`] chains.
    #[inline(always)]
    fn solve(
        &self,
        v: usize,
        st: &super::evaluate::Lanes<2>,
        orientation: bool,
        geo: &Geometry<'_>,
        frames: &mut Vec<Vec4>,
    ) -> Option<()> {
        // Each chain followed from its first member (no pred) through the members whose
        // pred it is.
        let mut next = [NONE; K];
        for (m, &p) in self.pred.iter().enumerate() {
            if p != NONE {
                next[p as usize] = m as u32;
            }
        }
        let mut chain_of = [NONE; K];
        let mut heads = [0usize; MAX_CHAINS];
        let mut chains = 0;
        let mut placed = 0;
        for h in (0..K).filter(|&m| self.pred[m] == NONE) {
            if chains == MAX_CHAINS {
                return None;
            }
            let mut at = h as u32;
            // K steps at most: `next` is one-to-one, so a chain cannot come round.
            for _ in 0..K {
                if at == NONE {
                    break;
                }
                chain_of[at as usize] = chains as u32;
                placed += 1;
                at = next[at as usize];
            }
            heads[chains] = h;
            chains += 1;
        }
        if placed != K {
            return None;
        }
        // The groups' lowest members (the reference's first), and their members as masks.
        let mut first = [K; MAX_CHAINS];
        let mut mask = [0u32; MAX_CHAINS];
        for (m, &c) in chain_of.iter().enumerate() {
            let c = c as usize;
            first[c] = first[c].min(m);
            mask[c] |= 1 << m;
        }
        // Units of every member's outgoing edge (0..K), then of each chain's first
        // member's incoming edge (K + chain).
        let mut xs = [0u32; SIMPLE + MAX_CHAINS];
        xs[..K].copy_from_slice(self.out_x);
        for (c, &h) in heads[..chains].iter().enumerate() {
            xs[K + c] = self.in_x[h];
        }
        let edges = K + chains;
        let (n, p1) = (geo.normals[v], geo.positions[v]);
        let low = edge_units_l(n, p1, &xs[..edges.min(LANES)], geo.positions);
        let high = if edges > LANES {
            edge_units_l(n, p1, &xs[LANES..edges], geo.positions)
        } else {
            [[0.0; LANES]; 3]
        };
        let unit = |j: usize| {
            let (lanes, j) = if j < LANES {
                (&low, j)
            } else {
                (&high, j - LANES)
            };
            Vec3::new(lanes[0][j], lanes[1][j], lanes[2][j])
        };
        let st = st_terms(n, &st.v[0], &st.v[1]);
        let mut cos = [0.0f32; LANES];
        for m in 0..K {
            let p = self.pred[m];
            let incoming = if p == NONE {
                K + chain_of[m] as usize
            } else {
                p as usize
            };
            cos[m] = corner_cos(unit(m), unit(incoming));
        }
        for c in 0..chains {
            let f = first[c];
            let others = mask[c] & !(1 << f);
            if within_60_l(&st.v[0], &st.v[1], st.get(0, f), st.get(1, f)) & others != others {
                return None;
            }
        }
        let angles = acos_l(&cos);
        let mut acc = [Vec3::ZERO; MAX_CHAINS];
        // An index loop, as in `simple_fan_of`.
        #[allow(clippy::needless_range_loop)]
        for m in 0..K {
            acc[chain_of[m] as usize] += st.get(0, m) * angles[m];
        }
        let w = if orientation { 1.0 } else { -1.0 };
        let mut frame = [Vec4::ZERO; MAX_CHAINS];
        for c in 0..chains {
            frame[c] = Vec4::from((normalize_or_keep(acc[c]), w));
        }
        #[cfg(test)]
        tests::CHAIN_FANS.with(|n| n.set(n.get() + 1));
        frames.clear();
        frames.extend(chain_of.iter().map(|&c| frame[c as usize]));
        Some(())
    }
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3};

    use super::super::super::lanes::testing::bits;
    use super::super::super::{Prepared, TangentFrames, TangentMethod};
    use super::super::tests::{Mesh, disc, view};
    use super::super::{generate_corners, generate_corners_general, generate_general, groups};
    use crate::analytic;
    use crate::mesh::UvConvention;

    thread_local! {
        /// The fans [`super::Chains`] solved on this thread (so that a test that runs the
        /// direct path on one thread can tell that they were solved there).
        pub(super) static CHAIN_FANS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    fn analytic_mesh(m: analytic::AnalyticMesh) -> Mesh {
        let p = m.primitive;
        let uvs = p.uv_sets[0].clone();
        (p.positions, p.normals, uvs, p.indices)
    }

    /// Two cones of `n` sides sharing their apex (vertex 0, one normal and one UV): the
    /// apex's fan is two closed cycles, two groups that must not be summed as one.
    fn bowtie(n: usize) -> Mesh {
        let (mut p, mut uv) = (vec![Vec3::ZERO], vec![Vec2::splat(0.5)]);
        let mut idx = Vec::new();
        for (cone, (z, r)) in [(1.0f32, 1.0f32), (-0.5, 2.0)].into_iter().enumerate() {
            let base = p.len() as u32;
            for i in 0..n {
                let a = (i as f32 + 0.3 * cone as f32) / n as f32 * std::f32::consts::TAU;
                p.push(Vec3::new(r * a.cos(), r * a.sin(), z));
                uv.push(Vec2::new(
                    0.5 + 0.4 * a.cos(),
                    0.5 + 0.4 * a.sin() * (1.0 + z),
                ));
            }
            for i in 0..n as u32 {
                idx.extend_from_slice(&[0, base + i, base + (i + 1) % n as u32]);
            }
        }
        let normals = vec![Vec3::Z; p.len()];
        (p, normals, uv, idx)
    }

    /// A `w × h` grid of quads, open on all sides (boundary fans, open at both ends), its
    /// heights and UVs bent by `seed` so the fans' derivatives differ.
    fn patch(w: u32, h: u32, seed: f32) -> Mesh {
        let (mut p, mut uv) = (Vec::new(), Vec::new());
        for y in 0..=h {
            for x in 0..=w {
                let (fx, fy) = (x as f32, y as f32);
                p.push(Vec3::new(fx, fy, 0.3 * (seed * fx + fy).sin()));
                uv.push(Vec2::new(
                    fx + 0.2 * (seed * fy).sin(),
                    fy * (1.0 + 0.1 * seed),
                ));
            }
        }
        let mut idx = Vec::new();
        let at = |x: u32, y: u32| y * (w + 1) + x;
        for y in 0..h {
            for x in 0..w {
                idx.extend_from_slice(&[at(x, y), at(x + 1, y), at(x + 1, y + 1)]);
                idx.extend_from_slice(&[at(x, y), at(x + 1, y + 1), at(x, y + 1)]);
            }
        }
        let normals = (0..p.len())
            .map(|i| Vec3::new(0.1 * (i as f32).sin(), 0.1, 1.0).normalize())
            .collect();
        (p, normals, uv, idx)
    }

    fn same(a: &TangentFrames, b: &TangentFrames) -> bool {
        bits(a) == bits(b)
            && a.remapped == b.remapped
            && a.copy_of == b.copy_of
            && a.split_vertices == b.split_vertices
            && a.report == b.report
    }

    /// Runs `f` on the direct path's result for `mesh` (None where it declines), for both
    /// pairing paths of the general fans, beside the general path's.
    fn compare(mesh: &Mesh, convention: UvConvention) -> bool {
        let input =
            Prepared::new(view(mesh, convention), TangentMethod::MikkTSpace, true).expect("valid");
        let general = generate_general(&input);
        // The per-corner output too, where the direct path serves it.
        let (corners, report) = generate_corners(&input);
        let (general_corners, general_report) = generate_corners_general(&input);
        let corner_bits = |c: &[glam::Vec4]| {
            c.iter()
                .map(|t| t.to_array().map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(corner_bits(&corners), corner_bits(&general_corners));
        assert_eq!(report, general_report);
        let mut ran = false;
        for small in [groups::SMALL_FAN, 0] {
            if let Some(direct) = super::generate(&input, small, super::Cpu::detected()) {
                assert!(same(&direct, &general), "{direct:?}\n{general:?}");
                ran = true;
            }
        }
        // On one thread and on eight, which cut the fan pass into blocks of different
        // lengths where the mesh has over `MIN_BLOCK` vertices (`block_len`).
        #[cfg(feature = "parallel")]
        for threads in [1, 8] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("thread pool");
            let direct =
                pool.install(|| super::generate(&input, groups::SMALL_FAN, super::Cpu::detected()));
            if let Some(direct) = direct {
                assert!(same(&direct, &general), "{threads} threads");
            }
        }
        ran
    }

    /// One thread: the largest blocks, whatever the mesh. More: 32 blocks a thread,
    /// between 1024 and 4096 vertices each.
    #[test]
    fn blocks_are_smaller_where_threads_would_have_few() {
        use super::block_len;
        assert_eq!(block_len(500_000, 1), 4096);
        assert_eq!(block_len(1_000, 1), 4096);
        // 500 000 / 64 = 7812, above the largest.
        assert_eq!(block_len(500_000, 2), 4096);
        // ToyCar's 77 429 vertices: 77 429 / 64 = 1209.
        assert_eq!(block_len(77_429, 2), 1209);
        assert_eq!(block_len(77_429, 8), 1024);
        assert_eq!(block_len(0, 2), 1024);
    }

    /// The direct path gives the general path's result bit for bit (frames, splits,
    /// report) on clean meshes with every kind of fan: closed and open, of both
    /// orientations, with several groups, with a non-manifold edge, two cycles at one
    /// vertex, more corners than the simple fan takes, and mirror seams; and with
    /// degenerate triangles.
    #[test]
    fn direct_path_equals_the_general_path() {
        let mut meshes = vec![
            analytic_mesh(analytic::torus(24, 12, 1.0, 0.3, false)),
            analytic_mesh(analytic::torus(24, 12, 1.0, 0.3, true)),
            bowtie(3),
            bowtie(4),
            bowtie(11),
            patch(7, 5, 0.0),
            patch(9, 6, 1.7),
        ];
        meshes.extend([3, 5, 8, 9, 13, 33, 40].map(disc));
        // Degenerate triangles (step 6): the UV sphere's poles; a torus with every fourth
        // triangle collapsed; a grid with one collapsed triangle on a corner vertex
        // (whose only other triangle stays) and one vertex named by a degenerate
        // triangle only (which falls back).
        meshes.push(analytic_mesh(analytic::sphere(12, 8, 1.0)));
        let mut collapsed = analytic_mesh(analytic::torus(16, 8, 1.0, 0.3, true));
        for t in (0..collapsed.3.len() / 3).step_by(4) {
            collapsed.3[3 * t + 1] = collapsed.3[3 * t];
        }
        meshes.push(collapsed);
        let mut grid = patch(5, 4, 0.8);
        grid.0.push(Vec3::new(9.0, 9.0, 0.0));
        grid.1.push(Vec3::Z);
        grid.2.push(Vec2::new(0.3, 0.2));
        let lonely = grid.0.len() as u32 - 1;
        grid.3.extend_from_slice(&[lonely, lonely, 7, 0, 1, 0]);
        meshes.push(grid);
        // A triangle whose ∂P/∂u lies along its vertices' normals, so its frames fall
        // back, beside a degenerate triangle that borrows them.
        meshes.push((
            vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            vec![Vec3::X; 3],
            vec![Vec2::ZERO, Vec2::X, Vec2::Y],
            vec![0, 1, 2, 0, 0, 1],
        ));
        for (i, mesh) in meshes.iter().enumerate() {
            for convention in [UvConvention::BottomLeft, UvConvention::TopLeft] {
                assert!(compare(mesh, convention), "mesh {i}: the direct path ran");
            }
        }
    }

    /// Random small fans around one vertex: open or closed, of 2 to 9 triangles, some with
    /// a second fan on the same vertex (two cycles), a repeated edge (non-manifold), a
    /// reversed triangle or two triangles left out (two or three chains), with UVs
    /// jittered from a sheared map until orientations mix.
    /// Each is solved on both paths, which must agree.
    #[test]
    fn direct_path_equals_the_general_path_on_random_fans() {
        let mut bits = crate::tangents::lanes::testing::xorshift(0x9e37_79b9_7f4a_7c15);
        let mut next = move || (bits() >> 40) as f32 / (1u64 << 24) as f32;
        let mut ran = 0;
        for case in 0..3000 {
            let k = 2 + case % 8;
            let closed = case % 3 != 0;
            let jitter = [0.0, 0.05, 0.3, 1.0][case / 8 % 4];
            let shear = 2.0 * next() - 1.0;
            let (mut p, mut uv) = (vec![Vec3::ZERO], vec![Vec2::splat(0.5)]);
            let ring = if closed { k } else { k + 1 };
            for i in 0..ring {
                let a = (i as f32 + 0.4 * next()) / ring as f32
                    * std::f32::consts::TAU
                    * if closed { 1.0 } else { 0.8 };
                let (x, y) = (a.cos() * (0.5 + next()), a.sin() * (0.5 + next()));
                p.push(Vec3::new(x, y, 0.4 * (next() - 0.5)));
                let j = |r: f32| jitter * (r - 0.5);
                uv.push(Vec2::new(
                    0.5 + 0.3 * (x + shear * y) + j(next()),
                    0.5 + 0.3 * y + j(next()),
                ));
            }
            let mut idx = Vec::new();
            for i in 0..k as u32 {
                let next_i = if closed { (i + 1) % ring as u32 } else { i + 1 };
                idx.extend_from_slice(&[0, 1 + i, 1 + next_i]);
            }
            match case % 5 {
                // A second, closed fan of three at the same vertex.
                1 => {
                    let b = p.len() as u32;
                    for i in 0..3 {
                        let a = i as f32 / 3.0 * std::f32::consts::TAU;
                        p.push(Vec3::new(a.cos(), a.sin(), 1.0 + next()));
                        uv.push(Vec2::new(0.5 + 0.2 * a.cos(), 0.5 + 0.2 * a.sin()));
                    }
                    idx.extend_from_slice(&[0, b, b + 1, 0, b + 1, b + 2, 0, b + 2, b]);
                }
                // A triangle on an edge already used twice.
                2 => {
                    p.push(Vec3::new(0.2, 0.3, 0.9));
                    uv.push(Vec2::new(next(), next()));
                    idx.extend_from_slice(&[0, 1, p.len() as u32 - 1]);
                }
                // One triangle wound the other way.
                3 => idx.swap(1, 2),
                // Two triangles left out, not side by side: the fan in two or three
                // open chains (one group each).
                4 if k >= 4 => {
                    let gap = 2 + case / 5 % (k - 2);
                    idx.drain(3 * gap..3 * gap + 3);
                    idx.drain(0..3);
                }
                _ => {}
            }
            let normals = vec![Vec3::new(0.1, -0.2, 1.0).normalize(); p.len()];
            if compare(&(p, normals, uv, idx), UvConvention::BottomLeft) {
                ran += 1;
            }
        }
        assert!(ran > 2000, "the direct path ran on {ran} of 3000");
    }

    /// Fans cut into open chains, where the simple fan solves each chain as a group: a
    /// torus with every fourth triangle left out as degenerate (most of its fans two
    /// chains), and bent grids with triangles removed, in both UV conventions. The
    /// general path's bits, and chain fans were solved (counted on the one thread that
    /// ran them). (Chains that fail the 60° test, which the general fan then solves, occur
    /// in `direct_path_equals_the_general_path_on_random_fans`: 60 of its fans.)
    #[test]
    fn fans_of_several_chains_are_solved_as_the_general_path_solves_them() {
        let mut meshes = Vec::new();
        let mut collapsed = analytic_mesh(analytic::torus(40, 20, 1.0, 0.3, false));
        for t in (0..collapsed.3.len() / 3).step_by(4) {
            collapsed.3[3 * t + 1] = collapsed.3[3 * t];
        }
        meshes.push(collapsed);
        for (seed, gap) in [(0.0, 3), (1.7, 5), (0.4, 7), (2.9, 4)] {
            let mut grid = patch(9, 7, seed);
            let tris: Vec<[u32; 3]> = grid.3.chunks(3).map(|t| [t[0], t[1], t[2]]).collect();
            grid.3 = (tris.iter().enumerate())
                .filter(|(t, _)| t % gap != 1)
                .flat_map(|(_, t)| *t)
                .collect();
            meshes.push(grid);
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        for (i, mesh) in meshes.iter().enumerate() {
            for convention in [UvConvention::BottomLeft, UvConvention::TopLeft] {
                let solved = pool.install(|| {
                    let before = CHAIN_FANS.with(|n| n.get());
                    assert!(compare(mesh, convention), "mesh {i}: the direct path ran");
                    CHAIN_FANS.with(|n| n.get()) - before
                });
                assert!(
                    solved > 0,
                    "mesh {i} {convention:?}: no fan solved as chains"
                );
            }
        }
    }

    /// Clean meshes with group-with-any triangles (UVs collapsed onto one point), a few
    /// scattered, in chains, most or all of the mesh, beside a mirror seam (so groups of
    /// both orientations reach them), each in its triangle order and reversed: the
    /// direct path solves them, with the general path's bits. Reversing the order changes
    /// which group reaches a group-with-any triangle first, and so its corners' w, in
    /// some of the meshes: the order the reference imposes is reproduced, not ignored.
    #[test]
    fn direct_path_equals_the_general_path_with_group_with_any_triangles() {
        let mut bits = crate::tangents::lanes::testing::xorshift(0x2545_f491_4f6c_dd1d);
        let (mut ran, mut order_mattered) = (0, 0);
        for case in 0..240u32 {
            let (w, h) = (2 + case % 5, 2 + case / 5 % 4);
            let mut mesh = patch(w, h, 0.3 * (case % 7) as f32);
            // Mirror the UVs right of a random column: orientations of both signs.
            let c = (bits() % u64::from(w + 1)) as f32;
            for (p, uv) in mesh.0.iter().zip(mesh.2.iter_mut()) {
                if p.x > c {
                    uv.x = 2.0 * c - uv.x;
                }
            }
            // Collapse random triangles' UVs onto their first corner's (1, 4, 16 or 64
            // in 64 of them, and one always).
            let density = [1, 4, 16, 64][case as usize % 4];
            let count = mesh.3.len() / 3;
            for t in 0..count {
                if bits() % 64 < density || t == case as usize % count {
                    let uv = mesh.2[mesh.3[3 * t] as usize];
                    for k in 1..3 {
                        mesh.2[mesh.3[3 * t + k] as usize] = uv;
                    }
                }
            }
            let mut reversed = mesh.clone();
            let tris: Vec<&[u32]> = mesh.3.chunks(3).rev().collect();
            reversed.3 = tris.concat();
            let convention = [UvConvention::BottomLeft, UvConvention::TopLeft][case as usize % 2];
            let mut w_of = Vec::new();
            for m in [&mesh, &reversed] {
                let input = Prepared::new(view(m, convention), TangentMethod::MikkTSpace, true)
                    .expect("valid");
                let (corners, report) = generate_corners_general(&input);
                assert!(!report.zero_uv_area_triangles.is_empty(), "case {case}");
                w_of.push(corners.iter().map(|t| t.w).collect::<Vec<_>>());
                assert!(compare(m, convention), "case {case}: the direct path ran");
                ran += 1;
            }
            // Corner k of triangle t is corner k of triangle T − 1 − t reversed.
            let n = w_of[0].len() / 3;
            if (0..3 * n).any(|c| w_of[0][c] != w_of[1][3 * (n - 1 - c / 3) + c % 3]) {
                order_mattered += 1;
            }
        }
        assert_eq!(ran, 480);
        assert!(
            order_mattered > 0,
            "no mesh where the triangle order decides a w"
        );
    }

    /// A mesh of two fan-pass blocks (4941 vertices) with group-with-any triangles in
    /// both, fans that hold no healthy corner (they fall back), vertices in the second
    /// block whose one frame falls back (normals along ∂P/∂u), and degenerate triangles
    /// beside both kinds of fallback, which borrow: the general path's bits, report
    /// included.
    #[test]
    fn direct_path_equals_the_general_path_with_group_with_any_triangles_across_blocks() {
        // Seed 0: the UVs are the grid's own, so every healthy triangle's ∂P/∂u is +x.
        let mut mesh = patch(80, 60, 0.0);
        assert!(mesh.0.len() > super::BLOCK);
        // A corner of collapsed UVs around vertex 0: fans with no healthy corner.
        for (p, uv) in mesh.0.iter().zip(mesh.2.iter_mut()) {
            if p.x < 4.0 && p.y < 4.0 {
                *uv = Vec2::splat(0.25);
            }
        }
        let count = mesh.3.len() / 3;
        for t in (5..count).step_by(37) {
            let uv = mesh.2[mesh.3[3 * t] as usize];
            for k in 1..3 {
                mesh.2[mesh.3[3 * t + k] as usize] = uv;
            }
        }
        for v in (4200..mesh.1.len()).step_by(13) {
            mesh.1[v] = Vec3::X;
        }
        for t in (0..count).step_by(11) {
            mesh.3[3 * t + 1] = mesh.3[3 * t];
        }
        assert!(
            compare(&mesh, UvConvention::BottomLeft),
            "the direct path ran"
        );
        let input = Prepared::new(
            view(&mesh, UvConvention::BottomLeft),
            TangentMethod::MikkTSpace,
            true,
        )
        .expect("valid");
        let report = generate_general(&input).report;
        assert!(!report.zero_uv_area_triangles.is_empty());
        assert!(!report.degenerate_triangles.is_empty());
        assert!(report.fallback_corners > 0);
    }

    /// A mesh without locality (its triangles shuffled, so no block keeps a window and
    /// every simple fan computes its triangles in lanes), over many blocks, with a mirror
    /// seam (fans of two orientations), collapsed UVs (group-with-any triangles) and
    /// degenerate triangles: the general path's bits.
    #[test]
    fn direct_path_equals_the_general_path_without_locality() {
        let mut mesh = patch(160, 120, 1.3);
        for (p, uv) in mesh.0.iter().zip(mesh.2.iter_mut()) {
            if p.x > 100.0 {
                uv.x = -uv.x;
            }
        }
        let count = mesh.3.len() / 3;
        for t in (3..count).step_by(97) {
            let uv = mesh.2[mesh.3[3 * t] as usize];
            for k in 1..3 {
                mesh.2[mesh.3[3 * t + k] as usize] = uv;
            }
        }
        for t in (0..count).step_by(53) {
            mesh.3[3 * t + 1] = mesh.3[3 * t];
        }
        // Fisher–Yates over the triangles.
        let mut next = crate::tangents::lanes::testing::xorshift(0x2545_f491_4f6c_dd1d);
        let mut tris: Vec<[u32; 3]> = mesh.3.as_chunks::<3>().0.to_vec();
        for i in (1..tris.len()).rev() {
            tris.swap(i, (next() % (i as u64 + 1)) as usize);
        }
        mesh.3 = tris.concat();
        // No block keeps a window (the condition of `block`): its corners' triangles
        // span more triangles than it has corners; at the largest blocks and at the
        // smallest (`block_len`).
        let (tri_w, _) = mesh.3.as_chunks::<3>();
        let (start, corner_of, _) = super::buckets(tri_w, &mesh.0, mesh.0.len());
        for len in [super::BLOCK, super::MIN_BLOCK] {
            let blocks = mesh.0.len().div_ceil(len);
            assert!(blocks > 4);
            for b in 0..blocks {
                let end = ((b + 1) * len).min(mesh.0.len());
                let slots = &corner_of[start[b * len] as usize..start[end] as usize];
                let (lo, hi) = slots
                    .iter()
                    .fold((u32::MAX, 0), |(lo, hi), &c| (lo.min(c / 3), hi.max(c / 3)));
                assert!(
                    (hi - lo) as usize >= slots.len(),
                    "block {b} of {len} vertices keeps a window"
                );
            }
        }
        for convention in [UvConvention::BottomLeft, UvConvention::TopLeft] {
            assert!(compare(&mesh, convention), "the direct path ran");
        }
        let input = Prepared::new(
            view(&mesh, UvConvention::BottomLeft),
            TangentMethod::MikkTSpace,
            true,
        )
        .expect("valid");
        let frames = generate_general(&input);
        assert!(!frames.report.zero_uv_area_triangles.is_empty());
        assert!(!frames.report.degenerate_triangles.is_empty());
        // Both orientations.
        let w: Vec<f32> = frames.tangents.iter().map(|t| t.w).collect();
        assert!(w.contains(&1.0) && w.contains(&-1.0));
    }

    /// The copy of the weld's test, the buckets and the fan pass compiled for this CPU
    /// (AVX2 where it has it) gives the baseline copy's bits, on meshes of several blocks
    /// with every kind of fan: windows kept (a torus, mirrored) and none (shuffled
    /// triangles), fans over eight corners, group-with-any and degenerate triangles.
    #[test]
    fn cpu_paths_give_the_same_bits() {
        let detected = super::Cpu::detected();
        if !detected.uses_avx2() {
            eprintln!("notice: this CPU has no AVX2; only the baseline copy ran");
        }
        let mut shuffled = patch(150, 110, 0.7);
        for t in (3..shuffled.3.len() / 3).step_by(89) {
            let uv = shuffled.2[shuffled.3[3 * t] as usize];
            for k in 1..3 {
                shuffled.2[shuffled.3[3 * t + k] as usize] = uv;
            }
        }
        for t in (0..shuffled.3.len() / 3).step_by(41) {
            shuffled.3[3 * t + 1] = shuffled.3[3 * t];
        }
        let mut next = crate::tangents::lanes::testing::xorshift(0x9e37_79b9_7f4a_7c15);
        let mut tris: Vec<[u32; 3]> = shuffled.3.as_chunks::<3>().0.to_vec();
        for i in (1..tris.len()).rev() {
            tris.swap(i, (next() % (i as u64 + 1)) as usize);
        }
        shuffled.3 = tris.concat();
        let meshes = [
            analytic_mesh(analytic::torus(120, 60, 1.0, 0.3, false)),
            analytic_mesh(analytic::torus(120, 60, 1.0, 0.3, true)),
            analytic_mesh(analytic::sphere(90, 60, 1.0)),
            shuffled,
            disc(40),
        ];
        for (i, mesh) in meshes.iter().enumerate() {
            for convention in [UvConvention::BottomLeft, UvConvention::TopLeft] {
                let input = Prepared::new(view(mesh, convention), TangentMethod::MikkTSpace, true)
                    .expect("valid");
                let on = |cpu| super::generate(&input, groups::SMALL_FAN, cpu).expect("clean");
                let (fast, baseline) = (on(detected), on(super::Cpu::baseline()));
                assert!(same(&fast, &baseline), "mesh {i}, {convention:?}");
            }
        }
    }

    /// The simple fan takes one open or closed manifold fan as one frame and two open
    /// chains as a frame per corner, and declines the other fans of two pieces at one
    /// vertex (two cycles, a chain and a cycle), which `groups::fan` solves.
    #[test]
    fn simple_fan_takes_one_open_or_closed_fan_only() {
        use super::super::evaluate::{Geometry, Tris};
        use super::{Simple, simple_fan};
        let fan = |rings: &[(u32, bool)]| {
            let (mut p, mut uv, mut idx) = (vec![Vec3::ZERO], vec![Vec2::splat(0.5)], vec![]);
            for (r, &(k, closed)) in rings.iter().enumerate() {
                let base = p.len() as u32;
                let ring = if closed { k } else { k + 1 };
                let sweep = if closed { 1.0 } else { 0.8 } * std::f32::consts::TAU;
                for i in 0..ring {
                    let a = i as f32 / ring as f32 * sweep;
                    // Each ring a little higher, so that no two vertices weld.
                    p.push(Vec3::new(a.cos(), a.sin(), 0.1 * r as f32));
                    uv.push(Vec2::new(0.5 + 0.3 * a.cos(), 0.5 + 0.3 * a.sin()));
                }
                for i in 0..k {
                    let next = if closed { (i + 1) % ring } else { i + 1 };
                    idx.extend_from_slice(&[0, base + i, base + next]);
                }
            }
            let mesh = (p, vec![Vec3::Z; uv.len()], uv, idx);
            let input = Prepared::new(
                view(&mesh, UvConvention::BottomLeft),
                TangentMethod::MikkTSpace,
                true,
            )
            .expect("valid");
            let idx = &mesh.3;
            let (tri_w, _) = input.indices.as_chunks::<3>();
            let geo = Geometry {
                tris: Tris::Window {
                    first: 0,
                    tris: &[],
                    uvs: input.uv_reader(),
                },
                tri_w,
                positions: &input.positions,
                normals: input.normals,
            };
            let slots: Vec<u32> = (0..idx.len() as u32)
                .filter(|&c| idx[c as usize] == 0)
                .collect();
            let mut frames = Vec::new();
            let solved = simple_fan(0, &slots, &geo, &mut frames).expect("no group-with-any");
            solved.map(|s| match s {
                Simple::One(_) => "one",
                Simple::PerMember => {
                    assert_eq!(frames.len(), slots.len());
                    "per corner"
                }
            })
        };
        // Every size has its own copy of the code: each is tested.
        for k in 1..=super::SIMPLE as u32 {
            assert_eq!(fan(&[(k, false)]), Some("one"), "open, {k} corners");
            if k >= 3 {
                assert_eq!(fan(&[(k, true)]), Some("one"), "closed, {k} corners");
            }
            if k >= 2 {
                let (a, b) = (k / 2, k - k / 2);
                let two = fan(&[(a, false), (b, false)]);
                assert_eq!(two, Some("per corner"), "two chains, {k}");
            }
            if k >= 6 {
                let (a, b) = (3, k - 3);
                assert!(fan(&[(a, true), (b, true)]).is_none(), "two cycles, {k}");
            }
            if k >= 4 {
                let (a, b) = (3, k - 3);
                assert!(fan(&[(b, false), (a, true)]).is_none(), "chain, cycle, {k}");
                assert!(fan(&[(a, true), (b, false)]).is_none(), "cycle, chain, {k}");
            }
        }
        let beyond = super::SIMPLE as u32 + 1;
        assert!(fan(&[(beyond, true)]).is_none(), "more corners than lanes");
    }

    /// Meshes that are not clean (welding vertices, a NaN) take the general path; one with
    /// a triangle without UV area is clean.
    #[test]
    fn direct_path_declines_unclean_meshes() {
        let clean = patch(4, 3, 0.5);
        let mut welding = clean.clone();
        welding.0.push(welding.0[7]);
        welding.1.push(welding.1[7]);
        welding.2.push(welding.2[7]);
        welding.3[4] = welding.0.len() as u32 - 1;
        let mut no_uv_area = clean.clone();
        let (a, b, c) = (no_uv_area.3[0], no_uv_area.3[1], no_uv_area.3[2]);
        no_uv_area.2[b as usize] = no_uv_area.2[a as usize];
        no_uv_area.2[c as usize] = no_uv_area.2[a as usize];
        let mut nan = clean.clone();
        nan.2[3].x = f32::NAN;
        assert!(compare(&clean, UvConvention::BottomLeft));
        assert!(compare(&no_uv_area, UvConvention::BottomLeft), "no UV area");
        for (name, mesh) in [("welding", welding), ("NaN", nan)] {
            assert!(!compare(&mesh, UvConvention::BottomLeft), "{name}");
        }
    }
}
