//! The interactive inspector (first slice): eframe with the wgpu renderer; the 3D view is
//! drawn by `tbn-render` into its own target on egui's device and shown as an egui image.
//!
//! What it has: the renderer's views (the with/without comparison included), an orbit camera
//! (drag to orbit, scroll to zoom), T/B/N lines with per-axis toggles, length and density,
//! green flip, and the `tbn check` findings of the loaded asset. `--screenshot` renders a few
//! frames, saves the window and exits.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use eframe::egui;
use tbn_core::Scene;
use tbn_core::diagnostics::{PrimitiveDiagnostics, Severity};
use tbn_render::{
    Camera, GpuScene, LineOptions, RenderOptions, RenderTarget, Renderer, UploadOptions, View,
};

/// How the app was started.
pub struct Launch {
    /// The file to open (the built-in scene when `None`).
    pub file: Option<PathBuf>,
    /// Save a screenshot here after a few frames and exit.
    pub screenshot: Option<PathBuf>,
    /// Window size.
    pub size: (u32, u32),
}

struct Viewport {
    renderer: Renderer,
    gpu: GpuScene,
    target: Option<(RenderTarget, egui::TextureId)>,
    uploaded_for: (View, bool),
}

struct Inspector {
    title: String,
    scene: Scene,
    diagnostics: Vec<PrimitiveDiagnostics>,
    viewport: Option<Viewport>,
    error: Option<String>,
    view: View,
    yaw: f32,
    pitch: f32,
    distance: f32,
    flip_green: bool,
    lines_on: bool,
    lines: LineOptions,
    screenshot: Option<PathBuf>,
    frames: u32,
    saved: Arc<Mutex<Option<Result<(), String>>>>,
}

impl Inspector {
    fn needs_tangents(&self) -> bool {
        self.view.needs_tangents() || self.lines_on
    }

