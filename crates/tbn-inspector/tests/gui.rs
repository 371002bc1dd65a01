//! egui_kittest tests of the inspector: snapshots of its main states and behaviour driven by
//! role and label.
//!
//! Rendering uses wgpu on the adapter egui_kittest prefers (CPU ones first, so lavapipe:
//! llvmpipe (LLVM 15.0.6), Mesa 22.3.6, Vulkan, where `cargo xtask test` pins it). The
//! goldens in `tests/gui_snapshots` were made there; they are compared with kittest's
//! default tolerance (a per-pixel colour threshold of 0.6 and no failing pixel), which
//! lavapipe meets exactly run to run. `UPDATE_SNAPSHOTS=1` rewrites them. Without a GPU
//! adapter the tests print a notice and pass (CI installs lavapipe).

mod common;

use std::path::PathBuf;

use common::{harness, settle, snapshot_options};
use eframe::egui;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use tbn_inspector::gui::{Inspector, Loaded, Settings};

fn snap(name: &str, settings: Settings, prepare: impl FnOnce(&mut Harness<'_, Inspector>)) {
    let Some(mut h) = harness(Loaded::builtin(), settings, 1100.0, 600.0) else {
        return;
    };
    settle(&mut h);
    prepare(&mut h);
    settle(&mut h);
    assert_eq!(h.state().error(), None);
    h.snapshot_options(name, &snapshot_options());
}

#[test]
fn snapshot_built_in_scene_lit() {
    snap("builtin_lit", Settings::default(), |_| {});
}

#[test]
fn snapshot_split_view() {
    let settings = Settings {
        view: tbn_render::View::Compare,
        split: 0.4,
        ..Default::default()
    };
    snap("split_view", settings, |_| {});
}

#[test]
fn snapshot_tbn_lines() {
    let settings = Settings {
        lines_on: true,
        line_every: 3,
        line_length: 0.08,
        ..Default::default()
    };
    snap("tbn_lines", settings, |_| {});
}

#[test]
fn snapshot_texture_panel_zoomed_to_texels_with_uv_overlay() {
    // Zoomed so a texel of the 256² map is 226 / 256 × 24 ≈ 21 points (zoom 1 fits the
    // 240-point panel's 226-point viewport): arrows per texel, the UV grid over them.
    let settings = Settings {
        texture_panel: true,
        texture_zoom: 24.0,
        ..Default::default()
    };
    snap("texture_panel_texels", settings, |_| {});
}

#[test]
fn snapshot_comparison_heatmap() {
    let settings = Settings {
        view: tbn_render::View::MethodDiff,
        cmp_a: Some(tbn_core::TangentMethod::Basis),
        cmp_b: tbn_core::TangentMethod::MikkTSpace,
        ..Default::default()
    };
    snap("comparison_heatmap", settings, |_| {});
}

#[test]
fn choosing_a_view_and_toggling_lines_by_label() {
    let Some(mut h) = harness(Loaded::builtin(), Settings::default(), 1000.0, 800.0) else {
        return;
    };
    settle(&mut h);
    h.get_by_role_and_label(egui::Role::ComboBox, "View")
        .click();
    h.run();
    h.get_by_label("tangent").click();
    settle(&mut h);
    assert_eq!(h.state().settings().view, tbn_render::View::Tangent);
    assert!(!h.state().settings().lines_on);
    h.get_by_label("T/B/N lines").click();
    settle(&mut h);
    assert!(h.state().settings().lines_on);
    // The conventions apply live.
    h.get_by_label("Conventions").click();
    h.run();
    h.get_by_label("DirectX normal map (flip green)").click();
    h.get_by_label("Two-channel map (rebuild z)").click();
    settle(&mut h);
    assert!(h.state().settings().flip_green && h.state().settings().two_channel);
    h.get_by_label_contains("Other UV origin").click();
    settle(&mut h);
    assert!(h.state().settings().flip_v);
    assert_eq!(h.state().error(), None);
}

/// Clicks at `at` (a press and a release there, as a user's click).
fn click_at(h: &mut Harness<'_, Inspector>, at: egui::Pos2) {
    h.hover_at(at);
    h.drag_at(at);
    h.step();
    h.drop_at(at);
    settle(h);
}

#[test]
fn picking_a_vertex_shows_its_details_over_the_view() {
    let Some(mut h) = harness(Loaded::builtin(), Settings::default(), 1000.0, 800.0) else {
        return;
    };
    settle(&mut h);
    assert!(h.query_by_label("Picked vertex").is_none());
    // The middle of the view: the default camera looks at the torus's ring there.
    let view = h.get_by_label("3D view").rect();
    let at = view.center() + egui::vec2(view.width() * 0.18, 0.0);
    click_at(&mut h, at);
    let lines = h.state().picked_lines();
    assert!(!lines.is_empty(), "nothing picked at {at:?} in {view:?}");
    assert!(lines[0].starts_with("mesh "), "{lines:?}");
    assert!(h.query_by_label("Picked vertex").is_some(), "no window");
    for prefix in [
        "position",
        "normal",
        "uv0",
        "MikkTSpace T",
        "MikkTSpace B",
        "UV island",
    ] {
        assert!(
            lines.iter().any(|l| l.starts_with(prefix)),
            "no {prefix} in {lines:?}"
        );
    }
    // Every line is shown where it is seen: inside the window's visible area, over the
    // 3D view (in the left panel they sat below its fold, at y > 800).
    let screen = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1000.0, 800.0));
    let view = h.get_by_label("3D view").rect();
    for line in &lines {
        let shown = h.get_by_label(line).rect();
        assert!(
            screen.contains_rect(shown) && view.contains_rect(shown),
            "{line:?} is at {shown:?}, the view is {view:?}"
        );
    }
    // Closing the window drops the pick (and its outline).
    h.get_by_label("Close window").click();
    settle(&mut h);
    assert!(h.state().picked_lines().is_empty());
    assert!(h.query_by_label("Picked vertex").is_none());
}

