//! `Seed`: the assignment's section 7.1, kept faithful so users can see what it gets wrong.
//!
//! 1. Per triangle: edges `E1 = V1 − V0`, `E2 = V2 − V0`, uv-differences, the determinant,
//!    and T, B from the inverted 2×2 matrix ([`super::face_derivatives`]).
//! 2. T and B are added, unweighted, to each of the triangle's three vertices.
//! 3. Per vertex: T and B are normalised ("averaging by normalising"). B is replaced by
//!    `B'` in step 4 whatever it is, so tbn sums and normalises T only: same result.
//! 4. Gram-Schmidt: `T' = normalize(T − (N·T)·N)`, then `B' = T' × N`.
//!
//! What it gets wrong, on purpose:
//! - **The sign of B.** In a right-handed frame with T = x and N = z, `T' × N = x × z = −y`:
//!   the assignment's `B'` is the *negative* of the v-axis bitangent. Expressed in glTF's
//!   convention (bitangent = cross(N, T) · w) that is **w = −1 on every vertex**, because
//!   `T' × N = −cross(N, T')`.
//! - **No handedness.** The accumulated B is normalised and then thrown away, so mirrored
//!   UV islands get the same w as the rest: their normal maps light from the wrong side.
//! - **No splits.** Frames are accumulated through the index list, one per vertex.
//!
//! What it does *not* do that the assignment would: divide by a zero determinant. Triangles
//! whose UVs span no area contribute nothing and are reported; vertices with no usable
//! contribution get [`super::basis::frame_from_normal`] and are counted as fallbacks.

use glam::{DVec3, Vec3, Vec3A, Vec4};

use super::cpu::{Cpu, for_cpu};
use super::face_derivatives::solve;
use super::lanes;
use super::vector::{Sums, Vector, uv};
use super::{Precision, Prepared, TangentFrames, TangentMethod, TangentReport};

pub(crate) fn generate(input: &Prepared<'_>, precision: Precision) -> TangentFrames {
    match precision {
        Precision::F32 => generate_f32(Cpu::detected(), input),
        Precision::F64 => {
            let (sums, report) = accumulate::<DVec3>(input);
            let frame_of = |v| frame(input.normals[v], sums[v]);
            super::frames_per_vertex(TangentMethod::Seed, input, frame_of, report)
        }
    }
}

/// The f32 method, inlined into each copy of [`generate_f32`]: steps 1–2 face by face in
/// SSE registers (`Vec3A`, x, y and z in one register's lanes: the same operations as on
/// `Vec3`, so the same bits), steps 3–4 eight vertices at a time in lanes.
///
/// The faces are not gathered eight at a time into lanes, as Lengyel's are: that path
/// wrote each gathered value to the stack and read them back as wide loads, which wait
/// for the narrow stores to retire (no store-to-load forwarding), and it was about 8 %
/// slower on the 1M-triangle torus (30.7 and 29.1 against 33.4 and 31.7 Mtri/s in two
/// quiet pairs) although it ran 6 % fewer instructions (callgrind, 200K torus: 125.4 M against 132.9 M over
/// 4 calls).
#[inline(always)]
fn f32_frames(input: &Prepared<'_>) -> TangentFrames {
    // The sums are kept in the output's buffer and become the frames in place. Each
    // closure is inlined where it is passed, so into the CPU's copy (see `for_cpu`): one
    // called out of line would run the build's baseline instructions.
    let (sums, report) = accumulate::<Vec3A>(input);
    let normals = input.normals;
    let (tangents, missing) = lanes::per_vertex(
        sums,
        // Steps 3–4 eight vertices at a time: the bits of `frame`, faster.
        #[inline(always)]
        |sums: &[Vec4], base: usize| {
            let n = lanes::gather(normals, base);
            let t = lanes::normalize_or_zero(&lanes::gather_xyz(sums, base));
            let t_prime = lanes::normalize_or_zero(&lanes::reject(&t, &n));
            let b_prime = lanes::cross(&t_prime, &n);
            let d = lanes::dot(&lanes::cross(&n, &t_prime), &b_prime);
            let w = d.map(|d| if d < 0.0 { -1.0 } else { 1.0 });
            (t_prime, w)
        },
        #[inline(always)]
        |v, sum| frame(normals[v], sum.truncate()),
    );
    super::assemble::from_vertex_frames(TangentMethod::Seed, input, tangents, missing, report)
}

