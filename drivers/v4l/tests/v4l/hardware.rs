//! A real V4L2 device, where `VILCAP_V4L2_DEVICE` names one (`/dev/videoN`). Unset,
//! the test says it did not run and why, and passes: this machine and CI have no
//! `/dev/video*` and cannot create one.

use std::sync::Arc;
use vilcap_api::compliance::CameraSuite;
use vilcap_api::{Clock, WallClock};
use vilcap_v4l::{V4lCamera, V4lConfig};

const VAR: &str = "VILCAP_V4L2_DEVICE";

#[test]
fn a_real_v4l2_device_streams_frames() {
    let Ok(device) = std::env::var(VAR) else {
        eprintln!(
            "a_real_v4l2_device_streams_frames did NOT run: {VAR} is not set. This machine has no /dev/video* \
             device (and no v4l2loopback/vivid module to make one); set {VAR}=/dev/videoN to run it against a camera."
        );
        return;
    };
    let (_, info) = vilcap_v4l::identify(device.as_ref(), "hardware").unwrap_or_else(|e| panic!("{VAR}={device}: {e}"));
    eprintln!("hardware camera {device}: {info:?}");
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let camera = V4lCamera::new(V4lConfig::new("hardware", device), clock.clone());
    CameraSuite { clock }.run(Box::new(camera)).unwrap();
}
