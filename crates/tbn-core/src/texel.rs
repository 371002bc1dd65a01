//! Decoding a normal-map texel: the one rule the renderer's mips, the inspector's texture
//! panel and the convention guess all read texels by.
//!
//! Normal maps are linear data, never sRGB-converted: a channel value c in [0, 1] is the
//! vector component 2c − 1. glTF normal maps are green-up (OpenGL: +y is the bitangent,
//! image up); DirectX maps store −y. A two-channel map (BC5-style) stores x and y only, and
//! z is √(1 − x² − y²).

use glam::Vec3;

/// A texel decoded to a vector in [−1, 1]³, not normalised (its length tells how far the
/// map's encoding is from unit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecodedTexel(pub Vec3);

impl DecodedTexel {
    /// From channel values in [0, 1] (linear).
    #[must_use]
    pub fn from_unorm(rgb: [f32; 3]) -> Self {
        DecodedTexel(Vec3::from_array(rgb) * 2.0 - Vec3::ONE)
    }

    /// From 8-bit channels (linear: 128 is 0.0039, not sRGB-decoded).
    #[must_use]
    pub fn from_rgb8(rgb: [u8; 3]) -> Self {
        Self::from_unorm(rgb.map(|c| f32::from(c) / 255.0))
    }

    /// Read as a DirectX ("green down") map: y negated.
    #[must_use]
    pub fn green_down(self) -> Self {
        DecodedTexel(self.0 * Vec3::new(1.0, -1.0, 1.0))
    }

    /// Read as a two-channel map: z rebuilt from x and y (0 where x² + y² > 1).
    #[must_use]
    pub fn two_channel(self) -> Self {
        let v = self.0;
        DecodedTexel(v.with_z((1.0 - v.x * v.x - v.y * v.y).max(0.0).sqrt()))
    }

    /// Decoded with the given conventions: green down when `flip_green`, z rebuilt when
    /// `two_channel`.
    #[must_use]
    pub fn read(rgb: [u8; 3], flip_green: bool, two_channel: bool) -> Self {
        let mut t = Self::from_rgb8(rgb);
        if flip_green {
            t = t.green_down();
        }
        if two_channel {
            t = t.two_channel();
        }
        t
    }

    /// The vector.
    #[must_use]
    pub fn vector(self) -> Vec3 {
        self.0
    }

    /// The texel that encodes `n` (each component mapped back to [0, 1] and rounded).
    #[must_use]
    pub fn encode_rgb8(n: Vec3) -> [u8; 3] {
        let e = |c: f32| ((c.clamp(-1.0, 1.0) * 0.5 + 0.5) * 255.0).round() as u8;
        [e(n.x), e(n.y), e(n.z)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texels_decode_linearly() {
        // 128 → 1/255 (not sRGB-decoded, which would give −0.57), 0 → −1, 255 → 1.
        let t = DecodedTexel::from_rgb8([128, 0, 255]).vector();
        assert!((t.x - 1.0 / 255.0).abs() < 1e-7, "{t}");
        assert_eq!((t.y, t.z), (-1.0, 1.0));
    }

    #[test]
    fn green_flips_and_two_channel_rebuilds_z() {
        let t = DecodedTexel::from_rgb8([128, 64, 0]);
        assert_eq!(t.green_down().vector().y, -t.vector().y);
        // (0.6, 0) read as two-channel: z = 0.8, whatever blue held.
        let t = DecodedTexel::from_unorm([0.8, 0.5, 0.0])
            .two_channel()
            .vector();
        assert!((t - Vec3::new(0.6, 0.0, 0.8)).length() < 1e-6, "{t}");
        assert_eq!(
            DecodedTexel::read([204, 128, 0], true, true),
            DecodedTexel::from_rgb8([204, 128, 0])
                .green_down()
                .two_channel()
        );
    }

    #[test]
    fn encoding_round_trips_to_within_one_step() {
        for n in [Vec3::Z, Vec3::new(0.6, -0.48, 0.64), -Vec3::X] {
            let back = DecodedTexel::from_rgb8(DecodedTexel::encode_rgb8(n)).vector();
            assert!(
                (back - n).abs().max_element() <= 1.0 / 255.0 + 1e-6,
                "{n} {back}"
            );
        }
    }
}
