//! Steps 3 and 4: neighbours across edges and the groups of each vertex fan, in the
//! reference's triangle order where group-with-any triangles make the order matter, one fan
//! at a time (in parallel) where they do not.

use std::sync::atomic::{AtomicU32, Ordering};

use glam::{Vec3, Vec4};

use super::evaluate::{Geometry, Member, Sink, Tris, corner_angle, edge_units, evaluate_group};
use super::{NONE, Triangle, edge_ends};
use crate::mesh::PREV_CORNER;

/// Step 3 over all edges: each corner slot's neighbour triangle across its edge (edge k
/// of triangle g runs corner k → k + 1), paired greedily in triangle order as the
/// reference pairs them (NONE on a boundary).
fn pair_edges(start: &[u32], corner_of: &[u32], tri_w: &[[u32; 3]]) -> Vec<u32> {
    let vcount = start.len() - 1;
    let mut neighbour = vec![NONE; 3 * tri_w.len()];
    let mut edges: Vec<(u32, u32, bool)> = Vec::new();
    for v in 0..vcount {
        // Edges whose smaller endpoint is v: (other endpoint, slot g*3+e, stored as v→other).
        edges.clear();
        for &c in &corner_of[start[v] as usize..start[v + 1] as usize] {
            let (g, k) = ((c / 3) as usize, (c % 3) as usize);
            // Edge k runs corner k → NEXT_CORNER[k]; edge PREV_CORNER[k] runs corner
            // PREV_CORNER[k] → k.
            let (next, prev) = edge_ends(tri_w[g], k);
            if next > v as u32 {
                edges.push((next, (3 * g + k) as u32, true));
            }
            if prev > v as u32 {
                edges.push((prev, (3 * g + PREV_CORNER[k]) as u32, false));
            }
        }
        // The reference orders edges by (min, max, triangle); slots of one triangle never
        // share an edge key, so the slot orders like the triangle.
        edges.sort_unstable_by_key(|&(other, slot, _)| (other, slot));
        for a in 0..edges.len() {
            let (other, slot_a, dir_a) = edges[a];
            if neighbour[slot_a as usize] != NONE {
                continue;
            }
            let found = edges[a + 1..]
                .iter()
                .take_while(|e| e.0 == other)
                .find(|e| e.2 != dir_a && neighbour[e.1 as usize] == NONE);
            if let Some(&(_, slot_b, _)) = found {
                neighbour[slot_a as usize] = slot_b / 3;
                neighbour[slot_b as usize] = slot_a / 3;
            }
        }
    }
    neighbour
}

/// Step 4's groups: `members[start[id]..start[id + 1]]` are the corner slots of group
/// `id`, around welded vertex `vertex[id]`, with orientation `orientation[id]`.
pub(super) struct Groups {
    pub(super) start: Vec<u32>,
    pub(super) members: Vec<u32>,
    pub(super) vertex: Vec<u32>,
    pub(super) orientation: Vec<bool>,
}

