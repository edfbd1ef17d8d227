//! The twin's devices on a virtual clock, with a renderer that stands in for the rig
//! renderer (the screen's mean drive everywhere): these tests are about coupling,
//! timing and faults, not about light transport.

use super::*;
use nalgebra::Isometry3;
use std::sync::Arc;
use vilcap_api::{Camera, CameraRead, Clock, ClockTime, DeviceError, FrameContent, Lifecycle, PixelFormat, Projector, ProjectorFrame, Roi, VirtualClock};
use vilcap_scene::rig::{CameraDriver, CameraSpec, SimulationSpec};

use crate::sensor::Image;

/// Black light as a fraction of white, so a blank screen is not exactly dark.
const BLACK: f64 = 0.01;

struct MeanDrive {
    size: (u32, u32),
}

impl SceneRenderer for MeanDrive {
    fn render(&self, request: &RenderRequest<'_>) -> Result<Image<[f64; 3]>, String> {
        let drive = request.screen.map(|f| f.mean_drive()).unwrap_or([0.0; 3]);
        let value = drive.map(|d| d as f64 + BLACK);
        Image::filled(self.size.0, self.size.1, value).map_err(|e| e.to_string())
    }
}

fn spec() -> CameraSpec {
    CameraSpec {
        name: "cam0".into(),
        driver: CameraDriver::Sim,
        address: None,
        width_px: 32,
        height_px: 24,
        bit_depth: 12,
        pedestal_counts: 64.0,
        exposure_min_secs: 1e-4,
        exposure_max_secs: 2.0,
        gain_min_db: 0.0,
        gain_max_db: 24.0,
        pixel_formats: vec!["mono16".into(), "bayer-rggb16".into()],
        readout_secs: 0.03,
        position_m: [0.0, -1.0, 0.3],
        forward: [0.0, 1.0, -0.3],
    }
}

fn physics() -> SimulationSpec {
    SimulationSpec {
        electrons_per_count: 2.0,
        read_noise_electrons: 6.0,
        full_well_electrons: 8000.0,
        dark_current_electrons_per_sec: 20.0,
        white_signal_electrons_per_sec: 200_000.0,
    }
}

struct Rig {
    clock: Arc<dyn Clock>,
    projector: TwinProjector<vilcap_sim_free::Projector>,
    camera: TwinCamera,
}

/// A projector stand-in inside this crate (the twin does not depend on the plain
/// simulators): presents after two refreshes, as a real one does.
mod vilcap_sim_free {
    use std::sync::Arc;
    use vilcap_api::{Clock, DeviceInfo, DeviceResult, Lifecycle, Presentation, PresentationSource, ProjectorFrame, ProjectorRead};

    pub struct Projector {
        pub clock: Arc<dyn Clock>,
        pub last: Option<Presentation>,
    }
    impl Lifecycle for Projector {
        fn info(&self) -> DeviceInfo {
            DeviceInfo { name: "projector".into(), driver: "test".into(), model: "test".into(), serial: "0".into(), firmware: "0".into() }
        }
        fn on_configure(&mut self) -> DeviceResult<()> {
            Ok(())
        }
        fn on_activate(&mut self) -> DeviceResult<()> {
            Ok(())
        }
        fn on_deactivate(&mut self) -> DeviceResult<()> {
            Ok(())
        }
        fn on_finalize(&mut self) -> DeviceResult<()> {
            Ok(())
        }
    }
    impl ProjectorRead for Projector {
        fn resolution(&self) -> (u32, u32) {
            (8, 6)
        }
        fn refresh_hz(&self) -> f64 {
            60.0
        }
        fn last_presentation(&self) -> Option<Presentation> {
            self.last
        }
        fn is_blank(&self) -> bool {
            self.last.is_none_or(|p| p.frame_code.is_none())
        }
    }
    impl vilcap_api::Projector for Projector {
        fn show(&mut self, frame: &ProjectorFrame) -> DeviceResult<Presentation> {
            self.clock.sleep_secs(2.0 / 60.0);
            let p = Presentation { frame_code: Some(frame.frame_code), presented_at: self.clock.now(), source: PresentationSource::Estimated };
            self.last = Some(p);
            Ok(p)
        }
        fn blank(&mut self) -> DeviceResult<Presentation> {
            self.clock.sleep_secs(2.0 / 60.0);
            let p = Presentation { frame_code: None, presented_at: self.clock.now(), source: PresentationSource::Estimated };
            self.last = Some(p);
            Ok(p)
        }
    }
}

