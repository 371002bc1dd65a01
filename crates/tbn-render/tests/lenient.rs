//! The lenient loader's valid fixtures (`tbn_test_assets::lenient`) render, and render as
//! the plain files they are equivalent to: the same geometry written another way gives the
//! same pixels.

#![allow(clippy::unwrap_used)] // a failure is the test failing

mod common;

use common::{assert_no_errors, diff, renderer};
use image::RgbaImage;
use tbn_render::{Camera, RenderOptions, Renderer, UploadOptions, View};
use tbn_test_assets::lenient::{self, positions_only, triangle};

/// Writes `json` as `<name>.gltf` in a scratch folder, loads it and renders it in `view`,
/// front-on and fitted, at 64 × 64.
fn render_json(r: &mut Renderer, name: &str, json: &str, view: View) -> RgbaImage {
    let dir = tbn_test_assets::Scratch::new(&format!("render-lenient-{name}"));
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, json).unwrap();
    let scene = tbn_core::loaders::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let upload = UploadOptions {
        all_tangents: view.needs_tangents(),
        ..Default::default()
    };
    let gpu = r.upload(&scene, &upload).unwrap();
    let options = RenderOptions {
        view,
        ..Default::default()
    };
    let img = r
        .render_image(&gpu, &Camera::front_ortho(gpu.bounds), &options, 64, 64)
        .unwrap();
    assert_no_errors(r);
    img
}

/// Pixels that differ from the corner pixel (the background).
fn drawn(img: &RgbaImage) -> usize {
    let bg = img.get_pixel(0, 0).0;
    img.pixels().filter(|p| p.0 != bg).count()
}

#[test]
fn every_valid_fixture_renders_in_lit_and_handedness() {
    let mut r = renderer();
    for (name, json) in lenient::valid() {
        for view in [View::Lit, View::Handedness] {
            let img = render_json(&mut r, name, &json, view);
            // A fitted triangle covers a quarter (a 1 × 2 one, as `quantized` is) to a half
            // of the frame, a quad all of it.
            assert!(
                drawn(&img) > 64 * 64 / 6,
                "{name} {view:?}: {} pixels",
                drawn(&img)
            );
        }
    }
}

#[test]
fn triangles_written_leniently_render_like_the_plain_triangle() {
    let mut r = renderer();
    let (b, position) = triangle();
    let plain = render_json(
        &mut r,
        "plain",
        &b.json(&positions_only(position)),
        View::Lit,
    );
    for (name, json) in [
        ("zeros_and_sparse", lenient::zeros_and_sparse()),
        ("floats_for_ints", lenient::floats_for_ints()),
        ("unused_parts", lenient::unused_parts()),
        ("unused_buffers", lenient::unused_buffers()),
        ("longer_buffer", lenient::longer_buffer()),
        ("draco_used_not_required", lenient::draco(false)),
    ] {
        let img = render_json(&mut r, name, &json, View::Lit);
        assert_eq!(diff(&plain, &img, 0).0, 0, "{name}");
    }
}

#[test]
fn a_meshopt_compressed_quad_renders_like_the_plain_quad() {
    let mut r = renderer();
    for view in [View::Lit, View::Normal] {
        let plain = render_json(&mut r, "quad_plain", &lenient::quad_plain(), view);
        let packed = render_json(&mut r, "quad_meshopt", &lenient::meshopt_compressed(), view);
        // The octahedral normals decode to +Z within a byte's precision.
        let (max, _, _) = diff(&plain, &packed, 0);
        assert!(max <= 1, "{view:?}: max difference {max}");
    }
}

#[test]
fn a_flat_webp_normal_map_renders_like_a_dropped_ktx2_one() {
    // The WebP map is the flat normal, so it shades like no map; the KTX2 texture is
    // dropped, which is no map.
    let mut r = renderer();
    let webp = render_json(&mut r, "webp", &lenient::webp_texture(), View::Lit);
    let ktx2 = render_json(&mut r, "ktx2", &lenient::ktx2_texture(), View::Lit);
    let (max, _, _) = diff(&webp, &ktx2, 0);
    assert!(max <= 2, "max difference {max}");
    // The WebP map is sampled: a map tilted to +X shows as red in the texel-normal view
    // (signed colour), the dropped one as the blue of +Z.
    let tilted = lenient::with_normal_texture(
        lenient::WEBP_TEXTURE,
        &lenient::webp_image(&lenient::webp_of([255, 128, 128, 255])),
    );
    let webp = render_json(&mut r, "webp_tilted", &tilted, View::TexelNormal);
    let ktx2 = render_json(
        &mut r,
        "ktx2_texel",
        &lenient::ktx2_texture(),
        View::TexelNormal,
    );
    // Inside the fitted triangle (the lower-left half of the frame).
    let [wr, _, wb, _] = webp.get_pixel(16, 48).0;
    let [kr, _, kb, _] = ktx2.get_pixel(16, 48).0;
    assert!(
        wr > wb + 40,
        "webp texel colour {:?}",
        webp.get_pixel(16, 48)
    );
    assert!(
        kb > kr + 40,
        "no-map texel colour {:?}",
        ktx2.get_pixel(16, 48)
    );
}
