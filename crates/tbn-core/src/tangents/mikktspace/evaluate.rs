//! Step 5: a group's tangent, the angle-weighted sum of its members' projected derivatives,
//! with the reference's 180° subgroups.

use std::sync::atomic::{AtomicU32, Ordering};

use glam::{Vec2, Vec3, Vec4};

use super::{Triangle, dot, edge_ends, fast_acos, normalize_or_keep, not_zero, triangle_info};
use crate::tangents::UvReader;

/// What steps 4 and 5 read: the healthy triangles' welded vertices (`tri_w[g]` for good
/// triangle `g`), their data, and the welded vertices' positions and normals.
pub(super) struct Geometry<'a> {
    pub(super) tris: Tris<'a>,
    pub(super) tri_w: &'a [[u32; 3]],
    pub(super) positions: &'a [Vec3],
    pub(super) normals: &'a [Vec3],
}

/// Where [`Geometry`] finds a triangle's step-2 data.
#[derive(Clone, Copy)]
pub(super) enum Tris<'a> {
    /// Computed once per triangle and kept, one entry per good triangle.
    Stored(&'a [Triangle]),
    /// Kept for the good triangles `first..first + tris.len()` (a window a block of fans
    /// reads), computed where they are read for the others, from `uvs` (v up, indexed like
    /// the positions): the same operations on the same values, so the same bits.
    Window {
        first: usize,
        tris: &'a [Triangle],
        uvs: UvReader<'a>,
    },
}

impl Geometry<'_> {
    /// Good triangle `g`'s step-2 data.
    #[inline(always)]
    pub(super) fn triangle(&self, g: usize) -> Triangle {
        match self.tris {
            Tris::Stored(tris) => tris[g],
            Tris::Window { first, tris, uvs } => match tris.get(g.wrapping_sub(first)) {
                Some(&tri) => tri,
                None => self.computed(g, uvs),
            },
        }
    }

    /// The UVs the triangles not kept are computed from: none where every triangle is
    /// stored (so [`Geometry::triangle`] finds them all and computes none).
    #[inline(always)]
    fn uvs(&self) -> UvReader<'_> {
        match self.tris {
            Tris::Window { uvs, .. } => uvs,
            Tris::Stored(_) => UvReader::v_up(&[]),
        }
    }

    /// Good triangle `g`'s step-2 data, computed from `uvs`.
    #[inline(always)]
    pub(super) fn computed(&self, g: usize, uvs: UvReader<'_>) -> Triangle {
        let w = self.tri_w[g].map(|v| v as usize);
        triangle_info(w.map(|v| self.positions[v]), w.map(|v| uvs.get(v)))
    }

    /// Whether any triangle is kept (stored, or in a window that is not empty).
    #[inline(always)]
    pub(super) fn keeps_any(&self) -> bool {
        match self.tris {
            Tris::Stored(_) => true,
            Tris::Window { tris, .. } => !tris.is_empty(),
        }
    }

    /// [`Geometry::computed`] for good triangles `gs` (at most [`LANES`]), lane by lane.
    #[inline(always)]
    pub(super) fn computed_lanes(&self, gs: &[u32]) -> TriangleLanes {
        let uvs = self.uvs();
        let mut d = TriangleDifferences::default();
        for (l, &g) in gs.iter().enumerate() {
            let w = self.tri_w[g as usize].map(|v| v as usize);
            d.set(l, w.map(|v| self.positions[v]), w.map(|v| uvs.get(v)));
        }
        TriangleLanes::computed(&d)
    }
}

/// [`triangle_info`]'s inputs for up to [`LANES`] triangles, component-major: the edges
/// `p1 − p0`, `p2 − p0` (`dv`) and the UV differences `tx1 − tx0`, `tx2 − tx0` (`dtx`).
#[derive(Default)]
pub(super) struct TriangleDifferences {
    dv: [Lane3; 2],
    dtx: [[[f32; LANES]; 2]; 2],
}

