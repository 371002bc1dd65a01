//! # tbn-render
//!
//! A wgpu renderer for normal-mapped meshes from [`tbn_core`] scenes: the normal-mapping
//! assignment's shading (eye vector in tangent space, texel decoded to [−1, 1], Lambert
//! eye-light), the same shading applied per fragment, lighting without a normal map, the
//! with/without comparison, and debug views of T, B, N, w, UVs, the decoded texel, the
//! shading normal and the angle between two tangent methods.
//!
//! It creates its own device ([`Renderer::new_headless`]) or uses one it is handed
//! ([`Renderer::from_device`]), renders into its own offscreen colour and depth targets,
//! and reads back an [`image::RgbaImage`]. Shaders live in the workspace's `shaders/`
//! folder, one file per pass; pipelines are compiled on first use, so only the variants a
//! scene and view need exist. GPU meshes carry only what a primitive needs: no tangent
//! stream without a normal map (unless a frame debug view asks for one), tangents as
//! `vec4` with the sign, the bitangent rebuilt in the shader.

pub mod camera;
pub mod default_scene;
mod lines;
mod options;
mod pipelines;
mod prepare;
mod renderer;
mod samplers;
mod target;
mod texture_table;
mod texture_transform;
pub mod textures;
mod uniforms;
mod upload;

pub use camera::{Bounds, Camera, Projection};
pub use default_scene::default_scene;
pub use lines::line_vertices;
pub use options::{LineOptions, RenderOptions, ShadingSpace, UnknownView, UploadOptions, View};
pub use prepare::{
    Placed, PreparedScene, placed_primitives, prepare, prepare_cached, prepare_with,
};
pub use renderer::Renderer;
pub use target::RenderTarget;
pub use texture_table::TextureCache;
pub use upload::GpuScene;

/// Why rendering failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No GPU adapter (on a machine without a GPU, install Mesa's lavapipe:
    /// `apt-get install mesa-vulkan-drivers libvulkan1`).
    #[error(
        "no GPU adapter found ({0}); without a GPU install Mesa's software Vulkan driver: \
         apt-get install mesa-vulkan-drivers libvulkan1"
    )]
    NoAdapter(String),
    /// The adapter refused to create a device.
    #[error("cannot create a GPU device: {0}")]
    NoDevice(String),
    /// A GPU operation failed.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// Something is larger than this GPU allows: a buffer over `max_buffer_size`, a
    /// target over `max_texture_dimension_2d`.
    #[error("{what} needs {size}; this GPU allows at most {limit} ({limit_name})")]
    TooLarge {
        /// What it is: `primitive 2's positions (12000000 vertices)`.
        what: String,
        /// Its size, in the unit of the limit.
        size: u64,
        /// The device's limit.
        limit: u64,
        /// The name of the `wgpu::Limits` field.
        limit_name: &'static str,
    },
    /// A material refers to an image the scene lacks.
    #[error("material refers to image {0}, which the scene does not have")]
    MissingImage(usize),
    /// A texture could not be read or decoded.
    #[error(transparent)]
    Texture(#[from] tbn_core::TextureError),
    /// Tangents could not be generated.
    #[error(transparent)]
    Tangents(#[from] tbn_core::TangentError),
    /// A primitive's attributes do not fit its tangents (a caller's frames made for
    /// another primitive).
    #[error(transparent)]
    Mesh(#[from] tbn_core::MeshError),
}
