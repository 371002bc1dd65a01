//! The interactive inspector: eframe with the wgpu renderer; the 3D view is drawn by
//! `tbn-render` into its own targets on egui's device and composited as an egui image.
//!
//! Panels: controls (file, view, conventions, T/B/N lines), the method comparison, the
//! picked vertex and the diagnostics on the left; the texture panel (normal map or base
//! colour with the UV layout) on the right; the viewport in the middle. Loading, upload
//! preparation, comparisons and texture decoding run on background threads with a
//! progress line; errors are shown in the window, never as a panic. Settings and recent
//! files persist in eframe's storage.
//!
//! [`Inspector`] is the app without eframe's window, so it can be embedded or driven by
//! `egui_kittest`; [`run`] opens the window.

mod blit;
mod comparison;
mod diagnostics_panel;
mod jobs;
mod picking;
mod settings;
mod texture_panel;
mod uv_overlay;
mod viewport;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use eframe::egui;
use eframe::egui_wgpu::RenderState;
use glam::Vec3;
use tbn_core::Scene;
use tbn_core::diagnostics::PrimitiveDiagnostics;
use tbn_render::View;

pub use settings::{RECENT, Settings};

use comparison::{ComparisonKey, ComparisonRow};
use jobs::{Job, Poll};
use picking::{PanelLines, Pick};
use texture_panel::{DecodeResult, Decoded};
use viewport::{Orbit, UploadKey, Viewport};

/// Shown when the file dialog cannot open.
const NO_DIALOG: &str = "No file dialog could be opened (it needs an XDG desktop portal): type the \
                         path into the Path field, or drop the file on the window.";

/// How the app was started.
pub struct Launch {
    /// The file to open (the built-in scene when `None`).
    pub file: Option<PathBuf>,
    /// Save a screenshot here after a few frames and exit.
    pub screenshot: Option<PathBuf>,
    /// Window size.
    pub size: (u32, u32),
    /// The first view (`None`: the persisted one).
    pub view: Option<View>,
    /// Start with T/B/N lines for every n-th vertex.
    pub lines: Option<usize>,
    /// Time this many frames, print ms per frame and exit.
    pub bench_frames: Option<u32>,
    /// Open the texture panel.
    pub texture_panel: bool,
}

/// An asset ready to inspect: the scene as loaded, the scene as shown (with the UV origin
/// reinterpreted when asked) and its diagnostics.
pub struct Loaded {
    /// Shown in the title and the controls.
    pub title: String,
    /// Where it came from (`None` for the built-in scene).
    pub path: Option<PathBuf>,
    original: Arc<Scene>,
    scene: Arc<Scene>,
    flip_v: bool,
    diagnostics: Vec<PrimitiveDiagnostics>,
}

impl Loaded {
    /// The built-in brick scene.
    pub fn builtin() -> Loaded {
        Loaded::new(
            Arc::new(tbn_render::default_scene()),
            "built-in brick scene".to_owned(),
            None,
            false,
        )
    }

    /// Loads and examines a glTF, GLB or OBJ file.
    pub fn from_path(path: &Path) -> Result<Loaded, tbn_core::LoadError> {
        let scene = tbn_core::loaders::load(path)?;
        Ok(Loaded::new(
            Arc::new(scene),
            path.display().to_string(),
            Some(path.to_path_buf()),
            false,
        ))
    }

    /// Examines `original`, with v → 1 − v on every UV set first when `flip_v`.
    fn new(original: Arc<Scene>, title: String, path: Option<PathBuf>, flip_v: bool) -> Loaded {
        let scene = if flip_v {
            let mut s = (*original).clone();
            for mesh in &mut s.meshes {
                for p in &mut mesh.primitives {
                    for set in &mut p.primitive.uv_sets {
                        // The other vertical origin: what a tool with the opposite UV
                        // convention reads from the same numbers.
                        for uv in set.iter_mut() {
                            uv.y = 1.0 - uv.y;
                        }
                    }
                }
            }
            Arc::new(s)
        } else {
            original.clone()
        };
        let diagnostics = tbn_core::diagnostics::examine_scene(&scene);
        Loaded {
            title,
            path,
            original,
            scene,
            flip_v,
            diagnostics,
        }
    }
}

