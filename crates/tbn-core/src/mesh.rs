//! The mesh model: plain arrays of glam types, grouped into a [`Scene`].
//!
//! Data flows one way: a loader fills a [`Scene`], a tangent method reads a
//! [`Primitive`], nothing here knows about GPUs or windows.

use glam::{Mat4, Vec2, Vec3, Vec4};

use crate::error::MeshError;
use crate::tangents::cpu::{Cpu, for_cpu};

pub use crate::material::{
    Filter, Image, ImageSource, Material, MinFilter, NormalTexture, Sampler, TextureRef,
    TextureTransform, WrapMode,
};

/// The corner after corner `k` (0, 1 or 2) of a triangle, in its winding order. Edge `k`
/// of a triangle runs from its corner `k` to corner `NEXT_CORNER[k]`: the convention of
/// every `(triangle, edge)` pair tbn reports (seam edges, UV-layout edges).
///
/// ```
/// use tbn_core::mesh::{NEXT_CORNER, PREV_CORNER};
/// let tri = [10, 20, 30];
/// // Edge 2 of the triangle runs from vertex 30 back to vertex 10.
/// assert_eq!((tri[2], tri[NEXT_CORNER[2]]), (30, 10));
/// assert_eq!(tri[PREV_CORNER[0]], 30);
/// ```
pub const NEXT_CORNER: [usize; 3] = [1, 2, 0];

/// The corner before corner `k` of a triangle, in its winding order: edge
/// `PREV_CORNER[k]` runs from it into corner `k`.
pub const PREV_CORNER: [usize; 3] = [2, 0, 1];

/// Where the origin of a UV set lies, which decides the sign of the bitangent.
///
/// Tangent frames are always built so that the bitangent points towards "image up"
/// (the direction of a normal map's green channel in the OpenGL / glTF convention).
/// With [`UvConvention::BottomLeft`] that is +v; with [`UvConvention::TopLeft`] it is −v.
///
/// It has no default: glTF, wgpu and bevy UVs are top-left, OBJ and Blender's bottom-left,
/// and the wrong one negates every tangent's w without a word, so every caller says which.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum UvConvention {
    /// v grows downwards from the image's top-left corner (glTF 2.0, DirectX, wgpu, bevy).
    TopLeft,
    /// v grows upwards from the image's bottom-left corner (OBJ, OpenGL, Blender).
    BottomLeft,
}

impl UvConvention {
    /// Maps a UV of this convention to the bottom-left ("v up") convention that the
    /// tangent methods work in.
    #[inline]
    #[must_use]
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
    #[must_use]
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
#[derive(Clone, Debug, PartialEq)]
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
    /// A primitive without vertices whose UVs (once given) are of `uv_convention`: the
    /// base for struct-update syntax, `..Primitive::empty(UvConvention::TopLeft)`, so that
    /// the convention is always chosen, never defaulted.
    #[must_use]
    pub fn empty(uv_convention: UvConvention) -> Self {
        Primitive {
            positions: Vec::new(),
            normals: Vec::new(),
            normals_reconstructed: false,
            uv_sets: Vec::new(),
            uv_convention,
            tangents: None,
            indices: Vec::new(),
            material: None,
        }
    }

    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The UV set `n`, if present.
    #[must_use]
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
        check_triangle_list(&self.indices, n)
    }

    /// The primitive as a [`MeshView`] on UV set `uv_set` (empty UVs when it lacks it).
    #[must_use]
    pub fn view(&self, uv_set: usize) -> MeshView<'_> {
        MeshView {
            positions: &self.positions,
            normals: &self.normals,
            uvs: self.uvs(uv_set).unwrap_or_default(),
            indices: &self.indices,
            uv_convention: self.uv_convention,
        }
    }

    /// Finds the first non-finite value in positions, normals, UVs or tangents.
    #[must_use]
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

/// A triangle mesh borrowed from buffers its caller owns (a bevy or wgpu mesh's vertex
/// streams): what every tangent method reads, without copying into a [`Primitive`].
///
/// `normals` and `uvs` have one entry per position (`uvs` may be empty for
/// [`crate::TangentMethod::Basis`]); `indices` is a triangle list. The UV convention has no
/// default (see [`UvConvention`]).
#[derive(Clone, Copy, Debug)]
pub struct MeshView<'a> {
    /// Positions.
    pub positions: &'a [Vec3],
    /// Unit normals.
    pub normals: &'a [Vec3],
    /// The UV set tangents follow (the normal texture's).
    pub uvs: &'a [Vec2],
    /// Triangle list indices.
    pub indices: &'a [u32],
    /// Where `uvs` have their origin.
    pub uv_convention: UvConvention,
}

