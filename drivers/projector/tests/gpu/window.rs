//! The fullscreen window under a real X server (Xvfb), checked from the X server's side:
//! the picture is read back with `GetImage` on the root window, not from our texture, so
//! an sRGB surface that re-encodes drive values, a window that misses part of the
//! monitor, or a blank that never reached the screen all show.
//!
//! winit opens `$DISPLAY` once per process and Xlib ends the process when its server
//! goes away, so the window checks run in a child process of this test binary
//! (`in_child`, ignored when run directly), with `DISPLAY` set for that child only. The
//! parent owns Xvfb and kills it, by its pid, after the child has exited.

use crate::support::serial;
use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const WIDTH: u16 = 800;
const HEIGHT: u16 = 600;
/// Set for the child process; the child checks refuse to run without it.
const CHILD_ENV: &str = "VILCAP_PROJECTOR_XVFB_CHILD";
const CHILD_TESTS: [&str; 2] = ["window::in_child::exact_drive_values_cover_the_monitor_and_blank", "window::in_child::compliance_and_errors"];

/// An Xvfb of our own, killed by its pid when this goes out of scope (even on failure).
struct Xvfb {
    child: Child,
    number: u32,
    display: String,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        // Killed, it leaves its lock and socket behind; they are ours, so tidy them.
        let lock = format!("/tmp/.X{}-lock", self.number);
        if lock_owner(&lock) == Some(self.child.id()) {
            let _ = std::fs::remove_file(&lock);
            let _ = std::fs::remove_file(format!("/tmp/.X11-unix/X{}", self.number));
        }
    }
}

/// The pid written in an X server's lock file.
fn lock_owner(lock: &str) -> Option<u32> {
    std::fs::read_to_string(lock).ok()?.trim().parse().ok()
}

/// Whether display `n` is taken by a live server (a lock whose process is gone is not).
fn in_use(n: u32) -> bool {
    match lock_owner(&format!("/tmp/.X{n}-lock")) {
        Some(pid) => std::path::Path::new(&format!("/proc/{pid}")).exists(),
        None => std::path::Path::new(&format!("/tmp/.X{n}-lock")).exists() || std::path::Path::new(&format!("/tmp/.X11-unix/X{n}")).exists(),
    }
}

impl Xvfb {
    fn start() -> Xvfb {
        for n in 97..140 {
            if in_use(n) {
                continue;
            }
            let display = format!(":{n}");
            let spawned = Command::new("Xvfb")
                .args([display.as_str(), "-screen", "0", &format!("{WIDTH}x{HEIGHT}x24"), "-nolisten", "tcp", "-noreset", "-wr"])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn();
            let child = match spawned {
                Ok(c) => c,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => panic!(
                    "Xvfb is not installed, so the window projector cannot be tested: \
                     apt-get install xvfb (Debian package `xvfb`; CI installs it)"
                ),
                Err(e) => panic!("cannot start Xvfb: {e}"),
            };
            let mut xvfb = Xvfb { child, number: n, display };
            let deadline = Instant::now() + Duration::from_secs(20);
            loop {
                if let Ok(Some(_)) = xvfb.child.try_wait() {
                    // Lost a race for this display number; try the next.
                    break;
                }
                if x11rb::connect(Some(&xvfb.display)).is_ok() {
                    return xvfb;
                }
                if Instant::now() > deadline {
                    let mut err = String::new();
                    let _ = xvfb.child.kill();
                    if let Some(mut e) = xvfb.child.stderr.take() {
                        let _ = e.read_to_string(&mut err);
                    }
                    panic!("Xvfb on {} did not accept connections within 20 s: {err}", xvfb.display);
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        panic!("no free X display number in :97..:139 for Xvfb");
    }
}

#[test]
fn the_window_projector_shows_exact_drive_values_on_a_real_x_server() {
    let _serial = serial();
    let xvfb = Xvfb::start();
    let exe = std::env::current_exe().expect("the test binary's path");
    let mut args = CHILD_TESTS.to_vec();
    args.extend(["--exact", "--ignored", "--test-threads=1", "--nocapture"]);
    let mut child = Command::new(exe)
        .args(&args)
        .env("DISPLAY", &xvfb.display)
        .env(CHILD_ENV, "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the window checks in a child process");
    // Read both pipes on threads so a chatty child cannot block on a full pipe.
    let mut out_pipe = child.stdout.take().unwrap();
    let mut err_pipe = child.stderr.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out_pipe.read_to_string(&mut s);
        s
    });
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err_pipe.read_to_string(&mut s);
        s
    });
    let deadline = Instant::now() + Duration::from_secs(300);
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for the child") {
            break Some(status);
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let (out, err) = (out.join().unwrap(), err.join().unwrap());
    println!("--- child stdout ---\n{out}\n--- child stderr ---\n{err}");
    let status = status.expect("the window checks did not finish within 300 s");
    assert!(status.success(), "the window checks failed under Xvfb on {} ({status})", xvfb.display);
    for name in CHILD_TESTS {
        assert!(out.contains(&format!("test {name} ... ok")), "the child did not run {name}");
    }
    assert!(out.contains(&format!("test result: ok. {} passed; 0 failed", CHILD_TESTS.len())), "the child's summary");
    drop(xvfb);
}

