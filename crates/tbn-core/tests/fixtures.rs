//! Hand-computed fixtures with exact expectations, and the documented results at the extremes.

mod common;

use common::*;
use glam::{Vec2, Vec3, Vec4};
use tbn_core::{FaceWeighting, Precision, TangentMethod, TangentOptions, UvConvention};

const ALL: [TangentMethod; 7] = [
    TangentMethod::Seed,
    TangentMethod::Lengyel(FaceWeighting::Uniform),
    TangentMethod::Lengyel(FaceWeighting::Area),
    TangentMethod::Lengyel(FaceWeighting::Angle),
    TangentMethod::MikkTSpace,
    TangentMethod::MikkTSpaceReference,
    TangentMethod::Basis,
];

/// The unit quad in z = 0 facing +Z, u along +X, v along +Y.
fn quad() -> tbn_core::Primitive {
    primitive(
        vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ],
        vec![Vec3::Z; 4],
        vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ],
        vec![0, 1, 2, 0, 2, 3],
    )
}

#[test]
fn single_quad() {
    // T = ∂P/∂u = +X and B = ∂P/∂v = +Y with N = +Z: a right-handed frame, so glTF's
    // w = +1 (cross(Z, X) = Y). The seed's B' = T' × N = X × Z = −Y: w = −1. Duff's basis
    // for +Z is (X, Y): w = +1.
    for method in ALL {
        let f = run(&quad(), method);
        let w = if method == TangentMethod::Seed {
            -1.0
        } else {
            1.0
        };
        assert_eq!(f.tangents, vec![Vec4::new(1.0, 0.0, 0.0, w); 4], "{method}");
        assert_eq!(f.split_vertices, 0, "{method}");
        assert_eq!(f.report.fallback_corners, 0, "{method}");
    }
}

#[test]
fn mirrored_pair_mikktspace_and_lengyel_split_the_seam() {
    // Left half: T = +X, w = +1. Right half: ∂P/∂u = −X and ∂P/∂v = +Y, so T = −X and
    // cross(Z, −X) = −Y = −B: w = −1. The two shared vertices get one frame per side.
    let left = Vec4::new(1.0, 0.0, 0.0, 1.0);
    let right = Vec4::new(-1.0, 0.0, 0.0, -1.0);
    for method in [
        TangentMethod::MikkTSpace,
        TangentMethod::MikkTSpaceReference,
        TangentMethod::Lengyel(FaceWeighting::Uniform),
        TangentMethod::Lengyel(FaceWeighting::Area),
        TangentMethod::Lengyel(FaceWeighting::Angle),
    ] {
        let mesh = mirrored_pair();
        let f = run(&mesh, method);
        for c in 0..6 {
            assert_eq!(f.corner(&mesh.indices, c), left, "{method} corner {c}");
        }
        for c in 6..12 {
            assert_eq!(f.corner(&mesh.indices, c), right, "{method} corner {c}");
        }
        // Only the right half's corners on the two shared vertices use the copies.
        let remapped: Vec<u32> = f.remapped.iter().map(|r| r.corner).collect();
        let expected: Vec<u32> = (6..12u32)
            .filter(|&c| [1, 2].contains(&mesh.indices[c as usize]))
            .collect();
        assert_eq!(remapped, expected, "{method}");
        assert_eq!(f.split_vertices, 2, "{method}");
        assert_eq!(f.tangents.len(), 8, "{method}");
        // Original vertices keep their first corner's frame (both first used on the left).
        assert_eq!(f.per_original_vertex()[1], left);
        assert_eq!(f.per_original_vertex()[2], left);
    }
}

