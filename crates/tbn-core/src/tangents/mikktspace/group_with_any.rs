//! Steps 4 and 5 for the fans that hold a group-with-any triangle, on the direct path:
//! the reference's triangle-order flood, run over those fans alone.
//!
//! A group-with-any triangle takes the orientation of the first group to reach it, and
//! groups are found corner by corner in triangle order (see [`super::groups`]'s `flood`),
//! so such a triangle ties the fans of its three vertices together. Every other fan is
//! independent of them: a flood only crosses triangles around its own vertex, and one
//! that meets no group-with-any triangle reads and writes nothing another fan reads. So
//! the floods of the other fans can be left out of the sequence, and the remaining ones
//! run in the reference's order, seeded from their healthy corners in ascending slot order
//! (the reference's order restricted to these fans), reach the same triangles and fix the
//! same orientations as the reference. Their groups are then evaluated as the general
//! path evaluates them ([`evaluate_group`], the sums sorted by triangle), so the frames
//! are its frames bit for bit. A corner no group reaches (a group-with-any triangle whose
//! fan has no healthy corner connected to it) has no frame, as on the general path.
//!
//! Memory: while flooding, per member of these fans, its slot, its triangle's
//! orientation and entry in the list of group-with-any triangles, its two neighbours,
//! its group and, for a healthy one, its seed entry (about 29 bytes), and 5 bytes per
//! group-with-any triangle; after, per member, its slot and frame (20 bytes).

use glam::Vec4;

use super::NONE;
use super::evaluate::{Geometry, Member, Sink, evaluate_group};
use super::groups::pair_fan;

/// The frames of the fans of [`solve`]: fan `i` (at vertex `vertex[i]`) is
/// `slots[start[i]..start[i + 1]]`, of which the first `reached[i]` have the frames
/// `frames[start[i]..start[i] + reached[i]]` and the others none (no group reached them).
pub(super) struct AnyFans {
    pub(super) vertex: Vec<u32>,
    pub(super) start: Vec<u32>,
    pub(super) reached: Vec<u32>,
    pub(super) slots: Vec<u32>,
    pub(super) frames: Vec<Vec4>,
    /// The group-with-any triangles (ascending), for the report.
    pub(super) triangles: Vec<u32>,
}

impl AnyFans {
    /// Fan `i`: its vertex, its slots, and their frames (`None` past the reached ones).
    pub(super) fn fan(
        &self,
        i: usize,
    ) -> (u32, &[u32], impl Iterator<Item = Option<Vec4>> + Clone) {
        let range = self.start[i] as usize..self.start[i + 1] as usize;
        let reached = self.reached[i] as usize;
        let frames = &self.frames[range.clone()];
        let frames = (0..range.len()).map(move |m| (m < reached).then(|| frames[m]));
        (self.vertex[i], &self.slots[range], frames)
    }
}

