//! Serial transports for the protocol drivers: real ports opened by stable name with
//! the reason named when they cannot be (missing, permission), and raw
//! pseudo-terminal pairs on which the protocol simulators serve.

mod port;
mod pty;

pub use port::{open_serial, SerialTransport};
pub use pty::{Pty, PtyTransport};
