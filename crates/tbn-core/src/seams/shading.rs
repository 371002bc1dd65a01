//! The shaded normal at a point of a triangle edge, as tbn-render's `fs_lit_world` and
//! its shading-normal view compute it (`shaders/normal_map.wgsl`): per vertex, T made
//! orthogonal to N and B = cross(N, T.xyz)·w made orthogonal to both (`with_frame`);
//! T, B and N interpolated to the point and normalised; the tangent-space normal n moved
//! out as normalize(T·n.x + B·n.y + N·n.z).
//!
//! It works in object space: under a node transform that is a rotation, a uniform scale or
//! a mirror, angles between shaded normals are those of world space.

use glam::{Vec3, Vec4};

/// One vertex's frame as the vertex shader hands it on: T, B and N, each unit, T ⟂ N and
/// B ⟂ N, T.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexFrame {
    /// Tangent.
    pub t: Vec3,
    /// Bitangent.
    pub b: Vec3,
    /// Normal.
    pub n: Vec3,
}

impl VertexFrame {
    /// The frame of a vertex with normal `normal` and tangent `tangent` (glTF: bitangent
    /// = cross(N, T.xyz)·w). Components without a direction (a zero tangent, a tangent
    /// along N) come out NaN, as they do on the GPU; [`shade`] reports them as `None`.
    #[must_use]
    pub fn new(normal: Vec3, tangent: Vec4) -> Self {
        let n = normal.normalize();
        let t_raw = tangent.truncate();
        // glTF: bitangent = cross(N, T.xyz) · w, from the stored normal.
        let b_raw = normal.cross(t_raw) * tangent.w;
        let t = (t_raw - n * n.dot(t_raw)).normalize();
        let b = (b_raw - n * n.dot(b_raw) - t * t.dot(b_raw)).normalize();
        VertexFrame { t, b, n }
    }
}

/// The world (object) normal the fragment shader lights with, at `s` ∈ [0, 1] of the
/// way from vertex frame `a` to `b`, for the tangent-space normal `texel`. `None` where
/// the result has no direction.
#[must_use]
pub fn shade(a: &VertexFrame, b: &VertexFrame, s: f32, texel: Vec3) -> Option<Vec3> {
    let t = a.t.lerp(b.t, s).normalize();
    let bt = a.b.lerp(b.b, s).normalize();
    let n = a.n.lerp(b.n, s).normalize();
    let out = t * texel.x + bt * texel.y + n * texel.z;
    out.try_normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_texel_shades_with_the_interpolated_normal() {
        let a = VertexFrame::new(Vec3::Z, Vec4::new(1.0, 0.0, 0.0, 1.0));
        let b = VertexFrame::new(Vec3::Y, Vec4::new(1.0, 0.0, 0.0, 1.0));
        let n = shade(&a, &b, 0.5, Vec3::Z).expect("direction");
        assert!(
            (n - Vec3::new(0.0, 1.0, 1.0).normalize()).length() < 1e-6,
            "{n}"
        );
    }

    #[test]
    fn w_chooses_the_bitangent_side_and_the_frame_is_made_orthonormal() {
        // T leaning into N by 45°: made orthogonal, it is +X.
        let f = VertexFrame::new(Vec3::Z, Vec4::new(1.0, 0.0, 1.0, -1.0));
        assert!((f.t - Vec3::X).length() < 1e-6, "{:?}", f.t);
        // w = −1: B = −cross(Z, X) = −Y.
        assert!((f.b + Vec3::Y).length() < 1e-6, "{:?}", f.b);
        // A texel leaning to +y leans away from +Y.
        let n = shade(&f, &f, 0.0, Vec3::new(0.0, 0.6, 0.8)).expect("direction");
        assert!((n - Vec3::new(0.0, -0.6, 0.8)).length() < 1e-6, "{n}");
    }

    #[test]
    fn frames_without_a_direction_shade_as_none() {
        let f = VertexFrame::new(Vec3::Z, Vec4::new(0.0, 0.0, 1.0, 1.0));
        assert!(shade(&f, &f, 0.5, Vec3::Z).is_none());
    }
}
