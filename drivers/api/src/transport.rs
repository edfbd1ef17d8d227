//! Byte transports under the protocol drivers (a serial port, a pseudo-terminal), and
//! the wire log every run folder gets of device traffic. Timeouts here are real-time
//! safety bounds, never part of the schedule.

use crate::error::DeviceResult;
use std::io::Write;
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

pub trait Transport: Send {
    /// The port's name, for errors and the wire log.
    fn name(&self) -> &str;
    fn write_all(&mut self, bytes: &[u8]) -> DeviceResult<()>;
    /// Read what is available into `buf`, waiting at most `timeout` for the first byte;
    /// `Ok(0)` when nothing came.
    fn read_available(&mut self, buf: &mut [u8], timeout: Duration) -> DeviceResult<usize>;
    /// Drop whatever has arrived and not been read (resynchronisation).
    fn discard_input(&mut self) -> DeviceResult<()>;
}

impl<T: Transport + ?Sized> Transport for Box<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn write_all(&mut self, bytes: &[u8]) -> DeviceResult<()> {
        (**self).write_all(bytes)
    }
    fn read_available(&mut self, buf: &mut [u8], timeout: Duration) -> DeviceResult<usize> {
        (**self).read_available(buf, timeout)
    }
    fn discard_input(&mut self) -> DeviceResult<()> {
        (**self).discard_input()
    }
}

/// Where device traffic is logged: one line per transfer, wall time, port, direction,
/// hex and printable text. Cloning shares the file. A log that cannot be written is
/// reported once and then dropped: the capture does not stop for it.
#[derive(Clone, Default)]
pub struct WireLog {
    sink: Arc<Mutex<Option<Box<dyn Write + Send>>>>,
}

impl WireLog {
    pub fn to_writer(w: Box<dyn Write + Send>) -> Self {
        WireLog { sink: Arc::new(Mutex::new(Some(w))) }
    }
    pub fn disabled() -> Self {
        WireLog::default()
    }
    pub fn record(&self, port: &str, outgoing: bool, bytes: &[u8]) {
        let Ok(mut guard) = self.sink.lock() else { return };
        let Some(w) = guard.as_mut() else { return };
        let t = SystemTime::now().duration_since(UNIX_EPOCH).unwrap_or_default().as_secs_f64();
        let hex: Vec<String> = bytes.iter().map(|b| format!("{b:02X}")).collect();
        let text: String = bytes.iter().map(|&b| if (0x20..0x7f).contains(&b) { b as char } else { '.' }).collect();
        let line = format!("{t:.6} {port} {} {} |{text}|\n", if outgoing { ">" } else { "<" }, hex.join(" "));
        if w.write_all(line.as_bytes()).is_err() {
            eprintln!("vilcap: the wire log of {port} cannot be written; it stops here");
            *guard = None;
        }
    }
}

/// A transport whose traffic goes to a wire log.
pub struct Logged<T> {
    pub inner: T,
    pub log: WireLog,
}

impl<T: Transport> Transport for Logged<T> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn write_all(&mut self, bytes: &[u8]) -> DeviceResult<()> {
        self.log.record(self.inner.name(), true, bytes);
        self.inner.write_all(bytes)
    }
    fn read_available(&mut self, buf: &mut [u8], timeout: Duration) -> DeviceResult<usize> {
        let n = self.inner.read_available(buf, timeout)?;
        if n > 0 {
            self.log.record(self.inner.name(), false, &buf[..n]);
        }
        Ok(n)
    }
    fn discard_input(&mut self) -> DeviceResult<()> {
        self.inner.discard_input()
    }
}
