//! Executing a pose's steps over the devices: moves, settles, patterns, exposures and
//! grabs, each frame added to the pose's result as it arrives.

use super::*;

impl Session {
    pub(super) fn run_pose(&mut self, rig: &mut ActiveRig, pose: &PlannedPose) -> Flow<PoseEnd> {
        let mut accumulators: BTreeMap<String, PoseAccumulator> = BTreeMap::new();
        let mut card_rates: BTreeMap<String, Vec<Option<f64>>> = BTreeMap::new();
        let mut events: Vec<EventDoc> = Vec::new();
        let mut shown: Option<(usize, u64)> = None;
        // Decided once the view is known, before anything is shown; a resumed pose
        // decides the same (the compositor is deterministic).
        let patterns = match self.pose_patterns(rig, pose) {
            Ok(p) => p,
            Err(StepError::Engine(e)) => return Err(e),
            Err(StepError::Device(e)) => return Ok(PoseEnd::Fault(format!("pose {}: {e}", pose.index))),
            Err(StepError::Data(m)) => return Ok(PoseEnd::Fault(format!("pose {}: {m}", pose.index))),
        };
        if !patterns.skipped.is_empty() {
            let names: Vec<&str> = patterns.skipped.iter().map(|i| self.plan.patterns[*i].name.as_str()).collect();
            tracing::info!("pose {}: nothing to show at {} here: not captured", pose.index, names.join(", "));
        }
        // Steps of a skipped show (its exposure and grabs) are passed over, up to the
        // next show.
        let mut skipping = false;
        for (step_index, step) in pose.steps.iter().enumerate() {
            match step {
                Step::ShowPattern { pattern, .. } => skipping = patterns.skipped.contains(pattern),
                Step::Expose { .. } | Step::Grab { .. } => {}
                _ => skipping = false,
            }
            let result = if skipping { Ok(()) } else { self.run_step(rig, pose, step, &patterns, &mut shown, &mut accumulators, &mut card_rates, &mut events) };
            match result {
                Ok(()) => {}
                Err(StepError::Engine(e)) => return Err(e),
                Err(StepError::Device(e)) if e.is_link_loss() || e.cause() == "device-reported" => {
                    return Ok(PoseEnd::Suspend(e))
                }
                Err(StepError::Device(e)) => return Ok(PoseEnd::Fault(format!("pose {}: {e}", pose.index))),
                Err(StepError::Data(m)) => return Ok(PoseEnd::Fault(format!("pose {}: {m}", pose.index))),
            }
            if matches!(step, Step::Grab { .. }) && !skipping {
                crate::crash::point("engine.mid-pose");
            }
            self.observe(Observation::StepDone { pose: pose.index, step: step_index })?;
            self.take_requests(Some(pose.index))?;
            if !matches!(self.machine.state(), EngineState::Running | EngineState::Pausing) {
                tracing::warn!("pose {} interrupted after step {step_index}; its partial work is discarded", pose.index);
                return Ok(PoseEnd::Interrupted);
            }
            if matches!(step, Step::Checkpoint) {
                return self.commit(rig, pose, accumulators, card_rates, events, &patterns.skipped, patterns.design.as_ref().map(|d| d.doc.clone()));
            }
        }
        Err(EngineError::Internal(format!("pose {} has no checkpoint step", pose.index)))
    }

