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

use glam::{DVec3, Vec3, Vec4};

use super::face_derivatives::solve;
use super::vector::{Vector, uv};
use super::{Precision, Prepared, TangentFrames, TangentMethod, TangentReport};

pub(crate) fn generate(input: &Prepared<'_>, precision: Precision) -> TangentFrames {
    match precision {
        Precision::F32 => run::<Vec3>(input),
        Precision::F64 => run::<DVec3>(input),
    }
}

fn run<V: Vector>(input: &Prepared<'_>) -> TangentFrames {
    let n = input.positions.len();
    let mut t_sum = vec![V::ZERO; n];
    let mut report = TangentReport::default();
    for (f, tri) in input.indices.chunks_exact(3).enumerate() {
        if !input.triangle_is_finite(f) {
            report.non_finite_triangles.push(f as u32);
            continue;
        }
        let i = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        let p = i.map(|i| V::from_vec3(input.positions[i]));
        // |cross| = 0 exactly when its square is: no square root per face.
        let c = (p[1] - p[0]).cross(p[2] - p[0]);
        if c.dot(c) == V::ZERO.dot(V::ZERO) {
            report.degenerate_triangles.push(f as u32);
        }
        let Some(d) = solve(p, i.map(|i| uv::<V>(input.uvs[i]))) else {
            report.zero_uv_area_triangles.push(f as u32);
            continue;
        };
        // The assignment accumulates B as well, normalises it and then replaces it with
        // B' = T' × N below: it cannot change the result, so it is not summed.
        for &v in &i {
            t_sum[v] += d.dp_du;
        }
    }
    let frames: Vec<Option<Vec4>> = (0..n)
        .map(|v| {
            let normal = V::from_vec3(input.normals[v]);
            let t = t_sum[v].normalize_or_zero();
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
        })
        .collect();
    super::frames_per_vertex(TangentMethod::Seed, input, frames, report)
}
