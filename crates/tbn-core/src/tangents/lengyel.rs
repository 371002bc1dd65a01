//! `Lengyel`: the seed's accumulation done right.
//!
//! Eric Lengyel, "Computing Tangent Space Basis Vectors for an Arbitrary Mesh" (2001), and
//! *Mathematics for 3D Game Programming and Computer Graphics*, §7.8.3:
//! per-face ∂P/∂u and ∂P/∂v from the 2×2 uv system, accumulated per vertex with a
//! [`FaceWeighting`], Gram-Schmidt `T' = normalize(T − (N·T)·N)`, and the handedness
//! `w = sign((N × T')·B)` kept from the accumulated B, so B = cross(N, T')·w points along
//! +v (v up) as glTF requires.
//!
//! Beyond the paper: faces of opposite UV orientation (mirrored islands) are accumulated
//! separately at a vertex they share, so their T and B do not cancel; such a vertex is
//! split in the output. Each face's derivatives are normalised before weighting, so
//! `Uniform` means one vote per face. Faces whose UVs span no area contribute nothing and
//! are reported; their corners borrow the vertex's frame, or fall back to
//! [`super::basis::frame_from_normal`] when the vertex has none.

use glam::{DVec3, Vec3, Vec4};

use super::assemble::{Fallback, Splitter, cleaned, corner_frame, fill_missing, finish};
use super::cpu::{Cpu, for_cpu, prefetch_at};
use super::face_derivatives::{FaceDerivatives, FaceLanes, solve, solve_chunk};
use super::index_hash::IndexMap;
use super::lanes;
use super::locality;
use super::vector::{Real, Sums, Vector, uv};
use super::{FaceWeighting, Precision, Prepared, TangentFrames, TangentMethod, TangentReport};

pub(crate) fn generate(
    input: &Prepared<'_>,
    weighting: FaceWeighting,
    precision: Precision,
) -> TangentFrames {
    let normals = input.normals;
    let prefetch = locality::prefetch_pays(input.indices, input.positions.len());
    match precision {
        Precision::F32 => generate_f32(Cpu::detected(), input, weighting, prefetch),
        Precision::F64 => {
            let per_vertex = |t_sums: Vec<DVec3>, b_sums: &[DVec3], tag: &[u8]| {
                let mut missing = false;
                let tangents = (0..t_sums.len())
                    .map(|v| {
                        let slot = Slot {
                            t: t_sums[v],
                            b: b_sums[v],
                        };
                        let f = (tag[v] != 0).then(|| slot_frame(&slot, normals[v]));
                        f.flatten().and_then(cleaned).unwrap_or_else(|| {
                            missing = true;
                            Vec4::NAN
                        })
                    })
                    .collect();
                (tangents, missing)
            };
            // One copy of the pass with prefetching and one without, so that the common
            // case runs the pass as it was, without a test per chunk.
            if prefetch {
                run::<DVec3, true>(input, weighting, NoBatch, per_vertex)
            } else {
                run::<DVec3, false>(input, weighting, NoBatch, per_vertex)
            }
        }
    }
}

/// The f32 method (its hot loops vectorised in lanes), inlined into each copy of
/// [`generate_f32`]: its pass with prefetching where `prefetch`, else the one without (one
/// copy of each, so that the common case runs no test per chunk).
#[inline(always)]
fn f32_frames(input: &Prepared<'_>, weighting: FaceWeighting, prefetch: bool) -> TangentFrames {
    if prefetch {
        f32_frames_with::<true>(input, weighting)
    } else {
        f32_frames_with::<false>(input, weighting)
    }
}

