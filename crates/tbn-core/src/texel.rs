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

/// One mip level of a normal map from the level above (`vectors`, `width` × `height`, rows
/// from the top): each texel the average of the decoded vectors of its 2 × 2 texels (the
/// last row or column repeated on odd sizes), renormalised, since the average of unit
/// vectors is shorter than unit and would darken distant surfaces; +Z where they cancel.
/// The renderer's mips and the seam doctor's coarser levels are both made by it.
#[must_use]
pub fn next_mip(vectors: &[Vec3], width: u32, height: u32) -> (Vec<Vec3>, u32, u32) {
    let (nw, nh) = ((width / 2).max(1), (height / 2).max(1));
    let mut next = Vec::with_capacity((nw * nh) as usize);
    for y in 0..nh {
        for x in 0..nw {
            let mut sum = Vec3::ZERO;
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let sx = (2 * x + dx).min(width.saturating_sub(1));
                let sy = (2 * y + dy).min(height.saturating_sub(1));
                sum += vectors
                    .get((sy * width + sx) as usize)
                    .copied()
                    .unwrap_or(Vec3::Z);
            }
            next.push(sum.try_normalize().unwrap_or(Vec3::Z));
        }
    }
    (next, nw, nh)
}

/// Mip level `level` of an 8-bit RGBA normal map (`width` × `height`, rows from the top)
/// as the renderer uploads it: level 0 as it is, each further level by [`next_mip`] from
/// the vectors decoded linearly (z rebuilt first when `two_channel`) and encoded back to
/// 8 bits. Returns the level's width, height and RGBA8 texels; stops at 1 × 1.
#[must_use]
pub fn normal_mip_rgba8(
    rgba: &[u8],
    width: u32,
    height: u32,
    two_channel: bool,
    level: u32,
) -> (u32, u32, Vec<u8>) {
    if level == 0 {
        return (width, height, rgba.to_vec());
    }
    let mut vectors: Vec<Vec3> = rgba
        .chunks_exact(4)
        .map(|p| {
            let t = DecodedTexel::from_rgb8([p[0], p[1], p[2]]);
            if two_channel { t.two_channel() } else { t }.vector()
        })
        .collect();
    let (mut w, mut h) = (width, height);
    for _ in 0..level {
        if w == 1 && h == 1 {
            break;
        }
        (vectors, w, h) = next_mip(&vectors, w, h);
    }
    let bytes = vectors
        .iter()
        .flat_map(|&n| {
            let [r, g, b] = DecodedTexel::encode_rgb8(n);
            [r, g, b, 255]
        })
        .collect();
    (w, h, bytes)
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
    fn mips_average_and_renormalise() {
        // Four vectors tilted 45° in ±x and ±y average to (0, 0, 0.707): renormalised, +Z.
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let v = [
            Vec3::new(s, 0.0, s),
            Vec3::new(-s, 0.0, s),
            Vec3::new(0.0, s, s),
            Vec3::new(0.0, -s, s),
        ];
        let (m, w, h) = next_mip(&v, 2, 2);
        assert_eq!((w, h), (1, 1));
        assert!((m[0] - Vec3::Z).length() < 1e-6, "{m:?}");
        // A 3 × 1 row: the 1 × 1 level averages its first 2 × 2 texels (rows repeated).
        let (m, w, h) = next_mip(&[Vec3::X, Vec3::Z, Vec3::Y], 3, 1);
        assert_eq!((w, h), (1, 1));
        assert!((m[0] - (Vec3::X + Vec3::Z).normalize()).length() < 1e-6);
        // Levels of an RGBA8 map: 4 × 2 → 2 × 1 → 1 × 1, then it stays.
        let rgba: Vec<u8> = [[128u8, 128, 255, 255]; 8].concat();
        assert_eq!(normal_mip_rgba8(&rgba, 4, 2, false, 1).0, 2);
        assert_eq!(normal_mip_rgba8(&rgba, 4, 2, false, 2).0, 1);
        let (w, h, px) = normal_mip_rgba8(&rgba, 4, 2, false, 9);
        assert_eq!((w, h), (1, 1));
        assert_eq!(px, vec![128, 128, 255, 255]);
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
