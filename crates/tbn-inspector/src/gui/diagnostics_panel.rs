//! The diagnostics panel: `tbn check`'s findings for the loaded asset, per primitive. A
//! finding that names elements has a button that frames them in the 3D view (orbiting
//! around their bounds) and outlines them; vertex findings outline the triangles that use
//! the vertices.

use eframe::egui;
use glam::Vec3;
use tbn_core::diagnostics::{Finding, Severity};
use tbn_render::Bounds;

use super::Inspector;

/// At most this many triangles are outlined for a finding (a vertex finding names every
/// triangle around its vertices).
const MAX_OUTLINED: usize = 64;

impl Inspector {
    /// World-space corners of the triangles a finding names, on every placement of its
    /// primitive.
    pub(crate) fn finding_triangles(
        &self,
        mesh: usize,
        primitive: usize,
        f: &Finding,
    ) -> Vec<[Vec3; 3]> {
        let mut out = Vec::new();
        for place in tbn_render::placed_primitives(&self.scene) {
            if place.mesh != mesh {
                continue;
            }
            let Some(mp) = place.primitive(&self.scene) else {
                continue;
            };
            if mp.index != primitive {
                continue;
            }
            let prim = &mp.primitive;
            for t in f.elements.triangles(prim).into_iter().take(MAX_OUTLINED) {
                let Some(i) = prim.indices.get(3 * t..3 * t + 3) else {
                    continue;
                };
                let p = i
                    .iter()
                    .filter_map(|&v| prim.positions.get(v as usize))
                    .copied()
                    .collect::<Vec<_>>();
                if let [a, b, c] = p[..] {
                    out.push([a, b, c].map(|x| place.transform.transform_point3(x)));
                }
            }
        }
        out
    }

    /// Outlines `triangles` and orbits around them.
    pub(crate) fn frame(&mut self, triangles: Vec<[Vec3; 3]>) {
        if triangles.is_empty() {
            return;
        }
        let b = Bounds::of(triangles.iter().flatten().copied());
        self.orbit.focus = Some(b);
        self.orbit.pan = Vec3::ZERO;
        self.orbit.distance = 2.8;
        self.highlight = triangles;
    }

    /// What the loader passed over (`Scene::skipped`) and what the upload changed to fit
    /// the GPU: the parts of the file the picture does not show.
    fn passed_over_ui(&self, ui: &mut egui::Ui) {
        let (skipped, notices) = (&self.scene.skipped, &self.gpu_notices);
        if skipped.is_empty() && notices.is_empty() {
            return;
        }
        egui::CollapsingHeader::new(format!(
            "Not drawn as stored ({})",
            skipped.len() + notices.len()
        ))
        .default_open(true)
        .show(ui, |ui| {
            for s in skipped {
                ui.label(format!("skipped {}: {}", s.part, s.reason));
            }
            for n in notices {
                ui.label(n);
            }
        });
        ui.separator();
    }

    pub(crate) fn diagnostics_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Diagnostics");
        if self.diagnostics.is_empty() {
            ui.label("no primitives");
        }
        if !self.highlight.is_empty() && ui.button("Clear the outline and fit the scene").clicked()
        {
            self.highlight.clear();
            self.fit_scene();
        }
        self.passed_over_ui(ui);
        let mut framed = None;
        for (k, d) in self.diagnostics.iter().enumerate() {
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
            if let Some(stats) = d.stored_tangents.as_ref().and_then(|l| l.vs_mikktspace) {
                ui.label(format!(
                    "stored vs MikkTSpace: w differs on {} of {} corners, p99 {:.3}°, max {:.3}°",
                    stats.w_mismatches, stats.corners, stats.p99_deg, stats.max_deg
                ));
            }
            if d.findings.is_empty() {
                ui.label("no findings");
            }
            for (j, f) in d.findings.iter().enumerate() {
                let colour = match f.severity {
                    Severity::Warning => egui::Color32::from_rgb(230, 180, 60),
                    Severity::Error => egui::Color32::from_rgb(230, 80, 60),
                };
                ui.horizontal_wrapped(|ui| {
                    ui.colored_label(colour, format!("{}: {}", f.code, f.message));
                    if !f.elements.is_empty()
                        && ui
                            .button(format!("Frame {}", f.elements.indices().len()))
                            .on_hover_text("Orbit around the listed elements and outline them")
                            .clicked()
                    {
                        framed = Some((k, j));
                    }
                });
            }
            ui.separator();
        }
        if let Some((k, j)) = framed
            && let Some(d) = self.diagnostics.get(k)
            && let Some(f) = d.findings.get(j)
        {
            let tris = self.finding_triangles(d.mesh, d.primitive, f);
            self.frame(tris);
        }
    }
}
