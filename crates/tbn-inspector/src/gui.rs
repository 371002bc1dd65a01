//! The interactive inspector (first slice): eframe with the wgpu renderer; the 3D view is
//! drawn by `tbn-render` into its own target on egui's device and shown as an egui image.
//!
//! What it has: the renderer's views, with the comparison as a draggable split line (left
//! without, right with normal mapping), an orbit camera (drag to orbit, scroll to zoom),
//! T/B/N lines with per-axis toggles, length and density, green flip, vertex picking with
//! the frame's details, drag-and-drop of files, and the `tbn check` findings of the loaded
//! asset. `--screenshot` renders a few frames, saves the window and exits.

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
    /// The first view.
    pub view: View,
    /// Start with T/B/N lines for every n-th vertex.
    pub lines: Option<usize>,
    /// Time this many frames, print ms per frame and exit.
    pub bench_frames: Option<u32>,
    /// Open the texture panel.
    pub texture_panel: bool,
}

struct Viewport {
    renderer: Renderer,
    gpu: GpuScene,
    target: Option<(RenderTarget, egui::TextureId)>,
    /// The "without normal mapping" half of the live comparison.
    flat: Option<(RenderTarget, egui::TextureId)>,
    /// What the current upload was made for (view, tangents everywhere, method A, method B);
    /// `None` forces a new upload.
    uploaded_for: Option<UploadKey>,
}

/// The two methods of a comparison (A, reference B).
type ComparisonKey = (Option<tbn_core::TangentMethod>, tbn_core::TangentMethod);

/// One primitive's comparison: label, statistics, histogram over [`BINS`].
type ComparisonRow = (String, tbn_core::diagnostics::AngleStats, [usize; 6]);

type UploadKey = (
    View,
    bool,
    Option<tbn_core::TangentMethod>,
    tbn_core::TangentMethod,
);

/// The methods offered by the comparison, with their names.
const METHODS: [(tbn_core::TangentMethod, &str); 7] = [
    (tbn_core::TangentMethod::MikkTSpace, "mikktspace"),
    (
        tbn_core::TangentMethod::MikkTSpaceReference,
        "mikktspace-reference",
    ),
    (tbn_core::TangentMethod::Seed, "seed"),
    (
        tbn_core::TangentMethod::Lengyel(tbn_core::FaceWeighting::Uniform),
        "lengyel uniform",
    ),
    (
        tbn_core::TangentMethod::Lengyel(tbn_core::FaceWeighting::Area),
        "lengyel area",
    ),
    (
        tbn_core::TangentMethod::Lengyel(tbn_core::FaceWeighting::Angle),
        "lengyel angle",
    ),
    (tbn_core::TangentMethod::Basis, "basis"),
];

/// Upper bounds (degrees) of the comparison histogram's bins; the last is 180°.
const BINS: [f32; 6] = [0.01, 0.1, 1.0, 5.0, 30.0, 180.0];

fn method_name(m: Option<tbn_core::TangentMethod>) -> &'static str {
    match m {
        None => "as loaded (stored or policy)",
        Some(m) => METHODS.iter().find(|x| x.0 == m).map_or("?", |x| x.1),
    }
}

/// What a click on the 3D view found.
struct Pick {
    mesh: usize,
    primitive: usize,
    triangle: usize,
    vertex: u32,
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
    /// Position of the comparison's split line, 0..1 from the left.
    split: f32,
    dragging_split: bool,
    pick: Option<Pick>,
    /// (frames to time, frames seen, start of timing).
    bench: Option<(u32, u32, Option<std::time::Instant>)>,
    /// Method comparison: A (`None`: the tangents as loaded, stored or by the policy) and B.
    cmp_a: Option<tbn_core::TangentMethod>,
    cmp_b: tbn_core::TangentMethod,
    /// Per primitive: label, statistics and the histogram of corner angles, for (A, B).
    cmp_result: Option<(ComparisonKey, Vec<ComparisonRow>)>,
    texture_panel: bool,
    /// Which primitive (position in `Scene::primitives()`) the texture panel shows.
    texture_primitive: usize,
    texture_zoom: f32,
    /// Decoded images: the egui texture and the pixels, by image index.
    textures: std::collections::HashMap<usize, (egui::TextureHandle, image::RgbaImage)>,
    bench_result: Arc<Mutex<Option<f64>>>,
}

