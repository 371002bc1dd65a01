//! The conventions a renderer gets wrong without noticing, each checked against an answer
//! worked out independently of the renderer: by hand (a red top-left texel lands at the
//! top-left), from the data that made a texture (the brick height field), by the same
//! content in two encodings (TEXCOORD_1 with a transform against TEXCOORD_0 without; the
//! avocado as OBJ and as glTF), or by geometry baked on the CPU (a mirrored or stretched
//! placement against the same mesh with the transform applied to its vertices).

#![allow(clippy::unwrap_used)] // test helpers: a failure is the test failing

mod common;

use glam::{Mat4, Vec2, Vec3, Vec4};
use image::{Rgba, RgbaImage};
use tbn_core::{
    Filter, Image, ImageSource, Material, MinFilter, NormalTexture, Primitive, Sampler, Scene,
    SourceFormat, TextureRef, TextureTransform, UvConvention,
};
use tbn_render::{Bounds, Camera, RenderOptions, Renderer, ShadingSpace, UploadOptions, View};

use common::{Window, assets, decoded, diff, png, renderer};

/// The square [−1, 1]² in z = 0 facing +Z, with `uvs` at its corners (−1,−1), (1,−1),
/// (1, 1), (−1, 1).
fn square(uvs: [Vec2; 4], convention: UvConvention) -> Primitive {
    Primitive {
        positions: vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ],
        normals: vec![Vec3::Z; 4],
        uv_sets: vec![uvs.to_vec()],
        indices: vec![0, 1, 2, 0, 2, 3],
        material: Some(0),
        ..Primitive::empty(convention)
    }
}

/// The square with UVs covering the image the right way up in `convention`.
fn upright_square(convention: UvConvention) -> Primitive {
    let uvs = match convention {
        // glTF: v = 0 at the image's top row, which sits at the square's top (y = 1).
        UvConvention::TopLeft => [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
        ],
        // OBJ: v = 0 at the image's bottom row.
        UvConvention::BottomLeft => [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ],
    };
    square(uvs, convention)
}

fn image(img: &RgbaImage, name: &str) -> Image {
    Image {
        name: Some(name.into()),
        source: ImageSource::Bytes {
            bytes: png(img),
            mime_type: Some("image/png".into()),
        },
    }
}

fn texture(image: usize, tex_coord: u32) -> TextureRef {
    TextureRef {
        image,
        tex_coord,
        transform: None,
        sampler: Sampler::default(),
    }
}

fn scene_of(primitive: Primitive, format: SourceFormat, material: Material) -> Scene {
    let mut scene = Scene::from_primitive(primitive);
    scene.format = format;
    scene.materials.push(material);
    scene
}

fn front_window(size: u32) -> Window {
    Window::around(Vec2::splat(-1.0), Vec2::splat(1.0), size)
}

#[test]
fn a_red_top_left_texel_shows_at_the_top_left_in_both_uv_origins() {
    // A 2 × 2 image: red, green in the top row; blue, white below. Sampled nearest.
    let mut img = RgbaImage::new(2, 2);
    img.put_pixel(0, 0, Rgba([255, 0, 0, 255]));
    img.put_pixel(1, 0, Rgba([0, 255, 0, 255]));
    img.put_pixel(0, 1, Rgba([0, 0, 255, 255]));
    img.put_pixel(1, 1, Rgba([255, 255, 255, 255]));
    let nearest = Sampler {
        mag_filter: Some(Filter::Nearest),
        min_filter: Some(MinFilter::Nearest),
        ..Default::default()
    };
    let mut r = renderer();
    let window = front_window(64);
    for (convention, format) in [
        (UvConvention::TopLeft, SourceFormat::Gltf),
        (UvConvention::BottomLeft, SourceFormat::Obj),
    ] {
        let mut scene = scene_of(
            upright_square(convention),
            format,
            Material {
                base_color_factor: Vec4::ONE,
                base_color_texture: Some(TextureRef {
                    sampler: nearest,
                    ..texture(0, 0)
                }),
                ..Default::default()
            },
        );
        scene.images.push(image(&img, "quadrants"));
        let shot = window.render(
            &mut r,
            &scene,
            &UploadOptions::default(),
            &RenderOptions {
                view: View::LitFlat,
                ..Default::default()
            },
        );
        // Lit head-on from far away: the texel colours themselves.
        let at = |x, y| shot.get_pixel(x, y).0;
        let strong = |p: [u8; 4], c: usize| p[c] > 200 && (0..3).all(|k| k == c || p[k] < 60);
        assert!(
            strong(at(16, 16), 0),
            "{convention:?} top-left: {:?}",
            at(16, 16)
        );
        assert!(
            strong(at(48, 16), 1),
            "{convention:?} top-right: {:?}",
            at(48, 16)
        );
        assert!(
            strong(at(16, 48), 2),
            "{convention:?} bottom-left: {:?}",
            at(16, 48)
        );
        assert!(at(48, 48)[..3].iter().all(|&c| c > 200), "{convention:?}");
    }
}