/// Step 4 in triangle order: for each corner not yet in a group, its group is flooded
/// through `neighbour` over the triangles at the same vertex with the same orientation; a
/// group-with-any triangle takes the orientation of the first group to reach it. Returns
/// the groups and, per corner slot, its position in `Groups::members` (NONE if none).
fn flood(neighbour: &[u32], tri_w: &[[u32; 3]], tris: &mut [Triangle]) -> (Groups, Vec<u32>) {
    let mut member_of = vec![NONE; 3 * tri_w.len()];
    let mut groups = Groups {
        start: Vec::new(),
        members: Vec::with_capacity(3 * tri_w.len()),
        vertex: Vec::new(),
        orientation: Vec::new(),
    };
    let mut stack: Vec<u32> = Vec::new();
    for g in 0..tri_w.len() {
        for k in 0..3 {
            if tris[g].group_with_any || member_of[3 * g + k] != NONE {
                continue;
            }
            let v = tri_w[g][k];
            let orientation = tris[g].orientation_preserving;
            groups.start.push(groups.members.len() as u32);
            groups.vertex.push(v);
            groups.orientation.push(orientation);
            member_of[3 * g + k] = groups.members.len() as u32;
            groups.members.push((3 * g + k) as u32);
            stack.clear();
            for e in [PREV_CORNER[k], k] {
                if neighbour[3 * g + e] != NONE {
                    stack.push(neighbour[3 * g + e]);
                }
            }
            while let Some(t) = stack.pop() {
                let t = t as usize;
                let Some(i) = (0..3).find(|&i| tri_w[t][i] == v) else {
                    continue;
                };
                if member_of[3 * t + i] != NONE {
                    continue;
                }
                if tris[t].group_with_any && (0..3).all(|j| member_of[3 * t + j] == NONE) {
                    // The first group to reach a group-with-any triangle sets its orientation.
                    tris[t].orientation_preserving = orientation;
                }
                if tris[t].orientation_preserving != orientation {
                    continue;
                }
                member_of[3 * t + i] = groups.members.len() as u32;
                groups.members.push((3 * t + i) as u32);
                // Pushed in reverse so the edge PREV_CORNER[i] side is explored first, as in the
                // reference's recursion (the set reached does not depend on it).
                for e in [i, PREV_CORNER[i]] {
                    if neighbour[3 * t + e] != NONE {
                        stack.push(neighbour[3 * t + e]);
                    }
                }
            }
        }
    }
    groups.start.push(groups.members.len() as u32);
    (groups, member_of)
}

/// Steps 3–5 in the reference's order: neighbours over all edges, groups found corner by
/// corner in triangle order (so group-with-any triangles take the orientation of the first
/// group to reach them), then every group evaluated. Returns every good corner slot's
/// frame.
pub(super) fn groups_in_triangle_order(
    start: &[u32],
    corner_of: &[u32],
    tri_w: &[[u32; 3]],
    tris: &mut [Triangle],
    positions: &[Vec3],
    normals: &[Vec3],
) -> Frames {
    let neighbour = pair_edges(start, corner_of, tri_w);
    let (groups, member_of) = flood(&neighbour, tri_w, tris);
    drop(neighbour);
    let geometry = Geometry {
        tris: Tris::Stored(tris),
        tri_w,
        positions,
        normals,
    };
    Frames {
        member_of: member_of.into_iter().map(AtomicU32::new).collect(),
        blocks: vec![evaluate_groups(&groups, &geometry)],
        // Every welded vertex (a u32) shifted by 32 is block 0.
        shift: 32,
    }
}

/// Step 5 for every group, in parallel: the frames aligned with `groups.members`.
fn evaluate_groups(groups: &Groups, geometry: &Geometry<'_>) -> Vec<Vec4> {
    let mut member_frame = vec![Vec4::ZERO; groups.members.len()];
    let mut slices: Vec<&mut [Vec4]> = Vec::with_capacity(groups.vertex.len());
    let mut rest = member_frame.as_mut_slice();
    for id in 0..groups.vertex.len() {
        let len = (groups.start[id + 1] - groups.start[id]) as usize;
        let (head, tail) = rest.split_at_mut(len);
        slices.push(head);
        rest = tail;
    }
    type Scratch = (Vec<Member>, Vec<Triangle>);
    let run = |(scratch, tris): &mut Scratch, (id, out): (usize, &mut &mut [Vec4])| {
        let range = groups.start[id] as usize..groups.start[id + 1] as usize;
        let w = if groups.orientation[id] { 1.0 } else { -1.0 };
        let members = &groups.members[range];
        tris.clear();
        tris.extend(
            members
                .iter()
                .map(|&slot| geometry.triangle((slot / 3) as usize)),
        );
        evaluate_group(
            members,
            tris,
            groups.vertex[id],
            w,
            geometry,
            scratch,
            None,
            Sink::PerMember(out),
        );
    };
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        slices
            .par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .for_each_init(Scratch::default, run);
    }
    #[cfg(not(feature = "parallel"))]
    {
        let mut scratch = Scratch::default();
        slices
            .iter_mut()
            .enumerate()
            .for_each(|item| run(&mut scratch, item));
    }
    drop(slices);
    member_frame
}

