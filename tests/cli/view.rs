//! `vilcap view RUN`: the viewer's offscreen pipeline against the headless CPU render
//! (`vilcap::slf_render`), and its window under a real X server (Xvfb), read back from
//! the server, against the offscreen picture — before and after the SLF is rewritten as
//! a capture rewrites it — and closed as a window manager closes it; the `--overlay`
//! picture shows ψ from the file through its colour map, or says it falls back to the
//! sampling density where the file holds no ψ.

use crate::support::vilcap_cmd;
use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use vilcap_slf::surface::{file_quality, PointModelConfig, PositionedField, QualityConfig, QualityTracker, SurfaceGeometry, SurfaceLightField, VertexView, WlsField};
use vilcap_slf::wls::{centres, Basis, Layout, PointFitConfig};

/// GPU tests one at a time: each lavapipe device starts a thread per core.
static GPU: Mutex<()> = Mutex::new(());

/// A unit sphere's radiance toward the eye (as tests/cli/render.rs), scaled by `gain`.
fn truth(p: [f64; 3], eye: [f64; 3], gain: f64) -> [f64; 3] {
    let d = unit([eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]]);
    let lobe = (p[0] * d[0] + p[1] * d[1] + p[2] * d[2]).max(0.0).powi(2);
    let v = gain * (0.4 + 0.2 * p[0] + 0.3 * lobe);
    [v, 0.8 * v, (0.5 + 0.3 * p[2]) * v]
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|x| x / n)
}

/// An SLF of `images` views of the sphere (upper side only when `images` is small);
/// with ψ per vertex from a quality tracker (as a capture writes it) when `with_psi`.
fn write_slf(dir: &Path, images: usize, gain: f64, with_psi: bool) {
    let mesh = vilcap_scene::mesh::builtin::uv_sphere(1.0, 36, 24);
    let normals = mesh.normals.clone().unwrap();
    let g = SurfaceGeometry::new(mesh.positions_m, &normals, mesh.triangles).unwrap();
    let layout = Layout::ConcentricDisk { rings: 4 };
    let config = PointModelConfig::Centres(PointFitConfig { basis: Basis::Linear, support: 2.0 * layout.spacing(), centres: centres(layout).unwrap() });
    let g2 = g.clone();
    let mut field = PositionedField::new(move || WlsField::new(g2.clone(), config.clone()));
    let mut tracker = QualityTracker::new(g.clone(), QualityConfig::default()).unwrap();
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for image in 0..images {
        let z = -0.2 + 1.2 * (image as f64 + 0.5) / images as f64;
        let r = (1.0 - z.min(1.0).powi(2)).sqrt();
        let eye = [5.0 * r * (golden * image as f64).cos(), 5.0 * r * (golden * image as f64).sin(), 5.0 * z];
        let seen: Vec<bool> = g.positions_m.iter().map(|p| p[0] * (eye[0] - p[0]) + p[1] * (eye[1] - p[1]) + p[2] * (eye[2] - p[2]) > 0.1).collect();
        let radiance: Vec<[f64; 3]> = g.positions_m.iter().map(|p| truth(*p, eye, gain)).collect();
        let view = VertexView { image, eye_m: eye, radiance: &radiance, seen: &seen };
        if with_psi {
            let mut part = field.part_mut("cam0");
            tracker.observe(&view, |v| part.as_mut().and_then(|f| f.radiance(v, eye))).unwrap();
        }
        field.incorporate("cam0", &view).unwrap();
    }
    field.finish().unwrap();
    let quality = if with_psi { file_quality([&tracker]) } else { None };
    vilcap_slf::format::write_snapshot_with_quality(dir, &field.snapshot().unwrap().unwrap(), quality.as_ref()).unwrap();
}

