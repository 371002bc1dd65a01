//! Method comparison: per-corner angles between tangent method A (or the tangents as
//! loaded) and reference B on every primitive with UVs, their statistics and a histogram.
//! The numbers are computed on a background thread; the method-diff view shows the same
//! angles per vertex in 3D.

use eframe::egui;
use tbn_core::diagnostics::{AngleStats, frame_angle_deg};
use tbn_core::policy::TangentPolicy;
use tbn_core::tangent_stage::{FrameSource, FramesKey, PrimitiveTangents};
use tbn_core::{Scene, TangentMethod};

use super::Inspector;
use super::jobs::Outcome;

/// The name of A's "as loaded" choice.
const AS_LOADED: &str = "as loaded (stored or policy)";

/// Upper bounds (degrees) of the histogram's bins; the last is 180° (sign mismatches).
pub(crate) const BINS: [f32; 6] = [0.01, 0.1, 1.0, 5.0, 30.0, 180.0];

/// A method's name; `None` is "as loaded".
pub(crate) fn method_name(m: Option<TangentMethod>) -> &'static str {
    m.map_or(AS_LOADED, TangentMethod::name)
}

/// A combo box named `label` choosing the tangents as loaded (`None`) or a method.
pub(crate) fn method_combo(ui: &mut egui::Ui, label: &str, value: &mut Option<TangentMethod>) {
    egui::ComboBox::from_label(label)
        .selected_text(method_name(*value))
        .show_ui(ui, |ui| {
            ui.selectable_value(value, None, method_name(None));
            for m in TangentMethod::ALL {
                ui.selectable_value(value, Some(m), m.name())
                    .on_hover_text(m.about());
            }
        });
}

/// One primitive's comparison.
#[derive(Clone, Debug)]
pub(crate) struct ComparisonRow {
    /// "mesh m primitive p".
    pub(crate) label: String,
    pub(crate) stats: AngleStats,
    /// Corners per [`BINS`] bin (w mismatches count as 180°).
    pub(crate) histogram: [usize; 6],
}

/// What a comparison was made for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ComparisonKey {
    pub(crate) generation: u64,
    /// A: a method, or the tangents as loaded.
    pub(crate) a: Option<TangentMethod>,
    /// The reference.
    pub(crate) b: TangentMethod,
}

/// Per-corner angles between A and B on every primitive that has UVs, the frames taken
/// from `frames`. A primitive where either method fails is left out.
pub(crate) fn compare(
    scene: &Scene,
    frames: &dyn FrameSource,
    a: Option<TangentMethod>,
    b: TangentMethod,
) -> Vec<ComparisonRow> {
    let mut out = Vec::new();
    for (mesh, slot, p) in scene.slots() {
        let prim = &p.primitive;
        if prim.uv_sets.is_empty() {
            continue;
        }
        // The UV set the normal texture samples with, as the policy and the renderer use.
        let uv_set = tbn_core::diagnostics::examined_uv_set(scene, prim);
        let key = |method| FramesKey {
            mesh,
            slot,
            method,
            uv_set,
        };
        // A: the method asked for, or the tangents as the Auto policy resolves them.
        let policy = a.map_or(TangentPolicy::Auto, TangentPolicy::Always);
        let Ok(a_stage) = PrimitiveTangents::new(scene, (mesh, slot), prim, policy, frames) else {
            continue;
        };
        let a_frames: Vec<glam::Vec4> = (0..prim.indices.len())
            .map_while(|c| a_stage.resolved.corner(prim, c))
            .collect();
        if a_frames.len() != prim.indices.len() {
            continue;
        }
        let Ok(bf) = frames.frames(key(b), prim) else {
            continue;
        };
        let stats = AngleStats::per_corner(
            a_frames.len(),
            |c| a_frames[c],
            |c| bf.corner(&prim.indices, c),
        );
        let mut histogram = [0usize; 6];
        for (c, &t) in a_frames.iter().enumerate() {
            let deg = frame_angle_deg(t, bf.corner(&prim.indices, c));
            let k = BINS
                .iter()
                .position(|&edge| deg < edge)
                .unwrap_or(BINS.len() - 1);
            histogram[k] += 1;
        }
        out.push(ComparisonRow {
            label: format!("mesh {mesh} primitive {}", p.index),
            stats,
            histogram,
        });
    }
    out
}

impl Inspector {
    /// The comparison's key for the current state.
    pub(crate) fn comparison_key(&self) -> ComparisonKey {
        ComparisonKey {
            generation: self.generation,
            a: self.settings.cmp_a,
            b: self.settings.cmp_b,
        }
    }