/// Steps 3–5 for meshes without group-with-any triangles, one vertex fan at a time and in
/// parallel. Groups at a vertex only ever cross the edges incident to it, and all the edges
/// of one key {v, x} lie in v's fan, so each fan pairs its own edges (with the reference's
/// greedy rule, in triangle order), floods its groups and evaluates them, writing only its
/// own corners' entries of the result. Without group-with-any triangles the reference's
/// groups do not depend on the order they are found in, so the result is the same as
/// [`groups_in_triangle_order`]'s.
///
/// Fans of at most `small_fan` corners (capped at [`SMALL_FAN`]) take [`small_fan`]'s
/// path; the tests pass 0 to prove both paths give the same bits.
pub(super) fn groups_per_fan(
    start: &[u32],
    mut corner_of: Vec<u32>,
    tri_w: &[[u32; 3]],
    tris: &[Triangle],
    positions: &[Vec3],
    normals: &[Vec3],
    small_fan: usize,
) -> Frames {
    let vcount = start.len() - 1;
    let geometry = Geometry {
        tris: Tris::Stored(tris),
        tri_w,
        positions,
        normals,
    };
    let member_of: Vec<AtomicU32> = (0..3 * tri_w.len()).map(|_| AtomicU32::new(NONE)).collect();
    // Blocks of vertices with contiguous ranges of the corner list, for the parallel split;
    // each interns its frames in its own list, which the result keeps as it is.
    let mut blocks: Vec<Block<'_>> = Vec::new();
    let mut slots_rest = corner_of.as_mut_slice();
    for v0 in (0..vcount).step_by(Frames::BLOCK) {
        let v1 = (v0 + Frames::BLOCK).min(vcount);
        let len = (start[v1] - start[v0]) as usize;
        let (a, b) = std::mem::take(&mut slots_rest).split_at_mut(len);
        blocks.push(Block {
            v0,
            slots: a,
            frames: Vec::new(),
        });
        slots_rest = b;
    }
    let run = |scratch: &mut FanScratch, block: &mut Block<'_>| {
        let v1 = (block.v0 + Frames::BLOCK).min(vcount);
        let base = start[block.v0] as usize;
        for v in block.v0..v1 {
            let range = start[v] as usize - base..start[v + 1] as usize - base;
            let sink = Sink::Interned {
                member_of: &member_of,
                frames: &mut block.frames,
            };
            // No group-with-any triangles come here (see the caller).
            let _ = fan(
                v as u32,
                &mut block.slots[range],
                sink,
                &geometry,
                scratch,
                small_fan,
            );
        }
    };
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        blocks
            .par_iter_mut()
            .for_each_init(FanScratch::default, run);
    }
    #[cfg(not(feature = "parallel"))]
    {
        let mut scratch = FanScratch::default();
        blocks.iter_mut().for_each(|b| run(&mut scratch, b));
    }
    Frames {
        member_of,
        blocks: blocks.into_iter().map(|b| b.frames).collect(),
        shift: Frames::BLOCK.trailing_zeros(),
    }
}

/// Step 5's frames, per good corner slot: slot `s` at welded vertex `v` has frame
/// `blocks[v >> shift][member_of[s]]` (none where `member_of[s]` is NONE: no group
/// reached it). [`groups_per_fan`] keeps one frame list per block of [`Frames::BLOCK`]
/// vertices, the list its thread filled; [`groups_in_triangle_order`] one list.
pub(super) struct Frames {
    member_of: Vec<AtomicU32>,
    blocks: Vec<Vec<Vec4>>,
    shift: u32,
}

impl Frames {
    /// Vertices per block of [`groups_per_fan`] (a power of two).
    const BLOCK: usize = 2048;

    /// The frame of good corner slot `slot`, at welded vertex `v`.
    #[inline]
    pub(super) fn get(&self, slot: usize, v: u32) -> Option<Vec4> {
        let m = self.member_of[slot].load(Ordering::Relaxed);
        (m != NONE).then(|| self.blocks[(u64::from(v) >> self.shift) as usize][m as usize])
    }
}

