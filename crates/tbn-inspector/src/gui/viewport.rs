//! The 3D viewport: `tbn-render` draws into its own colour + depth targets on egui's wgpu
//! device and the result is composited as an egui image (the live comparison as two
//! targets split at a draggable line). Orbit with the left button, pan with the right or
//! middle button (or shift + left), zoom with the wheel, double-click to fit the scene;
//! a click picks. Uploads are prepared on a background thread and only turned into GPU
//! buffers here.

use eframe::egui;
use eframe::egui_wgpu::RenderState;
use glam::{Mat4, Vec3};
use tbn_core::TangentMethod;
use tbn_render::{
    Bounds, Camera, GpuScene, PreparedScene, RenderOptions, RenderTarget, Renderer, View,
};

use super::jobs::{KeyedJob, Outcome};
use super::{Inspector, blit};

/// What an upload was prepared for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct UploadKey {
    pub(crate) generation: u64,
    pub(crate) all_tangents: bool,
    pub(crate) method: Option<TangentMethod>,
    pub(crate) diff_against: Option<TangentMethod>,
    /// Normal maps read as two-channel (their mips are built for it).
    pub(crate) two_channel: bool,
}

/// The renderer on egui's device and what it has uploaded.
pub(crate) struct Viewport {
    pub(crate) renderer: Renderer,
    pub(crate) gpu: Option<(UploadKey, GpuScene)>,
    pub(crate) target: Option<RenderTarget>,
    /// The "without normal mapping" half of the live comparison.
    pub(crate) flat: Option<RenderTarget>,
    pub(crate) job: KeyedJob<UploadKey, Result<PreparedScene, String>>,
    /// What the targets hold: nothing is re-rendered while it stays the same.
    pub(crate) drawn: Option<Drawn>,
}

/// Everything a rendered frame depends on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Drawn {
    /// The view chosen in the UI (the live comparison renders `Lit` plus a second target).
    view: View,
    upload: UploadKey,
    camera: Camera,
    options: RenderOptions,
    size: (u32, u32),
}

impl Viewport {
    /// A viewport drawing with egui's device.
    pub(crate) fn new(state: &RenderState) -> Self {
        Viewport {
            renderer: Renderer::from_device(state.device.clone(), state.queue.clone()),
            gpu: None,
            target: None,
            flat: None,
            job: KeyedJob::default(),
            drawn: None,
        }
    }
}

/// The orbit camera's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Orbit {
    pub(crate) yaw: f32,
    pub(crate) pitch: f32,
    /// Distance in bounding radii of the focus.
    pub(crate) distance: f32,
    /// What to orbit around: the scene, or elements framed from the diagnostics.
    pub(crate) focus: Option<Bounds>,
    /// World-space offset of the orbit centre.
    pub(crate) pan: Vec3,
}

impl Default for Orbit {
    fn default() -> Self {
        Orbit {
            yaw: 30f32.to_radians(),
            pitch: 20f32.to_radians(),
            distance: 2.8,
            focus: None,
            pan: Vec3::ZERO,
        }
    }
}

impl Orbit {
    /// The camera for a scene with bounds `scene`, seen in a view of aspect `aspect`
    /// (width / height); near and far always enclose the whole scene, also when the orbit
    /// is focused on a few triangles.
    ///
    /// `distance` is measured for the vertical field of view; a view narrower than it is
    /// tall moves the eye back by the ratio of the sines of the half-angles, so the focus's
    /// bounding sphere keeps the margin it has vertically in a wide view: a view made
    /// narrow (the texture panel opened, the window resized) keeps the model in sight.
    pub(crate) fn camera(&self, scene: Bounds, aspect: f32) -> Camera {
        let focus = self.focus.unwrap_or(scene);
        let mut c = Camera::orbit(focus, self.yaw, self.pitch, self.distance);
        if let tbn_render::Projection::Perspective { fov_y } = c.projection
            && aspect > 0.0
            && aspect < 1.0
        {
            let half_y = fov_y * 0.5;
            let half_x = (half_y.tan() * aspect).atan();
            let back = half_y.sin() / half_x.sin();
            c.eye = c.target + (c.eye - c.target) * back;
        }
        c.eye += self.pan;
        c.target += self.pan;
        let d = (c.eye - scene.center()).length();
        let r = scene.radius();
        c.near = (d - r).max(1e-3 * (c.eye - c.target).length()).max(1e-6);
        c.far = (d + r).max(c.near * 2.0);
        c
    }
}

