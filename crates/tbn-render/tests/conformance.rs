//! Khronos' renderer conformance models, judged from the picture by rules that come from
//! the models themselves (their READMEs, node positions and textures), never from a
//! golden made by tbn:
//!
//! - `TextureTransformTest`: each offset tile shows the quadrant of `UV.png` its offset
//!   selects; each arrow's tip lands on the green "Correct" marker of its tile, nearer to
//!   it than to the "Not supported" or "Error" markers (positions from the file's nodes);
//!   the clamp-to-edge sampler shows one arrow, not repeats.
//! - `TextureSettingsTest`: every "Test" tile looks like its "Sample pass" tile (the same
//!   colour class at the same place) and shows no red.
//! - `TextureCoordinateTest`: each quad's checkered corner sits at the image corner its
//!   name gives; the double-sided back plane, seen from behind, is lit.
//! - `NegativeScaleTest`: no red cross anywhere; each sphere and its mirrored twin are lit
//!   alike.
//!
//! Each rule is also shown to fail on a deliberately wrong input (a reversed rotation,
//! culling off, flipped v, a single-sided back plane), so none passes vacuously. The
//! tests skip with a notice when the shared assets are absent.

#![allow(clippy::unwrap_used)] // test helpers: a failure is the test failing

mod common;

use glam::{Vec2, Vec3};
use image::RgbaImage;
use tbn_core::Scene;
use tbn_render::{RenderOptions, Renderer, UploadOptions};

use common::{Class, Window, assets, class, count, mesh_name, only, renderer, world_rect};

fn load(model: &str) -> Option<Scene> {
    let dir = assets()?;
    let path = dir.join(model).join("glTF").join(format!("{model}.gltf"));
    Some(tbn_core::loaders::load(&path).unwrap_or_else(|e| panic!("{e}")))
}

fn instance_named<'a>(scene: &'a Scene, name: &str) -> &'a tbn_core::Instance {
    scene
        .instances
        .iter()
        .find(|i| mesh_name(scene, i) == name)
        .unwrap_or_else(|| panic!("no instance of mesh {name:?}"))
}

fn lit(window: &Window, r: &mut Renderer, scene: &Scene) -> RgbaImage {
    window.render(
        r,
        scene,
        &UploadOptions::default(),
        &RenderOptions::default(),
    )
}

// ---------------------------------------------------------------------------------------
// TextureTransformTest

/// The most common colour of each quadrant of `UV.png` (TL, TR, BL, BR in image terms):
/// the tile backgrounds (yellow, green, blue, cyan).
fn quadrant_colours(dir: &std::path::Path) -> [[u8; 3]; 4] {
    let img = image::open(dir.join("TextureTransformTest/glTF/UV.png"))
        .unwrap()
        .to_rgb8();
    let (w, h) = img.dimensions();
    [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(qx, qy)| {
        let mut counts = std::collections::HashMap::new();
        for y in qy * h / 2..(qy + 1) * h / 2 {
            for x in qx * w / 2..(qx + 1) * w / 2 {
                *counts.entry(img.get_pixel(x, y).0).or_insert(0usize) += 1;
            }
        }
        counts
            .into_iter()
            .max_by_key(|&(_, n)| n)
            .map(|(c, _)| c)
            .unwrap()
    })
}

/// Which of `colours` the pixels of `rect` are nearest to, by majority (white and grey
/// pixels, the check marks and borders, do not vote).
fn dominant(img: &RgbaImage, rect: (u32, u32, u32, u32), colours: &[[u8; 3]; 4]) -> usize {
    let mut votes = [0usize; 4];
    let (x0, y0, x1, y1) = rect;
    for y in y0..y1 {
        for x in x0..x1 {
            let p = img.get_pixel(x, y).0;
            let spread = p[..3].iter().max().unwrap() - p[..3].iter().min().unwrap();
            if spread < 60 {
                continue;
            }
            let d = |c: &[u8; 3]| -> i32 {
                (0..3)
                    .map(|k| (i32::from(p[k]) - i32::from(c[k])).pow(2))
                    .sum()
            };
            let best = (0..4).min_by_key(|&k| d(&colours[k])).unwrap();
            votes[best] += 1;
        }
    }
    (0..4).max_by_key(|&k| votes[k]).unwrap()
}