/// A range of vertices of [`groups_per_fan`]: their corner slots (reordered group by group
/// by [`fan`]) and the block's frames.
struct Block<'a> {
    v0: usize,
    slots: &'a mut [u32],
    frames: Vec<Vec4>,
}

/// Reusable buffers of [`fan`].
#[derive(Default)]
pub(super) struct FanScratch {
    /// (other endpoint, edge slot, outgoing from v, member).
    edges: Vec<(u32, u32, bool, u32)>,
    /// Per member: neighbour member across its outgoing and its incoming edge at v.
    across: Vec<[u32; 2]>,
    group_of: Vec<u32>,
    stack: Vec<u32>,
    ordered: Vec<u32>,
    original: Vec<u32>,
    starts: Vec<usize>,
    members: Vec<Member>,
    /// Per member, its triangle's data; and the same reordered with the slots.
    tris: Vec<Triangle>,
    ordered_tris: Vec<Triangle>,
}

/// A fan met a group-with-any triangle, which [`groups_in_triangle_order`] handles (and,
/// on the direct path, `group_with_any::solve`).
#[derive(Debug)]
pub(super) struct GroupWithAny;

/// One vertex fan: `slots` are the good corner slots at welded vertex `v` in ascending
/// order; on return they are reordered group by group and `out` holds their frames.
/// Fails, leaving `out` unwritten, where one of the triangles is group-with-any.
pub(super) fn fan(
    v: u32,
    slots: &mut [u32],
    out: Sink<'_>,
    geo: &Geometry<'_>,
    s: &mut FanScratch,
    small: usize,
) -> Result<(), GroupWithAny> {
    let k = slots.len();
    if k == 0 {
        return Ok(());
    }
    if k <= small.min(SMALL_FAN) {
        return small_fan(v, slots, out, geo, s);
    }
    s.tris.clear();
    for &slot in slots.iter() {
        let tri = geo.triangle((slot / 3) as usize);
        if tri.group_with_any {
            return Err(GroupWithAny);
        }
        s.tris.push(tri);
    }
    pair_fan(slots, geo.tri_w, &mut s.edges, &mut s.across);
    // Flood groups in slot order; members of a group share the orientation.
    s.group_of.clear();
    s.group_of.resize(k, NONE);
    s.ordered.clear();
    let mut group = 0u32;
    s.starts.clear();
    for m in 0..k {
        if s.group_of[m] != NONE {
            continue;
        }
        let orientation = s.tris[m].orientation_preserving;
        s.starts.push(s.ordered.len());
        s.group_of[m] = group;
        s.ordered.push(m as u32);
        s.stack.clear();
        s.stack
            .extend(s.across[m].iter().copied().filter(|&n| n != NONE));
        while let Some(n) = s.stack.pop() {
            let n = n as usize;
            if s.group_of[n] != NONE || s.tris[n].orientation_preserving != orientation {
                continue;
            }
            s.group_of[n] = group;
            s.ordered.push(n as u32);
            s.stack
                .extend(s.across[n].iter().copied().filter(|&x| x != NONE));
        }
        group += 1;
    }
    s.starts.push(k);
    // Reorder the slots group by group and evaluate each group.
    s.original.clear();
    s.original.extend_from_slice(slots);
    s.ordered_tris.clear();
    for (dst, &m) in slots.iter_mut().zip(&s.ordered) {
        *dst = s.original[m as usize];
        s.ordered_tris.push(s.tris[m as usize]);
    }
    let bounds = s.starts.iter().copied();
    let tris = &s.ordered_tris;
    evaluate_fan_groups(v, slots, tris, bounds, geo, &mut s.members, None, out);
    Ok(())
}

