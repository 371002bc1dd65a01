//! `MikkTSpace`: our implementation of Mikkelsen's algorithm for triangle lists.
//!
//! Morten S. Mikkelsen, "Simulation of Wrinkled Surfaces Revisited", MSc thesis, University
//! of Copenhagen, 2008 (§4), and the reference code mmikk/MikkTSpace. The steps and the
//! floating-point operations follow the reference (`genTangSpaceDefault`, angular threshold
//! 180°) so that results agree with it — except `acos`, which is a polynomial
//! (`fast_acos`) instead of the C library's f64 acos, moving results by about 10⁻⁵° —
//! while the data layout does not:
//!
//! 1. **Weld** corners whose position, normal and UV are bit-identical (−0 = +0), with
//!    open-addressing hashes over partitions of the vertices (split by hash, each small
//!    enough for its table to stay in cache) instead of the reference's recursive bucket
//!    split. A welded vertex is named by its lowest original index.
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
//!    A fan computes each projected unit edge once, for both corners that share it (the
//!    same operations on the same bits, so the same result). Each frame is stored once
//!    per group, and each corner keeps its frame's index, written by its own fan.
//!    The 180° threshold's subgroups are found in O(k) when every member lies within 60° of
//!    the first (then every pair passes), pairwise as in the reference otherwise.
//! 6. **Degenerate triangles** copy the frame of the first healthy corner at the same
//!    welded vertex; what remains without a frame falls back to the T of
//!    [`super::basis::frame_from_normal`] with w = −1, the orientation the C reference
//!    writes where it has no frame, and is reported.
//!
//! A *clean* mesh (all finite, nothing welds: most meshes) takes the direct path
//! (`direct`), which keeps no per-triangle table, solves each fan alone and writes each
//! vertex's frame straight into the result, but for the fans that hold a group-with-any
//! triangle, which it solves afterwards in the reference's triangle order
//! (`group_with_any`); the same bits as the general path described above. Its weld test,
//! buckets and fan pass run as the copy compiled for the CPU (AVX2 where it has it: see
//! `super::cpu`), with the same bits as the baseline copy.
//!
//! The output is per corner, so a vertex whose corners land in different groups is split
//! (never written back through the old index list, which would let the last corner win).
//! w = +1 where the group is orientation-preserving in the v-up UV convention; that is
//! glTF's sign for bitangent = cross(N, T)·w.
//!
//! Differences from the reference, all outside clean meshes: triangles with a NaN or
//! infinity are excluded (the reference gives them unspecified values); a group whose sum
//! is zero falls back to the basis frame with the group's w (the reference returns a zero
//! tangent); the reference's edge sort has an off-by-one (mmikk/MikkTSpace issue 5) that
//! can leave a few edges at its largest welded vertex unpaired, which we do not reproduce.

mod direct;
mod evaluate;
mod group_with_any;
mod groups;
mod weld;

use glam::{Vec2, Vec3, Vec4};

use super::assemble::Fallback;
use super::cpu::Cpu;
use super::{Prepared, TangentFrames, TangentMethod, TangentReport, UvReader};
use crate::mesh::{NEXT_CORNER, PREV_CORNER};

pub(super) const NONE: u32 = u32::MAX;

/// The far ends of the outgoing and the incoming edge of corner `i` (0, 1 or 2) of the
/// triangle with vertices `w`: `(w[NEXT_CORNER[i]], w[PREV_CORNER[i]])`. Looked up, not
/// branched on: which corner of its triangle a fan's member is, is random.
#[inline(always)]
pub(super) fn edge_ends(w: [u32; 3], i: usize) -> (u32, u32) {
    (w[NEXT_CORNER[i]], w[PREV_CORNER[i]])
}

/// Each count replaced by the sum of the counts up to and including it (the bucket ends
/// of a counting sort). The running sum is kept in a register: adding each count to the
/// entry stored just before waits for that store, a serial chain through memory.
#[inline]
pub(super) fn running_sum(counts: &mut [u32]) {
    let mut sum = 0;
    for c in counts {
        sum += *c;
        *c = sum;
    }
}

/// The reference's `NotZero`: |x| > FLT_MIN.
#[inline]
pub(super) fn not_zero(x: f32) -> bool {
    x.abs() > f32::MIN_POSITIVE
}

/// The reference's `Normalize`-if-not-zero: leaves a vector whose components are all
/// ≤ FLT_MIN in magnitude untouched, otherwise multiplies by the reciprocal length.
#[inline]
pub(super) fn normalize_or_keep(v: Vec3) -> Vec3 {
    if not_zero(v.x) || not_zero(v.y) || not_zero(v.z) {
        v * dot(v, v).sqrt().recip()
    } else {
        v
    }
}