#[test]
fn opening_a_missing_file_reports_it_and_keeps_the_scene() {
    let Some(mut h) = harness(Loaded::builtin(), Settings::default(), 1000.0, 800.0) else {
        return;
    };
    settle(&mut h);
    let ctx = h.ctx.clone();
    h.state_mut()
        .open(std::path::Path::new("/nonexistent/missing.gltf"), &ctx);
    settle(&mut h);
    let e = h.state().error().expect("an error").to_owned();
    assert!(e.contains("missing.gltf"), "{e}");
    assert_eq!(h.state().title(), "built-in brick scene");
    assert!(h.query_by_label_contains("cannot open").is_some());
}

#[test]
fn shared_assets_open_in_the_background_and_remember_the_file() {
    let Some(dir) = tbn_test_assets::dir_or_skip() else {
        return;
    };
    let file = dir.join("NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb");
    if !file.exists() {
        eprintln!("{} not found: skipping (set TBN_ASSETS)", file.display());
        return;
    }
    let Some(mut h) = harness(Loaded::builtin(), Settings::default(), 1000.0, 800.0) else {
        return;
    };
    settle(&mut h);
    let ctx = h.ctx.clone();
    h.state_mut().open(&file, &ctx);
    settle(&mut h);
    assert_eq!(h.state().error(), None);
    assert!(h.state().title().ends_with("NormalTangentMirrorTest.glb"));
    assert_eq!(h.state().settings().recent.first(), Some(&file));
    // The stored tangents agree with MikkTSpace on every corner's w...
    assert!(
        h.query_by_label_contains("15720 corners: w differs on 0;")
            .is_some()
    );
    // ...until the UVs are read with the other origin: then every w differs, which is
    // what a tool with the opposite convention makes of this file.
    h.state_mut().settings_mut().flip_v = true;
    settle(&mut h);
    assert_eq!(h.state().error(), None);
    assert!(
        h.query_by_label_contains("15720 corners: w differs on 15720;")
            .is_some()
    );
}

