//! The renderer within a GPU's limits: textures over `max_texture_dimension_2d` are drawn
//! smaller with a notice, buffers over `max_buffer_size` and images over the target limit
//! are refused with a typed error, and a scene of 10⁷ triangles renders or is refused,
//! never with a validation error. Smaller GPUs are stood in for by devices created with
//! lower limits.

#![allow(clippy::unwrap_used)] // a failure is the test failing

mod common;

use common::{assert_no_errors, diff, renderer};
use glam::{Vec2, Vec3};
use tbn_core::{Primitive, Scene, UvConvention};
use tbn_render::{Camera, RenderError, RenderOptions, Renderer, UploadOptions, View};

/// A headless renderer whose device has `edit` applied to the usual limits.
fn renderer_with(edit: impl FnOnce(&mut wgpu::Limits)) -> Renderer {
    Renderer::new_headless_with_limits(|adapter| {
        let mut l = wgpu::Limits {
            max_buffer_size: adapter.max_buffer_size,
            ..wgpu::Limits::downlevel_defaults().using_resolution(adapter.clone())
        };
        edit(&mut l);
        l
    })
    .unwrap_or_else(|e| panic!("{e}"))
}

/// An `n` × `n` grid of quads (2n² triangles) in the unit square, facing +Z.
fn grid(n: u32) -> Scene {
    let side = n + 1;
    let mut positions = Vec::with_capacity((side * side) as usize);
    let mut uvs = Vec::with_capacity(positions.capacity());
    for j in 0..side {
        for i in 0..side {
            let uv = Vec2::new(i as f32, j as f32) / n as f32;
            positions.push(uv.extend(0.0));
            uvs.push(uv);
        }
    }
    let mut indices = Vec::with_capacity((6 * n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let a = j * side + i;
            indices.extend_from_slice(&[a, a + 1, a + side + 1, a, a + side + 1, a + side]);
        }
    }
    Scene::from_primitive(Primitive {
        normals: vec![Vec3::Z; positions.len()],
        positions,
        uv_sets: vec![uvs],
        indices,
        ..Primitive::empty(UvConvention::BottomLeft)
    })
}

fn lit() -> RenderOptions {
    RenderOptions {
        view: View::Lit,
        ..Default::default()
    }
}

#[test]
fn textures_over_the_texture_limit_are_drawn_smaller_with_a_notice() {
    let scene = tbn_render::default_scene();
    let mut full = renderer();
    let gpu = full.upload(&scene, &UploadOptions::default()).unwrap();
    assert!(gpu.notices.is_empty(), "{:?}", gpu.notices);
    let camera = Camera::orbit(gpu.bounds, 0.6, 0.3, 2.0);
    let reference = full.render_image(&gpu, &camera, &lit(), 64, 64).unwrap();

    let mut small = renderer_with(|l| l.max_texture_dimension_2d = 64);
    let gpu = small.upload(&scene, &UploadOptions::default()).unwrap();
    assert_no_errors(&small);
    // The built-in scene's textures (one size for all) exceed the stand-in limit.
    let img = scene.images[0].decode().unwrap();
    let (w, h) = (img.width(), img.height());
    assert!(w.max(h) > 64, "{w}x{h}");
    assert_eq!(gpu.notices.len(), scene.images.len(), "{:?}", gpu.notices);
    for n in &gpu.notices {
        assert!(
            n.contains(&format!(
                "is {w}x{h}, more than this GPU's max_texture_dimension_2d (64): drawn at"
            )),
            "{n}"
        );
    }
    let img = small.render_image(&gpu, &camera, &lit(), 64, 64).unwrap();
    assert_no_errors(&small);
    // At 64 × 64 pixels the mips sampled are 64 texels or smaller anyway: the picture
    // hardly changes.
    let (max, mean, _) = diff(&reference, &img, 0);
    eprintln!("64-texel textures vs full size at 64x64: max {max}, mean {mean:.3}");
    assert!(mean < 2.0, "mean difference {mean}");
    // A target over the limit is refused.
    match small.render_image(&gpu, &camera, &lit(), 65, 64) {
        Err(RenderError::TooLarge {
            limit_name,
            limit,
            size,
            ..
        }) => {
            assert_eq!(
                (limit_name, limit, size),
                ("max_texture_dimension_2d", 64, 65)
            );
        }
        other => panic!("{:?}", other.map(|_| ())),
    }
    assert_no_errors(&small);
}

#[test]
fn buffers_over_the_buffer_limit_are_refused_naming_the_stream() {
    // 101² vertices of 12-byte positions: 122 412 bytes, over a 64 KiB limit.
    let mut r = renderer_with(|l| l.max_buffer_size = 1 << 16);
    match r.upload(&grid(100), &UploadOptions::default()) {
        Err(e @ RenderError::TooLarge { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains(
                    "primitive 0's positions buffer (10201 vertices, bytes) needs 122412"
                ),
                "{text}"
            );
            assert!(text.contains("at most 65536 (max_buffer_size)"), "{text}");
        }
        other => panic!("{:?}", other.map(|_| ())),
    }
    assert_no_errors(&r);
    // The same renderer draws what fits.
    let gpu = r.upload(&grid(20), &UploadOptions::default()).unwrap();
    let img = r
        .render_image(&gpu, &Camera::front_ortho(gpu.bounds), &lit(), 64, 64)
        .unwrap();
    assert_no_errors(&r);
    assert!(img.pixels().any(|p| p.0 != img.get_pixel(0, 0).0));
}

#[test]
fn ten_million_triangles_render_or_are_refused_without_a_validation_error() {
    // 2237² quads: 10 008 338 triangles, 5 008 644 vertices.
    let scene = grid(2237);
    assert!(scene.meshes[0].primitives[0].primitive.indices.len() / 3 >= 10_000_000);
    let mut r = renderer();
    match r.upload(&scene, &UploadOptions::default()) {
        Ok(gpu) => {
            let img = r
                .render_image(&gpu, &Camera::front_ortho(gpu.bounds), &lit(), 64, 64)
                .unwrap();
            assert_no_errors(&r);
            // It is drawn: the same plane of 800 triangles gives the same picture.
            let coarse = r.upload(&grid(20), &UploadOptions::default()).unwrap();
            let expected = r
                .render_image(&coarse, &Camera::front_ortho(coarse.bounds), &lit(), 64, 64)
                .unwrap();
            let (max, mean, _) = diff(&expected, &img, 0);
            assert!(mean < 0.5 && max <= 2, "max {max}, mean {mean}");
        }
        Err(e) => {
            assert!(
                matches!(e, RenderError::TooLarge { .. } | RenderError::Gpu(_)),
                "{e}"
            );
            eprintln!("10^7 triangles refused: {e}");
        }
    }
    assert_no_errors(&r);
    // On a GPU with the WebGPU default of 256 MiB buffers, the 120 MB index buffer fits,
    // and so the scene draws there too; with 64 MiB it is refused by name.
    let mut small = renderer_with(|l| l.max_buffer_size = 64 << 20);
    match small.upload(&scene, &UploadOptions::default()) {
        Err(RenderError::TooLarge { what, .. }) => {
            assert!(
                what.contains("indices") || what.contains("positions"),
                "{what}"
            );
        }
        other => panic!("{:?}", other.map(|_| ())),
    }
    assert_no_errors(&small);
}