/// Left-to-right dot product, the reference's operation order.
#[inline]
pub(super) fn dot(a: Vec3, b: Vec3) -> f32 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// `v − (n·v)·n`, the projection on the plane of the unit normal `n` (the scalar form of
/// the lanes of step 5, which are tested against it).
#[inline]
pub(super) fn project(v: Vec3, n: Vec3) -> Vec3 {
    v - dot(n, v) * n
}

/// Per-triangle data of step 2.
#[derive(Clone, Copy, Default)]
pub(super) struct Triangle {
    /// Unit ∂P/∂u times the orientation sign (zero when the UV area is zero).
    pub(super) s: Vec3,
    /// Unit ∂P/∂v times the orientation sign (zero when the UV area is zero).
    pub(super) t: Vec3,
    pub(super) orientation_preserving: bool,
    pub(super) group_with_any: bool,
}

#[inline(always)]
pub(super) fn triangle_info(p: [Vec3; 3], tx: [Vec2; 3]) -> Triangle {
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
#[inline(always)]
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

/// Step 2's result: the healthy triangles in triangle order (*good* triangle `g` is
/// triangle `slot_of_face⁻¹(g)`) with their corners' welded vertices (welded vertices
/// share position and normal bits, so these also address those) and their data, and the
/// degenerate ones.
struct Classified {
    slot_of_face: SlotOfFace,
    tri_w: Vec<[u32; 3]>,
    tris: Vec<Triangle>,
    degenerate: Vec<u32>,
}

/// Each triangle's good slot: `None` where every triangle is good (slot = triangle, the
/// common case, which needs no table), otherwise a table with NONE for the degenerate and
/// non-finite triangles.
type SlotOfFace = Option<Vec<u32>>;

/// Step 2: sorts triangles into non-finite (reported), degenerate and healthy ones, and
/// computes the healthy ones' data (in parallel).
fn classify(
    input: &Prepared<'_>,
    uvs: &[Vec2],
    welded: &[u32],
    report: &mut TangentReport,
) -> Classified {
    let positions = &*input.positions;
    let indices = input.indices;
    let face_count = indices.len() / 3;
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
    let tris: Vec<Triangle> = {
        use rayon::prelude::*;
        tri_w.par_iter().with_min_len(4096).map(info_of).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let tris: Vec<Triangle> = tri_w.iter().map(info_of).collect();
    report.zero_uv_area_triangles = good
        .iter()
        .zip(&tris)
        .filter(|(_, t)| t.group_with_any)
        .map(|(&f, _)| f)
        .collect();
    let slot_of_face = (good.len() != face_count).then(|| {
        let mut slot_of_face = vec![NONE; face_count];
        for (g, &f) in good.iter().enumerate() {
            slot_of_face[f as usize] = g as u32;
        }
        slot_of_face
    });
    Classified {
        slot_of_face,
        tri_w,
        tris,
        degenerate,
    }
}

/// The corners of the healthy triangles bucketed by welded vertex (a stable counting
/// sort, so each bucket lists triangles in ascending order): bucket `v` is
/// `corner_of[start[v]..start[v + 1]]`, each entry a corner slot `3g + k`.
fn corner_buckets(tri_w: &[[u32; 3]], vertex_count: usize) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; vertex_count + 1];
    for w in tri_w {
        for &v in w {
            start[v as usize + 1] += 1;
        }
    }
    running_sum(&mut start);
    let mut fill = start.clone();
    let mut corner_of = vec![0u32; 3 * tri_w.len()];
    for (g, w) in tri_w.iter().enumerate() {
        for (k, &v) in w.iter().enumerate() {
            let v = v as usize;
            corner_of[fill[v] as usize] = (3 * g + k) as u32;
            fill[v] += 1;
        }
    }
    (start, corner_of)
}

/// Steps 1–5's result, from which every corner's frame is read (step 6 included).
struct Solved<'a> {
    input: &'a Prepared<'a>,
    welded: Vec<u32>,
    frames: groups::Frames,
    slot_of_face: SlotOfFace,
    /// Per welded vertex, its first healthy corner slot (empty without degenerate
    /// triangles).
    first: Vec<u32>,
    report: TangentReport,
}

