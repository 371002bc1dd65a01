//! The seam doctor in the inspector: every UV seam of the scene measured in the background
//! (`tbn_core::seams`, with the tangents chosen here, the green and two-channel toggles and
//! the other UV origin applied), the chains ranked with their jump and likely cause, seam
//! edges coloured by their jump over the 3D view and in the texture panel's UV layout, and a
//! click on a chain framing it and showing its numbers. Changing a toggle measures again,
//! so the jump can be seen to drop.

use eframe::egui;
use glam::{Mat4, Vec2, Vec3};
use tbn_core::TangentMethod;
use tbn_core::policy::TangentPolicy;
use tbn_core::seams::scene::{PrimitiveSeams, SceneSeamOptions, examine_scene};
use tbn_core::seams::{SeamChain, SeamOptions, rank_scaled};
use tbn_render::Bounds;

use super::Inspector;
use super::comparison::method_name;
use super::jobs::Outcome;

/// How many chains the panel lists.
pub(crate) const LISTED: usize = 20;

/// The jump (degrees) at the top of the colour scale: white from here on.
pub(crate) const SCALE_TOP_DEG: f32 = 2.0 * tbn_core::seams::VISIBLE_JUMP_DEG;

/// What a measure was made for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SeamsKey {
    generation: u64,
    /// `None`: the tangents as loaded (stored, else MikkTSpace).
    method: Option<TangentMethod>,
    flip_green: bool,
    two_channel: bool,
    mip_level: u32,
}

/// A chain by primitive (position in [`Seams::primitives`]) and chain number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ChainId {
    pub(crate) primitive: usize,
    pub(crate) chain: usize,
}

/// A finished measure.
pub(crate) struct Seams {
    pub(crate) key: SeamsKey,
    pub(crate) primitives: Vec<PrimitiveSeams>,
    /// Every chain of the scene, ranked (visible first, by visible world length).
    pub(crate) ranking: Vec<ChainId>,
}

impl Seams {
    fn new(key: SeamsKey, primitives: Vec<PrimitiveSeams>) -> Self {
        let mut ranking: Vec<ChainId> = primitives
            .iter()
            .enumerate()
            .flat_map(|(primitive, p)| {
                let n = p.report.as_ref().map_or(0, |r| r.chains.len());
                (0..n).map(move |chain| ChainId { primitive, chain })
            })
            .collect();
        let visible_deg = SeamOptions::default().visible_deg;
        ranking.sort_by(|a, b| {
            let (ca, cb) = (
                primitives_chain(&primitives, *a),
                primitives_chain(&primitives, *b),
            );
            match (ca, cb) {
                (Some(x), Some(y)) => rank_scaled(
                    (x, primitives[a.primitive].world_scale),
                    (y, primitives[b.primitive].world_scale),
                    visible_deg,
                ),
                _ => std::cmp::Ordering::Equal,
            }
        });
        Seams {
            key,
            primitives,
            ranking,
        }
    }

    /// The chain `id` names.
    pub(crate) fn chain(&self, id: ChainId) -> Option<&SeamChain> {
        primitives_chain(&self.primitives, id)
    }

    /// How many chains are visible.
    pub(crate) fn visible(&self) -> usize {
        self.primitives
            .iter()
            .filter_map(|p| p.report.as_ref().ok())
            .map(|r| r.visible().count())
            .sum()
    }
}

fn primitives_chain(primitives: &[PrimitiveSeams], id: ChainId) -> Option<&SeamChain> {
    primitives
        .get(id.primitive)?
        .report
        .as_ref()
        .ok()?
        .chains
        .get(id.chain)
}

/// The smallest framed radius around a selected chain, as a share of the scene's.
const CONTEXT: f32 = 0.05;

/// `b` grown about its centre to a radius of at least `radius`.
fn padded(b: Bounds, radius: f32) -> Bounds {
    if b.radius() >= radius || !radius.is_finite() {
        return b;
    }
    // A cube of half-side h has a bounding radius of h·√3.
    let h = Vec3::splat(radius / 3f32.sqrt());
    Bounds {
        min: b.center() - h,
        max: b.center() + h,
    }
}

/// The heat colour of a jump: dark red at 0°, through red and yellow, white from
/// [`SCALE_TOP_DEG`] (the method-diff view's scale).
pub(crate) fn heat(deg: f32) -> egui::Color32 {
    let x = (deg / SCALE_TOP_DEG).clamp(0.0, 1.0);
    let ch = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    egui::Color32::from_rgb(ch(0.25 + 3.0 * x), ch(3.0 * x - 1.0), ch(3.0 * x - 2.0))
}

/// A seam edge side drawn in the UV layout: its two UVs (the primitive's convention) and
/// its colour.
pub(crate) type UvSegment = (Vec2, Vec2, egui::Color32, f32);

impl Inspector {
    pub(crate) fn seams_key(&self) -> SeamsKey {
        SeamsKey {
            generation: self.generation,
            method: self.settings.seams_method,
            flip_green: self.settings.flip_green,
            two_channel: self.settings.two_channel,
            mip_level: self.settings.seams_mip,
        }
    }