impl MeshView<'_> {
    /// Checks the counts and indices: `normals` (and `uvs`, unless empty) one per
    /// position, whole triangles, every index in range.
    ///
    /// # Errors
    /// The first [`MeshError`] found.
    pub fn validate(&self) -> Result<(), MeshError> {
        let n = self.positions.len();
        let counts = [("NORMAL", self.normals.len())]
            .into_iter()
            .chain((!self.uvs.is_empty()).then_some(("TEXCOORD", self.uvs.len())));
        for (attribute, count) in counts {
            if count != n {
                return Err(MeshError::AttributeCount {
                    attribute: attribute.into(),
                    count,
                    expected: n,
                });
            }
        }
        check_triangle_list(self.indices, n)
    }
}

/// The largest of `indices` (0 for none).
#[inline(always)]
fn largest_index(indices: &[u32]) -> u32 {
    indices.iter().copied().max().unwrap_or(0)
}

for_cpu! {
    /// [`largest_index`] as `cpu`'s copy.
    fn max_index(indices: &[u32]) -> u32 = largest_index;
}

/// A triangle list over `vertex_count` vertices: whole triangles, every index in range.
fn check_triangle_list(indices: &[u32], vertex_count: usize) -> Result<(), MeshError> {
    if !indices.len().is_multiple_of(3) {
        return Err(MeshError::IndexCountNotTriangles {
            count: indices.len(),
        });
    }
    // One branch-free pass for the common valid list, as the CPU's copy (AVX2 has an
    // unsigned 32-bit max, SSE2 does not): on the 1M-triangle torus's 3M indices, 0.33 to
    // 0.87 ms a call against 0.93 to 1.46 (this Zen 5, 44 calls each). The search only
    // where it fails.
    let max = max_index(Cpu::detected(), indices);
    if indices.is_empty() || (max as usize) < vertex_count {
        return Ok(());
    }
    match indices
        .iter()
        .enumerate()
        .find(|&(_, &i)| i as usize >= vertex_count)
    {
        Some((position, &index)) => Err(MeshError::IndexOutOfRange {
            position,
            index,
            vertex_count,
        }),
        None => Ok(()),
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
#[derive(Clone, Debug, PartialEq)]
pub struct MeshPrimitive {
    /// Index of the primitive inside its mesh in the source file.
    pub index: usize,
    /// The geometry.
    pub primitive: Primitive,
}

/// A placement of a mesh in the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    /// Index into [`Scene::meshes`].
    pub mesh: usize,
    /// Object-to-world transform (the product of the node chain).
    pub transform: Mat4,
}

/// What a loader passed over — a primitive, a part of one (its stored tangents, its morph
/// targets), a texture it could not show, an extension it does not apply, the animations —
/// with the reason.
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Skipped {
    /// What, e.g. "mesh 0 primitive 2", "material 1 normalTexture", "3 animations".
    pub part: String,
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
    #[must_use]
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
    #[must_use]
    pub fn material_of(&self, primitive: &Primitive) -> Option<&Material> {
        primitive.material.and_then(|m| self.materials.get(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both copies of the largest-index scan give the plain maximum, on every length up to
    /// a few vector widths and with indices above 2^31 (where a signed compare would
    /// order them wrong); a list with an index out of range names the first one.
    #[test]
    fn largest_index_equals_a_plain_maximum_on_both_copies() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 32) as u32
        };
        for len in 0..200 {
            let list: Vec<u32> = (0..len).map(|_| next()).collect();
            let want = list.iter().copied().max().unwrap_or(0);
            for cpu in [Cpu::detected(), Cpu::baseline()] {
                assert_eq!(max_index(cpu, &list), want, "{len} {cpu:?}");
            }
        }
        let mut list = vec![0u32, 1, 2, 2, 1, 0];
        assert!(check_triangle_list(&list, 3).is_ok());
        list[4] = u32::MAX;
        list[5] = 3;
        assert!(matches!(
            check_triangle_list(&list, 3),
            Err(MeshError::IndexOutOfRange {
                position: 4,
                index: u32::MAX,
                vertex_count: 3
            })
        ));
    }
}
