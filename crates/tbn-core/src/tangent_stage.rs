//! The tangent stage: for one primitive, the policy's ([`crate::policy`]) decision carried
//! out, as one result that everything downstream (a renderer's upload, diagnostics, a
//! method comparison, a picked vertex's panel) reads instead of running a method again.
//!
//! Generated frames come from a [`FrameSource`]: [`Generate`] runs the method every time;
//! a [`FramesCache`] keeps each primitive's frames per method and UV set, so that the
//! callers of one scene share them.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use glam::Vec4;

use crate::error::{MeshError, TangentError};
use crate::mesh::{Primitive, Scene};
use crate::policy::{self, Decision, TangentPolicy};
use crate::tangents::{TangentFrames, TangentMethod, TangentOptions};

/// Which frames: a primitive of a scene (by mesh index and position in the mesh's
/// primitives), the method and the UV set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FramesKey {
    /// Mesh index in [`Scene::meshes`].
    pub mesh: usize,
    /// Position in that mesh's `primitives`.
    pub slot: usize,
    /// The method.
    pub method: TangentMethod,
    /// The UV set the frames are derived from.
    pub uv_set: usize,
}

/// Where generated tangent frames come from.
pub trait FrameSource: Sync {
    /// The frames `key.method` gives `primitive` (the one `key` names) from `key.uv_set`.
    ///
    /// # Errors
    /// As [`crate::generate`].
    fn frames(
        &self,
        key: FramesKey,
        primitive: &Primitive,
    ) -> Result<Arc<TangentFrames>, TangentError>;
}

/// Runs the method on every call.
#[derive(Clone, Copy, Debug, Default)]
pub struct Generate;

impl FrameSource for Generate {
    fn frames(
        &self,
        key: FramesKey,
        primitive: &Primitive,
    ) -> Result<Arc<TangentFrames>, TangentError> {
        let options = TangentOptions {
            uv_set: key.uv_set,
            ..TangentOptions::new(key.method)
        };
        crate::generate(primitive, &options).map(Arc::new)
    }
}

type Slot = Arc<OnceLock<Result<Arc<TangentFrames>, TangentError>>>;

/// Frames kept per [`FramesKey`], each computed once however many threads ask for it at
/// the same time. Its keys name primitives by index, so a cache belongs to one scene:
/// start a new one when the scene changes.
#[derive(Default)]
pub struct FramesCache(Mutex<HashMap<FramesKey, Slot>>);

impl FramesCache {
    /// An empty cache.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// How many results it holds (errors included).
    #[must_use]
    pub fn len(&self) -> usize {
        self.0.lock().map_or(0, |m| m.len())
    }

    /// Holds none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl FrameSource for FramesCache {
    fn frames(
        &self,
        key: FramesKey,
        primitive: &Primitive,
    ) -> Result<Arc<TangentFrames>, TangentError> {
        // The map is locked only to find the slot; the method runs outside the lock, and
        // `OnceLock` makes a second caller wait for the first one's result.
        let slot: Slot = match self.0.lock() {
            Ok(mut map) => map.entry(key).or_default().clone(),
            // A thread panicked while holding the lock: compute without caching.
            Err(_) => return Generate.frames(key, primitive),
        };
        slot.get_or_init(|| Generate.frames(key, primitive)).clone()
    }
}

/// The tangents a primitive ends up with under a decision.
#[derive(Clone, Debug, PartialEq)]
pub enum Resolved {
    /// The file's tangents, one per vertex.
    Stored(Vec<Vec4>),
    /// Generated frames (possibly with split vertices).
    Generated(Arc<TangentFrames>),
    /// No tangents.
    None,
}

impl Resolved {
    /// The tangents, one per output vertex (none for [`Resolved::None`]).
    #[must_use]
    pub fn tangents(&self) -> Option<&[Vec4]> {
        match self {
            Resolved::Stored(t) => Some(t),
            Resolved::Generated(f) => Some(&f.tangents),
            Resolved::None => None,
        }
    }

    /// The triangle list over the output vertices: the primitive's own (borrowed) unless a
    /// method split vertices.
    ///
    /// # Errors
    /// [`MeshError::AttributeCount`] when the frames were made for an index list of
    /// another length than `primitive`'s.
    pub fn indices<'a>(
        &'a self,
        primitive: &'a Primitive,
    ) -> Result<std::borrow::Cow<'a, [u32]>, MeshError> {
        match self {
            Resolved::Generated(f) if !f.remapped.is_empty() => {
                Ok(std::borrow::Cow::Owned(f.indices(&primitive.indices)?))
            }
            Resolved::Generated(f) if f.corner_count != primitive.indices.len() => {
                Err(MeshError::AttributeCount {
                    attribute: "index list".into(),
                    count: primitive.indices.len(),
                    expected: f.corner_count,
                })
            }
            _ => Ok(std::borrow::Cow::Borrowed(&primitive.indices)),
        }
    }

    /// The frame of corner `c` (position `c` in the index list), if there are tangents.
    #[must_use]
    pub fn corner(&self, primitive: &Primitive, c: usize) -> Option<Vec4> {
        let indices = &primitive.indices;
        match self {
            Resolved::Generated(f) => {
                (c < f.corner_count && c < indices.len()).then(|| f.corner(indices, c))
            }
            _ => self.tangents()?.get(*indices.get(c)? as usize).copied(),
        }
    }

    /// `attribute` (one value per original vertex) for every output vertex.
    ///
    /// # Errors
    /// [`MeshError::AttributeCount`] when `attribute` does not have one value per original
    /// vertex of `primitive`.
    pub fn expand<T: Copy>(
        &self,
        primitive: &Primitive,
        attribute: &[T],
    ) -> Result<Vec<T>, MeshError> {
        match self {
            Resolved::Generated(f) => f.expand(attribute),
            Resolved::Stored(_) | Resolved::None => {
                if attribute.len() == primitive.vertex_count() {
                    Ok(attribute.to_vec())
                } else {
                    Err(MeshError::AttributeCount {
                        attribute: "expanded attribute".into(),
                        count: attribute.len(),
                        expected: primitive.vertex_count(),
                    })
                }
            }
        }
    }
}

