use std::path::PathBuf;

#[derive(Debug, Clone, thiserror::Error)]
pub enum ViewerError {
    #[error("no GPU adapter: wanted {wanted}; seen: [{seen}] (Mesa's software Vulkan: apt-get install mesa-vulkan-drivers libvulkan1)")]
    NoAdapter { wanted: String, seen: String },
    #[error("cannot open a device on {adapter}: {message}")]
    RequestDevice { adapter: String, message: String },
    #[error("GPU: {0}")]
    Gpu(String),
    #[error("the GPU did not finish within {after_secs} s")]
    Timeout { after_secs: f64 },
    #[error("window ({operation}): {message}")]
    Window { operation: String, message: String },
    #[error("the X display: {0}")]
    Display(String),
    #[error("{quantity} {requested}: must be within 1–{max}")]
    Size { quantity: String, requested: u32, max: u32 },
    #[error("the SLF in {}: {message}", path.display())]
    Slf { path: PathBuf, message: String },
    #[error("the view: {0}")]
    View(String),
}
