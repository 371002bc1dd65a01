//! Error of each method against the exact frames of analytic surfaces, under a bound per
//! method and size, set a little above what was measured (printed with `--nocapture`).
//!
//! The dominant error is at the u = 0/1 seam: each copy of a seam vertex sees the faces of
//! one side only, so its tangent is a chord direction, off by half a segment angle
//! (180°/nu: 11.25° at nu = 16, 1.41° at nu = 128, 5.63° on the 32-segment torus). Where the
//! seam's frame is excluded (the mirrored torus), the methods are within 0.0001° except
//! Lengyel's area weighting and the seed, which mix the chords unevenly. Uniform weighting
//! is worst next to a sphere's poles, where it gives the thin pole triangles a full vote.

mod common;

use common::*;
use tbn_core::analytic::{self, AnalyticMesh};
use tbn_core::{FaceWeighting, TangentMethod};

/// Max angle (degrees) and w mismatches against the exact frame, over corners where it is
/// defined.
fn error(mesh: &AnalyticMesh, method: TangentMethod) -> (f32, usize) {
    let f = run(&mesh.primitive, method);
    let mut max = 0.0f32;
    let mut w = 0;
    for c in 0..f.corner_count {
        let v = mesh.primitive.indices[c] as usize;
        let Some(exact) = mesh.exact[v] else {
            continue;
        };
        let t = f.corner(&mesh.primitive.indices, c);
        max = max.max(angle_deg(t, exact));
        if t.w != exact.w {
            w += 1;
        }
    }
    (max, w)
}

struct Case {
    name: &'static str,
    mesh: AnalyticMesh,
    /// Max-angle bound in degrees for (seed, lengyel-uniform, lengyel-area, lengyel-angle,
    /// mikktspace).
    bounds: [f32; 5],
}

#[test]
fn methods_stay_within_their_error_bounds() {
    let cases = [
        Case {
            name: "sphere 16x8",
            mesh: analytic::sphere(16, 8, 1.0),
            bounds: [10.5, 21.0, 10.5, 10.5, 10.5],
        },
        Case {
            name: "sphere 128x64",
            mesh: analytic::sphere(128, 64, 1.0),
            bounds: [1.41, 9.7, 1.41, 1.41, 1.41],
        },
        Case {
            name: "torus 32x16",
            mesh: analytic::torus(32, 16, 1.0, 0.3, false),
            bounds: [5.63; 5],
        },
        Case {
            name: "mirrored torus 32x16",
            mesh: analytic::torus(32, 16, 1.0, 0.3, true),
            bounds: [0.22, 1e-4, 0.22, 1e-4, 1e-4],
        },
        Case {
            name: "cylinder 24x2",
            mesh: analytic::cylinder(24, 2, 1.0, 1.0),
            bounds: [1e-4; 5],
        },
    ];
    let methods = [
        TangentMethod::Seed,
        TangentMethod::Lengyel(FaceWeighting::Uniform),
        TangentMethod::Lengyel(FaceWeighting::Area),
        TangentMethod::Lengyel(FaceWeighting::Angle),
        TangentMethod::MikkTSpace,
    ];
    for case in &cases {
        for method in &methods {
            let (max, w) = error(&case.mesh, *method);
            eprintln!(
                "{:<22} {:<28} max {max:>9.5}°  w mismatches {w}",
                case.name,
                method.to_string()
            );
        }
    }
    for case in &cases {
        for (m, method) in methods.iter().enumerate() {
            let (max, w) = error(&case.mesh, *method);
            assert!(max <= case.bounds[m], "{} {method}: {max}°", case.name);
            if *method == TangentMethod::Seed {
                // B' = T' × N: w = −1 everywhere, wrong wherever the UVs are not mirrored.
                assert!(w > 0, "{} seed", case.name);
            } else {
                assert_eq!(w, 0, "{} {method}", case.name);
            }
        }
    }
}
