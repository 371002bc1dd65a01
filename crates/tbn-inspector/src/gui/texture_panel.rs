//! The texture panel: one primitive's normal map (or base colour) with pan and zoom down to
//! single texels, the UV layout drawn over it — seams, mirrored triangles (w = −1),
//! zero-area and out-of-[0, 1] triangles, the picked triangle and its island — the decoded
//! normal of every texel as an arrow when zoomed in, and per texel on hover: the raw value,
//! the decoded vector, its length before normalising and its angle from +Z. Images are
//! decoded, and their green convention guessed, on a background thread.

use std::sync::Arc;

use eframe::egui;
use tbn_core::normal_map_convention::{self, GreenGuess, NormalMapHints, TILE};

use super::jobs::{Job, Poll};
use super::{Inspector, uv_overlay};

/// A decoded image: the egui texture, its pixels, and for normal maps the convention hints.
pub(crate) struct Decoded {
    pub(crate) handle: egui::TextureHandle,
    pub(crate) rgba: Arc<image::RgbaImage>,
    pub(crate) hints: Option<NormalMapHints>,
}

/// What a decode job returns: pixels and hints, or why it failed.
pub(crate) type DecodeResult = Result<(Arc<image::RgbaImage>, Option<NormalMapHints>), String>;

/// Above this many triangles the zoomed-out UV layout is rasterised once
/// ([`uv_overlay`]) instead of drawn as lines every frame.
const VECTOR_TRIANGLES: usize = 20_000;
/// Zoomed in to at least this many points per texel, the visible triangles are drawn as
/// lines again (few are visible then).
const VECTOR_TEXEL_POINTS: f32 = 3.0;
/// At most this many triangles of the picked island are filled.
const MAX_FILLED: usize = 20_000;
/// Texels must be at least this many points wide to get an arrow.
const ARROW_TEXEL_POINTS: f32 = 12.0;

const PICK: egui::Color32 = egui::Color32::from_rgb(0, 230, 255);
const TILE_DOWN: egui::Color32 = egui::Color32::from_rgb(255, 0, 255);

impl Inspector {
    /// The primitives the panel can show: (position in `Scene::primitives()`, mesh, slot
    /// in the mesh, file index, image).
    fn texture_choices(&self) -> Vec<(usize, usize, usize, usize, usize)> {
        let base = self.settings.texture_base_colour;
        self.scene
            .meshes
            .iter()
            .enumerate()
            .flat_map(|(m, mesh)| {
                mesh.primitives
                    .iter()
                    .enumerate()
                    .map(move |(s, p)| (m, s, p))
            })
            .enumerate()
            .filter_map(|(k, (m, s, p))| {
                let material = self.scene.material_of(&p.primitive)?;
                let image = if base {
                    material.base_color_texture?.image
                } else {
                    material.normal_texture?.texture.image
                };
                Some((k, m, s, p.index, image))
            })
            .collect()
    }

