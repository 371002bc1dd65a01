//! Computes tangents for a file (or a generated mirrored torus) with every method and prints
//! how far each is from MikkTSpace.
//!
//! ```text
//! cargo run -p tbn-core --example tangents -- [FILE.gltf|FILE.glb|FILE.obj]
//! ```

use tbn_core::diagnostics::AngleStats;
use tbn_core::{FaceWeighting, Scene, TangentMethod, TangentOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = match std::env::args_os().nth(1) {
        Some(path) => tbn_core::loaders::load(path.as_ref())?,
        None => Scene::from_primitive(tbn_core::analytic::torus(64, 32, 1.0, 0.3, true).primitive),
    };
    let methods = [
        TangentMethod::Seed,
        TangentMethod::Lengyel(FaceWeighting::Uniform),
        TangentMethod::Lengyel(FaceWeighting::Area),
        TangentMethod::Lengyel(FaceWeighting::Angle),
        TangentMethod::MikkTSpaceReference,
        TangentMethod::Basis,
    ];
    for (mesh, p) in scene.primitives() {
        let prim = &p.primitive;
        if prim.uv_sets.is_empty() {
            eprintln!("mesh {mesh} primitive {}: no UVs, skipped", p.index);
            continue;
        }
        let mikk = tbn_core::generate(prim, &TangentOptions::default())?;
        eprintln!(
            "mesh {mesh} primitive {}: {} vertices, {} triangles, MikkTSpace split {} vertices",
            p.index,
            prim.vertex_count(),
            prim.triangle_count(),
            mikk.split_vertices
        );
        for method in methods {
            let f = tbn_core::generate(prim, &TangentOptions::new(method))?;
            let idx = &prim.indices;
            let s =
                AngleStats::per_corner(idx.len(), |c| f.corner(idx, c), |c| mikk.corner(idx, c));
            eprintln!(
                "  {:<30} vs mikktspace: w mismatches {:>6} / {}, angle p99 {:>8.4}°, max {:>8.4}°",
                method.to_string(),
                s.w_mismatches,
                s.corners,
                s.p99_deg,
                s.max_deg
            );
        }
    }
    Ok(())
}
