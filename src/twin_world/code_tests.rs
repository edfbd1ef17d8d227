//! The frame code's light on the twin rig (calibration/twin/rig.toml): a grab reads the
//! code shown (and a late one the previous code), the uniform shortcut and the pixel
//! path agree with the code on, and the code's light reaches the object only through
//! the flare.

use super::*;
use std::sync::{Arc, OnceLock};
use vilcap_api::{read_code, Camera, Clock, CodeCheck, FrameContent, Lifecycle, PanTiltPosition, Projector, ProjectorFrame, VirtualClock};
use vilcap_scene::LoadedRig;
use vilcap_twin::devices::{RenderRequest, SceneRenderer};
use vilcap_twin::sensor::Image;

const TWIN_RIG: &str = include_str!("../../calibration/twin/rig.toml");
const TWIN_CALIBRATION: &[u8] = include_bytes!("../../calibration/twin/calibration.toml");

fn twin_rig() -> &'static LoadedRig {
    static RIG: OnceLock<LoadedRig> = OnceLock::new();
    RIG.get_or_init(|| LoadedRig::from_embedded("calibration/twin/rig.toml", TWIN_RIG, TWIN_CALIBRATION).unwrap())
}

fn renderer_for(rig: &LoadedRig) -> TwinRenderer {
    let options = TwinRenderOptions { render: vilcap_twin::rig::RigRenderOptions { threads: 2, ..TwinRenderOptions::dry_run().render }, ..TwinRenderOptions::dry_run() };
    twin_renderer(&rig.rig, rig.world.as_ref().unwrap(), &options, 2).unwrap()
}

/// The twin rig's renderer, shared by the tests (a pose's cache is the costly part).
fn twin_renderer_shared() -> &'static Arc<TwinRenderer> {
    static RENDERER: OnceLock<Arc<TwinRenderer>> = OnceLock::new();
    RENDERER.get_or_init(|| Arc::new(renderer_for(twin_rig())))
}

fn pose() -> nalgebra::Isometry3<f64> {
    twin_rig().world.as_ref().unwrap().world_from_board(0.0, 0.0)
}

fn frame(code: u64, content: FrameContent) -> ProjectorFrame {
    ProjectorFrame { frame_code: code, width: 1024, height: 768, content }
}

fn render(r: &TwinRenderer, screen: Option<&ProjectorFrame>, code_light: bool) -> Image<[f64; 3]> {
    r.render(&RenderRequest { camera_index: 0, world_from_board: &pose(), screen, code_light }).unwrap()
}

fn in_card(r: &TwinRenderer, i: usize, width: u32) -> bool {
    let view = r.code_light().unwrap().views[0].as_ref().unwrap();
    view.cells.iter().any(|c| c.contains(i as u32 % width, i as u32 / width))
}

#[test]
fn the_cells_divide_by_the_decimation_and_refuse_a_rig_without_a_card() {
    let rig = twin_rig();
    let code = code_light(&rig.rig, rig.world.as_ref().unwrap()).unwrap().unwrap();
    let cells = code.intercepted(4);
    assert_eq!(cells.len(), 16);
    // Cell 15 is projector pixels [240, 256) × [0, 16): coarse [60, 64) × [0, 4).
    assert_eq!([cells[15].x0_px, cells[15].x1_px, cells[15].y0_px, cells[15].y1_px], [60.0, 64.0, 0.0, 4.0]);
    // Off the decimation's grid the edges are fractional.
    assert!((code.intercepted(3)[1].x0_px - 16.0 / 3.0).abs() < 1e-12);
    assert_eq!(code.cell_drives(None), vec![0.0; 16]);
    let mut world = rig.world.clone().unwrap();
    world.spec.witness = None;
    assert!(code_light(&rig.rig, &world).unwrap_err().to_string().contains("world.witness"));
}

