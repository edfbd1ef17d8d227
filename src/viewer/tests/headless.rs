//! The offscreen pipeline on a synthetic SLF: each vertex shows its own radiance,
//! tone-mapped as `vilcap render`'s PNG; the overlay tints; the watcher follows a
//! rewritten SLF and keeps the last good one when it breaks. GPU tests run one at a
//! time (each lavapipe device starts a thread per core).

use std::sync::Mutex;
use vilcap_viewer::camera::OrbitCamera;
use vilcap_viewer::overlay::psi_rgb8;
use vilcap_viewer::{shading, synthetic, tonemap, Loaded, Offscreen, OrbitView, Overlay, Update, ViewState, Watcher};

static SERIAL: Mutex<()> = Mutex::new(());

fn offscreen(w: u32, h: u32) -> Offscreen {
    vilcap_projector::ensure_runtime_dir();
    Offscreen::new(w, h).unwrap_or_else(|e| panic!("no GPU for the viewer's tests: {e} (apt-get install mesa-vulkan-drivers libvulkan1; CI has it)"))
}

#[test]
fn vertices_show_their_radiance_tone_mapped_at_their_pixels() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let tmp = tempfile::tempdir().unwrap();
    let loaded = Loaded::new(synthetic::sphere(24, 36, 1, 10, [1.0, 0.8, 0.5]), tmp.path()).unwrap();
    let (w, h) = (120u32, 90u32);
    let mut gpu = offscreen(w, h);
    let state = ViewState { view: OrbitView { azimuth_rad: 0.5, elevation_rad: 0.3, distance_rel: 3.0 }, exposure: Some(2.0), overlay: false };
    let (rgb, info) = gpu.render(Some(&loaded), &state).unwrap();
    assert_eq!(info.exposure, 2.0);
    assert_eq!(rgb.len(), (w * h * 3) as usize);
    let camera = OrbitCamera::new(loaded.bounds, state.view, w, h).unwrap();
    let radiance = shading::radiance(&loaded.snapshot, camera.eye_m);
    let (mut checked, mut worst) = (0, 0);
    for (v, p) in loaded.snapshot.geometry.positions_m.iter().enumerate() {
        let Some(r) = radiance[v] else { continue };
        // Well inside the silhouette, where the vertex is its pixel's nearest and seen.
        let p64 = p.map(|x| x as f64);
        let to_eye: Vec<f64> = (0..3).map(|k| camera.eye_m[k] - p64[k]).collect();
        let cos = (0..3).map(|k| p64[k] * to_eye[k]).sum::<f64>() / to_eye.iter().map(|x| x * x).sum::<f64>().sqrt();
        let px = camera.project(p64).unwrap();
        let (c, r0) = (px[0].round(), px[1].round());
        if cos < 0.5 || (px[0] - c).abs() > 0.25 || (px[1] - r0).abs() > 0.25 {
            continue;
        }
        let i = ((r0 as u32 * w + c as u32) * 3) as usize;
        for ch in 0..3 {
            let want = tonemap::encode(r[ch] as f32, 2.0) as i32;
            worst = worst.max((rgb[i + ch] as i32 - want).abs());
        }
        checked += 1;
    }
    assert!(checked >= 5, "only {checked} vertices fell on pixel centres");
    assert!(worst <= 3, "a vertex's pixel is {worst} levels off its tone-mapped radiance");
    // Off the object: black. The corners miss the sphere.
    assert_eq!(&rgb[..3], &[0, 0, 0]);
    // The overlay tints the undersampled (low-weight) lower half red.
    let (tinted, _) = gpu.render(Some(&loaded), &ViewState { overlay: true, ..state }).unwrap();
    assert_ne!(tinted, rgb, "the overlay changed nothing");
    let redder = (0..(w * h) as usize).filter(|k| tinted[3 * k] > rgb[3 * k] && tinted[3 * k + 1] < rgb[3 * k + 1]).count();
    assert!(redder > 50, "{redder} pixels turned redder");
    // No snapshot: black, and the automatic exposure is `vilcap render`'s rule.
    let (blank, _) = gpu.render(None, &state).unwrap();
    assert!(blank.iter().all(|b| *b == 0));
    let (_, auto) = gpu.render(Some(&loaded), &ViewState { exposure: None, ..state }).unwrap();
    let want = shading::auto_exposure(&loaded.snapshot, &radiance, camera.eye_m);
    assert!((auto.exposure - want).abs() < 1e-12 && want > 1.0, "{} against {want}", auto.exposure);
}

/// The vertices of the sphere that fall within `within` pixels (per axis) of a pixel
/// centre and face the eye squarely, with that pixel's index into an RGB8 picture.
fn vertex_pixels(loaded: &Loaded, camera: &OrbitCamera, w: u32, within: f64) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (v, p) in loaded.snapshot.geometry.positions_m.iter().enumerate() {
        let p64 = p.map(|x| x as f64);
        let to_eye: Vec<f64> = (0..3).map(|k| camera.eye_m[k] - p64[k]).collect();
        let cos = (0..3).map(|k| p64[k] * to_eye[k]).sum::<f64>() / to_eye.iter().map(|x| x * x).sum::<f64>().sqrt();
        let Some(px) = camera.project(p64) else { continue };
        let (c, r) = (px[0].round(), px[1].round());
        if cos < 0.5 || (px[0] - c).abs() > within || (px[1] - r).abs() > within {
            continue;
        }
        out.push((v, ((r as u32 * w + c as u32) * 3) as usize));
    }
    out
}