/// Every shared asset opens in the inspector with the texture panel and the T/B/N lines on,
/// without an error; ToyCar's normal map gets the mixed-convention hint.
#[test]
fn every_shared_asset_opens_with_its_texture_panel() {
    let Some(dir) = tbn_test_assets::dir_or_skip() else {
        return;
    };
    let settings = Settings {
        texture_panel: true,
        lines_on: true,
        ..Default::default()
    };
    let Some(mut h) = harness(Loaded::builtin(), settings, 1280.0, 800.0) else {
        return;
    };
    settle(&mut h);
    for file in tbn_test_assets::FILES {
        let path = dir.join(file);
        let t0 = std::time::Instant::now();
        let ctx = h.ctx.clone();
        h.state_mut().open(&path, &ctx);
        settle(&mut h);
        eprintln!("{file}: ready in {:.2} s", t0.elapsed().as_secs_f64());
        assert_eq!(h.state().error(), None, "{file}");
        assert_eq!(h.state().title(), path.display().to_string());
        if file.starts_with("ToyCar") {
            assert!(h.query_by_label_contains("Mixed conventions").is_some());
        }
        if file.starts_with("NormalTangentTest") {
            assert!(h.query_by_label_contains("Reads green-up").is_some());
        }
    }
}

/// A file dropped on the window, as the windowing backend reports it.
#[derive(Debug)]
struct Dropped(PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn a_dropped_png_becomes_the_normal_map_and_a_dropped_model_opens() {
    let Some(mut h) = harness(
        Loaded::builtin(),
        Settings {
            texture_panel: true,
            ..Default::default()
        },
        1280.0,
        800.0,
    ) else {
        return;
    };
    settle(&mut h);
    assert!(h.query_by_label_contains("Reads green-up").is_some());
    // A flat map: no slope, so no convention can be read from it.
    let dir = tbn_test_assets::Scratch::new("gui-drop");
    let png = dir.join("flat.png");
    image::RgbaImage::from_pixel(8, 8, image::Rgba([128, 128, 255, 255]))
        .save(&png)
        .expect("writes");
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(Dropped(png.clone())));
    settle(&mut h);
    assert_eq!(h.state().error(), None);
    assert!(
        h.query_by_label_contains("Green convention unclear")
            .is_some(),
        "the dropped flat map is shown"
    );
    // A model dropped next opens in the background.
    if let Some(assets) = tbn_test_assets::dir_or_skip() {
        let cube = assets.join("LearnWgpuCube/cube.obj");
        h.input_mut()
            .dropped_files
            .push(std::sync::Arc::new(Dropped(cube.clone())));
        settle(&mut h);
        assert_eq!(h.state().error(), None);
        assert_eq!(h.state().title(), cube.display().to_string());
    }
    // A file that is not a model: the error names it, the scene stays.
    let before = h.state().title().to_owned();
    let text = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/README.md");
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(Dropped(text)));
    settle(&mut h);
    let e = h.state().error().expect("an error").to_owned();
    assert!(e.contains("README.md"), "{e}");
    assert_eq!(h.state().title(), before);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn zooming_the_texture_keeps_the_texel_under_the_pointer() {
    let settings = Settings {
        texture_panel: true,
        texture_zoom: 2.0,
        ..Default::default()
    };
    let Some(mut h) = harness(Loaded::builtin(), settings, 1280.0, 800.0) else {
        return;
    };
    settle(&mut h);
    let image = h.get_by_label("texture").rect();
    let at = image.min + egui::vec2(137.0, 91.0);
    h.hover_at(at);
    h.run();
    let texel = |h: &Harness<'_, Inspector>| {
        h.query_by_label_contains("texel (")
            .and_then(|n| n.value().or_else(|| n.accesskit_node().label()))
            .map(|t| t.lines().next().unwrap_or_default().to_owned())
    };
    let before = texel(&h).expect("a texel is hovered");
    // Ctrl + wheel, as egui reports it: ×4.
    h.event(egui::Event::Zoom(4.0));
    h.run();
    h.hover_at(at);
    h.run();
    assert_eq!(h.state().settings().texture_zoom, 8.0);
    assert_eq!(
        texel(&h).as_deref(),
        Some(before.as_str()),
        "the texel under the pointer moved"
    );
}