/// Central differences of the brick height field at (u, v), v up, one 256th apart.
fn brick_gradient(u: f32, v: f32) -> Vec2 {
    let h = tbn_render::default_scene::brick_height;
    let e = 1.0 / 256.0;
    Vec2::new(
        (h(u + e, v) - h(u - e, v)) / (2.0 * e),
        (h(u, v + e) - h(u, v - e)) / (2.0 * e),
    )
}

#[test]
fn the_built_in_bricks_are_raised_where_their_height_field_says() {
    // The built-in material on a square facing the camera, UVs v-up as the built-in meshes
    // have them: T = +X, B = +Y on screen. Where the height field slopes, the shading
    // normal must lean downhill, n ∝ (−∂h/∂u, −∂h/∂v, 1): mortar recessed, bricks raised.
    // The base colour must be brick where the height is 1 and mortar where it is 0.
    let built_in = tbn_render::default_scene();
    let mut scene = scene_of(
        upright_square(UvConvention::BottomLeft),
        SourceFormat::Generated,
        built_in.materials[0].clone(),
    );
    scene.images = built_in.images;
    let mut r = renderer();
    let window = front_window(256);
    let upload = UploadOptions {
        all_tangents: true,
        ..Default::default()
    };
    let normals = window.render(
        &mut r,
        &scene,
        &upload,
        &RenderOptions {
            view: View::ShadingNormal,
            ..Default::default()
        },
    );
    let colour = window.render(
        &mut r,
        &scene,
        &upload,
        &RenderOptions {
            view: View::LitFlat,
            ..Default::default()
        },
    );
    let (mut slopes, mut downhill, mut flat, mut matched) = (0, 0, 0, 0);
    for y in 0..window.height {
        for x in 0..window.width {
            let p = window.world(x, y);
            let (u, v) = ((p.x + 1.0) * 0.5, (p.y + 1.0) * 0.5);
            let g = brick_gradient(u, v);
            let n = decoded(*normals.get_pixel(x, y));
            for k in 0..2 {
                if g[k].abs() > 4.0 {
                    slopes += 1;
                    downhill += usize::from(n[k] * g[k] < 0.0);
                }
            }
            let h = tbn_render::default_scene::brick_height(u, v);
            if h == 0.0 || h == 1.0 {
                flat += 1;
                // Brick (178, 74, 52) or mortar (190, 186, 176): green tells them apart.
                let brick = colour.get_pixel(x, y).0[1] < 130;
                matched += usize::from(brick == (h == 1.0));
            }
        }
    }
    let downhill = downhill as f64 / f64::from(slopes);
    let matched = matched as f64 / f64::from(flat);
    eprintln!("slopes {slopes}: {downhill:.3} lean downhill; colour matches {matched:.3}");
    assert!(slopes > 5000, "{slopes}");
    assert!(downhill > 0.95, "{downhill}");
    assert!(matched > 0.95, "{matched}");
}

/// `KHR_texture_transform` as the glTF Sample Viewer applies it: T(uv) = offset +
/// R · S · uv with u' = c·u + s·v, v' = −s·u + c·v; and its inverse.
fn transform_inverse(t: &TextureTransform, p: Vec2) -> Vec2 {
    let (s, c) = t.rotation.sin_cos();
    let q = p - t.offset;
    // R⁻¹ = Rᵀ: u = c·u' − s·v', v = s·u' + c·v'.
    Vec2::new(c * q.x - s * q.y, s * q.x + c * q.y) / t.scale
}

