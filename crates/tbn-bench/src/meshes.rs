//! The benchmark meshes.

use glam::Vec4;
use tbn_core::Primitive;
use tbn_core::analytic::{self, AnalyticMesh};

/// One benchmark input.
pub struct BenchMesh {
    /// Name in the JSON (`torus`, `sphere`, `torus-mirrored`, `torus-degenerate`, `toycar`;
    /// `torus-shuffled` in `profile` only).
    pub name: &'static str,
    /// The geometry.
    pub primitive: Primitive,
    /// Exact per-vertex frames, for analytic meshes.
    pub exact: Option<Vec<Option<Vec4>>>,
}

fn analytic_mesh(name: &'static str, m: AnalyticMesh) -> BenchMesh {
    BenchMesh {
        name,
        primitive: m.primitive,
        exact: Some(m.exact),
    }
}

/// The torus of about `triangles` triangles.
pub fn torus(triangles: usize, mirrored: bool) -> BenchMesh {
    let (nu, nv) = analytic::segments_for(triangles);
    let name = if mirrored { "torus-mirrored" } else { "torus" };
    analytic_mesh(name, analytic::torus(nu, nv, 1.0, 0.3, mirrored))
}

/// The UV sphere of about `triangles` triangles.
pub fn sphere(triangles: usize) -> BenchMesh {
    let (nu, nv) = analytic::segments_for(triangles);
    analytic_mesh("sphere", analytic::sphere(nu, nv, 1.0))
}

/// A torus in which every fourth triangle is collapsed onto an edge (coincident vertices):
/// the degenerate-triangle paths of every method.
pub fn degenerate(triangles: usize) -> BenchMesh {
    let (nu, nv) = analytic::segments_for(triangles);
    let mut m = analytic::torus(nu, nv, 1.0, 0.3, false).primitive;
    for t in (0..m.indices.len() / 3).step_by(4) {
        m.indices[3 * t + 1] = m.indices[3 * t];
    }
    BenchMesh {
        name: "torus-degenerate",
        primitive: m,
        exact: None,
    }
}

/// The torus of about `triangles` triangles with its triangles in a scrambled order
/// ([`tbn_core::analytic::scrambled_triangles`]): the same frames, but each triangle's
/// vertices far from the last one's. For `profile`.
pub fn shuffled(triangles: usize) -> BenchMesh {
    let mut m = torus(triangles, false);
    m.primitive.indices = tbn_core::analytic::scrambled_triangles(&m.primitive.indices);
    m.name = "torus-shuffled";
    m
}

/// ToyCar's three primitives merged into one (UV set 0), when the shared assets exist.
pub fn toycar() -> Option<BenchMesh> {
    let dir = tbn_test_assets::dir().ok()?;
    let scene = tbn_core::loaders::load(&dir.join("ToyCar/glTF/ToyCar.gltf")).ok()?;
    let mut merged = Primitive {
        uv_sets: vec![Vec::new()],
        ..tbn_core::Primitive::empty(tbn_core::UvConvention::TopLeft)
    };
    for (_, p) in scene.primitives() {
        let p = &p.primitive;
        let base = merged.positions.len() as u32;
        merged.positions.extend_from_slice(&p.positions);
        merged.normals.extend_from_slice(&p.normals);
        merged.uv_sets[0].extend_from_slice(p.uvs(0)?);
        merged.indices.extend(p.indices.iter().map(|i| i + base));
    }
    Some(BenchMesh {
        name: "toycar",
        primitive: merged,
        exact: None,
    })
}