    pub(crate) fn texture_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Texture and UVs");
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.settings.texture_base_colour, false, "Normal map");
            ui.selectable_value(&mut self.settings.texture_base_colour, true, "Base colour");
        });
        let choices = self.texture_choices();
        if choices.is_empty() {
            // Nothing to show: a decode still running is abandoned.
            self.texture_job = None;
            ui.label(if self.settings.texture_base_colour {
                "No primitive has a base colour texture."
            } else {
                "No primitive has a normal texture. Drop a PNG here to give the first primitive one."
            });
            return;
        }
        if !choices.iter().any(|x| x.0 == self.texture_primitive) {
            self.texture_primitive = choices[0].0;
        }
        egui::ComboBox::from_label("Primitive")
            .selected_text(format!("#{}", self.texture_primitive))
            .show_ui(ui, |ui| {
                for &(k, m, _, p, _) in &choices {
                    ui.selectable_value(
                        &mut self.texture_primitive,
                        k,
                        format!("#{k}: mesh {m} primitive {p}"),
                    );
                }
            });
        ui.horizontal(|ui| {
            ui.add(
                egui::Slider::new(&mut self.settings.texture_zoom, 0.1..=128.0)
                    .logarithmic(true)
                    .text("zoom"),
            );
            if ui.button("Fit").clicked() {
                self.settings.texture_zoom = 1.0;
                self.texture_pan = egui::Vec2::ZERO;
            }
        });
        ui.checkbox(
            &mut self.settings.texel_arrows,
            "Arrows of decoded normals (zoomed in)",
        );
        let Some(&(_, mesh, slot, _, image_index)) =
            choices.iter().find(|x| x.0 == self.texture_primitive)
        else {
            return;
        };
        let normal = !self.settings.texture_base_colour;
        if !self.decode_ready(ui, image_index, normal) {
            return;
        }
        let overlay = self.raster_overlay(ui.ctx(), mesh, slot, normal);
        let Some(decoded) = self.textures.get(&(image_index, normal)) else {
            return;
        };
        if let Some(h) = &decoded.hints {
            hints_ui(ui, h, self.settings.flip_green, self.settings.two_channel);
        }
        let Some(mp) = self
            .scene
            .meshes
            .get(mesh)
            .and_then(|m| m.primitives.get(slot))
        else {
            return;
        };
        let prim = &mp.primitive;
        let diagnostics = self
            .diagnostics
            .iter()
            .find(|d| d.mesh == mesh && d.primitive == mp.index);
        let rgba = &decoded.rgba;
        let (w, h) = (rgba.width() as f32, rgba.height() as f32);
        let mut hover_text = None;
        let pick = self
            .pick
            .as_ref()
            .filter(|p| p.mesh == mesh && p.slot == slot)
            .cloned();
        let flip_green = self.settings.flip_green;
        let arrows = self.settings.texel_arrows && normal;
        // The viewport: drag to pan, wheel (or ctrl + wheel, or a pinch) to zoom around the
        // pointer, so the texel under it stays put.
        let view_size = egui::vec2(
            ui.available_width(),
            (ui.available_height() - 90.0).max(120.0),
        );
        let (viewport, response) = ui.allocate_exact_size(view_size, egui::Sense::click_and_drag());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Image, true, "texture"));
        if response.dragged() {
            self.texture_pan -= response.drag_delta();
        }
        if let Some(pos) = response.hover_pos() {
            let (wheel, pinch) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            let factor = pinch * (wheel * 0.002).exp();
            if factor != 1.0 {
                let old = self.settings.texture_zoom.max(0.1);
                let new = (old * factor).clamp(0.1, 128.0);
                let p = pos - viewport.min;
                self.texture_pan = (self.texture_pan + p) * (new / old) - p;
                self.settings.texture_zoom = new;
            }
        }
        let size = egui::vec2(w, h) * self.settings.texture_zoom.max(0.1) * (360.0 / w.max(h));
        // Keep some of the image in view.
        let most = (size - egui::vec2(32.0, 32.0)).max(egui::Vec2::ZERO);
        let least = (egui::vec2(32.0, 32.0) - viewport.size()).min(most);
        self.texture_pan = self.texture_pan.clamp(least, most);
        let rect = egui::Rect::from_min_size(viewport.min - self.texture_pan, size);
        {
            let painter = ui.painter_at(viewport);
            painter.rect_filled(viewport, 0.0, egui::Color32::from_gray(16));
            painter.image(
                decoded.handle.id(),
                rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
            let convention = prim.uv_convention;
            // Image space, as the renderer samples it.
            let to_screen = |uv: glam::Vec2| {
                let p = crate::gui::uv_overlay::to_image(uv, convention);
                rect.min + egui::vec2(p.x * rect.width(), p.y * rect.height())
            };
            let texel = rect.width() / w;
            if arrows && texel >= ARROW_TEXEL_POINTS {
                draw_arrows(&painter, viewport, rect, rgba, flip_green);
            }
            if normal && let Some(hints) = &decoded.hints {
                // Tiles that read green-down, outlined.
                for t in hints.tiles.iter().filter(|t| t.green == GreenGuess::Down) {
                    let min = rect.min + egui::vec2(t.x as f32, t.y as f32) * texel;
                    let r = egui::Rect::from_min_size(min, egui::Vec2::splat(TILE as f32 * texel))
                        .intersect(rect);
                    painter.rect_stroke(
                        r,
                        0.0,
                        egui::Stroke::new(1.0, TILE_DOWN),
                        egui::StrokeKind::Inside,
                    );
                }
            }
            let uv_set = slot_uv_set(self.scene.material_of(prim), normal);
            if let Some(uvs) = prim.uvs(uv_set) {
                let tri = |t: usize| -> Option<[glam::Vec2; 3]> {
                    let i = prim.indices.get(3 * t..3 * t + 3)?;
                    Some(
                        [
                            uvs.get(i[0] as usize)?,
                            uvs.get(i[1] as usize)?,
                            uvs.get(i[2] as usize)?,
                        ]
                        .map(|x| *x),
                    )
                };
                let n_tri = prim.indices.len() / 3;
                let visible = viewport.intersect(rect);
                let seen = |p: &[egui::Pos2; 3]| {
                    let r = egui::Rect::from_points(p);
                    r.intersects(visible)
                };
                let colour = |c: uv_overlay::Rgba| {
                    egui::Color32::from_rgba_unmultiplied(c[0], c[1], c[2], c[3])
                };
                match &overlay {
                    // Zoomed out on a large layout: the rasterised overlay.
                    Some(handle) if texel < VECTOR_TEXEL_POINTS => {
                        painter.image(
                            handle.id(),
                            rect,
                            egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                            egui::Color32::WHITE,
                        );
                    }
                    // Otherwise the visible triangles as lines.
                    _ => {
                        for t in 0..n_tri {
                            let Some(uv) = tri(t) else { continue };
                            let p = uv.map(to_screen);
                            if !seen(&p) {
                                continue;
                            }
                            let c = colour(uv_overlay::triangle_colour(uv, convention));
                            painter.add(egui::Shape::closed_line(
                                p.to_vec(),
                                egui::Stroke::new(1.0, c),
                            ));
                        }
                        // UV seams, both sides, over the triangles.
                        if let Some(d) = diagnostics {
                            for &(t, k) in &d.seam_edges {
                                let Some(uv) = tri(t as usize) else { continue };
                                let (a, b) = (
                                    to_screen(uv[k as usize]),
                                    to_screen(uv[(k as usize + 1) % 3]),
                                );
                                if egui::Rect::from_two_pos(a, b).intersects(visible) {
                                    painter.line_segment(
                                        [a, b],
                                        egui::Stroke::new(2.0, colour(uv_overlay::SEAM)),
                                    );
                                }
                            }
                        }
                    }
                }
                // The picked triangle and its island.
                if let Some(pick) = &pick {
                    if let Some(d) = diagnostics
                        && let Some(&island) = d.triangle_island.get(pick.triangle)
                    {
                        let fill = egui::Color32::from_rgba_unmultiplied(0, 230, 255, 40);
                        for (t, _) in d
                            .triangle_island
                            .iter()
                            .enumerate()
                            .filter(|&(_, &i)| i == island)
                            .take(MAX_FILLED)
                        {
                            if let Some(uv) = tri(t) {
                                painter.add(egui::Shape::convex_polygon(
                                    uv.map(to_screen).to_vec(),
                                    fill,
                                    egui::Stroke::NONE,
                                ));
                            }
                        }
                    }
                    if let Some(uv) = tri(pick.triangle) {
                        let p = uv.map(to_screen);
                        for k in 0..3 {
                            painter
                                .line_segment([p[k], p[(k + 1) % 3]], egui::Stroke::new(2.5, PICK));
                        }
                    }
                    if let Some(uv) = uvs.get(pick.vertex as usize) {
                        painter.circle_filled(to_screen(*uv), 4.0, PICK);
                    }
                }
            }
            if let Some(pos) = response.hover_pos() {
                hover_text = texel_text(rgba, rect, pos, normal, flip_green);
            }
        }
        ui.label(hover_text.unwrap_or_else(|| "Hover a texel to decode it.".to_owned()));
        ui.label(
            "UVs: grey = normal, red = mirrored (w = −1), yellow = zero area, orange = outside [0, 1], \
             green = UV seam, cyan = picked triangle and its island, magenta = tiles that read green-down.",
        );
    }

    /// The rasterised UV layout of a primitive with more than [`VECTOR_TRIANGLES`]
    /// triangles (made once per scene generation, primitive and texture slot).
    fn raster_overlay(
        &mut self,
        ctx: &egui::Context,
        mesh: usize,
        slot: usize,
        normal: bool,
    ) -> Option<egui::TextureHandle> {
        let mp = self.scene.meshes.get(mesh)?.primitives.get(slot)?;
        let prim = &mp.primitive;
        if prim.indices.len() / 3 <= VECTOR_TRIANGLES {
            return None;
        }
        let key = (self.generation, mesh, slot, normal);
        if let Some((k, handle)) = &self.overlay
            && *k == key
        {
            return Some(handle.clone());
        }
        let uv_set = slot_uv_set(self.scene.material_of(prim), normal);
        let seams = self
            .diagnostics
            .iter()
            .find(|d| d.mesh == mesh && d.primitive == mp.index)
            .map(|d| d.seam_edges.as_slice())
            .unwrap_or_default();
        const SIDE: usize = 2048;
        let pixels = uv_overlay::rasterize(prim, uv_set, seams, SIDE, SIDE);
        let image = egui::ColorImage::from_rgba_unmultiplied([SIDE, SIDE], &pixels);
        let handle = ctx.load_texture("uv overlay", image, egui::TextureOptions::LINEAR);
        self.overlay = Some((key, handle.clone()));
        Some(handle)
    }

    /// Starts decoding `image` unless it is decoded or decoding; true when it is ready.
    fn decode_ready(&mut self, ui: &mut egui::Ui, image: usize, normal: bool) -> bool {
        let key = (image, normal);
        if self.textures.contains_key(&key) {
            return true;
        }
        // A decode started for another image (or an earlier scene) is abandoned.
        if self
            .texture_job
            .as_ref()
            .is_some_and(|(k, _)| *k != (self.generation, image, normal))
        {
            self.texture_job = None;
        }
        if let Some((k, job)) = &self.texture_job
            && *k == (self.generation, image, normal)
        {
            match job.poll() {
                Poll::Pending => {
                    ui.horizontal(|ui| {
                        ui.spinner();
                        ui.label(job.label());
                    });
                    return false;
                }
                Poll::Done(Ok((rgba, hints))) => {
                    let colour = egui::ColorImage::from_rgba_unmultiplied(
                        [rgba.width() as usize, rgba.height() as usize],
                        rgba.as_raw(),
                    );
                    let handle = ui.ctx().load_texture(
                        format!("image {image}"),
                        colour,
                        egui::TextureOptions::NEAREST,
                    );
                    self.textures.insert(
                        key,
                        Decoded {
                            handle,
                            rgba,
                            hints,
                        },
                    );
                    self.texture_job = None;
                    return true;
                }
                Poll::Done(Err(e)) => {
                    self.texture_error = Some((key, e));
                    self.texture_job = None;
                }
                Poll::Lost => {
                    self.texture_error = Some((key, "the decoder failed".to_owned()));
                    self.texture_job = None;
                }
            }
        }
        if let Some((k, e)) = &self.texture_error
            && *k == key
        {
            ui.colored_label(
                egui::Color32::from_rgb(230, 80, 60),
                format!("cannot show image {image}: {e}"),
            );
            return false;
        }
        if self.texture_job.is_none() {
            let Some(img) = self.scene.images.get(image).cloned() else {
                ui.label(format!(
                    "the material names image {image}, which the scene lacks"
                ));
                return false;
            };
            let what = format!("decoding {}", img.name.as_deref().unwrap_or("the image"));
            let job = Job::spawn(what, ui.ctx(), move || -> DecodeResult {
                let rgba = img.decode().map_err(|e| e.to_string())?.to_rgba8();
                let hints = normal
                    .then(|| {
                        normal_map_convention::examine(
                            rgba.width() as usize,
                            rgba.height() as usize,
                            rgba.as_raw(),
                        )
                    })
                    .flatten();
                Ok((Arc::new(rgba), hints))
            });
            self.texture_job = Some(((self.generation, image, normal), job));
        }
        ui.spinner();
        false
    }
}

