//! T/B/N lines under node scale: a line's length is a fraction of the scene's world radius,
//! so the same world geometry must get the same lines on screen however its nodes scale it
//! (ToyCar's nodes scale by 10⁻⁴: the lines once came out 10⁴ times too short to see).

#![allow(clippy::unwrap_used)] // a failure is the test failing

mod common;

use common::{Class, Window, class};
use glam::{Vec2, Vec3};
use image::RgbaImage;
use tbn_render::{LineOptions, RenderOptions, UploadOptions, View};
use tbn_test_assets::gltf::Builder;
use tbn_test_assets::lenient::{QUAD, QUAD_INDICES};

/// [`QUAD`] (the unit square in z = 0; T = +X, B = +Y, N = +Z) as a glTF file whose
/// positions are multiplied by `stretch` and whose node scales them by 1 / `stretch`: the
/// same world geometry for every `stretch`.
fn stretched_quad(stretch: Vec3) -> String {
    let mut b = Builder::default();
    let p = b.vec3(&QUAD.map(|q| (Vec3::from(q) * stretch).to_array()));
    let n = b.vec3(&[[0.0, 0.0, 1.0]; 4]);
    // glTF's v runs down the image.
    let uv = b.vec2(&QUAD.map(|q| [q[0], 1.0 - q[1]]));
    let i = b.indices(&QUAD_INDICES.map(|i| i as u16));
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{p},"NORMAL":{n},"TEXCOORD_0":{uv}}},"indices":{i}}}"#
    ));
    let s = stretch.recip();
    let node = format!(
        r#""nodes": [{{"mesh": 0, "scale": [{}, {}, {}]}}]"#,
        s.x, s.y, s.z
    );
    let placed = json.replacen(r#""nodes": [{"mesh": 0}]"#, &node, 1);
    assert_ne!(placed, json, "the builder's node was not found");
    placed
}

/// Pixels of class `c`.
fn count(img: &RgbaImage, c: Class) -> usize {
    img.pixels().filter(|p| class(p.0) == c).count()
}

#[test]
fn lines_keep_their_world_length_under_node_scale() {
    let mut r = common::renderer();
    // 128 pixels per world unit around the unit square.
    let window = Window::around(Vec2::splat(-0.25), Vec2::splat(1.25), 192);
    let px_per_unit = window.height as f32 / (window.max.y - window.min.y);
    let lines = LineOptions {
        length: 0.2,
        normal: false,
        ..Default::default()
    };
    let options = RenderOptions {
        view: View::Lit,
        lines: Some(lines),
        ..Default::default()
    };
    let upload = UploadOptions {
        all_tangents: true,
        ..Default::default()
    };
    let dir = tbn_test_assets::Scratch::new("render-lines");
    // No scale, ToyCar's, and a non-uniform one (which shortened only B before).
    for stretch in [Vec3::ONE, Vec3::splat(1e4), Vec3::new(1.0, 1e4, 1.0)] {
        let path = dir.join("quad.gltf");
        std::fs::write(&path, stretched_quad(stretch)).unwrap();
        let scene = tbn_core::loaders::load(&path).unwrap();
        let world = tbn_render::prepare(&scene, &upload).unwrap().bounds;
        let img = window.render(&mut r, &scene, &upload, &options);
        // World length: a fraction of the world radius (√2 / 2 for the unit square).
        let length = lines.length * world.radius();
        assert!((length - 0.2 * 0.5f32.sqrt()).abs() < 1e-6, "{world:?}");
        // One T (red) and one B (green) line per corner, axis-aligned. A rasterised line
        // covers its length in pixels to within one, and its first pixel may be shared
        // with the other line of its corner: within 2 pixels per line.
        let expected = 4.0 * length * px_per_unit;
        for (what, c) in [("T", Class::Red), ("B", Class::Green)] {
            let n = count(&img, c) as f32;
            eprintln!("stretch {stretch}: {what} {n} pixels, {expected:.1} expected");
            assert!(
                (n - expected).abs() <= 8.0,
                "stretch {stretch}: {what} lines cover {n} pixels, not {expected:.1}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// ToyCar's nodes scale by 10⁻⁴ (its meshes are in ten-thousandths): on every primitive,
/// each line is as long in the world as the options ask, to the tolerance of the unit
/// test in `src/lines.rs`: 16ε of the length for the arithmetic, and ε of each end's
/// size stretched by the node's matrix (at most its Frobenius norm) for storing the ends
/// as f32, which dominates here.
#[test]
fn toycar_lines_have_the_asked_world_length() {
    let Some(dir) = common::assets() else { return };
    let scene = tbn_core::loaders::load(&dir.join("ToyCar/glTF/ToyCar.gltf")).unwrap();
    let prepared = tbn_render::prepare(&scene, &UploadOptions::default()).unwrap();
    let options = LineOptions::default();
    let length = options.length * prepared.bounds.radius();
    let (mut lines, mut object_sum) = (0usize, 0f64);
    for placed in &prepared.placed {
        let p = &placed.primitive(&scene).unwrap().primitive;
        let frames: Vec<_> = (0..p.positions.len())
            .map(|i| {
                let t = p.tangents.as_ref().map_or_else(
                    || tbn_core::tangents::basis::frame_from_normal(p.normals[i]),
                    |t| t[i],
                );
                (p.positions[i], p.normals[i], t)
            })
            .collect();
        let v = tbn_render::line_vertices(&frames, &options, length, placed.transform);
        let m = glam::Mat3::from_mat4(placed.transform).as_dmat3();
        let frobenius =
            (m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared())
                .sqrt();
        for l in v.chunks(2) {
            let [s, e] =
                [l[0], l[1]].map(|x| glam::DVec3::new(x[0].into(), x[1].into(), x[2].into()));
            let world = (m * (e - s)).length();
            let eps = f64::from(f32::EPSILON);
            let tol = 16.0 * eps * f64::from(length) + eps * frobenius * (s.length() + e.length());
            assert!(
                (world - f64::from(length)).abs() <= tol,
                "{world} instead of {length} (tolerance {tol:e})"
            );
            object_sum += (e - s).length();
            lines += 1;
        }
    }
    assert!(lines > 1000, "{lines} lines");
    eprintln!(
        "ToyCar: {lines} lines, {length:e} world units each; {:e} in object space on average",
        object_sum / lines as f64
    );
}
