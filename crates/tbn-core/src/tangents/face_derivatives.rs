//! The per-triangle 2×2 solve shared by [`super::seed`] and [`super::lengyel`].
//!
//! For a triangle (V0, V1, V2) with UVs (P0, P1, P2), the edges satisfy
//! `E1 = dU1·T + dV1·B` and `E2 = dU2·T + dV2·B` (assignment 7.1; Lengyel, "Computing
//! Tangent Space Basis Vectors for an Arbitrary Mesh", 2001). Inverting the 2×2 matrix
//! of uv-differences gives `T = (dV2·E1 − dV1·E2) / det` and `B = (dU1·E2 − dU2·E1) / det`
//! with `det = dU1·dV2 − dV1·dU2`.

use super::vector::{Real, Vector};

/// ∂P/∂u and ∂P/∂v of one triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FaceDerivatives<V: Vector> {
    /// ∂P/∂u: the unnormalised tangent.
    pub dp_du: V,
    /// ∂P/∂v (v up): the unnormalised bitangent.
    pub dp_dv: V,
    /// The uv-difference determinant: twice the signed UV area. Positive where the UV
    /// mapping preserves orientation, negative where it is mirrored.
    pub det: V::S,
}

/// Solves the 2×2 system for one triangle. Returns `None` when the UVs span no area
/// (`det == 0`) or the solution is not finite; the caller reports such triangles.
#[inline]
pub(crate) fn solve<V: Vector>(p: [V; 3], uv: [[V::S; 2]; 3]) -> Option<FaceDerivatives<V>> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let du1 = uv[1][0] - uv[0][0];
    let dv1 = uv[1][1] - uv[0][1];
    let du2 = uv[2][0] - uv[0][0];
    let dv2 = uv[2][1] - uv[0][1];
    let det = du1 * dv2 - dv1 * du2;
    if det == V::S::ZERO || !det.is_finite() {
        return None;
    }
    let r = V::S::ONE / det;
    let dp_du = (e1 * dv2 - e2 * dv1) * r;
    let dp_dv = (e2 * du1 - e1 * du2) * r;
    (dp_du.is_finite() && dp_dv.is_finite()).then_some(FaceDerivatives { dp_du, dp_dv, det })
}