/// For an arrow tile: the marker (by mesh name) nearest the arrow's tip, and the tip's
/// distance from it in world units. The tip is the dark pixel farthest from where the
/// quad's UV origin lands: the transform turns and scales the texture about that origin,
/// and the arrow's tail lies near it.
fn arrow_tip_marker(r: &mut Renderer, scene: &Scene, tile: &str) -> (String, f32) {
    let quad = instance_named(scene, tile);
    let (min, max) = world_rect(scene, quad, |_| true);
    let centre = (min + max) * 0.5;
    let markers: Vec<(String, Vec3)> = scene
        .instances
        .iter()
        .filter(|i| mesh_name(scene, i).ends_with("Marker"))
        .map(|i| {
            (
                mesh_name(scene, i).to_owned(),
                i.transform.w_axis.truncate(),
            )
        })
        .filter(|(_, p)| (p.truncate() - centre).length() < 0.8)
        .collect();
    assert!(!markers.is_empty(), "{tile}: no markers");
    let window = Window::around(min - 0.15, max + 0.15, 200);
    let alone = only(scene, |s, i| mesh_name(s, i) == tile);
    let img = lit(&window, r, &alone);
    // The quad's vertex with UV (0, 0): glTF's UV origin, the image's top-left.
    let prim = &scene.meshes[quad.mesh].primitives[0].primitive;
    let origin = prim
        .uvs(0)
        .unwrap()
        .iter()
        .position(|uv| uv.length() < 1e-6)
        .map(|k| window.pixel(quad.transform.transform_point3(prim.positions[k])))
        .unwrap();
    let tip = img
        .enumerate_pixels()
        .filter(|(_, _, p)| class(p.0) == Class::Dark)
        .map(|(x, y, _)| Vec2::new(x as f32 + 0.5, y as f32 + 0.5))
        .max_by(|a, b| a.distance(origin).partial_cmp(&b.distance(origin)).unwrap())
        .unwrap_or_else(|| panic!("{tile}: no arrow drawn"));
    let (name, p) = markers
        .iter()
        .min_by(|a, b| {
            let da = window.pixel(a.1).distance(tip);
            let db = window.pixel(b.1).distance(tip);
            da.partial_cmp(&db).unwrap()
        })
        .unwrap();
    let per_unit = window.height as f32 / (window.max.y - window.min.y);
    (name.clone(), window.pixel(*p).distance(tip) / per_unit)
}

/// The markers are 0.1–0.15 wide; a tip that reaches its marker is this close to the
/// marker's centre.
const TIP_REACH: f32 = 0.2;

#[test]
fn texture_transform_test() {
    let Some(scene) = load("TextureTransformTest") else {
        return;
    };
    let dir = assets().unwrap();
    let mut r = renderer();
    let colours = quadrant_colours(&dir);
    let mut failures = Vec::new();
    // Offsets: (0.5, 0) shows the top-right quadrant, (0, 0.5) the bottom-left (v down),
    // both the bottom-right; the top-left (yellow) means the offset was not applied.
    for (tile, expected) in [("Offset U", 1), ("Offset V", 2), ("Offset UV", 3)] {
        let quad = instance_named(&scene, tile);
        let (min, max) = world_rect(&scene, quad, |_| true);
        let window = Window::around(min, max, 96);
        let img = lit(
            &window,
            &mut r,
            &only(&scene, |s, i| mesh_name(s, i) == tile),
        );
        let got = dominant(&img, window.pixels_of(min, max, 0.05), &colours);
        let pass = got == expected;
        eprintln!(
            "TextureTransformTest {tile}: {} (shows quadrant {got}, expected {expected})",
            if pass { "pass" } else { "FAIL" }
        );
        if !pass {
            failures.push(tile.to_owned());
        }
    }
    // Rotation, scale, all three: the arrow points at the green marker.
    for tile in ["Rotation", "Scale", "All"] {
        let (marker, distance) = arrow_tip_marker(&mut r, &scene, tile);
        let pass = marker == "Correct Marker" && distance < TIP_REACH;
        eprintln!(
            "TextureTransformTest {tile}: {} (tip nearest {marker}, {distance:.3} away)",
            if pass { "pass" } else { "FAIL" }
        );
        if !pass {
            failures.push(tile.to_owned());
        }
    }
    // The clamp-to-edge sampler: in the scale tile, uv · 1.5 > 1 beyond two thirds of the
    // quad, where clamping shows the texture's grey edge; repeating would show the
    // arrow's tail again there.
    let quad = instance_named(&scene, "Scale");
    let (min, max) = world_rect(&scene, quad, |_| true);
    let window = Window::around(min, max, 150);
    let img = lit(
        &window,
        &mut r,
        &only(&scene, |s, i| mesh_name(s, i) == "Scale"),
    );
    let dark_in = |lo: Vec2, hi: Vec2| count(&img, window.pixels_of(lo, hi, 0.0), Class::Dark);
    let size = max - min;
    // The right part (u > 0.7) and the bottom part (v > 0.7, the world's lower y).
    let right = dark_in(Vec2::new(min.x + 0.7 * size.x, min.y), max);
    let bottom = dark_in(min, Vec2::new(max.x, min.y + 0.3 * size.y));
    let pass = right == 0 && bottom == 0;
    eprintln!(
        "TextureTransformTest clamp-to-edge: {} ({right} + {bottom} dark pixels where the \
         texture is clamped)",
        if pass { "pass" } else { "FAIL" }
    );
    if !pass {
        failures.push("clamp".into());
    }
    assert!(failures.is_empty(), "failed tiles: {failures:?}");
}