/// A background load: the asset, or why it could not be read.
type LoadJob = Job<Result<Loaded, String>>;

/// The inspector app, without the window around it.
pub struct Inspector {
    title: String,
    path: Option<PathBuf>,
    original: Arc<Scene>,
    /// The scene as shown (UVs reinterpreted when `scene_flip_v`).
    scene: Arc<Scene>,
    scene_flip_v: bool,
    diagnostics: Vec<PrimitiveDiagnostics>,
    /// Bumped whenever `scene` changes; keys every cached result.
    generation: u64,
    settings: Settings,
    orbit: Orbit,
    viewport: Option<Viewport>,
    error: Option<String>,
    failed_upload: Option<UploadKey>,
    /// The renderer's decoded textures for `scene`, shared by its uploads.
    texture_cache: Arc<tbn_render::TextureCache>,
    dragging_split: bool,
    pick: Option<Pick>,
    /// Triangles outlined in the 3D view (framed from the diagnostics).
    highlight: Vec<[Vec3; 3]>,
    /// Lines only on the picked vertex's primitive.
    lines_only_picked: bool,
    cmp_job: Option<(ComparisonKey, Job<Vec<ComparisonRow>>)>,
    cmp_result: Option<(ComparisonKey, Vec<ComparisonRow>)>,
    /// Which primitive (position in `Scene::primitives()` order) the texture panel shows.
    texture_primitive: usize,
    /// Decoded images by (image, as normal map).
    textures: HashMap<(usize, bool), Decoded>,
    texture_job: Option<((u64, usize, bool), Job<DecodeResult>)>,
    texture_error: Option<((usize, bool), String)>,
    /// How far the texture panel's image is scrolled, points (its top-left corner is
    /// this far up and left of the viewport's).
    texture_pan: egui::Vec2,
    /// The rasterised UV layout of a large primitive: (generation, mesh, slot, normal slot).
    overlay: Option<((u64, usize, usize, bool), egui::TextureHandle)>,
    /// Loading a file, or re-reading the scene's UVs (then with the generation it started
    /// from: a result for an older scene is dropped).
    load_job: Option<(Option<u64>, LoadJob)>,
    dialog_job: Option<Job<Option<PathBuf>>>,
    /// The picked vertex's panel lines, computed on a worker thread.
    pick_job: Option<Job<(Pick, PanelLines)>>,
    open_path: String,
    /// The host clears the window with the panel colour, so the panels skip their fills.
    host_clears: bool,
}

impl Inspector {
    /// An inspector showing `loaded` with `settings`.
    pub fn new(loaded: Loaded, settings: Settings) -> Self {
        let mut s = Inspector {
            title: String::new(),
            path: None,
            original: loaded.original.clone(),
            scene: loaded.scene.clone(),
            scene_flip_v: loaded.flip_v,
            diagnostics: Vec::new(),
            generation: 0,
            settings,
            orbit: Orbit::default(),
            viewport: None,
            error: None,
            failed_upload: None,
            texture_cache: Default::default(),
            dragging_split: false,
            pick: None,
            highlight: Vec::new(),
            lines_only_picked: false,
            cmp_job: None,
            cmp_result: None,
            texture_primitive: 0,
            textures: HashMap::new(),
            texture_job: None,
            texture_error: None,
            texture_pan: egui::Vec2::ZERO,
            overlay: None,
            load_job: None,
            dialog_job: None,
            pick_job: None,
            open_path: String::new(),
            host_clears: false,
        };
        s.install(loaded);
        s
    }

    /// Tells the inspector that its host clears the window with `visuals.panel_fill`
    /// before each frame (as [`run`]'s app does), so the panels need not fill their
    /// backgrounds: on a software rasteriser that saves a window-sized fill per frame.
    pub fn set_host_clears(&mut self, clears: bool) {
        self.host_clears = clears;
    }

