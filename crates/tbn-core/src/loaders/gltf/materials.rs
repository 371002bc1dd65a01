//! Images, textures, samplers and materials: what the renderer samples and how.
//!
//! An image that cannot be had (a remote URI, KTX2/Basis data the renderer cannot show, a
//! broken `data:` URI) does not stop the file: the textures that use it are dropped from
//! their materials with a note in [`crate::Scene::skipped`], and the material is drawn
//! without them.

use std::sync::Arc;

use glam::{Vec2, Vec4};
use serde_json::Value;

use super::Doc;
use super::json::{Obj, element, top};
use super::uris::{decode_data_uri, has_scheme, uri_to_path};
use super::views::view;
use crate::error::LoadError;
use crate::mesh::{
    Filter, Image, ImageSource, Material, MinFilter, NormalTexture, Sampler, TextureRef,
    TextureTransform, WrapMode,
};

/// Every image of the document; one that cannot be had is kept as
/// [`ImageSource::Unavailable`], with the reason.
pub(super) fn load_images(doc: &Doc<'_>) -> Result<Vec<Image>, LoadError> {
    let list = top(doc.root, "images").map_err(|m| doc.malformed(m))?;
    let mut images = Vec::with_capacity(list.len());
    for (i, value) in list.iter().enumerate() {
        let what = format!("image {i}");
        let image = Obj::new(&what, value).map_err(|m| doc.malformed(m))?;
        let name = image.string("name").ok().flatten().map(str::to_owned);
        let uri = image.string("uri").ok().flatten();
        let source = image_source(doc, &image).unwrap_or_else(ImageSource::Unavailable);
        if let ImageSource::Unavailable(reason) = &source {
            doc.skip(what.clone(), reason.clone());
        }
        images.push(Image {
            name: name.or_else(|| uri.filter(|u| !u.starts_with("data:")).map(str::to_owned)),
            source,
        });
    }
    Ok(images)
}

/// Where an image's bytes are, or why they cannot be had.
fn image_source(doc: &Doc<'_>, image: &Obj<'_>) -> Result<ImageSource, String> {
    let mime_type = image.string("mimeType")?.map(str::to_owned);
    if let Some(v) = image.index("bufferView")? {
        let view = view(doc, v).map_err(|e| e.to_string())?;
        return Ok(ImageSource::Bytes {
            bytes: Arc::from(view.bytes()),
            mime_type,
        });
    }
    let Some(uri) = image.string("uri")? else {
        return Err("has neither a uri nor a bufferView".into());
    };
    if let Some(decoded) = decode_data_uri(uri) {
        let (bytes, uri_mime) = decoded?;
        return Ok(ImageSource::Bytes {
            bytes: Arc::from(bytes),
            mime_type: mime_type.or(uri_mime),
        });
    }
    if has_scheme(uri) {
        return Err(format!("{uri:?} is a remote URI, which tbn does not fetch"));
    }
    Ok(ImageSource::Path(uri_to_path(uri, doc.base_dir)?))
}

/// The image a texture shows: `EXT_texture_webp`'s when there is one (the `image` crate
/// decodes WebP), else `source`; `KHR_texture_basisu` alone cannot be shown.
fn texture_image(doc: &Doc<'_>, texture: usize, images: &[Image]) -> Result<usize, String> {
    let what = format!("texture {texture}");
    let t = element(doc.root, "textures", texture, &what)?;
    let ext_source = |name: &str| {
        t.extension(name)
            .and_then(|e| e.get("source"))
            .and_then(Value::as_u64)
            .map(|s| s as usize)
    };
    let image = ext_source("EXT_texture_webp")
        .or(t.index("source")?)
        .ok_or_else(|| {
            if ext_source("KHR_texture_basisu").is_some() {
                format!("{what} has only a KTX2 image (KHR_texture_basisu), which tbn cannot show")
            } else {
                format!("{what} has no image tbn can show")
            }
        })?;
    match images.get(image).map(|i| &i.source) {
        None => Err(format!("{what}: image {image} does not exist")),
        Some(ImageSource::Unavailable(reason)) => Err(format!("{what}: image {image} {reason}")),
        Some(_) => Ok(image),
    }
}

