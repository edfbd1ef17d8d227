//! The projector compliance suite every projector implementation passes.

use crate::support::*;
use std::sync::Arc;
use vilcap_api::compliance::ProjectorSuite;
use vilcap_api::{Clock, WallClock};
use vilcap_projector::{AdapterChoice, HeadlessProjector};

#[test]
fn the_headless_projector_passes_the_projector_compliance_suite() {
    let _serial = serial();
    let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
    let p = HeadlessProjector::new(config().with_adapter(AdapterChoice::Software), clock.clone());
    ProjectorSuite { clock }.run(Box::new(p)).unwrap();
}
