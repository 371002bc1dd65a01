//! The per-triangle 2×2 solve shared by [`super::seed`] and [`super::lengyel`].
//!
//! For a triangle (V0, V1, V2) with UVs (P0, P1, P2), the edges satisfy
//! `E1 = dU1·T + dV1·B` and `E2 = dU2·T + dV2·B` (assignment 7.1; Lengyel, "Computing
//! Tangent Space Basis Vectors for an Arbitrary Mesh", 2001). Inverting the 2×2 matrix
//! of uv-differences gives `T = (dV2·E1 − dV1·E2) / det` and `B = (dU1·E2 − dU2·E1) / det`
//! with `det = dU1·dV2 − dV1·dU2`.

use glam::{Vec2, Vec3};

use super::Prepared;
use super::lanes::{self, LANES, Lane3};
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

/// [`LANES`] consecutive triangles and their solves, component-major (see [`lanes`]).
#[derive(Default)]
pub(crate) struct FaceLanes {
    /// Each triangle's vertex indices.
    pub corners: [[usize; 3]; LANES],
    /// Corner positions `p[k][axis][lane]`.
    pub p: [Lane3; 3],
    /// `E1 = V1 − V0` and `E2 = V2 − V0`.
    pub e1: Lane3,
    /// See `e1`.
    pub e2: Lane3,
    /// [`FaceDerivatives::dp_du`]: meaningful where `solved`.
    pub dp_du: Lane3,
    /// [`FaceDerivatives::dp_dv`]: meaningful where `solved`.
    pub dp_dv: Lane3,
    /// [`FaceDerivatives::det`].
    pub det: [f32; LANES],
    /// Where [`solve`] returns `Some`.
    pub solved: [bool; LANES],
    /// `|E1 × E2|²`, the squared doubled area: zero exactly where the triangle is
    /// degenerate in space.
    pub cross_len2: [f32; LANES],
}

/// [`solve_lanes`] on triangles `first..first + LANES` of `input`, its UVs read v up.
#[inline(always)]
pub(crate) fn solve_chunk(input: &Prepared<'_>, first: usize, f: &mut FaceLanes) {
    let uvs = input.uv_reader();
    solve_lanes(&input.positions, |i| uvs.get(i), input.indices, first, f);
}

