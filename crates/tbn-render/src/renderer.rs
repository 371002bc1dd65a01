//! The renderer: device setup, GPU meshes, pipelines compiled on first use, offscreen
//! targets and read-back.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use glam::{Mat4, Vec3, Vec4};
use tbn_core::policy::Decision;
use tbn_core::{Scene, TangentMethod, TextureTransform};
use wgpu::util::DeviceExt;

use crate::RenderError;
use crate::camera::{Bounds, Camera};
use crate::prepare::PreparedScene;
use crate::textures::{self, TextureData};

const MESH_SHADER: &str = include_str!("../../../shaders/normal_map.wgsl");
const LINES_SHADER: &str = include_str!("../../../shaders/debug_lines.wgsl");
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// What to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum View {
    /// The assignment's normal mapping (Lambert eye-light with the decoded texel).
    Lit,
    /// The same lighting with the interpolated vertex normal: no normal map.
    LitFlat,
    /// The assignment's Figure 2: left without, right with normal mapping, same camera.
    Compare,
    /// World-space tangent as colour.
    Tangent,
    /// World-space bitangent, cross(N, T)·w, as colour.
    Bitangent,
    /// World-space normal as colour.
    Normal,
    /// Handedness: green where w = +1, red where w = −1.
    Handedness,
    /// UVs with a checker.
    Uv,
    /// The decoded tangent-space texel as colour.
    TexelNormal,
    /// The perturbed (shading) normal in world space as colour.
    ShadingNormal,
    /// Per-vertex angle between two tangent methods as a heat map.
    MethodDiff,
}

impl View {
    /// Every view, in CLI order.
    pub const ALL: [View; 11] = [
        View::Lit,
        View::LitFlat,
        View::Compare,
        View::Tangent,
        View::Bitangent,
        View::Normal,
        View::Handedness,
        View::Uv,
        View::TexelNormal,
        View::ShadingNormal,
        View::MethodDiff,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            View::Lit => "lit",
            View::LitFlat => "lit-flat",
            View::Compare => "compare",
            View::Tangent => "tangent",
            View::Bitangent => "bitangent",
            View::Normal => "normal",
            View::Handedness => "handedness",
            View::Uv => "uv",
            View::TexelNormal => "texel-normal",
            View::ShadingNormal => "shading-normal",
            View::MethodDiff => "method-diff",
        }
    }

    /// The view of a CLI name.
    pub fn from_name(name: &str) -> Option<View> {
        View::ALL.into_iter().find(|v| v.name() == name)
    }

    fn debug_id(self) -> u32 {
        match self {
            View::Tangent => 0,
            View::Bitangent => 1,
            View::Normal => 2,
            View::Handedness => 3,
            View::Uv => 4,
            View::TexelNormal => 5,
            _ => 6,
        }
    }

    /// Whether the view reads tangents (so every primitive gets them, normal map or not).
    pub fn needs_tangents(self) -> bool {
        matches!(
            self,
            View::Tangent
                | View::Bitangent
                | View::Handedness
                | View::ShadingNormal
                | View::MethodDiff
        )
    }
}

/// Where the normal-mapped lighting happens.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ShadingSpace {
    /// The assignment: the eye vector moves into tangent space in the vertex shader.
    #[default]
    Tangent,
    /// The texel moves into view space with the interpolated TBN per fragment.
    World,
}

/// T/B/N line overlay (tangent red, bitangent green, normal blue).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineOptions {
    /// Draw tangents.
    pub tangent: bool,
    /// Draw bitangents (cross(N, T)·w).
    pub bitangent: bool,
    /// Draw normals.
    pub normal: bool,
    /// Line length as a fraction of the scene's bounding radius.
    pub length: f32,
    /// Draw the frame of every n-th vertex (1 = all).
    pub every: usize,
    /// Colour frames with w = −1 differently (tangent magenta, bitangent yellow).
    pub handedness: bool,
    /// Only this primitive (index in upload order); all when `None`.
    pub primitive: Option<usize>,
}

impl Default for LineOptions {
    fn default() -> Self {
        LineOptions {
            tangent: true,
            bitangent: true,
            normal: true,
            length: 0.05,
            every: 1,
            handedness: true,
            primitive: None,
        }
    }
}

