//! `MikkTSpace`: our implementation of Mikkelsen's algorithm for triangle lists.
//!
//! Morten S. Mikkelsen, "Simulation of Wrinkled Surfaces Revisited", MSc thesis, University
//! of Copenhagen, 2008 (§4), and the reference code mmikk/MikkTSpace. The steps and the
//! floating-point operations follow the reference (`genTangSpaceDefault`, angular threshold
//! 180°) so that results agree with it — except `acos`, which is a polynomial
//! ([`fast_acos`]) instead of the C library's f64 acos, moving results by about 10⁻⁵° —
//! while the data layout does not:
//!
//! 1. **Weld** corners whose position, normal and UV are bit-identical (−0 = +0), with an
//!    open-addressing hash over the vertices instead of the reference's recursive
//!    bucket split. A welded vertex is named by its lowest original index.
//! 2. **Triangle info** (in parallel): a triangle is *degenerate* when two of its positions
//!    are equal; otherwise its first-order derivatives `s = ∂P/∂u`, `t = ∂P/∂v` are signed
//!    by the UV orientation, and it is *group-with-any* when its UV area or a derivative's
//!    magnitude is not above `FLT_MIN` (the reference's `NotZero`).
//! 3. **Neighbours** across each edge, by a counting sort of corners per welded vertex
//!    (instead of the reference's quicksort of all edges); on non-manifold edges the pairing
//!    is the reference's greedy one in triangle order.
//! 4. **Groups**: for each corner, in triangle order, the fan of triangles around its vertex
//!    that are connected through neighbours and share its orientation; group-with-any
//!    triangles join the first group that reaches them and take its orientation (the
//!    reference's only order dependency, reproduced). An explicit stack replaces recursion.
//! 5. **Evaluation** (in parallel, one group at a time): the tangents of the group's
//!    triangles, projected on the vertex's tangent plane, summed with the corner angle of
//!    the edges projected on that plane as weight, then normalised. Sums run in ascending
//!    triangle order, as in the reference, so the result is independent of thread count.
//!    The 180° threshold's subgroups are found in O(k) when every member lies within 60° of
//!    the first (then every pair passes), pairwise as in the reference otherwise.
//! 6. **Degenerate triangles** copy the frame of the first healthy corner at the same
//!    welded vertex; what remains without a frame falls back to
//!    [`super::basis::frame_from_normal`] and is reported.
//!
//! The output is per corner, so a vertex whose corners land in different groups is split
//! (never written back through the old index list, which would let the last corner win).
//! w = +1 where the group is orientation-preserving in the v-up UV convention; that is
//! glTF's sign for bitangent = cross(N, T)·w.
//!
//! Differences from the reference, all outside clean meshes: triangles with a NaN or
//! infinity are excluded (the reference gives them unspecified values); a group whose sum
//! is zero falls back to the basis frame (the reference returns a zero tangent); the
//! reference's edge sort has an off-by-one (mmikk/MikkTSpace issue 5) that can leave a few
//! edges at its largest welded vertex unpaired, which we do not reproduce.

use glam::{Vec2, Vec3, Vec4};

use super::{Prepared, TangentFrames, TangentMethod, TangentReport};

const NONE: u32 = u32::MAX;

/// The reference's `NotZero`: |x| > FLT_MIN.
#[inline]
fn not_zero(x: f32) -> bool {
    x.abs() > f32::MIN_POSITIVE
}

/// The reference's `Normalize`-if-not-zero: leaves a vector whose components are all
/// ≤ FLT_MIN in magnitude untouched, otherwise multiplies by the reciprocal length.
#[inline]
fn normalize_or_keep(v: Vec3) -> Vec3 {
    if not_zero(v.x) || not_zero(v.y) || not_zero(v.z) {
        v * dot(v, v).sqrt().recip()
    } else {
        v
    }
}

