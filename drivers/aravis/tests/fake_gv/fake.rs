//! `arv-fake-gv-camera-0.8`, started by a test and stopped by its process id when the
//! guard drops (a failing test stops it too).
//!
//! The fake listens on the fixed GVCP port 3956 of one interface address, which must
//! be an address some interface has (it looks the address up; binding alone would
//! work for all of 127/8). Each test asks for its own 127.0.0.x, so parallel tests
//! do not collide where loopback carries those addresses (e.g. `ip addr add
//! 127.0.0.2/8 dev lo`). Where it does not (a stock Linux `lo` has only 127.0.0.1),
//! the fake refuses to start and the guard falls back to 127.0.0.1, taking a
//! cross-process file lock for it: tests then share the port one at a time instead
//! of colliding. A port already taken is not an error the fake reports, so the guard
//! checks that the camera answering carries the serial it gave this one.

use std::fs::File;
use std::net::Ipv4Addr;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The binary, overridable for an installation elsewhere.
fn binary() -> String {
    std::env::var("VILCAP_ARV_FAKE_GV_CAMERA").unwrap_or_else(|_| "arv-fake-gv-camera-0.8".into())
}

/// A loaded 2-core machine opens GVCP slowly; ten times what it takes there.
const READY_BOUND: Duration = Duration::from_secs(30);
const SHARED: Ipv4Addr = Ipv4Addr::new(127, 0, 0, 1);

pub struct FakeCamera {
    child: Child,
    pub address: Ipv4Addr,
    pub serial: String,
    log: PathBuf,
    _lock: File,
}

enum Start {
    Ready(FakeCamera),
    NoSuchInterface,
}

impl FakeCamera {
    /// Start the fake at `preferred` (or 127.0.0.1, see above), with GVSP packet loss
    /// in packets per thousand, and wait until it answers as itself.
    pub fn start(preferred: Ipv4Addr, lost_per_thousand: Option<f64>) -> FakeCamera {
        match Self::try_start(preferred, lost_per_thousand) {
            Start::Ready(f) => f,
            Start::NoSuchInterface if preferred != SHARED => {
                eprintln!(
                    "fake camera: no interface has {preferred}; using {SHARED} under a lock \
                     (tests with a fake camera run one at a time)"
                );
                match Self::try_start(SHARED, lost_per_thousand) {
                    Start::Ready(f) => f,
                    Start::NoSuchInterface => panic!("fake camera: it refused to start on {SHARED} too"),
                }
            }
            Start::NoSuchInterface => panic!("fake camera: it refused to start on {SHARED}"),
        }
    }

    /// "127.0.0.x", as the driver's `device` takes it.
    pub fn device(&self) -> String {
        self.address.to_string()
    }

    fn try_start(address: Ipv4Addr, lost_per_thousand: Option<f64>) -> Start {
        let lock_path = std::env::temp_dir().join(format!("vilcap-aravis-fake-gv-{address}.lock"));
        let lock =
            File::create(&lock_path).unwrap_or_else(|e| panic!("fake camera: lock file {}: {e}", lock_path.display()));
        lock.lock().unwrap_or_else(|e| panic!("fake camera: locking {}: {e}", lock_path.display()));

        // Short (the fake's DeviceID register is small), unique per process and address.
        let serial = format!("V{}-{}", std::process::id() % 100_000, address.octets()[3]);
        let log = std::env::temp_dir().join(format!("vilcap-aravis-fake-gv-{serial}.log"));
        let log_file = File::create(&log).unwrap_or_else(|e| panic!("fake camera: log {}: {e}", log.display()));
        let err_file = log_file.try_clone().unwrap_or_else(|e| panic!("fake camera: log: {e}"));
        let mut command = Command::new(binary());
        command.arg("-i").arg(address.to_string()).arg("-s").arg(&serial);
        if let Some(r) = lost_per_thousand {
            command.arg("-r").arg(r.to_string());
        }
        let child = match command.stdin(Stdio::null()).stdout(log_file).stderr(err_file).spawn() {
            Ok(c) => c,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => panic!(
                "fake camera: `{}` is not installed ({e}). It comes with Debian's aravis-tools, \
                 which scripts/setup.sh installs; this test needs it and does not skip.",
                binary()
            ),
            Err(e) => panic!("fake camera: cannot start `{}`: {e}", binary()),
        };
        let mut fake = FakeCamera { child, address, serial, log, _lock: lock };
        match fake.wait_ready() {
            Ok(()) => Start::Ready(fake),
            Err(Exit::NoSuchInterface) => Start::NoSuchInterface,
            Err(Exit::Failed(why)) => panic!("fake camera at {address}: {why}\n--- its log ---\n{}", fake.log_text()),
        }
    }

    fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Poll until the camera opens and says it is this one, the process exits, or the bound passes.
    fn wait_ready(&mut self) -> Result<(), Exit> {
        let start = Instant::now();
        loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Err(if self.log_text().contains("Failed to start camera") {
                    Exit::NoSuchInterface
                } else {
                    Exit::Failed(format!("exited ({status}) before it answered"))
                });
            }
            match vilcap_aravis::identify(&self.device()) {
                Ok(id) if id.serial == self.serial || id.device_id == self.serial => return Ok(()),
                Ok(id) => {
                    return Err(Exit::Failed(format!(
                        "another camera answers there (serial {:?}, expected {:?}): a stale fake camera?",
                        id.serial, self.serial
                    )))
                }
                Err(e) if start.elapsed() > READY_BOUND => {
                    return Err(Exit::Failed(format!("not answering after {READY_BOUND:?}: {e}")))
                }
                Err(_) => {}
            }
            // Polling interval of the readiness check, not a synchronisation by sleep.
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

enum Exit {
    NoSuchInterface,
    Failed(String),
}

impl Drop for FakeCamera {
    fn drop(&mut self) {
        // Stopped by its own process id; the lock is released after it is gone.
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_file(&self.log);
    }
}
