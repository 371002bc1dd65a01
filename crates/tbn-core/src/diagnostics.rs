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

use glam::{Vec2, Vec3, Vec4};

use crate::mesh::{Primitive, Scene};
use crate::policy::{self, Decision, TangentPolicy};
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
    /// Up to [`MAX_LISTED`] triangle (or, for vertex findings, vertex) indices at fault.
    pub elements: Vec<u32>,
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
pub fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    let (a, b) = (a.as_dvec3(), b.as_dvec3());
    a.cross(b).length().atan2(a.dot(b)).to_degrees() as f32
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

/// Canonical bits for exact matching: −0 and +0 are the same.
fn bits(x: f32) -> u32 {
    if x == 0.0 { 0 } else { x.to_bits() }
}

fn position_key(p: Vec3) -> [u32; 3] {
    [bits(p.x), bits(p.y), bits(p.z)]
}

/// For each vertex, the lowest vertex index with a bit-identical position.
fn weld_positions(positions: &[Vec3]) -> Vec<u32> {
    let mut first = std::collections::HashMap::with_capacity(positions.len());
    positions
        .iter()
        .enumerate()
        .map(|(i, &p)| *first.entry(position_key(p)).or_insert(i as u32))
        .collect()
}

struct UnionFind(Vec<u32>);

impl UnionFind {
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let parent = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = parent;
            x = parent;
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            self.0[hi as usize] = lo;
        }
    }
}

fn listed(elements: impl IntoIterator<Item = u32>) -> Vec<u32> {
    elements.into_iter().take(MAX_LISTED).collect()
}