#[test]
fn textures_on_other_uv_sets_with_transforms_render_like_set_zero() {
    // Reference: base colour and normal map on TEXCOORD_0 without transforms. Test: the
    // base colour on TEXCOORD_1 and the normal map on TEXCOORD_2, each with a transform
    // whose result is TEXCOORD_0 again (set k = T⁻¹(set 0)). The normal map's transform
    // has no rotation: tangents come from its UV set, and a rotation would turn the frame
    // against the map (glTF leaves that to the asset).
    let base = RgbaImage::from_fn(32, 32, |x, y| {
        Rgba([
            (x * 8) as u8,
            (y * 8) as u8,
            if (x / 4 + y / 4) % 2 == 0 { 40 } else { 220 },
            255,
        ])
    });
    let normal = RgbaImage::from_fn(32, 32, |x, y| {
        let n = Vec3::new(
            ((x as f32) * 0.4).sin() * 0.5,
            ((y as f32) * 0.3).cos() * 0.5,
            1.0,
        )
        .normalize();
        let e = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
        Rgba([e(n.x), e(n.y), e(n.z), 255])
    });
    let base_t = TextureTransform {
        offset: Vec2::new(0.25, -0.5),
        rotation: 0.3,
        scale: Vec2::new(2.0, 0.5),
        tex_coord: None,
    };
    let normal_t = TextureTransform {
        offset: Vec2::new(-0.1, 0.2),
        rotation: 0.0,
        scale: Vec2::new(1.5, 3.0),
        tex_coord: None,
    };
    let set0 = upright_square(UvConvention::TopLeft);
    let uv0 = set0.uv_sets[0].clone();
    let mut moved = set0.clone();
    moved.uv_sets = vec![
        vec![Vec2::splat(9.0); 4],
        uv0.iter().map(|&p| transform_inverse(&base_t, p)).collect(),
        uv0.iter()
            .map(|&p| transform_inverse(&normal_t, p))
            .collect(),
    ];
    let material = |base_ref: TextureRef, normal_ref: TextureRef| Material {
        base_color_factor: Vec4::ONE,
        base_color_texture: Some(base_ref),
        normal_texture: Some(NormalTexture {
            texture: normal_ref,
            scale: 1.0,
        }),
        double_sided: true,
        ..Default::default()
    };
    let with_images = |mut s: Scene| {
        s.images = vec![image(&base, "base"), image(&normal, "normal")];
        s
    };
    let reference = with_images(scene_of(
        set0,
        SourceFormat::Gltf,
        material(texture(0, 0), texture(1, 0)),
    ));
    let transformed = with_images(scene_of(
        moved.clone(),
        SourceFormat::Gltf,
        material(
            TextureRef {
                transform: Some(base_t),
                ..texture(0, 1)
            },
            TextureRef {
                transform: Some(normal_t),
                ..texture(1, 2)
            },
        ),
    ));
    // The same sets without the transforms: visibly different, so the test can fail.
    let untransformed = with_images(scene_of(
        moved,
        SourceFormat::Gltf,
        material(texture(0, 1), texture(1, 2)),
    ));
    let mut r = renderer();
    let cam = |b: Bounds| Camera::orbit(b, 25f32.to_radians(), 15f32.to_radians(), 2.4);
    let shot = |r: &mut Renderer, s: &Scene| {
        let gpu = r.upload(s, &UploadOptions::default()).unwrap();
        let img = r
            .render_image(&gpu, &cam(gpu.bounds), &RenderOptions::default(), 128, 128)
            .unwrap();
        common::assert_no_errors(r);
        img
    };
    let a = shot(&mut r, &reference);
    let b = shot(&mut r, &transformed);
    let c = shot(&mut r, &untransformed);
    let (max, mean, _) = diff(&a, &b, 2);
    let (_, mean_wrong, _) = diff(&a, &c, 2);
    eprintln!(
        "TEXCOORD_1/2 + transforms vs TEXCOORD_0: max {max}, mean {mean:.3}; without the transforms mean {mean_wrong:.1}"
    );
    assert!(max <= 3 && mean < 0.2, "max {max} mean {mean}");
    assert!(mean_wrong > 10.0, "{mean_wrong}");
}

/// The share of pixels that differ from the top-left corner's (the background).
fn covered(img: &RgbaImage) -> f64 {
    let bg = *img.get_pixel(0, 0);
    img.pixels().filter(|p| **p != bg).count() as f64 / f64::from(img.width() * img.height())
}

/// Mean absolute difference over the colour channels, in 8-bit steps.
fn mean_abs(a: &RgbaImage, b: &RgbaImage) -> f64 {
    let sum: u64 = a
        .pixels()
        .zip(b.pixels())
        .flat_map(|(p, q)| (0..3).map(move |c| u64::from(p.0[c].abs_diff(q.0[c]))))
        .sum();
    sum as f64 / (3 * a.width() * a.height()) as f64
}

