//! Texture preparation on the CPU: base colour as sRGB, normal maps as linear data with
//! mipmaps whose texels are renormalised vectors.
//!
//! A normal map's mip levels cannot be averaged as colours: the average of unit vectors is
//! shorter than unit, which darkens distant normal-mapped surfaces. Each level here averages
//! the decoded vectors of 2×2 texels and renormalises before encoding again. 8-bit images
//! stay 8-bit (`Rgba8Unorm`); 16-bit images keep their precision in `Rgba16Float`.

use glam::Vec3;
use image::{DynamicImage, GenericImageView};

/// The pixel data of one texture with its mip chain, ready for upload.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureData {
    /// Width of level 0.
    pub width: u32,
    /// Height of level 0.
    pub height: u32,
    /// The format the bytes are in.
    pub format: wgpu::TextureFormat,
    /// Tightly packed rows of each mip level, level 0 first.
    pub levels: Vec<Vec<u8>>,
}

/// Whether 16-bit precision is worth keeping for this image.
fn is_16_bit(img: &DynamicImage) -> bool {
    matches!(
        img,
        DynamicImage::ImageLuma16(_)
            | DynamicImage::ImageLumaA16(_)
            | DynamicImage::ImageRgb16(_)
            | DynamicImage::ImageRgba16(_)
    )
}

/// IEEE half from f32 (round to nearest even; inputs here are in [0, 1]).
fn f16_bits(x: f32) -> u16 {
    let bits = x.to_bits();
    let sign = ((bits >> 16) & 0x8000) as u16;
    let exp = ((bits >> 23) & 0xff) as i32 - 127 + 15;
    let mant = bits & 0x7f_ffff;
    if exp <= 0 {
        if exp < -10 {
            return sign;
        }
        let m = (mant | 0x80_0000) >> (1 - exp);
        let round = (m >> 12) & 1;
        return sign | ((m >> 13) + round) as u16;
    }
    if exp >= 31 {
        return sign | 0x7c00;
    }
    let round = (mant >> 12) & 1;
    let v = ((exp as u32) << 10) | (mant >> 13);
    sign | (v + round) as u16
}

/// A base colour texture: sRGB 8-bit with box-filtered mips (filtered in the stored
/// encoding, which is the usual approximation).
pub fn base_color(img: &DynamicImage) -> TextureData {
    let rgba = img.to_rgba8();
    let (w, h) = rgba.dimensions();
    let mut levels = vec![rgba.into_raw()];
    let (mut lw, mut lh) = (w, h);
    while lw > 1 || lh > 1 {
        let (nw, nh) = ((lw / 2).max(1), (lh / 2).max(1));
        let prev = levels.last().map(Vec::as_slice).unwrap_or_default();
        let mut next = vec![0u8; (nw * nh * 4) as usize];
        for y in 0..nh {
            for x in 0..nw {
                for c in 0..4 {
                    let mut sum = 0u32;
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let sx = (2 * x + dx).min(lw - 1);
                        let sy = (2 * y + dy).min(lh - 1);
                        sum += u32::from(prev[((sy * lw + sx) * 4 + c) as usize]);
                    }
                    next[((y * nw + x) * 4 + c) as usize] = ((sum + 2) / 4) as u8;
                }
            }
        }
        levels.push(next);
        lw = nw;
        lh = nh;
    }
    TextureData {
        width: w,
        height: h,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        levels,
    }
}

/// Decodes a texel's rgb from [0, 1] to a vector in [−1, 1]³.
fn decode(rgb: [f32; 3]) -> Vec3 {
    Vec3::new(rgb[0], rgb[1], rgb[2]) * 2.0 - Vec3::ONE
}

