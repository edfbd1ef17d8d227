//! Running the compose shader: static per-rig buffers (pixels), per-probe buffers (the
//! mip chain), per-window masks, and a small per-frame upload (pose, levels).
//!
//! Two passes (shaders/compose.wgsl): the pose pass computes every level's drives of
//! every pixel for a pose, probe and mask; the frame pass picks each pixel's level for
//! a frame. The pose pass runs on a frame whose pose differs from the last one's (or
//! after a new probe or mask), so the frames of one pose pay for it once.

use super::packing::{pack_pixels, pack_region_words, pack_tables, TableOffsets};
use crate::config::HeadlessConfig;
use crate::error::ProjectorError;
use crate::gpu::GpuContext;
use vilcap_illumination::compose::{ComposeSetup, FramePose, ProbeMips, ScreenPixels};

const SHADER: &str = include_str!("../../../../shaders/compose.wgsl");
const WORKGROUP: u32 = 8;
/// The frame pass's workgroup (64 × 1) and how many of them make a dispatch row.
const FRAME_WORKGROUP: u32 = 64;
const FRAME_GROUPS_PER_ROW: u32 = 1024;
const PARAMS_BYTES: u64 = 128;

pub struct GpuComposer {
    gpu: GpuContext,
    pose_pipeline: wgpu::ComputePipeline,
    frame_pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    pixels: wgpu::Buffer,
    mask: wgpu::Buffer,
    use_mask: bool,
    probe: Option<(wgpu::Buffer, ProbeMips)>,
    /// Written whole with the probe; per frame only its regions' words.
    tables: Option<(wgpu::Buffer, TableOffsets)>,
    bind_group: Option<wgpu::BindGroup>,
    /// One u32 per pixel (drive R, G, B in bytes 0–2), and its read-back copy.
    output: wgpu::Buffer,
    /// The pose pass's drives, one frame's worth per level.
    level_drives: wgpu::Buffer,
    /// The pose (probe_from_world rows, object point) `level_drives` holds; `None`
    /// after a new probe or mask.
    drives_pose: Option<[f32; 12]>,
    readback: wgpu::Buffer,
    setup: ComposeSetup,
    width: u32,
    height: u32,
    timeout_secs: f64,
}

fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The shader's pixels (little-endian u32, drive R, G, B in bytes 0–2) as RGB8.
fn unpack_rgb(words: &[u8]) -> Vec<u8> {
    words.chunks_exact(4).flat_map(|w| [w[0], w[1], w[2]]).collect()
}

