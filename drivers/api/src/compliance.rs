//! Compliance suites: one per trait, run against every implementation (the plain
//! simulators, each protocol driver over its simulator, real hardware when a test's
//! environment names it), so they all mean the same thing by the same call.

use crate::clock::Clock;
use crate::lifecycle::Unconfigured;
use crate::pan_tilt::{MotionStatus, MoveCommand, PanTilt, PanTiltPosition};
use crate::camera::CameraRead;
use crate::projector::ProjectorRead;
use std::sync::Arc;

pub struct PanTiltSuite {
    pub clock: Arc<dyn Clock>,
    /// How close a reached goal must be (a unit's encoder step, plus backlash).
    pub tolerance_rad: f64,
    /// Clock seconds a move may take before the suite calls it stuck.
    pub move_bound_secs: f64,
}

fn close(a: PanTiltPosition, b: PanTiltPosition, tol: f64) -> bool {
    (a.pan_rad - b.pan_rad).abs() <= tol && (a.tilt_rad - b.tilt_rad).abs() <= tol
}

impl PanTiltSuite {
    fn wait_idle(&self, pt: &dyn PanTilt, what: &str) -> Result<(), String> {
        let start = self.clock.now();
        loop {
            match pt.motion_status().map_err(|e| format!("{what}: status: {e}"))? {
                MotionStatus::Idle | MotionStatus::Halted => return Ok(()),
                MotionStatus::Fault { message } => return Err(format!("{what}: fault: {message}")),
                MotionStatus::Moving { progress } => {
                    if !(0.0..=1.0).contains(&progress) {
                        return Err(format!("{what}: progress {progress} outside [0, 1]"));
                    }
                }
            }
            if self.clock.now().secs_since(start) > self.move_bound_secs {
                return Err(format!("{what}: still moving after {} s", self.move_bound_secs));
            }
            self.clock.sleep_secs(0.02);
        }
    }

    /// Run every check on a fresh, unconfigured device; the first failure is returned.
    pub fn run(&self, device: Box<dyn PanTilt>) -> Result<(), String> {
        let inactive = Unconfigured::new(device).configure().map_err(|f| format!("configure: {}", f.error))?;
        let hard = inactive.hard_limits();
        let soft = inactive.soft_limits();
        if !(hard.pan.min_rad < hard.pan.max_rad && hard.tilt.min_rad < hard.tilt.max_rad) {
            return Err(format!("hard limits are empty: {hard:?}"));
        }
        if !(hard.pan.encloses(&soft.pan) && hard.tilt.encloses(&soft.tilt)) {
            return Err(format!("soft limits {soft:?} leave the hard ones {hard:?}"));
        }
        let before = inactive.position().map_err(|e| format!("position while inactive: {e}"))?;
        let mut pt = inactive.activate().map_err(|f| format!("activate: {}", f.error))?;
        let held = pt.position().map_err(|e| e.to_string())?;
        if !close(before, held, self.tolerance_rad) {
            return Err(format!("activation moved the unit from {before:?} to {held:?}"));
        }
        if !matches!(pt.motion_status().map_err(|e| e.to_string())?, MotionStatus::Idle) {
            return Err("not idle right after activation".into());
        }
        let speed = soft.max_speed_rad_per_sec.min(1.0);
        let accel = soft.max_accel_rad_per_sec2.min(4.0);
        let goal = PanTiltPosition {
            pan_rad: soft.pan.min_rad + 0.6 * (soft.pan.max_rad - soft.pan.min_rad),
            tilt_rad: soft.tilt.min_rad + 0.4 * (soft.tilt.max_rad - soft.tilt.min_rad),
        };
        let cmd = MoveCommand { pan_rad: goal.pan_rad, tilt_rad: goal.tilt_rad, speed_rad_per_sec: speed, accel_rad_per_sec2: accel };
        pt.start_move(&cmd).map_err(|e| format!("move: {e}"))?;
        self.wait_idle(&**pt, "move")?;
        let reached = pt.position().map_err(|e| e.to_string())?;
        if !close(reached, goal, self.tolerance_rad) {
            return Err(format!("move ended at {reached:?}, goal {goal:?}"));
        }
        let beyond = MoveCommand { pan_rad: soft.pan.max_rad + 0.1, ..cmd };
        match pt.start_move(&beyond) {
            Err(e) if e.cause() == "limit" || e.cause() == "device-reported" => {}
            Err(e) => return Err(format!("a move beyond the soft limit failed as {} ({e}), not as a limit", e.cause())),
            Ok(()) => return Err("a move beyond the soft limit was accepted".into()),
        }
        self.wait_idle(&**pt, "after a refused move")?;
        if !close(pt.position().map_err(|e| e.to_string())?, goal, self.tolerance_rad) {
            return Err("a refused move moved the unit".into());
        }
        // Halt part-way through a long move.
        let far = MoveCommand { pan_rad: soft.pan.min_rad + 0.05 * (soft.pan.max_rad - soft.pan.min_rad), ..cmd };
        pt.start_move(&far).map_err(|e| format!("long move: {e}"))?;
        self.clock.sleep_secs(0.3);
        pt.halt().map_err(|e| format!("halt: {e}"))?;
        self.wait_idle(&**pt, "halt")?;
        let halted_at = pt.position().map_err(|e| e.to_string())?;
        self.clock.sleep_secs(0.3);
        if !close(pt.position().map_err(|e| e.to_string())?, halted_at, self.tolerance_rad) {
            return Err("the unit kept moving after a halt".into());
        }
        if close(halted_at, PanTiltPosition { pan_rad: far.pan_rad, tilt_rad: far.tilt_rad }, self.tolerance_rad) {
            return Err("the halt came too late to test (the move had finished)".into());
        }
        pt.home(speed, accel).map_err(|e| format!("home: {e}"))?;
        self.wait_idle(&**pt, "home")?;
        let home = pt.position().map_err(|e| e.to_string())?;
        if !close(home, PanTiltPosition { pan_rad: 0.0, tilt_rad: 0.0 }, self.tolerance_rad) {
            return Err(format!("home ended at {home:?}"));
        }
        let mut narrow = soft;
        narrow.pan.max_rad = soft.pan.max_rad * 0.5;
        pt.set_soft_limits(narrow).map_err(|e| format!("narrowing soft limits: {e}"))?;
        if pt.start_move(&MoveCommand { pan_rad: narrow.pan.max_rad + 0.01, tilt_rad: 0.0, ..cmd }).is_ok() {
            return Err("a move beyond narrowed soft limits was accepted".into());
        }
        let mut wide = hard;
        wide.pan.max_rad = hard.pan.max_rad + 1.0;
        if pt.set_soft_limits(wide).is_ok() {
            return Err("soft limits outside the hard ones were accepted".into());
        }
        pt.set_torque(false).map_err(|e| format!("torque off: {e}"))?;
        if pt.torque_enabled().map_err(|e| e.to_string())? {
            return Err("torque still on after set_torque(false)".into());
        }
        pt.set_torque(true).map_err(|e| format!("torque on: {e}"))?;
        let inactive = pt.deactivate().map_err(|f| format!("deactivate: {}", f.error))?;
        inactive.finalize().map_err(|f| format!("finalize: {}", f.error))?;
        Ok(())
    }
}