#[test]
fn the_viewers_pipeline_draws_what_the_headless_render_draws() {
    let _gpu = GPU.lock().unwrap_or_else(|p| p.into_inner());
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("slf");
    write_slf(&dir, 120, 1.0, false);
    let loaded = vilcap_viewer::Loaded::read(&dir).unwrap();
    let size = 96u32;
    vilcap_projector::ensure_runtime_dir();
    let mut gpu = vilcap_viewer::Offscreen::new(size, size).unwrap_or_else(|e| panic!("no GPU for the viewer: {e}"));
    for (az, el) in [(30f64, 35f64), (-120.0, 10.0), (75.0, -20.0)] {
        let (az, el) = (az.to_radians(), el.to_radians());
        let camera = vilcap::slf_render::orbit_camera(&loaded.snapshot, az, el, 4.0, size).unwrap();
        let cpu = vilcap::slf_render::render(&loaded.snapshot, &camera).unwrap();
        let exposure = vilcap_viewer::tonemap::auto_exposure(cpu.rgb.iter().map(|p| p[1]));
        let want = vilcap_viewer::tonemap::rgb8(&cpu.rgb, exposure);
        let state = vilcap_viewer::ViewState {
            view: vilcap_viewer::OrbitView { azimuth_rad: az, elevation_rad: el, distance_rel: 4.0 },
            exposure: Some(exposure),
            overlay: false,
        };
        let (got, _) = gpu.render(Some(&loaded), &state).unwrap();
        // Interior pixels: the pixel and its 8 neighbours are on the object (edges are
        // where coverage and ray hits may disagree by a pixel).
        let s = size as i64;
        let object = |c: i64, r: i64| c >= 0 && r >= 0 && c < s && r < s && cpu.object[(r * s + c) as usize];
        let (mut interior, mut close, mut worst) = (0, 0, 0);
        for r in 0..s {
            for c in 0..s {
                let i = (r * s + c) as usize;
                let on = (-1..=1).all(|dr| (-1..=1).all(|dc| object(c + dc, r + dr)));
                if !on {
                    // Far from the object both are black.
                    if !(-2..=2).any(|dr| (-2..=2).any(|dc| object(c + dc, r + dr))) {
                        assert_eq!(&got[3 * i..3 * i + 3], &[0, 0, 0], "pixel ({c}, {r}) off the object");
                    }
                    continue;
                }
                interior += 1;
                let d = (0..3).map(|k| (got[3 * i + k] as i32 - want[3 * i + k] as i32).abs()).max().unwrap();
                worst = worst.max(d);
                if d <= 2 {
                    close += 1;
                }
            }
        }
        eprintln!("view ({:.0}°, {:.0}°): {close} of {interior} interior pixels within 2 levels of the CPU render, worst {worst}", az.to_degrees(), el.to_degrees());
        assert!(interior > (size * size / 4) as usize, "{interior} interior pixels");
        assert!(close as f64 >= 0.99 * interior as f64, "view ({az}, {el}): {close} of {interior} interior pixels within 2 levels (worst {worst})");
    }
}

/// An Xvfb of our own, killed by its pid when this goes out of scope.
struct Xvfb {
    child: Child,
    number: u32,
    display: String,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let lock = format!("/tmp/.X{}-lock", self.number);
        if lock_owner(&lock) == Some(self.child.id()) {
            let _ = std::fs::remove_file(&lock);
            let _ = std::fs::remove_file(format!("/tmp/.X11-unix/X{}", self.number));
        }
    }
}

fn lock_owner(lock: &str) -> Option<u32> {
    std::fs::read_to_string(lock).ok()?.trim().parse().ok()
}

fn in_use(n: u32) -> bool {
    match lock_owner(&format!("/tmp/.X{n}-lock")) {
        Some(pid) => Path::new(&format!("/proc/{pid}")).exists(),
        None => Path::new(&format!("/tmp/.X{n}-lock")).exists() || Path::new(&format!("/tmp/.X11-unix/X{n}")).exists(),
    }
}

