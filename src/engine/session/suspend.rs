//! Suspenders: a lost link, a pan/tilt fault or room light suspend the run; it resumes
//! once the condition has stayed clear long enough (hysteresis).

use super::*;

impl Session {
    /// Make safe, then wait for the condition to clear for `clear_for_secs`; the pose is
    /// captured again from its start.
    pub(super) fn suspended(&mut self, rig: &mut ActiveRig, pose: usize, cause: String) -> Flow<()> {
        self.event(EngineEvent::Suspend);
        tracing::warn!("suspending at pose {pose}: {cause}");
        self.interruption(InterruptionKind::Suspend, &cause, Some(pose))?;
        let _ = rig.projector.blank();
        let _ = rig.pan_tilt.halt();
        self.event(EngineEvent::SuspendComplete);
        self.manifest(RunState::Suspended, None)?;
        let started = self.clock.now();
        let mut clear_since: Option<ClockTime> = None;
        let mut checks = 0usize;
        loop {
            self.clock.sleep_secs(self.suspend.poll_secs);
            checks += 1;
            let clear = rig.pan_tilt.position().is_ok()
                && rig.pan_tilt.motion_status().map(|s| !matches!(s, vilcap_api::MotionStatus::Fault { .. })).unwrap_or(false)
                && rig.cameras.iter().all(|c| c.settings().exposure_secs > 0.0 && probe_camera(c))
                && matches!(self.ambient_light(rig), Ok(None));
            self.observe(Observation::SuspendCheck { pose, checks, clear })?;
            self.take_requests(Some(pose))?;
            if self.machine.state() != EngineState::Suspended {
                return Ok(());
            }
            let now = self.clock.now();
            if clear {
                let since = *clear_since.get_or_insert(now);
                if now.secs_since(since) >= self.suspend.clear_for_secs {
                    self.event(EngineEvent::ConditionCleared);
                    self.interruption(InterruptionKind::Unsuspend, "condition cleared", Some(pose))?;
                    self.manifest(RunState::Running, None)?;
                    return Ok(());
                }
            } else {
                clear_since = None;
            }
            if now.secs_since(started) > self.suspend.give_up_after_secs {
                self.reason = format!("suspended longer than {} s: {cause}", self.suspend.give_up_after_secs);
                self.event(EngineEvent::Fault);
                return Ok(());
            }
        }
    }

    /// The ambient-light suspender: with the projector blank, does any camera see more
    /// than the rig allows? `Some(reason)` when it does. Runs before a pose's approach,
    /// outside the pose's planned timeline, so it does not change what the pose records.
    pub(super) fn ambient_light(&self, rig: &mut ActiveRig) -> Result<Option<String>, DeviceError> {
        let Some(spec) = self.rig.suspenders.clone() else { return Ok(None) };
        rig.projector.blank()?;
        for cam in rig.cameras.iter_mut() {
            let before = cam.settings().exposure_secs;
            cam.set_exposure_secs(spec.ambient_check_exposure_secs)?;
            let frame = cam.grab(self.plan.template.grab_timeout_secs)?;
            cam.set_exposure_secs(before)?;
            let n = frame.samples.len().max(1) as f64;
            let mean_counts = frame.samples.iter().map(|z| *z as f64).sum::<f64>() / n - frame.meta.pedestal_counts;
            let rate = mean_counts / frame.meta.exposure_secs;
            if rate > spec.ambient_max_counts_per_sec {
                return Ok(Some(format!(
                    "ambient light: camera {} sees {rate:.0} counts/s with the screen dark (limit {})",
                    frame.meta.camera, spec.ambient_max_counts_per_sec
                )));
            }
        }
        Ok(None)
    }
}

pub(super) fn probe_camera(c: &vilcap_api::Active<Box<dyn vilcap_api::Camera>>) -> bool {
    c.check_link().is_ok()
}