/// The checks proper, run by the test above in a child process on its Xvfb.
mod in_child {
    use crate::support::serial;
    use std::sync::Arc;
    use std::time::{Duration, Instant};
    use vilcap_api::compliance::ProjectorSuite;
    use vilcap_api::{Clock, FrameContent, Lifecycle, Projector, ProjectorFrame, ProjectorRead, WallClock};
    use vilcap_projector::{AdapterChoice, MonitorChoice, WindowConfig, WindowProjector};
    use x11rb::connection::Connection;
    use x11rb::protocol::xproto::{ConnectionExt, ImageFormat, ImageOrder};
    use x11rb::rust_connection::RustConnection;

    fn display() -> String {
        assert!(
            std::env::var_os(super::CHILD_ENV).is_some(),
            "run by window::the_window_projector_shows_exact_drive_values_on_a_real_x_server, on its own Xvfb"
        );
        std::env::var("DISPLAY").expect("DISPLAY, set by the parent test")
    }

    fn config(monitor: MonitorChoice) -> WindowConfig {
        WindowConfig::new("test-window", monitor).with_display(&display()).with_adapter(AdapterChoice::Software)
    }

    fn projector(monitor: MonitorChoice) -> WindowProjector {
        let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
        WindowProjector::new(config(monitor), clock)
    }

    /// What the X server shows on the root window, as RGB8, from its visual's masks.
    struct Screen {
        conn: RustConnection,
        root: u32,
        masks: [u32; 3],
        lsb_first: bool,
        bits_per_pixel: u8,
    }

    impl Screen {
        fn open() -> Screen {
            let (conn, n) = x11rb::connect(Some(&display())).expect("connect to Xvfb");
            let setup = conn.setup();
            let screen = &setup.roots[n];
            let visual = screen
                .allowed_depths
                .iter()
                .flat_map(|d| d.visuals.iter())
                .find(|v| v.visual_id == screen.root_visual)
                .expect("the root visual");
            let bits_per_pixel = setup.pixmap_formats.iter().find(|f| f.depth == screen.root_depth).expect("root depth format").bits_per_pixel;
            assert_eq!(bits_per_pixel, 32, "Xvfb -screen …x24 stores 32 bits per pixel");
            Screen {
                root: screen.root,
                masks: [visual.red_mask, visual.green_mask, visual.blue_mask],
                lsb_first: setup.image_byte_order == ImageOrder::LSB_FIRST,
                bits_per_pixel,
                conn,
            }
        }

        fn size(&self) -> (u32, u32) {
            let g = self.conn.get_geometry(self.root).unwrap().reply().unwrap();
            (g.width as u32, g.height as u32)
        }

        fn rgb(&self) -> Vec<u8> {
            let (w, h) = self.size();
            let image = self.conn.get_image(ImageFormat::Z_PIXMAP, self.root, 0, 0, w as u16, h as u16, !0).unwrap().reply().unwrap();
            let bytes = (self.bits_per_pixel / 8) as usize;
            assert_eq!(image.data.len(), w as usize * h as usize * bytes, "ZPixmap rows are unpadded at 32 bpp");
            let mut rgb = Vec::with_capacity(w as usize * h as usize * 3);
            for px in image.data.chunks_exact(bytes) {
                let raw = [px[0], px[1], px[2], px[3]];
                let v = if self.lsb_first { u32::from_le_bytes(raw) } else { u32::from_be_bytes(raw) };
                for mask in self.masks {
                    rgb.push(((v & mask) >> mask.trailing_zeros()) as u8);
                }
            }
            rgb
        }