fn u32_bytes(values: &[u32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

impl GpuComposer {
    /// Open a device (the config's adapter choice) and upload the rig's pixels.
    pub fn open(config: &HeadlessConfig, screen: &ScreenPixels, setup: &ComposeSetup) -> Result<GpuComposer, ProjectorError> {
        if screen.regions.count() != setup.regions.len() {
            return Err(ProjectorError::Gpu(format!("compose: {} region colours for {} regions", setup.regions.len(), screen.regions.count())));
        }
        let gpu = GpuContext::open(config)?;
        let (width, height) = (screen.width, screen.height);
        let drives_bytes = u64::from(width) * u64::from(height) * 4 * setup.range.count() as u64;
        let limit = u64::from(gpu.device.limits().max_storage_buffer_binding_size);
        if drives_bytes > limit {
            return Err(ProjectorError::Gpu(format!(
                "compose: a pose's drives ({width} × {height} pixels × {} levels) take {drives_bytes} bytes, over this device's storage limit of {limit}",
                setup.range.count()
            )));
        }
        let device = gpu.device.clone();
        let built = gpu.checked(|| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("compose.wgsl"), source: wgpu::ShaderSource::Wgsl(SHADER.into()) });
            let storage = |binding: u32| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: true }, has_dynamic_offset: false, min_binding_size: None },
                count: None,
            };
            let writable = |binding: u32| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: false }, has_dynamic_offset: false, min_binding_size: None },
                count: None,
            };
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("compose"),
                entries: &[
                    wgpu::BindGroupLayoutEntry {
                        binding: 0,
                        visibility: wgpu::ShaderStages::COMPUTE,
                        ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
                        count: None,
                    },
                    storage(1),
                    storage(2),
                    storage(3),
                    storage(4),
                    writable(5),
                    writable(6),
                    storage(7),
                ],
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("compose"), bind_group_layouts: &[Some(&layout)], immediate_size: 0 });
            let pipeline = |entry: &str| {
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(entry),
                    layout: Some(&pipeline_layout),
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                })
            };
            let (pose_pipeline, frame_pipeline) = (pipeline("cs_pose"), pipeline("cs_frame"));
            let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false });
            let params = buffer("compose params", PARAMS_BYTES, wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST);
            let pixel_words = pack_pixels(screen);
            let pixels = buffer("compose pixels", (pixel_words.len() * 16) as u64, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST);
            let mask = buffer("compose mask", (u64::from(width * height).div_ceil(32) * 4).max(4), wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST);
            let frame_bytes = u64::from(width * height) * 4;
            let output = buffer("composed frame", frame_bytes, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST);
            let readback = buffer("composed frame read-back", frame_bytes, wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST);
            let level_drives = buffer("composed drives per level", drives_bytes, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC);
            let flat: Vec<f32> = pixel_words.iter().flatten().copied().collect();
            gpu.queue.write_buffer(&pixels, 0, &f32_bytes(&flat));
            (pose_pipeline, frame_pipeline, layout, params, pixels, mask, output, readback, level_drives)
        })?;
        let (pose_pipeline, frame_pipeline, layout, params, pixels, mask, output, readback, level_drives) = built;
        Ok(GpuComposer {
            gpu,
            pose_pipeline,
            frame_pipeline,
            layout,
            params,
            pixels,
            mask,
            use_mask: false,
            probe: None,
            tables: None,
            bind_group: None,
            output,
            readback,
            level_drives,
            drives_pose: None,
            setup: setup.clone(),
            width,
            height,
            timeout_secs: config.gpu_timeout_secs,
        })
    }

    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.gpu.adapter_info
    }

    pub fn set_probe(&mut self, mips: &ProbeMips) -> Result<(), ProjectorError> {
        if mips.levels.is_empty() || mips.levels.iter().any(|l| l.width == 0 || l.height == 0 || l.rgba.len() != (l.width * l.height) as usize) {
            return Err(ProjectorError::Gpu("compose: the probe's mip chain is empty or a level is not width × height".into()));
        }
        let texels: Vec<f32> = mips.levels.iter().flat_map(|l| l.rgba.iter().flatten().copied()).collect();
        let bytes = (texels.len() * 4) as u64;
        let limit = u64::from(self.gpu.device.limits().max_storage_buffer_binding_size);
        if bytes > limit {
            return Err(ProjectorError::Gpu(format!("compose: the probe's mip chain is {bytes} bytes, over this device's storage limit of {limit}; use a smaller lat-long width")));
        }
        let (words, at) = pack_tables(&self.setup, mips, &[]);
        let device = self.gpu.device.clone();
        let queue = self.gpu.queue.clone();
        let (probe, tables) = self.gpu.checked(|| {
            let probe = device.create_buffer(&wgpu::BufferDescriptor { label: Some("compose probe"), size: bytes, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
            queue.write_buffer(&probe, 0, &f32_bytes(&texels));
            let tables = device.create_buffer(&wgpu::BufferDescriptor { label: Some("compose tables"), size: (words.len() * 4) as u64, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
            queue.write_buffer(&tables, 0, &u32_bytes(&words));
            (probe, tables)
        })?;
        self.probe = Some((probe, mips.clone()));
        self.tables = Some((tables, at));
        self.drives_pose = None;
        self.rebind()
    }

    /// The window mask (1 = lit), or `None` for every pixel lit.
    pub fn set_mask(&mut self, mask: Option<&[u8]>) -> Result<(), ProjectorError> {
        let n = (self.width * self.height) as usize;
        match mask {
            None => self.use_mask = false,
            Some(m) if m.len() != n => return Err(ProjectorError::Gpu(format!("compose: window mask has {} values for {n} pixels", m.len()))),
            Some(m) => {
                let mut bits = vec![0u32; n.div_ceil(32)];
                for (i, lit) in m.iter().enumerate() {
                    if *lit != 0 {
                        bits[i / 32] |= 1 << (i % 32);
                    }
                }
                self.gpu.queue.write_buffer(&self.mask, 0, &u32_bytes(&bits));
                self.use_mask = true;
            }
        }
        self.drives_pose = None;
        Ok(())
    }

    fn rebind(&mut self) -> Result<(), ProjectorError> {
        let (Some((probe, _)), Some((tables, _))) = (&self.probe, &self.tables) else { return Ok(()) };
        let device = self.gpu.device.clone();
        let group = self.gpu.checked(|| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("compose"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: self.params.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: self.pixels.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 2, resource: probe.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 3, resource: tables.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 4, resource: self.mask.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 5, resource: self.output.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 6, resource: self.level_drives.as_entire_binding() },
                    // The tables again, as vec4<u32> for the showable values' index.
                    wgpu::BindGroupEntry { binding: 7, resource: tables.as_entire_binding() },
                ],
            })
        })?;
        self.bind_group = Some(group);
        Ok(())
    }

    /// Compose one frame on the device (read it with [`Self::compose_rgb`]): region `l`
    /// shows `frame_levels[l]` (a level of the setup's range, or nothing). The pose pass
    /// runs first when `pose` is not the pose of the last frame.
    pub fn compose(&mut self, pose: &FramePose, frame_levels: &[Option<i32>]) -> Result<(), ProjectorError> {
        let (Some((_, mips)), Some((tables, at)), Some(group)) = (&self.probe, &self.tables, &self.bind_group) else {
            return Err(ProjectorError::Gpu("compose: no probe set".into()));
        };
        if frame_levels.len() != self.setup.regions.len() {
            return Err(ProjectorError::Gpu(format!("compose: {} frame levels for {} regions", frame_levels.len(), self.setup.regions.len())));
        }
        if let Some(level) = frame_levels.iter().flatten().find(|l| self.setup.range.index_of(**l).is_none()) {
            return Err(ProjectorError::Gpu(format!("compose: level {level} is outside the levels {} ..= {}", self.setup.range.min, self.setup.range.max)));
        }
        let region_words = pack_region_words(&self.setup, frame_levels);
        let m = pose.probe_from_world;
        let o = pose.object_point_world_m;
        let pose_key = [m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2], o[0], o[1], o[2]];
        let new_pose = self.drives_pose != Some(pose_key);
        if new_pose {
            // Until this pose pass has run, the drives belong to no pose.
            self.drives_pose = None;
        }
        let mut params = f32_bytes(&[m[0][0], m[0][1], m[0][2], 0.0, m[1][0], m[1][1], m[1][2], 0.0, m[2][0], m[2][1], m[2][2], 0.0, o[0], o[1], o[2], 0.0]);
        params.extend(u32_bytes(&[
            self.width,
            self.height,
            self.setup.range.min as u32,
            self.setup.range.count() as u32,
            mips.levels.len() as u32,
            self.setup.regions.len() as u32,
            u32::from(self.use_mask),
            at.showable,
            at.pow10,
            at.region,
            at.mip,
            at.row_sr,
            at.showable_index,
            0,
            0,
            0,
        ]));
        debug_assert_eq!(params.len() as u64, PARAMS_BYTES);
        let queue = &self.gpu.queue;
        let device = &self.gpu.device;
        let frame_groups = (self.width * self.height).div_ceil(FRAME_WORKGROUP);
        // Some(level index, or None for dark) when every region shows the same.
        let uniform = frame_levels.split_first().and_then(|(first, rest)| rest.iter().all(|l| l == first).then(|| first.and_then(|l| self.setup.range.index_of(l))));
        self.gpu.checked(|| {
            queue.write_buffer(&self.params, 0, &params);
            queue.write_buffer(tables, u64::from(at.region) * 4, &u32_bytes(&region_words));
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("compose") });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("compose"), timestamp_writes: None });
                pass.set_bind_group(0, group, &[]);
                if new_pose {
                    pass.set_pipeline(&self.pose_pipeline);
                    pass.dispatch_workgroups(self.width.div_ceil(WORKGROUP), self.height.div_ceil(WORKGROUP), 1);
                }
                if uniform.is_none() {
                    pass.set_pipeline(&self.frame_pipeline);
                    pass.dispatch_workgroups(frame_groups.min(FRAME_GROUPS_PER_ROW), frame_groups.div_ceil(FRAME_GROUPS_PER_ROW), 1);
                }
            }
            // Every region at one level: the frame is that level's drives as they are
            // (masked and unlit pixels hold zeros there); every region dark: zeros.
            let frame_bytes = u64::from(self.width * self.height) * 4;
            match uniform {
                Some(Some(index)) => encoder.copy_buffer_to_buffer(&self.level_drives, index as u64 * frame_bytes, &self.output, 0, frame_bytes),
                Some(None) => encoder.clear_buffer(&self.output, 0, None),
                None => {}
            }
            queue.submit([encoder.finish()]);
        })?;
        self.drives_pose = Some(pose_key);
        Ok(())
    }

    /// Compose and read back: RGB8, row 0 at the top.
    pub fn compose_rgb(&mut self, pose: &FramePose, frame_levels: &[Option<i32>]) -> Result<Vec<u8>, ProjectorError> {
        self.compose(pose, frame_levels)?;
        let device = &self.gpu.device;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("compose read-back") });
        encoder.copy_buffer_to_buffer(&self.output, 0, &self.readback, 0, self.readback.size());
        self.gpu.queue.submit([encoder.finish()]);
        self.gpu.map_for_read(&self.readback, self.timeout_secs, "the composed frame")?;
        let slice = self.readback.slice(..);
        let rgb = {
            let mapped = slice.get_mapped_range().map_err(|e| ProjectorError::Link(format!("composed frame range: {e}")))?;
            unpack_rgb(&mapped)
        };
        self.readback.unmap();
        Ok(rgb)
    }

    /// Wait for submitted frames (for timing).
    pub fn wait(&self) -> Result<(), ProjectorError> {
        self.gpu.wait_idle(self.timeout_secs)
    }
}