/// Step 3 within one fan: `across[m]` gets the members across member `m`'s outgoing and
/// its incoming edge at the fan's vertex (NONE on a boundary), for the fan's corner slots
/// `slots` (ascending), paired by the reference's greedy rule: per edge key, in slot
/// order, each unpaired edge with the first later unpaired edge of the opposite
/// direction. `edges` is scratch: (other end point, edge slot, outgoing, member).
pub(super) fn pair_fan(
    slots: &[u32],
    tri_w: &[[u32; 3]],
    edges: &mut Vec<(u32, u32, bool, u32)>,
    across: &mut Vec<[u32; 2]>,
) {
    edges.clear();
    for (m, &slot) in slots.iter().enumerate() {
        let (g, i) = ((slot / 3) as usize, (slot % 3) as usize);
        // Edge i runs v → w[NEXT_CORNER[i]]; edge PREV_CORNER[i] runs w[PREV_CORNER[i]] → v.
        let (next, prev) = edge_ends(tri_w[g], i);
        edges.push((next, (3 * g + i) as u32, true, m as u32));
        edges.push((prev, (3 * g + PREV_CORNER[i]) as u32, false, m as u32));
    }
    // The reference's order within an edge key is by triangle, i.e. by slot.
    edges.sort_unstable_by_key(|e| (e.0, e.1));
    across.clear();
    across.resize(slots.len(), [NONE; 2]);
    let side = |out_edge: bool| usize::from(!out_edge);
    for a in 0..edges.len() {
        let (x, _, dir_a, m_a) = edges[a];
        if across[m_a as usize][side(dir_a)] != NONE {
            continue;
        }
        let found = edges[a + 1..]
            .iter()
            .take_while(|e| e.0 == x)
            .find(|e| e.2 != dir_a && across[e.3 as usize][side(e.2)] == NONE)
            .copied();
        if let Some((_, _, dir_b, m_b)) = found {
            across[m_a as usize][side(dir_a)] = m_b;
            across[m_b as usize][side(dir_b)] = m_a;
        }
    }
}

/// Step 5 for each group of a fan: group `i` is `slots[bounds[i]..bounds[i + 1]]`
/// (`tris`: their triangles' data), with the orientation of its first member's triangle as
/// w; `angles`, where given, are the slots' corner angles and each group's slots ascend
/// (see [`evaluate_group`]).
// The fan's parts, each read where it is needed.
#[allow(clippy::too_many_arguments)]
fn evaluate_fan_groups(
    v: u32,
    slots: &[u32],
    tris: &[Triangle],
    bounds: impl Iterator<Item = usize>,
    geo: &Geometry<'_>,
    scratch: &mut Vec<Member>,
    angles: Option<&[f32]>,
    mut out: Sink<'_>,
) {
    let mut bounds = bounds.peekable();
    while let (Some(a), Some(&b)) = (bounds.next(), bounds.peek()) {
        let members = &slots[a..b];
        let w = if tris[a].orientation_preserving {
            1.0
        } else {
            -1.0
        };
        let angles = angles.map(|angles| &angles[a..b]);
        let group_tris = &tris[a..b];
        evaluate_group(
            members,
            group_tris,
            v,
            w,
            geo,
            scratch,
            angles,
            out.range(a..b),
        );
    }
}

/// Fans up to this many corners pair their edges by direct comparison, O(k²), instead of
/// sorting them; larger ones (poles, adversarial fans) sort.
pub(super) const SMALL_FAN: usize = 32;

