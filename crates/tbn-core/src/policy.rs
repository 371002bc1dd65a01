//! Which primitives need tangents, and where they come from.
//!
//! Model only what the scene requires: tangents are a per-vertex `Vec4` that only a
//! tangent-space normal map (or another tangent consumer such as anisotropy) reads. The
//! default [`TangentPolicy::Auto`] keeps valid stored tangents, generates MikkTSpace only
//! for primitives whose material has a normal texture and that have the UV set it samples,
//! and generates nothing otherwise. Every decision comes with its reason;
//! [`crate::tangent_stage`] carries decisions out.

use crate::mesh::{Primitive, Scene};
use crate::tangents::TangentMethod;

/// How to choose tangents for each primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TangentPolicy {
    /// Keep valid stored tangents; otherwise MikkTSpace where a normal texture needs it.
    #[default]
    Auto,
    /// Ignore stored tangents and run this method wherever a normal texture needs it.
    Regenerate(TangentMethod),
    /// Run this method on every primitive that has the UVs for it, needed or not.
    Always(TangentMethod),
}

/// What the policy decided for one primitive.
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(tag = "action", rename_all = "kebab-case"))]
pub enum Decision {
    /// Use the file's TANGENT attribute as it is.
    KeepStored {
        /// Why.
        reason: String,
    },
    /// Generate with this method from this UV set.
    Generate {
        /// The method (serialised by its name).
        method: TangentMethod,
        /// The UV set.
        uv_set: usize,
        /// Why.
        reason: String,
    },
    /// No tangents: nothing reads them.
    NotNeeded {
        /// Why.
        reason: String,
    },
    /// Tangents are needed but cannot be made.
    Impossible {
        /// Why.
        reason: String,
    },
}

impl Decision {
    /// The decision's reason.
    #[must_use]
    pub fn reason(&self) -> &str {
        match self {
            Decision::KeepStored { reason }
            | Decision::Generate { reason, .. }
            | Decision::NotNeeded { reason }
            | Decision::Impossible { reason } => reason,
        }
    }
}

/// Tolerance on `| |T.xyz| − 1 |` for stored tangents to count as valid.
pub const UNIT_TOLERANCE: f32 = 1e-3;

/// Why stored tangents are unusable, or `None` when they are valid: finite, unit length
/// within [`UNIT_TOLERANCE`], and w exactly ±1 (glTF 2.0 §3.7.2.1).
#[must_use]
pub fn stored_tangent_problem(primitive: &Primitive) -> Option<String> {
    let tangents = primitive.tangents.as_ref()?;
    if let Some(v) = tangents.iter().position(|t| !t.is_finite()) {
        return Some(format!("stored tangent of vertex {v} is not finite"));
    }
    if let Some(v) = tangents
        .iter()
        .position(|t| (t.truncate().length() - 1.0).abs() > UNIT_TOLERANCE)
    {
        return Some(format!(
            "stored tangent of vertex {v} has length {}",
            tangents[v].truncate().length()
        ));
    }
    if let Some(v) = tangents.iter().position(|t| t.w != 1.0 && t.w != -1.0) {
        return Some(format!(
            "stored tangent of vertex {v} has w = {}, not ±1",
            tangents[v].w
        ));
    }
    None
}

