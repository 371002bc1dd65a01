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

use super::face_derivatives::solve;
use super::vector::{Real, Vector, uv};
use super::{FaceWeighting, Precision, Prepared, TangentFrames, TangentMethod, TangentReport};

pub(crate) fn generate(
    input: &Prepared<'_>,
    weighting: FaceWeighting,
    precision: Precision,
) -> TangentFrames {
    match precision {
        Precision::F32 => run::<Vec3>(input, weighting),
        Precision::F64 => run::<DVec3>(input, weighting),
    }
}

/// Accumulated T and B for one (vertex, orientation) slot.
#[derive(Clone, Copy)]
struct Slot<V> {
    t: V,
    b: V,
    used: bool,
}

fn run<V: Vector>(input: &Prepared<'_>, weighting: FaceWeighting) -> TangentFrames {
    let n = input.positions.len();
    let zero = V::S::ZERO;
    // slots[2v] for orientation-preserving faces, slots[2v + 1] for mirrored ones.
    let mut slots = vec![
        Slot {
            t: V::ZERO,
            b: V::ZERO,
            used: false
        };
        2 * n
    ];
    let mut face_side = vec![None::<usize>; input.indices.len() / 3];
    let mut report = TangentReport::default();
    for (f, tri) in input.indices.chunks_exact(3).enumerate() {
        if !input.triangle_is_finite(f) {
            report.non_finite_triangles.push(f as u32);
            continue;
        }
        let i = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        let p = i.map(|i| V::from_vec3(input.positions[i]));
        let area2 = (p[1] - p[0]).cross(p[2] - p[0]).length();
        if area2 == zero {
            report.degenerate_triangles.push(f as u32);
        }
        let Some(d) = solve(p, i.map(|i| uv::<V>(input.uvs[i]))) else {
            report.zero_uv_area_triangles.push(f as u32);
            continue;
        };
        let side = usize::from(d.det < zero);
        face_side[f] = Some(side);
        let t = d.dp_du.normalize_or_zero();
        let b = d.dp_dv.normalize_or_zero();
        for k in 0..3 {
            let w = match weighting {
                FaceWeighting::Uniform => V::S::ONE,
                FaceWeighting::Area => area2,
                FaceWeighting::Angle => {
                    let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
                    let c = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
                    a.dot(c).acos_clamped()
                }
            };
            let slot = &mut slots[2 * i[k] + side];
            slot.t += t * w;
            slot.b += b * w;
            slot.used = true;
        }
    }
    let frame = |s: usize| -> Option<Vec4> {
        let slot = slots[s];
        if !slot.used {
            return None;
        }
        let normal = V::from_vec3(input.normals[s / 2]);
        let t = (slot.t - normal * normal.dot(slot.t)).normalize_or_zero();
        // Handedness from the accumulated B: w = sign((N × T')·B).
        let w = if normal.cross(t).dot(slot.b) < zero {
            -1.0
        } else {
            1.0
        };
        let t = t.to_vec3();
        (t.length_squared() > 0.0).then(|| Vec4::from((t, w)))
    };
    let frames: Vec<Option<Vec4>> = (0..2 * n).map(frame).collect();
    let frame_of = |c: usize| {
        let v = input.indices[c] as usize;
        match face_side[c / 3] {
            Some(side) => frames[2 * v + side],
            // A face without a UV derivative borrows whichever frame its vertex has.
            None => frames[2 * v].or(frames[2 * v + 1]),
        }
    };
    super::frames_from(TangentMethod::Lengyel(weighting), input, frame_of, report)
}
