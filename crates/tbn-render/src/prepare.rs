//! The CPU half of an upload: tangents decided by the policy (or a method), vertices
//! expanded where a method split them, UVs moved to the GPU's top-left origin, method
//! differences, and textures decoded with their mip chains. [`prepare`] touches no GPU, so
//! it can run on any thread (the inspector runs it in the background);
//! [`crate::Renderer::upload_prepared`] then only creates buffers.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3, Vec4};
use tbn_core::policy::Decision;
use tbn_core::tangent_stage::{FrameSource, FramesKey, Generate, PrimitiveTangents, Resolved};
use tbn_core::{Material, Primitive, Sampler, Scene, SourceFormat};

use crate::RenderError;
use crate::camera::Bounds;
use crate::options::UploadOptions;
use crate::texture_table::{TextureCache, TextureTable, TextureUse};
use crate::texture_transform::uv_matrix;
use crate::textures::TextureData;
use crate::uniforms::{FLAG_BASE_TEXTURE, FLAG_DOUBLE_SIDED, FLAG_TWO_CHANNEL, MaterialUniform};

/// A texture as one primitive samples it: which decoded texture, with which sampler.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TextureSlot {
    /// Position in [`PreparedScene::textures`].
    pub(crate) texture: usize,
    pub(crate) sampler: Sampler,
}

/// One placed primitive, ready for buffers.
pub(crate) struct PreparedPrimitive {
    pub(crate) positions: Vec<Vec3>,
    pub(crate) normals: Vec<Vec3>,
    /// The UV set the normal texture samples and the tangents come from, with the GPU's
    /// top-left origin.
    pub(crate) uvs: Vec<Vec2>,
    /// The base colour texture's UV set, when it is another set than `uvs`.
    pub(crate) base_uvs: Option<Vec<Vec2>>,
    pub(crate) tangents: Option<Vec<Vec4>>,
    pub(crate) bitangents: Option<Vec<Vec3>>,
    /// Per output vertex: the largest angle, over the corners that use it, to
    /// `UploadOptions::diff_against`, degrees (180 where the signs differ).
    pub(crate) diff: Option<Vec<f32>>,
    pub(crate) indices: Vec<u32>,
    pub(crate) transform: Mat4,
    pub(crate) base_texture: Option<TextureSlot>,
    pub(crate) normal_texture: Option<TextureSlot>,
    pub(crate) material: MaterialUniform,
    /// The winding of front faces (see [`Placed::front_face`]).
    pub(crate) front_face: wgpu::FrontFace,
    /// Back faces are culled when [`crate::RenderOptions::cull_back_faces`] is on.
    pub(crate) single_sided: bool,
}

/// One placed primitive of a scene, in upload order (the order [`crate::LineOptions`]'s
/// `primitive` counts in).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placed {
    /// Mesh index in [`Scene::meshes`].
    pub mesh: usize,
    /// Position in that mesh's `primitives` (not the file's index).
    pub slot: usize,
    /// Model-to-world transform.
    pub transform: Mat4,
}