/// Steps 4 and 5 for the fans of the vertices `dirty` (ascending), whose buckets are
/// `corner_of[start[v]..start[v + 1]]` (ascending): every fan that holds a
/// group-with-any triangle, and so every vertex of one. See the module documentation.
pub(super) fn solve(
    dirty: &[u32],
    start: &[u32],
    corner_of: &[u32],
    geo: &Geometry<'_>,
) -> AnyFans {
    // Every member of these fans, fan by fan: its slot, whether its triangle is
    // group-with-any, its triangle's orientation, and its neighbours (member indices).
    let mut fan_start = Vec::with_capacity(dirty.len() + 1);
    let mut slots: Vec<u32> = Vec::new();
    let mut any = Vec::new();
    let mut orientation: Vec<bool> = Vec::new();
    let mut across: Vec<[u32; 2]> = Vec::new();
    let (mut edges, mut local) = (Vec::new(), Vec::new());
    for &v in dirty {
        let base = slots.len() as u32;
        fan_start.push(base);
        let members = &corner_of[start[v as usize] as usize..start[v as usize + 1] as usize];
        for &slot in members {
            let tri = geo.triangle((slot / 3) as usize);
            slots.push(slot);
            any.push(tri.group_with_any);
            orientation.push(tri.orientation_preserving);
        }
        pair_fan(members, geo.tri_w, &mut edges, &mut local);
        across.extend(
            local
                .iter()
                .map(|pair| pair.map(|m| if m == NONE { NONE } else { base + m })),
        );
    }
    fan_start.push(slots.len() as u32);
    let mut triangles: Vec<u32> = slots
        .iter()
        .zip(&any)
        .filter(|&(_, &a)| a)
        .map(|(&slot, _)| slot / 3)
        .collect();
    triangles.sort_unstable();
    triangles.dedup();
    // Per member, its triangle's entry in `triangles` (NONE: not group-with-any).
    let any_at: Vec<u32> = slots
        .iter()
        .zip(&any)
        .map(|(&slot, &a)| {
            if a {
                triangles
                    .binary_search(&(slot / 3))
                    .map_or(NONE, |i| i as u32)
            } else {
                NONE
            }
        })
        .collect();
    drop(any);
    // The floods, seeded from the healthy corners in ascending slot order. A
    // group-with-any triangle's orientation is fixed by the first flood to reach it
    // (`fixed`, per entry of `triangles`), and compared with from then on.
    let mut seeds: Vec<(u32, u32)> = (0..slots.len())
        .filter(|&m| any_at[m] == NONE)
        .map(|m| (slots[m], m as u32))
        .collect();
    seeds.sort_unstable();
    let mut fixed: Vec<Option<bool>> = vec![None; triangles.len()];
    let mut group = vec![NONE; slots.len()];
    let mut group_orientation: Vec<bool> = Vec::new();
    let mut stack: Vec<u32> = Vec::new();
    for &(_, seed) in &seeds {
        if group[seed as usize] != NONE {
            continue;
        }
        let id = group_orientation.len() as u32;
        let o = orientation[seed as usize];
        group_orientation.push(o);
        group[seed as usize] = id;
        stack.clear();
        stack.extend(across[seed as usize].iter().filter(|&&n| n != NONE));
        while let Some(n) = stack.pop() {
            let n = n as usize;
            if group[n] != NONE {
                continue;
            }
            let own = match any_at[n] {
                NONE => orientation[n],
                at => *fixed[at as usize].get_or_insert(o),
            };
            if own != o {
                continue;
            }
            group[n] = id;
            stack.extend(across[n].iter().filter(|&&x| x != NONE));
        }
    }
    drop((any_at, orientation, across, stack, fixed, seeds));
    // Each fan's members group by group (in the order the groups were found, each
    // ascending), the unreached last; each group evaluated as the general path does.
    let mut out = AnyFans {
        vertex: dirty.to_vec(),
        start: fan_start,
        reached: Vec::with_capacity(dirty.len()),
        slots: Vec::with_capacity(slots.len()),
        frames: vec![Vec4::ZERO; slots.len()],
        triangles,
    };
    let mut order: Vec<(u32, u32)> = Vec::new();
    let mut tris = Vec::new();
    let mut scratch: Vec<Member> = Vec::new();
    for (i, &v) in dirty.iter().enumerate() {
        let range = out.start[i] as usize..out.start[i + 1] as usize;
        order.clear();
        order.extend(range.clone().map(|m| (group[m], slots[m])));
        order.sort_unstable();
        out.slots.extend(order.iter().map(|&(_, slot)| slot));
        let reached = order.iter().take_while(|&&(g, _)| g != NONE).count();
        out.reached.push(reached as u32);
        let fan_slots = &out.slots[range.clone()];
        let fan_frames = &mut out.frames[range];
        let mut a = 0;
        while a < reached {
            let id = order[a].0;
            let b = a + order[a..reached].iter().take_while(|x| x.0 == id).count();
            let members = &fan_slots[a..b];
            tris.clear();
            tris.extend(
                members
                    .iter()
                    .map(|&slot| geo.triangle((slot / 3) as usize)),
            );
            let w = if group_orientation[id as usize] {
                1.0
            } else {
                -1.0
            };
            let sink = Sink::PerMember(&mut fan_frames[a..b]);
            evaluate_group(members, &tris, v, w, geo, &mut scratch, None, sink);
            a = b;
        }
    }
    out
}
