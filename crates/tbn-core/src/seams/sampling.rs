//! Sampling a normal map as tbn-render's shader does (`decode_normal` in
//! `shaders/normal_map.wgsl`): the mesh UV moved to the GPU's top-left origin, the
//! texture's `KHR_texture_transform`, its sampler's wrap modes and magnification filter on
//! mip level 0, the texel decoded from [0, 1] to [−1, 1] (linear data, never sRGB), green
//! flipped for DirectX maps, z rebuilt for two-channel maps, `normalTexture.scale` on x and
//! y, and the result normalised.
//!
//! Level 0 is what a surface seen up close shows; from further away the GPU blends coarser
//! mips, which spreads a seam's texels over more of the surface but does not change which
//! side is wrong.

use glam::{Vec2, Vec3};

use crate::material::{Filter, NormalTexture, WrapMode};
use crate::mesh::UvConvention;
use crate::normal_map_convention::GreenGuess;
use crate::texel::DecodedTexel;

use super::SeamError;

/// A decoded normal map and how a material reads it.
#[derive(Clone, Copy, Debug)]
pub struct NormalMap<'a> {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// RGBA8 texels, rows from the image's top, linear (as decoded, not sRGB-converted).
    pub rgba: &'a [u8],
    /// The material's normal texture: its sampler, transform and scale.
    pub texture: NormalTexture,
    /// Read as a DirectX ("green down") map.
    pub flip_green: bool,
    /// Read as a two-channel map (z rebuilt from x and y).
    pub two_channel: bool,
    /// What the map's own pixels suggest about its green channel
    /// ([`crate::normal_map_convention::examine`]); it tells a wrong green convention from
    /// tangents made for the other V, which shade alike (see [`super::Cause`]).
    pub green_guess: GreenGuess,
}

impl<'a> NormalMap<'a> {
    /// A map of `width` × `height` RGBA8 texels read the glTF way (green up, three
    /// channels), its green convention guessed from its pixels.
    ///
    /// # Errors
    /// [`SeamError::MapSize`] when `rgba` does not hold `width · height` texels or the map
    /// is empty.
    pub fn new(
        width: u32,
        height: u32,
        rgba: &'a [u8],
        texture: NormalTexture,
    ) -> Result<Self, SeamError> {
        let expected = (width as usize)
            .checked_mul(height as usize)
            .and_then(|n| n.checked_mul(4));
        if width == 0 || height == 0 || expected != Some(rgba.len()) {
            return Err(SeamError::MapSize {
                width,
                height,
                bytes: rgba.len(),
            });
        }
        let green_guess =
            crate::normal_map_convention::examine(width as usize, height as usize, rgba)
                .map_or(GreenGuess::Unclear, |h| h.green);
        Ok(NormalMap {
            width,
            height,
            rgba,
            texture,
            flip_green: false,
            two_channel: false,
            green_guess,
        })
    }

    /// The texture coordinate (glTF's top-left origin, transform applied) that a mesh UV
    /// of `convention` samples.
    #[must_use]
    pub fn texture_uv(&self, uv: Vec2, convention: UvConvention) -> Vec2 {
        // The renderer hands the GPU top-left UVs (OBJ's bottom-left ones flipped in
        // tbn-render's prepare), and the transform is defined on glTF's top-left UVs.
        let uv = convention.to_v_down(uv);
        self.texture.texture.transform.map_or(uv, |t| t.apply(uv))
    }

    /// The texel rows and columns a texture coordinate spans, `(u, v)` scaled to texels.
    #[must_use]
    pub fn texels(&self, texture_uv: Vec2) -> Vec2 {
        texture_uv * Vec2::new(self.width as f32, self.height as f32)
    }

