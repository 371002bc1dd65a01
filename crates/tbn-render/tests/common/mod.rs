//! Helpers shared by the rendering tests: a headless renderer that fails on validation
//! errors, image differences, orthographic windows over world rectangles, and pixel
//! classes for conformance models.

#![allow(dead_code)] // each test binary uses its own subset

use std::io::Cursor;
use std::path::PathBuf;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use image::{ImageFormat, RgbaImage};
use tbn_core::Scene;
use tbn_render::{Camera, Projection, RenderOptions, Renderer, UploadOptions};

/// A headless renderer on the first adapter (lavapipe under `cargo xtask test`).
pub fn renderer() -> Renderer {
    let r = Renderer::new_headless().unwrap_or_else(|e| panic!("{e}"));
    if let Some(a) = r.adapter_info() {
        eprintln!(
            "adapter: {} ({:?}, {:?}), driver {}",
            a.name, a.backend, a.device_type, a.driver_info
        );
    }
    r
}

/// Fails on any wgpu validation error recorded since the last call.
pub fn assert_no_errors(r: &Renderer) {
    let e = r.take_errors();
    assert!(e.is_empty(), "wgpu validation errors: {e:?}");
}

/// An image encoded as PNG bytes.
pub fn png(img: &RgbaImage) -> Arc<[u8]> {
    let mut bytes = Vec::new();
    img.write_to(&mut Cursor::new(&mut bytes), ImageFormat::Png)
        .unwrap_or_else(|e| panic!("encoding a PNG: {e}"));
    Arc::from(bytes)
}

/// (max channel difference, mean channel difference, fraction of pixels over `tol`).
pub fn diff(a: &RgbaImage, b: &RgbaImage, tol: u8) -> (u8, f64, f64) {
    assert_eq!(a.dimensions(), b.dimensions());
    let mut max = 0u8;
    let mut sum = 0u64;
    let mut over = 0usize;
    for (p, q) in a.pixels().zip(b.pixels()) {
        let d = (0..3).map(|c| p.0[c].abs_diff(q.0[c])).max().unwrap_or(0);
        max = max.max(d);
        sum += u64::from(d);
        over += usize::from(d > tol);
    }
    let n = (a.width() * a.height()) as f64;
    (max, sum as f64 / n, over as f64 / n)
}

/// sRGB byte to linear.
pub fn linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The vector a debug view encoded as `v · 0.5 + 0.5` in linear light.
pub fn decoded(p: image::Rgba<u8>) -> Vec3 {
    Vec3::new(linear(p.0[0]), linear(p.0[1]), linear(p.0[2])) * 2.0 - Vec3::ONE
}

/// The shared third-party assets, or `None` after a notice.
pub fn assets() -> Option<PathBuf> {
    tbn_test_assets::dir_or_skip()
}

/// An orthographic view along −Z of a world rectangle in the XY plane, with the pixel
/// that each world point lands on.
#[derive(Clone, Copy, Debug)]
pub struct Window {
    /// World rectangle, lower-left corner.
    pub min: Vec2,
    /// World rectangle, upper-right corner.
    pub max: Vec2,
    /// Image size.
    pub width: u32,
    pub height: u32,
    /// z of the camera, far in front of everything (so the eye-light is nearly uniform).
    pub eye_z: f32,
}

impl Window {
    /// A window `height` pixels tall around `min`–`max`, widened to square pixels.
    pub fn around(min: Vec2, max: Vec2, height: u32) -> Self {
        let size = max - min;
        let width = ((size.x / size.y) * height as f32).round().max(1.0) as u32;
        // Square pixels: the width in world units follows the rounded pixel count.
        let half_w = size.y * width as f32 / height as f32 * 0.5;
        let c = (min + max) * 0.5;
        Window {
            min: Vec2::new(c.x - half_w, min.y),
            max: Vec2::new(c.x + half_w, max.y),
            width,
            height,
            eye_z: 100.0 * size.max_element(),
        }
    }

    /// The camera that shows exactly this window.
    pub fn camera(&self) -> Camera {
        let c = ((self.min + self.max) * 0.5).extend(0.0);
        Camera {
            eye: c + Vec3::Z * self.eye_z,
            target: c,
            up: Vec3::Y,
            projection: Projection::Orthographic {
                half_height: (self.max.y - self.min.y) * 0.5,
            },
            near: self.eye_z * 0.5,
            far: self.eye_z * 1.5,
        }
    }

    /// The pixel (x right, y down, fractional) a world point lands on.
    pub fn pixel(&self, p: Vec3) -> Vec2 {
        let f = (p.truncate() - self.min) / (self.max - self.min);
        Vec2::new(f.x * self.width as f32, (1.0 - f.y) * self.height as f32)
    }

