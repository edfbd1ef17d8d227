//! The camera compliance suite, unchanged, over the fake GigE Vision camera.

use crate::fake::FakeCamera;
use crate::support::{config, loopback};
use std::sync::Arc;
use std::time::Instant;
use vilcap_api::compliance::CameraSuite;
use vilcap_api::{Clock, WallClock};
use vilcap_aravis::AravisCamera;

#[test]
fn the_fake_gige_camera_passes_the_camera_compliance_suite() {
    let started = Instant::now();
    let fake = FakeCamera::start(loopback(7), None);
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let camera = AravisCamera::new(config(&fake), clock.clone());
    CameraSuite { clock }.run(Box::new(camera)).unwrap();
    eprintln!("compliance over the fake camera: {:?}", started.elapsed());
}