    /// (Re)uploads the scene when the view's needs changed.
    fn ensure_upload(&mut self) {
        let key = (self.view, self.needs_tangents());
        let Some(vp) = &mut self.viewport else { return };
        if vp.uploaded_for == key {
            return;
        }
        let upload = UploadOptions {
            all_tangents: key.1,
            diff_against: (self.view == View::MethodDiff).then_some(
                tbn_core::TangentMethod::Lengyel(tbn_core::FaceWeighting::Angle),
            ),
            ..Default::default()
        };
        match vp.renderer.upload(&self.scene, &upload) {
            Ok(gpu) => {
                vp.gpu = gpu;
                vp.uploaded_for = key;
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("tbn");
        ui.label(&self.title);
        ui.separator();
        egui::ComboBox::from_label("View")
            .selected_text(self.view.name())
            .show_ui(ui, |ui| {
                for v in View::ALL {
                    ui.selectable_value(&mut self.view, v, v.name());
                }
            });
        ui.checkbox(&mut self.flip_green, "DirectX normal map (flip green)");
        ui.separator();
        ui.checkbox(&mut self.lines_on, "T/B/N lines");
        ui.add_enabled_ui(self.lines_on, |ui| {
            ui.horizontal(|ui| {
                ui.checkbox(&mut self.lines.tangent, "T");
                ui.checkbox(&mut self.lines.bitangent, "B");
                ui.checkbox(&mut self.lines.normal, "N");
            });
            ui.add(egui::Slider::new(&mut self.lines.length, 0.005..=0.3).text("length"));
            ui.add(egui::Slider::new(&mut self.lines.every, 1..=64).text("every n-th vertex"));
            ui.checkbox(&mut self.lines.handedness, "colour by handedness");
        });
        ui.separator();
        ui.label("Drag to orbit, scroll to zoom.");
        ui.separator();
        ui.heading("Diagnostics");
        egui::ScrollArea::vertical().show(ui, |ui| {
            if self.diagnostics.is_empty() {
                ui.label("no primitives");
            }
            for d in &self.diagnostics {
                let name = d.name.as_deref().unwrap_or("");
                ui.strong(format!("mesh {} {name} primitive {}", d.mesh, d.primitive));
                ui.label(format!(
                    "{} vertices, {} triangles; tangents: {}",
                    d.vertex_count,
                    d.triangle_count,
                    d.decision.reason()
                ));
                ui.label(format!(
                    "{} seam edges, {} islands ({} mirrored), {} split vertices",
                    d.uv_seam_edges, d.islands.count, d.islands.mirrored, d.split_vertices
                ));
                for f in &d.findings {
                    let colour = match f.severity {
                        Severity::Warning => egui::Color32::from_rgb(230, 180, 60),
                        Severity::Error => egui::Color32::from_rgb(230, 80, 60),
                    };
                    ui.colored_label(colour, format!("{}: {}", f.code, f.message));
                }
                ui.separator();
            }
        });
    }

    fn view_3d(&mut self, ui: &mut egui::Ui, frame: &eframe::Frame) {
        if let Some(e) = &self.error {
            ui.colored_label(egui::Color32::from_rgb(230, 80, 60), e);
            return;
        }
        let Some(state) = frame.wgpu_render_state() else {
            ui.label("no wgpu render state");
            return;
        };
        self.ensure_upload();
        let size = ui.available_size();
        let ppp = ui.ctx().pixels_per_point();
        let (w, h) = (
            ((size.x * ppp) as u32).clamp(16, 8192),
            ((size.y * ppp) as u32).clamp(16, 8192),
        );
        let Some(vp) = &mut self.viewport else { return };
        let resized = vp
            .target
            .as_ref()
            .is_none_or(|(t, _)| t.width != w || t.height != h);
        if resized {
            let target = vp.renderer.target(w, h);
            let view = target.display_view();
            let mut egui_renderer = state.renderer.write();
            let id = match vp.target.take() {
                Some((_, id)) => {
                    egui_renderer.update_egui_texture_from_wgpu_texture(
                        &state.device,
                        &view,
                        eframe::wgpu::FilterMode::Linear,
                        id,
                    );
                    id
                }
                None => egui_renderer.register_native_texture(
                    &state.device,
                    &view,
                    eframe::wgpu::FilterMode::Linear,
                ),
            };
            vp.target = Some((target, id));
        }
        let camera = Camera::orbit(vp.gpu.bounds, self.yaw, self.pitch, self.distance);
        let options = RenderOptions {
            view: self.view,
            flip_green: self.flip_green,
            lines: self.lines_on.then_some(self.lines),
            diff_max_deg: vp.gpu.max_diff_deg.clamp(0.01, 180.0),
            ..Default::default()
        };
        if let Some((target, id)) = &vp.target {
            vp.renderer.render(&vp.gpu, &camera, &options, target);
            let response =
                ui.add(egui::Image::new((*id, size)).sense(egui::Sense::click_and_drag()));
            let d = response.drag_delta();
            self.yaw -= d.x * 0.01;
            self.pitch = (self.pitch + d.y * 0.01).clamp(-1.5, 1.5);
            if response.hovered() {
                let scroll = ui.input(|i| i.smooth_scroll_delta.y);
                self.distance = (self.distance * (1.0 - scroll * 0.002)).clamp(1.05, 50.0);
            }
        }
    }
}

impl eframe::App for Inspector {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        egui::Panel::left("controls")
            .default_size(300.0)
            .show(ui, |ui| self.controls(ui));
        egui::CentralPanel::default().show(ui, |ui| self.view_3d(ui, frame));
        if let Some(path) = self.screenshot.clone() {
            self.frames += 1;
            let ctx = ui.ctx().clone();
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
}

/// Runs the app; with a screenshot path, returns once it is saved.
pub fn run(launch: Launch) -> anyhow::Result<u8> {
    let (scene, title) = match &launch.file {
        Some(f) => (tbn_core::loaders::load(f)?, f.display().to_string()),
        None => (
            tbn_render::default_scene(),
            "built-in brick scene".to_owned(),
        ),
    };
    let diagnostics = tbn_core::diagnostics::examine_scene(&scene);
    let saved = Arc::new(Mutex::new(None));
    let app_saved = saved.clone();
    let screenshot = launch.screenshot.clone();
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([launch.size.0 as f32, launch.size.1 as f32])
            .with_title(format!("tbn — {title}")),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "tbn",
        options,
        Box::new(move |cc| {
            let viewport = cc.wgpu_render_state.as_ref().and_then(|state| {
                let renderer = Renderer::from_device(state.device.clone(), state.queue.clone());
                let mut renderer = renderer;
                renderer
                    .upload(&scene, &UploadOptions::default())
                    .ok()
                    .map(|gpu| Viewport {
                        renderer,
                        gpu,
                        target: None,
                        uploaded_for: (View::Lit, false),
                    })
            });
            let error = viewport
                .is_none()
                .then(|| "the scene could not be uploaded to the GPU".to_owned());
            Ok(Box::new(Inspector {
                title,
                scene,
                diagnostics,
                viewport,
                error,
                view: View::Lit,
                yaw: 30f32.to_radians(),
                pitch: 20f32.to_radians(),
                distance: 2.8,
                flip_green: false,
                lines_on: false,
                lines: LineOptions::default(),
                screenshot,
                frames: 0,
                saved: app_saved,
            }))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))?;
    if launch.screenshot.is_some() {
        match saved.lock().ok().and_then(|mut s| s.take()) {
            Some(Ok(())) => {}
            Some(Err(e)) => anyhow::bail!("screenshot: {e}"),
            None => anyhow::bail!("the window closed before the screenshot was taken"),
        }
    }
    Ok(0)
}