fn rig(seed: u64) -> Rig {
    let clock: Arc<dyn Clock> = Arc::new(VirtualClock::new());
    let screen = ScreenTimeline::new();
    let projector = TwinProjector::new(vilcap_sim_free::Projector { clock: clock.clone(), last: None }, screen.clone());
    let config = TwinCameraConfig::from_rig(&spec(), &physics(), 0, seed).unwrap();
    let camera = TwinCamera::new(config, Arc::new(FixedPose(Isometry3::identity())), screen, Arc::new(MeanDrive { size: (32, 24) }), clock.clone());
    Rig { clock, projector, camera }
}

fn uniform(code: u64, drive: f32) -> ProjectorFrame {
    ProjectorFrame { frame_code: code, width: 8, height: 6, content: FrameContent::Uniform([drive; 3]) }
}

fn start(camera: &mut TwinCamera) {
    camera.on_configure().unwrap();
    camera.on_activate().unwrap();
    camera.start_stream().unwrap();
}

fn mean_counts(frame: &vilcap_api::Frame) -> f64 {
    frame.samples.iter().map(|s| *s as f64).sum::<f64>() / frame.samples.len() as f64
}

/// Counts the model predicts for a screen at `drive` (mono: mean of the channels).
fn predicted_counts(drive: f64, exposure_secs: f64) -> f64 {
    let p = physics();
    let electrons = ((drive + BLACK) * p.white_signal_electrons_per_sec + p.dark_current_electrons_per_sec) * exposure_secs;
    electrons / p.electrons_per_count + 64.0
}

#[test]
fn the_timeline_splits_an_exposure_at_each_change() {
    let t = ScreenTimeline::new();
    let a = Arc::new(uniform(1, 0.2));
    let b = Arc::new(uniform(2, 0.8));
    t.show(ClockTime { nanos: 1_000 }, Some(a.clone()));
    t.show(ClockTime { nanos: 4_000 }, Some(b.clone()));
    let parts = t.during(ClockTime { nanos: 0 }, 8e-6);
    let fractions: Vec<f64> = parts.iter().map(|p| p.fraction).collect();
    assert_eq!(fractions, vec![0.125, 0.375, 0.5]);
    assert!(parts[0].frame.is_none(), "before the first frame the screen is blank");
    assert_eq!(parts[1].frame.as_ref().unwrap().frame_code, 1);
    assert_eq!(parts[2].frame.as_ref().unwrap().frame_code, 2);
    // Set back (a resumed pose): the later entry is replaced.
    t.show(ClockTime { nanos: 2_000 }, None);
    let parts = t.during(ClockTime { nanos: 5_000 }, 1e-6);
    assert_eq!(parts.len(), 1);
    assert!(parts[0].frame.is_none());
}

#[test]
fn a_grab_sees_what_the_projector_shows_with_the_models_signal() {
    let mut r = rig(7);
    start(&mut r.camera);
    r.projector.show(&uniform(1, 0.5)).unwrap();
    r.camera.set_exposure_secs(0.02).unwrap();
    let lit = r.camera.grab(1.0).unwrap();
    r.projector.blank().unwrap();
    let dark = r.camera.grab(1.0).unwrap();
    assert_eq!((lit.meta.width, lit.meta.height), (32, 24));
    assert_eq!(lit.meta.pixel_format, PixelFormat::Mono16);
    let (lit_mean, dark_mean) = (mean_counts(&lit), mean_counts(&dark));
    // 768 photosites of ~1000 e: the mean's noise is about 0.6 counts.
    assert!((lit_mean - predicted_counts(0.5, 0.02)).abs() < 3.0, "lit {lit_mean} vs {}", predicted_counts(0.5, 0.02));
    assert!((dark_mean - predicted_counts(0.0, 0.02)).abs() < 1.0, "dark {dark_mean} vs {}", predicted_counts(0.0, 0.02));
    assert_eq!(dark.meta.sequence_number, lit.meta.sequence_number + 1);
}