/// Per-render options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// The view.
    pub view: View,
    /// Tangent- or world-space lighting for the lit views.
    pub shading_space: ShadingSpace,
    /// Read normal maps as DirectX ("green down").
    pub flip_green: bool,
    /// Rebuild z from x and y (two-channel maps).
    pub two_channel: bool,
    /// Cull the back faces of single-sided glTF materials, as an engine would (`false`
    /// draws every face, to see through a mesh or find flipped winding).
    pub cull_back_faces: bool,
    /// Multiplies every material's normal scale (x and y of the decoded texel); 1 keeps
    /// the file's `normalTexture.scale`.
    pub normal_scale: f32,
    /// Top of the method-diff heat scale, degrees.
    pub diff_max_deg: f32,
    /// Background colour (linear RGBA).
    pub background: [f64; 4],
    /// T/B/N lines over the mesh.
    pub lines: Option<LineOptions>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            view: View::Lit,
            shading_space: ShadingSpace::Tangent,
            flip_green: false,
            two_channel: false,
            normal_scale: 1.0,
            cull_back_faces: true,
            diff_max_deg: 5.0,
            background: [0.02, 0.02, 0.025, 1.0],
            lines: None,
        }
    }
}

/// Options for turning a scene into GPU meshes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UploadOptions {
    /// `None`: the Auto policy (stored tangents if valid, else MikkTSpace where a normal map
    /// needs them). `Some(m)`: method `m` for every primitive that needs tangents.
    pub method: Option<TangentMethod>,
    /// Give every primitive tangents, normal map or not (for the frame debug views).
    pub all_tangents: bool,
    /// Also upload an explicit bitangent stream (to reproduce the assignment).
    pub explicit_bitangents: bool,
    /// For the method-diff view: the method compared with the tangents in use.
    pub diff_against: Option<TangentMethod>,
}