    /// The seam doctor is on and has no measure of the current state yet (none started,
    /// or one for other settings).
    pub(crate) fn seams_pending(&self) -> bool {
        self.settings.seams
            && self
                .seams
                .as_ref()
                .is_none_or(|s| s.key != self.seams_key())
    }

    /// Starts measuring for the current state unless it is there or running, and takes a
    /// finished measure.
    pub(crate) fn update_seams(&mut self, ctx: &egui::Context) {
        if !self.settings.seams {
            self.seams_job.cancel();
            return;
        }
        match self.seams_job.poll() {
            Outcome::Nothing => {}
            Outcome::Done(k, seams) => {
                // A chain of another measure is not the same chain.
                if self
                    .seams
                    .as_ref()
                    .is_none_or(|s| s.key.generation != k.generation)
                {
                    self.seam_selected = None;
                }
                self.seams = Some(seams);
                self.take_pending_chain();
            }
            Outcome::Lost(k) => {
                self.error = Some("measuring the seams failed".to_owned());
                self.seams = Some(Seams::new(k, Vec::new()));
            }
        }
        let key = self.seams_key();
        if self.seams.as_ref().is_none_or(|s| s.key != key) {
            let (scene, frames) = (self.scene.clone(), self.frames.clone());
            let options = SceneSeamOptions {
                policy: key
                    .method
                    .map_or(TangentPolicy::Auto, TangentPolicy::Regenerate),
                flip_green: key.flip_green,
                two_channel: key.two_channel,
                mip_level: key.mip_level,
                seams: SeamOptions::default(),
            };
            let what = format!("measuring the seams ({})", method_name(key.method));
            self.seams_job.want(key, what, ctx, move || {
                Seams::new(key, examine_scene(&scene, &options, &*frames))
            });
        }
    }