    /// The settings (what persists).
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The settings, to change.
    pub fn settings_mut(&mut self) -> &mut Settings {
        &mut self.settings
    }

    /// The error shown in the window, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// The picked vertex's panel, line by line (empty when nothing is picked).
    pub fn picked_lines(&self) -> Vec<String> {
        self.pick
            .as_ref()
            .map(|p| p.lines.iter().map(|l| l.0.clone()).collect())
            .unwrap_or_default()
    }

    /// The title of what is shown.
    pub fn title(&self) -> &str {
        &self.title
    }

    /// Some background work (loading, preparing, comparing, decoding) is running, or the
    /// 3D view still waits for its first upload.
    pub fn busy(&self) -> bool {
        self.load_job.is_some()
            || self.cmp_job.is_some()
            || self.texture_job.is_some()
            || self.dialog_job.is_some()
            || self.pick_job.is_some()
            || self.viewport.as_ref().is_some_and(|v| v.job.is_some())
            || self.viewport.as_ref().is_some_and(|v| {
                v.gpu.as_ref().map(|(k, _)| *k) != Some(self.upload_key())
                    && self.failed_upload != Some(self.upload_key())
            })
    }

    fn install(&mut self, loaded: Loaded) {
        self.title = loaded.title;
        self.path = loaded.path;
        self.original = loaded.original;
        self.scene = loaded.scene;
        self.scene_flip_v = loaded.flip_v;
        self.diagnostics = loaded.diagnostics;
        self.generation += 1;
        self.pick = None;
        self.pick_job = None;
        self.highlight.clear();
        self.textures.clear();
        self.texture_error = None;
        self.texture_job = None;
        self.texture_primitive = 0;
        self.texture_pan = egui::Vec2::ZERO;
        self.failed_upload = None;
        // Image indices belong to the scene: a new scene starts a new cache.
        self.texture_cache = Default::default();
        if let Some(p) = &self.path {
            let p = p.clone();
            self.settings.remember(&p);
        }
    }

    /// Starts loading `path` in the background; the current scene stays until it is done.
    pub fn open(&mut self, path: &Path, ctx: &egui::Context) {
        let path = path.to_path_buf();
        let what = format!("loading {}", path.display());
        let job = Job::spawn(what, ctx, move || {
            Loaded::from_path(&path).map_err(|e| format!("cannot open {}: {e}", path.display()))
        });
        self.load_job = Some((None, job));
    }

    /// Makes `path` (a PNG or JPEG) the normal map (or, with the texture panel on base
    /// colour, the base colour) of the texture panel's primitive, or of the first
    /// primitive when none has the texture yet.
    fn assign_image(&mut self, path: &Path) {
        let base = self.settings.texture_base_colour;
        let mut scene = (*self.scene).clone();
        let target = scene
            .meshes
            .iter()
            .flat_map(|m| m.primitives.iter())
            .nth(self.texture_primitive)
            .or_else(|| scene.meshes.iter().flat_map(|m| m.primitives.iter()).next())
            .map(|p| (p.primitive.material, p.primitive.uv_sets.is_empty()));
        let Some((material, no_uvs)) = target else {
            self.error = Some("no primitive to put the image on".to_owned());
            return;
        };
        if no_uvs {
            self.error = Some(format!(
                "{}: the primitive has no UVs to map an image with",
                path.display()
            ));
            return;
        }
        let Some(material) = material.filter(|&m| m < scene.materials.len()) else {
            self.error = Some(format!(
                "{}: the primitive has no material to put the image in",
                path.display()
            ));
            return;
        };
        scene.images.push(tbn_core::Image {
            name: Some(path.display().to_string()),
            source: tbn_core::ImageSource::Path(path.to_path_buf()),
        });
        let image = scene.images.len() - 1;
        let m = &mut scene.materials[material];
        let texture = tbn_core::TextureRef {
            image,
            tex_coord: 0,
            transform: None,
            sampler: Default::default(),
        };
        if base {
            m.base_color_texture = Some(tbn_core::TextureRef {
                tex_coord: m.base_color_texture.map_or(0, |t| t.tex_coord),
                ..texture
            });
        } else {
            m.normal_texture = Some(match m.normal_texture {
                Some(n) => tbn_core::NormalTexture {
                    texture: tbn_core::TextureRef {
                        tex_coord: n.texture.tex_coord,
                        ..texture
                    },
                    ..n
                },
                None => tbn_core::NormalTexture {
                    texture,
                    scale: 1.0,
                },
            });
        }
        // An image that does not decode is refused here, before it can break the upload.
        if let Err(e) = scene.images[image].decode() {
            self.error = Some(format!("{}: {e}", path.display()));
            return;
        }
        let loaded = Loaded::new(
            Arc::new(scene),
            self.title.clone(),
            self.path.clone(),
            false,
        );
        // The edited scene becomes the original: flipping V again starts from it, and a
        // load still running would replace it.
        self.load_job = None;
        self.settings.flip_v = false;
        self.install(loaded);
        self.settings.texture_panel = true;
    }

