//! Parametric surfaces with exactly known tangent frames, for tests and benchmarks.
//!
//! Each surface is a grid over (u, v) ∈ [0, 1]², UVs in the bottom-left (v up)
//! convention, vertices duplicated along the u = 0/1 seam, triangles wound
//! counter-clockwise seen from outside, and normals taken from the exact surface normal.
//! The exact frame at a vertex is T = normalize(∂P/∂u_tex) with w = +1 where the
//! parametrisation is right-handed (cross(N, ∂P/∂u) points along ∂P/∂v), −1 where the
//! texture is mirrored. It is `None` where it is undefined: at a sphere's poles (∂P/∂u = 0)
//! and on a mirror seam (two frames meet).

use std::f32::consts::TAU;

use glam::{Vec2, Vec3, Vec4};

use crate::mesh::{Primitive, UvConvention};

/// A generated primitive and its exact frames.
#[derive(Clone, Debug)]
pub struct AnalyticMesh {
    /// The mesh (one UV set, bottom-left convention, exact normals, no stored tangents).
    pub primitive: Primitive,
    /// Exact per-vertex frames in glTF's convention, `None` where undefined.
    pub exact: Vec<Option<Vec4>>,
}

/// Builds an `nu × nv` grid: `surface(u, v)` returns (position, ∂P/∂u, normal) at the
/// parameter; `tex_u(u)` maps the parameter to the texture's u, whose derivative sign
/// decides w (mirroring).
fn grid(
    nu: u32,
    nv: u32,
    surface: impl Fn(f32, f32) -> (Vec3, Vec3, Vec3),
    tex_u: impl Fn(f32) -> (f32, f32),
    defined: impl Fn(f32, f32) -> bool,
) -> AnalyticMesh {
    let nu = nu.max(3);
    let nv = nv.max(1);
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let mut exact = Vec::new();
    for j in 0..=nv {
        for i in 0..=nu {
            let u = i as f32 / nu as f32;
            let v = j as f32 / nv as f32;
            let (p, dpdu, n) = surface(u, v);
            let (tu, dtu) = tex_u(u);
            positions.push(p);
            normals.push(n);
            uvs.push(Vec2::new(tu, v));
            let t = dpdu * dtu.signum();
            exact.push(
                (defined(u, v) && dtu != 0.0)
                    .then(|| t.try_normalize())
                    .flatten()
                    .map(|t| Vec4::from((t, dtu.signum()))),
            );
        }
    }
    let row = nu + 1;
    let mut indices = Vec::with_capacity((6 * nu * nv) as usize);
    for j in 0..nv {
        for i in 0..nu {
            let a = j * row + i;
            let b = a + 1;
            let c = a + row + 1;
            let d = a + row;
            indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
    AnalyticMesh {
        primitive: Primitive {
            positions,
            normals,
            normals_reconstructed: false,
            uv_sets: vec![uvs],
            uv_convention: UvConvention::BottomLeft,
            tangents: None,
            indices,
            material: None,
        },
        exact,
    }
}

/// A UV sphere of radius `radius`: u around the y axis, v from the south pole (v = 0) to
/// the north pole. `2·nu·nv` triangles (those at the poles are degenerate in UV space
/// only if `nv` is tiny; their pole corners have no exact frame).
#[must_use]
pub fn sphere(nu: u32, nv: u32, radius: f32) -> AnalyticMesh {
    grid(
        nu,
        nv,
        |u, v| {
            let (sp, cp) = (TAU * u).sin_cos();
            let (st, ct) = (std::f32::consts::PI * v).sin_cos();
            let n = Vec3::new(st * cp, -ct, -st * sp);
            let dpdu = Vec3::new(-sp, 0.0, -cp);
            (n * radius, dpdu, n)
        },
        |u| (u, 1.0),
        |_, v| v > 0.0 && v < 1.0,
    )
}

/// A torus around the y axis with major radius `major` and tube radius `minor`. With
/// `mirror_u`, the texture's u runs 0 → 1 over the first half and back 1 → 0 over the
/// second: a mirror seam at u = 0.5 (and at u = 0/1), where the exact frame is undefined.
#[must_use]
pub fn torus(nu: u32, nv: u32, major: f32, minor: f32, mirror_u: bool) -> AnalyticMesh {
    let nu = if mirror_u {
        nu.max(4).div_ceil(2) * 2
    } else {
        nu
    };
    grid(
        nu,
        nv,
        |u, v| {
            let (sp, cp) = (TAU * u).sin_cos();
            let (ss, cs) = (TAU * v).sin_cos();
            let ring = major + minor * cs;
            let p = Vec3::new(ring * cp, minor * ss, -ring * sp);
            let n = Vec3::new(cs * cp, ss, -cs * sp);
            let dpdu = Vec3::new(-sp, 0.0, -cp);
            (p, dpdu, n)
        },
        move |u| {
            if !mirror_u {
                (u, 1.0)
            } else if u <= 0.5 {
                (2.0 * u, 1.0)
            } else {
                (2.0 - 2.0 * u, -1.0)
            }
        },
        move |u, _| !mirror_u || (u != 0.0 && u != 0.5 && u != 1.0),
    )
}

/// An open cylinder of radius `radius` and height `height` around the y axis.
pub fn cylinder(nu: u32, nv: u32, radius: f32, height: f32) -> AnalyticMesh {
    grid(
        nu,
        nv,
        |u, v| {
            let (sp, cp) = (TAU * u).sin_cos();
            let n = Vec3::new(cp, 0.0, -sp);
            (
                Vec3::new(radius * cp, height * (v - 0.5), -radius * sp),
                Vec3::new(-sp, 0.0, -cp),
                n,
            )
        },
        |u| (u, 1.0),
        |_, _| true,
    )
}

/// The number of `(nu, nv)` segments to give a torus about `triangles` triangles with a
/// 2:1 aspect.
pub fn segments_for(triangles: usize) -> (u32, u32) {
    let nv = ((triangles as f64 / 4.0).sqrt().round() as u32).max(3);
    (2 * nv, nv)
}

/// The triangles of `indices` (three indices each) in a scrambled order: a fixed
/// permutation, each triangle's place times an odd constant modulo a power of two (those
/// past the end skipped), so that each triangle's vertices lie far from the last one's, as
/// in meshes whose index lists do not follow their surface. Every triangle is kept, with
/// its winding.
pub fn scrambled_triangles(indices: &[u32]) -> Vec<u32> {
    let n = indices.len() / 3;
    let pow = n.next_power_of_two();
    let mut out = Vec::with_capacity(3 * n);
    for k in 0..pow {
        let t = k.wrapping_mul(0x9e37_79b1) & (pow - 1);
        if t < n {
            out.extend_from_slice(&indices[3 * t..3 * t + 3]);
        }
    }
    out
}