/// [`f32_frames`], prefetching where `PREFETCH`.
#[inline(always)]
fn f32_frames_with<const PREFETCH: bool>(
    input: &Prepared<'_>,
    weighting: FaceWeighting,
) -> TangentFrames {
    let normals = input.normals;
    let batch_faces = InLanes {
        input,
        weighting,
        lanes: FaceLanes::default(),
    };
    // Each closure is inlined where it is passed, so into the CPU's copy (see `for_cpu`):
    // one called out of line would run the build's baseline instructions.
    run::<Vec3, PREFETCH>(
        input,
        weighting,
        batch_faces,
        #[inline(always)]
        |t_sums, b_sums, tag| {
            lanes::per_vertex(
                t_sums,
                // In place, eight vertices at a time: the bits of `slot_frame`, faster.
                #[inline(always)]
                |sums: &[Vec4], base: usize| {
                    let n = lanes::gather(normals, base);
                    let st = lanes::gather_xyz(sums, base);
                    let sb = lanes::gather(b_sums, base);
                    let t = lanes::normalize_or_zero(&lanes::reject(&st, &n));
                    let d = lanes::dot(&lanes::cross(&n, &t), &sb);
                    (t, d.map(|d| if d < 0.0 { -1.0 } else { 1.0 }))
                },
                #[inline(always)]
                |v, t| {
                    let slot = Slot {
                        t: t.truncate(),
                        b: b_sums[v],
                    };
                    (tag[v] != 0).then(|| slot_frame(&slot, normals[v]))?
                },
            )
        },
    )
}

for_cpu! {
    /// [`f32_frames`] as `cpu`'s copy (the same bits on every copy).
    fn generate_f32(
        input: &Prepared<'_>,
        weighting: FaceWeighting,
        prefetch: bool,
    ) -> TangentFrames = f32_frames;
}

/// What [`run`] gives each full chunk of finite triangles first: `terms(first, terms,
/// weights, report)` computes the chunk's terms and final weights (as [`terms_in_lanes`],
/// angles for angle weighting) or declines it (false), and the per-face loop takes it. A
/// trait, not a closure, so that its method is inlined where [`run`] is (into the CPU's
/// copy, see [`for_cpu`]).
trait Batch<V: Vector> {
    fn terms(
        &mut self,
        first: usize,
        terms: &mut Vec<Term<V>>,
        weights: &mut Weights<V>,
        report: &mut TangentReport,
    ) -> bool;
}

/// The [`Batch`] that declines every chunk: the per-face loop alone.
struct NoBatch;

impl<V: Vector> Batch<V> for NoBatch {
    #[inline(always)]
    fn terms(
        &mut self,
        _: usize,
        _: &mut Vec<Term<V>>,
        _: &mut Weights<V>,
        _: &mut TangentReport,
    ) -> bool {
        false
    }
}

/// The [`Batch`] of f32: [`terms_in_lanes`].
struct InLanes<'a> {
    input: &'a Prepared<'a>,
    weighting: FaceWeighting,
    lanes: FaceLanes,
}

impl Batch<Vec3> for InLanes<'_> {
    #[inline(always)]
    fn terms(
        &mut self,
        first: usize,
        terms: &mut Vec<Term<Vec3>>,
        weights: &mut Weights<Vec3>,
        report: &mut TangentReport,
    ) -> bool {
        let (input, weighting) = (self.input, self.weighting);
        terms_in_lanes(
            input,
            weighting,
            first,
            &mut self.lanes,
            terms,
            weights,
            report,
        )
    }
}

/// Accumulated T and B for one (vertex, orientation).
#[derive(Clone, Copy)]
struct Slot<V> {
    t: V,
    b: V,
}

/// A vertex's orientations, one byte each: 0 while no face with a UV derivative touched
/// it, else `1 + side` of the first such face (whose sums the dense arrays hold), plus
/// [`OTHER`] once a face of the other side touched it too (whose sums are in the overflow
/// map: mirror seams are rare, so most vertices need one orientation's sums).
const OTHER: u8 = 4;

/// Triangle `f`'s derivatives, computed as the accumulation loop computes them, or `None`
/// for a non-finite triangle or one whose UVs span no area.
#[inline]
fn derivatives<V: Vector>(input: &Prepared<'_>, f: usize) -> Option<FaceDerivatives<V>> {
    if !input.triangle_is_finite(f) {
        return None;
    }
    let i = &input.indices[3 * f..3 * f + 3];
    let p = [0, 1, 2].map(|k| V::from_vec3(input.positions[i[k] as usize]));
    solve(p, [0, 1, 2].map(|k| uv::<V>(input.uv(i[k] as usize))))
}

/// Orientation side of a face: 0 where the UV mapping keeps it, 1 where it is mirrored.
#[inline]
fn side<V: Vector>(d: &FaceDerivatives<V>) -> usize {
    usize::from(d.det < V::S::ZERO)
}