impl TriangleDifferences {
    /// Lane `l`: the triangle with corner positions `p` and UVs `tx` (v up), whose
    /// differences are taken as [`triangle_info`] takes them.
    #[inline(always)]
    pub(super) fn set(&mut self, l: usize, p: [Vec3; 3], tx: [Vec2; 3]) {
        for k in 0..2 {
            let (dv, dtx) = (p[k + 1] - p[0], tx[k + 1] - tx[0]);
            for (axis, c) in dv.to_array().into_iter().enumerate() {
                self.dv[k][axis][l] = c;
            }
            self.dtx[k][0][l] = dtx.x;
            self.dtx[k][1][l] = dtx.y;
        }
    }
}

/// Up to [`LANES`] triangles' step-2 data ([`Triangle`]), component-major.
#[derive(Default)]
pub(super) struct TriangleLanes {
    /// [`Triangle::s`] (vector 0) and [`Triangle::t`] (vector 1).
    pub(super) st: Lanes<2>,
    /// [`Triangle::orientation_preserving`].
    pub(super) orientation_preserving: [bool; LANES],
    /// [`Triangle::group_with_any`].
    pub(super) group_with_any: [bool; LANES],
}

impl TriangleLanes {
    /// [`triangle_info`] lane by lane: the same operations in the same order on each
    /// lane (`triangle_lanes_equal_triangle_info` checks the bits), with the branches
    /// turned into selects so that the lanes vectorise. Lanes whose UVs span no area
    /// compute values they then drop, as the scalar code never computes them.
    #[inline(always)]
    pub(super) fn computed(d: &TriangleDifferences) -> TriangleLanes {
        let (dv, dtx) = (&d.dv, &d.dtx);
        let mut signed = [0.0f32; LANES];
        for l in 0..LANES {
            signed[l] = dtx[0][0][l] * dtx[1][1][l] - dtx[0][1][l] * dtx[1][0][l];
        }
        // Mikkelsen's thesis eq. 18 and 19.
        let (mut s, mut t) = ([[0.0f32; LANES]; 3], [[0.0f32; LANES]; 3]);
        for axis in 0..3 {
            for l in 0..LANES {
                s[axis][l] = dtx[1][1][l] * dv[0][axis][l] - dtx[0][1][l] * dv[1][axis][l];
                t[axis][l] = -dtx[1][0][l] * dv[0][axis][l] + dtx[0][0][l] * dv[1][axis][l];
            }
        }
        let mut out = TriangleLanes::default();
        let (mut rs, mut rt, mut sign) = ([0.0f32; LANES], [0.0f32; LANES], [0.0f32; LANES]);
        let mut live = [false; LANES];
        for l in 0..LANES {
            let area = signed[l].abs();
            let orientation_preserving = signed[l] > 0.0;
            live[l] = not_zero(area);
            sign[l] = if orientation_preserving { 1.0 } else { -1.0 };
            let s_len = (s[0][l] * s[0][l] + s[1][l] * s[1][l] + s[2][l] * s[2][l]).sqrt();
            let t_len = (t[0][l] * t[0][l] + t[1][l] * t[1][l] + t[2][l] * t[2][l]).sqrt();
            // `normalize_or_keep`'s factor: the reciprocal length, or 1 (which keeps the
            // vector's bits) where every component is at most FLT_MIN.
            let nonzero = |v: &Lane3| not_zero(v[0][l]) || not_zero(v[1][l]) || not_zero(v[2][l]);
            rs[l] = if nonzero(&s) { s_len.recip() } else { 1.0 };
            rt[l] = if nonzero(&t) { t_len.recip() } else { 1.0 };
            let (s_mag, t_mag) = (s_len / area, t_len / area);
            out.orientation_preserving[l] = orientation_preserving;
            out.group_with_any[l] = !(live[l] && not_zero(s_mag) && not_zero(t_mag));
        }
        for axis in 0..3 {
            for l in 0..LANES {
                let (sv, tv) = (s[axis][l] * rs[l] * sign[l], t[axis][l] * rt[l] * sign[l]);
                out.st.v[0][axis][l] = if live[l] { sv } else { 0.0 };
                out.st.v[1][axis][l] = if live[l] { tv } else { 0.0 };
            }
        }
        out
    }

