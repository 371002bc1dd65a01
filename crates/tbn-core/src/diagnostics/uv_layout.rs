//! The UV layout of one primitive, read against its positions: degenerate and zero-UV-area
//! triangles, UV orientation, seams, islands, mirror edges, flipped triangles, boundary and
//! non-manifold edges.
//!
//! Positions are matched bit for bit (−0 = +0), so a seam is an edge whose two triangles
//! share both end positions but not both UVs. Islands are triangles of one UV orientation
//! connected across edges continuous in both position and UV (union-find).

use std::collections::HashMap;

use glam::{Vec2, Vec3};

use crate::mesh::NEXT_CORNER;

/// What [`read`] finds.
#[derive(Debug, Default)]
pub(crate) struct Layout {
    pub(crate) degenerate: Vec<u32>,
    pub(crate) zero_uv_area: Vec<u32>,
    pub(crate) boundary_edges: usize,
    /// One triangle of each non-manifold edge.
    pub(crate) non_manifold: Vec<u32>,
    /// One triangle of each seam edge.
    pub(crate) seams: Vec<u32>,
    /// Both sides of every seam edge, as (triangle, k) for the edge from corner k to k + 1.
    pub(crate) seam_edges: Vec<(u32, u8)>,
    pub(crate) mirror_edges: usize,
    /// Per triangle, its island (empty without UVs); per island, whether it is mirrored.
    pub(crate) triangle_island: Vec<u32>,
    pub(crate) island_mirrored: Vec<bool>,
    pub(crate) flipped: Vec<u32>,
}

/// Canonical bits for exact matching: −0 and +0 are the same.
fn bits(x: f32) -> u32 {
    if x == 0.0 { 0 } else { x.to_bits() }
}

/// For each vertex, the lowest vertex index with a bit-identical position.
pub(crate) fn weld_positions(positions: &[Vec3]) -> Vec<u32> {
    let mut first = HashMap::with_capacity(positions.len());
    positions
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            *first
                .entry([bits(p.x), bits(p.y), bits(p.z)])
                .or_insert(i as u32)
        })
        .collect()
}

pub(crate) struct UnionFind(pub(crate) Vec<u32>);

impl UnionFind {
    pub(crate) fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let parent = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = parent;
            x = parent;
        }
        x
    }

    pub(crate) fn union(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            self.0[hi as usize] = lo;
        }
    }
}

/// Per triangle: the sign of its UV area (0 where it has none), and the degenerate ones.
fn orientations(
    positions: &[Vec3],
    indices: &[u32],
    uvs: Option<&[Vec2]>,
    layout: &mut Layout,
) -> Vec<i8> {
    let tri_count = indices.len() / 3;
    let mut orientation = vec![0i8; tri_count];
    for (t, tri) in indices.chunks_exact(3).enumerate() {
        let i = [tri[0], tri[1], tri[2]].map(|i| i as usize);
        let p = i.map(|i| positions[i]);
        if (p[1] - p[0]).cross(p[2] - p[0]).length_squared() == 0.0 {
            layout.degenerate.push(t as u32);
        }
        if let Some(uvs) = uvs {
            let w = i.map(|i| uvs[i]);
            let area = (w[1] - w[0]).perp_dot(w[2] - w[0]);
            orientation[t] = if area > 0.0 {
                1
            } else if area < 0.0 {
                -1
            } else {
                layout.zero_uv_area.push(t as u32);
                0
            };
        }
    }
    orientation
}

/// A triangle edge by welded vertices: (lower, higher welded vertex, triangle, local edge
/// k from corner k to k + 1).
pub(crate) type WeldedEdge = (u32, u32, u32, u8);

/// The welded vertex of every vertex ([`weld_positions`]) and every triangle edge between
/// two different welded vertices, as (lower, higher welded vertex, triangle, local edge k
/// from corner k to k + 1), sorted so that the uses of one edge are adjacent.
pub(crate) fn welded_edges(positions: &[Vec3], indices: &[u32]) -> (Vec<u32>, Vec<WeldedEdge>) {
    let weld = weld_positions(positions);
    let mut edges: Vec<WeldedEdge> = Vec::with_capacity(indices.len());
    for (t, tri) in indices.chunks_exact(3).enumerate() {
        for e in 0..3 {
            let a = weld[tri[e] as usize];
            let b = weld[tri[NEXT_CORNER[e]] as usize];
            if a != b {
                edges.push((a.min(b), a.max(b), t as u32, e as u8));
            }
        }
    }
    edges.sort_unstable();
    (weld, edges)
}

/// Reads the layout of a valid triangle list; `uvs` are in the v-up convention.
pub(crate) fn read(positions: &[Vec3], indices: &[u32], uvs: Option<&[Vec2]>) -> Layout {
    let mut layout = Layout::default();
    let orientation = orientations(positions, indices, uvs, &mut layout);
    let tri_count = orientation.len();
    let (weld, edges) = welded_edges(positions, indices);
    let mut islands = UnionFind((0..tri_count as u32).collect());
    let mut same_side = vec![0u32; tri_count];
    let mut other_side = vec![0u32; tri_count];
    // The UV of triangle t at the corner whose welded position is `w`.
    let uv_at = |uvs: &[Vec2], t: u32, w: u32| -> Option<Vec2> {
        (0..3)
            .map(|k| indices[3 * t as usize + k] as usize)
            .find(|&v| weld[v] == w)
            .map(|v| uvs[v])
    };
    for run in edges.chunk_by(|a, b| (a.0, a.1) == (b.0, b.1)) {
        match run.len() {
            1 => layout.boundary_edges += 1,
            2 => {}
            _ => layout.non_manifold.push(run[0].2),
        }
        let Some(uvs) = uvs else { continue };
        let mut seam = false;
        for pair in run.windows(2) {
            let (x, y) = (pair[0], pair[1]);
            let same_uv = uv_at(uvs, x.2, x.0) == uv_at(uvs, y.2, y.0)
                && uv_at(uvs, x.2, x.1) == uv_at(uvs, y.2, y.1);
            if !same_uv {
                seam = true;
                continue;
            }
            let (ox, oy) = (orientation[x.2 as usize], orientation[y.2 as usize]);
            if ox == oy {
                islands.union(x.2, y.2);
                same_side[x.2 as usize] += 1;
                same_side[y.2 as usize] += 1;
            } else if ox != 0 && oy != 0 {
                layout.mirror_edges += 1;
                other_side[x.2 as usize] += 1;
                other_side[y.2 as usize] += 1;
            }
        }
        if seam {
            layout.seams.push(run[0].2);
            layout.seam_edges.extend(run.iter().map(|e| (e.2, e.3)));
        }
    }
    if uvs.is_some() {
        number_islands(&mut islands, &orientation, &mut layout);
        layout.flipped = (0..tri_count)
            .filter(|&t| same_side[t] == 0 && other_side[t] >= 2)
            .map(|t| t as u32)
            .collect();
    }
    layout
}

/// Island numbers in order of each island's first triangle, and which are mirrored.
fn number_islands(islands: &mut UnionFind, orientation: &[i8], layout: &mut Layout) {
    let mut number = HashMap::new();
    layout.triangle_island = Vec::with_capacity(orientation.len());
    for t in 0..orientation.len() as u32 {
        let root = islands.find(t);
        let next = number.len() as u32;
        let k = *number.entry(root).or_insert_with(|| {
            layout.island_mirrored.push(orientation[root as usize] < 0);
            next
        });
        layout.triangle_island.push(k);
    }
}
