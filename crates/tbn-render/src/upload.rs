//! GPU meshes: the buffers, textures, samplers and bind groups of a [`PreparedScene`].

use glam::{Mat4, Vec3, Vec4};
use tbn_core::Sampler;
use tbn_core::policy::Decision;
use wgpu::util::DeviceExt;

use crate::camera::Bounds;
use crate::pipelines::{Layouts, Stream, VertexVariant};
use crate::prepare::{Placed, PreparedPrimitive, PreparedScene, TextureSlot};
use crate::samplers::SamplerCache;
use crate::textures::{self, TextureData};
use crate::uniforms::{CameraUniform, MaterialUniform, ObjectUniform};

/// The vertex streams of one GPU mesh, one buffer per attribute.
pub(crate) struct Streams {
    pub(crate) position: wgpu::Buffer,
    pub(crate) normal: wgpu::Buffer,
    /// The normal texture's (and tangents') UV set.
    pub(crate) uv: wgpu::Buffer,
    /// The base colour texture's UV set: the same buffer as `uv` when the sets agree.
    pub(crate) uv_base: wgpu::Buffer,
    pub(crate) tangent: Option<wgpu::Buffer>,
    pub(crate) bitangent: Option<wgpu::Buffer>,
    pub(crate) diff: Option<wgpu::Buffer>,
}

impl Streams {
    /// The buffer of `stream`, if this mesh has one.
    pub(crate) fn get(&self, stream: Stream) -> Option<&wgpu::Buffer> {
        match stream {
            Stream::Position => Some(&self.position),
            Stream::Normal => Some(&self.normal),
            Stream::Uv => Some(&self.uv),
            Stream::UvBase => Some(&self.uv_base),
            Stream::Tangent => self.tangent.as_ref(),
            Stream::Bitangent => self.bitangent.as_ref(),
            Stream::Diff => self.diff.as_ref(),
        }
    }

    /// Whether the mesh has every stream `variant` reads.
    pub(crate) fn serve(&self, variant: VertexVariant) -> bool {
        variant.streams().iter().all(|&s| self.get(s).is_some())
    }
}

/// One primitive on the GPU.
pub(crate) struct GpuPrimitive {
    pub(crate) streams: Streams,
    pub(crate) index: wgpu::Buffer,
    pub(crate) index_count: u32,
    pub(crate) object: wgpu::Buffer,
    pub(crate) material: wgpu::Buffer,
    pub(crate) bind_group: wgpu::BindGroup,
    pub(crate) transform: Mat4,
    pub(crate) material_uniform: MaterialUniform,
    pub(crate) has_normal_map: bool,
    /// Which winding is the front (see [`Placed::front_face`]).
    pub(crate) front_face: wgpu::FrontFace,
    /// Single-sided: its back faces are culled when culling is on.
    pub(crate) single_sided: bool,
    /// CPU copies for the line overlay: position, normal and frame of every GPU vertex.
    pub(crate) frames: Vec<(Vec3, Vec3, Vec4)>,
    pub(crate) line_bind_group: wgpu::BindGroup,
}

/// A scene on the GPU, made by [`crate::Renderer::upload`].
pub struct GpuScene {
    /// Distinguishes uploads, for the renderer's caches.
    pub(crate) id: u64,
    pub(crate) primitives: Vec<GpuPrimitive>,
    pub(crate) camera: wgpu::Buffer,
    /// Bounds of the placed geometry (world space).
    pub bounds: Bounds,
    /// The decision made for each primitive, in upload order, for reporting.
    pub decisions: Vec<Decision>,
    /// Largest per-vertex method difference where the signs agree, degrees (for the heat
    /// scale; sign mismatches count as 180° and saturate it).
    pub max_diff_deg: f32,
    /// Each primitive, in upload order.
    pub placed: Vec<Placed>,
    /// What the upload changed to fit the device, for the user: textures drawn smaller
    /// than their images because they exceed `max_texture_dimension_2d`.
    pub notices: Vec<String>,
}

