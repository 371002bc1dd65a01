//! Error metrics: angles against the analytic frame and the reference, and the shading
//! error a user sees.

use glam::{Vec3, Vec4};
use serde::{Deserialize, Serialize};
use tbn_core::diagnostics::angle_deg;

use crate::generator::Output;

/// Against the C MikkTSpace (mmikk/MikkTSpace through `mikktspace-sys`), per corner.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct VsReference {
    /// 99th percentile of the T angle, degrees.
    pub angle_deg_p99: f32,
    /// Maximum T angle, degrees.
    pub angle_deg_max: f32,
    /// Fraction of corners whose w differs.
    pub w_mismatch_fraction: f64,
}

/// Against the exact frame of an analytic surface, per corner where it is defined.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct VsAnalytic {
    /// Mean angle, degrees.
    pub angle_deg_mean: f32,
    /// 99th percentile, degrees.
    pub angle_deg_p99: f32,
    /// Maximum, degrees.
    pub angle_deg_max: f32,
}

fn percentile(values: &mut [f32], q: f64) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let k = ((values.len() - 1) as f64 * q).round() as usize;
    *values.select_nth_unstable_by(k, f32::total_cmp).1
}

/// Per-corner comparison with the reference result, both made from `indices`.
pub fn vs_reference(f: &Output, reference: &Output, indices: &[u32]) -> VsReference {
    let n = f.len();
    let mut angles = Vec::with_capacity(n);
    let mut w = 0usize;
    for c in 0..n {
        let (a, b) = (f.corner(indices, c), reference.corner(indices, c));
        angles.push(angle_deg(a.truncate(), b.truncate()));
        w += usize::from(a.w != b.w);
    }
    let max = angles.iter().copied().fold(0.0, f32::max);
    VsReference {
        angle_deg_p99: percentile(&mut angles, 0.99),
        angle_deg_max: max,
        w_mismatch_fraction: w as f64 / n.max(1) as f64,
    }
}

/// Per-corner comparison with exact frames (`exact[v]`, `None` where undefined).
pub fn vs_analytic(f: &Output, indices: &[u32], exact: &[Option<Vec4>]) -> VsAnalytic {
    let mut angles = Vec::with_capacity(indices.len());
    for (c, &v) in indices.iter().enumerate() {
        if let Some(e) = exact[v as usize] {
            angles.push(angle_deg(f.corner(indices, c).truncate(), e.truncate()));
        }
    }
    let mean = angles.iter().map(|&a| a as f64).sum::<f64>() / angles.len().max(1) as f64;
    let max = angles.iter().copied().fold(0.0, f32::max);
    VsAnalytic {
        angle_deg_mean: mean as f32,
        angle_deg_p99: percentile(&mut angles, 0.99),
        angle_deg_max: max,
    }
}

/// The fixed tangent-space normals of the shading error: +Z and eight directions tilted
/// 30° from it, every 45° around — what a moderately bumpy normal map holds.
fn samples() -> [Vec3; 9] {
    let (s, c) = 30f32.to_radians().sin_cos();
    let mut out = [Vec3::Z; 9];
    for (k, o) in out.iter_mut().skip(1).enumerate() {
        let a = (k as f32 * 45.0).to_radians();
        *o = Vec3::new(s * a.cos(), s * a.sin(), c);
    }
    out
}

/// The world-space normal a frame makes of a tangent-space normal: the shader's
/// normalize(x·T + y·B + z·N) with B = cross(N, T)·w.
fn perturb(n: Vec3, t: Vec4, ts: Vec3) -> Vec3 {
    let tt = t.truncate();
    let b = n.cross(tt) * t.w;
    (tt * ts.x + b * ts.y + n * ts.z).normalize_or_zero()
}

/// 99th percentile over corners × [`samples`] of the angle between the perturbed normals
/// that frame `a(c)` and frame `b(c)` give, with the corner's vertex normal `normal(c)`.
pub fn shading_p99(
    corners: usize,
    normal: impl Fn(usize) -> Vec3,
    a: impl Fn(usize) -> Option<Vec4>,
    b: impl Fn(usize) -> Option<Vec4>,
) -> f32 {
    let s = samples();
    let mut angles = Vec::with_capacity(corners * s.len());
    for c in 0..corners {
        let (Some(x), Some(y)) = (a(c), b(c)) else {
            continue;
        };
        let n = normal(c);
        for ts in s {
            angles.push(angle_deg(perturb(n, x, ts), perturb(n, y, ts)));
        }
    }
    percentile(&mut angles, 0.99)
}
