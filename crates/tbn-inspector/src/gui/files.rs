//! Opening files: from the command line, the dialog, the path field, the recent list and
//! drag and drop; dropped images become a primitive's texture; the other UV origin
//! re-reads the scene. Loads run in the background; a failure keeps the current scene.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use eframe::egui;

use super::jobs::{Job, Poll};
use super::{Inspector, Loaded, NO_DIALOG};

impl Inspector {
    pub(super) fn install(&mut self, loaded: Loaded) {
        self.title = loaded.title;
        self.path = loaded.path;
        self.original = loaded.original;
        self.scene = loaded.scene;
        self.scene_flip_v = loaded.flip_v;
        self.diagnostics = loaded.diagnostics;
        // The frames belong to the scene, as do the panel's images.
        self.frames = loaded.frames;
        self.generation += 1;
        self.pick = None;
        self.pick_job.cancel();
        self.highlight.clear();
        self.panel = Default::default();
        self.failed_upload = None;
        self.gpu_notices.clear();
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
    pub(super) fn assign_image(&mut self, path: &Path) {
        let base = self.settings.texture_base_colour;
        let mut scene = (*self.scene).clone();
        let target = scene
            .meshes
            .iter()
            .flat_map(|m| m.primitives.iter())
            .nth(self.panel.primitive)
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

    /// Takes finished loads and dialog results.
    pub(super) fn poll_files(&mut self, ctx: &egui::Context) {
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

    pub(super) fn file_ui(&mut self, ui: &mut egui::Ui) {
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
            // Narrower in a narrow panel, leaving room for the button beside it.
            let width = (ui.available_width() - 80.0).clamp(60.0, 180.0);
            let edit = ui
                .add(
                    egui::TextEdit::singleline(&mut self.open_path)
                        .hint_text(".gltf/.glb/.obj")
                        .desired_width(width),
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
}