/// The weights of corners 0, 1, 2 of a face at `p`, whose doubled area is `area2`; for
/// angle weighting the cosines of the corner angles, which [`run`] turns into angles for
/// eight faces at once ([`Real::acos_clamped_all`]). The edges are normalised once each:
/// the edges leaving corners 1 and 2 are the negated edges from corner 0, and negation is
/// exact, so the cosines are those of normalising both edges at every corner.
#[inline]
fn weights_or_cosines<V: Vector>(weighting: FaceWeighting, p: [V; 3], area2: V::S) -> [V::S; 3] {
    match weighting {
        FaceWeighting::Uniform => [V::S::ONE; 3],
        FaceWeighting::Area => [area2; 3],
        FaceWeighting::Angle => {
            let e01 = (p[1] - p[0]).normalize_or_zero();
            let e02 = (p[2] - p[0]).normalize_or_zero();
            let e12 = (p[2] - p[1]).normalize_or_zero();
            [e01.dot(e02), -e12.dot(e01), e02.dot(e12)]
        }
    }
}

/// A face's contribution to its corners' sums: vertices, orientation (`1 + side`) and
/// unit ∂P/∂u, ∂P/∂v.
struct Term<V> {
    i: [usize; 3],
    s: u8,
    t: V,
    b: V,
}

/// The frame of one slot at a vertex of normal `n`: Gram-Schmidt, and the handedness
/// from the accumulated B, `w = sign((N × T')·B)`.
fn slot_frame<V: Vector>(slot: &Slot<V>, n: Vec3) -> Option<Vec4> {
    let normal = V::from_vec3(n);
    let t = (slot.t - normal * normal.dot(slot.t)).normalize_or_zero();
    let w = if normal.cross(t).dot(slot.b) < V::S::ZERO {
        -1.0
    } else {
        1.0
    };
    let t = t.to_vec3();
    (t.length_squared() > 0.0).then(|| Vec4::from((t, w)))
}

/// One chunk's weights, per term and corner (for angle weighting, the per-face loop's
/// cosines until [`run`] turns them into angles; a batch gives angles).
type Weights<V> = [[<V as Vector>::S; 3]; lanes::LANES];

/// The terms, weights (the corner angles for angle weighting) and report entries of the
/// [`lanes::LANES`] finite triangles from `first`, eight at a time: lane by lane the
/// operations of [`run`]'s per-face loop in f32, in the same order and the same face order,
/// so the same bits and the same report (see [`solve_chunk`]). Always takes the chunk.
#[inline(always)]
fn terms_in_lanes(
    input: &Prepared<'_>,
    weighting: FaceWeighting,
    first: usize,
    f: &mut FaceLanes,
    terms: &mut Vec<Term<Vec3>>,
    weights: &mut Weights<Vec3>,
    report: &mut TangentReport,
) -> bool {
    solve_chunk(input, first, f);
    let area2 = f.cross_len2.map(f32::sqrt);
    // Per corner, the weight of every lane's face (the corner angles for angle weighting).
    let corner_weights: [[f32; lanes::LANES]; 3] = match weighting {
        FaceWeighting::Uniform => [[1.0; lanes::LANES]; 3],
        FaceWeighting::Area => [area2; 3],
        FaceWeighting::Angle => {
            // As `weights_or_cosines`: the three edges normalised once each.
            let e01 = lanes::normalize_or_zero(&f.e1);
            let e02 = lanes::normalize_or_zero(&f.e2);
            let e12 = lanes::normalize_or_zero(&lanes::sub(&f.p[2], &f.p[1]));
            // The angles here, in lanes, rather than in `run` (as the per-face loop's
            // are): inlined into the CPU's copy, where `acos_clamped` called out of line
            // would run the build's baseline instructions. The same bits either way.
            [
                lanes::acos_lanes(lanes::dot(&e01, &e02)),
                lanes::acos_lanes(lanes::dot(&e12, &e01).map(|d| -d)),
                lanes::acos_lanes(lanes::dot(&e02, &e12)),
            ]
        }
    };
    let t = lanes::normalize_or_zero(&f.dp_du);
    let b = lanes::normalize_or_zero(&f.dp_dv);
    let at = |v: &lanes::Lane3, l: usize| Vec3::new(v[0][l], v[1][l], v[2][l]);
    for l in 0..lanes::LANES {
        let face = (first + l) as u32;
        if area2[l] == 0.0 {
            report.degenerate_triangles.push(face);
        }
        if !f.solved[l] {
            report.zero_uv_area_triangles.push(face);
            continue;
        }
        let w = &corner_weights;
        weights[terms.len()] = [w[0][l], w[1][l], w[2][l]];
        terms.push(Term {
            i: f.corners[l],
            s: 1 + u8::from(f.det[l] < 0.0),
            t: at(&t, l),
            b: at(&b, l),
        });
    }
    true
}