impl Solved<'_> {
    /// Corner `c`'s frame; `None` where the method has none (the caller falls back).
    fn frame_of(&self, c: usize) -> Option<Vec4> {
        // The welded vertex of corner c (for a good triangle, its `tri_w` entry).
        let v = self.welded[self.input.indices[c] as usize];
        let g = match &self.slot_of_face {
            None => (c / 3) as u32,
            Some(table) => table[c / 3],
        };
        if g != NONE {
            return self.frames.get(3 * g as usize + c % 3, v);
        }
        // Non-finite triangles get nothing (their slot is NONE and their vertices may have
        // welded with healthy ones; they must not borrow through NaN data).
        if self
            .report
            .non_finite_triangles
            .binary_search(&((c / 3) as u32))
            .is_ok()
        {
            return None;
        }
        // 6. Degenerate triangles borrow from the first healthy corner at their welded
        // vertex.
        let src = self.first.get(v as usize).copied()?;
        (src != NONE)
            .then(|| self.frames.get(src as usize, v))
            .flatten()
    }
}

/// Steps 1–5 (and what step 6 needs).
fn solve<'a>(input: &'a Prepared<'a>) -> Solved<'a> {
    solve_with(input, groups::SMALL_FAN)
}

/// [`solve`], with fans of at most `small_fan` corners on the sort-free pairing path.
fn solve_with<'a>(input: &'a Prepared<'a>, small_fan: usize) -> Solved<'a> {
    let positions = &*input.positions;
    let normals = input.normals;
    let mut report = TangentReport::default();
    // 1. weld
    let uvs = input.v_up_uvs();
    let reader = UvReader::v_up(&uvs);
    let welded = weld::weld(positions, normals, reader);
    // 2. classify
    let Classified {
        slot_of_face,
        tri_w,
        mut tris,
        degenerate,
    } = classify(input, &uvs, &welded, &mut report);
    // 3–5. neighbours, groups, evaluation.
    let vcount = positions.len();
    let (start, corner_of) = corner_buckets(&tri_w, vcount);
    let any_group_with_any = tris.iter().any(|t| t.group_with_any);
    let frames = if any_group_with_any {
        groups::groups_in_triangle_order(&start, &corner_of, &tri_w, &mut tris, positions, normals)
    } else {
        groups::groups_per_fan(
            &start, corner_of, &tri_w, &tris, positions, normals, small_fan,
        )
    };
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
    Solved {
        input,
        welded,
        frames,
        slot_of_face,
        first,
        report,
    }
}

/// Runs the method. See the module documentation: a clean mesh takes the direct path
/// (`direct`), any other the general one; both give the same bits.
pub(crate) fn generate(input: &Prepared<'_>) -> TangentFrames {
    direct::generate(input, groups::SMALL_FAN, Cpu::detected())
        .unwrap_or_else(|| generate_general(input))
}

/// [`generate`] on the general path, for any mesh.
fn generate_general(input: &Prepared<'_>) -> TangentFrames {
    let solved = solve(input);
    let report = solved.report.clone();
    super::frames_from(
        TangentMethod::MikkTSpace,
        input,
        |c| solved.frame_of(c),
        Fallback::MikkTSpace,
        report,
    )
}

/// Runs the method and returns one frame per corner (`3·t + k` for corner `k` of triangle
/// `t`), without splitting vertices: for callers who re-index themselves, as
/// meshoptimizer's `generate_tangents` offers. The frames are the ones [`generate`] writes
/// (bit for bit), fallbacks included; the report is [`generate`]'s but for
/// `unreferenced_vertices`, which stays 0 (there is no per-vertex output to give them).
pub(crate) fn generate_corners(input: &Prepared<'_>) -> (Vec<Vec4>, TangentReport) {
    if let Some(frames) = direct::generate(input, groups::SMALL_FAN, Cpu::detected()) {
        // The direct path's vertices, read per corner (a clean mesh splits few).
        let mut corners: Vec<Vec4> = input
            .indices
            .iter()
            .map(|&v| frames.tangents[v as usize])
            .collect();
        for r in &frames.remapped {
            corners[r.corner as usize] = frames.tangents[r.vertex as usize];
        }
        let report = TangentReport {
            unreferenced_vertices: 0,
            ..frames.report
        };
        return (corners, report);
    }
    generate_corners_general(input)
}