impl Placed {
    /// The primitive this placement draws, if `scene` has it.
    pub fn primitive<'a>(&self, scene: &'a Scene) -> Option<&'a tbn_core::MeshPrimitive> {
        scene.meshes.get(self.mesh)?.primitives.get(self.slot)
    }

    /// Whether both sides are drawn and lit. glTF: `doubleSided` (false on the default
    /// material) says so; OBJ and generated scenes say nothing of sidedness, so every
    /// face of theirs is drawn and lit from both sides.
    #[must_use]
    pub fn double_sided(&self, scene: &Scene) -> bool {
        let gltf = matches!(scene.format, SourceFormat::Gltf | SourceFormat::Glb);
        let material = self
            .primitive(scene)
            .and_then(|p| scene.material_of(&p.primitive));
        !gltf || material.is_some_and(|m| m.double_sided)
    }

    /// The winding of front faces on screen. glTF 2.0, "Instantiation": "the determinant of
    /// the node's global transform defines the winding order": counter-clockwise when it is
    /// positive, clockwise when a mirroring transform makes it negative.
    #[must_use]
    pub fn front_face(&self) -> wgpu::FrontFace {
        if self.transform.determinant() < 0.0 {
            wgpu::FrontFace::Cw
        } else {
            wgpu::FrontFace::Ccw
        }
    }

    /// The face the renderer culls for this placement, as seen with counter-clockwise
    /// triangles taken as front, when [`crate::RenderOptions::cull_back_faces`] is on: the
    /// back faces of single-sided glTF materials ([`Placed::double_sided`]), which a
    /// mirroring placement turns into the counter-clockwise ones ([`Placed::front_face`]).
    #[must_use]
    pub fn cull_face(&self, scene: &Scene) -> Option<wgpu::Face> {
        (!self.double_sided(scene)).then(|| match self.front_face() {
            wgpu::FrontFace::Cw => wgpu::Face::Front,
            wgpu::FrontFace::Ccw => wgpu::Face::Back,
        })
    }
}

/// The placed primitives of a scene in upload order: every instance's mesh primitives, or
/// every mesh at the origin when the scene has no instances.
#[must_use]
pub fn placed_primitives(scene: &Scene) -> Vec<Placed> {
    let instances: Vec<(usize, Mat4)> = if scene.instances.is_empty() {
        (0..scene.meshes.len())
            .map(|m| (m, Mat4::IDENTITY))
            .collect()
    } else {
        scene
            .instances
            .iter()
            .map(|i| (i.mesh, i.transform))
            .collect()
    };
    instances
        .into_iter()
        .flat_map(|(mesh, transform)| {
            let n = scene.meshes.get(mesh).map_or(0, |m| m.primitives.len());
            (0..n).map(move |slot| Placed {
                mesh,
                slot,
                transform,
            })
        })
        .collect()
}

/// A scene prepared on the CPU for [`crate::Renderer::upload_prepared`]; `Send`, so it can
/// be made on a worker thread.
pub struct PreparedScene {
    pub(crate) primitives: Vec<PreparedPrimitive>,
    pub(crate) textures: Vec<Arc<TextureData>>,
    /// What each of `textures` is, for notices: `image 3 ('normal.png')`.
    pub(crate) texture_names: Vec<String>,
    /// Bounds of the placed geometry (world space).
    pub bounds: Bounds,
    /// The decision made for each primitive, in upload order.
    pub decisions: Vec<Decision>,
    /// Each uploaded primitive, in upload order: which one it is and where it is placed.
    pub placed: Vec<Placed>,
    /// Largest per-vertex method difference where the signs agree, degrees.
    pub max_diff_deg: f32,
}

/// Per output vertex of `resolved`, the largest angle over the corners that use it between
/// its tangent and `method`'s on the same corner, degrees (180 where the signs differ).
/// Corner by corner, since `method` may split a vertex where the tangents in use do not.
fn method_diff(
    prim: &Primitive,
    resolved: &Resolved,
    key: FramesKey,
    frames: &dyn FrameSource,
) -> Result<Option<Vec<f32>>, RenderError> {
    let Some(t) = resolved.tangents() else {
        return Ok(None);
    };
    if prim.uvs(key.uv_set).is_none() && key.method.needs_uvs() {
        return Ok(None);
    }
    let other = frames.frames(key, prim)?;
    let mut d = vec![0.0f32; t.len()];
    for (c, &v) in resolved.indices(prim)?.iter().enumerate() {
        if let (Some(&a), Some(slot)) = (t.get(v as usize), d.get_mut(v as usize)) {
            let b = other.corner(&prim.indices, c);
            *slot = slot.max(tbn_core::diagnostics::frame_angle_deg(a, b));
        }
    }
    Ok(Some(d))
}