/// What an upload needs of the renderer.
pub(crate) struct Uploader<'a> {
    pub(crate) device: &'a wgpu::Device,
    pub(crate) queue: &'a wgpu::Queue,
    pub(crate) layouts: &'a Layouts,
    pub(crate) samplers: &'a mut SamplerCache,
}

/// A texture view and sampler bound for one material texture.
struct Bound {
    view: wgpu::TextureView,
    sampler: wgpu::Sampler,
}

impl Uploader<'_> {
    /// Creates a texture from the mip levels of `data`, leaving out the largest ones while
    /// they exceed the device's `max_texture_dimension_2d` (the next level is the image
    /// box-filtered to half size, so that is a downscale). Returns the texture and how many
    /// levels were left out.
    fn texture(&self, data: &TextureData, label: &str) -> (wgpu::Texture, u32) {
        let max_side = self.device.limits().max_texture_dimension_2d.max(1);
        let mut skip = 0u32;
        while (skip as usize) + 1 < data.levels.len()
            && (data.width >> skip).max(data.height >> skip) > max_side
        {
            skip += 1;
        }
        let (width, height) = ((data.width >> skip).max(1), (data.height >> skip).max(1));
        let levels = &data.levels[skip as usize..];
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: levels.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: data.format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let texel = data.format.block_copy_size(None).unwrap_or(4);
        for (level, bytes) in levels.iter().enumerate() {
            let w = (width >> level).max(1);
            let h = (height >> level).max(1);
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
        (texture, skip)
    }

    fn vertex_buffer(&self, label: &str, bytes: &[u8]) -> wgpu::Buffer {
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::VERTEX,
            })
    }

    fn uniform_buffer(&self, label: &str, size: usize) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    fn streams(&self, p: &PreparedPrimitive) -> Streams {
        let uv = self.vertex_buffer("uvs", bytemuck::cast_slice(&p.uvs));
        let uv_base = match &p.base_uvs {
            Some(b) => self.vertex_buffer("base colour uvs", bytemuck::cast_slice(b)),
            None => uv.clone(),
        };
        Streams {
            position: self.vertex_buffer("positions", bytemuck::cast_slice(&p.positions)),
            normal: self.vertex_buffer("normals", bytemuck::cast_slice(&p.normals)),
            uv,
            uv_base,
            tangent: p
                .tangents
                .as_ref()
                .map(|t| self.vertex_buffer("tangents", bytemuck::cast_slice(t))),
            bitangent: p
                .bitangents
                .as_ref()
                .map(|b| self.vertex_buffer("bitangents", bytemuck::cast_slice(b))),
            diff: p
                .diff
                .as_ref()
                .map(|d| self.vertex_buffer("diff", bytemuck::cast_slice(d))),
        }
    }

    /// Creates the buffers, textures and bind groups of a prepared scene (which
    /// [`check_buffers`] has passed).
    pub(crate) fn upload(&mut self, prepared: &PreparedScene, id: u64) -> GpuScene {
        let (white, _) = self.texture(
            &textures::solid([255; 4], wgpu::TextureFormat::Rgba8UnormSrgb),
            "white",
        );
        let (flat, _) = self.texture(
            &textures::solid([128, 128, 255, 255], wgpu::TextureFormat::Rgba8Unorm),
            "flat",
        );
        let mut notices = Vec::new();
        let mut gpu_textures = Vec::with_capacity(prepared.textures.len());
        for (t, name) in prepared.textures.iter().zip(&prepared.texture_names) {
            let (texture, skipped) = self.texture(t, "material texture");
            if skipped > 0 {
                let size = texture.size();
                notices.push(format!(
                    "{name} is {}x{}, more than this GPU's max_texture_dimension_2d ({}): \
                     drawn at {}x{}",
                    t.width,
                    t.height,
                    self.device.limits().max_texture_dimension_2d,
                    size.width,
                    size.height
                ));
            }
            gpu_textures.push(texture);
        }
        let camera = self.uniform_buffer("camera", std::mem::size_of::<CameraUniform>());
        let mut primitives = Vec::with_capacity(prepared.primitives.len());
        for p in &prepared.primitives {
            // A texture the material does not use is a 1×1 stand-in, sampled with the
            // default sampler (the shader does not read it).
            let mut bound = |slot: Option<TextureSlot>, fallback: &wgpu::Texture| Bound {
                view: slot
                    .and_then(|s| gpu_textures.get(s.texture))
                    .unwrap_or(fallback)
                    .create_view(&Default::default()),
                sampler: self
                    .samplers
                    .get(self.device, slot.map_or(Sampler::default(), |s| s.sampler)),
            };
            let base = bound(p.base_texture, &white);
            let normal = bound(p.normal_texture, &flat);
            primitives.push(self.primitive(p, &camera, &base, &normal));
        }
        GpuScene {
            id,
            primitives,
            camera,
            bounds: prepared.bounds,
            decisions: prepared.decisions.clone(),
            max_diff_deg: prepared.max_diff_deg,
            placed: prepared.placed.clone(),
            notices,
        }
    }

    fn primitive(
        &self,
        p: &PreparedPrimitive,
        camera: &wgpu::Buffer,
        base: &Bound,
        normal: &Bound,
    ) -> GpuPrimitive {
        let index = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("indices"),
                contents: bytemuck::cast_slice(&p.indices),
                usage: wgpu::BufferUsages::INDEX,
            });
        let object = self.uniform_buffer("object", std::mem::size_of::<ObjectUniform>());
        let material = self.uniform_buffer("material", std::mem::size_of::<MaterialUniform>());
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
                resource: material.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::TextureView(&base.view),
            },
            wgpu::BindGroupEntry {
                binding: 4,
                resource: wgpu::BindingResource::TextureView(&normal.view),
            },
            wgpu::BindGroupEntry {
                binding: 5,
                resource: wgpu::BindingResource::Sampler(&base.sampler),
            },
            wgpu::BindGroupEntry {
                binding: 6,
                resource: wgpu::BindingResource::Sampler(&normal.sampler),
            },
        ]);
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("primitive"),
            layout: &self.layouts.mesh,
            entries: &entries,
        });
        let line_bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lines"),
            layout: &self.layouts.lines,
            entries: &shared,
        });
        let frames = p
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
        GpuPrimitive {
            streams: self.streams(p),
            index,
            index_count: p.indices.len() as u32,
            object,
            material,
            bind_group,
            transform: p.transform,
            material_uniform: p.material,
            has_normal_map: p.normal_texture.is_some(),
            front_face: p.front_face,
            single_sided: p.single_sided,
            frames,
            line_bind_group,
        }
    }
}