/// Makes `slot` a `w`×`h` target registered with egui (re-registering the same texture id
/// when it is resized).
fn fit_target(
    slot: &mut Option<(RenderTarget, egui::TextureId)>,
    renderer: &Renderer,
    state: &eframe::egui_wgpu::RenderState,
    w: u32,
    h: u32,
) {
    if slot
        .as_ref()
        .is_some_and(|(t, _)| t.width == w && t.height == h)
    {
        return;
    }
    let target = renderer.target(w, h);
    let view = target.display_view();
    let mut egui_renderer = state.renderer.write();
    let filter = eframe::wgpu::FilterMode::Linear;
    let id = match slot.take() {
        Some((_, id)) => {
            egui_renderer.update_egui_texture_from_wgpu_texture(&state.device, &view, filter, id);
            id
        }
        None => egui_renderer.register_native_texture(&state.device, &view, filter),
    };
    *slot = Some((target, id));
}

/// Möller–Trumbore: distance along the ray to the triangle, if it is hit in front.
fn hit(origin: glam::Vec3, dir: glam::Vec3, p: [glam::Vec3; 3]) -> Option<f32> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let h = dir.cross(e2);
    let a = e1.dot(h);
    if a.abs() < 1e-12 {
        return None;
    }
    let f = 1.0 / a;
    let s = origin - p[0];
    let u = f * s.dot(h);
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = f * dir.dot(q);
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = f * e2.dot(q);
    (t > 0.0).then_some(t)
}

impl Inspector {
    /// The nearest triangle under the ray, and its corner closest to the hit point.
    fn pick_at(&self, origin: glam::Vec3, dir: glam::Vec3) -> Option<Pick> {
        let mut best: Option<(f32, Pick)> = None;
        for inst in &self.scene.instances {
            let Some(mesh) = self.scene.meshes.get(inst.mesh) else {
                continue;
            };
            for mp in &mesh.primitives {
                let prim = &mp.primitive;
                for (t, tri) in prim.indices.chunks_exact(3).enumerate() {
                    let p = [0, 1, 2].map(|k| {
                        inst.transform
                            .transform_point3(prim.positions[tri[k] as usize])
                    });
                    if let Some(d) = hit(origin, dir, p)
                        && best.as_ref().is_none_or(|(bd, _)| d < *bd)
                    {
                        let at = origin + dir * d;
                        let k = (0..3)
                            .min_by(|&a, &b| (p[a] - at).length().total_cmp(&(p[b] - at).length()))
                            .unwrap_or(0);
                        best = Some((
                            d,
                            Pick {
                                mesh: inst.mesh,
                                primitive: mp.index,
                                triangle: t,
                                vertex: tri[k],
                            },
                        ));
                    }
                }
            }
        }
        best.map(|(_, p)| p)
    }