/// [`solve`] for triangles `first..first + LANES` of `indices` (which must all be there),
/// in f32, eight at a time, into `f` (every field is written, so one `f` serves every
/// chunk): lane by lane the operations of [`solve`] on `Vec3` in the same order, so the
/// same bits (the vector division and comparisons round and compare as the scalar ones).
/// `uv(i)` reads UV `i` v up.
#[inline(always)]
pub(crate) fn solve_lanes(
    positions: &[Vec3],
    uv: impl Fn(usize) -> Vec2,
    indices: &[u32],
    first: usize,
    f: &mut FaceLanes,
) {
    let tri = &indices[3 * first..3 * (first + LANES)];
    let mut t = [[[0.0; LANES]; 2]; 3];
    for l in 0..LANES {
        for k in 0..3 {
            let i = tri[3 * l + k] as usize;
            f.corners[l][k] = i;
            let (q, w) = (positions[i], uv(i));
            (f.p[k][0][l], f.p[k][1][l], f.p[k][2][l]) = (q.x, q.y, q.z);
            (t[k][0][l], t[k][1][l]) = (w.x, w.y);
        }
    }
    f.e1 = lanes::sub(&f.p[1], &f.p[0]);
    f.e2 = lanes::sub(&f.p[2], &f.p[0]);
    let (e1, e2) = (&f.e1, &f.e2);
    for l in 0..LANES {
        let du1 = t[1][0][l] - t[0][0][l];
        let dv1 = t[1][1][l] - t[0][1][l];
        let du2 = t[2][0][l] - t[0][0][l];
        let dv2 = t[2][1][l] - t[0][1][l];
        let det = du1 * dv2 - dv1 * du2;
        f.det[l] = det;
        let r = 1.0 / det;
        // `x · 0` is ±0 for a finite x and NaN for infinity or NaN, so the sum is zero
        // exactly when all seven values are finite: `solve`'s tests as vector arithmetic
        // (`is_finite` per value compiles to a per-lane integer test).
        let mut zero_if_finite = det * 0.0;
        for axis in 0..3 {
            f.dp_du[axis][l] = (e1[axis][l] * dv2 - e2[axis][l] * dv1) * r;
            f.dp_dv[axis][l] = (e2[axis][l] * du1 - e1[axis][l] * du2) * r;
            zero_if_finite += f.dp_du[axis][l] * 0.0 + f.dp_dv[axis][l] * 0.0;
        }
        // (`det != 0` is implied, as 1/0 is infinite and so are or NaN the derivatives;
        // it stays to read as `solve`.)
        f.solved[l] = (det != 0.0) & (zero_if_finite == 0.0);
    }
    let c = lanes::cross(e1, e2);
    f.cross_len2 = lanes::dot(&c, &c);
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3};

    use super::super::lanes::{LANES, testing::xorshift};
    use super::{FaceLanes, solve, solve_lanes};

    /// Eight at a time, each triangle's solve is `solve`'s, bit for bit, and solved exactly
    /// where `solve` returns `Some`, on triangles of every kind (`kind = t % 8`): ordinary;
    /// zero UV area (three equal UVs); a subnormal UV area, whose reciprocal overflows;
    /// huge positions, whose derivatives overflow on some faces; subnormal edges; two
    /// corners at one position (no area in space); huge UVs, whose determinant overflows.
    #[test]
    fn lanes_solve_as_the_scalar_solve() {
        let mut bits = xorshift(0x5eed);
        let mut unit = move || (bits() >> 40) as f32 / (1u64 << 24) as f32;
        let n = 64 * LANES;
        let mut positions = Vec::new();
        let mut uvs = Vec::new();
        let mut indices = Vec::new();
        for t in 0..n {
            let uv0 = Vec2::new(unit(), unit());
            for k in 0..3 {
                let p = Vec3::new(unit(), unit(), unit());
                let uv = Vec2::new(unit(), unit());
                let (p, uv) = match t % 8 {
                    1 => (p, uv0),
                    2 => (p, uv * 1e-20),
                    3 => (p * 3e38, uv),
                    4 => (p * 1e-40, uv),
                    6 => (p, uv * 1e30),
                    _ => (p, uv),
                };
                // Kind 5's third corner sits on its first, with a UV of its own.
                let p = if t % 8 == 5 && k == 2 {
                    positions[3 * t]
                } else {
                    p
                };
                positions.push(p);
                uvs.push(uv);
                indices.push((3 * t + k) as u32);
            }
        }
        // Per kind: [unsolved, solved].
        let mut kinds = [[0; 2]; 8];
        for first in (0..n).step_by(LANES) {
            let mut batch = FaceLanes::default();
            solve_lanes(&positions, |i| uvs[i], &indices, first, &mut batch);
            for l in 0..LANES {
                let i = [0, 1, 2].map(|k| indices[3 * (first + l) + k] as usize);
                let scalar = solve(i.map(|i| positions[i]), i.map(|i| uvs[i].to_array()));
                assert_eq!(batch.corners[l], i);
                let p = i.map(|i| positions[i]);
                let c = (p[1] - p[0]).cross(p[2] - p[0]);
                assert_eq!(batch.cross_len2[l].to_bits(), c.dot(c).to_bits());
                assert_eq!(batch.solved[l], scalar.is_some(), "face {}", first + l);
                kinds[(first + l) % 8][usize::from(batch.solved[l])] += 1;
                if let Some(d) = scalar {
                    let at = |v: &super::Lane3| Vec3::new(v[0][l], v[1][l], v[2][l]);
                    assert_eq!(
                        at(&batch.dp_du).to_array().map(f32::to_bits),
                        d.dp_du.to_array().map(f32::to_bits)
                    );
                    assert_eq!(
                        at(&batch.dp_dv).to_array().map(f32::to_bits),
                        d.dp_dv.to_array().map(f32::to_bits)
                    );
                    assert_eq!(batch.det[l].to_bits(), d.det.to_bits());
                }
            }
        }
        let per_kind = n / 8;
        for (kind, &[unsolved, solved]) in kinds.iter().enumerate() {
            match kind {
                // No area, an overflowing reciprocal, an overflowing determinant.
                1 | 2 | 6 => assert_eq!(unsolved, per_kind, "kind {kind}"),
                // Some derivatives overflow, others do not.
                3 => assert!(unsolved > 0 && solved > 0, "kind 3: {unsolved} / {solved}"),
                _ => assert_eq!(solved, per_kind, "kind {kind}"),
            }
        }
    }
}