/// One primitive's tangent stage: what the policy decided and what that produced.
#[derive(Clone, Debug, PartialEq)]
pub struct PrimitiveTangents {
    /// The decision, with its reason.
    pub decision: Decision,
    /// The tangents it gave.
    pub resolved: Resolved,
}

impl PrimitiveTangents {
    /// Decides for the primitive `(mesh, slot)` of `scene` with `policy`, and carries the
    /// decision out, generated frames taken from `source`.
    ///
    /// # Errors
    /// A method that fails (see [`crate::generate`]).
    pub fn new(
        scene: &Scene,
        (mesh, slot): (usize, usize),
        primitive: &Primitive,
        policy: TangentPolicy,
        source: &dyn FrameSource,
    ) -> Result<Self, TangentError> {
        let decision = policy::decide(scene, primitive, policy);
        let resolved = match &decision {
            Decision::KeepStored { .. } => primitive
                .tangents
                .clone()
                .map_or(Resolved::None, Resolved::Stored),
            &Decision::Generate { method, uv_set, .. } => {
                let key = FramesKey {
                    mesh,
                    slot,
                    method,
                    uv_set,
                };
                Resolved::Generated(source.frames(key, primitive)?)
            }
            Decision::NotNeeded { .. } | Decision::Impossible { .. } => Resolved::None,
        };
        Ok(PrimitiveTangents { decision, resolved })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FaceWeighting;

    fn scene() -> Scene {
        let mut s = Scene::from_primitive(crate::analytic::torus(16, 8, 1.0, 0.3, true).primitive);
        s.meshes[0].primitives[0].primitive.material = Some(0);
        s.materials.push(crate::Material {
            normal_texture: Some(crate::NormalTexture {
                texture: crate::TextureRef {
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

    #[test]
    fn a_cache_computes_each_frames_once_and_serves_them_to_every_caller() {
        let s = scene();
        let prim = &s.meshes[0].primitives[0].primitive;
        let cache = FramesCache::new();
        let policy = TangentPolicy::Regenerate(TangentMethod::Lengyel(FaceWeighting::Uniform));
        let a = PrimitiveTangents::new(&s, (0, 0), prim, policy, &cache).expect("generates");
        let b = PrimitiveTangents::new(&s, (0, 0), prim, policy, &cache).expect("generates");
        let (Resolved::Generated(fa), Resolved::Generated(fb)) = (&a.resolved, &b.resolved) else {
            panic!("{a:?}");
        };
        assert!(Arc::ptr_eq(fa, fb));
        assert_eq!(cache.len(), 1);
        // The weighting travels with the decision: the frames are Lengyel's uniform ones.
        assert_eq!(fa.method, TangentMethod::Lengyel(FaceWeighting::Uniform));
        // Generating again gives the same frames.
        let fresh = PrimitiveTangents::new(&s, (0, 0), prim, policy, &Generate).expect("gen");
        assert_eq!(fresh, a);
        // From many threads at once: still one entry, one computation.
        let many = FramesCache::new();
        std::thread::scope(|sc| {
            for _ in 0..4 {
                sc.spawn(|| {
                    PrimitiveTangents::new(&s, (0, 0), prim, TangentPolicy::Auto, &many)
                        .expect("generates")
                });
            }
        });
        assert_eq!(many.len(), 1);
    }

    #[test]
    fn resolved_tangents_expand_attributes_to_split_vertices() {
        let s = scene();
        let prim = &s.meshes[0].primitives[0].primitive;
        let t = PrimitiveTangents::new(&s, (0, 0), prim, TangentPolicy::Auto, &Generate)
            .expect("generates");
        let Resolved::Generated(f) = &t.resolved else {
            panic!("{t:?}");
        };
        // The mirrored torus's mirror seams split vertices: every output vertex copies its source.
        assert!(f.split_vertices > 0);
        let positions = t.resolved.expand(prim, &prim.positions).expect("expands");
        assert_eq!(positions.len(), f.tangents.len());
        for (k, v) in f.source_vertices().enumerate() {
            assert_eq!(positions[k], prim.positions[v as usize]);
        }
        for c in 0..prim.indices.len() {
            assert_eq!(t.resolved.corner(prim, c), Some(f.corner(&prim.indices, c)));
        }
        assert!(t.resolved.expand(prim, &[1u8]).is_err());
        // Stored and no tangents: the attribute as it is.
        let none = Resolved::None;
        assert_eq!(none.expand(prim, &prim.normals), Ok(prim.normals.clone()));
        assert_eq!(none.corner(prim, 0), None);
    }
}
