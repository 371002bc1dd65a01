//! Diagnostics on hand-made fixtures with exact expected counts.

mod common;

use common::primitive;
use glam::{Vec2, Vec3, Vec4};
use tbn_core::Scene;
use tbn_core::diagnostics::{Elements, PrimitiveDiagnostics, examine};

fn diagnose(p: tbn_core::Primitive) -> PrimitiveDiagnostics {
    let scene = Scene::from_primitive(p);
    let prim = &scene.meshes[0].primitives[0].primitive;
    examine(&scene, 0, 0, prim)
}

fn codes(d: &PrimitiveDiagnostics) -> Vec<&'static str> {
    d.findings.iter().map(|f| f.code).collect()
}

fn quad(uvs: [Vec2; 4]) -> tbn_core::Primitive {
    primitive(
        vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
        vec![Vec3::Z; 4],
        uvs.to_vec(),
        vec![0, 1, 2, 0, 2, 3],
    )
}

#[test]
fn clean_quad() {
    let d = diagnose(quad([Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y]));
    assert_eq!(d.boundary_edges, 4);
    assert_eq!(d.uv_seam_edges, 0);
    assert_eq!(d.islands.count, 1);
    assert_eq!(d.islands.mirrored, 0);
    assert_eq!(d.split_vertices, 0);
    assert!(d.findings.is_empty(), "{:?}", d.findings);
}

#[test]
fn uv_seam_splits_islands() {
    // The diagonal 0–2 is shared in position but triangle 2 (0, 2, 3) uses its own copies of
    // vertices 0 and 2 with shifted UVs: one seam edge, two islands.
    let p = primitive(
        vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::Y,
            Vec3::ZERO,
            Vec3::new(1.0, 1.0, 0.0),
        ],
        vec![Vec3::Z; 6],
        vec![
            Vec2::ZERO,
            Vec2::X,
            Vec2::ONE,
            Vec2::new(2.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(2.0, 1.0) + Vec2::X,
        ],
        vec![0, 1, 2, 4, 5, 3],
    );
    let d = diagnose(p);
    assert_eq!(d.uv_seam_edges, 1);
    // Both sides of the seam: triangle 0's edge 2 (corner 2 → 0) and triangle 1's edge 0
    // (vertex 4 → 5), the same diagonal in position.
    let mut sides = d.seam_edges.clone();
    sides.sort_unstable();
    assert_eq!(sides, vec![(0, 2), (1, 0)]);
    assert_eq!(d.islands.count, 2);
    assert_eq!(d.triangle_island, vec![0, 1]);
    assert_eq!(d.island_mirrored, vec![false, false]);
    assert_eq!(d.boundary_edges, 4);
}

#[test]
fn mirrored_halves_sharing_the_mirror_line() {
    // As in the tangent fixture: the right quad mirrors u and shares the edge x = 1 with
    // the same UVs. Two islands (one mirrored), one continuous mirror edge, no flipped
    // triangle, and MikkTSpace splits the two vertices on the mirror line.
    let p = common::mirrored_pair();
    let d = diagnose(p);
    assert_eq!(d.islands.count, 2);
    assert_eq!(d.islands.mirrored, 1);
    assert_eq!(d.islands.mirror_edges, 1);
    assert_eq!(d.islands.flipped_triangles, 0);
    assert_eq!(d.split_vertices, 2);
    assert!(d.findings.is_empty(), "{:?}", d.findings);
}

#[test]
fn flipped_triangle_is_found() {
    // Triangle 0 = (0, 1, 2) has UV orientation +; its neighbours across edges 0–1 and 1–2
    // fold back over it in UV (vertex 3 at (0.5, 0.5), vertex 4 at (0.2, 0.2)), so both
    // have orientation −: triangle 0 is flipped relative to everything around it.
    let p = primitive(
        vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::new(0.5, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ],
        vec![Vec3::Z; 5],
        vec![
            Vec2::ZERO,
            Vec2::X,
            Vec2::Y,
            Vec2::splat(0.5),
            Vec2::splat(0.2),
        ],
        vec![0, 1, 2, 1, 0, 3, 2, 1, 4],
    );
    let d = diagnose(p);
    assert_eq!(d.islands.flipped_triangles, 1);
    assert_eq!(d.islands.mirror_edges, 2);
    assert_eq!(codes(&d), ["flipped-uv-triangles"]);
    assert_eq!(d.findings[0].elements, Elements::Triangles(vec![0]));
}

#[test]
fn degenerate_and_non_manifold() {
    // A quad plus a fin on edge 0–1 (a third triangle on it) and a triangle collapsed to a
    // line (vertices 0, 1 and the midpoint of 0–1).
    let mut p = quad([Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y]);
    p.positions
        .extend([Vec3::new(0.5, 0.0, 1.0), Vec3::new(0.5, 0.0, 0.0)]);
    p.normals.extend([Vec3::Y, Vec3::Z]);
    p.uv_sets[0].extend([Vec2::new(0.5, 0.5), Vec2::new(0.5, 0.0)]);
    p.indices.extend([1, 0, 4, 0, 5, 1]);
    let d = diagnose(p);
    assert_eq!(d.non_manifold_edges, 1);
    assert_eq!(d.degenerate_triangles, 1);
    assert_eq!(codes(&d), ["degenerate-triangles", "non-manifold-edges"]);
    assert_eq!(d.findings[0].elements, Elements::Triangles(vec![3]));
}

#[test]
fn stored_tangent_lint() {
    // Stored tangents with every defect: vertex 0 not unit, vertex 1 w = 0.5, vertex 2
    // tilted out of the tangent plane, vertex 3 with w = −1 (mixed w in triangle 1, the only
    // one that uses vertex 3).
    let mut p = quad([Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y]);
    p.tangents = Some(vec![
        Vec4::new(2.0, 0.0, 0.0, 1.0),
        Vec4::new(1.0, 0.0, 0.0, 0.5),
        Vec4::from((Vec3::new(1.0, 0.0, 0.2).normalize(), 1.0)),
        Vec4::new(1.0, 0.0, 0.0, -1.0),
    ]);
    let d = diagnose(p);
    let s = d.stored_tangents.as_ref().unwrap();
    assert_eq!((s.non_unit, s.bad_w, s.not_orthogonal), (1, 1, 1));
    assert_eq!(s.mixed_w_triangles, 1);
    let vs = s.vs_mikktspace.unwrap();
    assert_eq!(vs.corners, 6);
    // Only vertex 3's corner: w = 0.5 has the sign of MikkTSpace's +1.
    assert_eq!(vs.w_mismatches, 1);
    assert_eq!(
        codes(&d),
        [
            "invalid-stored-tangents",
            "stored-tangents-not-orthogonal",
            "mixed-handedness-triangles",
            "stored-tangents-differ-from-mikktspace"
        ]
    );
    assert!(matches!(
        d.decision,
        tbn_core::policy::Decision::NotNeeded { .. }
    ));
}
