//! Passes eight vertices or eight faces at a time, component-major (`v[axis][lane]`), so
//! that each operation runs over contiguous lanes and the compiler vectorises it: the f32
//! Gram-Schmidt of the seed and of Lengyel's method, Lengyel's per-face solves
//! ([`super::face_derivatives::solve_lanes`]) and its face weights. (The seed's faces are
//! solved one at a time in `Vec3A`: see `seed::f32_frames`.)
//!
//! Every helper does, lane by lane, exactly the operations of its glam counterpart in the
//! same order (`dot` is `(x·x + y·y) + z·z`, `normalize_or_zero` divides 1 by the length and
//! multiplies), and vector square roots and divisions round as the scalar ones do, so a
//! lane's bits are those of the scalar code. A lane whose frame needs more than the common
//! path (no frame, or one [`super::assemble::cleaned`] would renormalise) is handed to the
//! scalar code.

use glam::{Vec3, Vec4};

use super::assemble::cleaned;

/// Vertices (or faces) per batch.
pub(crate) const LANES: usize = 8;

/// Three components of [`LANES`] vectors.
pub(crate) type Lane3 = [[f32; LANES]; 3];

/// `src[base..base + LANES]`, component-major.
#[inline(always)]
pub(crate) fn gather(src: &[Vec3], base: usize) -> Lane3 {
    gather_by(|l| src[base + l])
}

/// The xyz of `src[base..base + LANES]`, component-major.
#[inline(always)]
pub(crate) fn gather_xyz(src: &[Vec4], base: usize) -> Lane3 {
    gather_by(|l| src[base + l].truncate())
}

/// `f(l)` for every lane `l`, component-major.
#[inline(always)]
pub(crate) fn gather_by(f: impl Fn(usize) -> Vec3) -> Lane3 {
    let mut out = [[0.0; LANES]; 3];
    for (l, v) in (0..LANES).map(f).enumerate() {
        out[0][l] = v.x;
        out[1][l] = v.y;
        out[2][l] = v.z;
    }
    out
}

/// `a · b` per lane, as [`Vec3::dot`].
#[inline(always)]
pub(crate) fn dot(a: &Lane3, b: &Lane3) -> [f32; LANES] {
    let mut d = [0.0; LANES];
    for l in 0..LANES {
        d[l] = a[0][l] * b[0][l] + a[1][l] * b[1][l] + a[2][l] * b[2][l];
    }
    d
}

/// `a − b` per lane.
#[inline(always)]
pub(crate) fn sub(a: &Lane3, b: &Lane3) -> Lane3 {
    let mut c = [[0.0; LANES]; 3];
    for axis in 0..3 {
        for l in 0..LANES {
            c[axis][l] = a[axis][l] - b[axis][l];
        }
    }
    c
}

/// `a × b` per lane, as [`Vec3::cross`].
#[inline(always)]
pub(crate) fn cross(a: &Lane3, b: &Lane3) -> Lane3 {
    let mut c = [[0.0; LANES]; 3];
    for l in 0..LANES {
        c[0][l] = a[1][l] * b[2][l] - b[1][l] * a[2][l];
        c[1][l] = a[2][l] * b[0][l] - b[2][l] * a[0][l];
        c[2][l] = a[0][l] * b[1][l] - b[0][l] * a[1][l];
    }
    c
}

/// [`Vec3::normalize_or_zero`] per lane.
#[inline(always)]
pub(crate) fn normalize_or_zero(v: &Lane3) -> Lane3 {
    let d = dot(v, v);
    let mut rcp = [0.0; LANES];
    let mut keep = [false; LANES];
    for l in 0..LANES {
        rcp[l] = 1.0 / d[l].sqrt();
        // `rcp.is_finite() && rcp > 0.0`, as two vector comparisons: NaN fails both, and
        // a finite `1/√d` is below 2.8e22 (√d is at least √(smallest subnormal) =
        // 3.7e-23), so the bound 1e30 excludes exactly infinity. (Against INFINITY itself
        // the compiler turns the test into a per-lane integer class test.)
        keep[l] = (rcp[l] > 0.0) & (rcp[l] < 1e30);
    }
    let mut out = [[0.0; LANES]; 3];
    for axis in 0..3 {
        for l in 0..LANES {
            out[axis][l] = if keep[l] { v[axis][l] * rcp[l] } else { 0.0 };
        }
    }
    out
}