    /// Sets lane `l` to `tri`.
    #[inline(always)]
    pub(super) fn set(&mut self, l: usize, tri: Triangle) {
        self.st.set(0, l, tri.s);
        self.st.set(1, l, tri.t);
        self.orientation_preserving[l] = tri.orientation_preserving;
        self.group_with_any[l] = tri.group_with_any;
    }

    /// Lane `l` as a [`Triangle`].
    #[inline(always)]
    pub(super) fn get(&self, l: usize) -> Triangle {
        Triangle {
            s: self.st.get(0, l),
            t: self.st.get(1, l),
            orientation_preserving: self.orientation_preserving[l],
            group_with_any: self.group_with_any[l],
        }
    }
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
    /// Each distinct frame is pushed once onto `frames`; `member_of[slot]` gets the index
    /// of the frame of the member at corner slot `slot` (so the common one-frame group
    /// stores one frame, not one per corner). Every slot belongs to one vertex fan, so the
    /// fans of different threads store to disjoint entries (relaxed atomics, plain stores
    /// on common hardware).
    Interned {
        /// Per corner slot: its frame's index in `frames`.
        member_of: &'a [AtomicU32],
        /// The frames.
        frames: &'a mut Vec<Vec4>,
    },
}

impl Sink<'_> {
    /// Every member (`members`: their corner slots) gets `frame`.
    fn all(&mut self, members: &[u32], frame: Vec4) {
        match self {
            Sink::PerMember(out) => out.fill(frame),
            Sink::Interned { member_of, frames } => {
                let id = frames.len() as u32;
                for &slot in members {
                    member_of[slot as usize].store(id, Ordering::Relaxed);
                }
                frames.push(frame);
            }
        }
    }

    /// The sink of members `range` only.
    pub(super) fn range(&mut self, range: std::ops::Range<usize>) -> Sink<'_> {
        match self {
            Sink::PerMember(out) => Sink::PerMember(&mut out[range]),
            Sink::Interned { member_of, frames } => Sink::Interned { member_of, frames },
        }
    }

    /// Member `m` (at corner slot `slot`) gets `frame`.
    fn one(&mut self, m: usize, slot: u32, frame: Vec4) {
        match self {
            Sink::PerMember(out) => out[m] = frame,
            Sink::Interned { member_of, frames } => {
                member_of[slot as usize].store(frames.len() as u32, Ordering::Relaxed);
                frames.push(frame);
            }
        }
    }
}

/// Step 5 for one group around welded vertex `v`. `members` are corner slots `3g + k`
/// and `tris` their triangles' data (`tris[i]` for `members[i]`); `angles`, where given,
/// are their corner angles (from [`edge_units`] and [`corner_angle`]) and the members are
/// in ascending order, so the sums need no sort; `out` receives the frame (with sign `w`)
/// of every member.
///
/// As in the reference, each member's *subgroup* is the members whose projected s and t
/// both make a cosine above the threshold (−1 for 180°) with its own, plus group-with-any
/// members; the subgroup's angle-weighted sum is the member's tangent. With the 180°
/// threshold only (nearly) opposite derivatives separate. When every member is within
/// 60° of the first one, every pair is within 120° and passes, so the whole group is one
/// subgroup: that common case costs O(k); otherwise pairs are tested as in the reference.
// The group's parts, each read where it is needed.
#[allow(clippy::too_many_arguments)]
pub(super) fn evaluate_group(
    members: &[u32],
    tris: &[Triangle],
    v: u32,
    w: f32,
    geo: &Geometry<'_>,
    scratch: &mut Vec<Member>,
    angles: Option<&[f32]>,
    mut out: Sink<'_>,
) {
    let n = geo.normals[v as usize];
    if let Some(angles) = angles
        && let Some(frame) = one_subgroup_sum(tris, angles, n, w)
    {
        out.all(members, frame);
        return;
    }
    let p1 = geo.positions[v as usize];
    scratch.clear();
    scratch.resize(members.len(), Member::default());
    let list = scratch.as_mut_slice();
    for (chunk, ((slots, chunk_tris), items)) in members
        .chunks(LANES)
        .zip(tris.chunks(LANES))
        .zip(list.chunks_mut(LANES))
        .enumerate()
    {
        let mut input = Lanes::<4>::default();
        for (l, (&slot, tri)) in slots.iter().zip(chunk_tris).enumerate() {
            let (g, i) = ((slot / 3) as usize, (slot % 3) as usize);
            input.set(2, l, tri.s);
            input.set(3, l, tri.t);
            if angles.is_none() {
                let (next, prev) = edge_ends(geo.tri_w[g], i);
                input.set(0, l, geo.positions[next as usize] - p1);
                input.set(1, l, geo.positions[prev as usize] - p1);
            }
        }
        let mut terms = Terms {
            st: st_terms(n, &input.v[2], &input.v[3]),
            angle: [0.0; LANES],
        };
        match angles {
            Some(angles) => {
                let given = &angles[chunk * LANES..(chunk * LANES + slots.len())];
                terms.angle[..given.len()].copy_from_slice(given);
            }
            None => terms.angle = corner_angles(n, &input.v[0], &input.v[1]),
        }
        for (l, ((&slot, tri), item)) in slots.iter().zip(chunk_tris).zip(items).enumerate() {
            *item = Member {
                g: slot / 3,
                m: (chunk * LANES + l) as u32,
                group_with_any: tri.group_with_any,
                s: terms.get(0, l),
                t: terms.get(1, l),
                angle: terms.angle[l],
            };
        }
    }
    // Sums run in ascending triangle order, whatever the order the group was found in.
    if angles.is_none() {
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
        out.all(members, sum_members(list, w, |_| true));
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
        out.one(
            a.m as usize,
            members[a.m as usize],
            sum_members(list, w, |b| joins(a, b)),
        );
    }
}