/// The UV set the material's normal (or base colour) texture samples with; 0 without one.
fn slot_uv_set(material: Option<&tbn_core::Material>, normal: bool) -> usize {
    material
        .and_then(|m| {
            if normal {
                m.normal_texture.map(|n| n.texture.uv_set())
            } else {
                m.base_color_texture.map(|t| t.uv_set())
            }
        })
        .unwrap_or(0) as usize
}

/// The convention hints of a normal map, with what to do about them.
fn hints_ui(ui: &mut egui::Ui, h: &NormalMapHints, flip_green: bool, two_channel: bool) {
    let warn = egui::Color32::from_rgb(230, 180, 60);
    let (tiles_up, tiles_down) = h.tile_counts();
    let votes = format!(
        "{} cells vote green-up, {} green-down",
        h.votes_up, h.votes_down
    );
    match h.green {
        GreenGuess::Up if flip_green => {
            ui.colored_label(
                warn,
                format!(
                    "Reads green-up (OpenGL/glTF) but flip green is on: turn it off? ({votes})"
                ),
            );
        }
        GreenGuess::Down if !flip_green => {
            ui.colored_label(
                warn,
                format!("Looks green-down (DirectX): turn on flip green? ({votes})"),
            );
        }
        GreenGuess::Up => {
            ui.label(format!(
                "Reads green-up (OpenGL/glTF), as expected ({votes})."
            ));
        }
        GreenGuess::Down => {
            ui.label(format!(
                "Reads green-down (DirectX); flip green is on ({votes})."
            ));
        }
        GreenGuess::Unclear => {
            ui.label(format!(
                "Green convention unclear: flat or noisy map ({votes})."
            ));
        }
    }
    if h.mixed() {
        ui.colored_label(
            warn,
            format!(
                "Mixed conventions: {tiles_up} tiles read green-up and {tiles_down} green-down \
                 (outlined in magenta); a region may be flipped or mirrored."
            ),
        );
    }
    if h.two_channel && !two_channel {
        ui.colored_label(
            warn,
            "Blue is constant: a two-channel map? Turn on two-channel to rebuild z.",
        );
    }
    if h.negative_z > 0.01 && !h.two_channel {
        ui.colored_label(
            warn,
            format!(
                "{:.1} % of texels decode with z < 0: an object-space or height map?",
                100.0 * h.negative_z
            ),
        );
    }
}

