//! Picking: the triangle under the cursor (Möller–Trumbore against every placed
//! primitive), its corner nearest to the hit, and everything the panel says about that
//! vertex — attributes, the stored frame, the MikkTSpace reference frame, whether its
//! corners disagree, seam and island membership. The details are computed once, on the
//! click.

use glam::{Vec3, Vec4};
use tbn_core::Scene;
use tbn_core::diagnostics::{PrimitiveDiagnostics, examined_uv_set};
use tbn_core::mesh::NEXT_CORNER;
use tbn_core::tangent_stage::{FrameSource, FramesKey};
use tbn_core::{TangentFrames, TangentMethod};

/// The panel's text, line by line; `true` marks a warning.
pub(crate) type PanelLines = Vec<(String, bool)>;

/// What a click found, with the panel's lines.
#[derive(Clone, Debug)]
pub(crate) struct Pick {
    /// Position in upload order (for the line overlay's restriction).
    pub(crate) placed: usize,
    /// Mesh index.
    pub(crate) mesh: usize,
    /// Position in the mesh's primitives.
    pub(crate) slot: usize,
    /// Triangle index in the primitive.
    pub(crate) triangle: usize,
    /// Vertex index in the primitive.
    pub(crate) vertex: u32,
    /// World positions of the triangle's corners, for the highlight.
    pub(crate) corners: [Vec3; 3],
    /// The panel's text (filled in by [`describe`]).
    pub(crate) lines: PanelLines,
}

/// Which vertex of which triangle a pick is: what its panel lines are computed for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct PickId {
    pub(crate) mesh: usize,
    pub(crate) slot: usize,
    pub(crate) triangle: usize,
    pub(crate) vertex: u32,
}

impl Pick {
    /// What the pick names.
    pub(crate) fn id(&self) -> PickId {
        PickId {
            mesh: self.mesh,
            slot: self.slot,
            triangle: self.triangle,
            vertex: self.vertex,
        }
    }
}

/// Möller–Trumbore: distance along the ray to the triangle, if it is hit in front.
pub(crate) fn hit(origin: Vec3, dir: Vec3, p: [Vec3; 3]) -> Option<f32> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let h = dir.cross(e2);
    let a = e1.dot(h);
    if a.abs() < 1e-12 {
        return None;
    }
    let f = 1.0 / a;
    let s = origin - p[0];
    let u = f * s.dot(h);
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = f * dir.dot(q);
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = f * e2.dot(q);
    (t > 0.0).then_some(t)
}

/// The nearest triangle under the ray and its corner closest to the hit point (the panel's
/// lines are left to [`describe`]).
///
/// With `cull` on, faces the renderer does not draw (back faces of single-sided glTF
/// materials, see [`tbn_render::Placed::cull_face`]) cannot be picked: the click goes
/// through them, as the eye does.
pub(crate) fn pick_at(scene: &Scene, origin: Vec3, dir: Vec3, cull: bool) -> Option<Pick> {
    let mut best: Option<(f32, Pick)> = None;
    for (k, place) in tbn_render::placed_primitives(scene).iter().enumerate() {
        let Some(mp) = place.primitive(scene) else {
            continue;
        };
        let culled = place.cull_face(scene).filter(|_| cull);
        let prim = &mp.primitive;
        for (t, tri) in prim.indices.chunks_exact(3).enumerate() {
            let Some(p) = tri_positions(prim, tri) else {
                continue;
            };
            let p = p.map(|x| place.transform.transform_point3(x));
            // Counter-clockwise as seen along the ray: its world normal faces the origin.
            let ccw = (p[1] - p[0]).cross(p[2] - p[0]).dot(-dir) > 0.0;
            let hidden = match culled {
                Some(eframe::wgpu::Face::Back) => !ccw,
                Some(eframe::wgpu::Face::Front) => ccw,
                None => false,
            };
            if hidden {
                continue;
            }
            if let Some(d) = hit(origin, dir, p)
                && best.as_ref().is_none_or(|b| d < b.0)
            {
                let at = origin + dir * d;
                let c = (0..3)
                    .min_by(|&a, &b| (p[a] - at).length().total_cmp(&(p[b] - at).length()))
                    .unwrap_or(0);
                let pick = Pick {
                    placed: k,
                    mesh: place.mesh,
                    slot: place.slot,
                    triangle: t,
                    vertex: tri[c],
                    corners: p,
                    lines: Vec::new(),
                };
                best = Some((d, pick));
            }
        }
    }
    best.map(|(_, pick)| pick)
}

fn tri_positions(prim: &tbn_core::Primitive, tri: &[u32]) -> Option<[Vec3; 3]> {
    let get = |k: usize| prim.positions.get(*tri.get(k)? as usize).copied();
    Some([get(0)?, get(1)?, get(2)?])
}

