//! The projector's latency, measured through a camera: from the call that submits a
//! coded frame to the first exposure that sees its code in full. The plan times every
//! show by the rig's `latency_frames`; a longer measured latency means late frames (the
//! engine catches and re-grabs them), so each session measures it and journals it.
//!
//! The figure is an upper bound with the camera's frame period as its resolution: the
//! light arrived at some time before the exposure that first saw it whole, and after the
//! start of the last exposure that did not.

use std::sync::Arc;
use vilcap_api::{Clock, DeviceError, FrameContent, ProjectorFrame};

use super::devices::ActiveRig;
use super::frame_sync::FrameSync;

/// Grabs per trial before the code counts as never shown.
const MAX_GRABS_PER_TRIAL: u32 = 30;

#[derive(Debug, Clone, PartialEq)]
pub struct LatencyMeasurement {
    pub camera: String,
    pub exposure_secs: f64,
    /// Per trial: submit → start of the first exposure that saw the code.
    pub trials_secs: Vec<f64>,
    /// Per trial: the start of the last exposure that did not see it (the lower
    /// bound; `None` when the first grab already saw it).
    pub lower_bounds_secs: Vec<Option<f64>>,
    pub grabs: u32,
}

impl LatencyMeasurement {
    pub fn max_secs(&self) -> f64 {
        self.trials_secs.iter().copied().fold(0.0, f64::max)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum LatencyError {
    #[error(transparent)]
    Device(#[from] DeviceError),
    #[error("{0}")]
    Sync(String),
}

/// The driver of still cameras, whose frames come when a person or a tether takes a
/// photo: no stream to time a projector with.
const STILL_DRIVER: &str = "still";

/// Show `trials` black frames with successive codes and watch the rig's first
/// streaming camera for each (at a short exposure, a quarter of a refresh where the
/// camera allows it). The camera's exposure is restored afterwards. `None` when every
/// camera is a still camera.
pub fn measure_latency(rig: &mut ActiveRig, sync: &FrameSync, clock: &Arc<dyn Clock>, trials: usize, timeout_secs: f64) -> Result<Option<LatencyMeasurement>, LatencyError> {
    let (width, height) = rig.projector.resolution();
    let refresh_hz = rig.projector.refresh_hz();
    let Some(index) = rig.cameras.iter().position(|c| c.info().driver != STILL_DRIVER) else { return Ok(None) };
    let camera = &mut rig.cameras[index];
    let name = camera.info().name;
    let before = camera.settings();
    let (lo, hi) = camera.exposure_range_secs();
    let exposure_secs = (0.25 / refresh_hz).clamp(lo, hi);
    camera.set_exposure_secs(exposure_secs)?;
    let roi = (before.roi.x, before.roi.y);
    let mut out = LatencyMeasurement { camera: name.clone(), exposure_secs, trials_secs: Vec::new(), lower_bounds_secs: Vec::new(), grabs: 0 };
    let result = (|| -> Result<(), LatencyError> {
        for trial in 0..trials as u64 {
            // Code 1, 2, …: consecutive, so each differs from what was up before it.
            let frame = ProjectorFrame { frame_code: trial + 1, width, height, content: FrameContent::Uniform([0.0; 3]) };
            let submitted = clock.now();
            rig.projector.show(&frame)?;
            let camera = &mut rig.cameras[index];
            let mut lower = None;
            let mut seen = None;
            for _ in 0..MAX_GRABS_PER_TRIAL {
                let grabbed = camera.grab(timeout_secs)?;
                out.grabs += 1;
                let since = grabbed.meta.exposure_start.secs_since(submitted);
                if sync.check(&name, &grabbed, roi, frame.frame_code).map_err(LatencyError::Sync)?.accepted() {
                    seen = Some(since);
                    break;
                }
                lower = Some(since);
            }
            let seen = seen.ok_or_else(|| {
                LatencyError::Sync(format!(
                    "{name} never saw frame code {} in {MAX_GRABS_PER_TRIAL} frames: is the witness card where [sync.cameras.{name}] says, and lit?",
                    sync.layout.shown_value(frame.frame_code)
                ))
            })?;
            out.trials_secs.push(seen);
            out.lower_bounds_secs.push(lower);
        }
        Ok(())
    })();
    let restored = rig.cameras[index].set_exposure_secs(before.exposure_secs);
    result?;
    restored?;
    Ok(Some(out))
}
