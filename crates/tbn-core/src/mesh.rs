//! The mesh model: plain arrays of glam types, grouped into a [`Scene`].
//!
//! Data flows one way: a loader fills a [`Scene`], a tangent method reads a
//! [`Primitive`], nothing here knows about GPUs or windows.

use std::path::PathBuf;
use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3, Vec4};

use crate::error::MeshError;

/// Where the origin of a UV set lies, which decides the sign of the bitangent.
///
/// Tangent frames are always built so that the bitangent points towards "image up"
/// (the direction of a normal map's green channel in the OpenGL / glTF convention).
/// With [`UvConvention::BottomLeft`] that is +v; with [`UvConvention::TopLeft`] it is −v.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum UvConvention {
    /// v grows downwards from the image's top-left corner (glTF 2.0, DirectX).
    TopLeft,
    /// v grows upwards from the image's bottom-left corner (OBJ, OpenGL, Blender).
    #[default]
    BottomLeft,
}

impl UvConvention {
    /// Maps a UV of this convention to the bottom-left ("v up") convention that the
    /// tangent methods work in.
    #[inline]
    pub fn to_v_up(self, uv: Vec2) -> Vec2 {
        match self {
            // glTF: Blender-written glTF tangents equal MikkTSpace run on (u, 1 - v);
            // pinned by `tests/assets.rs::stored_tangents_match_generated`.
            UvConvention::TopLeft => Vec2::new(uv.x, 1.0 - uv.y),
            UvConvention::BottomLeft => uv,
        }
    }

    /// Maps a UV of this convention to the top-left ("v down") convention of glTF and of
    /// GPU texture sampling (wgpu, Vulkan, Direct3D and Metal all put v = 0 at the
    /// image's first row).
    #[inline]
    pub fn to_v_down(self, uv: Vec2) -> Vec2 {
        match self {
            UvConvention::TopLeft => uv,
            // OBJ: v = 0 is the image's bottom row.
            UvConvention::BottomLeft => Vec2::new(uv.x, 1.0 - uv.y),
        }
    }
}

/// An indexed triangle list with per-vertex attributes.
///
/// Invariants (checked by [`Primitive::validate`] and by every loader):
/// `normals`, every UV set and `tangents` have `positions.len()` entries;
/// `indices.len()` is a multiple of 3 and every index is `< positions.len()`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Primitive {
    /// Object-space positions.
    pub positions: Vec<Vec3>,
    /// Unit object-space normals, one per position. Reconstructed when the file has none:
    /// flat for glTF, which requires it (the corners are split and stored tangents
    /// dropped), angle-weighted smooth for OBJ.
    pub normals: Vec<Vec3>,
    /// True when [`Primitive::normals`] were reconstructed rather than read from the file.
    pub normals_reconstructed: bool,
    /// UV sets (`TEXCOORD_n` in glTF, the single `vt` set in OBJ), each one per position.
    pub uv_sets: Vec<Vec<Vec2>>,
    /// The convention of every set in [`Primitive::uv_sets`].
    pub uv_convention: UvConvention,
    /// Stored tangents (glTF `TANGENT`), in glTF's convention: bitangent = cross(N, T.xyz) * w.
    pub tangents: Option<Vec<Vec4>>,
    /// Triangle list indices.
    pub indices: Vec<u32>,
    /// Index into [`Scene::materials`].
    pub material: Option<usize>,
}

impl Primitive {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The UV set `n`, if present.
    pub fn uvs(&self, n: usize) -> Option<&[Vec2]> {
        self.uv_sets.get(n).map(Vec::as_slice)
    }

    /// Checks the invariants listed on [`Primitive`]. Non-finite values are allowed
    /// here (tangent methods give them a defined result); loaders reject them.
    pub fn validate(&self) -> Result<(), MeshError> {
        let n = self.positions.len();
        if self.normals.len() != n {
            return Err(MeshError::AttributeCount {
                attribute: "NORMAL".into(),
                count: self.normals.len(),
                expected: n,
            });
        }
        for (set, uvs) in self.uv_sets.iter().enumerate() {
            if uvs.len() != n {
                return Err(MeshError::AttributeCount {
                    attribute: format!("TEXCOORD_{set}"),
                    count: uvs.len(),
                    expected: n,
                });
            }
        }
        if let Some(t) = &self.tangents
            && t.len() != n
        {
            return Err(MeshError::AttributeCount {
                attribute: "TANGENT".into(),
                count: t.len(),
                expected: n,
            });
        }
        if !self.indices.len().is_multiple_of(3) {
            return Err(MeshError::IndexCountNotTriangles {
                count: self.indices.len(),
            });
        }
        if let Some((position, &index)) = self
            .indices
            .iter()
            .enumerate()
            .find(|&(_, &i)| i as usize >= n)
        {
            return Err(MeshError::IndexOutOfRange {
                position,
                index,
                vertex_count: n,
            });
        }
        Ok(())
    }