/// Makes `target` a `w`×`h` target shown through blit slot `slot`; true when it was
/// (re)created.
fn fit_target(
    target: &mut Option<RenderTarget>,
    slot: blit::Slot,
    renderer: &Renderer,
    state: &RenderState,
    w: u32,
    h: u32,
) -> bool {
    if target
        .as_ref()
        .is_some_and(|t| t.width == w && t.height == h)
    {
        return false;
    }
    let t = renderer.target(w, h);
    blit::bind(state, slot, &t.color);
    *target = Some(t);
    true
}

/// The note shown while the 3D view has nothing to draw.
fn waiting(ui: &mut egui::Ui, failed: bool, job: Option<String>) {
    if failed {
        ui.label("This scene could not be prepared for drawing (the error is above).");
        return;
    }
    ui.centered_and_justified(|ui| {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label(job.unwrap_or_else(|| "waiting for the scene".to_owned()));
        });
    });
}

/// Projects a world point to the screen rectangle; `None` behind the camera.
pub(crate) fn project(view_proj: Mat4, rect: egui::Rect, p: Vec3) -> Option<egui::Pos2> {
    let clip = view_proj * p.extend(1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    Some(egui::pos2(
        rect.left() + (ndc.x * 0.5 + 0.5) * rect.width(),
        rect.top() + (0.5 - ndc.y * 0.5) * rect.height(),
    ))
}

impl Inspector {
    /// The upload the current state needs.
    pub(crate) fn upload_key(&self) -> UploadKey {
        let diff = self.settings.view == View::MethodDiff;
        UploadKey {
            generation: self.generation,
            all_tangents: self.settings.view.needs_tangents() || self.settings.lines_on,
            // The method-diff view draws A against B; with the seam doctor on, the tangents
            // it measures; otherwise the tangents as loaded.
            method: if diff {
                self.settings.cmp_a
            } else if self.settings.seams {
                self.settings.seams_method
            } else {
                None
            },
            diff_against: diff.then_some(self.settings.cmp_b),
            two_channel: self.settings.two_channel,
        }
    }

    /// Starts preparing the needed upload in the background, and uploads a finished one.
    pub(crate) fn update_upload(&mut self, ctx: &egui::Context) {
        let key = self.upload_key();
        let Some(vp) = &mut self.viewport else { return };
        match vp.job.poll() {
            Outcome::Nothing => {}
            Outcome::Done(k, Ok(prepared)) => match vp.renderer.upload_prepared(&prepared) {
                Ok(gpu) => {
                    self.gpu_notices.clone_from(&gpu.notices);
                    vp.gpu = Some((k, gpu));
                }
                Err(e) => {
                    self.error = Some(format!("cannot draw the scene on this GPU: {e}"));
                    self.failed_upload = Some(k);
                }
            },
            Outcome::Done(k, Err(e)) => {
                self.error = Some(format!("cannot prepare the scene for drawing: {e}"));
                // Remember the failure so it is not retried every frame.
                self.failed_upload = Some(k);
            }
            Outcome::Lost(k) => {
                self.error = Some("preparing the scene for drawing failed".to_owned());
                self.failed_upload = Some(k);
            }
        }
        let have = vp.gpu.as_ref().map(|(k, _)| *k);
        if have != Some(key) && !vp.job.is_running() && self.failed_upload != Some(key) {
            let scene = self.scene.clone();
            let options = tbn_render::UploadOptions {
                method: key.method,
                all_tangents: key.all_tangents,
                explicit_bitangents: false,
                diff_against: key.diff_against,
                two_channel: key.two_channel,
            };
            let what = if key.diff_against.is_some() {
                "computing the method difference"
            } else {
                "preparing tangents and textures"
            };
            // Decoded textures and tangent frames are kept for the scene: other views,
            // the diagnostics and the comparison share them.
            let (cache, frames) = (self.texture_cache.clone(), self.frames.clone());
            vp.job.want(key, what, ctx, move || {
                tbn_render::prepare_with(&scene, &options, &cache, &*frames)
                    .map_err(|e| e.to_string())
            });
        }
    }

    pub(crate) fn view_3d(&mut self, ui: &mut egui::Ui, state: Option<&RenderState>) {
        let Some(state) = state else {
            ui.label("No wgpu render state: the 3D view needs eframe's wgpu renderer.");
            return;
        };
        if self.viewport.is_none() {
            self.viewport = Some(Viewport::new(state));
        }
        self.update_upload(ui.ctx());
        let size = ui.available_size();
        let Some((camera, options)) = self.render_3d(ui, state, size) else {
            return;
        };
        let response = ui.allocate_response(size, egui::Sense::click_and_drag());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Image, true, "3D view"));
        let rect = response.rect;
        self.composite_3d(ui, rect, &options);
        let view_proj = camera.projection(rect.width() / rect.height().max(1.0)) * camera.view();
        self.seams_3d(ui, rect, view_proj, camera.eye);
        self.outline_3d(ui, rect, view_proj);
        self.input_3d(ui, &response, &camera, view_proj);
        self.pick_window(ui.ctx(), rect);
        self.seams_window(ui.ctx(), rect);
    }

    /// Renders the 3D view into its targets when something it depends on changed; the
    /// camera and options it was drawn with, or `None` (and a note) while there is no
    /// upload of the shown scene.
    fn render_3d(
        &mut self,
        ui: &mut egui::Ui,
        state: &RenderState,
        size: egui::Vec2,
    ) -> Option<(Camera, RenderOptions)> {
        let ppp = ui.ctx().pixels_per_point();
        let (w, h) = (
            ((size.x * ppp) as u32).clamp(16, 8192),
            ((size.y * ppp) as u32).clamp(16, 8192),
        );
        let view = self.settings.view;
        let live_compare = view == View::Compare;
        let lines = self.settings.lines_on.then(|| {
            let only = self
                .lines_only_picked
                .then(|| self.pick.as_ref().map(|p| p.placed))
                .flatten();
            self.settings.line_options(only)
        });
        let generation = self.generation;
        let failed = self.failed_upload == Some(self.upload_key());
        let vp = self.viewport.as_mut()?;
        // Only an upload of the scene shown now (an older one stays while another view of
        // the same scene is prepared).
        let Some((upload, gpu)) = vp.gpu.as_ref().filter(|(k, _)| k.generation == generation)
        else {
            waiting(ui, failed, vp.job.label());
            return None;
        };
        let mut resized = fit_target(&mut vp.target, blit::Slot::Main, &vp.renderer, state, w, h);
        if live_compare {
            resized |= fit_target(&mut vp.flat, blit::Slot::Flat, &vp.renderer, state, w, h);
        }
        let camera = self.orbit.camera(gpu.bounds, w as f32 / h as f32);
        let options = RenderOptions {
            // The live comparison renders both halves full size and splits them on screen.
            view: if live_compare { View::Lit } else { view },
            flip_green: self.settings.flip_green,
            normal_scale: self.settings.normal_scale,
            cull_back_faces: !self.settings.show_back_faces,
            lines,
            diff_max_deg: self
                .settings
                .diff_top_deg
                .unwrap_or(gpu.max_diff_deg)
                .clamp(0.001, 180.0),
            ..Default::default()
        };
        let drawn = Drawn {
            view,
            upload: *upload,
            camera,
            options,
            size: (w, h),
        };
        // Re-render only when something the picture depends on changed (on a software
        // rasteriser a frame of a large asset costs tens of milliseconds).
        if resized || vp.drawn != Some(drawn) {
            if let Some(target) = &vp.target {
                vp.renderer.render(gpu, &camera, &options, target);
            }
            if live_compare && let Some(flat) = &vp.flat {
                let flat_options = RenderOptions {
                    view: View::LitFlat,
                    ..options
                };
                vp.renderer.render(gpu, &camera, &flat_options, flat);
            }
            vp.drawn = Some(drawn);
        }
        Some((camera, options))
    }

    /// Paints the rendered targets into `rect`: split at the line in the live comparison,
    /// with the heat scale's legend in the method-diff view.
    fn composite_3d(&self, ui: &egui::Ui, rect: egui::Rect, options: &RenderOptions) {
        let clip = ui.clip_rect().intersect(rect);
        let white = egui::Color32::WHITE;
        let font = egui::FontId::proportional(13.0);
        let corner = rect.left_top() + egui::vec2(8.0, 8.0);
        if self.settings.view == View::Compare {
            let x = rect.left() + rect.width() * self.settings.split;
            let left = egui::Rect::from_min_max(rect.min, egui::pos2(x, rect.max.y));
            let right = egui::Rect::from_min_max(egui::pos2(x, rect.min.y), rect.max);
            blit::paint(ui, blit::Slot::Flat, rect, clip.intersect(left));
            blit::paint(ui, blit::Slot::Main, rect, clip.intersect(right));
            ui.painter().line_segment(
                [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
                egui::Stroke::new(2.0, egui::Color32::from_rgb(240, 240, 240)),
            );
            let p = ui.painter();
            p.text(
                corner,
                egui::Align2::LEFT_TOP,
                "without normal map",
                font.clone(),
                white,
            );
            let right_top = rect.right_top() + egui::vec2(-8.0, 8.0);
            p.text(
                right_top,
                egui::Align2::RIGHT_TOP,
                "with normal map",
                font.clone(),
                white,
            );
        } else {
            blit::paint(ui, blit::Slot::Main, rect, clip);
        }
        if self.settings.view == View::MethodDiff {
            let legend = format!(
                "angle of {} to {}: black 0°, then red, yellow, white at {:.3}° and above; w differs = 180°",
                super::comparison::method_name(self.settings.cmp_a),
                super::comparison::method_name(Some(self.settings.cmp_b)),
                options.diff_max_deg
            );
            ui.painter()
                .text(corner, egui::Align2::LEFT_TOP, legend, font, white);
        }
    }

    /// The picked triangle and the framed diagnostics' elements, outlined.
    fn outline_3d(&self, ui: &egui::Ui, rect: egui::Rect, view_proj: Mat4) {
        let painter = ui.painter_at(rect);
        let outline = |tri: [Vec3; 3], colour: egui::Color32| {
            let p = tri.map(|x| project(view_proj, rect, x));
            if let [Some(a), Some(b), Some(c)] = p {
                painter.add(egui::Shape::closed_line(
                    vec![a, b, c],
                    egui::Stroke::new(2.0, colour),
                ));
            }
        };
        for tri in &self.highlight {
            outline(*tri, egui::Color32::from_rgb(255, 0, 255));
        }
        if let Some(pick) = &self.pick {
            outline(pick.corners, egui::Color32::from_rgb(0, 230, 255));
        }
    }

    /// Dragging near the split line moves it; elsewhere the left button orbits and the
    /// right or middle button (or shift + left) pans; the wheel zooms; a double-click fits
    /// and a click picks.
    fn input_3d(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        camera: &Camera,
        view_proj: Mat4,
    ) {
        let rect = response.rect;
        if response.drag_started()
            && self.settings.view == View::Compare
            && let Some(p) = response.interact_pointer_pos()
        {
            self.dragging_split =
                (p.x - (rect.left() + rect.width() * self.settings.split)).abs() < 8.0;
        }
        if response.drag_stopped() {
            self.dragging_split = false;
        }
        let d = response.drag_delta();
        let shift = ui.input(|i| i.modifiers.shift);
        let panning = response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
            || (shift && response.dragged_by(egui::PointerButton::Primary));
        if self.dragging_split {
            self.settings.split =
                (self.settings.split + d.x / rect.width().max(1.0)).clamp(0.0, 1.0);
        } else if panning {
            // Move the orbit centre in the view plane, by the distance at the target.
            let inv = camera.view().inverse();
            let (right, up) = (inv.x_axis.truncate(), inv.y_axis.truncate());
            let scale = (camera.eye - camera.target).length() * 2.0 * (22.5f32.to_radians()).tan()
                / rect.height().max(1.0);
            self.orbit.pan += (-right * d.x + up * d.y) * scale;
        } else if response.dragged_by(egui::PointerButton::Primary) {
            self.orbit.yaw -= d.x * 0.01;
            self.orbit.pitch = (self.orbit.pitch + d.y * 0.01).clamp(-1.5, 1.5);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            self.orbit.distance = (self.orbit.distance * (1.0 - scroll * 0.002)).clamp(1.01, 50.0);
        }
        if response.double_clicked() {
            self.fit_scene();
        } else if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
        {
            let ndc = glam::Vec2::new(
                (p.x - rect.left()) / rect.width() * 2.0 - 1.0,
                1.0 - (p.y - rect.top()) / rect.height() * 2.0,
            );
            let inv = view_proj.inverse();
            let near = inv.project_point3(ndc.extend(0.0));
            let far = inv.project_point3(ndc.extend(1.0));
            if let Some(dir) = (far - near).try_normalize() {
                self.pick =
                    super::picking::pick_at(&self.scene, near, dir, !self.settings.show_back_faces);
                self.describe_pick(ui.ctx());
            }
        }
    }

    /// Computes the picked vertex's panel lines on a worker thread.
    fn describe_pick(&mut self, ctx: &egui::Context) {
        let Some(pick) = self.pick.clone() else {
            self.pick_job.cancel();
            return;
        };
        let scene = self.scene.clone();
        let frames = self.frames.clone();
        let diagnostics: Vec<_> = self
            .diagnostics
            .iter()
            .filter(|d| d.mesh == pick.mesh)
            .cloned()
            .collect();
        self.pick_job
            .want(pick.id(), "describing the picked vertex", ctx, move || {
                super::picking::describe(&scene, &diagnostics, &*frames, &pick)
            });
    }

    /// Back to the whole scene: no focus, no pan, the default distance.
    pub(crate) fn fit_scene(&mut self) {
        self.orbit.focus = None;
        self.orbit.pan = Vec3::ZERO;
        self.orbit.distance = Orbit::default().distance;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_focus_fits_however_narrow_the_view() {
        let focus = Bounds {
            min: Vec3::new(-3.0, 0.0, -1.0),
            max: Vec3::new(5.0, 1.0, 2.0),
        };
        let orbit = Orbit::default();
        let r = focus.radius();
        let fov_y = 45f32.to_radians();
        for aspect in [0.2, 0.5, 0.8, 1.0, 1.6, 3.0] {
            let c = orbit.camera(focus, aspect);
            let d = (c.eye - focus.center()).length();
            // The narrower half-angle of the frustum.
            let half_y = fov_y * 0.5;
            let half = half_y.min((half_y.tan() * aspect).atan());
            // The bounding sphere is inside when every side plane is at least r away from
            // its centre, with the vertical margin of the default distance.
            let margin = orbit.distance * half_y.sin();
            assert!(
                d * half.sin() >= r * margin * (1.0 - 1e-5),
                "aspect {aspect}: {d} from the centre, radius {r}"
            );
            assert!(margin > 1.0);
        }
    }

    #[test]
    fn a_focused_camera_still_sees_the_whole_scene_in_depth() {
        let scene = Bounds {
            min: Vec3::splat(-10.0),
            max: Vec3::splat(10.0),
        };
        let small = Bounds {
            min: Vec3::splat(-0.01),
            max: Vec3::splat(0.01),
        };
        let orbit = Orbit {
            focus: Some(small),
            ..Default::default()
        };
        let c = orbit.camera(scene, 2.0);
        assert!((c.target - small.center()).length() < 1e-6);
        let d = (c.eye - scene.center()).length();
        assert!(c.near <= (d - scene.radius()).max(c.near) && c.far >= d + scene.radius() - 1e-3);
        assert!(c.near > 0.0);
        // The projection puts the focus in the middle of the screen.
        let rect = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(200.0, 100.0));
        let p = project(c.projection(2.0) * c.view(), rect, small.center()).expect("in front");
        assert!(
            (p.x - 100.0).abs() < 1e-3 && (p.y - 50.0).abs() < 1e-3,
            "{p:?}"
        );
    }
}
