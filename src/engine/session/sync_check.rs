//! The session's side of projector–camera sync: the latency measured at bring-up and
//! journaled, and the check of each grabbed frame against its pattern's code. A
//! rejected frame (wrong code, or saturated) is journaled, kept where raw frames are
//! kept, and grabbed again.

use super::steps::{Rejection, StepError};
use super::*;
use crate::engine::frame_sync::FrameVerdict;
use crate::engine::latency::measure_latency;
use crate::records::LatencyDoc;
use vilcap_api::Frame;

/// Trials of the latency measurement.
const LATENCY_TRIALS: usize = 4;

impl Session {
    /// Measure the projector's latency where the rig has `[sync]`, and journal it. The
    /// inner error is why the capture cannot go on; the outer, the records' failure.
    pub(super) fn measure_latency(&mut self, rig: &mut ActiveRig) -> Flow<Result<(), String>> {
        let sync = match &self.sync {
            Err(e) => return Ok(Err(format!("the rig's frame code: {e}"))),
            Ok(None) => return Ok(Ok(())),
            Ok(Some(sync)) => sync.clone(),
        };
        let m = match measure_latency(rig, &sync, &self.clock, LATENCY_TRIALS, self.plan.template.grab_timeout_secs) {
            Ok(Some(m)) => m,
            Ok(None) => {
                tracing::info!("every camera is a still camera: the projector's latency is not measured");
                return Ok(Ok(()));
            }
            Err(e) => return Ok(Err(format!("measuring the projector's latency: {e}"))),
        };
        let planned_secs = self.plan.template.projector_latency_secs;
        if m.max_secs() > planned_secs {
            tracing::warn!(
                "the projector's latency measured {:.1} ms, the plan allows {:.1} ms a show: raise the rig's latency_frames, or late frames will be grabbed again",
                m.max_secs() * 1e3,
                planned_secs * 1e3
            );
        } else {
            tracing::info!("projector latency {:.1} ms at most (plan: {:.1} ms)", m.max_secs() * 1e3, planned_secs * 1e3);
        }
        let doc = Document::Latency(LatencyDoc {
            camera: m.camera.clone(),
            exposure_secs: m.exposure_secs,
            max_secs: m.max_secs(),
            trials_secs: m.trials_secs,
            planned_secs,
            wall_utc: utc_now_string(),
        });
        self.append(vec![doc])?;
        Ok(Ok(()))
    }

    /// Show white for the rig's warm-up time before the first pose, so the lamp is warm
    /// (the plan starts its poses that much later; the witness card then tracks what is
    /// left of the warm-up and the lamp's drift, engine/lamp.rs).
    pub(super) fn warm_up(&mut self, rig: &mut ActiveRig) -> Result<(), DeviceError> {
        let secs = self.plan.template.warmup_secs;
        if secs <= 0.0 {
            return Ok(());
        }
        let (width, height) = rig.projector.resolution();
        tracing::info!("warming the projector up: white for {secs} s");
        let white = vilcap_api::ProjectorFrame { frame_code: 0, width, height, content: FrameContent::Uniform([1.0; 3]) };
        rig.projector.show(&white)?;
        self.clock.sleep_secs(secs);
        rig.projector.blank().map(|_| ())
    }

    /// Whether `frame` shows the code it should; `None` where frames are not checked.
    pub(super) fn verdict(&self, camera: &str, frame: &Frame, roi_origin: (u32, u32), frame_code: u64) -> Result<Option<FrameVerdict>, StepError> {
        match &self.sync {
            Ok(Some(sync)) => sync.check(camera, frame, roi_origin, frame_code).map(Some).map_err(StepError::Data),
            Ok(None) => Ok(None),
            Err(e) => Err(StepError::Data(format!("the rig's frame code: {e}"))),
        }
    }

    /// The pattern whose frames track the lamp (engine/lamp.rs): the shortest
    /// exposure's; none without a witness card.
    pub(super) fn lamp_reference_pattern(&self) -> Option<usize> {
        if !matches!(self.sync, Ok(Some(_))) {
            return None;
        }
        (0..self.plan.patterns.len()).min_by(|a, b| self.plan.patterns[*a].exposure_secs.total_cmp(&self.plan.patterns[*b].exposure_secs))
    }

    /// The witness card's cell rates in a frame (engine/lamp.rs).
    pub(super) fn card_rates(&self, camera: &str, frame: &Frame, roi_origin: (u32, u32), frame_code: u64) -> Vec<Option<f64>> {
        let Ok(Some(sync)) = &self.sync else { return Vec::new() };
        crate::engine::lamp::card_cell_rates(sync, camera, frame, roi_origin, frame_code, self.noise.saturation_counts(&frame.meta)).unwrap_or_default()
    }

    /// The lamp's brightness for this pose relative to the run's reference.
    pub(super) fn lamp_factor(&mut self, camera: &str, rates: &[Option<f64>]) -> Option<f64> {
        if rates.is_empty() {
            return None;
        }
        self.p.lamp.entry(camera.to_string()).or_default().factor(rates)
    }

    pub(super) fn max_regrabs(&self) -> u32 {
        match &self.sync {
            Ok(Some(sync)) => sync.max_regrabs,
            _ => 0,
        }
    }

    /// The journal entry for a rejected frame (its file written first, where raw frames
    /// are kept: nothing captured is lost).
    pub(super) fn rejected_frame_event(
        &self,
        pose: &PlannedPose,
        camera: &str,
        pattern: usize,
        frame_code: u64,
        frame: &Frame,
        rejection: &Rejection,
        attempt: u32,
        seq_num: u64,
    ) -> Result<EventDoc, StepError> {
        let file = if self.plan.keep_raw_frames {
            let rel = self.run.rejected_frame_rel_path(pose.index, camera, pattern, attempt);
            self.write_raw_frame(&rel, frame)?;
            Some(rel)
        } else {
            None
        };
        let expected_code = match &self.sync {
            Ok(Some(sync)) => sync.layout.shown_value(frame_code),
            _ => 0,
        };
        let (seen_code, min_contrast, verdict) = match rejection {
            Rejection::Code(v) => (v.seen_code, v.min_contrast, v.name().to_string()),
            Rejection::Saturated { .. } => (expected_code, 1.0, "saturated".to_string()),
        };
        Ok(EventDoc {
            stream: "rejected-frames".into(),
            seq_num,
            pose_index: pose.index,
            data: EventData::RejectedFrame {
                camera: camera.to_string(),
                pattern,
                frame_code,
                expected_code,
                seen_code,
                min_contrast,
                verdict,
                exposure_start: frame.meta.exposure_start,
                file,
                samples_sha256: samples_sha256(&frame.samples),
                exposure_secs: frame.meta.exposure_secs,
            },
            timestamps: EventTimestamps {
                wall_utc: utc_now_string(),
                device_sequence_number: Some(frame.meta.sequence_number),
                device_timestamp_secs: frame.meta.device_timestamp_secs,
                clock: frame.meta.received,
            },
        })
    }

    /// Write a raw frame EXR at a run-relative path (atomically, folders made).
    pub(super) fn write_raw_frame(&self, rel: &str, frame: &Frame) -> Result<(), StepError> {
        let path = self.run.abs(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| StepError::Engine(RecordsError::Io { path: parent.to_path_buf(), op: "create frame folder", source: e }.into()))?;
        }
        write_frame_exr(&*self.storage, &path, frame).map(|_| ()).map_err(|e| StepError::Engine(e.into()))
    }
}
