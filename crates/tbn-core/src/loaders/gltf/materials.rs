//! Images, textures, samplers and materials: what the renderer samples and how.

use std::path::Path;
use std::sync::Arc;

use glam::{Vec2, Vec4};
use gltf::Document;

use super::uris::{decode_data_uri, uri_to_path};
use crate::error::LoadError;
use crate::mesh::{
    Filter, Image, ImageSource, Material, MinFilter, NormalTexture, Sampler, TextureRef,
    TextureTransform, WrapMode,
};

pub(super) fn load_images(
    document: &Document,
    buffers: &[Vec<u8>],
    base_dir: Option<&Path>,
    path: &Path,
) -> Result<Vec<Image>, LoadError> {
    let malformed = |message: String| LoadError::MalformedGltf {
        path: path.to_owned(),
        message,
    };
    let mut images = Vec::with_capacity(document.as_json().images.len());
    for (i, image) in document.as_json().images.iter().enumerate() {
        let mime_type = image.mime_type.as_ref().map(|m| m.0.clone());
        let (name, source) = if let Some(view_index) = image.buffer_view {
            let view = document.views().nth(view_index.value()).ok_or_else(|| {
                malformed(format!("image {i}: no buffer view {}", view_index.value()))
            })?;
            let buffer = view.buffer().index();
            let bytes = view
                .offset()
                .checked_add(view.length())
                .and_then(|end| buffers.get(buffer)?.get(view.offset()..end))
                .ok_or_else(|| LoadError::Buffer {
                    path: path.to_owned(),
                    buffer,
                    message: format!(
                        "image {i}: buffer view {} (offset {}, length {}) is past the end of the buffer",
                        view.index(),
                        view.offset(),
                        view.length()
                    ),
                })?;
            (
                image.name.clone(),
                ImageSource::Bytes {
                    bytes: Arc::from(bytes),
                    mime_type,
                },
            )
        } else if let Some(uri) = &image.uri {
            match decode_data_uri(uri) {
                Some(decoded) => {
                    let (bytes, uri_mime) =
                        decoded.map_err(|m| malformed(format!("image {i}: {m}")))?;
                    (
                        image.name.clone(),
                        ImageSource::Bytes {
                            bytes: Arc::from(bytes),
                            mime_type: mime_type.or(uri_mime),
                        },
                    )
                }
                None => (
                    image.name.clone().or_else(|| Some(uri.clone())),
                    ImageSource::Path(
                        uri_to_path(uri, base_dir)
                            .map_err(|m| malformed(format!("image {i}: {m}")))?,
                    ),
                ),
            }
        } else {
            return Err(malformed(format!(
                "image {i} has neither a uri nor a bufferView"
            )));
        };
        images.push(Image { name, source });
    }
    Ok(images)
}

pub(super) fn texture_ref(info: &gltf::texture::Info<'_>) -> TextureRef {
    TextureRef {
        image: info.texture().source().index(),
        tex_coord: info.tex_coord(),
        transform: info.texture_transform().map(|t| TextureTransform {
            offset: Vec2::from(t.offset()),
            rotation: t.rotation(),
            scale: Vec2::from(t.scale()),
            tex_coord: t.tex_coord(),
        }),
        sampler: sampler(&info.texture()),
    }
}

/// The texture's sampler as a value; a texture without one gets glTF's defaults (repeat,
/// filters left to the renderer).
pub(super) fn sampler(texture: &gltf::Texture<'_>) -> Sampler {
    use gltf::texture::{MagFilter, MinFilter as M, WrappingMode};
    let s = texture.sampler();
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => WrapMode::Repeat,
        WrappingMode::ClampToEdge => WrapMode::ClampToEdge,
        WrappingMode::MirroredRepeat => WrapMode::MirroredRepeat,
    };
    Sampler {
        wrap_s: wrap(s.wrap_s()),
        wrap_t: wrap(s.wrap_t()),
        mag_filter: s.mag_filter().map(|f| match f {
            MagFilter::Nearest => Filter::Nearest,
            MagFilter::Linear => Filter::Linear,
        }),
        min_filter: s.min_filter().map(|f| match f {
            M::Nearest => MinFilter::Nearest,
            M::Linear => MinFilter::Linear,
            M::NearestMipmapNearest => MinFilter::NearestMipmapNearest,
            M::LinearMipmapNearest => MinFilter::LinearMipmapNearest,
            M::NearestMipmapLinear => MinFilter::NearestMipmapLinear,
            M::LinearMipmapLinear => MinFilter::LinearMipmapLinear,
        }),
    }
}

