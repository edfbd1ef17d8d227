//! Raw pseudo-terminal pairs for protocol simulators. Both ends are put in raw mode
//! (the cooked line discipline would turn 0x03 into ^C, rewrite CR/LF and echo); the
//! simulator keeps a slave descriptor open itself (or reads of the master fail with
//! EIO when the client closes); termios is shared, so the simulator can read the baud
//! rate the client set and refuse to answer on a mismatch, as a device would.

use std::ffi::CStr;
use std::fs::File;
use std::io::{self, Read, Write};
use std::os::fd::{AsRawFd, FromRawFd};
use std::time::Duration;
use vilcap_api::{DeviceError, DeviceResult, Transport};

pub struct Pty {
    master: File,
    slave: File,
    slave_path: String,
}

fn check(rc: libc::c_int) -> io::Result<libc::c_int> {
    if rc < 0 {
        Err(io::Error::last_os_error())
    } else {
        Ok(rc)
    }
}

fn make_raw(fd: libc::c_int) -> io::Result<()> {
    // SAFETY: `t` is a plain C struct filled by tcgetattr before use; fd is open.
    unsafe {
        let mut t: libc::termios = std::mem::zeroed();
        check(libc::tcgetattr(fd, &mut t))?;
        libc::cfmakeraw(&mut t);
        check(libc::tcsetattr(fd, libc::TCSANOW, &t))?;
    }
    Ok(())
}

impl Pty {
    pub fn open() -> io::Result<Pty> {
        // SAFETY: plain libc calls on descriptors we own; ptsname_r writes into `buf`.
        unsafe {
            let m = check(libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY | libc::O_CLOEXEC))?;
            let master = File::from_raw_fd(m);
            check(libc::grantpt(m))?;
            check(libc::unlockpt(m))?;
            let mut buf = [0 as libc::c_char; 128];
            if libc::ptsname_r(m, buf.as_mut_ptr(), buf.len()) != 0 {
                return Err(io::Error::last_os_error());
            }
            let slave_path = CStr::from_ptr(buf.as_ptr()).to_string_lossy().into_owned();
            let slave = std::fs::OpenOptions::new().read(true).write(true).open(&slave_path)?;
            make_raw(m)?;
            make_raw(slave.as_raw_fd())?;
            Ok(Pty { master, slave, slave_path })
        }
    }

    /// The path a client (driver, Python SDK) opens.
    pub fn slave_path(&self) -> &str {
        &self.slave_path
    }

    /// The baud rate the client set (shared termios). Read with `TCGETS2`, because
    /// serialport sets any rate through `termios2` (`BOTHER`), which `cfgetospeed`
    /// does not report.
    pub fn client_baud(&self) -> Option<u32> {
        // SAFETY: TCGETS2 fills a termios2 struct we own; the descriptor is open.
        unsafe {
            let mut t: libc::termios2 = std::mem::zeroed();
            if libc::ioctl(self.slave.as_raw_fd(), libc::TCGETS2, &mut t) != 0 {
                return None;
            }
            Some(t.c_ospeed)
        }
    }

    /// Wait up to `timeout` for bytes from the client; `Ok(0)` when none came.
    pub fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        let mut pfd = libc::pollfd { fd: self.master.as_raw_fd(), events: libc::POLLIN, revents: 0 };
        let ms = timeout.as_millis().min(i32::MAX as u128) as libc::c_int;
        // SAFETY: one pollfd on a descriptor we own.
        let ready = check(unsafe { libc::poll(&mut pfd, 1, ms) })?;
        if ready == 0 {
            return Ok(0);
        }
        self.master.read(buf)
    }

    pub fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.master.write_all(bytes)?;
        self.master.flush()
    }

    /// A second handle on the master, for a simulator thread that writes while another
    /// reads.
    pub fn try_clone_master(&self) -> io::Result<File> {
        self.master.try_clone()
    }
}

/// The master end as a [`Transport`] (for testing a simulator from the device side).
pub struct PtyTransport {
    pub pty: Pty,
}

impl Transport for PtyTransport {
    fn name(&self) -> &str {
        &self.pty.slave_path
    }
    fn write_all(&mut self, bytes: &[u8]) -> DeviceResult<()> {
        self.pty.write_all(bytes).map_err(|e| DeviceError::Transport { device: "pty".into(), message: e.to_string() })
    }
    fn read_available(&mut self, buf: &mut [u8], timeout: Duration) -> DeviceResult<usize> {
        self.pty.read_timeout(buf, timeout).map_err(|e| DeviceError::Transport { device: "pty".into(), message: e.to_string() })
    }
    fn discard_input(&mut self) -> DeviceResult<()> {
        let mut buf = [0u8; 256];
        while self.read_available(&mut buf, Duration::ZERO)? > 0 {}
        Ok(())
    }
}
