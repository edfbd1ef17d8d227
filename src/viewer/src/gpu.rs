//! Opening a wgpu device, and running GPU work under error scopes so wgpu's checks
//! come back as values rather than its default handler's panic.

use crate::error::ViewerError;
use std::time::Duration;

/// `WGPU_BACKEND` where set (`vulkan`, `gl`, …), else the primary backends (Vulkan
/// here: lavapipe without a GPU). The window and the offscreen pipeline use the same,
/// so both draw on the same adapter.
pub fn backends() -> wgpu::Backends {
    wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY)
}

pub struct Gpu {
    // The instance must outlive the adapter and device it made.
    pub instance: wgpu::Instance,
    pub adapter_info: wgpu::AdapterInfo,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

impl Gpu {
    /// An offscreen device: the default adapter (`WGPU_BACKEND` picks a backend).
    pub fn offscreen() -> Result<Gpu, ViewerError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends();
        let instance = wgpu::Instance::new(desc);
        Gpu::on(instance, None)
    }

    /// A device on `instance` whose adapter presents to `surface`.
    pub fn on(instance: wgpu::Instance, surface: Option<&wgpu::Surface<'_>>) -> Result<Gpu, ViewerError> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions { compatible_surface: surface, ..Default::default() })).map_err(|e| {
            let seen = pollster::block_on(instance.enumerate_adapters(backends()))
                .iter()
                .map(|a| {
                    let i = a.get_info();
                    format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
                })
                .collect::<Vec<_>>()
                .join(", ");
            let what = if surface.is_some() { "an adapter that presents to the window" } else { "any adapter" };
            ViewerError::NoAdapter { wanted: format!("{what}: {e}"), seen }
        })?;
        let adapter_info = adapter.get_info();
        let desc = wgpu::DeviceDescriptor {
            label: Some("vilcap-viewer"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|e| ViewerError::RequestDevice { adapter: adapter_info.name.clone(), message: e.to_string() })?;
        device.on_uncaptured_error(std::sync::Arc::new(|e: wgpu::Error| eprintln!("vilcap view: GPU error outside a frame: {e}")));
        Ok(Gpu { instance, adapter_info, adapter, device, queue })
    }

    pub fn max_texture_side(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }

    /// Run `work` with validation and out-of-memory errors captured; the first is
    /// returned.
    pub fn checked<T>(&self, work: impl FnOnce() -> T) -> Result<T, ViewerError> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = work();
        let validation = pollster::block_on(validation.pop());
        let oom = pollster::block_on(oom.pop());
        match validation.or(oom) {
            Some(e) => Err(ViewerError::Gpu(e.to_string())),
            None => Ok(out),
        }
    }

    /// Block until the submitted work has finished, at most `timeout_secs`.
    pub fn wait_idle(&self, timeout_secs: f64) -> Result<(), ViewerError> {
        match self.device.poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(Duration::from_secs_f64(timeout_secs)) }) {
            Ok(_) => Ok(()),
            Err(wgpu::PollError::Timeout) => Err(ViewerError::Timeout { after_secs: timeout_secs }),
            Err(e) => Err(ViewerError::Gpu(e.to_string())),
        }
    }

    pub fn check_size(&self, (w, h): (u32, u32)) -> Result<(), ViewerError> {
        let max = self.max_texture_side();
        for (quantity, v) in [("width", w), ("height", h)] {
            if v == 0 || v > max {
                return Err(ViewerError::Size { quantity: quantity.into(), requested: v, max });
            }
        }
        Ok(())
    }
}