    pub(super) fn run_step(
        &mut self,
        rig: &mut ActiveRig,
        pose: &PlannedPose,
        step: &Step,
        patterns: &super::pose_patterns::PosePatterns,
        shown: &mut Option<(usize, u64)>,
        accumulators: &mut BTreeMap<String, PoseAccumulator>,
        card_rates: &mut BTreeMap<String, Vec<Option<f64>>>,
        events: &mut Vec<EventDoc>,
    ) -> Result<(), StepError> {
        match step {
            Step::Move { pan_rad, tilt_rad, speed_rad_per_sec, accel_rad_per_sec2, purpose } => {
                let cmd = MoveCommand {
                    pan_rad: *pan_rad,
                    tilt_rad: *tilt_rad,
                    speed_rad_per_sec: *speed_rad_per_sec,
                    accel_rad_per_sec2: *accel_rad_per_sec2,
                };
                let from = rig.pan_tilt.position()?;
                rig.pan_tilt.start_move(&cmd)?;
                let planned = move_duration_secs(from, &cmd);
                wait_for_motion(&**rig.pan_tilt, &self.clock, planned, planned * 2.0 + 5.0)?;
                if *purpose == MovePurpose::Approach {
                    // From here on the pose runs on its planned time, whatever the
                    // approach took: a resumed pose replays the uninterrupted one.
                    if let Some(vc) = &self.virtual_clock {
                        vc.set_time(pose.start).map_err(|e| StepError::Data(e.to_string()))?;
                    }
                }
            }
            Step::Settle { secs } => self.clock.sleep_secs(*secs),
            Step::ShowPattern { pattern, frame_code } => {
                let frame = self.projector_frame(*pattern, *frame_code, rig.projector.resolution(), pose.view, patterns.composed(*pattern))?;
                let presented = rig.projector.show(&frame)?;
                if presented.frame_code != Some(*frame_code) {
                    return Err(StepError::Data(format!(
                        "projector presented {:?}, expected frame code {frame_code}",
                        presented.frame_code
                    )));
                }
                *shown = Some((*pattern, *frame_code));
            }
            Step::Expose { camera, exposure_secs, gain_db } => {
                // A multiplexed slot's exposure is its pose's design's (at most the plan's).
                let exposure_secs = &shown.and_then(|(p, _)| patterns.exposures_secs.get(p).copied().flatten()).unwrap_or(*exposure_secs);
                let cam = camera_mut(rig, camera)?;
                let settings = cam.settings();
                if settings.exposure_secs != *exposure_secs {
                    cam.set_exposure_secs(*exposure_secs)?;
                }
                if settings.gain_db != *gain_db {
                    cam.set_gain_db(*gain_db)?;
                }
            }
            Step::Grab { camera, pattern } => {
                let (shown_pattern, frame_code) = shown.ok_or_else(|| StepError::Data("grab before any pattern".into()))?;
                if shown_pattern != *pattern {
                    return Err(StepError::Data(format!("grab for pattern {pattern} while pattern {shown_pattern} is shown")));
                }
                let position = rig.pan_tilt.position()?;
                let weight = patterns.weights[*pattern];
                let Grabbed { frame, saturated_pixels, roi } = self.grab_checked(rig, pose, camera, *pattern, frame_code, weight, events)?;
                let acc = accumulators
                    .entry(camera.clone())
                    .or_insert_with(|| PoseAccumulator::new(frame.meta.width, frame.meta.height, self.threads));
                acc.add(&frame, weight, self.noise).map_err(StepError::Data)?;
                if Some(*pattern) == self.lamp_reference_pattern() {
                    card_rates.insert(camera.clone(), self.card_rates(camera, &frame, (roi.x, roi.y), frame_code));
                }
                let file = if self.plan.keep_raw_frames {
                    let rel = self.run.frame_rel_path(pose.index, camera, *pattern);
                    self.write_raw_frame(&rel, &frame)?;
                    Some(rel)
                } else {
                    None
                };
                events.push(EventDoc {
                    stream: "frames".into(),
                    seq_num: self.p.next_seq + events.len() as u64,
                    pose_index: pose.index,
                    data: EventData::Frame {
                        camera: camera.clone(),
                        pattern: *pattern,
                        frame_code,
                        exposure_secs: frame.meta.exposure_secs,
                        gain_db: frame.meta.gain_db,
                        bit_depth: frame.meta.bit_depth,
                        pedestal_counts: frame.meta.pedestal_counts,
                        exposure_start: frame.meta.exposure_start,
                        pan_rad: position.pan_rad,
                        tilt_rad: position.tilt_rad,
                        file,
                        samples_sha256: samples_sha256(&frame.samples),
                        saturated_pixels,
                        weight: Some(weight),
                    },
                    timestamps: EventTimestamps {
                        wall_utc: utc_now_string(),
                        device_sequence_number: Some(frame.meta.sequence_number),
                        device_timestamp_secs: frame.meta.device_timestamp_secs,
                        clock: frame.meta.received,
                    },
                });
            }
            Step::Checkpoint => {}
        }
        Ok(())
    }