/// Left-to-right dot product, the reference's operation order.
#[inline]
fn dot(a: Vec3, b: Vec3) -> f32 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// `v − (n·v)·n`, the projection on the plane of the unit normal `n`.
#[inline]
fn project(v: Vec3, n: Vec3) -> Vec3 {
    v - dot(n, v) * n
}

/// Canonical bits of a float for welding: −0 and +0 weld, as `==` does in the reference.
#[inline]
fn key_bits(x: f32) -> u32 {
    if x == 0.0 { 0 } else { x.to_bits() }
}

/// Welds vertices with bit-identical (position, normal, uv); returns for every vertex the
/// lowest vertex index with the same data.
fn weld(positions: &[Vec3], normals: &[Vec3], uvs: &[Vec2]) -> Vec<u32> {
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

/// Per-triangle data of step 2.
#[derive(Clone, Copy, Default)]
struct Triangle {
    /// Unit ∂P/∂u times the orientation sign (zero when the UV area is zero).
    s: Vec3,
    /// Unit ∂P/∂v times the orientation sign (zero when the UV area is zero).
    t: Vec3,
    orientation_preserving: bool,
    group_with_any: bool,
}

fn triangle_info(p: [Vec3; 3], tx: [Vec2; 3]) -> Triangle {
    let d_tx = [tx[1] - tx[0], tx[2] - tx[0]];
    let d_v = [p[1] - p[0], p[2] - p[0]];
    let signed_area_double = d_tx[0].x * d_tx[1].y - d_tx[0].y * d_tx[1].x;
    let area_double = signed_area_double.abs();
    // Mikkelsen's thesis eq. 18 and 19.
    let s = d_tx[1].y * d_v[0] - d_tx[0].y * d_v[1];
    let t = -d_tx[1].x * d_v[0] + d_tx[0].x * d_v[1];
    let orientation_preserving = signed_area_double > 0.0;
    let mut tri = Triangle {
        s: Vec3::ZERO,
        t: Vec3::ZERO,
        orientation_preserving,
        group_with_any: true,
    };
    if not_zero(area_double) {
        let sign = if orientation_preserving { 1.0 } else { -1.0 };
        let s_len = dot(s, s).sqrt();
        tri.s = if not_zero(s.x) || not_zero(s.y) || not_zero(s.z) {
            s * s_len.recip() * sign
        } else {
            s * sign
        };
        // Normalised although only its direction is compared: the threshold test sits
        // exactly at cos = −1 for opposite derivatives, where rounding decides.
        tri.t = normalize_or_keep(t) * sign;
        let s_mag = s_len / area_double;
        let t_mag = dot(t, t).sqrt() / area_double;
        if not_zero(s_mag) && not_zero(t_mag) {
            tri.group_with_any = false;
        }
    }
    tri
}

/// `acos` to within 2·10⁻⁸ rad plus f32 rounding: Abramowitz & Stegun 4.4.46,
/// `acos(x) = sqrt(1 − x)·P₇(x)` on [0, 1], reflected for x < 0. The reference calls the
/// C library's acos in f64; this is about four times cheaper and moves a corner weight by
/// less than 10⁻⁷ relative, far inside the 0.001° agreement.
#[inline]
// The coefficients are quoted as published; f32 rounds them.
#[allow(clippy::excessive_precision)]
pub(crate) fn fast_acos(x: f32) -> f32 {
    let a = x.abs();
    // Horner's scheme with plain multiply-adds: `mul_add` is a library call without FMA.
    let p = -0.001_262_491_1_f32;
    let p = p * a + 0.006_670_090_1;
    let p = p * a - 0.017_088_125_6;
    let p = p * a + 0.030_891_881_0;
    let p = p * a - 0.050_174_304_6;
    let p = p * a + 0.088_978_987_4;
    let p = p * a - 0.214_598_801_6;
    let p = p * a + 1.570_796_305_0;
    let r = (1.0 - a).max(0.0).sqrt() * p;
    if x < 0.0 { std::f32::consts::PI - r } else { r }
}

/// Runs the method. See the module documentation.
pub(crate) fn generate(input: &Prepared<'_>) -> TangentFrames {
    let positions = &*input.positions;
    let normals = input.normals;
    let uvs = &input.uvs;
    let indices = input.indices;
    let face_count = indices.len() / 3;
    let mut report = TangentReport::default();

    // 1. weld
    let welded = weld(positions, normals, uvs);

    // 2. classify triangles; `good` lists the healthy ones in triangle order, `tri_w` their
    // corners' welded vertices (welded vertices share position and normal bits, so `tri_w`
    // also addresses those).
    let mut good: Vec<u32> = Vec::with_capacity(face_count);
    let mut tri_w: Vec<[u32; 3]> = Vec::with_capacity(face_count);
    let mut degenerate: Vec<u32> = Vec::new();
    for f in 0..face_count {
        if !input.triangle_is_finite(f) {
            report.non_finite_triangles.push(f as u32);
            continue;
        }
        let w = [0, 1, 2].map(|k| welded[indices[3 * f + k] as usize]);
        let [a, b, c] = w.map(|v| positions[v as usize]);
        if a == b || b == c || c == a {
            degenerate.push(f as u32);
        } else {
            good.push(f as u32);
            tri_w.push(w);
        }
    }
    report.degenerate_triangles = degenerate.clone();
    let info_of = |w: &[u32; 3]| {
        let i = w.map(|v| v as usize);
        triangle_info(i.map(|i| positions[i]), i.map(|i| uvs[i]))
    };
    #[cfg(feature = "parallel")]
    let mut tris: Vec<Triangle> = {
        use rayon::prelude::*;
        tri_w.par_iter().with_min_len(4096).map(info_of).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let mut tris: Vec<Triangle> = tri_w.iter().map(info_of).collect();
    report.zero_uv_area_triangles = good
        .iter()
        .zip(&tris)
        .filter(|(_, t)| t.group_with_any)
        .map(|(&f, _)| f)
        .collect();

    // 3. neighbours: corners of good triangles bucketed by welded vertex (counting sort,
    // stable, so each bucket lists triangles in ascending order).
    let vcount = positions.len();
    let mut start = vec![0u32; vcount + 1];
    for w in &tri_w {
        for &v in w {
            start[v as usize + 1] += 1;
        }
    }
    for v in 0..vcount {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut corner_of = vec![0u32; 3 * good.len()];
    for (g, w) in tri_w.iter().enumerate() {
        for (k, &v) in w.iter().enumerate() {
            let v = v as usize;
            corner_of[fill[v] as usize] = (3 * g + k) as u32;
            fill[v] += 1;
        }
    }
    drop(fill);
    let any_group_with_any = tris.iter().any(|t| t.group_with_any);
    let (member_of, member_frame) = if any_group_with_any {
        groups_in_triangle_order(&start, &corner_of, &tri_w, &mut tris, positions, normals)
    } else {
        groups_per_fan(&start, corner_of, &tri_w, &tris, positions, normals)
    };

    // Good slot of every triangle (NONE for degenerate and non-finite ones).
    let mut slot_of_face = vec![NONE; face_count];
    for (g, &f) in good.iter().enumerate() {
        slot_of_face[f as usize] = g as u32;
    }
    let frame_of_slot = |slot: usize| {
        let m = member_of[slot];
        (m != NONE).then(|| member_frame[m as usize])
    };

    // 6. degenerate triangles borrow from the first healthy corner at their welded vertex.
    let mut first = Vec::new();
    if !degenerate.is_empty() {
        first = vec![NONE; vcount];
        for (g, w) in tri_w.iter().enumerate() {
            for (k, &v) in w.iter().enumerate() {
                if first[v as usize] == NONE {
                    first[v as usize] = (3 * g + k) as u32;
                }
            }
        }
    }
    let frame_of = |c: usize| {
        let g = slot_of_face[c / 3];
        if g != NONE {
            return frame_of_slot(3 * g as usize + c % 3);
        }
        let src = first.get(welded[indices[c] as usize] as usize).copied()?;
        (src != NONE).then(|| frame_of_slot(src as usize)).flatten()
    };
    // Non-finite triangles get nothing (their slot is NONE and their vertices may have
    // welded with healthy ones; they must not borrow through NaN data).
    let non_finite = &report.non_finite_triangles;
    let frame_of = |c: usize| {
        if slot_of_face[c / 3] == NONE && non_finite.binary_search(&((c / 3) as u32)).is_ok() {
            None
        } else {
            frame_of(c)
        }
    };
    super::frames_from(TangentMethod::MikkTSpace, input, frame_of, report.clone())
}

/// Steps 3–5 in the reference's order: neighbours over all edges, groups found corner by
/// corner in triangle order (so group-with-any triangles take the orientation of the first
/// group to reach them), then every group evaluated. Returns, per good corner slot, the
/// index of its member entry (NONE if no group reached it), and the frame of every entry.
fn groups_in_triangle_order(
    start: &[u32],
    corner_of: &[u32],
    tri_w: &[[u32; 3]],
    tris: &mut [Triangle],
    positions: &[Vec3],
    normals: &[Vec3],
) -> (Vec<u32>, Vec<Vec4>) {
    let vcount = start.len() - 1;
    let mut neighbour = vec![NONE; 3 * tri_w.len()];
    let mut edges: Vec<(u32, u32, bool)> = Vec::new();
    for v in 0..vcount {
        // Edges whose smaller endpoint is v: (other endpoint, slot g*3+e, stored as v→other).
        edges.clear();
        for &c in &corner_of[start[v] as usize..start[v + 1] as usize] {
            let (g, k) = ((c / 3) as usize, (c % 3) as usize);
            // Edge k runs corner k → k+1; edge k+2 runs corner k+2 → k.
            let next = tri_w[g][(k + 1) % 3];
            if next > v as u32 {
                edges.push((next, (3 * g + k) as u32, true));
            }
            let prev = tri_w[g][(k + 2) % 3];
            if prev > v as u32 {
                edges.push((prev, (3 * g + (k + 2) % 3) as u32, false));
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
    drop(edges);

    // 4. groups. `member_of[3g + k]` is the index in `group_members` of corner k of good
    // triangle g (NONE while unassigned).
    let mut member_of = vec![NONE; 3 * tri_w.len()];
    let mut group_start: Vec<u32> = Vec::new();
    let mut group_members: Vec<u32> = Vec::with_capacity(3 * tri_w.len());
    let mut group_vertex: Vec<u32> = Vec::new();
    let mut group_orientation: Vec<bool> = Vec::new();
    let mut stack: Vec<u32> = Vec::new();
    for g in 0..tri_w.len() {
        for k in 0..3 {
            if tris[g].group_with_any || member_of[3 * g + k] != NONE {
                continue;
            }
            let v = tri_w[g][k];
            let orientation = tris[g].orientation_preserving;
            group_start.push(group_members.len() as u32);
            group_vertex.push(v);
            group_orientation.push(orientation);
            member_of[3 * g + k] = group_members.len() as u32;
            group_members.push((3 * g + k) as u32);
            stack.clear();
            for e in [(k + 2) % 3, k] {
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
                member_of[3 * t + i] = group_members.len() as u32;
                group_members.push((3 * t + i) as u32);
                // Pushed in reverse so the edge (i+2) side is explored first, as in the
                // reference's recursion (the set reached does not depend on it).
                for e in [i, (i + 2) % 3] {
                    if neighbour[3 * t + e] != NONE {
                        stack.push(neighbour[3 * t + e]);
                    }
                }
            }
        }
    }
    group_start.push(group_members.len() as u32);
    drop(neighbour);

    // 5. evaluate every group into `member_frame`, aligned with `group_members`.
    let geometry = Geometry {
        tris: &*tris,
        tri_w,
        positions,
        normals,
    };
    let mut member_frame = vec![Vec4::ZERO; group_members.len()];
    let mut slices: Vec<&mut [Vec4]> = Vec::with_capacity(group_vertex.len());
    let mut rest = member_frame.as_mut_slice();
    for id in 0..group_vertex.len() {
        let len = (group_start[id + 1] - group_start[id]) as usize;
        let (head, tail) = rest.split_at_mut(len);
        slices.push(head);
        rest = tail;
    }
    let run = |scratch: &mut Vec<Member>, (id, out): (usize, &mut &mut [Vec4])| {
        let members = &group_members[group_start[id] as usize..group_start[id + 1] as usize];
        let w = if group_orientation[id] { 1.0 } else { -1.0 };
        evaluate_group(members, group_vertex[id], w, &geometry, scratch, out);
    };
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        slices
            .par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .for_each_init(Vec::new, run);
    }
    #[cfg(not(feature = "parallel"))]
    {
        let mut scratch = Vec::new();
        slices
            .iter_mut()
            .enumerate()
            .for_each(|item| run(&mut scratch, item));
    }
    drop(slices);
    (member_of, member_frame)
}

/// Steps 3–5 for meshes without group-with-any triangles, one vertex fan at a time and in
/// parallel. Groups at a vertex only ever cross the edges incident to it, and all the edges
/// of one key {v, x} lie in v's fan, so each fan pairs its own edges (with the reference's
/// greedy rule, in triangle order), floods its groups and evaluates them, writing only its
/// own range of the per-vertex corner list. Without group-with-any triangles the
/// reference's groups do not depend on the order they are found in, so the result is the
/// same. Returns what [`groups_in_triangle_order`] returns.
fn groups_per_fan(
    start: &[u32],
    mut corner_of: Vec<u32>,
    tri_w: &[[u32; 3]],
    tris: &[Triangle],
    positions: &[Vec3],
    normals: &[Vec3],
) -> (Vec<u32>, Vec<Vec4>) {
    let vcount = start.len() - 1;
    let geometry = Geometry {
        tris,
        tri_w,
        positions,
        normals,
    };
    let mut frames = vec![Vec4::ZERO; corner_of.len()];
    // Blocks of vertices with contiguous ranges of the corner list, for the parallel split.
    const BLOCK: usize = 2048;
    let mut blocks: Vec<(usize, &mut [u32], &mut [Vec4])> = Vec::new();
    let (mut slots_rest, mut frames_rest) = (corner_of.as_mut_slice(), frames.as_mut_slice());
    for v0 in (0..vcount).step_by(BLOCK) {
        let v1 = (v0 + BLOCK).min(vcount);
        let len = (start[v1] - start[v0]) as usize;
        let (a, b) = std::mem::take(&mut slots_rest).split_at_mut(len);
        let (c, d) = std::mem::take(&mut frames_rest).split_at_mut(len);
        blocks.push((v0, a, c));
        slots_rest = b;
        frames_rest = d;
    }
    let run = |scratch: &mut FanScratch,
               (v0, slots, out): &mut (usize, &mut [u32], &mut [Vec4])| {
        let v1 = (*v0 + BLOCK).min(vcount);
        let base = start[*v0] as usize;
        for v in *v0..v1 {
            let range = start[v] as usize - base..start[v + 1] as usize - base;
            fan(
                v as u32,
                &mut slots[range.clone()],
                &mut out[range],
                &geometry,
                scratch,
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
    drop(blocks);
    let mut member_of = vec![NONE; 3 * tri_w.len()];
    for (position, &slot) in corner_of.iter().enumerate() {
        member_of[slot as usize] = position as u32;
    }
    (member_of, frames)
}

/// Reusable buffers of [`fan`].
#[derive(Default)]
struct FanScratch {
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
}

/// One vertex fan: `slots` are the good corner slots at welded vertex `v` in ascending
/// order; on return they are reordered group by group and `out` holds their frames.
fn fan(v: u32, slots: &mut [u32], out: &mut [Vec4], geo: &Geometry<'_>, s: &mut FanScratch) {
    let k = slots.len();
    if k == 0 {
        return;
    }
    s.edges.clear();
    for (m, &slot) in slots.iter().enumerate() {
        let (g, i) = ((slot / 3) as usize, (slot % 3) as usize);
        let w = geo.tri_w[g];
        // Edge i runs v → w[i+1]; edge i+2 runs w[i+2] → v.
        s.edges
            .push((w[(i + 1) % 3], (3 * g + i) as u32, true, m as u32));
        s.edges.push((
            w[(i + 2) % 3],
            (3 * g + (i + 2) % 3) as u32,
            false,
            m as u32,
        ));
    }
    // The reference's order within an edge key is by triangle, i.e. by slot.
    s.edges.sort_unstable_by_key(|e| (e.0, e.1));
    s.across.clear();
    s.across.resize(k, [NONE; 2]);
    let side = |out_edge: bool| usize::from(!out_edge);
    for a in 0..s.edges.len() {
        let (x, _, dir_a, m_a) = s.edges[a];
        if s.across[m_a as usize][side(dir_a)] != NONE {
            continue;
        }
        let found = s.edges[a + 1..]
            .iter()
            .take_while(|e| e.0 == x)
            .find(|e| e.2 != dir_a && s.across[e.3 as usize][side(e.2)] == NONE)
            .copied();
        if let Some((_, _, dir_b, m_b)) = found {
            s.across[m_a as usize][side(dir_a)] = m_b;
            s.across[m_b as usize][side(dir_b)] = m_a;
        }
    }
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
        let orientation = geo.tris[(slots[m] / 3) as usize].orientation_preserving;
        s.starts.push(s.ordered.len());
        s.group_of[m] = group;
        s.ordered.push(m as u32);
        s.stack.clear();
        s.stack
            .extend(s.across[m].iter().copied().filter(|&n| n != NONE));
        while let Some(n) = s.stack.pop() {
            let n = n as usize;
            if s.group_of[n] != NONE
                || geo.tris[(slots[n] / 3) as usize].orientation_preserving != orientation
            {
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
    for (dst, &m) in slots.iter_mut().zip(&s.ordered) {
        *dst = s.original[m as usize];
    }
    for gi in 0..s.starts.len() - 1 {
        let (a, b) = (s.starts[gi], s.starts[gi + 1]);
        let members = &slots[a..b];
        let w = if geo.tris[(members[0] / 3) as usize].orientation_preserving {
            1.0
        } else {
            -1.0
        };
        evaluate_group(members, v, w, geo, &mut s.members, &mut out[a..b]);
    }
}

/// What step 5 reads.
struct Geometry<'a> {
    tris: &'a [Triangle],
    tri_w: &'a [[u32; 3]],
    positions: &'a [Vec3],
    normals: &'a [Vec3],
}

/// One member of a group, with what the sums and the threshold need.
#[derive(Clone, Copy, Default)]
struct Member {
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
fn evaluate_group(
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
fn within_60(a: Vec3, b: Vec3) -> bool {
    let d = dot(a, b);
    d > 0.0 && d * d > 0.25 * dot(a, a) * dot(b, b)
}

/// The angle-weighted sum of the members' s that pass `keep`, normalised, with sign `w`.
#[inline]
fn sum_members(list: &[Member], w: f32, keep: impl Fn(&Member) -> bool) -> Vec4 {
    let mut acc = Vec3::ZERO;
    for x in list.iter().filter(|x| !x.group_with_any && keep(x)) {
        acc += x.s * x.angle;
    }
    Vec4::from((normalize_or_keep(acc), w))
}

/// The reference's 180° angular threshold, as a cosine.
const THRESHOLD: f32 = -1.0;