/// The UV set `set` of `prim` for every output vertex of `resolved`, moved to the GPU's
/// origin. Zeros when the primitive lacks the set (nothing samples it then but the UV
/// view).
fn gpu_uvs(prim: &Primitive, set: usize, resolved: &Resolved) -> Result<Vec<Vec2>, RenderError> {
    Ok(match prim.uvs(set) {
        // wgpu samples v = 0 at the image's top row: glTF UVs (top-left origin) go up as
        // they are, OBJ and generated UVs (bottom-left, v up) as (u, 1 − v).
        Some(uvs) => resolved
            .expand(prim, uvs)?
            .into_iter()
            .map(|uv| prim.uv_convention.to_v_down(uv))
            .collect(),
        None => vec![Vec2::ZERO; resolved.expand(prim, &prim.positions)?.len()],
    })
}

/// The material uniform of a primitive (the view and the per-render flags are filled in
/// when it is drawn).
fn material_uniform(
    material: Option<&Material>,
    has_base_texture: bool,
    double_sided: bool,
    two_channel: bool,
) -> MaterialUniform {
    let normal = material.and_then(|m| m.normal_texture);
    let mut flags = 0;
    if has_base_texture {
        flags |= FLAG_BASE_TEXTURE;
    }
    if double_sided {
        flags |= FLAG_DOUBLE_SIDED;
    }
    if two_channel {
        flags |= FLAG_TWO_CHANNEL;
    }
    MaterialUniform {
        base_color: material
            .map_or(Vec4::splat(0.8).with_w(1.0), |m| m.base_color_factor)
            .to_array(),
        normal_uv: uv_matrix(normal.and_then(|n| n.texture.transform)),
        base_uv: uv_matrix(
            material
                .and_then(|m| m.base_color_texture)
                .and_then(|t| t.transform),
        ),
        normal_scale: normal.map_or(1.0, |n| n.scale),
        flags,
        view: 0,
        diff_max_deg: 5.0,
    }
}

/// Decides every placed primitive's tangents with the policy (see [`UploadOptions`]),
/// expands split vertices, computes the method difference and decodes the textures.
///
/// # Errors
/// A tangent method that fails, a material that names a missing image, or an image that
/// cannot be decoded.
pub fn prepare(scene: &Scene, options: &UploadOptions) -> Result<PreparedScene, RenderError> {
    prepare_cached(scene, options, &TextureCache::default())
}

/// [`prepare`], taking decoded textures from `cache` and adding the ones it decodes.
///
/// # Errors
/// As [`prepare`].
pub fn prepare_cached(
    scene: &Scene,
    options: &UploadOptions,
    cache: &TextureCache,
) -> Result<PreparedScene, RenderError> {
    prepare_with(scene, options, cache, &Generate)
}

/// [`prepare_cached`], with every generated tangent frame (the policy's and the
/// method-diff reference's) taken from `frames`: a
/// [`FramesCache`](tbn_core::tangent_stage::FramesCache) shared with the rest of an
/// application runs no method twice.
///
/// # Errors
/// As [`prepare`].
pub fn prepare_with(
    scene: &Scene,
    options: &UploadOptions,
    cache: &TextureCache,
    frames: &dyn FrameSource,
) -> Result<PreparedScene, RenderError> {
    let mut table = TextureTable {
        scene,
        cache,
        textures: Vec::new(),
        names: Vec::new(),
        positions: HashMap::new(),
    };
    let mut primitives = Vec::new();
    let mut decisions = Vec::new();
    let mut points = Vec::new();
    let mut max_diff = 0.0f32;
    let placed = placed_primitives(scene);
    for place in &placed {
        let Some(mp) = place.primitive(scene) else {
            continue;
        };
        let prim = &mp.primitive;
        let stage = PrimitiveTangents::new(
            scene,
            (place.mesh, place.slot),
            prim,
            options.policy(prim),
            frames,
        )?;
        let p = prepare_primitive(scene, place, prim, &stage, options, &mut table, frames)?;
        points.extend(
            p.positions
                .iter()
                .map(|&q| place.transform.transform_point3(q)),
        );
        if let Some(d) = &p.diff {
            // Sign mismatches (180°) saturate the scale anyway: the top of the scale is
            // the largest angle where the signs agree.
            max_diff = d
                .iter()
                .copied()
                .filter(|&x| x < 180.0)
                .fold(max_diff, f32::max);
        }
        primitives.push(p);
        decisions.push(stage.decision);
    }
    Ok(PreparedScene {
        primitives,
        textures: table.textures,
        texture_names: table.names,
        bounds: Bounds::of(points),
        decisions,
        placed,
        max_diff_deg: max_diff,
    })
}