    fn poll_jobs(&mut self, ctx: &egui::Context) {
        if let Some((from, job)) = &self.load_job {
            let from = *from;
            match job.poll() {
                Poll::Pending => {}
                // Re-read from a scene that has been replaced since: dropped (and redone
                // below for the new one if still asked for).
                Poll::Done(_) if from.is_some_and(|g| g != self.generation) => {
                    self.load_job = None;
                }
                Poll::Done(Ok(loaded)) => {
                    self.load_job = None;
                    self.install(loaded);
                    // A new file: fitted, and earlier errors are stale. Re-reading the UVs
                    // keeps the camera and what the window says.
                    if from.is_none() {
                        self.error = None;
                        if self.path.is_some() {
                            self.fit_scene();
                        }
                    }
                }
                Poll::Done(Err(e)) => {
                    self.load_job = None;
                    self.error = Some(e);
                }
                Poll::Lost => {
                    self.load_job = None;
                    self.error =
                        Some("loading failed (the loader stopped unexpectedly)".to_owned());
                }
            }
        } else if self.settings.flip_v != self.scene_flip_v {
            self.reinterpret_uvs(ctx);
        }
        if let Some(job) = &self.pick_job {
            match job.poll() {
                Poll::Pending => {}
                Poll::Done((pick, lines)) => {
                    self.pick_job = None;
                    // Unless another click came meanwhile.
                    if let Some(p) = &mut self.pick
                        && (p.mesh, p.slot, p.triangle, p.vertex)
                            == (pick.mesh, pick.slot, pick.triangle, pick.vertex)
                    {
                        p.lines = lines;
                    }
                }
                Poll::Lost => {
                    self.pick_job = None;
                    self.error = Some("describing the picked vertex failed".to_owned());
                }
            }
        }
        if let Some(job) = &self.dialog_job {
            match job.poll() {
                Poll::Pending => {}
                Poll::Done(Some(path)) => {
                    self.dialog_job = None;
                    self.open(&path, ctx);
                }
                Poll::Done(None) => {
                    // A dialog that closes at once never opened: rfd returns nothing
                    // without an XDG desktop portal.
                    if job.elapsed() < std::time::Duration::from_millis(500) {
                        self.error = Some(NO_DIALOG.to_owned());
                    }
                    self.dialog_job = None;
                }
                Poll::Lost => {
                    self.error = Some(NO_DIALOG.to_owned());
                    self.dialog_job = None;
                }
            }
        }
    }

    /// Re-examines the original scene with the UV origin the settings ask for.
    fn reinterpret_uvs(&mut self, ctx: &egui::Context) {
        let (original, title, path, flip) = (
            self.original.clone(),
            self.title.clone(),
            self.path.clone(),
            self.settings.flip_v,
        );
        let what = if flip {
            "reading the UVs with the other origin"
        } else {
            "reading the UVs as the file says"
        };
        let job = Job::spawn(what, ctx, move || {
            Ok(Loaded::new(original, title, path, flip))
        });
        self.load_job = Some((Some(self.generation), job));
    }

