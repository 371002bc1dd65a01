//! Which edges are seams, their two sides corner by corner, and the chains they form.
//!
//! Positions are matched bit for bit (−0 = +0), as in [`crate::diagnostics`]. An edge
//! shared by exactly two triangles is a seam edge when, at either end, the two triangles'
//! corners differ in UV or in the handedness (sign of w) of the frames in use, or when the
//! two triangles' UV orientations differ (a mirror line: MikkTSpace splits it, even where
//! the UVs are continuous). Edges of one triangle or of more than two are not seams.
//!
//! A seam edge that is also a hard crease of the geometry (its two triangles' planes at
//! least `crease_deg` apart and its normals split) shades with a jump by design, whatever
//! the map: it is counted, not measured.
//!
//! Chains: seam edges joined at welded vertices where exactly two seam edges meet, so that
//! a chain runs from junction to junction (or round a loop).

use std::collections::HashMap;

use glam::{Mat2, Vec2, Vec3, Vec4};

use crate::diagnostics::angle_deg;
use crate::mesh::NEXT_CORNER;

use crate::diagnostics::uv_layout::{UnionFind, welded_edges};

/// One side of a seam edge: the corners (positions in the index list) at its two ends, in
/// the order of side 0's edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Side {
    pub(super) triangle: u32,
    pub(super) corners: [usize; 2],
}

/// A seam edge found by [`find`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Found {
    pub(super) sides: [Side; 2],
    /// The two triangles' UV orientations differ.
    pub(super) mirror: bool,
    /// Side 0's tangent-space x and y carried to side 1's (see [`carry`]).
    pub(super) carry: Mat2,
    /// Welded end vertices.
    pub(super) ends: [u32; 2],
}

/// The sign of each triangle's UV area in the v-up convention (0 without area).
fn orientation(indices: &[u32], uvs_up: &[Vec2], t: usize) -> f32 {
    let [a, b, c] = [0, 1, 2].map(|k| uvs_up[indices[3 * t + k] as usize]);
    let area = (b - a).perp_dot(c - a);
    if area > 0.0 {
        1.0
    } else if area < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The 2 × 2 map that takes a tangent-space (x, y) on side 0 to the one a continuous bake
/// stores on side 1. Tangent-space x and y run along +u and +v (v up: the bitangent points
/// up the image), so the map is the one between the two UV layouts along the edge: the
/// rotation taking side 0's edge direction `d0` to side 1's `d1`, or, across a mirror line
/// (`mirror`), the reflection that does. The identity where an edge has no UV length.
pub(super) fn carry(d0: Vec2, d1: Vec2, mirror: bool) -> Mat2 {
    let (Some(a), Some(b)) = (d0.try_normalize(), d1.try_normalize()) else {
        return Mat2::IDENTITY;
    };
    // Columns: where side 0's edge direction and its perpendicular go.
    let from = Mat2::from_cols(a, a.perp());
    let to = Mat2::from_cols(b, if mirror { -b.perp() } else { b.perp() });
    to * from.transpose()
}

/// What [`find`] reads: a valid triangle list with its normals, its UVs in the v-up
/// convention and its frames, one per corner.
pub(super) struct Mesh<'a> {
    pub(super) positions: &'a [Vec3],
    pub(super) normals: &'a [Vec3],
    pub(super) indices: &'a [u32],
    pub(super) uvs_up: &'a [Vec2],
    pub(super) frames: &'a [Vec4],
}

/// Edges [`find`] passed over.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Passed {
    /// Shared by more than two triangles.
    pub(super) non_manifold: usize,
    /// Seam edges on a hard crease.
    pub(super) creases: usize,
}

/// Normals further apart than this are split (degrees): well above f32 noise, well below
/// any intended hard edge.
const SPLIT_NORMAL_DEG: f32 = 0.5;

/// Whether an edge is a hard crease: normals split at an end, planes `crease_deg` apart.
fn is_crease(m: &Mesh<'_>, sides: &[Side; 2], crease_deg: f32) -> bool {
    let normal_at = |s: &Side, end: usize| m.normals[m.indices[s.corners[end]] as usize];
    let split = (0..2)
        .any(|e| angle_deg(normal_at(&sides[0], e), normal_at(&sides[1], e)) > SPLIT_NORMAL_DEG);
    let plane = |t: u32| {
        let [a, b, c] = [0, 1, 2].map(|k| m.positions[m.indices[3 * t as usize + k] as usize]);
        (b - a).cross(c - a).try_normalize()
    };
    match (plane(sides[0].triangle), plane(sides[1].triangle)) {
        (Some(p), Some(q)) => split && angle_deg(p, q) >= crease_deg,
        _ => false,
    }
}