impl Xvfb {
    fn start() -> Xvfb {
        // Other numbers than the projector's tests take (97…), should both run at once.
        for n in 160..200 {
            if in_use(n) {
                continue;
            }
            let display = format!(":{n}");
            let spawned = Command::new("Xvfb")
                .args([display.as_str(), "-screen", "0", "640x480x24", "-nolisten", "tcp", "-noreset", "-wr"])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn();
            let child = match spawned {
                Ok(c) => c,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    panic!("Xvfb is not installed, so the viewer's window cannot be tested: apt-get install xvfb (scripts/setup.sh does; CI has it)")
                }
                Err(e) => panic!("cannot start Xvfb: {e}"),
            };
            let mut xvfb = Xvfb { child, number: n, display };
            let deadline = Instant::now() + Duration::from_secs(20);
            loop {
                if let Ok(Some(_)) = xvfb.child.try_wait() {
                    break;
                }
                if vilcap_viewer::x11::XScreen::open(&xvfb.display).is_ok() {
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
        panic!("no free X display number in :160..:199 for Xvfb");
    }
}

/// The viewer's window process, killed by its pid if the test fails first.
struct Viewer(Child);

impl Drop for Viewer {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

const W: u16 = 160;
const H: u16 = 120;

fn screenshot(tmp: &Path, run: &Path, name: &str, more: &[&str]) -> Vec<u8> {
    screenshot_saying(tmp, run, name, more).0
}

/// The picture and what the command printed.
fn screenshot_saying(tmp: &Path, run: &Path, name: &str, more: &[&str]) -> (Vec<u8>, String) {
    let png = tmp.join(name);
    let size = format!("{W}x{H}");
    let mut args = vec!["view", run.to_str().unwrap(), "--size", &size, "--screenshot", png.to_str().unwrap()];
    args.extend(more);
    if !more.contains(&"--view") {
        args.extend(["--view", "-40,25"]);
    }
    let out = vilcap_cmd(tmp, &args).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let image = image::open(&png).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), (W as u32, H as u32));
    (image.into_raw(), String::from_utf8_lossy(&out.stdout).to_string())
}

/// Pixels differing by more than one level.
fn differing(a: &[u8], b: &[u8]) -> usize {
    a.chunks_exact(3).zip(b.chunks_exact(3)).filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| (*x as i32 - *y as i32).abs() > 1)).count()
}

fn wait_for_window(screen: &vilcap_viewer::x11::XScreen, want: &[u8], what: &str, viewer: &mut Viewer) {
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let got = screen.rgb(0, 0, W, H).unwrap();
        let wrong = differing(&got, want);
        if wrong == 0 {
            return;
        }
        if let Ok(Some(status)) = viewer.0.try_wait() {
            panic!("{what}: the viewer exited ({status})");
        }
        if Instant::now() > deadline {
            let title = screen.windows_titled("vilcap view").unwrap_or_default();
            panic!("{what}: after 30 s, {wrong} of {} pixels on the X server differ from the offscreen picture (window: {title:?})", want.len() / 3);
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn the_window_shows_the_offscreen_picture_and_follows_a_rewritten_slf() {
    let _gpu = GPU.lock().unwrap_or_else(|p| p.into_inner());
    let xvfb = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    write_slf(&run.join("slf"), 40, 1.0, false);
    let first = screenshot(tmp.path(), &run, "first.png", &[]);
    assert!(first.iter().any(|b| *b > 50), "the offscreen picture is dark");
    let (first_overlay, said) = screenshot_saying(tmp.path(), &run, "first-overlay.png", &["--overlay"]);
    assert!(said.contains("overlay: sampling density") && said.contains("the file holds no ψ"), "{said}");

    let log = tmp.path().join("viewer.log");
    let mut cmd = vilcap_cmd(tmp.path(), &["view", run.to_str().unwrap(), "--view", "-40,25", "--size", &format!("{W}x{H}")]);
    cmd.env("DISPLAY", &xvfb.display).stdout(std::fs::File::create(tmp.path().join("viewer.out")).unwrap()).stderr(std::fs::File::create(&log).unwrap());
    let mut viewer = Viewer(cmd.spawn().unwrap());
    let screen = vilcap_viewer::x11::XScreen::open(&xvfb.display).unwrap();
    wait_for_window(&screen, &first, "the window at start", &mut viewer);

    // A broken SLF mid-run (its description gone): said in the title, the last good
    // snapshot still shown.
    let description = run.join("slf").join("slf.json");
    let kept = std::fs::read(&description).unwrap();
    std::fs::remove_file(&description).unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let titles = screen.windows_titled("vilcap view").unwrap();
        if titles.iter().any(|(_, t)| t.contains("showing the last good snapshot") && t.contains("slf.json")) {
            break;
        }
        assert!(Instant::now() < deadline, "the title does not say the SLF is missing: {titles:?}");
        std::thread::sleep(Duration::from_millis(100));
    }
    assert_eq!(differing(&screen.rgb(0, 0, W, H).unwrap(), &first), 0, "the last good snapshot is no longer shown");
    std::fs::write(&description, kept).unwrap();

    // `p` (typed through XTEST, the pointer over the window) on an SLF without ψ: the
    // sampling density, as the offscreen --overlay picture, and the title says so; `p`
    // again turns it off.
    let window = screen.windows_titled("vilcap view").unwrap()[0].0;
    screen.type_key(window, W as i16 / 2, H as i16 / 2, 'p').unwrap();
    wait_for_window(&screen, &first_overlay, "the window after `p` on an SLF without ψ", &mut viewer);
    let title = screen.windows_titled("vilcap view").unwrap()[0].1.clone();
    assert!(title.contains("overlay: sampling density") && title.contains("the file holds no ψ"), "the title: {title}");
    screen.type_key(window, W as i16 / 2, H as i16 / 2, 'p').unwrap();
    wait_for_window(&screen, &first, "the window after `p` again", &mut viewer);

    // A capture writes its next snapshot: more images, other values, and ψ.
    write_slf(&run.join("slf"), 120, 0.6, true);
    let second = screenshot(tmp.path(), &run, "second.png", &[]);
    let (overlay, said) = screenshot_saying(tmp.path(), &run, "overlay.png", &["--overlay"]);
    assert!(said.contains("overlay: ψ from the file"), "{said}");
    assert!(differing(&first, &second) > 100, "the second snapshot should look different");
    let started = Instant::now();
    wait_for_window(&screen, &second, "the window after the SLF was rewritten", &mut viewer);
    eprintln!("the window showed the rewritten SLF after {:.2} s", started.elapsed().as_secs_f64());
    let windows = screen.windows_titled("vilcap view").unwrap();
    assert_eq!(windows.len(), 1, "{windows:?}");
    assert!(windows[0].1.contains("sequence 120, 120 images"), "the title: {}", windows[0].1);

    // `p` shows ψ from the file as the offscreen --overlay picture shows it, and the
    // title says so; `q` quits, cleanly.
    screen.type_key(windows[0].0, W as i16 / 2, H as i16 / 2, 'p').unwrap();
    wait_for_window(&screen, &overlay, "the window after `p`", &mut viewer);
    let title = screen.windows_titled("vilcap view").unwrap()[0].1.clone();
    assert!(title.contains("overlay: ψ from the file"), "the title: {title}");
    // A drag of 20 pixels to the right turns the view 10° (0.5° a pixel) the other way.
    let turned = screenshot(tmp.path(), &run, "turned.png", &["--overlay", "--view", "-50,25"]);
    screen.drag((60, 60), (80, 60)).unwrap();
    wait_for_window(&screen, &turned, "the window after a drag", &mut viewer);
    screen.type_key(windows[0].0, W as i16 / 2, H as i16 / 2, 'q').unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(status) = viewer.0.try_wait().unwrap() {
            break status;
        }
        assert!(Instant::now() < deadline, "the viewer did not exit within 20 s of `q`");
        std::thread::sleep(Duration::from_millis(50));
    };
    let said = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(status.success(), "the viewer exited with {status}: {said}");
    drop(xvfb);
}