    /// The channel values (in [0, 1]) at a texture coordinate, filtered as the sampler's
    /// magnification filter does (bilinear unless the file asks for nearest).
    #[must_use]
    pub fn filtered(&self, texture_uv: Vec2) -> [f32; 3] {
        let sampler = self.texture.texture.sampler;
        let p = self.texels(texture_uv);
        match sampler.mag() {
            Filter::Nearest => {
                let x = wrap(p.x.floor(), self.width, sampler.wrap_s);
                let y = wrap(p.y.floor(), self.height, sampler.wrap_t);
                self.unorm(x, y)
            }
            Filter::Linear => {
                // Texel centres sit at half-integers: the four around p, weighted.
                let q = p - Vec2::splat(0.5);
                let base = q.floor();
                let f = q - base;
                let xs = [base.x, base.x + 1.0].map(|x| wrap(x, self.width, sampler.wrap_s));
                let ys = [base.y, base.y + 1.0].map(|y| wrap(y, self.height, sampler.wrap_t));
                let mut out = [0.0f32; 3];
                for (j, &y) in ys.iter().enumerate() {
                    for (i, &x) in xs.iter().enumerate() {
                        let w = if i == 0 { 1.0 - f.x } else { f.x }
                            * if j == 0 { 1.0 - f.y } else { f.y };
                        let c = self.unorm(x, y);
                        for k in 0..3 {
                            out[k] += w * c[k];
                        }
                    }
                }
                out
            }
        }
    }

    /// The tangent-space normal the shader lights with at a mesh UV: decoded, green and
    /// two-channel conventions applied, x and y times the scale, normalised. `None` where
    /// it has no direction (a zero texel).
    #[must_use]
    pub fn normal(&self, uv: Vec2, convention: UvConvention, flip_green: bool) -> Option<Vec3> {
        let c = self.filtered(self.texture_uv(uv, convention));
        let mut t = DecodedTexel::from_unorm(c);
        if flip_green {
            // DirectX maps store "green down".
            t = t.green_down();
        }
        if self.two_channel {
            t = t.two_channel();
        }
        let v = t.vector();
        let scale = self.texture.scale;
        Vec3::new(v.x * scale, v.y * scale, v.z).try_normalize()
    }

    fn unorm(&self, x: u32, y: u32) -> [f32; 3] {
        let at = 4 * (y as usize * self.width as usize + x as usize);
        let p = &self.rgba[at..at + 3];
        [p[0], p[1], p[2]].map(|c| f32::from(c) / 255.0)
    }
}