for_cpu! {
    /// [`f32_frames`] as `cpu`'s copy (the same bits on every copy).
    fn generate_f32(input: &Prepared<'_>) -> TangentFrames = f32_frames;
}

/// Steps 1–2: the unweighted sum of the faces' ∂P/∂u at every vertex, face by face in
/// `V` (`Vec3A` for f32: see [`f32_frames`]).
#[inline(always)]
fn accumulate<V: Vector>(input: &Prepared<'_>) -> (V::Sums, TangentReport) {
    let n = input.positions.len();
    let mut t_sum = V::Sums::zeroed(n);
    let mut report = TangentReport::default();
    let (positions, uvs) = (&*input.positions, input.uv_reader());
    for (f, tri) in input.indices.chunks_exact(3).enumerate() {
        if !input.all_finite && !input.triangle_is_finite(f) {
            report.non_finite_triangles.push(f as u32);
            continue;
        }
        let i = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        let p = i.map(|i| V::from_vec3(positions[i]));
        // |cross| = 0 exactly when its square is: no square root per face.
        let c = (p[1] - p[0]).cross(p[2] - p[0]);
        if c.dot(c) == V::ZERO.dot(V::ZERO) {
            report.degenerate_triangles.push(f as u32);
        }
        let Some(d) = solve(p, i.map(|i| uv::<V>(uvs.get(i)))) else {
            report.zero_uv_area_triangles.push(f as u32);
            continue;
        };
        // The assignment accumulates B as well, normalises it and then replaces it with
        // B' = T' × N below: it cannot change the result, so it is not summed.
        for &v in &i {
            t_sum.add(v, d.dp_du);
        }
    }
    (t_sum, report)
}

/// Steps 3–4 at a vertex of normal `n` and sum `t_sum`: T normalised, Gram-Schmidt,
/// `B' = T' × N`.
fn frame<V: Vector>(n: Vec3, t_sum: V) -> Option<Vec4> {
    let normal = V::from_vec3(n);
    let t = t_sum.normalize_or_zero();
    let t_prime = (t - normal * normal.dot(t)).normalize_or_zero();
    // B' = T' × N = −cross(N, T'): in glTF's convention that is w = −1, always.
    let b_prime = t_prime.cross(normal);
    let w = if normal.cross(t_prime).dot(b_prime) < V::ZERO.dot(V::ZERO) {
        -1.0
    } else {
        1.0
    };
    let t = t_prime.to_vec3();
    (t.length_squared() > 0.0).then(|| Vec4::from((t, w)))
}

#[cfg(test)]
mod tests {
    use glam::{Vec3, Vec3A};

    use super::super::face_derivatives::solve;
    use super::super::lanes::testing::{bits, for_each_awkward_input};
    use super::super::{Precision, TangentMethod};
    use super::{Cpu, accumulate, frame, generate, generate_f32};
    use crate::mesh::UvConvention;

    /// Summed in `Vec3A` (the f32 method's sums), the sums and the report are `Vec3`'s,
    /// bit for bit, in both UV conventions, on meshes with zero-UV-area and degenerate
    /// faces.
    #[test]
    fn vec3a_sums_equal_vec3_sums() {
        for convention in [UvConvention::TopLeft, UvConvention::BottomLeft] {
            for_each_awkward_input(TangentMethod::Seed, convention, |seed, input| {
                let (fast, fast_report) = accumulate::<Vec3A>(input);
                let (scalar, scalar_report) = accumulate::<Vec3>(input);
                let bits = |s: &[glam::Vec4]| {
                    s.iter()
                        .map(|v| v.to_array().map(f32::to_bits))
                        .collect::<Vec<_>>()
                };
                assert_eq!(bits(&fast), bits(&scalar), "{convention:?} seed {seed}");
                assert_eq!(fast_report, scalar_report, "{convention:?} seed {seed}");
                assert!(
                    !scalar_report.zero_uv_area_triangles.is_empty()
                        && !scalar_report.degenerate_triangles.is_empty(),
                    "{convention:?} seed {seed}: {scalar_report:?}"
                );
            });
        }
    }

    /// The f32 frames, summed in the output's lanes and computed eight vertices at a time,
    /// are the plain scalar code's (`Vec3` sums, `frame` per vertex), bit for bit, on meshes
    /// where every kind of lane occurs.
    #[test]
    fn batched_frames_equal_the_scalar_frames() {
        for_each_awkward_input(TangentMethod::Seed, UvConvention::TopLeft, |seed, input| {
            let batched = generate(input, Precision::F32);
            let mut sums = vec![Vec3::ZERO; input.positions.len()];
            let mut report = batched.report.clone();
            report.fallback_corners = 0;
            report.unreferenced_vertices = 0;
            for tri in input.indices.chunks_exact(3) {
                let i = [0, 1, 2].map(|k| tri[k] as usize);
                let p = i.map(|v| input.positions[v]);
                if let Some(d) = solve(p, i.map(|v| input.uv(v).to_array())) {
                    i.iter().for_each(|&v| sums[v] += d.dp_du);
                }
            }
            let frame_of = |v: usize| frame(input.normals[v], sums[v]);
            let scalar =
                super::super::frames_per_vertex(TangentMethod::Seed, input, frame_of, report);
            assert_eq!(bits(&batched), bits(&scalar), "seed {seed}");
            assert_eq!(batched.report, scalar.report, "seed {seed}");
            assert!(
                scalar.report.fallback_corners > 0 || input.positions.len() < 10,
                "seed {seed}: no fallback"
            );
        });
    }

    /// The f32 method's copy compiled for this CPU (AVX2 where it has it) gives the
    /// baseline copy's bits, split and report, in both UV conventions, on the inputs where
    /// every kind of lane occurs.
    #[test]
    fn cpu_copies_give_the_same_bits() {
        if !Cpu::detected().uses_avx2() {
            eprintln!("notice: this CPU has no AVX2; only the baseline copy ran");
        }
        for convention in [UvConvention::BottomLeft, UvConvention::TopLeft] {
            for_each_awkward_input(TangentMethod::Seed, convention, |seed, input| {
                let fast = generate_f32(Cpu::detected(), input);
                let baseline = generate_f32(Cpu::baseline(), input);
                let what = format!("{convention:?} seed {seed}");
                assert_eq!(bits(&fast), bits(&baseline), "{what}");
                assert_eq!(fast.remapped, baseline.remapped, "{what}");
                assert_eq!(fast.report, baseline.report, "{what}");
            });
        }
    }
}