/// One placed primitive: its vertices on the GPU's terms (split where its tangents split
/// them), its textures.
fn prepare_primitive(
    scene: &Scene,
    place: &Placed,
    prim: &Primitive,
    stage: &PrimitiveTangents,
    options: &UploadOptions,
    table: &mut TextureTable<'_>,
    frames: &dyn FrameSource,
) -> Result<PreparedPrimitive, RenderError> {
    let material = scene.material_of(prim);
    let normal_texture = material.and_then(|m| m.normal_texture);
    let base_texture = material.and_then(|m| m.base_color_texture);
    let resolved = &stage.resolved;
    // The tangent UV set follows the normal texture (the policy generates from it); a
    // primitive without one shows its base colour set, or TEXCOORD_0, in the UV view.
    let uv_set = normal_texture
        .map(|n| n.texture.uv_set())
        .or(base_texture.map(|t| t.uv_set()))
        .unwrap_or(0) as usize;
    let base_set = base_texture.map(|t| t.uv_set() as usize);
    let uvs = gpu_uvs(prim, uv_set, resolved)?;
    let base_uvs = base_set
        .filter(|&s| s != uv_set)
        .map(|s| gpu_uvs(prim, s, resolved))
        .transpose()?;
    let positions = resolved.expand(prim, &prim.positions)?;
    let normals = resolved.expand(prim, &prim.normals)?;
    let tangents = resolved.tangents().map(<[Vec4]>::to_vec);
    let bitangents = match (&tangents, options.explicit_bitangents) {
        (Some(t), true) => Some(
            t.iter()
                .zip(&normals)
                // glTF: bitangent = cross(N, T.xyz) * w.
                .map(|(t, n)| n.cross(t.truncate()) * t.w)
                .collect::<Vec<Vec3>>(),
        ),
        _ => None,
    };
    let diff = match options.diff_against {
        Some(method) => {
            let key = FramesKey {
                mesh: place.mesh,
                slot: place.slot,
                method,
                uv_set,
            };
            method_diff(prim, resolved, key, frames)?
        }
        None => None,
    };
    let base = base_texture
        .map(|t| table.slot(&t, TextureUse::BaseColor))
        .transpose()?;
    let normal = normal_texture
        .map(|n| {
            let two_channel = options.two_channel;
            table.slot(&n.texture, TextureUse::Normal { two_channel })
        })
        .transpose()?;
    let double_sided = place.double_sided(scene);
    Ok(PreparedPrimitive {
        positions,
        normals,
        uvs,
        base_uvs,
        tangents,
        bitangents,
        diff,
        indices: resolved.indices(prim)?.into_owned(),
        transform: place.transform,
        base_texture: base,
        normal_texture: normal,
        material: material_uniform(material, base.is_some(), double_sided, options.two_channel),
        front_face: place.front_face(),
        single_sided: !double_sided,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use tbn_core::TangentMethod;

    #[test]
    fn prepared_scene_is_send() {
        fn send<T: Send + 'static>() {}
        send::<PreparedScene>();
    }

    fn diffs(a: TangentMethod, b: TangentMethod) -> (f32, Vec<f32>) {
        let options = UploadOptions {
            method: Some(a),
            all_tangents: true,
            diff_against: Some(b),
            ..Default::default()
        };
        let p = prepare(&crate::default_scene(), &options).expect("prepares");
        let all = p
            .primitives
            .iter()
            .flat_map(|q| q.diff.clone().unwrap_or_default())
            .collect();
        (p.max_diff_deg, all)
    }

    #[test]
    fn a_method_against_itself_differs_nowhere_even_at_split_vertices() {
        use tbn_core::TangentMethod as M;
        // The built-in sphere and torus have UV seams, where MikkTSpace splits vertices.
        let (max, all) = diffs(M::MikkTSpace, M::MikkTSpace);
        assert!(!all.is_empty());
        assert_eq!(max, 0.0);
        assert!(all.iter().all(|&d| d == 0.0));
    }

    #[test]
    fn lengyel_weightings_are_compared_as_asked() {
        use tbn_core::FaceWeighting as W;
        use tbn_core::TangentMethod as M;
        let (same, _) = diffs(M::Lengyel(W::Uniform), M::Lengyel(W::Uniform));
        assert_eq!(same, 0.0);
        // Uniform and angle weighting differ on the built-in meshes' uneven triangles (the
        // method's name alone, "lengyel", would have made both angle-weighted).
        let (other, _) = diffs(M::Lengyel(W::Uniform), M::Lengyel(W::Angle));
        assert!(other > 0.0, "{other}");
    }

    #[test]
    fn a_texture_cache_serves_the_next_upload_of_the_scene() {
        let scene = crate::default_scene();
        let cache = TextureCache::default();
        let first = prepare_cached(&scene, &UploadOptions::default(), &cache).expect("prepares");
        assert_eq!(cache.len(), 2);
        let lines = UploadOptions {
            all_tangents: true,
            ..Default::default()
        };
        let second = prepare_cached(&scene, &lines, &cache).expect("prepares");
        assert_eq!(cache.len(), 2);
        // The same decoded data, not a second decode.
        for (a, b) in first.textures.iter().zip(&second.textures) {
            assert!(Arc::ptr_eq(a, b));
        }
        // Reading the normal map as two-channel builds its mips anew.
        let two = UploadOptions {
            two_channel: true,
            ..Default::default()
        };
        prepare_cached(&scene, &two, &cache).expect("prepares");
        assert_eq!(cache.len(), 3);
    }

    #[test]
    fn textures_are_decoded_once_per_image_and_use() {
        // The built-in scene: two primitives share one brick normal map and one base colour.
        let scene = crate::default_scene();
        let p = prepare(&scene, &UploadOptions::default()).expect("prepares");
        assert_eq!(p.primitives.len(), 2);
        assert_eq!(p.textures.len(), 2);
        assert_eq!(
            p.primitives[0].normal_texture,
            p.primitives[1].normal_texture
        );
    }

    #[test]
    fn uvs_reach_the_gpu_with_a_top_left_origin() {
        // The built-in meshes are generated with OBJ's bottom-left origin: v → 1 − v.
        let scene = crate::default_scene();
        let p = prepare(&scene, &UploadOptions::default()).expect("prepares");
        let prim = &scene.meshes[0].primitives[0].primitive;
        assert_eq!(prim.uv_convention, tbn_core::UvConvention::BottomLeft);
        let uvs = prim.uvs(0).expect("UVs");
        let split =
            tbn_core::generate(prim, &tbn_core::TangentOptions::default()).expect("tangents");
        for (k, v) in split.source_vertices().enumerate() {
            let uv = uvs[v as usize];
            assert_eq!(p.primitives[0].uvs[k], Vec2::new(uv.x, 1.0 - uv.y));
        }
        // The base colour samples the same set: no second stream.
        assert!(p.primitives[0].base_uvs.is_none());
    }
}