/// Adds `t` and `b` to the other side's sums of vertex `v` (starting them at `zero`):
/// out of line, as few vertices have two sides.
#[cold]
#[inline(never)]
fn add_other<V: Vector>(other: &mut IndexMap<[Slot<V>; 2]>, v: usize, zero: Slot<V>, t: V, b: V) {
    let slot = &mut other.entry(v as u32).or_insert([zero; 2])[1];
    slot.t += t;
    slot.b += b;
}

/// The method, with `batch.terms(first, terms, weights, report)` given each full chunk of
/// finite triangles first (see [`terms_in_lanes`]; where it returns false the per-face loop
/// takes the chunk), and `per_vertex(t_sums, b_sums, tag)` turning every vertex's dense
/// sums into its frame, cleaned, or NaN (and `true`) where there is none. Where `PREFETCH`
/// ([`locality::prefetch_pays`]), each chunk brings in the vertex data of the faces
/// [`locality::AHEAD`] on; it changes no bit (`prefetching_changes_no_bit`).
#[inline(always)]
fn run<V: Vector, const PREFETCH: bool>(
    input: &Prepared<'_>,
    weighting: FaceWeighting,
    mut batch: impl Batch<V>,
    per_vertex: impl FnOnce(V::Sums, &[V], &[u8]) -> (Vec<Vec4>, bool),
) -> TangentFrames {
    let n = input.positions.len();
    let zero = Slot {
        t: V::ZERO,
        b: V::ZERO,
    };
    // T's sums are kept where the frames will be (see `Sums`), B's beside them.
    let mut t_sums = V::Sums::zeroed(n);
    let mut b_sums = vec![V::ZERO; n];
    let mut tag = vec![0u8; n];
    // Vertices of both orientations: [the dense sums' copy, the other side's sums].
    let mut other: IndexMap<[Slot<V>; 2]> = IndexMap::default();
    let mut report = TangentReport::default();
    let faces = input.indices.len() / 3;
    let mut terms: Vec<Term<V>> = Vec::with_capacity(lanes::LANES);
    let mut weights = [[V::S::ZERO; 3]; lanes::LANES];
    let (positions, uvs) = (&*input.positions, input.uv_reader());
    for start in (0..faces).step_by(lanes::LANES) {
        // Where the triangles jump about vertex data that outgrows the caches, most
        // corners' reads and adds miss them: the chunk after next has its vertices' data
        // brought in while this one computes. (Always on, it cost the 1M torus, whose
        // triangles follow its vertices, 6 % more time.)
        if PREFETCH {
            let ahead = start + locality::AHEAD;
            locality::each_vertex(input.indices, ahead, lanes::LANES, |v| {
                prefetch_at(positions, v);
                uvs.prefetch(v);
                t_sums.prefetch(v);
                prefetch_at(&b_sums, v);
            });
        }
        terms.clear();
        // A full chunk of finite triangles goes to `batch` (which may decline it).
        let full = start + lanes::LANES <= faces && input.all_finite;
        let batched = full && batch.terms(start, &mut terms, &mut weights, &mut report);
        if !batched {
            for f in start..faces.min(start + lanes::LANES) {
                if !input.all_finite && !input.triangle_is_finite(f) {
                    report.non_finite_triangles.push(f as u32);
                    continue;
                }
                let tri = &input.indices[3 * f..3 * f + 3];
                let i = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
                let p = i.map(|i| V::from_vec3(positions[i]));
                let area2 = (p[1] - p[0]).cross(p[2] - p[0]).length();
                if area2 == V::S::ZERO {
                    report.degenerate_triangles.push(f as u32);
                }
                let Some(d) = solve(p, i.map(|i| uv::<V>(uvs.get(i)))) else {
                    report.zero_uv_area_triangles.push(f as u32);
                    continue;
                };
                weights[terms.len()] = weights_or_cosines(weighting, p, area2);
                terms.push(Term {
                    i,
                    s: 1 + side(&d) as u8,
                    t: d.dp_du.normalize_or_zero(),
                    b: d.dp_dv.normalize_or_zero(),
                });
            }
        }
        // The per-face loop's cosines become angles (a batch gives angles already).
        if weighting == FaceWeighting::Angle && !batched {
            V::S::acos_clamped_all(&mut weights.as_flattened_mut()[..3 * terms.len()]);
        }
        for (term, w) in terms.iter().zip(&weights) {
            // Three corners, unrolled (the rare other side's sums are out of line).
            for k in 0..3 {
                let (v, w) = (term.i[k], w[k]);
                let s = term.s;
                // The first face to reach a vertex gives it its side: a select and a store,
                // not a branch, as which face comes first is random in meshes whose
                // triangles are not in the vertices' order.
                let side = if tag[v] == 0 { s } else { tag[v] };
                tag[v] = side;
                if side & 3 == s {
                    t_sums.add(v, term.t * w);
                    b_sums[v] += term.b * w;
                } else {
                    tag[v] |= OTHER;
                    add_other(&mut other, v, zero, term.t * w, term.b * w);
                }
            }
        }
    }
    for (&v, slots) in &mut other {
        slots[0] = Slot {
            t: t_sums.get(v as usize),
            b: b_sums[v as usize],
        };
    }
    // Vertices of one orientation: every corner has the dense sums' frame (a face without
    // a UV derivative borrows it), so no corner is split.
    let (mut tangents, missing) = per_vertex(t_sums, &b_sums, &tag);
    drop(b_sums);
    let mut split = Splitter::default();
    if !other.is_empty() {
        for &v in other.keys() {
            // Placed corner by corner below.
            tangents[v as usize] = Vec4::NAN;
        }
        // Vertices of both orientations, corner by corner: the frame of the corner's face
        // side; a face without a UV derivative borrows side 0's frame, else side 1's.
        let frame_of = |v: usize, s: usize| -> Option<Vec4> {
            let slots = other.get(&(v as u32))?;
            let k = usize::from(usize::from(tag[v] & 3) != 1 + s);
            slot_frame(&slots[k], input.normals[v])
        };
        for (c, &v) in input.indices.iter().enumerate() {
            if tag[v as usize] & OTHER == 0 {
                continue;
            }
            let vu = v as usize;
            let frame = match derivatives::<V>(input, c / 3) {
                Some(d) => frame_of(vu, side(&d)),
                None => frame_of(vu, 0).or_else(|| frame_of(vu, 1)),
            };
            let frame = corner_frame(frame, input.normals[vu], Fallback::Basis, &mut report);
            split.place(&mut tangents, c, v, frame);
        }
    }
    if missing {
        // Only vertices of one orientation (or none) are still NaN here: the loop above
        // placed a frame at every vertex of both.
        fill_missing(input, &mut tangents, &mut report);
    }
    finish(
        TangentMethod::Lengyel(weighting),
        input,
        tangents,
        split,
        report,
    )
}

