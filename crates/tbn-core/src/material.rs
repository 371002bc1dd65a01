//! Materials as normal mapping needs them: images (not decoded), the textures that use
//! them with their UV set, `KHR_texture_transform` and sampler, and the material's base
//! colour, normal texture and sidedness.

use std::path::PathBuf;
use std::sync::Arc;

use glam::{Mat3, Vec2, Vec3, Vec4};

/// Where a texture's encoded bytes come from. Nothing is decoded at load time.
#[derive(Clone, Debug, PartialEq)]
pub enum ImageSource {
    /// A file on disk (URI already percent-decoded and resolved against the asset's folder).
    Path(PathBuf),
    /// Bytes embedded in the asset (a GLB buffer view or a data URI).
    Bytes {
        /// The encoded image.
        bytes: Arc<[u8]>,
        /// MIME type, when the file gives one.
        mime_type: Option<String>,
    },
    /// An image the loader could not get (a remote URI, a broken `data:` URI), with the
    /// reason; no material uses it (see [`crate::Scene::skipped`]).
    Unavailable(String),
}

/// An image referenced by the scene's materials.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Name or URI from the file, for messages.
    pub name: Option<String>,
    /// Where to get the encoded bytes.
    pub source: ImageSource,
}

impl Image {
    /// Reads the encoded bytes (from disk when the image is a path).
    pub fn encoded_bytes(&self) -> Result<Arc<[u8]>, crate::error::TextureError> {
        match &self.source {
            ImageSource::Path(path) => std::fs::read(path).map(Arc::from).map_err(|source| {
                crate::error::TextureError::Read {
                    path: path.clone(),
                    source,
                }
            }),
            ImageSource::Bytes { bytes, .. } => Ok(bytes.clone()),
            ImageSource::Unavailable(reason) => Err(crate::error::TextureError::Unavailable {
                name: self.name.clone().unwrap_or_default(),
                reason: reason.clone(),
            }),
        }
    }

    /// Decodes the pixels. Normal maps are data: the result is linear, never sRGB-converted.
    ///
    /// The dimensions are checked before any pixel is allocated: at most
    /// [`MAX_IMAGE_SIDE`] texels a side and [`MAX_IMAGE_BYTES`] decoded, so an image that
    /// claims 100000 × 100000 is refused at once.
    #[cfg(feature = "decode")]
    pub fn decode(&self) -> Result<image::DynamicImage, crate::error::TextureError> {
        let bytes = self.encoded_bytes()?;
        let name = || self.name.clone().unwrap_or_default();
        let mut reader = image::ImageReader::new(std::io::Cursor::new(&bytes[..]))
            .with_guessed_format()
            .map_err(|e| crate::error::TextureError::Decode {
                name: name(),
                source: image::ImageError::IoError(e),
            })?;
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_IMAGE_SIDE);
        limits.max_image_height = Some(MAX_IMAGE_SIDE);
        limits.max_alloc = Some(MAX_IMAGE_BYTES);
        reader.limits(limits);
        reader
            .decode()
            .map_err(|source| crate::error::TextureError::Decode {
                name: name(),
                source,
            })
    }
}

/// The largest image side [`Image::decode`] accepts, in texels.
pub const MAX_IMAGE_SIDE: u32 = 16_384;
/// The most memory [`Image::decode`] lets a decoder allocate, in bytes (1 GiB: a 16384²
/// RGBA8 image).
pub const MAX_IMAGE_BYTES: u64 = 1 << 30;

/// `KHR_texture_transform`: uv' = T(offset) · R(rotation) · S(scale) · uv.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct TextureTransform {
    /// Translation in UV units.
    pub offset: Vec2,
    /// Rotation in radians, counter-clockwise in UV space.
    pub rotation: f32,
    /// Scale.
    pub scale: Vec2,
    /// Overrides the texture reference's UV set when present.
    pub tex_coord: Option<u32>,
}

