//! The picked vertex's details, in a window over the 3D view: where the click was, not
//! below the fold of the controls. It opens at the view's top-right corner, stays inside
//! the view, can be moved or collapsed, and closing it drops the pick.

use eframe::egui;

use super::Inspector;

/// The window's title, also its name for screen readers (and kittest).
pub(crate) const TITLE: &str = "Picked vertex";

impl Inspector {
    /// Shows the picked vertex's window over `view` (the 3D view's rectangle), if a vertex
    /// is picked.
    pub(super) fn pick_window(&mut self, ctx: &egui::Context, view: egui::Rect) {
        let Some(pick) = &self.pick else { return };
        let mut open = true;
        // Below the corner labels of the split and method-diff views.
        let corner = view.right_top() + egui::vec2(-8.0, 28.0);
        egui::Window::new(TITLE)
            .open(&mut open)
            .pivot(egui::Align2::RIGHT_TOP)
            .default_pos(corner)
            .constrain_to(view)
            .resizable(false)
            .show(ctx, |ui| {
                if let Some(label) = self.pick_job.label() {
                    ui.horizontal(|ui| {
                        ui.spinner();
                        ui.label(label);
                    });
                }
                // A long description scrolls inside the view rather than leaving it.
                egui::ScrollArea::vertical()
                    .max_height((view.height() - 80.0).max(60.0))
                    .show(ui, |ui| {
                        for (text, warn) in &pick.lines {
                            if *warn {
                                ui.colored_label(egui::Color32::from_rgb(230, 180, 60), text);
                            } else {
                                ui.label(text);
                            }
                        }
                    });
            });
        if !open {
            self.pick = None;
            self.pick_job.cancel();
        }
    }
}
