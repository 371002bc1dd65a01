//! The seams of every normal-mapped primitive of a scene, with the tangents the renderer
//! would draw (the tangent policy's decision) and the decoded normal map: what `tbn seams`
//! and `tbn check` report.

use std::collections::HashMap;
use std::sync::Arc;

use crate::mesh::Scene;
use crate::policy::TangentPolicy;
use crate::tangent_stage::{FrameSource, PrimitiveTangents};

use super::{Cause, NormalMap, SeamChain, SeamError, SeamInput, SeamOptions, SeamReport};
use crate::diagnostics::{Elements, Finding, MAX_LISTED, Severity};

/// How to read a scene for its seams.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneSeamOptions {
    /// Where tangents come from (Auto: the file's when valid, else MikkTSpace).
    pub policy: TangentPolicy,
    /// Read every normal map as DirectX ("green down").
    pub flip_green: bool,
    /// Read every normal map as two-channel.
    pub two_channel: bool,
    /// The mip level sampled, as the renderer builds it ([`crate::texel::next_mip`]): 0 is
    /// what a surface shows up close; each level up halves the map, as the GPU samples it
    /// from twice as far.
    pub mip_level: u32,
    /// Sampling and visibility.
    pub seams: SeamOptions,
}

impl Default for SceneSeamOptions {
    fn default() -> Self {
        SceneSeamOptions {
            policy: TangentPolicy::Auto,
            flip_green: false,
            two_channel: false,
            mip_level: 0,
            seams: SeamOptions::default(),
        }
    }
}

/// The seams of one primitive.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct PrimitiveSeams {
    /// Mesh index.
    pub mesh: usize,
    /// Primitive index in the file.
    pub primitive: usize,
    /// Position in the mesh's `primitives`.
    pub slot: usize,
    /// Mesh name.
    pub name: Option<String>,
    /// How much the mesh's first placement in the scene scales lengths (the largest
    /// column of its transform; 1 when it is not placed): object-space lengths times this
    /// are world lengths, comparable between primitives.
    pub world_scale: f32,
    /// The measure, or why there is none.
    #[cfg_attr(feature = "serde", serde(serialize_with = "result_as_map"))]
    pub report: Result<SeamReport, String>,
}

#[cfg(feature = "serde")]
fn result_as_map<S: serde::Serializer>(
    r: &Result<SeamReport, String>,
    s: S,
) -> Result<S::Ok, S::Error> {
    use serde::Serialize;
    #[derive(Serialize)]
    #[serde(rename_all = "kebab-case")]
    enum Out<'a> {
        Seams(&'a SeamReport),
        Error(&'a str),
    }
    match r {
        Ok(report) => Out::Seams(report).serialize(s),
        Err(e) => Out::Error(e).serialize(s),
    }
}

/// A decoded normal map: width, height, RGBA8 texels.
type Decoded = (u32, u32, Arc<[u8]>);

/// Measures the seams of every primitive whose material has a normal texture and whose
/// policy decision gives it tangents, in file order. Each image is decoded once.
#[must_use]
pub fn examine_scene(
    scene: &Scene,
    options: &SceneSeamOptions,
    source: &dyn FrameSource,
) -> Vec<PrimitiveSeams> {
    let mut images: HashMap<usize, Result<Decoded, String>> = HashMap::new();
    let mut out = Vec::new();
    for (mesh, slot, mp) in scene.slots() {
        let prim = &mp.primitive;
        let Some(normal) = scene.material_of(prim).and_then(|m| m.normal_texture) else {
            continue;
        };
        let decoded = images
            .entry(normal.texture.image)
            .or_insert_with(|| decode(scene, normal.texture.image, options))
            .clone();
        let report = decoded.and_then(|(w, h, rgba)| {
            let tangents =
                PrimitiveTangents::new(scene, (mesh, slot), prim, options.policy, source)
                    .map_err(|e| e.to_string())?;
            let frames: Option<Vec<_>> = (0..prim.indices.len())
                .map(|c| tangents.resolved.corner(prim, c))
                .collect();
            let frames =
                frames.ok_or_else(|| format!("no tangents: {}", tangents.decision.reason()))?;
            let mut map = NormalMap::new(w, h, &rgba, normal).map_err(|e| e.to_string())?;
            map.flip_green = options.flip_green;
            map.two_channel = options.two_channel;
            let input = SeamInput {
                primitive: prim,
                uv_set: normal.texture.uv_set() as usize,
                frames: &frames,
                map,
            };
            super::measure(&input, &options.seams).map_err(|e: SeamError| e.to_string())
        });
        let world_scale = scene
            .instances
            .iter()
            .find(|i| i.mesh == mesh)
            .map_or(1.0, |i| {
                let m = glam::Mat3::from_mat4(i.transform);
                m.x_axis
                    .length()
                    .max(m.y_axis.length())
                    .max(m.z_axis.length())
            });
        out.push(PrimitiveSeams {
            mesh,
            primitive: mp.index,
            slot,
            name: scene.meshes[mesh].name.clone(),
            world_scale,
            report,
        });
    }
    out
}

/// The image's pixels at the mip level `options` asks for.
fn decode(scene: &Scene, image: usize, options: &SceneSeamOptions) -> Result<Decoded, String> {
    let img = scene
        .images
        .get(image)
        .ok_or_else(|| format!("image {image} does not exist"))?;
    let rgba = img.decode().map_err(|e| e.to_string())?.to_rgba8();
    let (w, h) = rgba.dimensions();
    let (w, h, level) =
        crate::texel::normal_mip_rgba8(rgba.as_raw(), w, h, options.two_channel, options.mip_level);
    Ok((w, h, Arc::from(level)))
}

/// The `tbn check` finding of a primitive with visible seams (`None` without any): how
/// many chains show, the worst one's jump and cause, and the triangles of the worst
/// chains.
#[must_use]
pub fn finding(report: &SeamReport) -> Option<Finding> {
    let visible: Vec<&SeamChain> = report.visible().collect();
    let worst = visible.first()?;
    let cause = match worst.cause {
        Some(Cause::Unexplained) => {
            format!(", cause unclear ({})", Cause::Unexplained.explanation())
        }
        Some(c) => format!(", likely {}: {}", c.name(), c.explanation()),
        None => String::new(),
    };
    let mut triangles: Vec<u32> = Vec::new();
    for c in &visible {
        for t in c.triangles() {
            if triangles.len() < MAX_LISTED && !triangles.contains(&t) {
                triangles.push(t);
            }
        }
    }
    Some(Finding {
        severity: Severity::Warning,
        code: "visible-seams",
        message: format!(
            "{} with a visible jump (p95 ≥ {}°); the worst jumps by {:.1}° (p95){cause}; see `tbn seams`",
            if visible.len() == 1 {
                "1 UV seam chain shades".to_owned()
            } else {
                format!("{} UV seam chains shade", visible.len())
            },
            report.visible_deg,
            worst.jump.p95_deg,
        ),
        elements: Elements::Triangles(triangles),
    })
}
