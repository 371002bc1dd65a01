//! Our MikkTSpace against bevy_mikktspace (byte-exact with the C reference) on generated,
//! random and adversarial meshes.

mod common;

use common::*;
use tbn_core::TangentMethod;
use tbn_core::analytic;

/// The agreement the issue asks for on clean meshes: every corner's w, and ≤ 0.001°.
const MAX_DEG: f32 = 0.001;

fn assert_agrees(p: &tbn_core::Primitive, what: &str) -> Agreement {
    let ours = run(p, TangentMethod::MikkTSpace);
    let reference = run(p, TangentMethod::MikkTSpaceReference);
    let a = compare(&p.indices, &ours, &reference);
    assert_eq!(a.w_mismatches, 0, "{what}: {a:?}");
    assert!(a.max_angle_deg <= MAX_DEG, "{what}: {a:?}");
    a
}

#[test]
fn analytic_surfaces_agree() {
    for (name, mesh) in [
        ("sphere", analytic::sphere(32, 16, 1.0)),
        ("torus", analytic::torus(48, 24, 1.0, 0.3, false)),
        ("mirrored torus", analytic::torus(48, 24, 1.0, 0.3, true)),
        ("cylinder", analytic::cylinder(24, 4, 0.5, 2.0)),
    ] {
        assert_agrees(&mesh.primitive, name);
    }
}

#[test]
fn random_clean_meshes_agree() {
    let mut rng = Rng::new(1);
    for i in 0..3000 {
        let p = random_mesh(&mut rng, false);
        assert_agrees(&p, &format!("random mesh {i}"));
    }
}

#[test]
fn adversarial_meshes_agree() {
    let mut rng = Rng::new(2);
    let mut worst = Agreement::default();
    for i in 0..3000 {
        let p = random_mesh(&mut rng, true);
        let a = assert_agrees(&p, &format!("adversarial mesh {i}"));
        if a.max_angle_deg > worst.max_angle_deg {
            worst = a;
        }
    }
    eprintln!("adversarial worst: {worst:?}");
}

#[test]
fn output_is_bitwise_identical_for_any_thread_count() {
    // Large enough that every parallel step splits into many tasks; the second with
    // degenerate triangles (two equal corners) in both halves of its triangles, which
    // several threads count at once.
    let mesh = analytic::torus(400, 200, 1.0, 0.3, true).primitive;
    let mut collapsed = mesh.clone();
    let triangles = collapsed.indices.len() / 3;
    let collapsing = (5..triangles).step_by(97);
    let degenerate = collapsing.len();
    for t in collapsing {
        collapsed.indices[3 * t + 2] = collapsed.indices[3 * t];
    }
    for (mesh, degenerate) in [(mesh, 0), (collapsed, degenerate)] {
        let with_threads = |n: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .expect("thread pool")
                .install(|| run(&mesh, TangentMethod::MikkTSpace))
        };
        let one = with_threads(1);
        assert_eq!(one.report.degenerate_triangles.len(), degenerate);
        for n in [2, 3, 8] {
            let many = with_threads(n);
            assert_eq!(one.tangents, many.tangents, "{n} threads");
            assert_eq!(one.remapped, many.remapped, "{n} threads");
            assert_eq!(one.copy_of, many.copy_of, "{n} threads");
            assert_eq!(one.report, many.report, "{n} threads");
        }
    }
}

/// `generate_corners` gives every corner the frame `generate` gives it, bit for bit, on
/// clean and adversarial meshes (degenerate, zero-UV-area and non-finite triangles), and
/// the same report (but for unreferenced vertices, which have no corner).
#[test]
fn per_corner_output_equals_the_split_output() {
    let mut rng = Rng::new(3);
    let mut meshes: Vec<(String, tbn_core::Primitive)> = (0..600)
        .map(|i| (format!("mesh {i}"), random_mesh(&mut rng, i % 2 == 1)))
        .collect();
    meshes.push((
        "mirrored torus".into(),
        analytic::torus(48, 24, 1.0, 0.3, true).primitive,
    ));
    for (what, p) in &meshes {
        let frames = run(p, TangentMethod::MikkTSpace);
        let corners = tbn_core::generate_corners(p.view(0)).expect("valid mesh");
        assert_eq!(corners.tangents.len(), p.indices.len(), "{what}");
        for (c, t) in corners.tangents.iter().enumerate() {
            let bits = |v: glam::Vec4| v.to_array().map(f32::to_bits);
            assert_eq!(
                bits(*t),
                bits(frames.corner(&p.indices, c)),
                "{what}: corner {c}"
            );
        }
        let mut expected = frames.report.clone();
        expected.unreferenced_vertices = 0;
        assert_eq!(corners.report, expected, "{what}");
    }
    // A mesh without its UVs is refused, as generate_view refuses it.
    let p = &meshes[0].1;
    let mut view = p.view(0);
    view.uvs = &[];
    assert!(tbn_core::generate_corners(view).is_err());
}