/// [`fan`] for a fan of at most [`SMALL_FAN`] corners, with the same result bit for bit.
///
/// Pairing: the reference pairs, per edge key {v, x} in ascending slot order, each unpaired
/// edge with the first later unpaired edge of the opposite direction. A member has one
/// outgoing edge (v → `out_x`) and one incoming edge (`in_x` → v) with different keys, so
/// a key's edges in slot order are its members in ascending order, and scanning the
/// members `b > a` for the opposite edge of the same key is that rule without the sort.
/// Groups are then listed with their members in ascending slot order, which is the
/// triangle order the sums need, so [`evaluate_group`] does not sort.
fn small_fan(
    v: u32,
    slots: &mut [u32],
    out: Sink<'_>,
    geo: &Geometry<'_>,
    s: &mut FanScratch,
) -> Result<(), GroupWithAny> {
    let k = slots.len();
    debug_assert!(k <= SMALL_FAN);
    let mut out_x = [0u32; SMALL_FAN];
    let mut in_x = [0u32; SMALL_FAN];
    let mut positive = [false; SMALL_FAN];
    let mut tris = [Triangle::default(); SMALL_FAN];
    for (m, &slot) in slots.iter().enumerate() {
        let (g, i) = ((slot / 3) as usize, (slot % 3) as usize);
        (out_x[m], in_x[m]) = edge_ends(geo.tri_w[g], i);
        tris[m] = geo.triangle(g);
        if tris[m].group_with_any {
            return Err(GroupWithAny);
        }
        positive[m] = tris[m].orientation_preserving;
    }
    // across[m] = [member across m's outgoing edge, member across its incoming edge].
    let mut across = [[NONE; 2]; SMALL_FAN];
    for a in 0..k {
        if across[a][0] == NONE
            && let Some(b) = (a + 1..k).find(|&b| in_x[b] == out_x[a] && across[b][1] == NONE)
        {
            across[a][0] = b as u32;
            across[b][1] = a as u32;
        }
        if across[a][1] == NONE
            && let Some(b) = (a + 1..k).find(|&b| out_x[b] == in_x[a] && across[b][0] == NONE)
        {
            across[a][1] = b as u32;
            across[b][0] = a as u32;
        }
    }
    // Each edge's unit vector once: a member's incoming edge paired with an earlier
    // member's outgoing edge is that edge (the same other end point, so the same bits).
    let mut xs = [0u32; 2 * SMALL_FAN];
    let mut out_e = [0u8; SMALL_FAN];
    let mut in_e = [0u8; SMALL_FAN];
    let mut edges = 0usize;
    for m in 0..k {
        out_e[m] = edges as u8;
        xs[edges] = out_x[m];
        edges += 1;
    }
    for m in 0..k {
        let b = across[m][1];
        if b != NONE {
            in_e[m] = out_e[b as usize];
        } else {
            in_e[m] = edges as u8;
            xs[edges] = in_x[m];
            edges += 1;
        }
    }
    let mut units = [Vec3::ZERO; 2 * SMALL_FAN];
    let (n, p1) = (geo.normals[v as usize], geo.positions[v as usize]);
    edge_units(n, p1, &xs[..edges], geo.positions, &mut units[..edges]);
    // Flood groups of one orientation through the pairs, numbered by their first member.
    let mut group_of = [NONE; SMALL_FAN];
    let mut sizes = [0u32; SMALL_FAN + 1];
    let mut stack = [0u32; 2 * SMALL_FAN];
    let mut groups = 0usize;
    for m in 0..k {
        if group_of[m] != NONE {
            continue;
        }
        let orientation = positive[m];
        group_of[m] = groups as u32;
        let mut size = 1;
        let mut top = 0;
        for n in across[m] {
            if n != NONE {
                stack[top] = n;
                top += 1;
            }
        }
        while top > 0 {
            top -= 1;
            let n = stack[top] as usize;
            if group_of[n] != NONE || positive[n] != orientation {
                continue;
            }
            group_of[n] = groups as u32;
            size += 1;
            for x in across[n] {
                if x != NONE {
                    stack[top] = x;
                    top += 1;
                }
            }
        }
        sizes[groups + 1] = size;
        groups += 1;
    }
    // Counting sort by group, stable: members ascend within each group.
    for g in 0..groups {
        sizes[g + 1] += sizes[g];
    }
    let mut fill = sizes;
    let mut original = [0u32; SMALL_FAN];
    original[..k].copy_from_slice(slots);
    let mut angles = [0.0f32; SMALL_FAN];
    let mut ordered_tris = [Triangle::default(); SMALL_FAN];
    for m in 0..k {
        let g = group_of[m] as usize;
        let at = fill[g] as usize;
        slots[at] = original[m];
        ordered_tris[at] = tris[m];
        angles[at] = corner_angle(units[out_e[m] as usize], units[in_e[m] as usize]);
        fill[g] += 1;
    }
    let bounds = sizes[..=groups].iter().map(|&b| b as usize);
    let angles = Some(&angles[..k]);
    let tris = &ordered_tris[..k];
    evaluate_fan_groups(v, slots, tris, bounds, geo, &mut s.members, angles, out);
    Ok(())
}
