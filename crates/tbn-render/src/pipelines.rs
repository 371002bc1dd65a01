//! Bind group layouts and render pipelines. A mesh pipeline is one vertex variant (which
//! streams it reads) × one fragment variant × the facing rules; the renderer compiles each
//! on first use, so only what a scene and view need exists.

use crate::lines::LINE_VERTEX_BYTES;
use crate::target::{COLOR_FORMAT, DEPTH_FORMAT};

/// `shaders/normal_map.wgsl`: the mesh pass.
pub(crate) const MESH_SHADER: &str = include_str!("../shaders/normal_map.wgsl");
/// `shaders/debug_lines.wgsl`: the T/B/N lines.
pub(crate) const LINES_SHADER: &str = include_str!("../shaders/debug_lines.wgsl");

/// A per-vertex stream of a GPU mesh, one buffer each, so a variant binds only what it
/// reads. Its location is the `@location` of the same attribute in `normal_map.wgsl`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Stream {
    /// Object-space position, `vec3<f32>`.
    Position,
    /// Object-space normal, `vec3<f32>`.
    Normal,
    /// The UV set the normal texture samples and the tangents were made from (top-left
    /// origin), `vec2<f32>`.
    Uv,
    /// The UV set the base colour texture samples (top-left origin), `vec2<f32>`.
    UvBase,
    /// Tangent with the handedness sign in w, `vec4<f32>`.
    Tangent,
    /// Explicit bitangent (the assignment's attribute), `vec3<f32>`.
    Bitangent,
    /// Angle to another tangent method, degrees, `f32`.
    Diff,
}

impl Stream {
    fn attribute(self) -> wgpu::VertexAttribute {
        let (shader_location, format) = match self {
            Stream::Position => (0, wgpu::VertexFormat::Float32x3),
            Stream::Normal => (1, wgpu::VertexFormat::Float32x3),
            Stream::Uv => (2, wgpu::VertexFormat::Float32x2),
            Stream::Tangent => (3, wgpu::VertexFormat::Float32x4),
            Stream::Bitangent => (4, wgpu::VertexFormat::Float32x3),
            Stream::Diff => (5, wgpu::VertexFormat::Float32),
            Stream::UvBase => (6, wgpu::VertexFormat::Float32x2),
        };
        wgpu::VertexAttribute {
            format,
            offset: 0,
            shader_location,
        }
    }
}

/// Vertex stage variants.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum VertexVariant {
    /// No frame: lighting without a normal map, debug views of N and UV.
    Plain,
    /// Tangent with sign; the bitangent rebuilt in the shader.
    Tangent,
    /// Tangent and an explicit bitangent stream (the assignment's layout).
    Explicit,
    /// The method difference.
    Diff,
}

impl VertexVariant {
    /// The streams it reads, in vertex buffer slot order.
    pub(crate) fn streams(self) -> &'static [Stream] {
        use Stream::*;
        match self {
            VertexVariant::Plain => &[Position, Normal, Uv, UvBase],
            VertexVariant::Tangent => &[Position, Normal, Uv, UvBase, Tangent],
            VertexVariant::Explicit => &[Position, Normal, Uv, UvBase, Tangent, Bitangent],
            VertexVariant::Diff => &[Position, Normal, Uv, UvBase, Diff],
        }
    }

    fn entry_point(self) -> &'static str {
        match self {
            VertexVariant::Plain => "vs_plain",
            VertexVariant::Tangent => "vs_tangent",
            VertexVariant::Explicit => "vs_explicit",
            VertexVariant::Diff => "vs_diff",
        }
    }
}

/// Fragment stage variants.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum FragmentVariant {
    /// The assignment: lighting in tangent space.
    LitTangent,
    /// The texel moved to view space per fragment.
    LitWorld,
    /// Lighting with the interpolated vertex normal.
    Plain,
    /// The debug colours of `fs_debug`.
    Debug,
    /// The method-difference heat map.
    Diff,
}

impl FragmentVariant {
    fn entry_point(self) -> &'static str {
        match self {
            FragmentVariant::LitTangent => "fs_lit_tangent",
            FragmentVariant::LitWorld => "fs_lit_world",
            FragmentVariant::Plain => "fs_plain",
            FragmentVariant::Debug => "fs_debug",
            FragmentVariant::Diff => "fs_diff",
        }
    }
}

/// Everything a mesh pipeline differs by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct PipelineKey {
    pub(crate) vertex: VertexVariant,
    pub(crate) fragment: FragmentVariant,
    /// Which winding is the front: counter-clockwise, or clockwise under a mirroring
    /// placement (glTF: "the determinant of the node's global transform defines the
    /// winding order"). `@builtin(front_facing)` follows it.
    pub(crate) front_face: wgpu::FrontFace,
    /// Cull back faces (single-sided glTF materials).
    pub(crate) cull_back: bool,
}

/// The bind group layouts and the pipeline layout every mesh pipeline shares.
pub(crate) struct Layouts {
    /// Mesh pass: camera, object, material, base and normal textures and their samplers.
    pub(crate) mesh: wgpu::BindGroupLayout,
    pub(crate) mesh_pipeline: wgpu::PipelineLayout,
    /// Line pass: camera and object.
    pub(crate) lines: wgpu::BindGroupLayout,
}

impl Layouts {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let uniform = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let texture = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let sampler = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        };
        let mesh = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tbn mesh"),
            entries: &[
                uniform(0),
                uniform(1),
                uniform(2),
                texture(3),
                texture(4),
                sampler(5),
                sampler(6),
            ],
        });
        let mesh_pipeline = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("tbn mesh"),
            bind_group_layouts: &[Some(&mesh)],
            immediate_size: 0,
        });
        // Camera and object sit at bindings 0 and 1 of both layouts.
        let lines = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tbn lines"),
            entries: &[uniform(0), uniform(1)],
        });
        Layouts {
            mesh,
            mesh_pipeline,
            lines,
        }
    }
}

/// A mesh pipeline of `normal_map.wgsl`.
pub(crate) fn mesh_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    key: PipelineKey,
) -> wgpu::RenderPipeline {
    let attributes: Vec<[wgpu::VertexAttribute; 1]> = key
        .vertex
        .streams()
        .iter()
        .map(|s| [s.attribute()])
        .collect();
    let buffers: Vec<Option<wgpu::VertexBufferLayout<'_>>> = attributes
        .iter()
        .map(|a| {
            Some(wgpu::VertexBufferLayout {
                array_stride: a[0].format.size(),
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: a,
            })
        })
        .collect();
    let vs = key.vertex.entry_point();
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(vs),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers: &buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: key.front_face,
            cull_mode: key.cull_back.then_some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(key.fragment.entry_point()),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: COLOR_FORMAT,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The line-list pipeline of `debug_lines.wgsl`: interleaved position + colour.
pub(crate) fn line_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    shader: &wgpu::ShaderModule,
) -> wgpu::RenderPipeline {
    const ATTRS: [wgpu::VertexAttribute; 2] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("tbn lines"),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("debug_lines"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_line"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: LINE_VERTEX_BYTES,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &ATTRS,
            })],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::LineList,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some("fs_line"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: COLOR_FORMAT,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}
