//! The left panel's controls: file, view, conventions, back faces, T/B/N lines, the method
//! comparison, the seam doctor and the diagnostics (the picked vertex has a window over the 3D view).

use eframe::egui;
use tbn_render::View;

use super::Inspector;

impl Inspector {
    pub(super) fn controls(&mut self, ui: &mut egui::Ui) {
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
                let label = ui.checkbox(&mut manual, "heat scale top");
                let mut top = self.settings.diff_top_deg.unwrap_or(1.0);
                // Named by the checkbox for screen readers (and kittest's check).
                ui.add_enabled(
                    manual,
                    egui::Slider::new(&mut top, 0.001..=180.0)
                        .logarithmic(true)
                        .suffix("°"),
                )
                .labelled_by(label.id);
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
        self.seams_ui(ui);
        ui.separator();
        self.diagnostics_ui(ui);
    }
}
