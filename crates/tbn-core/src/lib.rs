//! # tbn-core
//!
//! Tangent frames for normal mapping, with no GPU or GUI dependency:
//!
//! - [`mesh`]: indexed triangle meshes as plain glam arrays, materials, scenes;
//! - [`loaders`]: glTF 2.0 (`gltf` feature) and OBJ + MTL (`obj` feature), which resolve
//!   buffers and image paths but decode no pixels;
//! - [`tangents`]: every tangent method behind one [`TangentMethod`] enum — the
//!   assignment's `Seed`, `Lengyel`, our `MikkTSpace`, the `MikkTSpaceReference` and `Basis`;
//! - [`policy`]: which primitives need tangents at all, and where they come from;
//! - [`tangent_stage`]: a decision carried out, as the one result every later stage reads
//!   ([`tangent_stage::FramesCache`] shares generated frames between them);
//! - [`diagnostics`]: UV seams, mirrored islands, degenerate triangles, non-manifold edges
//!   and a lint of stored tangents;
//! - [`seams`]: the seam doctor: how far shading jumps across each UV seam, as rendered,
//!   and which change (tangents, green, V, normals, texels) would remove it;
//! - [`normal_map_convention`]: guesses a normal map's green direction and channel count
//!   from its pixels;
//! - [`texel`]: decoding a normal-map texel (linear, green up or down, two-channel);
//! - [`analytic`]: surfaces with exactly known frames, for tests and benchmarks.
//!
//! Conventions: frames are `Vec4` in glTF's convention, bitangent = cross(N, T.xyz) · w;
//! the bitangent points towards "image up", the direction of a green-up (OpenGL / glTF)
//! normal map's +y. See [`UvConvention`].

pub mod analytic;
pub mod diagnostics;
pub mod error;
#[cfg(feature = "gltf")]
pub mod fix;
pub mod loaders;
pub mod material;
pub mod mesh;
pub mod normal_map_convention;
pub mod normals;
pub mod policy;
pub mod seams;
pub mod tangent_stage;
pub mod tangents;
pub mod texel;

pub use error::{LoadError, MeshError, TangentError, TextureError};
pub use mesh::{
    Filter, Image, ImageSource, Instance, Material, Mesh, MeshPrimitive, MeshView, MinFilter,
    NormalTexture, Primitive, Sampler, Scene, Skipped, SourceFormat, TextureRef, TextureTransform,
    UvConvention, WrapMode,
};
pub use tangents::{
    CornerTangents, FaceWeighting, Precision, TangentFrames, TangentMethod, TangentOptions,
    TangentReport, UnknownMethod, generate, generate_corners, generate_view,
};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