impl TextureTransform {
    /// uv' = T(offset) · R(rotation) · S(scale) · uv as a 3×3 matrix on (u, v, 1), in
    /// glTF's UV space (origin at the image's top-left, v down): what the renderer's shader
    /// and the seam measure ([`crate::seams`]) apply to a texture's UVs.
    ///
    /// The rotation is u' = c·u + s·v, v' = −s·u + c·v, as the Khronos glTF Sample Viewer
    /// and three.js apply it: on a quad whose v runs down the screen, a positive angle shows
    /// the image turned clockwise. The GLSL listing in the extension's text,
    /// `mat3(cos, sin, 0, −sin, cos, 0, 0, 0, 1)`, runs the other way in glTF's v-down space
    /// (KhronosGroup/glTF issue #1563); `TextureTransformTest`'s rotation tile, whose arrow
    /// must point at its green marker, tells the two apart (tbn-render's
    /// `tests/conformance.rs`).
    #[must_use]
    pub fn matrix(&self) -> Mat3 {
        let (s, c) = self.rotation.sin_cos();
        let translation = Mat3::from_cols(Vec3::X, Vec3::Y, self.offset.extend(1.0));
        // Columns: (c, −s) is where u goes, (s, c) where v goes.
        let rotation = Mat3::from_cols(Vec3::new(c, -s, 0.0), Vec3::new(s, c, 0.0), Vec3::Z);
        let scale = Mat3::from_diagonal(self.scale.extend(1.0));
        translation * rotation * scale
    }

    /// Applies [`TextureTransform::matrix`] to one UV (glTF's top-left convention).
    #[must_use]
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        (self.matrix() * uv.extend(1.0)).truncate()
    }
}

/// How a sampler treats texture coordinates outside [0, 1] (glTF `wrapS` / `wrapT`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum WrapMode {
    /// `REPEAT` (10497), glTF's default.
    #[default]
    Repeat,
    /// `CLAMP_TO_EDGE` (33071).
    ClampToEdge,
    /// `MIRRORED_REPEAT` (33648).
    MirroredRepeat,
}

impl WrapMode {
    /// Every mode with its glTF (OpenGL) code.
    const CODES: [(WrapMode, u32); 3] = [
        (WrapMode::Repeat, 10497),
        (WrapMode::ClampToEdge, 33071),
        (WrapMode::MirroredRepeat, 33648),
    ];

    /// The mode of a glTF `wrapS`/`wrapT` code.
    #[must_use]
    pub fn from_gltf(code: u64) -> Option<WrapMode> {
        Self::CODES
            .iter()
            .find(|(_, c)| u64::from(*c) == code)
            .map(|(m, _)| *m)
    }

    /// The glTF code of the mode.
    #[must_use]
    pub fn gltf_code(self) -> u32 {
        Self::CODES
            .iter()
            .find(|(m, _)| *m == self)
            .map_or(10497, |(_, c)| *c)
    }
}

/// Filtering within one mip level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Filter {
    /// `NEAREST`: the closest texel.
    Nearest,
    /// `LINEAR`: bilinear.
    Linear,
}

/// glTF `minFilter`: filtering within a level, and whether and how mip levels are used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum MinFilter {
    /// `NEAREST` (9728): level 0 only.
    Nearest,
    /// `LINEAR` (9729): level 0 only.
    Linear,
    /// `NEAREST_MIPMAP_NEAREST` (9984).
    NearestMipmapNearest,
    /// `LINEAR_MIPMAP_NEAREST` (9985).
    LinearMipmapNearest,
    /// `NEAREST_MIPMAP_LINEAR` (9986).
    NearestMipmapLinear,
    /// `LINEAR_MIPMAP_LINEAR` (9987).
    LinearMipmapLinear,
}

impl MinFilter {
    /// The filter within a level.
    #[must_use]
    pub fn within_level(self) -> Filter {
        match self {
            MinFilter::Nearest
            | MinFilter::NearestMipmapNearest
            | MinFilter::NearestMipmapLinear => Filter::Nearest,
            MinFilter::Linear | MinFilter::LinearMipmapNearest | MinFilter::LinearMipmapLinear => {
                Filter::Linear
            }
        }
    }

    /// The filter between mip levels, or `None` when only level 0 is sampled.
    #[must_use]
    pub fn between_levels(self) -> Option<Filter> {
        match self {
            MinFilter::Nearest | MinFilter::Linear => None,
            MinFilter::NearestMipmapNearest | MinFilter::LinearMipmapNearest => {
                Some(Filter::Nearest)
            }
            MinFilter::NearestMipmapLinear | MinFilter::LinearMipmapLinear => Some(Filter::Linear),
        }
    }
}