/// One arrow per visible texel: the decoded normal's x and y, from the texel's centre.
fn draw_arrows(
    painter: &egui::Painter,
    clip: egui::Rect,
    rect: egui::Rect,
    rgba: &image::RgbaImage,
    flip_green: bool,
) {
    let (w, h) = (rgba.width(), rgba.height());
    let texel = rect.width() / w as f32;
    let visible = clip.intersect(rect);
    let x0 = (((visible.left() - rect.left()) / texel).floor().max(0.0)) as u32;
    let y0 = (((visible.top() - rect.top()) / texel).floor().max(0.0)) as u32;
    let x1 = ((((visible.right() - rect.left()) / texel).ceil()) as u32).min(w);
    let y1 = ((((visible.bottom() - rect.top()) / texel).ceil()) as u32).min(h);
    // At most a few thousand arrows: the visible window at ≥ 12 points per texel.
    for y in y0..y1 {
        for x in x0..x1 {
            let n = decode(rgba.get_pixel(x, y).0, flip_green);
            let centre = rect.min + egui::vec2(x as f32 + 0.5, y as f32 + 0.5) * texel;
            // +y (green up) points up the image, so the screen's y is negated.
            let tip = centre + egui::vec2(n.x, -n.y) * 0.5 * texel;
            painter.arrow(
                centre,
                tip - centre,
                egui::Stroke::new(1.0, egui::Color32::BLACK),
            );
        }
    }
}

