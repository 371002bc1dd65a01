//! Rendering tests on a real adapter. `cargo xtask test` provides one on machines without a
//! GPU: Mesa's lavapipe (Vulkan on the CPU), which is deterministic run to run. Every test
//! fails on any wgpu validation error.
//!
//! Golden images (tests/golden/*.png) were generated on lavapipe, llvmpipe (LLVM 15.0.6,
//! 256 bits), Mesa 22.3.6, Vulkan backend; tolerance: per channel ≤ 2/255 on all but 0.5 %
//! of the pixels. `UPDATE_GOLDENS=1 cargo test -p tbn-render --test render` rewrites them.

#![allow(clippy::unwrap_used)] // test helpers: a failure is the test failing

mod common;

use std::path::PathBuf;

use common::{assert_no_errors, diff, png, renderer};
use glam::{Vec2, Vec3, Vec4};
use image::{Rgba, RgbaImage};
use tbn_core::{
    Image, ImageSource, Material, NormalTexture, Primitive, Scene, TextureRef, UvConvention,
};
use tbn_render::{Bounds, Camera, RenderOptions, Renderer, ShadingSpace, UploadOptions, View};

/// A unit quad in z = 0 facing +Z, T = +X, B = +Y (glTF UVs: v runs down the image), with
/// a uniform normal map of tangent-space vector `n` (or none), grey base colour.
fn quad_scene(normal: Option<Vec3>, green_down: bool) -> Scene {
    let primitive = Primitive {
        positions: vec![
            Vec3::new(-0.5, -0.5, 0.0),
            Vec3::new(0.5, -0.5, 0.0),
            Vec3::new(0.5, 0.5, 0.0),
            Vec3::new(-0.5, 0.5, 0.0),
        ],
        normals: vec![Vec3::Z; 4],
        uv_sets: vec![vec![
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
        ]],
        indices: vec![0, 1, 2, 0, 2, 3],
        material: Some(0),
        ..Primitive::empty(UvConvention::TopLeft)
    };
    let mut scene = Scene::from_primitive(primitive);
    let mut material = Material {
        base_color_factor: Vec4::new(0.8, 0.8, 0.8, 1.0),
        ..Default::default()
    };
    if let Some(n) = normal {
        let n = n.normalize();
        let y = if green_down { -n.y } else { n.y };
        let e = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
        let img = RgbaImage::from_pixel(8, 8, Rgba([e(n.x), e(y), e(n.z), 255]));
        scene.images.push(Image {
            name: Some("test normal map".into()),
            source: ImageSource::Bytes {
                bytes: png(&img),
                mime_type: Some("image/png".into()),
            },
        });
        material.normal_texture = Some(NormalTexture {
            texture: TextureRef {
                image: 0,
                tex_coord: 0,
                transform: None,
                sampler: Default::default(),
            },
            scale: 1.0,
        });
    }
    scene.materials.push(material);
    scene
}

fn render(
    r: &mut Renderer,
    scene: &Scene,
    upload: UploadOptions,
    options: RenderOptions,
    camera: impl Fn(Bounds) -> Camera,
    size: u32,
) -> RgbaImage {
    let gpu = r.upload(scene, &upload).unwrap();
    let img = r
        .render_image(&gpu, &camera(gpu.bounds), &options, size, size)
        .unwrap();
    assert_no_errors(r);
    img
}

fn oblique(b: Bounds) -> Camera {
    Camera::orbit(b, 35f32.to_radians(), 20f32.to_radians(), 2.0)
}

#[test]
fn flat_normal_map_renders_like_no_normal_map() {
    // (128, 128, 255) decodes to (0.004, 0.004, 1): 0.3° off +Z, below one 8-bit step of
    // Lambert shading.
    let mut r = renderer();
    let with = render(
        &mut r,
        &quad_scene(Some(Vec3::Z), false),
        UploadOptions::default(),
        RenderOptions::default(),
        oblique,
        96,
    );
    let without = render(
        &mut r,
        &quad_scene(None, false),
        UploadOptions::default(),
        RenderOptions::default(),
        oblique,
        96,
    );
    let (max, mean, _) = diff(&with, &without, 1);
    eprintln!("flat map vs none: max {max}, mean {mean:.4}");
    assert!(max <= 1, "max {max}");
}

