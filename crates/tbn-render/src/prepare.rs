//! The CPU half of an upload: tangents decided by the policy (or a method), vertices
//! expanded where a method split them, method differences, and textures decoded with their
//! mip chains. [`prepare`] touches no GPU, so it can run on any thread (the inspector runs
//! it in the background); [`crate::Renderer::upload_prepared`] then only creates buffers.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use glam::{Mat4, Vec2, Vec3, Vec4};
use tbn_core::policy::{self, Decision, Resolved, TangentPolicy};
use tbn_core::{Scene, SourceFormat};

use crate::RenderError;
use crate::camera::Bounds;
use crate::renderer::{MaterialUniform, UploadOptions, uv_matrix};
use crate::textures::{self, TextureData};

/// One placed primitive, ready for buffers.
pub(crate) struct PreparedPrimitive {
    pub(crate) positions: Vec<Vec3>,
    pub(crate) normals: Vec<Vec3>,
    pub(crate) uvs: Vec<Vec2>,
    pub(crate) tangents: Option<Vec<Vec4>>,
    pub(crate) bitangents: Option<Vec<Vec3>>,
    /// Per output vertex: the largest angle, over the corners that use it, to
    /// `UploadOptions::diff_against`, degrees (180 where the signs differ).
    pub(crate) diff: Option<Vec<f32>>,
    pub(crate) indices: Vec<u32>,
    pub(crate) transform: Mat4,
    /// Positions in [`PreparedScene::textures`].
    pub(crate) base_texture: Option<usize>,
    pub(crate) normal_texture: Option<usize>,
    pub(crate) material: MaterialUniform,
    /// Which face to cull: glTF's single-sided materials cull back faces, and a placement
    /// with a negative determinant flips which side is the back.
    pub(crate) cull: Option<wgpu::Face>,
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

    /// The face the renderer culls for this placement (with front faces counter-clockwise
    /// on screen), when [`crate::RenderOptions::cull_back_faces`] is on.
    ///
    /// glTF: `doubleSided` false, also on the default material, means back faces are not
    /// drawn; a node transform with a negative determinant makes clockwise triangles the
    /// front, so the counter-clockwise ones are culled. OBJ and generated scenes say
    /// nothing of sidedness: every face of theirs is drawn.
    pub fn cull_face(&self, scene: &Scene) -> Option<wgpu::Face> {
        let gltf = matches!(scene.format, SourceFormat::Gltf | SourceFormat::Glb);
        let material = self
            .primitive(scene)
            .and_then(|p| scene.material_of(&p.primitive));
        (gltf && !material.is_some_and(|m| m.double_sided)).then(|| {
            if self.transform.determinant() < 0.0 {
                wgpu::Face::Front
            } else {
                wgpu::Face::Back
            }
        })
    }
}

/// The placed primitives of a scene in upload order: every instance's mesh primitives, or
/// every mesh at the origin when the scene has no instances.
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
    /// Bounds of the placed geometry (world space).
    pub bounds: Bounds,
    /// The decision made for each primitive, in upload order.
    pub decisions: Vec<Decision>,
    /// Each uploaded primitive, in upload order: which one it is and where it is placed.
    pub placed: Vec<Placed>,
    /// Largest per-vertex method difference where the signs agree, degrees.
    pub max_diff_deg: f32,
}

/// Decoded textures with their mips, by (image index, as normal map), kept between the
/// uploads of one scene: preparing it again for another view decodes nothing twice. The
/// keys are image indices, so a cache belongs to one scene; start a new one when the
/// scene's images change.
#[derive(Default)]
pub struct TextureCache(Mutex<HashMap<(usize, bool), Arc<TextureData>>>);

impl TextureCache {
    /// How many decoded textures it holds.
    pub fn len(&self) -> usize {
        self.0.lock().map_or(0, |m| m.len())
    }