#[test]
fn the_avocado_looks_the_same_as_obj_and_as_gltf() {
    // The glTF node turns the mesh 180° about Y; the OBJ is the same mesh unturned, its UVs
    // with v up. Seen from yaw 210 the OBJ must look like the glTF from yaw 30.
    let Some(dir) = assets() else { return };
    let gltf = tbn_core::loaders::load(&dir.join("Avocado/glTF/Avocado.gltf")).unwrap();
    let obj = tbn_core::loaders::load(&dir.join("AvocadoOBJ/avocado.obj")).unwrap();
    let mut r = renderer();
    for view in [View::Lit, View::LitFlat] {
        let shot = |r: &mut Renderer, s: &Scene, yaw: f32| {
            let gpu = r.upload(s, &UploadOptions::default()).unwrap();
            let cam = Camera::orbit(gpu.bounds, yaw.to_radians(), 20f32.to_radians(), 2.8);
            let options = RenderOptions {
                view,
                ..Default::default()
            };
            let img = r.render_image(&gpu, &cam, &options, 256, 256).unwrap();
            common::assert_no_errors(r);
            img
        };
        let a = shot(&mut r, &gltf, 30.0);
        let b = shot(&mut r, &obj, 210.0);
        if let Some(d) = std::env::var_os("TBN_TEST_DUMP") {
            let d = std::path::PathBuf::from(d);
            a.save(d.join(format!("avocado_gltf_{}.png", view.name())))
                .unwrap();
            b.save(d.join(format!("avocado_obj_{}.png", view.name())))
                .unwrap();
        }
        let mean = mean_abs(&a, &b);
        eprintln!(
            "avocado OBJ vs glTF, {}: mean difference {mean:.3}/255 ({:.0} % covered)",
            view.name(),
            100.0 * covered(&a)
        );
        assert!(covered(&a) > 0.1 && covered(&b) > 0.1);
        assert!(mean < 8.0, "{}: {mean}", view.name());
    }
}

/// `scene`'s single primitive with `transform` applied to its vertices on the CPU
/// (normals by the inverse transpose, triangles rewound where it mirrors), placed at the
/// identity: what the renderer must draw for the placed original.
fn baked(scene: &Scene, transform: Mat4) -> Scene {
    let mut s = scene.clone();
    let p = &mut s.meshes[0].primitives[0].primitive;
    let nm = transform.inverse().transpose();
    for q in &mut p.positions {
        *q = transform.transform_point3(*q);
    }
    for n in &mut p.normals {
        *n = nm.transform_vector3(*n).normalize();
    }
    if transform.determinant() < 0.0 {
        for t in p.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }
    s.instances[0].transform = Mat4::IDENTITY;
    s
}

/// A generated square (drawn from both sides) whose UVs run at 45° to its edges, with a
/// tilted normal map.
fn diagonal_square() -> Scene {
    let uv = |p: Vec2| Vec2::new(p.x + p.y, p.y - p.x) * 0.25 + 0.5;
    let prim = square(
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(x, y)| uv(Vec2::new(x, y))),
        UvConvention::BottomLeft,
    );
    let n = Vec3::new(0.5, 0.3, 0.81).normalize();
    let e = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
    let map = RgbaImage::from_pixel(4, 4, Rgba([e(n.x), e(n.y), e(n.z), 255]));
    let mut scene = scene_of(
        prim,
        SourceFormat::Generated,
        Material {
            base_color_factor: Vec4::splat(0.8).with_w(1.0),
            normal_texture: Some(NormalTexture {
                texture: texture(0, 0),
                scale: 1.0,
            }),
            ..Default::default()
        },
    );
    scene.images.push(image(&map, "tilted"));
    scene
}