#[test]
fn mirrored_pair_seed_gets_it_wrong_as_documented() {
    // Unweighted sums at the shared vertices: vertex 1 is in one left triangle (+X) and two
    // right ones (−X) → −X; vertex 2 in two left (+X) and one right (−X) → +X. w is −1
    // everywhere (B' = T' × N), and nothing is split.
    let f = run(&mirrored_pair(), TangentMethod::Seed);
    let x = |s: f32| Vec4::new(s, 0.0, 0.0, -1.0);
    assert_eq!(
        f.tangents,
        vec![x(1.0), x(-1.0), x(1.0), x(1.0), x(-1.0), x(-1.0)]
    );
    assert_eq!(f.split_vertices, 0);
}

/// Our MikkTSpace or the reference port.
fn is_mikktspace(method: TangentMethod) -> bool {
    matches!(
        method,
        TangentMethod::MikkTSpace | TangentMethod::MikkTSpaceReference
    )
}

#[test]
fn zero_uv_area_triangle() {
    // All three UVs equal: no UV derivative. Every UV method reports the triangle and the
    // corners fall back to the basis frame of +Z, which is (1, 0, 0, +1); the MikkTSpace
    // methods keep its T with w = −1, as the C reference writes (1, 0, 0, −1) there.
    let p = primitive(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        vec![Vec3::Z; 3],
        vec![Vec2::splat(0.5); 3],
        vec![0, 1, 2],
    );
    for method in ALL {
        let f = run(&p, method);
        let w = if is_mikktspace(method) { -1.0 } else { 1.0 };
        assert_eq!(f.tangents, vec![Vec4::new(1.0, 0.0, 0.0, w); 3], "{method}");
        if matches!(method, TangentMethod::Basis) {
            continue;
        }
        assert_eq!(f.report.fallback_corners, 3, "{method}");
        if method != TangentMethod::MikkTSpaceReference {
            assert_eq!(f.report.zero_uv_area_triangles, vec![0], "{method}");
        }
    }
}

#[test]
fn gltf_uv_convention_negates_w_only() {
    // The same quad with glTF (top-left) UVs v' = 1 − v: image "up" is now −v', so the
    // frame must not change. Reading the flipped UVs as bottom-left instead negates w.
    let mut gl = quad();
    for uv in &mut gl.uv_sets[0] {
        uv.y = 1.0 - uv.y;
    }
    gl.uv_convention = UvConvention::TopLeft;
    let mut raw = gl.clone();
    raw.uv_convention = UvConvention::BottomLeft;
    for method in [
        TangentMethod::MikkTSpace,
        TangentMethod::Lengyel(FaceWeighting::Angle),
    ] {
        assert_eq!(run(&gl, method).tangents, run(&quad(), method).tangents);
        let flipped = run(&raw, method);
        assert!(
            flipped
                .tangents
                .iter()
                .all(|t| *t == Vec4::new(1.0, 0.0, 0.0, -1.0))
        );
    }
}

/// The guarantees every method documents (`TangentFrames::check_guarantees`).
fn assert_sane(f: &tbn_core::TangentFrames, p: &tbn_core::Primitive, what: &str) {
    if let Err(e) = f.check_guarantees(&p.view(0)) {
        panic!("{what}: {e}");
    }
}

#[test]
fn all_degenerate_mesh_falls_back_everywhere() {
    // Every triangle has two or three coincident positions: no method panics, every
    // corner gets the basis frame of its normal and is counted. (A triangle with collinear
    // but distinct positions is not in this class: it still has a UV derivative along its
    // line, which every UV method uses.)
    let p = primitive(
        vec![Vec3::ZERO, Vec3::ZERO, Vec3::X, Vec3::X],
        vec![Vec3::Y; 4],
        vec![Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE],
        vec![0, 1, 2, 0, 2, 3, 1, 1, 1],
    );
    let basis = tbn_core::tangents::basis::frame_from_normal(Vec3::Y);
    for method in ALL {
        let f = run(&p, method);
        assert_sane(&f, &p, &method.to_string());
        // The MikkTSpace methods: the C reference's w where it has no frame, −1.
        let expected = match is_mikktspace(method) {
            true => basis.truncate().extend(-1.0),
            false => basis,
        };
        assert!(
            f.tangents.iter().all(|&t| t == expected),
            "{method}: {:?}",
            f.tangents
        );
        if method != TangentMethod::Basis {
            assert_eq!(f.report.fallback_corners, 9, "{method}");
        }
    }
}

