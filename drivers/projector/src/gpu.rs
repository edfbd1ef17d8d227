//! Opening a wgpu device, and running GPU work under error scopes so that wgpu's
//! checks come back as values instead of its default handler's panic.

use crate::config::{AdapterChoice, HeadlessConfig};
use crate::error::ProjectorError;
use std::sync::{Arc, Mutex};
use std::time::Duration;

pub struct GpuContext {
    // The instance must outlive the adapter and device it made.
    _instance: wgpu::Instance,
    pub adapter_info: wgpu::AdapterInfo,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// Errors that escaped every scope (e.g. from a caller using the shared device on
    /// another thread). Kept, and reported by the next projector call: never silent.
    uncaptured: Arc<Mutex<Option<String>>>,
}

impl GpuContext {
    pub fn open(config: &HeadlessConfig) -> Result<GpuContext, ProjectorError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = config.effective_backends();
        let instance = wgpu::Instance::new(desc);
        let adapter = pick_adapter(&instance, config.adapter, config.effective_backends(), None)?;
        GpuContext::on_adapter(instance, adapter)
    }

    /// Open a device on `instance` whose adapter can present to `surface`.
    pub fn open_for_surface(
        instance: wgpu::Instance,
        choice: AdapterChoice,
        backends: wgpu::Backends,
        surface: &wgpu::Surface<'_>,
    ) -> Result<GpuContext, ProjectorError> {
        let adapter = pick_adapter(&instance, choice, backends, Some(surface))?;
        GpuContext::on_adapter(instance, adapter)
    }

    fn on_adapter(instance: wgpu::Instance, adapter: wgpu::Adapter) -> Result<GpuContext, ProjectorError> {
        let adapter_info = adapter.get_info();
        let device_desc = wgpu::DeviceDescriptor {
            label: Some("vilcap-projector"),
            required_features: wgpu::Features::empty(),
            // Conservative limits, but with the adapter's texture size so a 4K output fits.
            // The compose shader binds five storage buffers (WebGPU's default limit is
            // 8; the downlevel one 4): asked for up to what the adapter has.
            required_limits: wgpu::Limits {
                max_storage_buffers_per_shader_stage: adapter.limits().max_storage_buffers_per_shader_stage.min(8),
                ..wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits())
            },
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&device_desc))
            .map_err(|e| ProjectorError::RequestDevice { adapter: adapter_info.name.clone(), message: e.to_string() })?;
        let uncaptured = Arc::new(Mutex::new(None));
        let sink = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut slot = sink.lock().unwrap_or_else(|p| p.into_inner());
            slot.get_or_insert_with(|| e.to_string());
        }));
        Ok(GpuContext { _instance: instance, adapter_info, adapter, device, queue, uncaptured })
    }

    pub fn max_texture_side(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }

    /// Run `work` (which records and submits commands) with validation and
    /// out-of-memory errors captured, and report the first one.
    pub fn checked<T>(&self, work: impl FnOnce() -> T) -> Result<T, ProjectorError> {
        if let Some(e) = self.uncaptured.lock().unwrap_or_else(|p| p.into_inner()).take() {
            return Err(ProjectorError::Gpu(format!("earlier, outside a projector call: {e}")));
        }
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        // wgpu-core panics instead of reporting for some invalid input, e.g. a texture
        // made by another instance ("Cannot get non-existent resource"). That must not
        // take a capture down: it becomes this call's typed error. Our own state is not
        // half-updated by it (nothing of ours changes inside `work`).
        let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
        // Scopes pop innermost first.
        let validation = pollster::block_on(validation.pop());
        let oom = pollster::block_on(oom.pop());
        match (out, validation.or(oom)) {
            (_, Some(e)) => Err(ProjectorError::Gpu(e.to_string())),
            (Err(panic), None) => Err(ProjectorError::Gpu(format!("wgpu refused the commands: {}", panic_message(&*panic)))),
            (Ok(out), None) => Ok(out),
        }
    }

    /// Block until everything submitted so far has finished, within the safety bound.
    /// Map `buffer` (MAP_READ) for reading, once the GPU is idle; `what` names it in
    /// errors. The caller reads `buffer.slice(..).get_mapped_range()`, then unmaps.
    pub fn map_for_read(&self, buffer: &wgpu::Buffer, timeout_secs: f64, what: &str) -> Result<(), ProjectorError> {
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.slice(..).map_async(wgpu::MapMode::Read, move |result| {
            // The receiver lives until it is read below; a failed send cannot happen.
            let _ = tx.send(result);
        });
        self.wait_idle(timeout_secs)?;
        match rx.try_recv() {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(ProjectorError::Link(format!("mapping {what}: {e}"))),
            Err(_) => Err(ProjectorError::Link(format!("{what} was not mapped after the GPU went idle"))),
        }
    }

    pub fn wait_idle(&self, timeout_secs: f64) -> Result<(), ProjectorError> {
        let timeout = Duration::from_secs_f64(timeout_secs.max(0.0));
        match self.device.poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(timeout) }) {
            Ok(_) => Ok(()),
            Err(wgpu::PollError::Timeout) => Err(ProjectorError::Timeout { after_secs: timeout_secs }),
            Err(e) => Err(ProjectorError::Link(e.to_string())),
        }
    }
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".into()
    }
}

fn pick_adapter(
    instance: &wgpu::Instance,
    choice: AdapterChoice,
    backends: wgpu::Backends,
    surface: Option<&wgpu::Surface<'_>>,
) -> Result<wgpu::Adapter, ProjectorError> {
    let adapters = pollster::block_on(instance.enumerate_adapters(backends));
    let presents = |a: &wgpu::Adapter| surface.is_none_or(|s| a.is_surface_supported(s));
    let to_surface = if surface.is_some() { " that presents to the window" } else { "" };
    let seen = adapters
        .iter()
        .map(|a| {
            let i = a.get_info();
            format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
        })
        .collect::<Vec<_>>()
        .join(", ");
    match choice {
        AdapterChoice::Software => adapters
            .into_iter()
            .find(|a| a.get_info().device_type == wgpu::DeviceType::Cpu && presents(a))
            .ok_or(ProjectorError::NoAdapter { wanted: format!("a CPU adapter{to_surface} on {backends:?}"), seen }),
        AdapterChoice::Default => pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: surface,
            ..Default::default()
        }))
        .map_err(|e| ProjectorError::NoAdapter { wanted: format!("any adapter{to_surface} on {backends:?}: {e}"), seen }),
    }
}
