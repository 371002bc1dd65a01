//! Helpers shared by the integration tests.
#![allow(dead_code)]

#[cfg(feature = "gltf")]
pub mod gltf;

use std::path::PathBuf;

use glam::{Vec2, Vec3, Vec4};
use tbn_core::{Primitive, TangentFrames, TangentMethod, TangentOptions, UvConvention};

/// A small deterministic PRNG (xorshift64*), so failures reproduce from the seed.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn vec3(&mut self) -> Vec3 {
        Vec3::new(
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
        )
    }
    pub fn unit(&mut self) -> Vec3 {
        loop {
            if let Some(v) = self.vec3().try_normalize() {
                return v;
            }
        }
    }
}

/// Angle in degrees between two tangents' xyz.
/// Computed as atan2(|a × b|, a · b) in f64: acos of an f32 dot product cannot resolve
/// angles below about 0.02°.
pub fn angle_deg(a: Vec4, b: Vec4) -> f32 {
    let (a, b) = (a.truncate().as_dvec3(), b.truncate().as_dvec3());
    a.cross(b).length().atan2(a.dot(b)).to_degrees() as f32
}

/// Per-corner comparison of two results over the same index list.
#[derive(Debug, Default, Clone, Copy)]
pub struct Agreement {
    pub corners: usize,
    pub w_mismatches: usize,
    pub max_angle_deg: f32,
    pub worst_corner: usize,
}

/// [`compare_where`] over every corner.
pub fn compare(indices: &[u32], a: &TangentFrames, b: &TangentFrames) -> Agreement {
    compare_where(indices, a, b, |_| true)
}

/// [`compare`] over the corners whose original vertex passes `keep`.
/// `indices` is the index list both were made from.
pub fn compare_where(
    indices: &[u32],
    a: &TangentFrames,
    b: &TangentFrames,
    keep: impl Fn(usize) -> bool,
) -> Agreement {
    assert_eq!(a.corner_count, indices.len());
    assert_eq!(b.corner_count, indices.len());
    let mut r = Agreement {
        corners: indices.len(),
        ..Default::default()
    };
    for c in 0..indices.len() {
        if !keep(indices[c] as usize) {
            continue;
        }
        let (x, y) = (a.corner(indices, c), b.corner(indices, c));
        if x.w != y.w {
            r.w_mismatches += 1;
        }
        let ang = angle_deg(x, y);
        if ang > r.max_angle_deg {
            r.max_angle_deg = ang;
            r.worst_corner = c;
        }
    }
    r
}

pub fn run(p: &Primitive, method: TangentMethod) -> TangentFrames {
    tbn_core::generate(p, &TangentOptions::new(method)).expect("generate")
}

/// A primitive from explicit arrays (bottom-left UVs).
pub fn primitive(
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    indices: Vec<u32>,
) -> Primitive {
    Primitive {
        positions,
        normals,
        normals_reconstructed: false,
        uv_sets: vec![uvs],
        uv_convention: UvConvention::BottomLeft,
        tangents: None,
        indices,
        material: None,
    }
}

