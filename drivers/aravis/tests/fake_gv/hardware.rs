//! A real camera, where `VILCAP_HW_ARAVIS_CAMERA` names one (device id, physical id or
//! IP address, as `arv-tool-0.8` lists it). Unset, the test says it did not run and
//! why, and passes: CI has no camera.

use std::sync::Arc;
use vilcap_api::compliance::CameraSuite;
use vilcap_api::{Clock, WallClock};
use vilcap_aravis::{AravisCamera, AravisConfig};

const VAR: &str = "VILCAP_HW_ARAVIS_CAMERA";

#[test]
fn a_real_camera_passes_the_camera_compliance_suite() {
    let Ok(device) = std::env::var(VAR) else {
        println!("hardware test did not run: {VAR} is not set (set it to a camera's device id or address)");
        return;
    };
    let id = vilcap_aravis::identify(&device).unwrap_or_else(|e| panic!("{VAR}={device}: {e}"));
    println!("hardware camera: {id:?}");
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let camera = AravisCamera::new(AravisConfig::new("hardware", Some(device)), clock.clone());
    CameraSuite { clock }.run(Box::new(camera)).unwrap();
}
