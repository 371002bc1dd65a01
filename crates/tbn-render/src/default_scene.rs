//! The built-in scene: a torus and a UV sphere with a generated brick normal map and base
//! colour, used when no file is given.
//!
//! The normal map comes from a height field (bricks raised above mortar, bevelled edges)
//! by central differences: n = normalize(−∂h/∂u · s, −∂h/∂v · s, 1) in tangent space with
//! +v up (green up, OpenGL / glTF). Image rows run top to bottom, so image y is −v.

use std::io::Cursor;
use std::sync::Arc;

use glam::{Mat4, Vec3, Vec4};
use image::{ImageFormat, Rgba, RgbaImage};
use tbn_core::{
    Image, ImageSource, Instance, Material, Mesh, MeshPrimitive, NormalTexture, Scene,
    SourceFormat, TextureRef,
};

/// Brick height at texture coordinates (u, v) with v up (the built-in meshes' bottom-left
/// origin): 1 on a brick, 0 in the mortar, with a linear bevel. 8 rows of 4 bricks, every
/// other row shifted by half a brick.
pub fn brick_height(u: f32, v: f32) -> f32 {
    let rows = 8.0;
    let cols = 4.0;
    let y = v * rows;
    let row = y.floor();
    let shift = if row as i32 % 2 == 0 { 0.0 } else { 0.5 };
    let x = u * cols + shift;
    let fx = x.fract();
    let fy = y.fract();
    let edge = fx.min(1.0 - fx).min((fy.min(1.0 - fy)) * cols / rows * 2.0);
    (edge / 0.06).clamp(0.0, 1.0)
}

/// The brick maps at `size`×`size`: (normal map, base colour).
pub fn brick_maps(size: u32) -> (RgbaImage, RgbaImage) {
    let n = size.max(4);
    let h = |x: i64, y: i64| {
        let xx = x.rem_euclid(n as i64) as f32 + 0.5;
        let yy = y.rem_euclid(n as i64) as f32 + 0.5;
        // Image row y is v = 1 − y/n.
        brick_height(xx / n as f32, 1.0 - yy / n as f32)
    };
    let strength = n as f32 / 64.0;
    let mut normal = RgbaImage::new(n, n);
    let mut base = RgbaImage::new(n, n);
    for y in 0..n {
        for x in 0..n {
            let (xi, yi) = (x as i64, y as i64);
            let dhdu = (h(xi + 1, yi) - h(xi - 1, yi)) * 0.5;
            // v grows upwards, image y downwards.
            let dhdv = (h(xi, yi - 1) - h(xi, yi + 1)) * 0.5;
            let nv = Vec3::new(-dhdu * strength, -dhdv * strength, 1.0).normalize();
            let e = (nv + Vec3::ONE) * 0.5 * 255.0;
            normal.put_pixel(
                x,
                y,
                Rgba([e.x.round() as u8, e.y.round() as u8, e.z.round() as u8, 255]),
            );
            let height = h(xi, yi);
            let brick = [178.0, 74.0, 52.0];
            let mortar = [190.0, 186.0, 176.0];
            let c = [0, 1, 2].map(|i| (mortar[i] + (brick[i] - mortar[i]) * height) as u8);
            base.put_pixel(x, y, Rgba([c[0], c[1], c[2], 255]));
        }
    }
    (normal, base)
}

fn png(img: &RgbaImage) -> Arc<[u8]> {
    let mut bytes = Vec::new();
    // Encoding an in-memory RGBA8 image to PNG cannot fail short of running out of memory.
    if img
        .write_to(&mut Cursor::new(&mut bytes), ImageFormat::Png)
        .is_err()
    {
        bytes.clear();
    }
    Arc::from(bytes)
}

/// The built-in scene: a torus at the left and a sphere at the right, both brick-mapped,
/// with the normal maps encoded as PNG in memory (so they take the same path as a file's).
pub fn default_scene() -> Scene {
    let (normal, base) = brick_maps(256);
    let images = vec![
        Image {
            name: Some("bricks-normal (generated)".into()),
            source: ImageSource::Bytes {
                bytes: png(&normal),
                mime_type: Some("image/png".into()),
            },
        },
        Image {
            name: Some("bricks-base-color (generated)".into()),
            source: ImageSource::Bytes {
                bytes: png(&base),
                mime_type: Some("image/png".into()),
            },
        },
    ];
    let material = Material {
        name: Some("bricks".into()),
        base_color_factor: Vec4::ONE,
        base_color_texture: Some(TextureRef {
            image: 1,
            tex_coord: 0,
            transform: None,
            sampler: Default::default(),
        }),
        normal_texture: Some(NormalTexture {
            texture: TextureRef {
                image: 0,
                tex_coord: 0,
                transform: None,
                sampler: Default::default(),
            },
            scale: 1.0,
        }),
        double_sided: false,
        ..Default::default()
    };
    let mut torus = tbn_core::analytic::torus(96, 48, 0.7, 0.3, false).primitive;
    torus.material = Some(0);
    let mut sphere = tbn_core::analytic::sphere(64, 32, 0.8).primitive;
    sphere.material = Some(0);
    let mesh = |name: &str, primitive| Mesh {
        name: Some(name.into()),
        primitives: vec![MeshPrimitive {
            index: 0,
            primitive,
        }],
    };
    Scene {
        format: SourceFormat::Generated,
        meshes: vec![mesh("torus", torus), mesh("sphere", sphere)],
        materials: vec![material],
        images,
        instances: vec![
            Instance {
                mesh: 0,
                transform: Mat4::from_translation(Vec3::new(-1.1, 0.0, 0.0))
                    * Mat4::from_rotation_x(1.1),
            },
            Instance {
                mesh: 1,
                transform: Mat4::from_translation(Vec3::new(1.1, 0.0, 0.0)),
            },
        ],
        skipped: Vec::new(),
    }
}