/// The texel index a (possibly outside) integer coordinate reads under a wrap mode.
fn wrap(i: f32, size: u32, mode: WrapMode) -> u32 {
    let n = size as f32;
    let i = if i.is_finite() { i } else { 0.0 };
    let w = match mode {
        WrapMode::Repeat => i.rem_euclid(n),
        WrapMode::ClampToEdge => i.clamp(0.0, n - 1.0),
        WrapMode::MirroredRepeat => {
            let m = i.rem_euclid(2.0 * n);
            if m < n { m } else { 2.0 * n - 1.0 - m }
        }
    };
    (w as u32).min(size - 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{Sampler, TextureRef, TextureTransform};

    fn texture(sampler: Sampler, transform: Option<TextureTransform>) -> NormalTexture {
        NormalTexture {
            texture: TextureRef {
                image: 0,
                tex_coord: 0,
                transform,
                sampler,
            },
            scale: 1.0,
        }
    }

    /// A 2 × 2 map: red channel 0, 85, 170, 255 in reading order.
    fn map() -> Vec<u8> {
        [0u8, 85, 170, 255]
            .iter()
            .flat_map(|&r| [r, 128, 255, 255])
            .collect()
    }

    #[test]
    fn bilinear_weights_the_four_nearest_texel_centres() {
        let rgba = map();
        let m = NormalMap::new(2, 2, &rgba, texture(Sampler::CLAMP, None)).expect("size");
        // Texel centres at 0.25 and 0.75: the image's centre is the mean of all four.
        let c = m.filtered(Vec2::splat(0.5));
        assert!((c[0] - 127.5 / 255.0).abs() < 1e-6, "{c:?}");
        // At the first texel's centre, that texel alone.
        assert_eq!(m.filtered(Vec2::splat(0.25))[0], 0.0);
        // Clamped: beyond the top-left corner still the first texel.
        assert_eq!(m.filtered(Vec2::splat(-3.0))[0], 0.0);
    }

    #[test]
    fn wrap_modes_read_the_texel_the_gpu_reads() {
        assert_eq!(wrap(-1.0, 4, WrapMode::Repeat), 3);
        assert_eq!(wrap(5.0, 4, WrapMode::Repeat), 1);
        assert_eq!(wrap(-1.0, 4, WrapMode::ClampToEdge), 0);
        assert_eq!(wrap(9.0, 4, WrapMode::ClampToEdge), 3);
        // Mirrored: 4 → 3, 5 → 2, −1 → 0, −2 → 1.
        assert_eq!(wrap(4.0, 4, WrapMode::MirroredRepeat), 3);
        assert_eq!(wrap(5.0, 4, WrapMode::MirroredRepeat), 2);
        assert_eq!(wrap(-1.0, 4, WrapMode::MirroredRepeat), 0);
        assert_eq!(wrap(-2.0, 4, WrapMode::MirroredRepeat), 1);
        assert_eq!(wrap(f32::NAN, 4, WrapMode::Repeat), 0);
    }

    #[test]
    fn uvs_reach_the_texture_as_the_renderer_hands_them_over() {
        let rgba = map();
        let nearest = Sampler {
            mag_filter: Some(Filter::Nearest),
            ..Sampler::CLAMP
        };
        let m = NormalMap::new(2, 2, &rgba, texture(nearest, None)).expect("size");
        // Top-left UVs: v = 0.1 is the first row (red 0 at u = 0.1).
        assert_eq!(
            m.filtered(m.texture_uv(Vec2::new(0.1, 0.1), UvConvention::TopLeft))[0],
            0.0
        );
        // Bottom-left (OBJ) UVs: v = 0.1 is near the image's bottom: the second row.
        let c = m.filtered(m.texture_uv(Vec2::new(0.1, 0.1), UvConvention::BottomLeft));
        assert_eq!(c[0], 170.0 / 255.0);
        // The transform applies after the origin is moved: offset u by 0.5.
        let shifted = TextureTransform {
            offset: Vec2::new(0.5, 0.0),
            rotation: 0.0,
            scale: Vec2::ONE,
            tex_coord: None,
        };
        let m = NormalMap::new(2, 2, &rgba, texture(nearest, Some(shifted))).expect("size");
        assert_eq!(
            m.filtered(m.texture_uv(Vec2::new(0.1, 0.1), UvConvention::TopLeft))[0],
            85.0 / 255.0
        );
    }

    #[test]
    fn normals_decode_linearly_with_green_scale_and_two_channel_rules() {
        // (0.6, 0.0, 0.8) encoded: r = 204, g = 128 (≈ 0), b = 230.
        let rgba: Vec<u8> = [[204u8, 191, 230, 255]; 4].concat();
        let mut m = NormalMap::new(2, 2, &rgba, texture(Sampler::default(), None)).expect("size");
        let n = m
            .normal(Vec2::splat(0.5), UvConvention::TopLeft, false)
            .expect("unit");
        let y = 191.0 / 255.0 * 2.0 - 1.0;
        let expected = Vec3::new(204.0 / 255.0 * 2.0 - 1.0, y, 230.0 / 255.0 * 2.0 - 1.0);
        assert!((n - expected.normalize()).length() < 1e-6, "{n}");
        let flipped = m
            .normal(Vec2::splat(0.5), UvConvention::TopLeft, true)
            .expect("unit");
        assert!((flipped.y + n.y).abs() < 1e-6 && (flipped.x - n.x).abs() < 1e-6);
        m.texture.scale = 0.0;
        let flat = m
            .normal(Vec2::splat(0.5), UvConvention::TopLeft, false)
            .expect("unit");
        assert!((flat - Vec3::Z).length() < 1e-6, "{flat}");
        m.texture.scale = 1.0;
        m.two_channel = true;
        let rebuilt = m
            .normal(Vec2::splat(0.5), UvConvention::TopLeft, false)
            .expect("unit");
        let x = expected.x;
        let z = (1.0 - x * x - y * y).sqrt();
        assert!((rebuilt - Vec3::new(x, y, z).normalize()).length() < 1e-6);
        assert!(NormalMap::new(3, 2, &rgba, m.texture).is_err());
        assert!(NormalMap::new(0, 0, &[], m.texture).is_err());
    }
}