fn f3(x: Vec3) -> String {
    format!("({:.4}, {:.4}, {:.4})", x.x, x.y, x.z)
}

/// The panel's lines for a pick. MikkTSpace's frames come from `frames` (computed there
/// if they are not kept yet), so the inspector calls it on a worker thread.
pub(crate) fn describe(
    scene: &Scene,
    diagnostics: &[PrimitiveDiagnostics],
    frames: &dyn FrameSource,
    pick: &Pick,
) -> PanelLines {
    let mut out = Vec::new();
    let Some(mp) = scene
        .meshes
        .get(pick.mesh)
        .and_then(|m| m.primitives.get(pick.slot))
    else {
        return out;
    };
    let prim = &mp.primitive;
    let v = pick.vertex as usize;
    let mut line = |s: String, warn: bool| out.push((s, warn));
    line(
        format!(
            "mesh {} primitive {} triangle {} vertex {v}",
            pick.mesh, mp.index, pick.triangle
        ),
        false,
    );
    if let Some(p) = prim.positions.get(v) {
        line(format!("position {}", f3(*p)), false);
    }
    if let Some(n) = prim.normals.get(v) {
        line(format!("normal {}", f3(*n)), false);
    }
    let uv_set = examined_uv_set(scene, prim);
    if let Some(uv) = prim.uvs(uv_set).and_then(|u| u.get(v)) {
        line(format!("uv{uv_set} ({:.4}, {:.4})", uv.x, uv.y), false);
    } else {
        line("no UVs: no tangent frame from UVs".to_owned(), true);
    }
    let stored: Option<Vec4> = prim.tangents.as_ref().and_then(|t| t.get(v).copied());
    if let Some(t) = stored {
        let b = prim
            .normals
            .get(v)
            .map_or(Vec3::ZERO, |n| n.cross(t.truncate()) * t.w);
        line(format!("stored T {} w {:+}", f3(t.truncate()), t.w), false);
        // glTF: bitangent = cross(N, T.xyz) * w.
        line(format!("stored B {}", f3(b)), false);
    }
    let key = FramesKey {
        mesh: pick.mesh,
        slot: pick.slot,
        method: TangentMethod::MikkTSpace,
        uv_set,
    };
    match frames.frames(key, prim) {
        Ok(f) => frame_lines(prim, &f, v, stored, &mut line),
        Err(e) => line(format!("no MikkTSpace frame: {e}"), true),
    }
    if let Some(d) = diagnostics
        .iter()
        .find(|d| d.mesh == pick.mesh && d.primitive == mp.index)
    {
        layout_lines(prim, d, pick, &mut line);
    }
    out
}

/// MikkTSpace's frame of vertex `v`, how many distinct frames its corners have, and the
/// stored tangent's difference from it.
fn frame_lines(
    prim: &tbn_core::Primitive,
    f: &TangentFrames,
    v: usize,
    stored: Option<Vec4>,
    line: &mut impl FnMut(String, bool),
) {
    let corners: Vec<Vec4> = prim
        .indices
        .iter()
        .enumerate()
        .filter(|&(_, &i)| i as usize == v)
        .map(|(c, _)| f.corner(&prim.indices, c))
        .collect();
    let Some(&t) = f.per_original_vertex().get(v) else {
        return;
    };
    let b = prim.normals[v].cross(t.truncate()) * t.w;
    line(
        format!("MikkTSpace T {} w {:+}", f3(t.truncate()), t.w),
        false,
    );
    line(format!("MikkTSpace B {}", f3(b)), false);
    let mut distinct: Vec<[u32; 4]> = corners
        .iter()
        .map(|c| c.to_array().map(f32::to_bits))
        .collect();
    distinct.sort_unstable();
    distinct.dedup();
    let split = distinct.len() > 1;
    line(
        format!(
            "{} corners, {} distinct frames{}",
            corners.len(),
            distinct.len(),
            if split {
                ": the corners disagree, the vertex is split"
            } else {
                ""
            }
        ),
        split,
    );
    if let Some(s) = stored {
        let a = tbn_core::diagnostics::angle_deg(s.truncate(), t.truncate());
        let agrees = s.w == t.w;
        line(
            format!(
                "stored vs MikkTSpace: {a:.4}°, w {}",
                if agrees { "agrees" } else { "DIFFERS" }
            ),
            !agrees || a > 1.0,
        );
    }
}