/// Examines one primitive of `scene` (the scene supplies its material).
pub fn examine(
    scene: &Scene,
    mesh: usize,
    primitive_index: usize,
    primitive: &Primitive,
) -> PrimitiveDiagnostics {
    let material = scene.material_of(primitive);
    let normal_texture = material.and_then(|m| m.normal_texture);
    let uv_set = normal_texture.map_or(0, |n| n.texture.uv_set() as usize);
    let uvs: Option<Vec<Vec2>> = primitive.uvs(uv_set).map(|set| {
        set.iter()
            .map(|&uv| primitive.uv_convention.to_v_up(uv))
            .collect()
    });
    let decision = policy::decide(scene, primitive, TangentPolicy::Auto);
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
        split_vertices: 0,
        stored_tangents: None,
        decision,
        findings: Vec::new(),
    };
    if let Err(e) = primitive.validate() {
        d.findings.push(Finding {
            severity: Severity::Error,
            code: "invalid-primitive",
            message: e.to_string(),
            elements: Vec::new(),
        });
        return d;
    }
    let idx = &primitive.indices;
    let tri_count = idx.len() / 3;
    let pos = &primitive.positions;

    // Degenerate triangles.
    let mut degenerate = Vec::new();
    let mut zero_uv = Vec::new();
    let mut orientation = vec![0i8; tri_count];
    for t in 0..tri_count {
        let i = [0, 1, 2].map(|k| idx[3 * t + k] as usize);
        let p = i.map(|i| pos[i]);
        if (p[1] - p[0]).cross(p[2] - p[0]).length_squared() == 0.0 {
            degenerate.push(t as u32);
        }
        if let Some(uvs) = &uvs {
            let w = i.map(|i| uvs[i]);
            let area = (w[1] - w[0]).perp_dot(w[2] - w[0]);
            orientation[t] = if area > 0.0 {
                1
            } else if area < 0.0 {
                -1
            } else {
                zero_uv.push(t as u32);
                0
            };
        }
    }
    d.degenerate_triangles = degenerate.len();
    d.zero_uv_area_triangles = zero_uv.len();

    // Edges by welded position: (min, max, triangle, local edge).
    let weld = weld_positions(pos);
    let mut edges: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(idx.len());
    for t in 0..tri_count {
        for e in 0..3 {
            let a = weld[idx[3 * t + e] as usize];
            let b = weld[idx[3 * t + (e + 1) % 3] as usize];
            if a != b {
                edges.push((a.min(b), a.max(b), t as u32, e as u8));
            }
        }
    }
    edges.sort_unstable();
    let mut islands = UnionFind((0..tri_count as u32).collect());
    let mut non_manifold = Vec::new();
    let mut seams = Vec::new();
    let mut same_side = vec![0u32; tri_count];
    let mut other_side = vec![0u32; tri_count];
    // The UV of triangle t at the corner whose welded position is `w`.
    let uv_at = |uvs: &[Vec2], t: u32, w: u32| -> Option<Vec2> {
        (0..3)
            .map(|k| idx[3 * t as usize + k] as usize)
            .find(|&v| weld[v] == w)
            .map(|v| uvs[v])
    };
    for run in edges.chunk_by(|a, b| (a.0, a.1) == (b.0, b.1)) {
        match run.len() {
            1 => d.boundary_edges += 1,
            2 => {}
            _ => non_manifold.push(run[0].2),
        }
        let Some(uvs) = &uvs else { continue };
        let mut seam = false;
        for pair in run.windows(2) {
            let (x, y) = (pair[0], pair[1]);
            let same_uv = uv_at(uvs, x.2, x.0) == uv_at(uvs, y.2, y.0)
                && uv_at(uvs, x.2, x.1) == uv_at(uvs, y.2, y.1);
            if !same_uv {
                seam = true;
                continue;
            }
            let (ox, oy) = (orientation[x.2 as usize], orientation[y.2 as usize]);
            if ox == oy {
                islands.union(x.2, y.2);
                same_side[x.2 as usize] += 1;
                same_side[y.2 as usize] += 1;
            } else if ox != 0 && oy != 0 {
                d.islands.mirror_edges += 1;
                other_side[x.2 as usize] += 1;
                other_side[y.2 as usize] += 1;
            }
        }
        if seam {
            seams.push(run[0].2);
            d.seam_edges.extend(run.iter().map(|e| (e.2, e.3)));
        }
    }
    d.non_manifold_edges = non_manifold.len();
    d.uv_seam_edges = seams.len();

    if uvs.is_some() {
        // Island numbers in order of each island's first triangle.
        let mut number = std::collections::HashMap::new();
        d.triangle_island = Vec::with_capacity(tri_count);
        for t in 0..tri_count as u32 {
            let root = islands.find(t);
            let next = number.len() as u32;
            let k = *number.entry(root).or_insert_with(|| {
                d.island_mirrored.push(orientation[root as usize] < 0);
                next
            });
            d.triangle_island.push(k);
        }
        d.islands.count = number.len();
        d.islands.mirrored = d.island_mirrored.iter().filter(|&&m| m).count();
        let flipped: Vec<u32> = (0..tri_count)
            .filter(|&t| same_side[t] == 0 && other_side[t] >= 2)
            .map(|t| t as u32)
            .collect();
        d.islands.flipped_triangles = flipped.len();
        if !flipped.is_empty() {
            d.findings.push(Finding {
                severity: Severity::Warning,
                code: "flipped-uv-triangles",
                message: format!(
                    "{} triangles have the opposite UV orientation of all their UV-continuous \
                     neighbours: their normal map is lit from the wrong side",
                    flipped.len()
                ),
                elements: listed(flipped),
            });
        }
    }

    // MikkTSpace from the same data, for split vertices and the stored-tangent comparison.
    let mikk: Option<TangentFrames> = uvs.as_ref().and_then(|_| {
        crate::generate(
            primitive,
            &TangentOptions {
                uv_set,
                ..TangentOptions::new(TangentMethod::MikkTSpace)
            },
        )
        .ok()
    });
    if let Some(m) = &mikk {
        d.split_vertices = m.split_vertices;
    }

    if let Some(tangents) = &primitive.tangents {
        let normals = &primitive.normals;
        let mut lint = StoredTangentLint::default();
        let mut bad = Vec::new();
        for (v, t) in tangents.iter().enumerate() {
            if !t.is_finite() {
                lint.non_finite += 1;
                bad.push(v as u32);
                continue;
            }
            if (t.truncate().length() - 1.0).abs() > policy::UNIT_TOLERANCE {
                lint.non_unit += 1;
                bad.push(v as u32);
            }
            if t.w != 1.0 && t.w != -1.0 {
                lint.bad_w += 1;
                bad.push(v as u32);
            }
            if t.w < 0.0 {
                lint.negative_w += 1;
            }
            let dn = t.truncate().normalize_or_zero().dot(normals[v]).abs();
            lint.max_abs_dot_normal = lint.max_abs_dot_normal.max(dn);
            if dn > 0.01 {
                lint.not_orthogonal += 1;
            }
        }
        let mut mixed = Vec::new();
        for t in 0..tri_count {
            let w = [0, 1, 2].map(|k| tangents[idx[3 * t + k] as usize].w.signum());
            if w[0] != w[1] || w[1] != w[2] {
                mixed.push(t as u32);
            }
        }
        lint.mixed_w_triangles = mixed.len();
        if let Some(m) = &mikk {
            lint.vs_mikktspace = Some(AngleStats::per_corner(
                idx.len(),
                |c| tangents[idx[c] as usize],
                |c| m.corner(c),
            ));
        }
        if lint.non_finite + lint.non_unit + lint.bad_w > 0 {
            d.findings.push(Finding {
                severity: Severity::Error,
                code: "invalid-stored-tangents",
                message: format!(
                    "stored tangents: {} non-finite, {} not unit length, {} with w not ±1",
                    lint.non_finite, lint.non_unit, lint.bad_w
                ),
                elements: listed(bad),
            });
        }
        if lint.not_orthogonal > 0 {
            d.findings.push(Finding {
                severity: Severity::Warning,
                code: "stored-tangents-not-orthogonal",
                message: format!(
                    "{} stored tangents are not orthogonal to their normal (max |T·N| = {:.4})",
                    lint.not_orthogonal, lint.max_abs_dot_normal
                ),
                elements: Vec::new(),
            });
        }
        if !mixed.is_empty() {
            d.findings.push(Finding {
                severity: Severity::Warning,
                code: "mixed-handedness-triangles",
                message: format!(
                    "{} triangles join vertices of opposite w: the bitangent flips inside them",
                    mixed.len()
                ),
                elements: listed(mixed),
            });
        }
        if let Some(s) = lint.vs_mikktspace
            && (s.w_mismatches > 0 || s.max_deg > 0.01)
        {
            d.findings.push(Finding {
                severity: Severity::Warning,
                code: "stored-tangents-differ-from-mikktspace",
                message: format!(
                    "stored tangents differ from MikkTSpace: w on {} of {} corners, angle median \
                     {:.4}°, p99 {:.4}°, max {:.4}° — a map baked with MikkTSpace will show it",
                    s.w_mismatches, s.corners, s.median_deg, s.p99_deg, s.max_deg
                ),
                elements: Vec::new(),
            });
        }
        d.stored_tangents = Some(lint);
    }

    if !degenerate.is_empty() {
        d.findings.push(Finding {
            severity: Severity::Warning,
            code: "degenerate-triangles",
            message: format!("{} triangles have zero area in 3D", degenerate.len()),
            elements: listed(degenerate),
        });
    }
    if !zero_uv.is_empty() && normal_texture.is_some() {
        d.findings.push(Finding {
            severity: Severity::Warning,
            code: "zero-uv-area-triangles",
            message: format!(
                "{} triangles have zero area in TEXCOORD_{uv_set}: no tangent can be derived there",
                zero_uv.len()
            ),
            elements: listed(zero_uv),
        });
    }
    if !non_manifold.is_empty() {
        d.findings.push(Finding {
            severity: Severity::Warning,
            code: "non-manifold-edges",
            message: format!(
                "{} edges are shared by more than two triangles",
                non_manifold.len()
            ),
            elements: listed(non_manifold),
        });
    }
    if let Decision::Impossible { reason } = &d.decision {
        d.findings.push(Finding {
            severity: Severity::Error,
            code: "tangents-impossible",
            message: reason.clone(),
            elements: Vec::new(),
        });
    }
    d
}

/// Examines every primitive of a scene, in file order.
pub fn examine_scene(scene: &Scene) -> Vec<PrimitiveDiagnostics> {
    scene
        .primitives()
        .map(|(m, p)| examine(scene, m, p.index, &p.primitive))
        .collect()
}