    /// The panel of the picked vertex: its attributes, its frame with the policy's method
    /// and with the MikkTSpace reference, and whether its corners disagree.
    fn pick_panel(&self, ui: &mut egui::Ui) {
        let Some(pick) = &self.pick else {
            ui.label("Click the model to pick a vertex.");
            return;
        };
        let Some(mp) = self
            .scene
            .meshes
            .get(pick.mesh)
            .and_then(|m| m.primitives.iter().find(|p| p.index == pick.primitive))
        else {
            return;
        };
        let prim = &mp.primitive;
        let v = pick.vertex as usize;
        ui.strong(format!(
            "mesh {} primitive {} triangle {} vertex {v}",
            pick.mesh, pick.primitive, pick.triangle
        ));
        let f3 = |x: glam::Vec3| format!("({:.4}, {:.4}, {:.4})", x.x, x.y, x.z);
        ui.label(format!("position {}", f3(prim.positions[v])));
        ui.label(format!("normal {}", f3(prim.normals[v])));
        if let Some(uv) = prim.uvs(0) {
            ui.label(format!("uv ({:.4}, {:.4})", uv[v].x, uv[v].y));
        }
        if let Some(t) = &prim.tangents {
            let t = t[v];
            ui.label(format!("stored T {} w {:+}", f3(t.truncate()), t.w));
        }
        let options = tbn_core::TangentOptions::new(tbn_core::TangentMethod::MikkTSpaceReference);
        match tbn_core::generate(prim, &options) {
            Ok(f) => {
                let corners: Vec<glam::Vec4> = prim
                    .indices
                    .iter()
                    .enumerate()
                    .filter(|&(_, &i)| i as usize == v)
                    .map(|(c, _)| f.corner(c))
                    .collect();
                let t = f.per_original_vertex()[v];
                let b = prim.normals[v].cross(t.truncate()) * t.w;
                ui.label(format!("MikkTSpace T {} w {:+}", f3(t.truncate()), t.w));
                ui.label(format!("MikkTSpace B {}", f3(b)));
                let distinct = {
                    let mut d: Vec<[u32; 4]> = corners
                        .iter()
                        .map(|c| c.to_array().map(f32::to_bits))
                        .collect();
                    d.sort_unstable();
                    d.dedup();
                    d.len()
                };
                ui.label(format!(
                    "{} corners, {} distinct frames{}",
                    corners.len(),
                    distinct,
                    if distinct > 1 {
                        " — the vertex is split"
                    } else {
                        ""
                    }
                ));
                if let Some(stored) = &prim.tangents {
                    let a = tbn_core::diagnostics::angle_deg(stored[v].truncate(), t.truncate());
                    ui.label(format!(
                        "stored vs MikkTSpace: {a:.4}°, w {}",
                        if stored[v].w == t.w {
                            "agrees"
                        } else {
                            "DIFFERS"
                        }
                    ));
                }
            }
            Err(e) => {
                ui.label(format!("no MikkTSpace frame: {e}"));
            }
        }
    }