/// A normal texture: linear, with renormalised vector mips. Alpha is kept as 1.
pub fn normal_map(img: &DynamicImage) -> TextureData {
    let (w, h) = img.dimensions();
    let wide = is_16_bit(img);
    let rgb = img.to_rgb32f();
    let mut vectors: Vec<Vec3> = rgb.pixels().map(|p| decode(p.0)).collect();
    let encode = |v: &[Vec3]| -> Vec<u8> {
        if wide {
            v.iter()
                .flat_map(|n| {
                    let e = (*n + Vec3::ONE) * 0.5;
                    [e.x, e.y, e.z, 1.0]
                        .into_iter()
                        .flat_map(|c| f16_bits(c.clamp(0.0, 1.0)).to_le_bytes())
                })
                .collect()
        } else {
            v.iter()
                .flat_map(|n| {
                    let e = (*n + Vec3::ONE) * 0.5;
                    [e.x, e.y, e.z, 1.0].map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)
                })
                .collect()
        }
    };
    // Level 0 is uploaded as decoded, without renormalising (the shader normalises).
    let mut levels = vec![if wide {
        encode(&vectors)
    } else {
        img.to_rgba8()
            .pixels()
            .flat_map(|p| [p.0[0], p.0[1], p.0[2], 255])
            .collect()
    }];
    let (mut lw, mut lh) = (w, h);
    while lw > 1 || lh > 1 {
        let (nw, nh) = ((lw / 2).max(1), (lh / 2).max(1));
        let mut next = Vec::with_capacity((nw * nh) as usize);
        for y in 0..nh {
            for x in 0..nw {
                let mut sum = Vec3::ZERO;
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let sx = (2 * x + dx).min(lw - 1);
                    let sy = (2 * y + dy).min(lh - 1);
                    sum += vectors[(sy * lw + sx) as usize];
                }
                // Renormalise: the average of unit vectors is shorter than unit.
                next.push(sum.try_normalize().unwrap_or(Vec3::Z));
            }
        }
        levels.push(encode(&next));
        vectors = next;
        lw = nw;
        lh = nh;
    }
    TextureData {
        width: w,
        height: h,
        format: if wide {
            wgpu::TextureFormat::Rgba16Float
        } else {
            wgpu::TextureFormat::Rgba8Unorm
        },
        levels,
    }
}

/// A 1×1 texture of one RGBA8 colour.
pub fn solid(rgba: [u8; 4], format: wgpu::TextureFormat) -> TextureData {
    TextureData {
        width: 1,
        height: 1,
        format,
        levels: vec![rgba.to_vec()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_mips_are_renormalised() {
        // A 2×2 map of four vectors tilted 45° in ±x and ±y: their plain average is
        // (0, 0, 0.707); the renormalised mip is exactly +Z.
        let t = 0.5 + 0.5 * std::f32::consts::FRAC_1_SQRT_2;
        let l = 0.5 - 0.5 * std::f32::consts::FRAC_1_SQRT_2;
        let px = |r: f32, g: f32| image::Rgb([r, g, t]);
        let mut img = image::Rgb32FImage::new(2, 2);
        img.put_pixel(0, 0, px(t, 0.5));
        img.put_pixel(1, 0, px(l, 0.5));
        img.put_pixel(0, 1, px(0.5, t));
        img.put_pixel(1, 1, px(0.5, l));
        let d = normal_map(&DynamicImage::ImageRgb32F(img));
        assert_eq!(d.levels.len(), 2);
        assert_eq!(d.levels[1], vec![128, 128, 255, 255]);
    }

    #[test]
    fn sixteen_bit_maps_keep_precision() {
        let img = image::ImageBuffer::<image::Rgba<u16>, Vec<u16>>::from_pixel(
            4,
            2,
            image::Rgba([32768, 32768, 65535, 65535]),
        );
        let d = normal_map(&DynamicImage::ImageRgba16(img));
        assert_eq!(d.format, wgpu::TextureFormat::Rgba16Float);
        assert_eq!(d.levels.len(), 3);
        assert_eq!(d.levels[0].len(), 4 * 2 * 8);
    }

    #[test]
    fn half_floats() {
        assert_eq!(f16_bits(0.0), 0);
        assert_eq!(f16_bits(1.0), 0x3c00);
        assert_eq!(f16_bits(0.5), 0x3800);
    }
}