#[test]
fn frames_are_a_function_of_the_seed_and_the_clock_time_alone() {
    let grab_at = |seed: u64, wait_secs: f64| {
        let mut r = rig(seed);
        start(&mut r.camera);
        r.projector.show(&uniform(1, 0.5)).unwrap();
        r.clock.sleep_secs(wait_secs);
        r.camera.grab(1.0).unwrap().samples
    };
    assert_eq!(grab_at(3, 0.1), grab_at(3, 0.1));
    assert_ne!(grab_at(3, 0.1), grab_at(4, 0.1), "another run seed draws other noise");
    assert_ne!(grab_at(3, 0.1), grab_at(3, 0.2), "another exposure time draws other noise");
}

#[test]
fn a_late_frame_still_shows_the_previous_pattern() {
    let mut r = rig(11);
    start(&mut r.camera);
    r.camera.set_exposure_secs(0.01).unwrap();
    r.projector.show(&uniform(1, 0.1)).unwrap();
    let on_time = r.camera.grab(1.0).unwrap();
    // The projector reports the flip, but the screen changes 50 ms later.
    r.projector.handle().make_next_frames_late(1, 0.05);
    r.projector.show(&uniform(2, 0.9)).unwrap();
    let late = r.camera.grab(1.0).unwrap();
    assert!(
        (mean_counts(&late) - mean_counts(&on_time)).abs() < 2.0,
        "the late grab sees the previous pattern: {} vs {}",
        mean_counts(&late),
        mean_counts(&on_time)
    );
    r.clock.sleep_secs(0.1);
    let after = r.camera.grab(1.0).unwrap();
    assert!((mean_counts(&after) - predicted_counts(0.9, 0.01)).abs() < 3.0);
}

#[test]
fn a_pattern_change_inside_the_exposure_mixes_both_by_time() {
    let mut r = rig(5);
    start(&mut r.camera);
    r.camera.set_exposure_secs(0.1).unwrap();
    r.projector.show(&uniform(1, 0.0)).unwrap();
    // The next frame reaches the screen 50 ms after the projector reports it, and the
    // exposure starts at that report: half of it sees each pattern.
    r.projector.handle().make_next_frames_late(1, 0.05);
    r.projector.show(&uniform(2, 0.2)).unwrap();
    let frame = r.camera.grab(1.0).unwrap();
    let half = (predicted_counts(0.0, 0.1) + predicted_counts(0.2, 0.1)) / 2.0;
    let got = mean_counts(&frame);
    assert!((got - half).abs() < 3.0, "mixed {got} vs half and half {half}");
}

#[test]
fn a_bayer_roi_keeps_the_mosaics_colours() {
    struct Red;
    impl SceneRenderer for Red {
        fn render(&self, _: &RenderRequest<'_>) -> Result<Image<[f64; 3]>, String> {
            Image::filled(32, 24, [0.5, 0.0, 0.0]).map_err(|e| e.to_string())
        }
    }
    let clock: Arc<dyn Clock> = Arc::new(VirtualClock::new());
    let config = TwinCameraConfig::from_rig(&spec(), &physics(), 0, 1).unwrap();
    let mut camera = TwinCamera::new(config, Arc::new(FixedPose(Isometry3::identity())), ScreenTimeline::new(), Arc::new(Red), clock);
    start(&mut camera);
    camera.set_pixel_format(PixelFormat::BayerRggb16).unwrap();
    assert!(camera.set_roi(Roi { x: 1, y: 0, width: 8, height: 8 }).is_err(), "an odd ROI origin would swap the colours");
    camera.set_roi(Roi { x: 2, y: 2, width: 8, height: 8 }).unwrap();
    let f = camera.grab(1.0).unwrap();
    assert_eq!(f.meta.pixel_format, PixelFormat::BayerRggb16);
    let red = f.samples[0] as f64; // (2, 2) on the sensor: an R photosite
    let green = f.samples[1] as f64;
    assert!(red > green + 300.0, "R {red}, G {green}");
}

