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

/// The frame (T, w) for a normal: T ⟂ N, |T| = 1, and w = +1 because Duff's basis
/// (b1, b2, n) is right-handed, so b2 = cross(n, b1) = bitangent.
/// A zero or non-finite normal gives (1, 0, 0, +1).
pub fn frame_from_normal(normal: Vec3) -> Vec4 {
    let Some(n) = normal.try_normalize() else {
        return Vec4::new(1.0, 0.0, 0.0, 1.0);
    };
    let (b1, b2) = n.any_orthonormal_pair();
    let w = if n.cross(b1).dot(b2) < 0.0 { -1.0 } else { 1.0 };
    Vec4::from((b1, w))
}

/// Runs the method: every vertex gets the frame of its own normal; no UVs are read and
/// no vertex is split.
pub(crate) fn generate(input: &Prepared<'_>) -> TangentFrames {
    let frames = input
        .normals
        .iter()
        .map(|&n| Some(frame_from_normal(n)))
        .collect();
    super::frames_per_vertex(
        TangentMethod::Basis,
        input,
        frames,
        TangentReport::default(),
    )
}
