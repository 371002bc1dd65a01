//! The T/B/N line overlay: one line-list vertex (position, colour) per line end, built on
//! the CPU from each GPU vertex's frame.

use glam::{Mat3, Mat4, Vec3, Vec4};

use crate::options::LineOptions;

/// Bytes of one line vertex: position (3 floats) and colour (4 floats).
pub(crate) const LINE_VERTEX_BYTES: u64 = 28;

/// How a primitive's placement stretches its line directions: `model`'s linear part, which
/// moves T and B into the world (as in the mesh shader), and its inverse transpose, which
/// moves N.
struct Placement {
    linear: Mat3,
    normal: Mat3,
}

impl Placement {
    fn of(model: Mat4) -> Self {
        let linear = Mat3::from_mat4(model);
        Placement {
            linear,
            normal: linear.inverse().transpose(),
        }
    }

    /// The object-space vector along `d` whose world image is `length` long, or `None`
    /// where the placement collapses `d` (a zero scale).
    fn along(&self, d: Vec3, length: f32) -> Option<Vec3> {
        let world = (self.linear * d).length();
        (world.is_finite() && world > 0.0).then(|| d * (length / world))
    }

    /// The object-space vector whose world image is `length` along the world normal of
    /// object normal `n`: M⁻¹ · M⁻ᵀ · n points there (M · M⁻¹ · M⁻ᵀ · n = M⁻ᵀ · n), and
    /// M⁻¹ = (M⁻ᵀ)ᵀ.
    fn along_normal(&self, n: Vec3, length: f32) -> Option<Vec3> {
        let d = self.normal.transpose() * (self.normal * n);
        if !d.is_finite() {
            return None;
        }
        self.along(d, length)
    }
}

/// The T/B/N line vertices (position, colour) of one primitive's frames, for a primitive
/// placed by `model`.
///
/// `frames` are object-space (position, normal, tangent with glTF's sign in `w`), and so
/// are the vertices: the line shader applies `model`. `length` is in world units, and
/// every line is that long on screen whatever `model`'s scale, also non-uniform: each
/// object-space line vector is divided by the length `model` gives it, and it points where
/// the mesh shader's frame does in the world (T and B moved by `model`'s linear part M,
/// N by M⁻ᵀ, so N stays perpendicular to the surface). The lift off the surface is
/// measured the same way. Where `model` collapses a direction (a zero scale), its line is
/// left out, and the whole frame where it collapses the normal.
#[must_use]
pub fn line_vertices(
    frames: &[(Vec3, Vec3, Vec4)],
    options: &LineOptions,
    length: f32,
    model: Mat4,
) -> Vec<[f32; 7]> {
    let placement = Placement::of(model);
    let mut out = Vec::new();
    for (p, n, t) in frames.iter().step_by(options.every.max(1)) {
        let mirrored = options.handedness && t.w < 0.0;
        let tt = t.truncate();
        // glTF: bitangent = cross(N, T.xyz) * w.
        let b = n.cross(tt) * t.w;
        // Lifted off the surface a little, so lines lying in it are not lost to the depth
        // test (depth bias does not apply to lines).
        let Some(lift) = placement.along_normal(*n, length * 0.02) else {
            continue;
        };
        let p = *p + lift;
        let mut push = |line: Option<Vec3>, colour: [f32; 4]| {
            let Some(line) = line else { return };
            let e = p + line;
            out.push([p.x, p.y, p.z, colour[0], colour[1], colour[2], colour[3]]);
            out.push([e.x, e.y, e.z, colour[0], colour[1], colour[2], colour[3]]);
        };
        if options.tangent {
            push(
                placement.along(tt, length),
                if mirrored {
                    [1.0, 0.0, 1.0, 1.0]
                } else {
                    [1.0, 0.1, 0.1, 1.0]
                },
            );
        }
        if options.bitangent {
            push(
                placement.along(b, length),
                if mirrored {
                    [1.0, 0.9, 0.0, 1.0]
                } else {
                    [0.1, 1.0, 0.1, 1.0]
                },
            );
        }
        if options.normal {
            push(placement.along_normal(*n, length), [0.2, 0.4, 1.0, 1.0]);
        }
    }
    out
}

/// What a primitive's line buffer was built for: the options that change its vertices,
/// and the length in world units (as bits, so the key is `Eq`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct LineKey {
    tangent: bool,
    bitangent: bool,
    normal: bool,
    length_bits: u32,
    every: usize,
    handedness: bool,
}