        /// Wait (presentation is asynchronous) until the screen shows `want`.
        fn wait_for(&self, want: &[u8], what: &str) {
            let deadline = Instant::now() + Duration::from_secs(15);
            loop {
                let got = self.rgb();
                if got == want {
                    return;
                }
                if Instant::now() > deadline {
                    let w = self.size().0 as usize;
                    let wrong: Vec<usize> = (0..want.len() / 3).filter(|&i| got[3 * i..3 * i + 3] != want[3 * i..3 * i + 3]).collect();
                    let i = wrong[0];
                    panic!(
                        "{what}: {} of {} pixels on the X server differ; first at ({}, {}): got {:?}, want {:?}",
                        wrong.len(),
                        want.len() / 3,
                        i % w,
                        i / w,
                        &got[3 * i..3 * i + 3],
                        &want[3 * i..3 * i + 3]
                    );
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }

        /// Wait until `window` is no longer a child of the root.
        fn wait_gone(&self, window: u32, what: &str) {
            let deadline = Instant::now() + Duration::from_secs(10);
            while self.conn.query_tree(self.root).unwrap().reply().unwrap().children.contains(&window) {
                assert!(Instant::now() < deadline, "the window is still there {what}");
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    }

    /// Every level in every primary, unlike in each (a swap shows), and unlike along x
    /// and y (a flip or a shift shows): r follows x, g follows y, b both.
    fn pattern(w: u32, h: u32) -> Vec<u8> {
        let mut rgb = Vec::with_capacity((w * h * 3) as usize);
        for y in 0..h {
            for x in 0..w {
                rgb.extend_from_slice(&[(x % 256) as u8, (y % 256) as u8, ((x / 2 + 3 * y) % 256) as u8]);
            }
        }
        // The levels an sRGB encode moves most visibly, in a row of patches.
        for (i, &k) in [1u8, 2, 127, 128, 254, 255].iter().enumerate() {
            for y in 300..340 {
                for x in (i as u32 * 50)..(i as u32 * 50 + 40) {
                    let p = ((y * w + x) * 3) as usize;
                    rgb[p..p + 3].copy_from_slice(&[k, 255 - k, k]);
                }
            }
        }
        rgb
    }

    fn frame(levels: &[u8], w: u32, h: u32, frame_code: u64) -> ProjectorFrame {
        let values: Vec<f32> = levels.iter().map(|&k| k as f32 / 255.0).collect();
        ProjectorFrame { frame_code, width: w, height: h, content: FrameContent::Pixels(values.into()) }
    }

    #[test]
    #[ignore = "run in a child process on its own Xvfb by the test above"]
    fn exact_drive_values_cover_the_monitor_and_blank() {
        let _serial = serial();
        let screen = Screen::open();
        let (w, h) = screen.size();
        assert_eq!((w, h), (super::WIDTH as u32, super::HEIGHT as u32));
        let before = screen.rgb();
        assert!(before.iter().any(|&b| b != 0), "Xvfb's root starts white (-wr), so a black screen below means our window");

        let mut p = projector(MonitorChoice::Index(0));
        p.on_configure().expect("configure the window on monitor 0");
        let format = p.surface_format().unwrap();
        assert!(!format.is_srgb(), "surface format {format:?}");
        // On stderr: stdout carries the "test … ok" lines the parent looks for.
        eprintln!("window {:?} on {:?}", p.info().model, p.monitor());
        assert_eq!(p.resolution(), (w, h), "the output is the monitor's size");
        // Configure alone already shows black over the whole monitor.
        screen.wait_for(&vec![0; (w * h * 3) as usize], "after configure");

        let window = p.x11_window().expect("an X11 window") as u32;
        let geometry = screen.conn.get_geometry(window).unwrap().reply().unwrap();
        let at = screen.conn.translate_coordinates(window, screen.root, 0, 0).unwrap().reply().unwrap();
        assert_eq!(
            (at.dst_x, at.dst_y, geometry.width as u32, geometry.height as u32, geometry.border_width),
            (0, 0, w, h, 0),
            "the window covers the monitor exactly, borderless"
        );

        p.on_activate().unwrap();
        let want = pattern(w, h);
        let t0 = WallClock::new().now();
        let shown = p.show(&frame(&want, w, h, 42)).expect("show the pattern");
        assert_eq!(shown.frame_code, Some(42));
        assert!(shown.presented_at >= t0, "presented at {:?}, before show was called at {t0:?}", shown.presented_at);
        assert!(!p.is_blank());
        screen.wait_for(&want, "the pattern, drive value for drive value");

        // A frame of another size is refused and changes nothing on the screen.
        let wrong = p.show(&frame(&want[..((w - 1) * h * 3) as usize], w - 1, h, 43)).unwrap_err();
        assert_eq!(wrong.cause(), "unsupported", "{wrong}");
        assert_eq!(p.last_presentation().unwrap().frame_code, Some(42));
        assert_eq!(screen.rgb(), want, "a refused frame left the screen as it was");

        let blank = p.blank().expect("blank");
        assert_eq!(blank.frame_code, None);
        assert!(p.is_blank());
        screen.wait_for(&vec![0; (w * h * 3) as usize], "after blank");

        // With a frame code, its cells are drawn over the frame: read back from the X
        // server, lit cells 255, dark ones 0, the rest of the frame as sent.
        let layout = vilcap_api::FrameCodeLayout::new(3, vilcap_api::PixelRect::row(6, [40, 20], [10, 8], [12, 0]), 1.0, (w, h)).unwrap();
        let mut coded = config(MonitorChoice::Index(0));
        coded.frame_code = Some(layout.clone());
        let mut c = WindowProjector::new(coded, Arc::new(WallClock::new()));
        c.on_configure().unwrap();
        c.on_activate().unwrap();
        c.show(&frame(&want, w, h, 5)).unwrap();
        let mut with_code = want.clone();
        for (cell, drive) in layout.cells.iter().zip(layout.cell_drives(5)) {
            for y in cell.y..cell.y + cell.height {
                for x in cell.x..cell.x + cell.width {
                    let i = ((y * w + x) * 3) as usize;
                    with_code[i..i + 3].copy_from_slice(&[if drive > 0.0 { 255 } else { 0 }; 3]);
                }
            }
        }
        screen.wait_for(&with_code, "the pattern with frame code 5's cells");
        c.on_finalize().unwrap();
        drop(c);

        // A uniform frame, then deactivate: black again.
        p.show(&ProjectorFrame { frame_code: 44, width: w, height: h, content: FrameContent::Uniform([1.0, 128.0 / 255.0, 1.0 / 255.0]) }).unwrap();
        screen.wait_for(&[255u8, 128, 1].repeat((w * h) as usize), "a uniform frame");
        p.on_deactivate().unwrap();
        screen.wait_for(&vec![0; (w * h * 3) as usize], "after deactivate");

        // A panic on another thread blanks a lit window (the panic hook).
        p.on_activate().unwrap();
        p.show(&frame(&want, w, h, 45)).unwrap();
        screen.wait_for(&want, "the pattern again");
        let panicked = std::thread::spawn(|| panic!("a deliberate panic, to see the window blank")).join();
        assert!(panicked.is_err());
        screen.wait_for(&vec![0; (w * h * 3) as usize], "after a panic elsewhere");

        // Finalize blanks and closes: the window is gone.
        p.show(&frame(&want, w, h, 46)).unwrap();
        p.on_finalize().expect("finalize");
        screen.wait_gone(window, "after finalize");
        assert!(p.show(&frame(&want, w, h, 47)).is_err(), "no show after finalize");

        // Drop without finalize closes the window as well.
        let mut q = projector(MonitorChoice::Index(0));
        q.on_configure().unwrap();
        q.on_activate().unwrap();
        q.show(&frame(&want, w, h, 48)).unwrap();
        screen.wait_for(&want, "a second window");
        let second = q.x11_window().unwrap() as u32;
        drop(q);
        screen.wait_gone(second, "after drop");
    }

    #[test]
    #[ignore = "run in a child process on its own Xvfb by the test above"]
    fn compliance_and_errors() {
        let _serial = serial();
        let clock: Arc<dyn Clock> = Arc::new(WallClock::new());
        ProjectorSuite { clock }.run(Box::new(projector(MonitorChoice::Index(0)))).unwrap();

        for missing in [MonitorChoice::Index(3), MonitorChoice::Name("NO-SUCH-OUTPUT".into())] {
            let mut p = projector(missing.clone());
            let e = p.on_configure().expect_err("a monitor that does not exist");
            assert_eq!(e.cause(), "unsupported", "{e}");
            let message = e.to_string();
            assert!(message.contains(&missing.to_string()) && message.contains("#0"), "names what was asked and what exists: {message}");
        }

        let mut p = WindowProjector::new(config(MonitorChoice::Index(0)).with_display(":12345"), Arc::new(WallClock::new()));
        let e = p.on_configure().expect_err("another display than the process's");
        assert!(e.to_string().contains(":12345"), "{e}");
    }
}
