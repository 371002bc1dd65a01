//! Step 5: a group's tangent, the angle-weighted sum of its members' projected derivatives,
//! with the reference's 180° subgroups.

use glam::{Vec3, Vec4};

use super::{Triangle, dot, normalize_or_keep};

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

/// Where step 5 puts a group's frames.
pub(super) enum Sink<'a> {
    /// `out[m]` gets member `m`'s frame.
    PerMember(&'a mut [Vec4]),
    /// Each distinct frame is pushed once onto `frames`; `ids[m]` gets the index of member
    /// `m`'s frame there (so the common one-frame group stores one frame, not one per corner).
    Interned {
        /// Per member: its frame's index in `frames`.
        ids: &'a mut [u32],
        /// The frames.
        frames: &'a mut Vec<Vec4>,
    },
}

impl Sink<'_> {
    /// Every member gets `frame`.
    fn all(&mut self, frame: Vec4) {
        match self {
            Sink::PerMember(out) => out.fill(frame),
            Sink::Interned { ids, frames } => {
                ids.fill(frames.len() as u32);
                frames.push(frame);
            }
        }
    }

    /// The sink of members `range` only.
    pub(super) fn range(&mut self, range: std::ops::Range<usize>) -> Sink<'_> {
        match self {
            Sink::PerMember(out) => Sink::PerMember(&mut out[range]),
            Sink::Interned { ids, frames } => Sink::Interned {
                ids: &mut ids[range],
                frames,
            },
        }
    }

    /// Member `m` gets `frame`.
    fn one(&mut self, m: usize, frame: Vec4) {
        match self {
            Sink::PerMember(out) => out[m] = frame,
            Sink::Interned { ids, frames } => {
                ids[m] = frames.len() as u32;
                frames.push(frame);
            }
        }
    }
}