pub struct ProjectorSuite {
    pub clock: Arc<dyn Clock>,
}

impl ProjectorSuite {
    /// Run every check on a fresh, unconfigured projector; the first failure is returned.
    pub fn run(&self, device: Box<dyn crate::projector::Projector>) -> Result<(), String> {
        use crate::projector::{FrameContent, ProjectorFrame};
        let inactive = Unconfigured::new(device).configure().map_err(|f| format!("configure: {}", f.error))?;
        let (width, height) = inactive.resolution();
        if width == 0 || height == 0 || inactive.refresh_hz().is_nan() || inactive.refresh_hz() <= 0.0 {
            return Err(format!("resolution {width}x{height} at {} Hz", inactive.refresh_hz()));
        }
        let mut p = inactive.activate().map_err(|f| format!("activate: {}", f.error))?;
        let frame = |code: u64, v: f32| ProjectorFrame { frame_code: code, width, height, content: FrameContent::Uniform([v, v * 0.5, v * 0.25]) };
        let before = self.clock.now();
        let first = p.show(&frame(7, 1.0)).map_err(|e| format!("show: {e}"))?;
        if first.frame_code != Some(7) {
            return Err(format!("presented {:?}, not frame code 7", first.frame_code));
        }
        if first.presented_at < before {
            return Err("presented before it was shown".into());
        }
        if p.last_presentation() != Some(first) {
            return Err("last_presentation does not report the frame just shown".into());
        }
        if p.is_blank() {
            return Err("a lit frame reads as blank".into());
        }
        let second = p.show(&frame(8, 0.5)).map_err(|e| format!("second show: {e}"))?;
        if second.frame_code != Some(8) || second.presented_at < first.presented_at {
            return Err(format!("second presentation {second:?} after {first:?}"));
        }
        let wrong = ProjectorFrame { width: width + 1, ..frame(9, 1.0) };
        match p.show(&wrong) {
            Err(e) if e.cause() == "unsupported" || e.cause() == "limit" => {}
            Err(e) => return Err(format!("a frame of the wrong size failed as {} ({e})", e.cause())),
            Ok(_) => return Err("a frame of the wrong size was shown".into()),
        }
        if p.last_presentation().map(|x| x.frame_code) != Some(Some(8)) {
            return Err("a refused frame changed what is shown".into());
        }
        let blank = p.blank().map_err(|e| format!("blank: {e}"))?;
        if blank.frame_code.is_some() || !p.is_blank() {
            return Err(format!("blank presented {:?}, is_blank {}", blank.frame_code, p.is_blank()));
        }
        p.show(&frame(10, 1.0)).map_err(|e| format!("show after blank: {e}"))?;
        let inactive = p.deactivate().map_err(|f| format!("deactivate: {}", f.error))?;
        if !inactive.is_blank() {
            return Err("an inactive projector still emits light".into());
        }
        inactive.finalize().map_err(|f| format!("finalize: {}", f.error))?;
        Ok(())
    }
}

