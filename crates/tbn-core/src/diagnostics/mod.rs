//! Diagnostics of one primitive: the things that make a normal map "look wrong".
//!
//! - **UV seams**: edges shared in position (bit-identical, −0 = +0) but split in UV.
//! - **UV islands**: triangles of one UV orientation connected across edges shared in both
//!   position and UV. An island is *mirrored* when its UV orientation is negative (in the
//!   v-up convention: MikkTSpace gives it w = −1). Continuous edges between islands of
//!   opposite orientation are *mirror edges* (a symmetric layout sharing its mirror line:
//!   MikkTSpace splits the vertices there). A triangle whose continuous neighbours (at
//!   least two) all have the opposite orientation is a *flipped triangle*, almost always
//!   a UV error.
//! - **Degenerate triangles**: zero area in 3D (coincident or collinear positions) or in UV.
//! - **Non-manifold edges**: a position edge used by more than two triangles.
//! - **Split vertices**: vertices whose corners MikkTSpace gives different frames.
//! - **Stored-tangent lint**: non-unit, not orthogonal to N, w not ±1, mixed w in one
//!   triangle, NaN/Inf, and the angle and sign disagreement with MikkTSpace recomputed from
//!   the same data (per corner, since a correct per-vertex result never disagrees).
//!
//! Each problem becomes a [`Finding`]; informational counts stay in the numbers.

mod stored_tangents;
pub(crate) mod uv_layout;

use glam::{Vec2, Vec3, Vec4};

use crate::mesh::{Primitive, Scene};
use crate::policy::{self, Decision, TangentPolicy};
use crate::tangent_stage::{FrameSource, FramesKey, Generate};
use crate::tangents::{TangentFrames, TangentMethod, TangentOptions};

/// How bad a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Severity {
    /// Likely to show as a shading error.
    Warning,
    /// Invalid data.
    Error,
}

/// One problem, with a stable code and a message that names the elements at fault.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Finding {
    /// Severity.
    pub severity: Severity,
    /// Stable identifier, e.g. `degenerate-triangles`.
    pub code: &'static str,
    /// Human-readable explanation.
    pub message: String,
    /// Up to [`MAX_LISTED`] triangles or vertices at fault.
    pub elements: Elements,
}

/// The elements a [`Finding`] names: triangles, vertices, or none (a count only).
#[derive(Clone, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(
    feature = "serde",
    serde(tag = "kind", content = "indices", rename_all = "kebab-case")
)]
pub enum Elements {
    /// The finding names no element.
    #[default]
    None,
    /// Triangle indices (position in the index list / 3).
    Triangles(Vec<u32>),
    /// Vertex indices.
    Vertices(Vec<u32>),
}

impl Elements {
    /// The indices listed, of whichever kind.
    #[must_use]
    pub fn indices(&self) -> &[u32] {
        match self {
            Elements::None => &[],
            Elements::Triangles(v) | Elements::Vertices(v) => v,
        }
    }

    /// Lists nothing.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.indices().is_empty()
    }

    /// The triangles named: those listed, or those that use a listed vertex.
    #[must_use]
    pub fn triangles(&self, primitive: &Primitive) -> Vec<usize> {
        match self {
            Elements::None => Vec::new(),
            Elements::Triangles(t) => t.iter().map(|&t| t as usize).collect(),
            Elements::Vertices(v) => primitive
                .indices
                .chunks_exact(3)
                .enumerate()
                .filter(|(_, tri)| tri.iter().any(|i| v.contains(i)))
                .map(|(t, _)| t)
                .collect(),
        }
    }
}

/// How many offending elements a finding lists.
pub const MAX_LISTED: usize = 16;

/// Angle statistics of one tangent set against another, per corner.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct AngleStats {
    /// Corners compared.
    pub corners: usize,
    /// Corners whose w differs.
    pub w_mismatches: usize,
    /// Median angle between the T.xyz, in degrees.
    pub median_deg: f32,
    /// 99th percentile.
    pub p99_deg: f32,
    /// Maximum.
    pub max_deg: f32,
    /// Fraction of corners within 0.01° and with the same w.
    pub within_0_01_deg: f32,
}

