//! Runs the `tbn check` diagnostics on a generated mesh with a mirror seam and a flipped
//! triangle, and prints the findings.
//!
//! ```text
//! cargo run -p tbn-inspector --example check_builtin
//! ```

use tbn_core::Scene;

fn main() {
    let mut torus = tbn_core::analytic::torus(32, 16, 1.0, 0.3, true).primitive;
    // Reverse one triangle (number 200, away from the mirror line): its UV orientation is
    // now the opposite of all its neighbours.
    torus.indices.swap(601, 602);
    let scene = Scene::from_primitive(torus);
    for d in tbn_core::diagnostics::examine_scene(&scene) {
        eprintln!(
            "mesh {} primitive {}: {} islands ({} mirrored, {} mirror edges), {} flipped, {} split vertices",
            d.mesh,
            d.primitive,
            d.islands.count,
            d.islands.mirrored,
            d.islands.mirror_edges,
            d.islands.flipped_triangles,
            d.split_vertices
        );
        for f in &d.findings {
            eprintln!(
                "  {:?}[{}]: {} {:?}",
                f.severity, f.code, f.message, f.elements
            );
        }
    }
}