#[test]
fn faults_surface_as_typed_errors_and_the_link_comes_back() {
    let mut r = rig(9);
    start(&mut r.camera);
    r.projector.show(&uniform(1, 0.3)).unwrap();
    let h = r.camera.handle();

    let first = r.camera.grab(1.0).unwrap();
    h.drop_next_frames(1);
    let after_drop = r.camera.grab(1.0).unwrap();
    assert_eq!(after_drop.meta.sequence_number, first.meta.sequence_number + 2, "a dropped frame leaves a gap");
    assert_eq!(h.state().frames_dropped, 1);

    h.corrupt_next_frames(1);
    assert!(matches!(r.camera.grab(1.0), Err(DeviceError::MalformedReply { .. })));
    h.time_out_next_grabs(1);
    let before = r.clock.now();
    assert!(matches!(r.camera.grab(0.5), Err(DeviceError::Timeout { .. })));
    assert!(r.clock.now().secs_since(before) >= 0.5, "a timeout takes its bound on the clock");

    h.cut_link(true);
    assert!(matches!(r.camera.grab(1.0), Err(DeviceError::Transport { .. })));
    assert!(r.camera.check_link().is_err());
    h.cut_link(false);
    r.camera.check_link().unwrap();
    let back = r.camera.grab(1.0).unwrap();
    assert!((mean_counts(&back) - predicted_counts(0.3, back.meta.exposure_secs)).abs() < 3.0);
}

#[test]
fn a_rig_file_camera_with_an_unknown_sensor_format_is_refused() {
    let mut s = spec();
    s.pixel_formats = vec!["rgb16".into()];
    let err = TwinCameraConfig::from_rig(&s, &physics(), 0, 1).unwrap_err();
    assert!(err.contains("cam0") && err.contains("rgb16"), "{err}");
}

#[test]
fn the_twin_camera_passes_the_camera_compliance_suite() {
    let r = rig(1);
    vilcap_api::compliance::CameraSuite { clock: r.clock.clone() }.run(Box::new(r.camera)).unwrap();
}

/// The witness card shows the frame code, so the same content under another code is
/// another picture; the same frame again is a cache hit.
#[test]
fn the_render_cache_keys_on_the_frame_code() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    struct Counting(Arc<AtomicUsize>);
    impl SceneRenderer for Counting {
        fn render(&self, request: &RenderRequest<'_>) -> Result<Image<[f64; 3]>, String> {
            assert!(request.code_light, "a shown frame carries its code's light");
            self.0.fetch_add(1, Ordering::SeqCst);
            Image::filled(32, 24, [0.1; 3]).map_err(|e| e.to_string())
        }
    }
    let calls = Arc::new(AtomicUsize::new(0));
    let clock: Arc<dyn Clock> = Arc::new(VirtualClock::new());
    let screen = ScreenTimeline::new();
    let mut projector = TwinProjector::new(vilcap_sim_free::Projector { clock: clock.clone(), last: None }, screen.clone());
    let config = TwinCameraConfig::from_rig(&spec(), &physics(), 0, 1).unwrap();
    let mut camera = TwinCamera::new(config, Arc::new(FixedPose(Isometry3::identity())), screen, Arc::new(Counting(calls.clone())), clock);
    start(&mut camera);
    projector.show(&uniform(1, 0.5)).unwrap();
    camera.grab(1.0).unwrap();
    camera.grab(1.0).unwrap();
    assert_eq!(calls.load(Ordering::SeqCst), 1, "the same frame again is a hit");
    projector.show(&uniform(2, 0.5)).unwrap();
    camera.grab(1.0).unwrap();
    assert_eq!(calls.load(Ordering::SeqCst), 2, "the same content under another code is rendered again");
}

#[test]
fn the_flat_field_falls_off_with_the_squared_radius() {
    let mut config = TwinCameraConfig::from_rig(&spec(), &physics(), 0, 1).unwrap();
    config.vignetting_at_corner = 0.2;
    assert!((config.flat_field_at(0, 0) - 0.8).abs() < 1e-12);
    assert!((config.flat_field_at(31, 23) - 0.8).abs() < 1e-12);
    let centre = config.flat_field_at(16, 12);
    assert!(centre > 0.99 && centre < 1.0, "{centre}");
}