#[test]
fn a_stretched_placement_shades_like_the_stretched_mesh() {
    // Scale (3, 1, 1) shears the diagonal frame: T and B, moved by the model matrix, are
    // no longer perpendicular. The renderer must shade with the orthonormal frame that
    // MikkTSpace gives the stretched mesh itself, in both shading spaces.
    let scene = diagonal_square();
    let stretch = Mat4::from_scale(Vec3::new(3.0, 1.0, 1.0));
    let mut placed = scene.clone();
    placed.instances[0].transform = stretch;
    let reference = baked(&scene, stretch);
    let mut r = renderer();
    let cam = |b: Bounds| Camera::orbit(b, 30f32.to_radians(), 25f32.to_radians(), 2.2);
    for space in [ShadingSpace::Tangent, ShadingSpace::World] {
        let options = RenderOptions {
            shading_space: space,
            ..Default::default()
        };
        let shot = |r: &mut Renderer, s: &Scene| {
            let gpu = r.upload(s, &UploadOptions::default()).unwrap();
            r.render_image(&gpu, &cam(gpu.bounds), &options, 96, 96)
                .unwrap()
        };
        let a = shot(&mut r, &placed);
        assert!(covered(&a) > 0.2);
        let (max, mean, _) = diff(&a, &shot(&mut r, &reference), 2);
        eprintln!("stretched placement vs stretched mesh, {space:?}: max {max}, mean {mean:.3}");
        assert!(max <= 3, "{space:?}: max {max}");
    }
    common::assert_no_errors(&r);
}

#[test]
fn a_mirrored_placement_keeps_its_frame_in_every_view() {
    // The square's frame is T = (1, 1)/√2, B = (−1, 1)/√2. Mirrored in x (mesh, texture
    // and all), T turns to (−1, 1)/√2 and B to (1, 1)/√2; cross(N, T)·w of the moved
    // vectors would point B the other way. Every view must match the mesh mirrored on the
    // CPU, whose own MikkTSpace frame is that, with w = −1.
    let scene = diagonal_square();
    let mirror = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
    let mut placed = scene.clone();
    placed.instances[0].transform = mirror;
    let reference = baked(&scene, mirror);
    let mut r = renderer();
    let window = front_window(48);
    let upload = UploadOptions {
        all_tangents: true,
        ..Default::default()
    };
    for view in [
        View::Lit,
        View::Tangent,
        View::Bitangent,
        View::ShadingNormal,
    ] {
        let options = RenderOptions {
            view,
            ..Default::default()
        };
        let a = window.render(&mut r, &placed, &upload, &options);
        let b = window.render(&mut r, &reference, &upload, &options);
        // The square fills the window: no pixel of the magenta background shows.
        assert!(
            a.pixels().all(|p| p.0[..3] != [255, 0, 255]),
            "{}",
            view.name()
        );
        let (max, _, _) = diff(&a, &b, 2);
        assert!(max <= 3, "{}: max {max}", view.name());
        if view == View::Bitangent {
            let b = decoded(*a.get_pixel(24, 24));
            let expected = Vec3::new(1.0, 1.0, 0.0).normalize();
            assert!((b - expected).length() < 0.05, "{b}");
        }
    }
}

#[test]
fn double_sided_back_faces_are_lit_with_the_reversed_frame() {
    // A double-sided glTF square seen from behind: lit like its front (the eye-light sees
    // the reversed normal), its normal view shows −N, and its tangent view −T.
    let mut r = renderer();
    let flat = scene_of(
        upright_square(UvConvention::TopLeft),
        SourceFormat::Gltf,
        Material {
            base_color_factor: Vec4::splat(0.8).with_w(1.0),
            double_sided: true,
            ..Default::default()
        },
    );
    let cam = |yaw: f32| move |b: Bounds| Camera::orbit(b, yaw.to_radians(), 0.0, 3.0);
    let shot = |r: &mut Renderer, yaw: f32, view: View| {
        let gpu = r
            .upload(
                &flat,
                &UploadOptions {
                    all_tangents: true,
                    ..Default::default()
                },
            )
            .unwrap();
        let options = RenderOptions {
            view,
            ..Default::default()
        };
        r.render_image(&gpu, &cam(yaw)(gpu.bounds), &options, 64, 64)
            .unwrap()
    };
    // From yaw 30 and from behind at yaw 150 the square is the same shape, mirrored.
    let front = shot(&mut r, 30.0, View::Lit);
    let back = shot(&mut r, 150.0, View::Lit);
    let mirrored = image::imageops::flip_horizontal(&back);
    assert!(covered(&front) > 0.2);
    let (max, mean, _) = diff(&front, &mirrored, 2);
    eprintln!("double-sided back vs front: max {max}, mean {mean:.3}");
    assert!(max <= 3, "max {max}");
    let centre = |img: &RgbaImage| decoded(*img.get_pixel(32, 32));
    assert!((centre(&shot(&mut r, 180.0, View::Normal)) + Vec3::Z).length() < 0.05);
    assert!((centre(&shot(&mut r, 180.0, View::Tangent)) + Vec3::X).length() < 0.05);
    common::assert_no_errors(&r);
}