/// A glTF sampler, as a value: textures that sample alike compare equal, so a renderer
/// can make one GPU sampler per distinct value.
///
/// glTF leaves the filters to the implementation when a sampler omits them; tbn then
/// uses trilinear filtering ([`Sampler::mag`], [`Sampler::min`]). A texture without a
/// sampler samples as [`Sampler::default`]: repeat in both directions, filters unset
/// (glTF 2.0, "Samplers").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Sampler {
    /// `wrapS`: along u.
    pub wrap_s: WrapMode,
    /// `wrapT`: along v.
    pub wrap_t: WrapMode,
    /// `magFilter`, when the file gives one.
    pub mag_filter: Option<Filter>,
    /// `minFilter`, when the file gives one.
    pub min_filter: Option<MinFilter>,
}

impl Sampler {
    /// Clamp to edge in both directions (OBJ's `-clamp on`), filters unset.
    pub const CLAMP: Sampler = Sampler {
        wrap_s: WrapMode::ClampToEdge,
        wrap_t: WrapMode::ClampToEdge,
        mag_filter: None,
        min_filter: None,
    };

    /// The magnification filter in effect: the file's, else bilinear.
    #[must_use]
    pub fn mag(&self) -> Filter {
        self.mag_filter.unwrap_or(Filter::Linear)
    }

    /// The minification filter in effect: the file's, else trilinear.
    #[must_use]
    pub fn min(&self) -> MinFilter {
        self.min_filter.unwrap_or(MinFilter::LinearMipmapLinear)
    }
}

/// A material's use of an image.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct TextureRef {
    /// Index into [`crate::Scene::images`].
    pub image: usize,
    /// The UV set it samples with (`texCoord`).
    pub tex_coord: u32,
    /// `KHR_texture_transform`, if given.
    pub transform: Option<TextureTransform>,
    /// How it is sampled (the texture's glTF sampler).
    pub sampler: Sampler,
}

impl TextureRef {
    /// The UV set actually used, honouring the transform's override.
    #[must_use]
    pub fn uv_set(&self) -> u32 {
        self.transform
            .and_then(|t| t.tex_coord)
            .unwrap_or(self.tex_coord)
    }
}

/// A tangent-space normal texture.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct NormalTexture {
    /// The image and how it is sampled.
    pub texture: TextureRef,
    /// `normalTexture.scale` (OBJ `-bm`): multiplies the decoded x and y.
    pub scale: f32,
}

/// The parts of a material that matter for normal mapping.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Material {
    /// Name from the file.
    pub name: Option<String>,
    /// Base colour factor (linear RGBA).
    pub base_color_factor: Vec4,
    /// Base colour texture (sRGB).
    pub base_color_texture: Option<TextureRef>,
    /// Normal texture (linear).
    pub normal_texture: Option<NormalTexture>,
    /// `KHR_materials_clearcoat`'s clearcoat normal texture: it, too, reads a tangent
    /// space (tbn draws without it, but the tangent policy provides for it).
    pub clearcoat_normal_texture: Option<NormalTexture>,
    /// `KHR_materials_anisotropy`'s anisotropy texture: its directions are in tangent
    /// space.
    pub anisotropy_texture: Option<TextureRef>,
    /// `KHR_materials_anisotropy`'s `anisotropyStrength` (0 without the extension): above
    /// 0 the highlight stretches along the tangent, texture or not.
    pub anisotropy_strength: f32,
    /// Rendered from both sides.
    pub double_sided: bool,
}

impl Material {
    /// Whether anything in the material reads a tangent space: a normal texture, a
    /// clearcoat normal texture, or anisotropy (glTF 2.0 and its `KHR_materials_clearcoat`
    /// / `KHR_materials_anisotropy` extensions).
    #[must_use]
    pub fn needs_tangents(&self) -> bool {
        self.tangent_reader().is_some()
    }

    /// What reads the tangent frame, and the UV set tangents are derived from: the normal
    /// texture, else the clearcoat normal texture, else the anisotropy texture, else
    /// anisotropy without a texture (UV set 0).
    #[must_use]
    pub fn tangent_reader(&self) -> Option<(&'static str, u32)> {
        let texture = |what: &'static str, t: &TextureRef| (what, t.uv_set());
        self.normal_texture
            .as_ref()
            .map(|n| texture("normal texture", &n.texture))
            .or_else(|| {
                self.clearcoat_normal_texture
                    .as_ref()
                    .map(|n| texture("clearcoat normal texture", &n.texture))
            })
            .or_else(|| {
                self.anisotropy_texture
                    .as_ref()
                    .map(|t| texture("anisotropy texture", t))
            })
            .or((self.anisotropy_strength > 0.0).then_some(("anisotropic material", 0)))
    }
}