/// [`evaluate_group`]'s common case in one pass, for members in ascending order (`tris`:
/// their triangles' data) with their corner angles: the angle-weighted sum of every
/// member's projected s, in member order (the sums' order in [`sum_members`], so the same
/// bits), provided that no member is
/// group-with-any and every member is within 60° of the first one (the test of
/// [`evaluate_group`]); `None` otherwise, for the general path.
fn one_subgroup_sum(tris: &[Triangle], angles: &[f32], n: Vec3, w: f32) -> Option<Vec4> {
    let mut acc = Vec3::ZERO;
    let (mut fs, mut ft) = (Vec3::ZERO, Vec3::ZERO);
    for (chunk, (tris, angles)) in tris.chunks(LANES).zip(angles.chunks(LANES)).enumerate() {
        let mut input = Lanes::<2>::default();
        for (l, tri) in tris.iter().enumerate() {
            if tri.group_with_any {
                return None;
            }
            input.set(0, l, tri.s);
            input.set(1, l, tri.t);
        }
        let st = st_terms(n, &input.v[0], &input.v[1]);
        for (l, &angle) in angles.iter().enumerate() {
            let (s, t) = (st.get(0, l), st.get(1, l));
            if chunk == 0 && l == 0 {
                (fs, ft) = (s, t);
            } else if !(dot(s, fs) > 0.5 && within_60(t, ft)) {
                return None;
            }
            acc += s * angle;
        }
    }
    Some(Vec4::from((normalize_or_keep(acc), w)))
}

/// cos ∠(a, b) > 0.5 without normalising: a·b > 0 and (a·b)² > |a|²|b|²/4.
#[inline]
pub(super) fn within_60(a: Vec3, b: Vec3) -> bool {
    let d = dot(a, b);
    d > 0.0 && d * d > 0.25 * dot(a, a) * dot(b, b)
}

