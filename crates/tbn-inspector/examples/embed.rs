//! Embeds the inspector in another eframe app: one `Inspector::show` call per frame draws
//! the whole UI, with the 3D view on eframe's wgpu device.
//!
//! ```text
//! cargo run -p tbn-inspector --example embed [-- FILE] [--frames N]
//! ```
//!
//! `--frames N` closes the window after N frames, so the example can run unattended (under
//! Xvfb on a machine without a display).

use eframe::egui;
use tbn_inspector::gui::{Inspector, Loaded, Settings};

struct Host {
    inspector: Inspector,
    frames_left: Option<u32>,
}

impl eframe::App for Host {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.inspector.show(ui, frame.wgpu_render_state());
        if let Some(n) = &mut self.frames_left {
            if *n == 0 {
                ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            }
            *n = n.saturating_sub(1);
            ui.ctx().request_repaint();
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (mut file, mut frames) = (None, None);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--frames" => frames = args.next().and_then(|n| n.parse().ok()),
            _ => file = Some(std::path::PathBuf::from(a)),
        }
    }
    let loaded = match &file {
        Some(f) => Loaded::from_path(f)?,
        None => Loaded::builtin(),
    };
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "tbn embedded",
        options,
        Box::new(move |_cc| {
            Ok(Box::new(Host {
                inspector: Inspector::new(loaded, Settings::default()),
                frames_left: frames,
            }))
        }),
    )?;
    Ok(())
}