#[test]
fn extreme_scales_give_the_unit_scale_directions() {
    // Positions at 1e-30 underflow every f32 cross product of edges and at 1e30 overflow
    // them; the exact power-of-two rescale makes the directions those of the unit mesh.
    let mesh = tbn_core::analytic::torus(24, 12, 1.0, 0.4, true);
    let base = mesh.primitive;
    for method in ALL {
        let reference = run(&base, method);
        for scale in [1e-30f32, 1e30, 2f32.powi(-100), 2f32.powi(100)] {
            let mut p = base.clone();
            for x in &mut p.positions {
                *x *= scale;
            }
            let f = run(&p, method);
            assert_sane(&f, &p, &format!("{method} at {scale:e}"));
            if method == TangentMethod::MikkTSpaceReference {
                // Documented: the reference is run on the data as given.
                continue;
            }
            // Only where the frame is well defined: on the mirror seam the seed's and
            // Lengyel's sums of +T and −T cancel, and their direction is rounding noise.
            let a = compare_where(&p.indices, &f, &reference, |v| mesh.exact[v].is_some());
            assert_eq!(a.w_mismatches, 0, "{method} at {scale:e}: {a:?}");
            assert!(a.max_angle_deg < 1e-3, "{method} at {scale:e}: {a:?}");
            if scale.log2().fract() == 0.0 {
                // A power of two scales exactly: bit-identical frames.
                assert_eq!(f.tangents, reference.tangents, "{method} at {scale:e}");
            }
        }
    }
}

#[test]
fn tiny_and_huge_normals_still_give_unit_frames() {
    // Normals of length 1e-22 square to f32 denormals and normalise to length 0.9995;
    // of length 1e20 they overflow. Found by the fuzzers (fuzz/regressions/): every
    // method's frames must stay unit, and the basis frame of a scaled normal is that of
    // the unit normal.
    let base = tbn_core::analytic::torus(16, 8, 1.0, 0.4, true).primitive;
    for scale in [1e-22f32, 1e20, 2f32.powi(-80), 2f32.powi(70)] {
        let mut p = base.clone();
        for n in &mut p.normals {
            *n *= scale;
        }
        for method in ALL {
            assert_sane(
                &run(&p, method),
                &p,
                &format!("{method} with normals × {scale:e}"),
            );
        }
        // The basis frames are those of the unit normals (up to the components the scaled
        // normals lost to denormals).
        let (f, unit) = (
            run(&p, TangentMethod::Basis),
            run(&base, TangentMethod::Basis),
        );
        for (a, b) in f.tangents.iter().zip(&unit.tangents) {
            assert!(
                (*a - *b).abs().max_element() < 1e-6,
                "{scale:e}: {a} vs {b}"
            );
        }
    }
    // The helper itself, by hand: (3, 4, 0) × 2^-130 (denormal components) is (0.6, 0.8, 0).
    let tiny = Vec3::new(3.0, 4.0, 0.0) * 2f32.powi(-130);
    assert_eq!(
        tbn_core::tangents::basis::unit(tiny),
        Some(Vec3::new(0.6, 0.8, 0.0))
    );
    assert_eq!(tbn_core::tangents::basis::unit(Vec3::ZERO), None);
    assert_eq!(
        tbn_core::tangents::basis::unit(Vec3::new(f32::NAN, 0.0, 1.0)),
        None
    );
}