/// A texture's sampler as a value; without one, glTF's defaults (repeat, filters left to
/// the renderer).
fn sampler(doc: &Doc<'_>, texture: usize) -> Result<Sampler, String> {
    let what = format!("texture {texture}");
    let t = element(doc.root, "textures", texture, &what)?;
    let Some(s) = t.index("sampler")? else {
        return Ok(Sampler::default());
    };
    let what = format!("sampler {s}");
    let s = element(doc.root, "samplers", s, &what)?;
    let wrap = |key: &str| -> Result<WrapMode, String> {
        match s.uint(key)? {
            None => Ok(WrapMode::Repeat),
            Some(code) => WrapMode::from_gltf(code)
                .ok_or_else(|| format!("{what}: {key} {code} is not a wrap mode")),
        }
    };
    let mag_filter = match s.uint("magFilter")? {
        None => None,
        Some(9728) => Some(Filter::Nearest),
        Some(9729) => Some(Filter::Linear),
        Some(other) => return Err(format!("{what}: magFilter {other} is not a filter")),
    };
    let min_filter = match s.uint("minFilter")? {
        None => None,
        Some(9728) => Some(MinFilter::Nearest),
        Some(9729) => Some(MinFilter::Linear),
        Some(9984) => Some(MinFilter::NearestMipmapNearest),
        Some(9985) => Some(MinFilter::LinearMipmapNearest),
        Some(9986) => Some(MinFilter::NearestMipmapLinear),
        Some(9987) => Some(MinFilter::LinearMipmapLinear),
        Some(other) => return Err(format!("{what}: minFilter {other} is not a filter")),
    };
    Ok(Sampler {
        wrap_s: wrap("wrapS")?,
        wrap_t: wrap("wrapT")?,
        mag_filter,
        min_filter,
    })
}

/// Reads a `KHR_texture_transform` object, with the extension's defaults.
fn parse_texture_transform(value: &Value) -> Result<TextureTransform, String> {
    let t = Obj::new("KHR_texture_transform", value)?;
    let tex_coord = t
        .uint("texCoord")?
        .map(|c| c.min(u64::from(u32::MAX)) as u32);
    Ok(TextureTransform {
        offset: Vec2::from(t.floats::<2>("offset")?.unwrap_or([0.0; 2])),
        rotation: t.number("rotation")?.unwrap_or(0.0) as f32,
        scale: Vec2::from(t.floats::<2>("scale")?.unwrap_or([1.0; 2])),
        tex_coord,
    })
}

/// A textureInfo (`baseColorTexture`, `normalTexture` …) as a [`TextureRef`]; `None`, with
/// a note, when its image cannot be shown.
fn texture_ref(
    doc: &Doc<'_>,
    info: &Obj<'_>,
    images: &[Image],
    slot: &str,
) -> Result<Option<TextureRef>, String> {
    let texture = info.required_index("index")?;
    let image = match texture_image(doc, texture, images) {
        Ok(image) => image,
        Err(reason) => {
            doc.skip(slot.to_owned(), format!("dropped: {reason}"));
            return Ok(None);
        }
    };
    let transform = info
        .extension("KHR_texture_transform")
        .map(parse_texture_transform)
        .transpose()
        .map_err(|m| format!("{slot}: {m}"))?;
    if transform
        .is_some_and(|t| !(t.offset.is_finite() && t.rotation.is_finite() && t.scale.is_finite()))
    {
        return Err(format!("{slot}: KHR_texture_transform is not finite"));
    }
    Ok(Some(TextureRef {
        image,
        tex_coord: info.uint("texCoord")?.unwrap_or(0).min(u64::from(u32::MAX)) as u32,
        transform,
        sampler: sampler(doc, texture)?,
    }))
}