#[test]
fn without_a_desktop_portal_the_open_button_points_to_the_path_field() {
    // Where a session bus exists a real dialog may open and wait for a person.
    if std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some() {
        eprintln!("skipping: a session bus is present, the dialog could open for real");
        return;
    }
    let Some(mut h) = harness(Loaded::builtin(), Settings::default(), 1280.0, 800.0) else {
        return;
    };
    settle(&mut h);
    h.get_by_label("Open…").click();
    settle(&mut h);
    let e = h.state().error().expect("a notice").to_owned();
    assert!(e.contains("Path field"), "{e}");
    assert_eq!(h.state().title(), "built-in brick scene");
}

/// A one-triangle glTF in `dir` whose normal map, `missing.png`, is not there.
fn gltf_with_a_missing_image(dir: &std::path::Path) -> PathBuf {
    let floats: [f32; 24] = [
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, // positions
        0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, // normals
        0.0, 1.0, 1.0, 1.0, 0.0, 0.0, // uvs
    ];
    let bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
    std::fs::write(dir.join("tri.bin"), &bytes).expect("writes");
    let json = r#"{
      "asset": {"version": "2.0"},
      "buffers": [{"uri": "tri.bin", "byteLength": 96}],
      "bufferViews": [
        {"buffer": 0, "byteOffset": 0, "byteLength": 36},
        {"buffer": 0, "byteOffset": 36, "byteLength": 36},
        {"buffer": 0, "byteOffset": 72, "byteLength": 24}
      ],
      "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
        {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
        {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"}
      ],
      "images": [{"uri": "missing.png"}],
      "textures": [{"source": 0}],
      "materials": [{"normalTexture": {"index": 0}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "material": 0}]}],
      "nodes": [{"mesh": 0}],
      "scenes": [{"nodes": [0]}],
      "scene": 0
    }"#;
    let path = dir.join("tri.gltf");
    std::fs::write(&path, json).expect("writes");
    path
}