#[test]
fn a_window_closed_by_the_window_manager_exits_cleanly_and_one_opened_early_waits_for_the_slf() {
    let _gpu = GPU.lock().unwrap_or_else(|p| p.into_inner());
    let xvfb = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    // A run whose capture has not written its first snapshot yet.
    let run = tmp.path().join("run");
    std::fs::create_dir_all(run.join("slf")).unwrap();
    let mut cmd = vilcap_cmd(tmp.path(), &["view", run.to_str().unwrap(), "--view", "-40,25", "--size", &format!("{W}x{H}")]);
    cmd.env("DISPLAY", &xvfb.display);
    let mut viewer = Viewer(cmd.spawn().unwrap());
    let screen = vilcap_viewer::x11::XScreen::open(&xvfb.display).unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    let window = loop {
        let titles = screen.windows_titled("vilcap view").unwrap();
        if let Some((w, _)) = titles.iter().find(|(_, t)| t.contains("waiting for the SLF")) {
            break *w;
        }
        assert!(Instant::now() < deadline && viewer.0.try_wait().unwrap().is_none(), "no waiting window: {titles:?}");
        std::thread::sleep(Duration::from_millis(100));
    };
    write_slf(&run.join("slf"), 40, 1.0, false);
    let first = screenshot(tmp.path(), &run, "first.png", &[]);
    wait_for_window(&screen, &first, "the window once the first snapshot is written", &mut viewer);
    screen.request_close(window).unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(status) = viewer.0.try_wait().unwrap() {
            break status;
        }
        assert!(Instant::now() < deadline, "the viewer did not exit within 20 s of WM_DELETE_WINDOW");
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut err = String::new();
    viewer.0.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(status.success(), "the viewer exited with {status}: {err}");
    drop(xvfb);
}