/// [`generate_corners`] on the general path, for any mesh.
fn generate_corners_general(input: &Prepared<'_>) -> (Vec<Vec4>, TangentReport) {
    let solved = solve(input);
    let mut report = solved.report.clone();
    let corners = super::corners_from(
        input,
        |c| solved.frame_of(c),
        Fallback::MikkTSpace,
        &mut report,
    );
    (corners, report)
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3};

    use super::super::Prepared;
    use super::{edge_ends, groups, running_sum, solve_with};
    use crate::mesh::{MeshView, NEXT_CORNER, PREV_CORNER, UvConvention};
    use crate::tangents::TangentMethod;

    /// The tests' meshes: positions, normals, UVs, indices.
    pub(super) type Mesh = (Vec<Vec3>, Vec<Vec3>, Vec<Vec2>, Vec<u32>);

    /// `mesh` as a view with UVs of `convention`.
    pub(super) fn view(mesh: &Mesh, convention: UvConvention) -> MeshView<'_> {
        let (p, n, uv, idx) = mesh;
        MeshView {
            positions: p,
            normals: n,
            uvs: uv,
            indices: idx,
            uv_convention: convention,
        }
    }

    /// A disc of `n` triangles around one centre vertex (a fan of `n` corners there), its
    /// UVs mirrored on every third sector so the fan holds several groups of both
    /// orientations, and one extra triangle on the edge to vertex 1 (a non-manifold edge).
    pub(super) fn disc(n: usize) -> Mesh {
        let mut p = vec![Vec3::ZERO];
        let mut uv = vec![Vec2::splat(0.5)];
        for i in 0..n {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            p.push(Vec3::new(a.cos(), a.sin(), 0.1 * (3.0 * a).sin()));
            let mirror = if (i / 3) % 2 == 0 { 1.0 } else { -1.0 };
            uv.push(Vec2::new(0.5 + 0.5 * mirror * a.cos(), 0.5 + 0.5 * a.sin()));
        }
        // The extra triangle comes first: its edge 0 → 1 takes the pairing with the last
        // sector's 1 → 0, and sector 0's own 0 → 1 must find that edge already taken.
        p.push(Vec3::new(0.5, 0.5, 0.7));
        uv.push(Vec2::new(0.9, 0.1));
        let mut idx = vec![0, 1, n as u32 + 1];
        for i in 0..n as u32 {
            idx.extend_from_slice(&[0, 1 + i, 1 + (i + 1) % n as u32]);
        }
        let normals = vec![Vec3::Z; p.len()];
        (p, normals, uv, idx)
    }

    /// The corner rotation, by hand: in the triangle (10, 20, 30), corner 0's edges run
    /// 10 → 20 and 30 → 10, corner 1's 20 → 30 and 10 → 20, corner 2's 30 → 10 and
    /// 20 → 30; and NEXT_CORNER and PREV_CORNER undo each other.
    /// Hand-worked: each entry becomes the sum up to and including it; empty and zero
    /// counts stay as they are.
    #[test]
    fn running_sum_adds_up_to_each_entry() {
        let mut counts = [3, 0, 2, 5, 0];
        running_sum(&mut counts);
        assert_eq!(counts, [3, 3, 5, 10, 10]);
        let mut none: [u32; 0] = [];
        running_sum(&mut none);
        let mut zeros = [0u32; 3];
        running_sum(&mut zeros);
        assert_eq!(zeros, [0; 3]);
    }

    #[test]
    fn edge_ends_follow_the_winding() {
        let w = [10, 20, 30];
        assert_eq!(edge_ends(w, 0), (20, 30));
        assert_eq!(edge_ends(w, 1), (30, 10));
        assert_eq!(edge_ends(w, 2), (10, 20));
        for i in 0..3 {
            assert_eq!(
                (PREV_CORNER[NEXT_CORNER[i]], NEXT_CORNER[PREV_CORNER[i]]),
                (i, i)
            );
            assert_ne!(NEXT_CORNER[i], i);
        }
    }

    /// The sort-free pairing of small fans and the sorting one give the same bits, on fans
    /// of every size up to the small-fan limit and past it.
    #[test]
    fn small_fan_path_equals_the_sorting_path() {
        for n in [3, 5, 8, 13, 31, 32, 33, 40] {
            let mesh = disc(n);
            let idx = &mesh.3;
            let input = Prepared::new(
                view(&mesh, UvConvention::BottomLeft),
                TangentMethod::MikkTSpace,
                true,
            )
            .expect("valid");
            let small = solve_with(&input, groups::SMALL_FAN);
            let sorting = solve_with(&input, 0);
            for c in 0..idx.len() {
                let bits = |f: Option<glam::Vec4>| f.map(|f| f.to_array().map(f32::to_bits));
                assert_eq!(
                    bits(small.frame_of(c)),
                    bits(sorting.frame_of(c)),
                    "n {n}, corner {c}"
                );
            }
            let negative = (0..idx.len()).filter(|&c| small.frame_of(c).is_some_and(|f| f.w < 0.0));
            assert!(negative.count() > 0, "n {n}: both orientations");
        }
    }
}