impl AngleStats {
    /// Compares per corner: `a(c)` and `b(c)` give the two frames of corner `c`.
    pub fn per_corner(
        corners: usize,
        a: impl Fn(usize) -> Vec4,
        b: impl Fn(usize) -> Vec4,
    ) -> Self {
        let mut angles = Vec::with_capacity(corners);
        let mut w_mismatches = 0;
        let mut within = 0;
        for c in 0..corners {
            let (x, y) = (a(c), b(c));
            let angle = angle_deg(x.truncate(), y.truncate());
            angles.push(angle);
            if x.w.signum() != y.w.signum() {
                w_mismatches += 1;
            } else if angle <= 0.01 {
                within += 1;
            }
        }
        angles.sort_by(f32::total_cmp);
        let at = |q: f64| {
            if angles.is_empty() {
                0.0
            } else {
                angles[((angles.len() - 1) as f64 * q).round() as usize]
            }
        };
        AngleStats {
            corners,
            w_mismatches,
            median_deg: at(0.5),
            p99_deg: at(0.99),
            max_deg: angles.last().copied().unwrap_or(0.0),
            within_0_01_deg: if corners == 0 {
                1.0
            } else {
                within as f32 / corners as f32
            },
        }
    }
}

/// Angle between two directions in degrees, computed as atan2(|a × b|, a · b) in f64 so
/// that small angles are resolved (acos of an f32 dot cannot go below ~0.02°).
#[must_use]
pub fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    let (a, b) = (a.as_dvec3(), b.as_dvec3());
    a.cross(b).length().atan2(a.dot(b)).to_degrees() as f32
}

/// How far apart two tangent frames (glTF `Vec4`s) are, in degrees: the angle between
/// their T.xyz, or 180 where their handedness (the sign of w) differs, since a bitangent
/// pointing the other way shades as wrongly as a tangent turned round.
#[must_use]
pub fn frame_angle_deg(a: Vec4, b: Vec4) -> f32 {
    if (a.w < 0.0) != (b.w < 0.0) {
        180.0
    } else {
        angle_deg(a.truncate(), b.truncate())
    }
}

/// The lint of a primitive's stored tangents.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct StoredTangentLint {
    /// Vertices whose |T.xyz| is off 1 by more than [`policy::UNIT_TOLERANCE`].
    pub non_unit: usize,
    /// Vertices with |T̂·N| > 0.01 (more than ~0.6° out of the tangent plane).
    pub not_orthogonal: usize,
    /// Largest |T̂·N|.
    pub max_abs_dot_normal: f32,
    /// Vertices with w not exactly ±1.
    pub bad_w: usize,
    /// Vertices with NaN or infinity.
    pub non_finite: usize,
    /// Triangles whose vertices disagree on w.
    pub mixed_w_triangles: usize,
    /// Vertices with w = −1.
    pub negative_w: usize,
    /// Per-corner agreement with MikkTSpace recomputed from the same positions, normals and
    /// UVs (`None` without UVs).
    pub vs_mikktspace: Option<AngleStats>,
}

/// UV-island statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Islands {
    /// Number of islands.
    pub count: usize,
    /// Islands with negative UV orientation.
    pub mirrored: usize,
    /// UV-continuous edges between triangles of opposite orientation.
    pub mirror_edges: usize,
    /// Triangles whose continuous neighbours (≥ 2) all have the opposite orientation.
    pub flipped_triangles: usize,
}

/// Everything `tbn check` reports about one primitive.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct PrimitiveDiagnostics {
    /// Mesh index in the file.
    pub mesh: usize,
    /// Primitive index in the mesh.
    pub primitive: usize,
    /// Mesh name.
    pub name: Option<String>,
    /// Vertices.
    pub vertex_count: usize,
    /// Triangles.
    pub triangle_count: usize,
    /// Number of UV sets.
    pub uv_sets: usize,
    /// The UV set examined (the normal texture's, else 0).
    pub uv_set: usize,
    /// Normals were reconstructed by the loader.
    pub normals_reconstructed: bool,
    /// The material has a normal texture.
    pub normal_texture: bool,
    /// Edges used by one triangle only.
    pub boundary_edges: usize,
    /// Position edges split in UV.
    pub uv_seam_edges: usize,
    /// Every triangle edge on a UV seam, as (triangle, k) for the edge from corner k to
    /// corner k + 1 (mod 3): both sides of each seam, for drawing it in the UV layout. Not
    /// serialised (`uv_seam_edges` is the count).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub seam_edges: Vec<(u32, u8)>,
    /// Per triangle: its UV island, numbered 0.. in order of first triangle (empty without
    /// UVs). Not serialised.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub triangle_island: Vec<u32>,
    /// Per island: whether its UVs are mirrored (negative orientation). Not serialised.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub island_mirrored: Vec<bool>,
    /// UV islands.
    pub islands: Islands,
    /// Triangles with zero 3D area.
    pub degenerate_triangles: usize,
    /// Triangles with zero UV area.
    pub zero_uv_area_triangles: usize,
    /// Position edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Vertices whose corners MikkTSpace gives different frames.
    pub split_vertices: usize,
    /// Lint of the stored tangents, if any.
    pub stored_tangents: Option<StoredTangentLint>,
    /// The tangent policy's decision.
    pub decision: Decision,
    /// The problems found.
    pub findings: Vec<Finding>,
}

