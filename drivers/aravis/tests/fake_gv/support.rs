//! What the fake-camera tests share: an active camera on a fake, and the picture the
//! fake sends, so a test can tell a whole frame from a damaged one by its pixels.

use crate::fake::FakeCamera;
use std::net::Ipv4Addr;
use std::sync::Arc;
use vilcap_api::{Active, Clock, Unconfigured, WallClock};
use vilcap_aravis::{AravisCamera, AravisConfig};

pub fn loopback(x: u8) -> Ipv4Addr {
    Ipv4Addr::new(127, 0, 0, x)
}

pub fn config(fake: &FakeCamera) -> AravisConfig {
    AravisConfig::new("fake", Some(fake.device()))
}

/// Configured and activated through the typed lifecycle, as the engine does it.
pub fn active(config: AravisConfig) -> Active<AravisCamera> {
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let inactive = Unconfigured::new(AravisCamera::new(config, clock))
        .configure()
        .unwrap_or_else(|f| panic!("configure: {}", f.error));
    inactive.activate().unwrap_or_else(|f| panic!("activate: {}", f.error))
}

/// The fake camera's Mono8 picture (arvfakecamera.c, `arv_fake_camera_diagonal_ramp`):
/// `(x + y + frame id) % 255` in the frame's own coordinates, scaled by
/// `1 + gain + log10(exposure / 10 ms)`, truncated and clamped. Its frame id is the
/// 16-bit one; 65535 = 255 · 257, so the unwrapped sequence number gives the same
/// residue.
pub fn fake_mono8(sequence: u64, x: u32, y: u32, exposure_us: u32, gain_raw: u32) -> u16 {
    let scale = 1.0 + gain_raw as f64 + (exposure_us as f64 / 10000.0).log10();
    let v = ((x as u64 + y as u64 + sequence) % 255) as f64 * scale;
    v.clamp(0.0, 255.0) as u16
}

/// Whether every pixel of a Mono8 frame is the fake's picture for that frame.
pub fn is_fake_picture(frame: &vilcap_api::Frame, exposure_us: u32, gain_raw: u32) -> bool {
    let m = &frame.meta;
    frame.samples.len() == (m.width * m.height) as usize
        && frame.samples.iter().enumerate().all(|(i, &s)| {
            let (x, y) = (i as u32 % m.width, i as u32 / m.width);
            s == fake_mono8(m.sequence_number, x, y, exposure_us, gain_raw)
        })
}