/// `t − n·(n·t)` per lane: `t` with its component along the unit `n` removed.
#[inline(always)]
pub(crate) fn reject(t: &Lane3, n: &Lane3) -> Lane3 {
    let d = dot(n, t);
    let mut out = [[0.0; LANES]; 3];
    for axis in 0..3 {
        for l in 0..LANES {
            out[axis][l] = t[axis][l] - n[axis][l] * d[l];
        }
    }
    out
}

/// One frame per vertex, made in place from the per-vertex sums a method kept in `sums`
/// (see `super::vector::Sums`): `batch(sums, base)` gives the unit tangents and handedness
/// of vertices `base..base + LANES`; a lane whose tangent is zero, not finite, or off unit
/// length by more than `cleaned` keeps, and the tail of fewer than `LANES` vertices, take
/// `scalar(v, sum)` (the same frame, by the scalar code), then `cleaned`. Vertices without
/// a frame are NaN, for [`super::assemble::fill_missing`]; the flag says whether there is
/// any. Inlined, with its closures, into each CPU's copy of a method (see
/// `super::cpu::for_cpu`).
#[inline(always)]
pub(crate) fn per_vertex(
    mut sums: Vec<Vec4>,
    batch: impl Fn(&[Vec4], usize) -> (Lane3, [f32; LANES]),
    scalar: impl Fn(usize, Vec4) -> Option<Vec4>,
) -> (Vec<Vec4>, bool) {
    let mut missing = false;
    let mut one = |v: usize, sum: Vec4| {
        scalar(v, sum).and_then(cleaned).unwrap_or_else(|| {
            missing = true;
            Vec4::NAN
        })
    };
    let count = sums.len();
    let full = count - count % LANES;
    for base in (0..full).step_by(LANES) {
        let (t, w) = batch(&sums, base);
        let l2 = dot(&t, &t);
        // `cleaned` keeps a frame as it is where it is finite and `|l2 − 1| ≤ 1e-6` (w is
        // finite, and ±1 already: `batch` gives ±1): the second test alone, as an infinite
        // or NaN component makes `l2` infinite or NaN (one vector comparison instead of a
        // per-lane integer test for each component).
        let mut kept = [false; LANES];
        for l in 0..LANES {
            kept[l] = (l2[l] - 1.0).abs() <= 1e-6;
        }
        for l in 0..LANES {
            let tl = Vec3::new(t[0][l], t[1][l], t[2][l]);
            sums[base + l] = if kept[l] {
                Vec4::from((tl, w[l]))
            } else {
                one(base + l, sums[base + l])
            };
        }
    }
    for (v, sum) in sums.iter_mut().enumerate().skip(full) {
        *sum = one(v, *sum);
    }
    (sums, missing)
}
/// `acos(clamp(x, −1, 1))` for every value of `x`, eight lanes at a time: Cephes' `acosf`
/// (S. L. Moshier), its arcsine polynomial on `[0, 0.5]` and, beyond `|x| = 0.5`,
/// `acos x = 2·asin √((1 − x)/2)` (or `π −` that for negative x), written without branches
/// so that it vectorises. Within 2.5e-7 of the true angle, relative (see the test); NaN
/// stays NaN. Lengyel's angle weights take it in f32: per angle it costs a fraction of
/// the C library's `acosf`, which is most of that method's time otherwise.
pub(crate) fn acos_clamped(x: &mut [f32]) {
    let mut chunks = x.chunks_exact_mut(LANES);
    for chunk in &mut chunks {
        let mut lane = [0.0; LANES];
        lane.copy_from_slice(chunk);
        chunk.copy_from_slice(&acos_lanes(lane));
    }
    for v in chunks.into_remainder() {
        let mut lane = [0.0; LANES];
        lane[0] = *v;
        *v = acos_lanes(lane)[0];
    }
}

