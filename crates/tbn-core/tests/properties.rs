//! Property tests of the invariants every method promises.

mod common;

use common::*;
use glam::{Quat, Vec3, Vec4};
use proptest::prelude::*;
use tbn_core::{FaceWeighting, TangentMethod};

const UV_METHODS: [TangentMethod; 6] = [
    TangentMethod::Seed,
    TangentMethod::Lengyel(FaceWeighting::Uniform),
    TangentMethod::Lengyel(FaceWeighting::Area),
    TangentMethod::Lengyel(FaceWeighting::Angle),
    TangentMethod::MikkTSpace,
    TangentMethod::MikkTSpaceReference,
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// MikkTSpace does not depend on the order of the triangles, nor on which corner of a
    /// triangle is listed first (the mesh has no zero-UV-area triangles, whose orientation
    /// is the one order-dependent rule of the algorithm).
    #[test]
    fn mikktspace_is_order_invariant(seed in any::<u64>(), shift in 0usize..3) {
        let mut rng = common::Rng::new(seed);
        let p = random_mesh(&mut rng, false);
        let base = run(&p, TangentMethod::MikkTSpace);
        let tris = p.indices.len() / 3;
        // A random permutation of triangles, each rotated by `shift`.
        let mut order: Vec<usize> = (0..tris).collect();
        for i in (1..tris).rev() {
            order.swap(i, rng.below(i + 1));
        }
        let mut q = p.clone();
        q.indices.clear();
        for &t in &order {
            for k in 0..3 {
                q.indices.push(p.indices[3 * t + (k + shift) % 3]);
            }
        }
        let moved = run(&q, TangentMethod::MikkTSpace);
        for (new_t, &old_t) in order.iter().enumerate() {
            for k in 0..3 {
                let a = base.corner(&p.indices, 3 * old_t + (k + shift) % 3);
                let b = moved.corner(&q.indices, 3 * new_t + k);
                prop_assert_eq!(a.w, b.w);
                // Sums run in triangle order, so the bits may differ in the last place.
                prop_assert!(angle_deg(a, b) < 1e-3, "{} vs {}", a, b);
            }
        }
    }

    /// Rotating the mesh rotates every UV method's frames (the basis method is excluded: it
    /// is defined relative to the coordinate axes).
    #[test]
    fn methods_are_rotation_equivariant(
        nu in 8u32..32, nv in 4u32..12, mirror in any::<bool>(),
        axis in (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0), angle in 0.0f32..std::f32::consts::TAU,
    ) {
        // Not too coarse: with two segments the "tube" is a flat annulus whose normals lie
        // in its plane, and with three around, skewed triangles' ∂P/∂v come out exactly
        // opposite, which MikkTSpace's 180° threshold separates or not by rounding (a
        // cliff of the algorithm, seen with the reference too).
        let mesh = tbn_core::analytic::torus(nu, nv, 1.0, 0.35, mirror);
        let r = Quat::from_axis_angle(Vec3::from(axis).try_normalize().unwrap_or(Vec3::Y), angle);
        let mut rotated = mesh.primitive.clone();
        for p in &mut rotated.positions { *p = r * *p; }
        for n in &mut rotated.normals { *n = r * *n; }
        for method in UV_METHODS {
            let a = run(&mesh.primitive, method);
            let b = run(&rotated, method);
            let idx = &mesh.primitive.indices;
            for c in 0..a.corner_count {
                let v = idx[c] as usize;
                // On a mirror seam the seed's and Lengyel's sums cancel to rounding noise.
                if mesh.exact[v].is_none() { continue; }
                let (ta, tb) = (a.corner(idx, c), b.corner(idx, c));
                let expect = Vec4::from((r * ta.truncate(), ta.w));
                prop_assert_eq!(expect.w, tb.w, "{} corner {}", method, c);
                prop_assert!(angle_deg(expect, tb) < 2e-3, "{} corner {}: {} vs {}", method, c, expect, tb);
            }
        }
    }

    /// Every frame of every method is unit length, orthogonal to its vertex normal and has
    /// w = ±1, on clean and on adversarial meshes.
    #[test]
    fn frames_are_unit_and_orthogonal(seed in any::<u64>(), adversarial in any::<bool>()) {
        let mut rng = common::Rng::new(seed);
        let p = random_mesh(&mut rng, adversarial);
        for method in UV_METHODS.into_iter().chain([TangentMethod::Basis]) {
            let f = run(&p, method);
            if let Err(e) = f.check_guarantees(&p.view(0)) {
                prop_assert!(false, "{}: {}", method, e);
            }
            for (t, v) in f.tangents.iter().zip(f.source_vertices()) {
                let n = p.normals[v as usize];
                prop_assert!(t.truncate().dot(n).abs() < 1e-4, "{} {} n {}", method, t, n);
            }
        }
    }
}
