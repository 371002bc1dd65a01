//! The seam doctor (`tbn_core::seams`) claims to shade each side of a seam exactly as this
//! renderer does. Checked here against the renderer itself: a square with a stored frame
//! and a busy normal map, drawn in the shading-normal view, must show at every pixel the
//! normal that the seam doctor's sampling and shading compute for that pixel's UV —
//! through every sampler wrap mode, both filters, a texture transform, a normal scale,
//! both green conventions and both UV origins.

#![allow(clippy::unwrap_used)] // test helpers: a failure is the test failing

mod common;

use glam::{Mat2, Vec2, Vec3, Vec4};
use image::{Rgba, RgbaImage};
use tbn_core::seams::NormalMap;
use tbn_core::seams::shading::{VertexFrame, shade};
use tbn_core::{
    Filter, Image, ImageSource, Material, MinFilter, NormalTexture, Primitive, Sampler, Scene,
    SourceFormat, TextureRef, TextureTransform, UvConvention, WrapMode,
};
use tbn_render::{RenderOptions, UploadOptions, View};

use common::{Window, decoded, png, renderer};

/// An 8 × 8 map of strongly tilted, uneven texels (no two neighbours alike).
fn busy_map() -> RgbaImage {
    RgbaImage::from_fn(8, 8, |x, y| {
        let h = (x * 37 + y * 91 + x * y * 13) % 256;
        Rgba([
            (h * 7 % 200 + 28) as u8,
            (h * 13 % 200 + 28) as u8,
            (150 + h % 100) as u8,
            255,
        ])
    })
}

/// The UV (in `convention`) at a point (x, y) of the square: an affine map that covers the
/// 8 × 8 map about twice, turned, so that wrapping and both filters are exercised.
fn uv_at(p: Vec2, convention: UvConvention) -> Vec2 {
    let m = Mat2::from_cols(Vec2::new(0.9, 0.35), Vec2::new(-0.3, 0.8));
    let uv = m * p + Vec2::new(0.55, 0.45);
    match convention {
        UvConvention::TopLeft => uv,
        // The same image position from a bottom-left UV.
        UvConvention::BottomLeft => Vec2::new(uv.x, 1.0 - uv.y),
    }
}

/// The tangent every corner stores: in the square's plane, turned 0.4 rad, mirrored (w −1).
const TANGENT: Vec4 = Vec4::new(0.921_061, 0.389_418_34, 0.0, -1.0);