/// Step 5 for one group around welded vertex `v`. `members` are corner slots `3g + k`
/// (`sorted`: already in ascending order, so the sums need no sort); `out` receives the
/// frame (with sign `w`) of every member.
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
    sorted: bool,
    mut out: Sink<'_>,
) {
    let n = geo.normals[v as usize];
    let p1 = geo.positions[v as usize];
    scratch.clear();
    scratch.resize(members.len(), Member::default());
    let list = scratch.as_mut_slice();
    for (chunk, (slots, items)) in members
        .chunks(LANES)
        .zip(list.chunks_mut(LANES))
        .enumerate()
    {
        let mut input = Lanes::default();
        for (l, &slot) in slots.iter().enumerate() {
            let (g, i) = ((slot / 3) as usize, (slot % 3) as usize);
            let tri = &geo.tris[g];
            let w3 = geo.tri_w[g];
            input.set(0, l, geo.positions[w3[(i + 1) % 3] as usize] - p1);
            input.set(1, l, geo.positions[w3[(i + 2) % 3] as usize] - p1);
            input.set(2, l, tri.s);
            input.set(3, l, tri.t);
        }
        let terms = corner_terms(n, &input);
        for (l, (&slot, item)) in slots.iter().zip(items.iter_mut()).enumerate() {
            let g = slot / 3;
            *item = Member {
                g,
                m: (chunk * LANES + l) as u32,
                group_with_any: geo.tris[g as usize].group_with_any,
                s: terms.get(0, l),
                t: terms.get(1, l),
                angle: terms.angle[l],
            };
        }
    }
    // Sums run in ascending triangle order, whatever the order the group was found in.
    if !sorted {
        list.sort_unstable_by_key(|x| x.g);
    }
    let mut one_subgroup = true;
    if let Some(f) = list.iter().position(|x| !x.group_with_any) {
        let (fs, ft) = (list[f].s, list[f].t);
        for x in &list[f + 1..] {
            let joins = x.group_with_any || (dot(x.s, fs) > 0.5 && within_60(x.t, ft));
            if !joins {
                one_subgroup = false;
                break;
            }
        }
    }
    if one_subgroup {
        out.all(sum_members(list, w, |_| true));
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
        out.one(a.m as usize, sum_members(list, w, |b| joins(a, b)));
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

/// Members computed at once by [`corner_terms`].
const LANES: usize = 8;

/// Up to [`LANES`] members' vectors, component-major (`v[vector][axis][lane]`), so that
/// each operation runs over contiguous lanes and the compiler can vectorise it.
struct Lanes<const N: usize> {
    v: [[[f32; LANES]; 3]; N],
}

impl<const N: usize> Default for Lanes<N> {
    fn default() -> Self {
        Lanes {
            v: [[[0.0; LANES]; 3]; N],
        }
    }
}

impl<const N: usize> Lanes<N> {
    #[inline]
    fn set(&mut self, vector: usize, lane: usize, x: Vec3) {
        for (axis, c) in x.to_array().into_iter().enumerate() {
            self.v[vector][axis][lane] = c;
        }
    }

    #[inline]
    fn get(&self, vector: usize, lane: usize) -> Vec3 {
        let v = &self.v[vector];
        Vec3::new(v[0][lane], v[1][lane], v[2][lane])
    }
}

/// [`corner_terms`]' results: the projected, normalised s and the projected t (vectors 0
/// and 1), and the corner angle.
#[derive(Default)]
struct Terms {
    st: Lanes<2>,
    angle: [f32; LANES],
}

impl Terms {
    #[inline]
    fn get(&self, vector: usize, lane: usize) -> Vec3 {
        self.st.get(vector, lane)
    }
}

type Lane3 = [[f32; LANES]; 3];

/// `n · v` per lane, in the order of [`dot`]`(n, v)`.
#[inline(always)]
fn dot_n(n: Vec3, v: &Lane3) -> [f32; LANES] {
    std::array::from_fn(|l| n.x * v[0][l] + n.y * v[1][l] + n.z * v[2][l])
}

/// [`super::project`] per lane: `v − (n·v)·n`.
#[inline(always)]
fn project_l(v: &Lane3, n: Vec3) -> Lane3 {
    let d = dot_n(n, v);
    let n = n.to_array();
    std::array::from_fn(|axis| std::array::from_fn(|l| v[axis][l] - d[l] * n[axis]))
}

/// [`normalize_or_keep`] per lane.
#[inline(always)]
fn normalize_l(v: &Lane3) -> Lane3 {
    let len2: [f32; LANES] =
        std::array::from_fn(|l| v[0][l] * v[0][l] + v[1][l] * v[1][l] + v[2][l] * v[2][l]);
    let keep: [bool; LANES] = std::array::from_fn(|l| {
        !(super::not_zero(v[0][l]) || super::not_zero(v[1][l]) || super::not_zero(v[2][l]))
    });
    let r: [f32; LANES] = std::array::from_fn(|l| len2[l].sqrt().recip());
    std::array::from_fn(|axis| {
        std::array::from_fn(|l| {
            if keep[l] {
                v[axis][l]
            } else {
                v[axis][l] * r[l]
            }
        })
    })
}

/// [`super::fast_acos`] per lane (inlined, so the lanes vectorise).
#[inline(always)]
fn acos_l(x: &[f32; LANES]) -> [f32; LANES] {
    std::array::from_fn(|l| super::fast_acos(x[l]))
}

/// Every member's terms of step 5 at once, from `input`'s vectors 0: p0 − p1, 1: p2 − p1
/// (the corner's edges), 2: the triangle's s and 3: its t, for the vertex normal `n`:
/// exactly the scalar operations of the reference, lane by lane, so the same bits.
/// The edges are normalised one by one as in the reference: acos is ill-conditioned near
/// ±1, and a cosine rounded another way moves a sliver corner's weight by 10⁻⁵ rad.
#[inline]
fn corner_terms(n: Vec3, input: &Lanes<4>) -> Terms {
    let e0 = normalize_l(&project_l(&input.v[0], n));
    let e1 = normalize_l(&project_l(&input.v[1], n));
    let cos: [f32; LANES] = std::array::from_fn(|l| {
        (e0[0][l] * e1[0][l] + e0[1][l] * e1[1][l] + e0[2][l] * e1[2][l]).clamp(-1.0, 1.0)
    });
    Terms {
        st: Lanes {
            v: [
                normalize_l(&project_l(&input.v[2], n)),
                project_l(&input.v[3], n),
            ],
        },
        angle: acos_l(&cos),
    }
}

#[cfg(test)]
mod tests {
    use super::super::{fast_acos, project};
    use super::*;

    /// The lane-wise terms are the scalar reference operations bit for bit, on random
    /// vectors of every scale, zero and sub-normal ones included.
    #[test]
    fn lanes_equal_the_scalar_operations() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut value = || {
            let r = next();
            let mantissa = (r >> 40) as f32 / (1u64 << 24) as f32 - 0.5;
            match r % 7 {
                0 => 0.0,
                1 => mantissa * 1e-39,
                2 => mantissa * 1e-20,
                _ => mantissa * 4.0,
            }
        };
        for _ in 0..20_000 {
            let n = Vec3::new(value(), value(), value()).normalize_or(Vec3::Z);
            let mut input = Lanes::<4>::default();
            let mut scalar = Vec::new();
            for l in 0..LANES {
                let v: [Vec3; 4] = std::array::from_fn(|_| Vec3::new(value(), value(), value()));
                for (k, x) in v.iter().enumerate() {
                    input.set(k, l, *x);
                }
                let e0 = normalize_or_keep(project(v[0], n));
                let e1 = normalize_or_keep(project(v[1], n));
                let angle = fast_acos(dot(e0, e1).clamp(-1.0, 1.0));
                scalar.push((normalize_or_keep(project(v[2], n)), project(v[3], n), angle));
            }
            let terms = corner_terms(n, &input);
            for (l, (s, t, angle)) in scalar.into_iter().enumerate() {
                let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                assert_eq!(bits(terms.get(0, l)), bits(s));
                assert_eq!(bits(terms.get(1, l)), bits(t));
                assert_eq!(terms.angle[l].to_bits(), angle.to_bits());
            }
        }
    }
}