/// Every seam edge of a mesh, but its creases (planes at least `crease_deg` apart).
pub(super) fn find(m: &Mesh<'_>, crease_deg: f32) -> (Vec<Found>, Passed) {
    let (positions, indices, uvs_up, frames) = (m.positions, m.indices, m.uvs_up, m.frames);
    let (weld, edges) = welded_edges(positions, indices);
    let mut found = Vec::new();
    let mut passed = Passed::default();
    for run in edges.chunk_by(|a, b| (a.0, a.1) == (b.0, b.1)) {
        if run.len() > 2 {
            passed.non_manifold += 1;
        }
        let [x, y] = run else { continue };
        let side0 = Side {
            triangle: x.2,
            corners: [
                3 * x.2 as usize + x.3 as usize,
                3 * x.2 as usize + NEXT_CORNER[x.3 as usize],
            ],
        };
        // Side 1's corners matched to side 0's ends by welded position.
        let at = |w: u32| -> usize {
            (0..3)
                .map(|k| 3 * y.2 as usize + k)
                .find(|&c| weld[indices[c] as usize] == w)
                .unwrap_or(3 * y.2 as usize)
        };
        let ends = side0.corners.map(|c| weld[indices[c] as usize]);
        let side1 = Side {
            triangle: y.2,
            corners: ends.map(at),
        };
        let uv = |c: usize| uvs_up[indices[c] as usize];
        let split_uv = (0..2).any(|e| uv(side0.corners[e]) != uv(side1.corners[e]));
        let split_w = (0..2)
            .any(|e| (frames[side0.corners[e]].w < 0.0) != (frames[side1.corners[e]].w < 0.0));
        let (o0, o1) = (
            orientation(indices, uvs_up, x.2 as usize),
            orientation(indices, uvs_up, y.2 as usize),
        );
        let mirror = o0 * o1 < 0.0;
        if !(split_uv || split_w || mirror) {
            continue;
        }
        if is_crease(m, &[side0, side1], crease_deg) {
            passed.creases += 1;
            continue;
        }
        let d = |s: &Side| uv(s.corners[1]) - uv(s.corners[0]);
        found.push(Found {
            sides: [side0, side1],
            mirror,
            carry: carry(d(&side0), d(&side1), mirror),
            ends,
        });
    }
    (found, passed)
}

/// Groups seam edges into chains (lists of edge numbers, in order of their first edge).
pub(super) fn chains(found: &[Found]) -> Vec<Vec<usize>> {
    let mut at_vertex: HashMap<u32, Vec<u32>> = HashMap::new();
    for (e, f) in found.iter().enumerate() {
        for w in f.ends {
            at_vertex.entry(w).or_default().push(e as u32);
        }
    }
    let mut groups = UnionFind((0..found.len() as u32).collect());
    for incident in at_vertex.values() {
        // A chain passes through a vertex where exactly two seam edges meet; it ends at a
        // junction (three or more) or a loose end (one).
        if let [a, b] = incident[..] {
            groups.union(a, b);
        }
    }
    let mut number: HashMap<u32, usize> = HashMap::new();
    let mut out: Vec<Vec<usize>> = Vec::new();
    for e in 0..found.len() {
        let root = groups.find(e as u32);
        let k = *number.entry(root).or_insert_with(|| {
            out.push(Vec::new());
            out.len() - 1
        });
        out[k].push(e);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::FRAC_1_SQRT_2;

    #[test]
    fn carrying_rotates_with_the_layout_and_reflects_across_a_mirror() {
        // Side 1's edge runs along +v where side 0's runs along +u: a quarter turn, so a
        // tangent-space +x on side 0 is +y on side 1.
        let r = carry(Vec2::X, Vec2::Y * 3.0, false);
        assert!((r * Vec2::X - Vec2::Y).length() < 1e-6);
        assert!((r * Vec2::Y + Vec2::X).length() < 1e-6);
        // A mirror along the edge (both along +u): x kept, y reversed.
        let m = carry(Vec2::X, Vec2::X, true);
        assert!((m * Vec2::new(0.3, 0.4) - Vec2::new(0.3, -0.4)).length() < 1e-6);
        // A mirror whose edges run at 45° to each other: still a reflection (det −1) that
        // takes d0 to d1.
        let d1 = Vec2::new(FRAC_1_SQRT_2, FRAC_1_SQRT_2);
        let m = carry(Vec2::X, d1, true);
        assert!((m.determinant() + 1.0).abs() < 1e-6);
        assert!((m * Vec2::X - d1).length() < 1e-6);
        assert_eq!(carry(Vec2::ZERO, Vec2::X, false), Mat2::IDENTITY);
    }

    fn edge(ends: [u32; 2]) -> Found {
        let side = Side {
            triangle: 0,
            corners: [0, 1],
        };
        Found {
            sides: [side, side],
            mirror: false,
            carry: Mat2::IDENTITY,
            ends,
        }
    }

    #[test]
    fn chains_run_between_junctions() {
        // A path 0-1-2-3, and a star at 10 with three arms: the path is one chain, each arm
        // its own.
        let found = [
            edge([0, 1]),
            edge([1, 2]),
            edge([2, 3]),
            edge([10, 11]),
            edge([10, 12]),
            edge([10, 13]),
        ];
        assert_eq!(
            chains(&found),
            vec![vec![0, 1, 2], vec![3], vec![4], vec![5]]
        );
    }
}