/// [`acos_clamped`] of eight values, lane by lane (each lane's result depends on its own
/// value alone, so the same value gives the same bits in any lane and either function).
#[inline(always)]
// Cephes' coefficients, as published.
#[allow(clippy::excessive_precision)]
pub(crate) fn acos_lanes(x: [f32; LANES]) -> [f32; LANES] {
    let mut out = [0.0; LANES];
    for l in 0..LANES {
        let x = x[l].clamp(-1.0, 1.0);
        let a = x.abs();
        let big = a > 0.5;
        let z = if big { 0.5 * (1.0 - a) } else { x * x };
        // Every value computed in every lane and then selected, without branches: with
        // AVX the compiler branched around a conditional square root instead, lane by
        // lane (z ≥ 0, or NaN where x is, so the root is harmless where unused).
        let root = z.sqrt();
        let s = if big { root } else { x };
        let poly = (((4.216_32e-2 * z + 2.418_131_1e-2) * z + 4.547_002_6e-2) * z + 7.495_300_3e-2)
            * z
            + 1.666_675_2e-1;
        let asin = poly * z * s + s;
        let twice = 2.0 * asin;
        let small = std::f32::consts::FRAC_PI_2 - asin;
        let large = if x > 0.0 {
            twice
        } else {
            std::f32::consts::PI - twice
        };
        out[l] = if big { large } else { small };
    }
    out
}

/// Awkward meshes for the tests that hold the batched passes to the scalar code's bits.
#[cfg(test)]
pub(crate) mod testing {
    use glam::{Vec2, Vec3};

    use super::super::{Prepared, TangentFrames, TangentMethod};
    use crate::mesh::{MeshView, UvConvention};

    /// `f(seed, input)` for 40 [`awkward_mesh`]es of 9 to 90 vertices, prepared for
    /// `method` with UVs of `convention`.
    pub(crate) fn for_each_awkward_input(
        method: TangentMethod,
        convention: UvConvention,
        mut f: impl FnMut(u64, &Prepared<'_>),
    ) {
        for seed in 0..40 {
            let (p, n, uv, idx) = awkward_mesh(seed, 8 * (seed as usize % 7) + 3 + seed as usize);
            let view = MeshView {
                positions: &p,
                normals: &n,
                uvs: &uv,
                indices: &idx,
                uv_convention: convention,
            };
            f(seed, &Prepared::new(view, method, true).expect("valid"));
        }
    }

    /// Marsaglia's xorshift64 from `state` (not zero): the tests' repeatable random bits.
    pub(crate) fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }

    /// The frames' bits, for exact comparison.
    pub(crate) fn bits(f: &TangentFrames) -> Vec<[u32; 4]> {
        f.tangents
            .iter()
            .map(|t| t.to_array().map(f32::to_bits))
            .collect()
    }