/// What every camera must do, simulated or real: settings within its ranges and refused
/// outside them, streaming, frames whose metadata says what was set, in order, timed on
/// the clock, and a clean way down.
pub struct CameraSuite {
    pub clock: Arc<dyn Clock>,
}

impl CameraSuite {
    /// Run every check on a fresh, unconfigured camera; the first failure is returned.
    pub fn run(&self, device: Box<dyn crate::camera::Camera>) -> Result<(), String> {
        use crate::camera::Roi;
        let inactive = Unconfigured::new(device).configure().map_err(|f| format!("configure: {}", f.error))?;
        let (width, height) = inactive.sensor_size();
        if width == 0 || height == 0 {
            return Err(format!("sensor size {width}x{height}"));
        }
        let (lo, hi) = inactive.exposure_range_secs();
        if !(lo > 0.0 && hi >= lo) {
            return Err(format!("exposure range [{lo}, {hi}] s"));
        }
        let formats = inactive.pixel_formats();
        if formats.is_empty() {
            return Err("no pixel format".into());
        }
        let mut cam = inactive.activate().map_err(|f| format!("activate: {}", f.error))?;
        if cam.grab(1.0).is_ok() {
            return Err("grabbed a frame without streaming".into());
        }
        let exposure_secs = (lo * 4.0).min(hi).max(lo);
        cam.set_exposure_secs(exposure_secs).map_err(|e| format!("set_exposure_secs({exposure_secs}): {e}"))?;
        match cam.set_exposure_secs(hi * 2.0 + 1.0) {
            Err(e) if e.cause() == "limit" => {}
            Err(e) => return Err(format!("an exposure above the range failed as {} ({e})", e.cause())),
            Ok(()) => return Err("an exposure above the range was accepted".into()),
        }
        if cam.settings().exposure_secs != exposure_secs {
            return Err("a refused exposure changed the setting".into());
        }
        let (gain_lo, gain_hi) = cam.gain_range_db();
        match cam.set_gain_db(gain_hi + 1.0) {
            Err(e) if e.cause() == "limit" => {}
            other => return Err(format!("a gain above the range: {other:?}")),
        }
        cam.set_gain_db(gain_lo).map_err(|e| format!("set_gain_db({gain_lo}): {e}"))?;
        cam.set_pixel_format(formats[0]).map_err(|e| format!("set_pixel_format({}): {e}", formats[0].name()))?;
        let roi = Roi { x: 0, y: 0, width: width.div_ceil(4) * 2, height: height.div_ceil(4) * 2 };
        cam.set_roi(roi).map_err(|e| format!("set_roi({roi:?}): {e}"))?;
        if cam.set_roi(Roi { x: width, y: 0, width: 2, height: 2 }).is_ok() {
            return Err("an ROI outside the sensor was accepted".into());
        }
        cam.start_stream().map_err(|e| format!("start_stream: {e}"))?;
        if !cam.is_streaming() {
            return Err("not streaming after start_stream".into());
        }
        let mut last_sequence = None;
        for i in 0..3 {
            let before = self.clock.now();
            let frame = cam.grab(5.0).map_err(|e| format!("grab {i}: {e}"))?;
            let m = &frame.meta;
            if (m.width, m.height) != (roi.width, roi.height) {
                return Err(format!("frame {i} is {}x{}, the ROI {}x{}", m.width, m.height, roi.width, roi.height));
            }
            let expected = (roi.width * roi.height) as usize * m.pixel_format.channels();
            if frame.samples.len() != expected {
                return Err(format!("frame {i} has {} samples, not {expected}", frame.samples.len()));
            }
            if m.exposure_secs != exposure_secs {
                return Err(format!("frame {i} says exposure {} s, set {exposure_secs} s", m.exposure_secs));
            }
            if m.exposure_start < before || m.received < m.exposure_start {
                return Err(format!("frame {i} timed {:?} → {:?}, grab began {before:?}", m.exposure_start, m.received));
            }
            if self.clock.now().secs_since(before) < exposure_secs * 0.999 {
                return Err(format!("grab {i} took less clock time than its exposure"));
            }
            if let Some(prev) = last_sequence {
                if m.sequence_number <= prev {
                    return Err(format!("sequence number {} after {prev}", m.sequence_number));
                }
            }
            last_sequence = Some(m.sequence_number);
        }
        cam.stop_stream().map_err(|e| format!("stop_stream: {e}"))?;
        if cam.grab(1.0).is_ok() {
            return Err("grabbed a frame after stop_stream".into());
        }
        let inactive = cam.deactivate().map_err(|f| format!("deactivate: {}", f.error))?;
        if inactive.is_streaming() {
            return Err("an inactive camera still streams".into());
        }
        inactive.finalize().map_err(|f| format!("finalize: {}", f.error))?;
        Ok(())
    }
}