    fn file_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("tbn");
        ui.label(&self.title);
        ui.horizontal(|ui| {
            if ui
                .add_enabled(self.dialog_job.is_none(), egui::Button::new("Open…"))
                .on_hover_text("glTF, GLB or OBJ (or drop a file on the window)")
                .clicked()
            {
                self.dialog_job = Some(Job::spawn("choosing a file", ui.ctx(), || {
                    rfd::FileDialog::new()
                        .add_filter("3D assets", &["gltf", "glb", "obj"])
                        .pick_file()
                }));
            }
            ui.menu_button("Recent", |ui| {
                if self.settings.recent.is_empty() {
                    ui.label("no recent files");
                }
                let mut chosen = None;
                for p in &self.settings.recent {
                    if ui.button(p.display().to_string()).clicked() {
                        chosen = Some(p.clone());
                    }
                }
                if let Some(p) = chosen {
                    self.open(&p, ui.ctx());
                    ui.close();
                }
            });
            if ui.button("Built-in").clicked() {
                // What was loading would replace it when done.
                self.load_job = None;
                self.settings.flip_v = false;
                self.install(Loaded::builtin());
                self.fit_scene();
            }
        });
        ui.horizontal(|ui| {
            let label = ui.label("Path");
            let edit = ui
                .add(
                    egui::TextEdit::singleline(&mut self.open_path)
                        .hint_text(".gltf/.glb/.obj")
                        .desired_width(180.0),
                )
                .labelled_by(label.id);
            let enter = edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if (ui.button("Open path").clicked() || enter) && !self.open_path.trim().is_empty() {
                let p = PathBuf::from(self.open_path.trim());
                self.open(&p, ui.ctx());
            }
        });
        for label in [
            self.load_job.as_ref().map(|(_, j)| j.label()),
            self.dialog_job.as_ref().map(|j| j.what().to_owned()),
        ]
        .into_iter()
        .flatten()
        {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label(label);
            });
        }
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        self.file_ui(ui);
        ui.separator();
        let s = &mut self.settings;
        egui::ComboBox::from_label("View")
            .selected_text(s.view.name())
            .show_ui(ui, |ui| {
                for v in View::ALL {
                    ui.selectable_value(&mut s.view, v, v.name());
                }
            });
        if ui.button("Fit to scene").clicked() {
            self.fit_scene();
        }
        if self.settings.view == View::MethodDiff {
            let auto = self.settings.diff_top_deg.is_none();
            let mut manual = !auto;
            ui.horizontal(|ui| {
                ui.checkbox(&mut manual, "heat scale top");
                let mut top = self.settings.diff_top_deg.unwrap_or(1.0);
                ui.add_enabled(
                    manual,
                    egui::Slider::new(&mut top, 0.001..=180.0)
                        .logarithmic(true)
                        .suffix("°"),
                );
                self.settings.diff_top_deg = manual.then_some(top);
            });
        }
        let s = &mut self.settings;
        ui.collapsing("Conventions", |ui| {
            ui.checkbox(&mut s.flip_green, "DirectX normal map (flip green)");
            ui.checkbox(&mut s.two_channel, "Two-channel map (rebuild z)");
            ui.checkbox(
                &mut s.flip_v,
                "Other UV origin (v becomes 1 − v, tangents recomputed)",
            );
            ui.add(egui::Slider::new(&mut s.normal_scale, 0.0..=4.0).text("normal scale ×"));
        });
        ui.checkbox(
            &mut s.show_back_faces,
            "Show back faces (single-sided glTF materials hide them)",
        );
        ui.checkbox(&mut s.texture_panel, "Texture panel (texture + UV layout)");
        ui.separator();
        ui.checkbox(&mut s.lines_on, "T/B/N lines");
        ui.add_enabled_ui(s.lines_on, |ui| {
            ui.horizontal(|ui| {
                ui.checkbox(&mut s.line_tangent, "T");
                ui.checkbox(&mut s.line_bitangent, "B");
                ui.checkbox(&mut s.line_normal, "N");
            });
            ui.add(egui::Slider::new(&mut s.line_length, 0.005..=0.3).text("length"));
            ui.add(egui::Slider::new(&mut s.line_every, 1..=64).text("every n-th vertex"));
            ui.checkbox(&mut s.line_handedness, "colour by handedness");
            ui.checkbox(&mut self.lines_only_picked, "only on the picked primitive");
        });
        ui.separator();
        ui.label(
            "Drag to orbit, right-drag to pan, scroll to zoom, double-click to fit, click to pick; \
             drop a .gltf/.glb/.obj to open it, or a PNG to make it the normal map.",
        );
        if self.settings.view == View::Compare {
            ui.label("Drag the split line: left without, right with normal mapping.");
        }
        ui.separator();
        self.comparison_ui(ui);
        ui.separator();
        ui.heading("Picked vertex");
        match &self.pick {
            None => {
                ui.label("Click the model to pick a vertex.");
            }
            Some(p) => {
                if let Some(job) = &self.pick_job {
                    ui.horizontal(|ui| {
                        ui.spinner();
                        ui.label(job.label());
                    });
                }
                for (text, warn) in &p.lines {
                    if *warn {
                        ui.colored_label(egui::Color32::from_rgb(230, 180, 60), text);
                    } else {
                        ui.label(text);
                    }
                }
            }
        }
        ui.separator();
        self.diagnostics_ui(ui);
    }

    /// Draws the whole UI into `ui`. `state` is egui's wgpu render state, on which the 3D
    /// view renders; without it the view says so and the panels still work.
    pub fn show(&mut self, ui: &mut egui::Ui, state: Option<&RenderState>) {
        let ctx = ui.ctx().clone();
        self.poll_jobs(&ctx);
        let dropped: Vec<PathBuf> = ui.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        for path in dropped {
            let ext = path
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase)
                .unwrap_or_default();
            match ext.as_str() {
                "png" | "jpg" | "jpeg" => self.assign_image(&path),
                _ => self.open(&path, &ctx),
            }
        }
        // Minimum widths keep the layout from following transient content (a progress
        // line) on the first frames; both panels can be dragged wider.
        let style = ui.style().clone();
        let (side, central) = if self.host_clears {
            (
                egui::Frame::side_top_panel(&style).fill(egui::Color32::TRANSPARENT),
                egui::Frame::central_panel(&style).fill(egui::Color32::TRANSPARENT),
            )
        } else {
            (
                egui::Frame::side_top_panel(&style),
                egui::Frame::central_panel(&style),
            )
        };
        egui::Panel::left("controls")
            .default_size(330.0)
            .min_size(330.0)
            .frame(side)
            .show(ui, |ui| {
                egui::ScrollArea::vertical()
                    .id_salt("controls scroll")
                    .show(ui, |ui| self.controls(ui));
            });
        if !self.settings.texture_panel {
            // Nothing shows it: a decode still running is abandoned.
            self.texture_job = None;
        }
        if self.settings.texture_panel {
            egui::Panel::right("texture")
                .default_size(400.0)
                .min_size(400.0)
                .frame(side)
                .show(ui, |ui| self.texture_ui(ui));
        }
        egui::CentralPanel::default().frame(central).show(ui, |ui| {
            if let Some(e) = self.error.clone() {
                ui.horizontal(|ui| {
                    ui.colored_label(egui::Color32::from_rgb(230, 80, 60), e);
                    if ui.button("Dismiss").clicked() {
                        self.error = None;
                    }
                });
            }
            self.view_3d(ui, state);
        });
        if self.busy() {
            ctx.request_repaint_after(std::time::Duration::from_millis(30));
        }
    }
}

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
            let mut inspector = Inspector::new(loaded, settings);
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