    /// A mesh of `n` vertices and `3n` triangles, from `seed`: random positions, normals
    /// and UVs, with a share of zero, tiny, huge and non-unit normals, zero-UV-area
    /// triangles, repeated vertices and vertices no triangle names, so that lanes of every
    /// kind (common, fallen back to the scalar code, missing) occur in most batches.
    pub(crate) fn awkward_mesh(seed: u64, n: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec2>, Vec<u32>) {
        let mut bits = xorshift(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
        let mut next = move || (bits() >> 40) as f32 / (1u64 << 24) as f32;
        let mut p = Vec::new();
        let mut nrm = Vec::new();
        let mut uv = Vec::new();
        for i in 0..n {
            p.push(Vec3::new(next(), next(), next()) * 2.0 - 1.0);
            let raw = Vec3::new(next(), next(), next()) * 2.0 - 1.0;
            nrm.push(match i % 9 {
                0 => Vec3::ZERO,
                1 => raw * 1e-20,
                2 => raw * 1e20,
                3 => raw * 3.0,
                _ => raw.normalize_or_zero(),
            });
            uv.push(Vec2::new(next(), next()));
        }
        let mut idx = Vec::new();
        for t in 0..3 * n {
            // The last tenth of the vertices is never named.
            let mut pick = || ((next() * 0.9 * n as f32) as u32).min(n as u32 - 1);
            let (a, b, c) = (pick(), pick(), pick());
            idx.extend_from_slice(&[a, b, c]);
            if t % 11 == 0 {
                // Zero UV area: all three corners share one UV.
                uv[b as usize] = uv[a as usize];
                uv[c as usize] = uv[a as usize];
            }
        }
        (p, nrm, uv, idx)
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::LANES;

    /// Every helper gives glam's bits, lane by lane, at the extremes too: zero, subnormal,
    /// tiny, huge, overflowing, infinite and NaN components, where `normalize_or_zero`'s
    /// keep-or-zero test decides.
    #[test]
    fn helpers_give_glams_bits() {
        let mut bits = super::testing::xorshift(0xfeed);
        let specials = [
            0.0,
            -0.0,
            1e-45,
            -3e-39,
            1e-23,
            1e-20,
            3e-20,
            1e19,
            2e19,
            -1e30,
            3e38,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        let mut value = move || {
            let r = bits();
            let unit = (r >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0;
            if r.is_multiple_of(3) {
                specials[(r >> 8) as usize % specials.len()]
            } else {
                unit * [1.0, 1e-21, 1e21][(r >> 4) as usize % 3]
            }
        };
        let same =
            |a: Vec3, b: Vec3| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits);
        let at = |v: &super::Lane3, l: usize| Vec3::new(v[0][l], v[1][l], v[2][l]);
        for _ in 0..20_000 {
            let mut vectors = [Vec3::ZERO; 2 * LANES];
            vectors.fill_with(|| Vec3::new(value(), value(), value()));
            let a = super::gather_by(|l| vectors[l]);
            let b = super::gather_by(|l| vectors[LANES + l]);
            let (n, c, s, r) = (
                super::normalize_or_zero(&a),
                super::cross(&a, &b),
                super::sub(&a, &b),
                super::reject(&a, &b),
            );
            let d = super::dot(&a, &b);
            for (l, &d) in d.iter().enumerate() {
                let (x, y) = (at(&a, l), at(&b, l));
                assert!(same(at(&n, l), x.normalize_or_zero()), "normalize {x}");
                assert!(same(at(&c, l), x.cross(y)), "cross {x} {y}");
                assert!(same(at(&s, l), x - y), "sub {x} {y}");
                assert!(same(at(&r, l), x - y * y.dot(x)), "reject {x} {y}");
                assert_eq!(d.to_bits(), x.dot(y).to_bits(), "dot {x} {y}");
            }
        }
    }

    /// The vector arccosine against f64's, over a dense sweep of [−1, 1], the ends, values
    /// beyond them (clamped) and NaN.
    #[test]
    fn acos_is_within_its_documented_error() {
        let mut x: Vec<f32> = (0..=200_000).map(|k| k as f32 / 100_000.0 - 1.0).collect();
        x.extend([
            -1.0,
            1.0,
            0.5,
            -0.5,
            0.5f32.next_up(),
            1e-30,
            -1e-30,
            0.0,
            -0.0,
            2.0,
            -7.0,
        ]);
        let mut y = x.clone();
        y.push(f32::NAN);
        super::acos_clamped(&mut y);
        assert!(y.pop().is_some_and(f32::is_nan));
        let mut worst = 0.0f64;
        for (&x, &y) in x.iter().zip(&y) {
            let exact = f64::from(x).clamp(-1.0, 1.0).acos();
            // Relative, but absolute near acos = 0 (x → 1), where one f32 ulp of x moves
            // the angle by more than the angle's own ulp.
            let err = (f64::from(y) - exact).abs() / exact.max(1e-3);
            worst = worst.max(err);
        }
        assert!(worst < 2.5e-7, "worst relative error {worst:e}");
    }
}
