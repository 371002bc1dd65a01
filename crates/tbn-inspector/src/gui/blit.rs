//! Shows the viewport's offscreen targets in egui's framebuffer with a paint callback that
//! copies them texel for texel (`shaders/blit.wgsl`): no filtering, no blending, no egui
//! mesh. On lavapipe this costs a third of drawing the target as an egui image.

use std::collections::HashMap;

use eframe::egui;
use eframe::egui_wgpu::{self, RenderState};
use eframe::wgpu;

const SHADER: &str = include_str!("../../shaders/blit.wgsl");

/// Which target a callback shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Slot {
    /// The view itself.
    Main,
    /// The "without normal mapping" half of the live comparison.
    Flat,
}

/// The pipeline and one bind group per slot, kept in egui-wgpu's callback resources.
struct Resources {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    groups: HashMap<Slot, wgpu::BindGroup>,
}

/// Points `slot` at `texture` (call whenever the target is recreated). The view format is
/// chosen so that the stored sRGB-encoded bytes reach the framebuffer unchanged: read raw
/// for a non-sRGB framebuffer, decoded for an sRGB one (which encodes them again).
pub(crate) fn bind(state: &RenderState, slot: Slot, texture: &wgpu::Texture) {
    let mut renderer = state.renderer.write();
    if renderer.callback_resources.get::<Resources>().is_none() {
        let r = create(state);
        renderer.callback_resources.insert(r);
    }
    let Some(res) = renderer.callback_resources.get_mut::<Resources>() else {
        return;
    };
    let format = if state.target_format.is_srgb() {
        wgpu::TextureFormat::Rgba8UnormSrgb
    } else {
        wgpu::TextureFormat::Rgba8Unorm
    };
    let view = texture.create_view(&wgpu::TextureViewDescriptor {
        format: Some(format),
        ..Default::default()
    });
    let group = state.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("blit source"),
        layout: &res.layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::TextureView(&view),
        }],
    });
    res.groups.insert(slot, group);
}

fn create(state: &RenderState) -> Resources {
    let device = &state.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("blit"),
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("blit"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        }],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("blit"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("blit"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: state.target_format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    });
    Resources {
        pipeline,
        layout,
        groups: HashMap::new(),
    }
}

/// The callback: draws `slot` over the callback's rectangle (clipped by the painter).
struct Blit(Slot);

impl egui_wgpu::CallbackTrait for Blit {
    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(res) = resources.get::<Resources>() else {
            return;
        };
        let Some(group) = res.groups.get(&self.0) else {
            return;
        };
        render_pass.set_pipeline(&res.pipeline);
        render_pass.set_bind_group(0, group, &[]);
        render_pass.draw(0..3, 0..1);
    }
}

/// Draws target `slot` over `rect`, clipped to `clip`.
pub(crate) fn paint(ui: &egui::Ui, slot: Slot, rect: egui::Rect, clip: egui::Rect) {
    ui.painter()
        .with_clip_rect(clip)
        .add(egui_wgpu::Callback::new_paint_callback(rect, Blit(slot)));
}