#[test]
fn a_twin_camera_grab_reads_the_shown_code_and_a_late_one_the_previous_code() {
    let rig = twin_rig();
    let world = rig.world.as_ref().unwrap();
    let twin = crate::twin_devices::TwinWorld {
        renderer: twin_renderer_shared().clone(),
        kinematics: world.spec.pan_tilt.kinematics(),
        vignetting_corner_fraction: vec![world.spec.cameras["cam0"].vignetting_corner_fraction],
        lamp: Default::default(),
    };
    let clock: Arc<dyn Clock> = Arc::new(VirtualClock::new());
    let (mut devices, handles) = crate::twin_devices::build_twin_rig(&rig.rig, 3, PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }, clock.clone(), &twin, 2).unwrap();
    let projector = &mut devices.projector;
    projector.on_configure().unwrap();
    projector.on_activate().unwrap();
    let camera = &mut devices.cameras[0];
    camera.on_configure().unwrap();
    camera.on_activate().unwrap();
    camera.start_stream().unwrap();
    camera.set_exposure_secs(0.01).unwrap();
    let sync = rig.rig.sync.as_ref().unwrap();
    let layout = sync.layout((1024, 768)).unwrap();
    let view = sync.view("cam0", (1024, 768)).unwrap().unwrap();
    let check = |f: &vilcap_api::Frame, expected: u64| read_code(f, &view, (0, 0)).unwrap().check(&layout, expected, sync.min_contrast_fraction);

    // 0b1010_0101 and its successor differ in every bit position that matters.
    projector.show(&frame(0xA5, FrameContent::Uniform([0.5; 3]))).unwrap();
    let shown = camera.grab(1.0).unwrap();
    let reading = read_code(&shown, &view, (0, 0)).unwrap();
    assert_eq!(reading.value, 0xA5, "{reading:?}");
    // Lit cells differ only by the vignetting across the card (≈ 9 % in the image's
    // corner), dark ones show the black leak: every bit clears the rig's bound.
    assert!(reading.min_contrast() > sync.min_contrast_fraction, "{reading:?}");
    let (lit, dark) = (reading.cell_means_counts[0], reading.cell_means_counts[1]);
    assert!(lit > 300.0 && dark < 5.0, "{reading:?}");
    assert_eq!(check(&shown, 0xA5), CodeCheck::Shown);

    // The projector reports the flip, the screen changes 50 ms later: the grab between
    // still shows the previous pattern's code.
    handles.projector.make_next_frames_late(1, 0.05);
    projector.show(&frame(0xA6, FrameContent::Uniform([0.2; 3]))).unwrap();
    let late = camera.grab(1.0).unwrap();
    assert_eq!(check(&late, 0xA6), CodeCheck::Previous);
    clock.sleep_secs(0.1);
    assert_eq!(check(&camera.grab(1.0).unwrap(), 0xA6), CodeCheck::Shown);

    // A blank projector lights no cell: nothing to read.
    projector.blank().unwrap();
    assert!(matches!(check(&camera.grab(1.0).unwrap(), 0xA7), CodeCheck::Unclear { .. }));
}

#[test]
fn the_uniform_shortcut_equals_the_pixel_path_with_the_code_on() {
    let r = twin_renderer_shared();
    let v = [0.5f32, 0.25, 0.75];
    let code = 0b1011_0110;
    let shortcut = render(r, Some(&frame(code, FrameContent::Uniform(v))), true);
    let pixels: Arc<[f32]> = (0..1024 * 768).flat_map(|_| v).collect::<Vec<_>>().into();
    let filtered = render(r, Some(&frame(code, FrameContent::Pixels(pixels))), true);
    // The object's peak, not the card's (brighter, and painted alike in both paths).
    let peak = shortcut.pixels().iter().enumerate().filter(|(i, _)| !in_card(r, *i, 1024)).flat_map(|(_, p)| p.iter()).fold(0.0f64, |a, b| a.max(*b));
    let worst = shortcut.pixels().iter().zip(filtered.pixels()).flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs())).fold(0.0, f64::max);
    eprintln!("uniform vs pixels, code on: worst {worst:e} of peak {peak}");
    // The box filter's g⁻¹(g(v)) and the f32 light of a pixel frame (tests.rs: ≈ 2e-7).
    assert!(worst <= 2e-6 * peak, "uniform vs pixels with the code on: {worst} (peak {peak})");
    // Both drew the card: cell 1 is lit for a 0 in bit 0, and cell 0 dark.
    let view = r.code_light().unwrap().views[0].as_ref().unwrap();
    let at = |img: &Image<[f64; 3]>, cell: usize| img.get(view.cells[cell].x + 2, view.cells[cell].y + 2).unwrap();
    let (lit, dark) = (at(&shortcut, 1), at(&shortcut, 0));
    assert!(lit[1] > 0.3 && dark[1] < 0.01, "card cells: lit {lit:?}, dark {dark:?}");
    assert_eq!(at(&filtered, 1), lit);
}