#[cfg(test)]
mod tests {
    use glam::Vec4;

    use super::super::cpu::Cpu;
    use super::super::lanes::testing::{bits, for_each_awkward_input};
    use super::super::{FaceWeighting, Precision, TangentMethod};
    use super::{NoBatch, Slot, cleaned, generate_f32, run, slot_frame};
    use crate::mesh::UvConvention;

    /// The f32 frames, with the faces' terms and the vertices' frames computed eight at a
    /// time, are the scalar code's (the per-face loop alone, `slot_frame` per vertex), bit
    /// for bit, with the same split and report, for every weighting, in both UV
    /// conventions, on meshes where every kind of lane occurs (random UVs wind both ways,
    /// so most vertices have both orientations' slots; every eleventh face has no UV area,
    /// and repeated vertices make degenerate ones).
    #[test]
    fn batched_frames_equal_the_scalar_frames() {
        let weightings = [
            FaceWeighting::Uniform,
            FaceWeighting::Area,
            FaceWeighting::Angle,
        ];
        let conventions = [UvConvention::BottomLeft, UvConvention::TopLeft];
        for (weighting, convention) in weightings
            .into_iter()
            .flat_map(|w| conventions.map(|c| (w, c)))
        {
            let method = TangentMethod::Lengyel(weighting);
            for_each_awkward_input(method, convention, |seed, input| {
                assert!(input.all_finite, "seed {seed}: the batches would not run");
                let batched = super::generate(input, weighting, Precision::F32);
                let per_vertex = |t_sums: Vec<Vec4>, b_sums: &[glam::Vec3], tag: &[u8]| {
                    let mut missing = false;
                    let t = (0..t_sums.len())
                        .map(|v| {
                            let slot = Slot {
                                t: t_sums[v].truncate(),
                                b: b_sums[v],
                            };
                            let n = input.normals[v];
                            let f = (tag[v] != 0).then(|| slot_frame(&slot, n)).flatten();
                            f.and_then(cleaned).unwrap_or_else(|| {
                                missing = true;
                                Vec4::NAN
                            })
                        })
                        .collect();
                    (t, missing)
                };
                let scalar = run::<glam::Vec3, false>(input, weighting, NoBatch, per_vertex);
                let what = format!("{weighting:?} {convention:?} seed {seed}");
                assert_eq!(bits(&batched), bits(&scalar), "{what}");
                assert_eq!(batched.remapped, scalar.remapped, "{what}");
                assert_eq!(batched.report, scalar.report, "{what}");
                assert!(
                    !scalar.report.zero_uv_area_triangles.is_empty(),
                    "{what}: no zero-UV-area face"
                );
            });
        }
    }

