//! Typed errors. Each names what is at fault: the file, mesh, primitive and attribute.

use std::path::PathBuf;

/// A problem with one primitive's data.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum MeshError {
    /// A required attribute is absent.
    #[error("missing attribute {0}")]
    MissingAttribute(&'static str),
    /// An attribute has a different number of elements than POSITION.
    #[error("attribute {attribute} has {count} elements, POSITION has {expected}")]
    AttributeCount {
        /// The attribute, e.g. `TEXCOORD_1`.
        attribute: String,
        /// Its count.
        count: usize,
        /// The POSITION count.
        expected: usize,
    },
    /// The index count is not a multiple of three.
    #[error("{count} indices do not form whole triangles")]
    IndexCountNotTriangles {
        /// The index count.
        count: usize,
    },
    /// An index points past the last vertex.
    #[error("index #{position} is {index}, but there are only {vertex_count} vertices")]
    IndexOutOfRange {
        /// Position in the index list.
        position: usize,
        /// The offending index.
        index: u32,
        /// The vertex count.
        vertex_count: usize,
    },
    /// A NaN or infinity in an attribute.
    #[error("attribute {attribute} element {index} is not finite (NaN or infinity)")]
    NonFinite {
        /// The attribute.
        attribute: String,
        /// The element.
        index: usize,
    },
    /// An accessor reads past the end of its buffer view or buffer.
    #[error(
        "accessor {accessor} ({attribute}) needs bytes up to {needed}, but only {available} are there"
    )]
    AccessorOutOfBounds {
        /// The attribute read through it.
        attribute: String,
        /// glTF accessor index.
        accessor: usize,
        /// End of the byte range the accessor needs.
        needed: usize,
        /// Bytes available.
        available: usize,
    },
    /// An accessor of a type this attribute cannot have.
    #[error("accessor {accessor} ({attribute}): {reason}")]
    UnsupportedAccessor {
        /// The attribute.
        attribute: String,
        /// glTF accessor index.
        accessor: usize,
        /// What is wrong.
        reason: String,
    },
    /// A count larger than the input could possibly hold, refused before allocating.
    #[error("{what}: {count} exceeds the limit of {limit}")]
    TooLarge {
        /// What is counted.
        what: &'static str,
        /// The count.
        count: usize,
        /// The limit.
        limit: usize,
    },
}

/// Why a file could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file (or a file it references) could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The extension is not one we load.
    #[error("{}: unsupported file type (expected .gltf, .glb or .obj)", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
    /// The loader for this format was compiled out.
    #[error("{}: support for {format} was not compiled in (cargo feature `{feature}`)", path.display())]
    FeatureDisabled {
        /// The file.
        path: PathBuf,
        /// The format.
        format: &'static str,
        /// The cargo feature that enables it.
        feature: &'static str,
    },
    /// The glTF JSON or GLB container is malformed or invalid.
    #[error("{}: malformed glTF: {message}", path.display())]
    MalformedGltf {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        message: String,
    },
    /// The OBJ or MTL text is malformed.
    #[error("{}: malformed OBJ: {message}", path.display())]
    MalformedObj {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        message: String,
    },
    /// The file requires an extension tbn cannot honour for its geometry.
    #[error("{}: requires {extension}, which tbn cannot honour: {reason}", path.display())]
    UnsupportedExtension {
        /// The file.
        path: PathBuf,
        /// The extension, as `extensionsRequired` names it.
        extension: String,
        /// Why it cannot be honoured.
        reason: String,
    },
    /// A glTF buffer could not be resolved.
    #[error("{}: buffer {buffer}: {message}", path.display())]
    Buffer {
        /// The file.
        path: PathBuf,
        /// glTF buffer index.
        buffer: usize,
        /// What is wrong.
        message: String,
    },
    /// A primitive's data is invalid.
    #[error("{}: mesh {mesh} primitive {primitive}: {source}", path.display())]
    Primitive {
        /// The file.
        path: PathBuf,
        /// Mesh index.
        mesh: usize,
        /// Primitive index.
        primitive: usize,
        /// What is wrong.
        #[source]
        source: MeshError,
    },
}

/// Why tangent generation was refused.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TangentError {
    /// The primitive breaks an invariant of [`crate::Primitive`].
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The method needs a UV set that the primitive lacks.
    #[error("the primitive has no UV set {set} (it has {available})")]
    MissingUvSet {
        /// The requested set.
        set: usize,
        /// How many sets it has.
        available: usize,
    },
    /// The method was compiled out.
    #[error("tangent method {method} needs cargo feature `{feature}`")]
    FeatureDisabled {
        /// The method.
        method: &'static str,
        /// The feature.
        feature: &'static str,
    },
}

/// Why a texture could not be read or decoded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TextureError {
    /// The image file could not be read.
    #[error("{}: cannot read image: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The image could not be had when the file was loaded (see [`crate::Scene::skipped`]).
    #[error("image {name}: {reason}")]
    Unavailable {
        /// Image name or URI.
        name: String,
        /// Why.
        reason: String,
    },
    /// The bytes are not a supported image, or claim a size beyond the limits.
    #[cfg(feature = "decode")]
    #[error("image {name}: cannot decode: {source}")]
    Decode {
        /// Image name or URI.
        name: String,
        /// The decoder's error.
        #[source]
        source: image::ImageError,
    },
}
