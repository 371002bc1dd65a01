//! The interactive inspector: eframe with the wgpu renderer; the 3D view is drawn by
//! `tbn-render` into its own targets on egui's device and composited as an egui image.
//!
//! Panels: controls (file, view, conventions, T/B/N lines), the method comparison and the
//! diagnostics on the left; the texture panel (normal map or base colour with the UV
//! layout) on the right; the viewport in the middle, with the picked vertex's details in a
//! window over it. Loading, upload
//! preparation, comparisons and texture decoding run on background threads with a
//! progress line; errors are shown in the window, never as a panic. Settings and recent
//! files persist in eframe's storage.
//!
//! [`Inspector`] is the app without eframe's window, so it can be embedded or driven by
//! `egui_kittest`; [`run`] opens the window.

mod app;
mod blit;
mod comparison;
mod controls;
mod diagnostics_panel;
mod files;
mod jobs;
mod loaded;
mod pick_window;
mod picking;
mod seams_panel;
mod seams_window;
mod settings;
mod texture_panel;
mod uv_overlay;
mod viewport;

use std::path::PathBuf;
use std::sync::Arc;

use eframe::egui;
use eframe::egui_wgpu::RenderState;
use glam::Vec3;
use tbn_core::Scene;
use tbn_core::diagnostics::PrimitiveDiagnostics;
use tbn_core::tangent_stage::FramesCache;
use tbn_render::View;

pub use app::run;
pub use loaded::Loaded;
pub use settings::{RECENT, Settings};

use comparison::{ComparisonKey, ComparisonRow};
use jobs::{Job, KeyedJob, Outcome};
use picking::{PanelLines, Pick, PickId};
use texture_panel::TexturePanel;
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
    /// Turn the seam doctor on.
    pub seams: bool,
    /// Once the seams are measured, select the chain of this rank (1 = the first) and
    /// frame it.
    pub seam_chain: Option<usize>,
}

/// The 3D view keeps at least this share of the window's width; the side panels share the
/// rest, so opening the texture panel cannot squeeze the model out of sight.
const VIEW_SHARE: f32 = 0.5;

/// The side panels' preferred widths, points: controls and texture panel.
const PREFERRED: (f32, f32) = (330.0, 400.0);

/// The texture panel's narrowest start, points: its rows of buttons and sliders fit.
const TEXTURE_MIN: f32 = 240.0;

/// The widths the side panels may take, in points.
#[derive(Debug)]
struct SideWidths {
    /// The left (controls) panel's range; it starts at the bottom of it.
    left: egui::Rangef,
    /// What both side panels may take together.
    both: f32,
}

impl SideWidths {
    /// Widths for panels that may take `room` points together (outer widths), with or
    /// without the texture panel. Alone, the controls start at their preferred width and
    /// can be dragged up to all of `room`. Beside the texture panel they keep their
    /// preferred width where the texture panel keeps [`TEXTURE_MIN`] and shrink where it
    /// would not; the texture panel takes the rest, from its own preferred width up. The
    /// maxima also stop a panel from growing with transient content (a progress line on
    /// the first frames).
    fn new(room: f32, texture_panel: bool) -> Self {
        // A point less, for the rounding of the panels' edges to the pixel grid.
        let both = (room - 1.0).max(0.0);
        let left = if texture_panel {
            let fixed = PREFERRED.0.min(both - TEXTURE_MIN.min(both));
            egui::Rangef::new(fixed, fixed)
        } else {
            egui::Rangef::new(PREFERRED.0.min(both), both)
        };
        SideWidths { left, both }
    }