    /// Holds none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn get(&self, key: (usize, bool)) -> Option<Arc<TextureData>> {
        self.0.lock().ok()?.get(&key).cloned()
    }

    fn insert(&self, key: (usize, bool), data: Arc<TextureData>) {
        if let Ok(mut m) = self.0.lock() {
            m.insert(key, data);
        }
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
    let mut textures_out: Vec<Arc<TextureData>> = Vec::new();
    // (image, as normal map) → position in `textures_out`: decoded once per image and use.
    let mut decoded: HashMap<(usize, bool), usize> = HashMap::new();
    let mut primitives = Vec::new();
    let mut decisions = Vec::new();
    let mut points = Vec::new();
    let mut max_diff = 0.0f32;
    let placed = placed_primitives(scene);
    for place in &placed {
        let transform = place.transform;
        {
            let Some(mp) = place.primitive(scene) else {
                continue;
            };
            let prim = &mp.primitive;
            let material = scene.material_of(prim);
            let normal_texture = material.and_then(|m| m.normal_texture);
            let pol = match options.method {
                Some(m) if options.all_tangents => TangentPolicy::Always(m),
                Some(m) => TangentPolicy::Regenerate(m),
                // Stored tangents are what a frame view should show, when there are some.
                None if options.all_tangents && prim.tangents.is_none() => {
                    TangentPolicy::Always(tbn_core::TangentMethod::MikkTSpace)
                }
                None => TangentPolicy::Auto,
            };
            let decision = policy::decide(scene, prim, pol);
            let resolved = match (&decision, options.method) {
                // The decision names the method by its CLI name, which does not carry
                // Lengyel's weighting: generate with the method asked for.
                (Decision::Generate { uv_set, .. }, Some(m)) => {
                    Resolved::Generated(tbn_core::generate(
                        prim,
                        &tbn_core::TangentOptions {
                            uv_set: *uv_set,
                            ..tbn_core::TangentOptions::new(m)
                        },
                    )?)
                }
                _ => policy::resolve(prim, &decision)?,
            };
            // Expand to the output vertices of the tangent method (splits included).
            let (source, indices, tangents): (Vec<u32>, Vec<u32>, Option<Vec<Vec4>>) =
                match resolved {
                    Resolved::Generated(f) => (f.source_vertex, f.indices, Some(f.tangents)),
                    Resolved::Stored(t) => (
                        (0..prim.vertex_count() as u32).collect(),
                        prim.indices.clone(),
                        Some(t),
                    ),
                    Resolved::None => (
                        (0..prim.vertex_count() as u32).collect(),
                        prim.indices.clone(),
                        None,
                    ),
                };
            let uv_set = normal_texture.map_or(0, |n| n.texture.uv_set() as usize);
            let uvs: Vec<Vec2> = match prim.uvs(uv_set) {
                Some(set) => source.iter().map(|&v| set[v as usize]).collect(),
                None => vec![Vec2::ZERO; source.len()],
            };
            let positions: Vec<Vec3> = source.iter().map(|&v| prim.positions[v as usize]).collect();
            let normals: Vec<Vec3> = source.iter().map(|&v| prim.normals[v as usize]).collect();
            points.extend(positions.iter().map(|&p| transform.transform_point3(p)));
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
            let diff = match (&tangents, options.diff_against) {
                (Some(t), Some(method)) if prim.uvs(uv_set).is_some() || !method.needs_uvs() => {
                    let other = tbn_core::generate(
                        prim,
                        &tbn_core::TangentOptions {
                            uv_set,
                            ..tbn_core::TangentOptions::new(method)
                        },
                    )?;
                    // Corner by corner (B may split a vertex where A does not): each output
                    // vertex of A gets the largest angle over the corners that use it.
                    let mut d = vec![0.0f32; t.len()];
                    for (c, &v) in indices.iter().enumerate() {
                        let (Some(a), Some(slot)) = (t.get(v as usize), d.get_mut(v as usize))
                        else {
                            continue;
                        };
                        let b = other.corner(c);
                        let ang = if a.w != b.w {
                            180.0
                        } else {
                            tbn_core::diagnostics::angle_deg(a.truncate(), b.truncate())
                        };
                        *slot = slot.max(ang);
                    }
                    // Sign mismatches (180°) saturate the scale anyway: the top of the
                    // scale is the largest angle where the signs agree.
                    max_diff = d
                        .iter()
                        .copied()
                        .filter(|&x| x < 180.0)
                        .fold(max_diff, f32::max);
                    Some(d)
                }
                _ => None,
            };
            let mut texture = |image: usize, normal: bool| -> Result<usize, RenderError> {
                if let Some(&k) = decoded.get(&(image, normal)) {
                    return Ok(k);
                }
                let data = match cache.get((image, normal)) {
                    Some(data) => data,
                    None => {
                        let img = scene
                            .images
                            .get(image)
                            .ok_or(RenderError::MissingImage(image))?
                            .decode()?;
                        let data = Arc::new(if normal {
                            textures::normal_map(&img)
                        } else {
                            textures::base_color(&img)
                        });
                        cache.insert((image, normal), data.clone());
                        data
                    }
                };
                textures_out.push(data);
                decoded.insert((image, normal), textures_out.len() - 1);
                Ok(textures_out.len() - 1)
            };
            let base_texture = match material.and_then(|m| m.base_color_texture) {
                Some(t) => Some(texture(t.image, false)?),
                None => None,
            };
            let normal_tex = match normal_texture {
                Some(n) => Some(texture(n.texture.image, true)?),
                None => None,
            };
            let material_uniform = MaterialUniform {
                base_color: material
                    .map_or(Vec4::splat(0.8).with_w(1.0), |m| m.base_color_factor)
                    .to_array(),
                normal_uv: uv_matrix(normal_texture.and_then(|n| n.texture.transform)),
                base_uv: uv_matrix(
                    material
                        .and_then(|m| m.base_color_texture)
                        .and_then(|t| t.transform),
                ),
                normal_scale: normal_texture.map_or(1.0, |n| n.scale),
                flags: if base_texture.is_some() { 4 } else { 0 },
                view: 0,
                diff_max_deg: 5.0,
            };
            let cull = place.cull_face(scene);
            primitives.push(PreparedPrimitive {
                cull,
                positions,
                normals,
                uvs,
                tangents,
                bitangents,
                diff,
                indices,
                transform,
                base_texture,
                normal_texture: normal_tex,
                material: material_uniform,
            });
            decisions.push(decision);
        }
    }
    Ok(PreparedScene {
        primitives,
        textures: textures_out,
        bounds: Bounds::of(points),
        decisions,
        placed,
        max_diff_deg: max_diff,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prepared_scene_is_send() {
        fn send<T: Send + 'static>() {}
        send::<PreparedScene>();
    }

    fn diffs(a: tbn_core::TangentMethod, b: tbn_core::TangentMethod) -> (f32, Vec<f32>) {
        let options = UploadOptions {
            method: Some(a),
            all_tangents: true,
            explicit_bitangents: false,
            diff_against: Some(b),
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
}