    /// Prefetching changes no bit: on random meshes large enough to be scattered (their
    /// triangles name random vertices of thousands), every weighting's f32 frames, split
    /// and report are the same with it and without, on both copies. (The f64 method runs
    /// the same generic pass.)
    #[test]
    fn prefetching_changes_no_bit() {
        use super::super::lanes::testing::awkward_mesh;
        use crate::mesh::MeshView;
        for seed in 0..4 {
            let (p, n, uv, idx) = awkward_mesh(seed, 3000 + 7 * seed as usize);
            assert!(super::locality::scattered(&idx), "seed {seed}");
            for weighting in [
                FaceWeighting::Uniform,
                FaceWeighting::Area,
                FaceWeighting::Angle,
            ] {
                let method = TangentMethod::Lengyel(weighting);
                let view = MeshView {
                    positions: &p,
                    normals: &n,
                    uvs: &uv,
                    indices: &idx,
                    uv_convention: UvConvention::TopLeft,
                };
                let input = super::super::Prepared::new(view, method, true).expect("valid");
                let what = format!("{weighting:?} seed {seed}");
                for cpu in [Cpu::detected(), Cpu::baseline()] {
                    let with = generate_f32(cpu, &input, weighting, true);
                    let without = generate_f32(cpu, &input, weighting, false);
                    assert_eq!(bits(&with), bits(&without), "{what}");
                    assert_eq!(with.remapped, without.remapped, "{what}");
                    assert_eq!(with.report, without.report, "{what}");
                }
            }
        }
    }

    /// The f32 method's copy compiled for this CPU (AVX2 where it has it) gives the
    /// baseline copy's bits, split and report, for every weighting and UV convention, on
    /// the inputs where every kind of lane occurs.
    #[test]
    fn cpu_copies_give_the_same_bits() {
        if !Cpu::detected().uses_avx2() {
            eprintln!("notice: this CPU has no AVX2; only the baseline copy ran");
        }
        for weighting in [
            FaceWeighting::Uniform,
            FaceWeighting::Area,
            FaceWeighting::Angle,
        ] {
            for convention in [UvConvention::BottomLeft, UvConvention::TopLeft] {
                let method = TangentMethod::Lengyel(weighting);
                for_each_awkward_input(method, convention, |seed, input| {
                    let fast = generate_f32(Cpu::detected(), input, weighting, false);
                    let baseline = generate_f32(Cpu::baseline(), input, weighting, false);
                    let what = format!("{weighting:?} {convention:?} seed {seed}");
                    assert_eq!(bits(&fast), bits(&baseline), "{what}");
                    assert_eq!(fast.remapped, baseline.remapped, "{what}");
                    assert_eq!(fast.report, baseline.report, "{what}");
                });
            }
        }
    }
}