#[test]
fn a_scene_that_cannot_be_drawn_says_why_instead_of_waiting() {
    let Some(mut h) = harness(Loaded::builtin(), Settings::default(), 1280.0, 800.0) else {
        return;
    };
    settle(&mut h);
    let dir = tbn_test_assets::Scratch::new("gui-missing");
    let file = gltf_with_a_missing_image(&dir);
    let ctx = h.ctx.clone();
    h.state_mut().open(&file, &ctx);
    // Loading reads no pixels, so it succeeds; preparing the upload decodes the map.
    settle(&mut h);
    assert_eq!(h.state().title(), file.display().to_string());
    let e = h.state().error().expect("an error").to_owned();
    assert!(e.contains("missing.png"), "{e}");
    assert!(
        h.query_by_label_contains("could not be prepared for drawing")
            .is_some()
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Each class of file the loader refuses (`tbn_test_assets::lenient::broken`) is reported
/// naming its fault, and the scene that was open stays open.
#[test]
fn every_class_of_broken_file_reports_and_keeps_the_scene() {
    let Some(mut h) = harness(Loaded::builtin(), Settings::default(), 1000.0, 800.0) else {
        return;
    };
    settle(&mut h);
    let dir = tbn_test_assets::Scratch::new("gui-broken");
    for case in tbn_test_assets::lenient::broken() {
        let file = dir.join(format!("{}.gltf", case.name));
        std::fs::write(&file, &case.json).expect("writes");
        let ctx = h.ctx.clone();
        h.state_mut().open(&file, &ctx);
        settle(&mut h);
        let e = h.state().error().expect("an error").to_owned();
        assert!(e.contains(case.names), "{}: {e}", case.name);
        assert_eq!(h.state().title(), "built-in brick scene", "{}", case.name);
        assert!(h.query_by_label_contains("cannot open").is_some());
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Every valid lenient fixture and ToyCar after `gltfpack -cc` open without an error (the
/// latter needs the shared assets and the node tools).
#[test]
fn lenient_files_and_gltfpack_output_open() {
    let Some(mut h) = harness(Loaded::builtin(), Settings::default(), 1000.0, 800.0) else {
        return;
    };
    settle(&mut h);
    let dir = tbn_test_assets::Scratch::new("gui-lenient");
    let mut files = Vec::new();
    for (name, json) in tbn_test_assets::lenient::valid() {
        let file = dir.join(format!("{name}.gltf"));
        std::fs::write(&file, json).expect("writes");
        files.push(file);
    }
    files.extend(tbn_test_assets::toycar_packed_or_skip(&dir));
    for file in files {
        let ctx = h.ctx.clone();
        h.state_mut().open(&file, &ctx);
        settle(&mut h);
        assert_eq!(h.state().error(), None, "{}", file.display());
        assert_eq!(h.state().title(), file.display().to_string());
        // What the loader passed over is listed with the diagnostics.
        if file.ends_with("unused_parts.gltf") {
            assert!(
                h.query_by_label_contains("skipped extension KHR_lights_punctual")
                    .is_some()
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The model drawn in the 3D view of `h`'s last frame: whether every pixel on the view's
/// border (inset by `inset` points from its edge) is background, and how many pixels inside
/// are not. The background is the view's top-left pixel, which must match its other
/// corners.
fn model_in_view(h: &mut Harness<'_, Inspector>, inset: u32) -> (bool, usize) {
    let view = h.get_by_label("3D view").rect();
    let img = h.render().expect("renders");
    let ppp = h.ctx.pixels_per_point();
    let px = |v: f32| (v * ppp).round() as u32;
    let (x0, y0) = (px(view.min.x) + inset, px(view.min.y) + inset);
    let (x1, y1) = (px(view.max.x) - 1 - inset, px(view.max.y) - 1 - inset);
    let bg = img.get_pixel(x0, y0).0;
    for (x, y) in [(x1, y0), (x0, y1), (x1, y1)] {
        assert_eq!(img.get_pixel(x, y).0, bg, "corners of the view differ");
    }
    let is_bg = |x: u32, y: u32| {
        let p = img.get_pixel(x, y).0;
        (0..3).all(|c| p[c].abs_diff(bg[c]) <= 2)
    };
    let border = (x0..=x1).all(|x| is_bg(x, y0) && is_bg(x, y1))
        && (y0..=y1).all(|y| is_bg(x0, y) && is_bg(x1, y));
    let inside = (y0..=y1)
        .flat_map(|y| (x0..=x1).map(move |x| (x, y)))
        .filter(|&(x, y)| !is_bg(x, y))
        .count();
    (border, inside)
}

/// Opening the texture panel at 1280 × 800 leaves the 3D view at least half the window's
/// width, with the whole model in it (nothing drawn on the view's border), for the
/// built-in scene and for ToyCar (a wide, flat model) when the shared assets are there;
/// so does a portrait window (a view far narrower than tall, which must move the
/// eye back to keep the model in).
#[test]
fn the_texture_panel_leaves_half_the_window_to_the_3d_view_and_the_model_in_it() {
    let settings = Settings {
        texture_panel: true,
        ..Default::default()
    };
    let mut files = vec![None];
    if let Some(dir) = tbn_test_assets::dir_or_skip() {
        files.push(Some(dir.join("ToyCar/glTF/ToyCar.gltf")));
    }
    for (w, h) in [(1280.0, 800.0), (1280.0, 1400.0)] {
        let Some(mut harness) = harness(Loaded::builtin(), settings.clone(), w, h) else {
            return;
        };
        for file in &files {
            if let Some(path) = file {
                let ctx = harness.ctx.clone();
                harness.state_mut().open(path, &ctx);
            }
            settle(&mut harness);
            assert_eq!(harness.state().error(), None);
            let name = format!("{} at {w}x{h}", harness.state().title());
            let view = harness.get_by_label("3D view").rect();
            eprintln!("{name}: 3D view {view:?}, {} wide", view.width());
            assert!(view.width() >= w / 2.0, "{name}: the 3D view is {view:?}");
            let (border_clear, inside) = model_in_view(&mut harness, 1);
            assert!(border_clear, "{name}: the model reaches the view's edge");
            assert!(inside > 10_000, "{name}: only {inside} model pixels");
        }
    }
}
