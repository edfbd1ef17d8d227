//! Shared set-up: a simulated unit and a driver on its pseudo-terminal.
#![allow(dead_code)]

use std::sync::Arc;
use vilcap_api::{Clock, WallClock};
use vilcap_ptu_flir::{spawn, FlirConfig, FlirPtu, SimConfig, SimHandle};

/// A unit that is ready at once (no homing), for tests about something else.
pub fn quick_unit() -> SimConfig {
    SimConfig { homing_secs: 0.0, ..SimConfig::default() }
}

/// Real-time bounds with a wide margin over a pty round trip (well under 1 ms).
pub fn quick_driver() -> FlirConfig {
    FlirConfig { reply_timeout_secs: 0.5, resync_timeout_secs: 5.0, startup_timeout_secs: 5.0, ..FlirConfig::default() }
}

pub fn wall() -> Arc<dyn Clock> {
    Arc::new(WallClock::new())
}

pub fn sim(config: SimConfig, clock: Arc<dyn Clock>) -> SimHandle {
    spawn(config, clock).expect("a pseudo-terminal for the simulator")
}

pub fn driver_at(sim: &SimHandle, clock: Arc<dyn Clock>, config: FlirConfig, baud: u32) -> FlirPtu {
    let port = vilcap_serial::open_serial("ptu", sim.slave_path(), baud).expect("the simulator's slave end opens");
    FlirPtu::new("ptu", Box::new(port), clock, config)
}

pub fn driver(sim: &SimHandle, clock: Arc<dyn Clock>, config: FlirConfig) -> FlirPtu {
    driver_at(sim, clock, config, 9600)
}

/// Whether a command token was a set of `name` (`PP1200`, not the query `PP`).
pub fn is_set(token: &str, name: &str) -> bool {
    token.len() > name.len() && token.starts_with(name)
}