    /// Grab one frame for a pattern. Where the rig has `[sync]` it is checked against
    /// its frame code: a rejected frame is journaled and grabbed again (a refresh
    /// later), up to the rig's `max_regrabs`; then the step fails and the pose with it.
    /// A weighted frame (its weight in `H` at this pose) with saturated pixels (outside the witness card) is journaled
    /// and grabbed again at a quarter of the exposure, down to the camera's shortest, at
    /// most `MAX_SATURATION_REGRABS` times; what still saturates then is marked invalid
    /// by the accumulator.
    fn grab_checked(
        &mut self,
        rig: &mut ActiveRig,
        pose: &PlannedPose,
        camera: &str,
        pattern: usize,
        frame_code: u64,
        weight: f64,
        events: &mut Vec<EventDoc>,
    ) -> Result<Grabbed, StepError> {
        let timeout = self.plan.template.grab_timeout_secs;
        let refresh_secs = 1.0 / rig.projector.refresh_hz();
        let max_regrabs = self.max_regrabs();
        let weighted = weight != 0.0;
        let (mut late_grabs, mut saturated_grabs, mut attempt) = (0u32, 0u32, 0u32);
        loop {
            let cam = camera_mut(rig, camera)?;
            let roi = cam.settings().roi;
            let frame = cam.grab(timeout)?;
            let verdict = self.verdict(camera, &frame, (roi.x, roi.y), frame_code)?;
            // The scene's saturated pixels (the witness card's lit cells may clip freely),
            // counted once: they decide a re-grab and go into the frame's event.
            let mut saturated = 0;
            let rejection = match &verdict {
                Some(v) if !v.accepted() => Some(Rejection::Code(v.clone())),
                _ => {
                    saturated = self.saturated_outside_card(camera, &frame, (roi.x, roi.y));
                    let (min_exposure, _) = camera_mut(rig, camera)?.exposure_range_secs();
                    let shorter = (frame.meta.exposure_secs / 4.0).max(min_exposure);
                    (weighted && saturated > 0 && saturated_grabs < MAX_SATURATION_REGRABS && shorter < frame.meta.exposure_secs)
                        .then_some(Rejection::Saturated { pixels: saturated, shorter_secs: shorter })
                }
            };
            let Some(rejection) = rejection else { return Ok(Grabbed { frame, saturated_pixels: saturated, roi }) };
            attempt += 1;
            let seq = self.p.next_seq + events.len() as u64;
            events.push(self.rejected_frame_event(pose, camera, pattern, frame_code, &frame, &rejection, attempt, seq)?);
            match rejection {
                Rejection::Code(v) => {
                    tracing::warn!(
                        "pose {}: {camera}'s frame for pattern {pattern} shows code {} ({}, weakest bit {:.2}): not used, grabbing again",
                        pose.index,
                        v.seen_code,
                        v.name(),
                        v.min_contrast
                    );
                    late_grabs += 1;
                    if late_grabs > max_regrabs {
                        return Err(StepError::Data(format!(
                            "{camera}: {late_grabs} frames in a row for pattern {pattern} did not show its frame code (the last: {}, code {}, weakest bit {:.2}); none was used. Is the rig's latency_frames long enough, and the witness card where [sync.cameras.{camera}] says?",
                            v.name(),
                            v.seen_code,
                            v.min_contrast
                        )));
                    }
                    self.clock.sleep_secs(refresh_secs);
                }
                Rejection::Saturated { pixels, shorter_secs } => {
                    tracing::info!(
                        "pose {}: {camera}'s frame for pattern {pattern} saturates {pixels} pixels at {} s: grabbing again at {shorter_secs} s",
                        pose.index,
                        frame.meta.exposure_secs
                    );
                    saturated_grabs += 1;
                    camera_mut(rig, camera)?.set_exposure_secs(shorter_secs)?;
                }
            }
        }
    }

    /// Saturated samples of a frame, the witness card's pixels left out.
    fn saturated_outside_card(&self, camera: &str, frame: &vilcap_api::Frame, roi_origin: (u32, u32)) -> u64 {
        let card = match &self.sync {
            Ok(Some(sync)) => sync.card_in_frame(camera, roi_origin),
            _ => None,
        };
        let saturation = self.noise.saturation_counts(&frame.meta);
        let (w, channels) = (frame.meta.width as usize, frame.meta.pixel_format.channels());
        frame
            .samples
            .iter()
            .enumerate()
            .filter(|(i, z)| {
                let px = i / channels;
                **z >= saturation && !card.is_some_and(|c| c.contains((px % w) as u32, (px / w) as u32))
            })
            .count() as u64
    }