    /// Finds the first non-finite value in positions, normals, UVs or tangents.
    pub fn first_non_finite(&self) -> Option<(String, usize)> {
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Some(("POSITION".into(), i));
        }
        if let Some(i) = self.normals.iter().position(|p| !p.is_finite()) {
            return Some(("NORMAL".into(), i));
        }
        for (set, uvs) in self.uv_sets.iter().enumerate() {
            if let Some(i) = uvs.iter().position(|p| !p.is_finite()) {
                return Some((format!("TEXCOORD_{set}"), i));
            }
        }
        if let Some(t) = &self.tangents
            && let Some(i) = t.iter().position(|p| !p.is_finite())
        {
            return Some(("TANGENT".into(), i));
        }
        None
    }
}

/// A named group of primitives (a glTF mesh, an OBJ object).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Name from the file, if any.
    pub name: Option<String>,
    /// The triangle primitives, in file order; see [`MeshPrimitive::index`].
    pub primitives: Vec<MeshPrimitive>,
}

/// A primitive together with its index in the file (primitives of unsupported
/// modes are skipped, so the position in [`Mesh::primitives`] may differ).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshPrimitive {
    /// Index of the primitive inside its mesh in the source file.
    pub index: usize,
    /// The geometry.
    pub primitive: Primitive,
}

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
        }
    }

    /// Decodes the pixels. Normal maps are data: the result is linear, never sRGB-converted.
    #[cfg(feature = "decode")]
    pub fn decode(&self) -> Result<image::DynamicImage, crate::error::TextureError> {
        let bytes = self.encoded_bytes()?;
        image::load_from_memory(&bytes).map_err(|source| crate::error::TextureError::Decode {
            name: self.name.clone().unwrap_or_default(),
            source,
        })
    }
}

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
    pub fn mag(&self) -> Filter {
        self.mag_filter.unwrap_or(Filter::Linear)
    }

    /// The minification filter in effect: the file's, else trilinear.
    pub fn min(&self) -> MinFilter {
        self.min_filter.unwrap_or(MinFilter::LinearMipmapLinear)
    }
}

/// A material's use of an image.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct TextureRef {
    /// Index into [`Scene::images`].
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
    /// Rendered from both sides.
    pub double_sided: bool,
}

/// A placement of a mesh in the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    /// Index into [`Scene::meshes`].
    pub mesh: usize,
    /// Object-to-world transform (the product of the node chain).
    pub transform: Mat4,
}

/// What a loader passed over (a primitive, or a part of one such as its stored tangents),
/// with the reason.
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Skipped {
    /// Mesh index in the file.
    pub mesh: usize,
    /// Primitive index in the mesh.
    pub primitive: usize,
    /// Why, e.g. "mode LINES is not a triangle mode".
    pub reason: String,
}

/// The file format a scene came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum SourceFormat {
    /// glTF 2.0 JSON.
    Gltf,
    /// Binary glTF.
    Glb,
    /// Wavefront OBJ.
    Obj,
    /// Built in code.
    Generated,
}

/// Everything a loader produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Format of the source.
    pub format: SourceFormat,
    /// Meshes in file order.
    pub meshes: Vec<Mesh>,
    /// Materials in file order.
    pub materials: Vec<Material>,
    /// Images in file order (not decoded).
    pub images: Vec<Image>,
    /// Mesh placements from the default scene's node tree (identity placements for OBJ).
    pub instances: Vec<Instance>,
    /// Primitives the loader passed over.
    pub skipped: Vec<Skipped>,
}

impl Scene {
    /// A scene with one mesh of one primitive, placed once at the origin.
    pub fn from_primitive(primitive: Primitive) -> Self {
        Scene {
            format: SourceFormat::Generated,
            meshes: vec![Mesh {
                name: None,
                primitives: vec![MeshPrimitive {
                    index: 0,
                    primitive,
                }],
            }],
            materials: Vec::new(),
            images: Vec::new(),
            instances: vec![Instance {
                mesh: 0,
                transform: Mat4::IDENTITY,
            }],
            skipped: Vec::new(),
        }
    }

    /// Iterates `(mesh index, mesh primitive)` in file order.
    pub fn primitives(&self) -> impl Iterator<Item = (usize, &MeshPrimitive)> {
        self.meshes
            .iter()
            .enumerate()
            .flat_map(|(m, mesh)| mesh.primitives.iter().map(move |p| (m, p)))
    }

    /// Iterates `(mesh index, position in the mesh's primitives, mesh primitive)` in file
    /// order: the position is what [`crate::tangent_stage::FramesKey::slot`] counts.
    pub fn slots(&self) -> impl Iterator<Item = (usize, usize, &MeshPrimitive)> {
        self.meshes.iter().enumerate().flat_map(|(m, mesh)| {
            mesh.primitives
                .iter()
                .enumerate()
                .map(move |(slot, p)| (m, slot, p))
        })
    }

    /// The material of a primitive, if it has one.
    pub fn material_of(&self, primitive: &Primitive) -> Option<&Material> {
        primitive.material.and_then(|m| self.materials.get(m))
    }
}