    /// The world point (z = 0) at the centre of pixel (x, y).
    pub fn world(&self, x: u32, y: u32) -> Vec2 {
        let f = Vec2::new(
            (x as f32 + 0.5) / self.width as f32,
            1.0 - (y as f32 + 0.5) / self.height as f32,
        );
        self.min + f * (self.max - self.min)
    }

    /// The whole pixels inside the world rectangle `min`–`max`, shrunk by `inset` (a
    /// fraction of its size) on every side: (x0, y0, x1, y1), exclusive ends.
    pub fn pixels_of(&self, min: Vec2, max: Vec2, inset: f32) -> (u32, u32, u32, u32) {
        let d = (max - min) * inset;
        let a = self.pixel((min + d).extend(0.0));
        let b = self.pixel((max - d).extend(0.0));
        let clamp = |v: f32, hi: u32| (v.max(0.0) as u32).min(hi);
        (
            clamp(a.x.min(b.x).ceil(), self.width),
            clamp(a.y.min(b.y).ceil(), self.height),
            clamp(a.x.max(b.x).floor(), self.width),
            clamp(a.y.max(b.y).floor(), self.height),
        )
    }

    /// Renders `scene` in this window.
    pub fn render(
        &self,
        r: &mut Renderer,
        scene: &Scene,
        upload: &UploadOptions,
        options: &RenderOptions,
    ) -> RgbaImage {
        let gpu = r
            .upload(scene, upload)
            .unwrap_or_else(|e| panic!("upload: {e}"));
        let img = r
            .render_image(&gpu, &self.camera(), options, self.width, self.height)
            .unwrap_or_else(|e| panic!("render: {e}"));
        assert_no_errors(r);
        if let Some(dir) = std::env::var_os("TBN_TEST_DUMP") {
            use std::sync::atomic::{AtomicUsize, Ordering};
            static N: AtomicUsize = AtomicUsize::new(0);
            let n = N.fetch_add(1, Ordering::Relaxed);
            let _ = img.save(PathBuf::from(dir).join(format!("{n:03}.png")));
        }
        img
    }
}

/// What a conformance model's pixel shows, by colour alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// A red failure mark.
    Red,
    /// A green pass mark.
    Green,
    /// White or light grey.
    Light,
    /// Black or nearly.
    Dark,
    /// Anything else (blue backgrounds, edges).
    Other,
}

/// The class of an sRGB pixel.
pub fn class(p: [u8; 4]) -> Class {
    let [r, g, b] = [p[0], p[1], p[2]].map(i32::from);
    if r > 120 && r > g + 70 && r > b + 70 {
        Class::Red
    } else if g > 100 && g > r + 50 && g > b + 50 {
        Class::Green
    } else if r + g + b > 560 {
        Class::Light
    } else if r + g + b < 120 {
        Class::Dark
    } else {
        Class::Other
    }
}

/// How many pixels of `img` in the rectangle (x0, y0, x1, y1) are of class `c`.
pub fn count(img: &RgbaImage, rect: (u32, u32, u32, u32), c: Class) -> usize {
    let (x0, y0, x1, y1) = rect;
    (y0..y1)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .filter(|&(x, y)| class(img.get_pixel(x, y).0) == c)
        .count()
}

/// A scene with only the instances `keep` accepts (the meshes, materials and images stay).
pub fn only(scene: &Scene, keep: impl Fn(&Scene, &tbn_core::Instance) -> bool) -> Scene {
    let mut s = scene.clone();
    s.instances.retain(|i| keep(scene, i));
    s
}

/// The name of an instance's mesh.
pub fn mesh_name<'a>(scene: &'a Scene, i: &tbn_core::Instance) -> &'a str {
    scene
        .meshes
        .get(i.mesh)
        .and_then(|m| m.name.as_deref())
        .unwrap_or_default()
}

/// The world-space XY bounds of an instance's vertices for which `keep` holds.
pub fn world_rect(
    scene: &Scene,
    i: &tbn_core::Instance,
    keep: impl Fn(Vec3) -> bool,
) -> (Vec2, Vec2) {
    let mut min = Vec2::splat(f32::INFINITY);
    let mut max = Vec2::splat(f32::NEG_INFINITY);
    for mp in &scene.meshes[i.mesh].primitives {
        for &p in &mp.primitive.positions {
            let w = i.transform.transform_point3(p);
            if keep(w) {
                min = min.min(w.truncate());
                max = max.max(w.truncate());
            }
        }
    }
    (min, max)
}