    /// Replaces the scene by a dropped file.
    fn open(&mut self, path: &std::path::Path) {
        match tbn_core::loaders::load(path) {
            Ok(scene) => {
                self.diagnostics = tbn_core::diagnostics::examine_scene(&scene);
                self.scene = scene;
                self.title = path.display().to_string();
                self.pick = None;
                self.error = None;
                self.cmp_result = None;
                self.textures.clear();
                if let Some(vp) = &mut self.viewport {
                    vp.uploaded_for = None;
                }
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// The normal map of one primitive with its UV layout drawn over it: triangles of
    /// positive UV orientation in white, mirrored ones (negative, w = −1) in red, zero-area
    /// ones in yellow, any UV outside [0, 1] in orange. Hovering a texel shows its raw value,
    /// the decoded vector, its length before normalisation and its angle from +Z.
    fn texture_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Normal map and UVs");
        let mapped: Vec<(usize, usize, usize, usize)> = self
            .scene
            .primitives()
            .enumerate()
            .filter_map(|(k, (m, p))| {
                let n = self.scene.material_of(&p.primitive)?.normal_texture?;
                Some((k, m, p.index, n.texture.image))
            })
            .collect();
        if mapped.is_empty() {
            ui.label("No primitive has a normal texture.");
            return;
        }
        if !mapped.iter().any(|x| x.0 == self.texture_primitive) {
            self.texture_primitive = mapped[0].0;
        }
        egui::ComboBox::from_label("Primitive")
            .selected_text(format!("#{}", self.texture_primitive))
            .show_ui(ui, |ui| {
                for &(k, m, p, _) in &mapped {
                    ui.selectable_value(
                        &mut self.texture_primitive,
                        k,
                        format!("#{k}: mesh {m} primitive {p}"),
                    );
                }
            });
        ui.add(
            egui::Slider::new(&mut self.texture_zoom, 0.1..=64.0)
                .logarithmic(true)
                .text("zoom"),
        );
        let Some(&(_, mesh, prim_index, image_index)) =
            mapped.iter().find(|x| x.0 == self.texture_primitive)
        else {
            return;
        };
        if !self.textures.contains_key(&image_index) {
            let Some(img) = self.scene.images.get(image_index) else {
                return;
            };
            match img.decode() {
                Ok(decoded) => {
                    let rgba = decoded.to_rgba8();
                    let colour = egui::ColorImage::from_rgba_unmultiplied(
                        [rgba.width() as usize, rgba.height() as usize],
                        rgba.as_raw(),
                    );
                    let handle = ui.ctx().load_texture(
                        format!("normal map {image_index}"),
                        colour,
                        egui::TextureOptions::NEAREST,
                    );
                    self.textures.insert(image_index, (handle, rgba));
                }
                Err(e) => {
                    ui.colored_label(egui::Color32::from_rgb(230, 80, 60), e.to_string());
                    return;
                }
            }
        }
        let Some((handle, rgba)) = self.textures.get(&image_index) else {
            return;
        };
        let Some(prim) = self
            .scene
            .meshes
            .get(mesh)
            .and_then(|m| m.primitives.iter().find(|p| p.index == prim_index))
            .map(|p| &p.primitive)
        else {
            return;
        };
        let (w, h) = (rgba.width() as f32, rgba.height() as f32);
        let size = egui::vec2(w, h) * self.texture_zoom.max(0.1) * (360.0 / w.max(h));
        let mut hover_text = None;
        egui::ScrollArea::both().max_height(ui.available_height() - 80.0).show(ui, |ui| {
            let response = ui.add(egui::Image::new((handle.id(), size)).sense(egui::Sense::hover()));
            let rect = response.rect;
            let convention = prim.uv_convention;
            // Image space: x = u, y = v for glTF (top-left origin), y = 1 − v for OBJ.
            let to_screen = |uv: glam::Vec2| {
                let y = match convention {
                    tbn_core::UvConvention::TopLeft => uv.y,
                    tbn_core::UvConvention::BottomLeft => 1.0 - uv.y,
                };
                rect.min + egui::vec2(uv.x * rect.width(), y * rect.height())
            };
            if let Some(uvs) = prim.uvs(0) {
                let painter = ui.painter_at(rect);
                // Beyond this many triangles the overlay is skipped (it is redrawn every frame).
                const MAX: usize = 40_000;
                for tri in prim.indices.chunks_exact(3).take(MAX) {
                    let t = [0, 1, 2].map(|k| uvs[tri[k] as usize]);
                    let v_up = t.map(|uv| convention.to_v_up(uv));
                    let area = (v_up[1] - v_up[0]).perp_dot(v_up[2] - v_up[0]);
                    let outside = t.iter().any(|uv| uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0);
                    let colour = if area == 0.0 {
                        egui::Color32::from_rgb(255, 220, 0)
                    } else if outside {
                        egui::Color32::from_rgb(255, 140, 0)
                    } else if area < 0.0 {
                        egui::Color32::from_rgb(255, 60, 60)
                    } else {
                        egui::Color32::from_rgba_unmultiplied(255, 255, 255, 110)
                    };
                    let p = t.map(to_screen);
                    for k in 0..3 {
                        painter.line_segment([p[k], p[(k + 1) % 3]], egui::Stroke::new(1.0, colour));
                    }
                }
                // The picked triangle, if it belongs to this primitive.
                if let Some(pick) = &self.pick
                    && pick.mesh == mesh
                    && pick.primitive == prim_index
                    && let Some(tri) = prim.indices.chunks_exact(3).nth(pick.triangle)
                {
                    let p = [0, 1, 2].map(|k| to_screen(uvs[tri[k] as usize]));
                    for k in 0..3 {
                        painter.line_segment([p[k], p[(k + 1) % 3]], egui::Stroke::new(2.5, egui::Color32::from_rgb(0, 230, 255)));
                    }
                    painter.circle_filled(to_screen(uvs[pick.vertex as usize]), 4.0, egui::Color32::from_rgb(0, 230, 255));
                }
            }
            if let Some(pos) = response.hover_pos() {
                let fx = ((pos.x - rect.left()) / rect.width() * w).floor();
                let fy = ((pos.y - rect.top()) / rect.height() * h).floor();
                if fx >= 0.0 && fy >= 0.0 && fx < w && fy < h {
                    let px = rgba.get_pixel(fx as u32, fy as u32).0;
                    // Linear data, decoded from [0, 1] to [−1, 1]; green up unless flipped.
                    let mut n = glam::Vec3::new(px[0] as f32, px[1] as f32, px[2] as f32) / 255.0 * 2.0
                        - glam::Vec3::ONE;
                    if self.flip_green {
                        n.y = -n.y;
                    }
                    let len = n.length();
                    let angle = n.normalize_or_zero().z.clamp(-1.0, 1.0).acos().to_degrees();
                    hover_text = Some(format!(
                        "texel ({fx}, {fy}): rgb ({}, {}, {})\ndecoded ({:.3}, {:.3}, {:.3}), length {len:.3} before normalising, {angle:.1}° from +Z",
                        px[0], px[1], px[2], n.x, n.y, n.z
                    ));
                }
            }
        });
        ui.label(hover_text.unwrap_or_else(|| "Hover a texel to decode it.".to_owned()));
        ui.label("UVs: white = normal, red = mirrored (w = −1), yellow = zero area, orange = outside [0, 1].");
    }

    /// Per-corner angles between A and B on every primitive that has UVs.
    fn compare_methods(&self) -> Vec<ComparisonRow> {
        use tbn_core::diagnostics::{AngleStats, angle_deg};
        let mut out = Vec::new();
        for (m, p) in self.scene.primitives() {
            let prim = &p.primitive;
            if prim.uv_sets.is_empty() {
                continue;
            }
            let a_frames: Option<Vec<glam::Vec4>> = match self.cmp_a {
                None => {
                    let d = tbn_core::policy::decide(
                        &self.scene,
                        prim,
                        tbn_core::policy::TangentPolicy::Auto,
                    );
                    match tbn_core::policy::resolve(prim, &d) {
                        Ok(tbn_core::policy::Resolved::Stored(t)) => {
                            Some(prim.indices.iter().map(|&i| t[i as usize]).collect())
                        }
                        Ok(tbn_core::policy::Resolved::Generated(f)) => {
                            Some((0..prim.indices.len()).map(|c| f.corner(c)).collect())
                        }
                        _ => None,
                    }
                }
                Some(method) => tbn_core::generate(prim, &tbn_core::TangentOptions::new(method))
                    .ok()
                    .map(|f| (0..prim.indices.len()).map(|c| f.corner(c)).collect()),
            };
            let Some(a) = a_frames else { continue };
            let Ok(b) = tbn_core::generate(prim, &tbn_core::TangentOptions::new(self.cmp_b)) else {
                continue;
            };
            let stats = AngleStats::per_corner(a.len(), |c| a[c], |c| b.corner(c));
            let mut hist = [0usize; 6];
            for (c, t) in a.iter().enumerate() {
                let bt = b.corner(c);
                let deg = if t.w.signum() != bt.w.signum() {
                    180.0
                } else {
                    angle_deg(t.truncate(), bt.truncate())
                };
                let k = BINS
                    .iter()
                    .position(|&edge| deg < edge)
                    .unwrap_or(BINS.len() - 1);
                hist[k] += 1;
            }
            out.push((format!("mesh {m} primitive {}", p.index), stats, hist));
        }
        out
    }

    fn comparison_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Method comparison");
        let mut a = self.cmp_a;
        egui::ComboBox::from_label("A")
            .selected_text(method_name(a))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut a, None, method_name(None));
                for (m, name) in METHODS {
                    ui.selectable_value(&mut a, Some(m), name);
                }
            });
        let mut b = self.cmp_b;
        egui::ComboBox::from_label("B (reference)")
            .selected_text(method_name(Some(b)))
            .show_ui(ui, |ui| {
                for (m, name) in METHODS {
                    ui.selectable_value(&mut b, m, name);
                }
            });
        self.cmp_a = a;
        self.cmp_b = b;
        ui.label("The method-diff view shows the per-vertex angle in 3D.");
        let key = (self.cmp_a, self.cmp_b);
        if self.cmp_result.as_ref().is_none_or(|(k, _)| *k != key) {
            self.cmp_result = Some((key, self.compare_methods()));
        }
        let Some((_, rows)) = &self.cmp_result else {
            return;
        };
        for (label, s, hist) in rows {
            ui.strong(label);
            ui.label(format!(
                "{} corners: w differs on {}; angle median {:.4}°, p99 {:.4}°, max {:.4}°; {:.1} % within 0.01°",
                s.corners,
                s.w_mismatches,
                s.median_deg,
                s.p99_deg,
                s.max_deg,
                100.0 * s.within_0_01_deg
            ));
            // Histogram: corners per angle bin (w mismatches count as 180°).
            let (rect, _) = ui.allocate_exact_size(
                egui::vec2(ui.available_width().min(360.0), 60.0),
                egui::Sense::hover(),
            );
            let painter = ui.painter_at(rect);
            let max = hist.iter().copied().max().unwrap_or(1).max(1) as f32;
            let bw = rect.width() / hist.len() as f32;
            for (k, &n) in hist.iter().enumerate() {
                let hgt = (n as f32 / max) * (rect.height() - 14.0);
                let x0 = rect.left() + k as f32 * bw;
                let bar = egui::Rect::from_min_max(
                    egui::pos2(x0 + 2.0, rect.bottom() - 14.0 - hgt),
                    egui::pos2(x0 + bw - 2.0, rect.bottom() - 14.0),
                );
                painter.rect_filled(bar, 0.0, egui::Color32::from_rgb(90, 150, 230));
                painter.text(
                    egui::pos2(x0 + bw / 2.0, rect.bottom()),
                    egui::Align2::CENTER_BOTTOM,
                    format!("<{}°", BINS[k]),
                    egui::FontId::proportional(9.0),
                    egui::Color32::GRAY,
                );
            }
        }
    }

    fn needs_tangents(&self) -> bool {
        self.view.needs_tangents() || self.lines_on
    }

    /// (Re)uploads the scene when the view's needs changed.
    fn ensure_upload(&mut self) {
        let key = (self.view, self.needs_tangents(), self.cmp_a, self.cmp_b);
        let Some(vp) = &mut self.viewport else { return };
        if vp.uploaded_for == Some(key) {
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
                vp.uploaded_for = Some(key);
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
        ui.checkbox(
            &mut self.texture_panel,
            "Texture panel (normal map + UV layout)",
        );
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
        ui.label(
            "Drag to orbit, scroll to zoom, click to pick; drop a .gltf/.glb/.obj to open it.",
        );
        if self.view == View::Compare {
            ui.label("Drag the split line: left without, right with normal mapping.");
        }
        ui.separator();
        self.comparison_ui(ui);
        ui.separator();
        ui.heading("Picked vertex");
        self.pick_panel(ui);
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
        fit_target(&mut vp.target, &vp.renderer, state, w, h);
        let live_compare = self.view == View::Compare;
        if live_compare {
            fit_target(&mut vp.flat, &vp.renderer, state, w, h);
        }
        let camera = Camera::orbit(vp.gpu.bounds, self.yaw, self.pitch, self.distance);
        let options = RenderOptions {
            // The live comparison renders both halves full size and splits them on screen.
            view: if live_compare { View::Lit } else { self.view },
            flip_green: self.flip_green,
            lines: self.lines_on.then_some(self.lines),
            diff_max_deg: vp.gpu.max_diff_deg.clamp(0.01, 180.0),
            ..Default::default()
        };
        let Some((target, id)) = &vp.target else {
            return;
        };
        vp.renderer.render(&vp.gpu, &camera, &options, target);
        let response = ui.add(egui::Image::new((*id, size)).sense(egui::Sense::click_and_drag()));
        let rect = response.rect;
        if live_compare && let Some((flat, flat_id)) = &vp.flat {
            let flat_options = RenderOptions {
                view: View::LitFlat,
                ..options
            };
            vp.renderer.render(&vp.gpu, &camera, &flat_options, flat);
            let x = rect.left() + rect.width() * self.split;
            let left = egui::Rect::from_min_max(rect.min, egui::pos2(x, rect.max.y));
            ui.painter().image(
                *flat_id,
                left,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(self.split, 1.0)),
                egui::Color32::WHITE,
            );
            ui.painter().line_segment(
                [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
                egui::Stroke::new(2.0, egui::Color32::from_rgb(240, 240, 240)),
            );
        }
        // Dragging near the split line moves it; elsewhere it orbits.
        if response.drag_started()
            && live_compare
            && let Some(p) = response.interact_pointer_pos()
        {
            self.dragging_split = (p.x - (rect.left() + rect.width() * self.split)).abs() < 8.0;
        }
        if response.drag_stopped() {
            self.dragging_split = false;
        }
        let d = response.drag_delta();
        if self.dragging_split {
            self.split = (self.split + d.x / rect.width().max(1.0)).clamp(0.0, 1.0);
        } else {
            self.yaw -= d.x * 0.01;
            self.pitch = (self.pitch + d.y * 0.01).clamp(-1.5, 1.5);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            self.distance = (self.distance * (1.0 - scroll * 0.002)).clamp(1.05, 50.0);
        }
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
        {
            let ndc = glam::Vec2::new(
                (p.x - rect.left()) / rect.width() * 2.0 - 1.0,
                1.0 - (p.y - rect.top()) / rect.height() * 2.0,
            );
            let inv = (camera.projection(rect.width() / rect.height().max(1.0)) * camera.view())
                .inverse();
            let near = inv.project_point3(ndc.extend(0.0));
            let far = inv.project_point3(ndc.extend(1.0));
            if let Some(dir) = (far - near).try_normalize() {
                self.pick = self.pick_at(near, dir);
            }
        }
    }
}