#[test]
fn texture_transform_rule_catches_a_reversed_rotation() {
    // The GLSL listing's direction is the negated angle: its arrow lands on the red
    // "Error" marker, and the rule says so; the combined tile's arrow misses its marker.
    let Some(mut scene) = load("TextureTransformTest") else {
        return;
    };
    for m in &mut scene.materials {
        if let Some(t) = m
            .base_color_texture
            .as_mut()
            .and_then(|t| t.transform.as_mut())
        {
            t.rotation = -t.rotation;
        }
    }
    let mut r = renderer();
    let (marker, _) = arrow_tip_marker(&mut r, &scene, "Rotation");
    assert_eq!(marker, "Error Marker");
    let (_, distance) = arrow_tip_marker(&mut r, &scene, "All");
    assert!(distance > TIP_REACH, "{distance}");
}

// ---------------------------------------------------------------------------------------
// TextureSettingsTest

/// Green pixels of a tile: their share of it, and their centroid in tile units (0..1).
fn green_blob(img: &RgbaImage, rect: (u32, u32, u32, u32)) -> (f32, Vec2) {
    let (x0, y0, x1, y1) = rect;
    let mut sum = Vec2::ZERO;
    let mut n = 0usize;
    for y in y0..y1 {
        for x in x0..x1 {
            if class(img.get_pixel(x, y).0) == Class::Green {
                sum += Vec2::new((x - x0) as f32 + 0.5, (y - y0) as f32 + 0.5);
                n += 1;
            }
        }
    }
    let size = Vec2::new((x1 - x0) as f32, (y1 - y0) as f32);
    let area = size.x * size.y;
    (n as f32 / area.max(1.0), sum / (n.max(1) as f32) / size)
}

/// One row of TextureSettingsTest, judged: the test tile shows no red, and its green mark
/// matches the sample tile's in size (within 20 %) and place (within 8 % of the tile).
/// Returns (red pixels in the test tile, green share test / sample, centroid offset).
fn settings_row(
    r: &mut Renderer,
    scene: &Scene,
    mesh: &str,
    options: &RenderOptions,
) -> (usize, f32, f32) {
    let row = instance_named(scene, mesh);
    // Test tiles lie at x < 1.5, the sample-pass tiles at x > 1.5.
    let (tmin, tmax) = world_rect(scene, row, |p| p.x < 1.5);
    let (smin, smax) = world_rect(scene, row, |p| p.x > 1.5);
    let window = Window::around(tmin.min(smin), tmax.max(smax), 80);
    let img = window.render(
        r,
        &only(scene, |s, i| mesh_name(s, i) == mesh),
        &UploadOptions::default(),
        options,
    );
    let test = window.pixels_of(tmin, tmax, 0.04);
    let sample = window.pixels_of(smin, smax, 0.04);
    let (ta, tc) = green_blob(&img, test);
    let (sa, sc) = green_blob(&img, sample);
    (
        count(&img, test, Class::Red),
        ta / sa.max(1e-6),
        tc.distance(sc),
    )
}

fn row_passes((red, share, offset): (usize, f32, f32)) -> bool {
    red == 0 && (0.8..1.25).contains(&share) && offset < 0.08
}