#[test]
fn single_sided_gltf_materials_hide_their_back_faces() {
    // The quad faces +Z; from behind (yaw 180°) it is its back.
    let behind = |b: Bounds| Camera::orbit(b, 180f32.to_radians(), 10f32.to_radians(), 2.0);
    let front = |b: Bounds| Camera::orbit(b, 10f32.to_radians(), 10f32.to_radians(), 2.0);
    // Pixels other than the background (the corner); a back face is drawn dark, not absent.
    let lit_pixels = |img: &RgbaImage| {
        let bg = *img.get_pixel(0, 0);
        img.pixels().filter(|p| **p != bg).count()
    };
    let mut r = renderer();
    let mut gltf = quad_scene(None, false);
    gltf.format = tbn_core::SourceFormat::Gltf;
    let shot = |r: &mut Renderer, scene: &Scene, camera: &dyn Fn(Bounds) -> Camera, cull| {
        render(
            r,
            scene,
            UploadOptions::default(),
            RenderOptions {
                cull_back_faces: cull,
                ..Default::default()
            },
            camera,
            32,
        )
    };
    // glTF, single-sided: seen from the front, not from behind (unless culling is off).
    assert!(lit_pixels(&shot(&mut r, &gltf, &front, true)) > 100);
    assert_eq!(lit_pixels(&shot(&mut r, &gltf, &behind, true)), 0);
    assert!(lit_pixels(&shot(&mut r, &gltf, &behind, false)) > 100);
    // doubleSided: both sides.
    gltf.materials[0].double_sided = true;
    assert!(lit_pixels(&shot(&mut r, &gltf, &behind, true)) > 100);
    gltf.materials[0].double_sided = false;
    // A mirroring placement (negative determinant) makes clockwise the front: the quad is
    // mirrored to face −Z, so it shows from behind and not from the front.
    gltf.instances[0].transform = glam::Mat4::from_scale(Vec3::new(1.0, 1.0, -1.0));
    assert!(lit_pixels(&shot(&mut r, &gltf, &behind, true)) > 100);
    assert_eq!(lit_pixels(&shot(&mut r, &gltf, &front, true)), 0);
    // OBJ and generated scenes draw every face.
    let generated = quad_scene(None, false);
    assert!(lit_pixels(&shot(&mut r, &generated, &behind, true)) > 100);
}

#[test]
fn normal_scale_zero_removes_the_map_and_one_keeps_it() {
    // The multiplier scales the decoded texel's x and y: at 0 a tilted map renders like no
    // map, at 1 exactly as without the option.
    let mut r = renderer();
    let tilted = quad_scene(Some(Vec3::new(0.5, 0.3, 0.81)), false);
    let scaled = |r: &mut Renderer, scene: &Scene, normal_scale| {
        render(
            r,
            scene,
            UploadOptions::default(),
            RenderOptions {
                normal_scale,
                ..Default::default()
            },
            oblique,
            64,
        )
    };
    let zero = scaled(&mut r, &tilted, 0.0);
    let none = scaled(&mut r, &quad_scene(None, false), 1.0);
    let (max, _, _) = diff(&zero, &none, 0);
    assert!(max <= 1, "scale 0 vs no map: max {max}");
    let one = scaled(&mut r, &tilted, 1.0);
    let default = render(
        &mut r,
        &tilted,
        UploadOptions::default(),
        RenderOptions::default(),
        oblique,
        64,
    );
    assert_eq!(one, default);
    let (max_map, _, _) = diff(&one, &none, 0);
    assert!(max_map > 20, "the tilted map should show: {max_map}");
}

#[test]
fn map_tilted_toward_the_eye_brightens() {
    // The camera sits on the +X side, so tilting the texel normal toward +X (= T) turns the
    // surface toward the eye-light: brighter. Tilting it toward −X: darker.
    let mut r = renderer();
    let cam = |b: Bounds| Camera::orbit(b, 60f32.to_radians(), 0.0, 3.0);
    let centre = |img: &RgbaImage| img.get_pixel(img.width() / 2, img.height() / 2).0[0];
    let flat = centre(&render(
        &mut r,
        &quad_scene(None, false),
        UploadOptions::default(),
        RenderOptions::default(),
        cam,
        64,
    ));
    let toward = centre(&render(
        &mut r,
        &quad_scene(Some(Vec3::new(0.6, 0.0, 0.8)), false),
        UploadOptions::default(),
        RenderOptions::default(),
        cam,
        64,
    ));
    let away = centre(&render(
        &mut r,
        &quad_scene(Some(Vec3::new(-0.6, 0.0, 0.8)), false),
        UploadOptions::default(),
        RenderOptions::default(),
        cam,
        64,
    ));
    eprintln!("centre red: away {away}, flat {flat}, toward {toward}");
    assert!(
        toward > flat + 20 && flat > away + 20,
        "{away} {flat} {toward}"
    );
}