impl Default for UploadOptions {
    fn default() -> Self {
        UploadOptions {
            method: None,
            all_tangents: false,
            explicit_bitangents: false,
            diff_against: Some(TangentMethod::MikkTSpace),
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraUniform {
    view: [[f32; 4]; 4],
    proj: [[f32; 4]; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ObjectUniform {
    model_view: [[f32; 4]; 4],
    normal_matrix: [[f32; 4]; 4],
    model: [[f32; 4]; 4],
    model_normal: [[f32; 4]; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct MaterialUniform {
    pub(crate) base_color: [f32; 4],
    pub(crate) normal_uv: [[f32; 4]; 3],
    pub(crate) base_uv: [[f32; 4]; 3],
    pub(crate) normal_scale: f32,
    pub(crate) flags: u32,
    pub(crate) view: u32,
    pub(crate) diff_max_deg: f32,
}

/// `KHR_texture_transform` as the columns of uv' = T · R · S · uv.
pub(crate) fn uv_matrix(t: Option<TextureTransform>) -> [[f32; 4]; 3] {
    let Some(t) = t else {
        return [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ];
    };
    let (s, c) = t.rotation.sin_cos();
    // The extension's reference GLSL: matrix = translation * rotation * scale with the
    // column-major rotation mat3(cos, sin, 0, -sin, cos, 0, 0, 0, 1).
    let m = glam::Mat3::from_cols(
        Vec3::new(c, s, 0.0),
        Vec3::new(-s, c, 0.0),
        Vec3::new(t.offset.x, t.offset.y, 1.0),
    ) * glam::Mat3::from_diagonal(Vec3::new(t.scale.x, t.scale.y, 1.0));
    [m.x_axis, m.y_axis, m.z_axis].map(|v| [v.x, v.y, v.z, 0.0])
}

/// The line-list pipeline of `debug_lines.wgsl`: interleaved position + colour.
fn line_pipeline(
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
                array_stride: 28,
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

/// The T/B/N line vertices (position, colour) of one primitive's frames.
pub fn line_vertices(
    frames: &[(Vec3, Vec3, Vec4)],
    options: &LineOptions,
    length: f32,
) -> Vec<[f32; 7]> {
    let mut out = Vec::new();
    for (p, n, t) in frames.iter().step_by(options.every.max(1)) {
        let mirrored = options.handedness && t.w < 0.0;
        let tt = t.truncate();
        // glTF: bitangent = cross(N, T.xyz) * w.
        let b = n.cross(tt) * t.w;
        // Lifted off the surface a little, so lines lying in it are not lost to the depth
        // test (depth bias does not apply to lines).
        let p = *p + *n * (length * 0.02);
        let mut push = |dir: Vec3, colour: [f32; 4]| {
            let e = p + dir * length;
            out.push([p.x, p.y, p.z, colour[0], colour[1], colour[2], colour[3]]);
            out.push([e.x, e.y, e.z, colour[0], colour[1], colour[2], colour[3]]);
        };
        if options.tangent {
            push(
                tt,
                if mirrored {
                    [1.0, 0.0, 1.0, 1.0]
                } else {
                    [1.0, 0.1, 0.1, 1.0]
                },
            );
        }
        if options.bitangent {
            push(
                b,
                if mirrored {
                    [1.0, 0.9, 0.0, 1.0]
                } else {
                    [0.1, 1.0, 0.1, 1.0]
                },
            );
        }
        if options.normal {
            push(*n, [0.2, 0.4, 1.0, 1.0]);
        }
    }
    out
}

/// One primitive on the GPU.
struct GpuPrimitive {
    streams: [Option<wgpu::Buffer>; 6],
    index: wgpu::Buffer,
    index_count: u32,
    object: wgpu::Buffer,
    material: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    transform: Mat4,
    material_uniform: MaterialUniform,
    has_normal_map: bool,
    has_tangents: bool,
    /// The face culled (see `PreparedPrimitive::cull`).
    cull: Option<wgpu::Face>,
    /// CPU copies for the line overlay: position, normal and frame of every GPU vertex.
    frames: Vec<(Vec3, Vec3, Vec4)>,
    line_bind_group: wgpu::BindGroup,
}

/// A scene on the GPU, made by [`Renderer::upload`].
pub struct GpuScene {
    /// Distinguishes uploads, for the renderer's caches.
    id: u64,
    primitives: Vec<GpuPrimitive>,
    camera: wgpu::Buffer,
    /// Bounds of the placed geometry (world space).
    pub bounds: Bounds,
    /// The decision made for each primitive, in upload order, for reporting.
    pub decisions: Vec<Decision>,
    /// Largest per-vertex method difference where the signs agree, degrees (for the heat
    /// scale; sign mismatches count as 180° and saturate it).
    pub max_diff_deg: f32,
    /// Each primitive, in upload order.
    pub placed: Vec<crate::Placed>,
}

/// An offscreen colour + depth target.
pub struct RenderTarget {
    /// The colour texture (`Rgba8UnormSrgb`), also usable as a texture binding.
    pub color: wgpu::Texture,
    depth: wgpu::Texture,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl RenderTarget {
    /// A view of the colour target that reads the stored sRGB-encoded bytes as they are
    /// (`Rgba8Unorm`), for compositors such as egui that expect gamma-encoded texels;
    /// sampling the `Rgba8UnormSrgb` texture itself would decode them to linear and darken
    /// the picture.
    pub fn display_view(&self) -> wgpu::TextureView {
        self.color.create_view(&wgpu::TextureViewDescriptor {
            format: Some(wgpu::TextureFormat::Rgba8Unorm),
            ..Default::default()
        })
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Vertex {
    Plain,
    Tangent,
    Explicit,
    Diff,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Fragment {
    LitTangent,
    LitWorld,
    Plain,
    Debug,
    Diff,
}

/// The renderer. Create it headless with [`Renderer::new_headless`] or on a device you own
/// with [`Renderer::from_device`].
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: Option<wgpu::AdapterInfo>,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    line_layout: wgpu::BindGroupLayout,
    line_pipeline: wgpu::RenderPipeline,
    sampler: wgpu::Sampler,
    mesh_shader: wgpu::ShaderModule,
    pipelines: HashMap<(Vertex, Fragment, Option<wgpu::Face>), wgpu::RenderPipeline>,
    errors: Arc<Mutex<Vec<String>>>,
    uploads: u64,
    /// Line vertex buffers by (scene, primitive), kept while the options stay the same.
    line_cache: HashMap<(u64, usize), (LineKey, wgpu::Buffer, u32)>,
}

/// [`LineOptions`] with the length in bits, as a cache key.
type LineKey = (bool, bool, bool, u32, usize, bool);

fn line_key(o: &LineOptions, length: f32) -> LineKey {
    (
        o.tangent,
        o.bitangent,
        o.normal,
        length.to_bits(),
        o.every,
        o.handedness,
    )
}

impl Renderer {
    /// Creates its own device on the first adapter wgpu finds (honouring `WGPU_BACKEND`,
    /// `WGPU_ADAPTER_NAME`; lavapipe when it is the only Vulkan driver), and records every
    /// uncaptured validation error (see [`Renderer::take_errors`]).
    pub fn new_headless() -> Result<Self, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("tbn-render"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoDevice(e.to_string()))?;
        let mut r = Self::from_device(device, queue);
        r.adapter = Some(info);
        let errors = r.errors.clone();
        r.device
            .on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                if let Ok(mut v) = errors.lock() {
                    v.push(e.to_string());
                }
            }));
        Ok(r)
    }

    /// Uses a device and queue the caller owns (e.g. egui's). Uncaptured errors go to the
    /// caller's handler.
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue) -> Self {
        let uniform = |binding, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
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
        let vf = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tbn mesh"),
            entries: &[
                uniform(0, vf),
                uniform(1, vf),
                uniform(2, vf),
                texture(3),
                texture(4),
                wgpu::BindGroupLayoutEntry {
                    binding: 5,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("tbn mesh"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let line_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tbn lines"),
            entries: &[uniform(0, vf), uniform(1, vf)],
        });
        let line_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("debug_lines.wgsl"),
            source: wgpu::ShaderSource::Wgsl(LINES_SHADER.into()),
        });
        let line_pipeline = line_pipeline(&device, &line_layout, &line_shader);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("tbn"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            address_mode_w: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let mesh_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("normal_map.wgsl"),
            source: wgpu::ShaderSource::Wgsl(MESH_SHADER.into()),
        });
        Renderer {
            device,
            queue,
            adapter: None,
            layout,
            pipeline_layout,
            line_layout,
            line_pipeline,
            sampler,
            mesh_shader,
            pipelines: HashMap::new(),
            errors: Arc::new(Mutex::new(Vec::new())),
            uploads: 0,
            line_cache: HashMap::new(),
        }
    }

    /// The adapter of a headless renderer.
    pub fn adapter_info(&self) -> Option<&wgpu::AdapterInfo> {
        self.adapter.as_ref()
    }

    /// The device.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// Validation errors recorded since the last call (headless renderers only).
    pub fn take_errors(&self) -> Vec<String> {
        self.errors
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }

    /// Number of pipelines compiled so far (each is compiled on first use).
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }

    fn pipeline(
        &mut self,
        vertex: Vertex,
        fragment: Fragment,
        cull: Option<wgpu::Face>,
    ) -> &wgpu::RenderPipeline {
        let key = (vertex, fragment, cull);
        if !self.pipelines.contains_key(&key) {
            let p = self.create_mesh_pipeline(vertex, fragment, cull);
            self.pipelines.insert(key, p);
        }
        &self.pipelines[&key]
    }

    fn create_mesh_pipeline(
        &self,
        vertex: Vertex,
        fragment: Fragment,
        cull: Option<wgpu::Face>,
    ) -> wgpu::RenderPipeline {
        const POS: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x3];
        const NRM: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![1 => Float32x3];
        const UV: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![2 => Float32x2];
        const TAN: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![3 => Float32x4];
        const BIT: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![4 => Float32x3];
        const DIF: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![5 => Float32];
        let layout = |stride, attributes: &'static [wgpu::VertexAttribute]| {
            Some(wgpu::VertexBufferLayout {
                array_stride: stride,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes,
            })
        };
        // One stream per attribute, so a variant binds only what it reads.
        let mut buffers = vec![layout(12, &POS), layout(12, &NRM), layout(8, &UV)];
        match vertex {
            Vertex::Plain => {}
            Vertex::Tangent => buffers.push(layout(16, &TAN)),
            Vertex::Explicit => {
                buffers.push(layout(16, &TAN));
                buffers.push(layout(12, &BIT));
            }
            Vertex::Diff => buffers.push(layout(4, &DIF)),
        }
        let vs = match vertex {
            Vertex::Plain => "vs_plain",
            Vertex::Tangent => "vs_tangent",
            Vertex::Explicit => "vs_explicit",
            Vertex::Diff => "vs_diff",
        };
        let fs = match fragment {
            Fragment::LitTangent => "fs_lit_tangent",
            Fragment::LitWorld => "fs_lit_world",
            Fragment::Plain => "fs_plain",
            Fragment::Debug => "fs_debug",
            Fragment::Diff => "fs_diff",
        };
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(vs),
                layout: Some(&self.pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &self.mesh_shader,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    // Counter-clockwise is the front, as in glTF.
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: cull,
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
                    module: &self.mesh_shader,
                    entry_point: Some(fs),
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

    fn texture(&self, data: &TextureData, label: &str) -> wgpu::Texture {
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: data.width,
                height: data.height,
                depth_or_array_layers: 1,
            },
            mip_level_count: data.levels.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: data.format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let texel = data.format.block_copy_size(None).unwrap_or(4);
        for (level, bytes) in data.levels.iter().enumerate() {
            let w = (data.width >> level).max(1);
            let h = (data.height >> level).max(1);
            self.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: level as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                bytes,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(w * texel),
                    rows_per_image: Some(h),
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            );
        }
        texture
    }

    /// Uploads every placed primitive of `scene`, deciding tangents with the policy (see
    /// [`UploadOptions`]). Vertices that a tangent method split are duplicated. The same as
    /// [`crate::prepare`] followed by [`Renderer::upload_prepared`].
    pub fn upload(
        &mut self,
        scene: &Scene,
        options: &UploadOptions,
    ) -> Result<GpuScene, RenderError> {
        Ok(self.upload_prepared(&crate::prepare(scene, options)?))
    }

    /// Creates the buffers, textures and bind groups of a prepared scene.
    pub fn upload_prepared(&mut self, prepared: &PreparedScene) -> GpuScene {
        let white = self.texture(
            &textures::solid([255; 4], wgpu::TextureFormat::Rgba8UnormSrgb),
            "white",
        );
        let flat = self.texture(
            &textures::solid([128, 128, 255, 255], wgpu::TextureFormat::Rgba8Unorm),
            "flat",
        );
        let gpu_textures: Vec<wgpu::Texture> = prepared
            .textures
            .iter()
            .map(|t| self.texture(t, "material texture"))
            .collect();
        let camera = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera"),
            size: std::mem::size_of::<CameraUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut primitives = Vec::new();
        for p in &prepared.primitives {
            let buffer = |label: &str, bytes: &[u8]| {
                Some(
                    self.device
                        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                            label: Some(label),
                            contents: bytes,
                            usage: wgpu::BufferUsages::VERTEX,
                        }),
                )
            };
            let streams = [
                buffer("positions", bytemuck::cast_slice(&p.positions)),
                buffer("normals", bytemuck::cast_slice(&p.normals)),
                buffer("uvs", bytemuck::cast_slice(&p.uvs)),
                p.tangents
                    .as_ref()
                    .and_then(|t| buffer("tangents", bytemuck::cast_slice(t))),
                p.bitangents
                    .as_ref()
                    .and_then(|b| buffer("bitangents", bytemuck::cast_slice(b))),
                p.diff
                    .as_ref()
                    .and_then(|d| buffer("diff", bytemuck::cast_slice(d))),
            ];
            let index = self
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("indices"),
                    contents: bytemuck::cast_slice(&p.indices),
                    usage: wgpu::BufferUsages::INDEX,
                });
            let object = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("object"),
                size: std::mem::size_of::<ObjectUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let material_buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("material"),
                size: std::mem::size_of::<MaterialUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let base_view = p
                .base_texture
                .and_then(|k| gpu_textures.get(k))
                .unwrap_or(&white)
                .create_view(&Default::default());
            let normal_view = p
                .normal_texture
                .and_then(|k| gpu_textures.get(k))
                .unwrap_or(&flat)
                .create_view(&Default::default());
            // Camera and object uniforms: bindings 0 and 1 of both the mesh and the line layout.
            let shared = [
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: camera.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: object.as_entire_binding(),
                },
            ];
            let mut entries = shared.to_vec();
            entries.extend([
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: material_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&base_view),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(&normal_view),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ]);
            let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("primitive"),
                layout: &self.layout,
                entries: &entries,
            });
            let frames: Vec<(Vec3, Vec3, Vec4)> = p
                .positions
                .iter()
                .zip(&p.normals)
                .enumerate()
                .map(|(i, (&pos, &n))| {
                    let t = p
                        .tangents
                        .as_ref()
                        .map_or_else(|| tbn_core::tangents::basis::frame_from_normal(n), |t| t[i]);
                    (pos, n, t)
                })
                .collect();
            let line_bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("lines"),
                layout: &self.line_layout,
                entries: &shared,
            });
            primitives.push(GpuPrimitive {
                frames,
                line_bind_group,
                has_tangents: streams[3].is_some(),
                streams,
                index,
                index_count: p.indices.len() as u32,
                object,
                material: material_buffer,
                bind_group,
                transform: p.transform,
                material_uniform: p.material,
                has_normal_map: p.normal_texture.is_some(),
                cull: p.cull,
            });
        }
        self.uploads += 1;
        GpuScene {
            id: self.uploads,
            primitives,
            camera,
            bounds: prepared.bounds,
            decisions: prepared.decisions.clone(),
            max_diff_deg: prepared.max_diff_deg,
            placed: prepared.placed.clone(),
        }
    }

    /// A colour + depth target of the given size.
    pub fn target(&self, width: u32, height: u32) -> RenderTarget {
        let make = |format, usage, label, view_formats: &[wgpu::TextureFormat]| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: width.max(1),
                    height: height.max(1),
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats,
            })
        };
        RenderTarget {
            color: make(
                COLOR_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::COPY_SRC
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                "colour",
                &[wgpu::TextureFormat::Rgba8Unorm],
            ),
            depth: make(
                DEPTH_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
                "depth",
                &[],
            ),
            width: width.max(1),
            height: height.max(1),
        }
    }

    /// Draws `scene` into `target`.
    pub fn render(
        &mut self,
        scene: &GpuScene,
        camera: &Camera,
        options: &RenderOptions,
        target: &RenderTarget,
    ) {
        let halves: Vec<(View, u32, u32)> = if options.view == View::Compare {
            let half = target.width / 2;
            vec![
                (View::LitFlat, 0, half),
                (View::Lit, half, target.width - half),
            ]
        } else {
            vec![(options.view, 0, target.width)]
        };
        // Line buffers, rebuilt only when the scene or the line options change.
        if let Some(lines) = &options.lines {
            let length = lines.length * scene.bounds.radius();
            let key = line_key(lines, length);
            self.line_cache.retain(|(id, _), _| *id == scene.id);
            for (i, p) in scene.primitives.iter().enumerate() {
                let fresh = self
                    .line_cache
                    .get(&(scene.id, i))
                    .is_some_and(|(k, _, _)| *k == key);
                if fresh {
                    continue;
                }
                let v = line_vertices(&p.frames, lines, length);
                // A placeholder vertex keeps the buffer non-empty; the count stays 0 then.
                let bytes: &[u8] = if v.is_empty() {
                    &[0; 28]
                } else {
                    bytemuck::cast_slice(&v)
                };
                let buffer = self
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("lines"),
                        contents: bytes,
                        usage: wgpu::BufferUsages::VERTEX,
                    });
                self.line_cache
                    .insert((scene.id, i), (key, buffer, v.len() as u32));
            }
        }
        // Pipelines first (compiled only for the views in use).
        let mut plan = Vec::new();
        for &(view, x, w) in &halves {
            for (i, p) in scene.primitives.iter().enumerate() {
                let (v, f) = match view {
                    View::Lit if p.has_normal_map && p.has_tangents => (
                        if p.streams[4].is_some() {
                            Vertex::Explicit
                        } else {
                            Vertex::Tangent
                        },
                        match options.shading_space {
                            ShadingSpace::Tangent => Fragment::LitTangent,
                            ShadingSpace::World => Fragment::LitWorld,
                        },
                    ),
                    View::Lit | View::LitFlat | View::Compare => (Vertex::Plain, Fragment::Plain),
                    View::MethodDiff if p.streams[5].is_some() => (Vertex::Diff, Fragment::Diff),
                    View::MethodDiff => (Vertex::Plain, Fragment::Plain),
                    _ if p.has_tangents => (Vertex::Tangent, Fragment::Debug),
                    _ => (Vertex::Plain, Fragment::Debug),
                };
                let cull = p.cull.filter(|_| options.cull_back_faces);
                self.pipeline(v, f, cull);
                plan.push((i, v, f, cull, x, w));
            }
        }
        let view = camera.view();
        let aspect_of = |w: u32| w.max(1) as f32 / target.height.max(1) as f32;
        let color_view = target.color.create_view(&Default::default());
        let depth_view = target.depth.create_view(&Default::default());
        // One pass per half so each half's camera aspect is its own.
        for (half, &(hv, x, w)) in halves.iter().enumerate() {
            self.queue.write_buffer(
                &scene.camera,
                0,
                bytemuck::bytes_of(&CameraUniform {
                    view: view.to_cols_array_2d(),
                    proj: camera.projection(aspect_of(w)).to_cols_array_2d(),
                }),
            );
            for p in &scene.primitives {
                let mv = view * p.transform;
                self.queue.write_buffer(
                    &p.object,
                    0,
                    bytemuck::bytes_of(&ObjectUniform {
                        model_view: mv.to_cols_array_2d(),
                        normal_matrix: mv.inverse().transpose().to_cols_array_2d(),
                        model: p.transform.to_cols_array_2d(),
                        model_normal: p.transform.inverse().transpose().to_cols_array_2d(),
                    }),
                );
                let mut m = p.material_uniform;
                m.view = hv.debug_id();
                m.flags |= u32::from(options.flip_green) | (u32::from(options.two_channel) << 1);
                // glTF's normalTexture.scale, times the viewer's multiplier.
                m.normal_scale *= options.normal_scale;
                m.diff_max_deg = options.diff_max_deg;
                self.queue
                    .write_buffer(&p.material, 0, bytemuck::bytes_of(&m));
            }
            // Uniform writes land before the submission that follows, so each half is
            // submitted on its own.
            let mut encoder = self.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("tbn"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &color_view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: if half == 0 {
                                wgpu::LoadOp::Clear(wgpu::Color {
                                    r: options.background[0],
                                    g: options.background[1],
                                    b: options.background[2],
                                    a: options.background[3],
                                })
                            } else {
                                wgpu::LoadOp::Load
                            },
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &depth_view,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_viewport(x as f32, 0.0, w as f32, target.height as f32, 0.0, 1.0);
                pass.set_scissor_rect(x, 0, w.max(1), target.height);
                for &(i, v, f, cull, px, _) in &plan {
                    if px != x {
                        continue;
                    }
                    let p = &scene.primitives[i];
                    let Some(pipeline) = self.pipelines.get(&(v, f, cull)) else {
                        continue;
                    };
                    pass.set_pipeline(pipeline);
                    pass.set_bind_group(0, &p.bind_group, &[]);
                    let slots: &[usize] = match v {
                        Vertex::Plain => &[0, 1, 2],
                        Vertex::Tangent => &[0, 1, 2, 3],
                        Vertex::Explicit => &[0, 1, 2, 3, 4],
                        Vertex::Diff => &[0, 1, 2, 5],
                    };
                    for (slot, &s) in slots.iter().enumerate() {
                        if let Some(b) = &p.streams[s] {
                            pass.set_vertex_buffer(slot as u32, b.slice(..));
                        }
                    }
                    pass.set_index_buffer(p.index.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..p.index_count, 0, 0..1);
                }
                if let Some(lines) = &options.lines {
                    pass.set_pipeline(&self.line_pipeline);
                    for (i, p) in scene.primitives.iter().enumerate() {
                        if lines.primitive.is_some_and(|only| only != i) {
                            continue;
                        }
                        let Some((_, buffer, count)) = self.line_cache.get(&(scene.id, i)) else {
                            continue;
                        };
                        if *count == 0 {
                            continue;
                        }
                        pass.set_bind_group(0, &p.line_bind_group, &[]);
                        pass.set_vertex_buffer(0, buffer.slice(..));
                        pass.draw(0..*count, 0..1);
                    }
                }
            }
            self.queue.submit([encoder.finish()]);
        }
    }

    /// Reads a target back as an image (sRGB-encoded RGBA8, as displayed).
    pub fn read(&self, target: &RenderTarget) -> Result<image::RgbaImage, RenderError> {
        let row = target.width * 4;
        let padded =
            row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: u64::from(padded) * u64::from(target.height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &target.color,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(target.height),
                },
            },
            wgpu::Extent3d {
                width: target.width,
                height: target.height,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([encoder.finish()]);
        let slice = buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| RenderError::Gpu(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Gpu(e.to_string()))?
            .map_err(|e| RenderError::Gpu(e.to_string()))?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| RenderError::Gpu(e.to_string()))?;
        let mut pixels = Vec::with_capacity((row * target.height) as usize);
        for y in 0..target.height as usize {
            let start = y * padded as usize;
            pixels.extend_from_slice(&data[start..start + row as usize]);
        }
        drop(data);
        buffer.unmap();
        image::RgbaImage::from_raw(target.width, target.height, pixels)
            .ok_or_else(|| RenderError::Gpu("read-back size mismatch".into()))
    }

    /// Renders and reads back in one call.
    pub fn render_image(
        &mut self,
        scene: &GpuScene,
        camera: &Camera,
        options: &RenderOptions,
        width: u32,
        height: u32,
    ) -> Result<image::RgbaImage, RenderError> {
        let target = self.target(width, height);
        self.render(scene, camera, options, &target);
        self.read(&target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn apply(m: [[f32; 4]; 3], uv: Vec2) -> Vec2 {
        let m = glam::Mat3::from_cols(
            Vec3::from_slice(&m[0][..3]),
            Vec3::from_slice(&m[1][..3]),
            Vec3::from_slice(&m[2][..3]),
        );
        (m * uv.extend(1.0)).truncate()
    }

    #[test]
    fn texture_transform_follows_the_extension() {
        let t = |offset: Vec2, rotation: f32, scale: Vec2| {
            Some(TextureTransform {
                offset,
                rotation,
                scale,
                tex_coord: None,
            })
        };
        assert_eq!(
            apply(uv_matrix(None), Vec2::new(0.3, 0.7)),
            Vec2::new(0.3, 0.7)
        );
        // ToyCar's fabric: scale 3.
        assert_eq!(
            apply(uv_matrix(t(Vec2::ZERO, 0.0, Vec2::splat(3.0))), Vec2::ONE),
            Vec2::splat(3.0)
        );
        // Rotation by 90°: (1, 0) → (cos, sin) = (0, 1), then the offset.
        let r = apply(
            uv_matrix(t(
                Vec2::new(0.5, 0.0),
                std::f32::consts::FRAC_PI_2,
                Vec2::ONE,
            )),
            Vec2::X,
        );
        assert!((r - Vec2::new(0.5, 1.0)).length() < 1e-6, "{r}");
        // Scale applies before rotation: (1, 0) scaled by (2, 1) then rotated 90° → (0, 2).
        let r = apply(
            uv_matrix(t(
                Vec2::ZERO,
                std::f32::consts::FRAC_PI_2,
                Vec2::new(2.0, 1.0),
            )),
            Vec2::X,
        );
        assert!((r - Vec2::new(0.0, 2.0)).length() < 1e-6, "{r}");
    }
}