/// Refuses a prepared scene with a buffer larger than the device's `max_buffer_size`,
/// naming the primitive and the stream, before anything is created.
pub(crate) fn check_buffers(
    prepared: &PreparedScene,
    limits: &wgpu::Limits,
) -> Result<(), crate::RenderError> {
    fn bytes<T>(v: &[T]) -> u64 {
        std::mem::size_of_val(v) as u64
    }
    for (i, p) in prepared.primitives.iter().enumerate() {
        let vertices = p.positions.len();
        let streams = [
            ("positions", bytes(&p.positions)),
            ("normals", bytes(&p.normals)),
            ("UVs", bytes(&p.uvs)),
            ("base colour UVs", p.base_uvs.as_deref().map_or(0, bytes)),
            ("tangents", p.tangents.as_deref().map_or(0, bytes)),
            ("bitangents", p.bitangents.as_deref().map_or(0, bytes)),
            ("method differences", p.diff.as_deref().map_or(0, bytes)),
            ("indices", bytes(&p.indices)),
        ];
        for (stream, size) in streams {
            if size > limits.max_buffer_size {
                let count = if stream == "indices" {
                    format!("{} indices", p.indices.len())
                } else {
                    format!("{vertices} vertices")
                };
                return Err(crate::RenderError::TooLarge {
                    what: format!("primitive {i}'s {stream} buffer ({count}, bytes)"),
                    size,
                    limit: limits.max_buffer_size,
                    limit_name: "max_buffer_size",
                });
            }
        }
    }
    Ok(())
}