    /// The projector frame of a show step; a probe pattern's content is the pose's
    /// composed frame (`PosePatterns`), composed here only where it is not given.
    pub(super) fn projector_frame(&self, pattern: usize, frame_code: u64, (width, height): (u32, u32), view: crate::plan::View, composed: Option<Arc<[f32]>>) -> Result<ProjectorFrame, StepError> {
        let p = self.plan.patterns.get(pattern).ok_or_else(|| StepError::Data(format!("no pattern {pattern}")))?;
        let content = match (p.probe_level, &p.image_file) {
            // A multiplexed slot's composed frame (its design's black frames have none).
            _ if p.multiplex_frame.is_some() => match composed {
                Some(frame) => FrameContent::Pixels(frame),
                None => FrameContent::Uniform([0.0; 3]),
            },
            (Some(_), _) => FrameContent::Pixels(match composed {
                Some(frame) => frame,
                None => self.compose_probe(pattern, (width, height), view)?,
            }),
            (None, None) => FrameContent::Uniform(p.drive_rgb),
            (None, Some(file)) => FrameContent::Pixels(load_pattern_image(file, p.drive_rgb, width, height).map_err(StepError::Data)?),
        };
        Ok(ProjectorFrame { frame_code, width, height, content })
    }

    /// A multiplexed slot's frame: region `l` at `levels[l]`, through the compositor.
    pub(super) fn compose_slot(&self, levels: &[Option<i32>], (width, height): (u32, u32), view: crate::plan::View) -> Result<Arc<[f32]>, StepError> {
        let mut composer = self.composer.lock().unwrap_or_else(|e| e.into_inner());
        let composer = composer.as_mut().ok_or_else(|| StepError::Data("a multiplexed plan, but this run has no compositor".into()))?;
        composer.compose_regions(levels, view, width, height).map_err(|e| StepError::Data(format!("composing a multiplexed frame: {e}")))
    }

    /// A probe pattern's frame for a view, through the run's compositor.
    pub(super) fn compose_probe(&self, pattern: usize, (width, height): (u32, u32), view: crate::plan::View) -> Result<Arc<[f32]>, StepError> {
        let p = self.plan.patterns.get(pattern).ok_or_else(|| StepError::Data(format!("no pattern {pattern}")))?;
        let level = p.probe_level.ok_or_else(|| StepError::Data(format!("pattern `{}` does not show the probe", p.name)))?;
        let mut composer = self.composer.lock().unwrap_or_else(|e| e.into_inner());
        let composer = composer.as_mut().ok_or_else(|| StepError::Data(format!("pattern `{}` shows the probe, but this run has no compositor", p.name)))?;
        composer.compose(level, view, width, height).map_err(|e| StepError::Data(format!("composing pattern `{}`: {e}", p.name)))
    }
}

/// The frame a grab step uses, with its saturated pixels outside the witness card and
/// the camera's region of interest it was taken with.
struct Grabbed {
    frame: vilcap_api::Frame,
    saturated_pixels: u64,
    roi: vilcap_api::Roi,
}

/// Re-grabs of a saturating frame at ever shorter exposures (each a quarter).
const MAX_SATURATION_REGRABS: u32 = 3;

/// Why a grabbed frame was not used.
pub(super) enum Rejection {
    /// Its frame code was not its pattern's.
    Code(crate::engine::frame_sync::FrameVerdict),
    /// Pixels outside the witness card saturated; grabbed again at `shorter_secs`.
    Saturated { pixels: u64, shorter_secs: f64 },
}

pub(super) enum StepError {
    Device(DeviceError),
    Engine(EngineError),
    Data(String),
}

impl From<DeviceError> for StepError {
    fn from(e: DeviceError) -> Self {
        StepError::Device(e)
    }
}

pub(super) fn camera_mut<'a>(rig: &'a mut ActiveRig, name: &str) -> Result<&'a mut vilcap_api::Active<Box<dyn vilcap_api::Camera>>, StepError> {
    rig.cameras
        .iter_mut()
        .find(|c| c.info().name == name)
        .ok_or_else(|| StepError::Data(format!("no camera named {name}")))
}

pub(super) fn load_pattern_image(path: &str, scale: [f32; 3], width: u32, height: u32) -> Result<Arc<[f32]>, String> {
    let img = image::open(path).map_err(|e| format!("pattern image {path}: {e}"))?.to_rgb32f();
    let (w, h) = img.dimensions();
    let mut out = Vec::with_capacity((width * height * 3) as usize);
    for y in 0..height {
        for x in 0..width {
            let px = img.get_pixel(x * w / width, y * h / height);
            for c in 0..3 {
                out.push((px[c] * scale[c]).clamp(0.0, 1.0));
            }
        }
    }
    Ok(out.into())
}
