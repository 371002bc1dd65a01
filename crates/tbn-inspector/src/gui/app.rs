//! The eframe app around the inspector: the window, persisted settings, and the
//! `--screenshot` and `--bench-frames` modes.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use eframe::egui;

use super::{Inspector, Launch, Loaded, Settings};

/// The eframe app: the inspector plus the `--screenshot` and `--bench-frames` modes.
struct App {
    inspector: Inspector,
    /// Settings are loaded from and saved to eframe's storage (not in the timed or
    /// screenshot modes, which must not depend on, or change, the user's settings).
    persist: bool,
    screenshot: Option<PathBuf>,
    /// Frames drawn since the scene was ready.
    frames: u32,
    saved: Arc<Mutex<Option<Result<(), String>>>>,
    /// (frames to time, frames seen, start of timing).
    bench: Option<(u32, u32, Option<std::time::Instant>)>,
    bench_result: Arc<Mutex<Option<f64>>>,
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.inspector.show(ui, frame.wgpu_render_state());
        let ready = !self.inspector.busy();
        if let Some((n, seen, start)) = &mut self.bench
            && ready
        {
            // Orbit a little every frame, as a user dragging the view: every timed frame
            // renders the 3D view anew.
            self.inspector.orbit.yaw += 0.01;
            *seen += 1;
            // Three warm-up frames (pipeline compilation, uploads), then n timed ones.
            if *seen == 3 {
                *start = Some(std::time::Instant::now());
            }
            if let Some(t0) = start
                && *seen >= 3 + *n
            {
                let ms = t0.elapsed().as_secs_f64() * 1e3 / f64::from(*n);
                if let Ok(mut r) = self.bench_result.lock() {
                    *r = Some(ms);
                }
                ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
        if self.bench.is_some() {
            ui.ctx().request_repaint();
        }
        if let Some(path) = self.screenshot.clone() {
            let ctx = ui.ctx().clone();
            if ready {
                self.frames += 1;
            }
            // A few frames after everything is ready, so layout and textures settled.
            if self.frames == 4 {
                let saved = self.saved.clone();
                let ctx2 = ctx.clone();
                ctx.request_screenshot(move |img: Arc<egui::ColorImage>| {
                    let [w, h] = img.size;
                    let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
                    let result = image::RgbaImage::from_raw(w as u32, h as u32, bytes)
                        .ok_or_else(|| "screenshot size mismatch".to_owned())
                        .and_then(|i| i.save(&path).map_err(|e| e.to_string()));
                    if let Ok(mut s) = saved.lock() {
                        *s = Some(result);
                    }
                    ctx2.request_repaint();
                });
            }
            let done = self.saved.lock().map(|s| s.is_some()).unwrap_or(true);
            if done {
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            ctx.request_repaint();
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if self.persist {
            eframe::set_value(storage, eframe::APP_KEY, self.inspector.settings());
        }
    }

    fn persist_egui_memory(&self) -> bool {
        self.persist
    }

    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        // The panels do not fill their backgrounds (see `Inspector::set_host_clears`).
        visuals.panel_fill.to_normalized_gamma_f32()
    }
}

/// Runs the app; with a screenshot path, returns once it is saved.
///
/// The file named on the command line is loaded before the window opens, so a file that
/// cannot be read fails at once with its error (exit code 2); files opened from the window
/// load in the background.
pub fn run(launch: Launch) -> anyhow::Result<u8> {
    let loaded = match &launch.file {
        Some(f) => Loaded::from_path(f)?,
        None => Loaded::builtin(),
    };
    let title = loaded.title.clone();
    let persist = launch.screenshot.is_none() && launch.bench_frames.is_none();
    let saved = Arc::new(Mutex::new(None));
    let app_saved = saved.clone();
    let screenshot = launch.screenshot.clone();
    let bench_result = Arc::new(Mutex::new(None));
    let app_bench_result = bench_result.clone();
    let bench = launch.bench_frames.map(|n| (n.max(1), 0, None));
    let (view, lines, texture_panel) = (launch.view, launch.lines, launch.texture_panel);
    let (seams, seam_chain) = (launch.seams, launch.seam_chain);
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([launch.size.0 as f32, launch.size.1 as f32])
            .with_title(format!("tbn — {title}")),
        renderer: eframe::Renderer::Wgpu,
        persist_window: persist,
        ..Default::default()
    };
    eframe::run_native(
        "tbn",
        options,
        Box::new(move |cc| {
            let mut settings: Settings = if persist {
                cc.storage
                    .and_then(|s| eframe::get_value(s, eframe::APP_KEY))
                    .unwrap_or_default()
            } else {
                Settings::default()
            };
            // The command line overrides what was persisted.
            if let Some(v) = view {
                settings.view = v;
            }
            if let Some(n) = lines {
                settings.lines_on = true;
                settings.line_every = n.max(1);
            }
            if texture_panel {
                settings.texture_panel = true;
            }
            if seams {
                settings.seams = true;
            }
            let mut inspector = Inspector::new(loaded, settings);
            if let Some(rank) = seam_chain {
                inspector.select_seam_chain(rank);
            }
            inspector.set_host_clears(true);
            Ok(Box::new(App {
                inspector,
                persist,
                screenshot,
                frames: 0,
                saved: app_saved,
                bench,
                bench_result: app_bench_result,
            }))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))?;
    if let Some(n) = launch.bench_frames {
        let ms = bench_result
            .lock()
            .ok()
            .and_then(|r| *r)
            .ok_or_else(|| anyhow::anyhow!("the window closed before {n} frames were timed"))?;
        use std::io::Write;
        writeln!(
            std::io::stdout(),
            "{n} frames at {}x{}: {ms:.2} ms/frame ({:.1} frames/s)",
            launch.size.0,
            launch.size.1,
            1e3 / ms
        )?;
    }
    if launch.screenshot.is_some() {
        match saved.lock().ok().and_then(|mut s| s.take()) {
            Some(Ok(())) => {}
            Some(Err(e)) => anyhow::bail!("screenshot: {e}"),
            None => anyhow::bail!("the window closed before the screenshot was taken"),
        }
    }
    Ok(0)
}