/// Decides for one primitive of `scene`.
#[must_use]
pub fn decide(scene: &Scene, primitive: &Primitive, policy: TangentPolicy) -> Decision {
    // The texture that reads the frame: the normal texture, or a clearcoat normal or
    // anisotropy texture of KHR_materials_clearcoat / KHR_materials_anisotropy.
    let tangent_texture = scene
        .material_of(primitive)
        .and_then(|m| m.tangent_reader());
    let uv_set = tangent_texture.map_or(0, |(_, set)| set as usize);
    let has_uvs = primitive.uvs(uv_set).is_some();
    let generate = |method: TangentMethod, reason: String| Decision::Generate {
        method,
        uv_set,
        reason,
    };
    match policy {
        TangentPolicy::Always(method) => {
            if !method.needs_uvs() || has_uvs {
                generate(method, "the policy generates tangents everywhere".into())
            } else {
                Decision::Impossible {
                    reason: format!("{method} needs TEXCOORD_{uv_set}, which is absent"),
                }
            }
        }
        TangentPolicy::Auto | TangentPolicy::Regenerate(_) => {
            let stored_problem = stored_tangent_problem(primitive);
            if policy == TangentPolicy::Auto
                && primitive.tangents.is_some()
                && stored_problem.is_none()
            {
                return Decision::KeepStored {
                    reason: "the file has valid tangents".into(),
                };
            }
            let method = match policy {
                TangentPolicy::Regenerate(m) => m,
                _ => TangentMethod::MikkTSpace,
            };
            match (tangent_texture, has_uvs) {
                (None, _) => Decision::NotNeeded {
                    reason: match stored_problem {
                        Some(p) => format!("no normal texture (stored tangents dropped: {p})"),
                        None => "no normal texture".into(),
                    },
                },
                (Some((what, _)), false) if method.needs_uvs() => Decision::Impossible {
                    reason: format!(
                        "the {what} samples TEXCOORD_{uv_set}, which the primitive lacks"
                    ),
                },
                (Some((what, _)), _) => generate(
                    method,
                    match (stored_problem, policy) {
                        (Some(p), _) => format!("{what}; stored tangents invalid: {p}"),
                        (None, TangentPolicy::Regenerate(_)) if primitive.tangents.is_some() => {
                            format!("{what}; the policy replaces stored tangents")
                        }
                        _ => format!("{what} and no stored tangents"),
                    },
                ),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{Material, NormalTexture, TextureRef};
    use glam::{Vec2, Vec3, Vec4};

    fn scene(normal_map: bool, tangents: Option<Vec<Vec4>>, uvs: bool) -> Scene {
        let primitive = Primitive {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            uv_sets: if uvs {
                vec![vec![Vec2::ZERO, Vec2::X, Vec2::Y]]
            } else {
                vec![]
            },
            tangents,
            indices: vec![0, 1, 2],
            material: Some(0),
            ..Primitive::empty(crate::mesh::UvConvention::TopLeft)
        };
        let mut s = Scene::from_primitive(primitive);
        s.materials.push(Material {
            normal_texture: normal_map.then_some(NormalTexture {
                texture: TextureRef {
                    image: 0,
                    tex_coord: 0,
                    transform: None,
                    sampler: Default::default(),
                },
                scale: 1.0,
            }),
            ..Default::default()
        });
        s
    }

    fn auto(s: &Scene) -> Decision {
        decide(s, &s.meshes[0].primitives[0].primitive, TangentPolicy::Auto)
    }

    #[test]
    fn auto_policy_decisions() {
        let good = Some(vec![Vec4::new(1.0, 0.0, 0.0, 1.0); 3]);
        let bad = Some(vec![Vec4::new(1.0, 0.0, 0.0, 0.5); 3]);
        assert!(matches!(
            auto(&scene(true, good.clone(), true)),
            Decision::KeepStored { .. }
        ));
        // Valid tangents are kept even without a normal map (anisotropy reads them too).
        assert!(matches!(
            auto(&scene(false, good, true)),
            Decision::KeepStored { .. }
        ));
        assert!(matches!(
            auto(&scene(true, None, true)),
            Decision::Generate {
                method: TangentMethod::MikkTSpace,
                uv_set: 0,
                ..
            }
        ));
        let d = auto(&scene(true, bad.clone(), true));
        assert!(d.reason().contains("w = 0.5"), "{d:?}");
        assert!(matches!(d, Decision::Generate { .. }));
        assert!(matches!(
            auto(&scene(false, None, true)),
            Decision::NotNeeded { .. }
        ));
        assert!(matches!(
            auto(&scene(false, bad, true)),
            Decision::NotNeeded { .. }
        ));
        assert!(matches!(
            auto(&scene(true, None, false)),
            Decision::Impossible { .. }
        ));
    }
}
