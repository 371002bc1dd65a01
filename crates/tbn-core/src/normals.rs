//! Vertex normals for files that have none: angle-weighted smooth normals, and the flat
//! normals that glTF asks for.
//!
//! Thürmer and Wüthrich, "Computing Vertex Normals from Polygonal Facets", JGT 3(1), 1998:
//! each face adds its unit normal times its corner angle at the vertex. Normals are
//! smoothed only across faces that share a vertex *index*, so hard edges that a file
//! splits stay hard. A vertex whose faces are all degenerate gets +Z.

use glam::Vec3;

use crate::mesh::{NEXT_CORNER, PREV_CORNER};

/// Computes one unit normal per vertex. `indices` must be a triangle list whose indices
/// are `< positions.len()` (see [`crate::Primitive::validate`]); non-finite faces are
/// skipped.
#[must_use]
pub fn angle_weighted(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut sum = vec![Vec3::ZERO; positions.len()];
    for tri in indices.chunks_exact(3) {
        let i = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        let p = i.map(|i| positions[i]);
        let Some(n) = (p[1] - p[0]).cross(p[2] - p[0]).try_normalize() else {
            continue;
        };
        for k in 0..3 {
            let a = (p[NEXT_CORNER[k]] - p[k]).normalize_or_zero();
            let b = (p[PREV_CORNER[k]] - p[k]).normalize_or_zero();
            let angle = a.dot(b).clamp(-1.0, 1.0).acos();
            sum[i[k]] += n * angle;
        }
    }
    sum.into_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Z))
        .collect()
}

/// Flat normals: every corner of `indices` becomes a vertex of its own, with its
/// triangle's unit normal (counter-clockwise front). glTF 2.0, "Meshes": "When normals are
/// not specified, client implementations MUST calculate flat normals".
///
/// Returns, per new vertex, the original vertex it copies and its normal; the new index
/// list is `0..indices.len()`. A degenerate triangle (zero area or non-finite) takes the
/// smooth [`angle_weighted`] normal of each corner's vertex instead. `indices` must be a
/// triangle list whose indices are `< positions.len()`.
#[must_use]
pub fn flat(positions: &[Vec3], indices: &[u32]) -> (Vec<u32>, Vec<Vec3>) {
    let mut smooth: Option<Vec<Vec3>> = None;
    let mut normals = Vec::with_capacity(indices.len());
    for tri in indices.chunks_exact(3) {
        let p = [tri[0], tri[1], tri[2]].map(|i| positions[i as usize]);
        match (p[1] - p[0]).cross(p[2] - p[0]).try_normalize() {
            Some(n) => normals.extend([n; 3]),
            None => {
                let smooth = smooth.get_or_insert_with(|| angle_weighted(positions, indices));
                normals.extend(tri.iter().map(|&i| smooth[i as usize]));
            }
        }
    }
    (indices[..normals.len()].to_vec(), normals)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_normals_split_every_corner() {
        // Two triangles sharing the edge 0–2 of a square folded 90° along it: one in
        // z = 0 (normal +Z), one in the plane x = y (normal (1, −1, 0)/√2, by the winding).
        let p = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0) * 0.5 + Vec3::Z,
        ];
        let (source, n) = flat(&p, &[0, 1, 2, 0, 2, 3]);
        assert_eq!(source, [0, 1, 2, 0, 2, 3]);
        assert_eq!(&n[..3], &[Vec3::Z; 3]);
        let side = Vec3::new(1.0, -1.0, 0.0).normalize();
        for (k, n) in n.iter().enumerate().skip(3) {
            assert!((*n - side).length() < 1e-6, "{k}: {n}");
        }
    }

    #[test]
    fn flat_normals_of_a_degenerate_triangle_are_its_vertices_smooth_ones() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X * 2.0];
        // Triangle 2 (0, 1, 3) is a line: its corners take the smooth normals (+Z at 0
        // and 1 from triangle 1, the all-degenerate vertex 3 gets +Z as well).
        let (_, n) = flat(&p, &[0, 1, 2, 0, 1, 3]);
        assert_eq!(n, vec![Vec3::Z; 6]);
    }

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
