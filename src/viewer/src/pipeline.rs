//! The render pipeline (shaders/slf_view.wgsl) and what it draws: one snapshot's
//! triangles, coloured for the current eye, shared by the window and the offscreen
//! target.

use crate::camera::{OrbitCamera, OrbitView};
use crate::live::Loaded;
use crate::overlay::Overlay;
use crate::shading::{shade, GpuVertex};
use wgpu::util::DeviceExt;

const SHADER: &str = include_str!("../../../shaders/slf_view.wgsl");
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const UNIFORM_BYTES: u64 = 80;

/// What the user chose: the view, the exposure (`None`: automatic) and the overlay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewState {
    pub view: OrbitView,
    pub exposure: Option<f64>,
    pub overlay: bool,
}

impl Default for ViewState {
    fn default() -> ViewState {
        ViewState { view: OrbitView::default_view(), exposure: None, overlay: false }
    }
}

/// What one frame drew with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameInfo {
    pub exposure: f64,
    /// What the overlay showed (off without a snapshot).
    pub overlay: Overlay,
    /// Whether the vertex colours were evaluated again for this frame.
    pub shaded: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct ShadedFor {
    load: u64,
    eye_m: [f64; 3],
    exposure: Option<f64>,
    overlay: Overlay,
}

pub struct SlfPipeline {
    format: wgpu::TextureFormat,
    pipeline: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// The loaded snapshot's buffers: (load id, vertices, indices, index count).
    geometry: Option<(u64, wgpu::Buffer, wgpu::Buffer, u32)>,
    shaded_for: Option<ShadedFor>,
    exposure: f64,
    depth: Option<(u32, u32, wgpu::TextureView)>,
}

impl SlfPipeline {
    /// A pipeline storing into `format`, which must be a linear 8-bit format (an sRGB
    /// one would encode the shader's already encoded levels again).
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Result<SlfPipeline, String> {
        if format.is_srgb() {
            return Err(format!("{format:?} is an sRGB format: it would encode the tone-mapped levels twice"));
        }
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("slf_view.wgsl"), source: wgpu::ShaderSource::Wgsl(SHADER.into()) });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("slf view camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: wgpu::BufferSize::new(UNIFORM_BYTES) },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("slf view"), bind_group_layouts: &[Some(&layout)], immediate_size: 0 });
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4, 2 => Float32x2];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("slf view"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout { array_stride: std::mem::size_of::<GpuVertex>() as u64, step_mode: wgpu::VertexStepMode::Vertex, attributes: &attributes })],
            },
            // Both faces: the CPU renderer's rays meet a triangle from either side.
            primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("slf view camera"),
            size: UNIFORM_BYTES,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("slf view camera"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() }],
        });
        Ok(SlfPipeline { format, pipeline, uniform, bind_group, geometry: None, shaded_for: None, exposure: 1.0, depth: None })
    }

    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Record a pass drawing `loaded` (or black without one) from `state` into
    /// `target` of `size`; buffers are updated first where the snapshot, the eye, the
    /// exposure or the overlay changed.
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        size: (u32, u32),
        loaded: Option<&Loaded>,
        state: &ViewState,
    ) -> Result<FrameInfo, String> {
        let mut shaded = false;
        let mut draw = None;
        let mut overlay = Overlay::Off;
        if let Some(loaded) = loaded {
            overlay = Overlay::choose(state.overlay, loaded);
            let camera = OrbitCamera::new(loaded.bounds, state.view, size.0, size.1)?;
            let snapshot = &loaded.snapshot;
            if self.geometry.as_ref().is_none_or(|g| g.0 != loaded.id) {
                let indices: Vec<u32> = snapshot.geometry.triangles.iter().flatten().copied().collect();
                let vertices = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("slf vertices"),
                    size: (snapshot.vertex_count().max(1) * std::mem::size_of::<GpuVertex>()) as u64,
                    usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let index_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("slf triangles"),
                    contents: if indices.is_empty() { &[0u8; 4] } else { bytemuck::cast_slice(&indices) },
                    usage: wgpu::BufferUsages::INDEX,
                });
                self.geometry = Some((loaded.id, vertices, index_buffer, indices.len() as u32));
                self.shaded_for = None;
            }
            let key = ShadedFor { load: loaded.id, eye_m: camera.eye_m, exposure: state.exposure, overlay };
            if self.shaded_for != Some(key) {
                let (vertices, exposure) = shade(snapshot, loaded.quality.as_deref(), camera.eye_m, state.exposure, overlay);
                if let Some((_, buffer, _, _)) = &self.geometry {
                    if !vertices.is_empty() {
                        queue.write_buffer(buffer, 0, bytemuck::cast_slice(&vertices));
                    }
                }
                self.exposure = exposure;
                self.shaded_for = Some(key);
                shaded = true;
            }
            let mut uniform = [0f32; 20];
            for (c, column) in camera.clip_from_object().iter().enumerate() {
                uniform[4 * c..4 * c + 4].copy_from_slice(column);
            }
            uniform[16] = overlay.mode();
            queue.write_buffer(&self.uniform, 0, bytemuck::cast_slice(&uniform));
            draw = self.geometry.as_ref().map(|(_, v, i, n)| (v.clone(), i.clone(), *n));
        }
        if self.depth.as_ref().is_none_or(|d| (d.0, d.1) != size) {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("slf view depth"),
                size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            self.depth = Some((size.0, size.1, texture.create_view(&wgpu::TextureViewDescriptor::default())));
        }
        let depth = &self.depth.as_ref().expect("made above").2;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("slf view"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if let Some((vertices, indices, count)) = &draw {
            if *count > 0 {
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &self.bind_group, &[]);
                pass.set_vertex_buffer(0, vertices.slice(..));
                pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..*count, 0, 0..1);
            }
        }
        Ok(FrameInfo { exposure: self.exposure, overlay, shaded })
    }
}