impl LineKey {
    /// The key of `o` drawn `length` long.
    pub(crate) fn new(o: &LineOptions, length: f32) -> Self {
        LineKey {
            tangent: o.tangent,
            bitangent: o.bitangent,
            normal: o.normal,
            length_bits: length.to_bits(),
            every: o.every,
            handedness: o.handedness,
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::{DMat3, DVec3, Quat};

    use super::*;

    /// One frame off the origin: T = +X, N = +Z, w = −1 (so B = −Y).
    const FRAME: (Vec3, Vec3, Vec4) = (
        Vec3::new(3.0, -2.0, 5.0),
        Vec3::Z,
        Vec4::new(1.0, 0.0, 0.0, -1.0),
    );

    /// Each line of `v` as (object-space start, end), in f64.
    fn segments(v: &[[f32; 7]]) -> Vec<(DVec3, DVec3)> {
        let p = |x: &[f32; 7]| DVec3::new(x[0].into(), x[1].into(), x[2].into());
        v.chunks(2).map(|l| (p(&l[0]), p(&l[1]))).collect()
    }

    /// How far a line's world length may be from the one asked for. The f32 arithmetic of
    /// a line vector (|M·d|, a division, a product, each at most ε/2 relative, and M's
    /// rows summing three terms) stays within 16ε of it; storing the ends as f32 rounds
    /// each coordinate by up to ε/2 of its size, which `M` can stretch by its largest
    /// singular value (at most its Frobenius norm) before it becomes world length.
    fn tolerance(length: f64, m: DMat3, s: DVec3, e: DVec3) -> f64 {
        let eps = f64::from(f32::EPSILON);
        let frobenius =
            (m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared())
                .sqrt();
        16.0 * eps * length + eps * frobenius * (s.length() + e.length())
    }

    /// Node transforms that must not change a line's world length: none, ToyCar's 10⁻⁴,
    /// a non-uniform scale with a rotation and a translation, and a mirror.
    fn models() -> Vec<Mat4> {
        vec![
            Mat4::IDENTITY,
            Mat4::from_scale(Vec3::splat(1e-4)),
            Mat4::from_scale_rotation_translation(
                Vec3::new(1e-4, 3e-2, 7.0),
                Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 0.7),
                Vec3::new(10.0, -4.0, 2.0),
            ),
            Mat4::from_scale(Vec3::new(-2.0, 1.0, 1.0)),
        ]
    }

    #[test]
    fn lines_are_as_long_in_the_world_as_asked_whatever_the_scale() {
        let length = 0.25f32;
        for model in models() {
            let v = line_vertices(&[FRAME], &LineOptions::default(), length, model);
            let lines = segments(&v);
            assert_eq!(lines.len(), 3, "T, B and N");
            let m = Mat3::from_mat4(model).as_dmat3();
            for (s, e) in lines {
                let world = (m * (e - s)).length();
                let tol = tolerance(length.into(), m, s, e);
                assert!(
                    (world - f64::from(length)).abs() <= tol,
                    "{model:?}: {world} instead of {length} (tolerance {tol:e})"
                );
            }
        }
    }

    #[test]
    fn lines_point_where_the_shader_frame_does_in_the_world() {
        // A non-uniform scale turns M·n away from the surface; the N line must follow
        // M⁻ᵀ·n, perpendicular to the world tangent M·t. Directions from f64 maths on the
        // f32 ends: within a few ε times the ends' size over the line's length.
        let model = Mat4::from_scale_rotation_translation(
            Vec3::new(1.0, 0.25, 4.0),
            Quat::from_rotation_y(0.6) * Quat::from_rotation_x(0.4),
            Vec3::ZERO,
        );
        // A unit T ⊥ N along no axis of the scale (along one, M·n would stay ⊥ M·t).
        let n = Vec3::new(0.0, 0.6, 0.8);
        let tangent = Vec3::new(0.8, 0.48, -0.36);
        let frame = (FRAME.0, n, tangent.extend(1.0));
        let lines = segments(&line_vertices(
            &[frame],
            &LineOptions::default(),
            1.0,
            model,
        ));
        let m = Mat3::from_mat4(model).as_dmat3();
        let world: Vec<DVec3> = lines
            .iter()
            .map(|(s, e)| (m * (e - s)).normalize())
            .collect();
        let t = (m * DVec3::from(tangent)).normalize();
        let b = (m * DVec3::from(n.cross(tangent))).normalize();
        let nw = (m.inverse().transpose() * DVec3::from(n)).normalize();
        let tol = 64.0 * f64::from(f32::EPSILON) * (FRAME.0.length() as f64 + 1.0);
        for (got, want) in world.iter().zip([t, b, nw]) {
            assert!((got - want).length() <= tol, "{got} instead of {want}");
        }
        assert!(world[2].dot(t).abs() <= tol && world[2].dot(b).abs() <= tol);
        // Moving the normal by M instead would have tilted it by far more.
        assert!((m * DVec3::from(n)).normalize().dot(t).abs() > 100.0 * tol);
    }

    #[test]
    fn a_collapsed_placement_draws_nothing_instead_of_nan() {
        // Scale 0 along y: M has no inverse, so no world normal (nor lift) exists.
        let v = line_vertices(
            &[FRAME],
            &LineOptions::default(),
            1.0,
            Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0)),
        );
        assert!(v.is_empty(), "{v:?}");
    }
}