impl eframe::App for Inspector {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let dropped: Vec<PathBuf> = ui.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        if let Some(path) = dropped.first() {
            self.open(path);
        }
        egui::Panel::left("controls")
            .default_size(300.0)
            .show(ui, |ui| self.controls(ui));
        if self.texture_panel {
            egui::Panel::right("texture")
                .default_size(420.0)
                .show(ui, |ui| self.texture_ui(ui));
        }
        egui::CentralPanel::default().show(ui, |ui| self.view_3d(ui, frame));
        if let Some((n, seen, start)) = &mut self.bench {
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
            ui.ctx().request_repaint();
        }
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
    let (view, lines, texture_panel) = (launch.view, launch.lines, launch.texture_panel);
    let bench_result = Arc::new(Mutex::new(None));
    let app_bench_result = bench_result.clone();
    let bench = launch.bench_frames.map(|n| (n.max(1), 0, None));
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
                        flat: None,
                        uploaded_for: Some((
                            View::Lit,
                            false,
                            None,
                            tbn_core::TangentMethod::MikkTSpace,
                        )),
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
                view,
                yaw: 30f32.to_radians(),
                pitch: 20f32.to_radians(),
                distance: 2.8,
                flip_green: false,
                lines_on: lines.is_some(),
                lines: LineOptions {
                    every: lines.unwrap_or(1).max(1),
                    ..Default::default()
                },
                screenshot,
                frames: 0,
                saved: app_saved,
                split: 0.5,
                dragging_split: false,
                pick: None,
                bench,
                bench_result: app_bench_result,
                cmp_a: None,
                cmp_b: tbn_core::TangentMethod::MikkTSpace,
                cmp_result: None,
                texture_panel,
                texture_primitive: 0,
                texture_zoom: 1.0,
                textures: Default::default(),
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

#[cfg(test)]
mod tests {
    use super::hit;
    use glam::Vec3;

    #[test]
    fn ray_triangle_hits() {
        let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
        // Straight down onto the triangle from z = 2: distance 2.
        assert_eq!(hit(Vec3::new(0.25, 0.25, 2.0), -Vec3::Z, tri), Some(2.0));
        // Outside the triangle, behind the origin, and parallel: no hit.
        assert_eq!(hit(Vec3::new(0.9, 0.9, 2.0), -Vec3::Z, tri), None);
        assert_eq!(hit(Vec3::new(0.25, 0.25, 2.0), Vec3::Z, tri), None);
        assert_eq!(hit(Vec3::new(0.25, 0.25, 2.0), Vec3::X, tri), None);
    }
}