#[test]
fn green_flip_reads_directx_maps_as_opengl() {
    // A map tilted toward +B (green up); the DirectX version stores −y. With --flip-green the
    // DirectX map renders exactly like the OpenGL one; without it, visibly differently.
    let mut r = renderer();
    let n = Vec3::new(0.2, 0.6, 0.77);
    let gl = render(
        &mut r,
        &quad_scene(Some(n), false),
        UploadOptions::default(),
        RenderOptions::default(),
        oblique,
        64,
    );
    let dx_flipped = render(
        &mut r,
        &quad_scene(Some(n), true),
        UploadOptions::default(),
        RenderOptions {
            flip_green: true,
            ..Default::default()
        },
        oblique,
        64,
    );
    let dx_raw = render(
        &mut r,
        &quad_scene(Some(n), true),
        UploadOptions::default(),
        RenderOptions::default(),
        oblique,
        64,
    );
    let (max, _, _) = diff(&gl, &dx_flipped, 0);
    // Encoding −y rounds like +y, up to one 8-bit step.
    assert!(max <= 1, "flipped DirectX vs OpenGL: max {max}");
    let (max_raw, _, _) = diff(&gl, &dx_raw, 0);
    assert!(max_raw > 20, "raw DirectX should differ: {max_raw}");
}

#[test]
fn tangent_and_world_space_shading_agree() {
    // The assignment moves the eye vector into tangent space per vertex and interpolates
    // it; the world-space variant moves the texel per fragment. On the smooth built-in
    // scene they differ only by that interpolation.
    let mut r = renderer();
    let scene = tbn_render::default_scene();
    let a = render(
        &mut r,
        &scene,
        UploadOptions::default(),
        RenderOptions::default(),
        oblique,
        128,
    );
    let b = render(
        &mut r,
        &scene,
        UploadOptions::default(),
        RenderOptions {
            shading_space: ShadingSpace::World,
            ..Default::default()
        },
        oblique,
        128,
    );
    let (max, mean, over) = diff(&a, &b, 2);
    eprintln!(
        "tangent vs world space: max {max}, mean {mean:.4}, over 2: {:.4} %",
        100.0 * over
    );
    assert!(
        mean < 0.25 && over < 0.01,
        "max {max} mean {mean} over {over}"
    );
}

#[test]
fn sign_form_equals_explicit_bitangent() {
    let mut r = renderer();
    let scene = tbn_render::default_scene();
    let sign = render(
        &mut r,
        &scene,
        UploadOptions::default(),
        RenderOptions::default(),
        oblique,
        96,
    );
    let explicit = render(
        &mut r,
        &scene,
        UploadOptions {
            explicit_bitangents: true,
            ..Default::default()
        },
        RenderOptions::default(),
        oblique,
        96,
    );
    let (max, mean, _) = diff(&sign, &explicit, 0);
    eprintln!("sign vs explicit bitangent: max {max}, mean {mean:.5}");
    assert!(max <= 1, "max {max}");
}

#[test]
fn only_needed_streams_and_pipelines() {
    // No normal map: no tangent stream, and the lit view compiles one pipeline.
    let mut r = renderer();
    let scene = quad_scene(None, false);
    let gpu = r.upload(&scene, &UploadOptions::default()).unwrap();
    assert!(matches!(
        gpu.decisions[0],
        tbn_core::policy::Decision::NotNeeded { .. }
    ));
    let _ = r
        .render_image(
            &gpu,
            &oblique(gpu.bounds),
            &RenderOptions::default(),
            16,
            16,
        )
        .unwrap();
    assert_eq!(r.pipeline_count(), 1);
    assert_no_errors(&r);
}

fn golden_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden"))
}