/// A random "soup-with-sharing" mesh: a jittered height-field grid with random UV
/// transforms per island (some mirrored), random normals near the face normals, and
/// optional adversarial damage.
pub fn random_mesh(rng: &mut Rng, adversarial: bool) -> Primitive {
    let n = 2 + rng.below(6);
    let m = 2 + rng.below(6);
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let mirror = rng.below(3) == 0;
    let rot = rng.range(0.0, std::f32::consts::TAU);
    let (s, c) = rot.sin_cos();
    for j in 0..=m {
        for i in 0..=n {
            let x = i as f32 + rng.range(-0.3, 0.3);
            let y = j as f32 + rng.range(-0.3, 0.3);
            let z = rng.range(-0.5, 0.5);
            positions.push(Vec3::new(x, y, z));
            normals.push((Vec3::Z + rng.vec3() * 0.3).normalize());
            let mut u = i as f32 / n as f32 + rng.range(-0.02, 0.02);
            let v = j as f32 / m as f32 + rng.range(-0.02, 0.02);
            if mirror && i * 2 > n {
                u = 2.0 * (n as f32 / 2.0).floor() / n as f32 - u;
            }
            uvs.push(Vec2::new(c * u - s * v, s * u + c * v));
        }
    }
    let row = (n + 1) as u32;
    let mut indices = Vec::new();
    for j in 0..m as u32 {
        for i in 0..n as u32 {
            let a = j * row + i;
            let (b, cc, d) = (a + 1, a + row + 1, a + row);
            if rng.below(2) == 0 {
                indices.extend_from_slice(&[a, b, cc, a, cc, d]);
            } else {
                indices.extend_from_slice(&[a, b, d, b, cc, d]);
            }
        }
    }
    if adversarial {
        let vcount = positions.len();
        for _ in 0..1 + rng.below(4) {
            match rng.below(7) {
                // A degenerate triangle on existing vertices.
                0 => {
                    let a = rng.below(vcount) as u32;
                    let b = rng.below(vcount) as u32;
                    indices.extend_from_slice(&[a, a, b]);
                }
                // Zero UV area: collapse a triangle's UVs onto one vertex's UV.
                1 => {
                    let t = rng.below(indices.len() / 3);
                    let uv = uvs[indices[3 * t] as usize];
                    for k in 1..3 {
                        let v = indices[3 * t + k] as usize;
                        positions.push(positions[v]);
                        normals.push(normals[v]);
                        uvs.push(uv);
                        indices[3 * t + k] = (positions.len() - 1) as u32;
                    }
                }
                // A duplicated vertex: same data, different index (must weld).
                2 => {
                    let t = rng.below(indices.len() / 3);
                    let v = indices[3 * t] as usize;
                    positions.push(positions[v]);
                    normals.push(normals[v]);
                    uvs.push(uvs[v]);
                    indices[3 * t] = (positions.len() - 1) as u32;
                }
                // A flipped triangle (wound against its neighbours).
                3 => {
                    let t = rng.below(indices.len() / 3);
                    indices.swap(3 * t + 1, 3 * t + 2);
                }
                // A non-manifold fin on an existing edge.
                4 => {
                    let t = rng.below(indices.len() / 3);
                    let (a, b) = (indices[3 * t], indices[3 * t + 1]);
                    positions.push(positions[a as usize] + Vec3::Z);
                    normals.push(Vec3::X);
                    uvs.push(Vec2::new(rng.f32(), rng.f32()));
                    let c = (positions.len() - 1) as u32;
                    indices.extend_from_slice(&[b, a, c]);
                }
                // A coincident vertex with a different normal (hard edge).
                5 => {
                    let t = rng.below(indices.len() / 3);
                    let v = indices[3 * t + 2] as usize;
                    positions.push(positions[v]);
                    normals.push(rng.unit());
                    uvs.push(uvs[v]);
                    indices[3 * t + 2] = (positions.len() - 1) as u32;
                }
                // A triangle with collinear (but distinct) positions.
                _ => {
                    let a = rng.below(vcount);
                    let p = positions[a];
                    for k in 1..3 {
                        positions.push(p + Vec3::X * k as f32 * 0.1);
                        normals.push(normals[a]);
                        uvs.push(Vec2::new(rng.f32(), rng.f32()));
                    }
                    let l = positions.len() as u32;
                    indices.extend_from_slice(&[a as u32, l - 2, l - 1]);
                }
            }
        }
    }
    primitive(positions, normals, uvs, indices)
}

/// The shared assets folder, or `None` after a notice ([`tbn_test_assets::dir_or_skip`]).
pub fn assets() -> Option<PathBuf> {
    tbn_test_assets::dir_or_skip()
}

/// Two unit quads facing +Z sharing the edge x = 1; the right one mirrors u (u runs 1 → 0
/// along +X). Vertices 1 = (1,0) and 2 = (1,1) are shared, with the same UV (u = 1), by
/// both halves.
pub fn mirrored_pair() -> Primitive {
    primitive(
        vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 1.0, 0.0),
        ],
        vec![Vec3::Z; 6],
        vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 1.0),
        ],
        vec![0, 1, 2, 0, 2, 3, 1, 4, 5, 1, 5, 2],
    )
}