const SETTINGS_ROWS: [(&str, &str); 8] = [
    ("single-sided", "SingleSidedMesh"),
    ("double-sided", "DoubleSidedMesh"),
    ("texture clamp s", "TextureClampMeshS"),
    ("texture clamp t", "TextureClampMeshT"),
    ("texture repeat s", "TextureRepeatMeshS"),
    ("texture repeat t", "TextureRepeatMeshT"),
    ("texture mirror s", "TextureMirrorMeshS"),
    ("texture mirror t", "TextureMirrorMeshT"),
];

#[test]
fn texture_settings_test() {
    let Some(scene) = load("TextureSettingsTest") else {
        return;
    };
    let mut r = renderer();
    let mut failures = Vec::new();
    for (label, mesh) in SETTINGS_ROWS {
        let judged = settings_row(&mut r, &scene, mesh, &RenderOptions::default());
        let (red, share, offset) = judged;
        let pass = row_passes(judged);
        eprintln!(
            "TextureSettingsTest {label}: {} ({red} red pixels; green mark {:.0} % of the \
             sample's, {:.1} % of a tile away)",
            if pass { "pass" } else { "FAIL" },
            100.0 * share,
            100.0 * offset
        );
        if !pass {
            failures.push(label);
        }
    }
    // The five distinct glTF samplers each get one GPU sampler, and the untextured
    // background the default one: six, however many textures share them.
    let mut r = renderer();
    let _ = r.upload(&scene, &UploadOptions::default()).unwrap();
    assert_eq!(r.sampler_count(), 6);
    assert!(failures.is_empty(), "failed rows: {failures:?}");
}

#[test]
fn texture_settings_rules_catch_drawn_back_faces_and_a_wrong_wrap() {
    let Some(mut scene) = load("TextureSettingsTest") else {
        return;
    };
    let mut r = renderer();
    // The single-sided row's front polygon faces away and must be culled.
    let both = RenderOptions {
        cull_back_faces: false,
        ..Default::default()
    };
    // Drawn, that polygon faces away from the eye-light: a dark square where the sample
    // shows a check mark.
    let judged = settings_row(&mut r, &scene, "SingleSidedMesh", &both);
    eprintln!("single-sided, back faces drawn: {judged:?}");
    assert!(!row_passes(judged), "{judged:?}");
    // Repeating where the file mirrors shows a red cross too.
    for m in &mut scene.materials {
        if let Some(t) = m.base_color_texture.as_mut() {
            t.sampler.wrap_s = tbn_core::WrapMode::Repeat;
            t.sampler.wrap_t = tbn_core::WrapMode::Repeat;
        }
    }
    let judged = settings_row(&mut r, &scene, "TextureMirrorMeshS", &Default::default());
    eprintln!("mirror s, repeated: {judged:?}");
    assert!(!row_passes(judged) && judged.0 > 50, "{judged:?}");
}

// ---------------------------------------------------------------------------------------
// TextureCoordinateTest