/// A normal-texture-like textureInfo (with `scale`) under `key` of `parent`.
fn normal_texture(
    doc: &Doc<'_>,
    parent: &Obj<'_>,
    key: &str,
    scale_key: &str,
    images: &[Image],
    slot: &str,
) -> Result<Option<NormalTexture>, String> {
    let Some(info) = parent.object(key, slot)? else {
        return Ok(None);
    };
    let scale = info.number(scale_key)?.unwrap_or(1.0) as f32;
    if !scale.is_finite() {
        return Err(format!("{slot}: {scale_key} is not finite"));
    }
    Ok(texture_ref(doc, &info, images, slot)?.map(|texture| NormalTexture { texture, scale }))
}

/// Every material of the document.
pub(super) fn load_materials(doc: &Doc<'_>, images: &[Image]) -> Result<Vec<Material>, LoadError> {
    let list = top(doc.root, "materials").map_err(|m| doc.malformed(m))?;
    list.iter()
        .enumerate()
        .map(|(i, v)| material(doc, i, v, images).map_err(|m| doc.malformed(m)))
        .collect()
}

fn material(doc: &Doc<'_>, i: usize, value: &Value, images: &[Image]) -> Result<Material, String> {
    let what = format!("material {i}");
    let m = Obj::new(&what, value)?;
    let pbr_what = format!("{what} pbrMetallicRoughness");
    let pbr = m.object("pbrMetallicRoughness", &pbr_what)?;
    let base_color_factor = match &pbr {
        Some(p) => p.floats::<4>("baseColorFactor")?.unwrap_or([1.0; 4]),
        None => [1.0; 4],
    };
    let base_slot = format!("{what} baseColorTexture");
    let base_color_texture = match &pbr {
        Some(p) => match p.object("baseColorTexture", &base_slot)? {
            Some(info) => texture_ref(doc, &info, images, &base_slot)?,
            None => None,
        },
        None => None,
    };
    let normal_slot = format!("{what} normalTexture");
    let normal = normal_texture(doc, &m, "normalTexture", "scale", images, &normal_slot)?;
    // The other textures that read a tangent space (for the policy and `tbn fix`).
    let clearcoat_slot = format!("{what} clearcoatNormalTexture");
    let clearcoat_normal_texture = match m.extension("KHR_materials_clearcoat") {
        Some(c) => {
            let c = Obj::new(&clearcoat_slot, c)?;
            normal_texture(
                doc,
                &c,
                "clearcoatNormalTexture",
                "scale",
                images,
                &clearcoat_slot,
            )?
        }
        None => None,
    };
    let anisotropy_slot = format!("{what} anisotropyTexture");
    let (anisotropy_texture, anisotropy_strength) = match m.extension("KHR_materials_anisotropy") {
        Some(a) => {
            let a = Obj::new(&anisotropy_slot, a)?;
            let texture = match a.object("anisotropyTexture", &anisotropy_slot)? {
                Some(info) => texture_ref(doc, &info, images, &anisotropy_slot)?,
                None => None,
            };
            let strength = a.number("anisotropyStrength")?.unwrap_or(0.0) as f32;
            (texture, if strength.is_finite() { strength } else { 0.0 })
        }
        None => (None, 0.0),
    };
    let base_color_factor = Vec4::from_array(base_color_factor);
    if !base_color_factor.is_finite() {
        return Err(format!("{what}: baseColorFactor is not finite"));
    }
    Ok(Material {
        name: m.string("name")?.map(str::to_owned),
        base_color_factor,
        base_color_texture,
        normal_texture: normal,
        clearcoat_normal_texture,
        anisotropy_texture,
        anisotropy_strength,
        double_sided: m.boolean("doubleSided")?.unwrap_or(false),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_transform_json() {
        let value: Value = serde_json::from_str(r#"{"scale":[3,3],"texCoord":1}"#).expect("json");
        let t = parse_texture_transform(&value).expect("valid");
        assert_eq!(t.offset, Vec2::ZERO);
        assert_eq!(t.rotation, 0.0);
        assert_eq!(t.scale, Vec2::splat(3.0));
        assert_eq!(t.tex_coord, Some(1));
        let bad: Value = serde_json::from_str(r#"{"scale":[3]}"#).expect("json");
        assert!(parse_texture_transform(&bad).is_err());
    }
}
