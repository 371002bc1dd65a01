//! Angle-weighted vertex normals, for files that have none.
//!
//! Thürmer and Wüthrich, "Computing Vertex Normals from Polygonal Facets", JGT 3(1), 1998:
//! each face adds its unit normal times its corner angle at the vertex. Normals are
//! smoothed only across faces that share a vertex *index*, so hard edges that a file
//! splits stay hard. A vertex whose faces are all degenerate gets +Z.

use glam::Vec3;

/// Computes one unit normal per vertex. `indices` must be a triangle list whose indices
/// are `< positions.len()` (see [`crate::Primitive::validate`]); non-finite faces are
/// skipped.
pub fn angle_weighted(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut sum = vec![Vec3::ZERO; positions.len()];
    for tri in indices.chunks_exact(3) {
        let i = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        let p = i.map(|i| positions[i]);
        let Some(n) = (p[1] - p[0]).cross(p[2] - p[0]).try_normalize() else {
            continue;
        };
        for k in 0..3 {
            let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
            let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
            let angle = a.dot(b).clamp(-1.0, 1.0).acos();
            sum[i[k]] += n * angle;
        }
    }
    sum.into_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Z))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_corner_is_the_diagonal() {
        // Three faces of a unit cube meeting at the origin, each split into two triangles
        // sharing vertex 0; every face contributes a total angle of 90° at the origin, so the
        // normal there is the (negative) diagonal, exactly symmetric.
        let p = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::Y,
            Vec3::new(0.0, 1.0, 1.0),
            Vec3::Z,
            Vec3::new(1.0, 0.0, 1.0),
        ];
        // z = 0 face (normal −Z), x = 0 face (normal −X), y = 0 face (normal −Y).
        let idx = [0, 2, 1, 0, 3, 2, 0, 4, 3, 0, 5, 4, 0, 1, 6, 0, 6, 5];
        let n = angle_weighted(&p, &idx);
        let expected = -Vec3::ONE.normalize();
        assert!((n[0] - expected).length() < 1e-6, "{:?}", n[0]);
    }

    #[test]
    fn degenerate_only_vertex_gets_plus_z() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0];
        assert_eq!(angle_weighted(&p, &[0, 1, 2]), vec![Vec3::Z; 3]);
    }
}
