//! Step 5: a group's tangent, the angle-weighted sum of its members' projected derivatives,
//! with the reference's 180° subgroups.

use glam::{Vec3, Vec4};

use super::{Triangle, dot, fast_acos, normalize_or_keep, project};

/// What step 5 reads.
pub(super) struct Geometry<'a> {
    pub(super) tris: &'a [Triangle],
    pub(super) tri_w: &'a [[u32; 3]],
    pub(super) positions: &'a [Vec3],
    pub(super) normals: &'a [Vec3],
}

/// One member of a group, with what the sums and the threshold need.
#[derive(Clone, Copy, Default)]
pub(super) struct Member {
    /// Good triangle index (the sort key of the sums).
    g: u32,
    /// Index in the group's member list (where its frame goes).
    m: u32,
    group_with_any: bool,
    /// Projected, normalised s.
    s: Vec3,
    /// Projected t, not normalised: the common-case test needs only its direction; the
    /// pairwise test normalises it exactly as the reference does.
    t: Vec3,
    /// Corner angle of the projected edges.
    angle: f32,
}

/// Step 5 for one group around welded vertex `v`. `members` are corner slots `3g + k`;
/// `out[m]` receives the frame (with sign `w`) of member `m`.
///
/// As in the reference, each member's *subgroup* is the members whose projected s and t
/// both make a cosine above the threshold (−1 for 180°) with its own, plus group-with-any
/// members; the subgroup's angle-weighted sum is the member's tangent. With the 180°
/// threshold only (nearly) opposite derivatives separate. When every member is within
/// 60° of the first one, every pair is within 120° and passes, so the whole group is one
/// subgroup: that common case costs O(k); otherwise pairs are tested as in the reference.
pub(super) fn evaluate_group(
    members: &[u32],
    v: u32,
    w: f32,
    geo: &Geometry<'_>,
    scratch: &mut Vec<Member>,
    out: &mut [Vec4],
) {
    let n = geo.normals[v as usize];
    let p1 = geo.positions[v as usize];
    scratch.clear();
    scratch.resize(members.len(), Member::default());
    let list = scratch.as_mut_slice();
    for (m, (&slot, item)) in members.iter().zip(list.iter_mut()).enumerate() {
        let (g, i) = ((slot / 3) as usize, (slot % 3) as usize);
        let tri = &geo.tris[g];
        let w3 = geo.tri_w[g];
        let p0 = geo.positions[w3[(i + 1) % 3] as usize];
        let p2 = geo.positions[w3[(i + 2) % 3] as usize];
        // Normalised one by one as in the reference: acos is ill-conditioned near ±1, and a
        // cosine rounded another way moves a sliver corner's weight by 10⁻⁵ rad.
        let e0 = normalize_or_keep(project(p0 - p1, n));
        let e1 = normalize_or_keep(project(p2 - p1, n));
        let cos = dot(e0, e1);
        *item = Member {
            g: g as u32,
            m: m as u32,
            group_with_any: tri.group_with_any,
            s: normalize_or_keep(project(tri.s, n)),
            t: project(tri.t, n),
            angle: fast_acos(cos.clamp(-1.0, 1.0)),
        };
    }
    // Sums run in ascending triangle order, whatever the order the group was found in.
    list.sort_unstable_by_key(|x| x.g);
    let first = list.iter().find(|x| !x.group_with_any).copied();
    let one_subgroup = match first {
        None => true,
        Some(f) => list
            .iter()
            .all(|x| x.group_with_any || (dot(x.s, f.s) > 0.5 && within_60(x.t, f.t))),
    };
    if one_subgroup {
        out.fill(sum_members(list, w, |_| true));
        return;
    }
    // Rare: distinct subgroups (the reference's pairwise test).
    let joins = |a: &Member, b: &Member| {
        a.group_with_any
            || b.group_with_any
            || a.g == b.g
            || (dot(a.s, b.s) > THRESHOLD
                && dot(normalize_or_keep(a.t), normalize_or_keep(b.t)) > THRESHOLD)
    };
    for a in list.iter() {
        out[a.m as usize] = sum_members(list, w, |b| joins(a, b));
    }
}

/// cos ∠(a, b) > 0.5 without normalising: a·b > 0 and (a·b)² > |a|²|b|²/4.
#[inline]
pub(super) fn within_60(a: Vec3, b: Vec3) -> bool {
    let d = dot(a, b);
    d > 0.0 && d * d > 0.25 * dot(a, a) * dot(b, b)
}

/// The angle-weighted sum of the members' s that pass `keep`, normalised, with sign `w`.
#[inline]
pub(super) fn sum_members(list: &[Member], w: f32, keep: impl Fn(&Member) -> bool) -> Vec4 {
    let mut acc = Vec3::ZERO;
    for x in list.iter().filter(|x| !x.group_with_any && keep(x)) {
        acc += x.s * x.angle;
    }
    Vec4::from((normalize_or_keep(acc), w))
}

/// The reference's 180° angular threshold, as a cosine.
pub(super) const THRESHOLD: f32 = -1.0;
