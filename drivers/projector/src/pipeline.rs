//! The present pipeline: a fullscreen triangle whose fragment shader loads one source
//! texel per output pixel (shaders/present.wgsl), with the frame code's cells drawn
//! over it (code_cells.rs).

use crate::error::ProjectorError;

/// The output's format: 8 bits per primary, stored linearly as round(v·255). Not an
/// sRGB format: that would re-encode drive values on store (image-formation.md).
pub const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

const SHADER: &str = include_str!("../../../shaders/present.wgsl");

pub struct PresentPipeline {
    format: wgpu::TextureFormat,
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
}

impl PresentPipeline {
    pub fn new(device: &wgpu::Device) -> PresentPipeline {
        PresentPipeline::with_format(device, OUTPUT_FORMAT)
    }

    /// The same pipeline rendering into another linear 8-bit target, e.g. a window
    /// surface's `Bgra8Unorm` (the store swizzles; the values are unchanged). Refused
    /// with a typed error for an sRGB format, which would re-encode drive values.
    pub fn for_surface(device: &wgpu::Device, format: wgpu::TextureFormat) -> Result<PresentPipeline, ProjectorError> {
        if format.is_srgb() {
            return Err(ProjectorError::BadSource(format!("{format:?} is an sRGB format: it would re-encode drive values on store")));
        }
        Ok(PresentPipeline::with_format(device, format))
    }

    /// The format this pipeline renders into.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    fn with_format(device: &wgpu::Device, format: wgpu::TextureFormat) -> PresentPipeline {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("present.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("present source"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    // Unfilterable accepts both filterable (Rgba8Unorm, Rgba16Float) and
                    // unfilterable (Rgba32Float) textures; we only ever textureLoad.
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }, wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(crate::code_cells::UNIFORM_BYTES as u64),
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("present"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("present"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                // No blending: the output is exactly what the shader returns.
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        PresentPipeline { format, layout, pipeline }
    }

    /// Check a source texture before binding it, so a caller's mistake is a typed
    /// error with a reason rather than a wgpu validation message (or worse).
    pub fn check_source(texture: &wgpu::Texture, output: (u32, u32)) -> Result<(), ProjectorError> {
        let size = texture.size();
        let (w, h) = (size.width, size.height);
        let bad = |why: String| Err(ProjectorError::BadSource(why));
        if texture.dimension() != wgpu::TextureDimension::D2 || size.depth_or_array_layers != 1 {
            return bad(format!("source texture must be a single 2-D layer, got {:?} × {} layers", texture.dimension(), size.depth_or_array_layers));
        }
        if (w, h) != output && (w, h) != (1, 1) {
            return bad(format!("source texture of {w}x{h} on a {}x{} projector (only the same size or 1x1)", output.0, output.1));
        }
        if !texture.usage().contains(wgpu::TextureUsages::TEXTURE_BINDING) {
            return bad(format!("source texture lacks TEXTURE_BINDING usage (has {:?})", texture.usage()));
        }
        if texture.sample_count() != 1 {
            return bad(format!("source texture is multisampled ({} samples); resolve it first", texture.sample_count()));
        }
        match texture.format().sample_type(None, None) {
            Some(wgpu::TextureSampleType::Float { .. }) => Ok(()),
            other => bad(format!("source texture format {:?} does not sample as float ({other:?})", texture.format())),
        }
    }

    /// Record a pass that clears `target` to black and, given a source, draws it with
    /// the code cells `code` (`code_cells::uniform_bytes`) over it.
    pub fn encode(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        source: Option<&wgpu::Texture>,
        code: &[u8],
    ) {
        use wgpu::util::DeviceExt;
        let bind_group = source.map(|texture| {
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            let cells = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("present code cells"),
                contents: code,
                usage: wgpu::BufferUsages::UNIFORM,
            });
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("present source"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) },
                    wgpu::BindGroupEntry { binding: 1, resource: cells.as_entire_binding() },
                ],
            })
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("present"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if let Some(bind_group) = &bind_group {
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, bind_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}