fn listed(elements: impl IntoIterator<Item = u32>) -> Vec<u32> {
    elements.into_iter().take(MAX_LISTED).collect()
}

/// The UV set a primitive's diagnostics examine: the normal texture's, else 0.
#[must_use]
pub fn examined_uv_set(scene: &Scene, primitive: &Primitive) -> usize {
    scene
        .material_of(primitive)
        .and_then(|m| m.normal_texture)
        .map_or(0, |n| n.texture.uv_set() as usize)
}

/// MikkTSpace on the UV set [`examine`] reads, as it computes it (`None` without that set,
/// or on a primitive that fails [`Primitive::validate`]).
#[must_use]
pub fn mikktspace_frames(scene: &Scene, primitive: &Primitive) -> Option<TangentFrames> {
    let uv_set = examined_uv_set(scene, primitive);
    primitive.uvs(uv_set)?;
    crate::generate(
        primitive,
        &TangentOptions {
            uv_set,
            ..TangentOptions::new(TangentMethod::MikkTSpace)
        },
    )
    .ok()
}

/// Examines one primitive of `scene` (the scene supplies its material), running MikkTSpace
/// for the split vertices and the stored-tangent comparison.
#[must_use]
pub fn examine(
    scene: &Scene,
    mesh: usize,
    primitive_index: usize,
    primitive: &Primitive,
) -> PrimitiveDiagnostics {
    let mikk = mikktspace_frames(scene, primitive);
    examine_with(scene, mesh, primitive_index, primitive, mikk.as_ref())
}

/// [`examine`] with the MikkTSpace frames already computed ([`mikktspace_frames`]), for
/// callers that keep them for other uses.
#[must_use]
pub fn examine_with(
    scene: &Scene,
    mesh: usize,
    primitive_index: usize,
    primitive: &Primitive,
    mikktspace: Option<&TangentFrames>,
) -> PrimitiveDiagnostics {
    let normal_texture = scene.material_of(primitive).and_then(|m| m.normal_texture);
    let uv_set = examined_uv_set(scene, primitive);
    let mut d = PrimitiveDiagnostics {
        mesh,
        primitive: primitive_index,
        name: scene.meshes.get(mesh).and_then(|m| m.name.clone()),
        vertex_count: primitive.vertex_count(),
        triangle_count: primitive.triangle_count(),
        uv_sets: primitive.uv_sets.len(),
        uv_set,
        normals_reconstructed: primitive.normals_reconstructed,
        normal_texture: normal_texture.is_some(),
        boundary_edges: 0,
        uv_seam_edges: 0,
        seam_edges: Vec::new(),
        triangle_island: Vec::new(),
        island_mirrored: Vec::new(),
        islands: Islands::default(),
        degenerate_triangles: 0,
        zero_uv_area_triangles: 0,
        non_manifold_edges: 0,
        split_vertices: mikktspace.map_or(0, |m| m.split_vertices),
        stored_tangents: None,
        decision: policy::decide(scene, primitive, TangentPolicy::Auto),
        findings: Vec::new(),
    };
    if let Err(e) = primitive.validate() {
        d.findings.push(Finding {
            severity: Severity::Error,
            code: "invalid-primitive",
            message: e.to_string(),
            elements: Elements::None,
        });
        return d;
    }
    // The layout is read in the v-up convention, in which MikkTSpace's w = −1 islands are
    // the ones with negative UV area.
    let uvs: Option<Vec<Vec2>> = primitive.uvs(uv_set).map(|set| {
        set.iter()
            .map(|&uv| primitive.uv_convention.to_v_up(uv))
            .collect()
    });
    let layout = uv_layout::read(&primitive.positions, &primitive.indices, uvs.as_deref());
    if let Some(tangents) = &primitive.tangents {
        d.stored_tangents = Some(stored_tangents::lint(
            tangents,
            &primitive.normals,
            &primitive.indices,
            mikktspace,
            &mut d.findings,
        ));
    }
    layout_findings(&mut d, layout, normal_texture.is_some());
    if let Decision::Impossible { reason } = &d.decision {
        d.findings.push(Finding {
            severity: Severity::Error,
            code: "tangents-impossible",
            message: reason.clone(),
            elements: Elements::None,
        });
    }
    d
}