/// The 60° test of a member against the first, per lane: bit `l` is set where
/// `dot(s_l, fs) > 0.5` and [`within_60`]`(t_l, ft)`, by the same operations in the same
/// order (so the same bits decide), for all lanes at once.
#[inline(always)]
pub(super) fn within_60_l(s: &Lane3, t: &Lane3, fs: Vec3, ft: Vec3) -> u32 {
    let ff = dot(ft, ft);
    let mut mask = 0u32;
    for l in 0..LANES {
        let ds = s[0][l] * fs.x + s[1][l] * fs.y + s[2][l] * fs.z;
        let d = t[0][l] * ft.x + t[1][l] * ft.y + t[2][l] * ft.z;
        let tt = t[0][l] * t[0][l] + t[1][l] * t[1][l] + t[2][l] * t[2][l];
        let pass = (ds > 0.5) & (d > 0.0) & (d * d > 0.25 * tt * ff);
        mask |= u32::from(pass) << l;
    }
    mask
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

/// Members computed at once by the lane helpers ([`st_terms`], [`edge_units`]).
pub(super) const LANES: usize = 8;

/// Up to [`LANES`] members' vectors, component-major (`v[vector][axis][lane]`), so that
/// each operation runs over contiguous lanes and the compiler can vectorise it.
pub(super) struct Lanes<const N: usize> {
    pub(super) v: [[[f32; LANES]; 3]; N],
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
    pub(super) fn set(&mut self, vector: usize, lane: usize, x: Vec3) {
        for (axis, c) in x.to_array().into_iter().enumerate() {
            self.v[vector][axis][lane] = c;
        }
    }

    #[inline]
    pub(super) fn get(&self, vector: usize, lane: usize) -> Vec3 {
        let v = &self.v[vector];
        Vec3::new(v[0][lane], v[1][lane], v[2][lane])
    }
}

/// A chunk of members' terms: [`st_terms`]' projected, normalised s and projected t
/// (vectors 0 and 1), and the corner angles.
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

pub(super) type Lane3 = [[f32; LANES]; 3];

// The lane helpers below are plain loops over fixed-size arrays: `std::array::from_fn`'s
// closures are not reliably inlined, and where they are not the lanes do not vectorise.

/// `n · v` per lane, in the order of [`dot`]`(n, v)`.
#[inline(always)]
fn dot_n(n: Vec3, v: &Lane3) -> [f32; LANES] {
    let mut d = [0.0; LANES];
    for l in 0..LANES {
        d[l] = n.x * v[0][l] + n.y * v[1][l] + n.z * v[2][l];
    }
    d
}

/// [`super::project`] per lane: `v − (n·v)·n`.
#[inline(always)]
fn project_l(v: &Lane3, n: Vec3) -> Lane3 {
    let d = dot_n(n, v);
    let n = n.to_array();
    let mut out = [[0.0; LANES]; 3];
    for axis in 0..3 {
        for l in 0..LANES {
            out[axis][l] = v[axis][l] - d[l] * n[axis];
        }
    }
    out
}

/// [`normalize_or_keep`] per lane.
#[inline(always)]
fn normalize_l(v: &Lane3) -> Lane3 {
    let mut r = [0.0f32; LANES];
    for l in 0..LANES {
        let len2 = v[0][l] * v[0][l] + v[1][l] * v[1][l] + v[2][l] * v[2][l];
        let keep =
            !(super::not_zero(v[0][l]) || super::not_zero(v[1][l]) || super::not_zero(v[2][l]));
        // Multiplying by 1 keeps the vector's bits (the reference leaves it untouched).
        r[l] = if keep { 1.0 } else { len2.sqrt().recip() };
    }
    let mut out = [[0.0; LANES]; 3];
    for axis in 0..3 {
        for l in 0..LANES {
            out[axis][l] = v[axis][l] * r[l];
        }
    }
    out
}

/// [`super::fast_acos`] per lane (inlined, so the lanes vectorise).
#[inline(always)]
pub(super) fn acos_l(x: &[f32; LANES]) -> [f32; LANES] {
    let mut out = [0.0; LANES];
    for l in 0..LANES {
        out[l] = super::fast_acos(x[l]);
    }
    out
}

/// The members' projected, normalised s and projected t (vectors 0 and 1), from the
/// triangles' `s` and `t`, for the vertex normal `n`: exactly the scalar operations of
/// the reference, lane by lane, so the same bits.
#[inline]
pub(super) fn st_terms(n: Vec3, s: &Lane3, t: &Lane3) -> Lanes<2> {
    Lanes {
        v: [normalize_l(&project_l(s, n)), project_l(t, n)],
    }
}

/// The corner angles of the members whose edges from the vertex are `e0` = p0 − p1 and
/// `e1` = p2 − p1: the edges projected on the plane of `n`, normalised one by one as in
/// the reference (acos is ill-conditioned near ±1, and a cosine rounded another way moves
/// a sliver corner's weight by 10⁻⁵ rad), and the angle between them.
#[inline]
fn corner_angles(n: Vec3, e0: &Lane3, e1: &Lane3) -> [f32; LANES] {
    let e0 = normalize_l(&project_l(e0, n));
    let e1 = normalize_l(&project_l(e1, n));
    let mut cos = [0.0f32; LANES];
    for l in 0..LANES {
        cos[l] = (e0[0][l] * e1[0][l] + e0[1][l] * e1[1][l] + e0[2][l] * e1[2][l]).clamp(-1.0, 1.0);
    }
    acos_l(&cos)
}

/// The unit edges of [`corner_angles`] once per edge: `out[j]` gets the edge from the
/// vertex at `p1` (normal `n`) to `positions[xs[j]]`, projected and normalised with the
/// same operations, so a fan whose corners share an edge computes it once.
pub(super) fn edge_units(n: Vec3, p1: Vec3, xs: &[u32], positions: &[Vec3], out: &mut [Vec3]) {
    for (xs, out) in xs.chunks(LANES).zip(out.chunks_mut(LANES)) {
        let u = edge_units_l(n, p1, xs, positions);
        for (l, o) in out.iter_mut().enumerate() {
            *o = Vec3::new(u[0][l], u[1][l], u[2][l]);
        }
    }
}

/// [`edge_units`] for at most [`LANES`] edges, left in lanes (lane `j` for `xs[j]`; the
/// lanes past `xs.len()` are zero).
#[inline(always)]
pub(super) fn edge_units_l(n: Vec3, p1: Vec3, xs: &[u32], positions: &[Vec3]) -> Lane3 {
    let mut e = [[0.0; LANES]; 3];
    for (l, &x) in xs.iter().enumerate().take(LANES) {
        let d = positions[x as usize] - p1;
        e[0][l] = d.x;
        e[1][l] = d.y;
        e[2][l] = d.z;
    }
    normalize_l(&project_l(&e, n))
}

/// The corner angle between two unit edges of [`edge_units`] (the corner's edge to its
/// next vertex first), as [`corner_angles`] computes it.
#[inline]
pub(super) fn corner_angle(e0: Vec3, e1: Vec3) -> f32 {
    fast_acos(corner_cos(e0, e1))
}

/// The cosine [`corner_angle`] takes the arc cosine of.
#[inline(always)]
pub(super) fn corner_cos(e0: Vec3, e1: Vec3) -> f32 {
    dot(e0, e1).clamp(-1.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::super::project;
    use super::*;

    /// Step 2 in lanes is [`triangle_info`] bit for bit, lane by lane, on random
    /// triangles of every scale: zero, sub-normal and huge edges (up to overflow, NaN
    /// included), UVs that span no area (repeated or collinear points), derivatives that
    /// vanish along one axis, and both orientations; and each lane is its own triangle
    /// (chunks with fewer triangles than lanes leave the others out).
    #[test]
    fn triangle_lanes_equal_triangle_info() {
        let mut next = crate::tangents::lanes::testing::xorshift(0x9e37_79b9_7f4a_7c15);
        let value = |r: u64| {
            let mantissa = (r >> 40) as f32 / (1u64 << 24) as f32 - 0.5;
            match r % 10 {
                0 => 0.0,
                1 => mantissa * 1e-39,
                2 => mantissa * 1e-20,
                3 => mantissa * 1e18,
                4 => (r >> 50) as f32 / 8.0,
                // Near f32::MAX: differences and products overflow to infinities, and
                // their sums to NaN.
                5 => mantissa * 2.0 * f32::MAX,
                _ => mantissa * 4.0,
            }
        };
        let (mut zero_area, mut group_with_any, mut flipped, mut kept) = (0, 0, 0, 0);
        let mut non_finite = 0;
        for round in 0..40_000 {
            let len = 1 + round % LANES;
            let mut d = TriangleDifferences::default();
            let mut scalar = Vec::new();
            for l in 0..len {
                let mut p: [Vec3; 3] =
                    std::array::from_fn(|_| Vec3::new(value(next()), value(next()), value(next())));
                let mut tx: [Vec2; 3] =
                    std::array::from_fn(|_| Vec2::new(value(next()), value(next())));
                match next() % 6 {
                    // Repeated UV points, or collinear ones: no UV area.
                    0 => tx[2] = tx[next() as usize % 2],
                    1 => tx[2] = tx[0] + (tx[1] - tx[0]) * 2.0,
                    // An edge along which the positions do not move.
                    2 => p[1] = p[0],
                    _ => {}
                }
                d.set(l, p, tx);
                scalar.push(triangle_info(p, tx));
            }
            let lanes = TriangleLanes::computed(&d);
            let bits = |v: Vec3| v.to_array().map(f32::to_bits);
            for (l, want) in scalar.iter().enumerate() {
                let got = lanes.get(l);
                assert_eq!(bits(got.s), bits(want.s), "round {round} lane {l}");
                assert_eq!(bits(got.t), bits(want.t), "round {round} lane {l}");
                assert_eq!(got.orientation_preserving, want.orientation_preserving);
                assert_eq!(got.group_with_any, want.group_with_any);
                zero_area += usize::from(want.s == Vec3::ZERO && want.t == Vec3::ZERO);
                non_finite += usize::from(!(want.s.is_finite() && want.t.is_finite()));
                group_with_any += usize::from(want.group_with_any);
                flipped += usize::from(!want.orientation_preserving);
                // A vector that normalisation keeps as it is (every component ≤ FLT_MIN).
                kept += usize::from(
                    want.s != Vec3::ZERO && want.s.abs().max_element() <= f32::MIN_POSITIVE,
                );
            }
        }
        // The cases above all occur (zero vectors also come from overflowing lengths).
        assert!(zero_area > 1000 && group_with_any > 1000 && flipped > 1000 && kept > 0);
        assert!(non_finite > 100, "{non_finite}");
    }

    /// The lane-wise terms are the scalar reference operations bit for bit, on random
    /// vectors of every scale, zero and sub-normal ones included.
    #[test]
    fn lanes_equal_the_scalar_operations() {
        let mut next = crate::tangents::lanes::testing::xorshift(0x2545_f491_4f6c_dd1d);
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
            let st = st_terms(n, &input.v[2], &input.v[3]);
            let angles = corner_angles(n, &input.v[0], &input.v[1]);
            // The shared-edge path: the edges once each, then the angle from them.
            let p1 = Vec3::new(value(), value(), value());
            let mut positions = Vec::new();
            for l in 0..LANES {
                positions.push(p1 + input.get(0, l));
                positions.push(p1 + input.get(1, l));
            }
            let xs: Vec<u32> = (0..2 * LANES as u32).collect();
            let mut units = vec![Vec3::ZERO; xs.len()];
            edge_units(n, p1, &xs, &positions, &mut units);
            // The 60° test in lanes against lane 0 and against a vector of its own.
            let (fs, ft) = (input.get(0, 0), input.get(1, 0));
            let other = Vec3::new(value(), value(), value());
            for (a, b) in [(fs, ft), (other, ft), (fs, other)] {
                let mask = within_60_l(&input.v[0], &input.v[1], a, b);
                for l in 0..LANES {
                    let (s, t) = (input.get(0, l), input.get(1, l));
                    let scalar = dot(s, a) > 0.5 && within_60(t, b);
                    assert_eq!(mask >> l & 1 == 1, scalar, "lane {l}");
                }
            }
            for (l, (s, t, angle)) in scalar.into_iter().enumerate() {
                let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                assert_eq!(bits(st.get(0, l)), bits(s));
                assert_eq!(bits(st.get(1, l)), bits(t));
                assert_eq!(angles[l].to_bits(), angle.to_bits());
                let (e0, e1) = (positions[2 * l] - p1, positions[2 * l + 1] - p1);
                let scalar_shared = fast_acos(
                    dot(
                        normalize_or_keep(project(e0, n)),
                        normalize_or_keep(project(e1, n)),
                    )
                    .clamp(-1.0, 1.0),
                );
                assert_eq!(
                    corner_angle(units[2 * l], units[2 * l + 1]).to_bits(),
                    scalar_shared.to_bits()
                );
            }
        }
    }
}