fn scene(texture: NormalTexture, convention: UvConvention, map: &RgbaImage) -> Scene {
    let corners = [
        Vec2::new(-1.0, -1.0),
        Vec2::new(1.0, -1.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(-1.0, 1.0),
    ];
    let primitive = Primitive {
        positions: corners.iter().map(|c| c.extend(0.0)).collect(),
        normals: vec![Vec3::Z; 4],
        uv_sets: vec![corners.iter().map(|&c| uv_at(c, convention)).collect()],
        tangents: Some(vec![TANGENT; 4]),
        indices: vec![0, 1, 2, 0, 2, 3],
        material: Some(0),
        ..Primitive::empty(convention)
    };
    let mut scene = Scene::from_primitive(primitive);
    scene.format = match convention {
        UvConvention::TopLeft => SourceFormat::Gltf,
        UvConvention::BottomLeft => SourceFormat::Obj,
    };
    scene.materials.push(Material {
        base_color_factor: Vec4::ONE,
        normal_texture: Some(texture),
        double_sided: true,
        ..Default::default()
    });
    scene.images.push(Image {
        name: Some("busy".into()),
        source: ImageSource::Bytes {
            bytes: png(map),
            mime_type: Some("image/png".into()),
        },
    });
    scene
}

/// What 8-bit sRGB output loses of a vector encoded as v · 0.5 + 0.5: half a byte step at
/// the steepest end of the sRGB curve (0.0045 in linear light), doubled by the decoding to
/// [−1, 1].
const ROUNDING: f32 = 0.0095;

fn sampler(filter: Filter, wrap: WrapMode) -> Sampler {
    Sampler {
        wrap_s: wrap,
        wrap_t: wrap,
        mag_filter: Some(filter),
        min_filter: Some(match filter {
            Filter::Nearest => MinFilter::Nearest,
            Filter::Linear => MinFilter::Linear,
        }),
    }
}

#[test]
fn the_seam_doctor_shades_each_pixel_as_the_renderer_does() {
    let map = busy_map();
    let rgba = map.clone().into_raw();
    let mut r = renderer();
    let window = Window::around(Vec2::splat(-1.0), Vec2::splat(1.0), 96);
    let transform = TextureTransform {
        offset: Vec2::new(0.2, -0.1),
        rotation: 0.3,
        scale: Vec2::new(1.5, 0.75),
        tex_coord: None,
    };
    let frame = VertexFrame::new(Vec3::Z, TANGENT);
    // Bilinear weights rounded to lavapipe's 8 sub-texel bits: up to 1/256 off along each
    // axis, times the largest step between neighbouring texels, doubled by the decoding.
    let steps = (0..8u32)
        .flat_map(|y| (0..8u32).map(move |x| (x, y)))
        .flat_map(|(x, y)| {
            let p = map.get_pixel(x, y).0;
            let q = [
                map.get_pixel((x + 1) % 8, y).0,
                map.get_pixel(x, (y + 1) % 8).0,
            ];
            q.into_iter()
                .flat_map(move |q| (0..3).map(move |c| p[c].abs_diff(q[c])))
        });
    let weights = 2.0 * 2.0 / 256.0 * f32::from(steps.max().unwrap_or(0)) / 255.0;
    let mut checked = 0;
    for convention in [UvConvention::TopLeft, UvConvention::BottomLeft] {
        for (filter, wrap) in [
            (Filter::Linear, WrapMode::Repeat),
            (Filter::Nearest, WrapMode::MirroredRepeat),
            (Filter::Linear, WrapMode::ClampToEdge),
        ] {
            for (flip_green, transform) in [(false, None), (true, Some(transform))] {
                let texture = NormalTexture {
                    texture: TextureRef {
                        image: 0,
                        tex_coord: 0,
                        transform,
                        sampler: sampler(filter, wrap),
                    },
                    scale: 0.7,
                };
                let what = format!(
                    "{convention:?} {filter:?} {wrap:?} green flipped {flip_green} {transform:?}"
                );
                let shot = window.render(
                    &mut r,
                    &scene(texture, convention, &map),
                    &UploadOptions::default(),
                    &RenderOptions {
                        view: View::ShadingNormal,
                        flip_green,
                        ..Default::default()
                    },
                );
                let mut cpu = NormalMap::new(8, 8, &rgba, texture).unwrap();
                cpu.flip_green = flip_green;
                let mut worst = 0.0f32;
                for y in (2..94).step_by(3) {
                    for x in (2..94).step_by(3) {
                        let uv = uv_at(window.world(x, y), convention);
                        let texel = cpu.texels(cpu.texture_uv(uv, convention));
                        // Where nearest filtering sits on a texel border, the GPU's rounding
                        // may pick either neighbour.
                        let frac = texel - texel.floor();
                        if filter == Filter::Nearest
                            && (frac.min_element() < 0.02 || frac.max_element() > 0.98)
                        {
                            continue;
                        }
                        let n = cpu.normal(uv, convention, flip_green).unwrap();
                        let expected = shade(&frame, &frame, 0.0, n).unwrap();
                        let got = decoded(*shot.get_pixel(x, y));
                        let d = (got - expected).abs().max_element();
                        worst = worst.max(d);
                        checked += 1;
                    }
                }
                let bound = ROUNDING
                    + if filter == Filter::Linear {
                        weights
                    } else {
                        0.0
                    };
                assert!(worst < bound, "{what}: off by {worst}, bound {bound}");
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
}