/// A texel decoded from [0, 1] to [−1, 1] (linear data), green up unless flipped.
fn decode(px: [u8; 4], flip_green: bool) -> glam::Vec3 {
    let mut n =
        glam::Vec3::new(px[0] as f32, px[1] as f32, px[2] as f32) / 255.0 * 2.0 - glam::Vec3::ONE;
    if flip_green {
        // DirectX maps store −y.
        n.y = -n.y;
    }
    n
}

/// The hover line of the texel under `pos`.
fn texel_text(
    rgba: &image::RgbaImage,
    rect: egui::Rect,
    pos: egui::Pos2,
    normal: bool,
    flip_green: bool,
) -> Option<String> {
    let (w, h) = (rgba.width() as f32, rgba.height() as f32);
    let fx = ((pos.x - rect.left()) / rect.width() * w).floor();
    let fy = ((pos.y - rect.top()) / rect.height() * h).floor();
    if !(fx >= 0.0 && fy >= 0.0 && fx < w && fy < h) {
        return None;
    }
    let px = rgba.get_pixel(fx as u32, fy as u32).0;
    if !normal {
        return Some(format!(
            "texel ({fx}, {fy}): rgba ({}, {}, {}, {}) (sRGB)",
            px[0], px[1], px[2], px[3]
        ));
    }
    let n = decode(px, flip_green);
    let len = n.length();
    let angle = n.normalize_or_zero().z.clamp(-1.0, 1.0).acos().to_degrees();
    Some(format!(
        "texel ({fx}, {fy}): rgb ({}, {}, {})\ndecoded ({:.3}, {:.3}, {:.3}), length {len:.3} before normalising, {angle:.1}° from +Z",
        px[0], px[1], px[2], n.x, n.y, n.z
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texels_decode_linearly_and_green_flips() {
        // 128 → 0.0039 (not sRGB-converted), 255 → 1.
        let n = decode([128, 64, 255, 255], false);
        assert!((n.x - 0.00392).abs() < 1e-4 && (n.y + 0.498).abs() < 1e-3 && n.z == 1.0);
        assert_eq!(decode([128, 64, 255, 255], true).y, -n.y);
    }

    #[test]
    fn hover_text_names_the_texel_and_its_angle() {
        let mut img = image::RgbaImage::from_pixel(4, 2, image::Rgba([128, 128, 255, 255]));
        // (255, 128, 128) decodes to (1, 0.004, 0.004): 89.8° from +Z.
        img.put_pixel(3, 1, image::Rgba([255, 128, 128, 255]));
        let rect = egui::Rect::from_min_size(egui::pos2(10.0, 10.0), egui::vec2(40.0, 20.0));
        let t = texel_text(&img, rect, egui::pos2(45.0, 25.0), true, false).expect("inside");
        assert!(t.starts_with("texel (3, 1): rgb (255, 128, 128)"), "{t}");
        assert!(t.contains("89.8° from +Z"), "{t}");
        assert!(texel_text(&img, rect, egui::pos2(5.0, 25.0), true, false).is_none());
    }
}
