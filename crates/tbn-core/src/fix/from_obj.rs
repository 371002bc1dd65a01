//! An OBJ scene as a new glTF document: its meshes (with the tangents their normal maps
//! need, vertices split where the method splits them), the MTL's base colour and normal
//! map, and its images — embedded in a `.glb`, referred to beside a `.gltf`.
//!
//! OBJ's UV origin is bottom-left and glTF's top-left, so every UV is written as
//! (u, 1 − v); the tangents need no change, because the methods already run on the
//! bottom-left UVs either way (see [`crate::UvConvention`]).

use std::path::Path;

use glam::{Vec2, Vec3};
use serde_json::{Map, Value, json};

use super::edit::Editor;
use super::{Action, Change, Container, FixError, FixOptions, Fixed, write};
use crate::error::LoadError;
use crate::material::{Material, TextureRef};
use crate::mesh::{ImageSource, Primitive, Scene, UvConvention};
use crate::policy::{self, Decision};
use crate::tangents::TangentFrames;

/// Writes OBJ `scene` (loaded from `path`) as glTF of kind `container`, with tangents
/// where its materials need them; a `.gltf`'s buffer file is named `bin_name`.
///
/// # Errors
/// An image cannot be read (for a `.glb`, which embeds them), or a method fails.
pub fn obj_to_gltf(
    scene: &Scene,
    path: &Path,
    options: &FixOptions,
    container: Container,
    bin_name: &str,
) -> Result<Fixed, FixError> {
    let mut root = Map::new();
    root.insert(
        "asset".into(),
        json!({ "version": "2.0", "generator": write::SIGNATURE }),
    );
    let mut ed = Editor {
        root,
        main: 0,
        main_bytes: Vec::new(),
    };
    ed.array("buffers").push(json!({ "byteLength": 0 }));
    let dir = path.parent().unwrap_or(Path::new(""));
    let external = images(&mut ed, scene, dir, container)?;
    for m in &scene.materials {
        let material = material(&mut ed, m);
        ed.array("materials").push(material);
    }
    let mut changes = Vec::new();
    for (m, _, mp) in scene.slots() {
        let (primitive, action) =
            primitive(&mut ed, scene, &mp.primitive, options).map_err(|source| {
                FixError::Tangents {
                    path: path.to_owned(),
                    mesh: m,
                    primitive: mp.index,
                    source,
                }
            })?;
        let mesh = json!({ "name": scene.meshes[m].name, "primitives": [primitive] });
        ed.array("meshes").push(mesh);
        changes.push(Change {
            mesh: m,
            primitive: mp.index,
            action,
        });
    }
    let nodes: Vec<Value> = scene
        .instances
        .iter()
        .map(|i| json!({ "mesh": i.mesh }))
        .collect();
    let count = nodes.len();
    ed.root.insert("nodes".into(), Value::Array(nodes));
    ed.root.insert(
        "scenes".into(),
        json!([{ "nodes": (0..count).collect::<Vec<_>>() }]),
    );
    ed.root.insert("scene".into(), 0.into());
    let (document, bin) = write::serialize(ed, container, Some(bin_name));
    Ok(Fixed {
        document,
        bin,
        external,
        changes,
        changed: true,
    })
}

/// The images: embedded as buffer views in a `.glb`, by relative URI in a `.gltf` (the
/// returned paths, for the caller to copy beside it).
fn images(
    ed: &mut Editor,
    scene: &Scene,
    dir: &Path,
    container: Container,
) -> Result<Vec<String>, FixError> {
    let mut external = Vec::new();
    for image in &scene.images {
        let ImageSource::Path(file) = &image.source else {
            ed.array("images").push(json!({}));
            continue;
        };
        let mime = match file
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
        {
            Some(e) if e == "jpg" || e == "jpeg" => "image/jpeg",
            Some(e) if e == "webp" => "image/webp",
            _ => "image/png",
        };
        let entry = match container {
            Container::Glb => {
                let bytes = std::fs::read(file).map_err(|source| LoadError::Io {
                    path: file.clone(),
                    source,
                })?;
                let view = ed.add_view(&bytes, None, None);
                json!({ "bufferView": view, "mimeType": mime, "name": image.name })
            }
            Container::Gltf => {
                let relative = file
                    .strip_prefix(dir)
                    .unwrap_or(file)
                    .to_string_lossy()
                    .replace('\\', "/");
                external.push(relative.clone());
                json!({ "uri": write::uri_path(&relative), "name": image.name })
            }
        };
        ed.array("images").push(entry);
    }
    Ok(external)
}

/// A texture (and its sampler) for `t`; returns the texture index.
fn texture(ed: &mut Editor, t: &TextureRef) -> usize {
    let sampler =
        json!({ "wrapS": t.sampler.wrap_s.gltf_code(), "wrapT": t.sampler.wrap_t.gltf_code() });
    let samplers = ed.array("samplers");
    let s = match samplers.iter().position(|x| *x == sampler) {
        Some(s) => s,
        None => {
            samplers.push(sampler);
            samplers.len() - 1
        }
    };
    let textures = ed.array("textures");
    textures.push(json!({ "source": t.image, "sampler": s }));
    textures.len() - 1
}