#[test]
fn the_overlay_screenshot_draws_a_known_psi_in_its_colour_map() {
    let _gpu = GPU.lock().unwrap_or_else(|p| p.into_inner());
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    // ψ = √2 · (1 + z)/2 on the unit sphere, not known where x > 0.5.
    let snapshot = vilcap_viewer::synthetic::sphere(24, 36, 1, 10, [1.0, 0.8, 0.5]);
    let quality = vilcap_viewer::synthetic::psi_pattern(&snapshot);
    vilcap_slf::format::write_snapshot_with_quality(&run.join("slf"), &snapshot, Some(&quality)).unwrap();
    let (got, said) = screenshot_saying(tmp.path(), &run, "psi.png", &["--overlay", "--view", "69,6", "--distance-rel", "3"]);
    assert!(said.contains("overlay: ψ from the file"), "{said}");
    let loaded = vilcap_viewer::Loaded::read(&run.join("slf")).unwrap();
    assert!(loaded.quality.as_deref() == Some(&quality), "ψ read back differs");
    let view = vilcap_viewer::OrbitView { azimuth_rad: 69f64.to_radians(), elevation_rad: 6f64.to_radians(), distance_rel: 3.0 };
    let camera = vilcap_viewer::camera::OrbitCamera::new(loaded.bounds, view, W as u32, H as u32).unwrap();
    let (mut known, mut unknown, mut worst) = (0, 0, 0);
    let (mut blue, mut red) = (false, false);
    for (v, p) in loaded.snapshot.geometry.positions_m.iter().enumerate() {
        let p = p.map(|x| x as f64);
        let to_eye: Vec<f64> = (0..3).map(|k| camera.eye_m[k] - p[k]).collect();
        let cos = (0..3).map(|k| p[k] * to_eye[k]).sum::<f64>() / to_eye.iter().map(|x| x * x).sum::<f64>().sqrt();
        let Some(px) = camera.project(p) else { continue };
        let psi = quality.psi[v];
        // Facing the eye; unknown only counted where its neighbours are unknown too.
        if cos < 0.5 || (psi.is_nan() && p[0] < 0.75) {
            continue;
        }
        let i = ((px[1].round() as usize) * W as usize + px[0].round() as usize) * 3;
        let want = vilcap_viewer::overlay::psi_rgb8(Some(psi));
        worst = worst.max((0..3).map(|k| (got[i + k] as i32 - want[k] as i32).abs()).max().unwrap());
        if psi.is_nan() {
            unknown += 1;
        } else {
            known += 1;
            blue |= psi < 0.5;
            red |= psi > 1.0;
        }
    }
    eprintln!("{known} known and {unknown} unknown vertices checked, worst {worst} levels");
    assert!(known > 40 && unknown > 5 && blue && red, "{known} known (blue {blue}, red {red}), {unknown} unknown");
    // Its nearest pixel centre is up to half a pixel from the vertex, where ψ (and the
    // map's steepest channel, 4 × 255 over ψ's range) has moved on a little.
    assert!(worst <= 4, "a vertex's pixel is {worst} levels off ψ's colour");
}

#[test]
fn view_refuses_a_missing_run_and_bad_arguments() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("nope");
    let out = vilcap_cmd(tmp.path(), &["view", missing.to_str().unwrap()]).output().unwrap();
    assert_ne!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no such run or SLF folder"), "{}", String::from_utf8_lossy(&out.stderr));
    let out = vilcap_cmd(tmp.path(), &["view", tmp.path().to_str().unwrap(), "--size", "12"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("--size 12: expected WIDTHxHEIGHT"), "{}", String::from_utf8_lossy(&out.stderr));
    // A folder without an SLF and a screenshot asked for: the file and the reason.
    let png = tmp.path().join("x.png");
    let out = vilcap_cmd(tmp.path(), &["view", tmp.path().to_str().unwrap(), "--screenshot", png.to_str().unwrap()]).output().unwrap();
    assert_ne!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("slf.json") && !err.contains("panicked"), "{err}");
}
