//! The renderer: a device, the pipelines compiled so far, and drawing a [`GpuScene`] into a
//! [`RenderTarget`].

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use tbn_core::Scene;
use wgpu::util::DeviceExt;

use crate::RenderError;
use crate::camera::Camera;
use crate::lines::{LINE_VERTEX_BYTES, LineKey, line_vertices};
use crate::options::{LineOptions, RenderOptions, ShadingSpace, UploadOptions, View};
use crate::pipelines::{
    FragmentVariant, LINES_SHADER, Layouts, MESH_SHADER, PipelineKey, VertexVariant, line_pipeline,
    mesh_pipeline,
};
use crate::prepare::PreparedScene;
use crate::samplers::SamplerCache;
use crate::target::RenderTarget;
use crate::uniforms::{CameraUniform, FLAG_FLIP_GREEN, ObjectUniform, view_id};
use crate::upload::{GpuPrimitive, GpuScene, Uploader};

/// A line buffer kept for one primitive of one upload while its [`LineKey`] holds.
struct LineBuffer {
    key: LineKey,
    buffer: wgpu::Buffer,
    vertices: u32,
}

/// One draw of one primitive: which pipeline, into which horizontal span of the target.
#[derive(Clone, Copy)]
struct Draw {
    primitive: usize,
    pipeline: PipelineKey,
    x: u32,
}

/// The renderer. Create it headless with [`Renderer::new_headless`] or on a device you own
/// with [`Renderer::from_device`].
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: Option<wgpu::AdapterInfo>,
    layouts: Layouts,
    line_pipeline: wgpu::RenderPipeline,
    mesh_shader: wgpu::ShaderModule,
    pipelines: HashMap<PipelineKey, wgpu::RenderPipeline>,
    samplers: SamplerCache,
    errors: Arc<Mutex<Vec<String>>>,
    uploads: u64,
    /// Line vertex buffers by (upload, primitive).
    line_cache: HashMap<(u64, usize), LineBuffer>,
}

impl Renderer {
    /// Creates its own device on the first adapter wgpu finds (honouring `WGPU_BACKEND`,
    /// `WGPU_ADAPTER_NAME`; lavapipe when it is the only Vulkan driver), and records every
    /// uncaptured validation error (see [`Renderer::take_errors`]). The device has wgpu's
    /// downlevel limits raised to the adapter's texture sizes and buffer size.
    pub fn new_headless() -> Result<Self, RenderError> {
        Self::new_headless_with_limits(|adapter| wgpu::Limits {
            max_buffer_size: adapter.max_buffer_size,
            ..wgpu::Limits::downlevel_defaults().using_resolution(adapter.clone())
        })
    }