#[test]
fn default_scene_in_every_view_matches_goldens() {
    let mut r = renderer();
    let scene = tbn_render::default_scene();
    let update = std::env::var_os("UPDATE_GOLDENS").is_some();
    let mut failures = Vec::new();
    for view in View::ALL {
        let upload = UploadOptions {
            all_tangents: view.needs_tangents(),
            diff_against: (view == View::MethodDiff).then_some(tbn_core::TangentMethod::Lengyel(
                tbn_core::FaceWeighting::Uniform,
            )),
            ..Default::default()
        };
        let gpu = r.upload(&scene, &upload).unwrap();
        let options = RenderOptions {
            view,
            diff_max_deg: 2.0,
            ..Default::default()
        };
        let (w, h) = if view == View::Compare {
            (192, 96)
        } else {
            (128, 96)
        };
        let img = r
            .render_image(&gpu, &oblique(gpu.bounds), &options, w, h)
            .unwrap();
        assert_no_errors(&r);
        let path = golden_dir().join(format!("default_{}.png", view.name()));
        if update {
            std::fs::create_dir_all(golden_dir()).unwrap();
            img.save(&path).unwrap();
            continue;
        }
        let golden = image::open(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (UPDATE_GOLDENS=1 writes it)", path.display()))
            .to_rgba8();
        let (max, mean, over) = diff(&img, &golden, 2);
        eprintln!(
            "{}: max {max}, mean {mean:.4}, over tolerance {:.3} %",
            view.name(),
            100.0 * over
        );
        if over > 0.005 {
            let new = path.with_extension("new.png");
            img.save(&new).unwrap();
            // The difference, ×4, for `cargo xtask snapshots` to show.
            let d = RgbaImage::from_fn(img.width(), img.height(), |x, y| {
                let (p, q) = (img.get_pixel(x, y).0, golden.get_pixel(x, y).0);
                let c = |i: usize| p[i].abs_diff(q[i]).saturating_mul(4);
                Rgba([c(0), c(1), c(2), 255])
            });
            d.save(path.with_extension("diff.png")).unwrap();
            failures.push(format!(
                "{} (max {max}, {:.2} % over; wrote {})",
                view.name(),
                100.0 * over,
                new.display()
            ));
        }
    }
    assert!(failures.is_empty(), "changed: {failures:?}");
}

use common::assets;

#[test]
fn shared_assets_render_without_validation_errors() {
    let Some(dir) = assets() else { return };
    let mut r = renderer();
    for file in [
        "NormalTangentTest/glTF/NormalTangentTest.gltf",
        "NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
        "BoxWithSpaces/glTF/Box With Spaces.gltf",
        "AvocadoOBJ/avocado.obj",
    ] {
        let scene = tbn_core::loaders::load(&dir.join(file)).unwrap();
        for view in [View::Lit, View::Compare, View::Handedness] {
            let upload = UploadOptions {
                all_tangents: view.needs_tangents(),
                ..Default::default()
            };
            let gpu = r.upload(&scene, &upload).unwrap();
            let img = r
                .render_image(
                    &gpu,
                    &Camera::front_ortho(gpu.bounds),
                    &RenderOptions {
                        view,
                        ..Default::default()
                    },
                    64,
                    64,
                )
                .unwrap();
            assert_no_errors(&r);
            // Something was drawn: not every pixel is the background.
            let bg = img.get_pixel(0, 0).0;
            assert!(
                img.pixels().any(|p| p.0 != bg),
                "{file} {view:?}: blank image"
            );
        }
    }
}

#[test]
fn tbn_lines_are_drawn_in_their_colours() {
    // The quad's frame: T = +X red, B = +Y green, N = +Z blue (seen from the front, N points
    // at the camera and covers no pixels beyond its base).
    let mut r = renderer();
    let scene = quad_scene(Some(Vec3::Z), false);
    let upload = UploadOptions {
        all_tangents: true,
        ..Default::default()
    };
    let lines = tbn_render::LineOptions {
        length: 0.5,
        ..Default::default()
    };
    let with = render(
        &mut r,
        &scene,
        upload,
        RenderOptions {
            lines: Some(lines),
            ..Default::default()
        },
        Camera::front_ortho,
        96,
    );
    let without = render(
        &mut r,
        &scene,
        upload,
        RenderOptions::default(),
        Camera::front_ortho,
        96,
    );
    // Line colours are linear; the sRGB target stores 0.1 as 89.
    let red = with
        .pixels()
        .filter(|p| p.0[0] > 200 && p.0[1] < 100 && p.0[2] < 100)
        .count();
    let green = with
        .pixels()
        .filter(|p| p.0[1] > 200 && p.0[0] < 100 && p.0[2] < 100)
        .count();
    assert!(red > 10 && green > 10, "red {red} green {green}");
    assert!(
        without.pixels().all(|p| !(p.0[0] > 200 && p.0[1] < 100)),
        "no lines without the option"
    );
    // Every 4th vertex of 4 vertices: one frame, three lines, six vertices.
    let frames = [(Vec3::ZERO, Vec3::Z, Vec4::new(1.0, 0.0, 0.0, -1.0)); 4];
    let v = tbn_render::line_vertices(
        &frames,
        &tbn_render::LineOptions {
            every: 4,
            ..Default::default()
        },
        1.0,
        glam::Mat4::IDENTITY,
    );
    assert_eq!(v.len(), 6);
    // w = −1: the bitangent is cross(N, T)·w = −Y, drawn yellow.
    assert_eq!(v[3][1] - v[2][1], -1.0);
    assert_eq!(&v[3][3..6], &[1.0, 0.9, 0.0]);
}

/// Mean per-channel difference between the left and right halves of every pair of tiles in
/// a front view of NormalTangentTest / NormalTangentMirrorTest: each pair is real geometry
/// (left) beside a flat quad with that geometry baked into its normal map (right), so with
/// correct tangents the halves look alike. Pairs are found as runs of non-background pixels.
fn pair_differences(img: &RgbaImage) -> Vec<f64> {
    let bg = img.get_pixel(0, 0).0;
    let is_bg = |x: u32, y: u32| {
        let p = img.get_pixel(x, y).0;
        (0..3).all(|c| p[c].abs_diff(bg[c]) <= 2)
    };
    let (w, h) = img.dimensions();
    // Rows of tiles: maximal runs of scanlines that cross wide runs of foreground.
    let mut diffs = Vec::new();
    let mut y = 0;
    while y < h {
        let runs: Vec<(u32, u32)> = {
            let mut v = Vec::new();
            let mut x = 0;
            while x < w {
                if is_bg(x, y) {
                    x += 1;
                    continue;
                }
                let s = x;
                while x < w && !is_bg(x, y) {
                    x += 1;
                }
                v.push((s, x));
            }
            v
        };
        // A row of tiles: several runs at least 20 pixels wide.
        let wide: Vec<(u32, u32)> = runs.into_iter().filter(|(a, b)| b - a >= 20).collect();
        if wide.len() < 2 {
            y += 1;
            continue;
        }
        // The band: scanlines below where the first run's centre column stays foreground.
        let cx = (wide[0].0 + wide[0].1) / 2;
        let mut y1 = y;
        while y1 < h && !is_bg(cx, y1) {
            y1 += 1;
        }
        let (top, bottom) = (y + (y1 - y) / 6, y1 - (y1 - y) / 6);
        // Tiles come in pairs: real geometry, then its normal-mapped quad.
        for pair in wide.chunks_exact(2) {
            let ((a, b), (c, d)) = (pair[0], pair[1]);
            let width = (b - a).min(d - c);
            let mut sum = 0u64;
            let mut n = 0u64;
            for yy in top..bottom {
                for dx in width / 6..width - width / 6 {
                    let l = img.get_pixel(a + dx, yy).0;
                    let r = img.get_pixel(c + dx, yy).0;
                    for ch in 0..3 {
                        sum += u64::from(l[ch].abs_diff(r[ch]));
                        n += 1;
                    }
                }
            }
            diffs.push(sum as f64 / n.max(1) as f64);
        }
        y = y1 + 1;
    }
    diffs
}

/// Measured on lavapipe (mean 8-bit difference per channel between geometry and quad):
/// NormalTangentTest 6.1 with MikkTSpace against 15.2 with green flipped and 15.2 with the
/// seed's tangents (its sampler asks for NEAREST_MIPMAP_LINEAR, nearest within a level;
/// trilinear filtering gives 5.7); NormalTangentMirrorTest 6.1 against 12.6 and 9.9 (the
/// seed's constant w = −1 happens to be right on its mirrored quads). The test asks for at
/// least 30 % less.
#[test]
fn normal_mapped_quads_match_their_geometry() {
    let Some(dir) = assets() else { return };
    let mut r = renderer();
    for file in [
        "NormalTangentTest/glTF/NormalTangentTest.gltf",
        "NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf",
    ] {
        let scene = tbn_core::loaders::load(&dir.join(file)).unwrap();
        let gpu = r.upload(&scene, &UploadOptions::default()).unwrap();
        let cam = Camera::front_ortho(gpu.bounds);
        let right = r
            .render_image(&gpu, &cam, &RenderOptions::default(), 480, 480)
            .unwrap();
        let wrong = r
            .render_image(
                &gpu,
                &cam,
                &RenderOptions {
                    flip_green: true,
                    ..Default::default()
                },
                480,
                480,
            )
            .unwrap();
        assert_no_errors(&r);
        let good = pair_differences(&right);
        let bad = pair_differences(&wrong);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        eprintln!(
            "{file}: {} pairs, mean difference {:.2} (green flipped: {:.2}); per pair {good:.1?}",
            good.len(),
            mean(&good),
            mean(&bad)
        );
        assert!(good.len() >= 15, "{file}: found {} pairs", good.len());
        // The seed's frames (w = −1 everywhere) light every quad from the wrong side.
        let seed_gpu = r
            .upload(
                &scene,
                &UploadOptions {
                    method: Some(tbn_core::TangentMethod::Seed),
                    ..Default::default()
                },
            )
            .unwrap();
        let seed = pair_differences(
            &r.render_image(&seed_gpu, &cam, &RenderOptions::default(), 480, 480)
                .unwrap(),
        );
        eprintln!("{file}: with the seed's tangents {:.2}", mean(&seed));
        assert!(
            mean(&good) < 0.7 * mean(&seed),
            "{file}: {:.2} vs seed {:.2}",
            mean(&good),
            mean(&seed)
        );
        assert!(
            mean(&good) < 0.7 * mean(&bad),
            "{file}: {:.2} vs flipped {:.2}",
            mean(&good),
            mean(&bad)
        );
    }
}

#[test]
fn two_channel_maps_rebuild_z() {
    // A map whose blue channel is empty renders, with --two-channel, like the full map.
    let mut r = renderer();
    let n = Vec3::new(0.3, -0.2, 0.933);
    let full = render(
        &mut r,
        &quad_scene(Some(n), false),
        UploadOptions::default(),
        RenderOptions::default(),
        oblique,
        64,
    );
    // Same x and y (a unit vector, so quad_scene keeps them), z pointing the wrong way: only
    // the reconstruction can bring it back.
    let n = n.normalize();
    let two = quad_scene(Some(Vec3::new(n.x, n.y, -n.z)), false);
    let rebuilt = render(
        &mut r,
        &two,
        UploadOptions {
            two_channel: true,
            ..Default::default()
        },
        RenderOptions::default(),
        oblique,
        64,
    );
    let raw = render(
        &mut r,
        &two,
        UploadOptions::default(),
        RenderOptions::default(),
        oblique,
        64,
    );
    assert!(diff(&full, &raw, 0).0 > 20, "the map's own z must differ");
    let (max, _, _) = diff(&full, &rebuilt, 0);
    assert!(max <= 2, "max {max}");
}

#[test]
fn normals_use_the_normal_matrix_under_non_uniform_scale() {
    // A sphere placed with scale (1, 2.5, 1) renders like the same sphere with its
    // positions scaled and its normals transformed by the inverse transpose on the CPU.
    let mut r = renderer();
    let sphere = tbn_core::analytic::sphere(32, 16, 0.5).primitive;
    let scale = glam::Mat4::from_scale(Vec3::new(1.0, 2.5, 1.0));
    let mut placed = Scene::from_primitive(sphere.clone());
    placed.instances[0].transform = scale;
    let mut baked_prim = sphere;
    let nm = scale.inverse().transpose();
    for p in &mut baked_prim.positions {
        *p = scale.transform_point3(*p);
    }
    for n in &mut baked_prim.normals {
        *n = nm.transform_vector3(*n).normalize();
    }
    let baked = Scene::from_primitive(baked_prim);
    let cam = |b: Bounds| Camera::orbit(b, 40f32.to_radians(), 25f32.to_radians(), 2.5);
    let opts = RenderOptions {
        view: View::LitFlat,
        ..Default::default()
    };
    let a = render(&mut r, &placed, UploadOptions::default(), opts, cam, 96);
    let b = render(&mut r, &baked, UploadOptions::default(), opts, cam, 96);
    let (max, mean, _) = diff(&a, &b, 1);
    eprintln!("placed vs baked: max {max}, mean {mean:.4}");
    assert!(max <= 2, "max {max}");
}