#[test]
fn the_overlay_shows_the_files_psi_through_its_colour_map() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let tmp = tempfile::tempdir().unwrap();
    let snapshot = synthetic::sphere(24, 36, 1, 10, [1.0, 0.8, 0.5]);
    let quality = synthetic::psi_pattern(&snapshot);
    let plain = Loaded::new(snapshot.clone(), tmp.path()).unwrap();
    let loaded = Loaded::with_quality(snapshot, Some(quality.clone()), tmp.path()).unwrap();
    let (w, h) = (320u32, 240u32);
    let mut gpu = offscreen(w, h);
    // From the side, the unknown cap (x > 0.5) at the right.
    let state = ViewState { view: OrbitView { azimuth_rad: 1.2, elevation_rad: 0.1, distance_rel: 3.0 }, exposure: Some(2.0), overlay: true };
    let (rgb, info) = gpu.render(Some(&loaded), &state).unwrap();
    assert_eq!(info.overlay, Overlay::Psi);
    let camera = OrbitCamera::new(loaded.bounds, state.view, w, h).unwrap();
    let (mut known, mut unknown, mut worst, mut lo, mut hi) = (0, 0, 0, f32::MAX, 0f32);
    // ψ changes little over a pixel here: every vertex's nearest pixel shows its ψ.
    for (v, i) in vertex_pixels(&loaded, &camera, w, 0.5) {
        let psi = quality.psi[v];
        let x = loaded.snapshot.geometry.positions_m[v][0];
        if psi.is_nan() {
            // Grey only where every corner around it is unknown too.
            if x < 0.75 {
                continue;
            }
            unknown += 1;
        } else {
            known += 1;
            lo = lo.min(psi);
            hi = hi.max(psi);
        }
        let want = psi_rgb8(Some(psi));
        for ch in 0..3 {
            worst = worst.max((rgb[i + ch] as i32 - want[ch] as i32).abs());
        }
    }
    assert!(known >= 40 && unknown >= 5, "{known} known and {unknown} unknown vertices fell on pixel centres");
    assert!(hi - lo > 0.8, "the vertices checked span ψ {lo}..{hi} only");
    eprintln!("{known} known and {unknown} unknown vertices on pixel centres, ψ {lo:.3}..{hi:.3}, worst {worst} levels");
    assert!(worst <= 3, "a vertex's pixel is {worst} levels off ψ's colour");
    // Off the object: black still.
    assert_eq!(&rgb[..3], &[0, 0, 0]);

    // The same SLF without ψ: the sampling-density proxy, another picture.
    let (proxy, info) = gpu.render(Some(&plain), &state).unwrap();
    assert_eq!(info.overlay, Overlay::Density);
    assert_ne!(proxy, rgb);
    let (off, info) = gpu.render(Some(&loaded), &ViewState { overlay: false, ..state }).unwrap();
    assert_eq!(info.overlay, Overlay::Off);
    let (plain_off, _) = gpu.render(Some(&plain), &ViewState { overlay: false, ..state }).unwrap();
    assert_eq!(off, plain_off, "with the overlay off, ψ changes nothing");
}

#[test]
fn the_watcher_follows_a_rewritten_slf_and_keeps_the_last_good_one() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("slf");
    let mut watcher = Watcher::new(&dir, None);
    match watcher.poll() {
        Some(Update::Problem(p)) => assert!(p.contains("slf.json"), "{p}"),
        other => panic!("a missing SLF: {other:?}"),
    }
    assert!(watcher.poll().is_none(), "the same problem is said once");
    vilcap_slf::format::write_snapshot(&dir, &synthetic::sphere(6, 8, 1, 1, [1.0; 3])).unwrap();
    match watcher.poll() {
        Some(Update::Snapshot(l)) => assert_eq!(l.snapshot.sequence, 1),
        other => panic!("{other:?}"),
    }
    assert!(watcher.poll().is_none(), "unchanged");
    vilcap_slf::format::write_snapshot(&dir, &synthetic::sphere(6, 8, 2, 5, [0.5; 3])).unwrap();
    match watcher.poll() {
        Some(Update::Snapshot(l)) => assert_eq!((l.snapshot.sequence, l.snapshot.images), (2, 5)),
        other => panic!("{other:?}"),
    }
    // A broken description: reported, and the next good one is picked up.
    std::fs::write(dir.join("slf.json"), "{ \"format\": \"vilcap-slf\", ").unwrap();
    assert!(matches!(watcher.poll(), Some(Update::Problem(_))));
    vilcap_slf::format::write_snapshot(&dir, &synthetic::sphere(6, 8, 3, 6, [0.5; 3])).unwrap();
    assert!(matches!(watcher.poll(), Some(Update::Snapshot(l)) if l.snapshot.sequence == 3));
}
