//! What the inspector's tests share: the `tbn` binary run in a folder, and the
//! egui_kittest harness (the inspector on a software adapter, stepped until its background
//! work is done).
#![allow(dead_code)]

use std::path::PathBuf;
use std::time::Duration;

use eframe::egui;
use eframe::egui_wgpu::RenderState;
use egui_kittest::{Harness, SnapshotOptions};
use tbn_inspector::gui::{Inspector, Loaded, Settings};

/// Runs the `tbn` binary with `args` in `cwd`.
pub fn tbn(args: &[&str], cwd: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_tbn"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("tbn runs")
}

/// A render state on the preferred (software) adapter, or `None` with a notice.
pub fn render_state() -> Option<RenderState> {
    if let Err(e) = tbn_render::Renderer::new_headless() {
        eprintln!("skipping: {e}");
        return None;
    }
    Some(egui_kittest::wgpu::create_render_state(
        egui_kittest::wgpu::default_wgpu_setup(),
        eframe::egui_wgpu::RendererOptions::PREDICTABLE,
    ))
}

/// The inspector in a harness of `w` × `h` points, drawing on its own render state.
pub fn harness(
    loaded: Loaded,
    settings: Settings,
    w: f32,
    h: f32,
) -> Option<Harness<'static, Inspector>> {
    let rs = render_state()?;
    let ui_rs = rs.clone();
    Some(
        Harness::builder()
            .with_size(egui::vec2(w, h))
            .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(rs))
            .build_ui_state(
                move |ui, inspector: &mut Inspector| inspector.show(ui, Some(&ui_rs)),
                Inspector::new(loaded, settings),
            ),
    )
}

/// Steps until no background work is left (at most 60 s), then a few more frames.
pub fn settle(h: &mut Harness<'_, Inspector>) {
    for _ in 0..6000 {
        h.step();
        if !h.state().busy() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(!h.state().busy(), "still busy after 60 s");
    h.run_steps(3);
}

pub fn snapshot_options() -> SnapshotOptions {
    SnapshotOptions::new()
        .output_path(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/gui_snapshots"))
}
