//! `KHR_texture_transform` as the 3×3 matrix the shader applies to a texture's UVs.

use glam::Mat3;
use tbn_core::TextureTransform;

/// The columns (padded to `vec4`) of [`TextureTransform::matrix`] (the identity without a
/// transform), for the shader's `transform_uv`.
pub(crate) fn uv_matrix(t: Option<TextureTransform>) -> [[f32; 4]; 3] {
    let m = t.map_or(Mat3::IDENTITY, |t| t.matrix());
    [m.x_axis, m.y_axis, m.z_axis].map(|v| [v.x, v.y, v.z, 0.0])
}

/// Applies the matrix of [`uv_matrix`] to one UV, as the shader does.
#[cfg(test)]
pub(crate) fn apply(m: &[[f32; 4]; 3], uv: glam::Vec2) -> glam::Vec2 {
    let [c0, c1, c2] = m.map(|c| glam::Vec3::new(c[0], c[1], c[2]));
    (Mat3::from_cols(c0, c1, c2) * uv.extend(1.0)).truncate()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;
    use std::f32::consts::FRAC_PI_2;

    fn t(offset: Vec2, rotation: f32, scale: Vec2) -> Option<TextureTransform> {
        Some(TextureTransform {
            offset,
            rotation,
            scale,
            tex_coord: None,
        })
    }

    #[test]
    fn no_transform_is_the_identity() {
        let uv = Vec2::new(0.3, 0.7);
        assert_eq!(apply(&uv_matrix(None), uv), uv);
    }

    #[test]
    fn scale_then_offset() {
        // ToyCar's fabric: scale 3.
        let m = uv_matrix(t(Vec2::ZERO, 0.0, Vec2::splat(3.0)));
        assert_eq!(apply(&m, Vec2::ONE), Vec2::splat(3.0));
        // The offset applies after scaling.
        let m = uv_matrix(t(Vec2::new(0.5, 0.25), 0.0, Vec2::splat(2.0)));
        assert_eq!(apply(&m, Vec2::ONE), Vec2::new(2.5, 2.25));
    }

    #[test]
    fn rotation_runs_as_in_the_sample_viewer() {
        // u' = c·u + s·v, v' = −s·u + c·v with 90°: (1, 0) → (0, −1), (0, 1) → (1, 0).
        let m = uv_matrix(t(Vec2::ZERO, FRAC_PI_2, Vec2::ONE));
        assert!((apply(&m, Vec2::X) - Vec2::new(0.0, -1.0)).length() < 1e-6);
        assert!((apply(&m, Vec2::Y) - Vec2::new(1.0, 0.0)).length() < 1e-6);
        // TextureTransformTest's rotation tile, 22.5°: the quad's corner uv = (1, 1) samples
        // (c + s, c − s) = (1.3066, 0.5412).
        let m = uv_matrix(t(Vec2::ZERO, std::f32::consts::FRAC_PI_8, Vec2::ONE));
        let r = apply(&m, Vec2::ONE);
        assert!((r - Vec2::new(1.306_563, 0.541_196)).length() < 1e-5, "{r}");
    }

    #[test]
    fn scale_applies_before_rotation() {
        // (1, 0) scaled by (2, 1) is (2, 0), then turned 90°: (0, −2); then the offset.
        let m = uv_matrix(t(Vec2::new(0.5, 0.0), FRAC_PI_2, Vec2::new(2.0, 1.0)));
        let r = apply(&m, Vec2::X);
        assert!((r - Vec2::new(0.5, -2.0)).length() < 1e-6, "{r}");
    }
}
