//! `Basis`: a tangent frame from the normal alone, for meshes without UVs and as the
//! fallback of every other method.
//!
//! Duff, Burgess, Christensen, Hery, Kensler, Liani, Villemin: "Building an Orthonormal
//! Basis, Revisited", JCGT 6(1), 2017 — the branch-free `copysign` form, which glam
//! implements as [`Vec3::any_orthonormal_pair`]. It is continuous over each hemisphere
//! `n.z ≥ 0` and `n.z < 0`; across `n.z = 0` the frame jumps, as that paper states.
//! The frame has nothing to do with a texture's axes, so it only serves shading that
//! does not read a tangent-space normal map, or as a well-defined stand-in.

use glam::{Vec3, Vec4};

use super::{Prepared, TangentFrames, TangentMethod, TangentReport};

/// `v` scaled to unit length, for any finite non-zero `v`: one whose largest component is
/// outside `[2^-60, 2^60]` is first brought near 1 by an exact power of two, since its
/// squared length would underflow or overflow f32 (a normal of length 1e-22 normalises
/// to length 0.9995 without it; one of 1e20 to nothing). Within that range this is
/// exactly `v.try_normalize()`. `None` for zero or non-finite `v`.
#[must_use]
pub fn unit(v: Vec3) -> Option<Vec3> {
    let max = v.abs().max_element();
    if !max.is_finite() || max == 0.0 {
        return None;
    }
    if (2f32.powi(-60)..=2f32.powi(60)).contains(&max) {
        return v.try_normalize();
    }
    // An exact power of two: the direction is unchanged.
    let e = max.log2().floor() as i32;
    (v.as_dvec3() * 2f64.powi(-e)).as_vec3().try_normalize()
}

/// The frame (T, w) for a normal: T ⟂ N, |T| = 1, and w = +1 because Duff's basis
/// (b1, b2, n) is right-handed, so b2 = cross(n, b1) = bitangent.
/// A zero or non-finite normal gives (1, 0, 0, +1); a tiny or huge one is normalised
/// without underflow (see [`unit()`]).
pub fn frame_from_normal(normal: Vec3) -> Vec4 {
    let Some(n) = unit(normal) else {
        return Vec4::new(1.0, 0.0, 0.0, 1.0);
    };
    let (b1, b2) = n.any_orthonormal_pair();
    let w = if n.cross(b1).dot(b2) < 0.0 { -1.0 } else { 1.0 };
    Vec4::from((b1, w))
}

/// Runs the method: every vertex gets the frame of its own normal; no UVs are read and
/// no vertex is split. A vertex no corner names gets the same frame and is counted as
/// unreferenced.
pub(crate) fn generate(input: &Prepared<'_>) -> TangentFrames {
    let mut used = vec![false; input.normals.len()];
    for &v in input.indices {
        used[v as usize] = true;
    }
    super::frames_per_vertex(
        TangentMethod::Basis,
        input,
        |v| used[v].then(|| frame_from_normal(input.normals[v])),
        TangentReport::default(),
    )
}