#[test]
fn nan_input_is_excluded_not_propagated() {
    // A NaN position poisons only the triangles that use it: they are reported, their
    // corners fall back, the rest of the mesh is as without them, and nothing is NaN.
    let clean = tbn_core::analytic::cylinder(12, 3, 1.0, 1.0).primitive;
    let mut p = clean.clone();
    let bad = p.indices[0] as usize;
    p.positions[bad] = Vec3::new(f32::NAN, 0.0, 0.0);
    p.normals[5] = Vec3::splat(f32::INFINITY);
    for method in ALL {
        let f = run(&p, method);
        assert_sane(&f, &p, &method.to_string());
        if method != TangentMethod::Basis {
            assert!(!f.report.non_finite_triangles.is_empty(), "{method}");
            assert!(f.report.fallback_corners > 0, "{method}");
        }
    }
}

#[test]
fn f64_precision_is_offered_and_agrees_on_clean_meshes() {
    let mesh = tbn_core::analytic::sphere(32, 16, 1.0);
    for method in [
        TangentMethod::Seed,
        TangentMethod::Lengyel(FaceWeighting::Angle),
    ] {
        let f32_frames = run(&mesh.primitive, method);
        let f64_frames = tbn_core::generate(
            &mesh.primitive,
            &TangentOptions {
                precision: Precision::F64,
                ..TangentOptions::new(method)
            },
        )
        .unwrap();
        // At the poles the fan's tangents cancel and their sum's direction is rounding
        // noise in either precision; compare where the frame is defined.
        let a = compare_where(&mesh.primitive.indices, &f32_frames, &f64_frames, |v| {
            mesh.exact[v].is_some()
        });
        assert_eq!(a.w_mismatches, 0);
        // Angle weighting's f32 acos is good to ~0.003° next to the poles.
        assert!(a.max_angle_deg < 1e-2, "{method}: {a:?}");
    }
}

#[test]
fn f64_resolves_a_uv_sliver_that_f32_rounds_to_zero_area() {
    // du1 = 1 + 2^-23, dv1 = 1, du2 = 1, dv2 = 1 − 2^-23: det = −2^-46 exactly, but the f32
    // product du1·dv2 = 1 − 2^-46 rounds to 1, so f32 sees det = 0 (no derivative), while
    // f64 products of f32 inputs are exact and find a (mirrored) sliver.
    let e = 2f32.powi(-23);
    let p = primitive(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        vec![Vec3::Z; 3],
        vec![Vec2::ZERO, Vec2::new(1.0 + e, 1.0), Vec2::new(1.0, 1.0 - e)],
        vec![0, 1, 2],
    );
    let options = |precision| TangentOptions {
        precision,
        ..TangentOptions::new(TangentMethod::Lengyel(FaceWeighting::Area))
    };
    let single = tbn_core::generate(&p, &options(Precision::F32)).unwrap();
    assert_eq!(single.report.zero_uv_area_triangles, vec![0]);
    assert_eq!(single.report.fallback_corners, 3);
    let double = tbn_core::generate(&p, &options(Precision::F64)).unwrap();
    assert!(double.report.zero_uv_area_triangles.is_empty());
    assert_eq!(double.report.fallback_corners, 0);
    assert!(
        double.tangents.iter().all(|t| t.w == -1.0),
        "{:?}",
        double.tangents
    );
}

#[test]
fn bad_input_is_a_typed_error() {
    let mut p = quad();
    p.indices[4] = 9;
    let e = tbn_core::generate(&p, &TangentOptions::default()).unwrap_err();
    assert!(e.to_string().contains("index #4 is 9"), "{e}");
    let mut p = quad();
    p.normals.pop();
    let e = tbn_core::generate(&p, &TangentOptions::default()).unwrap_err();
    assert!(e.to_string().contains("NORMAL has 3 elements"), "{e}");
    let mut p = quad();
    p.uv_sets.clear();
    let e = tbn_core::generate(&p, &TangentOptions::default()).unwrap_err();
    assert!(e.to_string().contains("no UV set 0"), "{e}");
    // Basis needs no UVs.
    assert!(tbn_core::generate(&p, &TangentOptions::new(TangentMethod::Basis)).is_ok());
}