/// Reads a `KHR_texture_transform` object from raw JSON (where `gltf` leaves it for
/// `normalTexture`), with the extension's defaults.
pub(super) fn parse_texture_transform(
    value: &gltf::json::Value,
) -> Result<TextureTransform, String> {
    let object = value
        .as_object()
        .ok_or("KHR_texture_transform is not an object")?;
    let vec2 = |key: &str, default: Vec2| -> Result<Vec2, String> {
        let Some(v) = object.get(key) else {
            return Ok(default);
        };
        match v.as_array().map(Vec::as_slice) {
            Some([x, y]) => match (x.as_f64(), y.as_f64()) {
                (Some(x), Some(y)) => Ok(Vec2::new(x as f32, y as f32)),
                _ => Err(format!("KHR_texture_transform.{key} is not two numbers")),
            },
            _ => Err(format!("KHR_texture_transform.{key} is not two numbers")),
        }
    };
    let rotation = match object.get("rotation") {
        None => 0.0,
        Some(v) => v
            .as_f64()
            .ok_or("KHR_texture_transform.rotation is not a number")? as f32,
    };
    let tex_coord = match object.get("texCoord") {
        None => None,
        Some(v) => Some(
            v.as_u64()
                .and_then(|t| u32::try_from(t).ok())
                .ok_or("KHR_texture_transform.texCoord is not a set index")?,
        ),
    };
    Ok(TextureTransform {
        offset: vec2("offset", Vec2::ZERO)?,
        rotation,
        scale: vec2("scale", Vec2::ONE)?,
        tex_coord,
    })
}

pub(super) fn transform_is_finite(t: &Option<TextureTransform>) -> bool {
    t.is_none_or(|t| t.offset.is_finite() && t.rotation.is_finite() && t.scale.is_finite())
}

pub(super) fn load_materials(document: &Document) -> Result<Vec<Material>, String> {
    let mut materials = Vec::with_capacity(document.materials().len());
    for material in document.materials() {
        let i = material.index().unwrap_or_default();
        let pbr = material.pbr_metallic_roughness();
        let base_color_factor = Vec4::from_array(pbr.base_color_factor());
        let base_color_texture = pbr.base_color_texture().map(|info| texture_ref(&info));
        let normal_texture = match material.normal_texture() {
            None => None,
            Some(normal) => {
                let transform = normal
                    .extension_value("KHR_texture_transform")
                    .map(parse_texture_transform)
                    .transpose()
                    .map_err(|m| format!("material {i}: normalTexture: {m}"))?;
                Some(NormalTexture {
                    texture: TextureRef {
                        image: normal.texture().source().index(),
                        tex_coord: normal.tex_coord(),
                        transform,
                        sampler: sampler(&normal.texture()),
                    },
                    scale: normal.scale(),
                })
            }
        };
        let finite = base_color_factor.is_finite()
            && transform_is_finite(&base_color_texture.and_then(|t| t.transform))
            && normal_texture
                .is_none_or(|n| n.scale.is_finite() && transform_is_finite(&n.texture.transform));
        if !finite {
            return Err(format!(
                "material {i}: a factor, scale or texture transform is not finite"
            ));
        }
        materials.push(Material {
            name: material.name().map(str::to_owned),
            base_color_factor,
            base_color_texture,
            normal_texture,
            double_sided: material.double_sided(),
        });
    }
    Ok(materials)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_transform_json() {
        let value: gltf::json::Value =
            gltf::json::deserialize::from_str(r#"{"scale":[3,3],"texCoord":1}"#).expect("json");
        let t = parse_texture_transform(&value).expect("valid");
        assert_eq!(t.offset, Vec2::ZERO);
        assert_eq!(t.rotation, 0.0);
        assert_eq!(t.scale, Vec2::splat(3.0));
        assert_eq!(t.tex_coord, Some(1));
        let bad: gltf::json::Value =
            gltf::json::deserialize::from_str(r#"{"scale":[3]}"#).expect("json");
        assert!(parse_texture_transform(&bad).is_err());
    }
}
