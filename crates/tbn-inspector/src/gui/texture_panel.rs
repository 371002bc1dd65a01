//! The texture panel: one primitive's normal map (or base colour) with pan and zoom down to
//! single texels, the UV layout drawn over it ([`super::uv_overlay`]),
//! the decoded normal of every texel as an arrow when zoomed in, and per texel on hover:
//! the raw value, the decoded vector, its length before normalising and its angle from +Z.
//! Images are decoded, and their green convention guessed, on a background thread.

use std::collections::HashMap;
use std::sync::Arc;

use eframe::egui;
use tbn_core::normal_map_convention::{self, GreenGuess, NormalMapHints};
use tbn_core::texel::DecodedTexel;

use super::Inspector;
use super::jobs::{KeyedJob, Outcome};
use super::uv_overlay::{self, Layout};

/// A decoded image: the egui texture, its pixels, and for normal maps the convention hints.
pub(crate) struct Decoded {
    pub(crate) handle: egui::TextureHandle,
    pub(crate) rgba: Arc<image::RgbaImage>,
    pub(crate) hints: Option<NormalMapHints>,
}

/// What a decode job returns: pixels and hints, or why it failed.
pub(crate) type DecodeResult = Result<(Arc<image::RgbaImage>, Option<NormalMapHints>), String>;

/// An image as the panel shows it: as a normal map (with hints) or as a base colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct ImageUse {
    pub(crate) image: usize,
    pub(crate) normal: bool,
}

/// The texture panel's state. It belongs to one scene: a new scene starts a new one, so
/// nothing here outlives the images it names.
#[derive(Default)]
pub(crate) struct TexturePanel {
    /// Which primitive (position in `Scene::slots()` order) it shows.
    pub(crate) primitive: usize,
    decoded: HashMap<ImageUse, Decoded>,
    job: KeyedJob<ImageUse, DecodeResult>,
    error: Option<(ImageUse, String)>,
    /// How far the image is scrolled, points (its top-left corner is this far up and left
    /// of the viewport's).
    pan: egui::Vec2,
    /// The rasterised UV layout of a large primitive.
    pub(crate) overlay: Option<(uv_overlay::OverlayKey, egui::TextureHandle)>,
}

impl TexturePanel {
    /// A decode is running.
    pub(crate) fn busy(&self) -> bool {
        self.job.is_running()
    }

    /// Abandons a running decode (nothing shows it).
    pub(crate) fn cancel(&mut self) {
        self.job.cancel();
    }
}

/// The longest text [`texel_text`] writes, to make room for it.
const LONGEST_HOVER: &str = "texel (8191, 8191): rgb (255, 255, 255)\ndecoded (-1.000, -1.000, -1.000), \
                             length 1.732 before normalising, 180.0° from +Z";

/// The height of `text` in body type wrapped to `ui`'s width, points.
fn wrapped_height(ui: &egui::Ui, text: &str) -> f32 {
    egui::WidgetText::from(text)
        .into_galley(
            ui,
            Some(egui::TextWrapMode::Wrap),
            ui.available_width(),
            egui::TextStyle::Body,
        )
        .size()
        .y
}

/// Texels must be at least this many points wide to get an arrow.
const ARROW_TEXEL_POINTS: f32 = 12.0;

/// One primitive the panel can show.
#[derive(Clone, Copy)]
struct Choice {
    /// Position in `Scene::slots()` order.
    position: usize,
    mesh: usize,
    slot: usize,
    /// The primitive's index in the file.
    file_index: usize,
    image: usize,
}

impl Inspector {
    /// The primitives the panel can show: those whose material has the chosen texture.
    fn texture_choices(&self) -> Vec<Choice> {
        let base = self.settings.texture_base_colour;
        self.scene
            .slots()
            .enumerate()
            .filter_map(|(position, (mesh, slot, p))| {
                let material = self.scene.material_of(&p.primitive)?;
                let image = if base {
                    material.base_color_texture?.image
                } else {
                    material.normal_texture?.texture.image
                };
                Some(Choice {
                    position,
                    mesh,
                    slot,
                    file_index: p.index,
                    image,
                })
            })
            .collect()
    }

