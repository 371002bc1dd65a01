//! Texture preparation on the CPU: base colour as sRGB, normal maps as linear data with
//! mipmaps whose texels are renormalised vectors.
//!
//! A normal map's mip levels cannot be averaged as colours: the average of unit vectors is
//! shorter than unit, which darkens distant normal-mapped surfaces. Each level here averages
//! the decoded vectors of 2×2 texels and renormalises before encoding again. A two-channel
//! map's vectors are (x, y, √(1 − x² − y²)), whatever its blue channel holds. 8-bit images
//! stay 8-bit (`Rgba8Unorm`); 16-bit images keep their precision in `Rgba16Float`.

use glam::Vec3;
use image::{DynamicImage, GenericImageView};
use tbn_core::texel::DecodedTexel;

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

/// A base colour texture: sRGB 8-bit with box-filtered mips (filtered in the stored
/// encoding, which is the usual approximation).
#[must_use]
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

/// Decodes a texel's rgb (in [0, 1]) as the shader reads it.
fn decode(rgb: [f32; 3], two_channel: bool) -> Vec3 {
    let t = DecodedTexel::from_unorm(rgb);
    if two_channel { t.two_channel() } else { t }.vector()
}

/// A normal texture: linear, with renormalised vector mips. Alpha is kept as 1.
///
/// `two_channel`: the map stores x and y only (z is rebuilt), so the mips average
/// (x, y, √(1 − x² − y²)) rather than whatever the blue channel holds.
#[must_use]
pub fn normal_map(img: &DynamicImage, two_channel: bool) -> TextureData {
    let (w, h) = img.dimensions();
    let wide = is_16_bit(img);
    let rgb = img.to_rgb32f();
    let mut vectors: Vec<Vec3> = rgb.pixels().map(|p| decode(p.0, two_channel)).collect();
    let encode = |v: &[Vec3]| -> Vec<u8> {
        if wide {
            v.iter()
                .flat_map(|n| {
                    let e = (*n + Vec3::ONE) * 0.5;
                    [e.x, e.y, e.z, 1.0]
                        .into_iter()
                        .flat_map(|c| half::f16::from_f32(c.clamp(0.0, 1.0)).to_le_bytes())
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
        // The rule the seam doctor's coarser levels follow too.
        let (next, nw, nh) = tbn_core::texel::next_mip(&vectors, lw, lh);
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
#[must_use]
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
        let d = normal_map(&DynamicImage::ImageRgb32F(img), false);
        assert_eq!(d.levels.len(), 2);
        assert_eq!(d.levels[1], vec![128, 128, 255, 255]);
    }

    #[test]
    fn two_channel_mips_ignore_the_blue_channel() {
        // Two texels tilted ±x by 0.6 (z = 0.8), with a blue channel of 0 as BC5-style maps
        // leave it. Read as two-channel, their mip is +Z. Read with the blue channel, the
        // vectors (±0.6, 0, −1) average to −Z: a map facing backwards.
        let mut img = image::Rgb32FImage::new(2, 1);
        img.put_pixel(0, 0, image::Rgb([0.8, 0.5, 0.0]));
        img.put_pixel(1, 0, image::Rgb([0.2, 0.5, 0.0]));
        let img = DynamicImage::ImageRgb32F(img);
        assert_eq!(normal_map(&img, true).levels[1], vec![128, 128, 255, 255]);
        assert_eq!(normal_map(&img, false).levels[1], vec![128, 128, 0, 255]);
        // And a texel whose x and y alone are kept: (0.6, 0) stays (0.6, 0) when its
        // 2×1 neighbour is itself.
        let mut one = image::Rgb32FImage::new(2, 1);
        one.put_pixel(0, 0, image::Rgb([0.8, 0.5, 0.0]));
        one.put_pixel(1, 0, image::Rgb([0.8, 0.5, 0.0]));
        let d = normal_map(&DynamicImage::ImageRgb32F(one), true);
        assert_eq!(d.levels[1], vec![204, 128, 230, 255]);
    }

    #[test]
    fn sixteen_bit_maps_keep_precision() {
        let img = image::ImageBuffer::<image::Rgba<u16>, Vec<u16>>::from_pixel(
            4,
            2,
            image::Rgba([32768, 32768, 65535, 65535]),
        );
        let d = normal_map(&DynamicImage::ImageRgba16(img), false);
        assert_eq!(d.format, wgpu::TextureFormat::Rgba16Float);
        assert_eq!(d.levels.len(), 3);
        assert_eq!(d.levels[0].len(), 4 * 2 * 8);
    }
}