/// Moves the layout's counts into `d` and adds its findings, flipped triangles first.
fn layout_findings(d: &mut PrimitiveDiagnostics, layout: uv_layout::Layout, normal_texture: bool) {
    d.boundary_edges = layout.boundary_edges;
    d.uv_seam_edges = layout.seams.len();
    d.seam_edges = layout.seam_edges;
    d.degenerate_triangles = layout.degenerate.len();
    d.zero_uv_area_triangles = layout.zero_uv_area.len();
    d.non_manifold_edges = layout.non_manifold.len();
    d.islands = Islands {
        count: layout.island_mirrored.len(),
        mirrored: layout.island_mirrored.iter().filter(|&&m| m).count(),
        mirror_edges: layout.mirror_edges,
        flipped_triangles: layout.flipped.len(),
    };
    d.triangle_island = layout.triangle_island;
    d.island_mirrored = layout.island_mirrored;
    let uv_set = d.uv_set;
    let found = |severity, code, message: String, triangles: Vec<u32>| {
        if !triangles.is_empty() {
            let message = message.replace("{n}", &triangles.len().to_string());
            Some(Finding {
                severity,
                code,
                message,
                elements: Elements::Triangles(listed(triangles)),
            })
        } else {
            None
        }
    };
    let flipped = found(
        Severity::Warning,
        "flipped-uv-triangles",
        "{n} triangles have the opposite UV orientation of all their UV-continuous \
         neighbours: their normal map is lit from the wrong side"
            .into(),
        layout.flipped,
    );
    let degenerate = found(
        Severity::Warning,
        "degenerate-triangles",
        "{n} triangles have zero area in 3D".into(),
        layout.degenerate,
    );
    let zero_uv = found(
        Severity::Warning,
        "zero-uv-area-triangles",
        format!(
            "{{n}} triangles have zero area in TEXCOORD_{uv_set}: no tangent can be derived there"
        ),
        if normal_texture {
            layout.zero_uv_area
        } else {
            Vec::new()
        },
    );
    let non_manifold = found(
        Severity::Warning,
        "non-manifold-edges",
        "{n} edges are shared by more than two triangles".into(),
        layout.non_manifold,
    );
    // Flipped triangles lead, as they did before the stored-tangent lint.
    let lint: Vec<Finding> = std::mem::take(&mut d.findings);
    d.findings.extend(flipped);
    d.findings.extend(lint);
    d.findings
        .extend([degenerate, zero_uv, non_manifold].into_iter().flatten());
}

/// Examines every primitive of a scene, in file order.
#[must_use]
pub fn examine_scene(scene: &Scene) -> Vec<PrimitiveDiagnostics> {
    examine_scene_with(scene, &Generate)
}

/// [`examine_scene`] with the MikkTSpace frames taken from `frames` (a
/// [`FramesCache`](crate::tangent_stage::FramesCache) keeps them for later stages).
#[must_use]
pub fn examine_scene_with(scene: &Scene, frames: &dyn FrameSource) -> Vec<PrimitiveDiagnostics> {
    scene
        .slots()
        .map(|(mesh, slot, p)| {
            let prim = &p.primitive;
            let uv_set = examined_uv_set(scene, prim);
            let key = FramesKey {
                mesh,
                slot,
                method: TangentMethod::MikkTSpace,
                uv_set,
            };
            let mikk = (prim.uvs(uv_set).is_some() && prim.validate().is_ok())
                .then(|| frames.frames(key, prim).ok())
                .flatten();
            examine_with(scene, mesh, p.index, prim, mikk.as_deref())
        })
        .collect()
}