/// The glTF material of an MTL material: base colour (factor and texture) and normal map;
/// not metallic, fully rough; both sides drawn, as OBJ viewers draw them.
fn material(ed: &mut Editor, m: &Material) -> Value {
    let mut pbr = json!({
        "baseColorFactor": m.base_color_factor.to_array(),
        "metallicFactor": 0.0,
        "roughnessFactor": 1.0,
    });
    if let Some(t) = &m.base_color_texture {
        pbr["baseColorTexture"] = json!({ "index": texture(ed, t), "texCoord": t.tex_coord });
    }
    let mut out = json!({ "pbrMetallicRoughness": pbr, "doubleSided": true });
    if let Some(name) = &m.name {
        out["name"] = name.clone().into();
    }
    if let Some(n) = &m.normal_texture {
        let mut normal =
            json!({ "index": texture(ed, &n.texture), "texCoord": n.texture.tex_coord });
        if n.scale != 1.0 {
            normal["scale"] = n.scale.into();
        }
        out["normalTexture"] = normal;
    }
    out
}

/// The glTF primitive of OBJ primitive `p`, with tangents where its material needs them.
fn primitive(
    ed: &mut Editor,
    scene: &Scene,
    p: &Primitive,
    options: &FixOptions,
) -> Result<(Value, Action), crate::error::TangentError> {
    let (frames, action): (Option<TangentFrames>, Action) =
        match policy::decide(scene, p, super::policy(options)) {
            Decision::Generate { method, uv_set, .. } => {
                let (f, action) = super::generate(p, method, uv_set, options)?;
                (Some(f), action)
            }
            Decision::Impossible { reason } => (None, Action::Left { reason }),
            _ => (None, Action::NotNeeded),
        };
    // The output's vertices: the input's, then the copies a split made.
    let source: Vec<u32> = match &frames {
        Some(f) => f.source_vertices().collect(),
        None => (0..p.positions.len() as u32).collect(),
    };
    let gather3 = |v: &[Vec3]| -> Vec<Vec3> { source.iter().map(|&i| v[i as usize]).collect() };
    let positions = gather3(&p.positions);
    let mut attributes = Map::new();
    attributes.insert(
        "POSITION".into(),
        vec3_accessor(ed, &positions, true).into(),
    );
    attributes.insert(
        "NORMAL".into(),
        vec3_accessor(ed, &gather3(&p.normals), false).into(),
    );
    for (set, uvs) in p.uv_sets.iter().enumerate() {
        let uvs: Vec<Vec2> = source
            .iter()
            .map(|&i| uvs[i as usize])
            // glTF's UV origin is top-left: (u, v) bottom-left is (u, 1 − v) there.
            .map(|uv| match p.uv_convention {
                UvConvention::BottomLeft => Vec2::new(uv.x, 1.0 - uv.y),
                UvConvention::TopLeft => uv,
            })
            .collect();
        let floats: Vec<f32> = uvs.iter().flat_map(|v| v.to_array()).collect();
        let a = ed.add_floats(&floats, "VEC2", 2);
        attributes.insert(format!("TEXCOORD_{set}"), a.into());
    }
    if let Some(f) = &frames {
        let floats: Vec<f32> = f.tangents.iter().flat_map(|t| t.to_array()).collect();
        let a = ed.add_floats(&floats, "VEC4", 4);
        attributes.insert("TANGENT".into(), a.into());
    }
    let indices = match &frames {
        // Made from `p.indices`: the lengths agree.
        Some(f) => std::borrow::Cow::Owned(f.indices(&p.indices)?),
        None => std::borrow::Cow::Borrowed(&p.indices[..]),
    };
    let i = ed.add_indices(&indices);
    let mut out = json!({ "attributes": attributes, "indices": i });
    if let Some(m) = p.material {
        out["material"] = m.into();
    }
    Ok((out, action))
}

/// A VEC3 FLOAT accessor of `values`, with `min`/`max` when asked (POSITION needs them).
fn vec3_accessor(ed: &mut Editor, values: &[Vec3], bounds: bool) -> usize {
    let floats: Vec<f32> = values.iter().flat_map(|v| v.to_array()).collect();
    let index = ed.add_floats(&floats, "VEC3", 3);
    if bounds {
        let min = values
            .iter()
            .copied()
            .fold(Vec3::splat(f32::INFINITY), Vec3::min);
        let max = values
            .iter()
            .copied()
            .fold(Vec3::splat(f32::NEG_INFINITY), Vec3::max);
        let a = &mut ed.array("accessors")[index];
        a["min"] = min.to_array().into();
        a["max"] = max.to_array().into();
    }
    index
}