/// Whether the picked vertex is on a UV seam, and its island.
fn layout_lines(
    prim: &tbn_core::Primitive,
    d: &PrimitiveDiagnostics,
    pick: &Pick,
    line: &mut impl FnMut(String, bool),
) {
    let idx = &prim.indices;
    let on_seam = d.seam_edges.iter().any(|&(t, k)| {
        let a = idx.get(3 * t as usize + k as usize);
        let b = idx.get(3 * t as usize + NEXT_CORNER[k as usize]);
        a == Some(&pick.vertex) || b == Some(&pick.vertex)
    });
    line(
        if on_seam {
            "on a UV seam".to_owned()
        } else {
            "not on a UV seam".to_owned()
        },
        false,
    );
    if let Some(&island) = d.triangle_island.get(pick.triangle) {
        let mirrored = d
            .island_mirrored
            .get(island as usize)
            .copied()
            .unwrap_or(false);
        let size = d.triangle_island.iter().filter(|&&i| i == island).count();
        line(
            format!(
                "UV island {island} of {} ({size} triangles){}",
                d.islands.count,
                if mirrored {
                    ", mirrored (w = −1)"
                } else {
                    ""
                }
            ),
            false,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_triangle_hits() {
        let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
        // Straight down onto the triangle from z = 2: distance 2.
        assert_eq!(hit(Vec3::new(0.25, 0.25, 2.0), -Vec3::Z, tri), Some(2.0));
        // Outside the triangle, behind the origin, and parallel: no hit.
        assert_eq!(hit(Vec3::new(0.9, 0.9, 2.0), -Vec3::Z, tri), None);
        assert_eq!(hit(Vec3::new(0.25, 0.25, 2.0), Vec3::Z, tri), None);
        assert_eq!(hit(Vec3::new(0.25, 0.25, 2.0), Vec3::X, tri), None);
    }

    #[test]
    fn back_faces_of_single_sided_gltf_materials_are_not_picked() {
        // One triangle in z = 0, counter-clockwise from +Z, single-sided glTF material.
        let prim = tbn_core::Primitive {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            indices: vec![0, 1, 2],
            material: Some(0),
            ..tbn_core::Primitive::empty(tbn_core::UvConvention::TopLeft)
        };
        let mut scene = Scene::from_primitive(prim);
        scene.format = tbn_core::SourceFormat::Gltf;
        scene.materials.push(tbn_core::Material::default());
        let at = Vec3::new(0.25, 0.25, 0.0);
        let front = at + Vec3::Z;
        let behind = at - Vec3::Z;
        assert!(pick_at(&scene, front, -Vec3::Z, true).is_some());
        assert!(pick_at(&scene, behind, Vec3::Z, true).is_none());
        // Culling off, or a double-sided material: both sides.
        assert!(pick_at(&scene, behind, Vec3::Z, false).is_some());
        scene.materials[0].double_sided = true;
        assert!(pick_at(&scene, behind, Vec3::Z, true).is_some());
        // A mirroring placement swaps the sides.
        scene.materials[0].double_sided = false;
        scene.instances[0].transform = glam::Mat4::from_scale(Vec3::new(1.0, 1.0, -1.0));
        assert!(pick_at(&scene, behind, Vec3::Z, true).is_some());
        assert!(pick_at(&scene, front, -Vec3::Z, true).is_none());
    }

    #[test]
    fn picking_the_built_in_scene_from_the_front_finds_the_nearest_surface() {
        let scene = tbn_render::default_scene();
        let diagnostics = tbn_core::diagnostics::examine_scene(&scene);
        // Straight down the normal of the first triangle, from far outside the scene.
        let place = tbn_render::placed_primitives(&scene)[0];
        let prim0 = &scene.meshes[place.mesh].primitives[place.slot].primitive;
        let p = [0, 1, 2].map(|k| {
            place
                .transform
                .transform_point3(prim0.positions[prim0.indices[k] as usize])
        });
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        let origin = (p[0] + p[1] + p[2]) / 3.0 + n * 100.0;
        let mut pick = pick_at(&scene, origin, -n, true).expect("hits");
        pick.lines = describe(
            &scene,
            &diagnostics,
            &tbn_core::tangent_stage::Generate,
            &pick,
        );
        // The picked corner is a vertex of the picked triangle, nearest the ray.
        let prim = &scene.meshes[pick.mesh].primitives[pick.slot].primitive;
        let tri = &prim.indices[3 * pick.triangle..3 * pick.triangle + 3];
        assert!(tri.contains(&pick.vertex));
        assert!(pick.lines[0].0.contains(&format!("vertex {}", pick.vertex)));
        assert!(pick.lines.iter().any(|l| l.0.starts_with("MikkTSpace T")));
        assert!(pick.lines.iter().any(|l| l.0.starts_with("UV island")));
        // Nothing behind the camera.
        assert!(pick_at(&scene, origin, n, true).is_none());
    }
}