    pub(crate) fn texture_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Texture and UVs");
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.settings.texture_base_colour, false, "Normal map");
            ui.selectable_value(&mut self.settings.texture_base_colour, true, "Base colour");
        });
        let Some(choice) = self.choose_primitive(ui) else {
            return;
        };
        ui.horizontal(|ui| {
            ui.add(
                egui::Slider::new(&mut self.settings.texture_zoom, 0.1..=128.0)
                    .logarithmic(true)
                    .text("zoom"),
            );
            if ui.button("Fit").clicked() {
                self.settings.texture_zoom = 1.0;
                self.panel.pan = egui::Vec2::ZERO;
            }
        });
        ui.checkbox(
            &mut self.settings.texel_arrows,
            "Arrows of decoded normals (zoomed in)",
        );
        let image = ImageUse {
            image: choice.image,
            normal: !self.settings.texture_base_colour,
        };
        if !self.decode_ready(ui, image) {
            return;
        }
        let overlay = self.raster_overlay(ui.ctx(), choice.mesh, choice.slot, image.normal);
        let Some(decoded) = self.panel.decoded.get(&image) else {
            return;
        };
        if let Some(h) = &decoded.hints {
            hints_ui(ui, h, self.settings.flip_green, self.settings.two_channel);
        }
        let rgba = decoded.rgba.clone();
        let handle = decoded.handle.id();
        let hints = decoded.hints.clone();
        self.texture_view(ui, choice, image, &rgba, handle, hints.as_ref(), overlay);
    }

    /// The primitive combo box; `None` (and a note) when no primitive has the texture.
    fn choose_primitive(&mut self, ui: &mut egui::Ui) -> Option<Choice> {
        let choices = self.texture_choices();
        if choices.is_empty() {
            // Nothing to show: a decode still running is abandoned.
            self.panel.cancel();
            ui.label(if self.settings.texture_base_colour {
                "No primitive has a base colour texture."
            } else {
                "No primitive has a normal texture. Drop a PNG here to give the first primitive one."
            });
            return None;
        }
        if !choices.iter().any(|c| c.position == self.panel.primitive) {
            self.panel.primitive = choices[0].position;
        }
        egui::ComboBox::from_label("Primitive")
            .selected_text(format!("#{}", self.panel.primitive))
            .show_ui(ui, |ui| {
                for c in &choices {
                    ui.selectable_value(
                        &mut self.panel.primitive,
                        c.position,
                        format!(
                            "#{}: mesh {} primitive {}",
                            c.position, c.mesh, c.file_index
                        ),
                    );
                }
            });
        choices
            .into_iter()
            .find(|c| c.position == self.panel.primitive)
    }

    /// The image in its own viewport, panned and zoomed, with the layout over it.
    #[allow(clippy::too_many_arguments)]
    fn texture_view(
        &mut self,
        ui: &mut egui::Ui,
        choice: Choice,
        image: ImageUse,
        rgba: &image::RgbaImage,
        handle: egui::TextureId,
        hints: Option<&NormalMapHints>,
        overlay: Option<egui::TextureHandle>,
    ) {
        let (w, h) = (rgba.width() as f32, rgba.height() as f32);
        let flip_green = self.settings.flip_green;
        // The viewport: drag to pan, wheel (or ctrl + wheel, or a pinch) to zoom around the
        // pointer, so the texel under it stays put.
        // Below it: the hover text (at its longest) and the legend, as they wrap here.
        let below = wrapped_height(ui, LONGEST_HOVER)
            + wrapped_height(ui, uv_overlay::LEGEND)
            + 2.0 * ui.spacing().item_spacing.y;
        let view_size = egui::vec2(
            ui.available_width(),
            (ui.available_height() - below).max(120.0),
        );
        let (viewport, response) = ui.allocate_exact_size(view_size, egui::Sense::click_and_drag());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Image, true, "texture"));
        self.pan_and_zoom(ui, &response, viewport);
        // Zoom 1 fits the image in 360 points, or in a narrower panel's width.
        let fit = viewport.width().clamp(1.0, 360.0) / w.max(h);
        let size = egui::vec2(w, h) * self.settings.texture_zoom.max(0.1) * fit;
        // Keep some of the image in view.
        let most = (size - egui::vec2(32.0, 32.0)).max(egui::Vec2::ZERO);
        let least = (egui::vec2(32.0, 32.0) - viewport.size()).min(most);
        self.panel.pan = self.panel.pan.clamp(least, most);
        let rect = egui::Rect::from_min_size(viewport.min - self.panel.pan, size);
        let painter = ui.painter_at(viewport);
        painter.rect_filled(viewport, 0.0, egui::Color32::from_gray(16));
        painter.image(
            handle,
            rect,
            egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
            egui::Color32::WHITE,
        );
        let texel = rect.width() / w;
        if self.settings.texel_arrows && image.normal && texel >= ARROW_TEXEL_POINTS {
            draw_arrows(&painter, viewport, rect, rgba, flip_green);
        }
        if let Some(mp) = self
            .scene
            .meshes
            .get(choice.mesh)
            .and_then(|m| m.primitives.get(choice.slot))
        {
            let seams = self.seam_uv_segments(choice.mesh, choice.slot);
            let layout = Layout {
                seams: &seams,
                primitive: &mp.primitive,
                material: self.scene.material_of(&mp.primitive),
                diagnostics: self
                    .diagnostics
                    .iter()
                    .find(|d| d.mesh == choice.mesh && d.primitive == mp.index),
                pick: self
                    .pick
                    .as_ref()
                    .filter(|p| p.mesh == choice.mesh && p.slot == choice.slot),
                normal: image.normal,
                hints: hints.filter(|_| image.normal),
                overlay: overlay.as_ref(),
            };
            uv_overlay::paint(&painter, viewport, rect, texel, &layout);
        }
        let hover = response
            .hover_pos()
            .and_then(|pos| texel_text(rgba, rect, pos, image.normal, flip_green));
        ui.label(hover.unwrap_or_else(|| "Hover a texel to decode it.".to_owned()));
        ui.label(uv_overlay::LEGEND);
    }

    /// Drag pans; the wheel (or a pinch) zooms around the pointer.
    fn pan_and_zoom(&mut self, ui: &egui::Ui, response: &egui::Response, viewport: egui::Rect) {
        if response.dragged() {
            self.panel.pan -= response.drag_delta();
        }
        if let Some(pos) = response.hover_pos() {
            let (wheel, pinch) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            let factor = pinch * (wheel * 0.002).exp();
            if factor != 1.0 {
                let old = self.settings.texture_zoom.max(0.1);
                let new = (old * factor).clamp(0.1, 128.0);
                let p = pos - viewport.min;
                self.panel.pan = (self.panel.pan + p) * (new / old) - p;
                self.settings.texture_zoom = new;
            }
        }
    }

    /// The rasterised UV layout of a large primitive, made once per primitive and texture
    /// slot (`None` for a small one, drawn as lines).
    fn raster_overlay(
        &mut self,
        ctx: &egui::Context,
        mesh: usize,
        slot: usize,
        normal: bool,
    ) -> Option<egui::TextureHandle> {
        let mp = self.scene.meshes.get(mesh)?.primitives.get(slot)?;
        let key = uv_overlay::OverlayKey { mesh, slot, normal };
        if let Some((k, handle)) = &self.panel.overlay
            && *k == key
        {
            return Some(handle.clone());
        }
        let diagnostics = self
            .diagnostics
            .iter()
            .find(|d| d.mesh == mesh && d.primitive == mp.index);
        let handle = uv_overlay::raster(ctx, &self.scene, &mp.primitive, diagnostics, normal)?;
        self.panel.overlay = Some((key, handle.clone()));
        Some(handle)
    }

    /// Starts decoding `image` unless it is decoded or decoding; true when it is ready.
    fn decode_ready(&mut self, ui: &mut egui::Ui, image: ImageUse) -> bool {
        if self.panel.decoded.contains_key(&image) {
            return true;
        }
        match self.panel.job.poll() {
            Outcome::Nothing => {}
            Outcome::Done(key, Ok((rgba, hints))) => {
                let colour = egui::ColorImage::from_rgba_unmultiplied(
                    [rgba.width() as usize, rgba.height() as usize],
                    rgba.as_raw(),
                );
                let handle = ui.ctx().load_texture(
                    format!("image {}", key.image),
                    colour,
                    egui::TextureOptions::NEAREST,
                );
                let decoded = Decoded {
                    handle,
                    rgba,
                    hints,
                };
                self.panel.decoded.insert(key, decoded);
                if key == image {
                    return true;
                }
            }
            Outcome::Done(key, Err(e)) => self.panel.error = Some((key, e)),
            Outcome::Lost(key) => {
                self.panel.error = Some((key, "the decoder failed".to_owned()));
            }
        }
        if let Some((k, e)) = &self.panel.error
            && *k == image
        {
            ui.colored_label(
                egui::Color32::from_rgb(230, 80, 60),
                format!("cannot show image {}: {e}", image.image),
            );
            return false;
        }
        let Some(img) = self.scene.images.get(image.image).cloned() else {
            ui.label(format!(
                "the material names image {}, which the scene lacks",
                image.image
            ));
            return false;
        };
        let what = format!("decoding {}", img.name.as_deref().unwrap_or("the image"));
        // Asking for another image abandons a decode of the previous one.
        self.panel
            .job
            .want(image, what, ui.ctx(), move || -> DecodeResult {
                let rgba = img.decode().map_err(|e| e.to_string())?.to_rgba8();
                let hints = image
                    .normal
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
        ui.horizontal(|ui| {
            ui.spinner();
            if let Some(label) = self.panel.job.label() {
                ui.label(label);
            }
        });
        false
    }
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
            let p = rgba.get_pixel(x, y).0;
            let n = DecodedTexel::read([p[0], p[1], p[2]], flip_green, false).vector();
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
    let n = DecodedTexel::read([px[0], px[1], px[2]], flip_green, false).vector();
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
