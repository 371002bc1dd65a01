//! `MikkTSpace`: our implementation of Mikkelsen's algorithm for triangle lists.
//!
//! Morten S. Mikkelsen, "Simulation of Wrinkled Surfaces Revisited", MSc thesis, University
//! of Copenhagen, 2008 (§4), and the reference code mmikk/MikkTSpace. The steps and the
//! floating-point operations follow the reference (`genTangSpaceDefault`, angular threshold
//! 180°) so that results agree with it; the data layout does not:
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
        tri.s = normalize_or_keep(s) * sign;
        tri.t = normalize_or_keep(t) * sign;
        let s_mag = dot(s, s).sqrt() / area_double;
        let t_mag = dot(t, t).sqrt() / area_double;
        if not_zero(s_mag) && not_zero(t_mag) {
            tri.group_with_any = false;
        }
    }
    tri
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

    // 2. classify triangles; `good` lists the healthy ones in triangle order.
    let mut good: Vec<u32> = Vec::with_capacity(face_count);
    let mut degenerate: Vec<u32> = Vec::new();
    for f in 0..face_count {
        if !input.triangle_is_finite(f) {
            report.non_finite_triangles.push(f as u32);
            continue;
        }
        let [a, b, c] = [0, 1, 2].map(|k| positions[indices[3 * f + k] as usize]);
        if a == b || b == c || c == a {
            degenerate.push(f as u32);
        } else {
            good.push(f as u32);
        }
    }
    report.degenerate_triangles = degenerate.clone();
    let info_of = |g: &u32| {
        let f = *g as usize;
        let i = [0, 1, 2].map(|k| indices[3 * f + k] as usize);
        triangle_info(i.map(|i| positions[i]), i.map(|i| uvs[i]))
    };
    #[cfg(feature = "parallel")]
    let mut tris: Vec<Triangle> = {
        use rayon::prelude::*;
        good.par_iter().with_min_len(4096).map(info_of).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let mut tris: Vec<Triangle> = good.iter().map(info_of).collect();
    report.zero_uv_area_triangles = good
        .iter()
        .zip(&tris)
        .filter(|(_, t)| t.group_with_any)
        .map(|(&f, _)| f)
        .collect();

    // Welded vertex of corner k of good triangle g.
    let gv = |g: usize, k: usize| welded[indices[3 * good[g] as usize + k] as usize];

    // 3. neighbours: corners of good triangles bucketed by welded vertex (counting sort,
    // stable, so each bucket lists triangles in ascending order).
    let vcount = positions.len();
    let mut start = vec![0u32; vcount + 1];
    for g in 0..good.len() {
        for k in 0..3 {
            start[gv(g, k) as usize + 1] += 1;
        }
    }
    for v in 0..vcount {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut corner_of = vec![0u32; 3 * good.len()];
    for g in 0..good.len() {
        for k in 0..3 {
            let v = gv(g, k) as usize;
            corner_of[fill[v] as usize] = (3 * g + k) as u32;
            fill[v] += 1;
        }
    }
    drop(fill);
    let mut neighbour = vec![NONE; 3 * good.len()];
    let mut edges: Vec<(u32, u32, bool)> = Vec::new();
    for v in 0..vcount {
        // Edges whose smaller endpoint is v: (other endpoint, slot g*3+e, stored as v→other).
        edges.clear();
        for &c in &corner_of[start[v] as usize..start[v + 1] as usize] {
            let (g, k) = ((c / 3) as usize, (c % 3) as usize);
            // Edge k runs corner k → k+1; edge k+2 runs corner k+2 → k.
            let next = gv(g, (k + 1) % 3);
            if next > v as u32 {
                edges.push((next, (3 * g + k) as u32, true));
            }
            let prev = gv(g, (k + 2) % 3);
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

    // 4. groups. `group_of[3g + k]` is the group of corner k of good triangle g.
    let mut group_of = vec![NONE; 3 * good.len()];
    let mut group_start: Vec<u32> = Vec::new();
    let mut group_members: Vec<u32> = Vec::new();
    let mut group_vertex: Vec<u32> = Vec::new();
    let mut group_orientation: Vec<bool> = Vec::new();
    let mut stack: Vec<u32> = Vec::new();
    let corner_with = |g: usize, v: u32| (0..3).find(|&k| gv(g, k) == v);
    for g in 0..good.len() {
        for k in 0..3 {
            if tris[g].group_with_any || group_of[3 * g + k] != NONE {
                continue;
            }
            let id = group_vertex.len() as u32;
            let v = gv(g, k);
            let orientation = tris[g].orientation_preserving;
            group_start.push(group_members.len() as u32);
            group_vertex.push(v);
            group_orientation.push(orientation);
            group_members.push((3 * g + k) as u32);
            group_of[3 * g + k] = id;
            stack.clear();
            for e in [(k + 2) % 3, k] {
                if neighbour[3 * g + e] != NONE {
                    stack.push(neighbour[3 * g + e]);
                }
            }
            while let Some(t) = stack.pop() {
                let t = t as usize;
                let Some(i) = corner_with(t, v) else {
                    continue;
                };
                if group_of[3 * t + i] != NONE {
                    continue;
                }
                if tris[t].group_with_any && (0..3).all(|j| group_of[3 * t + j] == NONE) {
                    // The first group to reach a group-with-any triangle sets its orientation.
                    tris[t].orientation_preserving = orientation;
                }
                if tris[t].orientation_preserving != orientation {
                    continue;
                }
                group_members.push((3 * t + i) as u32);
                group_of[3 * t + i] = id;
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

    // 5. evaluate every group into `member_tangent`, aligned with `group_members`.
    let corner = |g: usize, k: usize| {
        let vi = indices[3 * good[g] as usize + k] as usize;
        (gv(g, k), positions[vi], normals[vi])
    };
    let mut member_tangent = vec![Vec3::ZERO; group_members.len()];
    let mut slices: Vec<&mut [Vec3]> = Vec::with_capacity(group_vertex.len());
    let mut rest = member_tangent.as_mut_slice();
    for id in 0..group_vertex.len() {
        let len = (group_start[id + 1] - group_start[id]) as usize;
        let (head, tail) = rest.split_at_mut(len);
        slices.push(head);
        rest = tail;
    }
    let run = |(id, out): (usize, &mut &mut [Vec3])| {
        let members = &group_members[group_start[id] as usize..group_start[id + 1] as usize];
        evaluate_group(members, group_vertex[id], &tris, &corner, out);
    };
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        slices
            .par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .for_each(run);
    }
    #[cfg(not(feature = "parallel"))]
    slices.iter_mut().enumerate().for_each(run);
    drop(slices);

    // Per-corner output.
    let mut corners: Vec<Option<Vec4>> = vec![None; indices.len()];
    for id in 0..group_vertex.len() {
        let w = if group_orientation[id] { 1.0 } else { -1.0 };
        for m in group_start[id] as usize..group_start[id + 1] as usize {
            let slot = group_members[m] as usize;
            let (g, k) = (slot / 3, slot % 3);
            corners[3 * good[g] as usize + k] = Some(Vec4::from((member_tangent[m], w)));
        }
    }

    // 6. degenerate triangles borrow from the first healthy corner at their welded vertex.
    if !degenerate.is_empty() {
        let mut first = vec![NONE; vcount];
        for (g, &f) in good.iter().enumerate() {
            for k in 0..3 {
                let v = gv(g, k) as usize;
                if first[v] == NONE {
                    first[v] = 3 * f + k as u32;
                }
            }
        }
        for &f in &degenerate {
            for k in 0..3 {
                let c = 3 * f as usize + k;
                let src = first[welded[indices[c] as usize] as usize];
                if src != NONE {
                    corners[c] = corners[src as usize];
                }
            }
        }
    }
    super::frames_from_corners(TangentMethod::MikkTSpace, input, corners, report)
}

/// Step 5 for one group around welded vertex `v`. `members` are corner slots `3g + k`;
/// `out[m]` receives the tangent of member `m`. `corner(g, k)` gives the welded vertex,
/// position and normal of corner k of good triangle g.
///
/// As in the reference, each member's *subgroup* is the members whose projected s and t
/// both make a cosine above the threshold (−1 for 180°) with its own, plus group-with-any
/// members; the subgroup's angle-weighted sum is the member's tangent. With the 180°
/// threshold only exactly opposite derivatives separate, so the common case — every pair
/// passes and the whole group is one subgroup — is detected first and evaluated once.
fn evaluate_group(
    members: &[u32],
    v: u32,
    tris: &[Triangle],
    corner: &impl Fn(usize, usize) -> (u32, Vec3, Vec3),
    out: &mut [Vec3],
) {
    let tri = |m: u32| (m / 3) as usize;
    let n = corner(tri(members[0]), (members[0] % 3) as usize).2;
    let projected = |g: usize| {
        (
            normalize_or_keep(project(tris[g].s, n)),
            normalize_or_keep(project(tris[g].t, n)),
        )
    };
    let joins = |a: usize, b: usize, pa: (Vec3, Vec3), pb: (Vec3, Vec3)| {
        tris[a].group_with_any
            || tris[b].group_with_any
            || a == b
            || (dot(pa.0, pb.0) > THRESHOLD && dot(pa.1, pb.1) > THRESHOLD)
    };
    let mut sorted: Vec<u32> = members.iter().map(|&m| m / 3).collect();
    sorted.sort_unstable();
    let one_subgroup = members.len() <= 1 || {
        let p: Vec<(Vec3, Vec3)> = sorted.iter().map(|&g| projected(g as usize)).collect();
        (0..sorted.len()).all(|a| {
            (a + 1..sorted.len()).all(|b| joins(sorted[a] as usize, sorted[b] as usize, p[a], p[b]))
        })
    };
    if one_subgroup {
        out.fill(sum_subgroup(&sorted, v, tris, corner));
        return;
    }
    // Rare: distinct subgroups, each evaluated once.
    let mut cache: Vec<(Vec<u32>, Vec3)> = Vec::new();
    for (m, &member) in members.iter().enumerate() {
        let a = tri(member);
        let pa = projected(a);
        let sub: Vec<u32> = sorted
            .iter()
            .copied()
            .filter(|&b| joins(a, b as usize, pa, projected(b as usize)))
            .collect();
        out[m] = match cache.iter().find(|(s, _)| *s == sub) {
            Some(&(_, t)) => t,
            None => {
                let t = sum_subgroup(&sub, v, tris, corner);
                cache.push((sub, t));
                t
            }
        };
    }
}

/// The reference's 180° angular threshold, as a cosine.
const THRESHOLD: f32 = -1.0;

/// The angle-weighted, projected sum of the subgroup's s, in ascending triangle order.
fn sum_subgroup(
    sorted: &[u32],
    v: u32,
    tris: &[Triangle],
    corner: &impl Fn(usize, usize) -> (u32, Vec3, Vec3),
) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for &f in sorted {
        let f = f as usize;
        if tris[f].group_with_any {
            continue;
        }
        let Some(i) = (0..3).find(|&k| corner(f, k).0 == v) else {
            continue;
        };
        let (_, p1, n) = corner(f, i);
        let p0 = corner(f, (i + 1) % 3).1;
        let p2 = corner(f, (i + 2) % 3).1;
        let e0 = normalize_or_keep(project(p0 - p1, n));
        let e1 = normalize_or_keep(project(p2 - p1, n));
        let cos = dot(e0, e1).clamp(-1.0, 1.0);
        // f64 acos, rounded: what the reference does to match the C library's acosf.
        let angle = (cos as f64).acos() as f32;
        sum += normalize_or_keep(project(tris[f].s, n)) * angle;
    }
    normalize_or_keep(sum)
}