    /// The texture panel's range beside a left panel `left` points wide; it starts at the
    /// bottom of it.
    fn right(&self, left: f32) -> egui::Rangef {
        let rest = (self.both - left).max(0.0);
        egui::Rangef::new(PREFERRED.1.min(rest), rest)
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
    /// The tangent frames of `scene`, shared by everything that reads them.
    frames: Arc<FramesCache>,
    /// Bumped whenever `scene` changes; keys every cached result.
    generation: u64,
    settings: Settings,
    orbit: Orbit,
    viewport: Option<Viewport>,
    error: Option<String>,
    failed_upload: Option<UploadKey>,
    /// What the last upload changed to fit the GPU (textures drawn smaller).
    gpu_notices: Vec<String>,
    /// The renderer's decoded textures for `scene`, shared by its uploads.
    texture_cache: Arc<tbn_render::TextureCache>,
    dragging_split: bool,
    pick: Option<Pick>,
    /// The picked vertex's panel lines, computed on a worker thread.
    pick_job: KeyedJob<PickId, PanelLines>,
    /// Triangles outlined in the 3D view (framed from the diagnostics).
    highlight: Vec<[Vec3; 3]>,
    /// Lines only on the picked vertex's primitive.
    lines_only_picked: bool,
    cmp_job: KeyedJob<ComparisonKey, Vec<ComparisonRow>>,
    cmp_result: Option<(ComparisonKey, Vec<ComparisonRow>)>,
    /// The texture panel's state.
    panel: TexturePanel,
    /// The seam doctor's measure in the background, the last one finished, and the chain
    /// clicked.
    seams_job: KeyedJob<seams_panel::SeamsKey, seams_panel::Seams>,
    seams: Option<seams_panel::Seams>,
    seam_selected: Option<seams_panel::ChainId>,
    /// The rank of the chain to select once the seams are measured.
    seam_pending: Option<usize>,
    /// Loading a file, or re-reading the scene's UVs (then with the generation it started
    /// from: a result for an older scene is dropped).
    load_job: Option<(Option<u64>, LoadJob)>,
    dialog_job: Option<Job<Option<PathBuf>>>,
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
            frames: loaded.frames.clone(),
            generation: 0,
            settings,
            orbit: Orbit::default(),
            viewport: None,
            error: None,
            failed_upload: None,
            gpu_notices: Vec::new(),
            texture_cache: Default::default(),
            dragging_split: false,
            pick: None,
            pick_job: KeyedJob::default(),
            highlight: Vec::new(),
            lines_only_picked: false,
            cmp_job: KeyedJob::default(),
            cmp_result: None,
            panel: TexturePanel::default(),
            seams_job: KeyedJob::default(),
            seams: None,
            seam_selected: None,
            seam_pending: None,
            load_job: None,
            dialog_job: None,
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
            || self.cmp_job.is_running()
            || self.seams_job.is_running()
            || self.seams_pending()
            || self.panel.busy()
            || self.dialog_job.is_some()
            || self.pick_job.is_running()
            || self.viewport.as_ref().is_some_and(|v| v.job.is_running())
            || self.viewport.as_ref().is_some_and(|v| {
                v.gpu.as_ref().map(|(k, _)| *k) != Some(self.upload_key())
                    && self.failed_upload != Some(self.upload_key())
            })
    }

    /// Takes finished background results.
    fn poll_jobs(&mut self, ctx: &egui::Context) {
        self.poll_files(ctx);
        self.update_seams(ctx);
        match self.pick_job.poll() {
            Outcome::Nothing => {}
            // Unless another click came meanwhile.
            Outcome::Done(id, lines) => {
                if let Some(p) = &mut self.pick
                    && p.id() == id
                {
                    p.lines = lines;
                }
            }
            Outcome::Lost(_) => {
                self.error = Some("describing the picked vertex failed".to_owned());
            }
        }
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
        // The room the panels share: what `ui` offers, less the view's share of the whole
        // window and the central panel's margins.
        let window = ui.ctx().content_rect().width();
        let widths = SideWidths::new(
            ui.available_width() - window * VIEW_SHARE - central.total_margin().sum().x,
            self.settings.texture_panel,
        );
        let left = egui::Panel::left("controls")
            .default_size(widths.left.min)
            .size_range(widths.left)
            .frame(side)
            .show(ui, |ui| {
                egui::ScrollArea::vertical()
                    .id_salt("controls scroll")
                    .show(ui, |ui| self.controls(ui));
            });
        if !self.settings.texture_panel {
            // Nothing shows it: a decode still running is abandoned.
            self.panel.cancel();
        }
        if self.settings.texture_panel {
            let right = widths.right(left.response.rect.width());
            egui::Panel::right("texture")
                .default_size(right.min)
                .size_range(right)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_side_panels_leave_the_view_its_share() {
        for room in [0.0, 100.0, 400.0, 624.0, 730.0, 1500.0] {
            for texture in [false, true] {
                let w = SideWidths::new(room, texture);
                assert!(
                    w.left.min <= w.left.max && w.left.max <= room,
                    "{room} {w:?}"
                );
                assert!(w.left.min <= 330.0);
                if texture {
                    // Whatever width the controls are dragged to.
                    for left in [w.left.min, w.left.max] {
                        let right = w.right(left);
                        assert!(left + right.max <= room, "{room} {w:?} {right:?}");
                        assert!(right.min <= right.max);
                    }
                }
            }
        }
        // With room for both, both get their preferred widths; with less, the controls
        // keep theirs while the texture panel keeps its minimum.
        let w = SideWidths::new(731.0, true);
        assert_eq!((w.left.min, w.right(w.left.min).min), (330.0, 400.0));
        let w = SideWidths::new(624.0, true);
        assert_eq!((w.left.min, w.right(w.left.min).min), (330.0, 293.0));
        let w = SideWidths::new(500.0, true);
        assert_eq!((w.left.min, w.right(w.left.min).min), (259.0, 240.0));
    }
}