    /// The left panel's part: the seam doctor's switch (its ranking and numbers are in a
    /// window over the 3D view).
    pub(crate) fn seams_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Seams");
        ui.checkbox(
            &mut self.settings.seams,
            "Seam doctor: colour UV seams by their shading jump",
        );
        if self.settings.seams {
            ui.label("The ranked chains are in the Seam doctor window over the 3D view.");
        }
    }

    /// Turns the seam doctor on and selects the chain of rank `rank` (1 = the first) as
    /// soon as the seams are measured (at once if they are).
    pub fn select_seam_chain(&mut self, rank: usize) {
        self.settings.seams = true;
        self.seam_pending = Some(rank);
        self.take_pending_chain();
    }

    /// The numbers of the selected chain, as the panel shows them (empty without one).
    pub fn selected_chain(&self) -> Option<&SeamChain> {
        self.seams.as_ref()?.chain(self.seam_selected?)
    }

    pub(crate) fn take_pending_chain(&mut self) {
        let Some(rank) = self.seam_pending else {
            return;
        };
        let Some(seams) = self.seams.as_ref().filter(|s| s.key == self.seams_key()) else {
            return;
        };
        self.seam_pending = None;
        if let Some(&id) = rank.checked_sub(1).and_then(|k| seams.ranking.get(k)) {
            self.select_chain(id);
        }
    }

    /// Selects a chain and orbits around its triangles (the chain itself is drawn wide and
    /// cyan, so nothing else is outlined).
    pub(crate) fn select_chain(&mut self, id: ChainId) {
        self.seam_selected = Some(id);
        let tris = self.chain_triangles(id);
        if tris.is_empty() {
            return;
        }
        // A chain of a few texels is framed with some of the model around it.
        let chain = Bounds::of(tris.iter().flatten().copied());
        self.orbit.focus = Some(padded(chain, self.scene_radius() * CONTEXT));
        self.orbit.pan = Vec3::ZERO;
        self.orbit.distance = 2.8;
        self.highlight.clear();
    }

    /// The radius of the placed scene's bounds.
    fn scene_radius(&self) -> f32 {
        let points = tbn_render::placed_primitives(&self.scene)
            .into_iter()
            .filter_map(|q| {
                q.primitive(&self.scene)
                    .map(|mp| (q.transform, &mp.primitive))
            })
            .flat_map(|(m, p)| p.positions.iter().map(move |&x| m.transform_point3(x)))
            .collect::<Vec<_>>();
        Bounds::of(points).radius()
    }

    /// Whether chain `chain` of the measure's primitive `primitive` is the one clicked.
    fn is_selected(&self, primitive: usize, chain: usize) -> bool {
        self.seam_selected == Some(ChainId { primitive, chain })
    }

    /// The primitive at `slot` of mesh `mesh` of the scene shown.
    fn primitive_at(&self, mesh: usize, slot: usize) -> Option<&tbn_core::Primitive> {
        self.scene
            .meshes
            .get(mesh)
            .and_then(|m| m.primitives.get(slot))
            .map(|mp| &mp.primitive)
    }

    /// World-space corners of a chain's triangles, on every placement of its primitive.
    fn chain_triangles(&self, id: ChainId) -> Vec<[Vec3; 3]> {
        let Some(seams) = &self.seams else {
            return Vec::new();
        };
        let (Some(c), Some(p)) = (seams.chain(id), seams.primitives.get(id.primitive)) else {
            return Vec::new();
        };
        let Some(prim) = self.primitive_at(p.mesh, p.slot) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for place in tbn_render::placed_primitives(&self.scene) {
            if (place.mesh, place.slot) != (p.mesh, p.slot) {
                continue;
            }
            for t in c.triangles() {
                let Some(i) = prim.indices.get(3 * t as usize..3 * t as usize + 3) else {
                    continue;
                };
                let corner = |k: usize| prim.positions.get(i[k] as usize).copied();
                if let (Some(a), Some(b), Some(cc)) = (corner(0), corner(1), corner(2)) {
                    out.push([a, b, cc].map(|x| place.transform.transform_point3(x)));
                }
            }
        }
        out
    }

    /// Seam edges over the 3D view, coloured by their jump (the selected chain wider and
    /// cyan); edges whose two triangles both face away from the eye are left out.
    pub(crate) fn seams_3d(&self, ui: &egui::Ui, rect: egui::Rect, view_proj: Mat4, eye: Vec3) {
        let Some(seams) = self.settings.seams.then_some(()).and(self.seams.as_ref()) else {
            return;
        };
        let painter = ui.painter_at(rect);
        let placed = tbn_render::placed_primitives(&self.scene);
        for (k, p) in seams.primitives.iter().enumerate() {
            let Ok(report) = &p.report else { continue };
            let Some(prim) = self.primitive_at(p.mesh, p.slot) else {
                continue;
            };
            let corner = |c: u32| {
                prim.indices
                    .get(c as usize)
                    .and_then(|&v| prim.positions.get(v as usize))
                    .copied()
            };
            for place in placed
                .iter()
                .filter(|q| (q.mesh, q.slot) == (p.mesh, p.slot))
            {
                let m = place.transform;
                let faces_eye = |t: u32| {
                    let [a, b, c] =
                        [0, 1, 2].map(|j| corner(3 * t + j).map(|x| m.transform_point3(x)));
                    match (a, b, c) {
                        (Some(a), Some(b), Some(c)) => (b - a).cross(c - a).dot(eye - a) >= 0.0,
                        _ => false,
                    }
                };
                for (n, chain) in report.chains.iter().enumerate() {
                    let selected = self.is_selected(k, n);
                    for e in &chain.edges {
                        if !selected && !e.triangles.iter().any(|&t| faces_eye(t)) {
                            continue;
                        }
                        let [a, b] = e.corners[0].map(|c| corner(c).map(|x| m.transform_point3(x)));
                        let (Some(a), Some(b)) = (a, b) else { continue };
                        let pa = super::viewport::project(view_proj, rect, a);
                        let pb = super::viewport::project(view_proj, rect, b);
                        if let (Some(pa), Some(pb)) = (pa, pb) {
                            let stroke = if selected {
                                egui::Stroke::new(4.0, egui::Color32::from_rgb(0, 230, 255))
                            } else {
                                egui::Stroke::new(2.0, heat(e.jump.p95_deg))
                            };
                            painter.line_segment([pa, pb], stroke);
                        }
                    }
                }
            }
        }
    }

    /// Both sides of every measured seam edge of the primitive `(mesh, slot)`, coloured by
    /// its jump, for the UV layout (empty while the seam doctor is off).
    pub(crate) fn seam_uv_segments(&self, mesh: usize, slot: usize) -> Vec<UvSegment> {
        let Some(seams) = self.settings.seams.then_some(()).and(self.seams.as_ref()) else {
            return Vec::new();
        };
        let Some(prim) = self.primitive_at(mesh, slot) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for (k, p) in seams.primitives.iter().enumerate() {
            if (p.mesh, p.slot) != (mesh, slot) {
                continue;
            }
            let Ok(report) = &p.report else { continue };
            let uv_set = tbn_core::diagnostics::examined_uv_set(&self.scene, prim);
            let Some(uvs) = prim.uvs(uv_set) else {
                continue;
            };
            let uv = |c: u32| {
                prim.indices
                    .get(c as usize)
                    .and_then(|&v| uvs.get(v as usize))
                    .copied()
            };
            for (n, chain) in report.chains.iter().enumerate() {
                let selected = self.is_selected(k, n);
                for e in &chain.edges {
                    for side in e.corners {
                        if let (Some(a), Some(b)) = (uv(side[0]), uv(side[1])) {
                            out.push(if selected {
                                (a, b, egui::Color32::from_rgb(0, 230, 255), 4.0)
                            } else {
                                (a, b, heat(e.jump.p95_deg), 2.0)
                            });
                        }
                    }
                }
            }
        }
        out
    }
}