    /// [`Renderer::new_headless`] with the device limits that `limits` makes of the
    /// adapter's (tests use it to stand in for a smaller GPU).
    pub fn new_headless_with_limits(
        limits: impl FnOnce(&wgpu::Limits) -> wgpu::Limits,
    ) -> Result<Self, RenderError> {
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
            required_limits: limits(&adapter.limits()),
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
        let layouts = Layouts::new(&device);
        let line_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("debug_lines.wgsl"),
            source: wgpu::ShaderSource::Wgsl(LINES_SHADER.into()),
        });
        let line_pipeline = line_pipeline(&device, &layouts.lines, &line_shader);
        let mesh_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("normal_map.wgsl"),
            source: wgpu::ShaderSource::Wgsl(MESH_SHADER.into()),
        });
        Renderer {
            device,
            queue,
            adapter: None,
            layouts,
            line_pipeline,
            mesh_shader,
            pipelines: HashMap::new(),
            samplers: SamplerCache::default(),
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

    /// Number of GPU samplers made so far: one per distinct glTF sampler the uploads used
    /// (plus the default one that untextured materials bind).
    pub fn sampler_count(&self) -> usize {
        self.samplers.len()
    }

    /// Uploads every placed primitive of `scene`, deciding tangents with the policy (see
    /// [`UploadOptions`]). Vertices that a tangent method split are duplicated. The same as
    /// [`crate::prepare()`] followed by [`Renderer::upload_prepared`].
    pub fn upload(
        &mut self,
        scene: &Scene,
        options: &UploadOptions,
    ) -> Result<GpuScene, RenderError> {
        self.upload_prepared(&crate::prepare(scene, options)?)
    }

    /// Creates the buffers, textures and bind groups of a prepared scene.
    ///
    /// A buffer larger than the device's `max_buffer_size` is refused before anything is
    /// created ([`RenderError::TooLarge`]); a texture larger than `max_texture_dimension_2d`
    /// is drawn smaller, with a [`GpuScene::notices`] entry; an out-of-memory or validation
    /// error on the way is returned as [`RenderError::Gpu`], not left to the device's
    /// handler.
    pub fn upload_prepared(&mut self, prepared: &PreparedScene) -> Result<GpuScene, RenderError> {
        crate::upload::check_buffers(prepared, &self.device.limits())?;
        self.uploads += 1;
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let scene = Uploader {
            device: &self.device,
            queue: &self.queue,
            layouts: &self.layouts,
            samplers: &mut self.samplers,
        }
        .upload(prepared, self.uploads);
        let invalid = pollster::block_on(validation.pop());
        let out_of_memory = pollster::block_on(oom.pop());
        match out_of_memory.or(invalid) {
            Some(e) => Err(RenderError::Gpu(e.to_string())),
            None => Ok(scene),
        }
    }

    /// A colour + depth target of the given size.
    pub fn target(&self, width: u32, height: u32) -> RenderTarget {
        RenderTarget::new(&self.device, width, height)
    }

    /// The pipeline of `key`, compiled the first time it is asked for.
    fn pipeline(&mut self, key: PipelineKey) {
        if !self.pipelines.contains_key(&key) {
            let p = mesh_pipeline(
                &self.device,
                &self.layouts.mesh_pipeline,
                &self.mesh_shader,
                key,
            );
            self.pipelines.insert(key, p);
        }
    }

    /// The shader variants that draw primitive `p` in `view`.
    fn variants(
        p: &GpuPrimitive,
        view: View,
        options: &RenderOptions,
    ) -> (VertexVariant, FragmentVariant) {
        let has_tangents = p.streams.tangent.is_some();
        match view {
            View::Lit if p.has_normal_map && has_tangents => (
                if p.streams.serve(VertexVariant::Explicit) {
                    VertexVariant::Explicit
                } else {
                    VertexVariant::Tangent
                },
                match options.shading_space {
                    ShadingSpace::Tangent => FragmentVariant::LitTangent,
                    ShadingSpace::World => FragmentVariant::LitWorld,
                },
            ),
            View::Lit | View::LitFlat | View::Compare => {
                (VertexVariant::Plain, FragmentVariant::Plain)
            }
            View::MethodDiff if p.streams.serve(VertexVariant::Diff) => {
                (VertexVariant::Diff, FragmentVariant::Diff)
            }
            View::MethodDiff => (VertexVariant::Plain, FragmentVariant::Plain),
            _ if has_tangents => (VertexVariant::Tangent, FragmentVariant::Debug),
            _ => (VertexVariant::Plain, FragmentVariant::Debug),
        }
    }

    /// Builds the line buffers the options ask for, keeping those still valid. The length
    /// is a fraction of the scene's world-space radius, so it is a world length:
    /// [`line_vertices`] makes each line that long after its primitive's transform.
    fn update_lines(&mut self, scene: &GpuScene, lines: &LineOptions) {
        let length = lines.length * scene.bounds.radius();
        let key = LineKey::new(lines, length);
        self.line_cache.retain(|(id, _), _| *id == scene.id);
        for (i, p) in scene.primitives.iter().enumerate() {
            let fresh = self
                .line_cache
                .get(&(scene.id, i))
                .is_some_and(|b| b.key == key);
            if fresh {
                continue;
            }
            let v = line_vertices(&p.frames, lines, length, p.transform);
            // A placeholder vertex keeps the buffer non-empty; the count stays 0 then.
            let placeholder = [0u8; LINE_VERTEX_BYTES as usize];
            let bytes: &[u8] = if v.is_empty() {
                &placeholder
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
            self.line_cache.insert(
                (scene.id, i),
                LineBuffer {
                    key,
                    buffer,
                    vertices: v.len() as u32,
                },
            );
        }
    }

    /// Writes the camera, object and material uniforms for one view.
    fn write_uniforms(
        &self,
        scene: &GpuScene,
        camera: &Camera,
        aspect: f32,
        view: View,
        options: &RenderOptions,
    ) {
        let view_matrix = camera.view();
        self.queue.write_buffer(
            &scene.camera,
            0,
            bytemuck::bytes_of(&CameraUniform {
                view: view_matrix.to_cols_array_2d(),
                proj: camera.projection(aspect).to_cols_array_2d(),
            }),
        );
        for p in &scene.primitives {
            self.queue.write_buffer(
                &p.object,
                0,
                bytemuck::bytes_of(&ObjectUniform::new(view_matrix, p.transform)),
            );
            let mut m = p.material_uniform;
            m.view = view_id(view);
            if options.flip_green {
                m.flags |= FLAG_FLIP_GREEN;
            }
            // glTF's normalTexture.scale, times the viewer's multiplier.
            m.normal_scale *= options.normal_scale;
            m.diff_max_deg = options.diff_max_deg;
            self.queue
                .write_buffer(&p.material, 0, bytemuck::bytes_of(&m));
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
        // The assignment's Figure 2: without the normal map left, with it right.
        let halves: Vec<(View, u32, u32)> = if options.view == View::Compare {
            let half = target.width / 2;
            vec![
                (View::LitFlat, 0, half),
                (View::Lit, half, target.width - half),
            ]
        } else {
            vec![(options.view, 0, target.width)]
        };
        if let Some(lines) = &options.lines {
            self.update_lines(scene, lines);
        }
        // Pipelines first (compiled only for the views in use).
        let mut plan = Vec::new();
        for &(view, x, _) in &halves {
            for (i, p) in scene.primitives.iter().enumerate() {
                let (vertex, fragment) = Self::variants(p, view, options);
                let key = PipelineKey {
                    vertex,
                    fragment,
                    front_face: p.front_face,
                    cull_back: p.single_sided && options.cull_back_faces,
                };
                self.pipeline(key);
                plan.push(Draw {
                    primitive: i,
                    pipeline: key,
                    x,
                });
            }
        }
        let color_view = target.color.create_view(&Default::default());
        let depth_view = target.depth.create_view(&Default::default());
        // One pass per half so each half's camera aspect is its own; uniform writes land
        // before the submission that follows, so each half is submitted on its own.
        for (half, &(view, x, w)) in halves.iter().enumerate() {
            let aspect = w.max(1) as f32 / target.height.max(1) as f32;
            self.write_uniforms(scene, camera, aspect, view, options);
            let mut encoder = self.device.create_command_encoder(&Default::default());
            {
                let clear = (half == 0).then_some(options.background);
                let mut pass = begin_pass(&mut encoder, &color_view, &depth_view, clear);
                pass.set_viewport(x as f32, 0.0, w as f32, target.height as f32, 0.0, 1.0);
                pass.set_scissor_rect(x, 0, w.max(1), target.height);
                for d in plan.iter().filter(|d| d.x == x) {
                    self.draw_mesh(&mut pass, &scene.primitives[d.primitive], d.pipeline);
                }
                if let Some(lines) = &options.lines {
                    self.draw_lines(&mut pass, scene, lines);
                }
            }
            self.queue.submit([encoder.finish()]);
        }
    }

    fn draw_mesh(&self, pass: &mut wgpu::RenderPass<'_>, p: &GpuPrimitive, key: PipelineKey) {
        let Some(pipeline) = self.pipelines.get(&key) else {
            return;
        };
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &p.bind_group, &[]);
        for (slot, &stream) in key.vertex.streams().iter().enumerate() {
            if let Some(b) = p.streams.get(stream) {
                pass.set_vertex_buffer(slot as u32, b.slice(..));
            }
        }
        pass.set_index_buffer(p.index.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..p.index_count, 0, 0..1);
    }

    fn draw_lines(&self, pass: &mut wgpu::RenderPass<'_>, scene: &GpuScene, lines: &LineOptions) {
        pass.set_pipeline(&self.line_pipeline);
        for (i, p) in scene.primitives.iter().enumerate() {
            if lines.primitive.is_some_and(|only| only != i) {
                continue;
            }
            let Some(b) = self.line_cache.get(&(scene.id, i)) else {
                continue;
            };
            if b.vertices == 0 {
                continue;
            }
            pass.set_bind_group(0, &p.line_bind_group, &[]);
            pass.set_vertex_buffer(0, b.buffer.slice(..));
            pass.draw(0..b.vertices, 0..1);
        }
    }

    /// Reads a target back as an image (sRGB-encoded RGBA8, as displayed).
    pub fn read(&self, target: &RenderTarget) -> Result<image::RgbaImage, RenderError> {
        target.read(&self.device, &self.queue)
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
        let side = self.device.limits().max_texture_dimension_2d;
        if width.max(height) > side {
            return Err(RenderError::TooLarge {
                what: format!("a {width}x{height} image (pixels per side)"),
                size: u64::from(width.max(height)),
                limit: u64::from(side),
                limit_name: "max_texture_dimension_2d",
            });
        }
        // The read-back buffer: rows padded to wgpu's copy alignment.
        let row = u64::from(width.max(1) * 4)
            .next_multiple_of(u64::from(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT));
        let bytes = row * u64::from(height.max(1));
        let max_buffer = self.device.limits().max_buffer_size;
        if bytes > max_buffer {
            return Err(RenderError::TooLarge {
                what: format!("reading back a {width}x{height} image (bytes)"),
                size: bytes,
                limit: max_buffer,
                limit_name: "max_buffer_size",
            });
        }
        let target = self.target(width, height);
        self.render(scene, camera, options, &target);
        self.read(&target)
    }
}

/// A render pass into `color` and `depth`, clearing the colour to `clear` when given (and
/// the depth always).
fn begin_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    color: &wgpu::TextureView,
    depth: &wgpu::TextureView,
    clear: Option<[f64; 4]>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("tbn"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: color,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: match clear {
                    Some([r, g, b, a]) => wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                    None => wgpu::LoadOp::Load,
                },
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}
