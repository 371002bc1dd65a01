//! The seam doctor's window over the 3D view: the tangents measured, the chains ranked
//! (coloured by their jump), and the clicked chain's numbers, cause and remedy, beside the
//! model, where they are seen. Closing it turns the seam doctor off.

use eframe::egui;

use super::Inspector;
use super::comparison::method_combo;
use super::seams_panel::{LISTED, SCALE_TOP_DEG, heat};

/// Height of the ranked list before it scrolls, points (the clicked chain's numbers
/// follow it).
const LIST_HEIGHT: f32 = 190.0;

/// The window's width, points.
const WIDTH: f32 = 330.0;

/// The window's title, also its name for screen readers (and kittest).
pub(crate) const TITLE: &str = "Seam doctor";

impl Inspector {
    /// Shows the window over `view` (the 3D view's rectangle) while the seam doctor is on.
    pub(super) fn seams_window(&mut self, ctx: &egui::Context, view: egui::Rect) {
        if !self.settings.seams {
            return;
        }
        let mut open = true;
        // Below the corner labels of the split and method-diff views.
        let corner = view.left_top() + egui::vec2(8.0, 28.0);
        egui::Window::new(TITLE)
            .open(&mut open)
            .pivot(egui::Align2::LEFT_TOP)
            .default_pos(corner)
            // A fixed width: grown to its content, it would depend on what arrived first.
            .min_width(WIDTH)
            .max_width(WIDTH)
            .constrain_to(view)
            .resizable(false)
            .show(ctx, |ui| {
                egui::ScrollArea::vertical()
                    .max_height((view.height() - 80.0).max(60.0))
                    .show(ui, |ui| self.seams_window_ui(ui));
            });
        if !open {
            self.settings.seams = false;
        }
    }

    fn seams_window_ui(&mut self, ui: &mut egui::Ui) {
        let s = &mut self.settings;
        method_combo(ui, "tangents", &mut s.seams_method);
        ui.add(egui::Slider::new(&mut s.seams_mip, 0..=6).text("mip level (0 = up close)"));
        ui.horizontal_wrapped(|ui| {
            ui.checkbox(&mut s.flip_green, "flip green");
            ui.checkbox(&mut s.two_channel, "two-channel");
            ui.checkbox(&mut s.flip_v, "other UV origin");
        });
        if let Some(label) = self.seams_job.label() {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label(label);
            });
        }
        let Some(seams) = &self.seams else { return };
        if seams.key != self.seams_key() {
            ui.weak("(the previous settings' numbers until the new ones are ready)");
        }
        ui.label(format!(
            "{} chains, {} visible (p95 jump ≥ {}°); colour: dark red 0°, yellow, white ≥ {}°",
            seams.ranking.len(),
            seams.visible(),
            tbn_core::seams::VISIBLE_JUMP_DEG,
            SCALE_TOP_DEG
        ));
        for p in &seams.primitives {
            if let Err(e) = &p.report {
                ui.colored_label(
                    egui::Color32::from_rgb(230, 80, 60),
                    format!("mesh {} primitive {}: {e}", p.mesh, p.primitive),
                );
            }
        }
        let mut clicked = None;
        let list = egui::ScrollArea::vertical()
            .id_salt("seam chains")
            .max_height(LIST_HEIGHT);
        list.show(ui, |ui| {
            for (rank, &id) in seams.ranking.iter().take(LISTED).enumerate() {
                let (Some(c), Some(p)) = (seams.chain(id), seams.primitives.get(id.primitive))
                else {
                    continue;
                };
                let cause = c.cause.map_or("", |k| k.name());
                let text = format!(
                    "#{} mesh {} primitive {}: p95 {:.1}° {cause}",
                    rank + 1,
                    p.mesh,
                    p.primitive,
                    c.jump.p95_deg
                );
                let selected = self.seam_selected == Some(id);
                let label = egui::RichText::new(text).color(heat(c.jump.p95_deg));
                if ui.selectable_label(selected, label).clicked() {
                    clicked = Some(id);
                }
            }
        });
        if let Some(id) = clicked {
            self.select_chain(id);
        }
        self.chain_details_ui(ui);
    }

    /// The selected chain's numbers: jumps, length, islands, the jump with each change
    /// tried, and the cause.
    fn chain_details_ui(&self, ui: &mut egui::Ui) {
        let Some((id, seams)) = self.seam_selected.zip(self.seams.as_ref()) else {
            return;
        };
        let (Some(c), Some(p)) = (seams.chain(id), seams.primitives.get(id.primitive)) else {
            return;
        };
        ui.separator();
        ui.strong(format!(
            "Chain: mesh {} primitive {}, {} edges{}",
            p.mesh,
            p.primitive,
            c.edges.len(),
            if c.mirror { ", a mirror line" } else { "" }
        ));
        let islands: Vec<String> = c.islands.iter().map(u32::to_string).collect();
        ui.label(format!(
            "jump max {:.2}° p95 {:.2}° mean {:.2}°; normals alone {:.2}°",
            c.jump.max_deg, c.jump.p95_deg, c.jump.mean_deg, c.normal_jump.mean_deg
        ));
        ui.label(format!(
            "length {:.4} ({:.4} visible, world units); islands {}",
            c.length * p.world_scale,
            c.visible_length * p.world_scale,
            islands.join(" + ")
        ));
        match c.cause {
            Some(cause) => {
                ui.label(format!("cause: {}: {}", cause.name(), cause.explanation()));
                ui.label(format!("remedy: {}", cause.remedy()));
                for (k, j) in &c.counterfactuals {
                    ui.label(format!("  with {}: mean {:.2}°", k.name(), j.mean_deg));
                }
            }
            None => {
                ui.label("not visible: no cause sought");
            }
        }
    }
}
