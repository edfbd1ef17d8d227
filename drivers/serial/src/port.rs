//! A real serial port as a [`Transport`].

use std::ffi::CStr;
use std::io::{Read, Write};
use std::os::unix::fs::MetadataExt;
use std::path::Path;
use std::time::Duration;
use vilcap_api::{DeviceError, DeviceResult, Transport};

pub struct SerialTransport {
    port: Box<dyn serialport::SerialPort>,
    name: String,
    device: String,
}

fn transport(device: &str, message: String) -> DeviceError {
    DeviceError::Transport { device: device.to_string(), message }
}

/// The group that owns a device file, by name (the group a user must join).
fn owning_group(path: &Path) -> Option<String> {
    let gid = std::fs::metadata(path).ok()?.gid();
    // SAFETY: getgrgid returns a pointer into static storage or null; we copy the name
    // out at once and hold no reference.
    unsafe {
        let gr = libc::getgrgid(gid);
        if gr.is_null() {
            return None;
        }
        Some(CStr::from_ptr((*gr).gr_name).to_string_lossy().into_owned())
    }
}

/// Open `port` at `baud` for `device`, raw 8N1. Names under `/dev/serial/by-id/` are
/// stable across replugging; `/dev/ttyUSB0` is not, and is only accepted as given.
pub fn open_serial(device: &str, port: &str, baud: u32) -> DeviceResult<SerialTransport> {
    let path = Path::new(port);
    if !path.exists() {
        return Err(transport(
            device,
            format!("serial port {port} does not exist (is the unit plugged in and powered? see ls /dev/serial/by-id/)"),
        ));
    }
    if let Err(e) = std::fs::OpenOptions::new().read(true).write(true).open(path) {
        if e.kind() == std::io::ErrorKind::PermissionDenied {
            let group = owning_group(path).unwrap_or_else(|| "dialout".into());
            return Err(transport(
                device,
                format!("permission denied on {port}: add this user to group `{group}` (sudo usermod -aG {group} $USER, then log in again)"),
            ));
        }
    }
    let opened = serialport::new(port, baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(Duration::from_millis(100))
        .open()
        .map_err(|e| transport(device, format!("opening {port} at {baud} baud: {e}")))?;
    Ok(SerialTransport { port: opened, name: port.to_string(), device: device.to_string() })
}

impl Transport for SerialTransport {
    fn name(&self) -> &str {
        &self.name
    }
    fn write_all(&mut self, bytes: &[u8]) -> DeviceResult<()> {
        self.port.write_all(bytes).and_then(|_| self.port.flush()).map_err(|e| transport(&self.device, format!("write to {}: {e}", self.name)))
    }
    fn read_available(&mut self, buf: &mut [u8], timeout: Duration) -> DeviceResult<usize> {
        self.port.set_timeout(timeout).map_err(|e| transport(&self.device, e.to_string()))?;
        match self.port.read(buf) {
            Ok(n) => Ok(n),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut || e.kind() == std::io::ErrorKind::WouldBlock => Ok(0),
            Err(e) => Err(transport(&self.device, format!("read from {}: {e}", self.name))),
        }
    }
    fn discard_input(&mut self) -> DeviceResult<()> {
        self.port.clear(serialport::ClearBuffer::Input).map_err(|e| transport(&self.device, e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_port_is_named_with_what_to_check() {
        let e = open_serial("pan_tilt", "/dev/serial/by-id/no-such-unit", 9600).err().unwrap();
        assert_eq!(e.cause(), "transport");
        assert!(e.to_string().contains("does not exist"), "{e}");
    }

    #[test]
    fn a_pty_slave_opens_as_a_serial_port_and_carries_bytes_both_ways() {
        let mut pty = crate::Pty::open().unwrap();
        let mut t = open_serial("test", pty.slave_path(), 57600).unwrap();
        t.write_all(b"PP\r\n").unwrap();
        let mut buf = [0u8; 16];
        let n = pty.read_timeout(&mut buf, Duration::from_secs(2)).unwrap();
        assert_eq!(&buf[..n], b"PP\r\n");
        assert_eq!(pty.client_baud(), Some(57600), "the simulator sees the baud the client set");
        pty.write_all(b"* 12\r\n").unwrap();
        let n = t.read_available(&mut buf, Duration::from_secs(2)).unwrap();
        assert_eq!(&buf[..n], b"* 12\r\n");
    }
}