/// For each of the four quads, how far its picture follows glTF's UV rule (u right, v down
/// from the image's top-left) rather than the flipped one (v up): at the pixels where the
/// template texture, sampled by the two rules, differs in darkness, the share that the
/// render agrees with the top-left rule. And the back plane's mean brightness where no
/// quad covers it.
fn coordinate_checks(r: &mut Renderer, scene: &Scene) -> (Vec<(String, f64)>, f64) {
    let dir = assets().unwrap();
    let template =
        image::open(dir.join("TextureCoordinateTest/glTF/TextureCoordinateTemplate.png"))
            .unwrap()
            .to_rgb8();
    let (tw, th) = template.dimensions();
    // The template's brightness (0..1) at a UV, bilinear as the sampler filters it; dark
    // or light where it is clearly one, `None` on the blended edges between.
    let dark_at = |uv: Vec2| -> Option<bool> {
        let p = uv * Vec2::new(tw as f32, th as f32) - 0.5;
        let (x, y) = (p.x.floor(), p.y.floor());
        let (fx, fy) = (p.x - x, p.y - y);
        let at = |dx: f32, dy: f32| {
            let tx = ((x + dx).max(0.0) as u32).min(tw - 1);
            let ty = ((y + dy).max(0.0) as u32).min(th - 1);
            let c = template.get_pixel(tx, ty).0;
            c.iter().map(|&v| f32::from(v)).sum::<f32>() / 765.0
        };
        let v = at(0.0, 0.0) * (1.0 - fx) * (1.0 - fy)
            + at(1.0, 0.0) * fx * (1.0 - fy)
            + at(0.0, 1.0) * (1.0 - fx) * fy
            + at(1.0, 1.0) * fx * fy;
        if v < 0.25 {
            Some(true)
        } else if v > 0.75 {
            Some(false)
        } else {
            None
        }
    };
    let (mut min, mut max) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
    for i in &scene.instances {
        let (a, b) = world_rect(scene, i, |_| true);
        min = min.min(a);
        max = max.max(b);
    }
    // Large enough that the template is magnified, not blurred by its mips: each quad
    // covers about 0.4 × 512 texels.
    let window = Window::around(min, max, 1100);
    let img = lit(&window, r, scene);
    let mut results = Vec::new();
    for mesh in [
        "TopLeftMesh",
        "TopRightMesh",
        "BottomLeftMesh",
        "BottomRightMesh",
    ] {
        let quad = instance_named(scene, mesh);
        let prim = &scene.meshes[quad.mesh].primitives[0].primitive;
        let uvs = prim.uvs(0).unwrap();
        // The axis-aligned quad's corners: the UV the file stores at its top-left (min x,
        // max y) and at its bottom-right; in between, UVs are linear in x and y.
        let world: Vec<Vec2> = prim
            .positions
            .iter()
            .map(|&p| quad.transform.transform_point3(p).truncate())
            .collect();
        let corner = |score: &dyn Fn(Vec2) -> f32| {
            (0..world.len())
                .max_by(|&a, &b| score(world[a]).partial_cmp(&score(world[b])).unwrap())
                .unwrap()
        };
        let tl = corner(&|p| p.y - p.x);
        let br = corner(&|p| p.x - p.y);
        let (p0, p1, uv0, uv1) = (world[tl], world[br], uvs[tl], uvs[br]);
        let (x0, y0, x1, y1) = window.pixels_of(p1.min(p0), p1.max(p0), 0.03);
        // The render, judged against the quad's own brightest (its base colour, lit):
        // dark below a quarter of it, light above three quarters.
        let luma = |x: u32, y: u32| -> f32 {
            img.get_pixel(x, y).0[..3]
                .iter()
                .map(|&c| f32::from(c))
                .sum()
        };
        let top = (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .map(|(x, y)| luma(x, y))
            .fold(0.0f32, f32::max);
        let (mut top_left, mut flipped) = (0usize, 0usize);
        for y in y0..y1 {
            for x in x0..x1 {
                let f = (window.world(x, y) - p0) / (p1 - p0);
                let uv = uv0 + f * (uv1 - uv0);
                let expected = (dark_at(uv), dark_at(Vec2::new(uv.x, 1.0 - uv.y)));
                let (Some(a), Some(b)) = expected else {
                    continue;
                };
                let l = luma(x, y);
                let dark = if l < 0.25 * top {
                    true
                } else if l > 0.75 * top {
                    false
                } else {
                    continue;
                };
                if a != b {
                    top_left += usize::from(dark == a);
                    flipped += usize::from(dark == b);
                }
            }
        }
        results.push((
            mesh.to_owned(),
            top_left as f64 / (top_left + flipped).max(1) as f64,
        ));
    }
    // The back plane shows in the gap between the quads (|x|, |y| < 0.2).
    let (x0, y0, x1, y1) = window.pixels_of(Vec2::splat(-0.15), Vec2::splat(0.15), 0.0);
    let mut sum = 0u64;
    for y in y0..y1 {
        for x in x0..x1 {
            sum += img.get_pixel(x, y).0[..3]
                .iter()
                .map(|&c| u64::from(c))
                .sum::<u64>();
        }
    }
    let mean = sum as f64 / (3 * (x1 - x0) * (y1 - y0)).max(1) as f64;
    (results, mean)
}

/// The back plane's base colour, 0.16 (linear), lit head-on is about 110 in sRGB; lit from
/// the wrong side it is black, and culled it shows the background (about 40).
const BACK_PLANE_LIT: f64 = 80.0;

/// The share of telling pixels that must follow the top-left rule.
const COORDINATE_AGREEMENT: f64 = 0.9;

#[test]
fn texture_coordinate_test() {
    let Some(scene) = load("TextureCoordinateTest") else {
        return;
    };
    let mut r = renderer();
    let (quads, back) = coordinate_checks(&mut r, &scene);
    for (mesh, agree) in &quads {
        let verdict = if *agree > COORDINATE_AGREEMENT {
            "pass"
        } else {
            "FAIL"
        };
        eprintln!(
            "TextureCoordinateTest {mesh}: {verdict} ({:.1} % of the telling pixels follow \
             the top-left origin)",
            100.0 * agree
        );
    }
    eprintln!(
        "TextureCoordinateTest back plane: {} (mean {back:.0})",
        if back > BACK_PLANE_LIT {
            "pass"
        } else {
            "FAIL"
        }
    );
    assert!(
        quads.iter().all(|(_, a)| *a > COORDINATE_AGREEMENT),
        "{quads:?}"
    );
    assert!(
        back > BACK_PLANE_LIT,
        "the double-sided back plane is dark: {back}"
    );
}

#[test]
fn texture_coordinate_rules_catch_flipped_v_and_unlit_back_faces() {
    let Some(scene) = load("TextureCoordinateTest") else {
        return;
    };
    let mut r = renderer();
    let mut flipped = scene.clone();
    for m in &mut flipped.meshes {
        for p in &mut m.primitives {
            p.primitive.uv_convention = tbn_core::UvConvention::BottomLeft;
        }
    }
    let (quads, _) = coordinate_checks(&mut r, &flipped);
    assert!(
        quads.iter().all(|(_, a)| *a < 1.0 - COORDINATE_AGREEMENT),
        "{quads:?}"
    );
    // A single-sided back plane seen from behind is culled: the background (about 40)
    // shows through, darker than the lit plane.
    let mut single = scene;
    single.materials[0].double_sided = false;
    let (_, back) = coordinate_checks(&mut r, &single);
    assert!(back < BACK_PLANE_LIT, "{back}");
}

// ---------------------------------------------------------------------------------------
// NegativeScaleTest

#[test]
fn negative_scale_test() {
    let Some(scene) = load("NegativeScaleTest") else {
        return;
    };
    let mut r = renderer();
    let (mut min, mut max) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
    for i in &scene.instances {
        let (a, b) = world_rect(&scene, i, |_| true);
        min = min.min(a);
        max = max.max(b);
    }
    let window = Window::around(min, max, 300);
    let img = lit(&window, &mut r, &scene);
    let all = (0, 0, window.width, window.height);
    let red = count(&img, all, Class::Red);
    let green = count(&img, all, Class::Green);
    eprintln!(
        "NegativeScaleTest checks: {} ({red} red, {green} green pixels)",
        if red == 0 { "pass" } else { "FAIL" }
    );
    assert_eq!(red, 0, "a red cross shows");
    assert!(green > 500, "the check marks are missing: {green}");
    // Each sphere mesh is placed twice, once mirrored: both must be lit alike.
    let mut spheres: Vec<usize> = scene
        .instances
        .iter()
        .filter(|i| mesh_name(&scene, i) == "Icosphere")
        .map(|i| i.mesh)
        .collect();
    spheres.dedup();
    spheres.sort_unstable();
    spheres.dedup();
    assert_eq!(spheres.len(), 3);
    for mesh in spheres {
        let pair: Vec<&tbn_core::Instance> =
            scene.instances.iter().filter(|i| i.mesh == mesh).collect();
        assert_eq!(pair.len(), 2);
        let shots: Vec<RgbaImage> = pair
            .iter()
            .map(|inst| {
                let (a, b) = world_rect(&scene, inst, |_| true);
                let w = Window::around(a - 0.05, b + 0.05, 64);
                let alone = only(&scene, |_, i| i == *inst);
                lit(&w, &mut r, &alone)
            })
            .collect();
        let (max, mean, _) = common::diff(&shots[0], &shots[1], 8);
        let dets: Vec<f32> = pair.iter().map(|i| i.transform.determinant()).collect();
        let pass = mean < 3.0;
        eprintln!(
            "NegativeScaleTest sphere {} (determinants {dets:?}): {} (mean difference {mean:.2}, max {max})",
            scene.materials[scene.meshes[mesh].primitives[0].primitive.material.unwrap()]
                .name
                .as_deref()
                .unwrap_or_default(),
            if pass { "pass" } else { "FAIL" }
        );
        assert!(pass, "mirrored sphere lit differently: mean {mean}");
    }
}