/// Per camera channel, the flare's relative change when the code light comes on, from
/// the world's numbers (not the renderer's): `k s_lit (M g(lit) − M g(0))` over the
/// code-off factor `M g(v) + M leak + k((1 − a) M g(v) + a M g(0))`.
fn predicted_code_flare_rel(r: &TwinRenderer, v: f64) -> [f64; 3] {
    let p = &r.prepared().world().projector;
    let code = r.code_light().unwrap();
    let n = 1024.0 * 768.0;
    let (a, s_lit) = (code.layout.cells.iter().map(|c| c.area_px() as f64).sum::<f64>() / n, code.layout.lit_area_px() as f64 / n);
    let channels = [vilcap_scene::calibration::Channel::Red, vilcap_scene::calibration::Channel::Green, vilcap_scene::calibration::Channel::Blue];
    let m = &p.mixing_camera_from_projector;
    let light = |d: f64| -> [f64; 3] { std::array::from_fn(|row| (0..3).map(|k| m[row][k] * p.response.forward(channels[k], d)).sum()) };
    let leak: [f64; 3] = std::array::from_fn(|row| (0..3).map(|k| m[row][k] * p.black_leak_rel[k]).sum());
    let k = p.flare.fraction_rel;
    let (content, lit, dark) = (light(v), light(code.layout.lit_drive as f64), light(0.0));
    std::array::from_fn(|c| k * s_lit * (lit[c] - dark[c]) / (content[c] + leak[c] + k * ((1.0 - a) * content[c] + a * dark[c])))
}

#[test]
fn the_code_light_reaches_the_object_only_through_the_flare() {
    let r = twin_renderer_shared();
    assert!(r.prepared().world().projector.flare.enabled);
    let width = 1024;
    for v in [1.0f32, 0.0] {
        let f = frame(0x3C, FrameContent::Uniform([v; 3]));
        let (on, off) = (render(r, Some(&f), true), render(r, Some(&f), false));
        let predicted = predicted_code_flare_rel(r, v as f64);
        eprintln!("drive {v}: the code's flare adds {predicted:?} of the light");
        // ≈ 1.3e-6 of a white frame's light; ≈ 1.3e-3 of a black one's (its black leak).
        assert!(predicted.iter().all(|p| *p > 1e-9 && *p < 1e-2), "{predicted:?}");
        let mut lit = 0;
        for (i, (a, b)) in on.pixels().iter().zip(off.pixels()).enumerate() {
            if in_card(r, i, width) {
                continue;
            }
            for c in 0..3 {
                if b[c] > 0.0 {
                    lit += 1;
                    let rel = a[c] / b[c] - 1.0;
                    assert!((rel - predicted[c]).abs() < 1e-9, "pixel {i} channel {c} at drive {v}: {rel} vs {predicted:?}");
                } else {
                    assert_eq!(a[c], 0.0);
                }
            }
        }
        assert!(lit > 10_000, "{lit} lit samples");
    }

    // With the flare off the code's light changes nothing outside the card, in the
    // shortcut and in the pixel path alike.
    let rig = twin_rig();
    let mut loaded = rig.clone();
    loaded.world.as_mut().unwrap().spec.light_paths.flare = false;
    let no_flare = renderer_for(&loaded);
    let pixels: Arc<[f32]> = (0..1024 * 768).flat_map(|_| [0.8f32, 0.6, 0.7]).collect::<Vec<_>>().into();
    for f in [frame(0x3C, FrameContent::Uniform([1.0; 3])), frame(0x3C, FrameContent::Pixels(pixels))] {
        let (on, off) = (render(&no_flare, Some(&f), true), render(&no_flare, Some(&f), false));
        let changed = on.pixels().iter().zip(off.pixels()).enumerate().filter(|(i, (a, b))| !in_card(&no_flare, *i, width) && a != b).count();
        assert_eq!(changed, 0);
        let card = on.pixels().iter().zip(off.pixels()).enumerate().filter(|(i, (a, b))| in_card(&no_flare, *i, width) && a != b).count();
        assert!(card > 0, "the card shows the code");
    }
}