    /// Starts the comparison for the current state unless it is there or running, and
    /// takes a finished one.
    pub(crate) fn update_comparison(&mut self, ctx: &egui::Context) {
        match self.cmp_job.poll() {
            Outcome::Nothing => {}
            Outcome::Done(k, rows) => self.cmp_result = Some((k, rows)),
            Outcome::Lost(k) => {
                self.error = Some("the method comparison failed".to_owned());
                self.cmp_result = Some((k, Vec::new()));
            }
        }
        let key = self.comparison_key();
        if self.cmp_result.as_ref().is_none_or(|(k, _)| *k != key) {
            let (scene, frames) = (self.scene.clone(), self.frames.clone());
            let what = format!(
                "comparing {} with {}",
                method_name(key.a),
                method_name(Some(key.b))
            );
            self.cmp_job.want(key, what, ctx, move || {
                compare(&scene, &*frames, key.a, key.b)
            });
        }
    }

    pub(crate) fn comparison_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Method comparison");
        let s = &mut self.settings;
        method_combo(ui, "A", &mut s.cmp_a);
        egui::ComboBox::from_label("B (reference)")
            .selected_text(method_name(Some(s.cmp_b)))
            .show_ui(ui, |ui| {
                for m in TangentMethod::ALL {
                    ui.selectable_value(&mut s.cmp_b, m, m.name())
                        .on_hover_text(m.about());
                }
            });
        ui.label("The method-diff view shows the angle per vertex in 3D (A drawn, against B).");
        self.update_comparison(ui.ctx());
        if let Some(label) = self.cmp_job.label() {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label(label);
            });
        }
        let Some((key, rows)) = &self.cmp_result else {
            return;
        };
        if *key != self.comparison_key() {
            ui.weak("(previous methods' numbers until the new ones are ready)");
        }
        if rows.is_empty() {
            ui.label("No primitive with UVs to compare.");
        }
        for row in rows {
            let s = &row.stats;
            ui.strong(&row.label);
            ui.label(format!(
                "{} corners: w differs on {}; angle median {:.4}°, p99 {:.4}°, max {:.4}°; {:.1} % within 0.01°",
                s.corners,
                s.w_mismatches,
                s.median_deg,
                s.p99_deg,
                s.max_deg,
                100.0 * s.within_0_01_deg
            ));
            histogram(ui, &row.histogram);
        }
    }
}

/// Corners per angle bin as bars, log-free and labelled by bin edge.
fn histogram(ui: &mut egui::Ui, hist: &[usize; 6]) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use tbn_core::tangent_stage::Generate;

    #[test]
    fn both_sides_use_the_normal_textures_uv_set() {
        use glam::{Vec2, Vec3};
        // A quad whose second UV set mirrors u; the normal texture samples set 1.
        let set0 = vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
        let set1: Vec<Vec2> = set0.iter().map(|uv| Vec2::new(1.0 - uv.x, uv.y)).collect();
        let prim = tbn_core::Primitive {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            normals: vec![Vec3::Z; 4],
            uv_sets: vec![set0, set1],
            indices: vec![0, 1, 2, 0, 2, 3],
            material: Some(0),
            ..tbn_core::Primitive::empty(tbn_core::UvConvention::TopLeft)
        };
        let mut scene = Scene::from_primitive(prim);
        scene.images.push(tbn_core::Image {
            name: None,
            source: tbn_core::ImageSource::Path("unused.png".into()),
        });
        scene.materials.push(tbn_core::Material {
            normal_texture: Some(tbn_core::NormalTexture {
                texture: tbn_core::TextureRef {
                    image: 0,
                    tex_coord: 1,
                    transform: None,
                    sampler: Default::default(),
                },
                scale: 1.0,
            }),
            ..Default::default()
        });
        // "As loaded" generates MikkTSpace from set 1; B must read set 1 too.
        for a in [None, Some(TangentMethod::MikkTSpace)] {
            let rows = compare(&scene, &Generate, a, TangentMethod::MikkTSpace);
            assert_eq!(rows.len(), 1);
            assert_eq!(rows[0].stats.w_mismatches, 0, "{a:?}");
            assert_eq!(rows[0].stats.max_deg, 0.0, "{a:?}");
        }
    }

    #[test]
    fn a_method_against_itself_is_exact_and_seed_is_not() {
        let scene = tbn_render::default_scene();
        let cache = tbn_core::tangent_stage::FramesCache::new();
        let same = compare(
            &scene,
            &cache,
            Some(TangentMethod::MikkTSpace),
            TangentMethod::MikkTSpace,
        );
        // A and B are the same frames, computed once per primitive.
        assert_eq!(cache.len(), 2);
        assert_eq!(same.len(), 2);
        for row in &same {
            assert_eq!(row.stats.max_deg, 0.0, "{}", row.label);
            assert_eq!(row.stats.w_mismatches, 0);
            assert_eq!(row.histogram[0], row.stats.corners);
        }
        // The seed's w is −1 everywhere: on the torus (positive UV orientation) every corner
        // mismatches MikkTSpace's w = +1 and lands in the 180° bin.
        let seed = compare(
            &scene,
            &cache,
            Some(TangentMethod::Seed),
            TangentMethod::MikkTSpace,
        );
        let mismatched: usize = seed.iter().map(|r| r.stats.w_mismatches).sum();
        assert!(mismatched > 0);
        assert!(seed.iter().all(|r| r.histogram[5] == r.stats.w_mismatches));
    }
}
