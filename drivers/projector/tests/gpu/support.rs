//! Shared set-up: serialising, Mesa's runtime directory, projectors in each state, and
//! the test pattern.

use std::sync::{Arc, Mutex, MutexGuard, OnceLock};
use vilcap_api::{Clock, FrameContent, Lifecycle, ProjectorFrame, VirtualClock};
use vilcap_projector::{AdapterChoice, HeadlessConfig, HeadlessProjector};

/// An odd width, so read-back rows carry COPY_BYTES_PER_ROW_ALIGNMENT padding, and
/// wide enough for a gradient through all 256 levels.
pub const W: u32 = 259;
pub const H: u32 = 67;

static SERIAL: Mutex<()> = Mutex::new(());
static XDG: OnceLock<()> = OnceLock::new();

/// Hold this for the whole test: GPU tests run one at a time.
pub fn serial() -> MutexGuard<'static, ()> {
    // A failed test poisons the lock; the next test still runs on a fresh projector.
    let guard = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    XDG.get_or_init(|| {
        // Mesa warns without a private runtime directory; give it one if none is set.
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            use std::os::unix::fs::DirBuilderExt;
            let dir = std::env::temp_dir().join(format!("vilcap-projector-xdg-{}", std::process::id()));
            if std::fs::DirBuilder::new().mode(0o700).create(&dir).is_ok() || dir.is_dir() {
                std::env::set_var("XDG_RUNTIME_DIR", &dir);
            }
        }
    });
    guard
}

pub fn config() -> HeadlessConfig {
    // The software adapter: the same bytes on every machine, and what CI has.
    HeadlessConfig::new("test-projector", W, H).with_adapter(AdapterChoice::Software)
}

pub fn unconfigured() -> (HeadlessProjector, VirtualClock) {
    let clock = VirtualClock::new();
    let shared: Arc<dyn Clock> = Arc::new(clock.clone());
    (HeadlessProjector::new(config(), shared), clock)
}

/// Configured and active, through the lifecycle hooks. Fails loudly without an adapter.
pub fn active() -> (HeadlessProjector, VirtualClock) {
    let (mut p, clock) = unconfigured();
    if let Err(e) = p.on_configure() {
        panic!(
            "no usable GPU adapter, so the projector tests cannot run: {e}\n\
             Install Mesa's software Vulkan (apt-get install mesa-vulkan-drivers libvulkan1); CI does."
        );
    }
    p.on_activate().expect("activate after a successful configure");
    (p, clock)
}

/// The test pattern as RGB8 levels: a black border, a gradient through every level in
/// each primary, a checkerboard of two unequal colours (a swapped channel shows), and a
/// different hot pixel in each corner (a flip or mirror shows).
pub fn pattern() -> Vec<u8> {
    let mut rgb = Vec::with_capacity((W * H * 3) as usize);
    for y in 0..H {
        for x in 0..W {
            let ramp = (x.saturating_sub(1)).min(255) as u8;
            let px: [u8; 3] = if x == 0 || y == 0 || x == W - 1 || y == H - 1 {
                [0, 0, 0]
            } else if y < 17 {
                [ramp, 0, 0]
            } else if y < 33 {
                [0, ramp, 0]
            } else if y < 49 {
                [0, 0, ramp]
            } else if ((x / 3) + (y / 3)) % 2 == 0 {
                [255, 128, 1]
            } else {
                [3, 254, 77]
            };
            rgb.extend_from_slice(&px);
        }
    }
    let corners = [(0, 0, [255, 0, 0]), (W - 1, 0, [0, 255, 0]), (0, H - 1, [0, 0, 255]), (W - 1, H - 1, [255, 255, 255])];
    for (x, y, px) in corners {
        let i = ((y * W + x) * 3) as usize;
        rgb[i..i + 3].copy_from_slice(&px);
    }
    rgb
}

/// Levels k as drive values exactly k/255.
pub fn frame_of(levels: &[u8], frame_code: u64) -> ProjectorFrame {
    let values: Vec<f32> = levels.iter().map(|&k| k as f32 / 255.0).collect();
    ProjectorFrame { frame_code, width: W, height: H, content: FrameContent::Pixels(values.into()) }
}

/// Byte-for-byte comparison that says where it first went wrong.
pub fn assert_same_image(got: &[u8], want: &[u8]) {
    assert_eq!(got.len(), want.len(), "read-back length");
    let wrong: Vec<usize> = (0..want.len() / 3).filter(|&i| got[3 * i..3 * i + 3] != want[3 * i..3 * i + 3]).collect();
    if let Some(&i) = wrong.first() {
        let (x, y) = (i as u32 % W, i as u32 / W);
        panic!(
            "{} of {} pixels differ; first at ({x}, {y}): got {:?}, want {:?}",
            wrong.len(),
            want.len() / 3,
            &got[3 * i..3 * i + 3],
            &want[3 * i..3 * i + 3]
        );
    }
}
